"""The differential-drive model, the near-identity map, the barrier certificates and the Robotarium's
controllers (issue 25), each against a derivation of its own: finite differences, fine Euler
integration, the triangle inequality, the QP's own constraints."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import coverage_ctrl as cc
from coverage_ctrl.analysis import claims as C
from coverage_ctrl.control.certificates import FEAS_TOL, certificate_constraints, scale_to
from coverage_ctrl.control.dynamics import DiffDriveModel, agent_model
from coverage_ctrl.simulation.registry import CONTROLLERS, build_scenario

M = DiffDriveModel()
RNG = np.random.default_rng(2025)


def _poses(n: int, rng=RNG) -> np.ndarray:
    return np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-np.pi, np.pi, n)])


# ---------------------------------------------------------------- the model


def test_initial_state_shares_the_unicycles_robots_and_partition():
    s = cc.scenarios.robotarium(8, seed=4)
    pose, z = M.initial(s.pose0, s.v, s.omega0)
    assert np.allclose(z, s.z0, atol=1e-12)  # the look-ahead points are the scenario's virtual centres
    assert np.allclose(pose[:, :2], s.pose0[:, :2])  # the robots stand where the unicycles do
    assert np.allclose(np.linalg.norm(z - pose[:, :2], axis=1), s.v / np.abs(s.omega0))  # l = v / |omega0|


def test_centre_velocity_is_the_derivative_of_the_look_ahead_point():
    n = 7
    pose, v, w0 = _poses(n), RNG.uniform(0.1, 1, n), RNG.choice([-1, 1], n) * RNG.uniform(0.5, 3, n)
    u = np.column_stack([RNG.uniform(-1, 1, n), RNG.uniform(-3, 3, n)])
    h = 1e-6
    fd = (M.step(pose, v, w0, u, h)[1] - M.step(pose, v, w0, u, -h)[1]) / (2 * h)
    assert np.allclose(M.centre_velocity(pose, v, w0, u), fd, rtol=1e-7, atol=1e-9)


def test_exact_step_matches_fine_euler_integration():
    n = 5
    pose, v, w0 = _poses(n), np.full(n, 0.2), np.full(n, 4.0)
    u = np.column_stack([RNG.uniform(-0.2, 0.2, n), RNG.uniform(-3, 3, n)])
    exact, z = M.step(pose, v, w0, u, 0.7)
    fine = pose.copy()
    for _ in range(70_000):  # forward Euler at 1e-5 s: first order, error ~ 1e-5
        fine = M.euler(fine, v, w0, u, 1e-5)[0]
    assert np.allclose(exact, fine, atol=5e-5)
    assert np.allclose(z, M.centres(exact, v, w0))


def test_pose_from_centres_inverts_centres():
    n = 6
    pose, v, w0 = _poses(n), RNG.uniform(0.1, 1, n), RNG.uniform(1, 3, n)
    back = M.pose_from_centres(M.centres(pose, v, w0), pose[:, 2], v, w0)
    assert np.allclose(back, pose, atol=1e-12)


def test_held_input_keeps_the_centres_still_and_bounds_are_per_input():
    pose, v, w0 = _poses(3), np.full(3, 0.2), np.full(3, 4.0)
    assert np.allclose(M.step(pose, v, w0, M.hold_input(w0), 1.0)[1], M.centres(pose, v, w0))
    lim = M.robot_limit(v, np.full(3, 3.0))
    assert lim.shape == (3, 2) and M.limit_shape(3) == (3, 2)
    ratio = M.input_ratio(np.array([[0.1, 3.3], [-0.3, 0.0], [0.0, 0.0]]), lim)
    assert ratio.tolist() == pytest.approx([1.1, 1.5, 0.0])


# ---------------------------------------------------------------- the near-identity map


def test_near_identity_moves_the_point_at_u_when_unsaturated():
    n = 9
    pose, v, w0 = _poses(n), np.full(n, 0.2), np.full(n, 4.0)
    u = RNG.normal(size=(n, 2)) * 0.1
    vw = cc.near_identity(u, pose[:, 2], M.look_ahead(v, w0))
    assert np.allclose(M.centre_velocity(pose, v, w0, vw), u, atol=1e-15)


def test_near_identity_saturation_keeps_limits_and_the_direction_of_descent():
    n = 400
    pose, v, w0 = _poses(n), np.full(n, 0.2), np.full(n, 4.0)
    u = RNG.normal(size=(n, 2)) * RNG.uniform(0.01, 2, (n, 1))
    vw = cc.near_identity(u, pose[:, 2], M.look_ahead(v, w0), magnitude_limit=0.15, omega_max=1.0)
    assert np.all(np.abs(vw[:, 0]) <= 0.15 + 1e-15) and np.all(np.abs(vw[:, 1]) <= 1.0)
    zdot = M.centre_velocity(pose, v, w0, vw)
    assert np.all(np.einsum("ij,ij->i", zdot, u) >= -1e-15)  # <z', u> >= 0: H's descent survives saturation
    assert np.any(np.abs(vw[:, 1]) == 1.0)  # the clip was exercised


# ---------------------------------------------------------------- the certificates


def _cert_case(n: int, rng=RNG):
    arena = cc.Region.rectangle(-1.6, -1.0, 1.6, 1.0)
    x = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-0.9, 0.9, n)])
    return arena, x, rng.normal(size=(n, 2)) * 0.3


def test_constraint_rows_are_minus_the_barriers_time_derivative():
    """``G u <= h``: each row of ``G u`` is ``-dh/dt`` along ``x + t u`` (central differences)."""
    arena, x, u = _cert_case(6)
    cert = cc.BarrierCertificate(0.17)
    G, _ = certificate_constraints(x, arena, cert)
    i, j = np.triu_indices(6, 1)

    def barriers(y):
        d = y[i] - y[j]
        return np.concatenate([(d ** 2).sum(1) - 0.17 ** 2, (arena.slack(y) - cert.margin).ravel()])

    t = 1e-6
    dhdt = (barriers(x + t * u) - barriers(x - t * u)) / (2 * t)
    assert np.allclose(G @ u.ravel(), -dhdt, rtol=1e-6, atol=1e-9)


def test_offsets_keep_the_robots_apart_by_the_triangle_inequality():
    arena, x, _ = _cert_case(5)
    off = RNG.uniform(0.01, 0.06, 5)
    cert = cc.BarrierCertificate(0.12, gamma=1.0, wall_gain=1.0)
    _, h = certificate_constraints(x, arena, cert, offsets=off)
    i, j = np.triu_indices(5, 1)
    d2 = ((x[i] - x[j]) ** 2).sum(1)
    assert np.allclose(h[:len(i)], (d2 - (0.12 + off[i] + off[j]) ** 2) ** 3)
    assert np.allclose(h[len(i):].reshape(5, -1), (arena.slack(x) - 0.06 - off[:, None]) ** 3)


def test_dropped_pairs_cannot_bind_anywhere_in_the_box():
    """With an input box, a pair is left out only if no input in the box can violate it (checked at the
    box's corners, where a linear function is largest)."""
    n = 30
    arena = cc.Region.rectangle(-1.6, -1.0, 1.6, 1.0)
    x = cc.random_points(arena, n, seed=5, margin=0.1, min_separation=0.05)
    heading = RNG.normal(size=(n, 2))
    heading /= np.linalg.norm(heading, axis=1, keepdims=True)
    box = cc.InputBox(heading, np.full(n, 0.15), np.full(n, 0.18))
    cert = cc.BarrierCertificate(0.22)
    G_all, h_all = certificate_constraints(x, arena, cert)
    G_box, _ = certificate_constraints(x, arena, cert, box)
    pairs = n * (n - 1) // 2
    kept = {tuple(np.flatnonzero(G_box[r].toarray()[0])) for r in range(G_box.shape[0] - 8 * n)}  # pairs, then 4n walls, 4n box rows
    perp = np.column_stack([-heading[:, 1], heading[:, 0]])
    corners = np.array([[a, b] for a in (-1, 1) for b in (-1, 1)])
    dropped = 0
    for r in range(pairs):
        cols = tuple(np.flatnonzero(G_all[r].toarray()[0]))
        if cols in kept:
            continue
        dropped += 1
        a, b = cols[0] // 2, cols[2] // 2
        ua = corners[:, :1] * 0.15 * heading[a] + corners[:, 1:] * 0.18 * perp[a]
        ub = corners[:, :1] * 0.15 * heading[b] + corners[:, 1:] * 0.18 * perp[b]
        row = G_all[r].toarray()[0]
        worst = max(row[2 * a:2 * a + 2] @ p + row[2 * b:2 * b + 2] @ q for p in ua for q in ub)
        assert worst <= h_all[r]
    assert dropped > pairs // 2  # most far pairs go


def test_certify_solves_and_its_solution_meets_every_constraint():
    for seed in range(20):
        arena, x, u = _cert_case(int(RNG.integers(2, 25)), np.random.default_rng(seed))
        cert = cc.BarrierCertificate(0.17, magnitude_limit=0.2)
        out = cc.certify(u, x, arena, cert)
        G, h = certificate_constraints(x, arena, cert)
        assert out.status.ok and out.violation <= FEAS_TOL
        assert np.all(G @ out.u.ravel() <= h + 1e-7 * (1 + np.abs(h)))
        # the filter only changes what it must: where u_hat already satisfies every row, u = u_hat
        uh = scale_to(u, 0.2)
        if np.all(G @ uh.ravel() <= h):
            assert np.allclose(out.u, uh, atol=1e-7)


def test_an_infeasible_qp_is_reported_never_returned_as_solved():
    arena = cc.Region.rectangle(-1.6, -1.0, 1.6, 1.0)
    x = np.array([[0.0, 0.0], [0.0, 0.0]])  # coincident: 0 <= gamma (0 - r^2)^3 < 0 cannot hold
    out = cc.certify(np.zeros((2, 2)), x, arena, cc.BarrierCertificate(0.17))
    assert out.status is cc.CertificateStatus.INFEASIBLE and not out.status.ok


@pytest.mark.parametrize("kwargs, match", [
    ({"radius": -0.1}, "BarrierCertificate.radius must be a finite number >= 0; got -0.1"),
    ({"radius": 0.1, "gamma": float("nan")}, "BarrierCertificate.gamma"),
    ({"radius": 0.1, "scale": 0}, "BarrierCertificate.scale must be a finite number > 0; got 0"),
    ({"radius": 0.1, "magnitude_limit": -1}, "magnitude_limit"),
])
def test_certificate_settings_are_checked(kwargs, match):
    with pytest.raises(ValueError, match=match):
        cc.BarrierCertificate(**kwargs)


def test_certify_rejects_bad_arrays():
    arena = cc.Region.rectangle(0, 0, 1, 1)
    with pytest.raises(ValueError, match="u_hat must have shape"):
        cc.certify([1.0, 2.0], [[0.5, 0.5]], arena, cc.BarrierCertificate(0.1))
    with pytest.raises(ValueError, match="x must be finite"):
        cc.certify([[0.0, 0.0]], [[np.nan, 0.5]], arena, cc.BarrierCertificate(0.1))
    with pytest.raises(ValueError, match="same shape"):
        cc.certify([[0.0, 0.0]], [[0.5, 0.5], [0.2, 0.2]], arena, cc.BarrierCertificate(0.1))


# ---------------------------------------------------------------- the separation claim


def test_closest_robots_and_the_separation_claim():
    c = C.closest_robots(np.array([[[0, 0], [1, 0], [5, 5]], [[0, 0], [0.1, 0], [5, 5]]], dtype=float))
    assert c.distance.tolist() == pytest.approx([1.0, 0.1]) and c.first.tolist() == [0, 0]
    s = cc.scenarios.robotarium(6, seed=2)
    res = cc.simulate(s, cc.BLFController(), duration=1.0)
    assert C.separation(res).ok
    close = dataclasses.replace(res, pose=res.pose.copy())
    close.pose[5, 1, :2] = close.pose[5, 0, :2] + [0.1, 0.0]  # 0.1 < r = 0.12 at sample 5
    r = C.separation(close)
    assert not r.ok and r.sample == 5 and r.value == pytest.approx(1.2)
    close.pose[5, 1, :2] = close.pose[5, 0, :2]  # coincident: broken whatever r
    zero = dataclasses.replace(close, scenario=dataclasses.replace(s, safety_radius=0.0))
    assert not C.separation(zero).ok and C.separation(zero).value == float("inf")


def test_safety_radius_is_checked():
    s = cc.scenarios.paper()
    with pytest.raises(ValueError, match="safety_radius must be finite and >= 0"):
        dataclasses.replace(s, safety_radius=-1.0)
    with pytest.raises(TypeError, match="safety_radius must be a number"):
        dataclasses.replace(s, safety_radius="0.1")


# ---------------------------------------------------------------- the controllers


@pytest.mark.parametrize("n", [6, 20])
def test_filtered_lloyd_keeps_its_claims_on_the_robotarium_arena(n):
    s = cc.scenarios.robotarium(n, seed=1)
    res = cc.simulate(s, cc.RobotariumLloydBC(), duration=20.0)
    assert res.status.ok and res.separation == pytest.approx(0.12)
    for check in (C.separation, C.state_constraint, C.input_bound):
        assert check(res).ok, check(res).detail
    # the robots' bodies stay r/2 inside too (the walls keep the look-ahead points r/2 + l in)
    assert s.region.slack(res.pose[:, :, :2].reshape(-1, 2)).min() >= 0.06 - 1e-9
    outcomes = C.claim_outcomes(res)
    assert {outcomes[f"claim_{c}"] for c in res.claims} == {"PASS"}


def test_unfiltered_lloyd_descends_h_and_respects_the_robots_limits():
    s = cc.scenarios.robotarium(20, seed=1)
    res = cc.simulate(s, cc.RobotariumLloyd(), duration=20.0)
    assert res.engine == "batch" and res.status.ok
    assert C.input_bound(res).ok and C.predecessor_descent(res).ok
    ref = cc.simulate(s, cc.RobotariumLloyd(), duration=20.0, engine="reference")
    assert np.allclose(ref.z, res.z, atol=1e-9)


def test_a_crowded_start_ends_controller_failed_not_with_an_unchecked_input():
    s = cc.scenarios.robotarium(4, seed=0)
    z = s.z0.copy()
    z[1] = z[0] + [0.005, 0.0]  # two look-ahead points 5 mm apart: no input in the box separates them fast enough
    crowded = dataclasses.replace(s, pose0=cc.poses_from_centers(z, s.pose0[:, 2], s.v, s.omega0))
    res = cc.simulate(crowded, cc.RobotariumLloydBC(), duration=1.0)
    assert res.status.code is cc.StatusCode.CONTROLLER_FAILED and not res.ok
    assert "barrier-certificate QP ended infeasible" in res.status.message and res.status.time == 0.0


def test_registered_controllers_and_scenario():
    assert CONTROLLERS["robotarium-lloyd"].agent == CONTROLLERS["robotarium-lloyd-bc"].agent == "diff-drive"
    s = build_scenario("robotarium", seed=2, n=20)
    assert s.n == 20 and s.safety_radius == 0.12
    ctl = CONTROLLERS["robotarium-lloyd-bc"].make(1.0, s, s.dt)
    assert cc.Claim.SEPARATION in ctl.claims and cc.Claim.DISTRIBUTED not in ctl.claims
    assert agent_model(ctl.agent).name == "diff-drive"
    with pytest.raises(ValueError, match="gain must be a finite number > 0"):
        cc.RobotariumLloyd(gain=0.0)
    with pytest.raises(ValueError, match="safety_radius must be a finite number > 0"):
        cc.RobotariumLloydBC(safety_radius=-1.0)


def test_to_frame_names_the_differential_drive_inputs():
    res = cc.simulate(cc.scenarios.robotarium(3, seed=0), cc.RobotariumLloyd(), duration=0.1)
    frame = res.to_frame()
    assert {"v", "omega"} <= set(frame.columns) and "u" not in frame.columns


# ---------------------------------------------------------------- the tracked comparison (benchmarks/robotarium_peer.py)

REPORT = Path(__file__).resolve().parents[1] / "reports" / "robotarium"


@pytest.mark.parametrize(("block", "name"), [("robotarium-solvers", "qp_solvers"), ("robotarium-parity", "parity"),
                                             ("robotarium-runs", "runs")])
def test_the_docs_quote_the_tracked_tables_and_the_tables_are_their_csvs(block, name):
    import pandas as pd

    import robotarium_peer as rp
    from doc_blocks import block as doc_block

    text = (REPORT / f"{name}.md").read_text()
    assert doc_block(block) == text.rstrip("\n")
    table = {"qp_solvers": rp.solver_table, "parity": rp.parity_table, "runs": rp.runs_table}[name]
    assert table(pd.read_csv(REPORT / f"{name}.csv", keep_default_na=False, na_values=[""])) == text


def test_the_tracked_runs_show_what_the_issue_asks():
    """On the Robotarium's arena, N = 6 and 20, 20 starts, 60 s: the filtered controller kept every pair at least
    r apart at every sample and completed; the rows name which runs of the unfiltered one came closer."""
    import pandas as pd

    runs = pd.read_csv(REPORT / "runs.csv")
    bc = runs[runs.controller == "robotarium-lloyd-bc"]
    random = bc[bc.start == "random"]
    assert set(random.N) == {6, 20} and len(random) == 40 and len(bc[bc.start == "clustered"]) == 10
    assert (bc.status == "completed").all() and (bc.samples_below_r == 0).all() and (bc.closest >= 0.12).all()
    assert (bc.min_slack > 0).all() and np.allclose(bc.t_end, 60.0, atol=0.05)
    free = runs[runs.controller == "robotarium-lloyd"]
    assert len(free) == 50 and (free.status == "completed").all()


# ---------------------------------------------------------------- regressions from the attack on issue 25


def _corner_state(n, seed):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-1.4, 1.4, n), rng.uniform(-0.85, 0.85, n)])
    th = rng.uniform(-np.pi, np.pi, n)
    return x, np.column_stack([np.cos(th), np.sin(th)]), rng.normal(size=(n, 2)) * 0.3


