"""The claims, one home each: pure checks over a :class:`~coverage_ctrl.SimulationResult`.

Every claim the verifier makes about a controller (the paper's and the baselines') is one
function here, with its tolerances as named constants. The Hypothesis properties, the
scenario suite and the unit tests all call these, so they cannot disagree. Each check
looks at **every recorded sample** of the run, never only at the start, and returns a
:class:`ClaimResult` naming the first sample that breaks it.

Tolerances (why each is what it is):

* :data:`INPUT_RTOL` ``= 1e-12``: ``|u_k| <= w_max_k (1 + INPUT_RTOL)`` (rounding of
  ``w0 + gamma sign(w0)`` at ``gamma = w_max - |w0|``); the same constant as
  :data:`coverage_ctrl.analysis.metrics.INPUT_RTOL`.
* :data:`V_RTOL` ``= 1e-9``, :data:`ROUND_RTOL` ``= 1e-12`` and :data:`Z_ROUND`:
  ``V(t) <= V(0) + V_tol(t) + V_RTOL V(0) + ROUND_RTOL D + Z_ROUND max V (max |z| + D) / min slack``,
  where ``V_tol`` is the derived sampling allowance recorded
  by :func:`~coverage_ctrl.simulate` (see :mod:`coverage_ctrl.simulation.run`) and ``D`` the
  region's diameter (``V`` has units of length, so ``D`` is its scale when ``V(0)`` is 0).
  ``V`` is a sum over agents recomputed from scratch at every sample, so its rounding does
  not accumulate; the last term is the rounding of the recomputed centres amplified by the
  conditioning of ``V`` next to an edge (``V_k ~ 1 / slack``). Found by Hypothesis: a
  controller that never moves (``u = w0``), one agent at slack ``1e-7`` of a vertex, saw
  ``V`` rise by ``1.25e-9 V(0)`` in one step from rounding alone.
* :data:`V_DOT_RTOL` ``= 1e-12``: ``V_dot <= V_DOT_RTOL max(V(0), D) / dt`` at every
  sample (``V_dot = sum_k <g_k, z_k'>`` is exactly ``<= 0`` for eq. (11) in exact
  arithmetic; the right-hand side is the rounding of one step's change of ``V``).
* :data:`H_RTOL` ``= 1e-9``: Lloyd's ``H`` never rises by more than ``H_RTOL H(0)`` in a step.
* :data:`DIST_RTOL` ``= 1e-12``: ``|u_k' - u_k| <= DIST_RTOL (1 + |u_k|)`` when only agents
  beyond k's two-hop neighbourhood move.
* Liveness: :data:`LIVENESS_FACTOR`, :data:`LIVENESS_TAIL` (overall), :data:`LIVENESS_WINDOW`,
  :data:`LIVENESS_STRIDE`, :data:`LIVENESS_PROGRESS` (every window), :data:`LIVENESS_FLOOR` (near a CVT;
  see :func:`liveness`).

Examples
--------
>>> from coverage_ctrl import BLFController, scenarios, simulate
>>> res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=10.0)
>>> [c.ok for c in (input_bound(res), state_constraint(res), blf_descent(res))]
[True, True, True]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._common.validation import check_positive
from ..control.blf import coverage_cost_gradient
from ..control.declared import STATIC_DENSITY_CLAIMS, Claim
from ..control.dynamics import agent_model
from ..control.problem import INPUT_RTOL
from ..geometry.moving import is_moving
from ..geometry.tessellation import tessellate
from ..simulation.run import SimulationResult, StatusCode

__all__ = [
    "DIST_RTOL",
    "H_RTOL",
    "INPUT_RTOL",
    "LIVENESS_FACTOR",
    "LIVENESS_FLOOR",
    "LIVENESS_PROGRESS",
    "LIVENESS_STRIDE",
    "LIVENESS_TAIL",
    "LIVENESS_WINDOW",
    "ROUND_RTOL",
    "SEPARATION_RTOL",
    "STILL_RTOL",
    "TRACKING_JUDGED",
    "TRACKING_JUMP",
    "TRACKING_RTOL",
    "UNDECLARED_SAMPLES",
    "V_DOT_RTOL",
    "V_RTOL",
    "Z_ROUND",
    "ClaimOutcome",
    "ClaimResult",
    "ClosestRobots",
    "TrackingFit",
    "blf_descent",
    "centroid_error",
    "claim_checks",
    "claim_outcomes",
    "closest_robots",
    "distributedness",
    "input_bound",
    "liveness",
    "liveness_windows",
    "lloyd_descent",
    "near_cvt",
    "predecessor_descent",
    "separation",
    "state_constraint",
    "tracking",
    "tracking_error",
    "tracking_fit",
]

V_RTOL = 1e-9
ROUND_RTOL = 1e-12
#: Relative rounding of a virtual centre recomputed from the pose at every step (64 ulp):
#: near an edge V ~ 1 / slack, so this moves V by about ``Z_ROUND (|z| + D) / slack`` of itself.
Z_ROUND = 64 * float(np.finfo(float).eps)
V_DOT_RTOL = 1e-12
H_RTOL = 1e-9
DIST_RTOL = 1e-12
#: Liveness, overall: V must fall to ``LIVENESS_FACTOR`` of its start ...
LIVENESS_FACTOR = 0.75
#: ... somewhere in the last ``LIVENESS_TAIL`` of the run (robust to chattering).
LIVENESS_TAIL = 0.1
#: Liveness in every window: windows of ``LIVENESS_WINDOW`` of the scenario's horizon (``scenario.duration``) ...
LIVENESS_WINDOW = 0.1
#: ... starting every ``LIVENESS_STRIDE`` of a window (so that every stall longer than ``1 + LIVENESS_STRIDE``
#: windows contains a whole window) ...
LIVENESS_STRIDE = 0.1
#: ... in each of which the running minimum of V falls by at least this fraction of itself ...
LIVENESS_PROGRESS = 1e-4
#: ... until the run is near a CVT: every centre within this fraction of a mean cell radius of its centroid.
LIVENESS_FLOOR = 0.1


@dataclass(frozen=True)
class ClaimResult:
    """One claim checked on one run (or one state).

    Attributes
    ----------
    claim : str
        The claim's name (the function's).
    ok : bool
    value : float
        The measured quantity, larger is worse (its meaning is in each function's docstring).
    detail : str
        A sentence for people: what was measured, where it is worst.
    sample : int or None
        The first recorded sample that breaks the claim (``None`` if it holds).
    targets : dict of str to float
        Values for :func:`hypothesis.target` (larger is more interesting).

    Examples
    --------
    >>> r = distributedness([0.1, 0.2], [0.1, 0.25], 0, [1])
    >>> isinstance(r, ClaimResult), r.claim, r.ok, r.value, r.sample
    (True, 'distributedness', True, 0.0, None)
    """

    claim: str
    ok: bool
    value: float
    detail: str
    sample: int | None = None
    targets: dict[str, float] = field(default_factory=dict)


def _first(bad: NDArray[np.bool_]) -> int | None:
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else None


def input_bound(res: SimulationResult) -> ClaimResult:
    """``|u_k| <=`` the declared bound at every recorded sample, for every agent.

    The bound is the run's ``input_limit`` (what its controller declared,
    :func:`~coverage_ctrl.control.declared.declared_input_limit`), or ``w_max`` for a unicycle run whose
    controller declared none (the paper's eq. 16, measured as "not claimed"); for a unicycle it is never
    above ``w_max`` (a declared bound above the robot's turn-rate limit is checked at ``w_max``, and the
    detail says so: the authors' code declares ``|w0| (1 + gamma_rel)``, which exceeds ``w_max`` on some
    scenarios because it never applies its saturation). ``|u_k|`` is the turn rate of a unicycle and the
    speed of an integrator; a differential-drive robot's ``(v, omega)`` is checked against ``(v_max,
    omega_max)`` (default the scenario's ``v`` and ``w_max``, never above them), the larger ratio
    counting; a run that ended ``invalid_input`` breaks the claim. ``value`` is
    ``max |u_k| / bound_k`` over the run. An
    integrator run without a declared bound has nothing to measure: a :class:`ValueError`.

    Examples
    --------
    The unbounded predecessor asks for more than ``w_max`` from the first sample:

    >>> from coverage_ctrl import UnsaturatedUnicycle, scenarios, simulate
    >>> res = simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0)
    >>> r = input_bound(res)
    >>> r.ok, r.sample, round(r.value, 2)
    (False, 0, 2.78)
    """
    u = np.asarray(res.u)
    s = res.scenario
    model = agent_model(res.agent)
    robot = model.robot_limit(s.v, s.w_max)
    limit = res.input_limit if res.input_limit is not None else robot
    if limit is None:
        raise ValueError("input_bound: this integrator run's controller declares no input bound (input_limit); "
                         "there is no bound to measure its speeds against")
    above = ""
    if robot is not None and np.any(limit > robot):  # a robot cannot turn (or drive) faster than it can
        n_above = int(np.sum(np.any(np.reshape(limit > robot, (s.n, -1)), axis=1)))
        above = f"; the declared bound exceeds the robot's for {n_above} agent(s): the robot's is checked"
        limit = np.minimum(limit, robot)
    if res.status.code == StatusCode.INVALID_INPUT:  # an input the run could not apply: no bound holds
        return ClaimResult("input_bound", False, float("inf"), f"the controller's input was invalid: {res.status}",
                           max(len(res.t) - 1, 0))
    ratio = model.input_ratio(u, np.asarray(limit))
    if not np.any(np.isfinite(ratio)):
        return ClaimResult("input_bound", True, 0.0, "no input recorded")
    i, k = np.unravel_index(int(np.nanargmax(ratio)), ratio.shape)
    worst = float(ratio[i, k])
    bad = np.nan_to_num(ratio, nan=0.0).max(axis=1) > 1 + INPUT_RTOL  # NaN: no input at that sample (the last)
    slack = float(res.min_slack[i]) / s.region.inradius
    bound = np.asarray(limit)[k]
    bound_text = f"{float(bound):.6g}" if bound.ndim == 0 else "(" + ", ".join(f"{b:.6g}" for b in bound) + ")"
    detail = (f"agent {k} at t={res.t[i]:.6g} s (sample {i} of {len(res.t)}): {model.describe_input(res.u[i, k])}, "
              f"bound={bound_text} ({worst:.6g} x); smallest slack then {slack:.3g} x inradius{above}")
    return ClaimResult("input_bound", not bad.any(), worst, detail, _first(bad),
                       {"max |u| / bound": worst})


#: ``|p_i - p_j| >= r (1 - SEPARATION_RTOL)`` counts as apart (the rounding of the positions).
SEPARATION_RTOL = 1e-9


class ClosestRobots(NamedTuple):
    """The closest two robots at each sample (:func:`closest_robots`).

    Examples
    --------
    >>> ClosestRobots(np.array([1.0]), np.array([0]), np.array([2])).distance.tolist()
    [1.0]
    """

    distance: NDArray[np.float64]  #: shape (T,), length; NaN where a sample has no finite pose
    first: NDArray[np.intp]  #: shape (T,), the lower index of the pair
    second: NDArray[np.intp]  #: shape (T,)


def closest_robots(positions: ArrayLike, chunk: int = 256) -> ClosestRobots:
    """The smallest distance between two robots at each sample, and which two.

    Parameters
    ----------
    positions : array_like, shape (T, N, 2)
        Robot positions (``pose[..., :2]``, not the centres), N >= 2.
    chunk : int, optional
        Samples per vectorised block (memory: ``chunk N (N - 1) / 2`` floats).

    Examples
    --------
    >>> c = closest_robots([[[0.0, 0.0], [3.0, 4.0], [0.0, 1.0]]])
    >>> c.distance.tolist(), c.first.tolist(), c.second.tolist()
    ([1.0], [0], [2])
    """
    if not (isinstance(chunk, int | np.integer) and not isinstance(chunk, bool) and chunk >= 1):
        raise ValueError(f"chunk must be an integer >= 1 (samples per block); got {chunk!r}")
    p = np.asarray(positions, dtype=float)
    if p.ndim != 3 or p.shape[2] != 2 or p.shape[1] < 2:
        raise ValueError(f"positions must have shape (T, N, 2) with N >= 2; got shape {p.shape}")
    i, j = np.triu_indices(p.shape[1], 1)
    T = len(p)
    dist, first, second = np.full(T, np.nan), np.zeros(T, dtype=np.intp), np.zeros(T, dtype=np.intp)
    for a in range(0, T, int(chunk)):
        d = np.linalg.norm(p[a:a + chunk, i] - p[a:a + chunk, j], axis=2)  # (chunk, pairs)
        ok = np.isfinite(d).all(axis=1)
        k = np.argmin(np.where(np.isfinite(d), d, np.inf), axis=1)
        rows = np.arange(len(d))
        dist[a:a + chunk] = np.where(ok, d[rows, k], np.nan)
        first[a:a + chunk], second[a:a + chunk] = i[k], j[k]
    return ClosestRobots(dist, first, second)


#: Windows of the tracking claim are judged only where ``|e| >= TRACKING_JUDGED`` times the sampling floor
#: (the measured hold remainder per step over ``kappa dt``); the law's own residual at a sample may be
#: ``TRACKING_RTOL`` of ``kappa |e| + |dC/dt|`` (quadrature and solve rounding).
TRACKING_JUDGED = 10.0
TRACKING_RTOL = 1e-6
#: A step in which ``|e|`` grows by more than this factor to above ``TRACKING_JUDGED`` median floors breaks the
#: claim: the held step did not resolve the law there.
TRACKING_JUMP = 2.0


class TrackingFit(NamedTuple):
    """The tracking error of a run, the law's residual at the samples and the fitted decay rates.

    Attributes
    ----------
    error : ndarray, shape (T,)
        ``|e(t_k)| = |z - C(t)|`` over all agents stacked (length).
    law : ndarray, shape (T,)
        ``|e'(t_k) + kappa e(t_k)|`` relative to ``kappa |e| + |dC/dt|``, ``e' = z' - J z' - C_t`` under the
        held input, from the recorded state (NaN at the last sample, which holds no input).
    floor : float
        The median sampling floor (length): the hold remainder ``|e_{k+1} - e_k - dt e'_k|`` over ``kappa dt``
        (each window is judged against the largest over its own holds).
    windows : ndarray of int, shape (W, 2)
        First and last sample of each judged window (``|e| >= TRACKING_JUDGED floor`` throughout).
    rates : ndarray, shape (W,)
        The least-squares slope of ``-log |e|`` over each window (1/s).
    bands : ndarray, shape (W, 2)
        The rates each window may show: ``-log(1 - kappa dt (1 -+ floor / min |e|)) / dt``.

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios, simulate
    >>> fit = tracking_fit(simulate(scenarios.circling_gaussian(), TVDCentralised(kappa=1.0), duration=2.5), 1.0)
    >>> isinstance(fit, TrackingFit), fit.windows.shape[1], bool(np.nanmax(fit.law) < TRACKING_RTOL)
    (True, 2, True)
    """

    error: NDArray[np.float64]
    law: NDArray[np.float64]
    floor: float
    windows: NDArray[np.intp]
    rates: NDArray[np.float64]
    bands: NDArray[np.float64]


def tracking_error(res: SimulationResult) -> NDArray[np.float64]:
    """``|z - C(t)|`` at every recorded sample, over all agents stacked (length); NaN where not recorded.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> e = tracking_error(simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=2.0))
    >>> e.shape, bool(e[-1] < e[0])
    ((41,), True)
    """
    d = np.asarray(res.z) - np.asarray(res.centroid)
    return np.sqrt((d * d).sum(axis=(1, 2)))


def _error_rates(res: SimulationResult) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``e'`` (T, N, 2) under each held input and ``|dC/dt|`` (T,), from the recorded states (tessellated
    again with the density at each sample's time: a pure function of the result)."""
    from ..geometry.jacobian import centroid_jacobian
    from ..geometry.moving import centroid_rate, density_at

    s = res.scenario
    model = agent_model(res.agent)
    edot = np.full(np.shape(res.z), np.nan)
    ct = np.full(len(res.t), np.nan)
    for k in range(len(res.t) - 1):
        if not (np.isfinite(res.z[k]).all() and np.isfinite(res.u[k]).all()):
            continue
        tess = tessellate(res.z[k], s.region, density_at(s.density, float(res.t[k])))
        n = tess.n
        J = centroid_jacobian(tess).to_matrix()
        rate = centroid_rate(tess, s.density, float(res.t[k])).centroid_rate
        zdot = model.centre_velocity(res.pose[k], s.v, s.omega0, res.u[k])
        edot[k] = zdot - (J @ zdot.ravel()).reshape(n, 2) - rate
        ct[k] = float(np.linalg.norm(rate))
    return edot, ct


