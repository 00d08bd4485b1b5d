"""claims.md: the paper's claims, each with a verdict and its evidence.

The evidence is this run's: the property results, the mutants, the scenario suite, the fast
experiments of :mod:`~coverage_ctrl.paper.experiments` run here (about 20 s),
and the slow ones that ``nox -s ledger`` stores under ``reports/ledger/`` (read back, cited
with the command that regenerates them; reported as missing when absent). Every number in
claims.md and in the docs' claims table (docs/ledger.md) is formatted from these rows, never typed.
Verdicts are one of *holds*, *holds under stated conditions*, *fails*, *not shown*.

A claim's verdict on the scenario suite is the suite's own check of it
(:func:`~coverage_ctrl.verification.runner.scenario_claims`, with the tolerances of
:mod:`coverage_ctrl.analysis.claims`), never a threshold retyped here; the ledger's own thresholds
(on its experiments) are named constants below. Claim 10 is liveness
(:func:`coverage_ctrl.analysis.claims.liveness`), with what it can and cannot show quoted from the
claim's docstring.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._common.atomic import write_text
from ..analysis import checks
from ..analysis import claims as C
from ..control.blf import blf_gradient
from ..simulation.run import StatusCode
from ..simulation.scenarios import PAPER_REGION
from .experiments import (
    barrier_wall,
    check_v_critical_point,
    cvt_saddle_example,
    fast_experiments,
    load_stored,
    printed_error,
)

__all__ = [
    "LIVENESS_MUTANTS",
    "appendix_errors",
    "appendix_table",
    "barrier_verdict",
    "basin_rows",
    "convergence_verdict",
    "cvt_verdict",
    "experiments",
    "is_non_cvt_critical_point",
    "liveness_verdict",
    "readme_block",
    "readme_claims_table",
    "recheck_v_critical",
    "replace_readme_block",
    "robot_log_summary",
    "simulation_table",
    "write_claims",
]

#: The command that regenerates the stored experiments.
LEDGER_COMMAND = "nox -s ledger (python benchmarks/ledger.py)"

# The ledger's own thresholds (on experiments, not claims: a claim's tolerances are those of
# coverage_ctrl.analysis.claims, and the ledger takes each claim's verdict from the run that checked it).
#: ``V`` counts as zero (a CVT) below this: ``V`` is exactly 0 at a CVT, what remains is rounding.
V_ZERO_ATOL = 1e-12
#: Barrier experiment: a centre at slack <= BARRIER_SLACK is at the wall, and V_1 < BARRIER_V_SMALL
#: there means V_k did not blow up.
BARRIER_SLACK = 1e-4
BARRIER_V_SMALL = 1e-6
#: A critical point of V: ``abs(grad V) < CRITICAL_GRAD_RTOL V / cell`` (analytic and finite
#: differences) with ``max abs(z - C) > CRITICAL_ERR_RTOL cell`` (not a CVT).
CRITICAL_GRAD_RTOL = 1e-4
CRITICAL_ERR_RTOL = 1e-3


def experiments(stored_dir: str | Path | None = None) -> dict[str, Any]:
    """The ledger's evidence: the fast experiments run now, the stored slow ones (``"stored"``), and
    ``"v_critical"``: the stored critical point of V re-checked now (None if not stored).
    ``stored_dir``: see :func:`~coverage_ctrl.paper.experiments.load_stored`.

    Examples
    --------
    With no stored runs (an empty folder), about 20 s:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as empty:
    ...     found = experiments(empty)
    >>> sorted(found), found["stored"], found["v_critical"]
    (['barrier_wall', 'cvt_saddle', 'printed_error', 'sliding', 'stored', 'v_critical'], {}, None)
    """
    stored = load_stored(stored_dir)
    return {**fast_experiments(), "stored": stored, "v_critical": recheck_v_critical(stored)}


def recheck_v_critical(stored: dict[str, Any]) -> dict[str, float] | None:
    """:func:`~coverage_ctrl.paper.experiments.check_v_critical_point` on the stored point.

    Examples
    --------
    Nothing stored, nothing re-checked:

    >>> recheck_v_critical({}) is None
    True
    """
    if "v_critical" not in stored:
        return None
    z = np.array([float(c) for c in str(stored["v_critical"].z.iloc[0]).split()])
    return check_v_critical_point(z.reshape(-1, 2))


def is_non_cvt_critical_point(c: dict[str, Any] | None, cell: float) -> bool:
    """Whether ``c`` (a :func:`check_v_critical_point` dict) shows ``grad V = 0`` away from a CVT: the
    gradient, analytic and by finite differences, below :data:`CRITICAL_GRAD_RTOL` ``V / cell`` (1e-4) and
    ``max abs(z - C) >`` :data:`CRITICAL_ERR_RTOL` ``cell`` (1e-3).

    Examples
    --------
    >>> c = {"V": 1.0, "grad_norm": 1e-9, "grad_norm_fd": 1e-9, "err_max": 0.5}
    >>> is_non_cvt_critical_point(c, cell=1.0), is_non_cvt_critical_point({**c, "err_max": 1e-6}, cell=1.0)
    (True, False)
    >>> is_non_cvt_critical_point(None, cell=1.0)
    False
    """
    if not c:
        return False
    small = CRITICAL_GRAD_RTOL * c["V"] / cell
    return bool(c["V"] > 0 and c["grad_norm"] < small and c["grad_norm_fd"] < small
                and c["err_max"] > CRITICAL_ERR_RTOL * cell)


def _records(rows: Any) -> list[dict[str, Any]]:
    if rows is None:
        return []
    if hasattr(rows, "to_dict"):
        return rows.to_dict("records")
    return list(rows)


def convergence_verdict(rows: Any) -> tuple[str, str]:
    """``(verdict, reason)`` for III-C from sliding-surface runs (rows of ``sliding_one_agent``).

    A case *slides* when, at its smallest ``dt``, ``abs(z - C)`` stays within 10% of its start and
    V's decay rate is sampling-made: it fell at least ``dt_max / (2 dt_min)``-fold from the largest
    ``dt``. The analysis is *confirmed* when every case does what ``c kappa >= threshold`` predicts.

    Examples
    --------
    >>> convergence_verdict([])
    ('not shown (no sliding-surface runs)', 'no evidence')
    >>> from coverage_ctrl.paper.experiments import SLIDING_CASES, sliding_one_agent
    >>> rows = sliding_one_agent(dts=(0.04, 0.02), duration=0.2, cases=SLIDING_CASES[:1])
    >>> convergence_verdict(rows)[1] in ("sliding", "no sliding", "mismatch")
    True
    """
    recs = _records(rows)
    cases: dict[str, list[dict[str, Any]]] = {}
    for r in recs:  # one series per case and horizon
        cases.setdefault(f"{r['case']} ({r['duration']:g} s)", []).append(r)
    slid, mismatched = [], []
    for name, rs in cases.items():
        rs = sorted(rs, key=lambda r: r["dt"])
        lo, hi = rs[0], rs[-1]
        stays = lo["err_min"] >= 0.9 * lo["err_start"]
        scales = len(rs) > 1 and lo["rate_per_s"] <= hi["rate_per_s"] * 2 * lo["dt"] / hi["dt"]
        observed = bool(stays and scales)
        if observed:
            slid.append(name)
        if observed != bool(lo["predicted_sliding"]):
            mismatched.append(name)
    if not recs:
        return "not shown (no sliding-surface runs)", "no evidence"
    if mismatched:
        return ("**analysis contradicted**: the sliding prediction c kappa >= threshold failed for "
                + ", ".join(mismatched), "mismatch")
    if slid:
        return ("**fails** in continuous time: Filippov sliding motions with V' = 0 and g != 0 attract "
                "(gamma >= abs(w0) everywhere on convex level curves); simulated convergence is a sampling "
                "effect, decay rate ~ dt", "sliding")
    return ("holds under stated conditions (no attractive sliding found in these runs)", "no sliding")


def barrier_verdict(wall: Any) -> str:
    """Claim III-A.2 (V -> inf as a centre reaches the boundary) from :func:`barrier_wall` rows.

    Examples
    --------
    >>> from coverage_ctrl.paper.experiments import barrier_wall
    >>> barrier_verdict(barrier_wall()).startswith("**fails** as stated")
    True
    >>> barrier_verdict([])
    'not shown (no wall experiment)'
    """
    recs = _records(wall)
    if not recs:
        return "not shown (no wall experiment)"
    close = [r for r in recs if r["slack"] <= BARRIER_SLACK]
    if close and max(r["V_1"] for r in close) < BARRIER_V_SMALL:
        return ("**fails** as stated: V_k stays ~0 as z_k reaches a wall (centre at its own centroid); "
                "whether V itself blows up is not shown")
    return "holds on these cases (V_1 grows as the slack falls)"


def cvt_verdict(saddle: dict[str, Any] | None, finals: Any) -> str:
    """Which CVT: does ``V = 0`` single out local minima of H, and where do the runs stop?

    Examples
    --------
    >>> from coverage_ctrl.paper.experiments import cvt_saddle_example
    >>> finals = [{"controller": "blf-sign", "cvt_class": "saddle CVT"},
    ...           {"controller": "lloyd", "cvt_class": "saddle CVT"}]
    >>> cvt_verdict(cvt_saddle_example(), finals).endswith("; 1 of 1 stored BLF runs end at a saddle CVT")
    True
    >>> cvt_verdict(None, [])
    'not shown (no saddle CVT with V = 0 found)'
    """
    fin = _records(finals)
    blf = [r for r in fin if str(r["controller"]).startswith("blf")]
    n_saddle = sum(r["cvt_class"] == "saddle CVT" for r in blf)
    if saddle and saddle["negative_modes"] > 0 and abs(saddle["V"]) < V_ZERO_ATOL:
        text = "**fails**: V = 0 at saddle CVTs of H too, so V-decrease cannot select a local minimum"
        if n_saddle:
            text += f"; {n_saddle} of {len(blf)} stored BLF runs end at a saddle CVT"
        return text
    return "not shown (no saddle CVT with V = 0 found)"


def _broken(scen: Any, claim: str) -> Any:
    """Which scenario-suite rows broke ``claim`` (a boolean Series): the suite checks each claim with
    its own tolerances (:func:`~coverage_ctrl.verification.runner.scenario_claims`) and lists
    every broken one in ``violations`` as ``claim: detail``."""
    return scen.violations.fillna("").astype(str).str.contains(rf"(?:^|; ){re.escape(claim)}: ", regex=True)


def _doc_paragraph(fn: Any, prefix: str) -> str:
    """The paragraph of ``fn``'s docstring that starts with ``prefix`` (without it), on one line, with
    the docstring's double backticks as markdown's single ones."""
    for para in inspect.cleandoc(fn.__doc__ or "").split("\n\n"):
        if para.startswith(prefix):
            text = " ".join(line.strip() for line in para.splitlines())[len(prefix):].strip()
            return text.replace("``", "`")
    return f"see the docstring of `coverage_ctrl.analysis.claims.{fn.__name__}`"


#: The mutants that only liveness can catch: a controller that never moves, and three that stall.
LIVENESS_MUTANTS = ("never-moves", "stall-3s", "stall-half", "stall-late")


#: The end classes that are a CVT (of either kind): convergence to a CVT holds for a run that ends in one.
_AT_CVT = ("strict local minimum CVT", "saddle CVT", "degenerate CVT")


class _Share(NamedTuple):
    """How many runs of a basin cell ended in some classes, with the Wilson 95% interval of the share."""

    count: int
    runs: int
    share: float
    low: float
    high: float


def _basin_shares(table: Any, controller: str, scenario: str, kinds: tuple[str, ...],
                  stratum: str = "all") -> _Share:
    """The runs of ``controller`` on ``scenario`` that ended in ``kinds`` (Wilson 95% interval of the pooled
    count)."""
    from ..analysis.basin import wilson_interval

    g = table[(table.controller == controller) & (table.scenario == scenario) & (table.stratum == stratum)]
    if not len(g):
        return _Share(0, 0, float("nan"), float("nan"), float("nan"))
    k, n = int(g[g.kind.isin(kinds)]["count"].sum()), int(g.runs.iloc[0])
    lo, hi = wilson_interval(k, n)
    return _Share(k, n, k / n, float(lo), float(hi))


def basin_rows(table: Any) -> list[str]:
    """The basin study (``benchmarks/basin.py``) as a markdown table: per controller and scenario (and the
    lab's near-grid strata), the share of runs ending in each class with its Wilson 95% interval.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame([{"controller": "c", "scenario": "s", "stratum": "all", "kind": k, "count": n,
    ...                    "runs": 4, "share": n / 4, "low": 0.0, "high": 1.0}
    ...                   for k, n in (("saddle CVT", 1), ("not converged", 3))])
    >>> basin_rows(t)[2]
    '| c | s | all | 4 | saddle CVT 25% [0%, 100%]; not converged 75% [0%, 100%] |'
    """
    if table is None or not len(table):
        return [_missing("basin")]
    lines = ["| controller | scenario | starts | runs | where the runs end: share [Wilson 95%] |",
             "| --- | --- | --- | --- | --- |"]
    for (c, sc, st), g in table.groupby(["controller", "scenario", "stratum"], sort=True):
        parts = [f"{r.kind} {100 * r.share:.0f}% [{100 * r.low:.0f}%, {100 * r.high:.0f}%]"
                 + (f" (median residual {r.median_residual:.2g} cell sizes)"
                    if r.kind == "not converged" and np.isfinite(getattr(r, "median_residual", np.nan)) else "")
                 for r in g.itertuples(index=False) if r.count > 0]
        lines.append(f"| {c} | {sc} | {st} | {int(g.runs.iloc[0])} | " + "; ".join(parts) + " |")
    return lines


def _barrier_rows(rows: Any) -> list[str]:
    """The barrier search as a table: the smallest V found, one row per N, one column per slack."""
    recs = _records(rows)
    slacks = sorted({float(r["slack"]) for r in recs}, reverse=True)
    ns = sorted({int(r["n"]) for r in recs})
    by = {(int(r["n"]), float(r["slack"])): r for r in recs}
    lines = ["| N | " + " | ".join(f"s = {s:g}" for s in slacks) + " |", "| --- |" + " --- |" * len(slacks)]
    for n in ns:
        cells = [f"{by[(n, s)]['min_V_found']:.3g}" if (n, s) in by else "" for s in slacks]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return lines


def liveness_verdict(scen: Any, mutants: Any = ()) -> str:
    """Claim 10, liveness (:func:`coverage_ctrl.analysis.claims.liveness`), from the scenario suite's rows of
    the reference controllers and the results (``MutantResult``) of the :data:`LIVENESS_MUTANTS` run.

    Examples
    --------
    >>> import pandas as pd
    >>> scen = pd.DataFrame({"scenario": ["paper", "lab"], "status": ["completed", "completed"],
    ...                      "liveness": [0.5, 1.0], "near_cvt": [True, False],
    ...                      "violations": ["", "liveness: no progress"]})
    >>> liveness_verdict(scen)
    '**fails**: no progress on lab'
    >>> liveness_verdict(scen.iloc[:1]).startswith("holds under stated conditions: progress overall and in every")
    True
    """
    rows = scen[scen.status != "refused"] if len(scen) and "status" in scen else scen
    if not len(rows) or "liveness" not in rows:
        return "not shown (scenario suite not run)"
    bad = rows[_broken(rows, "liveness")]
    if len(bad):
        text = f"**fails**: no progress on {', '.join(sorted(set(map(str, bad.scenario))))}"
    else:
        text = (f"holds under stated conditions: progress overall and in every window on all {len(rows)} suite runs "
                "(progress, not convergence)")
        if "near_cvt" in rows:
            far = rows[~rows.near_cvt.astype(bool)]
            if len(far):
                text += (f"; {len(far)} run(s) never came near a CVT within the horizon (creeping: "
                         f"{', '.join(sorted(set(map(str, far.scenario))))})")
    missed = [m.mutant for m in mutants if not m.caught]
    if missed:
        text += f"; **not caught: {', '.join(missed)}**"
    return text


def _prop(report: Any, prop: str, subjects: tuple[str, ...]) -> str:
    rows = [r for r in report.properties if r.property == prop and r.subject in subjects]
    if not rows:
        return f"`{prop}`: not run"
    parts = []
    for r in rows:
        extremes = "".join(f", {k} reached {v:.4g}" for k, v in r.targets)
        parts.append(f"{r.subject}: {r.examples} examples, {r.violations} violations (worst {r.worst:.3g}{extremes})")
    return f"`{prop}` ({'; '.join(parts)})"


def _fmt_rows(rows: list[dict[str, Any]], cols: list[tuple[str, str, str]]) -> list[str]:
    """A markdown table: ``cols`` are ``(key, header, format)``."""
    out = ["| " + " | ".join(h for _, h, _ in cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for r in rows:
        cells = [format(r[k], f) if f else str(r[k]) for k, _, f in cols]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return out


_SLIDING_COLS = [("case", "case", ""), ("dt", "dt [s]", "g"), ("c_kappa", "c kappa", ".3g"),
                 ("threshold", "threshold", ".3g"), ("predicted_sliding", "predicted sliding", ""),
                 ("V_ratio", "V(T)/V(0)", ".4g"), ("rate_per_s", "decay rate [1/s]", ".3g"),
                 ("err_min", "min abs(z - C)", ".4g"), ("err_max", "max abs(z - C)", ".4g"),
                 ("duration", "T [s]", "g")]


def _missing(name: str) -> str:
    return f"*`reports/ledger/{name}.csv` not found: run `{LEDGER_COMMAND}` to produce it.*"


def _sampling_rows(stored: dict[str, Any]) -> dict[str, dict[str, Any]] | None:
    if "sampling" not in stored:
        return None
    return {r["switching"]: r for r in _records(stored["sampling"])}


@dataclass(frozen=True)
class ClaimsContext:
    """What the parts of claims.md share: the evidence, the report's tables and the verdicts."""

    report: Any  #: the verify report
    ev: dict[str, Any]  #: the experiments run now, with the stored ones under "stored"
    stored: dict[str, Any]  #: the stored slow experiments (reports/ledger)
    ref: tuple[str, ...]  #: the reference controllers
    smp: list[dict[str, Any]]  #: the sampling rows
    big: list[dict[str, Any]]  #: the large-dt runs
    blf_scen: Any  #: the scenario suite's rows of the reference controllers
    n_scen: int  #: how many
    bad_scen: int  #: how many broke a claim
    first_break: dict[str, Any] | None  #: the first large-dt run that did not complete
    mutant: Callable[[str], str]  #: a mutant's catch, as text
    crit: dict[str, Any] | None  #: the stored critical point of V
    crit_ok: bool  #: whether it is a critical point that is no CVT
    wall: list[dict[str, Any]]  #: the barrier-wall experiment
    saddle: dict[str, Any]  #: the saddle-CVT example
    why4: str  #: why the convergence verdict is what it is
    v2: str  #: verdicts of the claims, numbered as in the table
    v3: str
    v4: str
    v5: str
    v6: str
    v7: str
    v8: str
    v9: str
    v10: str


