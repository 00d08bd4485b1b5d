"""The tracking claim (Lee et al. 2015, Thm. 1) as the closed loop's law along short runs: at every recorded
state ``z_k`` (time ``t_k``) of a run on a drawn moving density, ``e = z - C(z, t)`` obeys ``e' = -kappa e``
under the controller's input.

``e'`` is measured, not computed from the harness's Jacobian: a central difference of ``e`` along the centres'
velocity under the recorded input (``z'``: the input itself for integrators, the look-ahead points' velocity for
differential drives), ``(e(z + h z', t + h) - e(z - h z', t - h)) / 2h``, at ``h`` and ``h / 2`` combined by
Richardson extrapolation (the error is ``O(h^4)``), with ``h`` = :data:`FD_STEP` times the shortest of ``1 /
kappa``, the time the fastest centre takes to cross the region, the time the fastest centroid drift takes to,
and the shortest ``M_k / |dM_k/dt|``. The residual ``|e' + kappa e|`` (largest over agents) is judged against
``kappa max|e_k| + max|dC_k/dt|`` and fails above :data:`TRACKING_FD_RTOL`.

Runs, not single states (found by an attack: laws that reused their first ``dC/dt`` or Jacobian, or dropped
``dC/dt`` before ``t = 0.1`` s, passed a check of one fresh call at a drawn time): each case is a run of 1 to
:data:`MAX_STEPS` steps of ``dt = dt_fraction / kappa`` from ``t = 0``, checked at every recorded state, so the
same controller instance is judged at successive states and times. The run goes through
:func:`~coverage_ctrl.simulate` (the controller's ``validate`` and ``start_outside`` refuse what they refuse).

What it shows: the continuous-time law at every judged state, whatever the density's motion (drifting,
circling, spreading and shrinking bumps: :func:`~.strategies.moving_densities`); a law that drops, scales or
mis-signs ``dC/dt`` (the mutant ``tvd-c-without-dc-dt``), mis-weights the Jacobian or reuses stale terms fails.
What it cannot show: the decay along sampled runs (the held input's remainder; the tracking claim on runs,
:func:`coverage_ctrl.analysis.claims.tracking`, judges that); anything after the runs' horizon; anything at states
not judged: where ``I - dC/dz`` has a condition number above :data:`COND_JUDGED` (the claim's own hypothesis is
that it is invertible), and where ``kappa max|e| + max|dC/dt|`` is below :data:`SCALE_JUDGED` ``kappa D`` (at a
tracked equilibrium there is nothing to measure but the differences' noise: found by an attack, states with
``|e| / D = 3e-17`` failed on it). A run that ends ``controller_failed`` at a state judged well-conditioned fails.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from ..control.declared import Claim, declared_tracking_rate
from ..control.dynamics import agent_model, poses_from_centers
from ..control.problem import Scenario
from ..geometry.jacobian import centroid_jacobian
from ..geometry.moving import centroid_rate, density_at
from ..geometry.tessellation import tessellate
from ..simulation.outcome import StatusCode
from ._strategy_args import check_integer, validated
from .core import Outcome, Property, Subject, declares
from .driver import ControllerError
from .strategies import MAX_SHRINK, moving_densities, scenarios
from .trajectories import TrajectoryCase, run

__all__ = ["COND_JUDGED", "FD_STEP", "MAX_STEPS", "RESOLVED_ULPS", "SCALE_JUDGED", "TRACKING", "TRACKING_FD_RTOL",
           "check_tracking", "tracking_cases"]

#: ``h`` of the central differences, as a fraction of the closed loop's time scale.
FD_STEP = 1e-5
#: The largest residual ``|e' + kappa e|`` over ``kappa max|e| + max|dC/dt|`` that passes: 250 times the largest
#: seen on 1 965 judged states of 250 random runs of ``tvd-c`` (3.9e-8), 1e4 times below the mutant's median.
TRACKING_FD_RTOL = 1e-5
#: States where ``I - dC/dz`` has a larger condition number are not judged (the claim assumes it invertible; at
#: a fold the central differences are not resolved either).
COND_JUDGED = 1e4
#: States where ``kappa max|e| + max|dC/dt|`` is below this fraction of ``kappa D`` are not judged.
SCALE_JUDGED = 1e-4
#: The longest run of a case (steps).
MAX_STEPS = 40
#: A state whose displacement ``h max|z'|`` is within this many ulps of its coordinates (``eps (max|z| + D)``) is
#: not judged: there the rounding of the shifted centres, not the law, sets the differences (found by an attack:
#: the correct law failed at 5e-5 in a scenario shifted to (5e5, 5e6)).
RESOLVED_ULPS = 1e7


def _tracking_args(*, max_agents: int) -> None:
    check_integer("max_agents", max_agents, min_value=1)


@validated(_tracking_args)
@st.composite
def tracking_cases(draw: st.DrawFn, *, max_agents: int = 16) -> TrajectoryCase:
    """A :class:`~.trajectories.TrajectoryCase`: a random scenario (:func:`~.strategies.scenarios`, up to 8 agents
    or 9 to ``max_agents``) given a moving density (:func:`~.strategies.moving_densities`), in half the cases
    started near a centroidal tessellation of its density at ``t = 0`` (5 to 60 Lloyd steps, then moved up to 5%
    of the inradius); ``dt_fraction`` in [0.02, 0.5] and 1 to :data:`MAX_STEPS` steps (runs reach up to 20 time
    constants or the 4.5 s duration, whichever is shorter; every drawn density lives beyond 5 s).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = tracking_cases(max_agents=4).example()
    >>> 1 <= case.scenario.n <= 4, 1 <= case.steps <= MAX_STEPS, 0.02 <= case.dt_fraction <= 0.5
    (True, True, True)
    """
    s = draw(st.one_of(scenarios(max_agents=min(8, max_agents)),
                       scenarios(min_agents=min(9, max_agents), max_agents=max_agents)))  # found: wrong for N >= 9
    density = draw(moving_densities(s.region))
    scenario = replace(s, density=density, duration=0.9 / MAX_SHRINK)  # within every drawn density's life
    if draw(st.booleans()):  # near the tracked state (found: a law wrong only once |e| < 2% of D passed)
        z = scenario.z0
        snap = density.at(0.0)
        for _ in range(draw(st.integers(5, 60))):
            z = tessellate(z, s.region, snap).centroid
        moved = z + draw(st.floats(0.0, 0.05)) * s.region.inradius * np.cos(np.arange(2 * len(z))).reshape(-1, 2)
        z = np.where(s.region.contains(moved)[:, None], moved, z)
        try:
            scenario = replace(scenario, pose0=poses_from_centers(z, scenario.pose0[:, 2], s.v, s.omega0))
        except ValueError:  # a centre placed on the boundary by the pose round trip
            draw(st.nothing())
    return TrajectoryCase(scenario, draw(st.floats(0.02, 0.5)), draw(st.integers(1, MAX_STEPS)))


def _error(scenario: Scenario, z: NDArray[np.float64], t: float) -> NDArray[np.float64]:
    return z - tessellate(z, scenario.region, density_at(scenario.density, t)).centroid


def _condition(tess: Any) -> float:
    """The condition number (2-norm) of ``I - dC/dz`` at ``tess``."""
    return float(np.linalg.cond(np.eye(2 * tess.n) - centroid_jacobian(tess).to_matrix()))


class _Judged(NamedTuple):
    """One recorded state's verdict: the residual over the scale, its agent, the condition number of I - dC/dz and h."""

    value: float
    agent: int
    cond: float
    h: float