@pytest.mark.parametrize("seed", range(6))
def test_certify_is_the_same_at_every_scale(seed):
    """Found: at 1e-5 of the arena an absolute tolerance passed an answer 18 times over its bound as solved; at
    1e3 and above Clarabel stopped on feasible problems. The QP is now solved in normalised units."""
    n = 3 + seed
    x, e, uh = _corner_state(n, seed)
    answers = {}
    for k in (1e-5, 1e-3, 1.0, 1e3, 1e6):
        reg = cc.Region.rectangle(-1.6 * k, -1 * k, 1.6 * k, 1 * k)
        box = cc.InputBox(e, np.full(n, 0.15 * k), np.full(n, 0.05 * k * 3.636))
        out = cc.certify(uh * k, x * k, reg, cc.BarrierCertificate(0.12 * k, scale=k), box, np.full(n, 0.05 * k))
        if out.status is cc.CertificateStatus.INFEASIBLE:
            answers[k] = None
            continue
        assert out.status.ok, (k, out.solver_status)
        G, h = certificate_constraints(x * k, reg, cc.BarrierCertificate(0.12 * k, scale=k), box, np.full(n, 0.05 * k))
        norms = np.sqrt(np.asarray(G.multiply(G).sum(axis=1)).ravel())
        assert np.all((G @ out.u.ravel() - h) / norms <= 1e-9 * k)  # every row, in its own units
        answers[k] = out.u / k
    feasible = [a for a in answers.values() if a is not None]
    assert len(feasible) in (0, len(answers))  # feasibility does not depend on the unit of length
    for a in feasible:
        assert np.allclose(a, feasible[0], rtol=0, atol=1e-9)


