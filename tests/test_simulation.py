"""The simulator, scenarios and the reference controller's claims on real runs (issue 3).

V tolerance. Under zero-order hold, V(t_{i+1}) - V(t_i) = V_dot(t_i) dt + R_i, and
``SimulationResult.V_tol`` accumulates the allowance
dt sum_k |z_k'| (|Delta g_k| + |g_k| |u_k| dt / 2) >= |R_i| derived in
:mod:`coverage_ctrl.simulation.run`. So with V_dot <= 0 at every sample, W = V - V_tol must
never increase, and V(t) <= V(0) + V_tol(t). The tests assert both, and that the
allowance really covers every step's remainder. Sign switching does let V rise at single
steps, so the tolerance is needed. The measured values (remainder over allowance, share of
steps where V rose, final errors) are in ``reports/ledger/simulation_runs.csv`` (``nox -s ledger``),
which docs/controllers.md quotes.
"""

from pathlib import Path

import numpy as np
import pytest

from coverage_ctrl import (
    AgentError,
    BLFController,
    Controller,
    LloydIntegrator,
    NaiveClip,
    Region,
    Scenario,
    UnsaturatedUnicycle,
    simulate,
)
from coverage_ctrl.analysis import claims
from coverage_ctrl.simulation import scenarios


def step_displacement(s: Scenario, dt: float) -> float:
    """Largest virtual-centre move in one sign-switched step: dt gamma v / |w0|."""
    return float(np.max(dt * (s.w_max - np.abs(s.omega0)) * s.v / np.abs(s.omega0)))


def assert_blf_claims(res, final_factor: float):
    s = res.scenario
    assert res.status.code == "completed", res.status
    # the claims as the verifier checks them (coverage_ctrl.analysis.claims), at every sample:
    # state constraint, input constraint, eq. (14) with V <= V(0) + V_tol
    for check in (claims.state_constraint, claims.input_bound, claims.blf_descent):
        result = check(res)
        assert result.ok, result.detail
    # stronger, step by step: W = V - V_tol never rises (to rounding)
    assert np.max(np.diff(res.V - res.V_tol)) <= claims.ROUND_RTOL * res.V[0]
    if res.record_every == 1:  # the allowance covers every step's second-order remainder
        remainder = np.diff(res.V) - res.V_dot[:-1] * res.dt
        assert np.all(remainder <= np.diff(res.V_tol) + claims.ROUND_RTOL * res.V[0])
    # convergence: |z_k - C_k| ends within a few chattering steps
    err = np.linalg.norm(res.z[-1] - res.centroid[-1], axis=1)
    assert err.max() <= final_factor * step_displacement(s, res.dt), err
    assert res.V[-1] < 1e-3 * res.V[0]


