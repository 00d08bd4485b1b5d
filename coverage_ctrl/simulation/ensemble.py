"""The batch engine: many independent runs advanced together, with :func:`~coverage_ctrl.simulate`'s semantics.

:func:`~coverage_ctrl.simulate_batch` (module :mod:`coverage_ctrl.simulation.run`) runs a list
of (scenario, controller) pairs. Runs that this engine supports share a compiled kernel per
step (:mod:`coverage_ctrl.geometry.cellclip`) and one call of their controller for all of their
agents (:func:`run_group`); every other run goes through the reference loop of
:func:`~coverage_ctrl.simulate` unchanged. A run is supported when

* its controller is **pointwise**: its class itself declares ``pointwise = True``
  (:class:`~coverage_ctrl.Controller`), i.e. agent ``k``'s input depends only on row
  ``k`` of the observation's per-agent arrays (``pose, z, v, omega0, w_max, centroid,
  heading, g``) and on ``t`` and ``dt``. A subclass that changes the law (the verifier's
  mutants) inherits ``False`` unless it declares the flag again;
* its density is uniform or an adaptive :class:`~coverage_ctrl.GaussianMixture` (the compiled quadrature of
  :mod:`coverage_ctrl.geometry._gauss_closed`, with the density's ``rtol``), at any number of agents (above
  :data:`~coverage_ctrl.geometry.cellclip.CLIP_MAX_AGENTS` the kernel takes candidates from a grid), or a moving
  density whose snapshots (``density.at(t)``) are adaptive mixtures, e.g.
  :class:`~coverage_ctrl.MovingGaussianMixture` (the snapshot at each step's time, as the reference loop takes it; a
  snapshot the kernel does not take, or that raises, sends the run to the reference loop, which reports it);
* it has no message loss (:data:`REFERENCE_ONLY`: each lost message needs the gradient's per-neighbour terms,
  which the kernel sums in place); sensor noise (:class:`_Sensing`), delays, failures and a weaker turn-rate bound
  (:class:`_Actuation`) are applied by the engine, as the reference loop's
  :class:`~coverage_ctrl.simulation.imperfections.Channel` applies them.

:func:`batch_obstacles` is the one list of what the engine does not take: for a run, each reason it goes to the
reference loop (and what ``engine="batch"`` names in its error).

:func:`~coverage_ctrl.simulate` itself sends a supported run here as a batch of one, so
a run's result does not depend on the company it is run in: every operation of the
engine is elementwise over agents or reduced per run, and a test checks each run of a
mixed batch against its single run. Where the engine meets something it does not
certify (a flagged cell check, two agents closer than
:data:`~coverage_ctrl.geometry.cellclip.SEPARATION_RTOL` of the diameter, a clustered or collinear
swarm the grid would be slow on (:data:`~coverage_ctrl.geometry.cellclip.GRID_BUDGET`), an input that
is not finite or of the wrong shape), the whole run is done again by the reference loop, and
its result says so (``engine == "reference"``): that decision, too, depends on the run
alone.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from .._common.errors import ControllerFailure
from .._common.progress import Progress
from ..control.dynamics import AgentModel
from ..control.problem import Scenario
from ..geometry.cellclip import (
    OUTSIDE,
    ClipCells,
    DensityStack,
    RegionStack,
    clip_into,
    clip_supported,
    polygon_supported,
)
from ..geometry.density import Density, Uniform
from ..geometry.moving import MovingGaussianMixture, MovingMixtureStack, density_at, is_moving
from .imperfections import Imperfections, _inside
from .outcome import SimulationResult, Status, StatusCode, _left_region, check_inputs

__all__ = ["ENGINES", "REFERENCE_ONLY", "WALL_GUARD", "GroupKey", "PointwiseObservation", "Run", "batch_obstacles",
           "controller_key", "is_pointwise", "run_group", "supported"]

#: The imperfections only the reference loop applies (:class:`~coverage_ctrl.Imperfections`' fields): a run with
#: one goes there. The engine applies the others as :class:`Channel <coverage_ctrl.simulation.imperfections.Channel>`
#: does: sensor noise (:class:`_Sensing`), delay, failures and a weaker turn-rate bound (:class:`_Actuation`).
REFERENCE_ONLY = ("message_loss",)

#: How close to a wall (a fraction of the region's diameter) the kernel's smallest slack must come before the
#: engine asks :meth:`Region.slack <coverage_ctrl.Region.slack>`, the reference loop's, whether a centre left: the two
#: round differently (by about 1e-14 of the coordinates).
WALL_GUARD = 1e-9

#: The values of ``engine``: ``"auto"`` (the batch engine where supported), ``"reference"``, ``"batch"``
#: (as ``"auto"``, but an unsupported run is an error).
ENGINES = ("auto", "reference", "batch")

_RESERVED = ("region", "tess", "jacobian", "blf_gradient")


class PointwiseObservation:
    """What a pointwise controller sees in the batch engine: the per-agent rows of many runs.

    The rows of all runs of a batch are stacked (``M`` = runs x agents); the fields mean
    what they mean in :class:`~coverage_ctrl.Observation` and are read-only. What is not
    per agent (the region, the partition, the Jacobian) is not available: a controller
    that needs it is not pointwise.

    Attributes
    ----------
    t, dt : float
        Time and holding period (s), shared by the runs of one call.
    agents_per_run : int
        ``N``: rows ``r N`` to ``(r + 1) N - 1`` are run ``r``'s agents, in order (a law with a parameter
        per agent, e.g. :meth:`BLFController.gains <coverage_ctrl.BLFController.gains>`, applies it per run).
    pose : (M, 3)
    z, centroid, g, heading : (M, 2)
    v, omega0, w_max : (M,)

    Examples
    --------
    >>> one = np.ones(2)
    >>> obs = PointwiseObservation(0.0, 0.1, np.zeros((2, 3)), np.zeros((2, 2)), one, one, one, np.zeros((2, 2)),
    ...                            np.zeros((2, 2)), np.tile([1.0, 0.0], (2, 1)))
    >>> obs.z.flags.writeable, obs.heading.tolist()
    (False, [[1.0, 0.0], [1.0, 0.0]])
    >>> obs.tess  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    AttributeError: obs.tess is not available to a pointwise controller ...
    """

    __slots__ = ("agents_per_run", "centroid", "dt", "g", "heading", "omega0", "pose", "t", "v", "w_max", "z")

    def __init__(self, t: float, dt: float, pose: NDArray[np.float64], z: NDArray[np.float64],
                 v: NDArray[np.float64], omega0: NDArray[np.float64], w_max: NDArray[np.float64],
                 centroid: NDArray[np.float64], g: NDArray[np.float64], heading: NDArray[np.float64],
                 agents_per_run: int | None = None) -> None:
        self.t, self.dt, self.pose, self.z, self.v, self.omega0, self.w_max = t, dt, pose, z, v, omega0, w_max
        self.centroid, self.g, self.heading = centroid, g, heading
        self.agents_per_run = len(z) if agents_per_run is None else int(agents_per_run)
        for arr in (pose, z, v, omega0, w_max, centroid, g, heading):  # a controller must not move the state
            arr.flags.writeable = False

    def __getattr__(self, name: str) -> Any:
        if name in _RESERVED:
            raise AttributeError(f"obs.{name} is not available to a pointwise controller (the batch engine gives "
                                 f"only per-agent rows); a controller that reads it must not declare pointwise = True")
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")


def is_pointwise(controller: Any) -> bool:
    """Whether ``controller``'s own class declares ``pointwise`` and it is true for this instance.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, CBFFilter
    >>> is_pointwise(BLFController()), is_pointwise(CBFFilter(BLFController()))
    (True, False)
    >>> class Tweaked(BLFController):   # inherits the flag's default: back to the reference loop
    ...     pass
    >>> is_pointwise(Tweaked())
    False
    """
    return "pointwise" in vars(type(controller)) and bool(getattr(controller, "pointwise", False))


def batch_obstacles(scenario: Scenario, controller: Any, imperfections: Imperfections | None, barrier: str = "unit",
                    integrator: str = "exact") -> tuple[str, ...]:
    """Why the batch engine does not take this run, one reason per obstacle; empty where it takes it.

    The one list of what the engine cannot take (see the module docstring): :func:`supported`,
    :func:`~coverage_ctrl.simulate` and :func:`~coverage_ctrl.simulate_batch` all ask it, and ``engine="batch"``
    names its reasons when it refuses a run.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller
    imperfections : Imperfections or None
    barrier : str, optional
        The controller's declared wall normalisation (the engine computes the unit barrier only).
    integrator : str, optional
        ``"exact"`` (the engine's) or ``"euler"``.

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> from coverage_ctrl import BLFController, CBFFilter, Imperfections, scenarios
    >>> batch_obstacles(scenarios.moving_gaussian(), BLFController(), None)
    ()
    >>> for why in batch_obstacles(scenarios.paper(), CBFFilter(BLFController()), Imperfections(message_loss=0.1)):
    ...     print(why)
    the controller (CBFFilter) does not declare pointwise = True in its own class
    it has message loss (message_loss=0.1), which only the reference loop applies
    """
    out = []
    if not is_pointwise(controller):
        out.append(f"the controller ({type(controller).__name__}) does not declare pointwise = True in its own class")
    if imperfections is not None and (lossy := _imperfect_fields(imperfections, REFERENCE_ONLY)):
        out.append(f"it has message loss ({lossy}), which only the reference loop applies")
    density = scenario.density
    try:
        snap = density_at(density, 0.0) if is_moving(density) else density
    except (ArithmeticError, TypeError, ValueError) as exc:  # the reference loop reports it, in its words
        snap, out = None, [*out, f"its density's snapshot at t = 0 raised {type(exc).__name__}"]
    if snap is not None:
        what = f"{type(density).__name__}'s snapshots ({type(snap).__name__})" if snap is not density else \
            type(density).__name__
        if not isinstance(snap, Density) or not polygon_supported(snap):
            out.append(f"its density ({what}) is neither uniform nor an adaptive GaussianMixture")
        elif not clip_supported(scenario.region, snap, scenario.n):
            out.append("the clip kernel does not take its region or its number of agents")
    if barrier != "unit":
        out.append(f"its controller declares the barrier {barrier!r} (the engine computes the unit barrier)")
    if integrator != "exact":
        out.append(f"it asks for the {integrator!r} integrator (the engine integrates exactly)")
    return tuple(out)


def _imperfect_fields(imp: Imperfections, names: tuple[str, ...]) -> str:
    """Those of the fields ``names`` of ``imp`` that differ from the ideal run's, as ``name=value``."""
    ideal = Imperfections()
    return ", ".join(f"{name}={getattr(imp, name)!r}" for name in names if getattr(imp, name) != getattr(ideal, name))


def supported(scenario: Scenario, controller: Any, imperfections: Imperfections | None) -> bool:
    """Whether the batch engine runs this: :func:`batch_obstacles` finds none (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    controller : Controller
    imperfections : Imperfections or None

    Examples
    --------
    >>> from coverage_ctrl import BLFController, CBFFilter, Imperfections, scenarios
    >>> s = scenarios.paper()
    >>> supported(s, BLFController(), None), supported(s, CBFFilter(BLFController()), None)
    (True, False)
    >>> supported(s, BLFController(), Imperfections(message_loss=0.01))
    False
    """
    return not batch_obstacles(scenario, controller, imperfections)


def controller_key(controller: Any) -> tuple:
    """What identifies a controller for batching: for the package's own controllers (dataclasses of
    :mod:`coverage_ctrl.control.controllers`, whose fields are all they are) the class and every field's exact
    value, so that equal controllers built for different runs advance together; for any other, the object
    itself (a user's class may compare equal and still differ: found, a dataclass field with
    ``compare=False`` that the law used).

    Arrays are keyed by dtype, shape and bytes (found: keyed by ``repr``, two gains printed alike under
    ``np.set_printoptions(precision=2)`` and one run took the other's).

    Parameters
    ----------
    controller : Controller
        Any controller.

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> controller_key(BLFController(gamma=0.5)) == controller_key(BLFController(gamma=0.5))
    True
    >>> controller_key(BLFController(gamma=0.5)) == controller_key(BLFController(gamma=0.5 + 1e-16))
    False
    """
    from ..control import controllers

    if type(controller).__module__ != controllers.__name__ or not dataclasses.is_dataclass(controller):
        return ("object", id(controller))
    return ("fields", *_exact_fields(controller))


def _exact_fields(controller: Any) -> tuple:
    def exact(v: Any) -> Any:
        if isinstance(v, np.ndarray | np.generic):
            a = np.asarray(v)
            return ("array", a.dtype.str, a.shape, a.tobytes())
        if isinstance(v, list | tuple):
            return (type(v).__name__, *map(exact, v))
        if dataclasses.is_dataclass(v):
            return _exact_fields(v)
        return (type(v).__name__, repr(v) if isinstance(v, float) else v)
    return (type(controller), *((f.name, exact(getattr(controller, f.name))) for f in dataclasses.fields(controller)))


class GroupKey(NamedTuple):
    """What runs must share to advance together in one batch (:meth:`Run.group_key`).

    Examples
    --------
    >>> GroupKey(("object", 1), 0.05, 10, 1, 3, "unicycle").n_agents
    3
    """

    controller: tuple  #: :func:`controller_key` of the controller
    dt: float  #: the step (s)
    n_steps: int
    record_every: int
    n_agents: int
    model: str  #: the agent model's name


@dataclass(frozen=True)
class Run:
    """One run of a batch, its arguments already checked (what :func:`run_group` takes).

    Attributes
    ----------
    scenario : Scenario
    controller : Controller
    dt : float
        Sampling period (s).
    n_steps : int
        Steps to take.
    model : AgentModel
    imperfections : Imperfections
    record_every : int

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios
    >>> from coverage_ctrl.control.dynamics import agent_model
    >>> run = Run(scenarios.paper(), LloydIntegrator(1.0), 0.05, 20, agent_model("integrator"), Imperfections(), 1)
    >>> [str(r.status.code) for r in run_group([run, run])]
    ['completed', 'completed']
    """

    scenario: Scenario
    controller: Any
    dt: float
    n_steps: int
    model: AgentModel
    imperfections: Imperfections
    record_every: int

    def group_key(self, keys: dict[int, tuple] | None = None) -> GroupKey:
        """Runs with equal keys advance together: controllers with equal :func:`controller_key` (the same
        parameters, for the package's own controllers; otherwise the same object), ``dt``, steps, agents and
        model. ``keys``: controller keys by object id, computed once per object for many runs."""
        ctl = self.controller
        if keys is None:
            key = controller_key(ctl)
        elif (key := keys.get(id(ctl))) is None:
            key = keys[id(ctl)] = controller_key(ctl)
        return GroupKey(key, self.dt, self.n_steps, self.record_every, self.scenario.n, self.model.name)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _step_sums(g, g_prev, zdot_prev, u_prev, zdot, u, dt, n, v_tol, v_dot, finite):  # pragma: no cover - compiled
    """Per run: add the step's sampling allowance to ``v_tol``, put ``sum_k <g_k, z_k'>`` in ``v_dot`` and
    whether every input ``u`` (shape (M, c)) is finite in ``finite``; return how many runs' are not."""
    R = v_tol.shape[0]
    bad = 0
    for r in range(R):
        ok = True
        for k in range(r * n, (r + 1) * n):
            for c in range(u.shape[1]):
                if not np.isfinite(u[k, c]):
                    ok = False
        finite[r] = ok
        bad += not ok
        acc = 0.0
        vd = 0.0
        for k in range(r * n, (r + 1) * n):
            if u_prev.shape[0]:
                speed = np.sqrt(zdot_prev[k, 0] ** 2 + zdot_prev[k, 1] ** 2)
                dg = np.sqrt((g[k, 0] - g_prev[k, 0]) ** 2 + (g[k, 1] - g_prev[k, 1]) ** 2)
                acc += speed * (dg + 0.5 * dt * np.sqrt(g_prev[k, 0] ** 2 + g_prev[k, 1] ** 2) * abs(u_prev[k]))
            vd += g[k, 0] * zdot[k, 0] + g[k, 1] * zdot[k, 1]
        if u_prev.shape[0]:
            v_tol[r] += dt * acc
        v_dot[r] = vd
    return bad


class _Actuation:
    """What the robots of a batch's runs hold, given the commands: each run's actuation delay, failures and weaker
    turn-rate bound, in :meth:`Channel.apply <coverage_ctrl.simulation.imperfections.Channel.apply>`'s order
    (delay, then failure, then the bound), vectorised over the runs' agents. An ideal run's command passes
    unchanged, bit for bit.

    The delay line is a ring of ``min(max delay, steps) + 1`` commands: the command of step ``i - delay_r`` for run
    ``r``'s agents at step ``i``, the hold input before it exists.
    """

    def __init__(self, runs: list[Run], model: AgentModel, omega0: NDArray[np.float64],
                 w_max: NDArray[np.float64]) -> None:
        N, imps = runs[0].scenario.n, [r.imperfections for r in runs]
        for imp in imps:
            imp.check(N)
        per_agent = lambda f: np.repeat([f(imp) for imp in imps], N)  # noqa: E731 - one run's value, per agent
        self.hold = model.hold_input(omega0)
        self.last = self.hold
        self.delay = per_agent(lambda imp: imp.delay).astype(np.int64)
        self.ring = int(min(self.delay.max(), runs[0].n_steps)) + 1
        self.line = np.empty((self.ring, *self.hold.shape)) if self.delay.any() else None
        self.failed = np.concatenate([np.isin(np.arange(N), imp.failed_agents) for imp in imps])
        # a step's time is a product k * dt: 3 * 0.3 = 0.8999999999999999 must count as 0.9 (as Channel.apply)
        self.fail_at = per_agent(lambda imp: imp.failure_time * (1 - 1e-9))
        self.orbit = per_agent(lambda imp: imp.failure_mode == "orbit")
        self.weaker = per_agent(lambda imp: imp.turn_rate_scale < 1)
        self.limit = per_agent(lambda imp: imp.turn_rate_scale) * w_max
        self.model = model

    def apply(self, u: NDArray[np.float64], step: int, t: float) -> NDArray[np.float64]:
        """The inputs the robots hold over the next step, given the commands ``u`` (shape ``hold``'s) of step
        ``step`` at time ``t``."""
        u = np.array(u, dtype=float, copy=True)
        extra = (slice(None),) + (None,) * (u.ndim - 1)  # a per-agent mask against (M,) or (M, 2) inputs
        if self.line is not None:
            self.line[step % self.ring] = u
            source = step - self.delay
            delayed = self.line[source % self.ring, np.arange(len(u))]
            u = np.where((source >= 0)[extra], delayed, self.hold)
        down = self.failed & (t >= self.fail_at)
        if down.any():
            u[down & self.orbit] = self.hold[down & self.orbit]
            u[down & ~self.orbit] = self.last[down & ~self.orbit]
        if self.weaker.any():
            u = np.where(self.weaker[extra], self.model.limit_turn_rate(u, self.limit), u)
        self.last = u
        return u


class _Sensing:
    """What the controllers of a batch's runs measure under sensor noise: each noisy run's centres and headings
    drawn from its own stream (the first of ``SeedSequence(seed).spawn(2)``, as :meth:`Channel.observe
    <coverage_ctrl.simulation.imperfections.Channel.observe>` draws them, in its order), a measured centre on or
    outside the boundary moved inside, the pose of those measurements, and the cells of the measured centres. A
    run without noise sees its true state, bit for bit."""

    def __init__(self, runs: list[Run], model: AgentModel) -> None:
        self.N, self.model = runs[0].scenario.n, model
        turns = model.turns
        self.noise = [(r.imperfections.noise_z, r.imperfections.noise_theta if turns else 0.0) for r in runs]
        self.noisy = np.array([nz > 0 or nt > 0 for nz, nt in self.noise])
        self.rngs = [np.random.default_rng(np.random.SeedSequence(r.imperfections.seed).spawn(2)[0]) if k else None
                     for r, k in zip(runs, self.noisy, strict=True)]
        self.regions = [r.scenario.region for r in runs]
        self.cells = ClipCells.empty(len(runs), self.N)

    def measure(self, z: NDArray[np.float64], pose: NDArray[np.float64], v: NDArray[np.float64],
                omega0: NDArray[np.float64], live: NDArray[np.bool_], stack: RegionStack
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The measured centres and poses of the ``live`` runs (the others' true ones: a run that stopped may hold
        NaN, found by an attack), shapes ``z``'s and ``pose``'s (copies).

        Only the runs with a measured centre near a wall (within ``1e-3 D / 2 + 1e-9 D`` by ``stack``'s half-planes,
        at least the ``1e-3`` inradius ``_inside`` keeps, whatever the rounding) pay for ``_inside``, which leaves
        every other run's centres as they are."""
        N, z_seen, pose_seen = self.N, z.copy(), pose.copy()
        runs = np.flatnonzero(self.noisy & live)
        if not runs.size:
            return z_seen, pose_seen
        for r in runs:  # Channel.observe's draws, in its order (the centres, then the headings); _inside draws none
            (nz, nt), rng, at = self.noise[r], self.rngs[r], slice(r * N, (r + 1) * N)
            if nz > 0:
                z_seen[at] = z[at] + rng.normal(0.0, nz, (N, 2))
            pose_seen[at, 2] = pose[at, 2] + (rng.normal(0.0, nt, N) if nt > 0 else 0.0)
        rows = (runs[:, None] * N + np.arange(N)).ravel()
        local = z_seen[rows] - stack.center[runs].repeat(N, axis=0)
        A, b = stack.A[runs].repeat(N, axis=0), stack.b[runs].repeat(N, axis=0)
        low = (b - np.einsum("kmj,kj->km", A, local)).min(axis=1) < (stack.diam[runs] * (0.5e-3 + 1e-9)).repeat(N)
        for r in runs[low.reshape(-1, N).any(axis=1)]:
            at = slice(r * N, (r + 1) * N)
            z_seen[at] = _inside(z_seen[at], self.regions[r])
        pose_seen[rows] = self.model.pose_from_centres(z_seen[rows], pose_seen[rows, 2], v[rows], omega0[rows])
        return z_seen, pose_seen


class _Group:
    """The state of runs advancing in lockstep (see :func:`run_group`)."""

    def __init__(self, runs: list[Run]) -> None:
        first = runs[0]
        self.runs, self.R, self.N = runs, len(runs), first.scenario.n
        self.M = self.R * self.N
        self.model, self.dt, self.n_steps, self.every = first.model, first.dt, first.n_steps, first.record_every
        self.controller = first.controller
        self.name = getattr(first.controller, "name", type(first.controller).__name__)
        scen = [r.scenario for r in runs]
        self.stack = RegionStack.of([s.region for s in scen])
        self.wall_guard = WALL_GUARD * self.stack.diam  # (R,): near_walls' threshold
        uniform = [type(s.density) is Uniform for s in scen]
        self.phi = np.array([float(s.density.value) if u else 1.0 for s, u in zip(scen, uniform, strict=True)])
        self.moving = np.array([is_moving(s.density) for s in scen])
        self.any_moving = bool(self.moving.any())
        # moving mixtures whose snapshots' arrays come from one vectorised evaluation a step (the others: at(t))
        self.tracked = np.array([type(s.density) is MovingGaussianMixture and s.density.degree is None
                                 and s.density.refine is None for s in scen])
        self.track = MovingMixtureStack.of([s.density for s, k in zip(scen, self.tracked, strict=True) if k]) \
            if self.tracked.any() else None
        self.v, self.omega0, self.w_max = (np.concatenate([getattr(s, f) for s in scen])
                                           for f in ("v", "omega0", "w_max"))
        self.pose, self.z = self.model.initial(np.concatenate([s.pose0 for s in scen]), self.v, self.omega0)
        self.heading = self.model.headings(self.pose, self.v, self.omega0)
        self.u_shape = self.model.input_shape(self.M)
        T = self.n_steps // self.every + 1 + (self.n_steps % self.every != 0)
        R, N, extra = self.R, self.N, self.u_shape[1:]
        # time-major (sample, run, ...): each sample is one contiguous write per field
        shapes = {"t": (), "pose": (N, 3), "z": (N, 2), "centroid": (N, 2), "u": (N, *extra), "V_k": (N,),
                  "H": (), "min_slack": (), "V_dot": (), "V_tol": ()}
        self.imperfect = np.array([not r.imperfections.ideal for r in runs])
        self.actuation = _Actuation(runs, self.model, self.omega0, self.w_max) if self.imperfect.any() else None
        noisy = any(r.imperfections.noise_z > 0 or r.imperfections.noise_theta > 0 for r in runs)
        self.sensing = _Sensing(runs, self.model) if noisy else None  # (its cells: a second ClipCells of the batch)
        if self.actuation is not None:  # what the controllers commanded, beside what the robots held
            shapes["u_command"] = shapes["u"]
        self.rec = {k: np.full((T + 1, R, *shape), np.nan) for k, shape in shapes.items()}
        self.row = 0
        self.rows = np.zeros(R, dtype=np.intp)  # samples recorded per run
        self.exits: dict[int, tuple] = {}  # run -> the sample just after it left the region
        self.live = np.ones(R, dtype=bool)
        self.fallback = np.zeros(R, dtype=bool)
        self.densities = None if all(uniform) else self.snapshots(0.0)
        self.status = [Status(StatusCode.COMPLETED, f"ran {self.n_steps} steps of dt={self.dt:g} s")] * R
        self.cells = ClipCells.empty(R, N)
        self.v_tol, self.v_dot, self.finite = np.zeros(R), np.zeros(R), np.ones(R, dtype=bool)
        self.g_prev = self.zdot_prev = np.zeros((self.M, 2))
        self.u_prev = np.zeros(0)
        self.u_cmd = np.zeros(0)  # the last step's commands (sample)

    def snapshots(self, t: float) -> DensityStack:
        """The runs' densities at time ``t`` for the kernel: a moving one's snapshot ``density.at(t)`` (the
        tracked mixtures' arrays from :class:`~coverage_ctrl.geometry.moving.MovingMixtureStack`, the same bits).
        A live run whose snapshot raises or is not one the kernel takes goes to the reference loop (which reports
        it); a run that has stopped gets a uniform stand-in, whose cells nobody reads."""
        arr = None
        if self.track is not None and t:  # at t = 0 every run's snapshot is built and checked as the reference's
            try:
                arr = self.track.at(t)
            except ValueError:  # a snapshot GaussianMixture refuses: each run finds its own below
                arr = None
        tracked = self.tracked if arr is not None else np.zeros_like(self.tracked)
        if arr is not None and not (self.moving & ~tracked).any():
            stack = self.first
        else:
            dens: list[Density] = []
            for r, s in enumerate(self.runs):
                d = s.scenario.density
                if tracked[r]:
                    d = self.first_snapshot[r]  # a stand-in of the right shape: its arrays are replaced below
                elif self.moving[r]:
                    d = self._snapshot(r, t) if self.live[r] else Uniform()
                dens.append(d)
            stack = DensityStack.of(dens)
            # a uniform snapshot's value is the kernel's phi (found by an attack: H was 1/3 of the reference's
            # under a moving density whose snapshots were Uniform(3))
            self.phi = np.array([float(d.value) if type(d) is Uniform else 1.0 for d in dens])
            if not t:
                self.first, self.first_snapshot = stack, dens
        if arr is not None:
            rows = np.flatnonzero(self.tracked)
            keep = stack.kind[rows] == 1  # not a run whose first snapshot already sent it to the reference loop
            stack = stack.with_rows(rows[keep], *(a[keep] for a in arr))
        return stack

    def _snapshot(self, r: int, t: float) -> Density:
        """Run ``r``'s moving density at ``t``, or a uniform stand-in where the reference loop must take the run."""
        try:
            d = density_at(self.runs[r].scenario.density, t)
        except (ArithmeticError, TypeError, ValueError):
            d = None
        if not (isinstance(d, Density) and polygon_supported(d)):
            self.fallback[r], self.live[r], d = True, False, Uniform()
        return d

    def near_walls(self, t: float) -> bool:
        """Live runs whose smallest slack by the kernel is within :data:`WALL_GUARD` of their region's diameter:
        :meth:`Region.slack <coverage_ctrl.Region.slack>` on the run's centres, as the reference loop computes it,
        decides whether a centre left at ``t`` (found by an attack: a centre on the wall by ``Region.slack`` was
        2.8e-14 inside by the kernel, and the run completed where the reference loop's left the region). Returns
        whether any run was near a wall."""
        near = self.cells.min_slack <= self.wall_guard  # one comparison a step where no centre is near a wall
        if not near.any():
            return False
        N = self.N
        for r in np.flatnonzero(self.live & near):
            zr = self.z[r * N:(r + 1) * N]
            sl = self.runs[r].scenario.region.slack(zr).min(axis=1)
            left = _left_region(zr, sl, t)
            if left is not None:
                self.live[r] = False
                self.exits[r] = (t, self.pose[r * N:(r + 1) * N], zr, float(sl.min()))
                self.status[r] = left
        return True

    def flagged(self, step: int, t: float) -> None:
        """Runs whose cells failed a check: a centre left the region (after a step), or the reference decides."""
        N = self.N
        for r in np.flatnonzero(self.live & ~self.cells.ok):
            self.live[r] = False
            zr = self.z[r * N:(r + 1) * N]
            sl = self.runs[r].scenario.region.slack(zr).min(axis=1)
            left = _left_region(zr, sl, t) if step > 0 and self.cells.status[r] == OUTSIDE else None
            if left is None:  # anything else (or the two slacks disagree): the reference loop decides
                self.fallback[r] = True
            else:
                self.exits[r] = (t, self.pose[r * N:(r + 1) * N], zr, float(sl.min()))
                self.status[r] = left

    def record(self, step: int, centroid: NDArray[np.float64], u: NDArray[np.float64],
               u_cmd: NDArray[np.float64]) -> None:
        """Fill the next sample of every live run (``u`` held, ``u_cmd`` commanded)."""
        rec, row, R, N, c = self.rec, self.row, self.R, self.N, self.cells
        rec["t"][row] = step * self.dt
        rec["pose"][row] = self.pose.reshape(R, N, 3)
        rec["z"][row] = self.z.reshape(R, N, 2)
        rec["min_slack"][row] = c.min_slack
        rec["centroid"][row] = centroid.reshape(R, N, 2)
        rec["V_k"][row] = c.V_k
        rec["H"][row] = c.H
        rec["V_tol"][row] = self.v_tol
        rec["u"][row] = u.reshape(R, N, *self.u_shape[1:])
        rec["V_dot"][row] = self.v_dot
        if "u_command" in rec:
            rec["u_command"][row] = u_cmd.reshape(R, N, *self.u_shape[1:])
        if step == self.n_steps and not self.finite.all():  # an invalid last input is recorded as no input
            for k in ("u", "V_dot", "u_command"):
                if k in rec:
                    rec[k][row, ~self.finite] = np.nan
        self.row += 1
        self.rows[self.live] = self.row

    def sample(self, step: int) -> NDArray[np.float64] | None:
        """Observe, ask the controller and record at ``step``; the inputs, or ``None`` to stop every run."""
        t = step * self.dt
        if step and self.any_moving:
            self.densities = self.snapshots(t)
            if not self.live.any():
                return None
        stopped = False  # whether a run stopped here (the per-step checks cost the small batches of basin studies)
        if clip_into(self.cells, self.z, self.stack, self.phi, densities=self.densities):
            self.flagged(step, (step - 1) * self.dt + self.dt)  # the end of the step just taken, as simulate has it
            stopped = True
        if step and self.near_walls((step - 1) * self.dt + self.dt):
            stopped = True
        if stopped and not self.live.any():
            return None
        g = self.cells.g.reshape(self.M, 2)
        centroid = self.cells.centroid.reshape(self.M, 2)
        if self.sensing is None:
            obs = PointwiseObservation(t=t, dt=self.dt, pose=self.pose, z=self.z, v=self.v, omega0=self.omega0,
                                       w_max=self.w_max, centroid=centroid, g=g.copy(), heading=self.heading,
                                       agents_per_run=self.N)
        else:
            obs = self.seen(t)
            if not self.live.any():
                return None
        try:
            u = np.asarray(self.controller.inputs(obs), dtype=float)
        except (TypeError, ValueError, ControllerFailure):  # which run's? each alone; the reference loop reports it
            u = self.inputs_by_run(obs)
            if not self.live.any():
                return None
        if u.shape != self.u_shape:  # the reference loop gives this its own message
            self.fallback |= self.live
            return None
        self.u_cmd = u  # the commands; the robots hold what the actuation makes of them
        if self.actuation is not None:
            u = self.actuation.apply(u, step, t)
        zdot = self.model.centre_velocity(self.pose, self.v, self.omega0, u, self.heading)
        if _step_sums(g, self.g_prev, self.zdot_prev, self.u_prev, zdot, self.u_cmd.reshape(self.M, -1), self.dt,
                      self.N, self.v_tol, self.v_dot, self.finite) and step < self.n_steps:
            self.fallback |= self.live & ~self.finite  # an input the reference loop reports
            self.live &= self.finite
        if step % self.every == 0 or step == self.n_steps:
            self.record(step, centroid, u, self.u_cmd)
        self.g_prev, self.zdot_prev, self.u_prev = g.copy(), zdot, self.model.turn_rate(u)
        return u

    def inputs_by_run(self, obs: PointwiseObservation) -> NDArray[np.float64]:
        """The controller asked run by run (its call for the whole batch raised): a live run whose own call raises,
        or gives the wrong shape, goes to the reference loop, and the others keep the inputs they get alone, which a
        pointwise law gives in any company (found by an attack: one run's ControllerFailure sent its whole batch
        to the reference loop, so a run's result depended on its company)."""
        N, u = self.N, np.full(self.u_shape, np.nan)
        for r in np.flatnonzero(self.live):
            at = slice(r * N, (r + 1) * N)
            one = PointwiseObservation(t=obs.t, dt=obs.dt, pose=obs.pose[at], z=obs.z[at], v=obs.v[at],
                                       omega0=obs.omega0[at], w_max=obs.w_max[at], centroid=obs.centroid[at],
                                       g=obs.g[at].copy(), heading=obs.heading[at], agents_per_run=N)
            try:
                ur = np.asarray(self.controller.inputs(one), dtype=float)
            except (TypeError, ValueError, ControllerFailure):
                ur = None
            if ur is None or ur.shape != u[at].shape:
                self.fallback[r], self.live[r] = True, False
            else:
                u[at] = ur
        return u

    def seen(self, t: float) -> PointwiseObservation:
        """What the controllers see under sensor noise (:class:`_Sensing`): the measured centres, poses and
        headings, and the centroids and ``g`` of the measured centres' cells (the true ones where a run has no
        noise). A run whose measured cells the kernel flags goes to the reference loop, which reports them."""
        sense = self.sensing
        z_seen, pose_seen = sense.measure(self.z, self.pose, self.v, self.omega0, self.live, self.stack)
        heading = self.heading.copy()
        noisy = np.repeat(sense.noisy & self.live, self.N)
        heading[noisy] = self.model.headings(pose_seen[noisy], self.v[noisy], self.omega0[noisy])
        if clip_into(sense.cells, z_seen, self.stack, self.phi, densities=self.densities):
            bad = self.live & ~sense.cells.ok
            self.fallback |= bad
            self.live &= ~bad
        return PointwiseObservation(t=t, dt=self.dt, pose=pose_seen, z=z_seen, v=self.v, omega0=self.omega0,
                                    w_max=self.w_max, centroid=sense.cells.centroid.reshape(self.M, 2).copy(),
                                    g=sense.cells.g.reshape(self.M, 2).copy(), heading=heading,
                                    agents_per_run=self.N)

    def last_inputs(self) -> None:
        """The statuses of runs whose last command (recorded, never applied) was invalid."""
        t = self.n_steps * self.dt
        for r in np.flatnonzero(self.live & ~self.finite):
            problem = check_inputs(self.u_cmd.reshape(self.R, self.N, *self.u_shape[1:])[r], self.model.name,
                                   self.N)[1]
            self.status[r] = Status(StatusCode.COMPLETED, f"{self.status[r].message}; the input computed at "
                                    f"t={t:g} s (the last sample, never applied) was invalid: {problem}")

    def result(self, r: int) -> SimulationResult | None:
        """Run ``r``'s result (``None``: the reference loop must run it)."""
        if self.fallback[r]:
            return None
        run, exited = self.runs[r], r in self.exits
        n_rows = self.rows[r] + exited
        arrays = {k: a[:n_rows, r].copy() for k, a in self.rec.items()}
        if exited:
            for k in ("u", "V_dot", "centroid", "V_k", "H", "V_tol", "u_command"):
                if k in arrays:
                    arrays[k][-1] = np.nan
            arrays["t"][-1], arrays["pose"][-1], arrays["z"][-1], arrays["min_slack"][-1] = self.exits[r]
        for a in arrays.values():
            a.setflags(write=False)
        V = arrays["V_k"].sum(axis=1)
        V.setflags(write=False)
        commanded = arrays.pop("u_command", None)
        return SimulationResult(scenario=run.scenario, controller=self.name, dt=float(self.dt),
                                record_every=int(self.every), V=V, status=self.status[r], agent=self.model.name,
                                imperfections=run.imperfections, engine="batch",
                                u_command=commanded if self.imperfect[r] else None, **arrays)


def run_group(runs: list[Run], progress: bool = False) -> list[SimulationResult | None]:
    """Advance runs that share a :meth:`Run.group_key` together; a result per run, ``None`` for one the
    reference loop must run (see the module docstring).

    The runs advance in lockstep, so every live run records into the same sample; a run
    that stops keeps its samples and its exit sample, and is no longer recorded.

    Parameters
    ----------
    runs : list of Run
        Supported (:func:`supported`) and with equal :meth:`Run.group_key`.
    progress : bool, optional
        A progress bar on stderr.

    Returns
    -------
    list of SimulationResult or None

    Examples
    --------
    Two seeds of the authors' scenario, advanced together:

    >>> from coverage_ctrl import BLFController, scenarios
    >>> from coverage_ctrl.control.dynamics import agent_model
    >>> ctl = BLFController()   # runs advance together when their controllers' parameters are equal
    >>> runs = [Run(scenarios.sim6(seed=s), ctl, 0.05, 10, agent_model("unicycle"), Imperfections(), 5)
    ...         for s in (0, 1)]
    >>> [(r.engine, len(r.t)) for r in run_group(runs)]
    [('batch', 3), ('batch', 3)]
    """
    cache: dict[int, tuple] = {}
    keys = {run.group_key(cache) for run in runs}
    if len(keys) != 1:
        raise ValueError(f"run_group needs runs with one group key (equal controllers, dt, steps, agents, "
                         f"model); got {len(keys)}")
    grp = _Group(runs)
    bar = Progress(grp.n_steps, label=f"batch of {grp.R} x {runs[0].scenario.name}/{grp.name}", enabled=progress)
    try:
        for step in range(grp.n_steps + 1):
            u = grp.sample(step)
            if u is None:
                break
            if step == grp.n_steps:
                grp.last_inputs()
                break
            grp.pose, grp.z, grp.heading = grp.model.advance(grp.pose, grp.v, grp.omega0, u, grp.dt)
            bar.update(step + 1)
    finally:
        bar.close()
    return [grp.result(r) for r in range(grp.R)]
