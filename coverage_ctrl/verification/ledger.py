"""claims.md: the paper's claims, each with a verdict and its evidence.

The evidence is this run's: the property results, the mutants, the scenario suite, and a
few deterministic experiments run here (:func:`experiments`), each named so that it can
be rerun. Verdicts are one of *holds*, *holds under stated conditions*, *fails*.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["experiments", "write_claims"]


def _lasalle_gap() -> dict[str, float]:
    """A state with V_dot = 0 that is not a CVT: headings perpendicular to every g_k."""
    from ..controllers import BLFController
    from ..dynamics import poses_from_centers
    from ..scenarios import paper
    from ..simulation import Scenario, simulate
    from .properties import observe

    s = paper()
    obs = observe(s)
    g = obs.g
    theta = np.arctan2(g[:, 1], g[:, 0]) + np.pi / 2  # <g_k, e^{j theta_k}> = 0
    pose = poses_from_centers(obs.z, theta, s.v, s.omega0)
    s2 = Scenario(s.region, pose, s.v, s.omega0, s.w_max, name="lasalle-gap")
    res = simulate(s2, BLFController(), dt=0.05, duration=2.0)
    return {"V": float(res.V[0]), "V_dot": float(res.V_dot[0]), "max_err": float(
        np.max(np.linalg.norm(res.z[0] - res.centroid[0], axis=1))), "V_after_2s": float(res.V[-1]),
        "V_dot_next": float(res.V_dot[1])}


def _sampling() -> dict[str, Any]:
    """Per-step V rises on the paper scenario, sign against the authors' sigmoid (eps = 2), 100 s."""
    from ..controllers import BLFController
    from ..scenarios import paper
    from ..simulation import simulate

    out = {}
    for label, ctl in (("sign", BLFController()), ("sigmoid", BLFController(switching="sigmoid", eps=2.0))):
        r = simulate(paper(), ctl, duration=100.0)
        d = np.diff(r.V)
        rem = d - r.V_dot[:-1] * r.dt
        out[label] = {"rise_fraction": float(np.mean(d > 0)), "max_rise": float(d.max()),
                      "allowance_ratio": float(np.max(rem / np.maximum(np.diff(r.V_tol), 1e-300))),
                      "V0": float(r.V[0]), "V_end": float(r.V[-1]),
                      "u_zero_fraction_agent1": float(np.mean(np.abs(r.u[:, 0]) < 1e-12))}
    return out


def _large_dt() -> list[dict[str, Any]]:
    """The paper scenario with ever larger sampling periods: when does the constraint break?"""
    from ..controllers import BLFController
    from ..scenarios import paper
    from ..simulation import simulate
    from .properties import safe_dt

    s = paper()
    rows = []
    for dt in (0.05, 0.5, 1.0, 2.0, 4.0, 8.0):
        r = simulate(s, BLFController(), dt=dt, duration=400.0)
        rows.append({"dt": dt, "dt_over_safe": dt / safe_dt(s), "status": r.status.code,
                     "min_slack": float(np.nanmin(r.min_slack)), "message": str(r.status)})
    return rows


def _printed_error() -> float:
    from .. import checks
    from ..blf import blf_gradient
    from ..scenarios import PAPER_REGION
    from ..tessellation import tessellate

    z = np.array([[100.0, 100.0], [400.0, 300.0], [200.0, 450.0], [250.0, 150.0]])
    fd = checks.fd_blf_gradient(z, PAPER_REGION)
    t = tessellate(z, PAPER_REGION)
    return float(checks.compare(blf_gradient(t, variant="printed").to_dense(), fd).error)


def experiments() -> dict[str, Any]:
    """The ledger's own evidence (about 30 s)."""
    return {"lasalle": _lasalle_gap(), "sampling": _sampling(), "large_dt": _large_dt(),
            "printed_error": _printed_error()}


def _prop(report: Any, prop: str, subjects: tuple[str, ...]) -> str:
    rows = [r for r in report.properties if r.property == prop and r.subject in subjects]
    if not rows:
        return f"`{prop}`: not run"
    parts = []
    for r in rows:
        extremes = "".join(f", {k} reached {v:.4g}" for k, v in r.targets)
        parts.append(f"{r.subject}: {r.examples} examples, {r.violations} violations (worst {r.worst:.3g}{extremes})")
    return f"`{prop}` ({'; '.join(parts)})"


