"""Density functions ``phi(q)`` that weight the coverage cost.

A density is any object with ``__call__(q: (n, 2)) -> (n,)`` (vectorised, finite,
non-negative) and the attributes ``degree`` and ``refine`` that set the quadrature
used on Voronoi cells (see :mod:`coverage_ctrl.geometry.quadrature`). :class:`Uniform` is
special: cell integrals then use exact polygon formulas and ``degree`` is ``None``. So is a
:class:`GaussianMixture` with ``degree`` and ``refine`` None (its default): the rule is then
chosen per fan triangle against its ``rtol`` (see the class).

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

from .._common.validation import as_points, check_finite
from .quadrature import MAX_DEGREE, MAX_REFINE, check_rule_args, gaussian_rule_points

__all__ = ["MAX_DENSITY_DEGREE", "MAX_DENSITY_REFINE", "MAX_RTOL", "MIN_RTOL", "Density",
           "FunctionDensity", "GaussianMixture", "Uniform",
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
#: (:func:`coverage_ctrl.geometry.quadrature.check_rule_args` documents why it is narrower).
MAX_DENSITY_DEGREE = MAX_DEGREE - 20
MAX_DENSITY_REFINE = MAX_REFINE - 1
#: The range of :class:`GaussianMixture`'s ``rtol`` (below 1e-15 only rounding is left to bound).
MIN_RTOL, MAX_RTOL = 1e-15, 1e-2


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


def _two_product(x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``x y`` and its rounding error, exactly (Dekker's product; finite, not overflowing inputs)."""
    def split(v):
        t = 134217729.0 * v  # 2^27 + 1
        hi = t - (t - v)
        return hi, v - hi

    p = x * y
    (xh, xl), (yh, yl) = split(x), split(y)
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


