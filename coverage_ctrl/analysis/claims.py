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
* Liveness: :data:`LIVENESS_FACTOR`, :data:`LIVENESS_FLOOR`, :data:`LIVENESS_TAIL`
  (see :func:`liveness`).

Examples
--------
>>> from coverage_ctrl import BLFController, scenarios, simulate
>>> res = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=10.0)
>>> [c.ok for c in (input_bound(res), state_constraint(res), blf_descent(res))]
[True, True, True]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..control.blf import coverage_cost_gradient
from ..control.dynamics import agent_model
from ..control.problem import INPUT_RTOL
from ..geometry.tessellation import tessellate
from ..simulation.run import SimulationResult, StatusCode

__all__ = [
    "DIST_RTOL",
    "H_RTOL",
    "INPUT_RTOL",
    "LIVENESS_FACTOR",
    "LIVENESS_FLOOR",
    "LIVENESS_TAIL",
    "ROUND_RTOL",
    "V_DOT_RTOL",
    "V_RTOL",
    "Z_ROUND",
    "ClaimResult",
    "blf_descent",
    "centroid_error",
    "distributedness",
    "input_bound",
    "liveness",
    "lloyd_descent",
    "predecessor_descent",
    "state_constraint",
]

V_RTOL = 1e-9
ROUND_RTOL = 1e-12
#: Relative rounding of a virtual centre recomputed from the pose at every step (64 ulp):
#: near an edge V ~ 1 / slack, so this moves V by about ``Z_ROUND (|z| + D) / slack`` of itself.
Z_ROUND = 64 * float(np.finfo(float).eps)
V_DOT_RTOL = 1e-12
H_RTOL = 1e-9
DIST_RTOL = 1e-12
#: Liveness: V must fall to ``LIVENESS_FACTOR`` of its start ...
LIVENESS_FACTOR = 0.75
#: ... or the centroid error below ``LIVENESS_FLOOR`` (converged: within 10% of a mean cell radius) ...
LIVENESS_FLOOR = 0.1
#: ... somewhere in the last ``LIVENESS_TAIL`` of the run (robust to chattering).
LIVENESS_TAIL = 0.1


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
    """``|u_k| <= w_max_k`` (eq. 16) at every recorded sample, for every agent.

    ``value`` is ``max |u_k| / w_max_k`` over the run. Integrator agents make no input-bound
    claim: a :class:`ValueError` is raised for them.

    Examples
    --------
    The unbounded predecessor asks for more than ``w_max`` from the first sample:

    >>> from coverage_ctrl import UnsaturatedUnicycle, scenarios, simulate
    >>> res = simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0)
    >>> r = input_bound(res)
    >>> r.ok, r.sample, round(r.value, 2)
    (False, 0, 2.78)
    """
    if res.u.ndim != 2:
        raise ValueError(f"input_bound needs a unicycle run (u of shape (T, N)); got u of shape {res.u.shape}")
    ratio = np.abs(res.u) / res.scenario.w_max[None, :]
    if not np.any(np.isfinite(ratio)):
        return ClaimResult("input_bound", True, 0.0, "no input recorded")
    i, k = np.unravel_index(int(np.nanargmax(ratio)), ratio.shape)
    worst = float(ratio[i, k])
    bad = np.nan_to_num(ratio, nan=0.0).max(axis=1) > 1 + INPUT_RTOL
    s = res.scenario
    slack = float(res.min_slack[i]) / s.region.inradius
    detail = (f"agent {k} at t={res.t[i]:.6g} s (sample {i} of {len(res.t)}): u={res.u[i, k]:.9g} rad/s, "
              f"w_max={s.w_max[k]:.6g} ({worst:.6g} x); smallest slack then {slack:.3g} x inradius")
    return ClaimResult("input_bound", not bad.any(), worst, detail, _first(bad),
                       {"max |u| / w_max": worst})


def state_constraint(res: SimulationResult) -> ClaimResult:
    """Every virtual centre strictly inside the region at every recorded sample (III-D).

    ``value`` is ``-min slack / inradius`` (negative while inside).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> r = state_constraint(simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0))
    >>> r.ok, bool(r.value < 0), r.sample
    (True, True, None)
    """
    slack = np.asarray(res.min_slack) / res.scenario.region.inradius
    i = int(np.nanargmin(slack))
    bad = ~(slack > 0) & np.isfinite(slack)
    ok = not bad.any() and res.status.code != StatusCode.LEFT_REGION
    detail = f"smallest slack {slack[i]:.4g} x inradius at t={res.t[i]:.6g} s"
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