def tracking_fit(res: SimulationResult, kappa: float) -> TrackingFit:
    """The law's residual at every sample, and the windows of one time constant ``1 / kappa`` (at least 3
    samples) over which ``|e|`` stays above the sampling floor, their fitted decay rates and the band each
    may show (:class:`TrackingFit`).

    Over a step held from ``t_k``, ``e_{k+1} = e_k + dt e'_k + R_k``: ``R_k`` is the hold's remainder (``z'`` is
    held while ``J`` and ``C_t`` move), measured here from the recorded states. A law with ``e'_k = -kappa e_k``
    then has ``e_{k+1} = (1 - kappa dt) e_k + R_k``; where ``|e| >= F`` with ``F = max |R| / (kappa dt)`` over the
    window's holds the factor
    per step lies in ``1 - kappa dt (1 +- F / |e|)``: the band. The least-squares slope over a window is a
    positive average of the steps' log factors, so a law that meets ``e' = -kappa e`` at every sample stays in
    every band, and a law that does not shows as a residual (``law``) and, once it has moved ``e``, outside a band.

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios, simulate
    >>> fit = tracking_fit(simulate(scenarios.splitting_mixture(), TVDCentralised(kappa=2.0), duration=3.0), 2.0)
    >>> bool(len(fit.rates) > 0 and np.all((fit.bands[:, 0] <= fit.rates) & (fit.rates <= fit.bands[:, 1])))
    True
    """
    check_positive("kappa", kappa, unit="1/s")  # found by an attack: 0 divided, -1 gave 8 "judged" windows
    e = tracking_error(res)
    edot, ct = _error_rates(res)
    err = np.asarray(res.z) - np.asarray(res.centroid)
    resid = np.sqrt(((edot + kappa * err) ** 2).sum(axis=(1, 2)))
    scale = kappa * e + ct
    with np.errstate(divide="ignore", invalid="ignore"):  # a residual over a zero scale is broken, 0 / 0 is not
        law = np.where(scale > 0, resid / scale, np.where(resid > 0, np.inf, 0.0))
    held = np.isfinite(np.asarray(res.u)).reshape(len(e), -1).all(axis=1) & np.isfinite(err).all(axis=(1, 2))
    held[-1] = False  # the last sample holds no input
    # a held input whose e' could not be computed (NaN rates of the density: found by an attack) is broken
    law = np.where(held, np.where(np.isfinite(edot).all(axis=(1, 2)), law, np.inf), np.nan)
    h = res.dt * res.record_every
    hold = err[1:] - err[:-1] - h * edot[:-1]  # record_every > 1: its steps are one hold each here
    R = np.concatenate([np.sqrt((hold * hold).sum(axis=(1, 2))), [np.nan]])
    floors = np.where(np.isfinite(R), R, np.inf) / (kappa * h) + ROUND_RTOL * res.scenario.region.diameter
    width = max(3, int(np.ceil(1.0 / (kappa * h))) + 1)
    windows, rates, bands = [], [], []
    kd = kappa * h
    k = 0
    while k + width <= len(e):
        floor = float(floors[k:k + width - 1].max())  # the holds inside the window
        if not (np.isfinite(e[k:k + width]).all() and e[k:k + width].min() >= TRACKING_JUDGED * floor):
            k += 1
            continue
        tt = np.asarray(res.t[k:k + width])
        rates.append(-float(np.polyfit(tt - tt[0], np.log(e[k:k + width]), 1)[0]))
        share = floor / float(e[k:k + width].min())
        hi = -np.log(1 - kd * (1 + share)) / h if kd * (1 + share) < 1 else np.inf
        bands.append((-np.log(1 - kd * (1 - share)) / h, hi))
        windows.append((k, k + width - 1))
        k += width
    fin = floors[np.isfinite(floors)]
    floor = float(np.median(fin)) if fin.size else np.inf
    return TrackingFit(e, law, floor, np.array(windows, dtype=np.intp).reshape(-1, 2), np.array(rates, dtype=float),
                       np.array(bands, dtype=float).reshape(-1, 2))


