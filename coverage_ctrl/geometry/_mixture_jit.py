"""The adaptive Gaussian-mixture quadrature of :mod:`._mixture`, compiled (numba), one cell or one edge at a time.

The same rules, bounds and limits as :func:`~._mixture.fan_moments` and :func:`~._mixture.edge_moments` (the
density's accuracy contract, ``rtol``), written for the clip kernel (:mod:`.cellclip`), which has every cell's
polygon in its agent's frame:

* :func:`fan_cell`: a cell's mass, first and second moments about its agent, over its fan of triangles
  ``(0, p_k, p_k+1)``; each piece gets the Gauss rule the a-priori bound asks for
  (:func:`~coverage_ctrl.geometry.quadrature.gaussian_rule_points`, here :func:`_points`), or is split in 4, level by
  level, the floor a tenth of a certified lower bound of the cell's mean density;
* :func:`edge_cell`: ``int phi``, ``int phi tau`` and ``int phi tau^2`` along one edge, halving pieces.

One difference of bookkeeping: the numpy version counts its piece limit over all cells at once, this one per
cell (``MAX_PIECES`` per fan triangle of the cell plus ``EXTRA_PIECES``); where a limit is reached and the
largest rule misses its bound, the kernel returns a code and the caller hands the state to the reference,
which raises :class:`~coverage_ctrl.DensityError` with its message.

A mixture is passed as arrays (:func:`mixture_arrays`): ``means (K, 2)``, ``inv (K, 4)`` (the inverse
covariances' ``a, b, c`` of ``a x^2 + 2 b x y + c y^2``, and ``1 / sqrt(cov_yy)``), ``log_norm (K,)``
(``log w_k N_k``), ``sigma (K,)`` (square roots of the covariances' smallest eigenvalues) and
``par = (base, log base, rtol, K)``.
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np
from numpy.typing import NDArray

from ._mixture import (
    _EDGE_MAX_SPLITS,
    _EDGE_SPLIT_POINTS,
    _FAN_MAX_SPLITS,
    _FAN_SPLIT_POINTS,
    EXTRA_PIECES,
    FLOOR,
    MAX_PIECES,
    MAX_POINTS,
)
from .density import GaussianMixture
from .quadrature import _RHO_CONST, _RHO_EXPONENT, _RHO_LOG2, segment_rule, triangle_rule

__all__ = ["MIX_OK", "MIX_SPLIT_LIMIT", "FanCell", "MixtureArrays", "edge_cell", "fan_cell", "kernel_inverse",
           "mixture_arrays"]

#: What :func:`fan_cell` and :func:`edge_cell` return as their code: done, or the split limit met where the
#: largest rule misses its bound (the reference then raises DensityError).
MIX_OK, MIX_SPLIT_LIMIT = 0, 1

_JIT = dict(cache=True, nogil=True, error_model="numpy")


def _tables() -> tuple[NDArray[np.float64], ...]:
    """Triangle rules of ``n = 1 .. MAX_POINTS`` points per direction (``n^2`` nodes, padded: barycentric
    ``(MAX_POINTS + 1, MAX_POINTS^2, 3)``, weights alike) and Gauss-Legendre rules on ``[0, 1]``."""
    P = MAX_POINTS
    tb, tw = np.zeros((P + 1, P * P, 3)), np.zeros((P + 1, P * P))
    st, sw = np.zeros((P + 1, P)), np.zeros((P + 1, P))
    for n in range(1, P + 1):
        bary, w = triangle_rule(2 * n - 1)
        tb[n, :n * n], tw[n, :n * n] = bary, w
        t, w1 = segment_rule(2 * n - 1)
        st[n, :n], sw[n, :n] = t, w1
    return tb, tw, st, sw


_TRI_BARY, _TRI_W, _SEG_T, _SEG_W = _tables()
_RQ, _RL = (np.ascontiguousarray(a) for a in _RHO_EXPONENT)
_RC, _R2 = np.ascontiguousarray(_RHO_CONST), np.ascontiguousarray(_RHO_LOG2)
_TINY = float(np.finfo(float).tiny)


class MixtureArrays(tuple):
    """``(means, inv, log_norm, sigma, par)`` of one mixture, as :func:`fan_cell` reads it (a plain tuple)."""

    __slots__ = ()


def kernel_inverse(inv: NDArray[np.float64], covs: NDArray[np.float64]) -> NDArray[np.float64]:
    """The inverse covariances ``(..., 2, 2)`` as the kernel reads them, shape ``(..., 4)``: ``a, b, c`` of
    ``a x^2 + 2 b x y + c y^2`` and ``1 / sqrt(cov_yy)``, the whitener's ``r22`` (from the inverse it would cancel
    by ``cond eps``).

    Examples
    --------
    >>> kernel_inverse(np.array([[[0.25, 0.0], [0.0, 1.0]]]), np.array([[[4.0, 0.0], [0.0, 1.0]]])).tolist()
    [[0.25, 0.0, 1.0, 1.0]]
    """
    return np.ascontiguousarray(np.stack([inv[..., 0, 0], inv[..., 0, 1], inv[..., 1, 1],
                                          1.0 / np.sqrt(covs[..., 1, 1])], -1))


def mixture_arrays(density: GaussianMixture) -> MixtureArrays:
    """A :class:`~coverage_ctrl.GaussianMixture`'s parameters as the compiled quadrature reads them.

    Parameters
    ----------
    density : GaussianMixture
        In adaptive mode (``degree`` and ``refine`` None).

    Examples
    --------
    >>> g = GaussianMixture([[0.5, 0.5]], [0.01 * np.eye(2)], [1.0], base=0.1)
    >>> means, inv, log_norm, sigma, par = mixture_arrays(g)
    >>> inv.tolist(), sigma.round(6).tolist(), par.tolist()[::3]
    ([[100.0, 0.0, 100.0, 10.0]], [0.1], [0.1, 1.0])
    """
    inv = kernel_inverse(density._inv, density.covs)
    with np.errstate(divide="ignore"):
        log_base = float(np.log(density.base))
    par = np.array([float(density.base), log_base, float(density.rtol), float(len(density.means))])
    return MixtureArrays((np.ascontiguousarray(density.means, dtype=float), inv,
                          np.ascontiguousarray(density._log_norm, dtype=float),
                          np.ascontiguousarray(density._sigma, dtype=float), par))


@numba.njit(**_JIT)
def _points(tau, delta, log_tol):  # pragma: no cover - compiled
    """:func:`~coverage_ctrl.geometry.quadrature.gaussian_rule_points` of one element and component."""
    best = np.inf
    for j in range(_RQ.shape[0]):
        best = min(best, (tau * tau * _RQ[j] + delta * tau * _RL[j] + _RC[j] - log_tol) / _R2[j])
    need = 1.0 + np.ceil(best)
    if need != need:
        return 1
    return int(min(max(need, 1.0), 1e6))


@numba.njit(**_JIT)
def _mahalanobis2(inv, k, dx, dy):  # pragma: no cover - compiled
    """The squared Mahalanobis length of ``(dx, dy)`` under component ``k`` (``inv[k] = a, b, c``)."""
    return inv[k, 0] * dx * dx + 2.0 * inv[k, 1] * dx * dy + inv[k, 2] * dy * dy


@numba.njit(**_JIT)
def _need(means, inv, log_norm, sigma, par, dx0, dy0, h, log_floor):  # pragma: no cover - compiled
    """Points per direction (>= 2) an element of half-size ``h`` needs, centred at offset ``(dx0, dy0)`` from
    the origin of the means (``GaussianMixture._rule_points``)."""
    K = means.shape[0]
    lmax = par[1]
    for k in range(K):
        dx, dy = dx0 - means[k, 0], dy0 - means[k, 1]
        lk = log_norm[k] - 0.5 * _mahalanobis2(inv, k, dx, dy)
        lmax = max(lmax, lk)
    if lmax == -np.inf:
        log_phi = -np.inf
    else:
        s = np.exp(par[1] - lmax)
        for k in range(K):
            dx, dy = dx0 - means[k, 0], dy0 - means[k, 1]
            s += np.exp(log_norm[k] - 0.5 * _mahalanobis2(inv, k, dx, dy) - lmax)
        log_phi = lmax + np.log(s)
    log_ref = max(log_phi, log_floor)
    log_rt = np.log(par[2] / par[3])  # par[3]: the mixture's own number of components (K may be padding)
    need = 2
    for k in range(K):
        dx, dy = dx0 - means[k, 0], dy0 - means[k, 1]
        d2 = _mahalanobis2(inv, k, dx, dy)
        lk = log_norm[k] - 0.5 * d2
        if lk == -np.inf:
            continue  # the component underflows here: it asks for nothing
        need = max(need, _points(h / sigma[k], np.sqrt(d2), log_rt - (lk - log_ref)))
    return need


@numba.njit(**_JIT)
def _bound(means, inv, log_norm, sigma, par, dx0, dy0, radius, lower):  # pragma: no cover - compiled
    """A certified lower (or upper) bound of ``phi`` within ``radius`` of the offset ``(dx0, dy0)``."""
    out = par[0]
    for k in range(means.shape[0]):
        dx, dy = dx0 - means[k, 0], dy0 - means[k, 1]
        delta = np.sqrt(_mahalanobis2(inv, k, dx, dy))
        far = delta + radius / sigma[k] if lower else max(delta - radius / sigma[k], 0.0)
        out += np.exp(log_norm[k] - 0.5 * far * far)
    return out


@numba.njit(**_JIT)
def _value(means, inv, log_norm, par, ox, oy, x, y):  # pragma: no cover - compiled
    """``phi`` at ``(ox, oy) + (x, y)``, each offset from a mean taken as ``(o - mean) + x``."""
    out = par[0]
    for k in range(means.shape[0]):
        dx, dy = (ox - means[k, 0]) + x, (oy - means[k, 1]) + y
        out += np.exp(log_norm[k] - 0.5 * _mahalanobis2(inv, k, dx, dy))
    return out


@numba.njit(**_JIT)
def _plus(total, comp, x):  # pragma: no cover - compiled
    """Neumaier's compensated ``total + x``: the new total and its running compensation."""
    t = total + x
    if abs(total) >= abs(x):
        comp += (total - t) + x
    else:
        comp += (x - t) + total
    return t, comp


