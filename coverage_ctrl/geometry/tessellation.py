"""Voronoi tessellation of a convex region, with cell masses, centroids and costs.

Method (vectorised over agents; no Python loop over cells on the hot path). Everything
geometric runs in the region's local frame (``Region.local_frame``, centred on its corners'
mean), so a region far from the origin is as accurate as one at it; differences between
agents are taken from the caller's coordinates, which are exact for nearby agents.

1. Delaunay-triangulate the agents (its topology only is used). For fewer than three agents,
   or a set Qhull finds degenerate (all collinear), four *guard* points are added on a square
   of half-side ``10 D`` (``D`` the diameter): guards own nothing inside the region. Agents
   Qhull cannot separate (closer than about ``sqrt(eps) D``) are triangulated again with
   joggled input; closer than ``MIN_SEPARATION_RTOL D`` they are duplicates.
2. Each Delaunay edge between agents ``u < v`` is their bisector ``m + s t`` (exact to
   rounding), and its extent ``[lo, hi]`` comes from 1-D inequalities ``alpha s <= beta``,
   one per region half-plane and one per third vertex of its triangles, each evaluated from
   the agents themselves. Why not circumcentres: three nearly collinear agents have a
   circumcentre ~1e14 away whose *sign* is rounding noise, and an edge extent read from it is
   garbage (found: masses summing to 9.36 in a region of area 9). A 1-D bound from a nearly
   collinear agent is either far outside the region or empties the edge, whichever way its
   tiny coefficient is rounded, which is what the exact bound does; where the third agent is
   within a sine of 1e-3 of the edge's line, ``alpha`` is their orientation computed from their
   own coordinates with error-free products and sums (one rounding). The region's own bounds
   are the lines of its edges (``Region.local_frame``), so each is an edge index. Edges of
   positive length are cell boundaries; those longer than ``EDGE_RTOL D`` make their agents
   neighbours.
3. The region's boundary is cut at the edge ends that lie on it: an end lies on edge ``j`` if
   ``j``'s bound decided it, or if the agent that did puts it within that agent bound's own
   rounding of ``j`` (never a fixed distance: ``EDGE_RTOL D`` once cut the Voronoi vertices of a
   cell 1e-11 D thin into the wall). An end beyond edge ``j``'s ends (a nearly parallel
   neighbour bound it) moves on to the edge it lies on. Each piece is given to the nearer of
   its two nearest agents, decided from exact differences.
4. Every cell is the fan of triangles ``(z_i, p, q)`` over its boundary segments ``[p, q]``,
   all oriented counter-clockwise, with ``p, q`` relative to ``z_i``: an edge end as
   ``+-g / 2 + s t`` from the agents' difference ``g``, a region corner as ``V_j - z_i`` from the
   caller's coordinates (the local frame's rounding, eps D, is the whole width of a cell 1e-12 D
   thin). Mass, first and second moments are sums over the fan:
   exact polygon formulas for :class:`Uniform`, the density's quadrature rule otherwise (a
   negative or NaN density at a node is a :class:`~coverage_ctrl.DensityError`).
5. **Consistency check** (always on, a few percent of the cost; :func:`~._consistency.inconsistent`): every
   agent has a cell of positive area and lies inside it, shares a Voronoi edge with another
   agent (if any), every cell closes, every centroid lies in its cell, the areas sum to the
   region's, and every boundary piece that ends at a Voronoi edge belongs to one of that
   edge's agents (:func:`~._consistency.misowned`). On failure one repair pass recomputes every
   edge from every pair (up to 64 agents: no triangulation decisions at all) or from every pair
   two Delaunay hops apart (Qhull's diagonal choice for near-co-circular agents is a decision
   below rounding that can drop an edge 1e-8 of the region long); if that fails too,
   :class:`~coverage_ctrl.TessellationError`. Where a Delaunay triangle is a sliver the repair
   pass runs even if the first result passes, and is kept if it passes too (Qhull's topology
   of a sliver is a decision below rounding). The invariants are necessary, not sufficient
   (see *Geometry that is never silently wrong* in docs/geometry.md for a case they once missed and
   what tests stand behind them).

**Accuracy.** A cell's vertices are floating-point coordinates, each rounded by its spacing
``e`` (``e = 2.2e-16`` at coordinates near 1). Masses are accurate to about ``e`` times the
cell's perimeter ``P``; a centroid to about ``4 e max(1, P^2 / (16 A))`` for a cell of area
``A``: ``4 e`` for a square cell, but ``1e-6 D`` for a strip ``2e-12 D`` wide and ``1 D``
long, whose exact cell, rounded to floats, already has its centroid that far off. The
partition property (:func:`coverage_ctrl.verification.partition.check_partition`) allows
exactly that on top of its tolerance. **Except near co-circular agents**: where four or more
agents lie within about ``1e-10 D`` of a common circle, which of them share the tiny edges
there is Qhull's decision below rounding (and edges under ``EDGE_RTOL D`` are point contacts),
so a cell can be off by up to about that gap. Found by the clip kernel's differential property
against a 50-digit oracle: five agents ``1e-11`` off co-circular in a sliver, a centroid
``2.5e-12 D`` off and a Jacobian row ``1e-7`` (the clip kernel, :func:`~coverage_ctrl.geometry.cellclip.clip_cells`,
has no topology to decide and was ``1e-16`` and ``3e-13`` off). Worse, and not fixed: a ring of ``N``
co-circular agents without a centre agent meets in one Voronoi vertex of degree ``N``, about which
the cells zig-zag (1 000 agents: centroids ``2.7e-11 D`` off; 5 000: ``3.3e-9 D``, the masses ``3e-11``
over the area, within what the consistency check allows for so many cells; a strict ``xfail`` test
keeps it). This is the geometry's contract for a uniform density;
a non-uniform density adds its quadrature error: about ``rtol`` relative for a
:class:`~coverage_ctrl.GaussianMixture` at its default adaptive quadrature (its docstring states the
contract), otherwise depending on ``degree`` and ``refine`` against the density's length scales,
not bounded here.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse import triu as sparse_triu
from scipy.spatial import Delaunay, QhullError, cKDTree

from .._common.errors import AgentError, DensityError, TessellationError, ZeroMassError
from .._common.validation import as_points, describe_indices, fmt_point
from ._consistency import EDGE_RTOL, inconsistent, misowned
from ._mixture import fan_moments
from ._partition_types import Attempt, BoundaryGroups, EdgeExtents, FanMoments, VoronoiEdges
from ._predicates import orientation
from .cellclip import ClippedPartition, ClipStatus, clipped_partition, polygon_supported
from .density import Density, GaussianMixture, Uniform, density_values
from .quadrature import triangle_rule
from .region import Region

__all__ = ["EDGE_RTOL", "MIN_SEPARATION_RTOL", "TESSELLATE_ENGINES", "Tessellation", "tessellate"]

_GUARD_SCALE = 10.0

#: Agents closer than this, relative to the region's diameter, count as duplicates.
MIN_SEPARATION_RTOL = 1e-12
#: Candidate entries (agents bounding an edge, times edges) computed at once; beyond, chunks of edges.
_EXTENT_CHUNK = 2_000_000
#: Up to this many agents the repair pass takes every pair and every constraint (O(N^3)).
_BRUTE_FORCE_MAX = 64
#: Above that, the repair pass takes every pair near the failed cells, bounded by every agent
#: near them, while this many (pair, candidate) entries or fewer; beyond, the two-hop pairs only.
_LOCAL_BRUTE_MAX = 2_000_000
_EPS = float(np.finfo(float).eps)
_TINY = float(np.finfo(float).tiny)
#: Boundary pieces: the difference of the two nearest agents' distances below which rounding
#: may have ranked the true nearest third or later (then every agent is compared): this times
#: the distance, plus ``_TIE_DTOL`` times the diameter (the local frame's rounding of the agents).
_TIE_RTOL = 1e-12
_TIE_DTOL = 8.0 * _EPS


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
    engine : {"clip", "reference"}
        Which partition computed it (:func:`tessellate`'s ``engine``).

    Examples
    --------
    >>> t = tessellate([(0.5, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1))
    >>> t.n, t.mass.tolist(), t.cost.round(6).tolist()
    (2, [1.0, 1.0], [0.166667, 0.166667])
    >>> t.cells[1].tolist()
    [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]]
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
    engine: str = "reference"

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
        # angles about the mean of each cell's segment ends, which is inside the (convex) cell:
        # an agent can sit within rounding of its cell's boundary (found: three agents one
        # coordinate spacing apart at 1e8, whose cells sorted about the agent self-intersected)
        count = np.bincount(owner, minlength=n)
        inner = np.column_stack([np.bincount(owner, pts[:, k], minlength=n) for k in (0, 1)]) / count[:, None]
        rel = pts - inner[owner]
        ang = np.arctan2(rel[:, 1], rel[:, 0])
        order = np.lexsort((ang, owner))
        owner, pts, ang = owner[order], pts[order], ang[order]
        # Drop repeats: a vertex is shared by two segments of the same cell (computed twice, equal to
        # rounding; a tolerance of EDGE_RTOL D merged every vertex of a cell of agents 1e-9 D apart).
        tol = 1e-13 * self.region.diameter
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


def _delaunay(zl: NDArray[np.float64], diameter: float, joggle: bool = False):
    """Triangulate the agents (local frame), adding guard points only where Qhull needs them."""
    n = len(zl)
    options = "QJ Qbb" if joggle else None
    # Qhull triangulates the agents about their own mean: its in-circle tests lose the precision
    # of a cluster far from the origin (found: 6 agents 1e-8 D apart 0.23 D from the region's
    # centre, two of which the joggled triangulation left out without reporting them)
    shift = zl.mean(axis=0)
    if n >= 3:
        try:
            tri = Delaunay(zl - shift, qhull_options=options)
        except QhullError:
            tri = None  # collinear or otherwise degenerate: guards make it full-dimensional
        # Qhull's point at infinity ("Qz") can be left in the triangles of a nearly degenerate set
        # (found: six collinear agents in a thin region, a triangle naming point 6 of 6): guards too
        if tri is not None and tri.simplices.max(initial=0) < n:
            return tri, zl
    half = _GUARD_SCALE * diameter
    guards = half * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    return Delaunay(np.vstack([zl - shift, guards]), qhull_options=options), np.vstack([zl, guards + shift])


def _triangulate(z: NDArray[np.float64], zl: NDArray[np.float64], region: Region):
    """:func:`_delaunay`, refusing agents closer than ``MIN_SEPARATION_RTOL`` of the diameter.

    Qhull's lifted-paraboloid test cannot separate agents much closer than ``sqrt(eps) D``
    and reports them as coplanar; distinct ones are triangulated again with joggled input
    (``QJ``), whose topology the 1-D edge constraints and the repair pass make exact.
    """
    tri, pts = _delaunay(zl, region.diameter)
    if not len(tri.coplanar):
        return tri, pts
    lost = np.unique(tri.coplanar[:, 0])
    lost = lost[lost < len(pts)]  # Qhull's "Qz" point at infinity can be reported coplanar too
    if not lost.size:
        return _delaunay(zl, region.diameter, joggle=True)
    zz = np.vstack([z, pts[len(z):] + region.local_frame[0]])
    dist = np.hypot(zz[lost, None, 0] - zz[None, :, 0], zz[lost, None, 1] - zz[None, :, 1])  # few rows
    dist[np.arange(len(lost)), lost] = np.inf
    twin = np.argmin(dist, axis=1)  # Qhull's own "nearest vertex" may be its point at infinity
    gaps = dist[np.arange(len(lost)), twin]
    close = np.flatnonzero(gaps <= MIN_SEPARATION_RTOL * region.diameter)
    if close.size:
        a, b = sorted((int(lost[close[0]]), int(twin[close[0]])))
        gap = float(gaps[close[0]])
        where = "both at" if gap == 0 else f"{gap:.3g} apart near"
        raise AgentError(
            f"points must be distinct; agents {a} and {b} are {where} {fmt_point(z[a])}, closer than "
            f"{MIN_SEPARATION_RTOL:g} x the region's diameter"
            + (f" ({close.size} such agents in all)" if close.size > 1 else ""),
            np.unique(np.concatenate([lost[close], twin[close]])),
        )
    return _delaunay(zl, region.diameter, joggle=True)


def _delaunay_edges(tri, n: int) -> tuple[NDArray[np.intp], ...]:
    """Every Delaunay edge between two agents once, with the third vertex of each of its
    (one or two) triangles: ``(u, v, w)``, shapes (E,), (E,), (2, E), ``w = -1`` where a
    convex-hull edge has only one triangle."""
    simp, nbr = tri.simplices, tri.neighbors
    t = np.repeat(np.arange(len(simp)), 3)  # triangle t's edge opposite its vertex j, row-major
    other = nbr.ravel()
    u, v, third = simp[:, [1, 2, 0]].ravel(), simp[:, [2, 0, 1]].ravel(), simp.ravel()
    keep = np.flatnonzero(((other > t) | (other < 0)) & (u < n) & (v < n))
    u, v, third, other = u[keep], v[keep], third[keep], other[keep]
    # the other triangle's third vertex: the one that is neither u nor v (-1 if Qhull's
    # neighbour is inconsistent, as it can be across merged facets: the repair pass covers it)
    r0, r1, r2 = simp[np.maximum(other, 0)].T
    both = ((r0 == u) | (r1 == u) | (r2 == u)) & ((r0 == v) | (r1 == v) | (r2 == v)) & (other >= 0)
    w2 = np.where(both, r0 + r1 + r2 - u - v, -1)  # a triangle's vertices are distinct
    w = np.stack([third, w2])
    w[w >= tri.npoints] = -1  # Qhull's point at infinity bounds nothing
    return np.minimum(u, v), np.maximum(u, v), w


def _two_ring_pairs(tri, n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Every pair of agents ``u < v`` at most two Delaunay hops apart.

    Near-co-circular agents make Qhull's choice of diagonal a decision below rounding
    (found: four agents 1e-9 from a wall, co-circular to 1e-18), while the Voronoi edge it
    drops can be 1e-8 of the region long. An edge missed that way joins agents two hops
    apart, so the repair pass tries all of them; the 1-D constraints then decide.
    """
    indptr, indices = tri.vertex_neighbor_vertices
    size = len(indptr) - 1
    adj = csr_matrix((np.ones(len(indices)), indices, indptr), shape=(size, size))
    ring = sparse_triu((adj + adj @ adj).tocoo(), k=1)
    keep = ring.col < n
    return ring.row[keep].astype(np.intp), ring.col[keep].astype(np.intp)