def _claims_context(report: Any, evidence: dict[str, Any] | None) -> ClaimsContext:
    """Everything the parts of claims.md share: the evidence, the report's tables and the verdicts."""
    ev = experiments() if evidence is None else evidence
    stored = ev.get("stored", {})
    ref = ("blf-sign", "blf-sigmoid")
    smp = _sampling_rows(stored)
    big = _records(stored.get("large_dt"))
    scen = report.scenarios
    blf_scen = scen[scen.controller.isin(ref)] if len(scen) else scen
    n_scen = len(blf_scen)
    bad_scen = int((blf_scen.violations != "").sum()) if n_scen else 0
    mut = {m.mutant: m for m in report.mutants}

    def mutant(name: str) -> str:
        m = mut.get(name)
        return f"mutant `{name}` caught by `{m.by}`" if m and m.caught else f"mutant `{name}` not run/caught"

    first_break = next((r for r in big if not StatusCode(r["status"]).is_successful), None)

    def passed(prop: str, subjects: tuple[str, ...] = ref) -> bool:
        rows = [r for r in report.properties if r.property == prop and r.subject in subjects]
        return bool(rows) and all(r.ok for r in rows)

    def scen_ok(claim: str) -> bool:
        """No suite run of the reference controllers broke ``claim`` (checked with its own tolerances)."""
        return not n_scen or not bool(_broken(blf_scen, claim).any())

    vdot_ok = passed("blf_invariance") and scen_ok("blf_descent")
    state_ok = passed("blf_invariance") and scen_ok("state_constraint")
    caught = mut.get("gamma-above-eq16")
    input_ok = passed("input_bounds") and scen_ok("input_bound")
    dist_ok = passed("distributedness") and passed("message_passing")
    printed_fails = ev["printed_error"] > 0.1 and (mut.get("printed-appendix-gradient") is None
                                                   or mut["printed-appendix-gradient"].caught)
    sliding = (_records(ev.get("sliding")) + _records(stored.get("sliding_slow"))
               + _records(stored.get("sliding_paper")))
    v4, why4 = convergence_verdict(sliding)
    paper_cell = float(np.sqrt(PAPER_REGION.area / 3))
    crit = ev.get("v_critical")
    crit_ok = is_non_cvt_critical_point(crit, paper_cell)
    if crit_ok:
        v4 += "; and grad V = 0 at a state that is not a CVT (an equilibrium; eq. 15 is false)"
    v2 = barrier_verdict(ev.get("barrier_wall"))
    v9 = cvt_verdict(ev.get("cvt_saddle"), stored.get("cvt_final"))
    v3 = ("holds in continuous time; **fails** step by step under sampling, holds up to the derived allowance V_tol"
          if vdot_ok else "**fails**: V_dot > 0 found (see summary.csv)")
    v5 = ("holds under stated conditions (continuous time, or dt <= safe_dt); breaks for large dt"
          if state_ok else "**fails**: a centre left the region under the stated conditions")
    v6 = "holds" if input_ok and (caught is None or caught.caught) else "**fails**: see input_bounds"
    v7 = ("holds (two-hop information via one-hop messages)" if dist_ok
          else "**fails**: see distributedness / message_passing")
    v8 = "**fails**" if printed_fails else "holds (the printed formulas passed finite differences)"
    v10 = liveness_verdict(blf_scen, [mut[k] for k in LIVENESS_MUTANTS if k in mut])
    wall = _records(ev.get("barrier_wall"))
    saddle = ev.get("cvt_saddle") or {}
    return ClaimsContext(report=report, ev=ev, stored=stored, ref=ref, smp=smp, big=big, blf_scen=blf_scen,
                         n_scen=n_scen, bad_scen=bad_scen, first_break=first_break, mutant=mutant, crit=crit,
                         crit_ok=bool(crit_ok), wall=wall, saddle=saddle, why4=why4, v2=v2, v3=v3, v4=v4, v5=v5,
                         v6=v6, v7=v7, v8=v8, v9=v9, v10=v10)