#: What :func:`fan_cell` returns (a named tuple, which numba compiles as a plain struct): the cell's mass, first
#: moment about its agent (``sx, sy``), second moment about it, and a code (:data:`MIX_OK`, :data:`MIX_SPLIT_LIMIT`).
FanCell = namedtuple("FanCell", ["mass", "sx", "sy", "s2", "code"])


@numba.njit(**_JIT)
def _mass_bound(tri, area, n, means, inv, log_norm, sigma, par, ox, oy, lower):  # pragma: no cover - compiled
    """A certified lower (``lower``) or upper bound of the mass on the first ``n`` pieces."""
    out = 0.0
    for t in range(n):
        cx = (tri[t, 0] + tri[t, 2] + tri[t, 4]) / 3.0
        cy = (tri[t, 1] + tri[t, 3] + tri[t, 5]) / 3.0
        rad2 = 0.0
        for v in range(3):
            rad2 = max(rad2, (tri[t, 2 * v] - cx) ** 2 + (tri[t, 2 * v + 1] - cy) ** 2)
        out += abs(area[t]) * _bound(means, inv, log_norm, sigma, par, ox + cx, oy + cy, np.sqrt(rad2), lower)
    return out


@numba.njit(**_JIT)
def _split4(tri, area, kept):  # pragma: no cover - compiled
    """Each of the first ``kept`` pieces into its 4 midpoint triangles, in place (rows ``4 t .. 4 t + 3``)."""
    for t in range(kept - 1, -1, -1):  # from the last: a piece's children never overwrite a piece not yet split
        ax, ay, bx, by, cx, cy = tri[t, 0], tri[t, 1], tri[t, 2], tri[t, 3], tri[t, 4], tri[t, 5]
        abx, aby, bcx, bcy = (ax + bx) / 2, (ay + by) / 2, (bx + cx) / 2, (by + cy) / 2
        cax, cay = (cx + ax) / 2, (cy + ay) / 2
        a4 = area[t] / 4
        for s, (x0, y0, x1, y1, x2, y2) in enumerate(((ax, ay, abx, aby, cax, cay), (abx, aby, bx, by, bcx, bcy),
                                                     (cax, cay, bcx, bcy, cx, cy), (bcx, bcy, cax, cay, abx, aby))):
            o = 4 * t + s
            tri[o, 0], tri[o, 1], tri[o, 2], tri[o, 3], tri[o, 4], tri[o, 5] = x0, y0, x1, y1, x2, y2
            area[o] = a4