def tracking(res: SimulationResult) -> ClaimResult | None:
    """``|z - C(t)|`` decays at the declared ``kappa`` (the run's ``tracking_rate``): at every sample the law's
    residual ``|e' + kappa e|`` is within :data:`TRACKING_RTOL`, and in every window of :func:`tracking_fit`
    the fitted rate lies in its band, and in no step does ``|e|`` grow by :data:`TRACKING_JUMP` to above
    :data:`TRACKING_JUDGED` median floors. ``None`` (not measured) when no rate was declared, when only every
    ``record_every``-th step was recorded (the law acts at every step), or when nothing but the law at the
    samples could be judged (no window above the floor, no jump: no evidence of the decay); a failure when
    ``kappa dt >= 1`` (the held law overshoots). ``value``: the largest of the worst residual over
    :data:`TRACKING_RTOL` minus 1, the largest distance of a rate outside its band over ``kappa``, and
    :data:`TRACKING_JUMP` for a jump (positive: broken).

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios, simulate
    >>> r = tracking(simulate(scenarios.splitting_mixture(), TVDCentralised(kappa=2.0), duration=3.0))
    >>> r.ok, r.detail.split(" 1/s over")[0]
    (True, 'fitted rates 2.04 to 2.06')
    """
    kappa = getattr(res, "tracking_rate", None)
    if kappa is None or not len(res.t):
        return None
    if res.record_every != 1:  # the law acts every step; only the recorded ones could be checked (found by an
        return None            # attack: a law ignoring dC/dt on the steps between samples passed)
    if kappa * res.dt >= 1:
        return ClaimResult("tracking", False, np.inf, f"kappa dt = {kappa * res.dt:.3g} >= 1: the held law "
                           "overshoots and cannot decay at kappa", 0)
    fit = tracking_fit(res, kappa)
    law = np.where(np.isnan(fit.law), 0.0, fit.law)  # NaN: the last sample, or a state not recorded
    j = int(np.argmax(law))
    law_excess = float(law[j]) / TRACKING_RTOL - 1.0
    e = np.array(fit.error)
    if res.status.code == StatusCode.LEFT_REGION and len(e) > 1 and not np.isfinite(e[-1]):
        # found by an attack: a held step that threw a centre 705 units out was "not measured". The exit sample
        # has no centroids, but every C_k is in the region: |e| is at least the centres' distance outside it
        e[-1] = float(np.linalg.norm(np.maximum(0.0, -res.scenario.region.slack(res.z[-1]).min(axis=1))))
    with np.errstate(invalid="ignore"):  # found by an attack: |e| from 2.35 to 24.8 in one step, skipped as floor
        # no finite hold (found by an attack: thrown out in the first step): the rounding floor
        floor = fit.floor if np.isfinite(fit.floor) else ROUND_RTOL * res.scenario.region.diameter
        jumps = np.flatnonzero((e[1:] > TRACKING_JUMP * e[:-1]) & (e[1:] > TRACKING_JUDGED * floor))
    exit_ = " (at least: a centre left the region)" if jumps.size and jumps[0] + 1 == len(e) - 1 and not np.isfinite(
        fit.error[-1]) else ""
    jump = (f"; |e| grew from {e[jumps[0]]:.3g} to {e[jumps[0] + 1]:.3g}{exit_} in the step from "
            f"t={res.t[jumps[0]]:.4g} s: the held step does not resolve the law there") if jumps.size else ""
    if len(fit.rates):
        worst = np.maximum(fit.bands[:, 0] - fit.rates, fit.rates - fit.bands[:, 1]) / kappa
        i = int(np.argmax(worst))
        fitted = (f"fitted rates {fit.rates.min():.3g} to {fit.rates.max():.3g} 1/s over {len(fit.rates)} windows of "
                  f"1 / kappa (worst from t={res.t[fit.windows[i, 0]]:.4g} s: {fit.rates[i]:.4g} 1/s, band "
                  f"[{fit.bands[i, 0]:.4g}, {fit.bands[i, 1]:.4g}])")
        band_excess, first_band = float(worst[i]), (int(fit.windows[int(np.argmax(worst > 0)), 0])
                                                    if (worst > 0).any() else None)
    else:
        fitted, band_excess, first_band = "no window above the sampling floor", -np.inf, None
    if law_excess <= 0 and not jumps.size and not len(fit.rates):
        return None  # nothing was judged but the law at the samples: no evidence of the decay (not measured)
    detail = (f"{fitted}; kappa {kappa:.3g} 1/s; largest residual |e' + kappa e| {law[j]:.3g} of kappa |e| + |C_t| "
              f"at t={res.t[j]:.4g} s (allowed {TRACKING_RTOL:g}); median sampling floor {fit.floor:.3g}{jump}")
    first = [k for k in (int(np.argmax(law > TRACKING_RTOL)) if law_excess > 0 else None, first_band,
                         int(jumps[0]) + 1 if jumps.size else None) if k is not None]
    value = max(law_excess, band_excess, float(TRACKING_JUMP) if jumps.size else -np.inf)
    return ClaimResult("tracking", value <= 0, value, detail, min(first) if first else None,
                       {"rate outside band / kappa": band_excess, "law residual / allowed": law_excess})


