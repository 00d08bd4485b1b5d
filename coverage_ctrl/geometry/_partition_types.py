"""The named intermediate results of the reference tessellation (:mod:`.tessellation`) and its
consistency check (:mod:`._consistency`): an edge's extent, the Voronoi edges, the boundary's cut
points, a cell's fan moments, and one attempt at the whole partition. Arrays are in the region's
local frame (:attr:`~coverage_ctrl.Region.local_frame`) unless said otherwise."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["Attempt", "BoundaryGroups", "EdgeExtents", "FanMoments", "VoronoiEdges"]


class EdgeExtents(NamedTuple):
    """Each candidate edge's interval ``[lo, hi]`` along its bisector ``m + s t``."""

    m: NDArray[np.float64]  #: (E, 2) midpoints of the agent pairs
    t: NDArray[np.float64]  #: (E, 2) unit directions of the bisectors
    lo: NDArray[np.float64]  #: (E,) lower end of the interval
    hi: NDArray[np.float64]  #: (E,) upper end (``hi <= lo``: the edge is empty)
    wall: NDArray[np.intp]  #: (E, 2) region edge each end lies on, -1 for an end inside
    g: NDArray[np.float64]  #: (E, 2) ``z_v - z_u`` from the caller's coordinates
    sliver: bool  #: whether a candidate was nearly collinear with its edge's agents

    @classmethod
    def joined(cls, parts: list[EdgeExtents]) -> EdgeExtents:
        """The extents of consecutive chunks of edges, as one."""
        arrays = (np.concatenate([getattr(p, name) for p in parts]) for name in cls._fields[:-1])
        return cls(*arrays, any(p.sliver for p in parts))


class VoronoiEdges(NamedTuple):
    """Every agent pair whose Voronoi edge, clipped to the region, has positive length; sorted by
    pair, ``pairs[:, 0] < pairs[:, 1]``, agent ``pairs[s, 0]`` on the left of ``ends[s, 0] -> ends[s, 1]``."""

    pairs: NDArray[np.intp]  #: (S, 2) the two agents
    ends: NDArray[np.float64]  #: (S, 2, 2) the edge's ends, local frame
    length: NDArray[np.float64]  #: (S,) its length
    wall: NDArray[np.intp]  #: (S, 2) region edge each end lies on, -1 for an end inside
    along: NDArray[np.float64]  #: (S, 2, 2) ``s t`` at both ends: relative to agent ``pairs[s, 0]`` the
    #: ends are ``along + half``, relative to ``pairs[s, 1]`` ``along - half``
    half: NDArray[np.float64]  #: (S, 1, 2) half the pair's difference
    sliver: bool  #: whether a Delaunay triangle was a sliver


class BoundaryGroups(NamedTuple):
    """The region boundary's cut points and corners, in order round it."""

    first: NDArray[np.intp]  #: (P,) each boundary piece's first end among ``points`` (its second is next)
    points: NDArray[np.float64]  #: (Q, 2) the points, local frame
    source: NDArray[np.intp]  #: (Q,) ``2 s + k`` for end ``k`` of Voronoi edge ``s``, ``-1 - j`` for corner ``j``


class FanMoments(NamedTuple):
    """Every cell's moments about its agent, summed over its fan of triangles ``(z_i, p, q)``."""

    mass: NDArray[np.float64]  #: (N,)
    first: NDArray[np.float64]  #: (N, 2) first moment about the agent
    second: NDArray[np.float64]  #: (N,) second moment about the agent
    cross: NDArray[np.float64]  #: (S,) each fan triangle's doubled signed area
    p: NDArray[np.float64]  #: (S, 2) its first leg, relative to the agent
    q: NDArray[np.float64]  #: (S, 2) its second leg


class Attempt(NamedTuple):
    """One pass of the tessellation (steps 1-5 of :mod:`.tessellation`) and its consistency check."""

    pairs: NDArray[np.intp]  #: (S, 2) agent pairs with an edge of positive length
    ends: NDArray[np.float64]  #: (S, 2, 2) their edges' ends, local frame
    length: NDArray[np.float64]  #: (S,) their lengths
    cell: NDArray[np.intp]  #: (T,) the agent of every boundary segment
    seg: NDArray[np.float64]  #: (T, 2, 2) the segments, relative to their agents
    mass: NDArray[np.float64]  #: (N,)
    offset: NDArray[np.float64]  #: (N, 2) centroid minus agent
    second: NDArray[np.float64]  #: (N,) second moment about the agent (the cell's cost)
    reason: str  #: why the check failed ("" if it passed)
    culprits: NDArray[np.intp]  #: the agents whose cells failed it (empty: passed)
    sliver: bool  #: whether a Delaunay triangle was a sliver

    @property
    def failed(self) -> bool:
        """Whether the consistency check failed."""
        return bool(self.culprits.size)
