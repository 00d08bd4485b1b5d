"""The verifier itself: it catches every mutant, checks users' controllers, reports clearly."""

import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import BLFController, LloydIntegrator, simulate
from coverage_ctrl.analysis import claims
from coverage_ctrl.apps.cli import main
from coverage_ctrl.control.distributed import message_passing_inputs
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.simulation.registry import ControllerRecipe
from coverage_ctrl.verification import MUTANTS, PROPERTIES, load_controller, run_property, safe_dt
from coverage_ctrl.verification.core import Subject, observe
from coverage_ctrl.verification.driver import ControllerError
from coverage_ctrl.verification.runner import scenario_suite, suite_scenarios

sys.path.insert(0, str(Path(__file__).parent))

import user_controllers

CATCHERS = {  # mutant -> the property aimed at it
    "printed-appendix-gradient": "finite_differences",
    "printed-appendix-controller": "blf_invariance",
    "gamma-above-eq16": "input_bounds",
    "non-neighbour-state": "distributedness",
    "vertex-mean-centroid": "partition",
    "unclipped-voronoi-cell": "partition",
    "boundary-overshoot": "input_bounds",
    "high-index-ascent": "blf_invariance",
    "late-overshoot": "input_bounds",
    "never-moves": "liveness",
    "stall-3s": "liveness",
    "stall-half": "liveness",
    "stall-late": "liveness",
    "tvd-c-without-dc-dt": "tracking",
}


def test_every_mutant_has_a_catcher():
    assert set(CATCHERS) == set(MUTANTS)
    assert {m: MUTANTS[m].aimed_at for m in MUTANTS} == CATCHERS


@pytest.mark.parametrize("mutant", sorted(m for m in CATCHERS if CATCHERS[m] != "liveness"))
def test_each_mutant_is_caught_by_its_property(mutant):
    # the gate's own budget (ci profile): with 30 examples, whether the boundary-only mutant was met
    # depended on which modules had been imported (Hypothesis mixes their constants into its draws)
    res = run_property(PROPERTIES[CATCHERS[mutant]], MUTANTS[mutant], profile="ci", minimise=False,
                       stop_at_violation=True)
    assert res.violations > 0, res
    assert res.counterexample and "example:" in res.counterexample


def test_never_moving_mutant_fails_liveness_on_the_suite():
    suite = scenario_suite(MUTANTS["never-moves"].controller, n_random=0, quick=True, stop_at_first=True)
    assert suite.violations.iloc[0].startswith("liveness: "), suite.violations.iloc[0]
    assert suite.liveness.iloc[0] == pytest.approx(1 / claims.LIVENESS_FACTOR)  # V(T) = V(0)


def _quick_run(scenario, controller):
    return simulate(scenario, controller, duration=scenario.duration / 4)


def test_liveness_passes_reference_and_lloyd_and_is_generous():
    """The overall threshold's justification (claims.liveness): at a quarter of the suite's horizons
    the reference ends at V/V(0) = 0.45 on its slowest random scenario, a 2000x smoother sigmoid
    at 0.61 on its slowest, both under LIVENESS_FACTOR; Lloyd far below."""
    by_name = {s.name: s for s in suite_scenarios(20)}
    for name, ctl, most in (("random-9", BLFController(), 0.46),
                            ("random-15", BLFController(switching="sigmoid", eps=2.0), 0.62),
                            ("random-9", LloydIntegrator(1.0), 0.05)):
        res = _quick_run(by_name[name], ctl)
        live = claims.liveness(res)
        assert live.ok, (name, ctl, live.detail)
        assert res.V[-1] / res.V[0] <= most, (name, ctl, res.V[-1] / res.V[0])
    frozen = claims.liveness(_quick_run(by_name["random-9"], user_controllers.Frozen()))
    assert not frozen.ok and "1 x" in frozen.detail


def _least_window_progress(res):
    """1 - (the least fall of the running minimum of V over a judged window): recomputed here, not read."""
    t, V = res.t, np.minimum.accumulate(res.V)
    near = claims.near_cvt(res)
    w = claims.LIVENESS_WINDOW * res.scenario.duration
    worst = 0.0
    for t0 in claims.liveness_windows(res.scenario.duration, t[-1]):
        i, j = np.searchsorted(t, t0 - 1e-9), min(np.searchsorted(t, t0 + w - 1e-9), len(t) - 1)
        if not near[j]:
            worst = max(worst, V[j] / V[i])
    return 1.0 - worst