def separation(res: SimulationResult) -> ClaimResult:
    """Every two robots at least ``r`` apart at every recorded sample: their positions ``pose[:, :2]``
    (a unicycle's, not its virtual centre; a differential drive's, not its look-ahead point).

    ``r`` is the distance the controller declared (the run's ``separation``,
    :func:`~coverage_ctrl.control.declared.declared_separation`), never below the scenario's ``safety_radius``
    (a declaration below what the robots need is checked at their need, and the detail says so), or the
    scenario's ``safety_radius`` for a controller that declares none;
    coinciding robots break the claim whatever ``r`` (so ``r = 0`` checks for collisions of points).
    Tolerance :data:`SEPARATION_RTOL`. ``value``: ``r`` over the smallest distance (> 1 breaks it;
    ``inf`` if two robots coincide). A run of one robot holds it.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> r = separation(simulate(scenarios.robotarium(6, seed=1), BLFController(), duration=3.0))
    >>> r.ok, r.detail.split(":")[0]
    (True, 'closest robots 0 and 4 at t=2.079 s')
    """
    s = res.scenario
    declared = res.separation
    r = float(s.safety_radius if declared is None else max(declared, s.safety_radius))
    below = (f"; the declared {declared:.6g} is below the scenario's safety radius: the scenario's is checked"
             if declared is not None and declared < s.safety_radius else "")
    if s.n < 2 or not len(res.t):
        return ClaimResult("separation", True, 0.0, "fewer than two robots" if s.n < 2 else "no sample recorded")
    c = closest_robots(res.pose[:, :, :2])
    if not np.isfinite(c.distance).any():
        return ClaimResult("separation", True, 0.0, "no finite pose recorded")
    i = int(np.nanargmin(c.distance))
    d = float(c.distance[i])
    bad = np.nan_to_num(c.distance, nan=np.inf)
    bad = (bad < r * (1 - SEPARATION_RTOL)) | (bad <= 0)
    value = r / d if d > 0 else float("inf")
    rel = f"; {d / r:.6g} x r" if r > 0 else ""
    detail = (f"closest robots {c.first[i]} and {c.second[i]} at t={res.t[i]:.6g} s: {d:.6g} apart "
              f"(r = {r:.6g}{rel}){below}")
    return ClaimResult("separation", not bad.any(), value, detail, _first(bad), {"r / closest distance": value})


