"""A 50-digit oracle for cell quantities: the arbiter when the clip kernel and the reference disagree.

A Voronoi cell is, by definition, the region intersected with the half-planes nearer its agent
than each other agent. This module computes exactly that in :mod:`decimal` at 50 digits (the region's
corners and the agents taken as exact), and differentiates by central differences (``h = 1e-25 D``,
an error of about ``h^2``): no edge labels, no formula from :mod:`coverage_ctrl.geometry.jacobian`, no
topology decision that rounding can flip. It is slow (pure Python), so the differential property
calls it only for the quantities and agents where the two fast paths disagree.
"""

from __future__ import annotations

import decimal
from decimal import Decimal

import numpy as np

from coverage_ctrl import Region

DPS = 50

Point = tuple  # (Decimal, Decimal)
_CONTEXT = decimal.Context(prec=DPS)


def _precise(f):
    """Run ``f`` at :data:`DPS` digits."""
    def wrapped(*args, **kwargs):
        with decimal.localcontext(_CONTEXT):
            return f(*args, **kwargs)
    return wrapped


def _clip(poly: list[Point], a: Point, c) -> list[Point]:
    """``poly`` intersected with ``<a, x> <= c``."""
    out = []
    n = len(poly)
    for k in range(n):
        p, q = poly[k], poly[(k + 1) % n]
        sp = a[0] * p[0] + a[1] * p[1] - c
        sq = a[0] * q[0] + a[1] * q[1] - c
        if sp <= 0:
            out.append(p)
        if (sp <= 0) != (sq <= 0):
            t = sp / (sp - sq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


class Exact:
    """The cells of ``z`` in ``region`` (uniform density 1) at :data:`DPS` digits."""

    def __init__(self, region: Region, z: np.ndarray, reach: np.ndarray):
        """``reach`` (shape (N,)): an upper bound on each cell's farthest corner from its agent, so that
        :meth:`g` finds the cells ``z_k`` moves without computing every cell."""
        self.reach = np.asarray(reach, dtype=float)
        self.points = np.asarray(z, dtype=float)
        self.region = region
        self.V = [(Decimal(float(x)), Decimal(float(y))) for x, y in region.vertices]  # exact conversions
        self.A = [(Decimal(float(x)), Decimal(float(y))) for x, y in region.A]
        self.b = [Decimal(float(v)) for v in region.b]
        self.z = [(Decimal(float(x)), Decimal(float(y))) for x, y in z]
        self.h = _CONTEXT.multiply(Decimal(10) ** -25, Decimal(float(region.diameter)))

    def cell(self, Z: list[Point], i: int) -> list[Point]:
        """Cell ``i``: the region clipped by every other agent's bisector, nearest first, stopping where the
        next bisector is beyond the cell's farthest corner (so is every later one: exact, not a heuristic)."""
        zi = Z[i]
        d2 = [((Z[j][0] - zi[0]) ** 2 + (Z[j][1] - zi[1]) ** 2, j) for j in range(len(Z)) if j != i]
        poly = self.V
        for dist2, j in sorted(d2):
            if dist2 / 4 >= max((p[0] - zi[0]) ** 2 + (p[1] - zi[1]) ** 2 for p in poly):
                break
            a = (Z[j][0] - zi[0], Z[j][1] - zi[1])
            poly = _clip(poly, a, (Z[j][0] ** 2 + Z[j][1] ** 2 - zi[0] ** 2 - zi[1] ** 2) / 2)
        return poly

    @_precise
    def moments(self, Z: list[Point], i: int) -> tuple:
        """Mass, centroid and cost ``int |q - z_i|^2`` of cell ``i``."""
        poly = self.cell(Z, i)
        n = len(poly)
        a2 = sx = sy = s2 = Decimal(0)
        zx, zy = Z[i]
        for k in range(n):
            x0, y0 = poly[k][0] - zx, poly[k][1] - zy
            x1, y1 = poly[(k + 1) % n][0] - zx, poly[(k + 1) % n][1] - zy
            cr = x0 * y1 - x1 * y0
            a2 += cr
            sx += (x0 + x1) * cr
            sy += (y0 + y1) * cr
            s2 += (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * cr
        return a2 / 2, (zx + sx / (3 * a2), zy + sy / (3 * a2)), s2 / 12

    def _moved(self, k: int, axis: int, step) -> list[Point]:
        Z = list(self.z)
        p = list(Z[k])
        p[axis] += step
        Z[k] = (p[0], p[1])
        return Z

    @_precise
    def centroid_row(self, i: int, cols: list[int]) -> dict[int, np.ndarray]:
        """``dC_i/dz_k`` for ``k`` in ``cols``, by central differences."""
        out = {}
        for k in cols:
            block = np.zeros((2, 2))
            for b in range(2):
                cp = self.moments(self._moved(k, b, self.h), i)[1]
                cm = self.moments(self._moved(k, b, -self.h), i)[1]
                for a in range(2):
                    block[a, b] = float((cp[a] - cm[a]) / (2 * self.h))
            out[k] = block
        return out

    @_precise
    def blf(self, Z: list[Point], agents: list[int]):
        """``sum_i |z_i - C_i|^2 / 2 sum_w 1 / s_w(z_i)`` over ``agents`` (module blf)."""
        total = Decimal(0)
        for i in agents:
            cx, cy = self.moments(Z, i)[1]
            beta = sum(1 / (bw - (aw[0] * Z[i][0] + aw[1] * Z[i][1])) for aw, bw in zip(self.A, self.b, strict=True))
            total += ((Z[i][0] - cx) ** 2 + (Z[i][1] - cy) ** 2) / 2 * beta
        return total

    @_precise
    def g(self, k: int) -> np.ndarray:
        """``g_k = dV/dz_k``, by central differences over the cells ``z_k`` can move (its own, and those whose
        reach it is within, with a margin for the step)."""
        d = np.hypot(*(self.points - self.points[k]).T)
        near = [int(i) for i in np.flatnonzero((d < 2.0 * self.reach) | (np.arange(len(d)) == k))]
        return np.array([float((self.blf(self._moved(k, b, self.h), near) - self.blf(self._moved(k, b, -self.h), near))
                               / (2 * self.h)) for b in range(2)])