@pytest.mark.parametrize("name", ["random-7", "random-15"])
def test_liveness_passes_the_blf_laws_where_they_creep_and_says_they_never_came_near(name):
    """The window threshold's justification: where the BLF laws slide (random-7, random-15, full horizons)
    V's running minimum still falls by more than LIVENESS_PROGRESS in every window, but by less than 2e-3,
    and the run never comes near a CVT (the ledger reports it)."""
    s = {s.name: s for s in suite_scenarios(16)}[name]
    for ctl in (BLFController(), BLFController(switching="sigmoid", eps=1e-3)):
        res = simulate(s, ctl)
        live = claims.liveness(res)
        fall = _least_window_progress(res)
        assert live.ok, live.detail
        assert claims.LIVENESS_PROGRESS < fall < 2e-3, fall
        assert not claims.near_cvt(res)[-1] and "never near a CVT" in live.detail


@pytest.mark.parametrize(("mutant", "name"), [("stall-3s", "paper"), ("stall-half", "random-1"),
                                               ("stall-late", "random-7")])
def test_liveness_fails_a_stall_at_any_point_where_the_reference_passes(mutant, name):
    s = {s.name: s for s in suite_scenarios(8)}[name]
    recipe = ControllerRecipe.of(MUTANTS[mutant].controller)
    run = simulate(s, recipe.make(s, s.dt))
    stalled = claims.liveness(run)
    t_stop = recipe.make(s, s.dt).t_stop
    assert not stalled.ok and stalled.value > 1.0, stalled.detail
    assert run.t[stalled.sample] > t_stop  # the first window that ends after the stall
    assert _least_window_progress(run) == pytest.approx(0.0, abs=1e-12)
    reference = simulate(s, BLFController())
    assert claims.liveness(reference).ok
    assert not claims.near_cvt(reference)[int(np.searchsorted(reference.t, t_stop))]  # it stalled before it was near


def test_claims_check_every_sample_not_only_the_start():
    s = scenarios.paper()

    class LateKick(BLFController):
        def inputs(self, obs):
            u = super().inputs(obs)
            return u * 1.5 if obs.t > 1.0 else u

    res = simulate(s, LateKick(), dt=0.05, duration=2.0)
    bound = claims.input_bound(res)
    assert not bound.ok and res.t[bound.sample] > 1.0 and bound.value == pytest.approx(1.5, rel=0.35)
    assert claims.input_bound(simulate(s, BLFController(), dt=0.05, duration=2.0)).ok


def test_reference_passes_the_property_that_catches_a_mutant():
    from coverage_ctrl.verification import REFERENCE

    res = run_property(PROPERTIES["input_bounds"], REFERENCE["blf-sign"], profile="dev", max_examples=10)
    assert res.ok and res.examples > 0 and res.worst <= 1 + claims.INPUT_RTOL


def _shape(counterexample: str) -> tuple[int, int, float]:
    """(agents, region corners, violation ratio) of a printed counterexample."""
    import re

    speeds = re.search(r"v=\[([^\]]*)\]", counterexample).group(1).split(",")
    verts = re.search(r"region vertices=(\[\[.*?\]\]), pose0", counterexample, re.S).group(1)
    ratio = float(re.search(r"\(([0-9.]+) x\)", counterexample).group(1))
    return len(speeds), verts.count("[") - 1, ratio


def test_minimal_counterexample_is_small():
    # the same seeded search, unshrunk and shrunk: shrinking keeps a violation and removes agents
    # (CI once replayed a 6-agent example from an earlier run's example database: the verifier no
    # longer reads one; and once reported 7 agents against a first violation of 3, when the shrink
    # was a fresh Hypothesis search: it now starts by dropping agents from the first violation)
    kw = dict(profile="dev", max_examples=10, seed=2)
    first = run_property(PROPERTIES["input_bounds"], MUTANTS["gamma-above-eq16"], minimise=False, **kw)
    small = run_property(PROPERTIES["input_bounds"], MUTANTS["gamma-above-eq16"], shrink_seconds=30, **kw)
    n0, corners0, ratio0 = _shape(first.counterexample)
    n1, corners1, ratio1 = _shape(small.counterexample)
    # (which example comes first also depends on the modules collected: Hypothesis mixes constants
    # from the imported code into its draws, so the size of the first violation is not fixed)
    assert ratio0 > 1.0 and ratio1 > 1.0, small.counterexample  # both violate the bound
    assert n1 <= n0 and corners1 <= corners0, small.counterexample  # shrinking never grows the example
    if n0 > 1:
        assert n1 < n0, (first.counterexample, small.counterexample)  # and removes agents when it can


