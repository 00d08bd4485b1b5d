"""The exact oracle: a Voronoi cell as its definition, the region clipped by the half-planes nearer its
agent than each other agent, in exact arithmetic. One clipping routine serves two number types:

* rational (:class:`fractions.Fraction`): no rounding at all, for cell moments and shared edges
  (:func:`exact_cell`, :func:`exact_cell_moments`, :func:`exact_shared_edge`; re-exported by
  :mod:`coverage_ctrl.checks`);
* 50 decimal digits (:class:`Oracle50`): cells, moments, the centroid Jacobian and the BLF
  gradient by central differences at ``h = 1e-25 D`` (error about ``h^2``), where rationals would
  grow without bound. The differential property of the clip kernel calls it where the two fast paths
  disagree.

No edge labels, no formula from :mod:`.jacobian`, no topology decision that rounding can flip. Both
are slow (pure Python): for tests and for arbitrating disagreements. The float inputs (agents, the
region's corners and half-planes) are taken as exact.
"""

from __future__ import annotations

import decimal
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._common.validation import as_points
from .region import Region

__all__ = ["DPS", "Oracle50", "clip_half_plane", "exact_cell", "exact_cell_moments", "exact_shared_edge"]

#: Digits of :class:`Oracle50`.
DPS = 50
_CONTEXT = decimal.Context(prec=DPS)