def _near_suspects(tri, n: int, suspects: NDArray[np.intp], u, v) -> tuple:
    """The repair pass's pairs near the cells that failed: every pair of an agent within two
    Delaunay hops of a failed cell (``S``) and one within three (``T``), bounded by all of ``T``,
    instead of the two-hop pairs there; elsewhere the two-hop pairs ``u, v`` (bounded by their
    Delaunay neighbours) stay. Returns the pairs kept and the block ``(u2, v2, T)``, or ``u, v`` and
    ``None`` if the block would exceed ``_LOCAL_BRUTE_MAX`` entries.

    Found: six agents 1e-8 D apart among 59 others; Qhull's triangulation of the cluster
    (joggled) joined agents that are not Voronoi neighbours and missed some that are, and the
    two-hop pairs, bounded by the wrong neighbours, left cells open by 1e-8 D. Up to
    ``_BRUTE_FORCE_MAX`` agents the same input passed: every pair, bounded by every agent.
    """
    indptr, indices = tri.vertex_neighbor_vertices
    size = len(indptr) - 1
    adj = csr_matrix((np.ones(len(indices), dtype=bool), indices, indptr), shape=(size, size))
    inside = np.zeros(size, dtype=bool)
    inside[suspects] = True
    rings = []
    for _ in range(3):
        inside = inside | (adj.T @ inside)
        rings.append(inside[:n].copy())
    in_s, in_t = rings[1], rings[2]
    s_idx, t_idx = np.flatnonzero(in_s), np.flatnonzero(in_t)
    if len(s_idx) * len(t_idx) ** 2 > _LOCAL_BRUTE_MAX:
        return u, v, None
    keep = ~((in_s[u] & in_t[v]) | (in_s[v] & in_t[u]))
    a, b = np.repeat(s_idx, len(t_idx)), np.tile(t_idx, len(s_idx))
    key = np.unique(np.minimum(a, b)[a != b] * n + np.maximum(a, b)[a != b])
    return u[keep], v[keep], (key // n, key % n, t_idx)


def _wide_extents(z, zl, tri, u, v, block, region: Region):
    """:func:`_edge_extents_of` for the two-hop pairs ``u, v`` bounded by their Delaunay neighbours, and the
    ``block`` of :func:`_near_suspects` bounded by its agents; returns the pairs (reordered) and their
    extents.

    The pairs go in chunks of similar candidate counts (powers of two), each padded to its own widest and
    holding at most :data:`_EXTENT_CHUNK` entries: padding every pair to the largest Delaunay degree took
    48 GiB for 2 000 co-circular agents (one vertex of degree 1 861, 1.7 million two-hop pairs)."""
    deg = np.diff(tri.vertex_neighbor_vertices[0])
    need = 2 * np.maximum(deg[u], deg[v])  # the candidates _neighbour_candidates pads a pair to
    order = np.argsort(need, kind="stable")
    u, v, need = u[order], v[order], need[order]
    bins = np.ceil(np.log2(np.maximum(need, 1))).astype(int)
    parts, us, vs = [], [], []
    for b in np.unique(bins):
        sel = np.flatnonzero(bins == b)
        step = max(1, _EXTENT_CHUNK // (2 ** int(b)))
        for lo in range(0, len(sel), step):
            uc, vc = u[sel[lo:lo + step]], v[sel[lo:lo + step]]
            parts.append(_edge_extents_of(z, zl, uc, vc, _neighbour_candidates(tri, uc, vc), region, True))
            us.append(uc)
            vs.append(vc)
    if block is not None:
        u2, v2, t_idx = block
        parts.append(_edge_extents(z, zl, u2, v2, np.broadcast_to(t_idx[:, None], (len(t_idx), len(u2))), region,
                                   True))
        us.append(u2)
        vs.append(v2)
    if not parts:
        return u, v, _edge_extents_of(z, zl, u, v, np.zeros((0, 0), dtype=np.intp), region, True)
    return np.concatenate(us), np.concatenate(vs), EdgeExtents.joined(parts)


def _neighbour_candidates(tri, u: NDArray[np.intp], v: NDArray[np.intp]) -> NDArray[np.intp]:
    """Every Delaunay neighbour of ``u`` or ``v`` per edge, padded with -1: shape (K, E), ``K`` twice the
    largest degree among them (:func:`_wide_extents` calls it on chunks of pairs that bound ``K E``)."""
    indptr, indices = tri.vertex_neighbor_vertices
    deg = np.diff(indptr)
    ends = np.concatenate([u, v])
    width = int(deg[ends].max()) if len(ends) else 0
    col = np.arange(width)
    idx = indptr[ends][:, None] + col[None, :]
    cand = np.where(col[None, :] < deg[ends][:, None], indices[np.minimum(idx, len(indices) - 1)], -1)
    return np.ascontiguousarray(np.concatenate([cand[: len(u)], cand[len(u):]], axis=1).T)


def _edge_extents(z, zl, u, v, cand, region: Region, wide: bool = False) -> EdgeExtents:
    """:func:`_edge_extents_of` in chunks of edges of at most :data:`_EXTENT_CHUNK` candidate entries (it holds
    about ten float arrays of the candidates' shape)."""
    step = max(1, _EXTENT_CHUNK // max(1, cand.shape[0]))
    if len(u) <= step:
        return _edge_extents_of(z, zl, u, v, cand, region, wide)
    return EdgeExtents.joined([_edge_extents_of(z, zl, u[lo:lo + step], v[lo:lo + step], cand[:, lo:lo + step],
                                                region, wide) for lo in range(0, len(u), step)])


def _edge_extents_of(z, zl, u, v, cand, region: Region, wide: bool = False) -> EdgeExtents:
    """Each edge's parameter interval ``[lo, hi]`` along its bisector ``m + s t`` (local frame),
    bounded by the candidate agents ``cand`` (shape (K, E), -1 for none) and the region.

    Every constraint is a 1-D inequality ``alpha s <= beta`` evaluated from the agents
    themselves, never from a circumcentre: agent ``w`` bounds the edge of ``(u, v)`` by
    ``|q - z_u| <= |q - z_w|``, i.e. ``alpha = 2 <t, z_w - m> = 2 <t, z_w - z_u>``,
    ``beta = <z_w - z_u, z_w - z_v>``; the line of region edge ``j`` (outward normal ``n_j``
    through corner ``V_j``) by ``<n_j, t> s <= <n_j, V_j - m>``. Where ``alpha`` is
    tiny (``w`` nearly on the line through ``z_u`` and ``z_v``) its sign may be wrong,
    but then ``|beta / alpha|`` is huge and the region's own bounds decide: whichever
    way the bound points, it lies far outside the region or empties the edge, as the
    exact one does (``beta < 0`` exactly when ``w`` lies between ``z_u`` and ``z_v``).

    Differences between agents, and between an agent and a corner, come from the caller's
    coordinates ``z`` and the region's corners (exact for nearby points), the midpoint from the
    local frame ``zl``. Returns the :class:`EdgeExtents` (an end lies on a region edge as step 3 of
    the module docstring says).
    """
    frame = region.local_frame
    normal, offset = frame.normal, frame.offset
    # component-major, candidates along axis 0: numpy is much faster on long rows than on
    # short trailing axes (a reduction over an (E, 2) array's rows costs more than the arithmetic)
    zx, zy, lx, ly = z[:, 0], z[:, 1], zl[:, 0], zl[:, 1]
    ux, uy, vx, vy = zx[u], zy[u], zx[v], zy[v]
    gx, gy = vx - ux, vy - uy
    g2 = gx * gx + gy * gy
    inv = 1.0 / np.sqrt(g2)
    tx, ty = -gy * inv, gx * inv
    mx, my = lx[u] + 0.5 * gx, ly[u] + 0.5 * gy
    valid = cand >= 0
    if wide:
        valid &= (cand != u) & (cand != v)
    w = np.where(valid, cand, 0)
    wx, wy = zx[w], zy[w]
    aux, auy = wx - ux, wy - uy
    avx, avy = wx - vx, wy - vy
    # 2 <t, z_w - m> = 2 <t, z_w - z_u> = 2 <t, z_w - z_v> (t is orthogonal to z_v - z_u):
    # from the nearer agent, so that an agent close to u or v gives alpha to full precision
    # (z_u is the nearer where <z_w - z_u, g> <= |g|^2 / 2)
    near = 2.0 * (aux * gx + auy * gy) <= g2
    alpha = 2.0 * np.where(near, aux * tx + auy * ty, avx * tx + avy * ty)
    # Nearly collinear agents: <t, z_w - z_u> is a cross product that cancels, and its rounding
    # moves their Voronoi vertex by up to eps |s| / sin(angle at z_u), i.e. eps D / sin (found: three
    # agents 1e-9 D apart, collinear to 4e-17, whose common vertex came out 5e-10 D apart on their
    # three edges; nine agents 1e-6 D apart on a line at 1e4, cells open by 1.9e-10 D). Below a sine
    # of 1e-3 (1e-12 D) alpha is the orientation of the three agents from their own coordinates,
    # to one rounding: the differences z_w - z_u are rounded too (found: three agents 7e-10 D apart
    # through the region's centre, the middle one 1e-18 from the origin, vertex 1.6e-8 D apart).
    to_w = np.hypot(aux, auy)
    thin = np.abs(alpha) < 1e-3 * to_w
    sliver = bool((np.abs(alpha) < 1e-6 * to_w).any())  # before the exact recompute
    if thin.any():
        k, e = np.nonzero(thin)
        alpha[k, e] = 2.0 * orientation(ux[e], uy[e], vx[e], vy[e], wx[k, e], wy[k, e]) * inv[e]
    beta = aux * avx + auy * avy
    alpha[~valid] = 0.0
    beta[~valid] = 0.0
    # the region's edge lines, in the local frame; where one bounds an edge it is recomputed below
    nx, ny = normal[:, :1], normal[:, 1:]
    num = offset[:, None] - (nx * mx + ny * my)  # (p, E): <n_j, V_j - m>
    den = nx * tx + ny * ty
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio, r_ratio = beta / alpha, num / den
    pos, neg = alpha > 0, alpha < 0
    geometry = _EndGeometry(z, u, gx, gy, alpha, thin, to_w, avx, avy, den, region)
    (lo, wall_lo), (hi, wall_hi) = (_end(geometry, ratio, r_ratio, side, den_side, low)
                                    for side, den_side, low in ((neg, den < 0, True), (pos, den > 0, False)))
    empty = (~(pos | neg) & (beta < 0)).any(axis=0) | ((den == 0) & (num < 0)).any(axis=0)
    hi[empty] = -np.inf
    m, tdir, g = np.column_stack([mx, my]), np.column_stack([tx, ty]), np.column_stack([gx, gy])
    return EdgeExtents(m, tdir, lo, hi, np.column_stack([wall_lo, wall_hi]), g, sliver)


class _EndGeometry(NamedTuple):
    """What :func:`_end` needs of :func:`_edge_extents_of`'s edges (E) and candidates (K, E)."""

    z: NDArray[np.float64]  # (N, 2) agents, the caller's coordinates
    u: NDArray[np.intp]  # (E,) each edge's first agent
    gx: NDArray[np.float64]  # (E,) z_v - z_u
    gy: NDArray[np.float64]
    alpha: NDArray[np.float64]  # (K, E) the candidates' coefficients
    thin: NDArray[np.bool_]  # (K, E) alpha recomputed exactly
    to_w: NDArray[np.float64]  # (K, E) |z_w - z_u|
    avx: NDArray[np.float64]  # (K, E) z_w - z_v
    avy: NDArray[np.float64]
    den: NDArray[np.float64]  # (p, E) <n_j, t>
    region: Region


def _end(geometry: _EndGeometry, ratio, r_ratio, agents_side, walls_side, low: bool):
    """One end of every edge (``low``: ``lo``, else ``hi``) from the agents' and the walls' 1-D
    bounds, and the region edge it lies on (-1: inside); see :func:`_edge_extents`."""
    geo = geometry
    z, u, gx, gy, alpha, den, region = geo.z, geo.u, geo.gx, geo.gy, geo.alpha, geo.den, geo.region
    zx, zy = z[:, 0], z[:, 1]
    normal = region.local_frame.normal
    corners, diameter = region.vertices, region.diameter
    fill, sign = (-np.inf, 1.0) if low else (np.inf, -1.0)
    by_agent, by_wall = np.where(agents_side, ratio, fill), np.where(walls_side, r_ratio, fill)
    # reductions, not arg-reductions: numpy's argmax over axis 0 costs 25 times its max
    s_agent = by_agent.max(axis=0) if low else by_agent.min(axis=0)
    s_wall = by_wall.max(axis=0) if low else by_wall.min(axis=0)
    s = np.maximum(s_agent, s_wall) if low else np.minimum(s_agent, s_wall)
    wall = np.full(len(u), -1, dtype=np.intp)
    # Only ends within 1e-9 D of a wall bound can lie on it (a few per boundary edge): there
    # the binding wall j and agent k are found. The end lies on wall j if j decided it, or if
    # agent k puts it within its own rounding of j: the point's local-frame rounding (eps D)
    # plus the error of beta / alpha along the edge (each factor rounded once; alpha from
    # differences that cancel, where it is not recomputed exactly) times the edge's slope to
    # the wall. Not a fixed tolerance: a cell thinner than it (found: two agents stacked
    # 1e-11 D above a wall, whose Voronoi vertices EDGE_RTOL D = 1e-10 D cut into the wall).
    cols = np.flatnonzero(sign * (s_agent - s_wall) <= 1e-9 * diameter)
    if cols.size:
        j = (by_wall[:, cols].argmax(axis=0) if low else by_wall[:, cols].argmin(axis=0))
        k = (by_agent[:, cols].argmax(axis=0) if low else by_agent[:, cols].argmin(axis=0))
        # the wall's bound from the caller's coordinates: <n_j, V_j - m> = <n_j, V_j - z_u> - <n_j, g> / 2
        # (exact for an agent near a corner or an axis-parallel wall, where the local frame
        # rounds a slack of 1e-12 D to eps D)
        e_u = u[cols]
        exact = (normal[j, 0] * (corners[j, 0] - zx[e_u]) + normal[j, 1] * (corners[j, 1] - zy[e_u])
                 - 0.5 * (normal[j, 0] * gx[cols] + normal[j, 1] * gy[cols]))
        sa, sw = s_agent[cols], exact / den[j, cols]
        s[cols] = np.maximum(sa, sw) if low else np.minimum(sa, sw)
        a_k, to_u = np.abs(alpha[k, cols]), geo.to_w[k, cols]
        b_k = to_u * np.hypot(geo.avx[k, cols], geo.avy[k, cols])
        rough = np.where(geo.thin[k, cols], 0.0, to_u)
        with np.errstate(divide="ignore", invalid="ignore"):
            ds = 4.0 * _EPS * ((b_k + np.abs(sa) * rough) / a_k + np.abs(sa))
            gap = np.abs(den[j, cols]) * np.abs(sa - sw)
        # 8 eps D for the point's own rounding: 64 eps D took a Voronoi vertex 15 eps D above a wall
        # onto it (found: three agents 1e-8 D above the wall of a long rectangle, which then raised)
        on_wall = (sw == s[cols]) | (gap <= 8.0 * _EPS * diameter + np.abs(den[j, cols]) * ds)
        wall[cols] = np.where(on_wall & np.isfinite(s[cols]) & np.isfinite(sw), j, -1)
    return s, wall


def _voronoi_edges(z: NDArray[np.float64], zl: NDArray[np.float64], region: Region, wide: bool = False,
                   suspects: NDArray[np.intp] | None = None) -> VoronoiEdges:
    """Agent pairs and their Voronoi edges clipped to the region, in the local frame
    (:class:`VoronoiEdges`: every pair whose edge has positive length). With ``wide`` (the
    repair pass, run when the first result fails its consistency check), every pair of up
    to ``_BRUTE_FORCE_MAX`` agents is bounded by every other agent, which needs no
    triangulation at all; above that, every pair within two Delaunay hops is bounded by
    both agents' Delaunay neighbours.
    """
    n = len(zl)
    origin = region.local_frame[0]
    tri, pts = _triangulate(z, zl, region)
    block = None
    if wide and n <= _BRUTE_FORCE_MAX:  # every pair, bounded by every agent: needs no topology at all
        u, v = np.triu_indices(n, k=1)
        cand = np.broadcast_to(np.arange(n)[:, None], (n, len(u)))
    elif wide:  # every pair within two Delaunay hops, bounded by both agents' Delaunay neighbours
        u, v = _two_ring_pairs(tri, n)
        cand = None  # built chunk by chunk (_wide_extents)
        if suspects is not None and suspects.size:
            u, v, block = _near_suspects(tri, n, suspects, u, v)
    else:
        u, v, cand = _delaunay_edges(tri, n)
    if len(pts) > n:  # guards: in both frames
        z, zl = np.vstack([z, pts[n:] + origin]), pts
    if cand is None:
        u, v, ext = _wide_extents(z, zl, tri, u, v, block, region)
    else:
        ext = _edge_extents(z, zl, u, v, cand, region, wide)
    lo, hi, tdir = ext.lo, ext.hi, ext.t
    idx = np.flatnonzero(hi > lo)
    pairs = np.column_stack([u[idx], v[idx]])
    order = np.argsort(pairs[:, 0] * n + pairs[:, 1])  # keys are unique: no need for a stable sort
    idx, pairs = idx[order], pairs[order]
    lo, hi, tdir = lo[idx], hi[idx], tdir[idx]
    along = np.empty((len(idx), 2, 2))  # s t at both ends
    along[:, 0], along[:, 1] = lo[:, None] * tdir, hi[:, None] * tdir
    # the ends relative to each agent are +-g/2 + s t (along + half and along - half): from the
    # agents' difference, not from the local frame, whose rounding (eps D) is the whole width of a
    # cell 1e-12 D thin
    half = 0.5 * ext.g[idx][:, None, :]
    return VoronoiEdges(pairs, ext.m[idx][:, None, :] + along, hi - lo, ext.wall[idx], along, half, ext.sliver)


def _boundary_pieces(z: NDArray[np.float64], zl: NDArray[np.float64], region: Region, edges: VoronoiEdges):
    """Cut the region's boundary at the Voronoi edge end points; give each piece an owner.

    ``edges`` is :func:`_voronoi_edges`' result. Returns ``(owner (P,), pieces (P, 2, 2),
    groups)``, each piece running counter-clockwise around the region (its owner on the left),
    relative to its owner; ``groups``: the boundary's cut points and corners in order round it
    (:class:`BoundaryGroups`).
    """
    ends, wall = edges.ends, edges.wall
    frame = region.local_frame
    start, tangent, length = frame.start, frame.tangent, frame.length
    m = len(start)
    cand = ends.reshape(-1, 2)
    pt_idx = np.flatnonzero(wall.ravel() >= 0)
    edge_idx = wall.ravel()[pt_idx]
    tau = np.einsum("ij,ij->i", cand[pt_idx] - start[edge_idx], tangent[edge_idx])
    # The wall that bounds an end can be a neighbour of the edge it lies on, where the two are
    # nearly parallel and which of them binds is rounding noise (found: a bisector 6e-12 from a
    # vertex bent by 2e-9, whose end was cut into the wrong edge, beyond its end, so the piece it
    # should have ended went whole to the other agent): past an edge's end by more than rounding,
    # it moves on to the next edge (over short edges too: at most m moves).
    slop = 4.0 * _EPS * region.diameter
    for _ in range(m):
        ahead, behind = tau > length[edge_idx] + slop, tau < -slop
        if not (ahead.any() or behind.any()):
            break
        edge_idx = (edge_idx + ahead - behind) % m
        moved = ahead | behind
        tau[moved] = np.einsum("ij,ij->i", cand[pt_idx[moved]] - start[edge_idx[moved]], tangent[edge_idx[moved]])
    tau = np.clip(tau, 0.0, length[edge_idx])
    edge_all = np.concatenate([edge_idx, np.arange(m), np.arange(m)])
    tau_all = np.concatenate([tau, np.zeros(m), length])
    # the cut points themselves, not start + tau * tangent: a cell 1e-9 D wide has its centroid
    # set by 1e-16 D differences between its edges' ends and its boundary pieces' ends (found:
    # three agents on a line, a strip cell whose centroid moved 5e-8 D)
    point_all = np.concatenate([cand[pt_idx], start, np.roll(start, -1, axis=0)])
    source = np.concatenate([pt_idx, -1 - np.arange(m), -1 - (np.arange(m) + 1) % m])  # end 2s + k, or -1 - vertex
    order = np.lexsort((tau_all, edge_all))
    edge_all, tau_all, point_all, source = edge_all[order], tau_all[order], point_all[order], source[order]
    same_edge = (edge_all[1:] == edge_all[:-1]) & (tau_all[1:] > tau_all[:-1])
    a, b = point_all[:-1][same_edge], point_all[1:][same_edge]
    src = np.stack([source[:-1][same_edge], source[1:][same_edge]], axis=1)
    groups = BoundaryGroups(np.flatnonzero(same_edge), point_all, source)
    mid = 0.5 * (a + b)
    n = len(zl)
    if n == 1:
        owner = np.zeros(len(mid), dtype=np.intp)
        return owner, _relative_to(owner, src, np.stack([a, b], axis=1), z, zl, region, edges), groups
    # The owner is the nearest agent to the piece's midpoint, decided between candidates by
    # |m - z_a|^2 - |m - z_b|^2 = <z_a - z_b, z_a + z_b - 2m>, from the caller's differences z_a - z_b
    # (exact for nearby agents). Plain distances can tie to rounding: found, agents 1e-9 D apart with
    # a piece 5e-10 long between their edge and a corner; and three agents 6e-10 D apart on a line,
    # where distances ~1 D lost their 1e-19 differences and the middle one's pieces went to a
    # neighbour. The two nearest by distance are compared exactly; if they tie to _TIE_RTOL, a third
    # agent may be the nearest (its distance can only rank behind theirs by rounding), so all compete.
    if n * len(mid) <= 4096:  # brute force beats building a tree for a few agents
        d2 = ((mid[:, None, :] - zl[None, :, :]) ** 2).sum(-1)
        two = np.argpartition(d2, 1, axis=1)[:, :2]
        near = np.sqrt(np.take_along_axis(d2, two, axis=1))
    else:
        near, two = cKDTree(zl).query(mid, k=2)
    owner = _nearest_of(z, zl, mid, two)
    # The computed distances are off by up to d = eps D + 3 eps |m - z| (each agent's local-frame
    # coordinates are rounded by up to eps D / 2), so a true nearest ranked third means the two
    # ranked first are within 2 d of each other (found: four agents 1e-11 D apart, 1.4e-5 D from a
    # piece 8e-11 D long, whose owner ranked third: its cell lost the piece, centroid 2e-6 D off).
    gap = np.abs(near[:, 1] - near[:, 0])
    tied = np.flatnonzero(gap <= _TIE_RTOL * near.min(axis=1) + _TIE_DTOL * region.diameter)
    if n > 2 and tied.size:  # rare: every agent competes for these pieces
        owner[tied] = _nearest_of(z, zl, mid[tied], np.broadcast_to(np.arange(n), (len(tied), n)))
    owner = np.asarray(owner, dtype=np.intp)
    return owner, _relative_to(owner, src, np.stack([a, b], axis=1), z, zl, region, edges), groups


def _relative_to(owner, src, pieces, z, zl, region: Region, edges: VoronoiEdges) -> NDArray[np.float64]:
    """Boundary pieces' ends relative to their owners, shape (P, 2, 2): a region corner ``V_j - z_i``
    from the caller's coordinates, a cut point as its Voronoi edge's own end relative to that
    agent (the local frame's difference only where the owner is neither of the edge's agents)."""
    out = pieces - zl[owner][:, None, :]
    corner = src < 0
    i_c, k_c = np.nonzero(corner)
    out[i_c, k_c] = region.vertices[-1 - src[i_c, k_c]] - z[owner[i_c]]
    i_e, k_e = np.nonzero(~corner)
    f = src[i_e, k_e]
    s_e, end = f // 2, f % 2
    pairs, along, half = edges.pairs, edges.along, edges.half
    first, second = pairs[s_e, 0] == owner[i_e], pairs[s_e, 1] == owner[i_e]
    has = first | second
    sign = np.where(first, 1.0, -1.0)[has, None]  # + half for the edge's first agent, - for its second
    out[i_e[has], k_e[has]] = along[s_e[has], end[has]] + sign * half[s_e[has], 0]
    return out


def _nearest_of(z, zl, mid, cand) -> NDArray[np.intp]:
    """For each row of ``mid`` the nearest of its candidate agents ``cand[row]`` (a tournament of
    exact-difference comparisons; ties keep the earlier candidate)."""
    best = np.array(cand[:, 0])
    for j in range(1, cand.shape[1]):  # over a few candidates, vectorised over pieces
        c = cand[:, j]
        lean = ((z[best] - z[c]) * (zl[best] + zl[c] - 2.0 * mid)).sum(1)
        best = np.where(lean <= 0, best, c)
    return best


def _fan_integrals(z, cell, seg, density: Density, n: int) -> FanMoments:
    """Mass, first moment about ``z_i``, second moment about ``z_i`` of every cell, and each fan
    triangle's doubled signed area ``cross`` with its legs ``p, q`` (``seg``, relative to ``z_i``)."""
    p = seg[:, 0]
    q = seg[:, 1]
    cross = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    area = 0.5 * cross
    if isinstance(density, Uniform):
        rho = float(density.value)
        m_t = rho * area
        s_t = m_t[:, None] * (p + q) / 3.0
        h_t = m_t * (p[:, 0] * (p[:, 0] + q[:, 0]) + p[:, 1] * (p[:, 1] + q[:, 1])
                     + q[:, 0] ** 2 + q[:, 1] ** 2) / 6.0
    elif isinstance(density, GaussianMixture) and density.adaptive:
        m_t, s_t, h_t = fan_moments(z, cell, p, q, density, n)[:3]
    else:
        bary, w = triangle_rule(int(density.degree), int(density.refine))
        loc = bary[None, :, 1, None] * p[:, None, :] + bary[None, :, 2, None] * q[:, None, :]
        nodes = (loc + z[cell][:, None, :]).reshape(-1, 2)
        phi = density_values(density, nodes).reshape(len(p), -1)
        ok = (phi >= 0) & (phi < np.inf)
        if not ok.all():
            t_bad, node_bad = np.unravel_index(int(np.argmin(ok)), ok.shape)
            agents = np.unique(cell[np.flatnonzero(~ok.all(axis=1))])
            raise DensityError(
                f"the density must be finite and >= 0 on the region; it is {float(phi[t_bad, node_bad])!r} at "
                f"{fmt_point(nodes[t_bad * phi.shape[1] + node_bad])}, a quadrature node in the cell of agent "
                f"{int(cell[t_bad])} (cells of agents {describe_indices(agents)} affected)",
                agents,
            )
        wphi = area[:, None] * w[None, :] * phi  # (T, P)
        m_t = wphi.sum(1)
        s_t = np.einsum("tp,tpc->tc", wphi, loc)
        h_t = np.einsum("tp,tp->t", wphi, (loc**2).sum(-1))
    mass = np.bincount(cell, m_t, minlength=n)
    first = np.column_stack([np.bincount(cell, s_t[:, 0], minlength=n), np.bincount(cell, s_t[:, 1], minlength=n)])
    second = np.bincount(cell, h_t, minlength=n)
    return FanMoments(mass, first, second, cross, p, q)


def _attempt(z, zl, region: Region, density: Density, n: int, wide: bool,
             suspects: NDArray[np.intp] | None = None) -> Attempt:
    """One pass of steps 1-5 and the consistency check (:class:`Attempt`)."""
    edges = _voronoi_edges(z, zl, region, wide=wide, suspects=suspects)
    owner, pieces, groups = _boundary_pieces(z, zl, region, edges)
    cell = np.concatenate([edges.pairs[:, 0], edges.pairs[:, 1], owner])
    # every segment counter-clockwise round its cell, relative to its agent
    seg = np.concatenate([edges.along + edges.half, (edges.along - edges.half)[:, ::-1], pieces])
    fan = _fan_integrals(z, cell, seg, density, n)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero mass is reported below
        offset = fan.first / fan.mass[:, None]
    culprits, reason = inconsistent(cell, seg, fan.cross, fan.p, fan.q, offset, edges.pairs, region, n)
    if not culprits.size:
        culprits, reason = misowned(owner, groups, edges, region, n)
    return Attempt(edges.pairs, edges.ends, edges.length, cell, seg, fan.mass, offset, fan.second, reason, culprits,
                   edges.sliver)


def _from_clipped(z, region: Region, density: Density, cp) -> Tessellation:
    """The :class:`Tessellation` of the clip kernel's cells (:func:`~.cellclip.clipped_partition`)."""
    for arr in (z, *cp):
        arr.setflags(write=False)
    return Tessellation(points=z, region=region, density=density, mass=cp.mass, centroid=cp.centroid,
                        cost=cp.second, neighbors=cp.pairs, edges=cp.edges, segment_cell=cp.seg_cell,
                        segment=cp.seg, engine="clip")


#: The values of :func:`tessellate`'s ``engine``.
TESSELLATE_ENGINES = ("auto", "clip", "reference")


def tessellate(points: ArrayLike, region: Region, density: Density | None = None, *,
               engine: str = "auto") -> Tessellation:
    """Partition ``region`` into the Voronoi cells of ``points``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Agents (virtual centres), strictly inside the region and pairwise distinct.
    region : Region
        The convex region.
    density : Density, optional
        Weight ``phi``; default :class:`Uniform` (exact polygon integrals).
    engine : {"auto", "clip", "reference"}, optional
        ``"auto"`` (default): the compiled clip kernel (:func:`~coverage_ctrl.geometry.cellclip.clipped_partition`)
        for a uniform density or an adaptive :class:`GaussianMixture`, the reference steps 1-5 above for any
        other density and for every state the kernel flags (two agents within ``1e-9 D``, a cell of no mass,
        areas that do not sum to the region's to ``1e-10``, the two sides of a shared edge disagreeing, a
        crowded grid, the quadrature's split limit); ``"reference"``: always the reference; ``"clip"``: the
        kernel or a ``ValueError``. The result's ``engine`` says which ran; both give the same cells to the
        accuracy stated above (a differential property test holds them to it).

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
    DensityError
        The density is negative, NaN or infinite at a quadrature node (names the agent and the point).
    TessellationError
        The result failed its consistency check twice (an internal error; names the agents and
        prints the inputs to reproduce it).
    TypeError
        ``region`` is not a :class:`Region` or ``density`` is not a density.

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
    if isinstance(density, type):
        raise TypeError(f"density must be a density instance; got the class {density.__name__} (call it, e.g. "
                        f"{density.__name__}(...))")
    if not (callable(density) and hasattr(density, "degree") and hasattr(density, "refine")):
        if callable(getattr(density, "at", None)):
            raise TypeError(f"density is a time-varying {type(density).__name__}: tessellate with its snapshot "
                            "density.at(t) (or coverage_ctrl.density_at(density, t))")
        raise TypeError(
            f"density must be callable with attributes degree and refine; got {type(density).__name__}"
        )
    if engine not in TESSELLATE_ENGINES:
        raise ValueError(f"engine must be one of {TESSELLATE_ENGINES}; got {engine!r}")
    z = as_points("points", points, AgentError).copy()  # frozen below; never the caller's array
    _check_agents(z, region)
    if engine == "reference":
        return _reference_partition(z, region, density)
    if not polygon_supported(density):
        if engine == "clip":
            raise ValueError(f"engine='clip' takes a Uniform density or an adaptive GaussianMixture; got "
                             f"{type(density).__name__} (use engine='auto' or 'reference')")
        return _reference_partition(z, region, density)
    cp = clipped_partition(z, region, density)
    if isinstance(cp, ClippedPartition):
        return _from_clipped(z, region, density, cp)
    if engine == "clip":
        raise ValueError(f"engine='clip' cannot tessellate this state: {cp.message}")
    if cp is not ClipStatus.CROWDED:
        return _reference_partition(z, region, density)
    # a swarm the grid would be slow on: the reference, and where its check fails, the kernel however long it
    # takes (found: 3 000 agents on a circle, where the reference raised TessellationError and the kernel took 1 s)
    try:
        return _reference_partition(z, region, density)
    except TessellationError:
        cp = clipped_partition(z, region, density, budget=False)
        if not isinstance(cp, ClippedPartition):
            raise
        return _from_clipped(z, region, density, cp)


def _reference_partition(z: NDArray[np.float64], region: Region, density: Density) -> Tessellation:
    """Steps 1-5 of the module docstring on checked agents ``z`` (a copy the result keeps)."""
    n = len(z)
    origin = region.local_frame[0]
    zl = z - origin  # every geometric step runs in the region's local frame
    # A sliver among the Delaunay triangles (a third vertex within 1e-6 of its edge's line) makes
    # Qhull's topology there a decision below rounding that the invariants need not see (found:
    # four agents 1e-9 D apart, collinear to 1e-9, in a rotated square: a Delaunay edge 0.018 D long
    # as a Voronoi edge was missing, and the strip cells that ran past the lost vertex passed the
    # check, centroids 5e-3 D off). Then the repair pass, which needs no such decisions, is run
    # too, and its result is kept if it passes.
    result = _attempt(z, zl, region, density, n, wide=False)
    if result.failed or result.sliver:
        repaired = _attempt(z, zl, region, density, n, wide=True, suspects=result.culprits)
        if not repaired.failed or result.failed:  # a failed first result is replaced; a sliver's only if repaired
            result = repaired
    if result.failed:
        raise TessellationError(
            f"internal error: the tessellation failed its consistency check ({result.reason}; cells of agents "
            f"{describe_indices(result.culprits)}); nothing was returned. Inputs: region vertices "
            f"{np.array2string(region.vertices, precision=17, separator=', ')}, points "
            f"{np.array2string(z, precision=17, separator=', ')}",
            result.culprits,
        )
    mass, offset, second, cell, seg = result.mass, result.offset, result.second, result.cell, result.seg
    # a subnormal mass has lost its relative precision, and the centroid divides by it (found: a cell of mass
    # 2e-323 under a narrow Gaussian, its centroid 0.11 off and outside the cell)
    bad = np.flatnonzero(~(mass >= _TINY) | ~np.isfinite(mass))
    if bad.size:
        raise ZeroMassError(
            f"the cells of agents {describe_indices(bad)} have zero, subnormal or non-finite mass under "
            f"the density (mass of agent {int(bad[0])}: {float(mass[bad[0]])!r}); use a density that is "
            "positive on the whole region (e.g. GaussianMixture(..., base=1e-6))",
            bad,
        )
    # likewise a subnormal second moment about the agent (found by an attack: a mass of 1e-290 on cells 1e-6 wide,
    # the cost 1.7e-9 of M D^2 off); a normal one keeps the first moment (at most M D) normal too
    bad = np.flatnonzero(~(second >= _TINY))
    if bad.size:
        raise ZeroMassError(
            f"the cells of agents {describe_indices(bad)} have a subnormal second moment under the density (agent "
            f"{int(bad[0])}: mass {float(mass[bad[0]])!r}, second moment {float(second[bad[0]])!r}), below what "
            "floats hold to full precision; scale the density up (its weights or value) or the region",
            bad,
        )
    centroid = z + offset
    neighbour = result.length > EDGE_RTOL * region.diameter
    pairs, edges = result.pairs[neighbour], result.ends[neighbour] + origin
    seg = seg + z[cell][:, None, :]
    for arr in (z, mass, centroid, second, pairs, edges, cell, seg):
        arr.setflags(write=False)
    return Tessellation(
        points=z, region=region, density=density, mass=mass, centroid=centroid, cost=second,
        neighbors=pairs, edges=edges, segment_cell=cell, segment=seg,
    )
