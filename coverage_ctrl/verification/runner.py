"""Run properties against subjects, mutants and the scenario suite; write the verdicts.

``run_property`` drives a property's strategy with Hypothesis (``hypothesis.target`` on
each outcome's targets), counts examples and violations, keeps the worst value and,
when something failed, asks Hypothesis for a *minimal* counterexample with ``find``.

Verdicts (:attr:`VerifyReport.verdict`, and the exit codes of ``coverage-ctrl verify``):

* ``PASS`` (exit 0): every claim held on every example and scenario;
* ``FAIL`` (exit 1): a claim was violated (the minimal counterexample is reported), or a
  mutant was not caught;
* ``ERROR`` (exit 3): the controller or its factory raised, or returned the wrong shape or
  non-finite values (:class:`~coverage_ctrl.verification.driver.ControllerError`): the
  exception's type and message and the smallest example that triggers it are reported.

A geometry failure inside the verifier (e.g. a tessellation refusing a degenerate state)
is neither: the example is rejected and counted in ``rejected``, never blamed on the
controller or the density. Reports are written with whatever completed, whatever the verdict.
"""

from __future__ import annotations

import importlib
import random
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from hypothesis import find, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis.errors import NoSuchExample, Unsatisfiable

from .._common.atomic import write_csv, write_text
from .._common.progress import Progress
from ..analysis import claims as C
from ..analysis.metrics import max_input_ratio
from ..analysis.verdicts import Verdict
from ..control.declared import Claim, declaration_help, declared_claims
from ..control.problem import Scenario
from ..geometry.region import Region
from ..simulation.registry import ControllerRecipe
from ..simulation.run import StatusCode, simulate
from .catalog import PROPERTIES
from .core import Outcome, Property, Subject, _probe_scenario, describe, evaluate
from .driver import ControllerError, ScenarioRefused, make_guarded
from .profiles import register_profiles
from .subjects import BASELINES, MUTANTS, REFERENCE, registered_subjects
from .trajectories import TrajectoryCase

