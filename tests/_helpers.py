"""Named test regions, densities and seeded agent sets shared by the unit tests."""

from __future__ import annotations

import numpy as np

from coverage_ctrl import GaussianMixture, Region, Uniform, random_points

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


def exact_cell_moments(points: np.ndarray, region, i: int) -> tuple[float, np.ndarray]:
    """Area and centroid of agent i's cell in exact rational arithmetic.

    The float inputs define the cell exactly: it is the region clipped by the
    half-planes ``<z_k - z_i, q> <= (|z_k|^2 - |z_i|^2) / 2``. Clipping a convex
    polygon by each of them with Fractions (Sutherland-Hodgman) is an independent
    reference with no rounding at all.
    """
    from fractions import Fraction as F

    poly = [(F(x), F(y)) for x, y in region.vertices]
    zi = tuple(map(F, points[i]))
    for k, pk in enumerate(points):
        if k == i:
            continue
        zk = tuple(map(F, pk))
        nx, ny = zk[0] - zi[0], zk[1] - zi[1]
        c = (zk[0] ** 2 + zk[1] ** 2 - zi[0] ** 2 - zi[1] ** 2) / 2
        side = [nx * x + ny * y - c for x, y in poly]
        out = []
        for j in range(len(poly)):
            p, q, sp, sq = poly[j], poly[(j + 1) % len(poly)], side[j], side[(j + 1) % len(poly)]
            if sp <= 0:
                out.append(p)
            if (sp < 0 < sq) or (sq < 0 < sp):
                t = sp / (sp - sq)
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        poly = out
    area = cx = cy = F(0)
    for j in range(len(poly)):
        (x0, y0), (x1, y1) = poly[j], poly[(j + 1) % len(poly)]
        cr = x0 * y1 - x1 * y0
        area += cr / 2
        cx += (x0 + x1) * cr / 6
        cy += (y0 + y1) * cr / 6
    return float(area), np.array([float(cx / area), float(cy / area)])
