"""Run properties against subjects, mutants and the scenario suite; write the verdicts.

``run_property`` drives a property's strategy with Hypothesis (``hypothesis.target`` on
each outcome's targets), counts examples and violations, keeps the worst value and,
when something failed, asks Hypothesis for a *minimal* counterexample with ``find``.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import find, given, settings, target
from hypothesis.errors import NoSuchExample, Unsatisfiable

from .._atomic import write_csv, write_text
from .._progress import Progress
from ..controllers import BLFController, CBFFilter, LloydIntegrator, NaiveClip, UnsaturatedUnicycle
from ..region import Region
from ..simulation import simulate
from .mutants import MUTANTS
from .profiles import register_profiles
from .properties import PROPERTIES, Property, Subject, describe

__all__ = [
    "BASELINES",
    "REFERENCE",
    "MutantResult",
    "PropertyResult",
    "VerifyReport",
    "load_controller",
    "run_mutants",
    "run_property",
    "run_subject",
    "scenario_suite",
    "verify",
]

REFERENCE: dict[str, Subject] = {s.name: s for s in (
    Subject("core-math", reference=True, note="tessellation, centroid Jacobian, BLF gradient"),
    Subject("blf-sign", controller=BLFController, reference=True, note="eq. (11), sign switching"),
    Subject("blf-sigmoid", controller=partial(BLFController, switching="sigmoid", eps=1e-3),
            reference=True, note="eq. (11), s(x) = x / (|x| + eps)"),
)}
BASELINES: dict[str, Subject] = {s.name: s for s in (
    Subject("naive-clip", controller=partial(NaiveClip, 1.0), note="predecessor's law clipped to +-w_max"),
    Subject("unsaturated", controller=partial(UnsaturatedUnicycle, 1.0), note="predecessor [3], no bound"),
    Subject("lloyd", controller=partial(LloydIntegrator, 1.0), note="integrator Lloyd, eq. (9)"),
    Subject("cbf-predecessor", controller=lambda: CBFFilter(NaiveClip(1.0)), note="predecessor's law, CBF filter"),
)}


@dataclass(frozen=True)
class PropertyResult:
    """One property on one subject."""

    property: str
    subject: str
    examples: int
    violations: int
    worst: float
    worst_detail: str
    counterexample: str | None
    seconds: float
    targets: tuple[tuple[str, float], ...] = ()  # the extreme each hypothesis.target label reached

    @property
    def ok(self) -> bool:
        return self.violations == 0


@dataclass(frozen=True)
class MutantResult:
    mutant: str
    caught: bool
    by: str
    detail: str


def _settings(profile: str, max_examples: int | None) -> settings:
    register_profiles()
    base = settings.get_profile(profile)
    return settings(base, max_examples=max_examples or base.max_examples)


def run_property(prop: Property, subject: Subject, *, profile: str = "ci",
                 max_examples: int | None = None, minimise: bool = True) -> PropertyResult:
    """Search ``prop``'s examples for a violation by ``subject``."""
    base = _settings(profile, None)
    n = max_examples or max(3, round(base.max_examples / prop.cost))
    stats: dict[str, Any] = {"examples": 0, "violations": 0, "worst": -np.inf, "detail": "", "first": None,
                             "targets": {}}
    start = time.perf_counter()

    def body(case: Any) -> None:
        out = prop.check(subject, case)
        stats["examples"] += 1
        for label, val in out.targets.items():
            if np.isfinite(val):
                target(float(val), label=label)
                stats["targets"][label] = max(stats["targets"].get(label, -np.inf), float(val))
        if (np.isfinite(out.value) and out.value > stats["worst"]) or not stats["detail"]:
            stats["worst"], stats["detail"] = out.value, out.detail
        if not out.ok:
            stats["violations"] += 1
            if stats["first"] is None:
                stats["first"] = (case, out)

    try:
        settings(base, max_examples=n)(given(prop.strategy)(body))()
    except Unsatisfiable:
        pass  # no valid example at all: reported as 0 examples
    counterexample = None
    if stats["first"] is not None:
        case, out = stats["first"]
        if minimise:
            failing: dict[int, Any] = {}  # the last failing case and its outcome, kept from inside find:

            def fails(c: Any) -> bool:  # re-checking outside Hypothesis would call assume() out of context
                o = prop.check(subject, c)
                if not o.ok:
                    failing.clear()
                    failing[id(c)] = (c, o)
                return not o.ok

            try:
                found = find(prop.strategy, fails, settings=settings(base, max_examples=max(n, 50), database=None))
                if id(found) in failing and failing[id(found)][0] is found:
                    case, out = failing[id(found)]
            except (NoSuchExample, Unsatisfiable):
                pass  # keep the first failure found
        counterexample = f"{out.detail} | example: {describe(case)}"
    return PropertyResult(prop.name, subject.name, stats["examples"], stats["violations"],
                          float(stats["worst"]), stats["detail"], counterexample, time.perf_counter() - start,
                          tuple(sorted(stats["targets"].items())))


