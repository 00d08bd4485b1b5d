"""Robust predicates: error-free products and sums, and the orientation of three points to one
rounding (in the manner of GEOS' ``CGAlgorithmsDD``: callers ask a question, they do not carry the
arithmetic). Vectorised over arrays of points."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["orientation", "two_product", "two_sum"]


def two_product(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """``a b`` as an unevaluated sum ``p + e`` that is exact (Dekker's product, Veltkamp's split)."""
    p = a * b
    c = 134217729.0 * a  # 2^27 + 1
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    return p, al * bl - (((p - ah * bh) - al * bh) - ah * bl)


def two_sum(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """``a + b`` as an unevaluated sum ``s + e`` that is exact (Knuth's two-sum)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def orientation(ux, uy, vx, vy, wx, wy) -> NDArray[np.float64]:
    """``cross(v - u, w - u)``, twice the signed area of triangle ``u, v, w``, to about one
    rounding of the result even where it cancels completely.

    The six products of ``vx wy - vx uy - ux wy - vy wx + vy ux + uy wx`` are split exactly into
    twelve terms (:func:`two_product`), which four passes of error-free sums (Ogita, Rump and
    Oishi's SumK, K = 4) add with a relative error of ``eps + cond eps^4``: below rounding for
    condition numbers up to about 1e45, e.g. agents 1e-9 apart and collinear to 1e-18 at 1e8.
    """
    terms = [t for a, b in ((vx, wy), (-vx, uy), (-ux, wy), (-vy, wx), (vy, ux), (uy, wx))
             for t in two_product(a, b)]
    for _ in range(3):  # K - 1 passes of error-free transformations; the last pass sums plainly
        for i in range(1, len(terms)):
            terms[i], terms[i - 1] = two_sum(terms[i - 1], terms[i])
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total
