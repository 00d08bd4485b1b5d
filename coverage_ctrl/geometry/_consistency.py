"""The tessellation's always-on consistency check: cheap invariants that every partition of the
region into the agents' Voronoi cells satisfies (:func:`inconsistent`, :func:`misowned`). They are
necessary, not sufficient; ``tessellate`` runs its repair pass when one fails and raises if the
repair fails too."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._partition_types import BoundaryGroups, VoronoiEdges
from .region import Region

__all__ = ["EDGE_RTOL", "coincident", "inconsistent", "misowned"]

#: A shared Voronoi edge shorter than ``EDGE_RTOL`` times the region's diameter is
#: treated as a point contact (e.g. four co-circular agents), not a neighbour pair.
EDGE_RTOL = 1e-10

_EPS = float(np.finfo(float).eps)


def inconsistent(cell, seg, cross, p, q, offset, pairs, region: Region, n: int) -> tuple[NDArray[np.intp], str]:
    """The cheap always-on invariants of a tessellation; ``(agents, reason)`` if any fails.

    With ``p, q`` a boundary segment's ends relative to its cell's agent and ``d = q - p``:

    * every agent has a cell of positive area and, if there are others, a Voronoi edge;
    * every agent lies on the inner side of every boundary segment of its cell
      (``cross(p, q) >= -1e-9 |p| |q|``, the sine of the fan angle; bounded via
      ``|p| |q| <= (|p|^2 + |q|^2) / 2``, which needs no square root);
    * every cell's boundary closes: ``|sum d| <= EDGE_RTOL D``, the length below which an edge
      does not count (end points are computed in the local frame, where coordinates are at most
      ``D``; an edge meeting the boundary at a shallow angle ``a`` has its end point off by up
      to ``eps D / sin a`` along it: found ``6e-11 D`` with agents ``1e-10 D`` apart hugging a wall
      of a region of aspect 1e4);
    * every centroid lies on the inner side of every segment of its cell
      (``cross(d, C - p) >= -1e-9 |d| |C - p|``);
    * the cells' signed areas sum to the region's area to ``1e-12`` relative.

    A missing, doubled or mis-extended edge breaks one of these; a result that passes is
    a partition of the region into star-shaped cells round their agents.
    """
    D = region.diameter
    dot = np.einsum  # one call per squared length; the tolerances are computed only when a sign is negative
    if cross.min() < 0:
        pq = dot("ij,ij->i", p, p) + dot("ij,ij->i", q, q)
        bad = np.flatnonzero(cross < -5e-10 * pq)  # >= 1e-9 |p| |q|
        # plus the rounding of the ends themselves, up to 4 eps D each, which moves cross(p, q) by up
        # to 4 eps D (|p| + |q|) <= 4 eps D sqrt(2 pq): a segment within rounding of its agent (found:
        # two cut points 7e-17 apart at a Voronoi vertex on a rotated wall, 5e-10 D from the agent)
        bad = bad[cross[bad] < -(5e-10 * pq[bad] + 4 * _EPS * D * np.sqrt(2 * pq[bad]))]
        if bad.size:
            return np.unique(cell[bad]), "an agent lies outside its own cell"
    empty = np.flatnonzero(np.bincount(cell, cross, minlength=n) <= 0)
    if empty.size:  # every agent strictly inside has a cell of positive area
        return empty, "an agent has no cell"
    if n > 1:  # and, with others, shares an edge with one of them (found: two agents left out of the
        # triangulation whose strip cells across a sharp corner were closed by boundary pieces alone)
        alone = np.flatnonzero(np.bincount(pairs.ravel(), minlength=n) == 0)
        if alone.size:
            return alone, "an agent has no Voronoi edge"
    d = q - p
    close = np.hypot(np.bincount(cell, d[:, 0], minlength=n), np.bincount(cell, d[:, 1], minlength=n))
    bad_cells = np.flatnonzero(close > EDGE_RTOL * D)
    if bad_cells.size:
        return bad_cells, f"a cell's boundary does not close (gap {close[bad_cells[0]]:.3g})"
    rel = offset[cell] - p
    side = (d.view(np.complex128).conj() * rel.view(np.complex128)).imag  # cross(d, C - p), shape (S, 1)
    if side.min() < 0:
        side = side[:, 0]
        bad = side < -5e-10 * (dot("ij,ij->i", d, d) + dot("ij,ij->i", rel, rel))  # >= 1e-9 |d| |C - p|
        if bad.any():
            return np.unique(cell[bad]), "a centroid lies outside its own cell"
    total = 0.5 * float(cross.sum())
    if not abs(total - region.area) <= 1e-12 * region.area:
        # the sum is the shoelace area of the cells as rounded in the local frame: each end point
        # is off by up to eps D, which moves the area by eps D times the cells' total perimeter
        # (found: a region 5e-6 D wide, where that is 1.5e-12 of its area)
        perimeter = float(np.hypot(d[:, 0], d[:, 1]).sum())
        if not abs(total - region.area) <= 1e-12 * region.area + 4 * _EPS * D * perimeter:
            return np.arange(n), f"the cells' areas sum to {total!r}, the region's area is {region.area!r}"
    return np.empty(0, dtype=np.intp), ""


def coincident(points, source, edges: VoronoiEdges, region: Region) -> NDArray[np.intp]:
    """Group the boundary's points (in order round it, shape (Q, 2)) that lie within each other's
    rounding: a cut point's position along its wall is off by up to ``4 eps D / sin`` of its
    edge's angle to the wall, plus ``8 eps D`` for every point. Returns a group index per point."""
    length, wall, along = edges.length, edges.wall, edges.along
    normal = region.local_frame.normal
    D = region.diameter
    tol = np.full(len(points), 8.0 * _EPS * D)
    cut = np.flatnonzero(source >= 0)
    if cut.size:
        e, k = source[cut] // 2, source[cut] % 2
        tdir = (along[e, 1] - along[e, 0]) / length[e][:, None]
        sine = np.abs((normal[wall[e, k]] * tdir).sum(-1))
        with np.errstate(divide="ignore"):
            tol[cut] += 4.0 * _EPS * D / sine
    step = np.hypot(*(np.roll(points, -1, axis=0) - points).T)  # point i to point i + 1, cyclically
    apart = step > tol + np.roll(tol, -1)
    group = np.concatenate([[0], np.cumsum(apart[:-1])])
    if not apart[-1] and apart.any():  # the last group runs on into the first
        group[group == group[-1]] = 0
    return group


