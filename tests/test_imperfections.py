"""Each imperfection on its own: ideal runs unchanged bit for bit, then noise, delay, loss, failure, turn rate."""

import numpy as np
import pytest

from coverage_ctrl import (
    BLFController,
    CBFFilter,
    Controller,
    Imperfections,
    LloydIntegrator,
    NaiveClip,
    blf_gradient,
    simulate,
    tessellate,
)
from coverage_ctrl.control.distributed import lossy_gradient
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.simulation.imperfections import imperfection_for, imperfection_levels

FIELDS = ("t", "pose", "z", "centroid", "u", "V", "V_k", "H", "min_slack", "V_dot", "V_tol")


class OpenLoop(Controller):
    """Decoupled from the state: u_k(t) = omega0_k + 0.1 sin(t + k), so a delay only shifts the sequence."""

    name = "open-loop"

    def inputs(self, obs):
        return obs.omega0 + 0.1 * np.sin(obs.t + np.arange(len(obs.z)))


class Recorder(Controller):
    """Records what it is shown, and holds the orbit."""

    name = "recorder"

    def __init__(self):
        self.seen = []

    def inputs(self, obs):
        self.seen.append((np.array(obs.z), np.array(obs.pose[:, 2]), np.array(obs.g)))
        return np.array(obs.omega0)


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True) for k in FIELDS) and a.status == b.status


@pytest.mark.parametrize("controller", [BLFController(), CBFFilter(NaiveClip(1e-4)), LloydIntegrator(1.0)],
                         ids=lambda c: c.name)
def test_zero_imperfection_reproduces_the_ideal_run_bit_for_bit(controller):
    s = scenarios.paper()
    ideal = simulate(s, controller, dt=0.05, duration=5.0)
    for imp in (Imperfections(), Imperfections(seed=7), imperfection_for("noise_z", 0.0, s, 3, 5.0),
                imperfection_for("none", 0.0, s, 1, 5.0)):
        run = simulate(s, controller, dt=0.05, duration=5.0, imperfections=imp)
        assert _same(ideal, run)
        assert run.imperfections == imp and run.u_command is None


@pytest.mark.parametrize("k", [1, 3])
def test_a_delay_of_k_steps_shifts_the_input_sequence_of_a_decoupled_law_by_k(k):
    s = scenarios.paper()
    ideal = simulate(s, OpenLoop(), dt=0.05, duration=2.0)
    late = simulate(s, OpenLoop(), dt=0.05, duration=2.0, imperfections=Imperfections(delay=k))
    assert np.array_equal(late.u_command, ideal.u)  # the commands do not depend on the state
    assert np.array_equal(late.u[k:], ideal.u[:-k])
    assert np.array_equal(late.u[:k], np.broadcast_to(s.omega0, (k, s.n)))  # before the first command: orbit
    assert np.allclose(late.z[: k + 1], s.z0, rtol=0, atol=1e-9)  # so the centres stand still (to rounding)
    assert not np.allclose(late.z[k + 2], s.z0, rtol=0, atol=1e-6)  # and move once the first command arrives


def test_sensor_noise_is_what_the_controller_sees_not_the_true_state():
    s = scenarios.sim6(0)
    sigma_z, sigma_th = 2.0, 0.05
    rec = Recorder()
    res = simulate(s, rec, dt=0.05, duration=10.0, imperfections=Imperfections(noise_z=sigma_z, noise_theta=sigma_th,
                                                                                seed=4))
    assert np.allclose(res.z, s.z0, atol=1e-9)  # u = omega0 is applied: the true centres stand still
    dz = np.stack([z for z, _, _ in rec.seen]) - res.z[:, :, :]
    dth = np.stack([th for _, th, _ in rec.seen]) - res.pose[:, :, 2]
    assert abs(dz.std() / sigma_z - 1) < 0.05 and abs(dz.mean()) < 0.1 * sigma_z
    assert abs(dth.std() / sigma_th - 1) < 0.05
    # the recorded cost is the true one (all of it at the still centres), not the measured
    true_H = float(tessellate(s.z0, s.region).cost.sum())
    assert np.allclose(res.H, true_H, rtol=1e-12)
    # deterministic per seed, different across seeds
    again = Recorder()
    simulate(s, again, dt=0.05, duration=10.0, imperfections=Imperfections(noise_z=sigma_z, noise_theta=sigma_th,
                                                                           seed=4))
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(rec.seen, again.seen, strict=True))
    other = Recorder()
    simulate(s, other, dt=0.05, duration=1.0, imperfections=Imperfections(noise_z=sigma_z, seed=5))
    assert not np.array_equal(other.seen[0][0], rec.seen[0][0])


