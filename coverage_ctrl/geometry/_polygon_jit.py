"""Compiled (numba) sums over a polygon's edges, shared by the clip kernel (:mod:`.cellclip`) and the mixture's
edge integrals (:mod:`._gauss_closed`), which both hold each cell's polygon in its agent's frame."""

from __future__ import annotations

import numba

__all__ = ["shoelace"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@numba.njit(**_JIT)
def shoelace(px, py, nv):  # pragma: no cover - compiled
    """Twice the area, and the sums giving the first and second moments about the origin, of the polygon
    ``px[:nv], py[:nv]`` (counter-clockwise): ``2 A``, ``6 int x``, ``6 int y`` and ``12 int |q|^2`` (uniform
    density one).

    Examples
    --------
    >>> import numpy as np
    >>> a2, sx, sy, s2 = shoelace(np.array([0.0, 1.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0, 1.0]), 4)
    >>> float(a2), float(sx / (3 * a2)), float(sy / (3 * a2)), float(s2 / 12)  # area 1/2 each way, centroid, J
    (2.0, 0.5, 0.5, 0.6666666666666666)
    """
    a2 = sx = sy = s2 = 0.0
    for k in range(nv):
        k1 = k + 1 if k + 1 < nv else 0
        x0, y0, x1, y1 = px[k], py[k], px[k1], py[k1]
        cr = x0 * y1 - x1 * y0
        a2 += cr
        sx += (x0 + x1) * cr
        sy += (y0 + y1) * cr
        s2 += (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * cr
    return a2, sx, sy, s2