def _judge(s: Scenario, model: Any, pose: NDArray[np.float64], z: NDArray[np.float64], u: NDArray[np.float64],
           t: float, kappa: float) -> _Judged | None:
    """The residual of ``e' = -kappa e`` at one state under the input ``u``; ``None`` where it is not judged."""
    tess = tessellate(z, s.region, density_at(s.density, t))
    cond = _condition(tess)
    rate = centroid_rate(tess, s.density, t)
    e = z - tess.centroid
    drift = float(np.linalg.norm(rate.centroid_rate, axis=1).max())
    D = s.region.diameter
    scale = kappa * float(np.linalg.norm(e, axis=1).max()) + drift
    if not (cond <= COND_JUDGED and scale >= SCALE_JUDGED * kappa * D):
        return None
    zdot = model.centre_velocity(pose, s.v, s.omega0, u)  # look-ahead points too
    speed = float(np.linalg.norm(zdot, axis=1).max())
    with np.errstate(divide="ignore"):
        mass_time = float(np.min(tess.mass / np.abs(rate.mass_rate)))
    h = FD_STEP * min(1.0 / kappa, D / speed if speed > 0 else np.inf, D / drift if drift > 0 else np.inf, mass_time)
    ulp = float(np.finfo(float).eps) * (float(np.abs(z).max()) + D)
    if not h * max(speed, drift) > RESOLVED_ULPS * ulp:
        return None

    def fd(step: float) -> NDArray[np.float64]:
        return (_error(s, z + step * zdot, t + step) - _error(s, z - step * zdot, t - step)) / (2 * step)

    try:
        de = (4 * fd(h / 2) - fd(h)) / 3  # Richardson: the h^2 terms cancel
    except ValueError:  # a shifted state cannot be tessellated (a centre on the boundary): not judged
        return None
    res = np.linalg.norm(de + kappa * e, axis=1)
    k = int(np.argmax(res))
    return _Judged(float(res[k] / scale), k, cond, h)


