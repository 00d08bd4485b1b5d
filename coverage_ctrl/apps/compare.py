"""The leaderboard: every registered controller on a standard suite, with confidence intervals.

``coverage-ctrl compare --out DIR`` runs one sweep per scenario family (:data:`FAMILIES`) with the sweep
machinery (:func:`~coverage_ctrl.apps.sweep.run_sweep`: each run stored the moment it ends, so a killed
comparison resumes; local processes or Dask with ``--scheduler``; the batch engine where it applies) and
``claims = true`` (every run measures every claim of the vocabulary,
:func:`~coverage_ctrl.analysis.metrics.claim_metrics`). From the sweeps' tables it writes

* ``DIR/leaderboard.csv``: one row per controller x scenario x seed;
* ``DIR/leaderboard.md``: per family and number of agents, each controller's means with 95% confidence
  intervals (Student's t over the seeds) of the final ``H`` over the best known ``H``, the time to within
  1% of its final ``H``, the smallest slack and the largest ``|u|`` over its declared bound, then the verdict
  of every claim (declared: PASS or FAIL with the count; undeclared: what was measured);
* ``DIR/leaderboard-<family>.png``: the final-cost ratio with its interval, per controller and ``N``;
* ``DIR/leaderboard-robotarium-robots.png`` (with the ``robotarium`` family): the robots' paths of the
  differential-drive controllers compared, on its first start;
* ``DIR/leaderboard-<family>-frames.png`` (with a family whose density moves): a strip of frames of the cells
  following the density under TVD-C, TVD-D1 and Lloyd (those compared), on its first start.

What it can show: how the controllers compare on these starts, with the spread over seeds. What it cannot:
"best known H" is the smallest final ``H`` any controller reached from the same start, not the infimum
(a ratio of 1 is the best of the field, not optimal); a 95% interval over 3 to 20 seeds is wide; the
time to within 1% of the final ``H`` measures when a run stopped improving, not that it converged; a
claim that held on every run is evidence on these starts, not a proof.

Examples
--------
>>> sorted(FAMILIES)[:6]
['authors-cases', 'authors-rectangle', 'circling-gaussian', 'convex', 'moving-gaussian', 'pentagon']
>>> FAMILIES["authors-cases"].seeds(quick=False)
(1, 2, 3)
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._common.atomic import write_csv, write_figure, write_text
from ..control.declared import Claim
from ..simulation import registry

__all__ = ["FAMILIES", "FRAME_CONTROLLERS", "SIZES", "Family", "compare", "leaderboard_rows", "leaderboard_tables",
           "mean_ci"]


@dataclass(frozen=True)
class Family:
    """A scenario family of the suite: one registered scenario, its seeds, sizes, step and horizons.

    Attributes
    ----------
    name : str
    scenario : str
        A key of :data:`~coverage_ctrl.simulation.registry.SCENARIOS`.
    label : str
        For the tables.
    dt : float
        The sampling step (s).
    duration, quick_duration : float
        Horizons (s) of a full and a ``--quick`` comparison.
    fixed_seeds : tuple of int, optional
        Seeds that are the family's cases (the authors' three), instead of ``0 .. seeds - 1``.
    sizes : tuple of int, optional
        Its numbers of agents in a full comparison, default :data:`SIZES` (a ``--quick`` one takes the first).

    Examples
    --------
    >>> fam = FAMILIES["pentagon"]
    >>> fam.scenario, fam.sized, fam.seeds(quick=True), len(fam.seeds(quick=False))
    ('random', True, (0, 1, 2, 3, 4), 20)
    """

    name: str
    scenario: str
    label: str
    dt: float
    duration: float
    quick_duration: float
    fixed_seeds: tuple[int, ...] = ()
    sizes: tuple[int, ...] = (6, 20, 100)

    def seeds(self, quick: bool, count: int | None = None) -> tuple[int, ...]:
        """The seeds of this family (``count`` of them, default 20 full and 5 quick)."""
        if self.fixed_seeds:
            return self.fixed_seeds
        return tuple(range(count if count is not None else (5 if quick else 20)))

    @property
    def sized(self) -> bool:
        """Whether its scenario takes the number of agents."""
        return registry.SCENARIOS[self.scenario].sized


#: The standard suite.
FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("pentagon", "random", "the paper's pentagon, random starts, uniform density", 0.05, 200.0, 60.0),
    Family("pentagon-gmm", "pentagon-gmm", "the paper's pentagon, a three-component Gaussian mixture", 0.05,
           200.0, 30.0),
    Family("convex", "convex", "random convex regions (hull of 12 points), uniform density", 0.05, 200.0, 60.0),
    Family("authors-cases", "authors-case", "the authors' 800 x 600 rectangle, their three initial-pose cases",
           0.01, 100.0, 20.0, fixed_seeds=(1, 2, 3)),
    Family("authors-rectangle", "sim6", "the authors' 800 x 600 rectangle, random starts", 0.01, 100.0, 20.0),
    Family("robotarium", "robotarium", "the Robotarium's 3.2 x 2 m arena, random starts, its robots' limits and "
           "safety radius (the testbed has 20 robots)", 0.033, 60.0, 20.0, sizes=(6, 20)),
    Family("moving-gaussian", "moving-gaussian", "a Gaussian crossing the paper's pentagon (a moving density), starts "
           "near its centroidal tessellation at t = 0", 0.02, 20.0, 20.0, sizes=(6, 20)),
    Family("circling-gaussian", "circling-gaussian", "a Gaussian circling a 1000 x 600 rectangle (a moving density)",
           0.02, 20.0, 20.0, sizes=(6, 20)),
    Family("splitting-mixture", "splitting-mixture", "two Gaussians parting and spreading in the pentagon (a moving "
           "density)", 0.02, 20.0, 20.0, sizes=(6, 20)),
)}
#: The numbers of agents of the sized families (a ``--quick`` comparison takes the first).
SIZES = (6, 20, 100)


def _spec_text(name: str, family: Family, controllers: Sequence[str], seeds: Sequence[int], sizes: Sequence[int],
               duration: float) -> str:
    """The TOML sweep spec of one family."""
    grid = {"controllers": list(controllers), "scenarios": [family.scenario], "seeds": list(seeds),
            "dt": [family.dt], "n": list(sizes) if family.sized else [6]}
    lines = [f"name = {json.dumps(name)}", f"duration = {duration!r}", "claims = true", "[grid]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in grid.items()]  # JSON strings and lists are TOML
    return "\n".join(lines) + "\n"


def compare(out: str | os.PathLike[str], *, quick: bool = False, controllers: Sequence[str] | None = None,
            families: Sequence[str] | None = None, seeds: int | None = None, duration: float | None = None,
            scheduler: str | None = None,
            workers: int | None = None, plugins: Sequence[str] = (), progress: bool = True,
            log: Callable[[str], None] = lambda m: print(m, file=sys.stderr)) -> Any:
    """Run (or resume) the leaderboard into ``out``; return the table of ``leaderboard.csv``.

    Parameters
    ----------
    out : path-like
        The output folder (``sweeps/<family>/`` holds each family's stored runs).
    quick : bool, optional
        Five seeds (the authors' cases: their three), ``N = 6`` only and the short horizons.
    controllers : sequence of str, optional
        Registered controllers (default: every one registered).
    families : sequence of str, optional
        Keys of :data:`FAMILIES` (default: all).
    seeds : int, optional
        Seeds per family (default 20, or 5 with ``quick``; the authors' cases are always their three).
    duration : float, optional
        The horizon of every run (s; default: each family's, :attr:`Family.duration` or
        :attr:`Family.quick_duration`).
    scheduler, workers, plugins, progress
        As for :func:`~coverage_ctrl.apps.sweep.run_sweep`.
    log : callable, optional
        Where one-line notices go.

    Raises
    ------
    ValueError
        An unknown controller or family, ``seeds < 2`` (no interval from one seed), a ``duration`` that is not
        a finite number > 0, or what
        :func:`~coverage_ctrl.apps.sweep.run_sweep` refuses.

    Examples
    --------
    Capped Lloyd on the authors' three cases for a fifth of a second (a real comparison runs for hours):

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     rows = compare(d, quick=True, controllers=["lloyd-capped"], families=["authors-cases"], duration=0.2,
    ...                    workers=1, progress=False, log=lambda m: None)
    ...     files = sorted(p.name for p in Path(d).iterdir())
    >>> rows.scenario_name.tolist(), rows.claim_input_bound.tolist()
    (['authors-case1', 'authors-case2', 'authors-case3'], ['PASS', 'PASS', 'PASS'])
    >>> files
    ['leaderboard-authors-cases.png', 'leaderboard.csv', 'leaderboard.md', 'specs', 'sweeps']
    """
    from .sweep import run_sweep

    registry.import_plugins(plugins, where="plugins")
    names = list(registry.CONTROLLERS) if controllers is None else list(controllers)
    unknown = [c for c in names if c not in registry.CONTROLLERS]
    if unknown or not names:
        raise ValueError(f"--controllers: {unknown or 'none given'} not registered; valid: "
                         f"{', '.join(registry.CONTROLLERS)}")
    fams = list(FAMILIES) if families is None else list(families)
    bad = [f for f in fams if f not in FAMILIES]
    if bad or not fams:
        raise ValueError(f"--families: {bad or 'none given'} unknown; valid: {', '.join(FAMILIES)}")
    for flag, given in (("--controllers", names), ("--families", fams)):  # a repeat would count runs twice
        twice = sorted({g for g in given if given.count(g) > 1})
        if twice:
            raise ValueError(f"{flag} repeats {twice}: give each once")
    if seeds is not None and not (isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 2):
        raise ValueError(f"--seeds must be an integer >= 2 (a confidence interval needs two); got {seeds!r}")
    if duration is not None and not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration must be a finite number of seconds > 0; got {duration!r}")
    out = Path(out)
    if (out / "spec.toml").exists() or (out / "runs").exists():
        raise ValueError(f"--out {out} holds a sweep's runs (spec.toml, runs/): give compare a folder of its own")
    for stale in [out / "leaderboard.csv", out / "leaderboard.md", *out.glob("leaderboard-*.png")]:
        stale.unlink(missing_ok=True)  # a comparison that fails leaves no leaderboard of an earlier one
    tables = []
    for name in fams:
        fam = FAMILIES[name]
        spec = out / "specs" / f"{name}.toml"
        label = f"compare-{name}"  # quick or not: one sweep folder per family (runs differ by their horizons)
        write_text(spec, _spec_text(label, fam, names, fam.seeds(quick, seeds), fam.sizes[:1] if quick else fam.sizes,
                                    duration or (fam.quick_duration if quick else fam.duration)))
        log(f"compare: {name} ({fam.label})")
        table = run_sweep(spec, out / "sweeps" / name, scheduler=scheduler, workers=workers, progress=progress,
                          plugins=plugins, log=log)
        if table.empty:  # found: every record refused by the store's schema left an empty table, and an AttributeError
            raise RuntimeError(f"compare: the {name} family's sweep stored no run (see {out / 'sweeps' / name}); "
                               "no leaderboard was written")
        tables.append(table.assign(family=name))
    import pandas as pd

    rows = leaderboard_rows(pd.concat(tables, ignore_index=True))
    write_csv(out / "leaderboard.csv", rows)
    text, figures = leaderboard_tables(rows, quick=quick)
    write_text(out / "leaderboard.md", text)
    for fam, fig in figures.items():
        _write_closed(out / f"leaderboard-{fam}.png", fig)
    if "robotarium" in fams:
        _robot_paths(out, names, quick, duration, plugins)
    for name in fams:
        _tracking_frames(out, name, names, quick, duration)
    return rows


#: The controllers :func:`_tracking_frames` draws, where they were compared: the tracking laws and the baseline.
FRAME_CONTROLLERS = ("tvd-c", "tvd-d1", "lloyd")


def _write_closed(path: Path, fig: Any) -> None:
    """Write ``fig`` and close it (found: a suite calling compare often passed matplotlib's 20 open figures)."""
    import matplotlib.pyplot as plt

    write_figure(path, fig)
    plt.close(fig)


def _figure_runs(fam: Family, scenario: Any, chosen: Sequence[str], quick: bool, duration: float | None) -> list[Any]:
    """The runs a leaderboard figure draws: each of ``chosen`` on ``scenario`` over the family's horizon."""
    from ..simulation.run import simulate

    horizon = duration or (fam.quick_duration if quick else fam.duration)
    return [simulate(scenario, registry.CONTROLLERS[c].make(1.0, scenario, fam.dt), dt=fam.dt, duration=horizon,
                     integrator=registry.CONTROLLERS[c].integrator) for c in chosen]


def _tracking_frames(out: Path, family: str, names: Sequence[str], quick: bool, duration: float | None) -> None:
    """``leaderboard-<family>-frames.png`` for a family whose density moves: a strip of frames of the cells
    following it (:func:`~.figures.tracking_frames_figure`) under the compared controllers of
    :data:`FRAME_CONTROLLERS`, on the family's first start and smallest N."""
    from ..geometry.moving import is_moving
    from .figures import tracking_frames_figure

    fam = FAMILIES[family]
    scenario = registry.build_scenario(fam.scenario, seed=fam.seeds(quick)[0], n=fam.sizes[0])
    chosen = [c for c in FRAME_CONTROLLERS if c in names]
    if not is_moving(scenario.density) or not chosen:
        return
    fig, _ = tracking_frames_figure(_figure_runs(fam, scenario, chosen, quick, duration))
    _write_closed(out / f"leaderboard-{family}-frames.png", fig)


def _robot_paths(out: Path, names: Sequence[str], quick: bool, duration: float | None,
                 plugins: Sequence[str]) -> None:
    """``leaderboard-robotarium-robots.png``: the differential-drive controllers compared (the Robotarium's
    practice) on the family's first start, their robots' paths side by side (:func:`~.figures.robots_figure`)."""
    from .figures import robots_figure

    fam = FAMILIES["robotarium"]
    chosen = [c for c in names if registry.CONTROLLERS[c].agent == "diff-drive"]
    if not chosen:
        return
    scenario = registry.build_scenario(fam.scenario, seed=0, n=fam.sizes[0] if quick else fam.sizes[-1])
    fig, _ = robots_figure(_figure_runs(fam, scenario, chosen, quick, duration))
    _write_closed(out / "leaderboard-robotarium-robots.png", fig)


#: The columns of ``leaderboard.csv`` (then one ``claim_<name>`` per claim of the vocabulary).
ROW_COLUMNS = ["family", "controller", "scenario", "scenario_name", "seed", "n_agents", "status", "final_H",
               "best_H", "H_over_best", "h_settle_time", "final_err_over_diameter", "min_slack_over_inradius",
               "max_u_over_bound", "max_u_over_w_max", "closest_robots", "closest_over_r", "duration"]


def leaderboard_rows(table: Any) -> Any:
    """``leaderboard.csv`` from the sweeps' tables: one row per run, with the best known ``H`` of its start
    (the smallest final ``H`` of any controller from the same scenario and seed) and the ratio to it.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"family": "f", "controller": ["a", "b"], "scenario": "s", "scenario_name": "s-0",
    ...                   "seed": 0, "n_agents": 6, "status": "completed", "final_H": [2.0, 1.0],
    ...                   "h_settle_time": 1.0, "min_slack_over_inradius": 0.1, "max_u_over_bound": 1.0,
    ...                   "duration": 1.0})
    >>> leaderboard_rows(t).H_over_best.tolist()
    [2.0, 1.0]
    """
    t = table.copy()
    good = t.final_H.where(np.isfinite(t.final_H) & (t.status == "completed"))
    t["best_H"] = good.groupby(t.scenario_name).transform("min")
    t["H_over_best"] = t.final_H / t.best_H
    claims = [f"claim_{c}" for c in Claim]
    for c in claims:
        if c not in t:
            t[c] = "not measured"
    for c in ("h_settle_time", "final_err_over_diameter", "min_slack_over_inradius", "max_u_over_bound",
              "max_u_over_w_max", "closest_robots", "closest_over_r", "duration"):
        if c not in t:
            t[c] = np.nan
    return t[[c for c in ROW_COLUMNS if c in t] + claims].reset_index(drop=True)


def mean_ci(values: Any) -> tuple[float, float, int]:
    """The mean of the finite values, the half-width of its 95% interval (Student's t; NaN for fewer than
    two) and how many there were.

    Examples
    --------
    >>> m, half, k = mean_ci([1.0, 2.0, 3.0, float("nan")])
    >>> m, round(half, 4), k          # t(0.975, 2) = 4.3027, sd 1, sqrt(3)
    (2.0, 2.4841, 3)
    """
    from scipy import stats

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return float("nan"), float("nan"), 0
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan")
    return float(v.mean()), half, int(v.size)


def _ci(values: Any) -> str:
    """``mean [lo, hi]`` (:func:`mean_ci`); ``-`` without a finite value, ``(n = 1)`` for one."""
    m, half, k = mean_ci(values)
    if not k:
        return "-"
    if k == 1:
        return f"{m:.3g} (n = 1)"
    return f"{m:.3g} [{m - half:.3g}, {m + half:.3g}]"


def _claim_cell(col: Any) -> str:
    """A claim's verdict over a cell's runs: ``PASS n/n`` or ``FAIL k/n`` for a declared claim; for an undeclared
    one what was measured, ``not claimed: broken k/n`` or ``not claimed: held n/n``; ``-`` where nothing was.

    Examples
    --------
    >>> import pandas as pd
    >>> _claim_cell(pd.Series(["PASS", "FAIL", "PASS"])), _claim_cell(pd.Series(["not claimed (held)"] * 2))
    ('FAIL 1/3', 'not claimed: held 2/2')
    """
    counts = col.value_counts()
    judged = int(counts.get("PASS", 0) + counts.get("FAIL", 0))
    broken, held = int(counts.get("not claimed (broken)", 0)), int(counts.get("not claimed (held)", 0))
    uncovered = int(counts.get("not covered (start outside its set)", 0))
    moving = int(counts.get("not covered (density moves)", 0))
    unmeasured = int(counts.get("not measured", 0))
    if moving == len(col):  # a static-density claim on runs whose density moves: neither evidence for nor against
        return f"not covered: density moves ({moving} runs)"
    if judged or uncovered or moving:
        fails = int(counts.get("FAIL", 0))
        parts = [(f"FAIL {fails}/{judged}" if fails else f"PASS {judged}/{judged}")] if judged else []
        if uncovered:  # runs from starts its claims do not cover: neither evidence for nor against
            parts.append(f"start not covered on {uncovered} runs")
        if moving:
            parts.append(f"density moves on {moving} runs")
        if broken + held:  # never hide runs where the claim was not declared (claims that vary by scenario)
            parts.append(f"not declared on {broken + held} runs (broken on {broken})")
        if unmeasured:  # found by an attack: PASS 1/1 hid a declared claim not measured on the other run
            parts.append(f"not measured on {unmeasured} runs")
        return "; ".join(parts)
    tail = f"; not measured on {unmeasured} runs" if unmeasured else ""
    if broken:
        return f"not claimed: broken {broken}/{broken + held}{tail}"
    if held:
        return f"not claimed: held {held}/{held}{tail}"
    return "-"


def leaderboard_tables(rows: Any, *, quick: bool = False) -> tuple[str, dict[str, Any]]:
    """``leaderboard.md`` and a figure per family from :func:`leaderboard_rows`.

    Examples
    --------
    >>> import pandas as pd
    >>> rows = pd.DataFrame({"family": "convex", "controller": "c", "n_agents": 6, "status": "completed",
    ...                      "H_over_best": [1.0, 1.2], "h_settle_time": [3.0, 5.0],
    ...                      "final_err_over_diameter": 0.01, "min_slack_over_inradius": 0.1,
    ...                      "max_u_over_bound": np.nan, "max_u_over_w_max": [0.9, 1.0], "closest_over_r": np.nan,
    ...                      **{f"claim_{c}": "PASS" for c in Claim}})
    >>> text, figures = leaderboard_tables(rows)
    >>> [line for line in text.splitlines() if line.startswith("| c |")][0].split(" | ")[4:8]
    ['1.1 [-0.171, 2.37]', '4 [-8.71, 16.7]', '0.01 [0.01, 0.01]', '0.1 [0.1, 0.1]']
    >>> list(figures)
    ['convex']
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    head = ["# Leaderboard" + (" (--quick)" if quick else ""), "",
            "Generated by `coverage-ctrl compare`. Means over seeds with 95% confidence intervals (Student's t). "
            "`H / best`: final coverage cost over the best known, the smallest final H any controller reached "
            "from the same start (not the infimum). `t(1% H)`: time from which H stays within 1% of its final "
            "value (a plateau, not a proof of convergence). `abs(z - C) / D`: the largest distance of a centre from "
            "its centroid at the end, over the region's diameter (on a density that moves: the tracking error; "
            "H and the centroids are those of the density at that time). `slack`: the smallest slack over the inradius "
            "(negative: left the region). `H / best` and `t(1% H)` are over the completed runs only; `t(1% H)` is "
            "`-` for a run whose H never changed by 1% (a controller that does not move). A t interval on few "
            "seeds of a skewed ratio can reach below 1 although no "
            "run is below 1. `|u| / bound`: the largest input over the bound the controller "
            "declares (`-`: it declares none); `abs(u) / w_max` the largest turn rate over the robot's limit "
            "(the turn rate for robots that turn; `-` for integrators). `closest / r`: the closest two robots "
            "(their positions, not the centres) over the scenario's safety radius (`-` where it has none). "
            "`completed` counts the runs that went the whole horizon (a barrier certificate whose QP has no "
            "solution ends its run `controller_failed`). Claims: PASS or FAIL with the count of runs for declared "
            "ones (a run from a start outside the set a controller's claims are made from counts for neither: "
            "`start not covered`; a claim whose statement needs a density that stands still, on a family whose density "
            "moves: `not covered: density moves`); "
            "undeclared ones are measured and shown as not claimed (`-`: not measured on any run, e.g. an input "
            "bound for a controller of integrators that declares none, or a tracking claim where nothing but its "
            "law could be judged; `not measured on k runs` where some were); distributedness needs perturbed "
            "states and is checked by `verify`, not here.", ""]
    figures: dict[str, Any] = {}
    for fam, part in rows.groupby("family", sort=False):
        head += [f"## {fam}: {FAMILIES[fam].label if fam in FAMILIES else fam}", ""]
        head += ["| controller | N | runs | completed | H / best | t(1% H) (s) | abs(z - C) / D | slack | "
                 "abs(u) / bound | abs(u) / w_max | closest / r |",
                 "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        shown = [c for c in Claim if c is not Claim.DISTRIBUTED]  # needs perturbed states: verify checks it
        claim_lines = ["", "| controller | N | " + " | ".join(str(c) for c in shown) + " |",
                       "| --- | --- |" + " --- |" * len(shown)]
        stats_rows = []
        for (ctl, n), cell in part.groupby(["controller", "n_agents"], sort=False):
            ok = cell.status == "completed"  # cost and settling: completed runs only (a truncated run's H is no end)
            head.append(f"| {ctl} | {n} | {len(cell)} | {int(ok.sum())} | {_ci(cell.H_over_best[ok])} "
                        f"| {_ci(cell.h_settle_time[ok])} | {_ci(cell.final_err_over_diameter[ok])} "
                        f"| {_ci(cell.min_slack_over_inradius)} "
                        f"| {_ci(cell.max_u_over_bound)} | {_ci(cell.max_u_over_w_max)} "
                        f"| {_ci(cell.closest_over_r)} |")
            claim_lines.append(f"| {ctl} | {n} | " + " | ".join(_claim_cell(cell[f'claim_{c}']) for c in shown) + " |")
            m, half, _ = mean_ci(cell.H_over_best[ok])
            stats_rows.append((ctl, n, m, 0.0 if not np.isfinite(half) else half))
        head += [*claim_lines, ""]
        figures[fam] = _figure(plt, fam, stats_rows)
        figures[fam].tight_layout()
    return "\n".join(head), figures


def _figure(plt: Any, fam: str, stats_rows: list[tuple[str, int, float, float]]) -> Any:
    """Final H over the best known, per controller (bars) and N (groups), with its interval."""
    ctls = list(dict.fromkeys(r[0] for r in stats_rows))
    ns = sorted({r[1] for r in stats_rows})
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(ctls) * len(ns), 3.2))
    width = 0.8 / max(len(ns), 1)
    by = {(r[0], r[1]): r for r in stats_rows}
    for j, n in enumerate(ns):
        xs = [i + j * width for i, c in enumerate(ctls) if (c, n) in by]
        ys = [by[(c, n)][2] for c in ctls if (c, n) in by]
        es = [by[(c, n)][3] for c in ctls if (c, n) in by]
        ax.bar(xs, ys, width, yerr=es, capsize=3, label=f"N = {n}")
    ax.set_xticks([i + width * (len(ns) - 1) / 2 for i in range(len(ctls))], ctls, rotation=30, ha="right")
    ax.axhline(1.0, color="0.4", lw=0.8)
    ax.set_ylabel("final H / best known H")
    ax.set_title(f"{fam}: mean over seeds, 95% interval")
    ax.legend(fontsize=8)
    return fig