def test_noisy_centres_near_a_wall_are_reported_inside_and_the_run_survives():
    s = scenarios.paper()
    sigma = 0.5 * s.region.inradius  # huge: many measurements fall outside
    rec = Recorder()
    simulate(s, rec, dt=0.05, duration=1.0, imperfections=Imperfections(noise_z=sigma, seed=0))
    seen = np.concatenate([z for z, _, _ in rec.seen])
    assert np.all(s.region.slack(seen).min(axis=1) >= 1e-3 * s.region.inradius * (1 - 1e-9))


def test_lossy_gradient_uses_the_last_received_message():
    region = scenarios.PAPER_REGION
    z1 = np.array([[100.0, 100.0], [250.0, 150.0], [150.0, 300.0]])
    z2 = z1 + np.array([[10.0, 0.0], [0.0, 10.0], [-5.0, 5.0]])
    g1, g2 = blf_gradient(tessellate(z1, region)), blf_gradient(tessellate(z2, region))
    inbox = np.zeros((3, 3, 2))
    assert np.array_equal(lossy_gradient(g1, np.zeros(len(g1.rows), bool), inbox), g1.total())
    lost = g2.rows != g2.cols  # every neighbour message of step 2 is lost
    got = lossy_gradient(g2, lost, inbox)
    d1, d2 = g1.to_dense(), g2.to_dense()
    expected = np.einsum("iik->ik", d2) + d1.sum(axis=0) - np.einsum("iik->ik", d1)  # own fresh + others stale
    assert np.allclose(got, expected, rtol=1e-12, atol=0)
    assert not np.allclose(got, g2.total())
    with pytest.raises(ValueError, match="lost must have shape"):
        lossy_gradient(g2, np.zeros(2, bool), inbox)


def test_message_loss_changes_only_what_the_blf_assembles_and_at_the_right_rate():
    s = scenarios.sim6(0)
    rec = Recorder()
    res = simulate(s, rec, dt=0.05, duration=5.0, imperfections=Imperfections(message_loss=0.4, seed=2))
    true_g = [blf_gradient(tessellate(z, s.region)).total() for z in res.z]
    stale = np.array([np.any(np.abs(g_seen - g) > 1e-12 * np.abs(g).max(), axis=1)
                      for (_, _, g_seen), g in zip(rec.seen, true_g, strict=True)])
    # the state stands still (u = omega0), so a stale message equals the fresh one once received; every
    # difference comes from never-received messages in the first steps, which become rarer
    assert stale[0].any() and not stale[-1].any()
    # the loss draws are seeded: a BLF run is deterministic and differs from the lossless one
    a = simulate(s, BLFController(), dt=0.05, duration=3.0, imperfections=Imperfections(message_loss=0.4, seed=2))
    b = simulate(s, BLFController(), dt=0.05, duration=3.0, imperfections=Imperfections(message_loss=0.4, seed=2))
    ideal = simulate(s, BLFController(), dt=0.05, duration=3.0)
    assert _same(a, b) and not np.array_equal(a.u, ideal.u)


@pytest.mark.parametrize("mode", ["orbit", "freeze"])
def test_failed_agents_hold_the_orbit_or_freeze_from_the_failure_time(mode):
    s = scenarios.paper()
    imp = Imperfections(failed_agents=(1,), failure_time=1.0, failure_mode=mode)
    res = simulate(s, OpenLoop(), dt=0.05, duration=3.0, imperfections=imp)
    after = res.t >= 1.0 - 1e-12
    before_last = np.flatnonzero(~after)[-1]
    expect = s.omega0[1] if mode == "orbit" else res.u[before_last, 1]
    assert np.all(res.u[after, 1] == expect) and not np.all(res.u_command[after, 1] == expect)
    assert np.array_equal(res.u[:, [0, 2]], res.u_command[:, [0, 2]])  # the others are untouched
    if mode == "orbit":
        assert np.allclose(res.z[after, 1], res.z[np.flatnonzero(after)[0], 1], atol=1e-9)