def test_a_well_posed_qp_that_stalls_with_equilibration_is_solved_without_it():
    """Found by verify: a 14-row QP that Clarabel with equilibration left at its iteration limit (the run ended
    controller_failed from a start in the safe set); without equilibration it takes 12 iterations."""
    reg = cc.Region.from_vertices([[3.347412, 0.0], [2.8965, 0.089612], [3.235674, -0.209074]])
    pose0 = [[3.236899, -0.1076872, -1.342242e-06], [3.160103, -0.1005114, 0.0]]
    s = cc.Scenario(reg, pose0, [0.004379, 0.000563], [0.199885, 0.693208], 0.875174, density=cc.Uniform(0.5))
    assert cc.RobotariumLloydBC().start_outside(s) is None
    res = cc.simulate(s, cc.RobotariumLloydBC(), dt=0.0103794, duration=0.0103794 * 628)
    assert res.status.ok, res.status


def test_h_descent_is_not_judged_on_rounding_at_a_cvt():
    """Found: at a CVT |grad H| ~ 2e-16 and |z'| ~ 1e-15, and their ratio read as dH/dt = +1 (a false FAIL).
    The lifted law is now held to a descent per step, whose rounding (8e-17 H(0) here) is within H_RTOL."""
    res = cc.simulate(cc.scenarios.robotarium(2, 0), cc.RobotariumLloyd(gain=30.0), duration=20.0)
    r = C.claim_checks(res)[cc.Claim.H_DESCENT]
    assert r.ok and r.claim == "lloyd_descent" and 0 < r.value < C.H_RTOL


