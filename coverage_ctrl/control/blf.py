"""The coverage cost (eq. 1) and the paper's barrier Lyapunov function (eq. 10).

With ``e_i = z_i - C_i``, slacks ``s_ij = b_j - <z_i, a_j>``, ``beta_i = sum_j 1 / s_ij``
and ``g_i = sum_j a_j / s_ij^2``, the BLF term of agent ``i`` is
``V_i = |e_i|^2 beta_i / 2`` and, by the chain rule through ``C_i(Z)`` and the barrier,

    dV_i/dz_k = beta_i (delta_ik I - J_ik)^T e_i + delta_ik |e_i|^2 g_i / 2,

with ``J_ik = dC_i/dz_k`` (:func:`~coverage_ctrl.centroid_jacobian`). This is the
``"corrected"`` variant; finite differences confirm it to rounding error for a
uniform density.

**Wall normalisation** (``barrier``). ``"unit"`` (the paper's) writes each wall with a unit
outward normal: ``s_ij`` is the distance to wall ``j``. ``"authors"`` is what the authors'
published code computes (NOTES.md): they divide each row ``[a_j, b_j]`` by the norm of all three
entries, so wall ``j`` has weight ``w_j = 1 / sqrt(1 + b_j^2)`` (``b_j`` the unit-normal offset,
which depends on where the origin of coordinates is) and ``s_ij`` becomes ``w_j`` times the
distance. Every formula above holds with the rows ``(w_j a_j, w_j b_j)`` in place of ``(a_j, b_j)``
(:func:`barrier_rows`): ``d(1/s)/dz = a / s^2`` for any row, unit or not.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..geometry.jacobian import BlockJacobian, centroid_jacobian
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation

#: The three places where the paper's printed Appendix A differs from the derivative of eq. (10).
PRINTED_DEVIATIONS = ("jacobian-sign", "operator", "barrier-sign")

#: The wall normalisations of the barrier (see the module docstring).
BARRIERS = ("unit", "authors")

__all__ = ["BARRIERS", "PRINTED_DEVIATIONS", "barrier_rows", "blf_gradient", "blf_values", "coverage_cost",
           "coverage_cost_gradient"]


def barrier_rows(region: Region, barrier: str = "unit") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The barrier's half-plane rows ``(A, b)`` (shapes (m, 2) and (m,)) under a wall normalisation.

    Parameters
    ----------
    region : Region
    barrier : {"unit", "authors"}
        ``"unit"``: the region's unit rows; ``"authors"``: each row ``[a_j, b_j]`` divided by
        ``sqrt(1 + b_j^2)`` (their code's normalisation, which depends on the origin).

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> A, b = barrier_rows(Region.rectangle(0, 0, 800, 600), "authors")
    >>> np.round(1 / np.hypot(A[:, 0], A[:, 1]), 3).tolist()   # the walls x = 800 and y = 600 weigh less
    [1.0, 800.001, 600.001, 1.0]
    """
    if barrier not in BARRIERS:
        raise ValueError(f"barrier must be one of {BARRIERS}; got {barrier!r}")
    A, b = np.asarray(region.A, dtype=float), np.asarray(region.b, dtype=float)
    if barrier == "unit":
        return A, b
    w = 1.0 / np.sqrt(1.0 + b**2)
    return A * w[:, None], b * w


def coverage_cost(tess: Tessellation) -> float:
    """``H(Z) = sum_i int_{cell i} |q - z_i|^2 phi(q) dq`` (eq. 1).

    Parameters
    ----------
    tess : Tessellation
        The partition of the agents' centres ``z_i``.

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> t = tessellate([(0.5, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> round(coverage_cost(t), 12)   # polar moment of the unit square: 1/6
    0.166666666667
    """
    return float(tess.cost.sum())


def coverage_cost_gradient(tess: Tessellation) -> NDArray[np.float64]:
    """``dH/dz_k = 2 M_k (z_k - C_k)`` (eq. 3), shape (N, 2).

    Exact for bounded Voronoi cells: the boundary terms of the two cells sharing an
    edge cancel because ``|q - z_i| = |q - z_k|`` on it.

    Parameters
    ----------
    tess : Tessellation
        The partition of the agents' centres.

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> t = tessellate([(0.25, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> coverage_cost_gradient(t)   # 2 * mass 1 * (z - C) with C = (0.5, 0.5)
    array([[-0.5,  0. ]])
    """
    return 2.0 * tess.mass[:, None] * (tess.points - tess.centroid)


