"""Quadrature rules on triangles and segments, built from Gauss rules (no tables).

Triangle rules are Stroud conical products: the reference triangle
``{(x, y) : x, y >= 0, x + y <= 1}`` is the image of the unit square under
``(s, t) -> (s, t (1 - s))``, whose Jacobian ``(1 - s)`` is absorbed by a
Gauss-Jacobi rule in ``s``. With ``n`` points per direction the rule integrates
every polynomial of total degree ``<= 2 n - 1`` exactly. Refinement splits the
triangle into ``4 ** refine`` similar triangles and applies the rule on each, so
the error of a smooth integrand falls like ``h ** (degree + 1)``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import roots_jacobi, roots_legendre

__all__ = ["MAX_DEGREE", "MAX_REFINE", "check_rule_args", "gaussian_rule_points", "segment_rule", "triangle_rule"]

#: The largest degree and refinement a rule is built for (Gauss rules of up to 31 points; 4**6 sub-triangles).
MAX_DEGREE = 60
MAX_REFINE = 6


def check_rule_args(degree: object, refine: object, *, min_degree: int = 0, max_degree: int = MAX_DEGREE,
                    max_refine: int = MAX_REFINE) -> None:
    """The one check of quadrature arguments: ``degree`` and ``refine`` integers in range.

    The rules accept ``[0, MAX_DEGREE]`` and ``[0, MAX_REFINE]``; a density
    (:mod:`coverage_ctrl.geometry.density`) narrows this to ``[2, MAX_DEGREE - 20]`` and
    ``[0, MAX_REFINE - 1]``, leaving headroom for the ``degree + 2`` edge rule of the
    centroid Jacobian and keeping a cell's quadrature affordable.

    Parameters
    ----------
    degree, refine : int
        The arguments to check.
    min_degree, max_degree, max_refine : int, optional
        The valid ranges (default: the rules' own).

    Raises
    ------
    ValueError
        Naming the argument, its value and the valid range.

    Examples
    --------
    >>> check_rule_args(8, 0)
    >>> check_rule_args(61, 0)
    Traceback (most recent call last):
    ...
    ValueError: degree must be an integer in [0, 60]; got 61
    """
    if not (isinstance(degree, int | np.integer) and min_degree <= degree <= max_degree):
        raise ValueError(f"degree must be an integer in [{min_degree}, {max_degree}]; got {degree!r}")
    if not (isinstance(refine, int | np.integer) and 0 <= refine <= max_refine):
        raise ValueError(f"refine must be an integer in [0, {max_refine}]; got {refine!r}")


@lru_cache(maxsize=64)
def segment_rule(degree: int, refine: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gauss-Legendre rule on ``[0, 1]`` exact for polynomials of degree ``<= degree``.

    Parameters
    ----------
    degree : int
        Polynomial degree integrated exactly (per sub-interval).
    refine : int, optional
        Split ``[0, 1]`` into ``2 ** refine`` equal pieces (composite rule).

    Returns
    -------
    t : ndarray, shape (p,)
        Nodes in ``[0, 1]``.
    w : ndarray, shape (p,)
        Weights, summing to 1.

    Examples
    --------
    >>> t, w = segment_rule(3)
    >>> float(np.sum(w * t**3))   # exact: 1/4
    0.25
    """
    check_rule_args(degree, refine)
    n = degree // 2 + 1
    x, wx = roots_legendre(n)
    t0, w0 = (x + 1) / 2, wx / 2
    k = 2**refine
    t = ((np.arange(k)[:, None] + t0[None, :]) / k).ravel()
    w = np.tile(w0 / k, k)
    t.setflags(write=False)
    w.setflags(write=False)
    return t, w


@lru_cache(maxsize=64)
def triangle_rule(degree: int, refine: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rule on the reference triangle, exact for total degree ``<= degree``.

    Parameters
    ----------
    degree : int
        Total polynomial degree integrated exactly (on each sub-triangle).
    refine : int, optional
        Number of midpoint subdivisions (``4 ** refine`` sub-triangles).

    Returns
    -------
    bary : ndarray, shape (p, 3)
        Barycentric coordinates ``(l0, l1, l2)`` of the nodes.
    w : ndarray, shape (p,)
        Weights, summing to 1 (multiply by the triangle's area).

    Examples
    --------
    >>> bary, w = triangle_rule(4)
    >>> x = bary[:, 1]
    >>> bool(np.isclose(np.sum(w * x**4), 2 * 24 / 720))   # mean of x^4 = 2 * 4! / 6!
    True
    """
    check_rule_args(degree, refine)
    n = degree // 2 + 1
    xs, ws = roots_jacobi(n, 1.0, 0.0)  # weight (1 - x) on [-1, 1]
    xt, wt = roots_legendre(n)
    s, t = (xs + 1) / 2, (xt + 1) / 2
    # int_T f = int_0^1 int_0^1 f(s, t (1 - s)) (1 - s) dt ds; Jacobi weight absorbs (1 - s).
    ws, wt = ws / 4, wt / 2
    S, Tt = np.meshgrid(s, t, indexing="ij")
    x = S.ravel()
    y = (Tt * (1 - S)).ravel()
    w = np.outer(ws, wt).ravel() * 2  # normalise: the reference triangle has area 1/2
    bary = np.column_stack([1 - x - y, x, y])
    if refine:
        sub = _subtriangles(refine)  # (k, 3, 3): barycentric corners of each sub-triangle
        bary = np.einsum("pj,kjc->kpc", bary, sub).reshape(-1, 3)
        w = np.tile(w / sub.shape[0], sub.shape[0])
    bary.setflags(write=False)
    w.setflags(write=False)
    return bary, w


def _subtriangles(refine: int) -> NDArray[np.float64]:
    """Barycentric corners of the ``4 ** refine`` midpoint-subdivision triangles."""
    tris = np.eye(3)[None, :, :]
    for _ in range(refine):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tris = np.concatenate(
            [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (bc, ca, ab))]
        )
    return tris


#: The Bernstein-ellipse parameters over which :func:`gaussian_rule_points` minimises its bound.
_RHO = np.geomspace(1.02, 400.0, 16)
_RHO_EXPONENT = (0.5 * ((_RHO - 1 / _RHO) / 2) ** 2, (_RHO + 1 / _RHO) / 2)
_RHO_CONST = -np.log(_RHO**2 - 1) + 2 * np.log(1 + (_RHO + 1 / _RHO) / 2) + np.log(2 * 64 / 15)
_RHO_LOG2 = 2 * np.log(_RHO)


def gaussian_rule_points(tau: ArrayLike, delta: ArrayLike, log_tol: ArrayLike) -> NDArray[np.intp]:
    """Gauss points per direction that an a-priori bound asks for a Gaussian times a quadratic.

    The integrand is ``exp(-|x - mu|_S^2 / 2) r(x)`` (``|.|_S`` the Mahalanobis norm of a
    covariance ``S`` of smallest standard deviation ``sigma``, ``r`` a polynomial of degree
    <= 2) on a segment of half-length ``a`` (or a triangle of longest edge ``2 a``), with
    ``tau = a / sigma`` and ``delta`` the Mahalanobis distance from ``mu`` of the element's
    centre ``c``. The bound is the Bernstein-ellipse bound of an ``n``-point Gauss rule
    (Trefethen, *Is Gauss quadrature better than Clenshaw-Curtis?*, SIAM Review 2008, thm. 4.5):
    ``(64 / 15) M rho^(-2 (n - 1)) / (rho^2 - 1)`` times ``a`` for an integrand bounded by ``M``
    on the ellipse ``E_rho`` about the segment. On it ``|exp(-|x - mu|_S^2 / 2)|`` is at most its
    value at ``c`` times ``exp(tau^2 s^2 / 2 + delta tau k)`` (``s, k = (rho -+ 1 / rho) / 2``;
    from ``Re (u + i v)^T P (u + i v) = u^T P u - v^T P v`` and Cauchy-Schwarz in ``P = S^-1``),
    and ``|r|`` grows by at most ``(1 + k)^2``; a factor 2 covers the two directions of a
    triangle's conical product rule. The bound is relative to ``exp(-delta^2 / 2)`` (the Gaussian
    at ``c``) times the element's measure (and ``a``, ``a^2`` for first and second moments); it
    is minimised over 16 values of ``rho`` in ``[1.02, 400]`` (a subset: the answer errs high).
    For a segment this is a theorem; for a triangle's conical product rule (whose map from the
    square is not affine) a model, which asked for enough points on every one of 649 random
    triangles, Gaussians and tolerances in ``tests/test_gaussian_quadrature.py`` (and on average for
    less than twice the points needed).

    Parameters
    ----------
    tau : array_like
        Element half-size ``a`` over the Gaussian's smallest standard deviation, ``>= 0``.
    delta : array_like
        Mahalanobis distance of the element's centre from the mean, ``>= 0``.
    log_tol : array_like
        Natural log of the tolerated error, relative as above (broadcast with ``tau``).

    Returns
    -------
    ndarray of int
        The smallest ``n >= 1`` the bound accepts (the rule of degree ``2 n - 1``; may exceed
        the rules' own range, which the caller then handles).

    Examples
    --------
    A triangle of longest edge a fifth of the Gaussian's width, at its mean, to 1e-10 needs
    5 points per direction (``triangle_rule(9)``); ten times larger, 9:

    >>> gaussian_rule_points([0.1, 1.0], 0.0, np.log(1e-10)).tolist()
    [5, 9]
    """
    tau, delta, log_tol = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (tau, delta, log_tol)))
    quad, lin = _RHO_EXPONENT
    num = (tau[..., None] ** 2 * quad + (delta * tau)[..., None] * lin + _RHO_CONST) - log_tol[..., None]
    need = 1 + np.ceil(np.min(num / _RHO_LOG2, axis=-1))  # rho^(-2 (n - 1)) <= tol / (the rest)
    return np.clip(np.nan_to_num(need, nan=1.0, posinf=1e6), 1, 1e6).astype(np.intp)
