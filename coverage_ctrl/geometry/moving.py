"""Densities that move: ``phi(q, t)`` with its analytic time derivative, and the rates ``dM/dt``,
``dC/dt`` of the cells' masses and centroids at fixed generators.

A time-varying density is any object with ``at(t)`` (the static :class:`~coverage_ctrl.Density`
at time ``t``, which everything that tessellates uses) and ``rate_values(q, t)`` (``d phi / dt``
at the points ``q``). Two kinds:

* :class:`MovingGaussianMixture`: Gaussians whose means drift and circle and whose covariances
  spread, ``d phi / dt`` analytic; its snapshots are :class:`~coverage_ctrl.GaussianMixture`
  with the adaptive quadrature, and :func:`centroid_rate` integrates ``d phi / dt`` on exactly
  the nodes that quadrature chose for ``phi``;
* :class:`MovingFunctionDensity`: any vectorised ``phi(q, t)`` with its ``phi_t(q, t)`` and a
  stated fixed rule (``degree``, ``refine``), like :class:`~coverage_ctrl.FunctionDensity`.

A static density is the special case ``d phi / dt = 0``: :func:`density_at` returns it unchanged
and :func:`centroid_rate` returns zeros, so nothing static changes.

The centroid rate of cell ``V_i`` (``z`` fixed, so the cell is fixed):
``dM_i/dt = int_{V_i} phi_t`` and ``dC_i/dt = (int_{V_i} q phi_t - C_i dM_i/dt) / M_i``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._common.errors import DensityError
from .._common.validation import as_points, check_finite, describe_indices, is_real
from ._mixture import fan_moments
from ._mixture_jit import kernel_inverse
from .density import (
    Density,
    FunctionDensity,
    GaussianMixture,
    Uniform,
    _check_quadrature,
    _covariance_terms,
    _log_norm,
    density_values,
)
from .quadrature import triangle_rule
from .tessellation import Tessellation

__all__ = ["MASS_CHECK_RTOL", "SNAPSHOT_CACHE", "UNIFORM_RATE_DEGREE", "CentroidRate", "MovingFunctionDensity",
           "MovingGaussianMixture", "MovingMixtureStack", "SnapshotArrays", "TimeVaryingDensity", "centroid_rate",
           "density_at", "density_life", "is_moving"]

#: How many snapshots a :class:`MovingGaussianMixture` keeps (the latest times; a run asks for each time several
#: times: the tessellation, the rate, the recorded H).
SNAPSHOT_CACHE = 64

#: How far the masses recomputed by :func:`centroid_rate` may differ from the tessellation's
#: (relative) before it refuses a tessellation that was not made with ``density.at(t)``; for an adaptive
#: mixture at least 4 times its ``rtol``, within which its two engines may differ (found by an attack: at
#: ``rtol = 1e-2`` the clip kernel's masses and the adaptive rule's differed by 3e-8, and simulate raised).
MASS_CHECK_RTOL = 1e-8


@runtime_checkable
class TimeVaryingDensity(Protocol):
    """What a density that moves provides: its snapshot ``at(t)`` and ``rate_values(q, t)``.

    Examples
    --------
    >>> from coverage_ctrl import Uniform
    >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], velocities=[[1.0, 0.0]])
    >>> isinstance(g, TimeVaryingDensity), isinstance(Uniform(), TimeVaryingDensity)
    (True, False)
    """

    def at(self, t: float) -> Density: ...

    def rate_values(self, q: NDArray[np.float64], t: float) -> NDArray[np.float64]: ...


def is_moving(density: object) -> bool:
    """Whether ``density`` is a :class:`TimeVaryingDensity`.

    Examples
    --------
    >>> from coverage_ctrl import Uniform
    >>> is_moving(Uniform()), is_moving(MovingGaussianMixture([[0, 0]], [np.eye(2)], [1.0]))
    (False, True)
    """
    # what isinstance(density, TimeVaryingDensity) checks (both attributes present), without the runtime protocol's
    # cost (28 us a call; a batch asks it of every run)
    return hasattr(density, "at") and hasattr(density, "rate_values")


def density_at(density: Any, t: float) -> Density:
    """The static density at time ``t``: ``density.at(t)`` for a moving one, else ``density`` itself.

    Parameters
    ----------
    density : Density or TimeVaryingDensity
    t : float
        Time (s), finite.

    Examples
    --------
    >>> from coverage_ctrl import Uniform
    >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], velocities=[[2.0, 0.0]])
    >>> density_at(g, 0.5).means.tolist(), density_at(Uniform(3.0), 0.5).value
    ([[1.0, 0.0]], 3.0)
    """
    t = _time(t)  # found by an attack: a static density took any t
    if not is_moving(density):
        return density
    snap = density.at(t)
    if not isinstance(snap, Density):  # found by an attack: None tessellated as the default, uniform density
        raise TypeError(f"density.at({t!r}) must return a Density (e.g. a GaussianMixture); got "
                        f"{type(snap).__name__}")
    return snap


def density_life(density: Any) -> float:
    """The first time (s) at which ``density`` stops being defined: its ``life`` if it states one (a
    :class:`MovingGaussianMixture` that shrinks), else ``inf`` (a static density, or a moving one that states
    none). A run must end before it (:func:`~coverage_ctrl.simulation.plan.run_plan` refuses one that would not).

    Parameters
    ----------
    density : Density or TimeVaryingDensity

    Examples
    --------
    >>> from coverage_ctrl import Uniform
    >>> density_life(Uniform()), density_life(MovingGaussianMixture([[0, 0]], [np.eye(2)], [1.0], growth=[-0.25]))
    (inf, 4.0)
    """
    life = getattr(density, "life", math.inf) if is_moving(density) else math.inf
    return float(life)


def _time(t: object) -> float:
    if not (is_real(t) and np.isfinite(t)):
        raise ValueError(f"t must be a finite number of seconds; got {t!r}")
    return float(t)


def _per_component(name: str, value: ArrayLike | None, k: int, shape: tuple[int, ...]) -> NDArray[np.float64]:
    if value is None:
        return np.zeros((k, *shape))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:  # found by an attack: growth=["a"] did not name the argument
        raise ValueError(f"{name} must be numbers, one per component; got {value!r}") from exc
    if arr.shape != (k, *shape):
        raise ValueError(f"{name} must have shape {(k, *shape)} (one per component); got {arr.shape}")
    check_finite(name, arr.reshape(k, -1))
    return arr


@dataclass(frozen=True, eq=False)
class MovingGaussianMixture:
    """Gaussians that drift, circle and spread: component ``k`` at time ``t`` has

    * mean ``m_k(t) = means_k + velocities_k t + radii_k (cos(w_k t + a_k) - cos a_k, sin(w_k t + a_k) - sin a_k)``
      (``w_k`` the ``angular_rates``, ``a_k`` the ``phases``; ``m_k(0) = means_k``);
    * covariance ``s_k(t) covs_k`` with ``s_k(t) = 1 + growth_k t`` (it must stay > 0: a time at which
      it does not is an error);
    * weight ``weights_k``, and the constant ``base``.

    Its time derivative (derived here, proved by central differences in ``tests/test_moving.py``):
    with ``d = q - m_k``, ``S = s_k covs_k``,
    ``d N_k / dt = N_k (d^T S^-1 m_k' + (s_k' / s_k) (d^T S^-1 d / 2 - 1))``.

    Parameters
    ----------
    means : array_like, shape (K, 2)
        Means at ``t = 0`` (length).
    covs : array_like, shape (K, 2, 2)
        Covariances at ``t = 0`` (length squared), symmetric positive definite.
    weights : array_like, shape (K,)
        Masses of the components, >= 0.
    velocities : array_like, shape (K, 2), optional
        Drift of each mean (length/s); default 0.
    radii, angular_rates, phases : array_like, shape (K,), optional
        Circular motion of each mean (length, rad/s, rad); default 0.
    growth : array_like, shape (K,), optional
        Rate of ``s_k`` (1/s); default 0.
    base : float, optional
        Constant floor (>= 0).
    rtol : float, optional
        The snapshots' quadrature tolerance (:class:`~coverage_ctrl.GaussianMixture`).
    degree, refine : int or None, optional
        A fixed rule for the snapshots instead of the adaptive one (:class:`~coverage_ctrl.GaussianMixture`;
        :func:`centroid_rate` then integrates ``d phi / dt`` with the same rule): the same nodes for a cell
        whatever the other cells (the verifier's distributedness cases use it). Default: adaptive.

    Examples
    --------
    One Gaussian moving right at 1 length/s and spreading: at ``t = 1`` its mean is at 1 and its
    covariance doubled.

    >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], velocities=[[1.0, 0.0]], growth=[1.0])
    >>> snap = g.at(1.0)
    >>> snap.means.tolist(), snap.covs[0].tolist()
    ([[1.0, 0.0]], [[2.0, 0.0], [0.0, 2.0]])
    >>> float(g.rate_values(np.array([[1.0, 0.0]]), 1.0)[0].round(6))   # at the mean: -s'/s N
    -0.039789
    """

    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    weights: NDArray[np.float64]
    velocities: NDArray[np.float64] | None = None
    radii: NDArray[np.float64] | None = None
    angular_rates: NDArray[np.float64] | None = None
    phases: NDArray[np.float64] | None = None
    growth: NDArray[np.float64] | None = None
    base: float = 0.0
    rtol: float = 1e-10
    degree: int | None = None
    refine: int | None = None

    def __post_init__(self) -> None:
        first = GaussianMixture(self.means, self.covs, self.weights, base=self.base, rtol=self.rtol,
                                degree=self.degree, refine=self.refine)  # validates
        k = len(first.means)
        object.__setattr__(self, "means", first.means)
        object.__setattr__(self, "covs", first.covs)
        object.__setattr__(self, "weights", first.weights)
        for name, shape in (("velocities", (2,)), ("radii", ()), ("angular_rates", ()), ("phases", ()),
                            ("growth", ())):
            arr = _per_component(name, getattr(self, name), k, shape)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "_first", first)
        # the snapshots of this density, by time (found by an attack: a class-level lru_cache validated t only on a
        # miss, so at(True) after at(1.0) returned the t = 1 snapshot, and it kept 64 densities alive)
        object.__setattr__(self, "_snapshots", {})

    @property
    def life(self) -> float:
        """The first time at which a covariance scale ``1 + growth_k t`` reaches 0 (s); ``inf`` if none shrinks.

        Examples
        --------
        >>> MovingGaussianMixture([[0, 0], [1, 1]], [np.eye(2)] * 2, [1.0, 1.0], growth=[-0.5, 2.0]).life
        2.0
        """
        shrinking = self.growth[self.growth < 0]
        if not len(shrinking):
            return math.inf
        with np.errstate(over="ignore"):  # a growth of -5e-324 lives for ever (inf), not a warning
            return float(np.min(-1.0 / shrinking))

    def _scale(self, t: float) -> NDArray[np.float64]:
        s = 1.0 + self.growth * t
        if not np.all(s > 0):
            k = int(np.flatnonzero(~(s > 0))[0])
            raise ValueError(f"t={t!r} s is outside the density's life: component {k}'s covariance scale "
                             f"1 + growth t = {float(s[k])!r} must be > 0 (growth {float(self.growth[k])!r} 1/s)")
        return s

    def mean_at(self, t: float) -> NDArray[np.float64]:
        """The means at time ``t``, shape (K, 2).

        Examples
        --------
        >>> g = MovingGaussianMixture([[1.0, 0.0]], [np.eye(2)], [1.0], radii=[1.0], angular_rates=[np.pi])
        >>> g.mean_at(1.0).round(12).tolist()   # half a turn of a circle of radius 1 about (0, 0)
        [[-1.0, 0.0]]
        """
        t = _time(t)
        ang = self.angular_rates * t + self.phases
        circle = np.column_stack([np.cos(ang) - np.cos(self.phases), np.sin(ang) - np.sin(self.phases)])
        return self.means + self.velocities * t + self.radii[:, None] * circle

    def mean_rate(self, t: float) -> NDArray[np.float64]:
        """``d m_k / dt`` at time ``t``, shape (K, 2) (length/s).

        Examples
        --------
        >>> g = MovingGaussianMixture([[1.0, 0.0]], [np.eye(2)], [1.0], radii=[1.0], angular_rates=[2.0])
        >>> g.mean_rate(0.0).tolist()
        [[0.0, 2.0]]
        """
        t = _time(t)
        ang = self.angular_rates * t + self.phases
        spin = (self.radii * self.angular_rates)[:, None] * np.column_stack([-np.sin(ang), np.cos(ang)])
        return self.velocities + spin

    def at(self, t: float) -> GaussianMixture:
        """The static mixture at time ``t`` (same ``base`` and ``rtol``).

        Examples
        --------
        >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], growth=[-1.0])
        >>> float(g.at(0.5).covs[0, 0, 0])
        0.5
        >>> try:
        ...     g.at(1.0)
        ... except ValueError as exc:
        ...     print(str(exc).split(": ")[1])
        component 0's covariance scale 1 + growth t = 0.0 must be > 0 (growth -1.0 1/s)
        """
        t = _time(t)
        cache: dict[float, GaussianMixture] = self._snapshots  # type: ignore[attr-defined]
        snap = cache.get(t)
        if snap is None:
            s = self._scale(t)
            snap = GaussianMixture(self.mean_at(t), self.covs * s[:, None, None], self.weights, base=self.base,
                                   rtol=self.rtol, degree=self.degree, refine=self.refine)
            if len(cache) >= SNAPSHOT_CACHE:
                cache.pop(next(iter(cache)))  # the oldest
            cache[t] = snap
        return snap

    def _rate_terms(self, t: float) -> tuple[GaussianMixture, NDArray[np.float64], NDArray[np.float64]]:
        snap = self.at(t)
        s = self._scale(t)
        return snap, self.mean_rate(t), self.growth / s  # snapshot, m', s'/s

    def rate_values(self, q: NDArray[np.float64], t: float) -> NDArray[np.float64]:
        """``d phi / dt`` at the points ``q`` (M, 2), shape (M,).

        Examples
        --------
        >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], velocities=[[1.0, 0.0]])
        >>> q = np.array([[0.5, 0.0], [-0.5, 0.0]])
        >>> r = g.rate_values(q, 0.0)
        >>> bool(r[0] > 0 > r[1])    # ahead of the moving mean the density grows, behind it falls
        True
        """
        q = as_points("q", q)
        return self._rate(_time(t), q[:, 0], q[:, 1], 0.0, 0.0)

    def _rate(self, t: float, x: NDArray[np.float64], y: NDArray[np.float64], ox: NDArray[np.float64] | float,
              oy: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """``d phi / dt`` at ``(ox + x, oy + y)`` (broadcast), offsets taken relative to ``ox, oy`` as
        :meth:`GaussianMixture._values` does."""
        snap, mdot, srate = self._rate_terms(t)
        out = np.zeros(np.broadcast_shapes(np.shape(x), np.shape(ox)))
        for (mx, my), ((a, b), (_, c)), lk, (vx, vy), g in zip(snap.means, snap._inv, snap._log_norm, mdot, srate,
                                                                strict=True):
            dx, dy = (ox - mx) + x, (oy - my) + y
            quad = a * dx * dx + (2 * b) * dx * dy + c * dy * dy
            drift = (a * dx + b * dy) * vx + (b * dx + c * dy) * vy  # d^T S^-1 m'
            out += np.exp(lk - 0.5 * quad) * (drift + g * (0.5 * quad - 1.0))
        return out


class SnapshotArrays(NamedTuple):
    """The kernel's arrays of many moving mixtures' snapshots at one time (:meth:`MovingMixtureStack.at`), as
    :func:`~coverage_ctrl.geometry._mixture_jit.mixture_arrays` gives them for one snapshot, stacked over the
    mixtures and padded to ``K`` components (padding: ``log_norm = -inf``).

    Examples
    --------
    >>> g = MovingGaussianMixture([[0.0, 0.0]], [4.0 * np.eye(2)], [1.0], growth=[1.0])
    >>> MovingMixtureStack.of([g]).at(1.0).sigma.tolist()   # the covariance doubled: sqrt(8)
    [[2.8284271247461903]]
    """

    means: NDArray[np.float64]  #: (P, K, 2)
    inv: NDArray[np.float64]  #: (P, K, 4)
    log_norm: NDArray[np.float64]  #: (P, K)
    sigma: NDArray[np.float64]  #: (P, K)


@dataclass(frozen=True, eq=False)
class MovingMixtureStack:
    """Many adaptive :class:`MovingGaussianMixture` (one per run of a batch), their snapshots' kernel arrays at
    any time in one vectorised evaluation: what ``mixture_arrays(density.at(t))`` gives each, bit for bit (the
    same element-wise operations, and the covariances' terms from the same
    :func:`~coverage_ctrl.geometry.density._covariance_terms`), without building ``P`` snapshots a step.

    Attributes
    ----------
    means, velocities : (P, K, 2)
    covs : (P, K, 2, 2)
    weights, radii, angular_rates, phases, growth : (P, K)
        The mixtures' parameters, padded to ``K`` components (padding: weight 0, unit covariance, no motion).

    Examples
    --------
    >>> g = MovingGaussianMixture([[0.0, 0.0]], [np.eye(2)], [1.0], velocities=[[1.0, 0.0]], growth=[1.0])
    >>> h = MovingGaussianMixture([[1.0, 1.0], [2.0, 2.0]], [np.eye(2)] * 2, [1.0, 2.0])
    >>> arr = MovingMixtureStack.of([g, h]).at(1.0)
    >>> arr.means[0].tolist(), arr.inv[0, 0].tolist(), bool(np.isneginf(arr.log_norm[0, 1]))
    ([[1.0, 0.0], [0.0, 0.0]], [0.5, 0.0, 0.5, 0.7071067811865475], True)
    >>> from coverage_ctrl.geometry._mixture_jit import mixture_arrays
    >>> bool(np.array_equal(arr.inv[0, :1], mixture_arrays(g.at(1.0))[1]))  # (means, inv, log_norm, sigma, par)
    True
    """

    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    weights: NDArray[np.float64]
    velocities: NDArray[np.float64]
    radii: NDArray[np.float64]
    angular_rates: NDArray[np.float64]
    phases: NDArray[np.float64]
    growth: NDArray[np.float64]

    @classmethod
    def of(cls, densities: list[MovingGaussianMixture]) -> MovingMixtureStack:
        """Stack ``densities`` (each a :class:`MovingGaussianMixture` in adaptive mode)."""
        bad = [i for i, d in enumerate(densities) if type(d) is not MovingGaussianMixture or d.degree is not None
               or d.refine is not None]
        if bad:
            raise TypeError(f"MovingMixtureStack takes adaptive MovingGaussianMixture densities; densities[{bad[0]}] "
                            f"is a {type(densities[bad[0]]).__name__} (use its at(t))")
        P, K = len(densities), max([len(d.means) for d in densities] + [1])
        out = {"means": np.zeros((P, K, 2)), "covs": np.tile(np.eye(2), (P, K, 1, 1)), "weights": np.zeros((P, K)),
               "velocities": np.zeros((P, K, 2)), "radii": np.zeros((P, K)), "angular_rates": np.zeros((P, K)),
               "phases": np.zeros((P, K)), "growth": np.zeros((P, K))}
        for i, d in enumerate(densities):
            for name, arr in out.items():
                arr[i, :len(d.means)] = getattr(d, name)
        return cls(**out)

    def at(self, t: float) -> SnapshotArrays:
        """The snapshots' kernel arrays at time ``t`` (s); :class:`ValueError` where a covariance scale
        ``1 + growth t`` is not positive, or a snapshot's covariance is not one
        :class:`~coverage_ctrl.GaussianMixture` takes (its message names a component of the stack: build that
        mixture's snapshot with ``at(t)`` for its own)."""
        t = _time(t)
        s = 1.0 + self.growth * t
        if not np.all(s > 0):
            raise ValueError(f"t={t!r} s is outside a density's life: a covariance scale 1 + growth t is "
                             f"{float(s[~(s > 0)][0])!r}")
        # MovingGaussianMixture.mean_at and .at, element-wise over the stack
        ang = self.angular_rates * t + self.phases
        circle = np.stack([np.cos(ang) - np.cos(self.phases), np.sin(ang) - np.sin(self.phases)], axis=-1)
        means = self.means + self.velocities * t + self.radii[..., None] * circle
        covs = self.covs * s[..., None, None]
        P, K = self.weights.shape
        inv, log_det, eig = _covariance_terms(covs.reshape(P * K, 2, 2))
        return SnapshotArrays(means=np.ascontiguousarray(means),
                              inv=kernel_inverse(inv.reshape(P, K, 2, 2), covs),
                              log_norm=_log_norm(self.weights, log_det.reshape(P, K)),
                              sigma=np.sqrt(eig[:, 0]).reshape(P, K))


@dataclass(frozen=True, eq=False)
class MovingFunctionDensity:
    """Any vectorised ``phi(q, t)`` with its time derivative ``phi_t(q, t)``, integrated with the
    stated fixed rule (``degree``, ``refine``) of :class:`~coverage_ctrl.FunctionDensity` on every
    fan triangle, for ``phi`` and ``phi_t`` alike.

    Parameters
    ----------
    phi, phi_t : callable
        ``(q: (M, 2), t: float) -> (M,)``; ``phi`` finite and >= 0 on the region.
    degree, refine : int, optional
        The quadrature (exact for ``phi`` a polynomial of degree ``degree - 2`` in ``q``).

    Examples
    --------
    >>> d = MovingFunctionDensity(lambda q, t: 1.0 + t * q[:, 0], lambda q, t: q[:, 0], degree=3)
    >>> d.at(2.0)(np.array([[1.0, 0.0]])), d.rate_values(np.array([[1.0, 0.0]]), 2.0)
    (array([3.]), array([1.]))
    """

    phi: Callable[[NDArray[np.float64], float], ArrayLike]
    phi_t: Callable[[NDArray[np.float64], float], ArrayLike]
    degree: int = 8
    refine: int = 0

    def __post_init__(self) -> None:
        for name in ("phi", "phi_t"):
            if not callable(getattr(self, name)):
                raise ValueError(f"{name} must be callable (q, t) -> values; got {type(getattr(self, name)).__name__}")
        _check_quadrature(self.degree, self.refine)

    def at(self, t: float) -> FunctionDensity:
        """The static density ``q -> phi(q, t)`` with the same rule.

        Examples
        --------
        >>> MovingFunctionDensity(lambda q, t: 1.0 + 0 * q[:, 0], lambda q, t: 0 * q[:, 0]).at(1.0).degree
        8
        """
        return FunctionDensity(functools.partial(_call_at, self.phi, _time(t)), degree=self.degree,
                               refine=self.refine)

    def rate_values(self, q: NDArray[np.float64], t: float) -> NDArray[np.float64]:
        """``phi_t(q, t)`` as a float array of shape (M,) (a ``ValueError`` for any other shape).

        Examples
        --------
        >>> MovingFunctionDensity(lambda q, t: q[:, 0] ** 2, lambda q, t: 0 * q[:, 0]).rate_values(np.ones((2, 2)), 0.0)
        array([0., 0.])
        """
        q = as_points("q", q)
        out = self.phi_t(q, _time(t))
        if np.iscomplexobj(out):
            raise ValueError(f"phi_t must return real values; it returned {np.asarray(out).dtype}")
        out = np.asarray(out, dtype=float)
        if out.shape != (len(q),):  # found by an attack: the message named phi
            raise ValueError(f"phi_t must map points of shape (M, 2) to values of shape (M,); it returned shape "
                             f"{out.shape} for M = {len(q)}")
        return out


def _call_at(fn: Callable[[NDArray[np.float64], float], ArrayLike], t: float, q: NDArray[np.float64]) -> ArrayLike:
    return fn(q, t)


class CentroidRate(NamedTuple):
    """The rates of the cells' integrals at fixed generators.

    Attributes
    ----------
    mass_rate : ndarray, shape (N,)
        ``dM_i / dt`` (mass / s).
    first_rate : ndarray, shape (N, 2)
        ``d/dt int_{V_i} (q - z_i) phi`` (mass length / s).
    centroid_rate : ndarray, shape (N, 2)
        ``dC_i / dt`` (length / s).

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> g = MovingGaussianMixture([[0.5, 0.5]], [0.01 * np.eye(2)], [1.0], growth=[1.0], base=0.1)
    >>> r = centroid_rate(tessellate([(0.5, 0.5)], Region.rectangle(0, 0, 1, 1), g.at(0.0)), g, 0.0)
    >>> r._fields, bool(abs(r.mass_rate[0]) < 1e-3), r.centroid_rate.round(12).tolist()   # spreads, stays put
    (('mass_rate', 'first_rate', 'centroid_rate'), True, [[0.0, 0.0]])
    """

    mass_rate: NDArray[np.float64]
    first_rate: NDArray[np.float64]
    centroid_rate: NDArray[np.float64]


def centroid_rate(tess: Tessellation, density: Any, t: float) -> CentroidRate:
    """``dM/dt`` and ``dC/dt`` of every cell of ``tess`` (made with ``density_at(density, t)``).

    The integrals of ``d phi / dt`` use the quadrature of the masses and centroids: for a
    :class:`MovingGaussianMixture`, the adaptive rule's own nodes (chosen for ``phi``); for a
    :class:`MovingFunctionDensity`, its fixed rule. The masses are recomputed on the way and
    compared with ``tess.mass``: a tessellation made with another density or time is refused.

    Parameters
    ----------
    tess : Tessellation
        The partition at time ``t``.
    density : Density or TimeVaryingDensity
        A static density gives zeros.
    t : float
        Time (s).

    Raises
    ------
    ValueError
        ``tess``'s masses are not ``density.at(t)``'s (relative difference above :data:`MASS_CHECK_RTOL`).

    Examples
    --------
    One cell, the unit square, a Gaussian moving right at speed 1 from its middle: the centroid
    starts moving right at nearly the same speed (all but a sliver of the mass is inside).

    >>> from coverage_ctrl import Region, tessellate
    >>> g = MovingGaussianMixture([[0.5, 0.5]], [0.001 * np.eye(2)], [1.0], velocities=[[1.0, 0.0]], base=1e-9)
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> r = centroid_rate(tessellate([(0.3, 0.3)], sq, g.at(0.0)), g, 0.0)
    >>> r.centroid_rate.round(6).tolist()
    [[1.0, 0.0]]
    """
    n = tess.n
    if not is_moving(density):
        return CentroidRate(np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2)))
    t = _time(t)
    z, cell = tess.points, tess.segment_cell
    p, q = tess.segment[:, 0] - z[cell], tess.segment[:, 1] - z[cell]
    snap = density.at(t)
    if isinstance(snap, GaussianMixture) and snap.adaptive:  # the adaptive rule's own nodes
        rate = (functools.partial(density._rate, t) if isinstance(density, MovingGaussianMixture)
                else functools.partial(_absolute_rate, density, t))
        sums = fan_moments(z, cell, p, q, snap, n, rate=rate)
        m_t, s_t, mr_t, sr_t = sums.mass, sums.first, sums.mass_rate, sums.first_rate
    else:
        m_t, s_t, mr_t, sr_t = _fixed_rule_sums(z, cell, p, q, density, snap, t)
    mass, first, mass_rate, first_rate = (_per_cell(cell, a, n) for a in (m_t, s_t, mr_t, sr_t))
    bad = ~(np.isfinite(mass_rate) & np.isfinite(first_rate).all(axis=1))
    if bad.any():  # found by an attack: a phi_t of NaN came back as NaN rates and blamed the controller
        raise DensityError(f"the density's d phi / dt is not finite at t={t!r} s in the cells of agents "
                           f"{describe_indices(np.flatnonzero(bad))}", np.flatnonzero(bad))
    allowed = max(MASS_CHECK_RTOL, 4 * snap.rtol) if isinstance(snap, GaussianMixture) and snap.adaptive else \
        MASS_CHECK_RTOL
    off = np.abs(mass - tess.mass) > allowed * np.abs(tess.mass)
    if off.any():
        i = int(np.flatnonzero(off)[0])
        raise ValueError(f"tess was not made with density.at({t!r}): cell {i}'s mass is {tess.mass[i]!r}, the "
                         f"density's at that time {mass[i]!r} (tessellate(z, region, density_at(density, t)))")
    offset = first / mass[:, None]
    return CentroidRate(mass_rate, first_rate, (first_rate - offset * mass_rate[:, None]) / mass[:, None])