def _claims_head_to_3(c: ClaimsContext) -> list[str]:
    """claims.md: the header, the verdict table and sections 1-3 (continuous time)."""
    blf_scen, n_scen, ref, report, stored = c.blf_scen, c.n_scen, c.ref, c.report, c.stored
    v10, v2, v3, v4, v5 = c.v10, c.v2, c.v3, c.v4, c.v5
    v6, v7, v8, v9, wall = c.v6, c.v7, c.v8, c.v9, c.wall
    lines = [
        "# Claims ledger",
        "",
        "Paper: *Constrained Optimal Coverage Control of Multi-Unicycle Systems* (draft). Each claim, a",
        "verdict, and the evidence from this run of `coverage-ctrl verify` (profile "
        "and counts in `summary.csv`; tests named are in `tests/` and `properties/`). Experiments marked",
        f"*stored* come from `reports/ledger/`, regenerated by `{LEDGER_COMMAND}`; the others ran now",
        "(`coverage_ctrl.paper.experiments`).",
        "",
        "| # | claim (section) | verdict |",
        "| --- | --- | --- |",
        "| 1 | V is positive definite (III-A.1) | holds (inside the region) |",
        f"| 2 | barrier: V -> inf iff some z_k -> boundary (III-A.2, Lemma 2) | {v2} |",
        f"| 3 | V' <= 0 along solutions (eq. 14) | {v3} |",
        f"| 4 | convergence to a CVT by LaSalle (III-C) | {v4} |",
        f"| 5 | state constraint: centres never leave the region (III-D) | {v5} |",
        f"| 6 | input constraint with gamma <= w_max - abs(w0) (III-E, eq. 16) | {v6} |",
        f"| 7 | the law is distributed (III-B) | {v7} |",
        f"| 8 | the appendix's partial derivatives (App. A) | {v8} |",
        f"| 9 | the limit is an optimal coverage: a local minimum of H (I, III-C) | {v9} |",
        f"| 10 | liveness: progress towards a CVT within a bounded horizon (III-C, checkable form) | {v10} |",
        "",
        "## 1. V is positive definite",
        "V_k = abs(z_k - C_k)^2 sum_j 1/(2 s_kj) with every slack s_kj > 0 inside the region, so V_k >= 0 and",
        "V_k = 0 iff z_k = C_k. Evidence: `tests/test_gradients.py::test_blf_values_follow_eq_10`,",
        "`::test_blf_is_zero_at_a_cvt_and_grows_near_the_boundary`. V is undefined outside the region;",
        "`blf_values` refuses such states (`AgentError`).",
        "",
        "## 2. Barrier property",
        "The paper argues that V_k grows like 1/s_kj as z_k nears an edge. That needs abs(z_k - C_k) bounded",
        "below, and it is not: a centre can sit at its own centroid next to a wall. Unit square, z_1 = (0.5, s),",
        "z_2 = (0.5, 3 s) (cell 1 is the strip 0 <= y <= 2 s), two more agents above",
        "(`paper.experiments.barrier_wall`, ran now):",
        "",
        *_fmt_rows(wall, [("slack", "slack s", "g"), ("err_1", "abs(z_1 - C_1)", ".3g"), ("V_1", "V_1", ".3g"),
                          ("V", "V (all agents)", ".4g")]),
        "",
        "So V_k -> inf fails as stated. V in this construction is still large, through agent 2 (at slack 3 s,",
        "off its centroid); the question is whether *some* configuration keeps all of V bounded. Searched for",
        "(`paper.barrier.barrier_search`, *stored*): centre 1 at slack s in the unit square, the other N - 1",
        "centres free; the line family (all centres on x = 1/2, the cells horizontal strips: V exact in one",
        "dimension, rechecked by the package's tessellation) and L-BFGS-B over all coordinates from the line",
        "minimiser and from random starts. Every value is an upper bound on inf V, not the infimum.",
        "",
        *(_barrier_rows(stored["barrier_min"]) if "barrier_min" in stored else [_missing("barrier_min")]),
        "",
        "The growth law: in the line family the terms balance at d_{k+1}^2 / d_k (gaps d_k) for the smallest V,",
        "which gives min V ~ c_N s^(-1 / (2^N - 1)) (derived in `paper.barrier`; exponent 1/3, 1/7, 1/15 for",
        "N = 2, 3, 4). Fitted to the three smallest slacks (*stored*):",
        "",
        *(_fmt_rows(_records(stored["barrier_growth"]), [("n", "N", ""), ("b_fit", "fitted b_N", ".3g"),
                                                         ("b_derived", "derived 1/(2^N - 1)", ".3g"),
                                                         ("c_fit", "c_N", ".3g"),
                                                         ("slack_at_V_1", "slack V = 1 guarantees", ".2g")])
          if "barrier_growth" in stored else [_missing("barrier_growth")]),
        "",
        "For N <= 4 the fit meets the derived exponent; for larger N the asymptote is not reached by s = 1e-16",
        "and the fitted b_N is a local slope. Either way inf V grows far slower than 1/s, and more slowly the",
        "more agents there are. What is shown: V_k alone is no barrier, and with N agents V stays below a few",
        "times c_N down to slacks where a centre is a rounding error from the wall. What is not shown: whether",
        "inf V -> inf at all (only upper bounds). If it does, {V <= V(0)} stays a positive distance from the",
        "boundary and V' <= 0 keeps continuous-time solutions inside (claim 5), with a margin that is not",
        "usable: bounded V gives s >= (c_N / V)^(1 / b_N) at best, which the table shows vanishing with N. So",
        "V gives no sampled-time step bound dt <= f(V0, N, v, w_max) that keeps the region; the gate checks the",
        "slack at every recorded sample of every run (`claims.state_constraint`), an observation about those",
        "runs, not an invariant.",
        "",
        "## 3. V' <= 0 (eq. 14)",
        f"* Continuous time, at every sample of every run: {_prop(report, 'blf_invariance', ref)}; the",
        f"  scenario suite ({n_scen} runs of the reference controllers) checks `claims.blf_descent` at every",
        f"  sample of each (V_dot <= {C.V_DOT_RTOL:g} max(V(0), D) / dt, V <= V(0) + V_tol), "
        f"{int(_broken(blf_scen, 'blf_descent').sum()) if n_scen else 0} with a violation.",
    ]
    return lines