def test_a_weaker_robot_clips_the_applied_turn_rate_not_the_command():
    s = scenarios.paper()
    res = simulate(s, BLFController(), dt=0.05, duration=5.0, imperfections=Imperfections(turn_rate_scale=0.7))
    assert np.all(np.abs(res.u) <= 0.7 * s.w_max)
    assert np.max(np.abs(res.u_command)) == pytest.approx(0.5)
    assert np.array_equal(res.u, np.clip(res.u_command, -0.35, 0.35))


def test_bad_imperfections_are_rejected_with_the_argument_named():
    for kwargs, match in (({"noise_z": -1.0}, "noise_z"), ({"delay": 1.5}, "delay"), ({"message_loss": 1.0},
                          "message_loss"), ({"turn_rate_scale": 0.0}, "turn_rate_scale"),
                          ({"failure_mode": "explode"}, "failure_mode"), ({"failed_agents": (1, 1)}, "failed_agents")):
        with pytest.raises(ValueError, match=match):
            Imperfections(**kwargs)
    with pytest.raises(ValueError, match="failed_agents must be < 3"):
        simulate(scenarios.paper(), BLFController(), dt=0.05, duration=1.0,
                 imperfections=Imperfections(failed_agents=(3,)))
    with pytest.raises(TypeError, match="imperfections"):
        simulate(scenarios.paper(), BLFController(), dt=0.05, duration=1.0, imperfections={"delay": 1})


def test_sweep_expands_one_imperfection_at_a_time(tmp_path):
    from coverage_ctrl.apps.sweep import load_spec, run_one

    spec = tmp_path / "r.toml"
    spec.write_text('name = "r"\nduration = 1.0\n[grid]\ncontrollers = ["blf-sign"]\nscenarios = ["paper"]\n'
                    'seeds = [0, 1]\n[grid.imperfections]\ndelay = [0, 2]\nnoise_z = [0.01]\n')
    runs = load_spec(spec).runs
    assert [(r["seed"], r["imperfection"], r["level"]) for r in runs] == [
        (0, "none", 0.0), (0, "delay", 2.0), (0, "noise_z", 0.01),
        (1, "none", 0.0), (1, "delay", 2.0), (1, "noise_z", 0.01)]
    rec = run_one(runs[1])
    assert rec["status"] == "completed" and rec["imperfection"] == "delay"
    assert imperfection_levels({"turn_rate": 0.5}) == [("none", 0.0), ("turn_rate", 0.5)]
    for bad in ({"teleport": [0.1]}, {"delay": [0.5]}, {"message_loss": [1.5]},
                # attack finds: out-of-range levels failed mid-sweep (exit 3), booleans ran as 1
                {"delay": [10**12]}, {"noise_z": [1e308]}, {"delay": [True]}, {"failure_freeze": [True]}):
        with pytest.raises(ValueError, match=r"imperfection|delay"):
            imperfection_levels(bad)


def _robustness_module():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import robustness

    return robustness


def test_breaking_levels_are_the_smallest_violating_level_or_ideal_or_none():
    import pandas as pd

    rb = _robustness_module()
    rows = []
    for ctl, ideal_state in (("a", 0.1), ("b", -0.1)):
        rows.append({"controller": ctl, "imperfection": "none", "level": 0.0, "state_slack": ideal_state,
                     "input_slack": 0.0, "descent_slack": 0.5})
        for lv, st in ((0.3, 0.05), (0.6, -0.01), (0.9, -0.2)):
            rows.append({"controller": ctl, "imperfection": "delay", "level": lv, "state_slack": st,
                         "input_slack": 0.0, "descent_slack": 0.5})
    df = pd.DataFrame(rows)
    for claim in ("state", "input", "descent"):
        df[f"{claim}_violated"] = df[f"{claim}_slack"] <= 0 if claim == "state" else df[f"{claim}_slack"] < 0
    brk = rb.breaking_levels(df).set_index(["controller", "claim"])
    assert brk.loc[("a", "state"), "delay"] == 0.6
    assert brk.loc[("b", "state"), "delay"] == 0.0  # broken without imperfection
    assert np.isnan(brk.loc[("a", "input"), "delay"])  # tried at every level, never broken
    assert brk.loc[("a", "state"), "noise_z"] == rb.NOT_RUN  # never tried: not "never broken"
    assert "not run" in rb.breaking_markdown(df.assign(spec="s", scenario="x", seed=0, duration=1.0,
                                                       convergence_time=np.nan))


