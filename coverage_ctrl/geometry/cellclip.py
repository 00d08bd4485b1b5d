"""Voronoi cells by half-plane clipping, compiled and batched over runs.

The reference partition (:func:`~coverage_ctrl.tessellate`) pays a fixed cost of numpy
calls per tessellation, which dominates at the swarm sizes where verification spends its
time (N of a few to a few dozen), and builds its cells from a Delaunay triangulation at
scale. This module computes the same cell quantities a closed-loop step needs (masses,
centroids, costs, the centroid Jacobian, the BLF terms and their gradient ``g``) in
compiled kernels (numba), for many independent runs at once:

* each cell starts as the region's polygon, in a frame centred on its agent (so far
  offsets lose nothing), and is clipped by the bisectors with the other agents in order
  of distance, stopping once the next bisector is beyond the cell's farthest vertex;
* the candidates are every other agent, sorted, up to :data:`CLIP_MAX_AGENTS` (the
  Jacobian is then dense, ``(R, N, N, 2, 2)``); above it they come ring by ring from a
  grid of about one agent per bucket, and the Jacobian is sparse
  (:meth:`ClipCells.block_jacobian`);
* every edge remembers the half-plane that made it (an agent or a wall), which gives the
  centroid Jacobian's edge integrals exactly (uniform density: closed forms);
* each run is checked where it is cheap: every cell has positive mass, the masses sum to
  the region's mass to ``MASS_RTOL``, and no two agents are closer than
  ``SEPARATION_RTOL`` of the diameter. A run that fails is flagged, never returned.

**Accuracy.** The geometry's contract of :func:`~coverage_ctrl.tessellate`: a centroid to about
``4 e max(1, P^2 / (16 A))`` for a cell of perimeter ``P`` and area ``A`` (``e`` the spacing of
coordinates near the region). A vertex where a bisector crosses a wall is interpolated along the
wall, so its error is ``e`` times the wall's length; for a strip ``d`` wide across the region that is
a centroid off by about ``e D / d`` (found: three agents ``1e-7`` apart in a row across the unit
square, the middle centroid ``3e-11`` off). The reference builds edge ends from the agents' midpoint
along their bisector, which is exact for a strip parallel to an axis, and there it is the better of
the two; elsewhere both are within the contract, and the differential property checks them to
``1e-12`` plus each quantity's sensitivity to rounding.

Only uniform densities are supported; :func:`clip_supported` says when a problem is.
The reference path stays the oracle: a differential property test runs both on the same
states (near-degenerate ones and swarms of thousands included).
"""

from __future__ import annotations

import weakref
from collections import namedtuple
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .._common.errors import AgentError
from .._common.validation import as_points
from ._blocks import BlockJacobian
from ._consistency import EDGE_RTOL
from ._gauss_closed import mixture_cell, mixture_edge
from ._mixture import FLOOR
from ._mixture_jit import MIX_OK, mixture_arrays
from ._polygon_jit import shoelace
from .density import Density, GaussianMixture, Uniform
from .region import Region

__all__ = ["CLIP_MAX_AGENTS", "GRID_BUDGET", "GRID_RING_MAX", "MASS_RTOL", "OUTSIDE", "SEPARATION_RTOL", "ClipCells",
           "ClipStatus", "ClippedPartition", "DensityStack", "RegionStack", "clip_cells", "clip_into", "clip_supported",
           "clipped_partition", "polygon_supported"]

#: Up to this many agents a cell's candidates are all the other agents, sorted, and the
#: Jacobian is dense; above it they come from a grid and the Jacobian is sparse. (Measured:
#: about 2.7 us per agent either way at 48 agents; 3.3 against 7.1 at 128, 0.7 against 1.5 at 6.)
CLIP_MAX_AGENTS = 48

#: Above ``CLIP_MAX_AGENTS``, a run whose cells examine more than this many candidate agents per agent in all
#: (ordinary swarms: about 30), or a cell with more than ``GRID_RING_MAX`` in one ring of buckets, is flagged
#: and left to the reference partition (found: 3 999 agents in a box of 1e-3 and one far away took 18 s, a
#: row of 20 000 agents 137 s, where ``tessellate`` takes 0.02 and 0.35 s).
GRID_BUDGET = 128
GRID_RING_MAX = 512

# neighbour blocks allocated per agent above CLIP_MAX_AGENTS (a Voronoi diagram has fewer than 6 on average;
# a run needing more is flagged as an overflow)
_BLOCKS_PER_AGENT = 8

#: A run whose cell masses do not sum to the region's mass to this relative tolerance is flagged.
MASS_RTOL = 1e-10

_TINY = float(np.finfo(float).tiny)

#: A run with two agents closer than this fraction of the region's diameter is flagged (the
#: reference path, with its exact predicates, handles such states or refuses them).
SEPARATION_RTOL = 1e-9

class ClipStatus(IntEnum):
    """The kernel's verdict on one run (:attr:`ClipCells.status`); anything but ``OK`` leaves the run's
    quantities unfilled, for the reference :func:`~coverage_ctrl.tessellate` to decide.

    Examples
    --------
    >>> ClipStatus(5).name, ClipStatus.OUTSIDE.message
    ('OUTSIDE', 'an agent is not strictly inside the region')
    >>> ClipStatus.OK.message
    ''
    """

    OK = 0
    CLOSE = 1
    OVERFLOW = 2
    EMPTY = 3
    MASS = 4
    OUTSIDE = 5
    CROWDED = 6
    DENSITY = 8
    ASYMMETRIC = 9

    @property
    def message(self) -> str:
        """Why a run with this status was flagged (``""`` for ``OK``)."""
        return _STATUS_MESSAGES[self.name]


_STATUS_MESSAGES = {
    "OK": "",
    "CLOSE": "two agents closer than SEPARATION_RTOL of the diameter",
    "OVERFLOW": "a clipped cell exceeded its vertex capacity",
    "EMPTY": "a cell of zero area",
    "MASS": "cell masses do not sum to the region's mass",
    "OUTSIDE": "an agent is not strictly inside the region",
    "CROWDED": "the grid met a clustered or collinear swarm (more candidate agents than GRID_BUDGET per agent, "
               "or more than GRID_RING_MAX in one ring); the reference partition is faster there",
    "DENSITY": "the mixture's adaptive quadrature met its split limit (the reference raises DensityError)",
    "ASYMMETRIC": "a shared edge longer than EDGE_RTOL D on one side of it only (each cell is clipped on its own)",
}
# the compiled kernels read plain integers (numba folds module-level ints into constants)
_OK, _CLOSE, _OVERFLOW, _EMPTY, _MASS, _OUTSIDE, _CROWDED, _DENSITY, _ASYMMETRIC = (int(s) for s in ClipStatus)
#: The status of a run with an agent on or outside the boundary.
OUTSIDE = ClipStatus.OUTSIDE


_JIT = dict(cache=True, nogil=True, error_model="numpy")
# Compiled helpers the kernels share take scalars (LLVM inlines them); one that passes arrays costs about
# 100 ns a call, so the small-swarm kernel writes its per-cell loops out (see _clip_run). numba's
# inline="always" was slower still.


@numba.njit(**_JIT)
def _walls(z, center, A, b, r, beta, gbx, gby):  # pragma: no cover - compiled
    """Run ``r``'s barrier sums per agent (``beta = sum 1/s``, ``gbar = sum a / s^2``); its smallest slack."""
    smin = np.inf
    for i in range(z.shape[1]):
        bsum = 0.0
        gx = 0.0
        gy = 0.0
        xl, yl = z[r, i, 0] - center[r, 0], z[r, i, 1] - center[r, 1]  # the region's local frame
        for w in range(A.shape[1]):
            s = b[r, w] - (A[r, w, 0] * xl + A[r, w, 1] * yl)
            smin = min(smin, s)
            inv = 1.0 / s
            bsum += inv
            gx += A[r, w, 0] * inv * inv
            gy += A[r, w, 1] * inv * inv
        beta[i], gbx[i], gby[i] = bsum, gx, gy
    return smin


@numba.njit(**_JIT)
def _too_close(z, r, tol2):  # pragma: no cover - compiled
    """Whether two agents of run ``r`` are within ``sqrt(tol2)`` of each other."""
    N = z.shape[1]
    for i in range(N):
        for j in range(i + 1, N):
            dx = z[r, j, 0] - z[r, i, 0]
            dy = z[r, j, 1] - z[r, i, 1]
            if dx * dx + dy * dy <= tol2:
                return True
    return False


@numba.njit(**_JIT)
def _start_cell(z, center, verts, nverts, wall, r, i, px, py, pl):  # pragma: no cover - compiled
    """Run ``r``'s region as agent ``i``'s initial cell, in its frame (walls labelled ``N + w``): its vertex
    count and largest squared radius."""
    N, nv = z.shape[1], nverts[r]
    xl, yl = z[r, i, 0] - center[r, 0], z[r, i, 1] - center[r, 1]
    rmax2 = 0.0
    for k in range(nv):
        px[k] = verts[r, k, 0] - xl
        py[k] = verts[r, k, 1] - yl
        pl[k] = N + wall[r, k]
        rmax2 = max(rmax2, px[k] * px[k] + py[k] * py[k])
    return nv, rmax2


@numba.njit(**_JIT)
def _clip_sorted(z, r, i, px, py, pl, nv, rmax2, order, dist2, cnt, qx, qy, qlab):  # pragma: no cover - compiled
    """Clip agent ``i``'s cell ``px, py, pl`` (``nv`` vertices, largest squared radius ``rmax2``, in its frame) by
    the bisectors ``<x - a/2, a> <= 0`` of agents ``order[:cnt]`` (offsets ``a``, squared distances ``dist2``,
    nearest first), stopping at the first one beyond the cell's farthest vertex; each new edge is labelled with
    its agent. The new vertex count (-1 on overflow) and largest squared radius."""
    cap = qx.shape[0]
    for o in range(cnt):
        if 0.25 * dist2[o] >= rmax2:
            break  # this bisector and every later one leave the cell whole
        j = order[o]
        ax, ay = z[r, j, 0] - z[r, i, 0], z[r, j, 1] - z[r, i, 1]
        hx, hy = 0.5 * ax, 0.5 * ay
        m = 0
        new_r2 = 0.0
        s1 = (px[0] - hx) * ax + (py[0] - hy) * ay  # > 0: beyond the bisector
        for k in range(nv):
            k1 = k + 1 if k + 1 < nv else 0
            s0 = s1
            s1 = (px[k1] - hx) * ax + (py[k1] - hy) * ay
            if m + 2 > cap:
                return -1, 0.0
            if s0 <= 0:
                qx[m], qy[m], qlab[m] = px[k], py[k], pl[k]
                new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                m += 1
            if (s0 <= 0) != (s1 <= 0):
                t = s0 / (s0 - s1)
                qx[m] = px[k] + t * (px[k1] - px[k])
                qy[m] = py[k] + t * (py[k1] - py[k])
                qlab[m] = j if s0 <= 0 else pl[k]  # leaving: the new edge runs along the bisector
                new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                m += 1
        nv, rmax2 = m, new_r2
        for k in range(m):  # the clipped polygon becomes the current one
            px[k], py[k], pl[k] = qx[k], qy[k], qlab[k]
    return nv, rmax2


