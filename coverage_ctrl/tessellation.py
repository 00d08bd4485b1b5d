"""Voronoi tessellation of a convex region, with cell masses, centroids and costs.

Method (vectorised over agents; no Python loop over cells on the hot path):

1. Delaunay-triangulate the agents. For fewer than three agents, or a set Qhull
   finds degenerate (all collinear), four *guard* points are added on a square of
   half-side ``10 D`` around the region (``D`` its diameter): a point of the region
   is within ``D`` of every agent but more than ``D`` from every guard, so guards
   own nothing inside the region.
2. Each Delaunay edge between two agents whose two triangles have circumcentres
   ``P0, P1`` is the Voronoi edge ``[P0, P1]`` (a ray for a convex-hull edge). It is
   parametrised along the agents' bisector, ``m + s t`` with ``m`` their midpoint,
   which is exact to rounding, and clipped to the region (Liang-Barsky). Agents
   whose clipped edge is longer than ``EDGE_RTOL * D`` are neighbours.
3. The region's boundary is cut at the clipped edges' end points and each piece is
   given to the agent nearest its midpoint.
4. Every cell is the fan of triangles ``(z_i, p, q)`` over its boundary segments
   ``[p, q]`` (``z_i`` is strictly inside its convex cell). Mass, first and second
   moments are sums over the fan: exact polygon formulas for :class:`Uniform`,
   the density's quadrature rule on each fan triangle otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import Delaunay, QhullError, cKDTree

from ._validation import as_points, describe_indices, fmt_point
from .density import Density, Uniform
from .errors import AgentError, ZeroMassError
from .quadrature import triangle_rule
from .region import Region

__all__ = ["EDGE_RTOL", "Tessellation", "tessellate"]

#: A shared Voronoi edge shorter than ``EDGE_RTOL`` times the region's diameter is
#: treated as a point contact (e.g. four co-circular agents), not a neighbour pair.
EDGE_RTOL = 1e-10

_GUARD_SCALE = 10.0


@dataclass(frozen=True, eq=False)
class Tessellation:
    """The bounded Voronoi partition of a region by a set of agents.

    Attributes
    ----------
    points : ndarray, shape (N, 2)
        The generators (virtual centres) ``z_i``.
    region : Region
        The region that is partitioned.
    density : Density
        The density used for the cell integrals.
    mass : ndarray, shape (N,)
        ``M_i = int_{cell i} phi``.
    centroid : ndarray, shape (N, 2)
        ``C_i = (1 / M_i) int_{cell i} q phi``.
    cost : ndarray, shape (N,)
        ``H_i = int_{cell i} |q - z_i|^2 phi`` (the terms of eq. 1).
    neighbors : ndarray of int, shape (E, 2)
        Pairs ``(i, k)``, ``i < k``, whose cells share an edge of positive length.
    edges : ndarray, shape (E, 2, 2)
        The end points of each shared edge, ordered so that agent
        ``neighbors[e, 0]`` lies on its left (the edge runs counter-clockwise
        around that agent's cell), whatever order Qhull returned.
    segment_cell, segment : ndarray, shapes (S,) and (S, 2, 2)
        Every boundary segment of every cell with its owner: the fan the integrals
        are taken over (shared edges appear once per side).
    """

    points: NDArray[np.float64]
    region: Region
    density: Density
    mass: NDArray[np.float64]
    centroid: NDArray[np.float64]
    cost: NDArray[np.float64]
    neighbors: NDArray[np.intp]
    edges: NDArray[np.float64]
    segment_cell: NDArray[np.intp]
    segment: NDArray[np.float64]

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.points.shape[0])

    @cached_property
    def cells(self) -> list[NDArray[np.float64]]:
        """Cell polygons: a list of N vertex arrays, counter-clockwise, not closed."""
        n = self.n
        owner = np.repeat(self.segment_cell, 2)
        pts = self.segment.reshape(-1, 2)
        rel = pts - self.points[owner]
        ang = np.arctan2(rel[:, 1], rel[:, 0])
        order = np.lexsort((ang, owner))
        owner, pts, ang = owner[order], pts[order], ang[order]
        # Drop repeats: a vertex is shared by two segments of the same cell.
        tol = EDGE_RTOL * self.region.diameter
        step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.concatenate([[True], (step > tol) | (np.diff(owner) != 0)])
        owner, pts = owner[keep], pts[keep]
        # The last vertex of a cell may repeat its first (angles wrap around).
        starts = np.searchsorted(owner, np.arange(n))
        ends = np.searchsorted(owner, np.arange(n), side="right")
        wrap = np.linalg.norm(pts[ends - 1] - pts[starts], axis=1) <= tol
        keep = np.ones(len(pts), dtype=bool)
        keep[(ends - 1)[wrap & (ends - starts > 1)]] = False
        owner, pts = owner[keep], pts[keep]
        return np.split(pts, np.searchsorted(owner, np.arange(1, n)))

    def __repr__(self) -> str:
        return f"Tessellation(n={self.n}, neighbors={len(self.neighbors)}, region={self.region!r})"


def _check_agents(z: NDArray[np.float64], region: Region) -> None:
    """Agents must be strictly inside the region and pairwise distinct."""
    if len(z) == 0:
        raise AgentError("points must hold at least one agent; got shape (0, 2)")
    region.require_inside(z, "points")
    # Duplicates are caught by the triangulation (Qhull reports them as coplanar).


def _circumcenters(p: NDArray[np.float64], simplices: NDArray[np.intp]) -> NDArray[np.float64]:
    """Circumcentres, each computed about the vertex opposite its triangle's longest edge.

    The formula's cross product has relative error ``eps / sin(angle at the origin
    vertex)``; by the law of sines the vertex opposite the longest edge has the
    largest sine, so a triangle with one very short edge stays accurate.
    """
    tri = p[simplices]  # (T, 3, 2)
    opp = np.stack([tri[:, 1] - tri[:, 2], tri[:, 2] - tri[:, 0], tri[:, 0] - tri[:, 1]], axis=1)
    first = np.argmax((opp**2).sum(-1), axis=1)
    rows = np.arange(len(tri))
    a = tri[rows, first]
    b = tri[rows, (first + 1) % 3] - a
    c = tri[rows, (first + 2) % 3] - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    b2 = b[:, 0] ** 2 + b[:, 1] ** 2
    c2 = c[:, 0] ** 2 + c[:, 1] ** 2
    ux = (c[:, 1] * b2 - b[:, 1] * c2) / d
    uy = (b[:, 0] * c2 - c[:, 0] * b2) / d
    return a + np.column_stack([ux, uy])


def _delaunay(z: NDArray[np.float64], region: Region):
    """Triangulate the agents, adding guard points only where Qhull needs them."""
    n = len(z)
    if n >= 3:
        try:
            return Delaunay(z), z
        except QhullError:
            pass  # collinear or otherwise degenerate: guards make it full-dimensional
    half = _GUARD_SCALE * region.diameter
    guards = region.center + half * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    pts = np.vstack([z, guards])
    return Delaunay(pts), pts


def _voronoi_edges(z: NDArray[np.float64], region: Region):
    """Agent pairs and their Voronoi edges clipped to the region.

    Returns ``(pairs (E, 2), ends (E, 2, 2))`` with ``pairs[:, 0] < pairs[:, 1]``,
    sorted lexicographically.
    """
    n = len(z)
    tri, pts = _delaunay(z, region)
    if len(tri.coplanar):
        lost, twin = tri.coplanar[:, 0], tri.coplanar[:, 2]
        a, b = sorted((int(lost[0]), int(twin[0])))
        gap = float(np.linalg.norm(pts[a] - pts[b]))
        where = "both at" if gap == 0 else f"{gap:.3g} apart near"
        raise AgentError(
            f"points must be distinct; agents {a} and {b} are {where} "
            f"{fmt_point(pts[a])}, closer than the triangulation can resolve"
            + (f" ({len(lost)} such agents in all)" if len(lost) > 1 else ""),
            np.unique(np.concatenate([lost, twin])),
        )
    simp, nbr = tri.simplices, tri.neighbors
    cc = _circumcenters(pts, simp)
    t = np.repeat(np.arange(len(simp)), 3)
    j = np.tile(np.arange(3), len(simp))
    u = simp[t, (j + 1) % 3]
    v = simp[t, (j + 2) % 3]
    other = nbr[t, j]
    keep = ((other > t) | (other < 0)) & (u < n) & (v < n)
    u, v, t, j, other = u[keep], v[keep], t[keep], j[keep], other[keep]
    # Each Voronoi edge lies on its agents' bisector m + s * tdir, which is known to
    # full precision; the circumcentres only give its extent [s0, s1] along it.
    u, v = np.minimum(u, v), np.maximum(u, v)  # canonical: agent u = i < k = v on the left
    zu, zv = pts[u], pts[v]
    m = 0.5 * (zu + zv)
    gap = zv - zu
    tdir = np.column_stack([-gap[:, 1], gap[:, 0]])
    tdir /= np.sqrt(tdir[:, 0] ** 2 + tdir[:, 1] ** 2)[:, None]
    s0 = np.einsum("ij,ij->i", cc[t] - m, tdir)
    s1 = np.einsum("ij,ij->i", cc[np.maximum(other, 0)] - m, tdir)
    hull = other < 0
    if hull.any():
        # A convex-hull edge's Voronoi edge is a ray from the circumcentre, away from
        # the opposite vertex w; a ray long enough to leave the region stands for it.
        w = pts[simp[t[hull], j[hull]]]
        away = -np.sign(np.einsum("ij,ij->i", w - m[hull], tdir[hull]))
        reach = np.abs(s0[hull]) + np.linalg.norm(m[hull] - region.center, axis=1) + 2 * region.diameter
        s1[hull] = s0[hull] + away * reach
    s_lo, s_hi = np.minimum(s0, s1), np.maximum(s0, s1)
    # Clip the parameter interval against every half-plane, in (m, E) layout.
    num = region.b[:, None] - region.A @ m.T
    den = region.A @ tdir.T
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / den
    s_lo = np.maximum(np.where(den < 0, ratio, -np.inf).max(axis=0), s_lo)
    s_hi = np.minimum(np.where(den > 0, ratio, np.inf).min(axis=0), s_hi)
    parallel_out = ((den == 0) & (num < 0)).any(axis=0)
    keep = (s_hi - s_lo > EDGE_RTOL * region.diameter) & ~parallel_out
    m, tdir, s_lo, s_hi = m[keep], tdir[keep], s_lo[keep], s_hi[keep]
    ends = np.stack([m + s_lo[:, None] * tdir, m + s_hi[:, None] * tdir], axis=1)
    pairs = np.column_stack([u[keep], v[keep]])
    order = np.argsort(pairs[:, 0] * n + pairs[:, 1], kind="stable")
    return pairs[order], ends[order]


def _boundary_pieces(z: NDArray[np.float64], region: Region, ends: NDArray[np.float64]):
    """Cut the region's boundary at the Voronoi edge end points; give each piece an owner.

    Returns ``(owner (P,), pieces (P, 2, 2))``.
    """
    start, tangent, length, normal, offset = region.edge_frames
    m = len(start)
    cand = ends.reshape(-1, 2)
    on_edge = np.abs(cand @ normal.T - offset[None, :]) <= EDGE_RTOL * region.diameter  # (2E, m)
    pt_idx, edge_idx = np.nonzero(on_edge)
    tau = np.einsum("ij,ij->i", cand[pt_idx] - start[edge_idx], tangent[edge_idx])
    tau = np.clip(tau, 0.0, length[edge_idx])
    edge_all = np.concatenate([edge_idx, np.arange(m), np.arange(m)])
    tau_all = np.concatenate([tau, np.zeros(m), length])
    order = np.lexsort((tau_all, edge_all))
    edge_all, tau_all = edge_all[order], tau_all[order]
    same_edge = edge_all[1:] == edge_all[:-1]
    e = edge_all[1:][same_edge]
    a = start[e] + tau_all[:-1][same_edge, None] * tangent[e]
    b = start[e] + tau_all[1:][same_edge, None] * tangent[e]
    mid = 0.5 * (a + b)
    if len(z) * len(mid) <= 4096:  # brute force beats building a tree for a few agents
        owner = np.argmin(((mid[:, None, :] - z[None, :, :]) ** 2).sum(-1), axis=1)
    else:
        owner = cKDTree(z).query(mid)[1]
    return np.asarray(owner, dtype=np.intp), np.stack([a, b], axis=1)


def _fan_integrals(z, cell, seg, density: Density, n: int):
    """Mass, first moment about ``z_i`` and second moment about ``z_i`` of every cell."""
    zc = z[cell]
    p = seg[:, 0] - zc
    q = seg[:, 1] - zc
    area = 0.5 * np.abs(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    if isinstance(density, Uniform):
        rho = float(density.value)
        m_t = rho * area
        s_t = m_t[:, None] * (p + q) / 3.0
        h_t = m_t * (p[:, 0] * (p[:, 0] + q[:, 0]) + p[:, 1] * (p[:, 1] + q[:, 1])
                     + q[:, 0] ** 2 + q[:, 1] ** 2) / 6.0
    else:
        bary, w = triangle_rule(int(density.degree), int(density.refine))
        loc = bary[None, :, 1, None] * p[:, None, :] + bary[None, :, 2, None] * q[:, None, :]
        phi = density((loc + z[cell][:, None, :]).reshape(-1, 2)).reshape(len(p), -1)
        wphi = area[:, None] * w[None, :] * phi  # (T, P)
        m_t = wphi.sum(1)
        s_t = np.einsum("tp,tpc->tc", wphi, loc)
        h_t = np.einsum("tp,tp->t", wphi, (loc**2).sum(-1))
    mass = np.bincount(cell, m_t, minlength=n)
    first = np.column_stack([np.bincount(cell, s_t[:, c], minlength=n) for c in range(2)])
    second = np.bincount(cell, h_t, minlength=n)
    return mass, first, second


def tessellate(points: ArrayLike, region: Region, density: Density | None = None) -> Tessellation:
    """Partition ``region`` into the Voronoi cells of ``points``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Agents (virtual centres), strictly inside the region and pairwise distinct.
    region : Region
        The convex region.
    density : Density, optional
        Weight ``phi``; default :class:`Uniform` (exact polygon integrals).

    Returns
    -------
    Tessellation

    Raises
    ------
    AgentError
        An agent is outside the region, on its boundary, duplicated, or not finite
        (the message names the agents).
    ZeroMassError
        A cell has zero mass under the density.

    Examples
    --------
    >>> sq = Region.rectangle(0, 0, 2, 1)
    >>> t = tessellate([(0.5, 0.5), (1.5, 0.5)], sq)
    >>> t.mass
    array([1., 1.])
    >>> t.centroid
    array([[0.5, 0.5],
           [1.5, 0.5]])
    >>> t.neighbors.tolist(), t.edges[0].tolist()
    ([[0, 1]], [[1.0, 0.0], [1.0, 1.0]])
    """
    if not isinstance(region, Region):
        raise TypeError(f"region must be a Region; got {type(region).__name__}")
    density = Uniform() if density is None else density
    if not (callable(density) and hasattr(density, "degree") and hasattr(density, "refine")):
        raise TypeError(
            f"density must be callable with attributes degree and refine; got {type(density).__name__}"
        )
    z = as_points("points", points, AgentError).copy()  # frozen below; never the caller's array
    _check_agents(z, region)
    n = len(z)
    pairs, ends = _voronoi_edges(z, region)
    owner, pieces = _boundary_pieces(z, region, ends)
    cell = np.concatenate([pairs[:, 0], pairs[:, 1], owner])
    seg = np.concatenate([ends, ends, pieces])
    mass, first, second = _fan_integrals(z, cell, seg, density, n)
    bad = np.flatnonzero(~(mass > 0) | ~np.isfinite(mass))
    if bad.size:
        raise ZeroMassError(
            f"the cells of agents {describe_indices(bad)} have zero (or non-finite) mass under "
            f"the density (mass of agent {int(bad[0])}: {mass[bad[0]]!r}); use a density that is "
            "positive on the whole region (e.g. GaussianMixture(..., base=1e-6))",
            bad,
        )
    centroid = z + first / mass[:, None]
    for arr in (z, mass, centroid, second, pairs, ends, cell, seg):
        arr.setflags(write=False)
    return Tessellation(
        points=z, region=region, density=density, mass=mass, centroid=centroid, cost=second,
        neighbors=pairs, edges=ends, segment_cell=cell, segment=seg,
    )