def run_subject(subject: Subject, *, profile: str = "ci", properties: Iterable[str] | None = None,
                stop_at_first: bool = False, progress: Callable[[str], None] | None = None,
                minimise: bool = True) -> list[PropertyResult]:
    """Every applicable property on ``subject``."""
    out = []
    for name in properties or PROPERTIES:
        prop = PROPERTIES[name]
        if not prop.applies(subject):
            continue
        if progress:
            progress(f"{subject.name}: {prop.name}")
        res = run_property(prop, subject, profile=profile, minimise=minimise)
        out.append(res)
        if stop_at_first and not res.ok:
            break
    return out


def run_mutants(*, profile: str = "ci", progress: Callable[[str], None] | None = None) -> list[MutantResult]:
    """Run each mutant through the suite until one property catches it."""
    results = []
    for mutant in MUTANTS.values():
        found = run_subject(mutant, profile=profile, stop_at_first=True, progress=progress, minimise=False)
        bad = [r for r in found if not r.ok]
        results.append(MutantResult(mutant.name, bool(bad), bad[0].property if bad else "",
                                    bad[0].counterexample or "" if bad else
                                    f"survived {', '.join(r.property for r in found)}"))
    return results


def scenario_suite(controller_factory: Callable[[], Any], *, n_random: int = 20, quick: bool = False,
                   label: str = "controller", progress: bool = False) -> Any:  # -> DataFrame
    """Run a controller on paper, lab, sim6 and ``n_random`` seeded random scenarios.

    Each row: scenario, controller, status, steps, max |u| / w_max, smallest slack /
    inradius, max (V - V(0) - V_tol) / V(0), max V_dot, final max |z - C| relative to the
    diameter, and ``violations`` (a list of what failed).
    """
    import pandas as pd

    from .. import scenarios as sc

    horizon = 0.25 if quick else 1.0
    cases = [sc.paper(), sc.lab(0), sc.sim6(0)]
    shapes = [Region.rectangle(0, 0, 1, 1), sc.PAPER_REGION,
              Region.from_vertices([(0, 0), (10, 0.5), (11, 1.3), (0.6, 0.9)]),
              Region.from_vertices([(0, 0), (4, 0), (1, 3)])]
    for seed in range(n_random):
        region = shapes[seed % len(shapes)]
        n = 2 + seed % 7
        radius = 0.05 * region.diameter
        s = sc.random_scenario(region, n, seed, v=(0.5 * radius, radius), omega0=(0.4, 0.9), w_max=1.0,
                               signs="random", name=f"random-{seed}", dt=0.02, duration=60.0)
        cases.append(s)
    rows = []
    for s in cases:
        ctl = controller_factory()
        res = simulate(s, ctl, duration=s.duration * horizon, record_every=1, progress=progress)
        V0 = float(res.V[0])
        fin = np.isfinite(res.V)
        u = np.asarray(res.u)
        urat = float(np.nanmax(np.abs(u) / s.w_max[None, :])) if u.ndim == 2 else float("nan")
        row = {
            "scenario": s.name, "controller": label, "status": res.status.code, "steps": len(res.t) - 1,
            "max_u_over_w_max": urat,
            "min_slack_over_inradius": float(np.nanmin(res.min_slack)) / s.region.inradius,
            "V_excess": float(np.max((res.V[fin] - V0 - res.V_tol[fin]) / V0)) if V0 > 0 else 0.0,
            "max_V_dot": float(np.nanmax(res.V_dot)),
            "V_rise_steps": int(np.sum(np.diff(res.V[fin]) > 0)),
            "final_err_over_diameter": float(
                np.max(np.linalg.norm(res.z[fin][-1] - res.centroid[fin][-1], axis=1)) / s.region.diameter),
        }
        bad = []
        if res.status.code != "completed":
            bad.append(str(res.status))
        if getattr(ctl, "bounded", True) and u.ndim == 2 and urat > 1 + 1e-12:
            bad.append(f"|u| reached {urat:.6g} w_max")
        if row["min_slack_over_inradius"] <= 0:
            bad.append("a virtual centre left the region")
        if row["V_excess"] > 1e-9:
            bad.append(f"V exceeded V(0) + V_tol by {row['V_excess']:.3g} V(0)")
        if row["max_V_dot"] > 1e-12 * V0 / res.dt:
            bad.append(f"V_dot reached {row['max_V_dot']:.3g} > 0")
        row["violations"] = "; ".join(bad)
        rows.append(row)
    return pd.DataFrame(rows)


