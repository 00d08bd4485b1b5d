"""Basin statistics: where the BLF laws and Lloyd end from many seeded starts, with Wilson intervals.

Claim 4 (convergence to a CVT) fails from open sets of initial states; how large those sets are under
a stated distribution of starts is a proportion, measured here: for each controller and scenario,
``starts`` seeded initial states (:func:`~coverage_ctrl.simulation.scenarios.restart`), each run over
the scenario's horizon on the batch engine and its final state classified
(:func:`~coverage_ctrl.analysis.basin.classify_end`). :func:`basin_table` gives each class's share with
its Wilson 95% interval. The intervals are about the distribution the starts were drawn from (uniform
centres at least ``0.2 sqrt(area / N)`` apart and 2% of the diameter from the walls, uniform
headings; for the lab also starts near its 3 x 2 grid, a strict local minimum of H), and nothing else.

The authors' own law (issue on the published implementations) is not registered yet and is not in
the study.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from .._common.progress import Progress
from .._common.validation import is_integer
from ..analysis.basin import EndClass, classify_end, wilson_interval
from ..control.problem import Scenario
from ..geometry.region import Region
from ..simulation import scenarios as sc
from ..simulation.registry import CONTROLLERS
from ..simulation.run import simulate_batch

__all__ = ["BASIN_CONTROLLERS", "BASIN_SCENARIOS", "LAB_GRID_RADII", "basin_runs", "basin_starts", "basin_table",
           "lab_grid", "random20"]

#: The registered controllers of the study (gain 1: the registry's user path).
BASIN_CONTROLLERS = ("blf-sign", "blf-sigmoid", "lloyd")
#: Starts near the lab's 3 x 2 grid: each centre within this distance (mm) of its grid point.
LAB_GRID_RADII = (100.0, 300.0)


def random20(seed: int = 0) -> Scenario:
    """20 agents in a seeded random convex region (the hull of 9 points in ``800 x 600``), ``v = 40``,
    ``w0 = 0.8``, ``w_max = 2`` (the authors' sim6 agents), ``dt = 0.05`` s, 200 s.

    Examples
    --------
    >>> s = random20()
    >>> s.n, s.name, s.dt, s.duration, len(s.region.vertices) >= 3
    (20, 'random20-seed0', 0.05, 200.0, True)
    """
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng([seed, 20])
    pts = rng.uniform([0, 0], [800, 600], (9, 2))
    region = Region.from_vertices(pts[ConvexHull(pts).vertices])
    return sc.random_scenario(region, 20, seed, v=40.0, omega0=0.8, w_max=2.0, name=f"random20-seed{seed}",
                              dt=0.05, duration=200.0)


#: The study's scenarios by name.
BASIN_SCENARIOS: dict[str, Callable[[], Scenario]] = {"paper": sc.paper, "lab": lambda: sc.lab(0),
                                                      "random20": random20}


def lab_grid() -> np.ndarray:
    """The lab's 3 x 2 grid of equal rectangles' centres, shape (6, 2): a CVT of the lab rectangle.

    Examples
    --------
    >>> lab_grid()[:2].round(1).tolist()
    [[683.3, 715.0], [683.3, 2105.0]]
    """
    lo, hi = sc.lab(0).region.vertices.min(axis=0), sc.lab(0).region.vertices.max(axis=0)
    xs = lo[0] + (hi[0] - lo[0]) * np.array([1, 3, 5]) / 6
    ys = lo[1] + (hi[1] - lo[1]) * np.array([1, 3]) / 4
    return np.array([(x, y) for x in xs for y in ys])


def basin_starts(scenario: str, starts: int, seed: int = 0) -> list[tuple[str, Scenario]]:
    """The study's seeded starts of one scenario as ``(stratum, scenario)`` pairs.

    ``"uniform"`` starts everywhere; for ``"lab"`` a tenth of the starts each near its 3 x 2 grid
    (:func:`lab_grid`) within each of :data:`LAB_GRID_RADII` (strata ``"grid+100"``, ``"grid+300"``).

    Examples
    --------
    >>> [k for k, _ in basin_starts("lab", 10)]
    ['uniform', 'uniform', 'uniform', 'uniform', 'uniform', 'uniform', 'uniform', 'uniform', 'grid+100', 'grid+300']
    """
    if scenario not in BASIN_SCENARIOS:
        raise ValueError(f"scenario must be one of {', '.join(BASIN_SCENARIOS)}; got {scenario!r}")
    if not (is_integer(starts) and starts >= 1):
        raise ValueError(f"starts must be an int >= 1; got {starts!r}")
    if not (is_integer(seed) and 0 <= seed < 2**31):
        raise ValueError(f"seed must be an int in [0, 2**31); got {seed!r}")
    base = BASIN_SCENARIOS[scenario]()
    near = LAB_GRID_RADII if scenario == "lab" else ()
    each = starts // 10 if near else 0
    out = []
    for i in range(starts):
        j = i - (starts - each * len(near))
        if j >= 0:
            r = near[j // each]
            out.append((f"grid+{r:g}", sc.restart(base, (seed << 32) + i, around=lab_grid(), radius=r,
                                                   margin=150.0)))
        else:
            out.append(("uniform", sc.restart(base, (seed << 32) + i)))
    return out


def _runs(controller: str, cases: list[tuple[int, str, Scenario]]) -> list[dict[str, Any]]:
    """One chunk: simulate on the batch engine, classify each final state (importable: Dask ships it)."""
    spec = CONTROLLERS[controller]
    scs = [s for _, _, s in cases]
    steps = round(scs[0].duration / scs[0].dt)
    ctls = [spec.make(1.0, s, s.dt) for s in scs]
    results = simulate_batch(scs, ctls, record_every=max(1, steps // 20))
    rows = []
    for (i, stratum, s), res in zip(cases, results, strict=True):
        row: dict[str, Any] = {"controller": controller, "scenario": s.name.rsplit("-start", 1)[0], "stratum": stratum,
                               "start": i, "status": res.status.code.value, "engine": res.engine,
                               "V0": float(res.V[0]), "V_end": float(res.V[-1]), "H_end": float(res.H[-1])}
        if res.status.code.value != "completed" or not np.all(np.isfinite(res.z[-1])):
            rows.append({**row, "kind": EndClass.NOT_CONVERGED.value, "residual": np.nan, "distance": np.nan,
                         "V_found": np.nan, "negative_modes": -1, "message": str(res.status)})
            continue
        rep = classify_end(res.z[-1], s.region, s.density, max_iter=100)
        rows.append({**row, "kind": rep.kind.value, "residual": rep.residual, "distance": rep.distance,
                     "V_found": rep.V_found, "negative_modes": rep.negative_modes, "message": rep.message})
    return rows


def basin_runs(controllers: Iterable[str] = BASIN_CONTROLLERS, scenarios: Iterable[str] = tuple(BASIN_SCENARIOS),
               starts: int = 1000, *, seed: int = 0, chunk: int = 50, scheduler: str | None = None,
               workers: int = 2, progress: bool = True) -> list[dict[str, Any]]:
    """Every run of the study, one row each (controller, scenario, stratum, start, end class and numbers).

    Parameters
    ----------
    controllers, scenarios : iterable of str
        Keys of the registry and of :data:`BASIN_SCENARIOS`.
    starts : int
        Seeded starts per scenario (the same starts for every controller).
    seed : int
    chunk : int
        Runs per batch (and per Dask task).
    scheduler : str, optional
        ``None``: this process; ``"local"``: a Dask ``LocalCluster`` of ``workers`` single-threaded
        processes; or a scheduler's address (``tcp://host:8786``). The rows are the same either way.
    workers : int
    progress : bool

    Examples
    --------
    >>> rows = basin_runs(["lloyd"], ["paper"], starts=2, progress=False)
    >>> [(r["start"], r["kind"]) for r in rows]
    [(0, 'strict local minimum CVT'), (1, 'strict local minimum CVT')]
    """
    controllers = [controllers] if isinstance(controllers, str) else list(controllers)
    scenarios = [scenarios] if isinstance(scenarios, str) else list(scenarios)
    for label, names in (("controllers", controllers), ("scenarios", scenarios)):
        if len(set(names)) != len(names) or not names:
            raise ValueError(f"{label} must be distinct names, at least one; got {names}")
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown:
        raise ValueError(f"controllers must be registered ({', '.join(CONTROLLERS)}); got {', '.join(unknown)}")
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk must be an int >= 1; got {chunk!r}")
    tasks = []
    for name in scenarios:
        cases = [(i, k, s) for i, (k, s) in enumerate(basin_starts(name, starts, seed))]
        for c in controllers:
            tasks += [(c, cases[j:j + chunk]) for j in range(0, len(cases), chunk)]
    rows: list[dict[str, Any]] = []
    with Progress(len(tasks), "basin chunks", enabled=progress) as bar:
        if scheduler is None:
            for done, (c, cases) in enumerate(tasks, 1):
                rows += _runs(c, cases)
                bar.update(done)
        else:
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = (LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
                       if scheduler == "local" else None)
            try:
                with Client(cluster if cluster is not None else scheduler) as client:
                    futures = [client.submit(_runs, c, cases, pure=False) for c, cases in tasks]
                    for done, fut in enumerate(as_completed(futures), 1):
                        rows += fut.result()
                        bar.update(done)
            finally:
                if cluster is not None:
                    cluster.close()
    return sorted(rows, key=lambda r: (r["scenario"], r["controller"], r["start"]))


def basin_table(rows: Iterable[dict[str, Any]] | Any, confidence: float = 0.95) -> Any:
    """Each end class's share per controller, scenario and stratum (``"all"`` and each stratum), with its
    Wilson interval and the median residual (cell sizes) of its runs; every class appears, with 0 where
    none ended there.

    Examples
    --------
    >>> t = basin_table([{"controller": "c", "scenario": "s", "stratum": "uniform", "kind": "saddle CVT"}] * 4)
    >>> t[t.kind == "saddle CVT"][["stratum", "count", "runs", "share"]].values.tolist()
    [['all', 4, 4, 1.0], ['uniform', 4, 4, 1.0]]
    """
    import pandas as pd

    d = pd.DataFrame(list(rows)) if not isinstance(rows, pd.DataFrame) else rows
    need = {"controller", "scenario", "stratum", "kind"}
    if not len(d) or not need <= set(d.columns):
        raise ValueError(f"rows must be basin runs with columns {sorted(need)}; got {len(d)} rows with "
                         f"{sorted(d.columns)}")
    kinds = {k.value for k in EndClass}
    bad = sorted(set(map(str, d.kind)) - kinds)
    if bad or d[sorted(need)].isna().any().any() or (d.stratum == "all").any():
        raise ValueError(f"every row needs a controller, scenario, stratum (not 'all') and a kind of EndClass "
                         f"({', '.join(sorted(kinds))}); unknown kinds: {bad}")
    out = []
    for (c, s), g in d.groupby(["controller", "scenario"], sort=True):
        strata = [("all", g)] + ([(k, h) for k, h in g.groupby("stratum", sort=True)] if "stratum" in g else [])
        for stratum, h in strata:
            for kind in EndClass:
                sel = h[h.kind == kind.value]
                k = len(sel)
                lo, hi = wilson_interval(k, len(h), confidence)
                res = sel.residual.median() if "residual" in sel and k else float("nan")
                out.append({"controller": c, "scenario": s, "stratum": stratum, "kind": kind.value, "count": k,
                            "runs": len(h), "share": k / len(h), "low": float(lo), "high": float(hi),
                            "median_residual": float(res)})
    return pd.DataFrame(out)
