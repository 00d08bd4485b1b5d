"""Voronoi cells of small swarms by half-plane clipping, compiled and batched over runs.

The reference partition (:func:`~coverage_ctrl.tessellate`) pays a fixed cost of numpy
calls per tessellation, which dominates at the swarm sizes where verification spends its
time (N of a few to a few dozen). This module computes the same cell quantities a
closed-loop step needs (masses, centroids, costs, the dense centroid Jacobian, the BLF
terms and their gradient ``g``) in one compiled kernel (numba), for many independent
runs at once:

* each cell starts as the region's polygon, in a frame centred on its agent (so far
  offsets lose nothing), and is clipped by the bisectors with the other agents in order
  of distance, stopping once the next bisector is beyond the cell's farthest vertex;
* every edge remembers the half-plane that made it (an agent or a wall), which gives the
  centroid Jacobian's edge integrals exactly (uniform density: closed forms);
* each run is checked where it is cheap: every cell has positive mass, the masses sum to
  the region's mass to ``MASS_RTOL``, and no two agents are closer than
  ``SEPARATION_RTOL`` of the diameter. A run that fails is flagged, never returned.

Only uniform densities are supported; :func:`clip_supported` says when a problem is.
The reference path stays the oracle: a differential property test runs both on the same
states (near-degenerate ones included).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_points
from .density import Density, Uniform
from .errors import AgentError
from .region import Region

__all__ = ["CLIP_MAX_AGENTS", "MASS_RTOL", "OUTSIDE", "SEPARATION_RTOL", "ClipCells", "RegionStack", "clip_cells",
           "clip_into", "clip_supported"]

#: Above this many agents the reference :func:`~coverage_ctrl.tessellate` is faster
#: (measured by ``benchmarks/run.py``: clipping is O(N) per cell with pruning, but its
#: constant grows with the number of neighbours examined).
CLIP_MAX_AGENTS = 64

#: A run whose cell masses do not sum to the region's mass to this relative tolerance is flagged.
MASS_RTOL = 1e-10

#: A run with two agents closer than this fraction of the region's diameter is flagged (the
#: reference path, with its exact predicates, handles such states or refuses them).
SEPARATION_RTOL = 1e-9

# kernel status codes per run
_OK, _CLOSE, _OVERFLOW, _EMPTY, _MASS, _OUTSIDE = 0, 1, 2, 3, 4, 5
#: The status of a run with an agent on or outside the boundary.
OUTSIDE = _OUTSIDE
_REASONS = {_CLOSE: "two agents closer than SEPARATION_RTOL of the diameter",
            _OVERFLOW: "a clipped cell exceeded its vertex capacity", _EMPTY: "a cell of zero area",
            _MASS: "cell masses do not sum to the region's mass",
            _OUTSIDE: "an agent is not strictly inside the region"}


_JIT = dict(cache=True, nogil=True, error_model="numpy")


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
def _clip_run(z, center, verts, nverts, wall, r, X, Y, L, count, qx, qy, qlab, order, dist2):  # pragma: no cover
    """Every cell of run ``r`` in its agent's frame, into rows ``X[i], Y[i]`` (edge labels ``L[i]``, ``count[i]``
    vertices): the region clipped by the nearer bisectors ``<x - a/2, a> <= 0`` (``a`` the other agent); an
    edge's label is the line it lies on (agent ``j``, or ``N +`` a wall). False on overflow. (Whole runs per
    call: a call per cell or per clip costs more than the clipping.) Agents' offsets from each other are
    taken from their own coordinates (found: taken from coordinates relative to the region's centre, each
    rounded, two agents 1.6e-9 apart had a bisector tilted enough to move a centroid by 1e-8)."""
    N, cap = z.shape[1], qx.shape[0]
    for i in range(N):
        nv = nverts[r]
        rmax2 = 0.0
        xl, yl = z[r, i, 0] - center[r, 0], z[r, i, 1] - center[r, 1]
        for k in range(nv):
            X[i, k] = verts[r, k, 0] - xl
            Y[i, k] = verts[r, k, 1] - yl
            L[i, k] = N + wall[r, k]
            rmax2 = max(rmax2, X[i, k] * X[i, k] + Y[i, k] * Y[i, k])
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
                break  # this bisector and every later one leave the cell whole
            j = order[o]
            ax, ay = z[r, j, 0] - z[r, i, 0], z[r, j, 1] - z[r, i, 1]
            hx, hy = 0.5 * ax, 0.5 * ay
            m = 0
            new_r2 = 0.0
            s1 = (X[i, 0] - hx) * ax + (Y[i, 0] - hy) * ay  # > 0: beyond the bisector
            for k in range(nv):
                k1 = k + 1 if k + 1 < nv else 0
                s0 = s1
                s1 = (X[i, k1] - hx) * ax + (Y[i, k1] - hy) * ay
                if m + 2 > cap:
                    return False
                if s0 <= 0:
                    qx[m], qy[m], qlab[m] = X[i, k], Y[i, k], L[i, k]
                    new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                    m += 1
                if (s0 <= 0) != (s1 <= 0):
                    t = s0 / (s0 - s1)
                    qx[m] = X[i, k] + t * (X[i, k1] - X[i, k])
                    qy[m] = Y[i, k] + t * (Y[i, k1] - Y[i, k])
                    qlab[m] = j if s0 <= 0 else L[i, k]  # leaving: the new edge runs along the bisector
                    new_r2 = max(new_r2, qx[m] * qx[m] + qy[m] * qy[m])
                    m += 1
            nv, rmax2 = m, new_r2
            for k in range(nv):  # the clipped polygon becomes the current one
                X[i, k], Y[i, k], L[i, k] = qx[k], qy[k], qlab[k]
        count[i] = nv
    return True


@numba.njit(**_JIT)
def _moments_run(z, r, X, Y, L, count, phi, mass, cent, cost, jac, H):  # pragma: no cover - compiled
    """Masses, centroids, costs (shoelace, about each agent) and the centroid Jacobian of run ``r``'s cells:
    ``dC_i/dz_o`` from each shared edge, ``K_i(x) = int phi (q - C_i)(x - q)^T ds`` (uniform ``phi``:
    ``int (q - mid) = 0``, ``int (q - mid)(q - mid)^T = L chord chord^T / 12``). The total mass, or -1
    for a cell of no area."""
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
        mass[r, i], cost[r, i] = mi, phi * s2 / 12.0
        cent[r, i, 0], cent[r, i, 1] = cx, cy  # C_i - z_i: the caller adds z_i
        total += mi
        H[r] += cost[r, i]
        for o in range(N):
            jac[r, i, o, 0, 0] = jac[r, i, o, 0, 1] = jac[r, i, o, 1, 0] = jac[r, i, o, 1, 1] = 0.0
        for k in range(nv):
            o = L[i, k]
            k1 = k + 1 if k + 1 < nv else 0
            chx, chy = X[i, k1] - X[i, k], Y[i, k1] - Y[i, k]
            length = np.sqrt(chx * chx + chy * chy)
            if o >= N or length == 0.0:
                continue
            mx, my = 0.5 * (X[i, k] + X[i, k1]), 0.5 * (Y[i, k] + Y[i, k1])
            dx, dy = z[r, o, 0] - z[r, i, 0], z[r, o, 1] - z[r, i, 1]
            m0 = phi * length / (mi * np.sqrt(dx * dx + dy * dy))
            arx, ary = m0 * (mx - cx), m0 * (my - cy)
            bx, by = m0 / 12.0 * chx, m0 / 12.0 * chy
            o00, o01 = arx * (dx - mx) - bx * chx, arx * (dy - my) - bx * chy
            o10, o11 = ary * (dx - mx) - by * chx, ary * (dy - my) - by * chy
            jac[r, i, o, 0, 0], jac[r, i, o, 0, 1], jac[r, i, o, 1, 0], jac[r, i, o, 1, 1] = o00, o01, o10, o11
            jac[r, i, i, 0, 0] += arx * dx - o00
            jac[r, i, i, 0, 1] += arx * dy - o01
            jac[r, i, i, 1, 0] += ary * dx - o10
            jac[r, i, i, 1, 1] += ary * dy - o11
    return total


@numba.njit(**_JIT)
def _gradient(cent, jac, beta, gbx, gby, r, vk, g):  # pragma: no cover - compiled
    """The BLF terms and ``g_k = sum_i dV_i/dz_k`` of run ``r`` (module blf, corrected variant), with
    ``e_k = z_k - C_k = -cent[r, k]`` (the centroid's offset from its agent, as the cell gave it)."""
    N = cent.shape[1]
    for k in range(N):
        ex, ey = -cent[r, k, 0], -cent[r, k, 1]
        e2 = ex * ex + ey * ey
        vk[r, k] = 0.5 * e2 * beta[k]
        # self: beta_k (I - J_kk)^T e_k + |e_k|^2 gbar_k / 2
        m00 = 1.0 - jac[r, k, k, 0, 0]
        m01 = -jac[r, k, k, 0, 1]
        m10 = -jac[r, k, k, 1, 0]
        m11 = 1.0 - jac[r, k, k, 1, 1]
        tx = beta[k] * (m00 * ex + m10 * ey) + 0.5 * e2 * gbx[k]
        ty = beta[k] * (m01 * ex + m11 * ey) + 0.5 * e2 * gby[k]
        for i in range(N):
            if i == k:
                continue
            fx, fy = -cent[r, i, 0], -cent[r, i, 1]
            tx -= beta[i] * (jac[r, i, k, 0, 0] * fx + jac[r, i, k, 1, 0] * fy)
            ty -= beta[i] * (jac[r, i, k, 0, 1] * fx + jac[r, i, k, 1, 1] * fy)
        g[r, k, 0] = tx
        g[r, k, 1] = ty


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
        else:
            total = _moments_run(z, r, X, Y, L, count, phi[r], mass, cent, cost, jac, H)
            if total < 0:
                status[r] = _EMPTY
            elif not abs(total - phi[r] * area[r]) <= MASS_RTOL * phi[r] * area[r]:
                status[r] = _MASS
            else:
                status[r] = _OK
                _gradient(cent, jac, beta, gbx, gby, r, vk, g)
        flagged += status[r] != _OK
    return flagged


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
        ``jacobian[r, i, k] = dC_i/dz_k``.
    status : ndarray of int, shape (R,)
        0 for a run whose checks passed; otherwise its quantities are not filled.

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> c = clip_cells([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> c.ok.tolist(), c.H.round(6).tolist(), c.reason(0)
    ([True], [0.104167], '')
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

    @classmethod
    def empty(cls, R: int, N: int) -> ClipCells:
        """Unfilled outputs for ``R`` runs of ``N`` agents (:func:`clip_into` fills them)."""
        return cls(mass=np.empty((R, N)), centroid=np.empty((R, N, 2)), cost=np.empty((R, N)),
                   jacobian=np.empty((R, N, N, 2, 2)), V_k=np.empty((R, N)), g=np.empty((R, N, 2)),
                   min_slack=np.empty(R), H=np.empty(R), status=np.empty(R, dtype=np.int64))

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Per run: whether its checks passed."""
        return self.status == _OK

    def reason(self, r: int) -> str:
        """Why run ``r`` was flagged (``""`` if it was not)."""
        return _REASONS.get(int(self.status[r]), "")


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
        cache: dict[int, tuple] = {}
        for r, reg in enumerate(regions):
            if id(reg) not in cache:
                local = reg.vertices - reg.center
                nxt = np.roll(local, -1, axis=0)
                mid = 0.5 * (local + nxt)
                on = np.abs(reg._b_local[None, :] - mid @ reg.A.T)  # (V, m): the wall each edge lies on
                cache[id(reg)] = (local, np.argmin(on, axis=1))
            local, w = cache[id(reg)]
            verts[r, :len(local)] = local
            wall[r, :len(local)] = w
            A[r, :reg.A.shape[0]] = reg.A
            b[r, :reg.A.shape[0]] = reg._b_local
        return cls(center=np.array([reg.center for reg in regions]), verts=verts,
                   nverts=np.array([len(reg.vertices) for reg in regions], dtype=np.int64), wall=wall, A=A, b=b,
                   area=np.array([reg.area for reg in regions]), diam=np.array([reg.diameter for reg in regions]))


def clip_into(out: ClipCells, z: NDArray[np.float64], regions: RegionStack, phi: NDArray[np.float64]) -> int:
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
    flagged = _clip_kernel(z, regions.center, regions.verts, regions.nverts, regions.wall, regions.A, regions.b, phi,
                           regions.area, regions.diam, out.mass, out.centroid, out.cost, out.jacobian, out.V_k, out.g,
                           out.min_slack, out.H, out.status)
    np.add(out.centroid, z, out=out.centroid)  # the kernel gives each centroid's offset from its agent
    return flagged


def clip_supported(region: Region, density: Density | None, n: int) -> bool:
    """Whether :func:`clip_cells` handles this problem: a uniform density and ``n <= CLIP_MAX_AGENTS``.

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
    >>> clip_supported(sq, Uniform(2.0), 10), clip_supported(sq, None, CLIP_MAX_AGENTS + 1)
    (True, False)
    >>> clip_supported(sq, GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0]), 10)
    False
    """
    return (density is None or type(density) is Uniform) and 1 <= n <= CLIP_MAX_AGENTS and isinstance(region, Region)


def clip_cells(points: ArrayLike, region: Region, density: Density | None = None) -> ClipCells:
    """The cell quantities of one state, by clipping (``R = 1`` of :func:`clip_into`).

    Parameters
    ----------
    points : array_like, shape (N, 2)
        The agents, strictly inside ``region``.
    region : Region
    density : Uniform, optional
        Default ``Uniform()``.

    Returns
    -------
    ClipCells
        With ``R = 1`` and centroids in region coordinates.

    Raises
    ------
    ValueError
        For a non-uniform density or more than :data:`CLIP_MAX_AGENTS` agents.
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
    """
    z = as_points("points", points)
    density = Uniform() if density is None else density
    if not clip_supported(region, density, len(z)):
        raise ValueError(f"clip_cells needs a Uniform density and 1 <= N <= {CLIP_MAX_AGENTS} agents; got "
                         f"{type(density).__name__} and N = {len(z)}")
    region.require_inside(z, "agents")
    out = ClipCells.empty(1, len(z))
    clip_into(out, z, RegionStack.of([region]), np.array([float(density.value)]))
    if not out.ok[0]:
        raise AgentError(f"clip_cells refused the state: {out.reason(0)}")
    return out