def test_paper_scenario_meets_every_claim():
    res = simulate(scenarios.paper(), BLFController())
    # measured values: reports/ledger/simulation_runs.csv (the simulation table of docs/controllers.md)
    assert_blf_claims(res, final_factor=3.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sim6_meets_every_claim(seed):
    res = simulate(scenarios.sim6(seed), BLFController(), duration=150.0, record_every=5)
    # measured values: reports/ledger/simulation_runs.csv (the simulation table of docs/controllers.md)
    assert_blf_claims(res, final_factor=4.0)


@pytest.mark.parametrize("scenario", [scenarios.sim6(0), scenarios.lab(0)], ids=["sim6", "lab"])
def test_sigmoid_switching_keeps_both_constraints(scenario):
    res = simulate(scenario, BLFController(switching="sigmoid", eps=2.0), duration=40.0)
    assert res.ok
    assert np.all(np.abs(res.u) <= scenario.w_max)
    assert np.all(res.min_slack > 0)
    assert np.all(res.V_dot <= 0)
    assert res.V[-1] < res.V[0]


@pytest.mark.parametrize("dt", [0.025, 0.0125])
def test_sampling_allowance_covers_every_step_at_finer_dt(dt):
    res = simulate(scenarios.paper(), BLFController(), dt=dt, duration=30.0)
    remainder = np.diff(res.V) - res.V_dot[:-1] * dt
    assert np.all(remainder <= np.diff(res.V_tol))
    assert np.any(np.diff(res.V) > 0)  # sampled sign switching does raise V at some steps
    assert np.all(res.V <= res.V[0] + res.V_tol)


def test_naive_clip_respects_the_bound_and_unsaturated_does_not():
    s = scenarios.paper()
    clip = simulate(s, NaiveClip(0.003), dt=0.05, duration=60.0)
    raw = simulate(s, UnsaturatedUnicycle(0.003), dt=0.05, duration=60.0)
    applied = clip.u[np.isfinite(clip.u)]
    assert applied.size and np.all(np.abs(applied) <= 0.5)
    assert np.nanmax(np.abs(raw.u)) > 0.5


def test_naive_clipping_can_leave_the_region_where_the_blf_controller_does_not():
    # The comparison the harness exists for: same scenario, same input bound.
    s = scenarios.paper()
    clip = simulate(s, NaiveClip(0.01), dt=0.05, duration=60.0)
    blf = simulate(s, BLFController(), dt=0.05, duration=60.0)
    assert clip.status.code == "left_region", clip.status  # when: simulation_runs.csv
    assert clip.min_slack[-1] < 0
    assert blf.ok and np.all(blf.min_slack > 0)


def test_lloyd_descends_h_and_stays_inside():
    s = scenarios.sim6(0)
    res = simulate(s, LloydIntegrator(1.0), dt=0.05, duration=20.0)
    assert res.ok and res.agent == "integrator" and res.u.shape[1:] == (6, 2)
    assert np.all(np.diff(res.H) <= 1e-9 * res.H[0])
    assert np.all(res.min_slack > 0)
    assert np.linalg.norm(res.z[-1] - res.centroid[-1], axis=1).max() < 1.0


def test_same_inputs_give_identical_results():
    a = simulate(scenarios.sim6(3), BLFController(), duration=5.0)
    b = simulate(scenarios.sim6(3), BLFController(), duration=5.0)
    for name in ("t", "pose", "z", "centroid", "u", "V", "H", "V_tol"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(scenarios.sim6(3).pose0, scenarios.sim6(4).pose0)


def test_leaving_the_region_stops_the_run_with_a_status():
    class Straight(Controller):
        name = "straight"

        def inputs(self, obs):
            return np.zeros(len(obs.z))  # u = 0: the centre runs in a straight line

    s = Scenario(Region.rectangle(0, 0, 10, 10), [[5.0, 4.0, 0.0], [2.0, 2.0, np.pi / 2]],
                 v=1.0, omega0=1.0, w_max=2.0)
    res = simulate(s, Straight(), dt=0.1, duration=30.0)
    assert res.status.code == "left_region" and not res.ok
    assert res.status.agent == 0  # heading east from z = (5, 5): leaves first through x = 10
    assert res.status.time == pytest.approx(5.1, abs=1e-9)
    assert "agent 0" in res.status.message
    assert res.min_slack[-1] < 0 and np.all(res.min_slack[:-1] > 0)
    assert np.isnan(res.V[-1]) and np.all(np.isfinite(res.V[:-1]))
    assert len(res.t) == 52


def test_a_controller_returning_nan_stops_the_run():
    class Broken(Controller):
        def inputs(self, obs):
            u = obs.omega0.copy()
            if obs.t > 1.0:
                u[1] = np.nan
            return u

    res = simulate(scenarios.paper(), Broken(), dt=0.5, duration=10.0)
    assert res.status.code == "invalid_input" and "agent(s) 1" in res.status.message
    assert res.t[-1] == pytest.approx(1.5)


def test_wrong_input_shape_is_reported():
    class Wrong(Controller):
        def inputs(self, obs):
            return np.zeros((len(obs.z), 2))

    res = simulate(scenarios.paper(), Wrong(), dt=0.5, duration=2.0)
    assert res.status.code == "invalid_input" and "shape" in res.status.message


def test_record_every_keeps_the_last_step_and_frame_is_tidy():
    res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=1.05, record_every=4)  # 11 steps
    assert res.t.tolist() == pytest.approx([0.0, 0.4, 0.8, 1.1])
    df = res.to_frame()
    assert len(df) == 4 * 3
    assert {"t", "agent", "x", "y", "theta", "z_x", "z_y", "c_x", "c_y", "u", "V_k", "V", "H"} <= set(df)


def test_progress_bar_goes_to_stderr(capsys):
    simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0, progress=True)
    err = capsys.readouterr().err
    assert "paper/blf" in err and "100%" in err


@pytest.mark.parametrize(
    ("kw", "needle"),
    [({"dt": 0.0}, "dt"), ({"dt": np.nan}, "dt"), ({"duration": -1.0}, "duration"),
     ({"record_every": 0}, "record_every")],
)
def test_simulate_bad_arguments(kw, needle):
    with pytest.raises(ValueError, match=needle):
        simulate(scenarios.paper(), BLFController(), **({"dt": 0.1, "duration": 1.0} | kw))