def _covariance_terms(covs: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Each ``2 x 2`` covariance's inverse ``(K, 2, 2)``, log-determinant ``(K,)`` and eigenvalues ``(K, 2)``
    (ascending), to a few ulps however ill-conditioned; ``ValueError`` naming the first component that is not
    symmetric (to ``1e-9`` of its largest entry), not positive definite, or whose determinant or inverse is not
    a normal float.

    The determinant ``a c - b^2`` is computed with error-free products, the inverse as the adjugate over it and
    the smaller eigenvalue as the determinant over the larger one: found by an attack, ``np.linalg.inv`` and
    ``det`` lost ``cond eps`` (a rotated covariance of eigenvalues 1e-3 and 1e-17 integrated to 0.9959 over the
    plane, silently).

    Examples
    --------
    >>> inv, log_det, eig = _covariance_terms(np.array([[[4.0, 0.0], [0.0, 1.0]]]))
    >>> inv[0].tolist(), float(np.exp(log_det[0])), eig[0].tolist()
    ([[0.25, -0.0], [-0.0, 1.0]], 4.0, [1.0, 4.0])
    """
    skew = np.abs(covs[:, 0, 1] - covs[:, 1, 0])
    bad = np.flatnonzero(skew > 1e-9 * np.abs(covs).max(axis=(1, 2)))
    if bad.size:
        raise ValueError(f"covs must be symmetric; covs[{int(bad[0])}] = {covs[bad[0]].tolist()}")
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        # scaled by a power of 2 (exact) so that the products neither overflow nor lose digits as subnormals
        scale = np.exp2(np.floor(np.log2(np.maximum(np.abs(covs).max(axis=(1, 2)), np.finfo(float).tiny))))
        a, c = covs[:, 0, 0] / scale, covs[:, 1, 1] / scale
        b = 0.5 * (covs[:, 0, 1] + covs[:, 1, 0]) / scale
        p1, e1 = _two_product(a, c)
        p2, e2 = _two_product(b, b)
        det = (p1 - p2) + (e1 - e2)  # of the scaled matrix
        big = 0.5 * (a + c) + np.hypot(0.5 * (a - c), b)
        eig = np.stack([det / big, big], axis=1) * scale[:, None]
        inv = np.stack([np.stack([c, -b], -1), np.stack([-b, a], -1)], -2) / (det * scale)[:, None, None]
        log_det = np.log(det) + 2 * np.log(scale)
    definite = (a > 0) & (det > 0)
    finite = np.isfinite(inv).all(axis=(1, 2)) & np.isfinite(eig).all(axis=1) & np.isfinite(log_det)
    bad = np.flatnonzero(~(definite & finite))  # vectorised: a batch checks every run's components each step
    if bad.size:
        k = int(bad[0])
        if not definite[k]:
            raise ValueError(f"covs[{k}] must be positive definite; eigenvalues {eig[k].tolist()}")
        raise ValueError(f"covs[{k}]'s inverse or eigenvalues are not finite floats (eigenvalues "
                         f"{eig[k].tolist()}): scale the problem's lengths")
    return inv, log_det, eig


def _log_norm(weights: NDArray[np.float64], log_det: NDArray[np.float64]) -> NDArray[np.float64]:
    """``log(w_k N_k)``, the log of each component's weight over its normalisation ``2 pi sqrt(det)`` (any
    shape; ``-inf`` for a weight of 0)."""
    with np.errstate(divide="ignore"):
        return np.log(weights) - np.log(2 * np.pi) - 0.5 * log_det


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

    **Quadrature.** By default (``degree`` and ``refine`` both None) each fan triangle of a
    cell gets its own Stroud rule, chosen from an a-priori error bound for Gaussians
    (:func:`coverage_ctrl.geometry.quadrature.gaussian_rule_points`) against ``rtol``: with ``h`` the
    triangle's longest edge, for every component ``k`` the bound is a function of
    ``h / sigma_k`` (``sigma_k`` the square root of the smallest eigenvalue of ``cov_k``) and
    the Mahalanobis distance of the triangle's centroid from ``mean_k``, relative to the
    component's value there; the tolerance of component ``k`` is ``rtol / K`` times
    ``max(phi, floor) / (w_k N_k)`` at the centroid, so a component negligible on a triangle
    asks for nothing there. ``floor`` is a tenth of a certified lower bound of the cell's mean
    density (the mass integrated so far plus, on the pieces left, their area times a lower
    bound of ``phi`` on them), so that the far side of a cell in a Gaussian's tail is not
    integrated to an accuracy relative to its own negligible density. A triangle whose bound
    needs more than 12 points per direction is split into its 4 midpoint sub-triangles, and each
    is judged again (up to 12 levels, and up to 64 pieces per fan triangle on average); the rest
    are grouped by rule and integrated with a few numpy calls per group and level. Why this
    design: the cost of a triangle is the number of its nodes, and a Gaussian's bound depends on
    only these two ratios, so small triangles in a broad Gaussian get 4 to 16 nodes where the
    former default spent 144 on every one, and triangles much larger than a narrow Gaussian are
    refined near it only. The shared edges of the centroid Jacobian
    (:func:`coverage_ctrl.centroid_jacobian`) are treated alike with Gauss-Legendre rules,
    halving pieces that need more than 16 points, the floor a tenth of the smaller mean density
    ``M / A`` of the edge's two cells.

    **Accuracy contract** (adaptive mode). For every piece ``T`` of a cell, with ``phi_T`` the
    density at its centroid, the bound keeps the quadrature error of ``int_T phi``,
    ``int_T phi (q - z)`` and ``int_T phi |q - z|^2`` (``z`` the cell's agent) below
    ``rtol |T| max(phi_T, floor)`` times ``1``, ``h`` and ``h^2``. Summed over a cell of mass
    ``M`` and diameter ``D_i``: its mass is within about ``rtol M`` (``sum_T |T| phi_T`` is the
    midpoint estimate of ``M`` on pieces small against the Gaussians; the floor adds at most
    ``0.1 rtol M``), its centroid within about ``rtol D_i`` and its second moment about the agent
    within about ``rtol M D_i^2``; a Jacobian edge integral likewise, relative to the edge's
    length times the density there. The bound is the Bernstein-ellipse bound of Gauss rules
    (a theorem on a segment), carried over to the triangle's conical product rule as a model:
    it asked for enough points on all 649 random triangles of
    ``tests/test_gaussian_quadrature.py``, whose cells (widths 1e-3 to 10 of the region, narrow
    Gaussians on a wall, an edge and a vertex, mixtures) meet ``rtol`` with errors of 1e-13 or
    less at the default. Where the split limit is reached (30 levels, or 64 pieces per fan
    triangle plus 65 536; on Jacobian edges 40 levels) and the largest rule (30 points per
    direction) does not meet its bound either, :class:`~coverage_ctrl.DensityError` is raised:
    never a result off by more than ``rtol`` silently (found, before: a Gaussian of width 1e-3
    between two agents of the unit square, masses 1.7e-6 off). With ``base`` 0 this happens for
    a Gaussian narrower than about 1e-3 of its cells, whose cells' masses the quadrature cannot
    bound from below until it has resolved the peak; a small ``base`` (1e-6) avoids it (tested
    down to a width of 1e-7). Not bounded: rounding, about ``1e-15`` of a cell's mass times
    ``max(1, c / sigma)`` for coordinates ``c`` relative to the cell's agent (node positions are
    rounded by ``eps c``; 2e-9 for a width of 1e-9 at ``c = 0.25``), the floor for ``rtol``;
    each term's exponent, rounded by ``eps`` times its size: ``|log(w_k N_k)|`` (about 690 eps,
    1.5e-13, for a weight of 1e-300: above ``rtol`` = 1e-13, found by an attack) and ``q / 2``
    (about 310 eps, 7e-14, for a cell 25 standard deviations out);
    and what is derived by differences, e.g. the cost ``H`` of a cell is accurate to
    ``rtol M D_i^2``, not relative. The Gaussians are evaluated relative to the agents
    (``(z - mean) + x``), so a region far from the origin loses nothing, and each term as
    ``exp(log(w_k N_k) - q / 2)``, so a large weight does not lose a tail that ``exp`` alone
    underflows.

    **Fixed mode.** Passing ``degree`` or ``refine`` (the other defaults to the former default,
    10 or 1) uses that one rule on every fan triangle, exactly as before ``rtol`` existed
    (``rtol`` is then unused); ``degree=10, refine=1`` was the default (144 nodes per triangle,
    about 40x a uniform density's cost at N = 1000, and a Gaussian of width 1e-2 in a unit square
    badly off, see the example).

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
        A fixed quadrature on each fan triangle of a cell (see module docstring); default None
        (both): the adaptive rule above.
    rtol : float, optional
        The adaptive rule's tolerance, in ``[1e-15, 1e-2]``; default 1e-10.

    Examples
    --------
    >>> g = GaussianMixture([[0, 0]], [np.eye(2)], [1.0])
    >>> round(float(g(np.zeros((1, 2)))[0]), 6)   # 1 / (2 pi)
    0.159155
    >>> g.adaptive, GaussianMixture([[0, 0]], [np.eye(2)], [1.0], degree=8).refine
    (True, 1)

    A Gaussian of width 0.01 in the unit square, all its mass inside, one agent: the adaptive rule
    gets the mass to 1e-10, the former default (``degree=10, refine=1``) finds 2e-4 of it.

    >>> from coverage_ctrl import Region, tessellate
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> narrow = GaussianMixture([[0.5, 0.5]], [1e-4 * np.eye(2)], [1.0])
    >>> bool(abs(tessellate([(0.2, 0.3)], sq, narrow).mass[0] - 1) < 1e-10)
    True
    >>> old = GaussianMixture([[0.5, 0.5]], [1e-4 * np.eye(2)], [1.0], degree=10, refine=1)
    >>> float(tessellate([(0.2, 0.3)], sq, old).mass[0].round(5))
    0.00019
    """

    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    weights: NDArray[np.float64]
    base: float = 0.0
    degree: int | None = None
    refine: int | None = None
    rtol: float = 1e-10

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
        inv, log_det, eig = _covariance_terms(covs)
        if not (np.isfinite(self.base) and self.base >= 0):
            raise ValueError(f"base must be finite and >= 0; got {self.base!r}")
        if not (isinstance(self.rtol, float | int | np.floating) and MIN_RTOL <= self.rtol <= MAX_RTOL):
            raise ValueError(f"rtol must be a number in [{MIN_RTOL:g}, {MAX_RTOL:g}]; got {self.rtol!r}")
        if self.degree is not None or self.refine is not None:  # fixed mode, the former defaults filled in
            object.__setattr__(self, "degree", 10 if self.degree is None else self.degree)
            object.__setattr__(self, "refine", 1 if self.refine is None else self.refine)
            _check_quadrature(self.degree, self.refine)
        log_norm = _log_norm(weights, log_det)
        with np.errstate(over="ignore"):
            norm = np.exp(log_norm)
        if not np.all(np.isfinite(norm)):  # the quadrature's DensityError check is skipped in adaptive mode
            bad = int(np.flatnonzero(~np.isfinite(norm))[0])
            raise ValueError(f"covs[{bad}] is too small: its Gaussian's peak overflows (determinant "
                             f"{float(np.exp(log_det[bad]))!r}); scale the problem's lengths")
        sigma = np.sqrt(eig[:, 0])
        for name, val in (("means", means), ("covs", covs), ("weights", weights),
                          ("_inv", inv), ("_norm", norm), ("_sigma", sigma), ("_log_norm", log_norm)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    @property
    def adaptive(self) -> bool:
        """Whether the rule is chosen per fan triangle against ``rtol`` (``degree`` and ``refine`` None).

        Examples
        --------
        >>> GaussianMixture([[0, 0]], [np.eye(2)], [1.0], degree=10, refine=1).adaptive
        False
        """
        return self.degree is None and self.refine is None

    def __call__(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        d = np.asarray(q, dtype=float)[:, None, :] - self.means[None, :, :]  # (n, K, 2)
        quad = np.einsum("nki,kij,nkj->nk", d, self._inv, d)
        return self.base + np.exp(-0.5 * quad) @ self._norm

    def _values(self, x: NDArray[np.float64], y: NDArray[np.float64], ox: NDArray[np.float64] | float = 0.0,
                oy: NDArray[np.float64] | float = 0.0) -> NDArray[np.float64]:
        """``self`` at the points ``(ox + x, oy + y)`` (broadcast), to rounding, a few times faster.

        The offset from each mean is ``(ox - mean) + x``: relative to the origins ``ox, oy`` (the
        agents), so that a region far from the origin loses nothing (found: a Gaussian of width 0.01
        at 1e8 evaluated at absolute nodes, each rounded by 1.5e-8, had its mass 2.3e-8 off). Each
        term is ``exp(log(w_k N_k) - q / 2)``: a weight of 1e100 no longer multiplies a tail value
        that already underflowed (found: a cell of mass 3.7e-250 came out 0).
        """
        out = np.full(np.broadcast_shapes(np.shape(x), np.shape(ox)), float(self.base))
        for (mx, my), ((a, b), (_, c)), lk in zip(self.means, self._inv, self._log_norm, strict=True):
            dx, dy = (ox - mx) + x, (oy - my) + y
            out += np.exp(lk - 0.5 * (a * dx * dx + (2 * b) * dx * dy + c * dy * dy))
        return out

    def _log_terms(self, centre: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Squared Mahalanobis distances (T, K), ``log w_k N_k`` (T, K) and ``log phi`` (T,) at ``centre``."""
        dx = centre[:, None, 0] - self.means[None, :, 0]  # (T, K)
        dy = centre[:, None, 1] - self.means[None, :, 1]
        inv = self._inv
        delta2 = inv[:, 0, 0] * dx * dx + 2 * inv[:, 0, 1] * dx * dy + inv[:, 1, 1] * dy * dy
        log_k = self._log_norm - 0.5 * delta2
        with np.errstate(divide="ignore"):
            log_phi = np.logaddexp(np.log(self.base), np.logaddexp.reduce(log_k, axis=1))
        return delta2, log_k, log_phi

    def _lower_bound(self, terms: tuple[NDArray[np.float64], ...], radius: NDArray[np.float64]
                     ) -> NDArray[np.float64]:
        """A certified lower bound of ``phi`` within ``radius`` of centres with these ``_log_terms``
        (``|x - mean|_S <= delta + radius / sigma`` by the triangle inequality in the Mahalanobis norm)."""
        delta2 = terms[0]
        far = np.sqrt(delta2) + radius[:, None] / self._sigma
        return self.base + np.exp(-0.5 * far**2) @ self._norm

    def _upper_bound(self, terms: tuple[NDArray[np.float64], ...], radius: NDArray[np.float64]
                     ) -> NDArray[np.float64]:
        """A certified upper bound of ``phi`` within ``radius`` of centres with these ``_log_terms``
        (``|x - mean|_S >= delta - radius / sigma``, as in :meth:`_lower_bound`)."""
        near = np.maximum(np.sqrt(terms[0]) - radius[:, None] / self._sigma, 0.0)
        return self.base + np.exp(self._log_norm - 0.5 * near**2).sum(axis=1)

    def _rule_points(self, terms: tuple[NDArray[np.float64], ...], h: NDArray[np.float64],
                     log_floor: NDArray[np.float64] | float = -np.inf) -> NDArray[np.intp]:
        """Gauss points per direction (>= 2) that elements of size ``h`` need, at centres with these
        ``_log_terms``: the error of each component's part kept below ``rtol / K`` times
        ``max(phi(centre), exp(log_floor))`` (see the class docstring and
        :func:`~coverage_ctrl.geometry.quadrature.gaussian_rule_points`)."""
        delta2, log_k, log_phi = terms
        log_ref = np.maximum(log_phi, log_floor)
        with np.errstate(invalid="ignore"):  # -inf - -inf: a component and the reference both underflow
            share = np.where(np.isfinite(log_k), log_k - log_ref[:, None], -np.inf)  # log of w_k N_k / ref
        log_tol = np.log(self.rtol / len(self.means)) - share
        need = gaussian_rule_points(h[:, None] / self._sigma, np.sqrt(delta2), log_tol)  # h: a half-length
        return np.maximum(need.max(axis=1), 2)  # >= 2: a constant times a quadratic is then exact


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