def test_docs_robustness_table_is_the_one_generated_from_robustness_csv():
    from pathlib import Path

    import pandas as pd

    rb = _robustness_module()
    df = pd.read_csv(Path(__file__).resolve().parents[1] / "reports" / "bench" / "robustness.csv")  # tracked
    assert sorted(set(df.spec)) == ["robustness", "robustness-swarm"]  # the docs quote the full sweeps
    assert "cbf-margin" in set(df.controller)
    table = rb.docs_table()
    assert table is not None and table == rb.breaking_markdown(df)


def test_docs_robustness_study_table_is_generated_from_a_study_that_measures_robustness():
    """The tracked study (``robustness.py --study``) has what a robustness claim needs, or this fails: at least
    ten seeds in every cell, a horizon of at least ten settling times of the ideal blf-sign runs (a run that
    never converges counting as infinitely slow), the paper's laws and the CBF filter at every level of every
    imperfection, the CBF filter with a noise margin beside the plain one under noise; and the docs' table is
    the one written from it."""
    from pathlib import Path

    import pandas as pd

    rb = _robustness_module()
    df = pd.read_csv(Path(__file__).resolve().parents[1] / "reports" / "bench" / "robustness_study.csv")  # tracked
    assert set(df.spec) == {"robustness-study", "robustness-study-margin"}
    cells = df.groupby(["controller", "imperfection", "level"]).seed.nunique()
    assert cells.min() >= 10, cells[cells < 10]
    kinds = df[df.imperfection != "none"].groupby(["controller", "imperfection"])["level"].nunique()
    for ctl in ("blf-sign", "blf-sigmoid", "cbf-predecessor"):
        assert set(kinds[ctl].index) == set(rb.KIND_ORDER) and (kinds[ctl] == 4).all(), kinds[ctl]
    assert set(kinds["cbf-margin"].index) == {"noise_z", "noise_theta"} and (kinds["cbf-margin"] == 4).all()
    assert rb.settling_ratio(df) >= 10
    # every run ran to its horizon or ended by leaving the region (a state violation the table counts), none broke
    assert df.status.isin(["completed", "left_region"]).all(), df.status.value_counts()
    table = rb.docs_table("robustness_study")
    assert table is not None and table == rb.breaking_markdown(df)
    assert "cbf-margin | state | " in table and "not run" in table  # the margin variant: the noise columns only


def test_settling_ratio_counts_a_run_that_never_converges_as_infinitely_slow():
    import pandas as pd

    rb = _robustness_module()
    base = {"controller": "blf-sign", "imperfection": "none", "duration": 300.0}
    df = pd.DataFrame([{**base, "convergence_time": t} for t in (10.0, 20.0, float("nan"))])
    assert rb.settling_ratio(df) == 300.0 / 20.0  # not 300 / 15, the median of the converged runs only
    df = pd.DataFrame([{**base, "convergence_time": t} for t in (10.0, float("nan"), float("nan"))])
    assert rb.settling_ratio(df) == 0.0 and "blf-sign unsettled (1/3 converged)" in rb._settling_text(df)
    assert np.isnan(rb.settling_ratio(df, "naive-clip"))


