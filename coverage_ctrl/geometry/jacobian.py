"""Sparse block Jacobians and the centroid Jacobian ``dC_i / dz_k``.

Derivation (Reynolds transport; verified by finite differences in the tests).
The edge shared by cells ``i`` and ``k`` lies on ``{q : <q, n> = c}`` with
``n = z_k - z_i`` and ``c = (|z_k|^2 - |z_i|^2) / 2``. Moving ``z_k`` by ``delta``
moves that edge, outward from cell ``i``, at normal speed
``<delta, z_k - q> / d_ik`` (``d_ik = |z_k - z_i|``); moving ``z_i`` by ``delta``
moves it at ``<delta, q - z_i> / d_ik``. Edges on the region's boundary do not
move. Hence, with ``e_ik`` the shared edge and ``phi`` the density,

    dC_i/dz_k = (1 / M_i) int_{e_ik} phi(q) (q - C_i) (z_k - q)^T / d_ik ds     (k != i)
    dC_i/dz_i = (1 / M_i) sum_k int_{e_ik} phi(q) (q - C_i) (q - z_i)^T / d_ik ds

in numerator layout ``[a, b] = dC_i^(a) / dz_k^(b)``. Writing the integrand about
``C_i`` (rather than ``dS/dz - C dM/dz``) avoids cancellation. The paper's
appendix prints ``(q - z_k)`` where ``(z_k - q)`` belongs, i.e. the negative of the
off-diagonal block.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._blocks import BlockJacobian
from ._mixture import FLOOR, edge_moments
from .density import GaussianMixture, Uniform, density_values
from .quadrature import segment_rule
from .tessellation import Tessellation

__all__ = ["BlockJacobian", "centroid_jacobian"]


def _edge_rule(tess: Tessellation) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes and weights on [0, 1] for the shared-edge line integrals."""
    d = tess.density
    if isinstance(d, Uniform):
        return segment_rule(3)  # integrand (q - C)(z - q)^T is quadratic: exact
    return segment_rule(int(d.degree) + 2, int(d.refine))


def _edge_floor(tess: Tessellation) -> NDArray[np.float64]:
    """Per shared edge, ``log(_FLOOR)`` plus the log of the smaller mean density ``M / A`` of its two cells."""
    seg = np.asarray(tess.segment) - tess.points[tess.segment_cell][:, None, :]
    cross = seg[:, 0, 0] * seg[:, 1, 1] - seg[:, 0, 1] * seg[:, 1, 0]
    mean = tess.mass / (0.5 * np.bincount(tess.segment_cell, cross, minlength=tess.n))
    return np.log(FLOOR) + np.log(np.minimum(mean[tess.neighbors[:, 0]], mean[tess.neighbors[:, 1]]))


