"""Named test regions, densities and seeded agent sets shared by the unit tests."""

from __future__ import annotations

import numpy as np

from coverage_ctrl import GaussianMixture, Region, Uniform, random_points
from coverage_ctrl.analysis.checks import exact_cell_moments  # noqa: F401 - re-exported for the tests

REGIONS = {
    "triangle": [(0.0, 0.0), (4.0, 0.0), (1.0, 3.0)],
    "rectangle": [(0.0, 0.0), (8.0, 0.0), (8.0, 6.0), (0.0, 6.0)],
    "pentagon": [(0.0, 0.0), (300.0, 0.0), (800.0, 300.0), (300.0, 600.0), (0.0, 300.0)],
    "thin_skewed": [(0.0, 0.0), (10.0, 0.5), (11.0, 1.3), (0.6, 0.9)],
}


def make_region(name: str) -> Region:
    return Region.from_vertices(REGIONS[name])


def gaussian_mixture_for(region: Region) -> GaussianMixture:
    """Two bumps of width ~ a quarter of the region, plus a floor."""
    lo, hi = region.vertices.min(0), region.vertices.max(0)
    span = hi - lo
    c = region.center
    means = np.array([c + 0.2 * span * np.array([-1, 0.3]), c + 0.25 * span * np.array([0.6, -0.2])])
    covs = np.array([np.diag((0.25 * span) ** 2), np.diag((0.3 * span) ** 2) * [[1, 0.3], [0.3, 1]]])
    covs[1] = (covs[1] + covs[1].T) / 2
    return GaussianMixture(means, covs, [2.0, 1.0], base=0.1 / region.area, degree=12, refine=1)


def density_for(kind: str, region: Region):
    return Uniform() if kind == "uniform" else gaussian_mixture_for(region)


def agents(region: Region, n: int, seed: int = 0) -> np.ndarray:
    """Seeded agents, well separated and away from the boundary (smooth FD checks)."""
    scale = np.sqrt(region.area / n)
    inradius = float(np.max(np.min(region.slack(random_points(region, 2000, seed=99)), axis=1)))
    return random_points(region, n, seed=seed, margin=min(0.05 * scale, 0.3 * inradius),
                         min_separation=0.2 * scale)
