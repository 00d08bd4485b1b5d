"""Hypothesis strategies for the verification suite (typed, composable with map/flatmap).

Like Hypothesis' own, every strategy checks its arguments when it is built, and a bad one
raises one error type, :class:`StrategyArgumentError` (a
:class:`hypothesis.errors.InvalidArgument` and a :class:`ValueError`), whose message names
the argument, shows its value and states the valid range.

Everything is drawn from Hypothesis' own primitives (no hidden RNG), so failures
shrink to small, readable counterexamples: few agents, round numbers, unit scales.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from .._common.errors import RegionError
from ..control.dynamics import poses_from_centers
from ..control.problem import Scenario
from ..geometry.density import Density, GaussianMixture, Uniform
from ..geometry.moving import MovingGaussianMixture
from ..geometry.region import Region
from ._strategy_args import (
    StrategyArgumentError,
    check_choice,
    check_count_range,
    check_integer,
    check_interval,
    check_number,
    check_type,
    validated,
)

__all__ = [
    "MAX_SHRINK",
    "SIGNS",
    "AgentParams",
    "StrategyArgumentError",
    "agent_configurations",
    "agent_params",
    "boundary_configurations",
    "boundary_scenarios",
    "convex_regions",
    "densities",
    "gain_fractions",
    "headings",
    "moving_densities",
    "outward_headings",
    "scenarios",
]


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: float(10.0**e))


def _regions_args(*, min_scale: float = 1e-2, max_scale: float = 1e4, max_vertices: int = 8,
                  max_aspect: float = 30.0) -> None:
    check_interval("min_scale", min_scale, "max_scale", max_scale, min_value=0.0, exclude_min=True,
                   exclude_max=True)
    check_integer("max_vertices", max_vertices, min_value=3)
    check_number("max_aspect", max_aspect, min_value=1.0, exclude_max=True)


def _shared_config_args(*, min_agents: int = 1, max_agents: int = 12, margin: float = 0.02,
                        min_separation: float = 0.02, min_slack: float = 1e-6, max_slack: float = 1e-2,
                        max_near: int = 4, **_: Any) -> None:
    check_count_range("min_agents", min_agents, "max_agents", max_agents)
    check_number("margin", margin, min_value=0.0, max_value=1.0, exclude_max=True)
    check_number("min_separation", min_separation, min_value=0.0, max_value=1.0, exclude_max=True)
    check_interval("min_slack", min_slack, "max_slack", max_slack, min_value=0.0, max_value=1.0,
                   exclude_min=True, exclude_max=True)
    check_integer("max_near", max_near, min_value=1)


def _config_args(*, region: Region, **kw: Any) -> None:
    check_type("region", region, Region)
    _shared_config_args(**kw)


def _boundary_scenario_args(**kw: Any) -> None:
    _shared_config_args(**kw)


def _params_args(*, n: int, region: Region, signs: str = "either") -> None:
    check_integer("n", n, min_value=1)
    check_type("region", region, Region)
    check_choice("signs", signs, SIGNS)


def _scenario_args(*, min_agents: int = 1, max_agents: int = 8, mixture: bool = False,
                   region: Region | None = None, signs: str = "either") -> None:
    check_count_range("min_agents", min_agents, "max_agents", max_agents)
    check_type("mixture", mixture, bool)
    check_type("region", region, Region, allow_none=True)
    check_choice("signs", signs, SIGNS)


def _densities_args(*, region: Region, allow_mixture: bool = True) -> None:
    check_type("region", region, Region)
    check_type("allow_mixture", allow_mixture, bool)


#: The values of ``agent_params(signs=...)`` and ``scenarios(signs=...)``.
SIGNS = ("either", "positive")


@validated(_regions_args)
@st.composite
def convex_regions(draw: st.DrawFn, *, min_scale: float = 1e-2, max_scale: float = 1e4,
                   max_vertices: int = 8, max_aspect: float = 30.0) -> Region:
    """Convex polygons: hulls of random points, stretched (thin) and sheared (skewed), scaled
    by ``10**U(log10 min_scale, log10 max_scale)`` and translated up to ten times that.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     r = convex_regions(max_vertices=5).example()
    >>> isinstance(r, Region), 3 <= len(r.vertices), r.area > 0
    (True, True, True)
    """
    from scipy.spatial import ConvexHull, QhullError

    k = draw(st.integers(3, max_vertices))
    pts = np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=k, max_size=k)))
    aspect = draw(st.one_of(st.just(1.0), _log_uniform(1.0, max_aspect)))
    shear = draw(st.one_of(st.just(0.0), st.floats(-2.0, 2.0)))
    angle = draw(st.floats(-np.pi, np.pi))
    scale = draw(st.one_of(st.just(1.0), _log_uniform(min_scale, max_scale)))
    offset = np.array(draw(st.tuples(st.floats(-10, 10), st.floats(-10, 10)))) * scale
    pts = pts @ np.array([[1.0, shear], [0.0, 1.0 / aspect]]).T
    c, s = np.cos(angle), np.sin(angle)
    pts = pts @ np.array([[c, -s], [s, c]]).T * scale + offset
    try:
        hull = ConvexHull(pts)
    except QhullError:
        draw(st.nothing())  # degenerate (collinear) draw: reject
    v = pts[hull.vertices]
    # a usable region: not a sliver relative to its own size
    if hull.volume < 1e-3 * (np.ptp(v, axis=0).max() ** 2) / max_aspect:
        draw(st.nothing())
    try:
        return Region.from_vertices(v)
    except RegionError:
        draw(st.nothing())
    raise AssertionError("unreachable")  # pragma: no cover


@validated(_densities_args)
@st.composite
def densities(draw: st.DrawFn, region: Region, *, allow_mixture: bool = True) -> Density:
    """Uniform, or a Gaussian mixture of 1-3 bumps sized to the region with a positive floor.

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     d = densities(square).example()
    >>> isinstance(d, (Uniform, GaussianMixture))
    True
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     isinstance(densities(square, allow_mixture=False).example(), Uniform)
    True
    """
    if not allow_mixture or draw(st.booleans()):
        return Uniform(draw(st.sampled_from([1.0, 0.5, 3.0])))
    means, covs, weights = draw(_bumps(region))
    return GaussianMixture(means, covs, weights, base=0.05 / region.area, degree=10, refine=1)


@st.composite
def _bumps(draw: st.DrawFn, region: Region) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """1-3 Gaussian bumps sized to ``region``'s bounding box: means (K, 2), covariances (K, 2, 2), weights (K,)."""
    k = draw(st.integers(1, 3))
    lo, hi = region.vertices.min(0), region.vertices.max(0)
    span = float((hi - lo).max())
    means = [lo + (hi - lo) * np.array(draw(st.tuples(st.floats(0, 1), st.floats(0, 1)))) for _ in range(k)]
    covs = []
    for _ in range(k):
        sx, sy = (draw(st.floats(0.1, 0.6)) * span for _ in range(2))
        rho = draw(st.floats(-0.8, 0.8))
        covs.append([[sx**2, rho * sx * sy], [rho * sx * sy, sy**2]])
    weights = [draw(st.floats(0.2, 2.0)) for _ in range(k)]
    return np.array(means), np.array(covs), np.array(weights)