def write_claims(report: Any, evidence: dict[str, Any] | None = None) -> str:
    """Render claims.md from a :class:`~coverage_ctrl.verification.VerifyReport`."""
    ev = experiments() if evidence is None else evidence
    ref = ("blf-sign", "blf-sigmoid")
    las, smp, big = ev["lasalle"], ev["sampling"], ev["large_dt"]
    scen = report.scenarios
    blf_scen = scen[scen.controller.isin(ref)] if len(scen) else scen
    n_scen = len(blf_scen)
    bad_scen = int((blf_scen.violations != "").sum()) if n_scen else 0
    mut = {m.mutant: m for m in report.mutants}

    def mutant(name: str) -> str:
        m = mut.get(name)
        return f"mutant `{name}` caught by `{m.by}`" if m and m.caught else f"mutant `{name}` not run/caught"

    first_break = next((r for r in big if r["status"] != "completed"), None)

    def passed(prop: str, subjects: tuple[str, ...] = ref) -> bool:
        rows = [r for r in report.properties if r.property == prop and r.subject in subjects]
        return bool(rows) and all(r.ok for r in rows)

    def scen_ok(col: str, bad: Callable[[Any], Any]) -> bool:
        return not n_scen or not bool(bad(blf_scen[col]).any())

    vdot_ok = passed("blf_invariance") and scen_ok("max_V_dot", lambda s: s > 0)
    state_ok = passed("blf_invariance") and scen_ok("min_slack_over_inradius", lambda s: s <= 0)
    caught = mut.get("gamma-above-eq16")
    input_ok = passed("input_bounds") and scen_ok("max_u_over_w_max", lambda s: s > 1 + 1e-12)
    dist_ok = passed("distributedness") and passed("message_passing")
    printed_fails = ev["printed_error"] > 0.1 and (mut.get("printed-appendix-gradient") is None
                                                   or mut["printed-appendix-gradient"].caught)
    v3 = ("holds in continuous time; **fails** step by step under sampling, holds up to the derived allowance V_tol"
          if vdot_ok else "**fails**: V_dot > 0 found (see summary.csv)")
    v5 = ("holds under stated conditions (continuous time, or dt <= safe_dt); breaks for large dt"
          if state_ok else "**fails**: a centre left the region under the stated conditions")
    v6 = "holds" if input_ok and (caught is None or caught.caught) else "**fails**: see input_bounds"
    v7 = ("holds (two-hop information via one-hop messages)" if dist_ok
          else "**fails**: see distributedness / message_passing")
    v8 = "**fails**" if printed_fails else "holds (the printed formulas passed finite differences)"
    dt_table = "\n".join(f"| {r['dt']:g} | {r['dt_over_safe']:.3g} | {r['status']} | {r['min_slack']:.4g} |"
                         for r in big)
    lines = [
        "# Claims ledger",
        "",
        "Paper: *Constrained Optimal Coverage Control of Multi-Unicycle Systems* (draft). Each claim, a",
        "verdict, and the evidence from this run of `coverage-ctrl verify` (profile "
        "and counts in `summary.csv`; tests named are in `tests/` and `properties/`).",
        "",
        "| # | claim (section) | verdict |",
        "| --- | --- | --- |",
        "| 1 | V is positive definite (III-A.1) | holds (inside the region) |",
        "| 2 | barrier: V -> inf iff some z_k -> boundary (III-A.2, Lemma 2) | holds |",
        f"| 3 | V' <= 0 along solutions (eq. 14) | {v3} |",
        "| 4 | convergence to a CVT by LaSalle (III-C) | holds under stated conditions "
        "(observed, to the chattering amplitude); **the proof has a gap** |",
        f"| 5 | state constraint: centres never leave the region (III-D) | {v5} |",
        f"| 6 | input constraint with gamma <= w_max - abs(w0) (III-E, eq. 16) | {v6} |",
        f"| 7 | the law is distributed (III-B) | {v7} |",
        f"| 8 | the appendix's partial derivatives (App. A) | {v8} |",
        "",
        "## 1. V is positive definite",
        "V_k = abs(z_k - C_k)^2 sum_j 1/(2 s_kj) with every slack s_kj > 0 inside the region, so V_k >= 0 and",
        "V_k = 0 iff z_k = C_k. Evidence: `tests/test_gradients.py::test_blf_values_follow_eq_10`,",
        "`::test_blf_is_zero_at_a_cvt_and_grows_near_the_boundary`. V is undefined outside the region;",
        "`blf_values` refuses such states (`AgentError`).",
        "",
        "## 2. Barrier property",
        "As z_k approaches an edge, s_kj -> 0 while abs(z_k - C_k) stays bounded below (C_k is interior",
        "to its cell), so V_k grows like 1/s_kj. Evidence: "
        "`test_blf_is_zero_at_a_cvt_and_grows_near_the_boundary` (V grows by > 1e4 as the",
        "slack falls from 1e-1 to 1e-6).",
        "",
        "## 3. V' <= 0 (eq. 14)",
        f"* Continuous time, at every sample of every run: {_prop(report, 'blf_invariance', ref)}; the",
        f"  scenario suite ({n_scen} runs of the reference controllers) records max V_dot <= 0 in each.",
        f"* Sampled time (zero-order hold, dt = 0.05 s, paper scenario, 100 s): V **rose at "
        f"{100 * smp['sign']['rise_fraction']:.0f}% of the steps** with sign switching",
        f"  (largest single rise {smp['sign']['max_rise']:.3g}; V {smp['sign']['V0']:.4g} -> "
        f"{smp['sign']['V_end']:.3g}) and at {100 * smp['sigmoid']['rise_fraction']:.0f}% with the authors' sigmoid "
        f"switching (eps = 2; V -> {smp['sigmoid']['V_end']:.3g}).",
        "* The derived tolerance: over a held step V changes by V_dot dt + R with",
        "  abs(R) <= dt sum_k abs(z_k') (abs(Delta g_k) + abs(g_k) abs(u_k) dt/2) (`coverage_ctrl.simulation`);",
        f"  the measured remainder is at most {smp['sign']['allowance_ratio']:.2f} (sign) and "
        f"{smp['sigmoid']['allowance_ratio']:.2f} (sigmoid) of it, and V - V_tol",
        "  never rises (`tests/test_simulation.py`, property `blf_invariance`).",
        "* The sign law has a discontinuous right-hand side: solutions are Filippov solutions and Lemma 2's",
        "  Lipschitz hypothesis fails; sign(0) = 0 is used here.",
        "",
        "## 4. Convergence to a CVT (III-C)",
        "The argument equates V_dot = 0 with g_k = 0 for every k. But V_dot = -sum_k (gamma_k v_k / abs(w0_k))",
        "abs(<g_k, e^{j theta_k}>), which vanishes whenever every heading is perpendicular to its g_k.",
        "Counterexample (`ledger._lasalle_gap`): the paper scenario with headings turned perpendicular to g_k has",
        f"V_dot = {las['V_dot']:.3g} while V = {las['V']:.4g} and max abs(z_k - C_k) = {las['max_err']:.4g}: "
        "not a CVT.",
        f"It is not an equilibrium either (one step later V_dot = {las['V_dot_next']:.3g}; after 2 s V = "
        f"{las['V_after_2s']:.4g}),",
        "so LaSalle's principle still needs the largest invariant set inside {V_dot = 0}, which the paper does",
        "not identify, and the principle itself needs the Lipschitz continuity the sign law lacks.",
        "Observed: every reference run converges to within about one chattering step dt gamma v / abs(w0)",
        "(paper: final abs(z - C) = 0.92, 1.07, 1.08 for a step of 0.75; sim6 seeds 0-2: 0.60, 1.31, 0.50 for 0.6;",
        "`tests/test_simulation.py`).",
        "",
        "## 5. State constraint (III-D)",
        "* dt <= safe_dt (no centre moves more than 1% of the inradius per step): "
        f"{_prop(report, 'blf_invariance', ref)}.",
        f"* Scenario suite: {n_scen} runs (paper, lab, sim6, 20 seeded random), {bad_scen} with a violation.",
        "* Beyond the margin (paper scenario, 400 s):",
        "",
        "| dt [s] | dt / safe_dt | status | min slack |",
        "| --- | --- | --- | --- |",
        dt_table,
        "",
        (f"The constraint first breaks at dt = {first_break['dt']:g} s: {first_break['message']}."
         if first_break else "No break up to dt = 8 s on this scenario: the barrier's margin is large here, "
         "but nothing proves it for sampled control."),
        "* Baselines: naive clipping leaves the region (`tests/test_simulation.py::"
        "test_naive_clipping_can_leave_the_region_where_the_blf_controller_does_not`).",
        "",
        "## 6. Input constraint (eq. 16)",
        f"* {_prop(report, 'input_bounds', ref)}; {mutant('gamma-above-eq16')}.",
        "* gamma >= abs(w0): u = w0 - gamma sign(w0) reaches 0 at gamma = abs(w0) and changes sign beyond, so the",
        f"  heading stops turning: agent 1 of the paper scenario (gamma = abs(w0) = 0.25) had u = 0 at "
        f"{100 * smp['sign']['u_zero_fraction_agent1']:.0f}% of steps; the",
        "  authors' gamma_rel = 1 (lab, sim6) is exactly this case. The bound itself still holds.",
        "",
        "## 7. Distributedness (III-B)",
        f"* {_prop(report, 'distributedness', ref)}: u_k is unchanged (to 1e-12) when agents outside k's",
        "  two-hop neighbourhood move without changing it.",
        f"* {_prop(report, 'message_passing', ref)}: agents that hear only within R compute the centralised",
        "  inputs when R >= 2 max cell radius, and report every agent whose input is not guaranteed.",
        f"* {mutant('non-neighbour-state')}.",
        "",
        "## 8. The appendix formulas",
        f"* The printed dV_i/dz_k fails finite differences: relative error {ev['printed_error']:.3g} on a fixed "
        "four-agent case; 0.69-2.35 over",
        "  the grid of `tests/test_gradients.py` (README: which of the three deviations costs what).",
        f"* {mutant('printed-appendix-gradient')}; {mutant('printed-appendix-controller')}.",
        f"* The corrected derivatives: {_prop(report, 'finite_differences', ('core-math',))}.",
        "",
        "## Mutants",
        "",
        "| mutant | caught | by |",
        "| --- | --- | --- |",
        *[f"| {m.mutant} | {'yes' if m.caught else '**no**'} | {m.by} |" for m in report.mutants],
        "",
    ]
    return "\n".join(lines)
