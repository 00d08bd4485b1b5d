"""The simulator and its result (the scenario is :class:`coverage_ctrl.control.problem.Scenario`).

:func:`simulate` samples the controller every ``dt`` (zero-order hold) and integrates
the agents exactly under the held input (:mod:`coverage_ctrl.control.dynamics`), so every
violation it reports is the controller's, not the integrator's.

Besides the states it records, at every sample,

* ``V_dot = sum_k <g_k, z_k'>``: the continuous-time derivative of the BLF under the
  input actually applied (eq. 14 claims it is ``<= 0``);
* ``V_tol``: the accumulated sampling allowance. Over a step held from ``t_i``,
  ``V(t_i + dt) - V(t_i) = V_dot(t_i) dt + R_i`` with
  ``R_i = int_0^dt sum_k <g_k(s) - g_k(0), z_k'(s)> + <g_k(0), z_k'(s) - z_k'(0)> ds``.
  ``|z_k'|`` is constant over the step and ``z_k'`` turns at rate ``u_k`` (a unicycle;
  it is constant for an integrator), so the second term is at most
  ``|g_k| |z_k'| |u_k| dt^2 / 2``; while ``g_k`` varies monotonically over the step the
  first is at most ``|z_k'| |g_k(t_i + dt) - g_k(t_i)| dt``. ``V_tol(t_n)`` sums
  ``dt sum_k |z_k'| (|Delta g_k| + |g_k| |u_k| dt / 2)`` over the steps before
  ``t_n``: the tolerance by which a sampled controller with ``V_dot <= 0`` may let
  ``V(t)`` exceed ``V(0)``. It is ``O(dt)`` over a fixed trajectory, with a constant
  that grows with the Hessian of ``V`` (as agents approach each other or a wall).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._common.errors import AgentError, ControllerFailure, DensityError, TessellationError
from .._common.progress import Progress
from ..control.blf import blf_values
from ..control.declared import (
    Claim,
    declared_barrier,
    declared_claims,
    declared_input_limit,
    declared_separation,
    declared_tracking_rate,
)
from ..control.dynamics import INTEGRATORS, AgentModel, agent_model
from ..control.problem import Observation, Scenario
from ..geometry.moving import density_at
from ..geometry.tessellation import tessellate
from .ensemble import ENGINES, Run, batch_obstacles, run_group
from .imperfections import Channel, Imperfections
from .outcome import STATUS_CODES, SimulationResult, Status, StatusCode, _left_region, check_inputs
from .plan import run_plan

__all__ = ["ENGINES", "STATUS_CODES", "SamplingAllowance", "Scenario", "SimulationResult", "Status", "StatusCode",
           "check_inputs", "simulate", "simulate_batch"]

class SamplingAllowance:
    """The accumulated sampling allowance ``V_tol`` of the module docstring.

    Call :meth:`add` with each sample's ``g`` (before the next input), then :meth:`hold`
    with the step's ``g``, centre velocity and turn rate once the step is taken.

    Parameters
    ----------
    dt : float
        The sampling period (s).

    Examples
    --------
    One agent moving at unit speed, turning at 1 rad/s, ``|g| = 1`` unchanged over a step of 0.1 s:
    the allowance is ``dt |z'| |g| |u| dt / 2``.

    >>> a = SamplingAllowance(0.1)
    >>> a.add(np.array([[1.0, 0.0]]))
    >>> a.hold(np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]), np.array([1.0]))
    >>> a.add(np.array([[1.0, 0.0]]))
    >>> round(a.total, 12)
    0.005
    """

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.total = 0.0
        self._held: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None

    def add(self, g: NDArray[np.float64]) -> None:
        """Account for the step just taken, now that its end's gradient ``g`` is known."""
        if self._held is None:
            return
        g_prev, zdot_prev, u_prev = self._held
        dt = self.dt
        self.total += dt * float(np.sum(
            np.linalg.norm(zdot_prev, axis=1)
            * (np.linalg.norm(g - g_prev, axis=1)
               + 0.5 * dt * np.linalg.norm(g_prev, axis=1) * np.abs(u_prev))))

    def hold(self, g: NDArray[np.float64], zdot: NDArray[np.float64], turn: NDArray[np.float64]) -> None:
        """Remember the step taken from gradient ``g`` with centre velocity ``zdot`` turning at ``turn``."""
        self._held = (g, zdot, turn)


