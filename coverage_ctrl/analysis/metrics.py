"""Metrics: pure functions of a :class:`~coverage_ctrl.SimulationResult`.

Sign conventions and tolerances:

* **slack** is ``b - A z`` (length units): positive inside, zero on the boundary,
  negative outside. The *state violation* is ``max(0, -min slack)``, reported in length
  units and relative to the inradius; a sample counts as in violation when its slack is
  ``<= 0`` (the constraint is strict).
* The *input violation* is ``max(0, abs(u) - w_max)`` (rad/s); a sample counts when it
  exceeds ``w_max (1 + 1e-12)``.
* Time in violation sums the sampling periods that start in violation (the input is held
  over the period).

Examples
--------
>>> from coverage_ctrl import BLFController, scenarios, simulate
>>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=20.0)
>>> m = summary(res)
>>> m["max_u_over_w_max"], m["state_violation"], m["input_violation"]
(1.0, 0.0, 0.0)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control.dynamics import agent_model
from ..control.problem import INPUT_RTOL
from ..geometry.moving import density_at
from ..geometry.region import Region, random_points
from ..geometry.tessellation import tessellate
from ..simulation.run import SimulationResult

__all__ = [
    "H_SETTLE_RTOL",
    "INPUT_RTOL",
    "best_known_cost",
    "claim_metrics",
    "closest_approach",
    "control_effort",
    "convergence_time",
    "cvt_quality",
    "h_settle_time",
    "input_violation",
    "max_input_over_bound",
    "max_input_ratio",
    "state_violation",
    "summary",
    "switching_rate",
]



def _valid(res: SimulationResult) -> NDArray[np.bool_]:
    return np.isfinite(res.centroid[:, 0, 0])


def convergence_time(res: SimulationResult, eps: float = 0.01) -> float:
    """Settling time of ``max_k abs(z_k - C_k) <= eps * diameter``: the first sample from which
    it holds until the end (NaN if it never settles). Robust to chattering.

    Parameters
    ----------
    res : SimulationResult
        The run.
    eps : float, optional
        The threshold, relative to the region's diameter.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> res = simulate(scenarios.paper(), LloydIntegrator(2.0), dt=0.05, duration=10.0)
    >>> t = convergence_time(res, eps=0.01)
    >>> 0 < t < 10, bool(np.isnan(convergence_time(res, eps=1e-12)))   # settled; never that close
    (True, True)
    """
    ok = _valid(res)
    err = np.linalg.norm(res.z[ok] - res.centroid[ok], axis=2).max(axis=1) / res.scenario.region.diameter
    below = err <= eps
    if not below[-1]:
        return float("nan")
    last_above = np.flatnonzero(~below)
    i = 0 if last_above.size == 0 else int(last_above[-1]) + 1
    return float(res.t[ok][i])


def max_input_ratio(res: SimulationResult) -> float:
    """``max abs(turn rate) / w_max`` over the run (the turn rate ``omega`` of a differential drive; NaN for
    integrator agents).

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, LloydIntegrator, UnsaturatedUnicycle, scenarios, simulate
    >>> s = scenarios.paper()
    >>> max_input_ratio(simulate(s, BLFController(), dt=0.1, duration=2.0))       # at the bound, never past it
    1.0
    >>> max_input_ratio(simulate(s, UnsaturatedUnicycle(1.0), dt=0.1, duration=2.0)) > 1
    True
    >>> max_input_ratio(simulate(s, LloydIntegrator(1.0), dt=0.1, duration=1.0))
    nan
    """
    model = agent_model(res.agent)
    if not model.turns:
        return float("nan")
    ratio = np.abs(model.turn_rate(res.u)) / res.scenario.w_max[None, :]
    return float(np.nanmax(ratio)) if np.isfinite(ratio).any() else float("nan")  # none: stopped at t = 0


def state_violation(res: SimulationResult) -> tuple[float, float]:
    """``(worst violation in length units, time in violation in s)``; 0 if inside throughout.

    Parameters
    ----------
    res : SimulationResult
        The run (one that left the region ends with the state just outside).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, NaiveClip, scenarios, simulate
    >>> state_violation(simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0))
    (0.0, 0.0)
    >>> left = simulate(scenarios.paper(), NaiveClip(0.01), dt=0.05, duration=20.0)   # the docs' run
    >>> worst, seconds = state_violation(left)
    >>> str(left.status.code), worst > 0, seconds
    ('left_region', True, 0.05)
    """
    s = np.asarray(res.min_slack)
    worst = float(max(0.0, -np.nanmin(s)))
    return worst, float(np.sum(s <= 0) * res.dt * res.record_every)


def input_violation(res: SimulationResult) -> tuple[float, float]:
    """``(worst excess abs(turn rate) - w_max in rad/s, time in violation in s)`` (0, 0 for integrators; for a
    differential drive the worst excess is relative: the larger of ``|v| / v_max`` and ``|omega| / omega_max``,
    minus 1).

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, UnsaturatedUnicycle, scenarios, simulate
    >>> input_violation(simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0))
    (0.0, 0.0)
    >>> worst, seconds = input_violation(simulate(scenarios.paper(), UnsaturatedUnicycle(1.0), dt=0.1,
    ...                                           duration=2.0))
    >>> worst > 0, seconds > 0
    (True, True)
    """
    model = agent_model(res.agent)
    robot = model.robot_limit(res.scenario.v, res.scenario.w_max)
    if robot is None:
        return 0.0, 0.0
    if robot.ndim == 1:  # a turn rate: the excess in rad/s
        excess = np.abs(model.turn_rate(res.u)) - robot[None, :]
        bad = np.abs(model.turn_rate(res.u)) > robot[None, :] * (1 + INPUT_RTOL)
    else:  # several inputs of different units (a differential drive's v and omega): the excess over the limit
        ratio = model.input_ratio(np.asarray(res.u), robot)
        excess, bad = ratio - 1.0, ratio > 1 + INPUT_RTOL
    worst = float(max(0.0, np.nanmax(excess))) if np.isfinite(excess).any() else 0.0
    return worst, float(np.sum(np.any(bad, axis=1)) * res.dt * res.record_every)


def control_effort(res: SimulationResult) -> float:
    """``int sum_k abs(u_k - w0_k) dt`` (rad): turning beyond the orbit. For integrators and differential
    drives, ``int sum_k abs(z_k') dt`` (length: the distance the centres travel).

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    A controller that only orbits (``u = omega0``) spends nothing:

    >>> from coverage_ctrl import BLFController, Controller, scenarios, simulate
    >>> class Orbit(Controller):
    ...     def inputs(self, obs):
    ...         return obs.omega0
    >>> control_effort(simulate(scenarios.paper(), Orbit(), dt=0.1, duration=2.0))
    0.0
    >>> control_effort(simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)) > 0
    True
    """
    step = res.dt * res.record_every
    s = res.scenario
    if res.u.ndim == 2:
        dev = np.abs(res.u - s.omega0[None, :])
    else:  # the speed of the centre (an integrator's speed; a differential drive's look-ahead point's)
        T, N = res.u.shape[:2]
        zdot = agent_model(res.agent).centre_velocity(res.pose.reshape(T * N, 3), np.tile(s.v, T),
                                                      np.tile(s.omega0, T), res.u.reshape(T * N, -1))
        dev = np.linalg.norm(zdot, axis=1).reshape(T, N)
    return float(np.nansum(dev[:-1]) * step)


def switching_rate(res: SimulationResult) -> float:
    """Sign changes of ``u_k - w0_k`` per agent per second (NaN for integrators).

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    Sign switching chatters near the CVT; the sigmoid law with a wide ``eps`` does not:

    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> s, kw = scenarios.paper(), dict(dt=0.05, duration=60.0)
    >>> sign = switching_rate(simulate(s, BLFController(), **kw))
    >>> smooth = switching_rate(simulate(s, BLFController(switching="sigmoid", eps=2.0), **kw))
    >>> sign > smooth
    True
    """
    if res.u.ndim != 2 or len(res.t) < 3:
        return float("nan")
    dev = res.u - res.scenario.omega0[None, :]
    fin = np.all(np.isfinite(dev), axis=1)
    sgn = np.sign(dev[fin])
    changes = np.sum((sgn[1:] * sgn[:-1]) < 0)
    duration = float(res.t[fin][-1] - res.t[fin][0])
    return float(changes / (res.n * duration)) if duration > 0 else float("nan")


def best_known_cost(region: Region, n: int, density: Any = None, *, restarts: int = 20, iterations: int = 200,
                    seed: int = 0) -> float:
    """Lowest coverage cost ``H`` found by discrete Lloyd (``z <- C``) from ``restarts`` random
    starts: the reference for a final-cost ratio.

    Examples
    --------
    Two agents in ``[0, 2] x [0, 1]``: the best CVT splits it into unit squares, each of
    polar moment ``1/6``:

    >>> from coverage_ctrl import Region
    >>> round(best_known_cost(Region.rectangle(0, 0, 2, 1), 2, restarts=3), 9)
    0.333333333
    """
    best = np.inf
    for r in range(restarts):
        z = random_points(region, n, seed=seed * 100_003 + r, margin=1e-3 * region.diameter)
        for _ in range(iterations):
            t = tessellate(z, region, density)
            if np.max(np.linalg.norm(t.centroid - z, axis=1)) < 1e-10 * region.diameter:
                break
            z = np.array(t.centroid)
        best = min(best, float(tessellate(z, region, density).cost.sum()))
    return best


#: The keys of :func:`cvt_quality`, NaN-filled when a run has no valid state to classify.
_CVT_NONE = {"cvt_class": "no valid state", "residual_over_cell": float("nan"), "cvt_H": float("nan"),
             "cvt_negative_modes": -1, "cvt_min_eig": float("nan")}


def cvt_quality(res: SimulationResult, *, near: float = 0.1) -> dict[str, Any]:
    """Which CVT a run ended at (:func:`~coverage_ctrl.analysis.cvt.classify_state` on its last valid state;
    for a density that moves, a CVT of its snapshot at that state's time).

    Returns ``cvt_class`` (one of :data:`~coverage_ctrl.analysis.cvt.CVT_CLASSES`, or ``"no valid state"``
    with NaN values when the run recorded none), ``residual_over_cell``
    (final ``max_k abs(z_k - C_k) / sqrt(area / N)``), ``cvt_H`` (H at the refined CVT, NaN if
    none), ``cvt_negative_modes`` and ``cvt_min_eig`` (smallest eigenvalue of Hess H there over
    ``2 mean M``; NaN if none) and ``cvt_message`` (why, in words).

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> q = cvt_quality(simulate(scenarios.paper(), LloydIntegrator(2.0), dt=0.05, duration=20.0))
    >>> q["cvt_class"], q["residual_over_cell"] < 1e-3
    ('local-minimum CVT', True)
    """
    from .cvt import classify_state

    ok = _valid(res)
    if not ok.any():
        return {**_CVT_NONE, "cvt_message": f"the run recorded no valid state ({res.status})"}
    z = np.asarray(res.z[ok][-1])
    s = res.scenario
    density = density_at(s.density, float(res.t[ok][-1]))  # a moving density: its snapshot at the last state's time
    rep = classify_state(z, s.region, density, near=near)
    return {"cvt_class": rep.kind, "residual_over_cell": rep.residual, "cvt_H": rep.H,
            "cvt_negative_modes": rep.negative_modes if rep.eigenvalues.size else -1,
            "cvt_min_eig": float(rep.eigenvalues[0]) if rep.eigenvalues.size else float("nan"),
            "cvt_message": rep.message}


def _nan_summary(res: SimulationResult, best_cost: float | None) -> dict[str, Any]:
    """:func:`summary` of a run that recorded no valid sample (stopped at ``t = 0``): NaN metrics."""
    nan = float("nan")
    keys = ("convergence_time", "final_H", "final_H_ratio", "final_err_over_diameter", "max_u_over_w_max",
            "min_slack", "min_slack_over_inradius", "state_violation", "state_violation_time", "input_violation",
            "input_violation_time", "control_effort", "switching_rate", "V_rise_fraction", "duration")
    return {"status": res.status.code.value, **dict.fromkeys(keys, nan), **_CVT_NONE,
            "duration": float(res.t[-1]) if len(res.t) else 0.0,  # a record's duration is finite (found: NaN
            "cvt_message": f"the run recorded no valid state ({res.status})"}   # made the store refuse it)


def summary(res: SimulationResult, *, eps: float = 0.01, best_cost: float | None = None) -> dict[str, Any]:
    """Every metric of one run as a flat dict (what the quality suite and sweeps record), with
    :func:`cvt_quality`'s classification of the final state.

    A run that recorded no valid sample (e.g. a density that is invalid at ``t = 0``: status
    ``tessellation_failed`` before the first sample) has its status and NaN metrics
    (``cvt_class`` ``"no valid state"``, the status in ``cvt_message``).

    Parameters
    ----------
    res : SimulationResult
        The run.
    eps : float, optional
        Convergence threshold, relative to the region's diameter.
    best_cost : float or None, optional
        The best-known ``H``, for ``final_H_ratio`` (NaN without it).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, FunctionDensity, Region, Scenario, simulate
    >>> s = Scenario(Region.rectangle(0, 0, 10, 10), [[5, 3, 0], [2, 6, 1.0]], v=1.0, omega0=0.5,
    ...              w_max=1.0, density=FunctionDensity(lambda q: q[:, 0] - 5.0))   # negative for x < 5
    >>> m = summary(simulate(s, BLFController(), dt=0.1, duration=1.0))
    >>> m["status"], m["final_H"], m["cvt_class"]
    ('tessellation_failed', nan, 'no valid state')
    """
    ok = _valid(res)
    if not ok.any():
        return _nan_summary(res, best_cost)
    sv, st = state_violation(res)
    iv, it = input_violation(res)
    final_H = float(res.H[ok][-1])
    return {
        "status": res.status.code.value,
        "convergence_time": convergence_time(res, eps),
        "final_H": final_H,
        "final_H_ratio": final_H / best_cost if best_cost else float("nan"),
        "final_err_over_diameter": float(
            np.max(np.linalg.norm(res.z[ok][-1] - res.centroid[ok][-1], axis=1)) / res.scenario.region.diameter),
        "max_u_over_w_max": max_input_ratio(res),
        "min_slack": float(np.nanmin(res.min_slack)),
        "min_slack_over_inradius": float(np.nanmin(res.min_slack)) / res.scenario.region.inradius,
        "state_violation": sv,
        "state_violation_time": st,
        "input_violation": iv,
        "input_violation_time": it,
        "control_effort": control_effort(res),
        "switching_rate": switching_rate(res),
        "V_rise_fraction": float(np.mean(np.diff(res.V[ok]) > 0)) if ok.sum() > 1 else float("nan"),
        "duration": float(res.t[-1]),
        **cvt_quality(res),
    }


#: :func:`h_settle_time`: within this fraction of the final ``H``.
H_SETTLE_RTOL = 0.01


def h_settle_time(res: SimulationResult, rtol: float = H_SETTLE_RTOL) -> float:
    """The time from which ``H`` stays within ``rtol`` of its final value to the end (s; NaN without a valid
    sample, and NaN for a run whose ``H`` never left ``rtol`` of its final value: one that does not move has
    nothing to settle, and 0 would rank it fastest). A plateau is not a minimum: this says when the run stopped
    improving, not that it is optimal.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> res = simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=20.0)
    >>> 0 < h_settle_time(res) < 20
    True
    """
    ok = _valid(res)
    if not ok.any():
        return float("nan")
    t, H = res.t[ok], res.H[ok]
    off = np.abs(H - H[-1]) > rtol * abs(H[-1])
    last = np.flatnonzero(off)
    return float("nan") if not last.size else float(t[min(last[-1] + 1, len(t) - 1)])


def max_input_over_bound(res: SimulationResult) -> float:
    """``max |u_k| / bound_k`` over the run against the bound its controller declared (``res.input_limit``;
    the speed for integrators, the larger of ``|v| / v_max`` and ``|omega| / omega_max`` for differential
    drives); NaN if it declared none.

    Examples
    --------
    >>> from coverage_ctrl import CappedLloyd, UnsaturatedUnicycle, scenarios, simulate
    >>> round(max_input_over_bound(simulate(scenarios.paper(), CappedLloyd(5.0), dt=0.1, duration=1.0)), 9)
    1.0
    >>> max_input_over_bound(simulate(scenarios.paper(), UnsaturatedUnicycle(1.0), dt=0.1, duration=1.0))
    nan
    """
    if res.input_limit is None:
        return float("nan")
    ratio = agent_model(res.agent).input_ratio(np.asarray(res.u), np.asarray(res.input_limit))
    return float(np.nanmax(ratio)) if np.isfinite(ratio).any() else float("nan")


def claim_metrics(res: SimulationResult) -> dict[str, Any]:
    """What the leaderboard reads of one run besides :func:`summary`: :func:`h_settle_time`,
    :func:`max_input_over_bound`, :func:`closest_approach` (and over the scenario's ``safety_radius``; NaN where
    it is 0) and, per claim of the vocabulary, ``claim_<name>``: its
    :class:`~coverage_ctrl.analysis.claims.ClaimOutcome` (declared or not,
    :func:`~coverage_ctrl.analysis.claims.claim_checks`).

    Examples
    --------
    >>> from coverage_ctrl import UnsaturatedUnicycle, scenarios, simulate
    >>> m = claim_metrics(simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0))
    >>> m["claim_input_bound"], m["claim_h_descent"], m["claim_distributed"]
    ('not claimed (broken)', 'PASS', 'not measured')
    """
    from .claims import claim_outcomes

    close = closest_approach(res)
    r = float(res.scenario.safety_radius)  # what the robots need, whatever a controller declares
    return {"h_settle_time": h_settle_time(res), "max_u_over_bound": max_input_over_bound(res),
            "closest_robots": close, "closest_over_r": close / r if r > 0 else float("nan"),
            **claim_outcomes(res)}


def closest_approach(res: SimulationResult) -> float:
    """The smallest distance between two robots (their positions, ``pose[:, :2]``) over the run (length); NaN for
    one robot or no finite pose.

    Examples
    --------
    >>> from coverage_ctrl import RobotariumLloyd, scenarios, simulate
    >>> round(closest_approach(simulate(scenarios.robotarium(6, seed=0), RobotariumLloyd(), duration=2.0)), 4)
    0.4108
    """
    from .claims import closest_robots

    if res.n < 2 or not len(res.t):
        return float("nan")
    d = closest_robots(res.pose[:, :, :2]).distance
    return float(np.nanmin(d)) if np.isfinite(d).any() else float("nan")