def load_controller(spec: str) -> Callable[[], Any]:
    """``package.module:factory`` -> the factory (checked to build a controller)."""
    if ":" not in spec:
        raise ValueError(f"--controller must look like package.module:factory; got {spec!r}")
    mod_name, attr = spec.split(":", 1)
    if not mod_name or not attr:
        raise ValueError(f"--controller must look like package.module:factory; got {spec!r}")
    cwd = str(Path.cwd())
    if cwd not in sys.path and "" not in sys.path:  # a console script does not see the current directory
        sys.path.append(cwd)
    try:
        mod = importlib.import_module(mod_name)
    except Exception as exc:  # ImportError, or the module itself failed (SyntaxError, ...)
        raise ValueError(f"cannot import {mod_name!r} (from --controller {spec!r}; looked in the current "
                         f"directory and sys.path): {type(exc).__name__}: {exc}") from exc
    try:
        factory = getattr(mod, attr)
    except AttributeError as exc:
        raise ValueError(f"{mod_name!r} has no attribute {attr!r} (from --controller {spec!r})") from exc
    if not callable(factory):
        raise ValueError(f"{spec} must name a function returning a controller; got {type(factory).__name__}")
    try:
        probe = factory()
    except Exception as exc:
        raise ValueError(f"{spec}() raised {type(exc).__name__}: {exc}") from exc
    if not callable(getattr(probe, "inputs", None)):
        raise ValueError(
            f"{spec} must return a controller with an inputs(obs) method; got {type(probe).__name__}")
    return factory


@dataclass(frozen=True)
class VerifyReport:
    properties: list[PropertyResult]
    mutants: list[MutantResult]
    scenarios: Any
    gating: set[str]
    seconds: float

    @property
    def reference_violations(self) -> list[PropertyResult]:
        return [r for r in self.properties if r.subject in self.gating and not r.ok]

    @property
    def scenario_violations(self) -> Any:
        s = self.scenarios
        return s[(s.violations != "") & s.controller.isin(self.gating)] if len(s) else s

    @property
    def uncaught(self) -> list[MutantResult]:
        return [m for m in self.mutants if not m.caught]

    @property
    def ok(self) -> bool:
        return not self.reference_violations and not len(self.scenario_violations) and not self.uncaught


def verify(*, out: str | Path = "reports/verify", profile: str = "ci", controller: str | None = None,
           mutants: bool = True, scenarios: bool = True, baselines: bool = True, quick: bool = False,
           progress: bool = True, log: Callable[[str], None] = lambda m: print(m, file=sys.stderr)) -> VerifyReport:
    """The gate: properties, mutants and scenario suite; writes ``out``; see :class:`VerifyReport`."""
    import pandas as pd

    from .ledger import write_claims

    start = time.perf_counter()
    if controller is not None:
        factory = load_controller(controller)
        subjects = [Subject(controller, controller=factory, reference=True, note="user controller")]
        mutants = False
    else:
        subjects = list(REFERENCE.values()) + (list(BASELINES.values()) if baselines else [])
    gating = {s.name for s in subjects if s.reference}
    checked = subjects + (list(MUTANTS.values()) if mutants else [])
    plan = sum(1 for s in checked for p in PROPERTIES.values() if p.applies(s))
    bar = Progress(plan, label="verify", enabled=progress)
    done = 0

    def tick(msg: str) -> None:
        nonlocal done
        done += 1
        bar.update(done)

    results = []
    for s in subjects:  # only gating subjects pay for a minimal counterexample
        results.extend(run_subject(s, profile=profile, progress=tick, minimise=s.reference))
    mres = run_mutants(profile=profile, progress=tick) if mutants else []
    bar.update(plan)  # mutants stop at their first catch
    bar.close()
    frames = []
    if scenarios:
        log("verify: scenario suite (paper, lab, sim6, 20 random) for the gating controllers")
        for s in subjects:
            if s.controller is None or not s.reference:
                continue
            frames.append(scenario_suite(s.controller, quick=quick, label=s.name))
    scen = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=["scenario", "controller", "status", "violations"])
    report = VerifyReport(results, mres, scen, gating, time.perf_counter() - start)
    out = Path(out)
    write_csv(out / "summary.csv", pd.DataFrame([{
        "property": r.property, "controller": r.subject, "gating": r.subject in gating,
        "examples": r.examples, "violations": r.violations, "worst_value": r.worst,
        "worst_case": r.worst_detail,
        "target_extremes": "; ".join(f"{k} = {v:.6g}" for k, v in r.targets),
        "minimal_counterexample": r.counterexample or "",
        "seconds": round(r.seconds, 2)} for r in results]))
    if mutants:
        write_csv(out / "mutants.csv", pd.DataFrame([{
            "mutant": m.mutant, "caught": m.caught, "by_property": m.by, "detail": m.detail} for m in mres]))
    if scenarios:
        write_csv(out / "scenarios.csv", scen)
    if controller is None:
        write_text(out / "claims.md", write_claims(report))
    return report