#: What :func:`_edge_block` returns (a named tuple, which numba compiles as a plain struct): whether the edge
#: has length, the block ``dC_i/dz_o`` (row-major ``o00 .. o11``) and its part of ``dC_i/dz_i`` (``s00 .. s11``).
_EdgeBlock = namedtuple("_EdgeBlock", ["used", "o00", "o01", "o10", "o11", "s00", "s01", "s10", "s11"])
#: What :func:`_bucket` returns: bucket width ``h``, the grid's ``nx`` by ``ny`` buckets, their members
#: (``members[start[b]:start[b + 1]]``) and each agent's bucket ``(bx[i], by[i])``.
_Buckets = namedtuple("_Buckets", ["h", "nx", "ny", "start", "members", "bx", "by"])


@numba.njit(**_JIT)
def _edge_block(x0, y0, x1, y1, dx, dy, cx, cy, mi, phi):  # pragma: no cover - compiled
    """The edge ``(x0, y0) -> (x1, y1)`` of a cell (centroid offset ``c``, mass ``mi``), shared with the agent at
    offset ``d``: ``dC_i/dz_o`` and its contribution to ``dC_i/dz_i``, from ``K_i(x) = int phi (q - C_i)(x - q)^T
    ds`` (uniform ``phi``: ``int (q - mid) = 0``, ``int (q - mid)(q - mid)^T = L chord chord^T / 12``). All zero
    for an edge of no length. (Scalars only: LLVM inlines it.)"""
    chx, chy = x1 - x0, y1 - y0
    length = np.sqrt(chx * chx + chy * chy)
    if length == 0.0:
        return _EdgeBlock(False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    m0 = phi * length / (mi * np.sqrt(dx * dx + dy * dy))
    arx, ary = m0 * (mx - cx), m0 * (my - cy)
    bx, by = m0 / 12.0 * chx, m0 / 12.0 * chy
    o00, o01 = arx * (dx - mx) - bx * chx, arx * (dy - my) - bx * chy
    o10, o11 = ary * (dx - mx) - by * chx, ary * (dy - my) - by * chy
    return _EdgeBlock(True, o00, o01, o10, o11, arx * dx - o00, arx * dy - o01, ary * dx - o10, ary * dy - o11)


@numba.njit(**_JIT)
def _self_term(ex, ey, beta, gx, gy, j00, j01, j10, j11):  # pragma: no cover - compiled
    """``dV_k/dz_k = beta_k (I - J_kk)^T e_k + |e_k|^2 gbar_k / 2`` (module blf, corrected variant)."""
    e2 = ex * ex + ey * ey
    m00, m01, m10, m11 = 1.0 - j00, -j01, -j10, 1.0 - j11
    return beta * (m00 * ex + m10 * ey) + 0.5 * e2 * gx, beta * (m01 * ex + m11 * ey) + 0.5 * e2 * gy


@numba.njit(**_JIT)
def _dense_block(jac, r, i, o, block):  # pragma: no cover - compiled
    """Write an edge's :func:`_edge_block` / :func:`_mixed_block` result ``block`` into run ``r``'s dense
    Jacobian: ``dC_i/dz_o``, and its terms of the self block ``dC_i/dz_i`` (nothing where the edge is unused)."""
    used, o00, o01, o10, o11, s00, s01, s10, s11 = block
    if used:
        jac[r, i, o, 0, 0], jac[r, i, o, 0, 1], jac[r, i, o, 1, 0], jac[r, i, o, 1, 1] = o00, o01, o10, o11
        jac[r, i, i, 0, 0] += s00
        jac[r, i, i, 0, 1] += s01
        jac[r, i, i, 1, 0] += s10
        jac[r, i, i, 1, 1] += s11


@numba.njit(**_JIT)
def _sparse_block(rows, cols, blocks, ptr, i, o, block):  # pragma: no cover - compiled
    """Append an edge's :func:`_edge_block` / :func:`_mixed_block` result ``block`` as the block ``dC_i/dz_o`` at
    ``ptr``, its self-block terms into ``blocks[i]``: the next free block (``ptr`` where the edge is unused), -1
    where the blocks are full."""
    used, o00, o01, o10, o11, s00, s01, s10, s11 = block
    if not used:
        return ptr
    if ptr >= rows.shape[0]:
        return -1
    rows[ptr], cols[ptr] = i, o
    blocks[ptr, 0, 0], blocks[ptr, 0, 1], blocks[ptr, 1, 0], blocks[ptr, 1, 1] = o00, o01, o10, o11
    blocks[i, 0, 0] += s00
    blocks[i, 0, 1] += s01
    blocks[i, 1, 0] += s10
    blocks[i, 1, 1] += s11
    return ptr + 1


@numba.njit(**_JIT)
def _mixture_status(r, total, area, status):  # pragma: no cover - compiled
    """Set a mixture run's status from its cells' total area (-2: the quadrature met its split limit, -1: a cell
    of no area or mass; else it must be the region's); whether it passed."""
    if total == -2.0:
        status[r] = _DENSITY
    elif total < 0:
        status[r] = _EMPTY
    elif not abs(total - area[r]) <= MASS_RTOL * area[r]:
        status[r] = _MASS
    else:
        status[r] = _OK
    return status[r] == _OK


@numba.njit(**_JIT)
def _clip_run(z, center, verts, nverts, wall, r, X, Y, L, count, qx, qy, qlab, order, dist2):  # pragma: no cover
    """Every cell of run ``r`` in its agent's frame, into rows ``X[i], Y[i]`` (edge labels ``L[i]``, ``count[i]``
    vertices): the region clipped by the nearer bisectors; an edge's label is the line it lies on (agent ``j``,
    or ``N +`` a wall). False on overflow.

    The arithmetic of :func:`_start_cell` and :func:`_clip_sorted`, written out: a compiled call per cell
    that passes arrays made this kernel 40% slower (3.0 against 2.1 ms for 1 000 runs of 6 agents), and
    ensembles of small swarms are what it is for. (Whole runs per call for the same reason.) Agents' offsets
    from each other are taken from their own coordinates (found: taken from coordinates relative to the
    region's centre, each rounded, two agents 1.6e-9 apart had a bisector tilted enough to move a centroid
    by 1e-8)."""
    N, cap = z.shape[1], qx.shape[0]
    for i in range(N):
        px, py, pl = X[i], Y[i], L[i]
        nv = nverts[r]
        xl, yl = z[r, i, 0] - center[r, 0], z[r, i, 1] - center[r, 1]
        rmax2 = 0.0
        for k in range(nv):
            px[k] = verts[r, k, 0] - xl
            py[k] = verts[r, k, 1] - yl
            pl[k] = N + wall[r, k]
            rmax2 = max(rmax2, px[k] * px[k] + py[k] * py[k])
        cnt = 0  # the other agents by distance (insertion sort: N is small)
        for j in range(N):
            if j != i:
                d2 = (z[r, j, 0] - z[r, i, 0]) ** 2 + (z[r, j, 1] - z[r, i, 1]) ** 2
                pos = cnt
                while pos > 0 and dist2[pos - 1] > d2:
                    dist2[pos], order[pos] = dist2[pos - 1], order[pos - 1]
                    pos -= 1
                dist2[pos], order[pos] = d2, j
                cnt += 1
        for o in range(cnt):
            if 0.25 * dist2[o] >= rmax2:
                break
            j = order[o]
            ax, ay = z[r, j, 0] - z[r, i, 0], z[r, j, 1] - z[r, i, 1]
            hx, hy = 0.5 * ax, 0.5 * ay
            m = 0
            new_r2 = 0.0
            s1 = (px[0] - hx) * ax + (py[0] - hy) * ay
            for k in range(nv):
                k1 = k + 1 if k + 1 < nv else 0
                s0 = s1
                s1 = (px[k1] - hx) * ax + (py[k1] - hy) * ay
                if m + 2 > cap:
                    return False
                if s0 <= 0:
                    qx[m], qy[m], qlab[m] = px[k], py[k], pl[k]
                    new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                    m += 1
                if (s0 <= 0) != (s1 <= 0):
                    t = s0 / (s0 - s1)
                    qx[m] = px[k] + t * (px[k1] - px[k])
                    qy[m] = py[k] + t * (py[k1] - py[k])
                    qlab[m] = j if s0 <= 0 else pl[k]
                    new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                    m += 1
            nv, rmax2 = m, new_r2
            for k in range(m):
                px[k], py[k], pl[k] = qx[k], qy[k], qlab[k]
        count[i] = nv
    return True


@numba.njit(**_JIT)
def _moments_run(z, r, X, Y, L, count, phi, mass, cent, cost, jac, H):  # pragma: no cover - compiled
    """Masses, centroids, costs (about each agent) and the dense centroid Jacobian of run ``r``'s cells
    (:func:`_edge_block` per shared edge; :func:`~._polygon_jit.shoelace` written out, as in :func:`_clip_run`).
    The total mass, or -1 for a cell of no area."""
    N = z.shape[1]
    total = H[r] = 0.0
    for i in range(N):
        nv = count[i]
        a2 = sx = sy = s2 = 0.0
        for k in range(nv):
            k1 = k + 1 if k + 1 < nv else 0
            x0, y0, x1, y1 = X[i, k], Y[i, k], X[i, k1], Y[i, k1]
            cr = x0 * y1 - x1 * y0
            a2 += cr
            sx += (x0 + x1) * cr
            sy += (y0 + y1) * cr
            s2 += (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * cr
        if nv < 3 or not a2 > 0:
            return -1.0
        cx, cy = sx / (3.0 * a2), sy / (3.0 * a2)
        mi = 0.5 * a2 * phi
        if not _TINY <= mi < np.inf:  # zero, subnormal or overflowing: the reference's ZeroMassError
            return -1.0
        mass[r, i], cost[r, i] = mi, phi * s2 / 12.0
        cent[r, i, 0], cent[r, i, 1] = cx, cy  # C_i - z_i: the caller adds z_i
        total += mi
        H[r] += cost[r, i]
        for o in range(N):
            jac[r, i, o, 0, 0] = jac[r, i, o, 0, 1] = jac[r, i, o, 1, 0] = jac[r, i, o, 1, 1] = 0.0
        for k in range(nv):
            o = L[i, k]
            if o >= N:
                continue
            k1 = k + 1 if k + 1 < nv else 0
            _dense_block(jac, r, i, o, _edge_block(X[i, k], Y[i, k], X[i, k1], Y[i, k1], z[r, o, 0] - z[r, i, 0],
                                                   z[r, o, 1] - z[r, i, 1], cx, cy, mi, phi))
    return total


@numba.njit(**_JIT)
def _mixed_block(x0, y0, x1, y1, dx, dy, cx, cy, mi, m0, c1, c2):  # pragma: no cover - compiled
    """:func:`_edge_block` for any density, from ``m0, c1, c2 = int phi, int phi tau, int phi tau^2`` along
    ``mid + tau chord`` (``tau`` in ``[-1/2, 1/2]``): ``K_c(x) = a (x - mid)^T - b chord^T`` with
    ``a = m0 (mid - C) + c1 chord`` and ``b = c1 (mid - C) + c2 chord`` (module jacobian)."""
    chx, chy = x1 - x0, y1 - y0
    if chx == 0.0 and chy == 0.0:
        return _EdgeBlock(False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    scale = 1.0 / (mi * np.sqrt(dx * dx + dy * dy))
    rx, ry = mx - cx, my - cy
    arx, ary = (m0 * rx + c1 * chx) * scale, (m0 * ry + c1 * chy) * scale
    bx, by = (c1 * rx + c2 * chx) * scale, (c1 * ry + c2 * chy) * scale
    o00, o01 = arx * (dx - mx) - bx * chx, arx * (dy - my) - bx * chy
    o10, o11 = ary * (dx - mx) - by * chx, ary * (dy - my) - by * chy
    return _EdgeBlock(True, o00, o01, o10, o11, arx * dx - o00, arx * dy - o01, ary * dx - o10, ary * dy - o11)


@numba.njit(**_JIT)
def _sound(px, py, nv, m, sx, sy, s2):  # pragma: no cover - compiled
    """Whether a cell's quadrature moments can be trusted: a normal, finite mass (a subnormal one has lost its
    relative precision; found: a cell of mass 2e-323, its centroid outside it), a normal, finite second moment
    (found by an attack: a mass of 1e-290 on a cell 1e-6 wide, the cost subnormal and 1.7e-9 of M D^2 off; a normal
    second moment about the agent also keeps the first moment, at most ``M D``, normal), and the centroid
    ``(sx, sy) / m`` on the inner side of every edge of the polygon ``px, py`` (to the sine ``1e-9``, the
    reference's consistency check) but an edge shorter than ``1e-12`` of its distance to the centroid, whose
    direction is rounding (found by an attack: a square lattice of agents, four meeting at each Voronoi vertex, was
    refused as a cell of zero area)."""
    if not (_TINY <= m < np.inf and _TINY <= s2 < np.inf):
        return False
    cx, cy = sx / m, sy / m
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        dx, dy = px[k1] - px[k], py[k1] - py[k]
        ex, ey = cx - px[k], cy - py[k]
        ll, ee = dx * dx + dy * dy, ex * ex + ey * ey
        if ll <= 1e-24 * ee:
            continue
        if dx * ey - dy * ex < -1e-9 * np.sqrt(ll * ee):
            return False
    return True


@numba.njit(**_JIT)
def _mixture_cell(z, r, i, px, py, nv, means, inv, log_norm, sigma, par, mass, cent, cost):  # pragma: no cover
    """Cell ``i``'s mass, centroid offset and cost under run ``r``'s mixture (:func:`~._gauss_closed.mixture_cell`,
    :func:`_sound`): its area, -1 for a cell of no area or mass, -2 where the quadrature met its split limit."""
    a2 = shoelace(px, py, nv)[0]
    if nv < 3 or not a2 > 0:
        return -1.0
    m, sx, sy, s2, code = mixture_cell(px, py, nv, z[r, i, 0], z[r, i, 1], means, inv, log_norm, sigma, par)
    if code != MIX_OK:
        return -2.0
    if not _sound(px, py, nv, m, sx, sy, s2):
        return -1.0
    mass[r, i], cost[r, i] = m, s2
    cent[r, i, 0], cent[r, i, 1] = sx / m, sy / m
    return 0.5 * a2


@numba.njit(**_JIT)
def _mixture_edge_block(z, r, i, o, x0, y0, x1, y1, cell_area, mass, cent, means, inv, log_norm, sigma,
                        par):  # pragma: no cover - compiled
    """The shared edge ``(x0, y0) -> (x1, y1)`` of cells ``i`` and ``o`` (relative to agent ``i``): its moments
    (:func:`~._gauss_closed.mixture_edge`, the floor a tenth of the smaller mean density of the two cells) and
    :func:`_mixed_block`'s ``(used, off-diagonal block, self-block terms)``; ``None`` where the quadrature met its
    split limit."""
    floor = np.log(FLOOR * min(mass[r, i] / cell_area[i], mass[r, o] / cell_area[o]))
    m0, c1, c2, code = mixture_edge(x0, y0, x1, y1, z[r, i, 0], z[r, i, 1], floor, means, inv, log_norm, sigma, par)
    if code != MIX_OK:
        return None
    return _mixed_block(x0, y0, x1, y1, z[r, o, 0] - z[r, i, 0], z[r, o, 1] - z[r, i, 1], cent[r, i, 0],
                        cent[r, i, 1], mass[r, i], m0, c1, c2)


@numba.njit(**_JIT)
def _mixture_run(z, r, X, Y, L, count, means, inv, log_norm, sigma, par, cell_area, mass, cent, cost, jac,
                 H):  # pragma: no cover - compiled
    """:func:`_moments_run` under a Gaussian mixture (run ``r``'s slice of the mixture arrays): every cell's
    moments (:func:`_mixture_cell`), then every shared edge's (:func:`_mixture_edge_block`). The cells' total
    area (the caller checks it against the region's); -1 for a cell of no area or mass, -2 where the quadrature
    met its split limit."""
    N = z.shape[1]
    total = H[r] = 0.0
    for i in range(N):
        cell_area[i] = _mixture_cell(z, r, i, X[i], Y[i], count[i], means, inv, log_norm, sigma, par, mass, cent,
                                     cost)
        if cell_area[i] < 0:
            return cell_area[i]
        total += cell_area[i]
        H[r] += cost[r, i]
    for i in range(N):
        nv = count[i]
        for o in range(N):
            jac[r, i, o, 0, 0] = jac[r, i, o, 0, 1] = jac[r, i, o, 1, 0] = jac[r, i, o, 1, 1] = 0.0
        for k in range(nv):
            o = L[i, k]
            if o >= N:
                continue
            k1 = k + 1 if k + 1 < nv else 0
            block = _mixture_edge_block(z, r, i, o, X[i, k], Y[i, k], X[i, k1], Y[i, k1], cell_area, mass, cent, means,
                                        inv, log_norm, sigma, par)
            if block is None:
                return -2.0
            _dense_block(jac, r, i, o, block)
    return total


@numba.njit(**_JIT)
def _gradient(cent, jac, beta, gbx, gby, r, vk, g):  # pragma: no cover - compiled
    """The BLF terms and ``g_k = sum_i dV_i/dz_k`` of run ``r`` from the dense Jacobian, with
    ``e_k = z_k - C_k = -cent[r, k]`` (the centroid's offset from its agent, as the cell gave it)."""
    N = cent.shape[1]
    for k in range(N):
        ex, ey = -cent[r, k, 0], -cent[r, k, 1]
        vk[r, k] = 0.5 * (ex * ex + ey * ey) * beta[k]
        tx, ty = _self_term(ex, ey, beta[k], gbx[k], gby[k], jac[r, k, k, 0, 0], jac[r, k, k, 0, 1],
                            jac[r, k, k, 1, 0], jac[r, k, k, 1, 1])
        for i in range(N):
            if i == k:
                continue
            fx, fy = -cent[r, i, 0], -cent[r, i, 1]
            tx -= beta[i] * (jac[r, i, k, 0, 0] * fx + jac[r, i, k, 1, 0] * fy)
            ty -= beta[i] * (jac[r, i, k, 0, 1] * fx + jac[r, i, k, 1, 1] * fy)
        g[r, k, 0] = tx
        g[r, k, 1] = ty


@numba.njit(**_JIT)
def _checked(r, total, phi, area, status):  # pragma: no cover - compiled
    """Set run ``r``'s status from its cells' total mass (-1: a cell of no area); whether it passed."""
    if total < 0:
        status[r] = _EMPTY
    elif not abs(total - phi[r] * area[r]) <= MASS_RTOL * phi[r] * area[r]:
        status[r] = _MASS
    else:
        status[r] = _OK
    return status[r] == _OK


@numba.njit(**_JIT)
def _clip_kernel(z, center, verts, nverts, wall, A, b, phi, area, diam,
                 mass, cent, cost, jac, vk, g, minslack, H, status):  # pragma: no cover - compiled
    """Fill the outputs of every run (see :func:`clip_into`); return how many runs were flagged."""
    R, N = z.shape[0], z.shape[1]
    cap = verts.shape[1] + N + 4
    X, Y, L = np.empty((N, cap)), np.empty((N, cap)), np.empty((N, cap), np.int64)
    qx, qy, qlab, count = np.empty(cap), np.empty(cap), np.empty(cap, np.int64), np.empty(N, np.int64)
    order, dist2, beta, gbx, gby = np.empty(N, np.int64), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    flagged = 0
    for r in range(R):
        minslack[r] = _walls(z, center, A, b, r, beta, gbx, gby)
        if not minslack[r] > 0:
            status[r] = _OUTSIDE  # an agent on or outside the boundary is the reference's to refuse
        elif _too_close(z, r, (SEPARATION_RTOL * diam[r]) ** 2):
            status[r] = _CLOSE
        elif not _clip_run(z, center, verts, nverts, wall, r, X, Y, L, count, qx, qy, qlab, order, dist2):
            status[r] = _OVERFLOW
        elif _checked(r, _moments_run(z, r, X, Y, L, count, phi[r], mass, cent, cost, jac, H), phi, area, status):
            _gradient(cent, jac, beta, gbx, gby, r, vk, g)
        flagged += status[r] != _OK
    return flagged


@numba.njit(**_JIT)
def _mixed_kernel(z, center, verts, nverts, wall, A, b, phi, area, diam, kind, means, inv, log_norm, sigma, par,
                 mass, cent, cost, jac, vk, g, minslack, H, status):  # pragma: no cover - compiled
    """:func:`_clip_kernel` for a batch with Gaussian mixtures among its densities (``kind[r]`` 1: the compiled
    quadrature of :mod:`._mixture_jit`, run ``r``'s slice of the mixture arrays). A kernel of its own, so that a
    batch of uniform densities never compiles the quadrature (it made a fresh interpreter's first run 27 s
    instead of 7.5)."""
    R, N = z.shape[0], z.shape[1]
    cap = verts.shape[1] + N + 4
    X, Y, L = np.empty((N, cap)), np.empty((N, cap)), np.empty((N, cap), np.int64)
    qx, qy, qlab, count = np.empty(cap), np.empty(cap), np.empty(cap, np.int64), np.empty(N, np.int64)
    order, dist2, beta, gbx, gby = np.empty(N, np.int64), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    cell_area = np.empty(N)
    flagged = 0
    for r in range(R):
        minslack[r] = _walls(z, center, A, b, r, beta, gbx, gby)
        if not minslack[r] > 0:
            status[r] = _OUTSIDE  # an agent on or outside the boundary is the reference's to refuse
        elif _too_close(z, r, (SEPARATION_RTOL * diam[r]) ** 2):
            status[r] = _CLOSE
        elif not _clip_run(z, center, verts, nverts, wall, r, X, Y, L, count, qx, qy, qlab, order, dist2):
            status[r] = _OVERFLOW
        elif kind[r] == 0:
            if _checked(r, _moments_run(z, r, X, Y, L, count, phi[r], mass, cent, cost, jac, H), phi, area, status):
                _gradient(cent, jac, beta, gbx, gby, r, vk, g)
        else:
            total = _mixture_run(z, r, X, Y, L, count, means[r], inv[r], log_norm[r], sigma[r], par[r], cell_area,
                                 mass, cent, cost, jac, H)
            if _mixture_status(r, total, area, status):
                _gradient(cent, jac, beta, gbx, gby, r, vk, g)
        flagged += status[r] != _OK
    return flagged


# ---- large swarms: candidates from a grid, a sparse Jacobian ----------------------------------------------

@numba.njit(**_JIT)
def _bucket(z, r, tol):  # pragma: no cover - compiled
    """Run ``r``'s agents in a square grid over their bounding box in the frame of their principal axes, about
    one agent per bucket and buckets wider than ``2 tol`` (:data:`_Buckets`), bucket
    ``(gx, gy)`` holding agents ``members[start[b]:start[b + 1]]`` for ``b = gy nx + gx`` and agent ``i`` in
    bucket ``(bx[i], by[i])``. (A rotation keeps distances, so the rings' bound holds; found: a thin strip
    at 45 degrees crowded its agents into the diagonal buckets of an axis-aligned grid.)"""
    N = z.shape[1]
    mx = my = 0.0
    for i in range(N):
        mx += z[r, i, 0] / N
        my += z[r, i, 1] / N
    sxx = sxy = syy = 0.0
    for i in range(N):
        dx, dy = z[r, i, 0] - mx, z[r, i, 1] - my
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    th = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    c, s = np.cos(th), np.sin(th)
    u, w = np.empty(N), np.empty(N)
    for i in range(N):
        dx, dy = z[r, i, 0] - mx, z[r, i, 1] - my
        u[i], w[i] = c * dx + s * dy, c * dy - s * dx
    x0, x1, y0, y1 = u.min(), u.max(), w.min(), w.max()
    h = max(np.sqrt((x1 - x0) * (y1 - y0) / N), max(x1 - x0, y1 - y0) / N, 2.0 * tol)
    if not h > 0:
        h = 1.0  # one agent
    nx, ny = int((x1 - x0) / h) + 1, int((y1 - y0) / h) + 1
    bx, by = np.empty(N, np.int64), np.empty(N, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    for i in range(N):
        bx[i] = min(int((u[i] - x0) / h), nx - 1)
        by[i] = min(int((w[i] - y0) / h), ny - 1)
        start[by[i] * nx + bx[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(N, np.int64)
    for i in range(N):
        c = by[i] * nx + bx[i]
        members[fill[c]] = i
        fill[c] += 1
    return _Buckets(h, nx, ny, start, members, bx, by)


@numba.njit(**_JIT)
def _ring(z, r, i, q, nx, ny, start, members, bx, by, cand, cd2, tol2, budget):  # pragma: no cover - compiled
    """The agents of the buckets at Chebyshev distance ``q`` from agent ``i``'s (``q = 1``: 1 and 0) into
    ``cand`` by distance (squared in ``cd2``); their count, -1 if one is within ``sqrt(tol2)``, -3 if they are
    more than ``budget[1]`` or than what is left of ``budget[0]`` (counted before they are sorted)."""
    total = 0
    for gy in range(max(by[i] - q, 0), min(by[i] + q, ny - 1) + 1):
        step = 1 if q == 1 or abs(gy - by[i]) == q else 2 * q
        for gx in range(bx[i] - q, bx[i] + q + 1, step):
            if 0 <= gx < nx:
                total += start[gy * nx + gx + 1] - start[gy * nx + gx]
    if total > budget[1] or total > budget[0]:
        return -3
    budget[0] -= total
    cnt = 0
    for gy in range(max(by[i] - q, 0), min(by[i] + q, ny - 1) + 1):
        step = 1 if q == 1 or abs(gy - by[i]) == q else 2 * q  # a side of the ring, or its two ends
        for gx in range(bx[i] - q, bx[i] + q + 1, step):
            if gx < 0 or gx >= nx:
                continue
            c = gy * nx + gx
            for m in range(start[c], start[c + 1]):
                j = members[m]
                if j == i:
                    continue
                d2 = (z[r, j, 0] - z[r, i, 0]) ** 2 + (z[r, j, 1] - z[r, i, 1]) ** 2
                if d2 <= tol2:
                    return -1
                pos = cnt
                while pos > 0 and cd2[pos - 1] > d2:
                    cd2[pos], cand[pos] = cd2[pos - 1], cand[pos - 1]
                    pos -= 1
                cd2[pos], cand[pos] = d2, j
                cnt += 1
    return cnt


@numba.njit(**_JIT)
def _grid_cell(z, center, verts, nverts, wall, r, i, grid, px, py, pl, qx, qy, qlab, cand, cd2, tol2,
               budget):  # pragma: no cover - compiled
    """Agent ``i``'s cell (:func:`_clip_sorted`), its candidates ring by ring from the grid until the nearest
    agent not yet seen (more than ``q h`` away after ring ``q``) has its bisector beyond the cell's
    farthest vertex. The vertex count; -1 on overflow, -2 for two agents within ``sqrt(tol2)``, -3 when the
    candidates exceed their budget (:func:`_ring`)."""
    nx, ny, start, members, bx, by = grid.nx, grid.ny, grid.start, grid.members, grid.bx, grid.by
    nv, rmax2 = _start_cell(z, center, verts, nverts, wall, r, i, px, py, pl)
    q = 1
    while True:
        cnt = _ring(z, r, i, q, nx, ny, start, members, bx, by, cand, cd2, tol2, budget)
        if cnt < 0:
            return -2 if cnt == -1 else -3
        nv, rmax2 = _clip_sorted(z, r, i, px, py, pl, nv, rmax2, cand, cd2, cnt, qx, qy, qlab)
        if nv < 0:
            return -1
        unseen = (q - 1e-3) * grid.h  # the margin covers rounding in the bucket of a point on a bucket's side
        if q >= max(nx, ny) or 0.25 * unseen * unseen >= rmax2:
            return nv
        q += 1


@numba.njit(**_JIT)
def _grid_moments(z, r, i, px, py, pl, nv, phi, mass, cent, cost, rows, cols, blocks, ptr):  # pragma: no cover
    """Cell ``i``'s mass, centroid offset and cost, its self block ``blocks[i]`` and its neighbour blocks
    from ``blocks[ptr]`` on (:func:`_edge_block`). The next free block, -1 for a cell of no area, -2 on
    overflow."""
    N = z.shape[1]
    a2, sx, sy, s2 = shoelace(px, py, nv)
    if nv < 3 or not a2 > 0:
        return -1
    cx, cy = sx / (3.0 * a2), sy / (3.0 * a2)
    mi = 0.5 * a2 * phi
    if not _TINY <= mi < np.inf:
        return -1
    mass[r, i], cost[r, i] = mi, phi * s2 / 12.0
    cent[r, i, 0], cent[r, i, 1] = cx, cy
    rows[i] = cols[i] = i
    blocks[i] = 0.0
    for k in range(nv):
        o = pl[k]
        if o >= N:
            continue
        k1 = k + 1 if k + 1 < nv else 0
        ptr = _sparse_block(rows, cols, blocks, ptr, i, o, _edge_block(
            px[k], py[k], px[k1], py[k1], z[r, o, 0] - z[r, i, 0], z[r, o, 1] - z[r, i, 1], cx, cy, mi, phi))
        if ptr < 0:
            return -2
    return ptr


@numba.njit(**_JIT)
def _sparse_gradient(cent, rows, cols, blocks, nb, beta, gbx, gby, r, vk, g):  # pragma: no cover - compiled
    """:func:`_gradient` from the first ``nb`` blocks of a sparse Jacobian (self blocks first)."""
    N = cent.shape[1]
    for k in range(N):
        ex, ey = -cent[r, k, 0], -cent[r, k, 1]
        vk[r, k] = 0.5 * (ex * ex + ey * ey) * beta[k]
        g[r, k, 0], g[r, k, 1] = _self_term(ex, ey, beta[k], gbx[k], gby[k], blocks[k, 0, 0], blocks[k, 0, 1],
                                            blocks[k, 1, 0], blocks[k, 1, 1])
    for p in range(N, nb):
        i, k = rows[p], cols[p]
        fx, fy = -cent[r, i, 0], -cent[r, i, 1]
        g[r, k, 0] -= beta[i] * (blocks[p, 0, 0] * fx + blocks[p, 1, 0] * fy)
        g[r, k, 1] -= beta[i] * (blocks[p, 0, 1] * fx + blocks[p, 1, 1] * fy)


@numba.njit(**_JIT)
def _grid_run(z, center, verts, nverts, wall, r, phi, tol, mass, cent, cost, rows, cols, blocks, H, scratch,
              limits):  # pragma: no cover - compiled
    """Every cell of run ``r`` through the grid: ``(total mass, blocks used, status)``, the status ``_OK``
    unless a cell failed (``_CLOSE``, ``_CROWDED``, ``_OVERFLOW``, ``_EMPTY``)."""
    N = z.shape[1]
    px, py, qx, qy, cd2, pl, qlab, cand = scratch
    grid = _bucket(z, r, tol)
    budget = np.array([limits[0] * N, limits[1]])
    total = H[r] = 0.0
    ptr = N
    for i in range(N):
        nv = _grid_cell(z, center, verts, nverts, wall, r, i, grid, px, py, pl, qx, qy, qlab, cand, cd2, tol * tol,
                        budget)
        if nv < 0:
            return 0.0, 0, _CLOSE if nv == -2 else _CROWDED if nv == -3 else _OVERFLOW
        ptr = _grid_moments(z, r, i, px, py, pl, nv, phi, mass, cent, cost, rows, cols, blocks, ptr)
        if ptr < 0:
            return 0.0, 0, _EMPTY if ptr == -1 else _OVERFLOW
        total += mass[r, i]
        H[r] += cost[r, i]
    return total, ptr, _OK


@numba.njit(**_JIT)
def _grown(a, need):  # pragma: no cover - compiled
    """``a`` itself if it holds ``need`` entries, else a copy at least twice as long."""
    if need <= a.shape[0]:
        return a
    out = np.empty(max(need, 2 * a.shape[0]), a.dtype)
    out[:a.shape[0]] = a
    return out


@numba.njit(**_JIT)
def _grid_mixture_run(z, center, verts, nverts, wall, r, tol, means, inv, log_norm, sigma, par, mass, cent, cost,
                      rows, cols, blocks, H, scratch, limits):  # pragma: no cover - compiled
    """:func:`_grid_run` under run ``r``'s Gaussian mixture: every cell through the grid and its moments
    (:func:`_mixture_cell`), kept, then every shared edge's block (:func:`_mixture_edge_block`, which needs both
    cells' masses). ``(total area, blocks used, status)``."""
    N = z.shape[1]
    px, py, qx, qy, cd2, pl, qlab, cand = scratch
    grid = _bucket(z, r, tol)
    budget = np.array([limits[0] * N, limits[1]])
    FX, FY, FL = np.empty(8 * N), np.empty(8 * N), np.empty(8 * N, np.int64)
    start, cell_area = np.empty(N + 1, np.int64), np.empty(N)
    start[0] = 0
    total = H[r] = 0.0
    for i in range(N):
        nv = _grid_cell(z, center, verts, nverts, wall, r, i, grid, px, py, pl, qx, qy, qlab, cand, cd2, tol * tol,
                        budget)
        if nv < 0:
            return 0.0, 0, _CLOSE if nv == -2 else _CROWDED if nv == -3 else _OVERFLOW
        a = start[i]
        FX, FY, FL = _grown(FX, a + nv), _grown(FY, a + nv), _grown(FL, a + nv)
        FX[a:a + nv], FY[a:a + nv], FL[a:a + nv] = px[:nv], py[:nv], pl[:nv]
        start[i + 1] = a + nv
        cell_area[i] = _mixture_cell(z, r, i, FX[a:a + nv], FY[a:a + nv], nv, means, inv, log_norm, sigma, par,
                                     mass, cent, cost)
        if cell_area[i] < 0:
            return 0.0, 0, _DENSITY if cell_area[i] == -2.0 else _EMPTY
        total += cell_area[i]
        H[r] += cost[r, i]
    ptr = N
    for i in range(N):
        a, nv = start[i], start[i + 1] - start[i]
        rows[i] = cols[i] = i
        blocks[i] = 0.0
        for k in range(nv):
            o = FL[a + k]
            if o >= N:
                continue
            k1 = a + (k + 1 if k + 1 < nv else 0)
            block = _mixture_edge_block(z, r, i, o, FX[a + k], FY[a + k], FX[k1], FY[k1], cell_area, mass, cent,
                                        means, inv, log_norm, sigma, par)
            if block is None:
                return 0.0, 0, _DENSITY
            ptr = _sparse_block(rows, cols, blocks, ptr, i, o, block)
            if ptr < 0:
                return 0.0, 0, _OVERFLOW
    return total, ptr, _OK


#: The grid kernels' per-cell scratch (:func:`_grid_scratch`).
GridScratch = namedtuple("GridScratch", ["px", "py", "qx", "qy", "cd2", "pl", "qlab", "cand"])


@numba.njit(**_JIT)
def _grid_scratch(cap, N):  # pragma: no cover - compiled
    """The grid kernels' per-cell :class:`GridScratch`: ``px, py, qx, qy`` (cap,), ``cd2`` (N,), ``pl, qlab``
    (cap,) and ``cand`` (N,)."""
    return GridScratch(np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap), np.empty(N),
                       np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(N, np.int64))


@numba.njit(**_JIT)
def _grid_uniform(z, center, verts, nverts, wall, r, phi, area, diam, mass, cent, cost, rows, cols, blocks, H,
                  scratch, limits, beta, gbx, gby, vk, g, status):  # pragma: no cover - compiled
    """Run ``r`` on a uniform density through the grid (:func:`_grid_run`), its status set and, where it passed,
    its gradient; the run's block count."""
    total, nb, code = _grid_run(z, center, verts, nverts, wall, r, phi[r], SEPARATION_RTOL * diam[r], mass, cent,
                                cost, rows, cols, blocks, H, scratch, limits)
    if code != _OK:
        status[r] = code
    elif _checked(r, total, phi, area, status):
        _sparse_gradient(cent, rows, cols, blocks, nb, beta, gbx, gby, r, vk, g)
    return nb


@numba.njit(**_JIT)
def _grid_mixed_kernel(z, center, verts, nverts, wall, A, b, phi, area, diam, kind, means, inv, log_norm, sigma,
                       par, mass, cent, cost, vk, g, minslack, H, status, rows, cols, blocks,
                       limits):  # pragma: no cover - compiled
    """:func:`_grid_kernel` for a batch with Gaussian mixtures among its densities (``kind[r]`` 1:
    :func:`_grid_mixture_run` on run ``r``'s slice of the mixture arrays), a kernel of its own as
    :func:`_mixed_kernel` is. How many runs were flagged, and the last run's block count."""
    R, N = z.shape[0], z.shape[1]
    scratch = _grid_scratch(verts.shape[1] + N + 4, N)
    beta, gbx, gby = np.empty(N), np.empty(N), np.empty(N)
    flagged = nb = 0
    for r in range(R):
        minslack[r] = _walls(z, center, A, b, r, beta, gbx, gby)
        if not minslack[r] > 0:
            status[r] = _OUTSIDE
        elif kind[r] == 0:
            nb = _grid_uniform(z, center, verts, nverts, wall, r, phi, area, diam, mass, cent, cost, rows, cols,
                               blocks, H, scratch, limits, beta, gbx, gby, vk, g, status)
        else:
            total, nb, code = _grid_mixture_run(z, center, verts, nverts, wall, r, SEPARATION_RTOL * diam[r], means[r],
                                                inv[r], log_norm[r], sigma[r], par[r], mass, cent, cost, rows, cols,
                                                blocks, H, scratch, limits)
            if code != _OK:
                status[r] = code
            elif _mixture_status(r, total, area, status):
                _sparse_gradient(cent, rows, cols, blocks, nb, beta, gbx, gby, r, vk, g)
        flagged += status[r] != _OK
    return flagged, nb


@numba.njit(**_JIT)
def _grid_kernel(z, center, verts, nverts, wall, A, b, phi, area, diam, mass, cent, cost, vk, g, minslack, H, status,
                 rows, cols, blocks, limits):  # pragma: no cover - compiled
    """:func:`_clip_kernel` for large swarms: candidates from a grid, the Jacobian as blocks (``rows``,
    ``cols``, ``blocks``: the last run's). How many runs were flagged, and the last run's block count."""
    R, N = z.shape[0], z.shape[1]
    scratch = _grid_scratch(verts.shape[1] + N + 4, N)
    beta, gbx, gby = np.empty(N), np.empty(N), np.empty(N)
    flagged = nb = 0
    for r in range(R):
        minslack[r] = _walls(z, center, A, b, r, beta, gbx, gby)
        if not minslack[r] > 0:
            status[r] = _OUTSIDE
        else:
            nb = _grid_uniform(z, center, verts, nverts, wall, r, phi, area, diam, mass, cent, cost, rows, cols,
                               blocks, H, scratch, limits, beta, gbx, gby, vk, g, status)
        flagged += status[r] != _OK
    return flagged, nb


# ---- one state, every cell's polygon: the public tessellation's fast path ---------------------------------

#: A flat segment buffer too small for the cells (:func:`_polygons_kernel`; the caller grows it and retries).
_FULL = 7


@numba.njit(**_JIT)
def _mixture_cells(z, relx, rely, start, means, inv, log_norm, sigma, par, mass, centroid,
                   second):  # pragma: no cover - compiled
    """Each cell's mass, centroid and second moment about its agent under a mixture, from the polygons
    :func:`_polygons_kernel` left in ``relx, rely`` (:func:`~._gauss_closed.mixture_cell`, :func:`_sound`); a
    :class:`ClipStatus` code."""
    for i in range(z.shape[1]):
        a, b = start[i], start[i + 1]
        px, py, zx, zy = relx[a:b], rely[a:b], z[0, i, 0], z[0, i, 1]
        m, sx, sy, s2, code = mixture_cell(px, py, b - a, zx, zy, means, inv, log_norm, sigma, par)
        if code != MIX_OK:
            return _DENSITY
        if not _sound(px, py, b - a, m, sx, sy, s2):
            return _EMPTY
        mass[i], centroid[i, 0], centroid[i, 1], second[i] = m, zx + sx / m, zy + sy / m, s2
    return _OK


@numba.njit(**_JIT)
def _neighbour_pairs(seg_cell, seg_label, seg_len2, start, S, N, etol2, pairs):  # pragma: no cover - compiled
    """The pairs ``i < j`` sharing a segment longer than ``sqrt(etol2)`` into ``pairs`` (``(i, j, s)``, ``s`` cell
    ``i``'s segment, which decides); their count, or -1 if such a segment has no mirror in the other cell at least
    half as long (an edge at the threshold is seen 1.415e-10 D long from one side and 1.4137e-10 D from the other:
    found on a ring of 4 000 agents)."""
    npairs = 0
    for s in range(S):  # every long shared edge, seen from both of its cells
        i, j = seg_cell[s], seg_label[s]
        if j >= N or not seg_len2[s] > etol2:
            continue
        mirrored = False
        for s2 in range(start[j], start[j + 1]):
            if seg_label[s2] == i and seg_len2[s2] > 0.25 * etol2:
                mirrored = True
                break
        if not mirrored:
            return -1
        if i < j:
            pairs[npairs, 0], pairs[npairs, 1], pairs[npairs, 2] = i, j, s
            npairs += 1
    return npairs


@numba.njit(**_JIT)
def _polygons_kernel(z, center, verts, nverts, wall, A, b, area, diam, limits, uniform, phi, seg, seg_cell, seg_label,
                     relx, rely, start, mass, centroid, second, pairs):  # pragma: no cover - compiled
    """Every cell of the one run ``z`` (shape (1, N, 2)) as segments ``seg[s] = (p, q)`` (region coordinates;
    ``seg_cell``, ``seg_label``: its cell, and the agent or ``N +`` wall it lies on; cell ``i``'s are
    ``start[i]:start[i + 1]``, counter-clockwise; ``relx, rely``: each segment's first end relative to its agent),
    the neighbour pairs ``i < j`` whose shared edge is longer than ``EDGE_RTOL D`` (``pairs[k] = (i, j, s)``, ``s``
    cell ``i``'s segment; their count in ``start[N + 1]``; ``_ASYMMETRIC`` if one side of such an edge has it and
    the other not) and, for a ``uniform`` density of value ``phi``, each cell's mass, centroid and second moment
    about its agent (a mixture's are :func:`_mixture_cells`', from ``relx, rely``: a kernel of its own, so that a
    uniform density never compiles the quadrature). Candidates are every other agent, sorted, up to
    ``CLIP_MAX_AGENTS``, else from the grid (``limits``: its budget). A :class:`ClipStatus` code (``_FULL``: the
    segment buffer is too small)."""
    N = z.shape[1]
    cap = verts.shape[1] + N + 4
    px, py, qx, qy = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    pl, qlab = np.empty(cap, np.int64), np.empty(cap, np.int64)
    beta, gbx, gby = np.empty(N), np.empty(N), np.empty(N)
    if not _walls(z, center, A, b, 0, beta, gbx, gby) > 0:
        return _OUTSIDE
    tol = SEPARATION_RTOL * diam[0]
    small = N <= CLIP_MAX_AGENTS
    order, dist2 = np.empty(N, np.int64), np.empty(N)
    X, Y, L = np.empty((N if small else 0, cap)), np.empty((N if small else 0, cap)), np.empty((N if small else 0, cap),
                                                                                             np.int64)
    count = np.empty(N, np.int64)
    if small:  # every cell at once, as the batch kernel clips them
        if _too_close(z, 0, tol * tol):
            return _CLOSE
        if not _clip_run(z, center, verts, nverts, wall, 0, X, Y, L, count, qx, qy, qlab, order, dist2):
            return _OVERFLOW
    grid = _bucket(z, 0, tol)
    budget = np.array([limits[0] * N, limits[1]])
    ptr = 0
    total = 0.0
    start[0] = 0
    seg_len2 = np.empty(seg.shape[0])
    for i in range(N):
        if small:
            px, py, pl, nv = X[i], Y[i], L[i], count[i]
        else:
            nv = _grid_cell(z, center, verts, nverts, wall, 0, i, grid, px, py, pl, qx, qy, qlab, order, dist2,
                            tol * tol, budget)
            if nv == -2:
                return _CLOSE
            if nv == -3:
                return _CROWDED
            if nv < 0:
                return _OVERFLOW
        if ptr + nv > seg.shape[0]:
            return _FULL
        zx, zy = z[0, i, 0], z[0, i, 1]
        for k in range(nv):
            k1 = k + 1 if k + 1 < nv else 0
            seg[ptr + k, 0, 0], seg[ptr + k, 0, 1] = zx + px[k], zy + py[k]
            seg[ptr + k, 1, 0], seg[ptr + k, 1, 1] = zx + px[k1], zy + py[k1]
            seg_cell[ptr + k], seg_label[ptr + k] = i, pl[k]
            seg_len2[ptr + k] = (px[k1] - px[k]) ** 2 + (py[k1] - py[k]) ** 2
            relx[ptr + k], rely[ptr + k] = px[k], py[k]
        ptr += nv
        start[i + 1] = ptr
        a2, sx, sy, s2 = shoelace(px, py, nv)
        if nv < 3 or not a2 > 0:
            return _EMPTY
        total += 0.5 * a2
        if uniform:
            mass[i] = 0.5 * a2 * phi
            centroid[i, 0], centroid[i, 1] = zx + sx / (3.0 * a2), zy + sy / (3.0 * a2)
            second[i] = phi * s2 / 12.0
            if not _TINY <= mass[i] < np.inf:  # zero, subnormal or overflowing: the reference's ZeroMassError
                return _EMPTY
    if not abs(total - area[0]) <= MASS_RTOL * area[0]:
        return _MASS
    start[N + 1] = _neighbour_pairs(seg_cell, seg_label, seg_len2, start, ptr, N, (EDGE_RTOL * diam[0]) ** 2, pairs)
    return _OK if start[N + 1] >= 0 else _ASYMMETRIC


@dataclass(frozen=True, eq=False)
class ClipCells:
    """Cell quantities of ``R`` runs of ``N`` agents each (:func:`clip_into`).

    Attributes
    ----------
    mass, cost, V_k : ndarray, shape (R, N)
        ``M_i``, ``H_i = int |q - z_i|^2 phi`` and the BLF terms (eq. 10).
    H, min_slack : ndarray, shape (R,)
        Per run: the coverage cost ``sum_i H_i`` (eq. 1) and the smallest wall slack of any agent.
    centroid, g : ndarray, shape (R, N, 2)
        ``C_i`` (region coordinates) and ``g_k = sum_i dV_i/dz_k``.
    jacobian : ndarray, shape (R, N, N, 2, 2)
        ``jacobian[r, i, k] = dC_i/dz_k``, for ``N <= CLIP_MAX_AGENTS``; shape ``(R, 0, 0, 2, 2)`` above,
        where the cells come from a grid and the Jacobian is sparse (:meth:`block_jacobian`).
    status : ndarray of int, shape (R,)
        Per run a :class:`ClipStatus` code (:meth:`status_of`): 0 (``OK``) for a run whose checks passed;
        otherwise its quantities are not filled.
    sparse : tuple of ndarray
        Above ``CLIP_MAX_AGENTS``: the last run's Jacobian blocks ``(rows, cols, blocks, count)`` (read them
        with :meth:`block_jacobian`); empty otherwise.

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> c = clip_cells([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> c.ok.tolist(), c.H.round(6).tolist(), c.status_of(0), c.reason(0)
    ([True], [0.104167], <ClipStatus.OK: 0>, '')
    """

    mass: NDArray[np.float64]
    centroid: NDArray[np.float64]
    cost: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    V_k: NDArray[np.float64]
    g: NDArray[np.float64]
    min_slack: NDArray[np.float64]
    H: NDArray[np.float64]
    status: NDArray[np.int64]
    sparse: tuple = ()

    @classmethod
    def empty(cls, R: int, N: int, sparse: bool | None = None) -> ClipCells:
        """Unfilled outputs for ``R`` runs of ``N`` agents (:func:`clip_into` fills them); ``sparse``: by the
        grid kernel (default: above :data:`CLIP_MAX_AGENTS` agents)."""
        dense = N <= CLIP_MAX_AGENTS if sparse is None else not sparse
        n_blocks = N + _BLOCKS_PER_AGENT * N + 64  # a planar graph: under 6 neighbours per cell on average
        sparse = () if dense else (np.empty(n_blocks, np.int64), np.empty(n_blocks, np.int64),
                                   np.empty((n_blocks, 2, 2)), np.zeros(1, np.int64))
        return cls(mass=np.empty((R, N)), centroid=np.empty((R, N, 2)), cost=np.empty((R, N)),
                   jacobian=np.empty((R, N, N, 2, 2) if dense else (R, 0, 0, 2, 2)), V_k=np.empty((R, N)),
                   g=np.empty((R, N, 2)), min_slack=np.empty(R), H=np.empty(R), status=np.empty(R, dtype=np.int64),
                   sparse=sparse)

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Per run: whether its checks passed."""
        return self.status == _OK

    def status_of(self, r: int) -> ClipStatus:
        """Run ``r``'s :class:`ClipStatus`."""
        return ClipStatus(int(self.status[r]))

    def reason(self, r: int) -> str:
        """Why run ``r`` was flagged (``""`` if it was not)."""
        return self.status_of(r).message

    def block_jacobian(self) -> BlockJacobian:
        """The centroid Jacobian of a single run as blocks (the format of :func:`~coverage_ctrl.centroid_jacobian`).

        Raises
        ------
        ValueError
            For a batch of several runs above ``CLIP_MAX_AGENTS`` agents (only the last run's blocks are
            kept) or a run that failed its checks.
        """
        R, N = self.mass.shape
        if R != 1 or not self.ok[0]:
            raise ValueError(f"block_jacobian needs a single run that passed its checks; got R = {R} runs, "
                             f"status {self.status.tolist()}")
        if not self.sparse:
            i, k = np.nonzero(np.any(self.jacobian[0] != 0, axis=(2, 3)) | np.eye(N, dtype=bool))
            first = np.argsort(i != k, kind="stable")  # self blocks first, as centroid_jacobian has them
            return BlockJacobian(rows=i[first], cols=k[first], blocks=self.jacobian[0][i[first], k[first]], n=N)
        rows, cols, blocks, count = self.sparse
        c = int(count[0])
        return BlockJacobian(rows=rows[:c].copy(), cols=cols[:c].copy(), blocks=blocks[:c].copy(), n=N)


@dataclass(frozen=True, eq=False)
class RegionStack:
    """The regions of a batch, padded to a common number of walls (what the kernel reads).

    Attributes
    ----------
    center : (R, 2)
        Each region's local origin (:attr:`Region.center`).
    verts : (R, V, 2)
        Corners in the local frame, counter-clockwise; ``nverts`` of them are used.
    nverts : (R,)
    wall : (R, V)
        The half-plane (row of ``A``) each edge ``verts[k] -> verts[k + 1]`` lies on.
    A, b : (R, m, 2), (R, m)
        Half-planes in the local frame; padding rows are ``a = 0, b = inf`` (no constraint).
    area, diam : (R,)

    Examples
    --------
    A square and a triangle: the triangle's fourth wall is padding (``b = inf``):

    >>> from coverage_ctrl import Region
    >>> st = RegionStack.of([Region.rectangle(0, 0, 1, 1), Region.from_vertices([(0, 0), (1, 0), (0, 1)])])
    >>> st.nverts.tolist(), st.b.shape, bool(np.isinf(st.b[1, 3]))
    ([4, 3], (2, 4), True)
    """

    center: NDArray[np.float64]
    verts: NDArray[np.float64]
    nverts: NDArray[np.int64]
    wall: NDArray[np.int64]
    A: NDArray[np.float64]
    b: NDArray[np.float64]
    area: NDArray[np.float64]
    diam: NDArray[np.float64]

    @classmethod
    def of(cls, regions: list[Region]) -> RegionStack:
        """Stack ``regions`` (one per run)."""
        R = len(regions)
        V = max(len(reg.vertices) for reg in regions)
        m = max(reg.A.shape[0] for reg in regions)
        verts = np.zeros((R, V, 2))
        wall = np.zeros((R, V), dtype=np.int64)
        A = np.zeros((R, m, 2))
        b = np.full((R, m), np.inf)
        cache: dict[tuple, tuple] = {}
        for r, reg in enumerate(regions):
            key = (reg.vertices.tobytes(), reg.A.tobytes(), reg._b_local.tobytes())  # equal regions, one wall table
            if key not in cache:
                local = reg.vertices - reg.center
                nxt = np.roll(local, -1, axis=0)
                mid = 0.5 * (local + nxt)
                on = np.abs(reg._b_local[None, :] - mid @ reg.A.T)  # (V, m): the wall each edge lies on
                cache[key] = (local, np.argmin(on, axis=1))
            local, w = cache[key]
            verts[r, :len(local)] = local
            wall[r, :len(local)] = w
            A[r, :reg.A.shape[0]] = reg.A
            b[r, :reg.A.shape[0]] = reg._b_local
        return cls(center=np.array([reg.center for reg in regions]), verts=verts,
                   nverts=np.array([len(reg.vertices) for reg in regions], dtype=np.int64), wall=wall, A=A, b=b,
                   area=np.array([reg.area for reg in regions]), diam=np.array([reg.diameter for reg in regions]))


@dataclass(frozen=True, eq=False)
class DensityStack:
    """The densities of a batch as the kernel reads them: per run its kind (0 uniform, 1 an adaptive
    :class:`~coverage_ctrl.GaussianMixture`) and the mixture's arrays padded to a common number of components
    ``K`` (padding: ``log_norm = -inf``, a component that is zero everywhere).

    Attributes
    ----------
    kind : (R,)
    means, inv, log_norm, sigma : (R, K, 2), (R, K, 4), (R, K), (R, K)
        As :func:`~coverage_ctrl.geometry._mixture_jit.mixture_arrays`.
    par : (R, 4)
        ``base, log base, rtol`` and the number of components (a uniform run: its value, 0, 1, 0).

    Examples
    --------
    >>> from coverage_ctrl import GaussianMixture, Uniform
    >>> ds = DensityStack.of([Uniform(2.0), GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0])])
    >>> ds.kind.tolist(), ds.means.shape, ds.par[:, 3].tolist()
    ([0, 1], (2, 1, 2), [0.0, 1.0])
    """

    kind: NDArray[np.int64]
    means: NDArray[np.float64]
    inv: NDArray[np.float64]
    log_norm: NDArray[np.float64]
    sigma: NDArray[np.float64]
    par: NDArray[np.float64]

    @classmethod
    def of(cls, densities: list[Density]) -> DensityStack:
        """Stack ``densities`` (one per run; each :func:`polygon_supported`)."""
        R = len(densities)
        parts = [_density_arrays(d) for d in densities]
        K = max([len(p[1][0]) for p in parts] + [1])
        means, inv = np.zeros((R, K, 2)), np.zeros((R, K, 4))
        log_norm, sigma = np.full((R, K), -np.inf), np.ones((R, K))
        for r, (_, (m, iv, ln, sg), _) in enumerate(parts):
            k = len(m)
            means[r, :k], inv[r, :k], log_norm[r, :k], sigma[r, :k] = m, iv, ln, sg
        return cls(kind=np.array([p[0] for p in parts], dtype=np.int64), means=means, inv=inv, log_norm=log_norm,
                   sigma=sigma, par=np.array([p[2] for p in parts]))

    def with_rows(self, rows: NDArray[np.intp], means: NDArray[np.float64], inv: NDArray[np.float64],
                  log_norm: NDArray[np.float64], sigma: NDArray[np.float64]) -> DensityStack:
        """A copy in which runs ``rows`` (mixtures already, with the same ``base``, ``rtol`` and number of
        components) take the mixture arrays ``means (P, k, 2)``, ``inv (P, k, 4)``, ``log_norm (P, k)``,
        ``sigma (P, k)``, ``k <= K`` (a moving mixture's snapshot: :class:`~.moving.MovingMixtureStack`).

        Examples
        --------
        >>> from coverage_ctrl import GaussianMixture
        >>> ds = DensityStack.of([GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0])])
        >>> moved = ds.with_rows(np.array([0]), ds.means + 1.0, ds.inv, ds.log_norm, ds.sigma)
        >>> moved.means[0, 0].tolist(), ds.means[0, 0].tolist()
        ([1.5, 1.5], [0.5, 0.5])
        """
        k = means.shape[1]
        if k > self.means.shape[1] or not np.all(self.kind[rows] == 1) or np.any(self.par[rows, 3] > k):
            raise ValueError(f"with_rows replaces mixtures' arrays of at most K = {self.means.shape[1]} components "
                             f"with as many components as they have; got k = {k} for runs {rows.tolist()}")
        out = {name: getattr(self, name).copy() for name in ("means", "inv", "log_norm", "sigma")}
        for name, new in (("means", means), ("inv", inv), ("log_norm", log_norm), ("sigma", sigma)):
            out[name][rows, :k] = new
        return DensityStack(kind=self.kind, par=self.par, **out)


def _grid_limits(budget: bool) -> NDArray[np.int64]:
    """What the grid kernel reads as its limits: :data:`GRID_BUDGET` and :data:`GRID_RING_MAX`, or none."""
    return np.array([GRID_BUDGET, GRID_RING_MAX] if budget else [2**40, 2**40])


def clip_into(out: ClipCells, z: NDArray[np.float64], regions: RegionStack, phi: NDArray[np.float64],
              budget: bool = True, densities: DensityStack | None = None) -> int:
    """Fill ``out`` with the cell quantities of ``R`` runs.

    Parameters
    ----------
    out : ClipCells
        From :meth:`ClipCells.empty` for ``R`` runs of ``N`` agents.
    z : ndarray, shape (R * N, 2) or (R, N, 2)
        The agents, run by run (region coordinates).
    regions : RegionStack
    phi : ndarray, shape (R,)
        Each run's uniform density value.
    budget : bool, optional
        Whether the grid kernel (``out.sparse``) flags a run whose candidates exceed :data:`GRID_BUDGET` per
        agent or :data:`GRID_RING_MAX` in a ring (default; the batch engine then hands it to the reference
        loop); ``False`` clips it however long it takes.
    densities : DensityStack, optional
        Per run a uniform density (value ``phi[r]``) or an adaptive Gaussian mixture (its compiled quadrature);
        default: every run uniform.

    Returns
    -------
    int
        How many runs failed their checks (:attr:`ClipCells.status`).

    Examples
    --------
    Two runs of two agents in the unit square, the second with its agents swapped:

    >>> from coverage_ctrl import Region
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> z = np.array([[[0.25, 0.5], [0.75, 0.5]], [[0.75, 0.5], [0.25, 0.5]]])
    >>> out = ClipCells.empty(2, 2)
    >>> clip_into(out, z, RegionStack.of([sq, sq]), np.ones(2))
    0
    >>> out.centroid[:, 0].tolist()
    [[0.25, 0.5], [0.75, 0.5]]
    """
    R, N = out.mass.shape
    z = np.ascontiguousarray(z, dtype=float).reshape(R, N, 2)
    st = regions
    if out.sparse and densities is not None and densities.kind.any():
        rows, cols, blocks, count = out.sparse
        ds = densities
        flagged, count[0] = _grid_mixed_kernel(z, st.center, st.verts, st.nverts, st.wall, st.A, st.b, phi, st.area,
                                               st.diam, ds.kind, ds.means, ds.inv, ds.log_norm, ds.sigma, ds.par,
                                               out.mass, out.centroid, out.cost, out.V_k, out.g, out.min_slack, out.H,
                                               out.status, rows, cols, blocks, _grid_limits(budget))
    elif out.sparse:
        rows, cols, blocks, count = out.sparse
        flagged, count[0] = _grid_kernel(z, st.center, st.verts, st.nverts, st.wall, st.A, st.b, phi, st.area,
                                         st.diam, out.mass, out.centroid, out.cost, out.V_k, out.g, out.min_slack,
                                         out.H, out.status, rows, cols, blocks,
                                         _grid_limits(budget))
    elif densities is None or not densities.kind.any():
        flagged = _clip_kernel(z, st.center, st.verts, st.nverts, st.wall, st.A, st.b, phi, st.area, st.diam,
                               out.mass, out.centroid, out.cost, out.jacobian, out.V_k, out.g, out.min_slack, out.H,
                               out.status)
    else:
        ds = densities
        flagged = _mixed_kernel(z, st.center, st.verts, st.nverts, st.wall, st.A, st.b, phi, st.area, st.diam,
                                ds.kind, ds.means, ds.inv, ds.log_norm, ds.sigma, ds.par, out.mass, out.centroid,
                                out.cost, out.jacobian, out.V_k, out.g, out.min_slack, out.H, out.status)
    with np.errstate(invalid="ignore"):  # a flagged run's cells are left unwritten (found by an attack: a warning)
        np.add(out.centroid, z, out=out.centroid)  # the kernel gives each centroid's offset from its agent
    return flagged


def clip_supported(region: Region, density: Density | None, n: int) -> bool:
    """Whether :func:`clip_cells` handles this problem: at least one agent, and a uniform density or an adaptive
    :class:`~coverage_ctrl.GaussianMixture` (above :data:`CLIP_MAX_AGENTS` agents, from the grid).

    Parameters
    ----------
    region : Region
    density : Density or None
    n : int
        Number of agents.

    Examples
    --------
    >>> from coverage_ctrl import GaussianMixture, Region, Uniform
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> clip_supported(sq, Uniform(2.0), 10), clip_supported(sq, None, 10_000), clip_supported(sq, None, 0)
    (True, True, False)
    >>> g = GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0])
    >>> clip_supported(sq, g, 10), clip_supported(sq, g, 1000), clip_supported(sq, GaussianMixture(g.means, g.covs,
    ...                                                                                      g.weights, degree=8), 10)
    (True, True, False)
    """
    if density is None or type(density) is Uniform:
        return 1 <= n and isinstance(region, Region)
    return polygon_supported(density) and 1 <= n and isinstance(region, Region)


def clip_cells(points: ArrayLike, region: Region, density: Density | None = None, *,
               sparse: bool | None = None) -> ClipCells:
    """The cell quantities of one state, by clipping (``R = 1`` of :func:`clip_into`).

    Parameters
    ----------
    points : array_like, shape (N, 2)
        The agents, strictly inside ``region``.
    region : Region
    density : Uniform or GaussianMixture, optional
        Default ``Uniform()``; an adaptive mixture by the compiled quadrature (:func:`clip_supported`).
    sparse : bool, optional
        Candidates from a grid and a sparse Jacobian (:meth:`ClipCells.block_jacobian`); default: above
        :data:`CLIP_MAX_AGENTS` agents. Both give the same cells; the choice is speed. By default the grid
        refuses a clustered or collinear swarm that would make it slow (:data:`GRID_BUDGET`); given
        explicitly, either kernel clips every state however long it takes.

    Returns
    -------
    ClipCells
        With ``R = 1`` and centroids in region coordinates.

    Raises
    ------
    ValueError
        For a non-uniform density or no agents.
    AgentError
        If an agent is not strictly inside the region, or the run's checks fail
        (:attr:`ClipCells.status`); the reference :func:`~coverage_ctrl.tessellate` then decides.

    Examples
    --------
    Two agents splitting the unit square (compare :func:`~coverage_ctrl.centroid_jacobian`):

    >>> from coverage_ctrl import Region
    >>> c = clip_cells([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> c.mass[0].round(12).tolist(), c.centroid[0, 0].round(12).tolist()
    ([0.5, 0.5], [0.25, 0.5])
    >>> c.jacobian[0, 0, 1].round(8)
    array([[ 0.25      ,  0.        ],
           [ 0.        , -0.33333333]])

    The same cells from the grid, with the Jacobian as blocks:

    >>> s = clip_cells([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1), sparse=True)
    >>> J = s.block_jacobian()
    >>> J.rows.tolist(), J.cols.tolist(), bool(np.allclose(J.to_dense(), c.jacobian[0], atol=1e-15))
    ([0, 1, 0, 1], [0, 1, 1, 0], True)
    """
    z = as_points("points", points)
    if not isinstance(region, Region):
        raise TypeError(f"region must be a Region; got {type(region).__name__} (build one with Region.from_vertices "
                        "or Region.rectangle)")
    density = Uniform() if density is None else density
    if not clip_supported(region, density, len(z)):
        raise ValueError(f"clip_cells needs N >= 1 agents and a Uniform density or an adaptive GaussianMixture; got "
                         f"{type(density).__name__} and N = {len(z)}")
    if sparse is not None and not isinstance(sparse, bool | np.bool_):
        raise ValueError(f"sparse must be None, True or False; got {sparse!r}")
    region.require_inside(z, "agents")
    out = ClipCells.empty(1, len(z), sparse=sparse)
    uniform = type(density) is Uniform
    clip_into(out, z, RegionStack.of([region]), np.array([float(density.value) if uniform else 1.0]),
              budget=sparse is None, densities=None if uniform else DensityStack.of([density]))
    if not out.ok[0]:
        where = ""
        if out.status_of(0) is ClipStatus.CLOSE:
            d, k = cKDTree(z).query(z, k=2)
            i = int(np.argmin(d[:, 1]))
            a, b = sorted((i, int(k[i, 1])))
            where = f": agents {a} and {b} are {d[i, 1]:.3g} apart ({d[i, 1] / region.diameter:.3g} D)"
        raise AgentError(f"clip_cells refused the state: {out.reason(0)}{where}")
    return out


_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_MIXTURES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_NO_MIXTURE = (np.zeros((0, 2)), np.zeros((0, 4)), np.zeros(0), np.ones(0))


def _stack_of(region: Region) -> RegionStack:
    """The region's :class:`RegionStack` of one, kept while the region lives."""
    st = _STACKS.get(region)
    if st is None:
        st = _STACKS[region] = RegionStack.of([region])
    return st


def _density_arrays(density: Density) -> tuple[int, tuple, NDArray[np.float64]]:
    """``(kind, mixture arrays, par)`` of a density the polygon kernel takes (see :func:`polygon_supported`)."""
    if type(density) is Uniform:
        return 0, _NO_MIXTURE, np.array([float(density.value), 0.0, 1.0, 0.0])
    arrays = _MIXTURES.get(density)
    if arrays is None:
        means, inv, log_norm, sigma, par = mixture_arrays(density)
        arrays = _MIXTURES[density] = ((means, inv, log_norm, sigma), par)
    return 1, arrays[0], arrays[1]


def polygon_supported(density: Density) -> bool:
    """Whether :func:`clipped_partition` takes this density: :class:`Uniform` or an adaptive
    :class:`~coverage_ctrl.GaussianMixture` (a fixed rule or any other density goes to the reference).

    Parameters
    ----------
    density : Density

    Examples
    --------
    >>> from coverage_ctrl import GaussianMixture, Uniform
    >>> g = GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0])
    >>> polygon_supported(Uniform()), polygon_supported(g), polygon_supported(GaussianMixture(g.means, g.covs,
    ...                                                                                     g.weights, degree=8))
    (True, True, False)
    """
    return type(density) is Uniform or (type(density) is GaussianMixture and density.adaptive)


class ClippedPartition(NamedTuple):
    """One state's cells from :func:`clipped_partition` (what :func:`~coverage_ctrl.tessellate` assembles).

    ``seg`` (S, 2, 2) in region coordinates, ``seg_cell`` and ``seg_label`` (S,) (the agent, or ``N +`` a wall,
    whose line the segment lies on), ``mass`` (N,), ``centroid`` (N, 2), ``second`` (N,) (about the agents), the
    neighbour pairs ``pairs`` (E, 2), ``i < j``, and ``edges`` (E, 2, 2), counter-clockwise about ``i``.

    Examples
    --------
    >>> from coverage_ctrl import Region, Uniform
    >>> cp = clipped_partition(np.array([[0.25, 0.5], [0.75, 0.5]]), Region.rectangle(0, 0, 1, 1), Uniform())
    >>> cp.pairs.tolist(), cp.edges.tolist(), cp.centroid.tolist()
    ([[0, 1]], [[[0.5, 0.0], [0.5, 1.0]]], [[0.25, 0.5], [0.75, 0.5]])
    """

    seg: NDArray[np.float64]
    seg_cell: NDArray[np.int64]
    seg_label: NDArray[np.int64]
    mass: NDArray[np.float64]
    centroid: NDArray[np.float64]
    second: NDArray[np.float64]
    pairs: NDArray[np.int64]
    edges: NDArray[np.float64]


def clipped_partition(z: NDArray[np.float64], region: Region, density: Density,
                      budget: bool = True) -> ClippedPartition | ClipStatus:
    """Every cell of one state by clipping (:func:`_polygons_kernel`), or the :class:`ClipStatus` that sends
    it to the reference partition.

    Parameters
    ----------
    z : ndarray, shape (N, 2)
        The agents (float, checked by the caller: finite and inside).
    region : Region
    density : Density
        One :func:`polygon_supported` takes.
    budget : bool, optional
        Whether the grid refuses a clustered or collinear swarm (``CROWDED``, :data:`GRID_BUDGET`; default) or
        clips it however long it takes.

    Examples
    --------
    >>> from coverage_ctrl import Region, Uniform
    >>> cp = clipped_partition(np.array([[0.25, 0.5], [0.75, 0.5]]), Region.rectangle(0, 0, 1, 1), Uniform())
    >>> cp.mass.tolist(), cp.seg_label.tolist()
    ([0.5, 0.5], [2, 1, 4, 5, 2, 3, 4, 0])
    >>> clipped_partition(np.array([[0.5, 0.5], [0.5, 0.5]]), Region.rectangle(0, 0, 1, 1), Uniform())
    <ClipStatus.CLOSE: 1>
    """
    n = len(z)
    st = _stack_of(region)
    kind, mix, par = _density_arrays(density)
    zz = np.ascontiguousarray(z, dtype=float).reshape(1, n, 2)
    size = 8 * n + 2 * st.verts.shape[1] + 8
    limits = _grid_limits(budget)
    mass, centroid, second, start = np.empty(n), np.empty((n, 2)), np.empty(n), np.empty(n + 2, np.int64)
    while True:
        seg, seg_cell, seg_label = np.empty((size, 2, 2)), np.empty(size, np.int64), np.empty(size, np.int64)
        relx, rely, pairs = np.empty(size), np.empty(size), np.empty((size // 2 + 1, 3), np.int64)
        code = _polygons_kernel(zz, st.center, st.verts, st.nverts, st.wall, st.A, st.b, st.area, st.diam, limits,
                                kind == 0, par[0], seg, seg_cell, seg_label, relx, rely, start, mass, centroid,
                                second, pairs)
        if code != _FULL:
            break
        size *= 4
    if code == _OK and kind != 0:
        code = _mixture_cells(zz, relx, rely, start, *mix, par, mass, centroid, second)
    if code != _OK:
        return ClipStatus(code)
    S, E = int(start[n]), int(start[n + 1])
    seg = seg[:S]
    return ClippedPartition(seg, seg_cell[:S], seg_label[:S], mass, centroid, second, pairs[:E, :2],
                            seg[pairs[:E, 2]])