def test_message_passing_with_loss_reuses_the_last_message_and_loses_its_certificate():
    from coverage_ctrl import Observation
    from coverage_ctrl.control.distributed import message_passing_inputs

    s = scenarios.sim6(0)

    def obs_at(z):
        from coverage_ctrl import poses_from_centers

        pose = poses_from_centers(z, s.pose0[:, 2], s.v, s.omega0)
        return Observation(t=0.0, pose=pose, z=z, v=s.v, omega0=s.omega0, w_max=s.w_max, region=s.region,
                           tess=tessellate(z, s.region))

    R = 2 * s.region.diameter
    o1, o2 = obs_at(s.z0), obs_at(s.z0 + 15.0 * np.sin(np.arange(12.0)).reshape(6, 2))
    memory = np.zeros((6, 6, 2))
    first = message_passing_inputs(o1, BLFController(), R, loss=0.0, memory=memory)
    assert np.allclose(first.g, o1.g, rtol=1e-9, atol=1e-12) and first.certified.all()
    lossless = message_passing_inputs(o2, BLFController(), R)
    everything_lost = message_passing_inputs(o2, BLFController(), R, loss=0.999999, rng=np.random.default_rng(0),
                                             memory=memory)
    # with every neighbour message lost, each g_k is its own fresh block plus the step-1 messages
    d1, d2 = blf_gradient(o1.tess).to_dense(), blf_gradient(o2.tess).to_dense()
    expected = np.einsum("iik->ik", d2) + d1.sum(axis=0) - np.einsum("iik->ik", d1)
    assert np.allclose(everything_lost.g, expected, rtol=1e-9, atol=1e-12)
    assert not np.allclose(everything_lost.g, lossless.g) and not everything_lost.certified.any()
    with pytest.raises(ValueError, match="rng"):
        message_passing_inputs(o2, BLFController(), R, loss=0.5)


class ReusedBuffer(OpenLoop):
    """OpenLoop, writing every command into the same array (as a controller with a work buffer may)."""

    def inputs(self, obs):
        if not hasattr(self, "buf"):
            self.buf = np.zeros(len(obs.z))
        self.buf[:] = super().inputs(obs)
        return self.buf


@pytest.mark.parametrize("imp", [Imperfections(delay=2), Imperfections(failed_agents=(0,), failure_time=0.5,
                                                                        failure_mode="freeze")],
                         ids=["delay", "freeze"])
def test_a_controller_reusing_its_output_array_is_delayed_and_frozen_like_any_other(imp):
    # found by an attack on issue 13: the delay queue and the frozen input held references to the
    # controller's array, so a reused buffer undid the delay and froze the current command
    s = scenarios.paper()
    fresh = simulate(s, OpenLoop(), dt=0.05, duration=2.0, imperfections=imp)
    reused = simulate(s, ReusedBuffer(), dt=0.05, duration=2.0, imperfections=imp)
    assert _same(fresh, reused)


def test_failure_starts_at_the_step_whose_time_is_the_failure_time():
    # 3 * 0.3 = 0.8999999999999999 < 0.9: the failure must not wait for the next step
    s = scenarios.paper()
    res = simulate(s, OpenLoop(), dt=0.3, duration=2.1, record_every=1,
                   imperfections=Imperfections(failed_agents=(0,), failure_time=0.9))
    assert np.all(res.u[3:, 0] == s.omega0[0]) and res.u[2, 0] != s.omega0[0]


def test_imperfection_arguments_are_numbers_of_the_right_kind():
    for kwargs, match in (({"failed_agents": (1.5,)}, "failed_agents"), ({"failed_agents": "12"}, "failed_agents"),
                          ({"failed_agents": (True,)}, "failed_agents"), ({"failed_agents": 3}, "failed_agents"),
                          ({"seed": -1}, "seed"), ({"seed": 1.0}, "seed"), ({"delay": 10**12}, "delay"),
                          ({"delay": True}, "delay"), ({"noise_z": True}, "noise_z"),
                          ({"turn_rate_scale": True}, "turn_rate_scale")):
        with pytest.raises(ValueError, match=match):
            Imperfections(**kwargs)
    assert Imperfections(failed_agents=[np.int64(2)], delay=np.int64(3)).failed_agents == (2,)


def test_the_descent_slack_sees_a_late_rise_that_stays_below_v0():
    """A rise of V over its running minimum, even while V stays below V(0) + V_tol, breaks descent."""
    from dataclasses import replace

    from coverage_ctrl.simulation.imperfections import claim_slacks, violated

    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=20.0)
    assert not violated("descent", claim_slacks(res)["descent"])
    V = np.array(res.V, dtype=float)
    late = len(V) * 3 // 4
    V[late:] += 0.2 * (V[0] - V[late])  # back up by a fifth of the way travelled, still far below V(0)
    assert np.all(V <= V[0] + res.V_tol)  # the old measure, V <= V(0) + V_tol, would pass it
    bumped = replace(res, V=V)
    assert violated("descent", claim_slacks(bumped)["descent"])