def state_constraint(res: SimulationResult) -> ClaimResult:
    """Every virtual centre strictly inside the region at every recorded sample (III-D); for a model whose
    robots are not its centres (``robot_in_region``: a differential drive) every robot too.

    ``value`` is ``-min slack / inradius`` (negative while inside).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> r = state_constraint(simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0))
    >>> r.ok, bool(r.value < 0), r.sample
    (True, True, None)
    """
    if not len(res.t):
        return ClaimResult("state_constraint", False, float("inf"), f"no sample recorded: {res.status}", 0)
    region = res.scenario.region
    slack = np.asarray(res.min_slack) / region.inradius
    what = "centre"
    if agent_model(res.agent).robot_in_region:  # the robots too (a differential drive's look-ahead point is not it)
        pts = np.asarray(res.pose[:, :, :2])
        fin = np.isfinite(pts).all(axis=(1, 2))
        body = np.full(len(slack), np.nan)
        body[fin] = region.slack(pts[fin].reshape(-1, 2)).min(axis=-1).reshape(int(fin.sum()), -1).min(axis=1)
        body /= region.inradius
        if np.nanmin(body, initial=np.inf) < np.nanmin(slack, initial=np.inf):
            what = "robot"
        slack = np.fmin(slack, body)
    i = int(np.nanargmin(slack))
    bad = ~(slack > 0) & np.isfinite(slack)
    ok = not bad.any() and res.status.code != StatusCode.LEFT_REGION
    detail = f"smallest slack {slack[i]:.4g} x inradius at t={res.t[i]:.6g} s"
    if agent_model(res.agent).robot_in_region:
        detail += f" (a {what}'s; robots and look-ahead points are both checked)"
    if res.status.code == StatusCode.LEFT_REGION:
        detail = f"{res.status}; {detail}"
    return ClaimResult("state_constraint", ok, float(-slack[i]), detail, _first(bad),
                       {"smallest slack / inradius (negated)": float(-slack[i])})


def blf_descent(res: SimulationResult) -> ClaimResult:
    """Eq. (14) under sampling: ``V_dot <= 0`` at every sample and ``V(t) <= V(0) + V_tol(t)``.

    ``V_tol`` is the derived allowance for zero-order hold (:mod:`coverage_ctrl.simulation.run`);
    tolerances :data:`V_DOT_RTOL`, :data:`V_RTOL`, :data:`ROUND_RTOL`. ``value`` is the larger
    of the two excesses, relative to ``max(V(0), D)`` (positive: the claim is broken).
    Samples after a centre left the region (``V`` undefined) are not judged here:
    :func:`state_constraint` is.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> r = blf_descent(simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0))
    >>> r.claim, r.ok, bool(r.value <= 0), r.sample
    ('blf_descent', True, True, None)
    """
    D = res.scenario.region.diameter
    V = np.asarray(res.V)
    fin = np.isfinite(V)
    if not fin.any():
        return ClaimResult("blf_descent", True, 0.0, "no finite V recorded")
    V0 = float(V[0])
    scale = max(V0, D)
    excess = np.where(fin, V - V0 - res.V_tol, -np.inf)
    slack = float(np.nanmin(res.min_slack))
    zscale = float(np.nanmax(np.abs(res.z))) + D
    conditioning = Z_ROUND * float(np.max(V[fin])) * zscale / slack if slack > 0 else 0.0
    allowed = V_RTOL * V0 + ROUND_RTOL * D + conditioning
    vdot = np.where(np.isfinite(res.V_dot), res.V_dot, -np.inf)
    vdot_allowed = V_DOT_RTOL * scale / res.dt
    bad = (excess > allowed) | (vdot > vdot_allowed)
    i_ex, i_vd = int(np.argmax(excess)), int(np.argmax(vdot))
    value = max(float(excess[i_ex] - allowed) / scale, float(vdot[i_vd] - vdot_allowed) * res.dt / scale)
    rise = float(np.max(V[fin]) - V0) / D
    detail = (f"max V - V(0) - V_tol = {excess[i_ex]:.3g} at t={res.t[i_ex]:.6g} s (allowed {allowed:.3g}); "
              f"max V_dot = {vdot[i_vd]:.3g} at t={res.t[i_vd]:.6g} s (allowed {vdot_allowed:.3g}); "
              f"largest rise of V {rise:.3g} D")
    return ClaimResult("blf_descent", not bad.any(), value, detail, _first(bad),
                       {"max (V(t) - V(0)) / D": rise})


def lloyd_descent(res: SimulationResult) -> ClaimResult:
    """Lloyd (eq. 9, ``gain dt <= 1``): ``H`` never rises by more than :data:`H_RTOL` ``H(0)``
    in one step. ``value``: the largest rise over ``H(0)``.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> r = lloyd_descent(simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=2.0))
    >>> r.ok, bool(r.value <= 0), r.sample
    (True, True, None)
    """
    H = np.asarray(res.H)
    fin = np.isfinite(H)
    if fin.sum() < 2:
        return ClaimResult("lloyd_descent", True, 0.0, "fewer than two samples")
    d = np.diff(H[fin]) / H[0]
    bad = np.concatenate([[False], d > H_RTOL])
    i = int(np.argmax(d))
    return ClaimResult("lloyd_descent", not bad.any(), float(d[i]),
                       f"largest rise of H {d[i]:.3g} x H(0) at t={res.t[fin][i + 1]:.6g} s", _first(bad))


