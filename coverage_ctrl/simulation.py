"""The simulator and its result (the scenario is :class:`coverage_ctrl.problem.Scenario`).

:func:`simulate` samples the controller every ``dt`` (zero-order hold) and integrates
the agents exactly under the held input (:mod:`coverage_ctrl.dynamics`), so every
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

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._progress import Progress
from ._validation import describe_indices, fmt_point, is_integer, is_real
from .blf import blf_values
from .dynamics import AgentModel, agent_model
from .errors import AgentError, TessellationError
from .imperfections import Channel, Imperfections
from .problem import Observation, Scenario
from .tessellation import tessellate

__all__ = ["STATUS_CODES", "SamplingAllowance", "Scenario", "SimulationResult", "Status", "StatusCode", "check_inputs",
           "simulate"]

class StatusCode(StrEnum):
    """How a run can end; a ``str`` (its value), so tables and CSVs show ``completed`` etc.

    Examples
    --------
    >>> StatusCode.LEFT_REGION == "left_region", f"{StatusCode.LEFT_REGION}"
    (True, 'left_region')
    >>> StatusCode.COMPLETED.is_successful, StatusCode("invalid_input").is_successful
    (True, False)
    """

    COMPLETED = "completed"
    LEFT_REGION = "left_region"
    TESSELLATION_FAILED = "tessellation_failed"
    INVALID_INPUT = "invalid_input"

    @property
    def is_successful(self) -> bool:
        """Whether the run went the whole horizon."""
        return self is StatusCode.COMPLETED


#: Every status :func:`simulate` can end with (the values of :class:`StatusCode`).
STATUS_CODES = tuple(c.value for c in StatusCode)


@dataclass(frozen=True)
class Status:
    """How a run ended.

    Attributes
    ----------
    code : StatusCode
        One of :class:`StatusCode` (a string from :data:`STATUS_CODES` is converted).
    message : str
        A sentence for people.
    agent : int or None
        The agent concerned, if any.
    time : float or None
        When it happened (s).

    Examples
    --------
    >>> st = Status("left_region", "agent 0 left", agent=0, time=1.5)
    >>> st.code is StatusCode.LEFT_REGION, st.ok, str(st)
    (True, False, 'left_region: agent 0 left')
    """

    code: StatusCode
    message: str
    agent: int | None = None
    time: float | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "code", StatusCode(self.code))
        except ValueError:
            raise ValueError(f"code must be one of {STATUS_CODES}; got {self.code!r}") from None

    @property
    def ok(self) -> bool:
        """Whether the run completed (:attr:`StatusCode.is_successful`)."""
        return self.code.is_successful

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Everything a run recorded, sample ``i`` at time ``t[i]``.

    Attributes
    ----------
    scenario : Scenario
        The scenario run.
    controller : str
        The controller's ``name``.
    dt : float
        The sampling period (s).
    record_every : int
        Steps between recorded samples.
    agent : str
        The agent model (:data:`~coverage_ctrl.dynamics.AGENT_MODELS`).
    t : (T,)
    pose : (T, N, 3)
    z, centroid : (T, N, 2)
    u : (T, N) turn rates (rad/s) for unicycles, (T, N, 2) velocities for integrators;
        the input held from ``t[i]`` to ``t[i + 1]``
    V, H, min_slack, V_dot, V_tol : (T,)
    V_k : (T, N)
    status : Status
        If a virtual centre left the region, the last sample is the state just after
        it did: ``pose``, ``z``, ``t`` and ``min_slack`` (negative) are filled, the
        rest is NaN.
    imperfections : Imperfections
        What was imperfect (:mod:`coverage_ctrl.imperfections`); ``u`` is then the input
        the robots applied and ``u_command`` what the controller commanded.
    u_command : same shape as ``u``, or None
        The commanded inputs, recorded only when ``imperfections`` is not ideal.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios
    >>> res = simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=2.0)
    >>> res.t.shape, res.z.shape, str(res.status.code), bool(res.V[-1] < res.V[0])
    ((41,), (41, 3, 2), 'completed', True)
    """

    scenario: Scenario
    controller: str
    dt: float
    record_every: int
    t: NDArray[np.float64]
    pose: NDArray[np.float64]
    z: NDArray[np.float64]
    centroid: NDArray[np.float64]
    u: NDArray[np.float64]
    V: NDArray[np.float64]
    V_k: NDArray[np.float64]
    H: NDArray[np.float64]
    min_slack: NDArray[np.float64]
    V_dot: NDArray[np.float64]
    V_tol: NDArray[np.float64]
    status: Status
    agent: str = "unicycle"
    imperfections: Imperfections = field(default_factory=Imperfections)
    u_command: NDArray[np.float64] | None = None

    @property
    def ok(self) -> bool:
        """Whether the run completed."""
        return self.status.ok

    @property
    def n(self) -> int:
        return int(self.z.shape[1])

    def to_frame(self) -> Any:  # -> pandas.DataFrame
        """Tidy table: one row per (sample, agent).

        Columns: ``t, agent, x, y, theta, z_x, z_y, c_x, c_y, u`` (``u_x, u_y`` for
        integrators), ``V_k`` and the per-sample ``V, H, min_slack, V_dot, V_tol``.
        """
        import pandas as pd

        T, N = self.z.shape[:2]
        cols: dict[str, NDArray] = {
            "t": np.repeat(self.t, N),
            "agent": np.tile(np.arange(N), T),
            "x": self.pose[:, :, 0].ravel(), "y": self.pose[:, :, 1].ravel(),
            "theta": self.pose[:, :, 2].ravel(),
            "z_x": self.z[:, :, 0].ravel(), "z_y": self.z[:, :, 1].ravel(),
            "c_x": self.centroid[:, :, 0].ravel(), "c_y": self.centroid[:, :, 1].ravel(),
        }
        if self.u.ndim == 3:
            cols["u_x"], cols["u_y"] = self.u[:, :, 0].ravel(), self.u[:, :, 1].ravel()
        else:
            cols["u"] = self.u.ravel()
        cols["V_k"] = self.V_k.ravel()
        for name in ("V", "H", "min_slack", "V_dot", "V_tol"):
            cols[name] = np.repeat(getattr(self, name), N)
        return pd.DataFrame(cols)

    def __repr__(self) -> str:
        return (f"SimulationResult(scenario={self.scenario.name!r}, controller={self.controller!r}, "
                f"samples={len(self.t)}, status={self.status.code.value!r})")