@numba.njit(**_JIT)
def fan_cell(px, py, nv, ox, oy, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """Mass, first moment (two sums) and second moment about the agent of the polygon ``px, py`` (``nv``
    vertices, counter-clockwise, relative to the agent at ``(ox, oy)``) under the mixture, and a code
    (:data:`MIX_OK` or :data:`MIX_SPLIT_LIMIT`)."""
    cap = max(64, 4 * nv)
    tri = np.empty((cap, 6))
    area = np.empty(cap)
    cell_area = 0.0
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        tri[k, 0] = tri[k, 1] = 0.0
        tri[k, 2], tri[k, 3], tri[k, 4], tri[k, 5] = px[k], py[k], px[k1], py[k1]
        area[k] = 0.5 * (px[k] * py[k1] - py[k] * px[k1])
        cell_area += area[k]
    n = nv
    need = np.empty(cap, np.int64)
    m = sx = sy = s2 = cm = csx = csy = cs2 = 0.0
    for level in range(_FAN_MAX_SPLITS + 1):
        if need.shape[0] < n:
            need = np.empty(tri.shape[0], np.int64)
        known = m + cm + _mass_bound(tri, area, n, means, inv, log_norm, sigma, par, ox, oy, True)
        floor = np.log(FLOOR * known / cell_area) if known > 0 else -np.inf
        n_split = 0
        for t in range(n):
            h2 = 0.0
            for v in range(3):
                w = (v + 1) % 3
                h2 = max(h2, (tri[t, 2 * v] - tri[t, 2 * w]) ** 2 + (tri[t, 2 * v + 1] - tri[t, 2 * w + 1]) ** 2)
            cx = (tri[t, 0] + tri[t, 2] + tri[t, 4]) / 3.0
            cy = (tri[t, 1] + tri[t, 3] + tri[t, 5]) / 3.0
            need[t] = _need(means, inv, log_norm, sigma, par, ox + cx, oy + cy, 0.5 * np.sqrt(h2), floor)
            n_split += need[t] > _FAN_SPLIT_POINTS
        limit = level == _FAN_MAX_SPLITS or 4 * n_split > MAX_PIECES * nv + EXTRA_PIECES
        if limit and need[:n].max() > MAX_POINTS:  # unless the cell's mass is below the smallest normal float
            if m + cm + _mass_bound(tri, area, n, means, inv, log_norm, sigma, par, ox, oy, False) >= _TINY:
                return FanCell(0.0, 0.0, 0.0, 0.0, MIX_SPLIT_LIMIT)
        kept = 0
        for t in range(n):
            if need[t] <= _FAN_SPLIT_POINTS or limit:
                p = min(need[t], MAX_POINTS)
                pm = psx = psy = ps2 = 0.0
                for j in range(p * p):
                    b0, b1, b2 = _TRI_BARY[p, j, 0], _TRI_BARY[p, j, 1], _TRI_BARY[p, j, 2]
                    x = b0 * tri[t, 0] + b1 * tri[t, 2] + b2 * tri[t, 4]
                    y = b0 * tri[t, 1] + b1 * tri[t, 3] + b2 * tri[t, 5]
                    wphi = _TRI_W[p, j] * _value(means, inv, log_norm, par, ox, oy, x, y)
                    pm += wphi
                    psx += wphi * x
                    psy += wphi * y
                    ps2 += wphi * (x * x + y * y)
                # the pieces' sums compensated (Neumaier): a cell of 1e5 pieces summed plainly lost 1.5e-14
                m, cm = _plus(m, cm, area[t] * pm)
                sx, csx = _plus(sx, csx, area[t] * psx)
                sy, csy = _plus(sy, csy, area[t] * psy)
                s2, cs2 = _plus(s2, cs2, area[t] * ps2)
            else:  # kept for splitting, compacted to the front
                for c in range(6):
                    tri[kept, c] = tri[t, c]
                area[kept] = area[t]
                kept += 1
        if kept == 0:
            break
        if 4 * kept > tri.shape[0]:
            grown, grown_area = np.empty((8 * kept, 6)), np.empty(8 * kept)
            grown[:kept], grown_area[:kept] = tri[:kept], area[:kept]
            tri, area = grown, grown_area
        _split4(tri, area, kept)
        n = 4 * kept
    return FanCell(m + cm, sx + csx, sy + csy, s2 + cs2, MIX_OK)


@numba.njit(**_JIT)
def edge_cell(x0, y0, x1, y1, ox, oy, log_floor, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """``int phi``, ``int phi tau``, ``int phi tau^2`` along ``mid + tau chord`` (``tau`` in ``[-1/2, 1/2]``,
    the edge ``(x0, y0) -> (x1, y1)`` relative to the agent at ``(ox, oy)``), each piece's error bounded
    relative to its length times ``max(phi, exp(log_floor))``; and a code."""
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    chx, chy = x1 - x0, y1 - y0
    length = np.sqrt(chx * chx + chy * chy)
    cap = 16
    lo, hi = np.empty(cap), np.empty(cap)
    lo[0], hi[0] = -0.5, 0.5
    n = 1
    m0 = c1 = c2 = 0.0
    for level in range(_EDGE_MAX_SPLITS + 1):
        need = np.empty(n, np.int64)
        n_split = 0
        for t in range(n):
            c = 0.5 * (lo[t] + hi[t])
            need[t] = _need(means, inv, log_norm, sigma, par, ox + (mx + c * chx), oy + (my + c * chy),
                            0.5 * (hi[t] - lo[t]) * length, log_floor)
            n_split += need[t] > _EDGE_SPLIT_POINTS
        limit = level == _EDGE_MAX_SPLITS or 2 * n_split > MAX_PIECES + EXTRA_PIECES
        kept = 0
        for t in range(n):
            if limit and need[t] > MAX_POINTS:
                return 0.0, 0.0, 0.0, MIX_SPLIT_LIMIT
            if need[t] <= _EDGE_SPLIT_POINTS or limit:
                p = min(need[t], MAX_POINTS)
                span = hi[t] - lo[t]
                for j in range(p):
                    tau = lo[t] + span * _SEG_T[p, j]
                    wl = span * length * _SEG_W[p, j] * _value(means, inv, log_norm, par, ox + mx, oy + my,
                                                               tau * chx, tau * chy)
                    m0 += wl
                    c1 += wl * tau
                    c2 += wl * tau * tau
            else:
                lo[kept], hi[kept] = lo[t], hi[t]
                kept += 1
        if kept == 0:
            break
        if 2 * kept > lo.shape[0]:
            glo, ghi = np.empty(4 * kept), np.empty(4 * kept)
            glo[:kept], ghi[:kept] = lo[:kept], hi[:kept]
            lo, hi = glo, ghi
        for t in range(kept - 1, -1, -1):
            c = 0.5 * (lo[t] + hi[t])
            lo[2 * t], hi[2 * t], lo[2 * t + 1], hi[2 * t + 1] = lo[t], c, c, hi[t]
        n = 2 * kept
    return m0, c1, c2, MIX_OK