def misowned(owner, groups: BoundaryGroups, edges: VoronoiEdges, region: Region,
             n: int) -> tuple[NDArray[np.intp], str]:
    """A boundary piece ending at a Voronoi edge's cut point belongs to one of that edge's two
    agents; ``(agents, reason)`` for a piece whose owner is not (cheap: boundary pieces only).

    Found: four agents 1e-11 D apart, 1.4e-5 D from the wall, where the piece between the cut
    points of edges (0, 1) and (1, 2), 8e-11 D long, went to agent 2. Every invariant of
    :func:`inconsistent` passed (agent 1's cell was open by less than ``EDGE_RTOL D``), with
    its centroid 2e-6 D off. Cut points within each other's rounding are in no reliable order
    (three edges meeting at a Voronoi vertex on a wall), so where an end's own edge does not
    have the owner, it may belong to an agent of any edge cut in its group
    (:func:`coincident`, computed only then); a piece within one group is not judged.
    """
    points, source = groups.points, groups.source
    ends = np.column_stack([groups.first, groups.first + 1])
    src = source[ends]
    pairs = edges.pairs
    on_edge = src >= 0
    if not on_edge.any():  # one agent, or no edge reaches the boundary
        return np.empty(0, dtype=np.intp), ""
    s_e = np.where(on_edge, src >> 1, 0)
    own = owner[:, None]
    if (~on_edge | (pairs[s_e, 0] == own) | (pairs[s_e, 1] == own)).all():
        return np.empty(0, dtype=np.intp), ""
    group = coincident(points, source, edges, region)  # rare: group the cut points
    end_group = group[ends]
    cut = np.flatnonzero(source >= 0)
    e = source[cut] // 2
    reach = np.concatenate([group[cut] * n + pairs[e, 0], group[cut] * n + pairs[e, 1]])
    has_cut = np.zeros(int(group.max()) + 1, dtype=bool)
    has_cut[group[cut]] = True
    ok = ~has_cut[end_group] | np.isin(end_group * n + own, reach)
    bad = np.flatnonzero(~ok.all(axis=1) & (end_group[:, 0] != end_group[:, 1]))
    if not bad.size:
        return np.empty(0, dtype=np.intp), ""
    return np.unique(owner[bad]), "a boundary piece went to an agent whose cell does not reach it"