def _per_cell(cell: NDArray[np.intp], a: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    if a.ndim == 1:
        return np.bincount(cell, a, minlength=n)
    return np.column_stack([np.bincount(cell, a[:, k], minlength=n) for k in range(a.shape[1])])


def _absolute_rate(density: Any, t: float, x: NDArray[np.float64], y: NDArray[np.float64],
                   ox: NDArray[np.float64], oy: NDArray[np.float64]) -> NDArray[np.float64]:
    """``density.rate_values`` at ``(ox + x, oy + y)``, shaped as the nodes (for a user's density)."""
    px, py = np.broadcast_arrays(ox + x, oy + y)
    return np.asarray(density.rate_values(np.column_stack([px.ravel(), py.ravel()]), t), dtype=float).reshape(px.shape)


#: The rule for the rate of a density whose snapshot is uniform (exact polygon integrals need no rule; its rate
#: may vary in space): degree 8, as :class:`~coverage_ctrl.FunctionDensity`'s default.
UNIFORM_RATE_DEGREE = 8


def _fixed_rule_sums(z: NDArray[np.float64], cell: NDArray[np.intp], p: NDArray[np.float64],
                     q: NDArray[np.float64], density: Any, snap: Any, t: float) -> tuple[NDArray[np.float64], ...]:
    """Mass, first moment and their rates on every fan triangle, with the snapshot's fixed rule."""
    degree, refine = getattr(snap, "degree", None), getattr(snap, "refine", 0)
    if degree is None and isinstance(snap, Uniform):
        degree, refine = UNIFORM_RATE_DEGREE, 0
    if not isinstance(degree, int | np.integer) or not isinstance(refine, int | np.integer):
        raise TypeError(f"centroid_rate needs density.at(t) to be a Uniform, an adaptive GaussianMixture or a density "
                        f"with an integer quadrature degree and refine; got {type(snap).__name__} with degree "
                        f"{degree!r}, refine {refine!r}")
    bary, w = triangle_rule(int(degree), int(refine))
    loc = bary[None, :, 1, None] * p[:, None, :] + bary[None, :, 2, None] * q[:, None, :]
    nodes = (loc + z[cell][:, None, :]).reshape(-1, 2)
    area = 0.5 * (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    weight = area[:, None] * w[None, :]
    phi = density_values(snap, nodes).reshape(len(p), -1) * weight
    rate = density.rate_values(nodes, t).reshape(len(p), -1) * weight
    return (phi.sum(1), np.einsum("tp,tpc->tc", phi, loc), rate.sum(1), np.einsum("tp,tpc->tc", rate, loc))