def _claims_sampling_to_4(c: ClaimsContext) -> list[str]:
    """claims.md: section 3 (sampled time) and 4 (the argument)."""
    crit, crit_ok, ev, smp = c.crit, c.crit_ok, c.ev, c.smp
    lines: list[str] = []
    if smp:
        sg, sm = smp["sign"], smp["sigmoid"]
        lines += [
            f"* Sampled time (zero-order hold, dt = 0.05 s, paper scenario, 100 s, *stored*): V **rose at "
            f"{100 * sg['rise_fraction']:.0f}% of the steps** with sign switching",
            f"  (largest single rise {sg['max_rise']:.3g}; V {sg['V0']:.4g} -> {sg['V_end']:.3g}) and at "
            f"{100 * sm['rise_fraction']:.0f}% with the authors' sigmoid switching (eps = 2; V -> {sm['V_end']:.3g}).",
            "* The derived tolerance: over a held step V changes by V_dot dt + R with",
            "  abs(R) <= dt sum_k abs(z_k') (abs(Delta g_k) + abs(g_k) abs(u_k) dt/2) (`coverage_ctrl.simulate`);",
            f"  the measured remainder is at most {sg['allowance_ratio']:.2f} (sign) and "
            f"{sm['allowance_ratio']:.2f} (sigmoid) of it, and V - V_tol",
            "  never rises (`tests/test_simulation.py`, property `blf_invariance`).",
        ]
    else:
        lines.append(f"* Sampled time: {_missing('sampling')}")
    lines += [
        "* The sign law has a discontinuous right-hand side: solutions are Filippov solutions and Lemma 2's",
        "  Lipschitz hypothesis fails; sign(0) = 0 is used here.",
        "",
        "## 4. Convergence to a CVT (III-C)",
        *(["**First, independent of the switching function: eq. (15) is false.** Minimising V from the paper "
           "run's final state (*stored*, "
           "`paper.experiments.v_critical_point`; re-checked now) ends at a point with",
           f"V = {crit['V']:.4g} > 0, abs(grad V) = {crit['grad_norm']:.2g} (finite differences: "
           f"{crit['grad_norm_fd']:.2g}) and max abs(z - C) = {crit['err_max']:.3g}: not a CVT.",
           f"V's Hessian there (finite differences) has eigenvalues in [{crit['hess_min_eig']:.3g}, "
           f"{crit['hess_max_eig']:.3g}]"
           + (" (all positive: a strict local minimum of V with V > 0, which V-descent cannot leave)."
              if crit["hess_min_eig"] > 0 else ".")
           + " With g_k = 0 for every k the law gives u = w0 and z' = 0:",
           "an equilibrium of the closed loop that is not a CVT: the barrier term abs(e)^2 grad(beta) / 2 balances",
           "beta (I - dC/dZ)^T e. It is the same point for every switching function s (g = 0 makes s(sigma) = 0),",
           "and states near it stay near it: convergence fails from an open set around it."] if crit_ok else
          ["Critical point of V away from a CVT: "
           + ("not confirmed by the re-check." if crit else _missing("v_critical"))]),
        "**Second, the sliding set.**",
        "With sigma_k = <g_k, e^{j theta_k}> and c_k = v_k gamma_k / abs(w0_k), eq. (11) gives",
        "z_k' = -c_k s(sigma_k) e^{j theta_k} and theta_k' = w0_k + gamma_k sgn(w0_k) s(sigma_k). On sigma_k = 0 the",
        "Filippov solutions are z_k' = -c_k lambda_k e^{j theta_k}, theta_k' = w0_k + gamma_k sgn(w0_k) lambda_k with",
        "lambda_k in [-1, 1]; along them V' = -sum_k c_k lambda_k sigma_k = 0 identically, while g_k != 0.",
        "**Attractiveness.** For one agent, let kappa = e^T (d^2V/dz_k^2) e / abs(g_k) be the curvature of V's",
        "level curve through z_k. With the heading e = sgn(w0) J g/abs(g) (J: rotation by +90 degrees),",
        "sigma' = 0 needs lambda = -abs(w0) / (c kappa + gamma), admissible iff **c kappa >= abs(w0) - gamma**, and",
        "then sigma sigma' < 0 on both sides: the surface attracts and the centre circles C on a level curve of V",
        "for ever. For the opposite heading the condition is c kappa >= abs(w0) + gamma.",
        "**What it implies.** For gamma >= abs(w0) (the authors' gamma_rel = 1; agents 1 and 2 of the paper",
        "scenario) the condition holds on every convex level curve: no gain of that size gives convergence in",
        "continuous time. For gamma < abs(w0) it holds where the level curve is tight enough,",
        "kappa >= (abs(w0) - gamma) / c: for near-circular level curves (kappa ~ 1/abs(z - C)) within about",
        "v gamma / (abs(w0) (abs(w0) - gamma)) of the centroid, i.e. close to the CVT, for every gamma > 0.",
        "**The proof.** LaSalle's principle needs the largest invariant set in {V' = 0}; the sliding motions",
        "above lie in it and are not CVTs. The paper's step to eq. (15) (grad V = 0 implies a CVT) does not",
        "follow from CVTs being V's global minima (V = 0 there): a critical point of V need not be a minimum,",
        "and the argument assumes the solution converges to an equilibrium, which is what is to be shown.",
        "**From which initial states.** Both failures hold on open sets of initial states, not from all: near the",
        "critical point above, and where the sliding condition holds with the heading on its attractive side; from",
        "the opposite heading the same agent converges (the `opposite` row below). The fraction of starts from",
        "which convergence fails is not measured yet (the basin study is open), so no fraction is claimed here.",
        "**The capture radius.** For gamma < abs(w0) the condition says where sliding is admissible and attracts,",
        "not at which distance from C an agent coming from outside is caught; this analysis does not predict it.",
        "The ledger's earlier one-instant state (headings perpendicular to g at the paper's initial state)",
        "is no evidence: V' = 0 at one instant is allowed by LaSalle, and V keeps falling from there.",
        "",
        "**Experiment** (`paper.experiments.sliding_one_agent`, ran now: one agent in [0, 100]^2, v = 5,",
        "w0 = 0.5, w_max = 1, started on sigma = 0 at abs(z - C) = r; threshold = abs(w0) -+ gamma):",
        "",
        *_fmt_rows(_records(ev.get("sliding")), _SLIDING_COLS),
        "",
        f"Stored runs (*{LEDGER_COMMAND}*; figure `reports/ledger/sliding.png`): smaller dt, 10 s, and the paper",
        "scenario started 10 from its CVT with every heading on its attractive sliding surface:",
        "",
    ]
    return lines