def test_separation_is_never_checked_below_the_scenarios_safety_radius():
    """Found: a controller declaring separation 0.01 on a scenario that needs 0.12 passed with robots 0.04 apart."""
    v, om = 0.15, 3.0
    pts = np.array([[-0.07, 0.0], [0.07, 0.0]])
    pose0 = cc.poses_from_centers(pts, np.array([np.pi, 0.0]) - np.pi / 2, np.full(2, v), np.array([om, om]))
    s = cc.Scenario(cc.Region.rectangle(-1.6, -1, 1.6, 1), pose0, v, om, 2 * 0.2 / 0.11, safety_radius=0.12, dt=0.033)
    res = cc.simulate(s, cc.RobotariumLloydBC(safety_radius=0.01), duration=0.5)
    r = C.separation(res)
    assert not r.ok and "below the scenario's safety radius" in r.detail
    from coverage_ctrl.analysis.metrics import claim_metrics

    assert claim_metrics(res)["closest_over_r"] == pytest.approx(0.04 / 0.12)


def test_input_measures_see_a_differential_drives_speed():
    """Found: v = 2 v_max gave input_violation 0 (only omega was read)."""
    from coverage_ctrl.analysis.metrics import input_violation
    from coverage_ctrl.simulation.imperfections import claim_slacks

    class Fast(cc.Controller):
        agent = "diff-drive"

        def inputs(self, obs):
            return np.column_stack([2 * obs.v, np.zeros(len(obs.v))])

    res = cc.simulate(cc.scenarios.robotarium(3, 0), Fast(), duration=0.2)
    worst, seconds = input_violation(res)
    assert worst == pytest.approx(1.0) and seconds > 0
    assert claim_slacks(res)["input"] == pytest.approx(-1.0)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: C.closest_robots(np.zeros((2, 3, 2)), chunk=0), "chunk must be an integer >= 1"),
    (lambda: cc.near_identity([[0.1, 0.0]], [0.0], 0.0), "look_ahead must be one or 1 finite numbers > 0"),
    (lambda: cc.near_identity([[0.1, 0.0]], [0.0], 0.05, magnitude_limit=-1), "magnitude_limit"),
    (lambda: cc.near_identity([[0.1, 0.0, 0.0]], [0.0], 0.05), r"u must have shape \(N, 2\)"),
    (lambda: cc.InputBox(np.array([[1.0, 0.0]]), np.array([-0.1]), np.array([0.1])), "InputBox.v_max"),
    (lambda: cc.InputBox(np.array([[0.0, 0.0]]), np.array([0.1]), np.array([0.1])), "unit vectors"),
    (lambda: cc.certify([[0.0, 0.0]], [[0.0, 0.0]], cc.Region.rectangle(-1, -1, 1, 1), cc.BarrierCertificate(0.1),
                        offsets=[np.nan]), "offsets must be"),
    (lambda: cc.certify([[0.0, 0.0]], [[0.0, 0.0]], cc.Region.rectangle(-1, -1, 1, 1), 0.1), "cert must be"),
    (lambda: cc.scenarios.robotarium(2.5), "n must be an integer from 1 to 40"),
    (lambda: cc.scenarios.robotarium(6, seed=-1), "seed must be an integer >= 0"),
])
def test_bad_arguments_are_named(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


def test_a_scalar_bound_for_two_inputs_of_different_units_is_refused():
    from coverage_ctrl.control.declared import declared_input_limit

    class Scalar(cc.RobotariumLloyd):
        def input_limit(self, scenario):
            return 0.1

    class Pair(cc.RobotariumLloyd):
        def input_limit(self, scenario):
            return np.array([0.1, 2.0])  # one (v_max, omega_max) for every robot

    s = cc.scenarios.robotarium(3, 0)
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        declared_input_limit(Scalar(), s, "diff-drive")
    assert declared_input_limit(Pair(), s, "diff-drive").tolist() == [[0.1, 2.0]] * 3


# ---------------------------------------------------------------- regressions from the second attack on issue 25

_ARENA = cc.Region.rectangle(-1.6, -1, 1.6, 1)
_R, _V, _OM, _WMAX = 0.12, 0.15, 3.0, 2 * 0.2 / 0.11
_L = _V / _OM


def test_the_lifted_laws_h_descent_is_checked_per_step_not_only_at_the_samples():
    # found: at gain dt = 3.3, H rose in 214 of 606 steps while dH/dt at the samples (-1 relative by
    # construction) passed; the look-ahead point moves as commanded, so H is held to a descent per step
    s = cc.scenarios.robotarium(6, 0)
    bad = C.claim_checks(cc.simulate(s, cc.RobotariumLloyd(gain=100.0), dt=0.033, duration=20.0))[cc.Claim.H_DESCENT]
    assert not bad.ok and bad.claim == "lloyd_descent"
    good = C.claim_checks(cc.simulate(s, cc.RobotariumLloyd(), dt=0.033, duration=20.0))[cc.Claim.H_DESCENT]
    assert good.ok
    assert agent_model("diff-drive").steers_centre and not agent_model("unicycle").steers_centre


def test_region_invariance_of_differential_drives_covers_the_robots_themselves():
    # found: a robot 1.4 m outside the arena, its look-ahead point inside, passed a check of the points only
    s = cc.Scenario(_ARENA, [[3.0, 0.0, np.pi / 2]], 0.15, 0.1, _WMAX, dt=0.033)  # l = 1.5 m: z0 = (1.5, 0)
    res = cc.simulate(s, cc.RobotariumLloyd(), duration=1.0)
    r = C.state_constraint(res)
    assert not r.ok and "a robot's" in r.detail
    assert cc.Claim.REGION_INVARIANCE not in cc.RobotariumLloyd.claims  # robots can be l outside: not claimed
    assert C.claim_outcomes(res)["claim_region_invariance"] == "not claimed (broken)"


def test_certify_does_not_call_an_answer_solved_that_breaks_a_row_by_more_than_its_tolerance():
    # found: |u_hat| = 1e15 over a box of 0.15 m/s was "solved" with a row exceeded by 411 m/s
    R = _R + 2 * _L
    x = np.array([[-R / 2, 0.0], [R / 2, 0.0], [0.0, R * np.sqrt(3) / 2], [1.0, 0.5]])
    th = np.array([0.3, 2.0, -1.0, 0.5])
    box = cc.InputBox(np.column_stack([np.cos(th), np.sin(th)]), _V, _L * _WMAX)
    d0 = np.array([[0.11, 0.0635], [-0.11, 0.0635], [0.0, -0.127], [0.3, -0.2]])
    cert = cc.BarrierCertificate(_R)
    G, h = certificate_constraints(x, _ARENA, cert, box, np.full(4, _L))
    Gd = G.toarray()
    for g in (1.0, 1e8, 1e15):
        out = cc.certify(g * d0, x, _ARENA, cert, box, np.full(4, _L))
        excess = float(((Gd @ out.u.ravel() - h) / np.linalg.norm(Gd, axis=1)).max())
        assert not out.status.ok or excess <= FEAS_TOL * _V, (g, excess)


def test_the_safe_set_is_closed_and_coincident_robots_are_outside_it():
    zx = 1.6 - (_R / 2 + _L)  # a look-ahead point exactly on the wall margin: on the boundary, covered
    s = cc.Scenario(_ARENA, [[zx - _L, 0.0, -np.pi / 2]], _V, _OM, _WMAX, safety_radius=_R)
    assert cc.RobotariumLloydBC().start_outside(s) is None
    both = cc.Scenario(_ARENA, [[0, 0, 0], [0, 0, np.pi]], _V, _OM, _WMAX, safety_radius=0.0, dt=0.033)
    assert cc.RobotariumLloydBC().start_outside(both) == "robots 0 and 1 start at the same point"


def test_the_second_attacks_arguments_are_refused_with_their_names():
    sq = cc.Region.rectangle(-1, -1, 1, 1)
    for scale in (1e-100, 1e80):
        with pytest.raises(ValueError, match=r"BarrierCertificate.scale=.* out of float range"):
            cc.BarrierCertificate(0.1, scale=scale)
    with pytest.raises(ValueError, match=r"x must have shape \(N, 2\)"):
        certificate_constraints([0.0, 0.0], sq, cc.BarrierCertificate(0.1))
    with pytest.raises(ValueError, match="offsets must be one or 2 finite distances >= 0"):
        certificate_constraints([[0, 0], [0.5, 0]], sq, cc.BarrierCertificate(0.1), offsets=[-1, -1])
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="u must be finite; row 0 is not"):
            cc.near_identity([[bad, 0.0]], [0.0], 0.05, magnitude_limit=0.1)
    with pytest.raises(ValueError, match="seed must be an integer >= 0; got None"):
        cc.scenarios.robotarium(3, None)


def test_a_gain_that_makes_the_held_step_unstable_breaks_separation_and_is_reported():
    # found: gain dt = 3.3 at the Robotarium's dt; the QP answer chatters on the box corners, each held arc
    # falls short of u dt, and the robots end 0.23 r apart: a FAIL, never a PASS (left as the law's behaviour)
    R = _R + 2 * _L
    # look-ahead points at (-R/2, 0) and (R/2, 0), the robots between them r apart (the model turns pose0's
    # heading by sign(omega0) pi / 2)
    pose0 = [[-R / 2 + _L, 0.0, np.pi / 2], [R / 2 - _L, 0.0, np.pi / 2]]
    dens = cc.GaussianMixture([[0.0, 0.0]], [np.eye(2) * 0.02**2], [1.0], base=1e-3)
    s = cc.Scenario(_ARENA, pose0, _V, [_OM, -_OM], _WMAX, density=dens, safety_radius=_R, dt=0.033)
    assert cc.RobotariumLloydBC().start_outside(s) is None
    for gain, outcome in ((30.0, "PASS"), (100.0, "FAIL")):
        res = cc.simulate(s, cc.RobotariumLloydBC(gain=gain), duration=6.6)
        assert C.claim_outcomes(res)["claim_separation"] == outcome, gain