def check_tracking(subject: Subject, case: TrajectoryCase) -> Outcome:
    """``|e' + kappa e|`` at every recorded state of a run of ``case.steps`` steps of ``dt = dt_fraction`` times
    the shorter of ``1 / kappa`` and twice the scenario's duration over :data:`MAX_STEPS` (the longest cases
    reach the end of the duration),
    ``e'`` by central differences along the centres' velocity under the recorded input (module docstring);
    ``kappa`` the declared ``tracking_rate``.

    Raises
    ------
    ValueError
        No state of the run was judged (:func:`~.core.evaluate` rejects the case as no evidence).

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios
    >>> from coverage_ctrl.verification.mutants import WithoutFeedForward
    >>> case = TrajectoryCase(scenarios.moving_gaussian(), dt_fraction=0.1, steps=3)
    >>> good = check_tracking(Subject("tvd-c", controller=TVDCentralised), case)
    >>> bad = check_tracking(Subject("mutant", controller=WithoutFeedForward), case)
    >>> good.ok, bool(good.value < 1e-6), bad.ok, bool(bad.value > 0.1)
    (True, True, False, True)
    """
    s = case.scenario
    if not declares(subject, Claim.TRACKING):
        raise TypeError(f"check_tracking: {subject.name} does not declare {Claim.TRACKING.value!r}")

    def rate_of(ctl: Any) -> float:
        try:
            return declared_tracking_rate(ctl, s)
        except Exception as exc:  # a broken declaration is the controller's error, never a rejected example
            raise ControllerError(f"tracking_rate: {type(exc).__name__}: {exc}", "invalid output", exc) from exc

    dt = case.dt_fraction * min(1.0 / rate_of(subject.make_controller(s, s.dt)), 2.0 * s.duration / MAX_STEPS)
    res = run(subject, case, dt)
    # the rate the controller that ran declares (found by an attack: read off one made for another dt, a law
    # declaring its own kappa only for the scenario's dt passed, and an honest kappa = 0.1 / dt failed)
    kappa = rate_of(subject.make_controller(s, dt))
    model = agent_model(res.agent)
    worst: tuple[_Judged, int] | None = None
    judged = 0
    for k in range(len(res.t)):
        z, u = res.z[k], res.u[k]
        if not (np.isfinite(z).all() and np.isfinite(u).all() and s.region.contains(z).all()):
            continue
        verdict = _judge(s, model, res.pose[k], z, u, float(res.t[k]), kappa)
        if verdict is None:
            continue
        judged += 1
        if worst is None or not verdict.value <= worst[0].value:
            worst = (verdict, k)
    failed = _refused(res, s, kappa)
    if failed is not None:
        return failed
    if worst is None:
        raise ValueError(f"no state of the run ({len(res.t)} samples, {res.status}) was judged: I - dC/dz "
                         f"ill-conditioned (above {COND_JUDGED:g}) or nothing to measure (below {SCALE_JUDGED:g} "
                         "kappa D)")
    v, k = worst
    ok = bool(v.value <= TRACKING_FD_RTOL)  # NaN fails
    return Outcome(ok, v.value, f"tracking: |e' + kappa e| / (kappa max|e| + max|dC/dt|) = {v.value:.3g} (needs <= "
                   f"{TRACKING_FD_RTOL:g}) at agent {v.agent}, t={res.t[k]:.6g} s (sample {k}; {judged} of "
                   f"{len(res.t)} judged), kappa={kappa:.6g} 1/s, condition number of I - dC/dz {v.cond:.3g}; e' by "
                   f"central differences over h={v.h:.3g} s and h/2; run with dt={dt:.6g} s "
                   f"({case.dt_fraction:.6g} x min(1 / kappa, 2 duration / {MAX_STEPS}))",
                   {"tracking residual": v.value})


def _refused(res: Any, s: Scenario, kappa: float) -> Outcome | None:
    """A failing outcome if the run ended ``controller_failed`` at a state judged well-conditioned."""
    if res.status.code != StatusCode.CONTROLLER_FAILED:
        return None
    z, t = res.z[-1], float(res.t[-1])
    if not np.isfinite(z).all():
        return None
    cond = _condition(tessellate(z, s.region, density_at(s.density, t)))
    if not cond <= COND_JUDGED:
        return None  # the law's hypothesis fails there: it may refuse
    return Outcome(False, float("inf"), f"tracking: the controller refused a state where I - dC/dz has condition "
                   f"number {cond:.3g} (judged up to {COND_JUDGED:g}): {res.status}")


def _declares_tracking(subject: Subject) -> bool:
    return declares(subject, Claim.TRACKING)


TRACKING = Property(
    "tracking", "e = z - C(z, t) obeys e' = -kappa e at every state of short runs on random moving densities (e' "
    "by central differences along the centres' velocity; ill-conditioned I - dC/dz and tracked equilibria not "
    "judged)", "|e' + kappa e| / scale", tracking_cases(), check_tracking, _declares_tracking, cost=1.0)