def clip_half_plane(poly: list[tuple[Any, Any]], a: tuple[Any, Any], c: Any) -> list[tuple[Any, Any]]:
    """``poly`` (a convex polygon, counter-clockwise) intersected with ``<a, x> <= c``, in the arithmetic of
    its coordinates (Sutherland-Hodgman: exact for rationals, to the context's digits for decimals).

    Parameters
    ----------
    poly : list of (x, y)
        The polygon's vertices.
    a : (x, y)
        The half-plane's normal.
    c : number
        Its offset.

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> square = [(F(0), F(0)), (F(1), F(0)), (F(1), F(1)), (F(0), F(1))]
    >>> [(float(x), float(y)) for x, y in clip_half_plane(square, (F(1), F(0)), F(1, 2))]
    [(0.0, 0.0), (0.5, 0.0), (0.5, 1.0), (0.0, 1.0)]
    """
    out = []
    n = len(poly)
    side = [a[0] * x + a[1] * y - c for x, y in poly]
    for j in range(n):
        p, q, sp, sq = poly[j], poly[(j + 1) % n], side[j], side[(j + 1) % n]
        if sp <= 0:
            out.append(p)
        if (sp < 0 < sq) or (sq < 0 < sp):
            t = sp / (sp - sq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _cell(corners: list[tuple[Any, Any]], Z: list[tuple[Any, Any]], i: int) -> list[tuple[Any, Any]]:
    """Cell ``i`` of the agents ``Z`` in the polygon ``corners``: clipped by every other agent's bisector,
    nearest first, stopping where the next bisector is beyond the cell's farthest corner (so is every later
    one: exact, not a heuristic)."""
    zi = Z[i]
    d2 = sorted(((Z[j][0] - zi[0]) ** 2 + (Z[j][1] - zi[1]) ** 2, j) for j in range(len(Z)) if j != i)
    poly = corners
    for dist2, j in d2:
        if not poly or dist2 / 4 >= max((p[0] - zi[0]) ** 2 + (p[1] - zi[1]) ** 2 for p in poly):
            break
        a = (Z[j][0] - zi[0], Z[j][1] - zi[1])
        poly = clip_half_plane(poly, a, (Z[j][0] ** 2 + Z[j][1] ** 2 - zi[0] ** 2 - zi[1] ** 2) / 2)
    return poly


def _moments(poly: list[tuple[Any, Any]], zi: tuple[Any, Any], zero: Any) -> tuple[Any, tuple[Any, Any], Any]:
    """Area, centroid and ``int |q - z_i|^2`` of a polygon, about ``zi`` (exact in the number type)."""
    a2 = sx = sy = s2 = zero
    n = len(poly)
    for k in range(n):
        x0, y0 = poly[k][0] - zi[0], poly[k][1] - zi[1]
        x1, y1 = poly[(k + 1) % n][0] - zi[0], poly[(k + 1) % n][1] - zi[1]
        cr = x0 * y1 - x1 * y0
        a2 += cr
        sx += (x0 + x1) * cr
        sy += (y0 + y1) * cr
        s2 += (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * cr
    return a2 / 2, (zi[0] + sx / (3 * a2), zi[1] + sy / (3 * a2)), s2 / 12


def _rational(points: NDArray[np.float64]) -> list[tuple[Fraction, Fraction]]:
    return [(Fraction(float(x)), Fraction(float(y))) for x, y in points]


def exact_cell(points: ArrayLike, region: Region, i: int) -> list[tuple[Fraction, Fraction]]:
    """Agent ``i``'s cell as exact rational vertices, counter-clockwise.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        The agents.
    region : Region
        The region.
    i : int
        The agent.

    Examples
    --------
    >>> [tuple(map(float, v)) for v in exact_cell([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), 1)]
    [(0.5, 0.0), (1.0, 0.0), (1.0, 1.0), (0.5, 1.0)]
    """
    return _cell(_rational(region.vertices), _rational(as_points("points", points)), i)


def exact_cell_moments(points: ArrayLike, region: Region, i: int) -> tuple[float, NDArray[np.float64]]:
    """Area and centroid of agent ``i``'s cell in exact rational arithmetic, rounded once to floats.

    The float inputs define the cell exactly: it is the region clipped by the half-planes
    ``<z_k - z_i, q> <= (|z_k|^2 - |z_i|^2) / 2``. Clipping a convex polygon by each of them with
    Fractions (Sutherland-Hodgman) is an independent reference with no rounding at all.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        The agents.
    region : Region
        The region.
    i : int
        The agent.

    Examples
    --------
    >>> area, c = exact_cell_moments([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), 0)
    >>> area, c.tolist()
    (0.5, [0.25, 0.5])
    """
    z = _rational(as_points("points", points))
    area, (cx, cy), _ = _moments(_cell(_rational(region.vertices), z, i), z[i], Fraction(0))
    return float(area), np.array([float(cx), float(cy)])


def exact_shared_edge(points: ArrayLike, region: Region, i: int, k: int) -> float:
    """Length of the edge cells ``i`` and ``k`` share, from ``i``'s exact rational cell.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        The agents.
    region : Region
        The region.
    i, k : int
        The two agents.

    Examples
    --------
    >>> exact_shared_edge([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), 0, 1)
    1.0
    """
    z = _rational(as_points("points", points))
    poly = _cell(_rational(region.vertices), z, i)
    zi, zk = z[i], z[k]
    nx, ny = zk[0] - zi[0], zk[1] - zi[1]
    c = (zk[0] ** 2 + zk[1] ** 2 - zi[0] ** 2 - zi[1] ** 2) / 2
    on = [nx * x + ny * y == c for x, y in poly]
    total = 0.0
    for j in range(len(poly)):
        if on[j] and on[(j + 1) % len(poly)]:
            (x0, y0), (x1, y1) = poly[j], poly[(j + 1) % len(poly)]
            total += float(np.hypot(float(x1 - x0), float(y1 - y0)))
    return total


def _precise(f):
    """Run ``f`` at :data:`DPS` digits."""
    def wrapped(*args, **kwargs):
        with decimal.localcontext(_CONTEXT):
            return f(*args, **kwargs)
    return wrapped


class Oracle50:
    """The cells of ``z`` in ``region`` (uniform density 1) at :data:`DPS` digits, with derivatives by
    central differences.

    Parameters
    ----------
    region : Region
        The region.
    z : array_like, shape (N, 2)
        The agents.
    reach : array_like, shape (N,)
        An upper bound on each cell's farthest corner from its agent, so that :meth:`g` finds the cells
        ``z_k`` moves without computing every cell.

    Examples
    --------
    >>> o = Oracle50(Region.rectangle(0, 0, 1, 1), [(0.25, 0.5), (0.75, 0.5)], reach=[1.0, 1.0])
    >>> mass, centroid, cost = o.moments(o.z, 0)
    >>> float(mass), [float(c) for c in centroid], round(float(o.centroid_row(0, [1])[1][0, 0]), 12)
    (0.5, [0.25, 0.5], 0.25)
    """

    def __init__(self, region: Region, z: ArrayLike, reach: ArrayLike) -> None:
        self.reach = np.asarray(reach, dtype=float)
        self.points = np.asarray(z, dtype=float)
        self.region = region
        self.V = [(Decimal(float(x)), Decimal(float(y))) for x, y in region.vertices]  # exact conversions
        self.A = [(Decimal(float(x)), Decimal(float(y))) for x, y in region.A]
        self.b = [Decimal(float(v)) for v in region.b]
        self.z = [(Decimal(float(x)), Decimal(float(y))) for x, y in self.points]
        self.h = _CONTEXT.multiply(Decimal(10) ** -25, Decimal(float(region.diameter)))

    @_precise
    def cell(self, Z: list[tuple[Decimal, Decimal]], i: int) -> list[tuple[Decimal, Decimal]]:
        """Cell ``i`` of the agents ``Z``."""
        return _cell(self.V, Z, i)

    @_precise
    def moments(self, Z: list[tuple[Decimal, Decimal]], i: int) -> tuple:
        """Mass, centroid and cost ``int |q - z_i|^2`` of cell ``i``."""
        return _moments(_cell(self.V, Z, i), Z[i], Decimal(0))

    def _moved(self, k: int, axis: int, step: Decimal) -> list[tuple[Decimal, Decimal]]:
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
    def blf(self, Z: list[tuple[Decimal, Decimal]], agents: list[int]) -> Decimal:
        """``sum_i |z_i - C_i|^2 / 2 sum_w 1 / s_w(z_i)`` over ``agents`` (:mod:`coverage_ctrl.control.blf`)."""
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