def _claims_sliding_stored(c: ClaimsContext) -> list[str]:
    """claims.md: section 4 (the stored sliding runs and the paper run's residual)."""
    big, stored, why4 = c.big, c.stored, c.why4
    lines: list[str] = []
    slow = _records(stored.get("sliding_slow")) + _records(stored.get("sliding_paper"))
    lines += _fmt_rows(slow, _SLIDING_COLS) if slow else [_missing("sliding_slow / sliding_paper")]
    lines += [
        "",
        "Where the condition holds, abs(z - C) stays at its start and V's decay rate falls in proportion to dt:",
        "the convergence seen in simulation is a sampling effect that vanishes in continuous time. Where it",
        "fails (gamma = 0.4 abs(w0), r = 10), V falls at a rate independent of dt.",
        f"Verdict basis: {why4} (`ledger.convergence_verdict`: a case slides when abs(z - C) stays within 10%",
        "and the rate at the smallest dt is at most twice the rate at the largest scaled by their ratio).",
    ]
    if big:
        fin = big[0]
        lines += [
            f"The final residual of the paper run (dt = {fin['dt']:g} s, 400 s, *stored*): max abs(z - C) = "
            f"{fin['final_err_max']:.3g} for a chattering step of {fin['chatter_step']:.3g}; final state: "
            f"{fin['cvt_class']} ({fin.get('cvt_message', '')}; the critical point of V above lies near it).",
        ]
    lines += [
        "",
        "**Basin statistics** (*stored*, `python benchmarks/basin.py`, `coverage_ctrl.paper.basin_study`): each",
        "controller from the same seeded starts per scenario (uniform centres and headings; for the lab also",
        "starts within 100 and 300 mm of its 3 x 2 grid, a strict local minimum of H), each run over the",
        "scenario's horizon on the batch engine and its end classified by distance (`analysis.basin.classify_end`:",
        "a CVT by the Hessian of H, a critical point of V with no CVT at it, or not converged). The intervals",
        "are about this distribution of starts and these horizons only. \"Not converged\" includes states with a",
        "small residual that Newton's method could not take to a CVT within a tenth of a cell size (soft modes of",
        "H: the state is still moving along one), so it is an upper bound on runs that would never converge.",
        "",
        *basin_rows(c.stored.get("basin")),
    ]
    return lines