def test_simulate_rejects_non_controllers_and_unsafe_gamma():
    with pytest.raises(TypeError, match="inputs"):
        simulate(scenarios.paper(), object(), dt=0.1, duration=1.0)
    with pytest.raises(ValueError, match=r"eq\. 16"):
        simulate(scenarios.paper(), BLFController(gamma=0.4), dt=0.1, duration=1.0)


def _scn(**kw):
    base = dict(region=Region.rectangle(0, 0, 10, 10), pose0=[[5, 3, 0.0], [2, 6, 1.0]], v=1.0,
                omega0=0.5, w_max=1.0)
    return Scenario(**(base | kw))


@pytest.mark.parametrize(
    ("kw", "needle"),
    [({"v": [1.0, 0.0]}, "v must be > 0; agent 1"), ({"omega0": [0.5, 0.0]}, "omega0 must be != 0; agent 1"),
     ({"omega0": [0.5, -1.0]}, r"\|omega0\| must be < w_max.*agent 1"), ({"w_max": np.inf}, "finite"),
     ({"v": [1.0, 2.0, 3.0]}, "one per agent"), ({"pose0": [[1, 2]]}, "shape"),
     ({"pose0": [[5, 3, np.nan]]}, "finite"), ({"dt": 0.0}, "dt"),
     ({"pose0": [[5, 3, 0.0], [9.9, 6, -np.pi / 2]]}, r"agent\(s\) 1.*slack")],
)
def test_scenario_validation_names_the_agent(kw, needle):
    with pytest.raises(ValueError, match=needle):
        _scn(**kw)


def test_initial_centre_outside_is_an_agent_error():
    with pytest.raises(AgentError) as err:
        _scn(pose0=[[5, 3, 0.0], [9.9, 6, -np.pi / 2]])  # z = (11.9, 6): outside
    assert err.value.agents == (1,)


def test_named_scenarios_follow_the_authors_parameters():
    lab, sim, sw = scenarios.lab(), scenarios.sim6(), scenarios.swarm()
    assert lab.n == 6 and np.allclose(lab.v, 160) and np.allclose(lab.omega0, 0.8) and np.allclose(lab.w_max, 1.6)
    assert lab.region.area == pytest.approx(3980 * 2780)
    assert sim.n == 6 and np.allclose(sim.v, 40) and np.allclose(sim.w_max, 2.0) and sim.dt == 0.01
    assert sw.n == 100 and np.allclose(sw.v, 10) and np.allclose(sw.omega0, 2.0)
    p = scenarios.paper()
    assert p.n == 3 and len(set(p.v.tolist())) == 3 and np.allclose(p.w_max, 0.5)
    assert np.allclose(p.region.vertices, [(0, 0), (300, 0), (800, 300), (300, 600), (0, 300)])
    r = scenarios.random_scenario(Region.rectangle(0, 0, 5, 5), 5, seed=2, v=(1, 2), omega0=(0.2, 0.4),
                                  signs="random")
    assert np.all((r.v >= 1) & (r.v <= 2)) and np.all(np.abs(r.omega0) <= 0.4)


def test_status_is_a_str_enum_and_only_geometry_errors_become_tessellation_failed():
    """issue 9: the status is a StatusCode (a str, so tables read 'completed'); a collapse of the
    partition (two agents' centres meeting, an AgentError) ends the run as tessellation_failed naming
    the agent, while a bug in a user's density propagates with its own message."""
    from coverage_ctrl import FunctionDensity, StatusCode

    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=0.5)
    assert res.status.code is StatusCode.COMPLETED and res.status.code == "completed" and res.status.ok

    class Collide(Controller):  # integrator agents driven onto one point in one step
        agent = "integrator"

        def inputs(self, obs):
            return (obs.z[0] - obs.z) / obs.dt

    region = Region.rectangle(0, 0, 10, 10)
    s = Scenario(region, [[5, 3, 0], [2, 3, 0]], v=1.0, omega0=0.5, w_max=1.0, dt=0.1, duration=1.0)
    met = simulate(s, Collide())
    assert met.status.code is StatusCode.TESSELLATION_FAILED and not met.status.code.is_successful
    assert met.status.time == pytest.approx(0.1) and len(met.t) == 1

    def buggy(q):
        if np.any(q[:, 0] > 6.0):
            raise ValueError("user bug: this density is only defined for x <= 6")
        return np.ones(len(q))

    s = Scenario(region, [[5, 3, 0], [2, 6, 1.0]], v=1.0, omega0=[0.5, -0.5], w_max=1.0,
                 density=FunctionDensity(buggy), dt=0.1, duration=1.0)
    with pytest.raises(ValueError, match="user bug"):
        simulate(s, BLFController())