def _edge_blocks(tess: Tessellation):
    """Centroid-Jacobian contributions of every shared edge, for both of its cells.

    The edges are stacked twice, first seen from cell ``i`` (other agent ``k``), then
    from cell ``k`` (other agent ``i``). For a side with cell ``c`` and other agent
    ``o`` the off-diagonal block is ``K_c(z_o) / (M_c d)`` and the contribution to
    the self block is ``-K_c(z_c) / (M_c d)``, with
    ``K_c(x) = int phi (q - C_c)(x - q)^T ds`` evaluated about the edge midpoint so
    that nothing cancels far from the origin.

    Returns ``(cell (2E,), other (2E,), off (2E, 2, 2), self_part (2E, 2, 2))``.
    """
    # Component-major layout, shape (2, ...): numpy is far faster on long rows.
    z, c, mass = tess.points.T, tess.centroid.T, tess.mass
    i, k = tess.neighbors[:, 0], tess.neighbors[:, 1]
    p, q = tess.edges[:, 0].T, tess.edges[:, 1].T
    mid = 0.5 * (p + q)
    chord = q - p
    length = np.sqrt(chord[0] ** 2 + chord[1] ** 2)
    if isinstance(tess.density, GaussianMixture) and tess.density.adaptive:
        m0, c1, c2 = edge_moments(mid, chord, length, tess.density, _edge_floor(tess))
    else:
        t, w = _edge_rule(tess)
        tau = t - 0.5  # node = mid + tau * chord
        if isinstance(tess.density, Uniform):
            wl = (length * tess.density.value)[:, None] * w[None, :]
        else:
            nodes = mid.T[:, None, :] + tau[None, :, None] * chord.T[:, None, :]
            phi = density_values(tess.density, nodes.reshape(-1, 2)).reshape(len(length), len(t))
            wl = length[:, None] * w[None, :] * phi
        m0, c1, c2 = wl.sum(1), wl @ tau, wl @ tau**2  # int phi, int phi tau, int phi tau^2
    dz = z[:, k] - z[:, i]
    dist = np.sqrt(dz[0] ** 2 + dz[1] ** 2)
    cell = np.concatenate([i, k])
    other = np.concatenate([k, i])
    # Both sides at once (length 2E). With q = mid + tau chord and r = mid - C_c:
    #   K_c(x) = int phi (q - C_c)(x - q)^T = a (x - mid)^T - bvec chord^T,
    #   a = m0 r + c1 chord,  bvec = c1 r + c2 chord.
    mid2, chord2 = np.tile(mid, 2), np.tile(chord, 2)
    m0_2, c1_2, c2_2 = np.tile(m0, 2), np.tile(c1, 2), np.tile(c2, 2)
    r = mid2 - c[:, cell]
    a = m0_2 * r + c1_2 * chord2
    bvec = c1_2 * r + c2_2 * chord2
    scale = 1.0 / (mass[cell] * np.tile(dist, 2))
    a *= scale
    bvec *= scale
    x = z[:, other] - mid2
    off = a[:, None, :] * x[None, :, :] - bvec[:, None, :] * chord2[None, :, :]
    # K_c(z_c) = K_c(z_o) - a (z_o - z_c)^T; the self part is -K_c(z_c) / (M_c d).
    self_part = a[:, None, :] * (z[:, other] - z[:, cell])[None, :, :] - off
    return cell, other, off.transpose(2, 0, 1), self_part.transpose(2, 0, 1)


def centroid_jacobian(tess: Tessellation) -> BlockJacobian:
    """The centroid Jacobian ``dC_i / dz_k`` as sparse 2x2 blocks.

    Parameters
    ----------
    tess : Tessellation

    Returns
    -------
    BlockJacobian
        Blocks of shape (2, 2); ``to_dense()[i, k, a, b] = dC_i^(a) / dz_k^(b)``.

    Examples
    --------
    Two agents splitting the unit square. Moving agent 1 right by ``h`` moves the
    shared edge right by ``h / 2``, so agent 0's centroid moves by ``h / 4``. Moving
    it up by ``h`` tilts the edge to ``x = 1/2 + h (1 - 2 y)``: cell 0 gains area at
    the bottom and loses it at the top, and its centroid drops by ``h / 3``.

    >>> from coverage_ctrl import Region, tessellate
    >>> t = tessellate([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1))
    >>> centroid_jacobian(t).to_dense()[0, 1]
    array([[ 0.25      ,  0.        ],
           [ 0.        , -0.33333333]])
    """
    n = tess.n
    cell, other, off, self_part = _edge_blocks(tess)
    self_blocks = np.empty((n, 2, 2))
    for a in range(2):
        for b in range(2):
            self_blocks[:, a, b] = np.bincount(cell, self_part[:, a, b], minlength=n)
    ar = np.arange(n)
    return BlockJacobian(
        rows=np.concatenate([ar, cell]),
        cols=np.concatenate([ar, other]),
        blocks=np.concatenate([self_blocks, off]),
        n=n,
    )