def predecessor_descent(res: SimulationResult, every: int = 1) -> ClaimResult:
    """The predecessor's law [3] (clipped or not): ``dH/dt = sum_k <dH/dz_k, z_k'> <= 0`` in
    continuous time at every recorded sample (each is re-tessellated). ``value``: the largest
    ``dH/dt`` relative to ``sum_k |dH/dz_k| |z_k'|``; tolerance :data:`ROUND_RTOL`. ``every``: check
    every this many samples only (and the last; the detail says how many), for a claim measured but not
    declared.

    Examples
    --------
    >>> from coverage_ctrl import UnsaturatedUnicycle, scenarios, simulate
    >>> res = simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=1.0)
    >>> r = predecessor_descent(res)
    >>> r.ok, bool(r.value <= 0), r.sample
    (True, True, None)
    """
    s = res.scenario
    vals = np.full(len(res.t), -np.inf)
    checked = sorted(set(range(0, len(res.t), max(int(every), 1))) | {len(res.t) - 1}) if len(res.t) else []
    rates, scales = {}, {}
    for i in checked:
        if not (np.all(np.isfinite(res.u[i])) and np.all(np.isfinite(res.z[i]))):
            continue
        grad = coverage_cost_gradient(tessellate(res.z[i], s.region, s.density))
        zdot = agent_model(res.agent).centre_velocity(res.pose[i], s.v, s.omega0, res.u[i])
        rates[i] = float(np.sum(grad * zdot))
        scales[i] = float(np.sum(np.linalg.norm(grad, axis=1) * np.linalg.norm(zdot, axis=1)))
    # a sample where the centres sit at a CVT and still is rounding over rounding (found: |grad H| 2e-16 and
    # |z'| 1e-15 read as a ratio of 1): judged only above STILL_RTOL of the run's largest scale
    floor = STILL_RTOL * max(scales.values(), default=0.0)
    still = 0
    for i, rate in rates.items():
        if scales[i] > floor:
            vals[i] = rate / scales[i]
        else:
            still += 1
    if not len(vals):
        return ClaimResult("predecessor_descent", True, 0.0, "no sample recorded")
    bad = vals > ROUND_RTOL
    i = int(np.argmax(vals))
    where = "" if len(checked) == len(res.t) else f" ({len(checked)} of {len(res.t)} samples checked)"
    if still:
        where += f"; {still} samples with the centres still (below {STILL_RTOL:g} of the run's largest rate) not judged"
    value = float(vals[i]) if np.isfinite(vals[i]) else 0.0
    return ClaimResult("predecessor_descent", not bad.any(), value,
                       f"largest continuous-time dH/dt {value:.3g} (relative) at t={res.t[i]:.6g} s{where}",
                       _first(bad))


#: ``predecessor_descent`` judges a sample only where ``sum_k |dH/dz_k| |z_k'|`` exceeds this fraction of the run's
#: largest: below it the centres are still at a CVT and the ratio is rounding over rounding.
STILL_RTOL = 1e-9

#: A claim measured on a run but not declared is checked at this many samples at most where each costs a
#: tessellation (H's descent for unicycles); a declared one at every sample.
UNDECLARED_SAMPLES = 400