def _claims_state_to_9(c: ClaimsContext) -> list[str]:
    """claims.md: sections 5-9 up to the CVT evidence."""
    bad_scen, big, ev, first_break, mutant = c.bad_scen, c.big, c.ev, c.first_break, c.mutant
    n_scen, ref, report, smp = c.n_scen, c.ref, c.report, c.smp
    lines: list[str] = []
    lines += [
        "",
        "## 5. State constraint (III-D)",
        "* dt <= safe_dt (no centre moves more than 1% of the inradius per step): "
        f"{_prop(report, 'blf_invariance', ref)}.",
        f"* Scenario suite: {n_scen} runs (paper, lab, sim6, 20 seeded random), {bad_scen} with a violation.",
        "* The argument rests on claim 2, which is shown only in the weaker form above.",
        "* Beyond the margin (paper scenario, 400 s, *stored*):",
        "",
    ]
    if big:
        lines += _fmt_rows(big, [("dt", "dt [s]", "g"), ("dt_over_safe", "dt / safe_dt", ".3g"),
                                 ("status", "status", ""), ("min_slack", "min slack", ".4g")])
        lines += ["", (f"The constraint first breaks at dt = {first_break['dt']:g} s: {first_break['message']}."
                       if first_break else f"No break up to dt = {big[-1]['dt']:g} s on this scenario: the barrier's "
                       "margin is large here, but nothing proves it for sampled control.")]
    else:
        lines.append(_missing("large_dt"))
    lines += [
        "* Baselines: naive clipping leaves the region (`tests/test_simulation.py::"
        "test_naive_clipping_can_leave_the_region_where_the_blf_controller_does_not`).",
        "",
        "## 6. Input constraint (eq. 16)",
        f"* {_prop(report, 'input_bounds', ref)}; {mutant('gamma-above-eq16')}; abs(u_k) <= w_max_k (1 + "
        f"{C.INPUT_RTOL:g}) at every sample (`claims.input_bound`).",
        "* gamma >= abs(w0): u = w0 - gamma sign(w0) reaches 0 at gamma = abs(w0) and changes sign beyond, so the",
        "  heading stops turning"
        + (f": agent 1 of the paper scenario (gamma = abs(w0) = 0.25) had u = 0 at "
           f"{100 * smp['sign']['u_zero_fraction_agent1']:.0f}% of steps (*stored*); the" if smp else "; the"),
        "  authors' gamma_rel = 1 (lab, sim6) is exactly this case, where claim 4's sliding set attracts everywhere.",
        "  The bound itself still holds.",
        "",
        "## 7. Distributedness (III-B)",
        f"* {_prop(report, 'distributedness', ref)}: u_k is unchanged (to {C.DIST_RTOL:g}) when agents outside k's",
        "  two-hop neighbourhood move without changing it.",
        f"* {_prop(report, 'message_passing', ref)}: agents that hear only within R compute the centralised",
        "  inputs when R >= 2 max cell radius, and report every agent whose input is not guaranteed.",
        f"* {mutant('non-neighbour-state')}.",
        "",
        "## 8. The appendix formulas",
        f"* The printed dV_i/dz_k fails finite differences: relative error {ev['printed_error']:.3g} on the ledger's",
        "  fixed four-agent case (`paper.experiments.printed_error`, ran now); over the grid of",
        "  `tests/test_gradients.py` see that test (the error is case-dependent: no range quoted here is a bound).",
        f"* {mutant('printed-appendix-gradient')}; {mutant('printed-appendix-controller')}.",
        f"* The corrected derivatives: {_prop(report, 'finite_differences', ('core-math',))}.",
        "",
        "## 9. Which CVT",
        "At a CVT the Hessian of H is 2 M (I - dC/dZ) (`coverage_ctrl.cost_hessian`, checked against finite",
        "differences in `tests/test_cvt.py`); Newton on Z = C(Z) with the analytic centroid Jacobian refines a",
        "final state to the CVT near it (`coverage_ctrl.analysis.cvt.classify_state`).",
    ]
    return lines


def _claims_cvt_to_mutants(c: ClaimsContext) -> list[str]:
    """claims.md: section 9's evidence, 10 and the mutants."""
    blf_scen, mutant, n_scen, report, saddle = c.blf_scen, c.mutant, c.n_scen, c.report, c.saddle
    stored = c.stored
    lines: list[str] = []
    if saddle:
        lines.append(
            f"* Two agents on the unit square's diagonal CVT (ran now): V = {saddle['V']:.2g}, H = {saddle['H']:.4g} "
            f"against {saddle['H_min']:.4g} at the vertical split ({saddle['min_kind']}); the Hessian of H has "
            f"{saddle['negative_modes']} negative eigenvalue(s) (smallest {saddle['min_eig']:.3g} x 2 mean M): "
            f"a {saddle['kind']} where V = 0.")
    fin = _records(stored.get("cvt_final"))
    if fin:
        lines += ["* One swarm, five controllers, and BLF-sign on lab and sim6 (*stored*, figure "
                  "`reports/ledger/cvt_time.png`):", ""]
        lines += _fmt_rows(fin, [("controller", "controller", ""), ("scenario", "scenario", ""),
                                 ("final_H_over_best", "final H / best", ".3g"),
                                 ("cvt_class", "final state", ""), ("residual_over_cell", "residual / cell", ".2g"),
                                 ("cvt_negative_modes", "negative modes (-1: no CVT near)", "")])
    else:
        lines.append(f"* {_missing('cvt_final')}")
    live = blf_scen[blf_scen.status != "refused"] if n_scen and "status" in blf_scen else blf_scen
    live_values = live.liveness.astype(float) if len(live) and "liveness" in live else None
    lines += [
        "* The quality suite's classification of every run: `reports/bench/quality.csv` (`nox -s bench`).",
        "",
        "## 10. Liveness (claim 4 in a form a bounded run can check)",
        "Convergence (claim 4) is a limit, which no bounded run shows; `coverage_ctrl.analysis.claims.liveness` checks",
        f"progress instead, until the run is near a CVT (every centre within {C.LIVENESS_FLOOR:g} of a mean cell "
        f"radius of its centroid): overall, V <= {C.LIVENESS_FACTOR:g} V(0) at some sample in the last "
        f"{100 * C.LIVENESS_TAIL:.0f}% of the run; and in every window of {C.LIVENESS_WINDOW:g} of the scenario's "
        f"horizon (starting every {C.LIVENESS_STRIDE:g} window), a fall of the running minimum of V by at least "
        f"{C.LIVENESS_PROGRESS:g} of itself. A run that stops before its horizon fails.",
        (f"* Scenario suite: {len(live)} runs of the reference controllers, "
         f"{int(_broken(live, 'liveness').sum())} without progress; the largest value (> 1 fails) is "
         f"{float(live_values.max()):.6g}"
         + (f"; {int((~live.near_cvt.astype(bool)).sum())} never came near a CVT within the horizon"
            + (f" ({', '.join(sorted(set(map(str, live.scenario[~live.near_cvt.astype(bool)]))))})"
               if (~live.near_cvt.astype(bool)).any() else "")
            if "near_cvt" in live else "") + "."
         if live_values is not None and live_values.notna().any() else "* Scenario suite: not run."),
        *[f"* {mutant(k)}." for k in LIVENESS_MUTANTS],
        f"* What it shows: {_doc_paragraph(C.liveness, 'What it shows:')}",
        f"* What it cannot show: {_doc_paragraph(C.liveness, 'What it cannot show:')}",
        "",
        "## Mutants",
        "",
        "| mutant | caught | by |",
        "| --- | --- | --- |",
        *[f"| {m.mutant} | {'yes' if m.caught else '**no**'} | {m.by} |" for m in report.mutants],
        "",
    ]
    return lines


def write_claims(report: Any, evidence: dict[str, Any] | None = None) -> str:
    """Render claims.md from a :class:`~coverage_ctrl.verification.VerifyReport`.

    ``evidence`` is :func:`experiments`' dict (computed here when None): ``sliding``,
    ``barrier_wall``, ``printed_error``, ``cvt_saddle`` and ``stored`` (a dict of the stored slow
    tables, possibly empty).

    Examples
    --------
    The ledger of an empty report, with the instant experiments as evidence:

    >>> import pandas as pd
    >>> from coverage_ctrl.paper.experiments import barrier_wall, cvt_saddle_example, printed_error
    >>> from coverage_ctrl.verification.runner import VerifyReport
    >>> report = VerifyReport([], [], pd.DataFrame(), {"blf-sign"}, 1.0)
    >>> evidence = {"sliding": [], "barrier_wall": barrier_wall(), "printed_error": printed_error(),
    ...             "cvt_saddle": cvt_saddle_example(), "stored": {}, "v_critical": None}
    >>> write_claims(report, evidence).splitlines()[0]
    '# Claims ledger'
    """
    c = _claims_context(report, evidence)
    parts = (_claims_head_to_3, _claims_sampling_to_4, _claims_sliding_stored, _claims_state_to_9,
             _claims_cvt_to_mutants)
    return "\n".join(line for part in parts for line in part(c))