def check_inputs(u: Any, agent: str, n: int) -> tuple[NDArray[np.float64] | None, str]:
    """``u`` as a float array of the shape ``n`` agents of kind ``agent`` take, or ``None`` and why not.

    Parameters
    ----------
    u : array_like
        What a controller's ``inputs`` returned.
    agent : str
        A key of :data:`~coverage_ctrl.dynamics.AGENT_MODELS`.
    n : int
        The number of agents.

    Returns
    -------
    (ndarray or None, str)
        The inputs and ``""``, or ``None`` and a sentence naming the problem.

    Examples
    --------
    >>> check_inputs([0.1, 0.2], "unicycle", 2)
    (array([0.1, 0.2]), '')
    >>> check_inputs([0.1, np.inf], "unicycle", 2)[1]
    'the controller returned non-finite inputs for agent(s) 1'
    """
    shape = agent_model(agent).input_shape(n)
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError) as exc:
        return None, f"the controller returned something that is not numeric: {exc}"
    if arr.shape != shape:
        return None, (f"the controller returned inputs of shape {arr.shape}; "
                      f"expected {shape} for {agent} agents")
    bad = np.flatnonzero(~np.isfinite(arr.reshape(n, -1)).all(axis=1))
    if bad.size:
        return None, f"the controller returned non-finite inputs for agent(s) {describe_indices(bad)}"
    return arr, ""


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
        rec["V_k"][row] = blf_values(obs.tess, obs.region)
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


def _settings(scenario: Scenario, controller: Any, dt: float | None, duration: float | None, record_every: int,
              imperfections: Imperfections | None) -> tuple[float, int, AgentModel, Imperfections]:
    """Check :func:`simulate`'s arguments; return ``dt``, the number of steps, the agent model and the imperfections."""
    dt = scenario.dt if dt is None else dt
    duration = scenario.duration if duration is None else duration
    for name, val in (("dt", dt), ("duration", duration)):
        if not is_real(val):
            raise TypeError(f"{name} must be a number of seconds; got {val!r} ({type(val).__name__})")
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0 (s); got {val!r}")
    if not is_integer(record_every):
        raise TypeError(f"record_every must be an integer >= 1; got {record_every!r} ({type(record_every).__name__})")
    if record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1; got {record_every!r}")
    model = agent_model(getattr(controller, "agent", "unicycle"))
    validate = getattr(controller, "validate", None)
    if callable(validate):
        validate(scenario)
    imp = Imperfections() if imperfections is None else imperfections
    if not isinstance(imp, Imperfections):
        raise TypeError(f"imperfections must be an Imperfections; got {type(imp).__name__}")
    n_steps = max(1, int(np.floor(duration / dt + 0.5)))  # nearest whole step, halves up
    return float(dt), n_steps, model, imp


