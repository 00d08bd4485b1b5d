"""The claims ledger: each verdict follows its evidence, and the docs quote generated numbers only."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pandas as pd
import pytest

from coverage_ctrl.paper import experiments as E
from coverage_ctrl.paper.ledger import (
    barrier_verdict,
    convergence_verdict,
    cvt_verdict,
    readme_claims_table,
    robot_log_summary,
    simulation_table,
    write_claims,
)
from coverage_ctrl.verification.runner import MutantResult, PropertyResult, VerifyReport

ROOT = Path(__file__).resolve().parents[1]
STORED = ROOT / "reports" / "ledger"
REAL_LOG = Path(os.environ.get("COVERAGE_CTRL_SHARED", ROOT.parent / "shared")) / "data" / "robot-log-1.log"
BENCH = ROOT / "reports" / "bench"


def _benchmarks(name: str):
    """A module of benchmarks/ (doc_blocks: which docs page holds each generated block)."""
    import importlib

    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))
    return importlib.import_module(name)


def _block(name: str) -> str | None:
    """The generated block ``name`` on its docs page."""
    return _benchmarks("doc_blocks").block(name)


@pytest.fixture(scope="module")
def sliding_rows():
    """The in-verify sliding experiment, shortened: two cases, two steps, 2 s."""
    return E.sliding_one_agent(dts=(0.04, 0.01), duration=2.0, cases=(E.SLIDING_CASES[0], E.SLIDING_CASES[3]))


def test_the_sliding_analysis_predicts_the_simulation(sliding_rows):
    by = {(r["case"], r["dt"]): r for r in sliding_rows}
    a, b = E.SLIDING_CASES[0][0], E.SLIDING_CASES[3][0]
    a_hi, a_lo = by[(a, 0.04)], by[(a, 0.01)]
    assert a_hi["predicted_sliding"] and abs(a_hi["c_kappa"] - 0.5) < 0.01  # c = 5, kappa ~ 1/r
    assert a_lo["err_min"] > 0.99 * a_lo["err_start"]  # stays on its level curve
    assert a_lo["rate_per_s"] < 0.4 * a_hi["rate_per_s"]  # decay ~ dt (a 4x smaller step)
    b_hi, b_lo = by[(b, 0.04)], by[(b, 0.01)]
    assert not b_lo["predicted_sliding"]  # c kappa = 0.2 < |w0| - gamma = 0.3
    assert b_lo["rate_per_s"] > 0.7 * b_hi["rate_per_s"]  # decays whatever dt
    assert convergence_verdict(sliding_rows)[1] == "sliding"


def _row(case, dt, rate, predicted, err_min=10.0):
    return {"case": case, "dt": dt, "duration": 4.0, "rate_per_s": rate, "predicted_sliding": predicted,
            "err_start": 10.0, "err_min": err_min}


def test_convergence_verdict_flips_with_its_evidence():
    sliding = [_row("a", 0.04, 0.012, True), _row("a", 0.01, 0.003, True)]
    assert convergence_verdict(sliding)[0].startswith("**fails**")
    # the decay no longer shrinks with dt: not sliding, and the prediction is contradicted
    flat = [_row("a", 0.04, 0.012, True), _row("a", 0.01, 0.011, True)]
    assert convergence_verdict(flat)[1] == "mismatch"
    # the centre reaches C: not sliding either
    reach = [_row("a", 0.04, 0.012, True, err_min=1.0), _row("a", 0.01, 0.003, True, err_min=1.0)]
    assert convergence_verdict(reach)[1] == "mismatch"
    # nothing predicted to slide, nothing slides: the claim is not refuted here
    none = [_row("b", 0.04, 0.1, False, 8.0), _row("b", 0.01, 0.1, False, 8.0)]
    assert convergence_verdict(none)[0].startswith("holds under stated conditions")
    assert convergence_verdict([])[0].startswith("not shown")


def test_barrier_verdict_flips_with_its_evidence():
    wall = E.barrier_wall()
    assert max(r["err_1"] for r in wall) < 1e-10 and max(r["V_1"] for r in wall) < 1e-15
    assert barrier_verdict(wall).startswith("**fails**")
    grown = [{**r, "V_1": 1.0 / r["slack"]} for r in wall]
    assert barrier_verdict(grown).startswith("holds")
    assert barrier_verdict([]).startswith("not shown")


def test_cvt_verdict_flips_with_its_evidence():
    saddle = E.cvt_saddle_example()
    assert saddle["kind"] == "saddle CVT" and saddle["V"] < 1e-20 and saddle["H"] > saddle["H_min"]
    finals = pd.DataFrame([{"controller": "blf-sign", "cvt_class": "saddle CVT"},
                           {"controller": "lloyd", "cvt_class": "local-minimum CVT"}])
    text = cvt_verdict(saddle, finals)
    assert text.startswith("**fails**") and "1 of 1 stored BLF runs" in text
    assert cvt_verdict({**saddle, "negative_modes": 0}, finals).startswith("not shown")


def test_critical_point_verdict_flips_with_its_evidence():
    from coverage_ctrl.paper.ledger import is_non_cvt_critical_point

    c = {"V": 0.02, "grad_norm": 5e-10, "grad_norm_fd": 5e-10, "err_max": 0.86}
    assert is_non_cvt_critical_point(c, 300.0)
    assert not is_non_cvt_critical_point({**c, "grad_norm": 1e-3}, 300.0)  # not critical
    assert not is_non_cvt_critical_point({**c, "grad_norm_fd": 1e-3}, 300.0)  # finite differences disagree
    assert not is_non_cvt_critical_point({**c, "err_max": 1e-6}, 300.0)  # a CVT after all
    assert not is_non_cvt_critical_point(None, 300.0)


def _report(results=None):
    props = ("blf_invariance", "input_bounds", "distributedness", "message_passing")
    good = [PropertyResult(p, s, 10, 0, 0.0, "", None, 0.1) for p in props for s in ("blf-sign", "blf-sigmoid")]
    empty = pd.DataFrame(columns=["scenario", "controller", "violations"])
    mutants = [MutantResult("gamma-above-eq16", True, "input_bounds", "")]
    return VerifyReport(good if results is None else results, mutants, empty, {"blf-sign", "blf-sigmoid"}, 1.0)


def _line(md, n):
    return next(line for line in md.splitlines() if line.startswith(f"| {n} "))


def test_claims_rows_follow_the_evidence_and_name_missing_stored_files(sliding_rows):
    ev = {"sliding": sliding_rows, "barrier_wall": E.barrier_wall(), "printed_error": 0.65,
          "cvt_saddle": E.cvt_saddle_example(), "stored": {}}
    md = write_claims(_report(), ev)
    assert "**fails** in continuous time" in _line(md, 4)
    assert "**fails** as stated" in _line(md, 2)
    assert "**fails**" in _line(md, 9) and "**fails**" in _line(md, 8)
    assert "reports/ledger/sampling.csv` not found: run `nox -s ledger" in md
    assert "one-instant" in md and "eq. (15)" in md  # the dropped evidence is named as such
    assert "eq. 15 is false" not in _line(md, 4)
    crit = {"V": 0.02, "grad_norm": 5e-10, "grad_norm_fd": 5e-10, "err_max": 0.86, "hess_min_eig": 1e-4,
            "hess_max_eig": 0.02}
    assert "eq. 15 is false" in _line(write_claims(_report(), {**ev, "v_critical": crit}), 4)
    md2 = write_claims(_report(), {**ev, "printed_error": 1e-9, "sliding": []})
    assert _line(md2, 8).endswith("holds (the printed formulas passed finite differences) |")
    assert "not shown" in _line(md2, 4)


needs_stored = pytest.mark.skipif(not (STORED / "sliding_slow.csv").exists(), reason="reports/ledger not generated")


@needs_stored
def test_docs_claims_table_is_the_generated_one():
    stored = E.load_stored(STORED)
    assert _block("claims-table") == readme_claims_table(stored)
    assert (STORED / "readme_claims.md").read_text().rstrip("\n") == readme_claims_table(stored)


@needs_stored
def test_a_stored_sliding_row_reproduces():
    stored = pd.read_csv(STORED / "sliding_slow.csv")
    row = stored[(stored.dt == 0.05) & (stored.case == E.SLIDING_CASES[0][0])].iloc[0]
    fresh = E.sliding_one_agent(dts=(0.05,), duration=float(row.duration), cases=(E.SLIDING_CASES[0],))[0]
    for key in ("V_ratio", "rate_per_s", "err_min", "err_max", "c_kappa"):
        assert fresh[key] == pytest.approx(row[key], rel=1e-9), key


@needs_stored
def test_docs_simulation_table_is_the_generated_one():
    stored = E.load_stored(STORED)
    assert _block("simulation-table") == simulation_table(stored["simulation_runs"])
    assert [(r.scenario.split("-")[0], r.controller, r.duration) for r in stored["simulation_runs"].itertuples()] \
        == [(sc, c, d) for sc, _, c, d in E.SIMULATION_RUNS]  # the stored runs are the listed ones


@needs_stored
def test_a_stored_simulation_row_reproduces():
    stored = pd.read_csv(STORED / "simulation_runs.csv")
    row = stored[stored.controller == "naive-clip(0.01)"].iloc[0]  # the short one
    fresh = E.simulation_runs(tuple(r for r in E.SIMULATION_RUNS if r[2] == "naive-clip(0.01)"))[0]
    assert fresh["status"] == row.status
    for key in ("t_end", "V0", "max_u_over_w_max", "min_slack", "rise_fraction", "chatter_step"):
        assert fresh[key] == pytest.approx(row[key], rel=1e-9), key


@needs_stored
def test_docs_audit_summary_is_the_generated_one():
    stored = E.load_stored(STORED)
    assert _block("audit-summary") == robot_log_summary(stored["robot_log"])
    if not REAL_LOG.is_file():
        pytest.skip(f"the docs' block is the stored one; {REAL_LOG} not present to recompute it")
    fresh, row = E.robot_log_audit(REAL_LOG), stored["robot_log"].iloc[0]
    for key, value in fresh.items():
        assert value == (pytest.approx(row[key], rel=1e-9) if isinstance(value, float) else row[key]), key


def test_docs_quality_table_is_the_one_generated_from_quality_csv():
    # both files are tracked: the docs quote the full suite's stored runs (python benchmarks/quality.py)
    quality = _benchmarks("quality")
    block = _block("quality-table")
    assert block is not None and "converged (1% of D)" not in block
    assert block == (BENCH / "quality_table.md").read_text().rstrip("\n")
    assert block == quality.classification_table(pd.read_csv(BENCH / "quality.csv"), "full")


def test_ledger_script_has_help_and_names_its_outputs():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "ledger.py"), "--help"], capture_output=True,
                         text=True)
    assert out.returncode == 0 and "--only" in out.stdout
    for name in E.STORED:
        assert f"{name}.csv" in out.stdout, name


def _suite(*rows):
    base = {"controller": "blf-sign", "status": "completed", "violations": "", "error": "", "liveness": 0.4}
    return pd.DataFrame([{**base, **r} for r in rows])


def _claims_md(scen, mutants=(), sliding_rows=()):
    ev = {"sliding": list(sliding_rows), "barrier_wall": E.barrier_wall(), "printed_error": 0.65,
          "cvt_saddle": E.cvt_saddle_example(), "stored": {}}
    rep = _report()
    rep = VerifyReport(rep.properties, [*rep.mutants, *mutants], scen, rep.gating, 1.0)
    return write_claims(rep, ev)


def test_the_liveness_row_follows_the_suite_and_says_what_the_claim_cannot_show():
    import inspect

    from coverage_ctrl.analysis import claims

    ok = _suite({"scenario": "paper"}, {"scenario": "lab", "liveness": 0.0})
    md = _claims_md(ok, [MutantResult("never-moves", True, "liveness (scenario suite)", "")])
    assert _line(md, 10).endswith("| holds under stated conditions: progress overall and in every window on all 2 "
                                  "suite runs (progress, not convergence) |")
    assert "mutant `never-moves` caught by `liveness (scenario suite)`" in md
    # what the claim can and cannot show is quoted from its one home, claims.liveness
    doc = " ".join(inspect.cleandoc(claims.liveness.__doc__).split())
    for prefix in ("What it shows:", "What it cannot show:"):
        line = next(x for x in md.splitlines() if x.startswith(f"* {prefix}"))
        assert line[len(f"* {prefix} "):].replace("`", "``") in doc, line
    assert f"V <= {claims.LIVENESS_FACTOR:g} V(0)" in md
    stalled = _suite({"scenario": "paper"}, {"scenario": "random-9", "liveness": 1.33,
                                             "violations": "liveness: V went 1 -> 1"})
    assert "**fails**: no progress on random-9" in _line(_claims_md(stalled), 10)
    missed = _claims_md(ok, [MutantResult("never-moves", False, "", "survived")])
    assert "**not caught: never-moves**" in _line(missed, 10)
    creeping = _suite({"scenario": "paper", "near_cvt": True}, {"scenario": "random-7", "near_cvt": False})
    assert "1 run(s) never came near a CVT within the horizon (creeping: random-7)" in _line(_claims_md(creeping), 10)
    assert "not shown" in _line(_claims_md(pd.DataFrame(columns=["scenario", "controller", "violations"])), 10)


def test_the_ledger_takes_each_claim_s_verdict_from_the_run_that_checked_it():
    # a V_dot of rounding size is within claims.V_DOT_RTOL's allowance: no violation, the claim holds
    rounding = _suite({"scenario": "paper", "max_V_dot": 1e-18, "max_u_over_w_max": 1.0 + 1e-13})
    md = _claims_md(rounding)
    assert _line(md, 3).startswith("| 3 | V' <= 0 along solutions (eq. 14) | holds")
    assert _line(md, 6).endswith("| holds |")
    broken = _suite({"scenario": "paper", "violations": "state_constraint: smallest slack -0.1; blf_descent: max V_dot = 1"},
                    {"scenario": "lab", "violations": "input_bound: agent 0 at t=3 s (1.1 x); smallest slack then 0.2"})
    md = _claims_md(broken)
    assert "**fails**" in _line(md, 3) and "**fails**" in _line(md, 5) and "**fails**" in _line(md, 6)