def _moving_args(*, region: Region, fixed_rule: bool = False) -> None:
    check_type("region", region, Region)
    check_type("fixed_rule", fixed_rule, bool)


#: The longest-lived shrinking bump :func:`moving_densities` draws dies at ``1 / MAX_SHRINK`` s.
MAX_SHRINK = 0.2


@validated(_moving_args)
@st.composite
def moving_densities(draw: st.DrawFn, region: Region, *, fixed_rule: bool = False) -> MovingGaussianMixture:
    """A :class:`~coverage_ctrl.MovingGaussianMixture` of 1-3 bumps sized to ``region`` (as :func:`densities`)
    that drift (up to one box size per second in each axis), circle (radius up to 0.3 box sizes, up to 2
    rad/s) and spread or shrink (``growth`` in ``[-MAX_SHRINK, 0.5]`` 1/s: alive for at least ``1 / MAX_SHRINK``
    = 5 s), with a positive floor. Shrinks towards one still bump at the box's corner. ``fixed_rule``: its
    snapshots integrate with the fixed rule of :func:`densities` (degree 10, refined once) instead of the adaptive
    one, so that a cell's nodes do not depend on the other cells (distributedness is checked to 1e-12).

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     d = moving_densities(square).example()
    >>> isinstance(d, MovingGaussianMixture), d.life >= 1 / MAX_SHRINK
    (True, True)
    """
    means, covs, weights = draw(_bumps(region))
    k = len(weights)
    span = float((region.vertices.max(0) - region.vertices.min(0)).max())
    unit = st.floats(-1, 1)
    velocities = np.array([[draw(unit) * span, draw(unit) * span] for _ in range(k)])
    radii = np.array([draw(st.floats(0, 0.3)) * span for _ in range(k)])
    rates = np.array([draw(st.floats(-2, 2)) for _ in range(k)])
    phases = np.array([draw(st.floats(-np.pi, np.pi)) for _ in range(k)])
    growth = np.array([draw(st.floats(-MAX_SHRINK, 0.5)) for _ in range(k)])
    rule = {"degree": 10, "refine": 1} if fixed_rule else {}
    return MovingGaussianMixture(means, covs, weights, velocities=velocities, radii=radii, angular_rates=rates,
                                 phases=phases, growth=growth, base=0.05 / region.area, **rule)