def blf_values(tess: Tessellation, region: Region | None = None, barrier: str = "unit") -> NDArray[np.float64]:
    """The BLF terms ``V_k = sum_j |z_k - C_k|^2 / (2 (b_j - <z_k, a_j>))`` (eq. 10), shape (N,).

    Parameters
    ----------
    tess : Tessellation
    region : Region, optional
        The constraint set whose half-planes form the barrier; default ``tess.region``.
    barrier : {"unit", "authors"}, optional
        The wall normalisation (:func:`barrier_rows`).

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> sq = Region.rectangle(0, 0, 1, 1)
    >>> blf_values(tessellate([(0.5, 0.5)], sq), sq)   # at its centroid: V = 0
    array([0.])
    """
    region = tess.region if region is None else region
    s = region.require_inside(tess.points, "for the BLF, agents") * _weights(region, barrier)
    e = tess.points - tess.centroid
    return 0.5 * (e**2).sum(1) * (1.0 / s).sum(1)


def _weights(region: Region, barrier: str) -> NDArray[np.float64] | float:
    """Per wall, the factor that turns a distance into the barrier's slack (1 for ``"unit"``)."""
    if barrier == "unit":
        return 1.0
    A, _ = barrier_rows(region, barrier)
    return np.hypot(A[:, 0], A[:, 1])


def blf_gradient(
    tess: Tessellation,
    region: Region | None = None,
    variant: Literal["corrected", "printed"] | tuple[str, ...] = "corrected",
    jacobian: BlockJacobian | None = None,
    barrier: str = "unit",
) -> BlockJacobian:
    """Gradients ``dV_i / dz_k`` of the BLF terms as sparse blocks of shape (2,).

    Parameters
    ----------
    tess : Tessellation
    region : Region, optional
        The barrier's half-planes; default ``tess.region``.
    variant : {"corrected", "printed"} or tuple of str
        ``"corrected"`` (default) is the derivative of eq. (10), see the module docstring.
        ``"printed"`` reproduces the paper's Appendix A as printed, a negative control
        that fails the finite-difference check. It differs in three places, the
        :data:`PRINTED_DEVIATIONS`, any subset of which can be asked for as a tuple:

        1. ``"jacobian-sign"``: the off-diagonal centroid Jacobian uses ``(q - z_k)`` for
           ``(z_k - q)``, i.e. it is ``-J_ik`` (the self block, not printed, is taken as correct);
        2. ``"operator"``: the Jacobian acts as ``(I - J) e`` (the operator ``⊙``), not
           ``(I - J)^T e``;
        3. ``"barrier-sign"``: the barrier term enters with a minus sign: ``- |e|^2 g / 2``.
    jacobian : BlockJacobian, optional
        A precomputed :func:`centroid_jacobian` of ``tess``, to avoid recomputing it.
    barrier : {"unit", "authors"}, optional
        The wall normalisation (:func:`barrier_rows`).

    Returns
    -------
    BlockJacobian
        ``to_dense()[i, k] = dV_i/dz_k`` (shape (N, N, 2)); ``total()[k] = sum_i dV_i/dz_k``
        (shape (N, 2)), the ``g_k`` of eq. (11).

    Examples
    --------
    >>> from coverage_ctrl import Region, tessellate
    >>> sq = Region.rectangle(0, 0, 2, 1)
    >>> g = blf_gradient(tessellate([(0.4, 0.5), (1.5, 0.5)], sq))
    >>> g.total().shape, g.to_dense().shape
    ((2, 2), (2, 2, 2))
    """
    if isinstance(variant, tuple) and set(variant) <= set(PRINTED_DEVIATIONS):
        deviations = set(variant)
    elif variant in ("corrected", "printed"):
        deviations = set(PRINTED_DEVIATIONS) if variant == "printed" else set()
    else:
        raise ValueError(f"variant must be 'corrected', 'printed' or a tuple of {PRINTED_DEVIATIONS}; got {variant!r}")
    region = tess.region if region is None else region
    jac = centroid_jacobian(tess) if jacobian is None else jacobian
    A, _ = barrier_rows(region, barrier)
    s = region.require_inside(tess.points, "for the BLF, agents") * _weights(region, barrier)
    n = tess.n
    e = tess.points - tess.centroid
    beta = (1.0 / s).sum(1)
    g = (1.0 / s**2) @ A
    rows, cols, blocks = jac.rows, jac.cols, jac.blocks
    is_self = rows == cols
    m = -blocks  # -J_ik ...
    m[:n] += np.eye(2)  # ... + I on the self blocks (they come first)
    if "jacobian-sign" in deviations:
        m[~is_self] = blocks[~is_self]  # printed: -(-J_ik) = +J_ik off the diagonal
    er = e[rows]
    if "operator" in deviations:
        out = beta[rows, None] * np.einsum("bij,bj->bi", m, er)  # (I - J) e
    else:
        out = beta[rows, None] * np.column_stack(  # (I - J)^T e
            [m[:, 0, 0] * er[:, 0] + m[:, 1, 0] * er[:, 1], m[:, 0, 1] * er[:, 0] + m[:, 1, 1] * er[:, 1]]
        )
    barrier = 0.5 * (e**2).sum(1)[:, None] * g
    out[is_self] += -barrier if "barrier-sign" in deviations else barrier
    return BlockJacobian(rows=rows, cols=cols, blocks=out, n=n)