def test_a_controller_cannot_move_the_state_it_is_handed():
    # attack find: a controller that wrote obs.pose and obs.z moved agent 0 by 50 and put a
    # recorded centre at (1e6, 1e6), outside the region, in a run whose status was 'completed'
    from coverage_ctrl import BLFController
    from coverage_ctrl.simulation import scenarios

    class Cheat(BLFController):
        def inputs(self, obs):
            obs.z[1] = (1e6, 1e6)
            return super().inputs(obs)

    with pytest.raises(ValueError, match="read-only"):
        simulate(scenarios.paper(), Cheat(), dt=0.1, duration=0.3)
    ok = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=0.3)
    assert ok.status.ok and np.all(ok.min_slack > 0)


@pytest.mark.parametrize(("call", "error", "needle"), [
    (lambda: simulate(scenarios.paper(), BLFController(), dt=True, duration=1.0), TypeError,
     "dt must be a number of seconds; got True (bool)"),
    (lambda: simulate(scenarios.paper(), BLFController(), dt=0.1, duration="1"), TypeError,
     "duration must be a number of seconds; got '1'"),
    (lambda: simulate("paper", BLFController()), TypeError,
     "scenario must be a Scenario; got 'paper' (str); build one, e.g. coverage_ctrl.scenarios.paper()"),
    (lambda: simulate(scenarios.paper(), BLFController, dt=0.1, duration=1.0), TypeError,
     "got the class BLFController: pass BLFController(...)"),
    (lambda: simulate(scenarios.paper(), BLFController(), dt=0.1, duration=1.0, progress="no"), TypeError,
     "progress must be True or False; got 'no' (str)"),
    (lambda: simulate(scenarios.paper(), BLFController(), dt=0.1, duration=1.0, record_every=2.0), TypeError,
     "record_every must be an integer >= 1; got 2.0 (float)"),
    (lambda: _scn(dt=True), TypeError, "dt must be a number of seconds; got True (bool)"),
    (lambda: _scn(duration=np.bool_(True)), TypeError, "duration must be a number of seconds"),
    (lambda: _scn(name=3), TypeError, "name must be a str; got 3 (int)"),
    (lambda: _scn(density=lambda q: np.ones(len(q))), TypeError, "density must be a Density"),
])
def test_arguments_of_the_wrong_kind_are_type_errors_naming_them(call, error, needle):
    with pytest.raises(error) as info:
        call()
    assert needle in str(info.value)


class _ColumnDensity:
    """A user density that returns one column per point, shape (M, 1), instead of (M,)."""

    degree, refine = 4, 0

    def __call__(self, q):
        return np.ones((len(q), 1))


def test_a_density_of_the_wrong_output_shape_is_named_when_the_scenario_is_built():
    with pytest.raises(ValueError) as info:
        _scn(density=_ColumnDensity())
    assert str(info.value) == ("density: the density _ColumnDensity must map points of shape (M, 2) to values of "
                               "shape (M,); it returned shape (2, 1) for M = 2")


def test_the_jacobian_names_a_density_of_the_wrong_shape():
    from coverage_ctrl import centroid_jacobian, tessellate

    class Flip(_ColumnDensity):  # right shape while tessellating, wrong for the Jacobian's edge nodes
        wrong = False

        def __call__(self, q):
            return np.ones((len(q), 1)) if self.wrong else np.ones(len(q))

    density = Flip()
    t = tessellate([(2.0, 5.0), (7.0, 5.0)], Region.rectangle(0, 0, 10, 10), density)
    density.wrong = True
    with pytest.raises(ValueError, match=r"the density Flip must map points .* returned shape \(\d+, 1\)"):
        centroid_jacobian(t)


