"""Densities that move (issue 26): the scenario carries them, everything that tessellates evaluates them at the
current time, TVD-C and TVD-D1, and the tracking claim (caught: TVD-C without its dC/dt term)."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from coverage_ctrl import (
    BLFController,
    LloydIntegrator,
    MovingFunctionDensity,
    MovingGaussianMixture,
    Region,
    Scenario,
    TVDCentralised,
    TVDDistributed,
    Uniform,
    centroid_rate,
    density_at,
    scenarios,
    simulate,
    tessellate,
)
from coverage_ctrl.analysis.claims import claim_checks, tracking, tracking_fit
from coverage_ctrl.control.declared import Claim
from coverage_ctrl.simulation.registry import CONTROLLERS, SCENARIOS, build_controller
from coverage_ctrl.verification.mutants import WithoutFeedForward

MOVING = [scenarios.moving_gaussian, scenarios.circling_gaussian, scenarios.splitting_mixture]


def _digest(res) -> str:
    h = hashlib.sha256()
    for name in ("t", "pose", "z", "centroid", "u", "V", "V_k", "H", "min_slack", "V_dot", "V_tol"):
        h.update(np.ascontiguousarray(getattr(res, name), dtype=float).tobytes())
    return h.hexdigest()[:16]


#: Digests of static-density runs computed on 056b079, the commit before moving densities existed (39a6bd3 gave
#: the same for the first three; 056b079 changed the certificate's normalisation, and robotarium-bc's digest).
#: gmm-lloyd's moved (309fc1d22ad9caba before) when a mixture's inverse covariance became the adjugate over an
#: error-free determinant (an attack found np.linalg.inv losing cond eps): the run is within 1.5e-11 of 1.3e4.
STATIC_DIGESTS = {
    "paper-blf": "a6e17d83ec56e2b6",
    "paper-blf-reference": "84f32ea65dba1a61",
    "gmm-lloyd": "d5e1de1b5eacfdcd",
    "robotarium-bc": "1657361fe4340d8a",
}
#: The same runs since issue 27 on the default path: the adaptive mixture's run is the batch engine's, and a run
#: that falls back to the reference loop takes its cells from the public tessellation (the clip kernel; rounding-level
#: differences). The batch run of a uniform density is bit for bit what it was. The mixture's moments come from edge
#: integrals (``_gauss_closed``) since; that run is within 1e-16 D and 8.3e-16 H of the reference loop's. It moved
#: again (8098803ced043f60 before) when the edge integrals took fewer rule points (d7eabd8, acf1076): now within
#: 1.3e-16 D and 6.9e-16 H of the reference loop's.
CLIP_DIGESTS = {
    "paper-blf": "a6e17d83ec56e2b6",
    "gmm-lloyd": "f57b201cf2f4599f",
    "robotarium-bc": "ff87e9b6b7f2ddfd",
}


def _static_runs(engine: str) -> dict:
    bot = scenarios.robotarium(6, 1)
    runs = {
        "paper-blf": lambda: simulate(scenarios.paper(), BLFController(), dt=0.05, duration=3.0),  # the engine's
        "paper-blf-reference": lambda: simulate(scenarios.paper(), BLFController(), dt=0.05, duration=3.0,
                                                engine="reference"),
        "gmm-lloyd": lambda: simulate(SCENARIOS["pentagon-gmm"].build(0, 6), LloydIntegrator(1.0), dt=0.05,
                                      duration=2.0, engine=engine),
        "robotarium-bc": lambda: simulate(bot, CONTROLLERS["robotarium-lloyd-bc"].make(1.0, bot, 0.033),
                                          duration=1.0, engine=engine),
    }
    return runs if engine == "reference" else {k: f for k, f in runs.items() if k != "paper-blf-reference"}


def test_static_densities_give_byte_identical_runs_to_those_before_moving_densities():
    # engine="reference" is the reference loop on the reference partition, what every run was before issue 27:
    # bit for bit the runs of 056b079 (the moving densities changed nothing for static ones)
    assert {k: _digest(f()) for k, f in _static_runs("reference").items()} == STATIC_DIGESTS
    assert {k: _digest(f()) for k, f in _static_runs("auto").items()} == CLIP_DIGESTS


def test_a_static_density_has_zero_rates_and_is_its_own_snapshot():
    sq = Region.rectangle(0, 0, 1, 1)
    t = tessellate([(0.3, 0.3), (0.7, 0.6)], sq)
    u = Uniform()
    assert density_at(u, 5.0) is u
    r = centroid_rate(t, u, 5.0)
    assert not r.centroid_rate.any() and not r.mass_rate.any()


def test_everything_that_tessellates_sees_the_density_at_the_current_time():
    s = scenarios.moving_gaussian()
    res = simulate(s, LloydIntegrator(1.0), duration=1.0, record_every=10)
    for k in (0, len(res.t) - 1):
        t = tessellate(res.z[k], s.region, s.density.at(float(res.t[k])))
        np.testing.assert_allclose(res.centroid[k], t.centroid, rtol=0, atol=1e-9 * s.region.diameter)
    frozen = tessellate(res.z[-1], s.region, s.density.at(0.0))  # the density at t = 0 would give other cells
    assert np.abs(frozen.centroid - res.centroid[-1]).max() > 1.0


def test_a_moving_density_is_named_where_a_static_one_is_needed():
    g = scenarios.moving_gaussian().density
    with pytest.raises(TypeError, match=r"time-varying MovingGaussianMixture: tessellate with its snapshot"):
        tessellate([(300.0, 300.0)], scenarios.PAPER_REGION, g)
    t = tessellate([(300.0, 300.0), (500.0, 300.0)], scenarios.PAPER_REGION, g.at(1.0))
    with pytest.raises(ValueError, match=r"tess was not made with density.at\(2.0\)"):
        centroid_rate(t, g, 2.0)


def test_moving_mixtures_check_their_arguments():
    kw = dict(means=[[0.0, 0.0]], covs=[np.eye(2)], weights=[1.0])
    with pytest.raises(ValueError, match=r"velocities must have shape \(1, 2\) \(one per component\); got \(2,\)"):
        MovingGaussianMixture(**kw, velocities=[1.0, 0.0])
    with pytest.raises(ValueError, match="growth"):
        MovingGaussianMixture(**kw, growth=[np.nan])
    with pytest.raises(ValueError, match=r"t=2.0 s is outside the density's life"):
        MovingGaussianMixture(**kw, growth=[-0.5]).at(2.0)
    with pytest.raises(ValueError, match="t must be a finite number of seconds"):
        MovingGaussianMixture(**kw).at(float("nan"))


def test_a_scenario_checks_a_moving_densitys_rate_shape():
    class BadRate:
        def at(self, t):
            return Uniform()

        def rate_values(self, q, t):
            return np.zeros((len(q), 1))

    with pytest.raises(ValueError, match=r"density.rate_values must map points of shape \(M, 2\) to values of shape"):
        Scenario(Region.rectangle(0, 0, 10, 10), [[5, 3, 0]], v=1.0, omega0=0.5, w_max=1.0, density=BadRate())


def test_moving_mixtures_run_in_the_batch_engine_and_other_moving_densities_in_the_reference_loop():
    # issue 27: an adaptive moving mixture is the batch engine's (its snapshots are adaptive mixtures); a moving
    # density on a fixed rule is the reference loop's, and engine="batch" names why
    s = scenarios.moving_gaussian()
    assert simulate(s, LloydIntegrator(1.0), duration=0.2).engine == "batch"
    g = s.density
    fixed = MovingGaussianMixture(g.means, g.covs, g.weights, velocities=g.velocities, base=g.base, degree=8)
    f = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=fixed, duration=s.duration)
    assert simulate(f, LloydIntegrator(1.0), duration=0.2).engine == "reference"
    with pytest.raises(ValueError, match=r"its density \(MovingGaussianMixture's snapshots \(GaussianMixture\)\) "
                                         r"is neither uniform nor an adaptive GaussianMixture"):
        simulate(f, BLFController(), duration=0.2, engine="batch")


@pytest.mark.parametrize("make", MOVING, ids=lambda f: f.__name__)
def test_tvd_c_tracks_at_kappa_on_the_three_scenarios(make):
    res = simulate(make(), TVDCentralised(kappa=1.0), duration=4.0)
    assert str(res.status.code) == "completed"
    r = tracking(res)
    assert r is not None and r.ok, r.detail
    assert "windows of 1 / kappa" in r.detail and claim_checks(res)[Claim.TRACKING].ok
    fit = tracking_fit(res, 1.0)
    assert len(fit.rates) >= 1 and np.all(np.abs(fit.rates - 1.0) < 0.05)  # the circling one: one window above


@pytest.mark.parametrize("make", MOVING, ids=lambda f: f.__name__)
def test_the_tracking_claim_catches_tvd_c_without_its_dc_dt_term(make):
    res = simulate(make(), WithoutFeedForward(kappa=1.0), duration=4.0)
    r = tracking(res)
    assert r is not None and not r.ok, r.detail
    assert r.value > 1.0  # the law's residual at a sample: the missing term, far above rounding


def test_tvd_c_refuses_to_divide_through_an_ill_conditioned_system():
    res = simulate(scenarios.moving_gaussian(), TVDCentralised(kappa=1.0, cond_max=1.0 + 1e-12), duration=0.2)
    assert str(res.status.code) == "controller_failed"
    assert "condition number" in str(res.status) and "cond_max" in str(res.status)


def test_tvd_controllers_check_their_gains():
    for bad in (0.0, -1.0, float("inf"), True):
        with pytest.raises(ValueError, match="kappa must be a finite number > 0"):
            TVDCentralised(kappa=bad)
    with pytest.raises(ValueError, match="cond_max must be a finite number >= 1"):
        TVDCentralised(cond_max=0.5)
    with pytest.raises(ValueError, match="kappa"):
        TVDDistributed(kappa=float("nan"))


def test_kappa_dt_of_one_or_more_breaks_the_tracking_claim():
    res = simulate(scenarios.moving_gaussian(), TVDCentralised(kappa=60.0), duration=0.1)
    r = tracking(res)
    assert not r.ok and "kappa dt = 1.2 >= 1" in r.detail


def test_tvd_d1_is_two_hop_and_lloyd_lags():
    s = scenarios.moving_gaussian()
    lag = {name: tracking_fit(simulate(s, ctl, duration=4.0), 1.0).error[-1]
           for name, ctl in (("tvd-c", TVDCentralised(1.0)), ("tvd-d1", TVDDistributed(1.0)),
                             ("lloyd", LloydIntegrator(1.0)))}
    assert lag["tvd-c"] < lag["tvd-d1"] < lag["lloyd"]  # measured on this scenario, not a guarantee
    assert build_controller("tvd-d1", 2.0, s, 0.02).kappa == 2.0 and CONTROLLERS["tvd-d1"].agent == "integrator"
    assert TVDDistributed.hops == 2 and Claim.DISTRIBUTED in TVDDistributed.claims
    assert Claim.TRACKING not in TVDDistributed.claims  # no guarantee: measured, never claimed


# ---------------------------------------------------------------- the tracked table (benchmarks/tracking.py)

REPORT = Path(__file__).resolve().parents[1] / "reports" / "tracking"


def test_the_docs_quote_the_tracked_tracking_table_and_it_is_its_csv():
    import pandas as pd
    import tracking as bench

    from doc_blocks import block as doc_block

    text = (REPORT / "runs.md").read_text()
    assert doc_block("tracking-runs") == text.rstrip("\n")
    assert bench.runs_table(pd.read_csv(REPORT / "runs.csv")) == text


def test_the_tracked_runs_show_what_the_issue_asks():
    """Where TVD-C's windows are judged its error decays at kappa (fitted rates within 5%), the mutant without
    dC/dt is caught on every run, and Lloyd lags behind TVD-C. TVD-C's own FAILs are its breakdowns near folds
    of dC/dz (the error jumps in a step: test_a_jump_of_the_error_in_one_step_breaks_the_tracking_claim)."""
    import pandas as pd

    runs = pd.read_csv(REPORT / "runs.csv")
    assert set(runs.scenario) == set(scenarios.MOVING_SCENARIOS)
    assert runs.groupby(["scenario", "controller"]).size().min() >= 5
    tvd = runs[runs.controller == "tvd-c"]
    assert set(tvd.claim) <= {"PASS", "FAIL", "not measured"} and (tvd.windows >= 1).sum() >= 10
    assert np.all(np.abs(tvd.rate_median.dropna() - 1.0) < 0.05)
    assert set(tvd.status) <= {"completed", "left_region", "controller_failed"}
    assert tvd[tvd.status != "completed"].claim.isin(["FAIL", "not measured"]).all()  # never a PASS when thrown out
    assert (runs[runs.controller == "tvd-c-without-dc-dt"].claim == "FAIL").all()
    assert set(runs[runs.controller.isin(["tvd-d1", "lloyd", "tvd-d1-dd", "robotarium-lloyd"])].claim) == {
        "not claimed"}
    assert set(runs[runs.controller == "tvd-c-dd"].claim) <= {"PASS", "FAIL", "not measured"}
    mean = runs.groupby(["scenario", "controller"]).error_second_half.mean().unstack()
    assert (mean["tvd-c"] < mean["lloyd"]).all()


# ---------------------------------------------------------------- regressions from the attack on issue 26


def test_the_tracking_claim_is_not_measured_from_every_kth_step():
    # found: a law ignoring dC/dt on the steps record_every = 5 does not record passed, its floor excusing it
    res = simulate(scenarios.moving_gaussian(n=4), TVDCentralised(kappa=2.0), duration=1.0, record_every=5)
    assert tracking(res) is None


def test_a_run_where_nothing_but_the_law_could_be_judged_is_not_a_pass():
    res = simulate(scenarios.moving_gaussian(), TVDCentralised(kappa=1.0), duration=0.1)  # shorter than a window
    assert tracking(res) is None


def test_a_jump_of_the_error_in_one_step_breaks_the_tracking_claim():
    # found: |e| from 2.35 to 24.8 in one step near a fold of dC/dz, skipped as sampling floor, and a PASS (that
    # run's start came from 40 Lloyd steps; from the converged start of the same seed, the jump below)
    res = simulate(scenarios.moving_gaussian(6, 1), TVDCentralised(kappa=1.0), duration=5.0)
    r = tracking(res)
    assert not r.ok and "|e| grew from 11.8 to 131 in the step from t=1.16 s" in r.detail


def test_a_rate_that_is_not_the_derivative_of_the_density_is_refused():
    # found: phi_t = 0 for a moving phi made a lagging law look exact (the claim trusts phi_t)
    g = scenarios.moving_gaussian().density
    lie = MovingFunctionDensity(lambda q, t: g.at(t)(q), lambda q, t: 0.0 * q[:, 0])
    with pytest.raises(ValueError, match=r"rate_values is not the time derivative of density\.at"):
        Scenario(scenarios.PAPER_REGION, scenarios.moving_gaussian().pose0, 20.0, 0.25, 0.5, density=lie, duration=20.0)
    nan = MovingFunctionDensity(lambda q, t: g.at(t)(q), lambda q, t: np.full(len(q), np.nan))
    with pytest.raises(ValueError, match="rate_values must be finite"):
        Scenario(scenarios.PAPER_REGION, scenarios.moving_gaussian().pose0, 20.0, 0.25, 0.5, density=nan)


def test_a_users_time_varying_density_gets_the_adaptive_nodes_and_nan_rates_are_named():
    # found: an object with at(t) and rate_values(q, t) whose snapshot is a GaussianMixture crashed (degree None)
    g = MovingGaussianMixture([[0.5, 0.5]], [0.02 * np.eye(2)], [1.0], velocities=[[1.0, 0.0]], base=0.01)

    class Mine:
        def at(self, t):
            return g.at(t)

        def rate_values(self, q, t):
            return g.rate_values(q, t)

    sq = Region.rectangle(0, 0, 1, 1)
    t = tessellate(np.array([[0.2, 0.2], [0.8, 0.3], [0.5, 0.8]]), sq, g.at(0.0))
    np.testing.assert_allclose(centroid_rate(t, Mine(), 0.0).centroid_rate, centroid_rate(t, g, 0.0).centroid_rate,
                               rtol=1e-12, atol=1e-14)

    class Broken(Mine):
        def rate_values(self, q, t):
            return np.full(len(q), np.nan)

    from coverage_ctrl import DensityError

    with pytest.raises(DensityError, match="d phi / dt is not finite"):
        centroid_rate(t, Broken(), 0.0)


def test_moving_densities_check_times_and_name_phi_t():
    g = scenarios.moving_gaussian().density
    for bad in ("0.5", True, float("inf")):
        with pytest.raises(ValueError, match="t must be a finite number of seconds"):
            g.rate_values(np.zeros((1, 2)), bad)
    d = MovingFunctionDensity(lambda q, t: 1.0 + 0 * q[:, 0], lambda q, t: np.zeros((len(q), 1)))
    with pytest.raises(ValueError, match=r"phi_t must map points of shape \(M, 2\)"):
        d.rate_values(np.zeros((3, 2)), 0.0)


def test_static_density_claims_are_not_covered_where_the_density_moves():
    # found: Lloyd's h_descent FAILed on a moving Gaussian, where the density, not Lloyd, raised H
    from coverage_ctrl.analysis.claims import claim_outcomes
    from coverage_ctrl.control.declared import STATIC_DENSITY_CLAIMS

    s = scenarios.moving_gaussian()
    res = simulate(s, LloydIntegrator(1.0), duration=4.0)
    assert np.any(np.diff(res.H) > 0)  # H does rise: judged as descent, the claim would fail
    checks = claim_checks(res)
    out = claim_outcomes(res, checks)
    for c in STATIC_DENSITY_CLAIMS:
        assert checks[c] is None
        assert out[f"claim_{c}"] == "not covered (density moves)"
    assert out["claim_region_invariance"] == "PASS"  # the density-free claims are still judged
    # the same law on the density frozen at t = 0 is judged as before
    frozen = simulate(Scenario(s.region, s.pose0, s.v, s.omega0, s.w_max, density=s.density.at(0.0)),
                      LloydIntegrator(1.0), duration=4.0)
    assert claim_outcomes(frozen)["claim_h_descent"] == "PASS"


def test_a_density_whose_rate_fails_mid_run_ends_the_run_with_a_status_and_a_controllers_own_raise_is_its_own():
    # found: d phi/dt turning NaN at t = 0.5 s, computed lazily for TVD-C, left simulate as a DensityError
    s = scenarios.moving_gaussian()
    g = s.density
    d = MovingFunctionDensity(lambda q, t: g.at(t)(q),  # NaN for t in [0.4, 0.5): between the scenario's checks
                              lambda q, t: g.rate_values(q, t) * (np.nan if 0.4 <= t < 0.5 else 1.0), degree=8, refine=1)
    s = Scenario(s.region, s.pose0, s.v, s.omega0, s.w_max, density=d, duration=1.0)
    res = simulate(s, TVDDistributed(), duration=1.0)
    assert res.status.code == "tessellation_failed"
    assert "of the density's rate that the controller asked for" in res.status.message
    assert res.status.time == pytest.approx(0.4)

    # found by an attack: a law that raised DensityError itself ended its runs blaming the density, and the verifier
    # took its refusals for rejected examples
    from coverage_ctrl import DensityError
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.driver import ControllerError

    class Refuses(TVDDistributed):
        def inputs(self, obs):
            raise DensityError("not mine", agents=[0])

    with pytest.raises(DensityError, match="not mine"):
        simulate(s, Refuses(), duration=0.1)
    from coverage_ctrl.verification.core import observe

    guarded = Subject("refuses", controller=Refuses).make_controller(s, s.dt)
    with pytest.raises(ControllerError, match="raised DensityError where the density's rate is finite"):
        guarded.inputs(observe(s, Subject("refuses", controller=Refuses), dt=s.dt))


def test_a_run_must_end_within_the_densitys_life():
    # found: a shrinking Gaussian's snapshot raised ValueError out of simulate mid-run
    from coverage_ctrl import density_life

    s = scenarios.moving_gaussian()
    g = s.density
    shrinking = MovingGaussianMixture(g.means, g.covs, g.weights, velocities=g.velocities,
                                      growth=[-0.2] * len(g.weights), base=g.base)
    assert density_life(shrinking) == pytest.approx(5.0) and density_life(g) == np.inf
    with pytest.raises(ValueError, match=r"duration 100 s reaches the end of the density's life at t=5 s"):
        Scenario(s.region, s.pose0, s.v, s.omega0, s.w_max, density=shrinking)
    ok = Scenario(s.region, s.pose0, s.v, s.omega0, s.w_max, density=shrinking, duration=4.0)
    with pytest.raises(ValueError, match=r"duration 6 s reaches the end of the density's life"):
        simulate(ok, LloydIntegrator(1.0), duration=6.0)
    assert simulate(ok, LloydIntegrator(1.0), duration=1.0).status.code == "completed"


def test_tvd_for_differential_drives_moves_the_look_ahead_points_as_tvd_c_asks():
    from coverage_ctrl import TVDCentralisedDiffDrive, TVDDistributedDiffDrive
    from coverage_ctrl.control.dynamics import DiffDriveModel
    from coverage_ctrl.verification.core import Subject, observe

    s = scenarios.circling_gaussian()
    for dd, base in ((TVDCentralisedDiffDrive, TVDCentralised), (TVDDistributedDiffDrive, TVDDistributed)):
        obs = observe(s, Subject(dd.name, controller=dd), t=2.0, dt=s.dt)
        u = dd(kappa=1.5).inputs(obs)
        zdot = DiffDriveModel().centre_velocity(obs.pose, s.v, s.omega0, u)
        np.testing.assert_allclose(zdot, base(kappa=1.5).inputs(obs), rtol=1e-12, atol=1e-12 * np.abs(zdot).max())
    assert CONTROLLERS["tvd-c-dd"].agent == "diff-drive" and CONTROLLERS["tvd-d1-dd"].agent == "diff-drive"
    m = scenarios.splitting_mixture()
    res = simulate(m, build_controller("tvd-c-dd", 2.0, m, m.dt), duration=3.0)
    assert res.agent == "diff-drive" and res.status.code == "completed"
    assert tracking(res).ok, tracking(res).detail
    ref = simulate(m, TVDCentralised(kappa=2.0), duration=3.0)  # the same law on integrators: the same error
    np.testing.assert_allclose(tracking_fit(res, 2.0).error, tracking_fit(ref, 2.0).error, rtol=0.05,
                               atol=1e-3 * m.region.diameter)


# ---------------------------------------------------------------- regressions from the second attack on issue 26


class _StaleDrift(TVDCentralised):
    """TVD-C that keeps the dC/dt of its first call (still declaring tracking)."""

    def inputs(self, obs):
        if "_ct" not in self.__dict__:
            object.__setattr__(self, "_ct", obs.centroid_rate.centroid_rate.copy())
        A = np.eye(2 * len(obs.z)) - obs.jacobian.to_matrix()
        return np.linalg.solve(A, (self.kappa * (obs.centroid - obs.z) + self._ct).ravel()).reshape(-1, 2)


def test_the_tracking_property_judges_runs_not_one_fresh_call():
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.tracking import check_tracking
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    case = TrajectoryCase(scenarios.moving_gaussian(), 0.1, 5)
    assert check_tracking(Subject("tvd-c", controller=TVDCentralised), case).ok
    stale = check_tracking(Subject("stale", controller=_StaleDrift), case)  # right at t = 0, stale after
    assert not stale.ok and "sample 0" not in stale.detail


def test_the_tracking_property_does_not_judge_a_tracked_equilibrium():
    # found: one agent at its centroid of a still density: 0 * inf = NaN failed the package's own TVD-C
    from coverage_ctrl.control.dynamics import poses_from_centers
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.tracking import check_tracking
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    g = MovingGaussianMixture([[30.0, 30.0]], [0.01 * np.eye(2)], [1.0], velocities=[[1.0, 0.0]], base=1.0)
    s = Scenario(Region.rectangle(0, 0, 1, 1), poses_from_centers(np.array([[0.5, 0.5]]), np.zeros(1), 0.1, 0.5),
                 0.1, 0.5, 1.0, density=g, duration=4.5)
    with pytest.raises(ValueError, match=r"no state of the run .* was judged"):
        check_tracking(Subject("tvd-c", controller=TVDCentralised), TrajectoryCase(s, 0.1, 3))


def test_the_tracking_property_blames_broken_declarations_and_respects_validate():
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.driver import ControllerError, ScenarioRefused
    from coverage_ctrl.verification.tracking import check_tracking
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    class BadRate(TVDCentralised):
        def tracking_rate(self, scenario):
            return 1 / 0

    class Picky(TVDCentralised):
        def validate(self, scenario):
            raise ValueError("not this one")

    case = TrajectoryCase(scenarios.moving_gaussian(), 0.1, 2)
    with pytest.raises(ControllerError, match="tracking_rate: ZeroDivisionError"):
        check_tracking(Subject("bad-rate", controller=BadRate), case)
    with pytest.raises(ScenarioRefused, match="not this one"):
        check_tracking(Subject("picky", controller=Picky), case)


def test_distributedness_is_checked_on_moving_densities_too():
    # found: TVD-D1 plus the swarm's mean dC/dt (global information) passed on static densities only
    from coverage_ctrl.verification import BASELINES, PROPERTIES
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.runner import run_property

    class NonLocal(TVDDistributed):
        def inputs(self, obs):
            return super().inputs(obs) + obs.centroid_rate.centroid_rate.mean(axis=0)

    prop = PROPERTIES["distributedness"]
    bad = run_property(prop, Subject("non-local", controller=NonLocal), profile="dev", minimise=False,
                       stop_at_violation=True)
    assert bad.violations > 0, bad
    good = run_property(prop, BASELINES["tvd-d1"], profile="dev", minimise=False)
    assert good.violations == 0 and good.examples > 0, good


def test_the_scenario_checks_the_rate_at_several_times_with_a_bounded_step():
    b = scenarios.circling_gaussian()
    Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=b.density, duration=1e5)  # was refused: step 0.1 s
    g = b.density
    late = MovingFunctionDensity(lambda q, t: g.at(t)(q), lambda q, t: g.rate_values(q, t) * (1.0 if t == 0 else 0.95),
                                 degree=8)
    with pytest.raises(ValueError, match=r"not the time derivative .* at t = 6.36\d* s"):
        Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=late, duration=20.0)


def test_a_centre_thrown_out_of_the_region_is_a_jump_of_the_error():
    # found: a held step that put a centre 705 outside was "not measured". TVD-C's runs are chaotic (rounding of
    # 1e-15 D in the cells grows to the region's size within 20 s): seed 0 left the region on one engine's rounding
    # and not on the other's, so the run is seed 3's, which leaves at step 225 on both engines
    res = simulate(scenarios.moving_gaussian(20, 3), TVDCentralised(), duration=20.0)
    ref = simulate(scenarios.moving_gaussian(20, 3), TVDCentralised(), duration=20.0, engine="reference")
    assert ref.status.code == "left_region" and len(ref.t) == len(res.t)
    assert res.status.code == "left_region"
    r = tracking(res)
    assert r is not None and not r.ok


def test_small_argument_checks_of_the_moving_densities():
    g = scenarios.moving_gaussian().density
    g.at(1.0)
    with pytest.raises(ValueError, match="t must be a finite number"):
        g.at(True)  # found: a cache hit for at(1.0) answered at(True)
    with pytest.raises(ValueError, match="t must be a finite number"):
        density_at(Uniform(), float("nan"))
    with pytest.raises(ValueError, match=r"growth must be numbers"):
        MovingGaussianMixture([[0, 0]], [np.eye(2)], [1.0], growth=["a"])
    res = simulate(scenarios.moving_gaussian(), TVDCentralised(), duration=0.5)
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="kappa must be a finite number > 0"):
            tracking_fit(res, bad)
    s = scenarios.moving_gaussian()
    shrink = MovingGaussianMixture(s.density.means, s.density.covs, s.density.weights, growth=[-0.5], base=1e-7)
    short = Scenario(s.region, s.pose0, s.v, s.omega0, s.w_max, density=shrink, duration=1.0)
    with pytest.raises(ValueError, match=r"duration 2 s \(1.995 s to whole steps of 0.02 s\)"):
        simulate(short, LloydIntegrator(1.0), dt=0.02, duration=1.995)


def test_the_tracking_property_meets_laws_wrong_near_the_tracked_state_for_many_agents_or_late():
    # found by a third attack: these passed the ci profile (starts never near a CVT, at most 8 agents, runs ending
    # by 2.25 s); a case near the tracked state, one of 10 agents and one reaching 4 s now fail them
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.tracking import check_tracking
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    def law(obs, kappa, ct_scale):
        A = np.eye(2 * len(obs.z)) - obs.jacobian.to_matrix()
        rhs = kappa * (obs.centroid - obs.z) + ct_scale * obs.centroid_rate.centroid_rate
        return np.linalg.solve(A, rhs.ravel()).reshape(-1, 2)

    class NearTracked(TVDCentralised):
        def inputs(self, obs):
            small = np.linalg.norm(obs.z - obs.centroid, axis=1).max() < 0.02 * obs.region.diameter
            return law(obs, self.kappa, 0.0 if small else 1.0)

    class ManyAgents(TVDCentralised):
        def inputs(self, obs):
            return law(obs, self.kappa, 0.0 if len(obs.z) >= 9 else 1.0)

    class Late(TVDCentralised):
        def inputs(self, obs):
            return law(obs, self.kappa, 0.0 if obs.t > 2.3 else 1.0)

    for cls, case in ((NearTracked, TrajectoryCase(scenarios.moving_gaussian(), 0.1, 3)),
                      (ManyAgents, TrajectoryCase(scenarios.moving_gaussian(10), 0.1, 3)),
                      (Late, TrajectoryCase(scenarios.splitting_mixture(), 1.0, 40))):
        assert check_tracking(Subject("tvd-c", controller=TVDCentralised), case).ok
        assert not check_tracking(Subject(cls.__name__, controller=cls), case).ok, cls.__name__


def test_trajectory_cases_check_their_arguments():
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    s = scenarios.paper()
    for steps in (2.5, True, 0):
        with pytest.raises(ValueError, match="steps must be an integer >= 1"):
            TrajectoryCase(s, 0.5, steps)
    with pytest.raises(ValueError, match="dt_fraction must be a finite number > 0"):
        TrajectoryCase(s, float("inf"), 3)
    with pytest.raises(TypeError, match="scenario must be a Scenario"):
        TrajectoryCase("x", 0.5, 3)


def test_the_rate_check_meets_aliasing_slow_drifts_negative_densities_and_longer_runs():
    b = scenarios.circling_gaussian()
    g = b.density
    flipped = MovingFunctionDensity(lambda q, t: g.at(t)(q), lambda q, t: -g.rate_values(q, t), degree=8)
    with pytest.raises(ValueError, match="not the time derivative"):
        Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=flipped, duration=20.0)
    slow = MovingGaussianMixture([[500.0, 300.0]], [1e4 * np.eye(2)], [1.0], velocities=[[0.1, 0.0]], base=1e-6)
    still = MovingFunctionDensity(lambda q, t: slow.at(t)(q), lambda q, t: 0 * q[:, 0], degree=8)
    with pytest.raises(ValueError, match="not the time derivative"):  # passed against max phi / duration
        Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=still, duration=4000.0)
    negative = MovingFunctionDensity(lambda q, t: 1 - 1e-4 * t * q[:, 0], lambda q, t: -1e-4 * q[:, 0], degree=4)
    with pytest.raises(ValueError, match="must be finite and >= 0 over the run"):
        Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=negative, duration=20.0)
    late = MovingFunctionDensity(lambda q, t: g.at(t)(q), lambda q, t: g.rate_values(q, t) * (1.0 if t <= 20 else 2.0),
                                 degree=8)
    ok = Scenario(b.region, b.pose0, b.v, b.omega0, b.w_max, density=late, duration=20.0)
    with pytest.raises(ValueError, match="not the time derivative"):  # wrong only beyond the scenario's duration
        simulate(ok, LloydIntegrator(1.0), duration=30.0)
