"""A Gaussian mixture's moments over a polygon and along a segment by exact reduction to edge integrals
(compiled, numba), with a rounding estimate that hands a cell or edge to the adaptive rule of :mod:`._mixture_jit`
where it cannot promise the density's accuracy contract (``rtol``).

Each component is whitened: with ``Sigma^-1 = R^T R`` (``R`` upper triangular), ``u = R (q - mean)`` makes it the
standard normal ``phi2(u) = exp(-|u|^2 / 2) / (2 pi)`` times its weight. For a polygon (counter-clockwise) and an
edge ``A -> B`` of its image, ``h`` the signed distance of the edge's line from the mean, ``t`` the coordinate
along it (``u = h n + t e``, ``r^2 = |u|^2 = h^2 + t^2``), ``n`` its outward normal and ``e`` its direction:

* **mass and second moments**, as signed wedges ``(0, A, B)`` from the mean, in polar coordinates: a wedge holds
  ``int F0(R) dtheta`` and ``int u_hat u_hat^T F2(R) dtheta`` over ``2 pi``, ``R(theta)`` the distance to the edge,
  ``F0(R) = 1 - e^(-R^2/2)``, ``F2(R) = int_0^R x^3 e^(-x^2/2) dx = 2 - (R^2 + 2) e^(-R^2/2)``, and
  ``dtheta = h dt / r^2``. The integrands ``h F0 / r^2`` and ``h u u^T F2 / r^4`` are entire in ``t`` (no peak
  where an edge passes the mean; their Taylor series for ``r < 1``). Beyond ``r^2 = 90``, ``F0 = 1`` and ``F2 = 2``
  to 3e-18 and the rest of the edge is an angle and ``int 2 u_hat u_hat^T dtheta``, in closed form. A cell at least
  2 standard deviations from the mean (winding number 0) takes the tails instead, ``-int_R^inf``, whose terms do
  not cancel as the complements would, scaled by ``exp(r_min^2 / 2)`` against underflow. The integrals along ``t``
  are 10-point Gauss-Legendre rules on pieces of at most 1.5, ``4.4 / |t|`` and (tails) ``r / 2``, marched outward
  from the foot of the edge (a shorter last piece on as few points as its width allows, by the same bound); they
  meet 30-digit integrals to 2e-15 (tails: 2e-14, the rounding of ``exp``'s argument). On a piece of ``4.4 / |t|``
  the exponential's rate times the half-width is 2.2, where the rule's error bound for ``exp(c x)`` (:func:`_bound`)
  is 1e-16. Fixed lower-order rules on shorter pieces, not chosen by this bound, were tried and put cells 157
  rtol off.
* **first moment**, by the divergence theorem (``grad phi2 = -u phi2``): ``int u phi2 = -oint phi2 n ds``, along
  an edge ``exp(-h^2 / 2) int exp(-t^2 / 2) dt``: error functions (erfc on one side of 0), or a 10-point rule on a
  short interval (``|b - a| max(|a|, |b|, 1) <= 2``), where a difference of erfc would cancel; in the tails form,
  the same nodes as the wedge's (its integrand is the exponential they evaluate).
* **an edge of the Jacobian**: ``int phi``, ``int phi tau``, ``int phi tau^2`` along ``mid + tau chord``:
  exponentials and error functions of the whitened arc length, in closed form.

The moments about the agent follow by ``q - z = (mean - z) + R^-1 u``. Each result carries an estimate of its
rounding: ``8 + s`` ulps (``s`` the largest ``|u|^2`` its exponentials see) of the magnitudes of the terms it sums,
carried through the change of origin (which cancels by about ``(|mean - z| / D)^2`` in the second moment). Where
the estimate exceeds a quarter of what the contract allows (``rtol M``, ``rtol M D`` and ``rtol M D^2`` for a cell
of mass ``M`` and agent-to-vertex reach ``D``; for an edge, ``rtol`` times the larger of its integral and its
length times the floor), or a component not negligible on the cell lies beyond 35 standard deviations (where
erfc underflows), the code is :data:`CLOSED_FALLBACK` and :func:`mixture_cell` / :func:`mixture_edge` use the
adaptive rule. A component whose upper bound on the cell is below ``1e-3 rtol / K`` of a lower bound of the cell's
mass (the base's share plus each component's least value, times the area; on an edge, its floor) is left out.

A component with a small share of the cell (its upper bound over that lower bound, times the change of origin's
amplification ``1 + (|mean - z| + |Sigma^1/2|)^2 / D^2``) needs fewer digits: its pieces are up to 3 times longer
(:data:`_SPREAD`), their declared relative error (:data:`_SPREAD_ERR`, 10 times the rule's bound: 1e-11 to 3e-4)
is added to the estimate, and where that error alone exceeds ``0.025 rtol / K`` of the lower bound (through the
change of origin) the component is integrated again on the full pieces.

What the estimate is not: a proof. The full pieces' own error is kept below the rounding by the rules above, and
the longer pieces' within their declared error (both checked against 30-digit integrals in
``tests/test_gauss_closed.py``); the estimate bounds rounding as a model, which the tests compare with exact
rectangles and segments and with the adaptive rule at ``rtol = 1e-15``. The cost: about 5 to 40 rule points per
edge and component, against thousands for the adaptive rule on a cell that a Gaussian crosses."""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from ._mixture_jit import MIX_OK, FanCell, edge_cell, fan_cell
from ._polygon_jit import shoelace

