"""Strategies for near-degenerate geometry: what simulations reach and uniform draws almost never do.

Agents lining up along a wall, lattices near a CVT, tight clusters, agents hugging an edge
or a corner, thin regions far from the origin: the configurations where a Voronoi code
meets ill-conditioned circumcentres and sub-rounding in-circle decisions. Every strategy
draws its pattern in the region's local frame (centred on :attr:`Region.center`) and
shifts it back, keeps only agents strictly inside and at least ``1e-11`` of the diameter
apart (closer ones are refused by :func:`~coverage_ctrl.tessellate` with an
:class:`~coverage_ctrl.AgentError`, which is a legitimate answer, not a wrong one), and
shrinks towards few agents, unit scale, no offset and the largest perturbation. Bad
arguments raise :class:`~coverage_ctrl.verification.strategies.StrategyArgumentError` when
a strategy is built.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from ..geometry.region import Region
from ._strategy_args import StrategyArgumentError, check_integer, check_number, check_type, validated

__all__ = [
    "DEGENERATE_PATTERNS",
    "degenerate_configurations",
    "skewed_regions",
]

#: The patterns :func:`degenerate_configurations` draws from.
DEGENERATE_PATTERNS = ("collinear", "cocircular", "lattice", "cluster", "hugging", "lined_cluster")

#: Closest two agents of a drawn configuration may be, relative to the diameter (ten times the
#: closest :func:`~coverage_ctrl.tessellate` takes).
MIN_SEPARATION_RTOL = 1e-11


def _exp10(lo: float, hi: float) -> st.SearchStrategy[float]:
    """``10 ** U(lo, hi)``, shrinking towards ``10 ** hi`` (the mildest case)."""
    return st.floats(0.0, 1.0).map(lambda u: float(10.0 ** (hi - u * (hi - lo))))


def _skewed_args(*, max_aspect: float, max_offset: float, max_vertices: int) -> None:
    check_number("max_aspect", max_aspect, min_value=1.0, max_value=1e8)
    check_number("max_offset", max_offset, min_value=0.0, max_value=1e12)
    check_integer("max_vertices", max_vertices, min_value=3)


def _configuration_args(*, region: Region, max_agents: int, patterns: tuple[str, ...]) -> None:
    check_type("region", region, Region)
    check_integer("max_agents", max_agents, min_value=1, max_value=10_000)
    if not isinstance(patterns, (tuple, list)) or not patterns or any(p not in DEGENERATE_PATTERNS for p in patterns):
        raise StrategyArgumentError(f"patterns={patterns!r} is invalid: must be a non-empty sequence of "
                                    f"{', '.join(map(repr, DEGENERATE_PATTERNS))}")


@validated(_skewed_args)
@st.composite
def skewed_regions(draw: st.DrawFn, *, max_aspect: float = 1e4, max_offset: float = 1e8,
                   max_vertices: int = 8) -> Region:
    """Convex polygons stretched up to ``max_aspect``, rotated, scaled ``10**U(-2, 4)`` and offset
    from the origin by up to ``max_offset`` times their scale.

    The polygon is a jittered regular ``k``-gon (3 to ``max_vertices`` corners), so it is always
    convex and never a sliver before stretching. Shrinks to the unit square-ish polygon at the
    origin.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     regions = [skewed_regions(max_vertices=5).example() for _ in range(3)]
    >>> all(isinstance(r, Region) and 3 <= len(r.vertices) <= 5 and r.area > 0 for r in regions)
    True
    """
    k = draw(st.integers(3, max_vertices))
    jitter = np.array(draw(st.lists(st.floats(-0.3, 0.3), min_size=k, max_size=k)))
    ang = 2 * np.pi * (np.arange(k) + jitter) / k
    pts = np.column_stack([np.cos(ang), np.sin(ang)])
    aspect = draw(st.one_of(st.just(1.0), _exp10(0.0, np.log10(max_aspect))))
    angle = draw(st.floats(-np.pi, np.pi))
    scale = draw(st.one_of(st.just(1.0), _exp10(-2.0, 4.0)))
    c, s = np.cos(angle), np.sin(angle)
    pts = (pts * [1.0, 1.0 / aspect]) @ np.array([[c, -s], [s, c]]).T * scale
    if max_offset > 0 and draw(st.booleans()):
        direction = draw(st.floats(-np.pi, np.pi))
        dist = draw(_exp10(0.0, np.log10(max_offset))) * scale
        pts = pts + dist * np.array([np.cos(direction), np.sin(direction)])
    return Region.from_vertices(pts)


def _inside(region: Region, local: NDArray[np.float64], diameter: float) -> NDArray[np.float64]:
    """Shift ``local`` points back to the region's frame; keep those strictly inside and
    separated by at least ``MIN_SEPARATION_RTOL * diameter`` (first come, first kept)."""
    z = local + region.center
    z = z[region.contains(z)]
    kept: list[NDArray[np.float64]] = []
    for p in z:  # a few dozen agents at most: a loop is clearest here
        if all(np.hypot(*(p - q)) >= MIN_SEPARATION_RTOL * diameter for q in kept):
            kept.append(p)
    return np.array(kept).reshape(-1, 2)


def _interior_point(draw: st.DrawFn, region: Region, depth: float = 0.9) -> NDArray[np.float64]:
    """A point of the region in its local frame: a fan triangle from the centre, pulled in by ``depth``."""
    v = region.vertices - region.center
    j = draw(st.integers(0, len(v) - 1))
    a, b = draw(st.floats(0, 1)), draw(st.floats(0, 1))
    if a + b > 1:
        a, b = 1 - a, 1 - b
    return depth * (a * v[j] + b * v[(j + 1) % len(v)])


@validated(_configuration_args)
@st.composite
def degenerate_configurations(draw: st.DrawFn, region: Region, *, max_agents: int = 24,
                              patterns: tuple[str, ...] = DEGENERATE_PATTERNS) -> NDArray[np.float64]:
    """Agents in one of :data:`DEGENERATE_PATTERNS`, plus a few ordinary ones; shape (n, 2), n >= 1.

    * ``collinear``: 3-10 agents evenly or randomly spaced on a segment (its ends anywhere
      inside, so the line may be on the hull of the agent set or inside it), moved off it by
      ``10**U(-15, -3)`` of the diameter;
    * ``cocircular``: 4-12 agents on a circle (evenly or randomly spaced, optionally with its
      centre), jittered by ``10**U(-15, -3)`` of the radius;
    * ``lattice``: a square or hexagonal lattice over the region, jittered by ``10**U(-15, -3)``
      of its spacing;
    * ``cluster``: 2-6 agents within ``10**U(-9, -3)`` of the diameter of one point;
    * ``hugging``: agents at distance ``10**U(-9, -3)`` of the diameter from an edge or a corner;
    * ``lined_cluster``: 3-8 agents evenly spaced ``10**U(-11, -4)`` of the diameter apart on a
      line, collinear to ``10**U(-18, -6)`` of their spacing, centred inside or at
      ``10**U(-9, -3)`` of the diameter from an edge (found: a piece of wall given to the wrong
      one of four such agents 1e-11 D apart).

    Examples
    --------
    >>> import warnings
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     z = degenerate_configurations(square, max_agents=6, patterns=("collinear",)).example()
    >>> z.ndim, z.shape[1], 1 <= len(z) <= 6, bool(np.all(square.contains(z)))
    (2, 2, True, True)
    """
    D = region.diameter
    pattern = draw(st.sampled_from(patterns))
    pieces: list[NDArray[np.float64]] = []
    if pattern == "collinear":
        k = draw(st.integers(3, 10))
        p, q = _interior_point(draw, region, 0.99), _interior_point(draw, region, 0.99)
        if np.hypot(*(q - p)) < 1e-3 * D:
            q = p + 0.1 * D * np.array([1.0, 0.0]) / 2
        t = (np.linspace(0, 1, k) if draw(st.booleans())
             else np.sort(np.array(draw(st.lists(st.floats(0, 1), min_size=k, max_size=k)))))
        normal = np.array([-(q - p)[1], (q - p)[0]]) / np.hypot(*(q - p))
        eps = draw(_exp10(-15, -3)) * D
        wiggle = np.array(draw(st.lists(st.floats(-1, 1), min_size=k, max_size=k)))
        pieces.append(p + t[:, None] * (q - p) + (eps * wiggle)[:, None] * normal)
    elif pattern == "cocircular":
        k = draw(st.integers(4, 12))
        c = _interior_point(draw, region, 0.5)
        r = draw(st.floats(0.01, 0.5)) * region.inradius
        ang = (2 * np.pi * np.arange(k) / k + draw(st.floats(0, np.pi)) if draw(st.booleans())
               else np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=k, max_size=k))))
        jit = draw(_exp10(-15, -3)) * r * np.array(draw(st.lists(st.floats(-1, 1), min_size=k, max_size=k)))
        ring = c + (r + jit)[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        pieces.append(np.vstack([ring, c[None]]) if draw(st.booleans()) else ring)
    elif pattern == "lattice":
        spacing = draw(st.floats(0.05, 0.4)) * D
        hexagonal = draw(st.booleans())
        g = np.arange(-D, D + spacing, spacing)
        X, Y = np.meshgrid(g, g * (np.sqrt(3) / 2 if hexagonal else 1.0))
        if hexagonal:
            X = X + (np.arange(len(g))[:, None] % 2) * spacing / 2
        angle = draw(st.floats(0, np.pi / 2))
        c, s = np.cos(angle), np.sin(angle)
        lat = np.column_stack([X.ravel(), Y.ravel()]) @ np.array([[c, -s], [s, c]]).T
        lat = lat[np.argsort(np.hypot(lat[:, 0], lat[:, 1]), kind="stable")][:max_agents]
        jit = draw(_exp10(-15, -3)) * spacing
        pieces.append(lat + jit * np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                                          min_size=len(lat), max_size=len(lat)))))
    elif pattern == "cluster":
        k = draw(st.integers(2, 6))
        c = _interior_point(draw, region, 0.9)
        r = draw(_exp10(-9, -3)) * D
        pieces.append(c + r * np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                                     min_size=k, max_size=k))))
    elif pattern == "lined_cluster":
        k = draw(st.integers(3, 8))
        frame = region.local_frame
        start, tangent, length, normal = frame.start, frame.tangent, frame.length, frame.normal
        if draw(st.booleans()):
            c = _interior_point(draw, region, 0.9)
        else:
            j = draw(st.integers(0, len(start) - 1))
            c = start[j] + draw(st.floats(0.05, 0.95)) * length[j] * tangent[j] - draw(_exp10(-9, -3)) * D * normal[j]
        angle = draw(st.floats(0, np.pi))
        d = np.array([np.cos(angle), np.sin(angle)])
        spacing = draw(_exp10(-11, -4)) * D
        off = draw(_exp10(-18, -6)) * spacing * np.array(draw(st.lists(st.floats(-1, 1), min_size=k, max_size=k)))
        x = (np.arange(k) - (k - 1) / 2) * spacing
        pieces.append(c + x[:, None] * d + off[:, None] * np.array([-d[1], d[0]]))
    else:  # hugging an edge or a corner
        frame = region.local_frame
        start, tangent, length, normal = frame.start, frame.tangent, frame.length, frame.normal
        k = draw(st.integers(1, 6))
        for _ in range(k):
            j = draw(st.integers(0, len(start) - 1))
            gap = draw(_exp10(-9, -3)) * D
            if draw(st.booleans()):  # near a corner, along its inner bisector
                inward = tangent[j] - tangent[j - 1]
                inward = inward / np.hypot(*inward) if np.hypot(*inward) > 0 else -normal[j]
                pieces.append((start[j] + gap * inward)[None])
            else:
                along = draw(st.floats(0, 1)) * length[j]
                pieces.append((start[j] + along * tangent[j] - gap * normal[j])[None])
    extra = draw(st.integers(0, 4))
    pieces.append(np.array([_interior_point(draw, region) for _ in range(extra)]).reshape(-1, 2))
    z = _inside(region, np.vstack(pieces), D)[:max_agents]
    if len(z) == 0:
        draw(st.nothing())
    return z