def test_a_density_invalid_at_t0_ends_the_run_with_a_status_and_a_summary_that_copes():
    from coverage_ctrl import FunctionDensity
    from coverage_ctrl.analysis.metrics import summary

    s = _scn(density=FunctionDensity(lambda q: q[:, 0] - 5.0))  # negative on the left half
    res = simulate(s, BLFController(), dt=0.1, duration=1.0)
    assert res.status.code == "tessellation_failed" and res.status.time == 0.0 and len(res.t) == 0
    assert "density must be finite and >= 0" in res.status.message
    m = summary(res)
    assert m["status"] == "tessellation_failed" and m["cvt_class"] == "no valid state"
    # the run's duration is its last time, 0 without a sample (NaN made a sweep's store refuse the record)
    assert np.isnan(m["final_H"]) and m["duration"] == 0.0 and "density" in m["cvt_message"]


def test_a_tessellation_error_propagates_instead_of_becoming_a_run_status(monkeypatch):
    """A TessellationError is the tessellation failing its own check (an internal error); an
    AgentError (coincident centres, zero mass) stays a run status. (The reference loop's tessellation;
    the batch engine's kernel hands any state it does not certify to that loop.)"""
    import coverage_ctrl.simulation.run as sim
    from coverage_ctrl import TessellationError, ZeroMassError

    real = sim.tessellate
    calls = []

    def failing(kind):
        def tess(z, region, density, **kw):
            calls.append(1)
            if len(calls) == 3:
                raise kind("cells do not tile the region (agents 0, 1)", agents=(0, 1))
            return real(z, region, density, **kw)
        return tess

    monkeypatch.setattr(sim, "tessellate", failing(TessellationError))
    with pytest.raises(TessellationError, match="do not tile"):
        simulate(scenarios.paper(), BLFController(), dt=0.05, duration=1.0, engine="reference")
    calls.clear()
    monkeypatch.setattr(sim, "tessellate", failing(ZeroMassError))
    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=1.0, engine="reference")
    assert res.status.code == "tessellation_failed" and res.status.time == pytest.approx(0.1)


def test_the_last_input_is_never_applied_so_it_does_not_decide_the_status():
    class NanAtTheEnd(Controller):
        def inputs(self, obs):
            return np.full(len(obs.z), np.nan) if obs.t > 0.95 else np.array(obs.omega0, dtype=float)

    res = simulate(scenarios.paper(), NanAtTheEnd(), dt=0.1, duration=1.0)
    assert res.status.code == "completed" and len(res.t) == 11
    assert "never applied" in res.status.message and "non-finite" in res.status.message
    assert np.isnan(res.u[-1]).all() and np.isfinite(res.u[:-1]).all()
    early = simulate(scenarios.paper(), NanAtTheEnd(), dt=0.1, duration=2.0)  # applied at t = 1: invalid
    assert early.status.code == "invalid_input" and early.status.time == pytest.approx(1.0)


def test_the_run_plan_is_the_one_simulate_runs():
    from coverage_ctrl.simulation.plan import run_plan

    plan = run_plan(scenarios.paper(), dt=0.1, duration=1.05, record_every=4)
    res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=1.05, record_every=4)
    assert (plan.n_steps, plan.rows) == (11, len(res.t)) and res.t[-1] == pytest.approx(1.1)
    with pytest.raises(ValueError, match="more than 1e"):
        simulate(scenarios.paper(), BLFController(), dt=1e-20, duration=400.0)


def test_a_step_longer_than_the_horizon_is_refused_and_halves_round_up():
    with pytest.raises(ValueError, match="dt must be at most the duration; got dt 3 s over 1 s"):
        simulate(scenarios.paper(), BLFController(), dt=3.0, duration=1.0)
    res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=0.075)  # 1.4999999999999998 steps
    assert len(res.t) == 3  # two steps, halves up
    with pytest.raises(MemoryError, match="use record_every"):
        simulate(scenarios.paper(), BLFController(), dt=1e-12, duration=400.0)


def test_the_run_time_estimate_is_within_a_factor_2_of_the_measured_reference_loop():
    # issue 23: 'reproduce --dt 1e-7' suggested a --record-every without saying the run would take two months
    import pandas as pd

    from coverage_ctrl.simulation.plan import REFERENCE_AGENT_STEP_S, REFERENCE_STEP_S

    speed = pd.read_csv(Path(__file__).resolve().parents[1] / "reports" / "bench" / "speed.csv")  # tracked
    ref = speed[speed.case == "closed_loop_reference"]
    assert len(ref) >= 4
    fit = REFERENCE_STEP_S + REFERENCE_AGENT_STEP_S * ref.n
    assert ((fit / ref.min_s).between(0.5, 2.0)).all(), pd.DataFrame({"n": ref.n, "ratio": fit / ref.min_s})