def claim_checks(res: SimulationResult) -> dict[Claim, ClaimResult | None]:
    """Every claim of the vocabulary measured on one run, declared or not (``None``: not measurable on a
    single run, or not applicable to it).

    * ``region_invariance``: :func:`state_constraint`; ``input_bound``: :func:`input_bound` against the
      declared bound (``w_max`` for an undeclared unicycle; ``None`` for an integrator without a bound);
    * ``v_descent``: :func:`blf_descent` (with the run's ``barrier``); ``h_descent``: :func:`lloyd_descent`
      for integrators, :func:`predecessor_descent` for unicycles (every sample if declared, at most
      :data:`UNDECLARED_SAMPLES` otherwise); ``convergence``: :func:`liveness`;
    * ``distributed``: ``None`` (it needs perturbed states: the verifier's ``distributedness`` property);
    * ``separation``: :func:`separation` (the robots' positions, against the declared distance or the
      scenario's ``safety_radius``);
    * ``tracking``: :func:`tracking` (``None`` unless a ``tracking_rate`` was declared).

    A run that recorded no valid sample (stopped at ``t = 0``) has every claim ``None``; so has every claim
    of :data:`~coverage_ctrl.control.declared.STATIC_DENSITY_CLAIMS` on a run whose density moves (their
    statements do not hold there: :func:`claim_outcomes` reports them "not covered (density moves)").

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> checks = claim_checks(simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=4.0))
    >>> for c, r in checks.items():
    ...     print(c, None if r is None else r.ok)
    region_invariance True
    input_bound None
    v_descent True
    h_descent True
    convergence True
    distributed None
    separation True
    tracking None
    """
    turns = agent_model(res.agent).turns
    declared = res.claims
    if not len(res.t) or not np.isfinite(res.centroid[:, 0, 0]).any():  # no valid sample: nothing to measure
        return dict.fromkeys(Claim)
    static = not is_moving(res.scenario.density)  # found: Lloyd's h_descent FAILed where the density raised H
    out: dict[Claim, ClaimResult | None] = {
        Claim.REGION_INVARIANCE: state_constraint(res),
        Claim.INPUT_BOUND: input_bound(res) if turns or res.input_limit is not None else None,  # turns: a robot bound
        Claim.V_DESCENT: blf_descent(res) if static else None,
    }
    if not static:
        out[Claim.H_DESCENT] = None
    elif turns and not agent_model(res.agent).steers_centre:
        every = 1 if Claim.H_DESCENT in declared else -(-len(res.t) // UNDECLARED_SAMPLES)
        out[Claim.H_DESCENT] = predecessor_descent(res, every)
    else:  # the centre moves as commanded: H is held to a descent per step
        out[Claim.H_DESCENT] = lloyd_descent(res)
    out[Claim.CONVERGENCE] = liveness(res) if static else None
    out[Claim.DISTRIBUTED] = None
    out[Claim.SEPARATION] = separation(res)
    out[Claim.TRACKING] = tracking(res)
    return out


class ClaimOutcome(StrEnum):
    """What became of one claim on one run, declared or not (a ``str``).

    Examples
    --------
    >>> str(ClaimOutcome.of(True, False)), str(ClaimOutcome.of(False, False)), str(ClaimOutcome.of(True, None))
    ('FAIL', 'not claimed (broken)', 'not measured')
    >>> str(ClaimOutcome.of(True, False, covered=False))
    'not covered (start outside its set)'
    >>> str(ClaimOutcome.MOVING_DENSITY)
    'not covered (density moves)'
    """

    PASS = "PASS"
    FAIL = "FAIL"
    NOT_CLAIMED_HELD = "not claimed (held)"
    NOT_CLAIMED_BROKEN = "not claimed (broken)"
    NOT_MEASURED = "not measured"
    NOT_COVERED = "not covered (start outside its set)"
    #: a claim of :data:`~coverage_ctrl.control.declared.STATIC_DENSITY_CLAIMS` on a run whose density moves
    MOVING_DENSITY = "not covered (density moves)"

    @classmethod
    def of(cls, declared: bool, ok: bool | None, covered: bool = True) -> ClaimOutcome:
        """The outcome of a claim ``declared`` or not that held (``ok``), broke, or was not measured (``None``);
        a declared claim on a run from a start its controller's claims do not cover (``covered=False``) is
        neither PASS nor FAIL."""
        if ok is None:
            return cls.NOT_MEASURED
        if declared:
            if not covered:
                return cls.NOT_COVERED
            return cls.PASS if ok else cls.FAIL
        return cls.NOT_CLAIMED_HELD if ok else cls.NOT_CLAIMED_BROKEN


def claim_outcomes(res: SimulationResult, checks: dict[Claim, ClaimResult | None] | None = None) -> dict[str, str]:
    """Per claim of the vocabulary, ``claim_<name>``: its :class:`ClaimOutcome` on one run (the columns of the
    scenario suite, sweeps with ``claims = true`` and the leaderboard); ``checks``: :func:`claim_checks` of
    ``res``, if computed already. On a run whose density moves, the claims of
    :data:`~coverage_ctrl.control.declared.STATIC_DENSITY_CLAIMS` are :attr:`ClaimOutcome.MOVING_DENSITY`,
    declared or not.

    Examples
    --------
    >>> from coverage_ctrl import UnsaturatedUnicycle, scenarios, simulate
    >>> out = claim_outcomes(simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0))
    >>> out["claim_input_bound"], out["claim_h_descent"]
    ('not claimed (broken)', 'PASS')
    """
    checks = claim_checks(res) if checks is None else checks
    covered = getattr(res, "start_outside", None) is None
    moving = is_moving(res.scenario.density)
    return {f"claim_{c}": str(ClaimOutcome.MOVING_DENSITY if moving and c in STATIC_DENSITY_CLAIMS
                              else ClaimOutcome.of(c in res.claims, None if r is None else r.ok, covered))
            for c, r in checks.items()}


def distributedness(u_before: NDArray[np.float64], u_after: NDArray[np.float64], k: int,
                    moved: NDArray[np.int_], hops: int = 2) -> ClaimResult:
    """III-B: agent ``k``'s input is unchanged (:data:`DIST_RTOL`) when only the agents
    ``moved`` (all beyond k's ``hops``-hop neighbourhood, which did not change) moved.

    ``u_before``, ``u_after``: the inputs of all agents before and after, shape (N,) or (N, 2).
    ``value``: the change of ``u_k``.

    Examples
    --------
    >>> distributedness([0.1, 0.2, 0.3], [0.1, 0.2, 0.5], 0, [2]).ok
    True
    >>> r = distributedness([0.1, 0.2, 0.3], [0.1, 0.25, 0.3], 1, [2])
    >>> r.ok, round(r.value, 12)
    (False, 0.05)
    """
    diff = float(np.max(np.abs(np.asarray(u_after)[k] - np.asarray(u_before)[k])))
    scale = 1 + float(np.max(np.abs(np.asarray(u_before)[k])))
    return ClaimResult("distributedness", diff <= DIST_RTOL * scale, diff,
                       f"agent {k}'s input changed by {diff:.3g} when agents {np.asarray(moved).tolist()} "
                       f"outside its {_HOPS.get(hops, f'{hops}-hop')} neighbourhood moved")


_HOPS = {1: "one-hop", 2: "two-hop"}


def centroid_error(res: SimulationResult) -> NDArray[np.float64]:
    """``E(t) = max_k |z_k - C_k| / r``, shape (T,), with ``r = sqrt(area / (pi N))`` the radius
    of a disc of the mean cell area (NaN at samples without a tessellation).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0)
    >>> E = centroid_error(res)
    >>> E.shape == res.t.shape, bool(np.all(E >= 0)), bool(E[-1] < E[0])
    (True, True, True)
    """
    s = res.scenario
    r = np.sqrt(s.region.area / (np.pi * s.n))
    return np.linalg.norm(res.z - res.centroid, axis=2).max(axis=1) / r


def near_cvt(res: SimulationResult) -> NDArray[np.bool_]:
    """Whether the run has come near a CVT by each sample, shape (T,): :func:`centroid_error` at most
    :data:`LIVENESS_FLOOR` at some sample so far (samples without a tessellation count as not near).

    Only the centroid error decides: ``V`` relative to ``V(0)`` does not, since a start with a centre next
    to a wall has a huge ``V(0)`` that falls by orders of magnitude as that centre leaves the wall, far
    from any CVT.

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator, scenarios, simulate
    >>> res = simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.05, duration=10.0)
    >>> near = near_cvt(res)
    >>> bool(near[0]), bool(near[-1])
    (False, True)
    """
    return _near_from(centroid_error(res) if len(res.t) else np.empty(0))


def _near_from(E: NDArray[np.float64]) -> NDArray[np.bool_]:
    """:func:`near_cvt` from the centroid errors already computed."""
    return np.logical_or.accumulate(np.nan_to_num(E, nan=np.inf) <= LIVENESS_FLOOR)


def liveness_windows(duration: float, t_end: float) -> NDArray[np.float64]:
    """The start times of the liveness windows, shape (K,): every ``LIVENESS_STRIDE W`` from 0, and one
    that ends at ``t_end``; ``W = LIVENESS_WINDOW duration`` (at most ``t_end``).

    Raises
    ------
    ValueError
        ``duration`` or ``t_end`` not finite and > 0.

    Examples
    --------
    >>> liveness_windows(60.0, 9.0).tolist()     # W = 6 s: starts every 0.6 s, the last window ends at 9 s
    [0.0, 0.6, 1.2, 1.8, 2.4, 3.0]
    >>> liveness_windows(60.0, 4.0).tolist()      # a run shorter than one window is one window
    [0.0]
    """
    for name, val in (("duration", duration), ("t_end", t_end)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0 (s); got {val!r}")
    w = min(LIVENESS_WINDOW * float(duration), float(t_end))
    step = LIVENESS_STRIDE * w
    starts = step * np.arange(int(np.floor((t_end - w) / step * (1 + 1e-12))) + 1)
    if starts[-1] + w < t_end * (1 - 1e-12):
        starts = np.append(starts, t_end - w)
    return starts


def liveness(res: SimulationResult) -> ClaimResult:
    """Progress towards a CVT over the run and in every window of it, until it is near one (the paper's
    III-C, made checkable with teeth).

    The paper claims ``z_k -> C_k`` as ``t -> inf``; a bounded run cannot show a limit. Two conditions are
    checked on a run that completed its horizon (one that stopped early, e.g. left the region, fails:
    its progress over the horizon cannot be shown), and both must hold unless the run comes near a CVT
    (:func:`near_cvt`: every centre within :data:`LIVENESS_FLOOR` of a mean cell radius of its centroid at
    some sample):

    * **overall**: ``V <= LIVENESS_FACTOR V(0)`` at some sample in the last :data:`LIVENESS_TAIL` of the
      run (a law that creeps fails this);
    * **every window**: in every window of ``W = LIVENESS_WINDOW T_s`` seconds (``T_s`` the scenario's
      declared horizon, ``scenario.duration``: its own time scale, the same in a ``--quick`` run; windows
      start every ``LIVENESS_STRIDE W``; a run shorter than ``W`` is one window), the running minimum of
      ``V`` falls by at least :data:`LIVENESS_PROGRESS` of itself, unless the run is near a CVT by the
      window's end (a law that stalls for longer than ``(1 + LIVENESS_STRIDE) W`` fails this, at any point
      of the run). The recorded samples must be less than ``W / 4`` apart (``record_every``), or the claim
      fails as not measurable.

    ``value`` is the larger of the best tail ``V / (LIVENESS_FACTOR V(0))`` and the largest ratio of the
    running minimum at a window's end to its value at the window's start over ``1 -
    LIVENESS_PROGRESS``, each 0 where the run is near a CVT; ``> 1`` fails.

    Why the running minimum of V: it is the paper's Lyapunov function, zero exactly at a CVT, defined for
    every agent model, and its running minimum ignores the chattering of sampled sign switching; a
    frozen, oscillating or diverging controller leaves it exactly where it was. Why these thresholds:
    a frozen controller's fall is 0 (rounding, about 1e-15 of V); the slowest honest progress in a
    window on the suite is the BLF laws' sliding on random-7 and random-15 at full horizons, about 1e-3
    of V per window (``tests/test_verification.py`` holds it), so 1e-4 separates them with room on both
    sides. On the suite at a quarter of its horizons (``verify --quick``) the reference sign law ends
    with ``V / V(0)`` at most 0.45, a 2000 times smoother sigmoid at most 0.61, Lloyd far lower, all
    under :data:`LIVENESS_FACTOR`.

    What it shows: on every scenario checked, progress over the run and no window of a tenth of the
    horizon without progress until the run is near a CVT: a controller that freezes the centres,
    oscillates in place or drifts away for more than 1.1 windows before it is near a CVT fails, at any
    point of the run.

    What it cannot show: convergence itself, or that the limit is a CVT (a law that makes a quarter of
    the progress and then creeps at more than 0.01% of V per window passes, whether it creeps
    continuously or in rare kicks, such as one step of the law per window with the centres frozen in
    between: the BLF laws themselves creep at about 0.1% of V per window where they slide, so no
    threshold on the progress per window separates the two); a stall shorter than 1.1 windows, such as
    one in the last window of a run (a ``--quick`` run is a quarter of the horizon: a stall late in it
    can be shorter); anything after the run first comes near a CVT (staying there is the descent claims'
    job); anything for initial states outside the suite. "Near a CVT" is a small residual (every
    centre near its own centroid), not a small distance to a CVT: along a soft mode of H a state can
    have a residual of 0.04 cell sizes and lie most of a cell size from the nearest CVT
    (``coverage_ctrl.analysis.basin`` classifies by distance).

    Examples
    --------
    A controller that holds ``u = w0`` never moves the centres, so ``V`` stays at ``V(0)``:

    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> from coverage_ctrl.control.controllers import Controller
    >>> class Idle(Controller):
    ...     name = "idle"
    ...
    ...     def inputs(self, obs):
    ...         return obs.omega0
    >>> r = liveness(simulate(scenarios.paper(), Idle(), dt=0.05, duration=2.0))
    >>> r.ok, round(r.value, 6), r.sample
    (False, 1.333333, 40)
    >>> liveness(simulate(scenarios.paper(), BLFController(), dt=0.05, duration=40.0)).ok
    True
    """
    V = np.asarray(res.V, dtype=float)
    E = centroid_error(res) if len(res.t) else np.empty(0)
    fin = np.isfinite(V) & np.isfinite(E)
    if fin.sum() < 2 or not np.isfinite(V[0]):
        return ClaimResult("liveness", False, float("inf"), f"no progress measurable: {res.status}",
                           max(len(res.t) - 1, 0))
    if res.status.code != StatusCode.COMPLETED:
        return ClaimResult("liveness", False, float("inf"), f"the run stopped before its horizon ({res.status}): "
                           "progress over the horizon cannot be shown", int(len(res.t) - 1))
    near = _near_from(E)[fin]
    t, V, E = res.t[fin], V[fin], E[fin]
    run_min = np.minimum.accumulate(V)
    # overall: the best V in the last tail of the run
    tail = int(np.floor((1 - LIVENESS_TAIL) * (len(V) - 1)))
    j = tail + int(np.argmin(V[tail:]))
    overall = 0.0 if near[-1] else (float(V[j] / V[0]) if V[0] > 0 else 0.0) / LIVENESS_FACTOR
    # every window: the running minimum's fall
    span = float(t[-1] - t[0])
    w = min(LIVENESS_WINDOW * float(res.scenario.duration), span)
    gap = float(np.max(np.diff(t)))
    if not gap < w / 4:
        return ClaimResult("liveness", False, float("inf"), f"not measurable: recorded samples up to {gap:.6g} s "
                           f"apart, windows of {w:.6g} s (record every step, or at least 4 samples per window)",
                           int(len(res.t) - 1))
    starts = t[0] + liveness_windows(res.scenario.duration, span)
    i0 = np.searchsorted(t, starts - 1e-9 * w)
    i1 = np.minimum(np.searchsorted(t, starts + w - 1e-9 * w), len(t) - 1)
    judged = ~near[i1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(judged & (run_min[i0] > 0), run_min[i1] / run_min[i0], 0.0) / (1 - LIVENESS_PROGRESS)
    k = int(np.argmax(ratio))
    stalled = ratio > 1.0
    value = max(overall, float(ratio[k]))
    first_near = int(np.argmax(near)) if near.any() else None
    reached = (f"near a CVT from t={t[first_near]:.6g} s" if first_near is not None
               else f"never near a CVT (max |z_k - C_k| / cell radius {E[0]:.3g} -> {E[-1]:.3g}, needs <= "
                    f"{LIVENESS_FLOOR:g})")
    one = " (the run is shorter than one window: one window of its length)" if len(starts) == 1 else ""
    detail = (f"V went {V[0]:.6g} -> {V[j]:.6g} ({V[j] / V[0] if V[0] > 0 else 0.0:.3g} x, best in the last "
              f"{100 * LIVENESS_TAIL:.0f}% of {t[-1]:.6g} s; needs <= {LIVENESS_FACTOR:g} x); "
              f"{int(judged.sum())} of {len(starts)} windows of {w:.6g} s judged{one}, least progress in "
              f"[{t[i0[k]]:.6g}, {t[i1[k]]:.6g}] s (running min of V {run_min[i0[k]]:.6g} -> {run_min[i1[k]]:.6g}, "
              f"{run_min[i1[k]] / run_min[i0[k]] if run_min[i0[k]] > 0 else 0.0:.6g} x; needs <= "
              f"{1 - LIVENESS_PROGRESS:g} x); {reached}")
    ok = value <= 1.0
    if ok:
        sample = None
    elif stalled.any():
        sample = int(np.flatnonzero(fin)[i1[int(np.argmax(stalled))]])
    else:
        sample = int(len(res.t) - 1)
    return ClaimResult("liveness", ok, value, detail, sample, {"liveness value": value})