def _observe(scenario: Scenario, pose: NDArray[np.float64], z: NDArray[np.float64], t: float, dt: float,
             channel: Channel | None) -> tuple[Observation, Observation]:
    """The true observation and the one the controller sees; a geometry failure stops the run."""
    region, density = scenario.region, scenario.density
    try:
        obs = Observation.from_scenario(scenario, pose, z, tessellate(z, region, density), t=t, dt=float(dt))
    except TessellationError:
        raise  # the tessellation's own check failed: an internal error, never a run's outcome
    except AgentError as exc:
        raise _Stop(Status(StatusCode.TESSELLATION_FAILED, f"at t={t:g} s: {exc}",
                           agent=exc.agents[0] if exc.agents else None, time=t)) from None
    if channel is None:
        return obs, obs
    try:  # what the controller sees: every imperfection is applied in Channel
        return obs, channel.observe(obs, lambda q: tessellate(q, region, density))
    except TessellationError:
        raise
    except AgentError as exc:
        raise _Stop(Status(StatusCode.TESSELLATION_FAILED, f"at t={t:g} s, of the measured centres: {exc}",
                           time=t)) from None


def _left_region(z: NDArray[np.float64], slack: NDArray[np.float64], t: float) -> Status | None:
    """The ``left_region`` status if a centre is on or outside the boundary at time ``t``."""
    out = np.flatnonzero(slack <= 0)
    if not out.size:
        return None
    k = int(out[np.argmin(slack[out])])
    return Status(StatusCode.LEFT_REGION,
                  f"virtual centre of agent {k} left the region at t={t:g} s "
                  f"(z={fmt_point(z[k])}, slack {slack[k]:.6g})"
                  + (f"; {out.size} agents in all" if out.size > 1 else ""),
                  agent=k, time=t)


def simulate(
    scenario: Scenario,
    controller: Any,
    *,
    dt: float | None = None,
    duration: float | None = None,
    record_every: int = 1,
    progress: bool = False,
    imperfections: Imperfections | None = None,
) -> SimulationResult:
    """Run ``controller`` on ``scenario`` with zero-order-hold sampling and exact integration.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller
        See :mod:`coverage_ctrl.controllers` for the interface.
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
        applied as :mod:`coverage_ctrl.imperfections` describes; default none (the
        ideal run, unchanged bit for bit).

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
        names it and the valid range), or the controller's ``validate`` refused the scenario.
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
    n, v, omega0 = scenario.n, scenario.v, scenario.omega0
    channel = None if imp.ideal else Channel(imp, n, model.hold_input(omega0), scenario.w_max, model)
    rec = _Recorder(n_steps, record_every, n, model.input_shape(n), commanded=channel is not None)
    allowance = SamplingAllowance(dt)
    pose, z = model.initial(scenario.pose0, v, omega0)
    slack = scenario.region.slack(z).min(axis=1)  # per agent; refreshed after every step, reused when recording
    status = Status(StatusCode.COMPLETED, f"ran {n_steps} steps of dt={dt:g} s")
    name = getattr(controller, "name", type(controller).__name__)
    bar = Progress(n_steps, label=f"{scenario.name}/{name}", enabled=progress)
    try:
        for step in range(n_steps + 1):
            t = step * dt
            obs, seen = _observe(scenario, pose, z, t, dt, channel)
            allowance.add(obs.g)  # for the step just taken (see module docstring)
            u_cmd, problem = check_inputs(controller.inputs(seen), model.name, n)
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
                raise _Stop(Status(StatusCode.INVALID_INPUT, f"at t={t:g} s: {problem}", time=t))
            pose, z = model.step(pose, v, omega0, u, dt)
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
