"""Issue 27's targets, measured: the public ``tessellate`` against ``scipy.spatial.Delaunay``, a Gaussian mixture
against the uniform kernel, the peer CoverageControl, and ensembles through the batch engine.

``python benchmarks/fast_path.py [--peer PATH] [--quick]`` writes, atomically, ``reports/bench/fast_path.csv``
(tracked: one row per measurement, with the ratio it is judged by and the target) and
``reports/bench/fast_path.md`` (tracked: the same as a table, quoted by ``docs/benchmarks.md``'s ``fast-path``
block). Every time is the minimum over repeats, in this process, the reference measured alongside:

* ``tessellate/delaunay``: the public ``tessellate`` (default engine, uniform density) over ``Delaunay`` of the
  same points, N = 10, 100, 1 000, 10 000 uniform in a 1024 x 1024 square (target <= 2);
* ``mixture/uniform``: ``tessellate`` under the issue's mixture (three Gaussians of widths 40 to 90, one
  anisotropic, base 0.01, adaptive at ``rtol = 1e-10``) over the uniform one (target <= 3); and the reference
  engine's mixture time for comparison;
* ``peer/mixture``: CoverageControl 1.3.1's ``CoverageSystem.ComputeVoronoiCells`` on its own map of the same
  three Gaussians (its ``_core`` module loaded directly: the package's ``__init__`` imports torch), over ours
  (target >= 20), in alternating fresh processes (``--peer``: the directory holding ``coverage_control/``, an
  unpacked wheel: GPL, benchmark-only, never a dependency);
* ensembles: ``simulate_batch`` of 1 000 runs of 6 agents under an adaptive mixture, agent-steps per second
  (target >= 5e5);
* basin studies (``--sections basin``; about 12 minutes): ``paper.basin_study.basin_runs`` of the paper scenario
  (3 agents, its whole 400 s horizon: 8 000 steps, four times the issue's 2 000) from 10 000 seeded starts under
  ``blf-sign``, and of ``random20`` (20 agents, 4 000 steps) from 1 000, each run classified at its end; in this
  process and on a Dask ``LocalCluster`` of two single-threaded workers; the time (target < 600 s for the paper
  scenario) and the agent-steps per second, classification included.

``--sections`` reruns only the named sections and keeps the other rows of the tracked CSV.

What it cannot show: the time of one machine, under whatever else ran on it (the ratios are what is compared);
the peer computes something else (cells on a pixel map, its own discretisation error), so its ratio is of cost,
not of accuracy.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import Delaunay

from coverage_ctrl import (
    BLFController,
    GaussianMixture,
    Imperfections,
    Region,
    Scenario,
    random_points,
    simulate_batch,
    tessellate,
)
from coverage_ctrl._common.atomic import write_csv, write_text

from doc_blocks import write_block

HERE = Path(__file__).resolve().parent
OUT = HERE.parent / "reports" / "bench"
SIZES = (10, 100, 1000, 10000)
SIDE = 1024.0
#: The issue's mixture: (mean, covariance, weight); widths 40 to 90, one anisotropic.
COMPONENTS = [((300.0, 300.0), np.diag([40.0**2, 40.0**2]), 3e5), ((700.0, 500.0), np.diag([90.0**2, 50.0**2]), 4e5),
              ((500.0, 800.0), np.diag([60.0**2, 60.0**2]), 2e5)]
BASE = 0.01


def mixture() -> GaussianMixture:
    means, covs, weights = zip(*COMPONENTS, strict=True)
    return GaussianMixture(np.array(means), np.array(covs), np.array(weights), base=BASE)


def best(call, repeats: int, number: int = 1) -> float:
    """The minimum over ``repeats`` of the mean time of ``number`` calls (s)."""
    call()
    out = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            call()
        out = min(out, (time.perf_counter() - t0) / number)
    return out


def _budget(n: int, quick: bool) -> tuple[int, int]:
    number = max(1, int((300 if quick else 3000) / n))
    return (3 if quick else 7), number


def tessellation_rows(quick: bool) -> list[dict]:
    sq = Region.rectangle(0.0, 0.0, SIDE, SIDE)
    g = mixture()
    rows = []
    for n in SIZES:
        z = random_points(sq, n, seed=n, margin=1.0)
        reps, number = _budget(n, quick)
        d = best(lambda z=z: Delaunay(z), reps, number)
        u = best(lambda z=z: tessellate(z, sq), reps, number)
        m = best(lambda z=z: tessellate(z, sq, g), reps, max(1, number // 4))
        assert tessellate(z, sq).engine == tessellate(z, sq, g).engine == "clip"
        r = best(lambda z=z: tessellate(z, sq, g, engine="reference"), max(2, reps // 2), max(1, number // 20))
        rows += [dict(measure="tessellate/delaunay", n=n, seconds=u, reference_seconds=d, ratio=u / d, target="<= 2"),
                 dict(measure="mixture/uniform", n=n, seconds=m, reference_seconds=u, ratio=m / u, target="<= 3"),
                 dict(measure="reference-mixture/mixture", n=n, seconds=r, reference_seconds=m, ratio=r / m,
                      target="")]
        print(rows[-3:], flush=True)
    return rows


PEER_PROBE = """
import glob, importlib.util, sys, time
import numpy as np
spec = importlib.util.spec_from_file_location("coverage_control._core",
                                              glob.glob(sys.argv[1] + "/coverage_control/_core*.so")[0])
