"""How small V can be with one centre at slack ``s`` from a wall: structured families, a local optimiser,
and the growth law that follows.

Lemma 2 of the paper needs ``inf {V(Z) : some slack = s} -> inf`` as ``s -> 0``. Everything here is an
*upper bound* on that infimum (a configuration is exhibited and its V computed), never the infimum itself.

The line family
---------------
``N`` centres on the vertical line ``x = 1/2`` of the unit square, ``y_1 = s < y_2 < ... < y_N < 1``. Their
Voronoi cells are horizontal strips with boundaries ``b_k = (y_k + y_{k+1}) / 2`` (``b_0 = 0``, ``b_N = 1``),
so everything is one-dimensional and exact: with the gaps ``d_k = y_k - y_{k-1}`` (``k = 2..N``) and the
mirrored end gaps ``d_1 = 2 s``, ``d_{N+1} = 2 (1 - y_N)``,

    e_k = y_k - (b_{k-1} + b_k) / 2 = (d_k - d_{k+1}) / 4,
    beta_k = 1 / y_k + 1 / (1 - y_k) + 4        (two side walls at distance 1/2),
    V = sum_k e_k^2 beta_k / 2,

written in gaps so that no difference of nearly equal numbers is formed at ``s = 1e-16``. The package's own
``tessellate`` and ``blf_values`` recompute V of every minimiser where the strips are wide enough for a
floating-point tessellation (:func:`line_family`).

The growth law (derived)
------------------------
For small ``s`` the terms are dominated by ``d_{k+1}^2 / (32 d_k)`` (``y_k ~ d_k``). Minimising
``sum_k exp(2 x_{k+1} - x_k)`` over ``x_k = log d_k`` with ``x_1 = log 2s`` and ``x_{N+1} = O(1)`` balances
the terms, ``2 x_{k+1} - x_k = tau``, so ``x_{N+1} = x_1 / 2^N + tau (1 - 2^-N)`` and

    min V ~ c_N s^(-1 / (2^N - 1))          (exponent 1/3, 1/7, 1/15, ... for N = 2, 3, 4).

:func:`fit_growth` fits the exponent to the smallest slacks and reports it beside ``1 / (2^N - 1)``. Bounded
V therefore keeps a centre off the wall only by ``s >= (c_N / V)^(2^N - 1)``: for ``N = 16`` and V a few
times ``c_N`` that is below the smallest positive double. No useful sampled-time step bound follows from V.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from .._common.validation import is_integer
from ..control.blf import blf_gradient, blf_values
from ..geometry.region import Region
from ..geometry.tessellation import tessellate

__all__ = ["MAX_AGENTS", "MIN_SLACK", "LineMinimum", "barrier_search", "fit_growth", "growth_exponent",
           "line_family", "line_v"]

_SQUARE = Region.rectangle(0, 0, 1, 1)
#: V of a configuration outside the family (a gap of zero): finite, so that finite differences stay finite.
_HUGE = 1e300
#: The largest N the family is searched for (``2^N`` must be a float).
MAX_AGENTS = 1000
#: The smallest slack searched: below it the log-gaps' optimisation loses accuracy (overflow of ``1 / y``).
MIN_SLACK = 1e-30


def growth_exponent(n: int) -> float:
    """``1 / (2^N - 1)``: the derived exponent of ``min V ~ c_N s^(-1 / (2^N - 1))`` (module docstring).

    Examples
    --------
    >>> [round(growth_exponent(n), 4) for n in (1, 2, 3, 4)]
    [1.0, 0.3333, 0.1429, 0.0667]
    """
    _check_n(n)
    return 1.0 / (2.0**n - 1.0)


def _check_n(n: Any) -> None:
    if not is_integer(n) or not 1 <= n <= MAX_AGENTS:
        raise ValueError(f"n must be an int in [1, {MAX_AGENTS}] (agents); got {n!r}")


def line_v(s: float, gaps: NDArray[np.float64]) -> float:
    """V of the line family (module docstring), exact in the gaps.

    Parameters
    ----------
    s : float
        ``y_1``, the first centre's slack from the wall ``y = 0`` (unit square).
    gaps : ndarray, shape (N,)
        ``y_2 - y_1, ..., y_N - y_{N-1}, 1 - y_N``, positive and summing to ``1 - s``.

    Examples
    --------
    Equal strips are a CVT, where V vanishes; a zero gap is outside the family (``1e300``):

    >>> line_v(0.125, np.array([0.25, 0.25, 0.25, 0.125]))
    0.0
    >>> line_v(0.125, np.array([0.875, 0.0]))
    1e+300
    """
    inner = np.asarray(gaps, dtype=float)
    if not (np.isfinite(s) and 0 < s < 1):
        raise ValueError(f"s must be in (0, 1) (the unit square); got {s!r}")
    if inner.ndim != 1 or not len(inner) or not np.all(np.isfinite(inner)) or np.any(inner < 0):
        raise ValueError(f"gaps must be a non-empty 1-D array of finite lengths >= 0; got {inner.tolist()!r}")
    if abs(float(inner.sum()) - (1.0 - s)) > 1e-9:
        raise ValueError(f"gaps must sum to 1 - s = {1 - s!r} (the centres must fill the square); got "
                         f"{float(inner.sum())!r}")
    return _line_v(s, inner)


def _line_v(s: float, inner: NDArray[np.float64]) -> float:
    """:func:`line_v` without the checks (the optimiser's inner loop)."""
    d = np.concatenate([[2.0 * s], inner[:-1], [2.0 * inner[-1]]])
    y = s + np.concatenate([[0.0], np.cumsum(inner[:-1])])
    top = np.cumsum(inner[::-1])[::-1]  # 1 - y_k, summed from the gaps above
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        beta = 1.0 / y + 1.0 / top + 4.0
        e = (d[:-1] - d[1:]) / 4.0
        v = 0.5 * float(np.sum(e * e * beta))
    return v if np.isfinite(v) else _HUGE


@dataclass(frozen=True)
class LineMinimum:
    """The smallest V found in the line family at one slack.

    Attributes
    ----------
    n : int
    slack : float
    V : float
        From :func:`line_v` (exact arithmetic up to rounding).
    y : ndarray, shape (N,)
        The centres' heights (``x = 1/2``).
    V_package : float
        The same configuration through ``tessellate`` and ``blf_values`` (NaN where the tessellation refuses).
    package_note : str
        Why ``V_package`` is NaN, or ``""``.

    Examples
    --------
    >>> m = line_family(1e-2, 2)
    >>> m.n, m.slack, m.y.shape, round(m.V, 4), m.package_note
    (2, 0.01, (2,), 0.572, '')
    """

    n: int
    slack: float
    V: float
    y: NDArray[np.float64]
    V_package: float
    package_note: str


def _balanced_gaps(s: float, n: int) -> NDArray[np.float64]:
    """The balance solution of the growth law as a start: ``x_{k+1} = (x_k + tau) / 2``."""
    x1 = np.log(2.0 * s)
    tau = -x1 / (2.0**n - 1.0)
    x = [x1]
    for _ in range(n):
        x.append((x[-1] + tau) / 2.0)
    d = np.exp(np.array(x[1:]))  # d_2 .. d_{N+1}
    d[-1] /= 2.0  # the last entry is the mirrored gap 2 (1 - y_N)
    return d * (1.0 - s) / d.sum()


def _softmax(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w = np.exp(q - q.max())
    return w / w.sum()


def line_family(s: float, n: int, *, starts: int = 6, seed: int = 0) -> LineMinimum:
    """The smallest V of the line family with ``y_1 = s`` (BFGS over the log-gaps from ``starts`` starts:
    the balance solution, equal strips, then seeded random ones).

    Examples
    --------
    Four agents, one at slack 1e-8 (the referee's configuration gave V = 0.536):

    >>> m = line_family(1e-8, 4)
    >>> bool(m.V <= 0.54), bool(abs(m.V_package - m.V) <= 1e-6 * m.V)
    (True, True)
    """
    _check_n(n)
    if not (MIN_SLACK <= s < 1 / (2 * n)):
        raise ValueError(f"s must be in [{MIN_SLACK:g}, 1/(2N)) = [{MIN_SLACK:g}, {1 / (2 * n):g}); got {s!r}")
    if not is_integer(starts) or starts < 1:
        raise ValueError(f"starts must be an int >= 1; got {starts!r}")
    if n == 1:
        y = np.array([s])
        return LineMinimum(1, s, _line_v(s, np.array([1.0 - s])), y, *_package_v(y))
    rng = np.random.default_rng(seed)
    inits = [_balanced_gaps(s, n), np.full(n, (1.0 - s) / n)]
    inits += [rng.dirichlet(np.ones(n)) * (1.0 - s) for _ in range(max(starts - 2, 0))]
    best_v, best_g = float("inf"), inits[0]
    for g0 in inits[:max(starts, 1)]:
        r = minimize(lambda q: _line_v(s, (1.0 - s) * _softmax(q)), np.log(g0), method="BFGS",
                     options={"gtol": 1e-12, "maxiter": 20000})
        if r.fun < best_v:
            best_v, best_g = float(r.fun), (1.0 - s) * _softmax(r.x)
    y = s + np.concatenate([[0.0], np.cumsum(best_g[:-1])])
    return LineMinimum(n, s, best_v, y, *_package_v(y))


def _package_v(y: NDArray[np.float64]) -> tuple[float, str]:
    z = np.column_stack([np.full(len(y), 0.5), y])
    try:
        return float(blf_values(tessellate(z, _SQUARE), _SQUARE).sum()), ""
    except ValueError as exc:
        return float("nan"), f"tessellate refused: {exc}"[:200]


def _optimise_2d(s: float, z0: NDArray[np.float64], maxiter: int) -> tuple[float, NDArray[np.float64]]:
    """L-BFGS-B over every coordinate but centre 1's height (held at ``s``), the package's V and gradient."""
    n = len(z0)

    def unpack(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.vstack([[p[0], s], p[1:].reshape(n - 1, 2)])

    def f(p: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        try:
            t = tessellate(unpack(p), _SQUARE)
        except ValueError:
            return 1e30, np.zeros_like(p)
        g = blf_gradient(t, _SQUARE).total()
        return float(blf_values(t, _SQUARE).sum()), np.concatenate([[g[0, 0]], g[1:].ravel()])

    p0 = np.concatenate([[z0[0, 0]], z0[1:].ravel()])
    r = minimize(f, p0, jac=True, method="L-BFGS-B", bounds=[(1e-12, 1 - 1e-12)] * len(p0),
                 options={"maxiter": maxiter})
    return float(r.fun), unpack(r.x)


def barrier_search(ns: tuple[int, ...] = (2, 3, 4, 6, 8, 12, 16),
                   slacks: tuple[float, ...] = (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14, 1e-16),
                   *, optimise_down_to: float = 1e-8, random_starts: int = 2, maxiter: int = 400,
                   seed: int = 0) -> list[dict[str, Any]]:
    """The smallest V found with centre 1 at slack ``s`` (unit square), for each ``N`` and ``s``.

    Three searches, each an upper bound on the infimum; the row keeps each and their minimum:

    * ``line``: the line family, exact (:func:`line_family`), at every slack;
    * ``line+2d``: L-BFGS-B over all coordinates (the package's V and gradient) from the line minimiser with
      its centres jittered sideways by 1% of their height, for ``s >= optimise_down_to`` (below it the strips
      are too thin for a floating-point tessellation);
    * ``random+2d``: the same optimiser from ``random_starts`` seeded uniform configurations (a cluster is what
      it finds when one helps).

    Examples
    --------
    >>> rows = barrier_search(ns=(2,), slacks=(1e-2,), random_starts=1, maxiter=50)
    >>> r = rows[0]
    >>> r["n"], r["slack"], r["min_V_found"] == min(r["V_line"], r["V_line_2d"], r["V_random_2d"])
    (2, 0.01, True)
    """
    ns = tuple(ns) if not isinstance(ns, int | np.integer) else (ns,)
    for n in ns:
        _check_n(n)
    if not is_integer(random_starts) or random_starts < 0:
        raise ValueError(f"random_starts must be an int >= 0; got {random_starts!r}")
    if not is_integer(maxiter) or maxiter < 1:
        raise ValueError(f"maxiter must be an int >= 1; got {maxiter!r}")
    rng = np.random.default_rng(seed)
    rows = []
    for n in ns:
        for s in slacks:
            if s >= 1 / (2 * n):
                continue
            line = line_family(s, n, seed=seed)
            v2, vr = float("nan"), float("nan")
            if s >= optimise_down_to and n >= 2:
                z = np.column_stack([0.5 + 0.01 * line.y * rng.standard_normal(n), line.y])
                z[0, 1] = s
                v2 = _optimise_2d(s, z, maxiter)[0]
                for _ in range(random_starts):
                    zr = rng.uniform(0.05, 0.95, (n, 2))
                    zr[0, 1] = s
                    vr = np.nanmin([vr, _optimise_2d(s, zr, maxiter)[0]])
            found = {"line": line.V, "line+2d": v2, "random+2d": vr}
            fin = {k: v for k, v in found.items() if np.isfinite(v)}
            best = min(fin, key=fin.get)
            rows.append({"n": n, "slack": s, "min_V_found": fin[best], "found_by": best, "V_line": line.V,
                         "V_line_package": line.V_package, "V_line_2d": v2, "V_random_2d": vr,
                         "y_line": " ".join(f"{c:.17g}" for c in line.y)})
    return rows


def fit_growth(rows: list[dict[str, Any]] | Any, *, smallest: int = 3) -> list[dict[str, Any]]:
    """Fit ``log V = log c_N - b_N log s`` to the ``smallest`` smallest slacks of each N's line family.

    Returns one row per N: the fitted ``b_N`` and ``c_N``, the derived exponent ``1 / (2^N - 1)``, and the
    slack that bounded V would then guarantee, ``(c_N / V)^(1 / b_N)`` at ``V = 1`` (0 where it underflows).

    Examples
    --------
    >>> rows = [{"n": 2, "slack": s, "V_line": 0.5 * s ** (-1 / 3)} for s in (1e-8, 1e-10, 1e-12)]
    >>> f = fit_growth(rows)[0]
    >>> round(f["b_fit"], 6), round(f["c_fit"], 6), round(f["b_derived"], 6)
    (0.333333, 0.5, 0.333333)
    """
    import pandas as pd

    if not is_integer(smallest) or smallest < 2:
        raise ValueError(f"smallest must be an int >= 2 (a line needs two points); got {smallest!r}")
    d = pd.DataFrame(list(rows)) if not isinstance(rows, pd.DataFrame) else rows
    if not len(d) or not {"n", "slack", "V_line"} <= set(d.columns):
        raise ValueError(f"rows must have columns n, slack and V_line (barrier_search's); got {list(d.columns)}")
    vals = d[["n", "slack", "V_line"]].to_numpy(dtype=float)
    if not (np.all(np.isfinite(vals)) and np.all(vals[:, 1:] > 0) and np.all(vals[:, 0] == np.round(vals[:, 0]))):
        raise ValueError("rows need integer n and finite slack > 0 and V_line > 0")
    if d.duplicated(["n", "slack"]).any():
        raise ValueError("rows must not repeat an (n, slack) pair")
    out = []
    for n, g in d.groupby("n", sort=True):
        g = g.sort_values("slack").head(smallest)
        if len(g) < 2:
            continue
        slope, icpt = np.polyfit(np.log(g.slack.to_numpy(float)), np.log(g.V_line.to_numpy(float)), 1)
        b, c = float(-slope), float(np.exp(icpt))
        with np.errstate(over="ignore", under="ignore", divide="ignore"):
            guaranteed = float(np.power(c, 1.0 / b)) if b > 0 else float("nan")
        out.append({"n": int(n), "b_fit": b, "c_fit": c, "b_derived": growth_exponent(int(n)),
                    "fit_slacks": " ".join(f"{s:g}" for s in g.slack), "slack_at_V_1": guaranteed})
    return out