class _Recorder:
    """The rows a run records, finished into a :class:`SimulationResult`."""

    def __init__(self, n_steps: int, record_every: int, n: int, u_shape: tuple[int, ...], commanded: bool) -> None:
        T = n_steps // record_every + 1 + (n_steps % record_every != 0)  # every record_every-th step, and the last
        self.n_steps, self.record_every, self.row = n_steps, record_every, 0
        self.arrays = {
            "t": np.full(T + 1, np.nan), "pose": np.full((T + 1, n, 3), np.nan),
            "z": np.full((T + 1, n, 2), np.nan), "centroid": np.full((T + 1, n, 2), np.nan),
            "u": np.full((T + 1, *u_shape), np.nan), "V_k": np.full((T + 1, n), np.nan),
            "H": np.full(T + 1, np.nan), "min_slack": np.full(T + 1, np.nan),
            "V_dot": np.full(T + 1, np.nan), "V_tol": np.full(T + 1, np.nan),
        }
        self.u_command = np.full((T + 1, *u_shape), np.nan) if commanded else None

    def due(self, step: int) -> bool:
        """Whether ``step`` is recorded."""
        return step % self.record_every == 0 or step == self.n_steps

    def state(self, t: float, pose: NDArray[np.float64], z: NDArray[np.float64],
              slack: NDArray[np.float64]) -> None:
        """Fill the row's time, state and smallest slack (all a row after leaving the region has)."""
        rec, row = self.arrays, self.row
        rec["t"][row], rec["pose"][row], rec["z"][row] = t, pose, z
        rec["min_slack"][row] = float(slack.min())

    def sample(self, obs: Observation, slack: NDArray[np.float64], v_tol: float, u: NDArray[np.float64] | None,
               u_cmd: NDArray[np.float64] | None, zdot: NDArray[np.float64] | None) -> None:
        """Record one sampling instant (``u is None``: the controller's input was invalid)."""
        rec, row = self.arrays, self.row
        self.state(obs.t, obs.pose, obs.z, slack)
        rec["centroid"][row] = obs.tess.centroid
        rec["V_k"][row] = blf_values(obs.tess, obs.region, obs.barrier)
        rec["H"][row] = float(obs.tess.cost.sum())
        rec["V_tol"][row] = v_tol
        if u is not None:
            rec["u"][row] = u
            if self.u_command is not None:
                self.u_command[row] = u_cmd
            rec["V_dot"][row] = float(np.sum(obs.g * zdot))
        self.row += 1

    def exit(self, t: float, pose: NDArray[np.float64], z: NDArray[np.float64], slack: NDArray[np.float64]) -> None:
        """Record the state just after a centre left the region."""
        self.state(t, pose, z, slack)
        self.row += 1

    def finish(self, scenario: Scenario, controller: str, dt: float, status: Status, agent: str,
               imperfections: Imperfections) -> SimulationResult:
        """The read-only :class:`SimulationResult` of the rows recorded."""
        arrays = {k: a[:self.row] for k, a in self.arrays.items()}
        for a in arrays.values():
            a.setflags(write=False)
        V = arrays["V_k"].sum(axis=1)
        V.setflags(write=False)
        commanded = None
        if self.u_command is not None:
            commanded = self.u_command[:self.row]
            commanded.setflags(write=False)
        return SimulationResult(scenario=scenario, controller=controller, dt=float(dt),
                                record_every=int(self.record_every), V=V, status=status, agent=agent,
                                imperfections=imperfections, u_command=commanded, **arrays)


class _Stop(Exception):
    """Ends a run with ``status`` (internal to :func:`simulate`)."""

    def __init__(self, status: Status) -> None:
        super().__init__(str(status))
        self.status = status


