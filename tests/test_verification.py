"""The verifier itself: it catches every mutant, checks users' controllers, reports clearly."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import BLFController, scenarios
from coverage_ctrl.cli import main
from coverage_ctrl.distributed import message_passing_inputs
from coverage_ctrl.verification import MUTANTS, PROPERTIES, load_controller, run_property, safe_dt
from coverage_ctrl.verification.properties import observe

sys.path.insert(0, str(Path(__file__).parent))

CATCHERS = {  # mutant -> the property aimed at it
    "printed-appendix-gradient": "finite_differences",
    "printed-appendix-controller": "blf_invariance",
    "gamma-above-eq16": "input_bounds",
    "non-neighbour-state": "distributedness",
    "vertex-mean-centroid": "partition",
    "unclipped-voronoi-cell": "partition",
}


def test_every_mutant_has_a_catcher():
    assert set(CATCHERS) == set(MUTANTS)


@pytest.mark.parametrize("mutant", sorted(CATCHERS))
def test_each_mutant_is_caught_by_its_property(mutant):
    res = run_property(PROPERTIES[CATCHERS[mutant]], MUTANTS[mutant], profile="dev", max_examples=30,
                       minimise=False)
    assert res.violations > 0, res
    assert res.counterexample and "example:" in res.counterexample


def test_reference_passes_the_property_that_catches_a_mutant():
    from coverage_ctrl.verification import REFERENCE

    res = run_property(PROPERTIES["input_bounds"], REFERENCE["blf-sign"], profile="dev", max_examples=30)
    assert res.ok and res.examples > 0 and res.worst <= 1 + 1e-12


def test_minimal_counterexample_is_small():
    import re

    res = run_property(PROPERTIES["input_bounds"], MUTANTS["gamma-above-eq16"], profile="dev", max_examples=20)
    ce = res.counterexample
    # Hypothesis shrinks it to one agent in a triangle with w_max = 1 (the exact triangle
    # varies with the random seed outside the derandomised ci profile)
    assert re.search(r"v=\[[^,\]]+\]", ce), ce  # a single speed: one agent
    verts = re.search(r"region vertices=(\[\[.*?\]\]), pose0", ce, re.S).group(1)
    assert verts.count("[") - 1 == 3, verts  # three corners
    assert "w_max=[1.]" in ce
    ratio = float(re.search(r"\(([0-9.]+) x\)", ce).group(1))
    assert ratio > 1.0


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
    with pytest.raises(ValueError, match="inputs"):
        load_controller("user_controllers:not_a_controller")
    assert callable(load_controller("user_controllers:polite"))


def test_verify_passes_a_good_user_controller(tmp_path, capsys):
    rc = main(["verify", "--controller", "user_controllers:polite", "--profile", "dev", "--out", str(tmp_path),
               "--no-scenarios"])
    out = capsys.readouterr().out
    assert rc == 0, out
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert set(summary.property) >= {"input_bounds", "blf_invariance", "distributedness"}
    assert (summary.violations == 0).all() and (summary.examples > 0).all()


def test_verify_fails_a_bad_user_controller_with_a_minimal_counterexample(tmp_path, capsys):
    rc = main(["verify", "--controller", "user_controllers:greedy", "--profile", "dev", "--out", str(tmp_path),
               "--no-scenarios"])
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


def test_ledger_verdicts_follow_the_evidence():
    from coverage_ctrl.verification.ledger import write_claims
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
