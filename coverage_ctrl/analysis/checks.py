"""Finite-difference references for the analytic derivatives.

These are deliberately naive (re-tessellation per perturbed coordinate, a Python
loop over agents) so that they share no code with what they check beyond
:func:`~coverage_ctrl.tessellate` itself. A fourth-order central stencil with step
``h`` has truncation error ``O((h / l)^4)``, ``l`` the smallest length scale (cell
size, barrier slack), and rounding error ``O(eps * |f| / (h |f'|))``; the default
``h = 1e-5 * diameter`` keeps both near ``1e-10`` relative unless a cell or slack is
below ``1e-3`` of the diameter. Near a change of the Voronoi topology (a neighbour
edge of length ``< h``) the function is only piecewise smooth and no stencil
converges: such configurations are skipped by the tests, not hidden.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._common.validation import as_points
from ..control.blf import blf_values, coverage_cost
from ..geometry.density import Density
from ..geometry.exact import exact_cell_moments, exact_shared_edge
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation, tessellate

__all__ = [
    "FDComparison",
    "compare",
    "exact_cell_moments",
    "exact_shared_edge",
    "fd_blf_gradient",
    "fd_centroid_jacobian",
    "fd_cost_gradient",
    "fd_jacobian",
]

#: Default central-difference step, relative to the region's diameter.
FD_RSTEP = 1e-5


@dataclass(frozen=True)
class FDComparison:
    """Analytic against finite-difference values.

    Attributes
    ----------
    error : float
        ``max |analytic - fd| / max |fd|`` (relative to the largest FD entry).
    worst : tuple of int
        Index of the entry where the absolute difference is largest.
    analytic, fd : float
        The two values at ``worst``.

    Examples
    --------
    >>> c = compare([1.0, 2.0], [1.0, 2.002])
    >>> isinstance(c, FDComparison), c.worst, c.analytic, c.fd, round(c.error, 9)
    (True, (1,), 2.0, 2.002, 0.000999001)
    """

    error: float
    worst: tuple[int, ...]
    analytic: float
    fd: float


def compare(analytic: ArrayLike, fd: ArrayLike, floor: float = 0.0) -> FDComparison:
    """Relative error of ``analytic`` against ``fd`` and where it is worst.

    The error is ``max |analytic - fd| / max(max |fd|, floor)``: ``floor`` is the quantity's
    natural scale, for derivatives that are (nearly) zero everywhere.

    >>> compare([1.0, 2.0], [1.0, 2.002]).error   # doctest: +ELLIPSIS
    0.000999...
    >>> compare([0.0], [1e-9], floor=1.0).error
    1e-09
    """
    a, f = np.asarray(analytic, dtype=float), np.asarray(fd, dtype=float)
    if a.shape != f.shape:
        raise ValueError(f"analytic and fd must have the same shape; got {a.shape} and {f.shape}")
    diff = np.abs(a - f)
    worst = np.unravel_index(int(np.argmax(diff)), diff.shape) if diff.size else ()
    scale = max(float(np.abs(f).max()) if f.size else 0.0, floor)
    err = float(diff.max() / scale) if scale > 0 else float(diff.max(initial=0.0))
    return FDComparison(err, tuple(int(i) for i in worst), float(a[worst]), float(f[worst]))


def fd_jacobian(
    fn: Callable[[Tessellation], NDArray[np.float64]],
    points: ArrayLike,
    region: Region,
    density: Density | None = None,
    h: float | None = None,
    order: int = 4,
    tessellate_fn: Callable[..., Tessellation] = tessellate,
) -> NDArray[np.float64]:
    """Central differences of ``fn(tessellate(points))`` with respect to every point.

    Parameters
    ----------
    fn : callable
        Maps a :class:`Tessellation` to an array.
    points, region, density
        As for :func:`~coverage_ctrl.tessellate`.
    h : float, optional
        Step (length units); default ``FD_RSTEP * region.diameter``.
    order : {2, 4}
        Stencil order: truncation error ``O(h^2)`` (``[f(h) - f(-h)] / 2h``) or
        ``O(h^4)`` (``[8 (f(h) - f(-h)) - (f(2h) - f(-2h))] / 12 h``). The default,
        4, keeps truncation negligible where cells or slacks are much smaller than
        the region.
    tessellate_fn : callable, optional
        Replaces :func:`~coverage_ctrl.tessellate` (to check another implementation).

    Returns
    -------
    ndarray, shape ``(*fn_shape, N, 2)``
        ``[..., k, b]`` is ``d fn / d z_k^(b)``.

    Examples
    --------
    Two agents in ``[0, 2] x [0, 1]``: the shared edge is at ``x = (z_0 + z_1) / 2``, so
    each cell's mass moves by ``+-1/2`` per unit of either agent's ``x``:

    >>> from coverage_ctrl import Region
    >>> d = fd_jacobian(lambda t: t.mass, [(0.4, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1))
    >>> d.shape, np.round(d, 6)[:, :, 0].tolist(), np.round(d, 6)[:, :, 1].tolist()
    ((2, 2, 2), [[0.5, 0.5], [-0.5, -0.5]], [[0.0, 0.0], [0.0, 0.0]])
    """
    if order not in (2, 4):
        raise ValueError(f"order must be 2 or 4; got {order!r}")
    z = as_points("points", points)
    h = FD_RSTEP * region.diameter if h is None else float(h)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be finite and > 0; got {h!r}")

    def at(k: int, b: int, step: float) -> NDArray[np.float64]:
        zs = z.copy()
        zs[k, b] += step
        return np.asarray(fn(tessellate_fn(zs, region, density)), dtype=float)

    base = np.asarray(fn(tessellate_fn(z, region, density)))
    out = np.empty((*base.shape, len(z), 2))
    for k in range(len(z)):
        for b in range(2):
            d1 = at(k, b, h) - at(k, b, -h)
            if order == 2:
                out[..., k, b] = d1 / (2 * h)
            else:
                d2 = at(k, b, 2 * h) - at(k, b, -2 * h)
                out[..., k, b] = (8 * d1 - d2) / (12 * h)
    return out


def fd_centroid_jacobian(points, region, density=None, h=None, **kw) -> NDArray[np.float64]:
    """``dC_i^(a) / dz_k^(b)`` by central differences, shape (N, N, 2, 2) like ``to_dense()``.

    Examples
    --------
    >>> from coverage_ctrl import Region, centroid_jacobian, tessellate
    >>> sq, z = Region.rectangle(0, 0, 2, 1), [(0.4, 0.5), (1.5, 0.5)]
    >>> fd = fd_centroid_jacobian(z, sq)
    >>> fd.shape, bool(compare(centroid_jacobian(tessellate(z, sq)).to_dense(), fd).error < 1e-8)
    ((2, 2, 2, 2), True)
    """
    fd = fd_jacobian(lambda t: t.centroid, points, region, density, h, **kw)  # (N, 2, N, 2)
    return fd.transpose(0, 2, 1, 3)


def fd_cost_gradient(points, region, density=None, h=None, **kw) -> NDArray[np.float64]:
    """``dH / dz_k`` by central differences, shape (N, 2).

    Examples
    --------
    >>> from coverage_ctrl import Region, coverage_cost_gradient, tessellate
    >>> sq, z = Region.rectangle(0, 0, 2, 1), [(0.4, 0.5), (1.5, 0.5)]
    >>> fd = fd_cost_gradient(z, sq)
    >>> fd.shape, bool(compare(coverage_cost_gradient(tessellate(z, sq)), fd).error < 1e-8)
    ((2, 2), True)
    """
    return fd_jacobian(lambda t: coverage_cost(t), points, region, density, h, **kw)


def fd_blf_gradient(points, region, density=None, h=None, barrier: Region | None = None, **kw):
    """``dV_i / dz_k`` by central differences, shape (N, N, 2) like ``to_dense()``.

    Examples
    --------
    >>> from coverage_ctrl import Region, blf_gradient, tessellate
    >>> sq, z = Region.rectangle(0, 0, 2, 1), [(0.4, 0.5), (1.5, 0.5)]
    >>> fd = fd_blf_gradient(z, sq)
    >>> fd.shape, bool(compare(blf_gradient(tessellate(z, sq)).to_dense(), fd).error < 1e-8)
    ((2, 2, 2), True)
    """
    barrier = region if barrier is None else barrier
    return fd_jacobian(lambda t: blf_values(t, barrier), points, region, density, h, **kw)