__all__ = [
    "BASELINES",
    "EXIT_CODES",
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

#: Exit status of ``coverage-ctrl verify`` per verdict (2 is a usage error, e.g. a bad --controller).
EXIT_CODES = {str(v): v.exit_code for v in (Verdict.PASS, Verdict.FAIL, Verdict.ERROR)}


@dataclass(frozen=True)
class PropertyResult:
    """One property on one subject.

    ``error`` is set when the controller raised or returned something invalid (verdict
    ERROR): the exception's type and message and the smallest example found to trigger
    it. ``rejected`` counts examples the verifier's own geometry could not handle
    (``rejected_detail``: the first such error); they are no evidence either way.

    Examples
    --------
    >>> r = PropertyResult("input_bounds", "blf", examples=10, violations=1, worst=1.2,
    ...                    worst_detail="u = 1.2 w_max", counterexample="...", seconds=0.5)
    >>> r.ok, str(r.verdict)
    (False, 'FAIL')
    >>> str(replace(r, violations=0).verdict), str(replace(r, error="ZeroDivisionError: ...").verdict)
    ('PASS', 'ERROR')
    """

    property: str
    subject: str
    examples: int
    violations: int
    worst: float
    worst_detail: str
    counterexample: str | None
    seconds: float
    targets: tuple[tuple[str, float], ...] = ()  # the extreme each hypothesis.target label reached
    error: str | None = None
    rejected: int = 0
    rejected_detail: str = ""
    max_agents: int = 0  # the largest swarm among the examples checked

    @property
    def ok(self) -> bool:
        return self.violations == 0 and self.error is None

    @property
    def verdict(self) -> Verdict:
        return Verdict.ERROR if self.error is not None else (Verdict.FAIL if self.violations else Verdict.PASS)


@dataclass(frozen=True)
class MutantResult:
    """One mutant: whether a property (``by``) or the scenario suite caught it, and how.

    Examples
    --------
    >>> m = MutantResult("flip-sign", caught=True, by="input_bounds", detail="u = 2 w_max")
    >>> m.caught, m.by
    (True, 'input_bounds')
    """

    mutant: str
    caught: bool
    by: str
    detail: str


def _settings(profile: str, max_examples: int | None) -> settings:
    register_profiles()
    base = settings.get_profile(profile)
    return settings(base, max_examples=max_examples or base.max_examples)


class _Stop(BaseException):
    """Raised inside a search to end it at once: Hypothesis lets BaseExceptions through
    without shrinking or replaying (first violation of a mutant; shrinking out of time)."""


#: Seconds spent shrinking a crash or a violation to a smaller example (then the smallest so far is kept).
SHRINK_SECONDS = 30.0


def run_property(prop: Property, subject: Subject, *, profile: str = "ci",
                 max_examples: int | None = None, minimise: bool = True,
                 stop_at_violation: bool = False, shrink_seconds: float = SHRINK_SECONDS,
                 seed: int | None = None) -> PropertyResult:
    """Search ``prop``'s examples for a violation (or a crash) by ``subject``.

    ``max_examples`` overrides the profile's count (which is divided by ``prop.cost``);
    ``stop_at_violation`` ends the search (unshrunk) at the first violation or crash;
    ``shrink_seconds`` bounds the time spent shrinking each crash or violation;
    ``seed`` fixes Hypothesis' random draws (search and shrink) in a non-derandomised profile.

    Examples
    --------
    Two examples of the input bound on the paper's controller (the ``dev`` profile is
    derandomised):

    >>> from coverage_ctrl import BLFController
    >>> from coverage_ctrl.verification.catalog import PROPERTIES
    >>> r = run_property(PROPERTIES["input_bounds"], Subject("blf", controller=BLFController),
    ...                  profile="dev", max_examples=2)
    >>> r.property, r.subject, str(r.verdict), r.examples
    ('input_bounds', 'blf', 'PASS', 2)
    """
    base = _settings(profile, None)
    # a verdict must not depend on what earlier runs left in an example database; a seed
    # replaces the profile's derandomisation by that seed's random draws
    base = settings(base, database=None) if seed is None else settings(base, database=None, derandomize=False)
    n = max_examples or max(3, round(base.max_examples / prop.cost))
    stats: dict[str, Any] = {"examples": 0, "violations": 0, "worst": -np.inf, "detail": "", "first": None,
                             "targets": {}, "error": None, "error_at": 0.0, "rejected": 0, "rejected_detail": "",
                             "max_agents": 0}
    start = time.perf_counter()

    def body(case: Any) -> None:
        if stats["error"] is not None and time.perf_counter() - stats["error_at"] > shrink_seconds:
            raise _Stop  # out of shrinking time: the last crash recorded is the smallest found
        try:
            out = evaluate(prop, subject, case, stats)
        except ControllerError as exc:
            if stats["error"] is None:
                stats["error_at"] = time.perf_counter()
            stats["error"] = (case, exc)  # each crash while shrinking is smaller than the one before
            raise
        stats["examples"] += 1
        stats["max_agents"] = max(stats["max_agents"], _agents(case))
        for label, val in out.targets.items():
            if np.isfinite(val):
                stats["targets"][label] = max(stats["targets"].get(label, -np.inf), float(val))
        if (np.isfinite(out.value) and out.value > stats["worst"]) or not stats["detail"]:
            stats["worst"], stats["detail"] = out.value, out.detail
        if not out.ok:
            stats["violations"] += 1
            if stats["first"] is None:
                stats["first"] = (case, out)
            if stop_at_violation:
                raise _Stop

    try:
        test = settings(base, max_examples=n, report_multiple_bugs=False)(given(prop.strategy)(body))
        (test if seed is None else hypothesis_seed(seed)(test))()
    except Unsatisfiable:
        pass  # no valid example at all: reported as 0 examples
    except _Stop:
        pass
    except Exception:
        if stats["error"] is None:
            raise
    error = None
    if stats["error"] is not None:
        case, exc = stats["error"]
        error = f"{exc.kind}: {exc} | smallest example: {describe(case)}"
    elif stats["examples"] == 0:  # nothing checked is no PASS
        error = (f"no example could be checked: {stats['rejected']} rejected"
                 + (f" (first: {stats['rejected_detail']})" if stats["rejected_detail"] else
                    " (the controller's validate() refused them, or no example satisfied the property's "
                    "assumptions)"))
    counterexample = None
    if stats["first"] is not None:
        case, out = stats["first"]
        if minimise:
            case, out = _minimise(prop, subject, case, out, base, n, shrink_seconds, seed)
        counterexample = f"{out.detail} | example: {describe(case)}"
    return PropertyResult(prop.name, subject.name, stats["examples"], stats["violations"],
                          float(stats["worst"]), stats["detail"], counterexample, time.perf_counter() - start,
                          tuple(sorted(stats["targets"].items())), error, stats["rejected"],
                          stats["rejected_detail"], stats["max_agents"])


def _minimise(prop: Property, subject: Subject, case: Any, out: Outcome, base: settings, n: int,
              shrink_seconds: float, seed: int | None) -> tuple[Any, Outcome]:
    """The smallest violation found from the first one (``case``, ``out``) in ``shrink_seconds``.

    Two stages share the time: agents are dropped one at a time from the first violation while
    it stays a violation (deterministic, so never larger than the first), then Hypothesis'
    ``find`` searches and shrinks on its own. The smaller result (fewest agents, then the
    shortest description) is returned, so the report is never larger than the first violation.
    """
    deadline = time.perf_counter() + shrink_seconds

    def outcome(c: Any) -> Outcome | None:
        if time.perf_counter() > deadline:
            raise _Stop  # out of time: keep the smallest violation found so far
        try:
            o = prop.check(subject, c)
        except Exception:  # a crash or a geometry failure is not this violation
            return None
        return None if o.ok else o

    try:
        dropped = True
        while dropped and _agents(case) > 1:
            dropped = False
            for i in reversed(range(_agents(case))):
                smaller = _without_agent(case, i)
                o = None if smaller is None else outcome(smaller)
                if o is not None:
                    case, out, dropped = smaller, o, True
                    break
    except _Stop:
        return case, out
    found: list[tuple[Any, Outcome]] = []

    def violates(c: Any) -> bool:
        o = outcome(c)
        if o is not None:
            found.append((c, o))  # each one found while shrinking is smaller
        return o is not None

    try:
        find(prop.strategy, violates, settings=settings(base, max_examples=max(n, 50), database=None),
             random=None if seed is None else random.Random(seed))
    except (NoSuchExample, Unsatisfiable, _Stop):
        pass  # keep what was found (or the first failure)
    if found and _size(found[-1][0]) < _size(case):
        return found[-1]
    return case, out


def _size(case: Any) -> tuple[int, int]:
    """How large an example is: its agents, then the length of its description."""
    return _agents(case), len(describe(case))


def _without_agent(case: Any, i: int) -> Any:
    """``case`` without agent ``i`` (None if its type has no agents to drop, or it would be invalid)."""
    if isinstance(case, TrajectoryCase):
        scenario = _without_agent(case.scenario, i)
        return None if scenario is None else replace(case, scenario=scenario)
    if not isinstance(case, Scenario) or case.n < 2:
        return None
    keep = np.arange(case.n) != i
    try:
        return replace(case, pose0=case.pose0[keep], v=case.v[keep], omega0=case.omega0[keep],
                       w_max=case.w_max[keep])
    except ValueError:
        return None


def _agents(case: Any) -> int:
    """Number of agents in an example (0 if it has none)."""
    scenario = getattr(case, "scenario", case)
    if hasattr(scenario, "n"):
        return int(scenario.n)
    points = getattr(case, "points", None)
    return 0 if points is None else len(points)


def run_subject(subject: Subject, *, profile: str = "ci", properties: Iterable[str] | None = None,
                stop_at_first: bool = False, progress: Callable[[str], None] | None = None,
                minimise: bool = True, max_examples: int | None = None,
                shrink_seconds: float = SHRINK_SECONDS) -> list[PropertyResult]:
    """Every applicable property on ``subject`` (``stop_at_first``: until one fails or errs).

    Examples
    --------
    The input bound does not apply to the core math, so only the partition is run:

    >>> rs = run_subject(Subject("core math"), profile="dev", properties=["partition", "input_bounds"],
    ...                  max_examples=2)
    >>> [(r.property, str(r.verdict)) for r in rs]
    [('partition', 'PASS')]
    """
    out = []
    for name in properties or PROPERTIES:
        prop = PROPERTIES[name]
        if not prop.applies(subject):
            continue
        if progress:
            progress(f"{subject.name}: {prop.name}")
        res = run_property(prop, subject, profile=profile, minimise=minimise, max_examples=max_examples,
                           shrink_seconds=shrink_seconds)
        out.append(res)
        if stop_at_first and not res.ok:
            break
    return out


def run_mutants(*, profile: str = "ci", progress: Callable[[str], None] | None = None,
                names: Iterable[str] | None = None) -> list[MutantResult]:
    """Run each mutant (``names``: only these keys of ``MUTANTS``; default all) until something
    catches it: the property it is aimed at first (a mutant aimed at ``liveness`` meets the scenario
    suite first, at full horizons: a stall late in the horizon is beyond a quick run), then the others,
    then (controllers) the scenario suite, each search stopping at its first violation.

    Examples
    --------
    >>> [(r.mutant, r.caught, r.by) for r in run_mutants(profile="dev", names=["printed-appendix-gradient"])]
    [('printed-appendix-gradient', True, 'finite_differences')]
    """
    chosen = list(MUTANTS) if names is None else list(names)
    unknown = sorted(set(chosen) - set(MUTANTS))
    if unknown:
        raise ValueError(f"names must be keys of MUTANTS ({', '.join(MUTANTS)}); got {', '.join(unknown)}")
    results = []
    for mutant in (MUTANTS[k] for k in chosen):
        order = [mutant.aimed_at] if mutant.aimed_at in PROPERTIES else []
        order += [p for p in PROPERTIES if p not in order]
        suite_first = mutant.aimed_at == "liveness"
        caught = _suite_catch(mutant, quick=False) if suite_first else None
        found: list[PropertyResult] = []
        if caught is None:
            for name in order:
                prop = PROPERTIES[name]
                if not prop.applies(mutant):
                    continue
                if progress:
                    progress(f"{mutant.name}: {name}")
                r = run_property(prop, mutant, profile=profile, minimise=False, stop_at_violation=True)
                found.append(r)
                if not r.ok:
                    caught = MutantResult(mutant.name, True, r.property, r.counterexample or r.error or "")
                    break
        if caught is None and mutant.controller is not None and not suite_first:
            caught = _suite_catch(mutant)
        results.append(caught or MutantResult(
            mutant.name, False, "", f"survived {', '.join(r.property for r in found)}"
            + (" and the scenario suite" if mutant.controller is not None else "")))
    return results


def _suite_catch(mutant: Subject, *, quick: bool = True) -> MutantResult | None:
    """The scenario suite (``quick``: a quarter of each horizon) on a controller mutant, stopping at its
    first broken claim."""
    suite = scenario_suite(mutant.controller, quick=quick, label=mutant.name, stop_at_first=True)
    hit = suite[(suite.violations != "") | (suite.error != "")]
    if not len(hit):
        return None
    row = hit.iloc[0]
    claim = (row.violations or "error").split(":", 1)[0]
    return MutantResult(mutant.name, True, f"{claim} (scenario suite)",
                        f"{row.scenario}: {row.violations or row.error}")


def suite_scenarios(n_random: int = 40) -> list[Any]:
    """The scenario suite: paper, lab, sim6 (seed 0) and ``n_random`` seeded random scenarios
    (2 to 8 agents on a square, the paper's pentagon, a thin quadrilateral and a triangle)."""
    from ..simulation import scenarios as sc

    cases = [sc.paper(), sc.lab(0), sc.sim6(0)]
    shapes = [Region.rectangle(0, 0, 1, 1), sc.PAPER_REGION,
              Region.from_vertices([(0, 0), (10, 0.5), (11, 1.3), (0.6, 0.9)]),
              Region.from_vertices([(0, 0), (4, 0), (1, 3)])]
    for seed in range(n_random):
        region = shapes[seed % len(shapes)]
        n = 2 + seed % 7
        radius = 0.05 * region.diameter
        cases.append(sc.random_scenario(region, n, seed, v=(0.5 * radius, radius), omega0=(0.4, 0.9), w_max=1.0,
                                        signs="random", name=f"random-{seed}", dt=0.02, duration=60.0))
    return cases


def scenario_claims(res: Any) -> list[C.ClaimResult]:
    """The claims the scenario suite gates on one run: those the run's controller declared (``res.claims``)
    among the ones a single run can show (:func:`~coverage_ctrl.analysis.claims.claim_checks`: every claim but
    distributedness, which the ``distributedness`` property checks)."""
    return _gated(res, C.claim_checks(res))


def _gated(res: Any, checks: dict[Claim, C.ClaimResult | None]) -> list[C.ClaimResult]:
    return [r for c, r in checks.items() if c in res.claims and r is not None]


#: Which claims each property is evidence for (the gate's per-claim verdicts, ``claims.csv``).
PROPERTY_CLAIMS: dict[str, tuple[Claim, ...]] = {
    "input_bounds": (Claim.INPUT_BOUND,),
    "blf_invariance": (Claim.REGION_INVARIANCE, Claim.V_DESCENT, Claim.INPUT_BOUND),
    "distributedness": (Claim.DISTRIBUTED,), "message_passing": (Claim.DISTRIBUTED,),
    "lloyd_descent": (Claim.H_DESCENT,), "unsaturated_descent": (Claim.H_DESCENT,),
    "separation": (Claim.SEPARATION,), "tracking": (Claim.TRACKING,),
}


def scenario_suite(controller: ControllerRecipe | Callable[..., Any], *, n_random: int = 40, quick: bool = False,
                   label: str = "controller", progress: bool = False, stop_at_first: bool = False) -> Any:
    """Run a controller on :func:`suite_scenarios` and check :func:`scenario_claims` on each run.

    ``controller`` is a :class:`~coverage_ctrl.simulation.registry.ControllerRecipe` (a factory of no
    arguments or of ``(scenario, dt)`` is made into one): it makes each run's controller for that
    run's scenario and step.

    Each row: scenario, controller, status, steps, max |u| / w_max, smallest slack /
    inradius, max (V - V(0) - V_tol) / V(0), max V_dot, final max |z - C| relative to the
    diameter, ``V_end_over_V0``, ``liveness`` (its value: the least progress over a window, ``> 1 -
    LIVENESS_PROGRESS`` fails), ``near_cvt`` (the run came near a CVT:
    :func:`~coverage_ctrl.analysis.claims.near_cvt`), ``violations``
    (``claim: detail`` for each broken claim) and ``error`` (the controller crashed or
    returned something invalid: verdict ERROR). ``quick`` runs a quarter of each horizon.

    Examples
    --------
    A full suite takes tens of seconds; a controller that crashes at once stops it at its
    first scenario:

    >>> class Crash:
    ...     name = "crash"
    ...
    ...     def inputs(self, obs):
    ...         raise ZeroDivisionError("boom")
    >>> rows = scenario_suite(Crash, n_random=0, quick=True, stop_at_first=True)
    >>> rows.scenario.tolist(), rows.status.tolist()
    (['paper'], ['error'])
    >>> rows.error[0]
    'raised: inputs() raised ZeroDivisionError: boom (at t=0 s, 3 agents) | on paper'
    """
    import pandas as pd

    recipe = ControllerRecipe.of(controller)
    horizon = 0.25 if quick else 1.0
    rows = []
    probe: frozenset | None = None
    for s in suite_scenarios(n_random):
        row: dict[str, Any] = {"scenario": s.name, "controller": label}
        try:
            ctl = make_guarded(lambda s=s: recipe.make(s, s.dt))
            if probe is None:
                probe = make_guarded(lambda: recipe.make(_probe_scenario(), _probe_scenario().dt)).claims
            if ctl.claims != probe:  # found: a law that declared convergence on the paper scenario only passed
                raise ControllerError(f"it declares {sorted(map(str, ctl.claims))} on {s.name} but "
                                      f"{sorted(map(str, probe))} on the paper scenario: a controller's claims "
                                      "must not depend on the scenario", "invalid output")
            res = simulate(s, ctl, dt=s.dt, duration=s.duration * horizon, record_every=1, progress=progress)
        except ControllerError as exc:
            rows.append({**row, "status": "error", "violations": "", "error": f"{exc.kind}: {exc} | on {s.name}"})
            if stop_at_first:
                break
            continue
        except ScenarioRefused as exc:
            rows.append({**row, "status": "refused", "violations": "", "error": "", "note": str(exc)})
            continue
        V0 = float(res.V[0])
        fin = np.isfinite(res.V)
        checks = C.claim_checks(res)
        checked = _gated(res, checks)
        row.update(C.claim_outcomes(res, checks))
        row.update({
            "status": res.status.code.value, "steps": len(res.t) - 1,
            "max_u_over_w_max": max_input_ratio(res),
            "min_slack_over_inradius": float(np.nanmin(res.min_slack)) / s.region.inradius,
            "V_excess": float(np.max((res.V[fin] - V0 - res.V_tol[fin]) / V0)) if V0 > 0 else 0.0,
            "max_V_dot": float(np.nanmax(res.V_dot)),
            "V_rise_steps": int(np.sum(np.diff(res.V[fin]) > 0)),
            "final_err_over_diameter": float(
                np.max(np.linalg.norm(res.z[fin][-1] - res.centroid[fin][-1], axis=1)) / s.region.diameter),
            "V_end_over_V0": float(res.V[fin][-1] / V0) if V0 > 0 else 0.0,
            "liveness": checks[Claim.CONVERGENCE].value,
            "near_cvt": bool(C.near_cvt(res)[-1]),
        })
        bad = [f"{c.claim}: {c.detail}" for c in checked if not c.ok]
        if res.status.code not in (StatusCode.COMPLETED, StatusCode.LEFT_REGION):
            bad.append(f"run stopped: {res.status}")
        row["violations"] = "; ".join(bad)
        row["error"] = ""
        rows.append(row)
        if stop_at_first and bad:
            break
    return pd.DataFrame(rows)


def load_controller(spec: str) -> ControllerRecipe:
    """``package.module:factory`` -> its :class:`~coverage_ctrl.simulation.registry.ControllerRecipe`, loaded once.

    The factory takes no arguments (fixed parameters) or ``(scenario, dt)`` (the verifier then makes
    a controller for each example's scenario and step). Raises :class:`ValueError` for a bad spec
    (a usage error). The factory is not called here: one that raises, or returns an object without
    ``inputs(obs)``, is the controller's failure, found by :func:`verify`
    (:class:`~coverage_ctrl.verification.driver.ControllerError`, verdict ERROR).

    Parameters
    ----------
    spec : str
        ``package.module:factory`` (the current directory is searched too).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> load_controller("coverage_ctrl.control.controllers:BLFController").make(scenarios.paper(), 0.05).name
    'blf-sign'
    >>> load_controller("coverage_ctrl.control.controllers")
    Traceback (most recent call last):
    ...
    ValueError: --controller must look like package.module:factory; got 'coverage_ctrl.control.controllers'
    """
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
    except (Exception, SystemExit) as exc:  # ImportError, or the module failed (SyntaxError, sys.exit, ...)
        raise ValueError(f"cannot import {mod_name!r} (from --controller {spec!r}; looked in the current "
                         f"directory and sys.path): {type(exc).__name__}: {exc}") from exc
    try:
        factory = getattr(mod, attr)
    except AttributeError as exc:
        raise ValueError(f"{mod_name!r} has no attribute {attr!r} (from --controller {spec!r})") from exc
    if not callable(factory):
        raise ValueError(f"{spec} must name a callable factory; got {type(factory).__name__}")
    try:
        recipe = ControllerRecipe.from_factory(factory, spec)
    except TypeError as exc:
        raise ValueError(f"--controller {spec!r}: {exc}") from None
    return recipe


def _claim_row(name: str, claim: Claim, runs: Any, props: list[PropertyResult],
               declared: frozenset | None) -> dict[str, Any]:
    """One row of :meth:`VerifyReport.claim_verdicts` (``declared`` None: inferred from the outcomes)."""
    import pandas as pd

    key = f"claim_{claim}"
    col = runs[key].dropna() if key in runs else pd.Series(dtype=str)
    col = col[col != str(C.ClaimOutcome.NOT_MEASURED)]
    props = [r for r in props if claim in PROPERTY_CLAIMS.get(r.property, ())]
    failed = [r for r in props if not r.ok and _blames(r, claim)]
    is_declared = claim in declared if declared is not None else bool(col.isin(["PASS", "FAIL"]).any() or props)
    broken = int(col.isin(["FAIL", str(C.ClaimOutcome.NOT_CLAIMED_BROKEN)]).sum())
    if is_declared:
        verdict = ("ERROR" if failed and not broken and all(r.error for r in failed) else
                   "FAIL" if broken or failed else
                   "PASS" if len(col) or props else str(C.ClaimOutcome.NOT_MEASURED))
    else:
        verdict = str(C.ClaimOutcome.NOT_CLAIMED_BROKEN if broken else C.ClaimOutcome.NOT_CLAIMED_HELD if len(col)
                      else C.ClaimOutcome.NOT_MEASURED)
    return {"controller": name, "claim": str(claim), "declared": is_declared, "verdict": verdict,
            "suite_runs": len(col), "suite_broken": broken,
            "properties": "; ".join(f"{r.property} {r.verdict}" for r in props)}


#: The claim function whose failure each claim's verdict follows, in a property that checks several.
_CHECKED_AS = {Claim.REGION_INVARIANCE: "state_constraint", Claim.V_DESCENT: "blf_descent",
               Claim.INPUT_BOUND: "input_bound"}


def _blames(r: PropertyResult, claim: Claim) -> bool:
    """Whether property result ``r`` (not ok) is evidence against ``claim``: a property of that claim alone, an
    error, or one whose failing check (the first words of its worst case or counterexample) is the claim's."""
    if r.error is not None or len(PROPERTY_CLAIMS.get(r.property, ())) == 1:
        return True
    text = f"{r.counterexample or ''} {r.worst_detail}"
    name = _CHECKED_AS.get(claim)
    return name is not None and (text.lstrip().startswith(f"{name}:") or f" {name}: " in text)


@dataclass(frozen=True)
class VerifyReport:
    """What ``verify`` found; :attr:`verdict` is PASS, FAIL or ERROR (see the module docstring).

    ``factory_error`` is set when the user's factory raised or returned a non-controller.

    Examples
    --------
    >>> import pandas as pd
    >>> bad = PropertyResult("input_bounds", "blf", 10, 1, 1.2, "u = 1.2 w_max", "...", 0.5)
    >>> empty = pd.DataFrame()
    >>> VerifyReport([replace(bad, violations=0)], [], empty, {"blf"}, 1.0).verdict
    <Verdict.PASS: 'PASS'>
    >>> rep = VerifyReport([bad], [MutantResult("m", False, "", "")], empty, {"blf"}, 1.0)
    >>> str(rep.verdict), rep.exit_code, rep.ok, len(rep.reference_violations), [m.mutant for m in rep.uncaught]
    ('FAIL', 1, False, 1, ['m'])
    >>> VerifyReport([], [], empty, {"blf"}, 1.0, factory_error="ImportError: x").errors
    ['factory: ImportError: x']
    """

    properties: list[PropertyResult]
    mutants: list[MutantResult]
    scenarios: Any
    gating: set[str]
    seconds: float
    factory_error: str | None = None
    undeclared: tuple[str, ...] = ()  # controllers that declare no claims (gating ones: nothing to gate)

    declared: tuple[tuple[str, frozenset], ...] = ()  # each gating controller's declared claims
    suite_requested: bool = False  # the scenario suite was asked for: a declared claim it alone shows must be shown

    def claim_verdicts(self) -> Any:
        """Per gating controller and claim of the vocabulary: whether it is declared, and its verdict from the
        properties (:data:`PROPERTY_CLAIMS`) and the scenario suite (columns ``claim_<name>``): PASS, FAIL,
        or for an undeclared claim what the suite measured (``not claimed (held)`` / ``not claimed (broken)``);
        ``not measured`` where nothing could show it.

        Examples
        --------
        >>> import pandas as pd
        >>> suite = pd.DataFrame({"controller": ["c", "c"], "claim_input_bound": ["PASS", "FAIL"],
        ...                       "claim_h_descent": ["not claimed (held)", "not claimed (broken)"]})
        >>> rep = VerifyReport([], [], suite, {"c"}, 1.0, declared=(("c", frozenset({Claim.INPUT_BOUND})),))
        >>> t = rep.claim_verdicts().set_index("claim")
        >>> t.loc[["input_bound", "h_descent"], ["declared", "verdict", "suite_runs", "suite_broken"]].values.tolist()
        [[True, 'FAIL', 2, 1], [False, 'not claimed (broken)', 2, 1]]
        """
        import pandas as pd

        known = dict(self.declared)
        s = self.scenarios
        names = [n for n in sorted(self.gating) if n in known] if known else sorted(self.gating)  # controllers
        rows = [_claim_row(name, claim, s[s.controller == name] if len(s) and "controller" in s else s,
                           [r for r in self.properties if r.subject == name], known.get(name))
                for name in names for claim in Claim]
        return pd.DataFrame(rows, columns=["controller", "claim", "declared", "verdict", "suite_runs",
                                           "suite_broken", "properties"])

    @property
    def reference_violations(self) -> list[PropertyResult]:
        return [r for r in self.properties if r.subject in self.gating and r.violations]

    @property
    def scenario_violations(self) -> Any:
        s = self.scenarios
        return s[(s.violations != "") & s.controller.isin(self.gating)] if len(s) else s

    @property
    def errors(self) -> list[str]:
        """Every crash or invalid output of a gating controller, as ``where: what``."""
        out = [f"factory: {self.factory_error}"] if self.factory_error else []
        out += [f"{r.subject} / {r.property}: {r.error}" for r in self.properties
                if r.subject in self.gating and r.error]
        s = self.scenarios
        if len(s) and "error" in s:
            bad = s[(s.error.fillna("") != "") & s.controller.isin(self.gating)]
            out += [f"{row.controller} / scenario suite: {row.error}" for row in bad.itertuples()]
        return out

    @property
    def uncaught(self) -> list[MutantResult]:
        return [m for m in self.mutants if not m.caught]

    @property
    def verdict(self) -> Verdict:
        if self.errors:
            return Verdict.ERROR
        if self.reference_violations or len(self.scenario_violations) or self.uncaught:
            return Verdict.FAIL
        if set(self.undeclared) & self.gating or self.unshown:
            return Verdict.INCONCLUSIVE
        return Verdict.PASS

    @property
    def unshown(self) -> list[str]:
        """Declared claims of gating controllers that nothing checked, as ``controller: claim`` (verdict
        INCONCLUSIVE): all of a controller's claims, or one only the scenario suite shows (convergence) when
        the suite was asked for and every scenario was refused. A claim left out by ``--no-scenarios`` is
        not counted here (the command line says liveness was not checked)."""
        if not self.declared:
            return []
        table = self.claim_verdicts()
        out = []
        for name, rows in table[table.declared].groupby("controller"):
            unmeasured = rows[rows.verdict == str(C.ClaimOutcome.NOT_MEASURED)]
            if len(unmeasured) == len(rows):
                out += [f"{name}: {c}" for c in unmeasured.claim]
            elif self.suite_requested:
                out += [f"{name}: {c}" for c in unmeasured.claim if c == str(Claim.CONVERGENCE)]
        return out

    @property
    def ok(self) -> bool:
        return self.verdict.is_pass

    @property
    def exit_code(self) -> int:
        return self.verdict.exit_code


#: The columns of summary.csv.
SUMMARY_COLUMNS = ["property", "controller", "gating", "verdict", "examples", "max_agents", "violations",
                   "worst_value",
                   "worst_case", "target_extremes", "minimal_counterexample", "error", "rejected",
                   "rejected_detail", "seconds"]


def _summary_rows(results: list[PropertyResult], gating: set[str]) -> list[dict[str, Any]]:
    return [{
        "property": r.property, "controller": r.subject, "gating": r.subject in gating, "verdict": str(r.verdict),
        "examples": r.examples, "max_agents": r.max_agents, "violations": r.violations, "worst_value": r.worst,
        "worst_case": r.worst_detail,
        "target_extremes": "; ".join(f"{k} = {v:.6g}" for k, v in r.targets),
        "minimal_counterexample": r.counterexample or "", "error": r.error or "",
        "rejected": r.rejected, "rejected_detail": r.rejected_detail,
        "seconds": round(r.seconds, 2)} for r in results]


def _declarations(subjects: list[Subject], gating: set[str]) -> tuple[tuple[str, frozenset], ...]:
    """The declared claims of the controllers named in ``gating`` (those whose factory builds one)."""
    out = []
    for s in subjects:
        if s.name in gating and s.controller is not None:
            try:
                out.append((s.name, declared_claims(s.make_controller())))
            except (ControllerError, TypeError, ValueError):
                continue  # reported as the factory's error
    return tuple(out)


def _registered(baselines: bool, log: Callable[[str], None]) -> tuple[list[Subject], set[str], tuple[str, ...]]:
    """The core math and the registered controllers (read now: registered ones count), the gating ones' names,
    and those that declare no claims (each logged with what it can declare)."""
    subjects = ([REFERENCE["core-math"], *registered_subjects("reference").values()]
                + (list(registered_subjects("baseline").values()) if baselines else []))
    undeclared = tuple(name for name, claims in _declarations(subjects, {s.name for s in subjects}) if not claims)
    for name in undeclared:
        log(f"verify: {declaration_help(name)}")
    return subjects, {s.name for s in subjects if s.reference}, undeclared


class _UserSubject(NamedTuple):
    """A user's controller made ready for :func:`verify`."""

    subjects: list[Subject]  #: the one subject, or none if its factory failed
    gating: set[str]
    factory_error: str | None  #: why the factory failed (verdict ERROR)
    undeclared: tuple[str, ...]  #: its name, if it declares no claims (verdict INCONCLUSIVE)


def _user_subject(controller: str | ControllerRecipe, log: Callable[[str], None]) -> _UserSubject:
    """The subject of a user's controller (``package.module:factory`` or a recipe); a factory that raises, builds
    no controller or declares claims outside the vocabulary is an error, one that declares none is logged."""
    recipe = load_controller(controller) if isinstance(controller, str) else ControllerRecipe.of(controller)
    subject = Subject(recipe.name, controller=recipe, reference=True, note="user controller")
    try:
        made = subject.make_controller()  # a factory that raises or builds no controller: verdict ERROR
        claims = made.claims  # an invalid declaration (claims, hops, input_limit, barrier): ControllerError, ERROR
        _ = made.barrier
        if Claim.DISTRIBUTED in claims:
            made.hops  # noqa: B018 - read to check it
        if Claim.INPUT_BOUND in claims:
            made.input_limit(_probe_scenario())
        if not claims:
            log(f"verify: {declaration_help(recipe.name)}")
            return _UserSubject([subject], {recipe.name}, None, (recipe.name,))
    except ControllerError as exc:
        return _UserSubject([], {recipe.name}, f"{exc.kind}: {exc}", ())
    except (TypeError, ValueError) as exc:  # a declaration outside the vocabulary
        return _UserSubject([], {recipe.name}, f"invalid claims declaration: {exc}", ())
    return _UserSubject([subject], {recipe.name}, None, ())


def verify(*, out: str | Path = "reports/verify", profile: str = "ci",
           controller: str | ControllerRecipe | None = None,
           mutants: bool = True, scenarios: bool = True, baselines: bool = True, quick: bool = False,
           progress: bool = True, max_examples: int | None = None, n_random: int = 40, fail_fast: bool = False,
           shrink_seconds: float = SHRINK_SECONDS, ledger: Callable[[VerifyReport], str] | None = None,
           log: Callable[[str], None] = lambda m: print(m, file=sys.stderr)) -> VerifyReport:
    """The gate: properties, mutants and scenario suite; writes ``out``; see :class:`VerifyReport`.

    ``ledger``: a function of the finished report that returns a claims ledger in Markdown,
    written to ``claims.md`` after a complete run on the registered controllers (the command
    line passes the seed paper's, :func:`coverage_ctrl.paper.ledger.write_claims`; the
    verifier itself knows no paper).

    ``fail_fast``: stop each subject at its first failing property, skip the scenario suite
    after one, and stop the suite at its first broken claim (a quicker verdict, a shorter report).

    ``summary.csv`` (and ``mutants.csv``, ``scenarios.csv``) are written with whatever
    completed, whatever the verdict and even if the run is interrupted.

    Examples
    --------
    One example per property on the reference controllers, no mutants, no scenario suite
    (about 10 s; the gate itself takes minutes):

    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     rep = verify(out=out, profile="dev", mutants=False, scenarios=False, baselines=False,
    ...                  max_examples=1, progress=False, log=lambda m: None)
    ...     files = sorted(os.listdir(out))
    >>> str(rep.verdict), files
    ('PASS', ['claims.csv', 'summary.csv'])
    >>> sorted({p.property for p in rep.properties})
    ['blf_invariance', 'distributedness', 'finite_differences', 'input_bounds', 'message_passing', 'partition']
    """
    import pandas as pd

    start = time.perf_counter()
    out = Path(out)
    results: list[PropertyResult] = []
    mres: list[MutantResult] = []
    frames: list[Any] = []
    undeclared: tuple[str, ...] = ()
    factory_error = None
    if controller is not None:  # a user's controller: "package.module:factory", its recipe, or a factory
        mutants = False
        subjects, gating, factory_error, undeclared = _user_subject(controller, log)
    else:
        subjects, gating, undeclared = _registered(baselines, log)

    def report() -> VerifyReport:
        scen = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
            columns=["scenario", "controller", "status", "violations", "error"])
        return VerifyReport(results, mres, scen, gating, time.perf_counter() - start, factory_error, undeclared,
                            declared, suite_requested=scenarios)

    declared = _declarations(subjects, gating)
    complete = False
    try:
        checked = subjects + (list(MUTANTS.values()) if mutants else [])
        plan = sum(1 for s in checked for p in PROPERTIES.values() if p.applies(s))
        bar = Progress(plan, label="verify", enabled=progress)
        done = 0

        def tick(msg: str) -> None:
            nonlocal done
            done += 1
            bar.update(done)

        for s in subjects:  # only gating subjects pay for a minimal counterexample
            results.extend(run_subject(s, profile=profile, progress=tick, minimise=s.reference,
                                       max_examples=max_examples, stop_at_first=fail_fast,
                                       shrink_seconds=shrink_seconds))
        if mutants:
            mres.extend(run_mutants(profile=profile, progress=tick))
        bar.update(plan)  # mutants stop at their first catch
        bar.close()
        if fail_fast and any(not r.ok for r in results):
            scenarios = False
        if scenarios:
            log(f"verify: scenario suite (paper, lab, sim6, {n_random} random) for the gating controllers")
            for s in subjects:
                if s.controller is None or not s.reference:
                    continue
                frames.append(scenario_suite(s.controller, quick=quick, label=s.name, n_random=n_random,
                                             stop_at_first=fail_fast))
        complete = True
    finally:  # the report is written with whatever completed
        rep = report()
        write_csv(out / "summary.csv", pd.DataFrame(_summary_rows(results, gating), columns=SUMMARY_COLUMNS))
        if mutants:
            write_csv(out / "mutants.csv", pd.DataFrame([{
                "mutant": m.mutant, "caught": m.caught, "by_property": m.by, "detail": m.detail} for m in mres],
                columns=["mutant", "caught", "by_property", "detail"]))
        if scenarios:
            write_csv(out / "scenarios.csv", rep.scenarios)
        if gating and complete:
            write_csv(out / "claims.csv", rep.claim_verdicts())
        if controller is not None:  # an incomplete run has no verdict of its own (found: an interrupted one read PASS)
            verdict = rep.verdict if complete else "INCONCLUSIVE\nthe run did not complete (interrupted or crashed)"
            write_text(out / "verdict.txt", f"{verdict}\n" + "".join(f"ERROR: {e}\n" for e in rep.errors)
                       + "".join(f"NOT CHECKED: {u}\n" for u in rep.unshown))
    if complete and controller is None and ledger is not None:
        write_text(out / "claims.md", ledger(rep))
    return rep