__all__ = ["CLOSED_FALLBACK", "CLOSED_OK", "Whitened", "closed_cell", "closed_edge", "mixture_cell", "mixture_edge"]

#: What :func:`closed_cell` and :func:`closed_edge` return as their code: the result holds, or use the adaptive rule.
CLOSED_OK, CLOSED_FALLBACK = MIX_OK, 2

_JIT = dict(cache=True, nogil=True, error_model="numpy")


def _bound(n: int, c: float) -> float:
    """The ``n``-point Gauss-Legendre rule's error bound for ``exp(c x)`` on ``[-1, 1]``:
    ``2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3) c^(2n) e^c``."""
    return 2.0 ** (2 * n + 1) * math.factorial(n) ** 4 / ((2 * n + 1) * math.factorial(2 * n) ** 3) \
        * c ** (2 * n) * math.exp(c)


def _reach(n: int, level: float) -> float:
    """The largest ``c`` with ``_bound(n, c) <= level`` (bisection)."""
    lo, hi = 0.0, 10.0
    for _ in range(80):
        lo, hi = ((lo + hi) / 2, hi) if _bound(n, (lo + hi) / 2) <= level else (lo, (lo + hi) / 2)
    return lo


def _rules(orders: range, tol: float = 1e-17) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Gauss-Legendre rules of ``orders`` (nodes and weights, rows padded with zeros) and, for each but the
    last, the largest fraction of a full piece it takes: where its :func:`_bound` stays below ``tol`` (1e-17) at
    ``c`` that fraction of the full piece's (where the last order's bound is 1e-16). A piece's ``c`` scales with
    its width."""
    nodes, weights = np.zeros((len(orders), orders[-1])), np.zeros((len(orders), orders[-1]))
    for row, n in enumerate(orders):
        nodes[row, :n], weights[row, :n] = np.polynomial.legendre.leggauss(n)
    full = _reach(orders[-1], 1e-16)
    return nodes, weights, np.array([_reach(n, tol) / full for n in orders[:-1]])


#: Gauss-Legendre rules of 5 to 10 points; a piece shorter than a full one takes the fewest points its width allows.
_ORDERS = range(5, 11)
_RULE_T, _RULE_W, _RULE_FRACTION = _rules(_ORDERS)
_FIRST_ORDER = _ORDERS[0]
_GL_T, _GL_W = _RULE_T[-1].copy(), _RULE_W[-1].copy()  # the 10-point rule (:func:`_gauss`'s short intervals)
#: How much longer than the full pieces a component's pieces may be where it carries a small share of the cell's
#: mass, and each spread's relative error: 10 times the 10-point rule's :func:`_bound` at the full piece's ``c``
#: times the spread (1.5: 1e-11, 2: 1e-8, 2.5: 3e-6, 3: 3e-4; checked against 30-digit integrals).
_SPREAD = np.array([1.0, 1.5, 2.0, 2.5, 3.0])
_SPREAD_ERR = np.array([0.0] + [10.0 * _bound(10, f * _reach(10, 1e-16)) for f in _SPREAD[1:]])
#: Taylor coefficients of ``F0 / s`` and ``F2 / s^2`` in ``s`` (``(-1/2)^n / (n! (2n + 2))``, ``... (2n + 4))``):
#: 17 terms reach 1e-19 for ``s < 1``.
_SERIES = np.array([[(-0.5) ** n / (math.factorial(n) * (2 * n + d)) for n in range(17)] for d in (2, 4)])
_EPS = float(np.finfo(float).eps)
_TWO_PI = 2.0 * math.pi
_SQRT_HALF_PI = math.sqrt(0.5 * math.pi)
_R2_CUT = 90.0  # beyond r^2 = 90, (r^2 + 2) exp(-r^2 / 2) < 3e-18: the complements' integrands are exact
_DIRECT_CUT = 74.0  # the direct integrands past (r^2 + 2) exp(-(r^2 - r_min^2) / 2) / r^2 (< 1e-16): negligible
_DIRECT_FROM = 2.0  # a cell this many standard deviations from the mean takes the direct form
_FAR = 35.0  # beyond this, erfc(r / sqrt 2) underflows: not negligible there means the adaptive rule
_PIECE, _STEP, _POLE = 1.5, 4.4, 0.5


@numba.njit(**_JIT)
def _node(direct, h, ux, uy, s, shift, w, acc):  # pragma: no cover - compiled
    """Add ``w h / s`` times the wedge integrands at ``u = (ux, uy)`` (``s = |u|^2``) into ``acc``: ``F0`` and
    ``u u^T F2 / s`` (``F0 = 1 - e^(-s/2)``, ``F2 = int_0^r x^3 e^(-x^2/2) dx = 2 - (s + 2) e^(-s/2)``; direct:
    minus their complements to infinity, times ``e^(shift / 2)``, and ``w e^(-(s - shift) / 2)``, the first
    moment's edge integrand, into ``acc[4]``)."""
    if direct:
        e = math.exp(-0.5 * (s - shift))
        g0 = -e / s
        g2 = -(s + 2.0) * e / (s * s)
        acc[4] += w * e
    elif s < 1.0:  # the series of F0 / s and F2 / s^2 (the closed forms cancel near the mean)
        g0 = g2 = 0.0
        for n in range(_SERIES.shape[1] - 1, -1, -1):
            g0 = g0 * s + _SERIES[0, n]
            g2 = g2 * s + _SERIES[1, n]
    else:
        e = math.exp(-0.5 * s)
        g0 = (1.0 - e) / s
        g2 = (2.0 - (s + 2.0) * e) / (s * s)
    wh = w * h
    acc[0] += wh * g0
    acc[1] += wh * g2 * ux * ux
    acc[2] += wh * g2 * ux * uy
    acc[3] += wh * g2 * uy * uy


@numba.njit(**_JIT)
def _march(direct, h, nx, ny, ex, ey, a, b, shift, scale, spread, acc):  # pragma: no cover - compiled
    """``scale int_a^b`` of the wedge integrands along ``u = h n + t e`` into ``acc``, from ``a`` to ``b`` with
    ``|t|`` growing (``a`` the end nearer 0), in pieces of at most ``spread`` times ``_PIECE``, ``_STEP / |t|`` and
    (direct) ``_POLE r``, 10 Gauss-Legendre points each (the last piece, fewer where its width allows)."""
    h2 = h * h
    sign = 1.0 if b >= a else -1.0
    t = a
    while (b - t) * sign > 0.0:
        at = abs(t)
        dt = _PIECE if at == 0.0 else min(_PIECE, _STEP / at)
        if direct:
            dt = min(dt, _POLE * math.sqrt(h2 + t * t))
        dt *= spread
        e = t + sign * dt
        row = _RULE_T.shape[0] - 1
        if (b - e) * sign < 0.0:  # the last piece: the fewest points its share of a full piece allows
            fraction = (b - t) * sign / dt
            e = b
            row = 0
            while row < _RULE_FRACTION.shape[0] and fraction > _RULE_FRACTION[row]:
                row += 1
        half, mid = 0.5 * (e - t), 0.5 * (e + t)
        for j in range(row + _FIRST_ORDER):
            tj = mid + half * _RULE_T[row, j]
            _node(direct, h, h * nx + tj * ex, h * ny + tj * ey, h2 + tj * tj, shift, scale * half * _RULE_W[row, j],
                  acc)
        t = e


@numba.njit(**_JIT)
def _inner(direct, h, nx, ny, ex, ey, lo, hi, shift, spread, acc):  # pragma: no cover - compiled
    """``int_lo^hi`` (``lo <= hi``) of the wedge integrands into ``acc``, marched outward from the point
    nearest 0 (pieces ``spread`` times the full ones)."""
    if hi <= lo:
        return
    if lo >= 0.0:
        _march(direct, h, nx, ny, ex, ey, lo, hi, shift, 1.0, spread, acc)
    elif hi <= 0.0:  # marched from hi down to lo: the oriented integral is the negative
        _march(direct, h, nx, ny, ex, ey, hi, lo, shift, -1.0, spread, acc)
    else:
        _march(direct, h, nx, ny, ex, ey, 0.0, hi, shift, 1.0, spread, acc)
        _march(direct, h, nx, ny, ex, ey, 0.0, lo, shift, -1.0, spread, acc)


@numba.njit(**_JIT)
def _angle(h, a, b):  # pragma: no cover - compiled
    """``int_a^b h / (h^2 + t^2) dt = atan(b / h) - atan(a / h)`` for ``a, b`` of one sign (or ``h`` large)."""
    if b <= a or h == 0.0:
        return 0.0
    return math.atan2(h * (b - a), h * h + a * b)


@numba.njit(**_JIT)
def _gauss(a, b):  # pragma: no cover - compiled
    """``int_a^b exp(-t^2 / 2) dt`` (``a <= b``) and the magnitude its rounding is relative to. A short interval
    (``(b - a) max(|a|, |b|, 1) <= 2``) by the 10-point Gauss rule (positive terms: relative to eps); a longer one
    by erfc on one side of 0 (the two terms then differ by a factor e or more) or erf across it."""
    if (b - a) * max(abs(a), abs(b), 1.0) <= 2.0:
        half, mid = 0.5 * (b - a), 0.5 * (a + b)
        v = 0.0
        for j in range(_GL_T.shape[0]):
            t = mid + half * _GL_T[j]
            v += _GL_W[j] * math.exp(-0.5 * t * t)
        return half * v, half * v
    r = 1.0 / math.sqrt(2.0)
    if a >= 0.0:
        p, q = math.erfc(a * r), math.erfc(b * r)
        return _SQRT_HALF_PI * (p - q), _SQRT_HALF_PI * (p + q)
    if b <= 0.0:
        p, q = math.erfc(-b * r), math.erfc(-a * r)
        return _SQRT_HALF_PI * (p - q), _SQRT_HALF_PI * (p + q)
    v = _SQRT_HALF_PI * (math.erf(b * r) - math.erf(a * r))
    return v, v


@numba.njit(**_JIT)
def _whitener(inv, k):  # pragma: no cover - compiled
    """``R = [[r11, r12], [0, r22]]`` with ``R^T R`` the inverse covariance ``inv[k] = a, b, c``; ``r22`` is
    ``1 / sqrt(cov_yy)`` (``inv[k, 3]``): ``sqrt(c - b^2 / a)`` cancels by the condition number (found by an attack:
    a rotated covariance of eigenvalues 1e-3 and 1e-17 lost its mass's third digit)."""
    r11 = math.sqrt(inv[k, 0])
    return r11, inv[k, 1] / r11, inv[k, 3]


@numba.njit(**_JIT)
def _whiten(px, py, nv, ox, oy, means, inv, k, ux, uy):  # pragma: no cover - compiled
    """The polygon ``px, py`` (relative to the agent at ``(ox, oy)``) in component ``k``'s whitened frame, into
    ``ux, uy`` (offsets from the mean taken as ``(o - mean) + p``)."""
    r11, r12, r22 = _whitener(inv, k)
    dx0, dy0 = ox - means[k, 0], oy - means[k, 1]
    for v in range(nv):
        ux[v] = r11 * (dx0 + px[v]) + r12 * (dy0 + py[v])
        uy[v] = r22 * (dy0 + py[v])


@numba.njit(**_JIT)
def _reach(ux, uy, nv):  # pragma: no cover - compiled
    """The distance from the origin to the polygon ``ux, uy`` (0 inside it)."""
    inside = True
    best = np.inf
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        ex, ey = ux[k1] - ux[k], uy[k1] - uy[k]
        if ux[k] * ey - uy[k] * ex < 0.0:
            inside = False
        ll = ex * ex + ey * ey
        s = 0.0 if ll == 0.0 else min(max(-(ux[k] * ex + uy[k] * ey) / ll, 0.0), 1.0)
        px, py = ux[k] + s * ex, uy[k] + s * ey
        best = min(best, px * px + py * py)
    return 0.0 if inside else math.sqrt(best)


@numba.njit(**_JIT)
def _outer(h, nx, ny, ex, ey, a, b, acc):  # pragma: no cover - compiled
    """The wedge integrals of ``[a, b]`` (one sign of ``t``, ``r^2`` past :data:`_R2_CUT`, where ``F0 = 1`` and
    ``F2 = 2``) in closed form into ``acc``: the angle and ``int 2 u u^T / r^2 dtheta``."""
    if b <= a:
        return
    angle = _angle(h, a, b)
    ra, rb = math.sqrt(h * h + a * a), math.sqrt(h * h + b * b)
    acc[0] += angle
    ax, ay, bx, by = h * nx + a * ex, h * ny + a * ey, h * nx + b * ex, h * ny + b * ey
    c2 = (bx * bx - by * by) / (rb * rb) - (ax * ax - ay * ay) / (ra * ra)
    s2 = 2.0 * (bx * by / (rb * rb) - ax * ay / (ra * ra))
    acc[1] += angle + 0.5 * s2
    acc[2] += -0.5 * c2
    acc[3] += angle - 0.5 * s2


#: One component's whitened moments over a polygon: ``int phi2``, ``int u phi2`` (two), ``int u u^T phi2``
#: (three), each times ``exp(shift / 2)``; and the magnitudes of the edges' terms each sums.
Whitened = namedtuple("Whitened", ["m0", "m1x", "m1y", "xx", "xy", "yy", "am", "a1", "a2"])


@numba.njit(**_JIT)
def _component(ux, uy, nv, reach, spread, acc):  # pragma: no cover - compiled
    """:class:`Whitened` of the counter-clockwise polygon ``ux, uy`` under the standard normal, ``reach`` its
    distance from the origin (the direct form from :data:`_DIRECT_FROM` on, scaled by ``exp(reach^2 / 2)``),
    as the sum of the signed wedges ``(0, u_k, u_k+1)``; the first moment by the divergence theorem. The rules'
    pieces are ``spread`` (one of :data:`_SPREAD`) times the full ones; ``acc`` (5,) is scratch."""
    direct = reach >= _DIRECT_FROM
    shift = reach * reach if direct else 0.0
    m0 = m1x = m1y = xx = xy = yy = am = a1 = a2 = 0.0
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        ax, ay, bx, by = ux[k], uy[k], ux[k1], uy[k1]
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        ex, ey = (bx - ax) / length, (by - ay) / length
        nx, ny = ey, -ex
        h = ax * ey - ay * ex
        t1, t2 = ax * ex + ay * ey, bx * ex + by * ey
        acc[:] = 0.0
        if direct:
            tc2 = _DIRECT_CUT + shift - h * h
            tc = math.sqrt(tc2) if tc2 > 0.0 else 0.0
            _inner(True, h, nx, ny, ex, ey, max(t1, -tc), min(t2, tc), shift, spread, acc)
            g0 = g0_mag = acc[4]  # exp(-(h^2 - shift) / 2) int exp(-t^2 / 2) dt, by the wedge's own nodes
            scale = 1.0
        else:
            tc = math.sqrt(max(_R2_CUT - h * h, 0.0))
            _inner(False, h, nx, ny, ex, ey, max(t1, -tc), min(t2, tc), 0.0, spread, acc)
            _outer(h, nx, ny, ex, ey, t1, min(t2, -tc), acc)
            _outer(h, nx, ny, ex, ey, max(t1, tc), t2, acc)
            g0, g0_mag = _gauss(t1, t2)  # int u phi2 = -oint phi2 n ds, along the edge exp(-h^2 / 2) int exp(-t^2 / 2)
            scale = math.exp(-0.5 * h * h)
        m0 += acc[0]
        m1x -= nx * scale * g0
        m1y -= ny * scale * g0
        xx += acc[1]
        xy += acc[2]
        yy += acc[3]
        am += abs(acc[0])
        a1 += scale * g0_mag
        a2 += abs(acc[1]) + 2.0 * abs(acc[2]) + abs(acc[3])
    f = 1.0 / _TWO_PI
    return Whitened(f * m0, f * m1x, f * m1y, f * xx, f * xy, f * yy, f * am, f * a1, f * a2)


@numba.njit(**_JIT)
def _survey(px, py, nv, ox, oy, means, inv, log_norm, par, area, ux, uy, near, far, keep):  # pragma: no cover
    """Each component's whitened polygon (into rows ``ux[k], uy[k]``), distance from the cell (``near``) and
    largest ``|u|^2`` on it (``far``), and
    whether it counts (``keep``, 1.0 or 0.0): not padding, and its upper bound on the cell at least
    ``1e-3 rtol / K`` of a lower bound of the cell's mass (the base's share plus each component's least value on the
    cell, times the area); returns that lower bound."""
    lower = par[0] * area
    for k in range(means.shape[0]):
        keep[k] = 1.0 if log_norm[k] != -np.inf else 0.0
        near[k], far[k] = np.inf, 0.0
        if keep[k] == 0.0:
            continue  # padding
        wx, wy = ux[k], uy[k]
        _whiten(px, py, nv, ox, oy, means, inv, k, wx, wy)
        near[k] = _reach(wx, wy, nv)
        for v in range(nv):
            far[k] = max(far[k], wx[v] * wx[v] + wy[v] * wy[v])
        lower += math.exp(log_norm[k] - 0.5 * far[k]) * area
    cut = math.log(1e-3 * par[2] * lower / (par[3] * area))
    for k in range(means.shape[0]):
        keep[k] = 1.0 if keep[k] == 1.0 and log_norm[k] - 0.5 * near[k] * near[k] >= cut else 0.0
    return lower


@numba.njit(**_JIT)
def _through_origin(em, e1, e2, dd, norm):  # pragma: no cover - compiled
    """Errors ``em, e1, e2`` of a component's whitened mass, first and second moments carried to the mass, first
    and second moments about the agent (``dd`` the mean's distance from the agent, ``norm`` that of ``R^-1``)."""
    return em, dd * em + norm * e1, dd * dd * em + 2.0 * dd * norm * e1 + norm * norm * e2


@numba.njit(**_JIT)
def _spread_for(share, rtol, count):  # pragma: no cover - compiled
    """The row of :data:`_SPREAD` for a component whose upper bound on the cell is ``share`` of a lower bound of
    its mass: the longest pieces whose error, times ``share``, stays below ``1e-3 rtol / count``."""
    row = _SPREAD.shape[0] - 1
    while row > 0 and _SPREAD_ERR[row] * share > 1e-3 * rtol / count:
        row -= 1
    return row


@numba.njit(**_JIT)
def closed_cell(px, py, nv, ox, oy, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """:func:`~._mixture_jit.fan_cell`'s mass, first moment and second moment about the agent of the polygon
    ``px, py`` (``nv`` vertices, counter-clockwise, relative to the agent at ``(ox, oy)``), by edge integrals;
    code :data:`CLOSED_FALLBACK` where the rounding estimate misses the contract. A component with a small share of
    the cell takes longer pieces (:func:`_spread_for`), their error in the estimate; where that error, through the
    change of origin, exceeds a tenth of its share of a quarter of the contract on the cell's lower bound of mass, it
    is integrated again on the full pieces."""
    base, rtol = par[0], par[2]
    area, sx, sy, s2 = shoelace(px, py, nv)
    area *= 0.5
    reach2 = 0.0
    for k in range(nv):
        reach2 = max(reach2, px[k] * px[k] + py[k] * py[k])
    m, mx, my, mm = base * area, base * sx / 6.0, base * sy / 6.0, base * s2 / 12.0
    err_m = err_s = err_s2 = 0.0
    K = means.shape[0]
    W = K * nv
    scratch = np.empty(2 * W + 3 * K + 5)  # one allocation a cell: the whitened polygons, the survey, the rule's sums
    ux, uy = scratch[:W].reshape(K, nv), scratch[W:2 * W].reshape(K, nv)
    near, far, keep = scratch[2 * W:2 * W + K], scratch[2 * W + K:2 * W + 2 * K], scratch[2 * W + 2 * K:2 * W + 3 * K]
    acc = scratch[2 * W + 3 * K:]
    lower = _survey(px, py, nv, ox, oy, means, inv, log_norm, par, area, ux, uy, near, far, keep)
    budget = 0.025 * rtol * lower / par[3]  # each component's share of a tenth of a quarter of the contract
    for k in range(means.shape[0]):
        if keep[k] == 0.0:
            continue
        reach = near[k]
        if reach > _FAR:
            return FanCell(0.0, 0.0, 0.0, 0.0, CLOSED_FALLBACK)
        r11, r12, r22 = _whitener(inv, k)
        dx0, dy0 = ox - means[k, 0], oy - means[k, 1]
        i11, i12, i22 = 1.0 / r11, -r12 / (r11 * r22), 1.0 / r22  # R^-1
        norm, dd = math.sqrt(i11 * i11 + i12 * i12 + i22 * i22), math.hypot(dx0, dy0)
        # the share, times the change of origin's amplification of the second moment's error
        share = math.exp(log_norm[k] - 0.5 * reach * reach) * area / lower * (1.0 + (dd + norm) ** 2 / reach2)
        row = _spread_for(share, rtol, par[3])
        c = _component(ux[k], uy[k], nv, reach, _SPREAD[row], acc)
        direct = reach >= _DIRECT_FROM
        shift = reach * reach if direct else 0.0
        w = math.exp(log_norm[k] + math.log(_TWO_PI) - math.log(r11 * r22) - 0.5 * shift)
        q = _SPREAD_ERR[row] * w  # the longer pieces' error, relative to the terms' magnitudes
        if row > 0:
            qm, qs, qs2 = _through_origin(q * c.am, q * c.a1, q * c.a2, dd, norm)
            if not (qm <= budget and qs <= budget * math.sqrt(reach2) and qs2 <= budget * reach2):
                c, q = _component(ux[k], uy[k], nv, reach, 1.0, acc), 0.0
        wx, wy = i11 * c.m1x + i12 * c.m1y, i22 * c.m1y
        dx, dy = -dx0, -dy0  # the mean about the agent
        trace = i11 * i11 * c.xx + 2.0 * i11 * i12 * c.xy + (i12 * i12 + i22 * i22) * c.yy
        m += w * c.m0
        mx += w * (dx * c.m0 + wx)
        my += w * (dy * c.m0 + wy)
        mm += w * ((dx * dx + dy * dy) * c.m0 + 2.0 * (dx * wx + dy * wy) + trace)
        # the rounding estimate: the terms' magnitudes, through the change of origin; a few eps of each term, and
        # the rounding of the exponentials' arguments (about eps s, s = |u|^2 up to the cell's farthest vertex or
        # the cut), which the terms do not share; and the longer pieces' error
        ulp = (8.0 + min(far[k], shift + _DIRECT_CUT if direct else _R2_CUT)) * _EPS * w + q
        em, e1, e2 = ulp * c.am, ulp * c.a1, ulp * c.a2
        big1 = w * (dd * abs(c.m0) + norm * math.hypot(c.m1x, c.m1y))
        big2 = w * (dd * dd * abs(c.m0) + 2.0 * dd * norm * math.hypot(c.m1x, c.m1y)
                    + norm * norm * (abs(c.xx) + 2.0 * abs(c.xy) + abs(c.yy)))
        pm, ps, ps2 = _through_origin(em, e1, e2, dd, norm)
        err_m += pm
        err_s += ps + 4.0 * _EPS * big1
        err_s2 += ps2 + 4.0 * _EPS * big2
    tol, reach = 0.25 * rtol * m, math.sqrt(reach2)
    if not (m > 0.0 and err_m <= tol and err_s <= tol * reach and err_s2 <= tol * reach2):
        return FanCell(0.0, 0.0, 0.0, 0.0, CLOSED_FALLBACK)
    return FanCell(m, mx, my, mm, CLOSED_OK)


@numba.njit(**_JIT)
def closed_edge(x0, y0, x1, y1, ox, oy, log_floor, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """:func:`~._mixture_jit.edge_cell`'s ``int phi``, ``int phi tau``, ``int phi tau^2`` along
    ``mid + tau chord`` (``tau`` in ``[-1/2, 1/2]``), in closed form; code :data:`CLOSED_FALLBACK` where the
    rounding estimate misses ``rtol`` times the edge's length times the larger of its mean density and the floor."""
    base, rtol, count = par[0], par[2], par[3]
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    chx, chy = x1 - x0, y1 - y0
    length = math.hypot(chx, chy)
    floor = math.exp(log_floor)
    m0, c1, c2 = base * length, 0.0, base * length / 12.0
    e0 = e1 = e2 = 0.0
    for k in range(means.shape[0]):
        if log_norm[k] == -np.inf:
            continue
        r11, r12, r22 = _whitener(inv, k)
        dx0, dy0 = ox - means[k, 0], oy - means[k, 1]
        umx, umy = r11 * (dx0 + mx) + r12 * (dy0 + my), r22 * (dy0 + my)
        cx, cy = r11 * chx + r12 * chy, r22 * chy
        al = math.hypot(cx, cy)
        if al == 0.0:
            continue
        h = (umx * cy - umy * cx) / al
        tau0 = -(umx * cx + umy * cy) / (al * al)
        s1, s2 = al * (-0.5 - tau0), al * (0.5 - tau0)
        near2 = h * h + (0.0 if s1 < 0.0 < s2 else min(s1 * s1, s2 * s2))
        log_ub = log_norm[k] - 0.5 * near2 + math.log(length)
        if log_ub < math.log(1e-3 * rtol * length * max(base, floor) / count):
            continue
        if near2 > _FAR * _FAR:
            return 0.0, 0.0, 0.0, CLOSED_FALLBACK
        f = math.exp(log_norm[k] - 0.5 * h * h) * length / al
        g0, g0_mag = _gauss(s1, s2)
        p1, p2 = math.exp(-0.5 * s1 * s1), math.exp(-0.5 * s2 * s2)
        g1, g2 = p1 - p2, s1 * p1 - s2 * p2 + g0
        m0 += f * g0
        c1 += f * (tau0 * g0 + g1 / al)
        c2 += f * (tau0 * tau0 * g0 + 2.0 * tau0 * g1 / al + g2 / (al * al))
        # rounding: a few eps of each term, and the exponents' own (about eps s^2), which the terms do not share
        at, ulp = abs(tau0), (8.0 + max(s1 * s1, s2 * s2)) * _EPS * f
        e0 += ulp * g0_mag
        e1 += ulp * (at * g0_mag + (p1 + p2) / al)
        e2 += ulp * (at * at * g0_mag + 2.0 * at * (p1 + p2) / al + (abs(s1) * p1 + abs(s2) * p2 + g0_mag) / (al * al))
    tol = 0.25 * rtol * max(m0, length * floor)
    if not (m0 > 0.0 and e0 <= tol and e1 <= tol and e2 <= tol):
        return 0.0, 0.0, 0.0, CLOSED_FALLBACK
    return m0, c1, c2, CLOSED_OK


@numba.njit(**_JIT)
def mixture_cell(px, py, nv, ox, oy, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """A cell's :class:`~._mixture_jit.FanCell`: :func:`closed_cell`, or the adaptive
    :func:`~._mixture_jit.fan_cell` where it falls back."""
    c = closed_cell(px, py, nv, ox, oy, means, inv, log_norm, sigma, par)
    if c.code == CLOSED_OK:
        return c
    return fan_cell(px, py, nv, ox, oy, means, inv, log_norm, sigma, par)


@numba.njit(**_JIT)
def mixture_edge(x0, y0, x1, y1, ox, oy, log_floor, means, inv, log_norm, sigma, par):  # pragma: no cover - compiled
    """An edge's moments: :func:`closed_edge`, or the adaptive :func:`~._mixture_jit.edge_cell` where it falls
    back."""
    m0, c1, c2, code = closed_edge(x0, y0, x1, y1, ox, oy, log_floor, means, inv, log_norm, sigma, par)
    if code == CLOSED_OK:
        return m0, c1, c2, code
    return edge_cell(x0, y0, x1, y1, ox, oy, log_floor, means, inv, log_norm, sigma, par)