def test_the_input_slack_is_the_applied_input():
    from coverage_ctrl.simulation.imperfections import claim_slacks

    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0,
                   imperfections=Imperfections(turn_rate_scale=0.5))
    # the robots could turn at half of w_max only: the applied inputs use at most half of the bound
    assert claim_slacks(res)["input"] == pytest.approx(0.5)
    assert np.max(np.abs(res.u_command) / res.scenario.w_max) == pytest.approx(1.0)


def test_the_cbf_noise_margin_keeps_measured_centres_that_far_inside():
    from coverage_ctrl import CBFFilter, NaiveClip
    from coverage_ctrl.simulation.registry import CBF_NOISE_MARGIN, CONTROLLERS

    s = scenarios.paper()
    ctl = CONTROLLERS["cbf-margin"].make(1.0, s, 0.05)
    assert ctl.name == "cbf-margin" and ctl.margin == pytest.approx(CBF_NOISE_MARGIN * s.region.diameter)
    res = simulate(s, ctl, dt=0.05, duration=60.0)
    plain = simulate(s, CONTROLLERS["cbf-predecessor"].make(1.0, s, 0.05), dt=0.05, duration=60.0)
    # centres that start outside the margin never get closer to a wall than the margin (less rounding)
    start = s.region.slack(s.z0).min()
    assert np.nanmin(res.min_slack) >= min(start, ctl.margin) * (1 - 1e-9)
    assert np.nanmin(plain.min_slack) < ctl.margin  # without it the filter uses the walls
    with pytest.raises(ValueError, match="margin must be a finite length >= 0"):
        CBFFilter(NaiveClip(1.0), margin=-1.0)


def test_claim_slacks_refuses_a_sparse_recording():
    """A claim broken between recorded samples would read as holding (found by an attack: cbf-margin's
    descent rise of 2.1 V(0) vanished at record_every=1200)."""
    from coverage_ctrl.simulation.imperfections import claim_slacks

    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0, record_every=10)
    with pytest.raises(ValueError, match="record_every=1"):
        claim_slacks(res)


def test_an_imperfection_that_never_reached_the_controller_is_no_effect_not_unbroken():
    # referee find: message loss leaves the CBF filter's runs bit-identical to its ideal runs, yet read '-'
    import pandas as pd

    rb = _robustness_module()
    rows = []
    for seed in (0, 1):
        base = {"controller": "c", "scenario": "sim6", "seed": seed, "state_slack": 0.1 + seed,
                "input_slack": 0.0, "descent_slack": 0.5}
        rows.append({**base, "imperfection": "none", "level": 0.0})
        rows += [{**base, "imperfection": "message_loss", "level": lv} for lv in (0.3, 0.9)]
        rows += [{**base, "imperfection": "delay", "level": 2.0, "state_slack": 0.05}]
    df = pd.DataFrame(rows)
    for claim in ("state", "input", "descent"):
        df[f"{claim}_violated"] = df[f"{claim}_slack"] <= 0 if claim == "state" else df[f"{claim}_slack"] < 0
    brk = rb.breaking_levels(df).set_index(["controller", "claim"])
    assert brk.loc[("c", "state"), "message_loss"] == rb.NO_EFFECT
    assert np.isnan(brk.loc[("c", "state"), "delay"])  # it changed the runs, and broke nothing
    md = rb.breaking_markdown(df.assign(spec="s", duration=300.0, convergence_time=30.0))
    assert "no effect" in md and "failure_orbit (0.1" not in md  # no failure column was run: 'not run'
    assert "1, 3, 3, 6 of 6 agents" in rb._failed_agents(df, "failure_freeze", [0.1, 0.34, 0.5, 1.0])


def test_noise_whose_draws_would_overflow_is_refused():
    # found by an attack: noise_z = 1e308 was accepted and the run crashed mid-way with "points must be finite"
    from coverage_ctrl.simulation.imperfections import MAX_NOISE

    for name in ("noise_z", "noise_theta"):
        with pytest.raises(ValueError, match=rf"{name} must be at most 1e\+300 \(a standard deviation whose draws "
                                             rf"stay finite\); got 1e\+308"):
            Imperfections(**{name: 1e308})
        assert getattr(Imperfections(**{name: MAX_NOISE}), name) == MAX_NOISE
