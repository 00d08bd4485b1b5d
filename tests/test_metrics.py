import numpy as np
import pytest

from coverage_ctrl import BLFController, Controller, NaiveClip, Region, UnsaturatedUnicycle, simulate
from coverage_ctrl.analysis import metrics as M
from coverage_ctrl.simulation import scenarios


@pytest.fixture(scope="module")
def blf_run():
    return simulate(scenarios.paper(), BLFController(), dt=0.05, duration=120.0)


def test_blf_run_has_no_violations(blf_run):
    m = M.summary(blf_run)
    assert m["max_u_over_w_max"] == pytest.approx(1.0)
    assert m["state_violation"] == 0 and m["state_violation_time"] == 0
    assert m["input_violation"] == 0 and m["input_violation_time"] == 0
    assert m["min_slack"] == pytest.approx(np.min(blf_run.min_slack))


def test_sign_switching_effort_is_gamma_times_time(blf_run):
    s = blf_run.scenario
    gamma = s.w_max - np.abs(s.omega0)
    dev = np.abs(blf_run.u - s.omega0)
    steps_at_gamma = np.isclose(dev, gamma[None, :]).all(axis=1).sum()
    # |u - w0| = gamma at every step unless <g, e> == 0 exactly
    assert steps_at_gamma >= len(blf_run.t) - 2
    assert M.control_effort(blf_run) == pytest.approx(gamma.sum() * blf_run.t[-1], rel=1e-3)


def test_convergence_time_is_a_settling_time(blf_run):
    tc = M.convergence_time(blf_run, eps=0.2)  # measured: settles at 81 s; 2% needs ~230 s
    err = np.linalg.norm(blf_run.z - blf_run.centroid, axis=2).max(axis=1) / blf_run.scenario.region.diameter
    assert np.isfinite(tc)
    assert np.all(err[blf_run.t >= tc] <= 0.2) and err[blf_run.t < tc][-1] > 0.2
    assert np.isnan(M.convergence_time(blf_run, eps=1e-9))


def test_orbiting_costs_no_effort_and_never_switches():
    class Orbit(Controller):
        def inputs(self, obs):
            return obs.omega0.copy()

    res = simulate(scenarios.paper(), Orbit(), dt=0.1, duration=10.0)
    assert M.control_effort(res) == 0.0 and M.switching_rate(res) == 0.0


def test_unsaturated_input_violation_is_measured():
    res = simulate(scenarios.paper(), UnsaturatedUnicycle(0.003), dt=0.05, duration=30.0)
    worst, when = M.input_violation(res)
    assert worst == pytest.approx(np.nanmax(np.abs(res.u) - res.scenario.w_max), rel=1e-12) and worst > 0
    assert when > 0 and when <= res.t[-1] + res.dt


def test_leaving_the_region_is_a_signed_state_violation():
    res = simulate(scenarios.paper(), NaiveClip(0.01), dt=0.05, duration=60.0)
    worst, when = M.state_violation(res)
    assert res.status.code == "left_region"
    assert worst == pytest.approx(-res.min_slack[-1]) and worst > 0
    assert when == pytest.approx(res.dt)


def test_switching_rate_counts_sign_changes(blf_run):
    dev = blf_run.u - blf_run.scenario.omega0
    changes = np.sum(np.sign(dev[1:]) * np.sign(dev[:-1]) < 0)
    assert M.switching_rate(blf_run) == pytest.approx(changes / (3 * blf_run.t[-1]))


def test_best_known_cost_is_a_lower_reference():
    sq = Region.rectangle(0, 0, 2, 1)
    best = M.best_known_cost(sq, 2, restarts=3)
    # two agents in a 2x1 rectangle: the optimum is two unit squares, H = 2 * 1/6
    assert best == pytest.approx(1 / 3, rel=1e-6)