def test_seeded_search_is_reproducible():
    kw = dict(profile="dev", max_examples=5, minimise=False, seed=3)
    a = run_property(PROPERTIES["input_bounds"], MUTANTS["gamma-above-eq16"], **kw)
    b = run_property(PROPERTIES["input_bounds"], MUTANTS["gamma-above-eq16"], **kw)
    assert a.counterexample == b.counterexample and a.examples == b.examples


def test_message_passing_reports_instead_of_erring():
    s = scenarios.swarm(30, seed=1)
    obs = observe(s)
    ctl = BLFController(switching="sigmoid", eps=2.0)
    u = ctl.inputs(obs)
    full = message_passing_inputs(obs, ctl, radius=2 * s.region.diameter)
    assert full.certified.all() and np.allclose(full.u, u, atol=1e-12) and full.messages > 0
    small = message_passing_inputs(obs, ctl, radius=150.0)
    wrong = np.abs(small.u - u) > 1e-12
    assert wrong.any()  # a too-small radius does change inputs ...
    assert not np.any(wrong & small.certified)  # ... but never silently
    with pytest.raises(ValueError, match="radius"):
        message_passing_inputs(obs, ctl, radius=0.0)


def test_safe_dt_bounds_the_step():
    s = scenarios.paper()
    dt = safe_dt(s)
    speed = np.max(s.v * (1 + s.w_max / np.abs(s.omega0)))
    assert dt * speed == pytest.approx(0.01 * s.region.inradius)


def test_load_controller_errors():
    with pytest.raises(ValueError, match=r"package\.module:factory"):
        load_controller("nocolon")
    with pytest.raises(ValueError, match="cannot import"):
        load_controller("no_such_module_xyz:f")
    with pytest.raises(ValueError, match="no attribute"):
        load_controller("user_controllers:missing")
    # the factory is loaded here, called by the verifier: what it builds is the controller's failure
    with pytest.raises(ControllerError, match="inputs"):
        Subject("x", controller=load_controller("user_controllers:not_a_controller")).make_controller()
    with pytest.raises(ControllerError, match="calibration"):
        Subject("x", controller=load_controller("user_controllers:factory_raises")).make_controller()
    with pytest.raises(ValueError, match="takes neither"):
        load_controller("coverage_ctrl.simulation.registry:fingerprint")  # one argument: no factory
    recipe = load_controller("user_controllers:honest")
    assert recipe.name == "user_controllers:honest" and callable(recipe.make(scenarios.paper(), 0.05).inputs)


def test_verify_passes_a_good_user_controller(tmp_path, capsys):
    rc = main(["verify", "--controller", "user_controllers:honest", "--profile", "dev", "--out", str(tmp_path),
               "--no-scenarios"])
    out = capsys.readouterr().out
    assert rc == 0, out
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert set(summary.property) >= {"input_bounds", "blf_invariance", "distributedness"}
    assert (summary.violations == 0).all() and (summary.examples > 0).all()
    assert (summary.verdict == "PASS").all()


FAST = ["--profile", "dev", "--max-examples", "6", "--shrink-seconds", "2", "--fail-fast"]


@pytest.mark.parametrize("name", sorted(n for n, (v, by) in user_controllers.EXPECTED.items()
                                        if by != "liveness" and n not in ("honest", "greedy")))