def _check_types(scenario: Any, controller: Any, progress: Any) -> None:
    """:func:`simulate`'s arguments of the wrong kind: a ``TypeError`` naming the argument and what it takes."""
    if not isinstance(scenario, Scenario):
        hint = (f"; build one, e.g. coverage_ctrl.scenarios.{scenario}()" if isinstance(scenario, str) else "")
        raise TypeError(f"scenario must be a Scenario; got {scenario!r} ({type(scenario).__name__}){hint}")
    if isinstance(controller, type):
        raise TypeError(f"controller must be a controller instance; got the class {controller.__name__}: "
                        f"pass {controller.__name__}(...)")
    if not callable(getattr(controller, "inputs", None)):
        raise TypeError(f"controller must have an inputs(obs) method; got {type(controller).__name__}")
    if not isinstance(progress, bool | np.bool_):
        raise TypeError(f"progress must be True or False; got {progress!r} ({type(progress).__name__})")


#: The ideal run's imperfections (none), built once: a sweep of 1 000 runs spent 80 ms building it per run.
_IDEAL = Imperfections()


def _settings(scenario: Scenario, controller: Any, dt: float | None, duration: float | None, record_every: int,
              imperfections: Imperfections | None) -> tuple[float, int, AgentModel, Imperfections]:
    """Check :func:`simulate`'s arguments; return ``dt``, the number of steps, the agent model and the imperfections."""
    plan = run_plan(scenario, dt, duration, record_every)  # checks dt, duration and record_every
    problem = plan.memory_problem()
    if problem:
        raise MemoryError(problem)
    model = agent_model(getattr(controller, "agent", "unicycle"))
    validate = getattr(controller, "validate", None)
    if callable(validate):
        validate(scenario)
    imp = _IDEAL if imperfections is None else imperfections
    if not isinstance(imp, Imperfections):
        raise TypeError(f"imperfections must be an Imperfections; got {type(imp).__name__}")
    imp.check(scenario.n)  # here, so that simulate_batch names the run (found: it did not, for failed_agents)
    return plan.dt, plan.n_steps, model, imp


def _observe(scenario: Scenario, pose: NDArray[np.float64], z: NDArray[np.float64], t: float, dt: float,
             channel: Channel | None, barrier: str = "unit", partition: str = "auto"
             ) -> tuple[Observation, Observation]:
    """The true observation and the one the controller sees, the cells from ``tessellate(..., engine=partition)``;
    a geometry failure stops the run."""
    region, density = scenario.region, density_at(scenario.density, t)
    try:
        obs = Observation.from_scenario(scenario, pose, z, tessellate(z, region, density, engine=partition), t=t,
                                        dt=float(dt), barrier=barrier)
    except TessellationError:
        raise  # the tessellation's own check failed: an internal error, never a run's outcome
    except AgentError as exc:
        raise _Stop(Status(StatusCode.TESSELLATION_FAILED, f"at t={t:g} s: {exc}",
                           agent=exc.agents[0] if exc.agents else None, time=t)) from None
    if channel is None:
        return obs, obs
    try:  # what the controller sees: every imperfection is applied in Channel
        return obs, channel.observe(obs, lambda q: tessellate(q, region, density, engine=partition))
    except TessellationError:
        raise
    except AgentError as exc:
        raise _Stop(Status(StatusCode.TESSELLATION_FAILED, f"at t={t:g} s, of the measured centres: {exc}",
                           time=t)) from None


class Declared(NamedTuple):
    """What a run takes from its controller's declarations (:mod:`coverage_ctrl.control.declared`)."""

    barrier: str  #: the BLF's wall normalisation
    claims: frozenset  #: the declared claims
    input_limit: NDArray[np.float64] | None  #: the declared input bound, shape (N,), if one is declared
    separation: float | None  #: the declared distance between robots, if separation is declared
    start_outside: str | None  #: why the start is outside the set the claims are made from (``None``: covered)
    tracking_rate: float | None  #: the declared decay rate of ``|z - C(t)|`` (1/s), if tracking is declared


