"""Density functions ``phi(q)`` that weight the coverage cost.

A density is any object with ``__call__(q: (n, 2)) -> (n,)`` (vectorised, finite,
non-negative) and the attributes ``degree`` and ``refine`` that set the quadrature
used on Voronoi cells (see :mod:`coverage_ctrl.quadrature`). :class:`Uniform` is
special: cell integrals then use exact polygon formulas and ``degree`` is ``None``.

Use your own function with :class:`FunctionDensity`::

    phi = FunctionDensity(lambda q: 1.0 + q[:, 0] ** 2, degree=2)   # exact: degree 2 poly

The quadrature integrates ``phi`` times polynomials of degree up to 2 (mass,
first and second moments) on a fan of triangles per cell; it is exact when ``phi``
is a polynomial of degree ``degree - 2`` or less, and otherwise converges as the
``degree`` or ``refine`` grows (``tests/test_density.py`` shows the rate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_points, check_finite
from .quadrature import MAX_DEGREE, MAX_REFINE, check_rule_args

__all__ = ["MAX_DENSITY_DEGREE", "MAX_DENSITY_REFINE", "Density", "FunctionDensity", "GaussianMixture", "Uniform",
           "check_density", "density_values"]


@runtime_checkable
class Density(Protocol):
    """What :func:`~coverage_ctrl.tessellate` needs of a density.

    A callable on points of shape (M, 2) returning (M,) non-negative values, with the
    quadrature ``degree`` (None for exact polygon integrals of a constant) and ``refine``.

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> class Ramp:
    ...     degree, refine = 4, 0
    ...     def __call__(self, q):
    ...         return 1.0 + q[:, 0]
    >>> isinstance(Ramp(), Density)
    True
    >>> tessellate([(0.5, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1), Ramp()).mass.tolist()
    [1.5, 2.5]
    """

    degree: int | None
    refine: int

    def __call__(self, q: NDArray[np.float64]) -> NDArray[np.float64]: ...


#: A density's quadrature degree and refinement: within the rules' own range
#: (:func:`coverage_ctrl.quadrature.check_rule_args` documents why it is narrower).
MAX_DENSITY_DEGREE = MAX_DEGREE - 20
MAX_DENSITY_REFINE = MAX_REFINE - 1


def density_values(density: Density, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``density(q)`` as a float array of shape ``(len(q),)``, or a ``ValueError`` naming the density.

    Parameters
    ----------
    density : Density
        The density to evaluate.
    q : ndarray, shape (M, 2)
        The points.

    Examples
    --------
    >>> class Columns:                      # a user density returning (M, 1) instead of (M,)
    ...     degree, refine = 4, 0
    ...     def __call__(self, q):
    ...         return np.ones((len(q), 1))
    >>> try:
    ...     density_values(Columns(), np.zeros((3, 2)))
    ... except ValueError as exc:
    ...     print(str(exc).split("; ")[1])
    it returned shape (3, 1) for M = 3
    """
    out = np.asarray(density(q), dtype=float)
    if out.shape != (len(q),):
        raise ValueError(f"the density {type(density).__name__} must map points of shape (M, 2) to values of "
                         f"shape (M,); it returned shape {out.shape} for M = {len(q)}")
    return out


def check_density(name: str, density: object, probe: NDArray[np.float64]) -> None:
    """``density`` is a :class:`Density` whose output at the points ``probe`` has the right shape.

    A cheap check made once, when a scenario is built, so that a user density of the wrong
    shape is named there rather than found as a numpy broadcasting error inside a run.

    Parameters
    ----------
    name : str
        The argument's name, for messages.
    density : object
        What was passed as a density.
    probe : ndarray, shape (M, 2)
        A few points of the region (its vertices and centre, say).

    Raises
    ------
    TypeError
        ``density`` is not callable or lacks ``degree`` and ``refine``.
    ValueError
        Its output at ``probe`` does not have shape ``(M,)``.

    Examples
    --------
    >>> check_density("density", Uniform(2.0), np.zeros((4, 2)))
    >>> check_density("density", lambda q: q[:, 0], np.zeros((4, 2)))
    Traceback (most recent call last):
    ...
    TypeError: density must be a Density (callable, with degree and refine; e.g. FunctionDensity(phi)); got function
    """
    if not isinstance(density, Density):
        raise TypeError(f"{name} must be a Density (callable, with degree and refine; e.g. FunctionDensity(phi)); "
                        f"got {type(density).__name__}")
    if isinstance(density, Uniform):
        return
    try:
        density_values(density, probe)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from exc


def _check_quadrature(degree: int, refine: int) -> None:
    check_rule_args(degree, refine, min_degree=2, max_degree=MAX_DENSITY_DEGREE, max_refine=MAX_DENSITY_REFINE)


@dataclass(frozen=True)
class Uniform:
    """Constant density ``phi(q) = value`` (cell integrals are exact).

    Parameters
    ----------
    value : float, optional
        The density, finite and ``> 0``; default 1.

    Examples
    --------
    >>> Uniform(2.0)(np.zeros((3, 2)))
    array([2., 2., 2.])
    """

    value: float = 1.0
    degree: None = field(default=None, init=False)
    refine: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.value) and self.value > 0):
            raise ValueError(f"value must be finite and > 0; got {self.value!r}")

    def __call__(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full(np.shape(q)[0], float(self.value))


@dataclass(frozen=True, eq=False)
class GaussianMixture:
    """``phi(q) = base + sum_k w_k N(q; mean_k, cov_k)`` (normalised Gaussians).

    Parameters
    ----------
    means : array_like, shape (K, 2)
    covs : array_like, shape (K, 2, 2)
        Symmetric positive definite covariances (length squared).
    weights : array_like, shape (K,)
        Non-negative weights (mass of each component).
    base : float, optional
        Non-negative constant floor, which keeps every cell's mass positive.
    degree, refine : int, optional
        Quadrature on each fan triangle of a cell (see module docstring).

    Examples
    --------
    >>> g = GaussianMixture([[0, 0]], [np.eye(2)], [1.0])
    >>> round(float(g(np.zeros((1, 2)))[0]), 6)   # 1 / (2 pi)
    0.159155
    """

    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    weights: NDArray[np.float64]
    base: float = 0.0
    degree: int = 10
    refine: int = 1

    def __post_init__(self) -> None:
        means = as_points("means", self.means)
        k = len(means)
        covs = np.asarray(self.covs, dtype=float)
        weights = np.asarray(self.weights, dtype=float).ravel()
        if covs.shape != (k, 2, 2):
            raise ValueError(f"covs must have shape ({k}, 2, 2) to match means; got {covs.shape}")
        if weights.shape != (k,):
            raise ValueError(f"weights must have shape ({k},) to match means; got {weights.shape}")
        check_finite("covs", covs)
        check_finite("weights", weights[:, None])
        if np.any(weights < 0):
            raise ValueError(f"weights must be >= 0; got {weights.tolist()}")
        if not np.allclose(covs, covs.transpose(0, 2, 1)):
            raise ValueError("covs must be symmetric")
        eig = np.linalg.eigvalsh(covs)
        if np.any(eig <= 0):
            bad = int(np.flatnonzero((eig <= 0).any(axis=1))[0])
            raise ValueError(f"covs[{bad}] must be positive definite; eigenvalues {eig[bad].tolist()}")
        if not (np.isfinite(self.base) and self.base >= 0):
            raise ValueError(f"base must be finite and >= 0; got {self.base!r}")
        _check_quadrature(self.degree, self.refine)
        inv = np.linalg.inv(covs)
        norm = weights / (2 * np.pi * np.sqrt(np.linalg.det(covs)))
        for name, val in (("means", means), ("covs", covs), ("weights", weights),
                          ("_inv", inv), ("_norm", norm)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    def __call__(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        d = np.asarray(q, dtype=float)[:, None, :] - self.means[None, :, :]  # (n, K, 2)
        quad = np.einsum("nki,kij,nkj->nk", d, self._inv, d)
        return self.base + np.exp(-0.5 * quad) @ self._norm


@dataclass(frozen=True, eq=False)
class FunctionDensity:
    """Wrap any vectorised callable ``phi(q: (n, 2)) -> (n,)`` as a density.

    Parameters
    ----------
    phi : callable
        Vectorised, finite and non-negative on the region.
    degree : int
        Quadrature degree on each fan triangle (exact for polynomial ``phi`` of degree
        ``degree - 2``).
    refine : int, optional
        Midpoint subdivisions of each fan triangle.

    Examples
    --------
    >>> lin = FunctionDensity(lambda q: 1.0 + q[:, 0], degree=3)
    >>> lin(np.array([[2.0, 5.0]]))
    array([3.])
    """

    phi: Callable[[NDArray[np.float64]], ArrayLike]
    degree: int = 8
    refine: int = 0

    def __post_init__(self) -> None:
        if not callable(self.phi):
            raise ValueError(f"phi must be callable; got {type(self.phi).__name__}")
        _check_quadrature(self.degree, self.refine)

    def __call__(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.asarray(self.phi(q), dtype=float)
        if out.shape != (np.shape(q)[0],):
            raise ValueError(
                f"phi must map points of shape (n, 2) to values of shape (n,); "
                f"got {out.shape} for n = {np.shape(q)[0]}"
            )
        return out
