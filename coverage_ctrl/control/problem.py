"""The contract between the simulator, the controllers and the verifier.

* :class:`Scenario`: a coverage problem (region, density, initial poses, parameters);
* :class:`Observation`: what the agents know at one sampling instant, built by
  :meth:`Observation.from_scenario` in the simulator and the verifier alike;
* :class:`Controller`: the interface a controller implements, with its defaults;
* :data:`INPUT_RTOL`: the rounding allowance of the claim ``|u_k| <= w_max_k``.

This module imports only the core math (region, density, tessellation, Jacobian, BLF)
and the agent models, never the simulator or a controller, so every layer above can
import it without a cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from .._common.errors import DensityError
from .._common.validation import check_finite, is_real, per_agent
from ..geometry.density import Density, Uniform, check_density
from ..geometry.jacobian import BlockJacobian, centroid_jacobian
from ..geometry.moving import CentroidRate, TimeVaryingDensity, centroid_rate, density_life, is_moving
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation
from .blf import BARRIERS, blf_gradient
from .declared import Claim, declared_claims
from .dynamics import virtual_centers

__all__ = ["INPUT_RTOL", "RATE_CHECK_RTOL", "RATE_CHECK_STEP", "RATE_CHECK_TIMES", "Controller", "Observation",
           "Scenario", "check_rate"]

#: A moving density's ``rate_values`` is compared (:func:`check_rate`) with a second-order one-sided difference of
#: its snapshots over ``RATE_CHECK_STEP`` times the shorter of the horizon and 1 s (found by an attack: a step
#: proportional to the duration called the circling Gaussian's own rate wrong over 1e5 s), to ``RATE_CHECK_RTOL``.
RATE_CHECK_STEP = 1e-6
RATE_CHECK_RTOL = 1e-3

#: The fractions of a horizon at which :func:`check_rate` compares a moving density's rate with its snapshots:
#: irrational ones (found by an attack: a wrong rate of a bump circling once per horizon vanished at exactly 0,
#: a half and the end, the times checked before).
RATE_CHECK_TIMES = (0.0, 1 / np.pi, (np.sqrt(5) - 1) / 2, 1.0)


def check_rate(density: TimeVaryingDensity, region: Region, z0: NDArray[np.float64], start: float,
               end: float) -> None:
    """Refuse a moving density whose ``rate_values`` is not the time derivative of its snapshots, or whose
    snapshot is negative or not finite, at :data:`RATE_CHECK_TIMES` of ``[start, end]`` (s), at the points
    ``z0`` (the initial centres), the region's centre and the midpoints between it and its vertices.

    The rate is compared with a second-order one-sided difference (forward; backward at ``end``, where the
    density's life may end) over ``h = RATE_CHECK_STEP min(end, 1 s)``, to ``RATE_CHECK_RTOL (|rate| + |fd|)``
    at each point plus ``1e-8 max phi / min(end, 1 s)`` (found by an attack: judged against ``max phi /
    duration``, a rate of 0 passed for a slow drift or a large floor). A check of finitely many points and times:
    a rate wrong only elsewhere passes it (the tracking claim trusts the rate).

    Parameters
    ----------
    density : TimeVaryingDensity
        The density checked.
    region : Region
        Its region (for the extra points).
    z0 : ndarray, shape (N, 2)
        The initial centres (length).
    start, end : float
        The horizon checked (s), ``0 <= start < end``.

    Raises
    ------
    ValueError
        Naming the time, the point and both values.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> s = scenarios.circling_gaussian()
    >>> check_rate(s.density, s.region, s.z0, 0.0, 20.0)   # its own rate: no error
    """
    q = np.vstack([z0, region.center, 0.5 * (region.vertices + region.center)])
    span = min(float(end), 1.0)
    h = RATE_CHECK_STEP * span
    for frac in RATE_CHECK_TIMES:
        t = start + frac * (end - start)
        sign = -1.0 if frac == 1.0 else 1.0  # forward differences, backward at the end
        try:
            phi = [np.asarray(density.at(t + sign * k * h)(q), dtype=float) for k in range(3)]
            rate = np.asarray(density.rate_values(q, t), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"the density could not be evaluated at t={t:g} s (within the run's horizon "
                             f"[{start:g}, {end:g}] s): {type(exc).__name__}: {exc}") from exc
        if not (np.all(np.isfinite(phi[0])) and np.all(phi[0] >= 0)):  # found: phi < 0 by the end was accepted
            k = int(np.argmax(~(np.isfinite(phi[0]) & (phi[0] >= 0))))
            raise ValueError(f"the density must be finite and >= 0 over the run; at t={t:g} s it is "
                             f"{float(phi[0][k])!r} at {q[k].tolist()}")
        fd = sign * (-3 * phi[0] + 4 * phi[1] - phi[2]) / (2 * h)
        allowed = RATE_CHECK_RTOL * (np.abs(rate) + np.abs(fd)) + 1e-8 * float(np.abs(phi[0]).max()) / span
        worst = int(np.argmax(np.abs(fd - rate) - allowed))
        if not abs(fd[worst] - rate[worst]) <= allowed[worst]:  # NaN too
            raise ValueError(f"density.rate_values is not the time derivative of density.at(t)(q): at "
                             f"{q[worst].tolist()} it gives {float(rate[worst])!r} at t = {t:g} s, a difference "
                             f"of the snapshots over {h:.3g} s gives {float(fd[worst])!r}")


#: ``|u_k| <= w_max_k (1 + INPUT_RTOL)`` counts as within the bound (rounding of ``w0 + gamma``).
INPUT_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class Scenario:
    """A coverage problem: region, density, initial poses and the agents' parameters.

    Parameters
    ----------
    region : Region
    pose0 : array_like, shape (N, 3)
        Initial ``(x, y, theta)`` (length, length, rad).
    v : float or array_like, shape (N,)
        Forward speeds, ``> 0`` (length/s).
    omega0 : float or array_like, shape (N,)
        Orbit rates, non-zero, either sign (rad/s), with ``|omega0| < w_max``.
    w_max : float or array_like, shape (N,)
        Turn-rate bounds (rad/s).
    density : Density or TimeVaryingDensity, optional
        A moving density (:mod:`coverage_ctrl.geometry.moving`) is evaluated at the current time by
        everything that tessellates (``density.at(t)``).
    name : str, optional
    dt, duration : float, optional
        Recommended step and horizon (s), used by :func:`simulate` when not given.
    safety_radius : float, optional
        The distance robots must keep between their positions (``pose[:, :2]``, not the centres), length,
        ``>= 0``; default 0 (only coinciding robots collide). The separation claim is measured against it.

    Raises
    ------
    TypeError
        ``region`` is no :class:`Region`, ``dt``/``duration`` are not numbers (``True``
        is not one), ``name`` is no ``str``, ``density`` is no
        :class:`~coverage_ctrl.geometry.density.Density`.
    ValueError
        A bad parameter (the message names it, the agent and the valid range), a density
        whose output at the initial centres does not have one value per point, or
        an initial virtual centre not strictly inside the region
        (:class:`~coverage_ctrl.AgentError`, naming the agent and its slack).

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> s = Scenario(Region.rectangle(0, 0, 10, 10), [[5, 3, 0], [2, 6, 1.0]], v=1.0,
    ...              omega0=[0.5, -0.5], w_max=1.0)
    >>> s.n, s.z0.round(3).tolist()
    (2, [[5.0, 5.0], [3.683, 4.919]])
    """

    region: Region
    pose0: NDArray[np.float64]
    v: NDArray[np.float64]
    omega0: NDArray[np.float64]
    w_max: NDArray[np.float64]
    density: Density | TimeVaryingDensity = field(default_factory=Uniform)
    name: str = "custom"
    dt: float = 0.01
    duration: float = 100.0
    safety_radius: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.region, Region):
            raise TypeError(f"region must be a Region; got {type(self.region).__name__}")
        pose = np.array(self.pose0, dtype=float)
        if pose.ndim != 2 or pose.shape[1] != 3 or len(pose) == 0:
            raise ValueError(f"pose0 must have shape (N, 3) with N >= 1; got shape {pose.shape}")
        check_finite("pose0", pose)
        n = len(pose)
        v = per_agent("v", self.v, n)
        omega0 = per_agent("omega0", self.omega0, n)
        w_max = per_agent("w_max", self.w_max, n)
        for name, arr, ok, rng in (("v", v, v > 0, "> 0"), ("omega0", omega0, omega0 != 0, "!= 0"),
                                   ("w_max", w_max, w_max > 0, "> 0")):
            bad = np.flatnonzero(~ok)
            if bad.size:
                raise ValueError(f"{name} must be {rng}; agent {int(bad[0])} has {name}={arr[bad[0]]!r}")
        bad = np.flatnonzero(np.abs(omega0) >= w_max)
        if bad.size:
            k = int(bad[0])
            raise ValueError(
                f"|omega0| must be < w_max so that the orbit is feasible; agent {k} has "
                f"|omega0|={abs(omega0[k]):.6g} >= w_max={w_max[k]:.6g} rad/s"
            )
        self._check_settings()
        pose.setflags(write=False)
        object.__setattr__(self, "pose0", pose)
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "omega0", omega0)
        object.__setattr__(self, "w_max", w_max)
        z0 = self.z0
        self.region.require_inside(z0, "initial virtual centres")
        if is_moving(self.density):  # its snapshot and rate at the start, at points they must take anyway
            self._check_moving(z0)
        else:
            check_density("density", self.density, z0)  # its output shape, at points it must take anyway

    def _check_moving(self, z0: NDArray[np.float64]) -> None:
        """A moving density within its life over the duration, its snapshot and rate at ``t = 0`` at the initial
        centres (shapes, finite rates), and :func:`check_rate` over the duration (found by an attack: a
        ``phi_t`` of 0 for a moving ``phi`` made a lagging law look exact to the tracking claim, which trusts
        ``phi_t``)."""
        density = self.density
        life = density_life(density)
        if not self.duration < life:  # the scenario's own horizon must lie within the density's life
            raise ValueError(f"duration {self.duration:g} s reaches the end of the density's life at t={life:g} s "
                             f"(a covariance scale 1 + growth t reaches 0 there): choose a duration below {life:g} s")
        check_density("density.at(0)", density.at(0.0), z0)
        rate = np.asarray(density.rate_values(z0, 0.0), dtype=float)
        if rate.shape != (len(z0),):
            raise ValueError(f"density.rate_values must map points of shape (M, 2) to values of shape (M,); "
                             f"it returned shape {rate.shape} for M = {len(z0)}")
        if not np.all(np.isfinite(rate)):
            raise ValueError(f"density.rate_values must be finite; it is {rate.tolist()} at the initial centres")
        check_rate(density, self.region, z0, 0.0, float(self.duration))

    def _check_settings(self) -> None:
        """``dt``, ``duration``, ``name`` and the type of ``density``."""
        for name in ("dt", "duration"):
            val = getattr(self, name)
            if not is_real(val):
                raise TypeError(f"{name} must be a number of seconds; got {val!r} ({type(val).__name__})")
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be finite and > 0 (s); got {val!r}")
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str; got {self.name!r} ({type(self.name).__name__})")
        r = self.safety_radius
        if not is_real(r):
            raise TypeError(f"safety_radius must be a number (length); got {r!r} ({type(r).__name__})")
        if not (np.isfinite(r) and r >= 0):
            raise ValueError(f"safety_radius must be finite and >= 0 (length); got {r!r}")
        if not isinstance(self.density, Density) and not is_moving(self.density):
            check_density("density", self.density, np.zeros((0, 2)))  # the TypeError, before any evaluation

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.pose0.shape[0])

    @property
    def z0(self) -> NDArray[np.float64]:
        """Initial virtual centres (eq. 7), shape (N, 2)."""
        return virtual_centers(self.pose0, self.v, self.omega0)

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, n={self.n}, region={self.region!r})"


@dataclass(frozen=True, eq=False)
class Observation:
    """What every agent may know at one sampling instant (arrays over agents).

    Attributes
    ----------
    t : float
        Time (s).
    pose : ndarray, shape (N, 3)
        ``(x, y, theta)`` of each unicycle.
    z : ndarray, shape (N, 2)
        Virtual centres (integrator agents: positions).
    v, omega0, w_max : ndarray, shape (N,)
        Forward speeds (length/s), orbit rates and turn-rate bounds (rad/s).
    region : Region
    tess : Tessellation
        The Voronoi partition of ``z``.
    dt : float or None
        The sampling period (s) the returned input will be held for, when known
        (:func:`~coverage_ctrl.simulate` sets it); ``None`` otherwise.
    barrier : {"unit", "authors"}
        The wall normalisation of the BLF behind :attr:`g` (the controller's ``barrier``); default ``"unit"``.
    safety_radius : float
        The distance robots must keep (the scenario's, length); default 0.
    density : Density, TimeVaryingDensity or None
        The scenario's density (``tess`` was made with its snapshot at ``t``); default None:
        ``tess.density``, static.

    The arrays are read-only views: a controller cannot move the state it is handed. They
    are checked when the observation is made: shapes ``(N, 2)``, ``(N, 3)`` and ``(N,)``,
    finite values (a heading may be NaN, for agents without one), a finite ``t``, ``dt``
    ``None`` or ``>= 0``, and a partition of ``N`` cells; a ``ValueError`` (``TypeError`` for
    the region) names the field.

    Examples
    --------
    Build one with :meth:`from_scenario` (the simulator and the verifier both do):

    >>> from coverage_ctrl import Region, tessellate
    >>> s = Scenario(Region.rectangle(0, 0, 10, 10), [[5, 3, 0], [2, 6, 1.0]], v=1.0,
    ...              omega0=[0.5, -0.5], w_max=1.0)
    >>> obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region), dt=0.1)
    >>> obs.centroid.shape, obs.g.shape, obs.dt
    ((2, 2), (2, 2), 0.1)
    >>> obs.z[0] = (0.0, 0.0)
    Traceback (most recent call last):
    ...
    ValueError: assignment destination is read-only
    >>> Observation.from_scenario(s, s.pose0[:1], s.z0, obs.tess)
    Traceback (most recent call last):
    ...
    ValueError: Observation.pose must have shape (2, 3) (one per agent of z); got shape (1, 3)
    """

    t: float
    pose: NDArray[np.float64]
    z: NDArray[np.float64]
    v: NDArray[np.float64]
    omega0: NDArray[np.float64]
    w_max: NDArray[np.float64]
    region: Region
    tess: Tessellation
    dt: float | None = None
    barrier: str = "unit"
    safety_radius: float = 0.0
    density: Density | TimeVaryingDensity | None = None

    def __post_init__(self) -> None:
        # read-only views: a controller must not move the state it is handed (found: a controller
        # that wrote obs.pose and obs.z moved an agent outside the region in a 'completed' run)
        for name in ("pose", "z", "v", "omega0", "w_max"):
            view = np.asarray(getattr(self, name), dtype=float).view()
            view.setflags(write=False)
            object.__setattr__(self, name, view)
        self._check()

    def _check(self) -> None:
        """Shapes, finiteness and types, vectorised (this runs at every step of every run: a few µs)."""
        z, pose, v, omega0, w_max = self.z, self.pose, self.v, self.omega0, self.w_max
        n = z.shape[0] if z.ndim == 2 else -1
        if (n < 1 or z.shape[1] != 2 or pose.shape != (n, 3) or v.shape != (n,) or omega0.shape != (n,)
                or w_max.shape != (n,)):
            self._shape_error(n)
        # one sum is finite iff every term is (x, y, v, omega0, w_max); a heading may be NaN (integrators), not inf
        total = float(z.sum() + pose[:, :2].sum() + v.sum() + omega0.sum() + w_max.sum())
        if not np.isfinite(total) or np.isinf(pose[:, 2]).any():
            heading = np.where(np.isnan(pose[:, 2]), 0.0, pose[:, 2])  # only an infinite heading is wrong
            for name, arr in (("z", z), ("pose", np.column_stack([pose[:, :2], heading])), ("v", v),
                              ("omega0", omega0), ("w_max", w_max)):
                check_finite(f"Observation.{name}", arr)
        t, dt = self.t, self.dt
        if not (isinstance(t, float | int | np.floating | np.integer) and not isinstance(t, bool) and np.isfinite(t)):
            raise ValueError(f"Observation.t must be a finite number (s); got {t!r}")
        if dt is not None and not (is_real(dt) and np.isfinite(dt) and dt >= 0):
            raise ValueError(f"Observation.dt must be None or a finite number >= 0 (s; 0: continuous time); "
                             f"got {dt!r}")
        if not isinstance(self.region, Region):
            raise TypeError(f"Observation.region must be a Region; got {type(self.region).__name__}")
        if self.barrier not in BARRIERS:
            raise ValueError(f"Observation.barrier must be one of {BARRIERS}; got {self.barrier!r}")
        cells = getattr(self.tess, "n", None)
        if cells != n:
            raise ValueError(f"Observation.tess must be the partition of the {n} agents of z; got "
                             f"{type(self.tess).__name__} with n={cells!r}")

    def _shape_error(self, n: int) -> None:
        """Raise the ``ValueError`` naming the first field of the wrong shape."""
        for name, shape in (("z", (n, 2)), ("pose", (n, 3)), ("v", (n,)), ("omega0", (n,)), ("w_max", (n,))):
            arr = getattr(self, name)
            if arr.shape != shape or n < 1:
                want = "(N, 2) with N >= 1" if name == "z" else f"{shape} (one per agent of z)"
                raise ValueError(f"Observation.{name} must have shape {want}; got shape {arr.shape}")

    @classmethod
    def from_scenario(cls, scenario: Scenario, pose: NDArray[np.float64], z: NDArray[np.float64],
                      tess: Tessellation, *, t: float = 0.0, dt: float | None = None,
                      barrier: str = "unit") -> Observation:
        """The observation of ``scenario``'s agents at ``pose`` (virtual centres ``z``, partition ``tess``).

        Parameters
        ----------
        scenario : Scenario
            Supplies ``v``, ``omega0``, ``w_max`` and the region.
        pose : ndarray, shape (N, 3)
            The agents' poses.
        z : ndarray, shape (N, 2)
            Their virtual centres (positions, for integrators).
        tess : Tessellation
            The Voronoi partition of ``z``.
        t : float, optional
            Time (s).
        dt : float or None, optional
            The holding period (s) of the next input, when known.
        barrier : {"unit", "authors"}, optional
            The BLF's wall normalisation (the controller's ``barrier``).

        Returns
        -------
        Observation
        """
        return cls(t=t, pose=pose, z=z, v=scenario.v, omega0=scenario.omega0, w_max=scenario.w_max,
                   region=scenario.region, tess=tess, dt=dt, barrier=barrier,
                   safety_radius=float(getattr(scenario, "safety_radius", 0.0)), density=scenario.density)

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Cell centroids ``C_k``, shape (N, 2)."""
        return self.tess.centroid

    @cached_property
    def heading(self) -> NDArray[np.float64]:
        """Unit headings ``e^{j theta_k}``, shape (N, 2) (read-only)."""
        return _frozen(np.column_stack([np.cos(self.pose[:, 2]), np.sin(self.pose[:, 2])]))

    @cached_property
    def centroid_rate(self) -> CentroidRate:
        """``dM/dt`` and ``dC/dt`` of the cells at fixed ``z`` (zeros for a static density; read-only)."""
        rate = centroid_rate(self.tess, self.tess.density if self.density is None else self.density, self.t)
        for arr in rate:
            _frozen(arr)
        return rate

    def density_fault(self) -> DensityError | None:
        """The density's own failure here: the :class:`~coverage_ctrl.DensityError` that :attr:`centroid_rate`
        raises (a moving density whose rate is not finite in some cell), or ``None`` where it has none. It tells
        a density's failure from a controller's: a controller that raises ``DensityError`` where this is
        ``None`` raised it itself (found by an attack: such a law's runs ended blaming the density, and the
        verifier took its refusals for rejected examples).

        Examples
        --------
        >>> from coverage_ctrl import scenarios, tessellate
        >>> s = scenarios.moving_gaussian()
        >>> Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region, s.density.at(0.0))).density_fault()
        """
        try:
            self.centroid_rate  # noqa: B018 - computed (and cached) for its check
        except DensityError as exc:
            return exc
        return None

    @cached_property
    def jacobian(self) -> BlockJacobian:
        """The centroid Jacobian of :attr:`tess` (read-only blocks)."""
        jac = centroid_jacobian(self.tess)
        _frozen(jac.blocks)
        return jac

    @cached_property
    def blf_gradient(self) -> BlockJacobian:
        """``dV_i/dz_k`` blocks (corrected), sharing :attr:`jacobian` (read-only blocks)."""
        grad = blf_gradient(self.tess, self.region, jacobian=self.jacobian, barrier=self.barrier)
        _frozen(grad.blocks)
        return grad

    @cached_property
    def g(self) -> NDArray[np.float64]:
        """``g_k = sum_i dV_i/dz_k``, shape (N, 2): what agent k needs in eq. (11). Read-only: the simulator
        reads it back for the recorded ``V_dot`` and ``V_tol`` (found: a controller that wrote into it
        passed the descent claim it broke)."""
        return _frozen(self.blf_gradient.total())


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a``, made read-only."""
    a.setflags(write=False)
    return a


class Controller(Protocol):
    """What :func:`~coverage_ctrl.simulate`, the sweep and the verifier need of a controller.

    Any object with these members is a controller (structural typing); subclassing this
    class gives the defaults below, so only :meth:`inputs` must be written.

    Attributes
    ----------
    name : str
        A label for reports; for a registered controller, its registry key
        (:mod:`coverage_ctrl.simulation.registry`). Default ``"controller"``.
    agent : {"unicycle", "integrator", "diff-drive"}
        The agent model (:data:`coverage_ctrl.control.dynamics.AGENT_MODELS`): turn rates, shape
        (N,), rad/s; velocities, shape (N, 2), length/s; or ``(v, omega)`` of differential-drive robots,
        shape (N, 2). Default ``"unicycle"``.
    claims : frozenset of Claim
        The claims the law makes (:class:`~coverage_ctrl.control.declared.Claim`): the gate checks
        exactly these and reports the others as "not claimed". Default: none (the gate then says
        what can be declared, verdict INCONCLUSIVE).
    hops : int
        With :attr:`Claim.DISTRIBUTED <coverage_ctrl.control.declared.Claim>`: the Voronoi hops
        agent ``k``'s input depends on. Default 2.
    barrier : {"unit", "authors"}
        The wall normalisation of the BLF the law descends (:func:`~coverage_ctrl.control.blf.barrier_rows`):
        the simulator computes ``obs.g`` and records ``V`` with it. Default ``"unit"``.
    pointwise : bool
        Whether :meth:`inputs` computes agent ``k``'s input from row ``k`` of the
        observation's per-agent arrays only (``pose, z, v, omega0, w_max, centroid,
        heading, g``) and ``t``, ``dt``. Such a controller runs in the compiled batch
        engine (:mod:`coverage_ctrl.simulation.ensemble`), which stacks many runs' agents into one
        :class:`~coverage_ctrl.simulation.ensemble.PointwiseObservation`. Only a class that itself
        declares it counts: a subclass that changes the law must declare it again.
        Default ``False``.

    Examples
    --------
    A complete user controller, a proportional law on the heading error to the centroid,
    run for a few steps on the paper's scenario:

    >>> import numpy as np
    >>> from coverage_ctrl import scenarios, simulate
    >>> from coverage_ctrl import Claim
    >>> class TowardCentroid(Controller):
    ...     name = "toward-centroid"
    ...     claims = frozenset({Claim.INPUT_BOUND})   # what the gate will check: |u| <= w_max
    ...
    ...     def __init__(self, gain: float) -> None:
    ...         self.gain = gain
    ...
    ...     def inputs(self, obs):
    ...         to_c = obs.centroid - obs.z
    ...         err = np.arctan2(to_c[:, 1], to_c[:, 0]) - obs.pose[:, 2]
    ...         u = obs.omega0 + self.gain * np.sin(err)
    ...         return np.clip(u, -obs.w_max, obs.w_max)
    >>> res = simulate(scenarios.paper(), TowardCentroid(0.2), dt=0.05, duration=2.0)
    >>> res.controller, res.status.ok, bool(np.all(np.abs(res.u) <= 0.5))
    ('toward-centroid', True, True)
    """

    name: ClassVar[str] = "controller"
    agent: ClassVar[Literal["unicycle", "integrator", "diff-drive"]] = "unicycle"
    claims: ClassVar[frozenset[Claim]] = frozenset()
    hops: ClassVar[int] = 2
    barrier: ClassVar[Literal["unit", "authors"]] = "unit"
    pointwise: ClassVar[bool] = False

    @property
    def bounded(self) -> bool:
        """Whether the law declares an input bound (``Claim.INPUT_BOUND``)."""
        return Claim.INPUT_BOUND in declared_claims(self)

    def input_limit(self, scenario: Scenario) -> NDArray[np.float64]:
        """The input bound the law declares on ``scenario``, shape (N,); default ``w_max`` (eq. 16).

        Parameters
        ----------
        scenario : Scenario
            The scenario (anything with ``v``, ``omega0`` and ``w_max``).
        """
        return np.asarray(scenario.w_max, dtype=float)

    input_limit.protocol_default = True  # type: ignore[attr-defined]  # declared_input_limit tells it from a law's

    def start_outside(self, scenario: Scenario) -> str | None:
        """Why ``scenario``'s start lies outside the set the declared claims are made from, or ``None`` if they
        cover it (default: every start). A certificate's claims hold from its safe set only: the verifier
        draws no example from outside it (it rejects them), while :func:`~coverage_ctrl.simulate` runs any start.

        Parameters
        ----------
        scenario : Scenario
            The scenario about to be run.
        """
        return None

    def validate(self, scenario: Scenario) -> None:
        """Raise :class:`ValueError` if this controller cannot run on ``scenario`` (default: accept).

        Parameters
        ----------
        scenario : Scenario
            The scenario about to be run.
        """

    def inputs(self, obs: Observation) -> NDArray[np.float64]:
        """The inputs to hold over the next step, shape (N,) or (N, 2) by :attr:`agent`.

        Parameters
        ----------
        obs : Observation
            What the agents know at this sampling instant.
        """
        raise NotImplementedError

    def __repr__(self) -> str:
        fields = getattr(self, "__dataclass_fields__", {})
        args = ", ".join(f"{k}={getattr(self, k)!r}" for k in fields)
        return f"{type(self).__name__}({args})"