def _declared(scenario: Scenario, controller: Any, integrator: Any) -> Declared:
    """Check ``integrator`` and the controller's ``barrier`` and declarations (a ``ValueError`` naming them)."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}; got {integrator!r}")
    barrier = declared_barrier(controller)
    claims = declared_claims(controller)
    agent = getattr(controller, "agent", "unicycle")
    limit = declared_input_limit(controller, scenario, agent) if Claim.INPUT_BOUND in claims else None
    sep = declared_separation(controller, scenario) if Claim.SEPARATION in claims else None
    outside = getattr(controller, "start_outside", None)
    why = outside(scenario) if callable(outside) else None
    if why is not None and not isinstance(why, str):
        raise TypeError(f"controller.start_outside must return None or a str; got {why!r}")
    rate = declared_tracking_rate(controller, scenario) if Claim.TRACKING in claims else None
    return Declared(barrier, claims, limit, sep, why, rate)


def _stamp(res: SimulationResult, declared: Declared, integrator: str) -> SimulationResult:
    """``res`` with the declarations and the integrator of its run."""
    limit = declared.input_limit
    if limit is not None:
        limit = np.array(limit)
        limit.setflags(write=False)
    return dataclasses.replace(res, integrator=integrator, barrier=declared.barrier, claims=declared.claims,
                               input_limit=limit, separation=declared.separation,
                               start_outside=declared.start_outside, tracking_rate=declared.tracking_rate)


def simulate(
    scenario: Scenario,
    controller: Any,
    *,
    dt: float | None = None,
    duration: float | None = None,
    record_every: int = 1,
    progress: bool = False,
    imperfections: Imperfections | None = None,
    engine: str = "auto",
    integrator: str = "exact",
) -> SimulationResult:
    """Run ``controller`` on ``scenario`` with zero-order-hold sampling and exact integration.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller
        See :mod:`coverage_ctrl.control.controllers` for the interface.
    dt : float, optional
        Sampling period (s); default ``scenario.dt``.
    duration : float, optional
        Horizon (s), rounded to the nearest whole number of steps (halves up); default
        ``scenario.duration``.
    record_every : int, optional
        Record every this many steps (the last step is always recorded).
    progress : bool, optional
        Draw a progress bar on stderr.
    imperfections : Imperfections, optional
        Sensor noise, delay, message loss, failures and a weaker turn-rate bound,
        applied as :mod:`coverage_ctrl.simulation.imperfections` describes; default none (the
        ideal run, unchanged bit for bit).
    engine : {"auto", "reference", "batch"}, optional
        ``"auto"`` (default) runs a pointwise controller on a uniform density or an adaptive Gaussian mixture
        (at any number of agents; a moving one too) with no message loss in the compiled batch engine, as a batch
        of one (:mod:`coverage_ctrl.simulation.ensemble`: the same semantics, and the same result whatever batch a run
        is in), and everything else in the reference loop, whose cells come from the public
        :func:`~coverage_ctrl.tessellate` (its compiled clip kernel where it applies); ``"reference"`` always
        takes the reference loop, on the reference partition (``tessellate(..., engine="reference")``): an
        oracle that shares no compiled kernel with the batch engine; ``"batch"`` raises a ``ValueError`` for a
        run the engine does not support (checked before it starts); a run the engine flags while running is
        still finished by the reference loop, from the start. ``result.engine`` says which produced the result;
        :func:`~coverage_ctrl.simulation.ensemble.batch_obstacles` says why a run is not the engine's.
    integrator : {"exact", "euler"}, optional
        ``"exact"`` (default): each held input is integrated exactly (arcs for unicycles), so that any
        violation is the controller's. ``"euler"``: forward Euler as the authors' code does (the
        position with the old heading, then the heading; :meth:`~coverage_ctrl.control.dynamics.UnicycleModel.euler`),
        in the reference loop; the sampling allowance ``V_tol`` is derived for exact arcs and does not
        bound Euler's error, so a claim broken under ``"euler"`` may be the integrator's.

    Returns
    -------
    SimulationResult
        Its ``status`` says whether the run completed, which agent left the region
        and when, or what else stopped it (:class:`StatusCode`), and keeps everything
        recorded up to then. A run that the agents' state stops (an
        :class:`~coverage_ctrl.AgentError` from the tessellation: coincident centres, a
        cell of zero mass, a density that is negative or not finite in a cell) ends
        ``tessellation_failed``; an exception raised by the controller or by a user's
        density function propagates with its own traceback, and so does a
        :class:`~coverage_ctrl.TessellationError` (the tessellation failed its own
        consistency check: an internal error to report, not an outcome of the run). A
        controller's input is judged only if it is applied: the input computed at the
        last sample (recorded, never held) cannot end the run ``invalid_input``.

    Raises
    ------
    ValueError
        A bad ``dt``, ``duration``, ``record_every`` or ``controller.agent`` (the message
        names it and the valid range; ``dt`` longer than ``duration`` too), or the controller's
        ``validate`` refused the scenario. The run takes ``duration / dt`` steps to the nearest
        whole step, halves up, at least one (:func:`~coverage_ctrl.simulation.plan.run_plan`).
    MemoryError
        The recording would not fit in half the available memory (the message says which
        ``record_every`` would), before anything is allocated.
    TypeError
        An argument of the wrong kind: ``scenario`` is no :class:`Scenario` (a name such as
        ``"paper"`` is not one), ``controller`` is a class rather than an instance or has no
        ``inputs`` method, ``dt``/``duration`` are not numbers (``True`` is not one),
        ``record_every`` is no integer, ``progress`` no bool, ``imperfections`` no
        :class:`~coverage_ctrl.Imperfections`.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=5.0)
    >>> str(res.status.code), res.z.shape
    ('completed', (101, 3, 2))
    >>> bool(np.all(np.abs(res.u) <= 0.5))
    True
    """
    _check_types(scenario, controller, progress)
    dt, n_steps, model, imp = _settings(scenario, controller, dt, duration, record_every, imperfections)
    _check_engine(engine)
    declared = _declared(scenario, controller, integrator)
    if engine != "reference":
        why = _obstacles(scenario, controller, imp, declared, integrator)
        if not why:
            res = run_group([Run(scenario, controller, dt, n_steps, model, imp, record_every)], progress)[0]
            if res is not None:
                return _stamp(res, declared, integrator)
        elif engine == "batch":
            raise ValueError(_unsupported("the run", why))
    return _stamp(_reference(scenario, controller, dt, n_steps, model, imp, record_every, progress,
                             declared.barrier, integrator, _partition(engine)), declared, integrator)


def _obstacles(scenario: Scenario, controller: Any, imp: Imperfections, declared: Declared,
               integrator: str) -> tuple[str, ...]:
    """Why the batch engine does not take the run (:func:`~coverage_ctrl.simulation.ensemble.batch_obstacles`,
    with the controller's declared barrier); empty where it takes it."""
    return batch_obstacles(scenario, controller, imp, declared.barrier, integrator)


def _partition(engine: str) -> str:
    """The reference loop's partition: the reference one when the reference loop was asked for (an independent
    oracle), else the public default."""
    return "reference" if engine == "reference" else "auto"


def _check_engine(engine: Any) -> None:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}; got {engine!r}")


