"""Sparse block Jacobians: one small block per agent pair (what :func:`~coverage_ctrl.centroid_jacobian` and the
clip kernel return; re-exported by :mod:`coverage_ctrl.geometry.jacobian`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["BlockJacobian"]


@dataclass(frozen=True, eq=False)
class BlockJacobian:
    """A sparse matrix of small blocks ``d f_i / d z_k`` over agent pairs.

    Attributes
    ----------
    rows, cols : ndarray of int, shape (B,)
        Block ``b`` is ``d f_rows[b] / d z_cols[b]``. The first ``n`` blocks are the
        self blocks ``(i, i)``; then one block per neighbour pair in each direction.
        Every other block is zero.
    blocks : ndarray, shape (B, *block_shape)
        The blocks: ``(B, 2, 2)`` for the centroid Jacobian, ``(B, 2)`` for a gradient.
    n : int
        Number of agents.

    Examples
    --------
    >>> from coverage_ctrl import Region, centroid_jacobian, tessellate
    >>> J = centroid_jacobian(tessellate([(0.5, 0.5), (1.5, 0.5)], Region.rectangle(0, 0, 2, 1)))
    >>> J.n, J.rows.tolist(), J.cols.tolist(), J.to_dense().shape
    (2, [0, 1, 0, 1], [0, 1, 1, 0], (2, 2, 2, 2))
    """

    rows: NDArray[np.intp]
    cols: NDArray[np.intp]
    blocks: NDArray[np.float64]
    n: int

    def to_matrix(self) -> NDArray[np.float64]:
        """For 2x2 blocks: the ``(2N, 2N)`` matrix, rows ``(i, a)`` and columns ``(k, b)`` (``2 i + a``,
        ``2 k + b``), entry ``d f_i^a / d z_k^b``: what a linear solve over all agents takes.

        Examples
        --------
        >>> from coverage_ctrl import Region, centroid_jacobian, tessellate
        >>> J = centroid_jacobian(tessellate([(0.25, 0.5), (0.75, 0.5)], Region.rectangle(0, 0, 1, 1)))
        >>> J.to_matrix()[0:2, 2:4].round(8).tolist()   # block (0, 1), as in centroid_jacobian's example
        [[0.25, 0.0], [0.0, -0.33333333]]
        """
        if self.blocks.shape[1:] != (2, 2):
            raise ValueError(f"to_matrix needs 2x2 blocks; these have shape {self.blocks.shape[1:]}")
        return self.to_dense().transpose(0, 2, 1, 3).reshape(2 * self.n, 2 * self.n)

    def to_dense(self) -> NDArray[np.float64]:
        """Dense array of shape ``(n, n, *block_shape)``; entry ``[i, k]`` is block (i, k)."""
        out = np.zeros((self.n, self.n, *self.blocks.shape[1:]))
        np.add.at(out, (self.rows, self.cols), self.blocks)
        return out

    def total(self) -> NDArray[np.float64]:
        """Column sums ``sum_i d f_i / d z_k``, shape ``(n, *block_shape)``."""
        flat = self.blocks.reshape(len(self.blocks), -1)
        out = np.column_stack(
            [np.bincount(self.cols, flat[:, c], minlength=self.n) for c in range(flat.shape[1])]
        )
        return out.reshape(self.n, *self.blocks.shape[1:])

    def __repr__(self) -> str:
        return f"BlockJacobian(n={self.n}, blocks={self.blocks.shape})"