def replace_readme_block(path: str | Path, name: str, text: str) -> bool:
    """Replace the text between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` in ``path``.

    Returns False (and writes nothing) if the markers are absent. Written atomically.

    Parameters
    ----------
    path : path-like
        The Markdown file (a page under ``docs/``).
    name : str
        The block's marker name.
    text : str
        The block's new text.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = Path(d) / "README.md"
    ...     _ = f.write_text("intro\\n<!-- runs:begin -->\\nold\\n<!-- runs:end -->\\n", encoding="utf-8")
    ...     replace_readme_block(f, "runs", "| new | table |"), readme_block(f, "runs")
    ...     replace_readme_block(f, "other", "x")
    (True, '| new | table |')
    False
    """
    path = Path(path)
    src = path.read_text(encoding="utf-8")
    pat = re.compile(rf"(<!-- {re.escape(name)}:begin -->\n)(?:.*?\n)?(<!-- {re.escape(name)}:end -->)", re.S)
    if not pat.search(src):
        return False
    write_text(path, pat.sub(lambda m: m.group(1) + text + "\n" + m.group(2), src))
    return True


def _v_text(v: float) -> str:
    """``V`` at a CVT for prose: below :data:`V_ZERO_ATOL` it is rounding (its digits change with
    any change to the geometry's arithmetic), so the bound is printed, not the digits."""
    return f"abs(V) < {V_ZERO_ATOL:g}" if abs(v) < V_ZERO_ATOL else f"V = {v:.2g}"


def readme_block(path: str | Path, name: str) -> str | None:
    """The text between the ``name`` markers of ``path`` (None if absent).

    Parameters
    ----------
    path : path-like
        The Markdown file.
    name : str
        The block's marker name.

    Examples
    --------
    The claims table of the docs' ledger page is such a block (``tests/test_ledger.py`` checks
    it against the stored experiments; ``benchmarks/doc_blocks.py`` says which page holds
    which block):

    >>> readme_block("docs/ledger.md", "claims-table").splitlines()[0]
    '| claim | verdict |'
    >>> readme_block("docs/ledger.md", "no-such-block") is None
    True
    """
    src = Path(path).read_text(encoding="utf-8")
    m = re.search(rf"<!-- {re.escape(name)}:begin -->\n(?:(.*?)\n)?<!-- {re.escape(name)}:end -->", src, re.S)
    return (m.group(1) or "") if m else None


def readme_claims_table(stored: dict[str, Any]) -> str:
    """The claims-at-a-glance table of docs/ledger.md, from the stored slow experiments and the instant ones.

    Examples
    --------
    Without stored experiments, the rows that need them say so:

    >>> lines = readme_claims_table({}).splitlines()
    >>> lines[:3]
    ['| claim | verdict |', '| --- | --- |', '| V positive definite | holds |']
    >>> any("stored sliding runs missing" in line for line in lines)
    True
    """
    smp = _sampling_rows(stored)
    big = _records(stored.get("large_dt"))
    slow = _records(stored.get("sliding_slow"))
    fin = _records(stored.get("cvt_final"))
    bmin = _records(stored.get("barrier_min"))
    wall = barrier_wall()
    saddle = cvt_saddle_example()
    err = printed_error()
    rows = ["| claim | verdict |", "| --- | --- |", "| V positive definite | holds |"]
    b = (f"**fails** as stated: a centre at its own centroid at slack {wall[-1]['slack']:g} has "
         f"V_k = {wall[-1]['V_1']:.1g}")
    growth = _records(stored.get("barrier_growth"))
    if bmin and growth:
        n_max = max(int(r["n"]) for r in bmin)
        worst = min((r for r in bmin if int(r["n"]) == n_max), key=lambda r: r["slack"])
        fit = next(r for r in growth if int(r["n"]) == n_max)
        b += (f"; with {n_max} agents, V = {worst['min_V_found']:.2g} with one centre at slack {worst['slack']:g} "
              f"(the smallest V found grows like s^-{fit['b_fit']:.2g} over s = "
              f"{fit['fit_slacks'].replace(' ', ', ')}; "
              f"the derived asymptote s^-1/(2^N - 1) = s^-{fit['b_derived']:.2g} is not reached there)")
    rows.append(f"| barrier property (Lemma 2) | {b} |")
    if smp:
        rows.append(f"| V' <= 0 (eq. 14) | holds in continuous time; **fails** step by step under sampled sign "
                    f"switching (paper scenario, first 100 s: V rises at {100 * smp['sign']['rise_fraction']:.0f}% "
                    "of the steps), holds up to a derived O(dt) allowance |")
    a = [r for r in slow if r["predicted_sliding"] and r["orientation"] == 1]
    if a:
        case = a[0]["case"]
        rs = sorted((r for r in a if r["case"] == case), key=lambda r: -r["dt"])
        rates = ", ".join(f"{r['rate_per_s']:.2g}" for r in rs)
        dts = ", ".join(f"{r['dt']:g}" for r in rs)
        conv = (f"**fails** in continuous time: Filippov sliding on sigma_k = 0 (V' = 0, g_k != 0) attracts when "
                f"c kappa > abs(w0) - gamma, so always for gamma >= abs(w0); one agent on it ({case}): V decays at "
                f"{rates} per s for dt = {dts} s, roughly in proportion to dt")
    else:
        conv = "see claims.md (stored sliding runs missing)"
    crit = _records(stored.get("v_critical"))
    if crit:
        c = crit[0]
        kind = "strict local minimum" if c["hess_min_eig"] > 0 else "critical point"
        conv = (f"**fails**, first because eq. (15) is false: near the paper run's end V has a {kind} that is no "
                f"CVT (V = {c['V']:.2g}, abs(grad V) = {c['grad_norm']:.1g}, max abs(z - C) = {c['err_max']:.2f}), "
                "an equilibrium of the closed loop for every switching function; then "
                + conv.replace("**fails** in continuous time: ", "in continuous time ")
                + "; both from open sets of initial states, not from all")
    basin = stored.get("basin")
    if basin is not None and len(basin):
        parts = []
        for scen in dict.fromkeys(basin.scenario):
            sh = _basin_shares(basin, "blf-sign", scen, _AT_CVT)
            if sh.runs:
                parts.append(f"{scen} {100 * (1 - sh.share):.0f}% [{100 * (1 - sh.high):.0f}%, "
                             f"{100 * (1 - sh.low):.0f}%]")
        if parts:
            conv += ("; measured: blf-sign is not at a CVT at the end of the scenario's horizon from "
                     + ", ".join(parts) + " of seeded starts (Wilson 95%; basin.csv; not converged counted as not "
                     "at a CVT)")
    rows.append(f"| convergence to a CVT (LaSalle, III-C) | {conv} |")
    if big:
        brk = next((r for r in big if not StatusCode(r["status"]).is_successful), None)
        rows.append("| state constraint (III-D) | holds in continuous time if inf V -> inf (not shown, see above); V "
                    "gives no usable sampled-time step bound, so the gate checks the slack at every sample; on the "
                    "paper scenario it "
                    + (f"breaks at dt = {brk['dt']:g} s |" if brk
                       else f"does not break up to dt = {big[-1]['dt']:g} s |"))
    rows.append("| input constraint (eq. 16) | holds; at gamma = abs(w0) (the authors' own setting) the heading stops "
                "turning |")
    rows.append("| distributedness (III-B) | holds: two-hop information through one-hop messages |")
    rows.append(f"| appendix derivatives | **fail** finite differences (relative error {err:.2f} on the ledger's "
                "four-agent case, see below for the grid); corrected ones agree to 1e-9 |")
    blf = [r for r in fin if str(r["controller"]).startswith("blf")]
    extra = ""
    if blf:
        extra = "; stored BLF runs end at H / best = " + ", ".join(
            f"{r['final_H_over_best']:.2f} ({r['controller']}, {r['scenario']}: {r['cvt_class']})" for r in blf)
    rows.append(f"| optimal coverage (a local minimum of H) | **fails**: V = 0 at every CVT, saddles included "
                f"(2 agents in a square: a {saddle['kind']} with {_v_text(saddle['V'])}){extra} |")
    return "\n".join(rows)


