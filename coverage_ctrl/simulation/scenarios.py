"""Named scenarios: the paper's, the authors' lab and simulation settings, swarms, random ones.

Every function is deterministic for a given seed. The controller the authors used
on ``lab`` and ``sim6`` is ``BLFController(switching="sigmoid", eps=2.0)``: their
``gamma_rel = 1`` means ``gamma = |w0|``, which on these scenarios equals (lab) or
is below (sim6) the eq. (16) bound ``w_max - |w0|``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._common.validation import is_integer, is_real
from ..control.dynamics import poses_from_centers
from ..control.problem import Scenario
from ..geometry.density import Density, Uniform
from ..geometry.moving import MovingGaussianMixture, TimeVaryingDensity
from ..geometry.region import Region, random_points
from ..geometry.tessellation import tessellate

__all__ = [
    "AUTHORS_CASES",
    "MOVING_CVT_RTOL",
    "MOVING_LLOYD_MAX",
    "MOVING_OFFSET",
    "MOVING_SCENARIOS",
    "PAPER_REGION",
    "ROBOTARIUM_MAX",
    "ROBOTARIUM_ROBOT",
    "authors_case",
    "circling_gaussian",
    "lab",
    "moving_gaussian",
    "paper",
    "random_scenario",
    "restart",
    "robotarium",
    "sim6",
    "splitting_mixture",
    "swarm",
]

#: The convex pentagon of the paper's simulations.
PAPER_REGION = Region.from_vertices([(0, 0), (300, 0), (800, 300), (300, 600), (0, 300)])


def paper() -> Scenario:
    """The paper's Section IV setting: 3 agents in the pentagon, ``w_max = 0.5`` rad/s.

    The paper gives only the region, N = 3, non-identical ``v_k`` and the input bound;
    the rest is ours: ``v = (15, 20, 25)`` length/s, ``omega0 = (0.25, -0.2, 0.3)`` rad/s
    (one agent orbits clockwise), initial virtual centres clustered near the corner
    ``(0, 0)`` so that they must spread out, ``dt = 0.05`` s, 400 s.

    Examples
    --------
    >>> s = paper()
    >>> s.n, float(s.w_max[0]), s.v.tolist()
    (3, 0.5, [15.0, 20.0, 25.0])
    """
    v = np.array([15.0, 20.0, 25.0])
    omega0 = np.array([0.25, -0.2, 0.3])
    z0 = np.array([[60.0, 40.0], [130.0, 70.0], [50.0, 140.0]])
    pose0 = poses_from_centers(z0, [0.3, 2.0, -1.2], v, omega0)
    return Scenario(PAPER_REGION, pose0, v, omega0, 0.5, name="paper", dt=0.05, duration=400.0)


def random_scenario(
    region: Region,
    n: int,
    seed: int | None = None,
    *,
    v: float | tuple[float, float] = 1.0,
    omega0: float | tuple[float, float] = 0.5,
    w_max: float = 1.0,
    signs: str = "positive",
    density: Density | TimeVaryingDensity | None = None,
    margin: float | None = None,
    min_separation: float | None = None,
    name: str | None = None,
    dt: float = 0.01,
    duration: float = 100.0,
    safety_radius: float = 0.0,
) -> Scenario:
    """Seeded random initial conditions in any region.

    Parameters
    ----------
    region : Region
    n : int
    seed : int, optional
    v, omega0 : float or (low, high)
        A value for every agent, or a uniform range to draw each agent's from.
    w_max : float
    signs : {"positive", "random"}
        Orbit directions: all anticlockwise, or a random sign per agent.
    density : Density, optional
    margin, min_separation : float, optional
        Of the initial virtual centres; default 2% of the region's diameter and
        ``0.2 sqrt(area / n)``.
    name : str, optional
    dt, duration : float
        Recommendations stored in the scenario.
    safety_radius : float
        The distance robots must keep (:class:`~coverage_ctrl.Scenario`); default 0.

    Examples
    --------
    >>> s = random_scenario(Region.rectangle(0, 0, 10, 10), 4, seed=1, signs="random")
    >>> s.n, bool(np.all(s.region.contains(s.z0)))
    (4, True)
    """
    if signs not in ("positive", "random"):
        raise ValueError(f"signs must be 'positive' or 'random'; got {signs!r}")
    rng = np.random.default_rng(seed)

    def draw(value: float | tuple[float, float], label: str) -> np.ndarray:
        if np.ndim(value) == 0:
            return np.full(n, float(value))
        lo, hi = value
        if not lo <= hi:
            raise ValueError(f"{label} range must have low <= high; got {value!r}")
        return rng.uniform(lo, hi, n)

    vv, om = draw(v, "v"), draw(omega0, "omega0")
    if signs == "random":
        om = om * rng.choice([-1.0, 1.0], n)
    margin = 0.02 * region.diameter if margin is None else margin
    min_sep = 0.2 * np.sqrt(region.area / n) if min_separation is None else min_separation
    z0 = random_points(region, n, rng, margin=margin, min_separation=min_sep)
    pose0 = poses_from_centers(z0, rng.uniform(-np.pi, np.pi, n), vv, om)
    return Scenario(region, pose0, vv, om, w_max, density=Uniform() if density is None else density,
                    name=name or f"random-{n}-seed{seed}", dt=dt, duration=duration, safety_radius=safety_radius)


#: The Robotarium's robots (its ``robotarium_abc``): top speed 0.2 m/s and turn rate ``2 v_max / d`` for the
#: body diameter ``d = 0.11`` m; its simulator steps 0.033 s; its certificates keep 0.12 m between robots.
ROBOTARIUM_ROBOT = {"v_max": 0.2, "omega_max": 2 * 0.2 / 0.11, "dt": 0.033, "safety_radius": 0.12}


#: The most robots :func:`robotarium` places (their look-ahead points 0.25 m apart, 0.12 m from the walls, at
#: random: well below the densest packing, so that a start is always found quickly).
ROBOTARIUM_MAX = 40


def robotarium(n: int = 6, seed: int = 0) -> Scenario:
    """The Robotarium's arena ``[-1.6, 1.6] x [-1, 1]`` m with ``n`` robots at random starts, 60 s.

    Its robots' turn-rate limit (``w_max = 3.64`` rad/s), step (0.033 s) and safety radius (0.12 m)
    (:data:`ROBOTARIUM_ROBOT`); speed ``v = 0.15`` m/s and ``|omega0| = 3`` rad/s (random signs), so that a
    differential-drive robot's look-ahead ``l = v / |omega0|`` is the Robotarium's 0.05 m (and its
    ``v_max`` 0.15, within the robots' 0.2). The look-ahead points (the virtual centres) start at least
    0.25 m apart and 0.12 m from the walls: inside the barrier certificate's safe set (``r + 2 l =
    0.22`` m apart, ``r / 2 + l = 0.11`` m from the walls), so the robots start at least 0.15 m apart.

    Examples
    --------
    >>> s = robotarium(20, seed=3)
    >>> s.n, s.name, s.region.vertices.min(axis=0).tolist(), s.safety_radius, round(float(s.w_max[0]), 3)
    (20, 'robotarium-20-seed3', [-1.6, -1.0], 0.12, 3.636)
    """
    if not (is_integer(n) and 1 <= n <= ROBOTARIUM_MAX):
        raise ValueError(f"n must be an integer from 1 to {ROBOTARIUM_MAX} (robots whose look-ahead points start "
                         f"0.25 m apart in the arena); got {n!r}")
    if not (is_integer(seed) and seed >= 0):  # found: None drew a new start at every call, named "seedNone"
        raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
    bot = ROBOTARIUM_ROBOT
    return random_scenario(Region.rectangle(-1.6, -1.0, 1.6, 1.0), n, seed, v=0.15, omega0=3.0, w_max=bot["omega_max"],
                           signs="random", margin=0.12, min_separation=0.25, name=f"robotarium-{n}-seed{seed}",
                           dt=bot["dt"], duration=60.0, safety_radius=bot["safety_radius"])


def lab(seed: int = 0) -> Scenario:
    """The authors' robot lab: 6 unicycles in ``[20, 4000] x [20, 2800]`` mm.

    ``v = 160`` mm/s, ``w0 = 0.8`` rad/s (orbit radius 200 mm), ``w_max = 1.6`` rad/s,
    uniform density; ``dt = 0.05`` s (the robots logged every ~49 ms), 120 s. Initial
    virtual centres are seeded, at least 150 mm from the walls.

    Examples
    --------
    >>> s = lab(1)
    >>> s.n, s.name, float(s.v[0]), float(s.omega0[0]), float(s.w_max[0]), s.dt
    (6, 'lab-seed1', 160.0, 0.8, 1.6, 0.05)
    >>> bool(np.all(s.region.slack(s.z0) >= 150.0))
    True
    >>> bool(np.array_equal(s.z0, lab(1).z0))   # deterministic per seed
    True
    """
    region = Region.rectangle(20, 20, 4000, 2800)
    return random_scenario(region, 6, seed, v=160.0, omega0=0.8, w_max=1.6, margin=150.0,
                           name=f"lab-seed{seed}", dt=0.05, duration=120.0)


def sim6(seed: int = 0) -> Scenario:
    """The authors' simulation: 6 agents in ``800 x 600``, ``v = 40``, ``w0 = 0.8``, ``w_max = 2``.

    ``dt = 0.01`` s and up to 50 000 steps (500 s) as in their code.

    Examples
    --------
    >>> s = sim6()
    >>> s.n, s.name, float(s.v[0]), float(s.w_max[0]), s.dt, s.duration
    (6, 'sim6-seed0', 40.0, 2.0, 0.01, 500.0)
    >>> float(s.region.area)
    480000.0
    """
    region = Region.rectangle(0, 0, 800, 600)
    return random_scenario(region, 6, seed, v=40.0, omega0=0.8, w_max=2.0, margin=20.0,
                           name=f"sim6-seed{seed}", dt=0.01, duration=500.0)


#: The authors' three initial-pose cases (their ``Config.m``, MATLAB code of the journal version): per case,
#: the rows ``x``, ``y`` (length) and ``theta`` (rad) of their six robots (columns).
AUTHORS_CASES: dict[int, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {
    1: ((60.68, 624.4, 350.6, 579.2, 782.5, 430.3), (301.0, 43.43, 161.5, 299.7, 408.0, 482.4),
        (2.394, 0.414, 1.810, 5.715, 1.341, 2.84)),
    2: ((177.1, 696.9, 165.7, 734.8, 390.3, 489.3), (459.7, 311.5, 177.7, 113.1, 48.70, 443.5),
        (2.773, 0.995, 5.529, 1.722, 2.603, 1.860)),
    3: ((349.1, 20.24, 439.9, 348.4, 336.6, 263.8), (123.2, 371.5, 180.3, 159.6, 372.3, 317.5),
        (0.845, 3.227, 1.159, 4.934, 5.366, 3.105)),
}


def authors_case(case: int = 1) -> Scenario:
    """The authors' own simulation, one of their three initial-pose cases (:data:`AUTHORS_CASES`): 6 robots in
    ``800 x 600``, ``v = 40``, ``w0 = 0.8``, ``w_max = 2`` (their ``wSat``), ``dt = 0.01`` s, 500 s.

    Examples
    --------
    >>> s = authors_case(2)
    >>> s.name, s.n, s.pose0[0].tolist(), s.dt
    ('authors-case2', 6, [177.1, 459.7, 2.773], 0.01)
    >>> authors_case(4)
    Traceback (most recent call last):
    ...
    ValueError: case must be 1, 2 or 3 (the authors' Config.m has three); got 4
    """
    if not is_integer(case) or case not in AUTHORS_CASES:
        raise ValueError(f"case must be 1, 2 or 3 (the authors' Config.m has three); got {case!r}")
    pose0 = np.array(AUTHORS_CASES[case], dtype=float).T
    return Scenario(Region.rectangle(0, 0, 800, 600), pose0, 40.0, 0.8, 2.0, name=f"authors-case{case}",
                    dt=0.01, duration=500.0)


def swarm(n: int = 100, seed: int = 0, density: Density | None = None,
          omega0: float | ArrayLike = 2.0) -> Scenario:
    """A larger run: ``n`` agents (100 by default) in ``800 x 600``, ``v = 10``, ``w0 = 2``.

    The authors do not state ``w_max`` for it; we take ``w_max = 4`` rad/s, so that their
    ``gamma_rel = 1`` (``gamma = 2``) is exactly the eq. (16) bound. ``dt = 0.01`` s, 60 s.

    Examples
    --------
    >>> s = swarm(5, seed=1)
    >>> s.n, s.name, float(s.w_max[0]), s.omega0.tolist()
    (5, 'swarm-5-seed1', 4.0, [2.0, 2.0, 2.0, 2.0, 2.0])
    >>> bool(np.all(s.region.contains(s.z0)))
    True
    """
    region = Region.rectangle(0, 0, 800, 600)
    return random_scenario(region, n, seed, v=10.0, omega0=omega0, w_max=4.0, density=density,
                           name=f"swarm-{n}-seed{seed}", dt=0.01, duration=60.0)


def restart(base: Scenario, seed: int, *, around: ArrayLike | None = None, radius: float | None = None,
            margin: float | None = None, name: str | None = None) -> Scenario:
    """``base`` from a new seeded initial state: its agents, region, density, ``dt`` and horizon, with new
    virtual centres and headings.

    Parameters
    ----------
    base : Scenario
    seed : int
        The start's seed (the same seed gives the same start).
    around : array_like, shape (N, 2), optional
        Centres to start near: each agent's centre is drawn uniformly from the disc of ``radius`` about
        its row (redrawn until it is ``margin`` inside the region). Default: uniformly in the region,
        at least ``0.2 sqrt(area / N)`` apart.
    radius : float, optional
        Required with ``around``; > 0.
    margin : float, optional
        Least slack of a new centre; default 2% of the region's diameter.
    name : str, optional
        Default ``"{base.name}-start{seed}"``.

    Examples
    --------
    >>> a, b = restart(paper(), 1), restart(paper(), 1)
    >>> bool(np.array_equal(a.pose0, b.pose0)), a.name, a.n, bool(np.all(a.region.contains(a.z0)))
    (True, 'paper-start1', 3, True)
    >>> near = restart(paper(), 2, around=paper().z0 + 100.0, radius=5.0)
    >>> bool(np.all(np.linalg.norm(near.z0 - (paper().z0 + 100.0), axis=1) <= 5.0))
    True
    """
    if not is_integer(seed) or seed < 0:
        raise ValueError(f"seed must be an int >= 0; got {seed!r}")
    region, n = base.region, base.n
    margin = 0.02 * region.diameter if margin is None else margin
    if not (is_real(margin) and np.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be a finite length >= 0; got {margin!r}")
    margin = float(margin)
    rng = np.random.default_rng([int(seed), 0x5EED])
    if around is None:
        if radius is not None:
            raise ValueError("radius needs around (the centres to start near)")
        z0 = random_points(region, n, rng, margin=margin, min_separation=0.2 * np.sqrt(region.area / n))
    else:
        ref = np.asarray(around, dtype=float)
        if ref.shape != (n, 2):
            raise ValueError(f"around must have shape ({n}, 2) (one centre per agent); got {ref.shape}")
        if radius is None or not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"radius must be finite and > 0 with around; got {radius!r}")
        z0 = np.empty((n, 2))
        for k in range(n):  # per agent, at most 1000 draws: setup, not the hot path
            for _ in range(1000):
                r, a = radius * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
                q = ref[k] + r * np.array([np.cos(a), np.sin(a)])
                if region.slack(q[None]).min() >= margin:
                    z0[k] = q
                    break
            else:
                raise ValueError(f"around[{k}] = {ref[k].tolist()}: no point of the disc of radius {radius:g} is "
                                 f"{margin:g} inside the region")
        gaps = np.linalg.norm(z0[:, None] - z0[None], axis=-1) + np.diag(np.full(n, np.inf))
        if n > 1 and not gaps.min() > 1e-9 * region.diameter:
            i, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
            raise ValueError(f"the centres drawn for agents {i} and {j} coincide (radius {radius:g} about "
                             f"around[{i}] = {ref[i].tolist()} and around[{j}] = {ref[j].tolist()}): give distinct "
                             "centres or a larger radius")
    pose0 = poses_from_centers(z0, rng.uniform(-np.pi, np.pi, n), base.v, base.omega0)
    return Scenario(region, pose0, base.v, base.omega0, base.w_max, density=base.density,
                    name=name or f"{base.name}-start{seed}", dt=base.dt, duration=base.duration,
                    safety_radius=base.safety_radius)


#: A moving-density scenario's agents start at a centroidal tessellation of the density at t = 0: Lloyd's
#: iteration from seeded random points until every centre is within ``MOVING_CVT_RTOL`` cell sizes (``sqrt(area /
#: n)``) of its centroid, at most ``MOVING_LLOYD_MAX`` iterations (found by an attack: 40 iterations left N = 20
#: and 50 far enough from it that dC/dz had eigenvalues up to 8.3 at the start; converging takes 100 to 1 100);
#: each is then moved ``MOVING_OFFSET`` cell sizes in a seeded random direction.
MOVING_CVT_RTOL = 1e-4
MOVING_LLOYD_MAX = 3000
MOVING_OFFSET = 0.1


def _moving(region: Region, density: MovingGaussianMixture, n: int, seed: int, name: str) -> Scenario:
    """``n`` agents near a centroidal tessellation of the density at ``t = 0`` (Lloyd's iteration to
    ``MOVING_CVT_RTOL`` from seeded random points, each agent then moved ``MOVING_OFFSET`` cell sizes in a
    random direction, so that the error starts well above zero and its decay shows), 20 s at ``dt = 0.02`` s.
    The tracking laws assume ``I - dC/dz`` invertible along the run; far from a centroidal state it need not
    be (found: from random starts in the circling scenario, ``dC/dz`` had eigenvalues 1.5 and 1.04 and
    TVD-C's first step left the region)."""
    if not (is_integer(n) and 1 <= n <= 50):
        raise ValueError(f"n must be an integer from 1 to 50; got {n!r}")
    if not (is_integer(seed) and seed >= 0):
        raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
    rng = np.random.default_rng(seed)
    cell = float(np.sqrt(region.area / n))
    z = random_points(region, n, rng, margin=0.05 * region.diameter, min_separation=0.1 * cell)
    start = density.at(0.0)
    for _ in range(MOVING_LLOYD_MAX):
        c = tessellate(z, region, start).centroid
        done = float(np.linalg.norm(c - z, axis=1).max()) <= MOVING_CVT_RTOL * cell
        z = c
        if done:
            break
    angle = rng.uniform(-np.pi, np.pi, n)
    moved = z + MOVING_OFFSET * cell * np.column_stack([np.cos(angle), np.sin(angle)])
    z = np.where((region.slack(moved).min(axis=-1) > 0.01 * region.diameter)[:, None], moved, z)
    v, omega0 = np.full(n, 20.0), np.full(n, 0.25)
    return Scenario(region, poses_from_centers(z, rng.uniform(-np.pi, np.pi, n), v, omega0), v, omega0, 0.5,
                    density=density, name=f"{name}-{n}-seed{seed}", dt=0.02, duration=20.0)


def moving_gaussian(n: int = 6, seed: int = 0) -> Scenario:
    """A Gaussian (width 80) crossing the paper's pentagon left to right at 25 length/s in 20 s.

    Its mean goes from (150, 300) to (650, 300); a floor of 2% of the mean density keeps every cell's
    mass positive. ``n`` agents near its centroidal tessellation at ``t = 0``; ``dt = 0.02`` s.

    Examples
    --------
    >>> s = moving_gaussian()
    >>> s.n, s.name, s.density.mean_at(20.0).tolist(), s.duration
    (6, 'moving-gaussian-6-seed0', [[650.0, 300.0]], 20.0)
    """
    g = MovingGaussianMixture([[150.0, 300.0]], [6400.0 * np.eye(2)], [1.0], velocities=[[25.0, 0.0]],
                              base=0.02 / PAPER_REGION.area)
    return _moving(PAPER_REGION, g, n, seed, "moving-gaussian")


#: The rectangle the circling Gaussian goes round.
CIRCLE_REGION = Region.rectangle(0, 0, 1000, 600)


def circling_gaussian(n: int = 6, seed: int = 0) -> Scenario:
    """A Gaussian (width 100) circling the middle of a 1000 x 600 rectangle once in 20 s, radius 200.

    Examples
    --------
    >>> s = circling_gaussian()
    >>> s.density.mean_at(0.0).tolist(), s.density.mean_at(10.0).round(9).tolist()
    ([[700.0, 300.0]], [[300.0, 300.0]])
    """
    g = MovingGaussianMixture([[700.0, 300.0]], [1e4 * np.eye(2)], [1.0], radii=[200.0],
                              angular_rates=[2 * np.pi / 20.0], base=0.02 / CIRCLE_REGION.area)
    return _moving(CIRCLE_REGION, g, n, seed, "circling-gaussian")


def splitting_mixture(n: int = 6, seed: int = 0) -> Scenario:
    """Two Gaussians (width 60) that start 140 apart about (400, 300) in the pentagon and part at 15 length/s
    each, left and right, spreading (covariance doubled by 20 s).

    Examples
    --------
    >>> s = splitting_mixture()
    >>> s.density.mean_at(20.0).tolist()
    [[30.0, 300.0], [770.0, 300.0]]
    """
    g = MovingGaussianMixture([[330.0, 300.0], [470.0, 300.0]], [3600.0 * np.eye(2)] * 2, [0.5, 0.5],
                              velocities=[[-15.0, 0.0], [15.0, 0.0]], growth=[0.05, 0.05],
                              base=0.02 / PAPER_REGION.area)
    return _moving(PAPER_REGION, g, n, seed, "splitting-mixture")


#: The moving-density scenarios by name.
MOVING_SCENARIOS = {"moving-gaussian": moving_gaussian, "circling-gaussian": circling_gaussian,
                    "splitting-mixture": splitting_mixture}