def predecessor_descent(res: SimulationResult) -> ClaimResult:
    """The predecessor's law [3] (clipped or not): ``dH/dt = sum_k <dH/dz_k, z_k'> <= 0`` in
    continuous time at every recorded sample (each is re-tessellated). ``value``: the largest
    ``dH/dt`` relative to ``sum_k |dH/dz_k| |z_k'|``; tolerance :data:`ROUND_RTOL`.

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
    for i in range(len(res.t)):
        if not (np.all(np.isfinite(res.u[i])) and np.all(np.isfinite(res.z[i]))):
            continue
        grad = coverage_cost_gradient(tessellate(res.z[i], s.region, s.density))
        zdot = agent_model(res.agent).centre_velocity(res.pose[i], s.v, s.omega0, res.u[i])
        scale = float(np.sum(np.linalg.norm(grad, axis=1) * np.linalg.norm(zdot, axis=1))) + 1e-300
        vals[i] = float(np.sum(grad * zdot)) / scale
    bad = vals > ROUND_RTOL
    i = int(np.argmax(vals))
    return ClaimResult("predecessor_descent", not bad.any(), float(vals[i]),
                       f"largest continuous-time dH/dt {vals[i]:.3g} (relative) at t={res.t[i]:.6g} s", _first(bad))


def distributedness(u_before: NDArray[np.float64], u_after: NDArray[np.float64], k: int,
                    moved: NDArray[np.int_]) -> ClaimResult:
    """III-B: agent ``k``'s input is unchanged (:data:`DIST_RTOL`) when only the agents
    ``moved`` (all beyond k's two-hop neighbourhood, which did not change) moved.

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
                       "outside its two-hop neighbourhood moved")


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


def liveness(res: SimulationResult) -> ClaimResult:
    """Progress towards a CVT within the run's horizon (the paper's III-C, made checkable).

    The paper claims ``z_k -> C_k`` as ``t -> inf`` (via ``V -> 0``); a bounded run cannot
    show a limit, so the claim checked is: at some sample in the last ``LIVENESS_TAIL`` of
    the run, ``V <= LIVENESS_FACTOR V(0)``, or the configuration is already near a CVT
    (:func:`centroid_error` ``E <= LIVENESS_FLOOR``, i.e. every centre within 10% of a mean
    cell radius of its centroid, where chattering keeps ``V`` from falling further).
    ``value`` is the best tail ``V / (LIVENESS_FACTOR V(0))`` (``> 1``: no progress), or 0
    when the floor is reached.

    Why these thresholds: on the scenario suite at a quarter of its horizons
    (``verify --quick``) the reference sign law ends with ``V / V(0)`` at most 0.45 (its
    slowest scenario, random-9), the authors' sigmoid with ``eps = 2`` (2000 times smoother
    than the registered reference, and much slower) at most 0.61 (random-15), Lloyd far
    lower (checked by ``tests/test_verification.py``); over the full horizons they end
    lower still. Asking for a fall of only 25%, best of the last tenth of the run, leaves
    honest controllers slower than the reference room to pass.

    What it shows: progress towards a CVT within each run's horizon, on every scenario
    checked; a controller that never moves the centres keeps ``V(t) = V(0)`` and fails on
    every scenario that does not start converged.

    What it cannot show: convergence itself (only progress within the horizon), that the
    limit is a CVT rather than some other configuration, or anything for initial states
    outside the suite; a controller that makes a quarter of the progress and then stalls
    passes.

    Examples
    --------
    A controller that holds ``u = w0`` never moves the centres, so ``V`` stays at ``V(0)``:

    >>> from coverage_ctrl import scenarios, simulate
    >>> from coverage_ctrl.control.controllers import Controller
    >>> class Idle(Controller):
    ...     name = "idle"
    ...
    ...     def inputs(self, obs):
    ...         return obs.omega0
    >>> r = liveness(simulate(scenarios.paper(), Idle(), dt=0.05, duration=2.0))
    >>> r.ok, round(r.value, 6), r.sample
    (False, 1.333333, 40)
    """
    V = np.asarray(res.V)
    E = centroid_error(res)
    fin = np.isfinite(V) & np.isfinite(E)
    if fin.sum() < 2 or not np.isfinite(V[0]):
        return ClaimResult("liveness", False, float("inf"), f"no progress measurable: {res.status}")
    t, V, E = res.t[fin], V[fin], E[fin]
    start = int(np.floor((1 - LIVENESS_TAIL) * (len(V) - 1)))
    j = start + int(np.argmin(V[start:]))
    e_best = float(np.min(E[start:]))
    ratio = float(V[j] / V[0]) if V[0] > 0 else 0.0
    value = 0.0 if e_best <= LIVENESS_FLOOR else ratio / LIVENESS_FACTOR
    detail = (f"V went {V[0]:.6g} -> {V[j]:.6g} ({ratio:.3g} x, best in the last {100 * LIVENESS_TAIL:.0f}% of "
              f"{t[-1]:.6g} s; needs <= {LIVENESS_FACTOR:g} x); max |z_k - C_k| / cell radius "
              f"{E[0]:.3g} -> {e_best:.3g} (converged below {LIVENESS_FLOOR:g})")
    ok = value <= 1.0
    return ClaimResult("liveness", ok, value, detail, None if ok else int(len(res.t) - 1))