@validated(_config_args)
@st.composite
def agent_configurations(draw: st.DrawFn, region: Region, *, min_agents: int = 1, max_agents: int = 12,
                         margin: float = 0.02, min_separation: float = 0.02) -> NDArray[np.float64]:
    """Agents strictly inside ``region``: each drawn in a fan triangle from the centre, then
    pulled toward the centre by ``margin`` (relative), pairwise at least
    ``min_separation * diameter`` apart (``min_separation (8 / n)^2`` for ``n > 8``, so that
    large swarms in thin regions are not all rejected). Shape (n, 2).

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     z = agent_configurations(square, max_agents=4).example()
    >>> z.shape[1], 1 <= len(z) <= 4, bool(square.contains(z).all())
    (2, True, True)
    """
    n = draw(st.integers(min_agents, max_agents))
    v = region.vertices
    c = region.center
    m = len(v)
    pts = []
    for _ in range(n):
        j = draw(st.integers(0, m - 1))
        a, b = draw(st.floats(0, 1)), draw(st.floats(0, 1))
        if a + b > 1:
            a, b = 1 - a, 1 - b
        p = c + a * (v[j] - c) + b * (v[(j + 1) % m] - c)
        pts.append(c + (1 - margin) * (p - c))
    z = np.array(pts)
    _require_separation(draw, z, region, min_separation)
    return z