def _unsupported(what: str, reasons: tuple[str, ...]) -> str:
    return (f"{what} is not supported by the batch engine: {'; '.join(reasons)} "
            f"(coverage_ctrl.simulation.ensemble.batch_obstacles lists what it takes); use engine='auto' to send it "
            f"through the reference loop")


def _reference(scenario: Scenario, controller: Any, dt: float, n_steps: int, model: AgentModel, imp: Imperfections,
               record_every: int, progress: bool, barrier: str = "unit", integrator: str = "exact",
               partition: str = "auto") -> SimulationResult:
    """The reference loop of :func:`simulate` (checked arguments; ``partition``: :func:`_partition`)."""
    n, v, omega0 = scenario.n, scenario.v, scenario.omega0
    channel = None if imp.ideal else Channel(imp, n, model.hold_input(omega0), scenario.w_max, model)
    rec = _Recorder(n_steps, record_every, n, model.input_shape(n), commanded=channel is not None)
    allowance = SamplingAllowance(dt)
    pose, z = model.initial(scenario.pose0, v, omega0)
    slack = scenario.region.slack(z).min(axis=1)  # per agent; refreshed after every step, reused when recording
    status = Status(StatusCode.COMPLETED, f"ran {n_steps} steps of dt={dt:g} s")
    name = getattr(controller, "name", type(controller).__name__)
    bar = Progress(n_steps, label=f"{scenario.name}/{name}", enabled=progress)
    advance = model.euler if integrator == "euler" else model.step
    try:
        for step in range(n_steps + 1):
            t = step * dt
            obs, seen = _observe(scenario, pose, z, t, dt, channel, barrier, partition)
            allowance.add(obs.g)  # for the step just taken (see module docstring)
            # a copy: rebinding its attributes (object.__setattr__) cannot change what is recorded (found: a
            # controller that rebound obs.g passed the descent claim it broke)
            try:
                u_cmd, problem = check_inputs(controller.inputs(copy.copy(seen)), model.name, n)
                failed = None
            except ControllerFailure as exc:  # the controller says its input cannot be trusted: never apply it
                u_cmd, problem, failed = None, f"the controller failed: {exc}", exc
            except DensityError:  # found: d phi/dt of a user's moving density turning NaN mid-run, computed
                # lazily for the controller (Observation.centroid_rate), left simulate as an exception
                fault = obs.density_fault()
                if fault is None:  # the controller raised it itself: its crash, as any other exception
                    raise
                raise _Stop(Status(StatusCode.TESSELLATION_FAILED, f"at t={t:g} s, of the density's rate that the "
                                   f"controller asked for: {fault}", agent=fault.agents[0] if fault.agents else None,
                                   time=t)) from None
            u = u_cmd if channel is None or u_cmd is None else channel.apply(u_cmd, t)
            zdot = None if u is None else model.centre_velocity(pose, v, omega0, u)
            if rec.due(step):
                rec.sample(obs, slack, allowance.total, u, u_cmd, zdot)
            if step == n_steps:  # this input is recorded but never applied: it does not decide the status
                if u is None:
                    status = Status(StatusCode.COMPLETED, f"{status.message}; the input computed at t={t:g} s "
                                    f"(the last sample, never applied) was invalid: {problem}")
                break
            if u is None:
                code = StatusCode.INVALID_INPUT if failed is None else StatusCode.CONTROLLER_FAILED
                raise _Stop(Status(code, f"at t={t:g} s: {problem}", time=t))
            pose, z = advance(pose, v, omega0, u, dt)
            allowance.hold(obs.g, zdot, model.turn_rate(u))
            slack = scenario.region.slack(z).min(axis=1)
            left = _left_region(z, slack, t + dt)
            if left is not None:
                rec.exit(t + dt, pose, z, slack)
                raise _Stop(left)
            bar.update(step + 1)
    except _Stop as stop:
        status = stop.status
    finally:
        bar.close()
    return rec.finish(scenario, name, dt, status, model.name, imp)


