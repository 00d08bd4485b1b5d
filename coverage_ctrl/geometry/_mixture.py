"""The adaptive quadrature of a Gaussian mixture, in one place: over the fan triangles of the cells
(:func:`fan_moments`, used by the tessellation) and over the shared Voronoi edges (:func:`edge_moments`,
used by the centroid Jacobian), with the limits both obey and the error both raise past them.

Each piece gets the Gauss rule that :class:`~coverage_ctrl.GaussianMixture`'s a-priori bound asks for
(its private ``_rule_points``, ``_log_terms``, ``_values`` and bounds), or is split; the density's
docstring states the accuracy contract (``rtol``) this delivers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._common.errors import DensityError
from .._common.validation import describe_indices
from .quadrature import segment_rule, triangle_rule

__all__ = ["CHUNK", "EXTRA_PIECES", "FLOOR", "MAX_PIECES", "MAX_POINTS", "FanSums", "edge_moments", "fan_moments",
           "rule_groups", "split_limit_error"]

# Past its split limit a piece gets MAX_POINTS Gauss points per direction, if its bound
# accepts that; the pieces to split may number MAX_PIECES per starting element plus EXTRA_PIECES; a
# piece's error is bounded relative to at least FLOOR times its cell's mean density; at most CHUNK
# nodes are evaluated at once.
MAX_POINTS = 30
MAX_PIECES = 64
EXTRA_PIECES = 1 << 16
FLOOR = 0.1
CHUNK = 1 << 20


def rule_groups(need: NDArray[np.intp], take: NDArray[np.bool_], nodes: NDArray[np.intp]):
    """The pieces ``take`` selects, grouped by their points per direction ``need`` and cut into chunks of at
    most ``CHUNK`` nodes (``nodes``: a piece's node count, per piece): index arrays, one rule each."""
    for pts in np.unique(need[take]):
        group = np.flatnonzero(take & (need == pts))
        yield from np.array_split(group, -(-len(group) * int(nodes[group[0]]) // CHUNK))


def split_limit_error(density: Any, where: str, levels: int, agents=()) -> DensityError:
    """The :class:`~coverage_ctrl.DensityError` of an adaptive quadrature whose largest rule misses its
    bound past the split limit (``where``: which cells or edges)."""
    return DensityError(
        f"the adaptive quadrature of the GaussianMixture cannot meet rtol={density.rtol:g} {where}: a Gaussian "
        f"(smallest standard deviation {float(density._sigma.min()):.3g}) far narrower than its cells, past the "
        f"split limit ({levels} levels, {MAX_PIECES} pieces per element plus {EXTRA_PIECES}); use a larger "
        "rtol, a base > 0 (e.g. 1e-6), more agents, or a fixed degree= and refine= (whose error is not bounded)",
        agents,
    )


#: Adaptive quadrature of a Gaussian mixture: a fan triangle whose bound asks for more Gauss points per
#: direction than this is split in 4 (n^2 nodes: 144 at most before a split), at most _FAN_MAX_SPLITS times
#: (and within the piece limits above); past that, the rule of ``MAX_POINTS`` per direction
#: where its bound accepts it, and a DensityError elsewhere.
_FAN_SPLIT_POINTS = 12
_FAN_MAX_SPLITS = 30


class FanSums(NamedTuple):
    """Per fan triangle: mass, first and second moments about the agent and, when asked for, the
    mass and first moment of a second integrand (a density's time derivative) on the same nodes."""

    mass: NDArray[np.float64]
    first: NDArray[np.float64]
    second: NDArray[np.float64]
    mass_rate: NDArray[np.float64] | None = None
    first_rate: NDArray[np.float64] | None = None


def fan_moments(z, cell, p, q, density: Any, n: int, rate: Callable[..., NDArray[np.float64]] | None = None
                ) -> FanSums:
    """Mass, first and second moments about the agent of every fan triangle ``(0, p, q)`` (relative to
    its agent ``z[cell]``) under an adaptive mixture: each piece gets the rule ``density._rule_points``
    asks for, or is split in 4; pieces are grouped by rule (a few numpy calls per group and level).
    With ``rate`` (called as ``density._values`` is: ``rate(x, y, ox, oy)``), its mass and first
    moment are summed on the very same nodes (``FanSums.mass_rate``, ``FanSums.first_rate``).

    Each piece's error is bounded relative to its area times ``max(phi(centroid), floor)``, the floor
    ``FLOOR`` times a certified lower bound of its cell's mean density: the mass its pieces integrated so
    far (Gauss weights are positive) plus, over the pieces left, their area times a lower bound of
    ``phi`` on them (``GaussianMixture._lower_bound``), over the cell's area. The far side of a cell in a
    Gaussian's tail is then not refined to an accuracy relative to its own, negligible, density once the
    near side is resolved (found: the split limit reached, 4096 pieces of 900 nodes, for one cell with a
    Gaussian of width 0.01 at its agent, base 0)."""
    zc = z[cell]
    n_tri = len(p)
    m_t, s_t, h_t = np.zeros(n_tri), np.zeros((n_tri, 2)), np.zeros(n_tri)
    mr_t, sr_t = (np.zeros(n_tri), np.zeros((n_tri, 2))) if rate is not None else (None, None)
    tri = np.stack([np.zeros_like(p), p, q], axis=1)  # (T, 3, 2) pieces, relative to their agent
    area = 0.5 * (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    cell_area = np.bincount(cell, area, minlength=n)
    owner = np.arange(n_tri)
    for level in range(_FAN_MAX_SPLITS + 1):
        e = tri - tri[:, [1, 2, 0]]
        h = np.sqrt((e**2).sum(-1).max(1))
        centre = tri.mean(1)
        terms = density._log_terms(centre + zc[owner])
        radius = np.sqrt(((tri - centre[:, None, :]) ** 2).sum(-1).max(1))
        done = np.bincount(cell, m_t, minlength=n)  # each cell's mass integrated so far
        known = done + np.bincount(cell[owner], np.abs(area) * density._lower_bound(terms, radius), minlength=n)
        with np.errstate(divide="ignore"):
            floor = np.log(FLOOR * known / cell_area)
        need = density._rule_points(terms, 0.5 * h, floor[cell[owner]])
        take = need <= _FAN_SPLIT_POINTS
        if level == _FAN_MAX_SPLITS or 4 * np.count_nonzero(~take) > MAX_PIECES * n_tri + EXTRA_PIECES:
            # a limit reached: the largest rule on every piece left, if its bound accepts it; else an
            # error, never a result off by more than rtol (found: a Gaussian of width 1e-3 between two
            # agents of the unit square, masses 1.7e-6 off)
            short = np.flatnonzero(need > MAX_POINTS)
            if short.size:  # unless those cells' masses are below the smallest normal float: zero, then
                bound = done + np.bincount(cell[owner], np.abs(area) * density._upper_bound(terms, radius), minlength=n)
                short = short[bound[cell[owner[short]]] >= np.finfo(float).tiny]
            if short.size:
                agents = np.unique(cell[owner[short]])
                raise split_limit_error(density, f"in the cells of agents {describe_indices(agents)}", _FAN_MAX_SPLITS,
                                         agents)
            take[:] = True
        need = np.minimum(need, MAX_POINTS)
        for g in rule_groups(need, take, need**2):
            bary, w = triangle_rule(2 * int(need[g[0]]) - 1)
            x, y = tri[g, :, 0] @ bary.T, tri[g, :, 1] @ bary.T  # (G, P) nodes relative to the agent
            o = owner[g]
            phi = density._values(x, y, zc[o, 0, None], zc[o, 1, None])
            wphi = (area[g, None] * w[None, :]) * phi
            m_t += np.bincount(o, wphi.sum(1), minlength=n_tri)
            s_t[:, 0] += np.bincount(o, (wphi * x).sum(1), minlength=n_tri)
            s_t[:, 1] += np.bincount(o, (wphi * y).sum(1), minlength=n_tri)
            h_t += np.bincount(o, (wphi * (x * x + y * y)).sum(1), minlength=n_tri)
            if rate is not None:
                wr = (area[g, None] * w[None, :]) * rate(x, y, zc[o, 0, None], zc[o, 1, None])
                mr_t += np.bincount(o, wr.sum(1), minlength=n_tri)
                sr_t[:, 0] += np.bincount(o, (wr * x).sum(1), minlength=n_tri)
                sr_t[:, 1] += np.bincount(o, (wr * y).sum(1), minlength=n_tri)
        split = np.flatnonzero(~take)
        if not split.size:
            break
        a, b, c = tri[split, 0], tri[split, 1], tri[split, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (bc, ca, ab))])
        area = np.tile(area[split] / 4, 4)
        owner = np.tile(owner[split], 4)
    return FanSums(m_t, s_t, h_t, mr_t, sr_t)


#: Adaptive edge rules of a Gaussian mixture: a piece asking for more Gauss-Legendre points than this is
#: halved, at most _EDGE_MAX_SPLITS times (and within the piece limits above); past that,
#: ``MAX_POINTS`` points where their bound accepts it, and a DensityError elsewhere. A piece's error is
#: bounded relative to at least ``FLOOR`` times the smaller mean density of the edge's two cells.
_EDGE_SPLIT_POINTS = 16
_EDGE_MAX_SPLITS = 40


def edge_moments(mid, chord, length, density: Any, floor):
    """``int phi``, ``int phi tau``, ``int phi tau^2`` over every edge ``mid + tau chord``, ``tau`` in
    ``[-1/2, 1/2]`` (component-major ``mid, chord``, shape (2, E)), with the rule ``density._rule_points``
    asks for on each piece (the triangle model with ``h`` half the piece's length: the 1-D bound is on an
    ellipse about the whole piece), halving pieces that ask for too many points. Each piece's error is
    bounded relative to its length times ``max(phi(centre), floor)`` (``floor`` per edge, a log): the
    Jacobian's blocks divide by the cells' masses, so a piece in a tail needs no accuracy relative to its
    own density."""
    n_edge = len(length)
    m0, c1, c2 = np.zeros(n_edge), np.zeros(n_edge), np.zeros(n_edge)
    lo, hi = np.full(n_edge, -0.5), np.full(n_edge, 0.5)  # pieces [lo, hi] of the parameter tau
    owner = np.arange(n_edge)
    for level in range(_EDGE_MAX_SPLITS + 1):
        centre = 0.5 * (lo + hi)
        span = hi - lo
        terms = density._log_terms((mid[:, owner] + centre * chord[:, owner]).T)
        need = density._rule_points(terms, 0.5 * span * length[owner], floor[owner])
        take = need <= _EDGE_SPLIT_POINTS
        if level == _EDGE_MAX_SPLITS or 2 * np.count_nonzero(~take) > MAX_PIECES * n_edge + EXTRA_PIECES:
            # a limit reached: the largest rule on every piece left, if its bound accepts it
            short = np.flatnonzero(need > MAX_POINTS)
            if short.size:
                where = f"on {np.unique(owner[short]).size} shared edges of the centroid Jacobian"
                raise split_limit_error(density, where, _EDGE_MAX_SPLITS)
            take[:] = True
        need = np.minimum(need, MAX_POINTS)
        for g in rule_groups(need, take, need):
            t, w = segment_rule(2 * int(need[g[0]]) - 1)
            o = owner[g]
            tau = lo[g, None] + span[g, None] * t[None, :]  # (G, n)
            phi = density._values(tau * chord[0, o, None], tau * chord[1, o, None], mid[0, o, None], mid[1, o, None])
            wl = (span[g] * length[o])[:, None] * w[None, :] * phi
            m0 += np.bincount(o, wl.sum(1), minlength=n_edge)
            c1 += np.bincount(o, (wl * tau).sum(1), minlength=n_edge)
            c2 += np.bincount(o, (wl * tau * tau).sum(1), minlength=n_edge)
        split = np.flatnonzero(~take)
        if not split.size:
            break
        lo, hi, owner = (np.concatenate([lo[split], centre[split]]), np.concatenate([centre[split], hi[split]]),
                         np.tile(owner[split], 2))
    return m0, c1, c2