def _require_separation(draw: st.DrawFn, z: NDArray[np.float64], region: Region, min_separation: float) -> None:
    n = len(z)
    if n > 1:
        d = np.linalg.norm(z[:, None] - z[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        if d.min() < min_separation * min(1.0, 8.0 / n) ** 2 * region.diameter:
            draw(st.nothing())


@validated(_config_args)
@st.composite
def boundary_configurations(draw: st.DrawFn, region: Region, *, min_agents: int = 1, max_agents: int = 16,
                            min_slack: float = 1e-6, max_slack: float = 1e-2, max_near: int = 4,
                            min_separation: float = 0.02) -> NDArray[np.float64]:
    """Agents of which 1 to ``max_near`` sit next to an edge or a vertex, the rest as in
    :func:`agent_configurations`. Shape (n, 2).

    A near agent is put on the segment from a boundary point ``p`` (a vertex, or a point of
    an edge) to the region's centre, at the distance that gives it a slack of
    ``10**U(log10 min_slack, log10 max_slack)`` times the inradius (slack is affine along
    the segment; at a vertex it is the smaller of the two edges'). Near agents come first.

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     z = boundary_configurations(square, max_agents=4, max_slack=1e-3).example()
    >>> z.shape[1], 1 <= len(z) <= 4, bool(np.all(square.slack(z).min(axis=1) > 0))
    (2, True, True)
    >>> bool(square.slack(z[:1]).min() <= 1e-3 * square.inradius * (1 + 1e-9))   # the first agent is a near one
    True
    """
    n = draw(st.integers(min_agents, max_agents))
    k = draw(st.integers(1, min(n, max_near)))
    v, c, m = region.vertices, region.center, len(region.vertices)
    s_c = region.slack(c[None])[0]
    near = []
    for _ in range(k):
        j = draw(st.integers(0, m - 1))
        a = draw(st.one_of(st.just(0.0), st.floats(0.0, 1.0)))  # 0: the vertex itself
        p = v[j] + a * (v[(j + 1) % m] - v[j])
        s_p = region.slack(p[None])[0]
        active = s_p <= 1e-9 * region.diameter
        rate = float(np.min((s_c - s_p)[active])) if active.any() else float(np.min(s_c - s_p))
        target = float(draw(_log_uniform(min_slack, max_slack))) * region.inradius
        near.append(p + (target / rate) * (c - p))
    z = np.array(near)
    if n > k:
        z = np.vstack([z, draw(agent_configurations(region, min_agents=n - k, max_agents=n - k))])
    if not np.all(region.slack(z).min(axis=1) > 0):
        draw(st.nothing())  # rounding put a near agent on the boundary: reject
    _require_separation(draw, z, region, min_separation)
    return z


def outward_headings(region: Region, z: NDArray[np.float64]) -> NDArray[np.float64]:
    """The heading (rad) of the outward normal of each point's nearest edge, shape (n,).

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> np.round(outward_headings(square, np.array([[0.5, 0.01], [0.99, 0.5]])) / np.pi, 12).tolist()
    [-0.5, 0.0]
    """
    normal = region.A[np.argmin(region.slack(z), axis=1)]
    return np.arctan2(normal[:, 1], normal[:, 0])


@validated(_boundary_scenario_args)
@st.composite
def boundary_scenarios(draw: st.DrawFn, *, min_agents: int = 1, max_agents: int = 16,
                       min_slack: float = 1e-6, max_slack: float = 1e-2) -> Scenario:
    """Scenarios that start in the hard states: some virtual centres next to an edge or a
    vertex (:func:`boundary_configurations`, slack down to ``min_slack`` x inradius), every
    heading within 1 rad of its nearest edge's outward normal (pointing out of the region).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     s = boundary_scenarios(max_agents=3).example()
    >>> isinstance(s, Scenario), 1 <= s.n <= 3, bool(s.region.contains(s.z0).all())
    (True, True, True)
    """
    region = draw(convex_regions())
    z = draw(boundary_configurations(region, min_agents=min_agents, max_agents=max_agents,
                                     min_slack=min_slack, max_slack=max_slack))
    n = len(z)
    p = draw(agent_params(n, region))
    th = outward_headings(region, z) + np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
    pose = poses_from_centers(z, th, p.v, p.omega0)
    try:
        return Scenario(region, pose, p.v, p.omega0, p.w_max, name="hypothesis-boundary")
    except ValueError:
        draw(st.nothing())  # the pose round trip moved a centre out: reject
    raise AssertionError("unreachable")  # pragma: no cover


def headings(n: int) -> st.SearchStrategy[NDArray[np.float64]]:
    """``n`` headings in ``[-pi, pi]`` (rad).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     th = headings(4).example()
    >>> th.shape, bool(np.all(np.abs(th) <= np.pi))
    ((4,), True)
    """
    check_integer("n", n, min_value=0)
    return st.lists(st.floats(-np.pi, np.pi), min_size=n, max_size=n).map(np.array)


@dataclass(frozen=True)
class AgentParams:
    """Per-agent ``v`` (length/s), ``omega0`` (rad/s, either sign) and ``w_max`` (rad/s).

    Examples
    --------
    >>> p = AgentParams(v=np.array([1.0]), omega0=np.array([-0.5]), w_max=np.array([1.0]))
    >>> float(p.v[0] / abs(p.omega0[0]))   # the orbit radius
    2.0
    """

    v: NDArray[np.float64]
    omega0: NDArray[np.float64]
    w_max: NDArray[np.float64]


@validated(_params_args)
@st.composite
def agent_params(draw: st.DrawFn, n: int, region: Region, *, signs: str = "either") -> AgentParams:
    """``w_max`` in [0.1, 5] rad/s, ``|omega0|`` in [5%, 95%] of it, orbit radius ``v/|omega0|``
    from 0.1% to 20% of the region's diameter.

    Examples
    --------
    >>> square = Region.rectangle(0, 0, 1, 1)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     p = agent_params(3, square, signs="positive").example()
    >>> isinstance(p, AgentParams), p.v.shape, bool(np.all(p.omega0 > 0)), bool(np.all(p.omega0 < p.w_max))
    (True, (3,), True, True)
    >>> radius = p.v / np.abs(p.omega0) / square.diameter
    >>> bool(np.all((radius >= 1e-3 * (1 - 1e-9)) & (radius <= 0.2 * (1 + 1e-9))))
    True
    """
    w_max = draw(st.floats(0.1, 5.0))
    frac = np.array(draw(st.lists(st.floats(0.05, 0.95), min_size=n, max_size=n)))
    sign = np.ones(n) if signs == "positive" else np.array(
        draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=n, max_size=n)))
    omega0 = sign * frac * w_max
    radius = np.array(draw(st.lists(_log_uniform(1e-3, 0.2), min_size=n, max_size=n))) * region.diameter
    return AgentParams(v=radius * np.abs(omega0), omega0=omega0, w_max=np.full(n, w_max))


def gain_fractions() -> st.SearchStrategy[float]:
    """A gain as a fraction of its admissible bound, in (0, 1].

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     f = gain_fractions().example()
    >>> isinstance(f, float), 0 < f <= 1
    (True, True)
    """
    return st.floats(0.01, 1.0)


@validated(_scenario_args)
@st.composite
def scenarios(draw: st.DrawFn, *, min_agents: int = 1, max_agents: int = 8, mixture: bool = False,
              region: Region | None = None, signs: str = "either") -> Scenario:
    """A whole scenario: region, agents strictly inside, headings, per-agent parameters.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     s = scenarios(max_agents=3).example()
    >>> isinstance(s, Scenario), 1 <= s.n <= 3, bool(s.region.contains(s.z0).all())
    (True, True, True)
    """
    region = draw(convex_regions()) if region is None else region
    z = draw(agent_configurations(region, min_agents=min_agents, max_agents=max_agents))
    n = len(z)
    p = draw(agent_params(n, region, signs=signs))
    th = draw(headings(n))
    density = draw(densities(region, allow_mixture=mixture))
    pose = poses_from_centers(z, th, p.v, p.omega0)
    return Scenario(region, pose, p.v, p.omega0, p.w_max, density=density, name="hypothesis")