def _per_run(name: str, value: Any, n: int) -> list[Any]:
    """``value`` for each of ``n`` runs: one value for all, or a sequence (or 1-d array) of ``n``."""
    if isinstance(value, np.ndarray) and value.ndim == 1:
        value = value.tolist()
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != n:
            raise ValueError(f"{name} must be one value or one per run ({n}); got {len(value)} values")
        return list(value)
    return [value] * n


def simulate_batch(
    scenarios: Sequence[Scenario],
    controllers: Any,
    *,
    dt: float | Sequence[float | None] | None = None,
    duration: float | Sequence[float | None] | None = None,
    record_every: int = 1,
    imperfections: Imperfections | Sequence[Imperfections | None] | None = None,
    progress: bool = False,
    engine: str = "auto",
    integrator: str = "exact",
) -> list[SimulationResult]:
    """Run every ``(scenarios[i], controllers[i])`` pair; each result is the one :func:`simulate` gives.

    Runs the batch engine supports (:mod:`coverage_ctrl.simulation.ensemble`) and that share a
    controller, ``dt``, horizon and number of agents advance together, vectorised across
    runs; the others take the reference loop. A run's result does not depend on the runs
    it is batched with.

    Parameters
    ----------
    scenarios : sequence of Scenario
        One per run.
    controllers : Controller or sequence of Controller
        One for all runs, or one per run.
    dt, duration : float or sequence, optional
        As for :func:`simulate`: one value for all runs or one per run (``None``: the scenario's).
    record_every : int, optional
        As for :func:`simulate`.
    imperfections : Imperfections or sequence, optional
        One for all runs or one per run; a run with imperfections takes the reference loop.
    progress : bool, optional
        A progress bar per group of runs advanced together (and per reference run).
    engine : {"auto", "reference", "batch"}
        As for :func:`simulate`.
    integrator : {"exact", "euler"}
        As for :func:`simulate` (every run).

    Returns
    -------
    list of SimulationResult
        In the order of ``scenarios``; ``result.engine`` says which loop produced each.

    Notes
    -----
    Runs advance together when they share a controller *object* (not merely an equal one),
    ``dt``, number of steps, ``record_every`` and number of agents.

    Raises
    ------
    ValueError, TypeError
        As :func:`simulate` does for any run's arguments (the message names the run), or
        a per-run sequence of the wrong length.

    Examples
    --------
    Three seeds of the authors' six-agent scenario and the paper's, one controller; each
    run is the one :func:`simulate` gives:

    >>> from coverage_ctrl import BLFController, scenarios
    >>> runs = [scenarios.sim6(seed=s) for s in range(3)] + [scenarios.paper()]
    >>> out = simulate_batch(runs, BLFController(), dt=0.05, duration=2.0)
    >>> [r.engine for r in out], [str(r.status.code) for r in out]
    (['batch', 'batch', 'batch', 'batch'], ['completed', 'completed', 'completed', 'completed'])
    >>> one = simulate(runs[1], BLFController(), dt=0.05, duration=2.0)
    >>> bool(np.array_equal(one.z, out[1].z) and np.array_equal(one.V_tol, out[1].V_tol))
    True
    """
    _check_engine(engine)
    if isinstance(scenarios, Scenario):
        raise TypeError("scenarios must be a sequence of Scenario, one per run; got a single Scenario (pass "
                        "[scenario], or use simulate)")
    try:
        scenarios = list(scenarios)
    except TypeError:
        raise TypeError(f"scenarios must be a sequence of Scenario, one per run; got {type(scenarios).__name__}") \
            from None
    if not isinstance(progress, bool | np.bool_):
        raise TypeError(f"progress must be True or False; got {progress!r} ({type(progress).__name__})")
    n = len(scenarios)
    if callable(getattr(controllers, "inputs", None)) or isinstance(controllers, type):
        ctrls = [controllers] * n  # one controller (or a class, which _check_types names) for every run
    else:
        try:
            ctrls = list(controllers)
        except TypeError:
            raise TypeError(f"controllers must be a controller or a sequence of them, one per run; got "
                            f"{type(controllers).__name__}") from None
    if len(ctrls) != n:
        raise ValueError(f"controllers must be one controller or one per run ({n}); got {len(ctrls)}")
    dts, durs, imps = (_per_run(k, v, n) for k, v in (("dt", dt), ("duration", duration),
                                                      ("imperfections", imperfections)))
    runs: list[Run] = []
    decls: list[Declared] = []
    for i in range(n):
        try:
            _check_types(scenarios[i], ctrls[i], progress)
            d, steps, model, imp = _settings(scenarios[i], ctrls[i], dts[i], durs[i], record_every, imps[i])
            decls.append(_declared(scenarios[i], ctrls[i], integrator))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"run {i}: {exc}") from exc
        runs.append(Run(scenarios[i], ctrls[i], d, steps, model, imp, record_every))
    results: list[SimulationResult | None] = [None] * n
    groups: dict[tuple, list[int]] = {}
    keys: dict[int, tuple] = {}  # the controllers' keys, once per object (runs hold them alive meanwhile)
    for i, run in enumerate(runs):
        if engine == "reference":
            continue
        why = _obstacles(run.scenario, run.controller, run.imperfections, decls[i], integrator)
        if not why:
            groups.setdefault(run.group_key(keys), []).append(i)
        elif engine == "batch":
            raise ValueError(_unsupported(f"run {i}", why))
    for idx in groups.values():
        for i, res in zip(idx, run_group([runs[i] for i in idx], progress), strict=True):
            results[i] = res
    return [_stamp(res if res is not None else _reference(r.scenario, r.controller, r.dt, r.n_steps, r.model,
                                                          r.imperfections, r.record_every, progress,
                                                          dec.barrier, integrator, _partition(engine)), dec,
                          integrator)
            for res, r, dec in zip(results, runs, decls, strict=True)]