cc = importlib.util.module_from_spec(spec); spec.loader.exec_module(cc)
n, reps, number = int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
p = cc.Parameters()
p.pWorldMapSize, p.pNumRobots, p.pResolution = 1024, n, 1.0
bnds = cc.BNDVector()
for (mx, my, sx, sy, w) in [(300, 300, 40, 40, 3e5), (700, 500, 90, 50, 4e5), (500, 800, 60, 60, 2e5)]:
    bnds.append(cc.BivariateNormalDistribution(np.array([[mx], [my]], float), np.array([[sx], [sy]], float), w, 0.0))
z = np.random.default_rng(n).uniform(1, 1023, (n, 2))
pts = cc.PointVector()
for x, y in z:
    pts.append(np.array([[x], [y]], float))
system = cc.CoverageSystem(p, bnds, pts)
system.ComputeVoronoiCells()
out = float("inf")
for _ in range(reps):
    t0 = time.perf_counter()
    for _ in range(number):
        system.ComputeVoronoiCells()
    out = min(out, (time.perf_counter() - t0) / number)
print(out)
"""

OURS_PROBE = """
import sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
sys.path.insert(0, sys.argv[5])
from fast_path import mixture, best
from coverage_ctrl import Region, tessellate
n, reps, number = int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
sq = Region.rectangle(0.0, 0.0, 1024.0, 1024.0)
z = np.random.default_rng(n).uniform(1, 1023, (n, 2))
g = mixture()
print(best(lambda: tessellate(z, sq, g), reps, number))
"""


def peer_rows(peer: Path, quick: bool) -> list[dict]:
    """Ours and the peer's, alternating fresh processes (the minimum of each over ``rounds``)."""
    rows = []
    for n in SIZES[:3]:
        reps, number = _budget(n, quick)
        theirs = ours = np.inf
        for _ in range(2 if quick else 3):
            theirs = min(theirs, float(subprocess.run([sys.executable, "-c", PEER_PROBE, str(peer), str(n), str(reps),
                                                       str(max(1, number // 10))], capture_output=True, text=True,
                                                      check=True).stdout.split()[-1]))
            ours = min(ours, float(subprocess.run([sys.executable, "-c", OURS_PROBE, str(HERE.parent), str(n),
                                                   str(reps), str(max(1, number // 4)), str(HERE)],
                                                  capture_output=True, text=True, check=True).stdout.split()[-1]))
        rows.append(dict(measure="peer/mixture", n=n, seconds=ours, reference_seconds=theirs, ratio=theirs / ours,
                         target=">= 20"))
        print(rows[-1], flush=True)
    return rows


def ensemble_rows(quick: bool) -> list[dict]:
    """Ensembles of 6 agents (BLF, the batch engine) in agent-steps per second: 1 000 runs under the issue's mixture
    scaled to the scenario; and, each with the reference loop's speed on the first 20 of its runs, 1 000 runs of the
    moving-Gaussian scenario and 1 000 with sensor noise, an actuation delay and a weaker turn-rate bound (uniform);
    and 20 runs of 100 agents under a mixture (the grid kernel), with the reference loop's speed on 2 of them."""
    from coverage_ctrl.simulation import scenarios

    runs, steps = (100, 20) if quick else (1000, 40)
    base = scenarios.sim6(seed=0)
    lo, hi = base.region.vertices.min(0), base.region.vertices.max(0)
    span = hi - lo
    g = GaussianMixture([lo + 0.3 * span, lo + 0.7 * span], [np.diag((0.2 * span) ** 2), np.diag((0.25 * span) ** 2)],
                        [1.0, 0.5], base=0.1 / base.region.area)
    mixture = [Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=g)
               for s in (scenarios.sim6(seed=k) for k in range(runs))]
    moving = [scenarios.moving_gaussian(6, seed=k) for k in range(runs)]
    sim6 = [scenarios.sim6(seed=k) for k in range(runs)]
    imperfect = Imperfections(noise_z=1e-3 * base.region.diameter, delay=2, turn_rate_scale=0.8)
    cases = [("ensemble-mixture", mixture, None, ">= 5e5", False),
             ("ensemble-moving-mixture", moving, None, "", True),
             ("ensemble-imperfect (noise 1e-3 D, delay 2, turn rate 0.8)", sim6, imperfect, "", True),
             ("ensemble-mixture-100-agents (the grid kernel)", _large_mixture(10 if quick else 20), None, "", True)]
    rows = []
    for measure, scen, imp, target, against_reference in cases:
        simulate_batch(scen[:2], BLFController(), dt=0.05, duration=0.1, imperfections=imp, progress=False)  # compiled
        sec = min(_ensemble_seconds(scen, imp, steps, "batch") for _ in range(3))  # this machine's timings vary 1.5x
        few = 2 if scen[0].n > 6 else 20
        ref = _ensemble_seconds(scen[:few], imp, steps, "reference") * len(scen) / few if against_reference else np.nan
        rows.append(dict(measure=f"{measure} agent-steps/s", n=scen[0].n, seconds=sec, reference_seconds=ref,
                         ratio=len(scen) * scen[0].n * steps / sec, target=target, runs=len(scen), steps=steps))
        print(rows[-1], flush=True)
    return rows


def _large_mixture(runs: int) -> list[Scenario]:
    """``runs`` random starts of 100 agents in the unit square under two Gaussians (one rotated) on a base."""
    from coverage_ctrl.simulation import scenarios

    g = GaussianMixture([[0.3, 0.35], [0.7, 0.6]], [np.diag([0.02, 0.04]), [[0.03, 0.01], [0.01, 0.02]]], [2.0, 1.0],
                        base=0.05)
    return [scenarios.random_scenario(Region.rectangle(0, 0, 1, 1), 100, seed=k, v=0.01, omega0=0.1, density=g)
            for k in range(runs)]


def _ensemble_seconds(scen: list, imp, steps: int, engine: str) -> float:
    """Seconds of one simulate_batch of ``scen`` under BLF over ``steps`` steps of 0.05 s, every run on ``engine``."""
    t0 = time.perf_counter()
    out = simulate_batch(scen, BLFController(), dt=0.05, duration=0.05 * steps, imperfections=imp, progress=False,
                         engine=engine)
    sec = time.perf_counter() - t0
    assert {r.engine for r in out} == {engine}, {r.engine for r in out}
    return sec


def basin_rows(quick: bool) -> list[dict]:
    """The basin study at the issue's scale, in this process and on a LocalCluster: seconds and agent-steps/s."""
    from coverage_ctrl.paper.basin_study import BASIN_SCENARIOS, basin_runs

    basin_runs(["blf-sign"], ["paper"], 2, progress=False)  # compiled
    rows = []
    for scenario, starts in (("paper", 100 if quick else 10000), ("random20", 20 if quick else 1000)):
        s = BASIN_SCENARIOS[scenario]()
        steps = round(s.duration / s.dt)
        for scheduler in (None, "local"):
            t0 = time.perf_counter()
            out = basin_runs(["blf-sign"], [scenario], starts, scheduler=scheduler, workers=2, progress=False)
            sec = time.perf_counter() - t0
            assert len(out) == starts and {r["engine"] for r in out} == {"batch"}, {r["engine"] for r in out}
            where = "1 process" if scheduler is None else "LocalCluster 2 workers"
            rows.append(dict(measure=f"basin {scenario} x {starts} runs ({where}) agent-steps/s", n=s.n, seconds=sec,
                             reference_seconds=np.nan, ratio=starts * s.n * steps / sec,
                             target="< 600 s" if scenario == "paper" else "", runs=starts, steps=steps))
            print(rows[-1], flush=True)
    return rows


#: The sections of the table, in order, and the measures' prefixes each writes.
SECTIONS = {"tessellation": ("tessellate/", "mixture/", "reference-mixture/"), "peer": ("peer/",),
            "ensemble": ("ensemble-",), "basin": ("basin ",)}


def section_of(measure: str) -> str:
    return next(k for k, prefixes in SECTIONS.items() if measure.startswith(prefixes))


def table(frame: pd.DataFrame) -> str:
    """The Markdown table of ``fast_path.csv`` (written to ``fast_path.md`` and the docs' ``fast-path`` block)."""
    lines = ["| measure | N | ours (s) | reference (s) | ratio | target |", "|---|---|---|---|---|---|"]
    for r in frame.itertuples():
        ref = "" if pd.isna(r.reference_seconds) else f"{r.reference_seconds:.3g}"
        target = r.target if isinstance(r.target, str) else ""  # a measure without a target reads back as NaN
        lines.append(f"| {r.measure} | {r.n} | {r.seconds:.3g} | {ref} | {r.ratio:.3g} | {target} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--peer", type=Path, help="an unpacked coverage-control 1.3.1 wheel (benchmark-only)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--sections", nargs="*", choices=list(SECTIONS), default=["tessellation", "peer", "ensemble"],
                    help="what to measure (default all but basin); the other rows of the CSV are kept")
    args = ap.parse_args(argv)
    if "peer" in args.sections and not args.peer:
        args.sections.remove("peer")
    run = {"tessellation": lambda: tessellation_rows(args.quick), "peer": lambda: peer_rows(args.peer, args.quick),
           "ensemble": lambda: ensemble_rows(args.quick), "basin": lambda: basin_rows(args.quick)}
    new = pd.DataFrame([row for k in args.sections for row in run[k]()])
    old = args.out / "fast_path.csv"
    kept = pd.read_csv(old) if old.exists() else new.iloc[:0]
    kept = kept[~kept.measure.map(section_of).isin(args.sections)]
    frame = pd.concat([kept, new], ignore_index=True)
    frame = frame.iloc[sorted(range(len(frame)), key=lambda i: list(SECTIONS).index(section_of(frame.measure[i])))]
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "fast_path.csv", frame)
    md = table(frame)
    write_text(args.out / "fast_path.md", md + "\n")
    if args.out == OUT:
        write_block("fast-path", md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
