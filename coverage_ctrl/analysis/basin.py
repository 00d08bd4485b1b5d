"""Where runs end: each final state classified, and proportions with Wilson intervals.

A basin study runs a controller from many seeded initial states and asks where each run ends. A
count over a handful of starts is not a property; a proportion over many seeded starts, with its
confidence interval, is a statement about the distribution the starts were drawn from, and only
about it.

:func:`classify_end` puts a final state in one of :class:`EndClass`: near a CVT (then, by the Hessian
of ``H`` there, a strict local minimum, a saddle, or degenerate: :func:`~coverage_ctrl.analysis.cvt.classify_state`),
near a critical point of ``V`` that is no CVT (a local descent of ``V`` from the state stops, with
``grad V`` at rounding level and ``V > 0``, within ``near`` cell sizes of it, and Newton's method finds no
CVT there), or not converged.
:func:`wilson_interval` is the score interval for a binomial proportion (Wilson 1927), which keeps
its coverage at proportions near 0 and 1, where the normal approximation fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize
from scipy.stats import norm

from ..control.blf import blf_gradient, blf_values
from ..geometry.density import Density
from ..geometry.region import Region
from ..geometry.tessellation import tessellate
from .cvt import classify_state

__all__ = ["CRITICAL_GTOL", "EndClass", "EndReport", "classify_end", "wilson_interval"]

#: A local descent of V has reached a critical point when ``abs(grad V) r / V <= CRITICAL_GTOL``
#: (``r`` the mean cell radius: the relative change of V per cell radius of motion). The descent stops at
#: 1e-8 to 3e-6 on the paper's critical point at scales from 1/800 to 1000 (rounding of V/V(z)); the states
#: where the BLF laws creep have 0.1 to 1.
CRITICAL_GTOL = 1e-4


class EndClass(StrEnum):
    """Where a run ended.

    Examples
    --------
    >>> [k.value for k in EndClass][:2], EndClass("saddle CVT") is EndClass.SADDLE
    (['strict local minimum CVT', 'saddle CVT'], True)
    """

    LOCAL_MINIMUM = "strict local minimum CVT"
    SADDLE = "saddle CVT"
    DEGENERATE = "degenerate CVT"
    V_CRITICAL = "non-CVT critical point of V"
    NOT_CONVERGED = "not converged"


_FROM_CVT = {"local-minimum CVT": EndClass.LOCAL_MINIMUM, "saddle CVT": EndClass.SADDLE,
             "degenerate CVT": EndClass.DEGENERATE}


@dataclass(frozen=True)
class EndReport:
    """A final state's class and the numbers it was decided on.

    Attributes
    ----------
    kind : EndClass
    residual : float
        ``max_k abs(z_k - C_k)`` of the state, in cell sizes ``sqrt(area / N)``.
    distance : float
        To the CVT or critical point found, in cell sizes (NaN if none).
    V : float
        At the state.
    V_found : float
        At the critical point of V found (0 at a CVT; NaN if none).
    negative_modes : int
        Negative eigenvalues of ``Hess H`` at the CVT (-1 if no CVT).
    message : str

    Examples
    --------
    >>> rep = classify_end([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> rep.kind is EndClass.LOCAL_MINIMUM, rep.negative_modes, rep.V_found
    (True, 0, 0.0)
    """

    kind: EndClass
    residual: float
    distance: float
    V: float
    V_found: float
    negative_modes: int
    message: str


def classify_end(z: ArrayLike, region: Region, density: Density | None = None, *, near: float = 0.1,
                 max_iter: int = 300) -> EndReport:
    """Classify a final state (virtual centres) of a run.

    Parameters
    ----------
    z : array_like, shape (N, 2)
        Strictly inside ``region``.
    region : Region
    density : Density, optional
    near : float
        Cell sizes (``sqrt(area / N)``): how close the state must be to the CVT (``classify_state``'s
        ``near``) or to the critical point of V found.
    max_iter : int
        Of the local descent of V (L-BFGS-B with the analytic gradient) for a state not near a CVT.

    Returns
    -------
    EndReport

    Examples
    --------
    A saddle CVT (two agents splitting the unit square diagonally), and a state far from any CVT:

    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> classify_end([(1/3, 2/3), (2/3, 1/3)], sq).kind.value
    'saddle CVT'
    >>> classify_end([(0.1, 0.1), (0.2, 0.1)], sq).kind.value
    'not converged'
    """
    z = np.array(z, dtype=float)
    if z.ndim != 2 or z.shape[1] != 2 or not len(z):
        raise ValueError(f"z must have shape (N, 2) with N >= 1; got shape {z.shape}")
    if not (np.isfinite(near) and near > 0):
        raise ValueError(f"near must be finite and > 0 (cell sizes); got {near!r}")
    if not np.all(region.contains(z)):
        return EndReport(EndClass.NOT_CONVERGED, float("nan"), float("nan"), float("inf"), float("nan"), -1,
                         "a centre is outside the region")
    rep = classify_state(z, region, density, near=near)
    v_here = float(blf_values(tessellate(z, region, density), region).sum())
    if rep.kind in _FROM_CVT:
        return EndReport(_FROM_CVT[rep.kind], rep.residual, rep.distance, v_here, 0.0, rep.negative_modes,
                         rep.message)
    n = len(z)
    size = float(np.sqrt(region.area / n))
    radius = float(np.sqrt(region.area / (np.pi * n)))
    zs, v_found, gnorm = _descend_v(z, region, density, max_iter)
    if zs is None:
        return EndReport(EndClass.NOT_CONVERGED, rep.residual, float("nan"), v_here, float("nan"), -1,
                         f"{rep.message}; the descent of V left the region or failed")
    dist = float(np.max(np.linalg.norm(zs - z, axis=1)) / size)
    critical = v_found == 0 or gnorm * radius <= CRITICAL_GTOL * v_found  # V = 0 exactly: a CVT
    if critical and dist <= near:
        at = classify_state(zs, region, density, near=near)
        if at.kind == "not converged":
            return EndReport(EndClass.V_CRITICAL, rep.residual, dist, v_here, v_found, -1,
                             f"a critical point of V {dist:.3g} cell sizes away with no CVT at it (V = "
                             f"{v_found:.4g}, abs(grad V) = {gnorm:.2g}; {at.message})")
        return EndReport(_FROM_CVT[at.kind], rep.residual, at.distance, v_here, 0.0, at.negative_modes,
                         f"the descent of V reaches a CVT {dist:.3g} cell sizes away: {at.message}")
    why = (f"the descent of V ends at a critical point {dist:.3g} cell sizes away (> near = {near:g})" if critical
           else f"the descent of V stopped short of a critical point (relative gradient "
                f"{gnorm * radius / v_found:.2g} > {CRITICAL_GTOL:g})")
    return EndReport(EndClass.NOT_CONVERGED, rep.residual, dist if critical else float("nan"), v_here,
                     v_found if critical else float("nan"), -1, f"{rep.message}; {why}")


def _descend_v(z: NDArray[np.float64], region: Region, density: Density | None,
               max_iter: int) -> tuple[NDArray[np.float64] | None, float, float]:
    """L-BFGS-B on V from ``z`` with the analytic gradient: the last point, V and abs(grad V) there.

    The variables are the centres in units of 1% of a cell size about the region's centre and the
    objective is V over V(z), so that the optimiser's first step (one unit) moves a centre by 1% of a
    cell size in any units, and the result does not depend on the region's scale."""
    n = len(z)
    unit = 0.01 * float(np.sqrt(region.area / n))
    origin = np.asarray(region.center, dtype=float)
    v0 = float(blf_values(tessellate(z, region, density), region).sum())
    if not (np.isfinite(v0) and v0 > 0):
        return None, float("nan"), float("nan")
    huge = 1e300

    def f(p: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        q = origin + unit * p.reshape(n, 2)
        if not np.all(region.contains(q)):
            return huge, np.zeros_like(p)
        try:
            t = tessellate(q, region, density)
        except ValueError:
            return huge, np.zeros_like(p)
        return (float(blf_values(t, region).sum()) / v0,
                blf_gradient(t, region).total().ravel() * (unit / v0))

    r = minimize(f, ((z - origin) / unit).ravel(), jac=True, method="L-BFGS-B",
                 options={"maxiter": max_iter, "gtol": 0.0, "ftol": 0.0})
    if not np.isfinite(r.fun) or r.fun >= huge:
        return None, float("nan"), float("nan")
    zs = origin + unit * r.x.reshape(n, 2)
    t = tessellate(zs, region, density)
    return zs, float(blf_values(t, region).sum()), float(np.linalg.norm(blf_gradient(t, region).total()))


def wilson_interval(k: ArrayLike, n: ArrayLike, confidence: float = 0.95) -> tuple[NDArray[np.float64],
                                                                                  NDArray[np.float64]]:
    """The Wilson score interval for ``k`` successes in ``n`` trials (elementwise).

    Parameters
    ----------
    k, n : array_like of int
        ``0 <= k <= n``, ``n >= 1``.
    confidence : float
        In (0, 1).

    Returns
    -------
    (low, high) : ndarray
        Bounds on the proportion, in [0, 1].

    Raises
    ------
    ValueError
        ``k`` outside ``[0, n]``, ``n < 1`` or ``confidence`` outside (0, 1).

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 1000)
    >>> float(lo), round(float(hi), 5)     # none seen in 1000: the proportion is still below 0.38%
    (0.0, 0.00383)
    >>> [round(float(x), 4) for x in wilson_interval(500, 1000)]
    [0.469, 0.531]
    """
    k_in, n_in = np.asarray(k), np.asarray(n)
    for name, arr in (("k", k_in), ("n", n_in)):
        if arr.dtype.kind not in "iu":
            raise ValueError(f"{name} must be integer counts; got {arr.tolist()!r} (dtype {arr.dtype})")
    k = k_in.astype(float)
    n = n_in.astype(float)
    if not (0 < confidence < 1):
        raise ValueError(f"confidence must be in (0, 1); got {confidence!r}")
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n):
        raise ValueError(f"need 0 <= k <= n and n >= 1; got k={k.tolist()}, n={n.tolist()}")
    zq = float(norm.ppf(0.5 + confidence / 2))
    p = k / n
    denom = 1 + zq * zq / n
    centre = (p + zq * zq / (2 * n)) / denom
    half = zq * np.sqrt(p * (1 - p) / n + zq * zq / (4 * n * n)) / denom
    low = np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0))  # exact at the ends (rounding)
    high = np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0))
    return low, high
