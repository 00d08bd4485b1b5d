"""What a run produces: its :class:`SimulationResult` and :class:`Status` (shared by both loops of
:mod:`coverage_ctrl.simulation.run`: the reference loop and the batch engine of
:mod:`coverage_ctrl.simulation.ensemble`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._common.validation import describe_indices, fmt_point
from ..control.dynamics import agent_model
from ..control.problem import Scenario
from .imperfections import Imperfections

__all__ = ["STATUS_CODES", "SimulationResult", "Status", "StatusCode", "check_inputs"]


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
    CONTROLLER_FAILED = "controller_failed"  #: the controller raised ControllerFailure (e.g. its QP failed)

    @property
    def is_successful(self) -> bool:
        """Whether the run went the whole horizon."""
        return self is StatusCode.COMPLETED


#: Every status :func:`~coverage_ctrl.simulate` can end with (the values of :class:`StatusCode`).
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
        The agent model (:data:`~coverage_ctrl.control.dynamics.AGENT_MODELS`).
    t : (T,)
    pose : (T, N, 3)
    z, centroid : (T, N, 2)
    u : (T, N) turn rates (rad/s) for unicycles, (T, N, 2) velocities for integrators and ``(v, omega)``
        for differential drives; the input held from ``t[i]`` to ``t[i + 1]``
    V, H, min_slack, V_dot, V_tol : (T,)
    V_k : (T, N)
    status : Status
        If a virtual centre left the region, the last sample is the state just after
        it did: ``pose``, ``z``, ``t`` and ``min_slack`` (negative) are filled, the
        rest is NaN.
    imperfections : Imperfections
        What was imperfect (:mod:`coverage_ctrl.simulation.imperfections`); ``u`` is then the input
        the robots applied and ``u_command`` what the controller commanded.
    u_command : same shape as ``u``, or None
        The commanded inputs, recorded only when ``imperfections`` is not ideal.
    engine : {"reference", "batch"}
        Which loop produced it: the reference loop below, or the compiled batch engine
        (:mod:`coverage_ctrl.simulation.ensemble`).
    integrator : {"exact", "euler"}
        How the held inputs were integrated (:data:`~coverage_ctrl.control.dynamics.INTEGRATORS`).
    barrier : {"unit", "authors"}
        The BLF wall normalisation of ``V``, ``V_k``, ``V_dot`` (the controller's ``barrier``).
    claims : frozenset of Claim
        The claims the controller declared (:func:`~coverage_ctrl.control.declared.declared_claims`).
    input_limit : ndarray, shape (N,) or (N, 2), or None
        The input bound it declared (:func:`~coverage_ctrl.control.declared.declared_input_limit`), where
        it declared :attr:`Claim.INPUT_BOUND <coverage_ctrl.control.declared.Claim>`.
    separation : float or None
        The distance between robots it declared (:func:`~coverage_ctrl.control.declared.declared_separation`),
        where it declared :attr:`Claim.SEPARATION <coverage_ctrl.control.declared.Claim>`.
    start_outside : str or None
        Why the start lies outside the set the controller's claims are made from (its ``start_outside``);
        ``None``: they cover it. The claims of such a run are reported as not covered, never PASS or FAIL.
    tracking_rate : float or None
        The decay rate of ``|z - C(t)|`` it declared (1/s,
        :func:`~coverage_ctrl.control.declared.declared_tracking_rate`), where it declared
        :attr:`Claim.TRACKING <coverage_ctrl.control.declared.Claim>`.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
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
    engine: str = "reference"
    integrator: str = "exact"
    barrier: str = "unit"
    claims: frozenset = frozenset()
    input_limit: NDArray[np.float64] | None = None
    separation: float | None = None
    start_outside: str | None = None
    tracking_rate: float | None = None

    @property
    def ok(self) -> bool:
        """Whether the run completed."""
        return self.status.ok

    @property
    def n(self) -> int:
        return int(self.z.shape[1])

    def to_frame(self) -> Any:  # -> pandas.DataFrame
        """Tidy table: one row per (sample, agent).

        Columns: ``t, agent, x, y, theta, z_x, z_y, c_x, c_y``, the inputs (the model's ``input_columns``:
        ``u``; ``u_x, u_y`` for integrators; ``v, omega`` for differential drives), ``V_k`` and the
        per-sample ``V, H, min_slack, V_dot, V_tol``.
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
        names = agent_model(self.agent).input_columns
        for c, name in enumerate(names):
            cols[name] = (self.u[:, :, c] if len(names) > 1 else self.u).ravel()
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
        A key of :data:`~coverage_ctrl.control.dynamics.AGENT_MODELS`.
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
