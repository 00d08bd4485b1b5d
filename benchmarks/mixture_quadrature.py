"""Cost and accuracy of the Gaussian-mixture quadrature (issue 12), standalone:
``python benchmarks/mixture_quadrature.py [--repeats R]``.

Cost: min over repeats, in one process, of ``tessellate`` on the same points (``benchmarks/test_speed.py``'s
square and its two-bump mixture) for a uniform density, the mixture at its default adaptive quadrature
(``rtol=1e-10``) and at the former default rule (``degree=10, refine=1``), at N = 100, 1 000 and 10 000.

Accuracy: the worst cell's mass (relative), centroid (over the cell's size ``sqrt(area)``) and second moment
about its agent (over ``M size^2``) against a degree-40 reference refined until a sub-triangle is at most ~2
widths, for the cases of ``tests/test_gaussian_quadrature.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from coverage_ctrl import GaussianMixture, Region, random_points, tessellate

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from test_gaussian_quadrature import CASES, MIXTURES, SQ, _errors, _mixture, _reference  # noqa: E402
from test_speed import REGIONS, _density  # noqa: E402


def best_of(fn, repeats: int) -> float:
    """The minimum wall time of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def cost_table(repeats: int) -> list[str]:
    region: Region = REGIONS["square"]
    new, old = _density("gmm", region), _density("gmm-fixed", region)
    lines = ["| N | uniform [ms] | mixture, adaptive [ms] | / uniform | mixture, degree 10 refine 1 [ms] | / uniform |",
             "| --- | --- | --- | --- | --- | --- |"]
    for n in (100, 1000, 10000):
        z = random_points(region, n, seed=n, margin=1e-4 * region.diameter)
        t_u = best_of(lambda z=z: tessellate(z, region), repeats)
        t_new = best_of(lambda z=z: tessellate(z, region, new), repeats)
        t_old = best_of(lambda z=z: tessellate(z, region, old), max(1, repeats // 3) if n > 1000 else repeats)
        lines.append(f"| {n} | {1e3 * t_u:.1f} | {1e3 * t_new:.1f} | {t_new / t_u:.1f}x | {1e3 * t_old:.0f} | "
                     f"{t_old / t_u:.0f}x |")
    return lines


def accuracy_table() -> list[str]:
    lines = ["| case | N | adaptive: mass, centroid, 2nd moment | degree 10 refine 1: mass, centroid, 2nd moment |",
             "| --- | --- | --- | --- |"]
    for name, n in CASES:
        spec = MIXTURES[name]
        z = random_points(SQ, n, seed=n + 1, margin=1e-3)
        ref = tessellate(z, SQ, _reference(spec, z))
        new = _errors(tessellate(z, SQ, _mixture(spec)), ref)
        old = _errors(tessellate(z, SQ, _mixture(spec, degree=10, refine=1)), ref)
        lines.append(f"| {name} | {n} | " + ", ".join(f"{e:.1e}" for e in new) + " | "
                     + ", ".join(f"{e:.1e}" for e in old) + " |")
    lines.append("")
    z = np.array([[0.2, 0.3]])
    for kw, label in (({}, "adaptive"), ({"degree": 10, "refine": 1}, "degree 10 refine 1")):
        narrow = GaussianMixture([[0.5, 0.5]], [1e-4 * np.eye(2)], [1.0], **kw)
        lines.append(f"One agent, a Gaussian of width 0.01 in the unit square (mass 1), {label}: "
                     f"mass {tessellate(z, SQ, narrow).mass[0]:.12g}")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7, help="calls per timing; the minimum is reported")
    args = ap.parse_args(argv)
    print("\n".join(cost_table(args.repeats)))
    print()
    print("\n".join(accuracy_table()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