def test_verify_gives_each_broken_user_controller_its_verdict(name, tmp_path, capsys):
    verdict, by = user_controllers.EXPECTED[name]
    # N > 30 is a rarer draw; a state next to a wall is one of five branches of the trajectory cases,
    # so 6 examples miss it 26% of the time (0.8^6): this flaked in full-suite runs, where the draws
    # differ; 30 examples miss it 0.1% of the time
    # (15 examples for crowd_overshoot missed N > 30 once in a full-suite run, and 30 once more after issue 26
    # added modules whose constants Hypothesis mixes into its draws: 60 now)
    examples = {"crowd_overshoot": "60", "crashes_near_wall": "30"}.get(name, "6")
    rc = main(["verify", "--controller", f"user_controllers:{name}", *FAST, "--max-examples", examples,
               "--no-scenarios", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == {"FAIL": 1, "ERROR": 3}[verdict], out
    assert out.rstrip().splitlines()[-1].startswith(verdict)
    assert (tmp_path / "summary.csv").is_file() and (tmp_path / "verdict.txt").read_text().startswith(verdict)
    summary = pd.read_csv(tmp_path / "summary.csv")
    if verdict == "FAIL":  # caught by the property aimed at it, or (fail-fast) one that checks the same claim
        failed = summary[summary.verdict == "FAIL"]
        assert len(failed) == 1, summary
        claim = {"input_bounds": "input_bound: ", "distributedness": "agent "}[by]
        assert failed.minimal_counterexample.iloc[0].startswith(claim), failed.minimal_counterexample.iloc[0]
    else:
        assert "ERROR: " in out and re.search(r"(raised|invalid output)", out), out
        if name != "factory_raises" and name != "not_a_controller":
            assert "smallest example: Scenario(" in out


def test_verify_fails_a_controller_that_makes_no_progress(tmp_path, capsys):
    # (the frozen one, u = w0, is the never-moves mutant's twin: test_never_moving_mutant_...)
    rc = main(["verify", "--controller", "user_controllers:sluggish", *FAST, "--quick", "--random-scenarios", "0",
               "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 1, out
    scen = pd.read_csv(tmp_path / "scenarios.csv")
    assert scen.violations.fillna("").str.startswith("liveness: ").any(), scen.violations
    assert (pd.read_csv(tmp_path / "summary.csv").verdict == "PASS").all()  # safe and bounded: only liveness


def test_verify_fails_the_referee_s_controller_that_stalls_after_8_s(tmp_path, capsys):
    """It passed the old gate (`verify --controller ... --profile ci --quick`: PASS, 0 with violations)."""
    rc = main(["verify", "--controller", "user_controllers:stalls_after_8s", *FAST, "--quick", "--random-scenarios",
               "0", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 1, out
    scen = pd.read_csv(tmp_path / "scenarios.csv")
    stalled = scen[scen.violations.fillna("").str.startswith("liveness: ")]
    assert "paper" in set(stalled.scenario), scen.violations
    assert (pd.read_csv(tmp_path / "summary.csv").verdict == "PASS").all()  # safe, bounded: only liveness


def test_verify_fails_a_bad_user_controller_with_a_minimal_counterexample(tmp_path, capsys):
    rc = main(["verify", "--controller", "user_controllers:greedy", "--profile", "dev", "--out", str(tmp_path),
               "--no-scenarios", "--shrink-seconds", "5", "--max-examples", "8"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "VIOLATION: user_controllers:greedy / input_bounds" in out
    assert "minimal counterexample" in out and "2 x" in out
    summary = pd.read_csv(tmp_path / "summary.csv")
    row = summary[summary.property == "input_bounds"].iloc[0]
    assert row.violations > 0 and row.worst_value == pytest.approx(2.0)


def test_verify_bad_controller_spec_exits_2(tmp_path, capsys):
    assert main(["verify", "--controller", "nope", "--out", str(tmp_path)]) == 2
    assert "package.module:factory" in capsys.readouterr().err
    assert main(["verify", "--controller", "user_controllers:missing", "--out", str(tmp_path)]) == 2


def test_verify_help_documents_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["verify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for code in ("0 PASS", "1 FAIL", "3 ERROR", "2 usage error"):
        assert code in text, code


def test_ledger_verdicts_follow_the_evidence():
    from coverage_ctrl.paper.ledger import write_claims
    from coverage_ctrl.verification.runner import MutantResult, PropertyResult, VerifyReport

    evidence = {
        "lasalle": {"V": 3113.8, "V_dot": -2e-13, "max_err": 327.7, "V_after_2s": 1423.5, "V_dot_next": -15.6},
        "sampling": {k: {"rise_fraction": 0.18, "max_rise": 4.9, "allowance_ratio": 0.83, "V0": 3113.8,
                         "V_end": 61.0, "u_zero_fraction_agent1": 0.78} for k in ("sign", "sigmoid")},
        "large_dt": [{"dt": 2.0, "dt_over_safe": 58.7, "status": "left_region", "min_slack": -7.6,
                      "message": "left_region: agent 0 left"}],
        "printed_error": 0.65,
    }
    props = ("blf_invariance", "input_bounds", "distributedness", "message_passing")
    good = [PropertyResult(p, s, 10, 0, 0.0, "", None, 0.1) for p in props for s in ("blf-sign", "blf-sigmoid")]
    bad = [PropertyResult("input_bounds", "blf-sign", 10, 1, 2.0, "", "x", 0.1), *good[1:]]
    empty = pd.DataFrame(columns=["scenario", "controller", "violations"])
    mutants = [MutantResult("gamma-above-eq16", True, "input_bounds", "")]

    def row6(results):
        md = write_claims(VerifyReport(results, mutants, empty, {"blf-sign", "blf-sigmoid"}, 1.0), evidence)
        return next(line for line in md.splitlines() if line.startswith("| 6 "))

    assert row6(good).endswith("| holds |")
    assert "**fails**" in row6(bad)


def test_strategies_check_their_arguments_with_one_error_type():
    from coverage_ctrl.verification import strategies as S

    for bad, match in ((lambda: S.scenarios(min_agents=0), "min_agents"),
                       (lambda: S.convex_regions(max_vertices=2), "max_vertices"),
                       (lambda: S.boundary_scenarios(min_slack=0.0), "min_slack"),
                       (lambda: S.scenarios(signs="negative"), "signs")):
        with pytest.raises(S.StrategyArgumentError, match=match):  # at once, when the strategy is built
            bad()


def test_rounding_near_a_vertex_is_not_a_v_rise():
    """Found by Hypothesis (ci): u = w0 (the centre never moves) with one agent at slack 1.4e-6
    of the inradius from a vertex: V rose by ~1e-9 V(0) from the rounding of the recomputed
    centre alone, and blf_descent called it a violation (a false FAIL)."""
    from coverage_ctrl import Region, Scenario

    region = Region.from_vertices([[0.0, 0.0], [-0.968912, -0.247404], [-0.886903, -0.568579]])
    s = Scenario(region, [[-0.886016, -0.56801, -1.000715]], v=[5.26754e-06], omega0=[-0.005], w_max=[0.1])
    dt = safe_dt(s) / 3
    res = simulate(s, user_controllers.Frozen(), dt=dt, duration=10 * dt)
    # V does rise, by rounding alone (this 6-digit copy of the case: 1.2e-10 V(0); the original: 1.25e-9)
    assert float(np.max(res.V - res.V[0])) > 0
    assert claims.blf_descent(res).ok, claims.blf_descent(res).detail


def test_the_verifiers_observation_of_integrators_is_the_one_simulate_gives():
    """Integrator agents sit at the virtual centres without a heading, and the observation
    announces a step, as in simulate (a scaled Lloyd needs one: it raised before)."""
    from coverage_ctrl.simulation.registry import CONTROLLERS
    from coverage_ctrl.verification.core import Subject

    s = scenarios.sim6(0)
    recipe = CONTROLLERS["lloyd"].recipe()  # its gain is scaled to the step, which the recipe is given
    subject = Subject("lloyd", controller=recipe)
    seen = []
    dt = safe_dt(s)
    lloyd = recipe.make(s, dt)

    class Spy:
        name, agent = "lloyd", "integrator"

        def inputs(self, obs):
            seen.append(obs)
            return lloyd.inputs(obs)

    simulate(s, Spy(), dt=dt, duration=dt)
    obs = observe(s, subject)
    np.testing.assert_array_equal(obs.pose, seen[0].pose)  # NaN headings included
    np.testing.assert_array_equal(obs.z, seen[0].z)
    assert np.isnan(obs.pose[:, 2]).all() and obs.dt == seen[0].dt == dt
    np.testing.assert_array_equal(subject.make_controller(s, obs.dt).inputs(obs), lloyd.inputs(seen[0]))
    unicycle = observe(s, Subject("blf-sign", controller=BLFController))
    np.testing.assert_array_equal(unicycle.pose, s.pose0)  # unicycles: unchanged


def test_a_counterexample_reports_the_dt_the_run_used():
    from coverage_ctrl.verification.core import Subject, local_safe_dt
    from coverage_ctrl.verification.descent import check_lloyd_descent
    from coverage_ctrl.verification.invariance import check_blf_invariance
    from coverage_ctrl.verification.trajectories import TrajectoryCase

    s = scenarios.sim6(1)
    case = TrajectoryCase(s, 0.5, 3)
    assert local_safe_dt(s) != safe_dt(s)  # the two bases differ here
    out = check_blf_invariance(Subject("blf-sign", controller=BLFController), case)
    assert f"run with dt={0.5 * local_safe_dt(s):.6g} s (0.5 x local_safe_dt)" in out.detail
    out = check_lloyd_descent(Subject("lloyd", controller=lambda: LloydIntegrator(4.0)), case)
    assert f"run with dt={0.5 / 4.0:.6g} s (0.5 x 1/gain (gain=4))" in out.detail
    assert f"{0.5 * safe_dt(s):.6g} s" not in case.describe()  # no longer claims safe_dt's seconds


def test_a_factory_that_exits_is_an_error_verdict_not_the_exit_code(tmp_path, capsys):
    rc = main(["verify", "--controller", "user_controllers:factory_exits", "--profile", "dev", "--quick",
               "--max-examples", "1", "--random-scenarios", "0", "--no-progress", "--out", str(tmp_path / "v")])
    assert rc == 3 and "SystemExit" in (tmp_path / "v" / "verdict.txt").read_text()


def _collinear(spacing: float, region):
    """Three centres on a line through the region's middle, the third exactly between the others."""
    from coverage_ctrl import Scenario
    from coverage_ctrl.control.dynamics import poses_from_centers

    z = np.array([[0.25, 0.0], [0.25 + spacing, 0.0], [0.25 + spacing / 2, 0.0]])
    v, w0 = np.full(3, 0.1), np.full(3, -0.5)
    return Scenario(region, poses_from_centers(z, np.array([0.0, 0.0, 1.0]), v, w0), v, w0, np.ones(3))


def test_local_safe_dt_keeps_each_centroid_within_one_percent_of_the_inradius_to_first_order():
    # issue 25's CI: a middle cell that is a strip across the region turns into a wedge when its centre
    # leaves the line by 1e-8; at 1% of the closest gap per step blf-sign raised V by a third of V(0)
    from coverage_ctrl import Region, tessellate
    from coverage_ctrl.geometry.jacobian import centroid_jacobian
    from coverage_ctrl.verification.core import local_safe_dt

    tri = Region.from_vertices([(1, 0), (-0.5, 3 ** 0.5 / 2), (-0.5, -(3 ** 0.5) / 2)])
    s = _collinear(2.5e-4, tri)
    blocks = centroid_jacobian(tessellate(s.z0, tri)).blocks
    spread = float(np.linalg.norm(blocks, ord=2, axis=(1, 2)).max())
    assert spread > 1e6  # the strip's centroid moves a million times as fast as its centre
    step = local_safe_dt(s) * float(np.max(s.v * (1 + s.w_max / np.abs(s.omega0))))
    assert step == pytest.approx(0.01 * tri.inradius / spread, rel=1e-12)
    assert step < 0.01 * 1.25e-4 / 1e3  # a thousandth of the closest-gap rule's step


def test_local_safe_dt_refuses_a_state_no_sampling_period_resolves():
    # found by 4 500 derandomised examples: three centres in a line 6.3e-11 apart, the middle one moving
    # 1e-14 per step (45 ulps), V rising 100 D in one step; such a run follows the rounding
    from coverage_ctrl import Region
    from coverage_ctrl.verification.core import RESOLVED_ULPS, UnresolvedSampling, local_safe_dt

    hexagon = Region.from_vertices([(np.cos(a), np.sin(a)) for a in np.arange(6) * np.pi / 3])
    with pytest.raises(UnresolvedSampling, match=f"below {RESOLVED_ULPS:g} times the rounding"):
        local_safe_dt(_collinear(6.3e-11, hexagon))
    assert local_safe_dt(_collinear(1e-3, hexagon)) > 0  # an ordinary near-collinear state runs
    assert issubclass(UnresolvedSampling, ValueError)  # the verifier's evaluate() rejects it as no evidence