#: The appendix table's rows: (label, blf_gradient variant).
APPENDIX_VARIANTS = (
    ("`(q - z_k)` for `(z_k - q)` in Du's `dC_i/dz_k` (the off-diagonal Jacobian's sign)", ("jacobian-sign",)),
    ("`(I - J) e` (the `⊙` operator) where `(I - J)^T e` belongs", ("operator",)),
    ("`- abs(e)^2 g / 2` where the barrier term is `+ abs(e)^2 g / 2`", ("barrier-sign",)),
    ("all three: the printed appendix", "printed"),
    ("none: the corrected derivative", "corrected"),
)


def appendix_errors(tess: Any, fd_v: Any) -> dict[str, float]:
    """Relative error against finite differences ``fd_v`` (shape (N, N, 2)) of each
    :data:`APPENDIX_VARIANTS` row's ``dV_i/dz_k`` on ``tess``.

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> from coverage_ctrl.analysis.checks import fd_blf_gradient
    >>> box, z = Region.rectangle(0, 0, 2, 1), [(0.4, 0.5), (1.5, 0.5)]
    >>> err = appendix_errors(tessellate(z, box), fd_blf_gradient(z, box))
    >>> len(err) == len(APPENDIX_VARIANTS), err["none: the corrected derivative"] < 1e-8
    (True, True)
    >>> err["all three: the printed appendix"] > 0.1   # the printed formulas are wrong
    True
    """
    return {label: float(checks.compare(blf_gradient(tess, variant=variant).to_dense(), fd_v).error)
            for label, variant in APPENDIX_VARIANTS}


def appendix_table(frame: Any) -> str:
    """The appendix table of docs/ledger.md from ``reports/ledger/appendix.csv`` (one row per grid case and
    variant: ``region, density, n, variant, error``).

    Examples
    --------
    >>> import pandas as pd
    >>> frame = pd.DataFrame([{"region": "square", "density": "uniform", "n": 3, "variant": label, "error": 0.5}
    ...                       for label, _ in APPENDIX_VARIANTS])
    >>> lines = appendix_table(frame).splitlines()
    >>> len(lines), lines[2].endswith("| 0.5 (0.5 - 0.5) | - |")   # 2 header lines, 5 variants, a note
    (9, True)
    >>> lines[-1].startswith("Over 1 cases: regions square; N = 3")
    True
    """
    lines = ["| deviation (alone) | uniform density: median (min - max) | Gaussian mixtures: median (min - max) |",
             "| --- | --- | --- |"]
    for label, _ in APPENDIX_VARIANTS:
        cells = []
        for density in ("uniform", "gmm"):
            e = frame[(frame.variant == label) & (frame.density == density)].error
            cells.append(f"{e.median():.3g} ({e.min():.3g} - {e.max():.3g})" if len(e) else "-")
        lines.append(f"| {label} | {cells[0]} | {cells[1]} |")
    cases = frame.drop_duplicates(["region", "density", "n"])
    lines.append("")
    lines.append(f"Over {len(cases)} cases: regions {', '.join(sorted(frame.region.unique()))}; "
                 f"N = {', '.join(str(int(n)) for n in sorted(frame.n.unique()))}; relative error "
                 "`max abs(analytic - fd) / max abs(fd)` against fourth-order central differences "
                 "(`reports/ledger/appendix.csv`, regenerated by `python benchmarks/appendix.py`).")
    return "\n".join(lines)


def _blf(controller: str) -> bool:
    return str(controller).startswith("blf")


def simulation_table(frame: Any) -> str:
    """The "What the runs show" table of docs/controllers.md from ``reports/ledger/simulation_runs.csv`` (rows of
    :func:`~coverage_ctrl.paper.experiments.simulation_runs`). The V-descent columns are
    the BLF law's claim (eq. 14) and are left empty (``-``) for other controllers.

    Examples
    --------
    >>> from coverage_ctrl.paper.experiments import simulation_runs
    >>> rows = simulation_runs(runs=(("paper", 0, "blf-sign", 1.0), ("paper", 0, "naive-clip(0.01)", 1.0)))
    >>> lines = simulation_table(rows).splitlines()
    >>> len(lines), [line.split(" | ")[1] for line in lines[2:4]]
    (6, ['blf-sign', 'naive-clip(0.01)'])
    >>> lines[2].endswith(" - |"), lines[3].endswith("| - | - | - |")   # the V columns are the BLF law's only
    (False, True)
    >>> "| 0% |" in lines[2]   # V never rose
    True
    """
    lines = ["| scenario | controller | dt [s] | T [s] | status | V(0) -> V(T) | max abs(u) / w_max | min slack "
             "| final abs(z_k - C_k) | chattering step | steps where V rose | max rise of V - V_tol (/ V(0)) "
             "| max step remainder / allowance |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in _records(frame):
        done = StatusCode(r["status"]).is_successful
        status = r["status"] if done else f"**{r['status']}** at t = {r['t_end']:.3g} s"
        err = ", ".join(f"{float(e):.2f}" for e in str(r["final_err"]).split()) if done else "-"
        blf = _blf(r["controller"])
        cells = [r["scenario"], r["controller"], f"{r['dt']:g}", f"{r['duration']:g}", status,
                 f"{r['V0']:.4g} -> {r['V_end']:.2g}" if done else "-", f"{r['max_u_over_w_max']:.3g}",
                 f"{r['min_slack']:.2g}", err, f"{r['chatter_step']:.2g}",
                 f"{100 * r['rise_fraction']:.0f}%" if blf else "-",
                 f"{r['W_max_rise_over_V0']:.1g}" if blf else "-",
                 f"{r['allowance_ratio']:.2f}" if blf else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Written by `nox -s ledger` (`python benchmarks/ledger.py --only simulation_runs`) to "
              "`reports/ledger/simulation_runs.csv` (`paper.experiments.SIMULATION_RUNS`; each scenario's own dt)."]
    return "\n".join(lines)


def robot_log_summary(frame: Any) -> str:
    """The audit paragraph of docs/cli.md from ``reports/ledger/robot_log.csv`` (the row of
    :func:`~coverage_ctrl.paper.experiments.robot_log_audit`; lengths in the log's mm).

    Examples
    --------
    >>> robot_log_summary(None)
    '*`reports/ledger/robot_log.csv` not found: run `nox -s ledger (python benchmarks/ledger.py)` to produce it.*'
    """
    recs = _records(frame)
    if not recs:
        return _missing("robot_log")
    r = recs[0]
    return (f"On the authors' log ({r['frames']} frames, {r['frames_checked']} checked, {r['robots']} robots; "
            f"verdict {r['verdict']}): recomputed centroids match the logged ones to a median "
            f"{r['centroid_err_median']:.2g} mm (per robot {r['centroid_err_robot_median_min']:.2g}-"
            f"{r['centroid_err_robot_median_max']:.2g} mm, max {r['centroid_err_max']:.2g} mm); `|W|` peaks at "
            f"{r['u_max_log_unit']:g} {r['omega_unit']} = {r['u_max_rad_s']:.3g} rad/s against the bound "
            f"{r['w_max_rad_s']:g} rad/s; min slack {r['min_slack']:.3g} mm. The robots' own V **rose in "
            f"{int(r['rises'])} of {int(r['transitions'])} frame transitions** (largest rise {r['max_rise']:.2g}), "
            f"though it fell from {r['V_first']:.6g} to {r['V_last']:.2g} overall "
            "(`reports/ledger/robot_log.csv`, written by `nox -s ledger` when `../shared/data/robot-log-1.log` "
            "is present).")
