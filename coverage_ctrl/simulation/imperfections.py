"""What separates a simulation from a robot: noise, delay, lost messages, failures, weaker motors.

One frozen :class:`Imperfections` object configures them all; :func:`~coverage_ctrl.simulate`
applies it in one place (:class:`Channel`) and records it in the result. The default,
``Imperfections()``, changes nothing: the run is bit for bit the ideal one.

Per step, in this order:

1. **Sensor noise.** The controller sees ``z + N(0, noise_z^2)`` per coordinate and headings
   ``theta + N(0, noise_theta^2)``, not the true state; the pose it sees is the one whose
   virtual centre and heading are those measurements. A measured centre that falls on or
   outside the boundary is moved towards ``region.center`` until its slack is
   ``1e-3 * inradius`` (a state estimator knows the robot is inside). Costs, the BLF and
   every recorded quantity are of the true state.
2. **Message loss.** Agent ``k``'s ``g_k = sum_i dV_i/dz_k`` is assembled from messages
   ``dV_i/dz_k`` sent by its neighbours ``i`` (:mod:`coverage_ctrl.control.distributed`); each is
   lost with probability ``message_loss``, independently per message and step, and agent
   ``k`` then uses the last value it received from ``i`` (zero if none). Only controllers
   that use ``Observation.g`` (the BLF law) are affected.
3. **Actuation delay.** The input applied at step ``i`` is the one commanded at step
   ``i - delay``; before the first command arrives, each robot holds the input that keeps its
   centre still (the model's ``hold_input``: ``u = omega0`` for unicycles, zero velocity for
   integrators, ``(v, omega) = (0, 0)`` for differential drives, which stop).
4. **Agent failure.** From ``failure_time`` on, the agents in ``failed_agents`` ignore their
   commands: ``failure_mode="orbit"`` holds the input that keeps the centre still (``u = omega0``;
   an integrator or a differential drive stops), ``"freeze"`` holds their last applied input (that
   one if they fail before the first step).
5. **Turn-rate bound.** The robot turns at most ``turn_rate_scale * w_max``: the applied
   input is clipped to that, while the controller still assumes ``w_max``.

All randomness comes from ``numpy.random.default_rng`` streams spawned from ``seed`` (one for
noise, one for message loss), so a run is deterministic for a given seed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .._common.validation import check_positive, is_integer, is_real
from ..control.distributed import lossy_gradient
from ..control.dynamics import AgentModel, agent_model
from ..control.problem import INPUT_RTOL, Observation
from ..geometry.jacobian import BlockJacobian
from ..geometry.region import Region

__all__ = ["CLAIMS", "FAILURE_MODES", "KINDS", "MAX_NOISE", "Channel", "Imperfections", "claim_slacks",
           "imperfection_for", "imperfection_levels", "violated"]

#: What a failed agent does.
FAILURE_MODES = ("orbit", "freeze")
#: The largest noise standard deviation accepted (length or rad): its draws, added to a state, stay finite.
MAX_NOISE = 1e300
#: The longest actuation delay accepted (steps); the queue holds one input per step of delay.
MAX_DELAY = 1_000_000

#: The imperfection kinds of a sweep and what their dimensionless ``level`` means (0 is ideal,
#: larger is worse): see :func:`imperfection_for`.
KINDS = {
    "none": "the ideal run (level 0)",
    "noise_z": "noise_z = level x region diameter (std of each measured centre coordinate)",
    "noise_theta": "noise_theta = level (rad, std of each measured heading)",
    "delay": "delay = level steps (an integer)",
    "message_loss": "message_loss = level (probability per message and step)",
    "failure_orbit": "ceil(level N) seeded agents hold u = omega0 from a quarter of the horizon on",
    "failure_freeze": "ceil(level N) seeded agents freeze their input from a quarter of the horizon on",
    "turn_rate": "turn_rate_scale = 1 - level (the robot's bound is that fraction of w_max)",
}


@dataclass(frozen=True)
class Imperfections:
    """The imperfections of a run; the default is the ideal run.

    Parameters
    ----------
    noise_z : float
        Standard deviation of the Gaussian noise on each coordinate of the measured virtual
        centres (length units), ``>= 0``.
    noise_theta : float
        Standard deviation of the noise on the measured headings (rad), ``>= 0``.
    delay : int
        Actuation delay in sampling steps, ``>= 0``.
    message_loss : float
        Probability that each neighbour message is lost, in ``[0, 1)``.
    failed_agents : tuple of int
        Agents that fail at ``failure_time``.
    failure_time : float
        When they fail (s), ``>= 0``.
    failure_mode : {"orbit", "freeze"}
        ``"orbit"``: hold ``u = omega0``; ``"freeze"``: hold the last applied input.
    turn_rate_scale : float
        The robot's real turn-rate bound as a fraction of the ``w_max`` the controller
        assumes, in ``(0, 1]``.
    seed : int
        Seed of the noise and loss streams.

    Examples
    --------
    >>> Imperfections().ideal
    True
    >>> Imperfections(noise_z=0.5, delay=2).ideal
    False
    >>> Imperfections(message_loss=1.0)
    Traceback (most recent call last):
    ...
    ValueError: message_loss must be a number in [0, 1); got 1.0
    """

    noise_z: float = 0.0
    noise_theta: float = 0.0
    delay: int = 0
    message_loss: float = 0.0
    failed_agents: tuple[int, ...] = field(default=())
    failure_time: float = 0.0
    failure_mode: Literal["orbit", "freeze"] = "orbit"
    turn_rate_scale: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("noise_z", "noise_theta", "failure_time"):
            check_positive(name, getattr(self, name), zero=True)
        for name in ("noise_z", "noise_theta"):  # found by an attack: 1e308 overflowed the measurements mid-run
            if getattr(self, name) > MAX_NOISE:
                raise ValueError(f"{name} must be at most {MAX_NOISE:g} (a standard deviation whose draws stay "
                                 f"finite); got {getattr(self, name)!r}")
        if not (is_integer(self.delay) and 0 <= self.delay <= MAX_DELAY):
            raise ValueError(f"delay must be an integer in [0, {MAX_DELAY}] (steps); got {self.delay!r}")
        if not (is_real(self.message_loss) and 0 <= self.message_loss < 1):
            raise ValueError(f"message_loss must be a number in [0, 1); got {self.message_loss!r}")
        if not (is_real(self.turn_rate_scale) and 0 < self.turn_rate_scale <= 1):
            raise ValueError(f"turn_rate_scale must be a number in (0, 1]; got {self.turn_rate_scale!r}")
        if self.failure_mode not in FAILURE_MODES:
            raise ValueError(f"failure_mode must be one of {FAILURE_MODES}; got {self.failure_mode!r}")
        agents = self.failed_agents
        if (isinstance(agents, str | bytes) or not isinstance(agents, Iterable)
                or not all(is_integer(k) for k in agents)):
            raise ValueError(f"failed_agents must be a sequence of integer agent indices; got {agents!r}")
        agents = tuple(int(k) for k in agents)
        if any(k < 0 for k in agents) or len(set(agents)) != len(agents):
            raise ValueError(f"failed_agents must be distinct agent indices >= 0; got {self.failed_agents!r}")
        object.__setattr__(self, "failed_agents", agents)
        if not (is_integer(self.seed) and self.seed >= 0):
            raise ValueError(f"seed must be an integer >= 0; got {self.seed!r}")

    @property
    def ideal(self) -> bool:
        """Whether nothing is imperfect (the run is then the ideal one, bit for bit)."""
        return (self.noise_z == 0 and self.noise_theta == 0 and self.delay == 0 and self.message_loss == 0
                and not self.failed_agents and self.turn_rate_scale == 1)

    def check(self, n: int) -> None:
        """Raise :class:`ValueError` if a failed agent index is not below ``n``."""
        bad = [k for k in self.failed_agents if k >= n]
        if bad:
            raise ValueError(f"failed_agents must be < {n} (the number of agents); got {bad}")


def _inside(z: NDArray[np.float64], region: Region) -> NDArray[np.float64]:
    """Move points with slack below ``1e-3 inradius`` towards the centre until it is that."""
    margin = 1e-3 * region.inradius
    s = region.slack(z)
    low = s.min(axis=1) < margin
    if not low.any():
        return z
    c = region.center
    d = z[low] - c  # p(l) = c + l d; slack_j(l) = (b_j - a_j.c) - l a_j.d
    rate = d @ region.A.T
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(rate > 0, (region.b - region.A @ c - margin)[None, :] / rate, np.inf).min(axis=1)
    out = z.copy()
    out[low] = c + np.minimum(lam, 1.0)[:, None] * d
    return out


class Channel:
    """The run's imperfections applied step by step (state: delay line, inboxes, RNG streams).

    Parameters
    ----------
    imp : Imperfections
    n : int
        Agents.
    hold : ndarray, shape (N,) or (N, 2)
        The input a robot holds before its first command and when it fails in orbit
        mode (``omega0``, or zero velocity for integrators).
    w_max : ndarray, shape (N,)
        The bound the controller assumes.
    model : AgentModel
        The agents' model (:data:`~coverage_ctrl.control.dynamics.AGENT_MODELS`): noise on the
        heading and the weaker turn-rate bound apply only to agents that turn.

    Examples
    --------
    A one-step delay holds ``omega0`` first; a halved turn-rate bound clips the command:

    >>> from coverage_ctrl.control.dynamics import agent_model
    >>> hold, w_max, uni = np.array([0.5, 0.5]), np.array([1.0, 1.0]), agent_model("unicycle")
    >>> ch = Channel(Imperfections(delay=1), 2, hold, w_max, uni)
    >>> ch.apply(np.array([0.9, -0.9]), 0.0).tolist(), ch.apply(np.array([0.1, 0.2]), 0.1).tolist()
    ([0.5, 0.5], [0.9, -0.9])
    >>> Channel(Imperfections(turn_rate_scale=0.5), 2, hold, w_max, uni).apply(np.array([0.9, -0.9]), 0.0).tolist()
    [0.5, -0.5]
    """

    def __init__(self, imp: Imperfections, n: int, hold: NDArray[np.float64], w_max: NDArray[np.float64],
                 model: AgentModel) -> None:
        imp.check(n)
        self.imp, self.n, self.hold, self.model = imp, n, hold, model
        self.limit = imp.turn_rate_scale * w_max
        noise_ss, loss_ss = np.random.SeedSequence(imp.seed).spawn(2)
        self.noise_rng, self.loss_rng = np.random.default_rng(noise_ss), np.random.default_rng(loss_ss)
        self.queue: list[NDArray[np.float64]] = [hold] * imp.delay
        self.last = hold
        self.inbox = np.zeros((n, n, 2))  # inbox[i, k]: the last dV_i/dz_k agent k received from i
        self.failed = np.zeros(n, dtype=bool)
        self.failed[list(imp.failed_agents)] = True

    def observe(self, obs: Observation, tessellate_fn) -> Observation:
        """What the controller sees instead of the true ``obs`` (the same object when nothing changes)."""
        imp = self.imp
        seen = obs
        noise_theta = imp.noise_theta if self.model.turns else 0.0  # an agent without a heading has none to measure
        if imp.noise_z > 0 or noise_theta > 0:
            z = obs.z + self.noise_rng.normal(0.0, imp.noise_z, obs.z.shape) if imp.noise_z > 0 else obs.z
            z = _inside(z, obs.region)
            theta = obs.pose[:, 2] + (self.noise_rng.normal(0.0, noise_theta, self.n) if noise_theta > 0 else 0.0)
            pose = self.model.pose_from_centres(z, theta, obs.v, obs.omega0)
            seen = replace(obs, pose=pose, z=z, tess=tessellate_fn(z))
        if imp.message_loss > 0:
            if seen is obs:
                seen = replace(obs)  # a fresh copy, so that the true obs keeps its own gradient
            grad: BlockJacobian = seen.blf_gradient
            lost = self.loss_rng.random(len(grad.rows)) < imp.message_loss
            seen.__dict__["g"] = lossy_gradient(grad, lost, self.inbox)  # what Observation.g caches
        return seen

    def apply(self, u: NDArray[np.float64], t: float) -> NDArray[np.float64]:
        """The input the robots actually hold over the next step, given the command ``u`` at time ``t``."""
        imp = self.imp
        u = np.array(u, dtype=float, copy=True)  # a controller may reuse its output array: queue a copy
        if imp.delay:
            self.queue.append(u)
            u = self.queue.pop(0)
        # a step's time is a product k * dt: 3 * 0.3 = 0.8999999999999999 must count as 0.9
        if self.failed.any() and t >= imp.failure_time * (1 - 1e-9):
            u = np.array(u, copy=True)
            u[self.failed] = (self.hold if imp.failure_mode == "orbit" else self.last)[self.failed]
        if imp.turn_rate_scale < 1:
            u = self.model.limit_turn_rate(u, self.limit)
        self.last = u
        return u


#: The claims a robustness sweep checks, each as a signed slack (``< 0``, or ``<= 0`` for the strict
#: state constraint, is a violation): see :func:`claim_slacks`.
CLAIMS = {
    "state": "min over the run of min_k slack(z_k) / inradius (the true centres; <= 0 is a violation)",
    "input": "1 - max abs(u) / w_max: the turn rates the robots applied against the bound the law claims",
    "descent": "min over t of (V_tol(t) - V_tol(s) - (V(t) - V(s))) / V(0) (/ D if V(0) = 0), s the time of V's "
               "running minimum up to t: V may rise above its lowest value so far only by the allowance accrued since",
}


def violated(claim: str, slack: float | NDArray[np.float64]) -> bool | NDArray[np.bool_]:
    """Whether a slack of :func:`claim_slacks` is a violation: ``<= 0`` for the (strict) state constraint,
    ``< -1e-12`` for the input bound (:data:`~coverage_ctrl.analysis.metrics.INPUT_RTOL`), ``< -1e-9`` for descent
    (the verifier's rounding allowance of ``1e-9 V(0)``: centres that stand still move by rounding).
    NaN (the claim does not apply) is not a violation.

    >>> violated("state", 0.0), violated("input", 0.0), violated("descent", -1e-3), violated("descent", -1e-15)
    (True, False, True, False)
    """
    if claim not in CLAIMS:
        raise ValueError(f"claim must be one of {sorted(CLAIMS)}; got {claim!r}")
    s = np.asarray(slack, dtype=float)
    out = s <= 0 if claim == "state" else (s < -INPUT_RTOL if claim == "input" else s < -1e-9)
    return bool(out) if out.ndim == 0 else out


def claim_slacks(res) -> dict[str, float]:
    """Signed slacks of the :data:`CLAIMS` of one :class:`~coverage_ctrl.SimulationResult`.

    Every step must be recorded (``record_every=1``, which the sweep uses), or a :class:`ValueError`
    is raised. A run that stopped early (a centre left the region) has a negative state slack; the
    other slacks cover the samples up to then. The input claim uses the applied inputs ``u``
    (what the robots held: delayed, dropped, failed or clipped by a weaker robot), not the
    commanded ones, which a saturated law never breaks; integrators have no input claim (NaN).
    The descent claim sees a late rise: it compares V with its running minimum, not with
    ``V(0)``, allowing only the sampling allowance ``V_tol`` accrued since that minimum.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=10.0)
    >>> slacks = claim_slacks(res)
    >>> {k: violated(k, v) for k, v in slacks.items()}
    {'state': False, 'input': False, 'descent': False}
    >>> float(slacks["input"])   # the BLF law uses the whole bound
    0.0
    """
    if res.record_every != 1:
        raise ValueError(f"claim_slacks needs every step recorded (record_every=1); this run has record_every="
                         f"{res.record_every}, and a claim broken between samples would read as holding")
    sc = res.scenario
    if not len(res.t):  # the run never started (e.g. its initial tessellation failed)
        return {"state": float("-inf"), "input": float("nan"), "descent": float("nan")}
    state = float(np.nanmin(res.min_slack)) / sc.region.inradius
    model = agent_model(res.agent)
    robot = model.robot_limit(sc.v, sc.w_max)  # a differential drive's (v_max, omega_max): both count
    ratio = None if robot is None else model.input_ratio(np.asarray(res.u), robot)
    inp = float(1.0 - np.nanmax(ratio)) if ratio is not None and np.isfinite(ratio).any() else float("nan")
    ok = np.isfinite(res.V)
    V, tol = res.V[ok], res.V_tol[ok]
    if len(V) > 1:
        low = np.minimum.accumulate(V)
        at = np.maximum.accumulate(np.where(V == low, np.arange(len(V)), 0))  # the sample of the running minimum
        scale = V[0] if V[0] > 0 else sc.region.diameter  # V has units of length: D when it starts at 0
        descent = float(np.min((tol - tol[at]) - (V - low)) / scale)
    else:
        descent = float("nan")
    return {"state": state, "input": inp, "descent": descent}


def imperfection_levels(table: object, where: str = "spec") -> list[tuple[str, float]]:
    """The ``[grid.imperfections]`` table of a sweep spec as ``(kind, level)`` pairs.

    One ideal run ``("none", 0.0)`` first, then every non-zero level of every kind, in the
    table's order (a level 0 would repeat the ideal run).

    Examples
    --------
    >>> imperfection_levels({"delay": [0, 1, 4], "message_loss": [0.1]})
    [('none', 0.0), ('delay', 1.0), ('delay', 4.0), ('message_loss', 0.1)]
    """
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [grid.imperfections] must be a table of kind = [levels]; got {table!r}")
    out: list[tuple[str, float]] = [("none", 0.0)]
    for kind, levels in table.items():
        if kind not in KINDS or kind == "none":
            raise ValueError(f"{where}: imperfection {kind!r} is not one of {sorted(set(KINDS) - {'none'})}")
        levels = levels if isinstance(levels, list) else [levels]
        seen = [float(lv) for lv in levels if isinstance(lv, int | float) and not isinstance(lv, bool)]
        if len(set(seen)) != len(seen):  # two runs with one id (found: noise_z = [0.01, 0.01], delay = [2, 2.0])
            raise ValueError(f"{where}: imperfection {kind} repeats a level; got {levels}")
        for lv in levels:
            ok = isinstance(lv, int | float) and not isinstance(lv, bool) and np.isfinite(lv) and lv >= 0
            if kind in ("message_loss", "turn_rate"):
                ok, rng = ok and lv < 1, "numbers in [0, 1)"
            elif kind.startswith("failure"):
                ok, rng = ok and lv <= 1, "numbers in [0, 1] (a fraction of the agents)"
            elif kind == "delay":
                ok, rng = ok and lv == int(lv) and lv <= MAX_DELAY, f"whole numbers of steps in [0, {MAX_DELAY}]"
            elif kind == "noise_z":
                ok, rng = ok and lv <= 1, "numbers in [0, 1] (region diameters)"
            else:
                rng = "finite numbers >= 0"
            if not ok:
                raise ValueError(f"{where}: imperfection {kind} levels must be {rng}; got {lv!r}")
            if lv > 0:
                out.append((kind, float(lv)))
    return out


def imperfection_for(kind: str, level: float, scenario, seed: int, duration: float) -> Imperfections:
    """The :class:`Imperfections` of a sweep run (see :data:`KINDS` for what ``level`` means).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> imp = imperfection_for("failure_freeze", 0.5, scenarios.paper(), 0, 400.0)
    >>> len(imp.failed_agents), imp.failure_time, imp.failure_mode   # ceil(0.5 * 3) agents
    (2, 100.0, 'freeze')
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {sorted(KINDS)}; got {kind!r}")
    if kind == "none" or level == 0:
        return Imperfections(seed=seed)
    if kind == "noise_z":
        return Imperfections(noise_z=level * scenario.region.diameter, seed=seed)
    if kind == "noise_theta":
        return Imperfections(noise_theta=level, seed=seed)
    if kind == "delay":
        return Imperfections(delay=int(level), seed=seed)
    if kind == "message_loss":
        return Imperfections(message_loss=level, seed=seed)
    if kind == "turn_rate":
        return Imperfections(turn_rate_scale=1.0 - level, seed=seed)
    k = min(scenario.n, int(np.ceil(level * scenario.n)))
    agents = tuple(int(i) for i in np.random.default_rng(seed).permutation(scenario.n)[:k])
    return Imperfections(failed_agents=agents, failure_time=0.25 * duration, failure_mode=kind.split("_")[1],
                         seed=seed)
