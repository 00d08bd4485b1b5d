"""Speed of the core pipeline against ``scipy.spatial.Delaunay`` on the same points.

Every case records ``extra_info`` (case, region, density, n) so that
``benchmarks/run.py`` can turn the JSON into ratios against the Delaunay time of
the same region and N, measured in the same run.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from coverage_ctrl import Region, blf_gradient, centroid_jacobian, random_points, tessellate

REGIONS = {
    "square": Region.rectangle(0.0, 0.0, 1.0, 1.0),
    "pentagon": Region.from_vertices([(0, 0), (300, 0), (800, 300), (300, 600), (0, 300)]),
}
SIZES = [10, 100, 1000, 10000]


def _points(region: str, n: int) -> np.ndarray:
    return random_points(REGIONS[region], n, seed=n)


def _tag(benchmark, case: str, region: str, n: int, density: str = "uniform") -> None:
    benchmark.group = f"{region} n={n}"
    benchmark.extra_info.update(case=case, region=region, n=n, density=density)


def gradient_pipeline(z: np.ndarray, region: Region) -> np.ndarray:
    """What a controller needs each step: cells, centroid Jacobian, BLF gradient sums."""
    t = tessellate(z, region)
    return blf_gradient(t, jacobian=centroid_jacobian(t)).total()


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_delaunay(benchmark, region, n):
    z = _points(region, n)
    _tag(benchmark, "delaunay", region, n)
    tri = benchmark(Delaunay, z)
    assert tri.simplices.shape[1] == 3


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_tessellate(benchmark, region, n):
    z = _points(region, n)
    _tag(benchmark, "tessellate", region, n)
    t = benchmark(tessellate, z, REGIONS[region])
    assert t.mass.sum() == pytest.approx(REGIONS[region].area, rel=1e-12)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_gradient_pipeline(benchmark, region, n):
    z = _points(region, n)
    _tag(benchmark, "tessellate+jacobian+blf_gradient", region, n)
    g = benchmark(gradient_pipeline, z, REGIONS[region])
    assert g.shape == (n, 2) and np.all(np.isfinite(g))
