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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._progress import Progress
from ._validation import describe_indices, fmt_point
from .blf import blf_values
from .dynamics import integrator_step, unicycle_step, virtual_centers
from .imperfections import Channel, Imperfections
from .problem import Observation, Scenario
from .tessellation import tessellate

__all__ = ["STATUS_CODES", "Scenario", "SimulationResult", "Status", "simulate"]

#: Every status :func:`simulate` can end with.
STATUS_CODES = ("completed", "left_region", "tessellation_failed", "invalid_input")


@dataclass(frozen=True)
class Status:
    """How a run ended.

    Attributes
    ----------
    code : str
        One of :data:`STATUS_CODES`.
    message : str
        A sentence for people.
    agent : int or None
        The agent concerned, if any.
    time : float or None
        When it happened (s).
    """

    code: str
    message: str
    agent: int | None = None
    time: float | None = None

    @property
    def ok(self) -> bool:
        return self.code == "completed"

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Everything a run recorded, sample ``i`` at time ``t[i]``.

    Attributes
    ----------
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
                f"samples={len(self.t)}, status={self.status.code!r})")


def _check_inputs(u: Any, agent: str, n: int) -> tuple[NDArray[np.float64] | None, str]:
    shape = (n,) if agent == "unicycle" else (n, 2)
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
        and when, or what else stopped it; a failed run never raises, and keeps
        everything recorded up to then.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=5.0)
    >>> res.status.code, res.z.shape
    ('completed', (101, 3, 2))
    >>> bool(np.all(np.abs(res.u) <= 0.5))
    True
    """
    dt = scenario.dt if dt is None else dt
    duration = scenario.duration if duration is None else duration
    for name, val in (("dt", dt), ("duration", duration)):
        if not (isinstance(val, int | float | np.floating) and np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0 (s); got {val!r}")
    if not (isinstance(record_every, int | np.integer) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1; got {record_every!r}")
    if not callable(getattr(controller, "inputs", None)):
        raise TypeError(f"controller must have an inputs(obs) method; got {type(controller).__name__}")
    agent = getattr(controller, "agent", "unicycle")
    if agent not in ("unicycle", "integrator"):
        raise ValueError(f"controller.agent must be 'unicycle' or 'integrator'; got {agent!r}")
    validate = getattr(controller, "validate", None)
    if callable(validate):
        validate(scenario)
    imp = Imperfections() if imperfections is None else imperfections
    if not isinstance(imp, Imperfections):
        raise TypeError(f"imperfections must be an Imperfections; got {type(imp).__name__}")

    n, region, density = scenario.n, scenario.region, scenario.density
    v, omega0, w_max = scenario.v, scenario.omega0, scenario.w_max
    n_steps = max(1, int(np.floor(duration / dt + 0.5)))  # nearest whole step, halves up
    T = n_steps // record_every + 1 + (n_steps % record_every != 0)  # every record_every-th step, and the last
    u_shape = (n,) if agent == "unicycle" else (n, 2)
    rec = {
        "t": np.full(T + 1, np.nan), "pose": np.full((T + 1, n, 3), np.nan),
        "z": np.full((T + 1, n, 2), np.nan), "centroid": np.full((T + 1, n, 2), np.nan),
        "u": np.full((T + 1, *u_shape), np.nan), "V_k": np.full((T + 1, n), np.nan),
        "H": np.full(T + 1, np.nan), "min_slack": np.full(T + 1, np.nan),
        "V_dot": np.full(T + 1, np.nan), "V_tol": np.full(T + 1, np.nan),
    }
    channel = None
    if not imp.ideal:
        hold = np.array(scenario.omega0) if agent == "unicycle" else np.zeros((n, 2))
        channel = Channel(imp, n, hold, w_max, agent)
        u_command = np.full((T + 1, *u_shape), np.nan)
    pose = np.array(scenario.pose0)
    z = scenario.z0 if agent == "unicycle" else np.array(scenario.z0)
    if agent == "integrator":
        pose[:, :2], pose[:, 2] = z, np.nan
    status = Status("completed", f"ran {n_steps} steps of dt={dt:g} s")
    slack = region.slack(z).min(axis=1)  # per agent; refreshed after every step, reused when recording
    g_prev = zdot_prev = u_prev = None
    v_tol = 0.0
    row = 0
    name = getattr(controller, "name", type(controller).__name__)
    bar = Progress(n_steps, label=f"{scenario.name}/{name}", enabled=progress)
    try:
        for step in range(n_steps + 1):
            t = step * dt
            try:
                tess = tessellate(z, region, density)
            except ValueError as exc:
                culprits = getattr(exc, "agents", ())
                status = Status("tessellation_failed", f"at t={t:g} s: {exc}",
                                agent=culprits[0] if culprits else None, time=t)
                break
            obs = Observation.from_scenario(scenario, pose, z, tess, t=t, dt=float(dt))
            seen = obs
            if channel is not None:  # what the controller sees: every imperfection is applied in Channel
                try:
                    seen = channel.observe(obs, lambda q: tessellate(q, region, density))
                except ValueError as exc:
                    status = Status("tessellation_failed", f"at t={t:g} s, of the measured centres: {exc}", time=t)
                    break
            g = obs.g
            if g_prev is not None:  # allowance for the step just taken (see module docstring)
                v_tol += dt * float(np.sum(
                    np.linalg.norm(zdot_prev, axis=1)
                    * (np.linalg.norm(g - g_prev, axis=1)
                       + 0.5 * dt * np.linalg.norm(g_prev, axis=1) * np.abs(u_prev))))
            u, problem = _check_inputs(controller.inputs(seen), agent, n)
            u_cmd = u
            if channel is not None and u is not None:
                u = channel.apply(u, t)
            if agent == "unicycle" and u is not None:
                zdot = v[:, None] * obs.heading * (1.0 - u / omega0)[:, None]
                u_turn = u
            elif u is not None:
                zdot, u_turn = u, np.zeros(n)
            recording = step % record_every == 0 or step == n_steps
            if recording:
                rec["t"][row], rec["pose"][row], rec["z"][row] = t, pose, z
                rec["centroid"][row] = tess.centroid
                rec["V_k"][row] = blf_values(tess, region)
                rec["H"][row] = float(tess.cost.sum())
                rec["min_slack"][row] = float(slack.min())
                rec["V_tol"][row] = v_tol
                if u is not None:
                    rec["u"][row] = u
                    if channel is not None:
                        u_command[row] = u_cmd
                    rec["V_dot"][row] = float(np.sum(g * zdot))
                row += 1
            if u is None:
                status = Status("invalid_input", f"at t={t:g} s: {problem}", time=t)
                break
            if step == n_steps:
                break
            if agent == "unicycle":
                pose = unicycle_step(pose, v, u, dt)
                z = virtual_centers(pose, v, omega0)
            else:
                z = integrator_step(z, u, dt)
                pose = np.column_stack([z, np.full(n, np.nan)])
            g_prev, zdot_prev, u_prev = g, zdot, u_turn
            slack = region.slack(z).min(axis=1)
            out = np.flatnonzero(slack <= 0)
            if out.size:
                k = int(out[np.argmin(slack[out])])
                status = Status(
                    "left_region",
                    f"virtual centre of agent {k} left the region at t={t + dt:g} s "
                    f"(z={fmt_point(z[k])}, slack {slack[k]:.6g})"
                    + (f"; {out.size} agents in all" if out.size > 1 else ""),
                    agent=k, time=t + dt,
                )
                rec["t"][row], rec["pose"][row], rec["z"][row] = t + dt, pose, z
                rec["min_slack"][row] = float(slack.min())
                row += 1
                break
            bar.update(step + 1)
    finally:
        bar.close()
    arrays = {k: a[:row] for k, a in rec.items()}
    for a in arrays.values():
        a.setflags(write=False)
    V = arrays["V_k"].sum(axis=1)
    V.setflags(write=False)
    commanded = None
    if channel is not None:
        commanded = u_command[:row]
        commanded.setflags(write=False)
    return SimulationResult(scenario=scenario, controller=name, dt=float(dt), record_every=int(record_every),
                            V=V, status=status, agent=agent, imperfections=imp, u_command=commanded, **arrays)
