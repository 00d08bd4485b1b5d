"""The tracking claim (Lee et al. 2015, Thm. 1) as a pointwise law: at a drawn state ``z`` and time ``t`` of a
drawn moving density, the closed loop's ``e = z - C(z, t)`` obeys ``e' = -kappa e``.

``e'`` is measured, not computed from the harness's Jacobian: a central difference of ``e`` along the
centres' velocity under the controller's input (``z'``: the input itself for integrators, the look-ahead
points' velocity for differential drives), ``(e(z + h z', t + h) - e(z - h z', t - h)) / 2h``, at ``h``
and ``h / 2`` combined by Richardson extrapolation (the error is ``O(h^4)``), with ``h`` = :data:`FD_STEP`
times the shorter of ``1 / kappa`` and the time the fastest centre takes to cross the region. The residual
``|e' + kappa e|`` (largest over agents) is judged against ``kappa max|e_k| + max|dC_k/dt|`` and fails above
:data:`TRACKING_FD_RTOL`.

What it shows: the continuous-time law of the tracking claim at every judged state, whatever the density's
motion (drifting, circling, spreading and shrinking bumps: :func:`~.strategies.moving_densities`); a law that
drops or mis-signs ``dC/dt`` (the mutant ``tvd-c-without-dc-dt``) or mis-weights the Jacobian fails. What it
cannot show: the decay along sampled runs (the held input's remainder; the tracking claim on runs,
:func:`coverage_ctrl.analysis.claims.tracking`, judges that), or anything at states where ``I - dC/dz`` has a
condition number above :data:`COND_JUDGED` (the claim's own hypothesis is that it is invertible; those states are
rejected as no evidence, counted as such; a controller that refuses a state judged well-conditioned fails).

Measured (300 random cases, ``tvd-c``): residuals at most 1.4e-7 of the scale; the mutant's median 0.16.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from .._common.errors import ControllerFailure
from ..control.declared import Claim, declared_tracking_rate
from ..control.dynamics import agent_model
from ..control.problem import Scenario
from ..geometry.moving import density_at
from ..geometry.tessellation import tessellate
from ._strategy_args import check_integer, validated
from .core import Outcome, Property, Subject, declares, describe, observe
from .driver import ControllerError
from .strategies import MAX_SHRINK, moving_densities, scenarios

__all__ = ["COND_JUDGED", "FD_STEP", "TRACKING", "TRACKING_FD_RTOL", "TrackingCase", "check_tracking",
           "tracking_cases"]

#: ``h`` of the central differences, as a fraction of the closed loop's time scale.
FD_STEP = 1e-5
#: The largest residual ``|e' + kappa e|`` over ``kappa max|e| + max|dC/dt|`` that passes: 70 times the largest
#: seen on 300 random cases of ``tvd-c`` (1.4e-7), 1e4 times below the mutant's median.
TRACKING_FD_RTOL = 1e-5
#: States where ``I - dC/dz`` has a larger condition number are not judged (the claim assumes it invertible; at
#: a fold the central differences are not resolved either).
COND_JUDGED = 1e4


@dataclass(frozen=True, eq=False)
class TrackingCase:
    """A state of a scenario whose density moves, observed at time ``t`` (s).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> case = TrackingCase(scenarios.moving_gaussian(), t=1.0)
    >>> case.scenario.n, case.describe().endswith("t=1")
    (6, True)
    """

    scenario: Scenario
    t: float

    def describe(self) -> str:
        """A reproducible description (for counterexample reports)."""
        return f"{describe(self.scenario)}, t={self.t:.17g}"


def _tracking_args(*, max_agents: int) -> None:
    check_integer("max_agents", max_agents, min_value=1)


@validated(_tracking_args)
@st.composite
def tracking_cases(draw: st.DrawFn, *, max_agents: int = 8) -> TrackingCase:
    """A random scenario (:func:`~.strategies.scenarios`) given a moving density
    (:func:`~.strategies.moving_densities`), observed at ``t`` in [0.1, 4] s (the density lives beyond 5 s).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = tracking_cases(max_agents=4).example()
    >>> 1 <= case.scenario.n <= 4, 0.1 <= case.t <= 4.0
    (True, True)
    """
    s = draw(scenarios(max_agents=max_agents))
    density = draw(moving_densities(s.region))
    horizon = 0.9 / MAX_SHRINK  # within every drawn density's life
    return TrackingCase(replace(s, density=density, duration=horizon), draw(st.floats(0.1, 4.0)))


def _error(scenario: Scenario, z: NDArray[np.float64], t: float) -> NDArray[np.float64]:
    return z - tessellate(z, scenario.region, density_at(scenario.density, t)).centroid


def check_tracking(subject: Subject, case: TrackingCase) -> Outcome:
    """``|e' + kappa e|`` at the case's state, ``e'`` by central differences along the controller's velocity
    (module docstring); ``kappa`` the declared ``tracking_rate``.

    Raises
    ------
    ValueError
        The state is not judged (``I - dC/dz`` ill-conditioned, or a shifted state cannot be tessellated):
        :func:`~.core.evaluate` rejects it as no evidence.

    Examples
    --------
    >>> from coverage_ctrl import TVDCentralised, scenarios
    >>> from coverage_ctrl.verification.mutants import WithoutFeedForward
    >>> case = TrackingCase(scenarios.moving_gaussian(), t=1.0)
    >>> good = check_tracking(Subject("tvd-c", controller=TVDCentralised), case)
    >>> bad = check_tracking(Subject("mutant", controller=WithoutFeedForward), case)
    >>> good.ok, bool(good.value < 1e-6), bad.ok, bool(bad.value > 0.1)
    (True, True, False, True)
    """
    s, t = case.scenario, case.t
    ctl = subject.make_controller(s, s.dt)
    try:
        kappa = declared_tracking_rate(ctl, s)
    except ValueError as exc:  # a broken declaration is the controller's error, never a rejected example
        raise ControllerError(str(exc), "invalid output") from exc
    obs = observe(s, subject, t=t, dt=s.dt)
    A = np.eye(2 * s.n) - obs.jacobian.to_matrix()
    cond = float(np.linalg.cond(A))
    if not cond <= COND_JUDGED:
        raise ValueError(f"I - dC/dz has condition number {cond:.3g} (above {COND_JUDGED:g}): not judged")
    try:
        u = np.asarray(ctl.inputs(obs), dtype=float)
    except ControllerFailure as exc:
        return Outcome(False, float("inf"), f"tracking: the controller refused a state where I - dC/dz has "
                       f"condition number {cond:.3g}: {exc}")
    zdot = agent_model(subject.agent()).centre_velocity(obs.pose, s.v, s.omega0, u)  # look-ahead points too
    speed = float(np.linalg.norm(zdot, axis=1).max())
    h = FD_STEP * min(1.0 / kappa, s.region.diameter / speed if speed > 0 else np.inf)

    def rate(step: float) -> NDArray[np.float64]:
        return (_error(s, obs.z + step * zdot, t + step) - _error(s, obs.z - step * zdot, t - step)) / (2 * step)

    de = (4 * rate(h / 2) - rate(h)) / 3  # Richardson: the h^2 terms cancel
    e = obs.z - obs.centroid
    scale = kappa * float(np.linalg.norm(e, axis=1).max()) + float(
        np.linalg.norm(obs.centroid_rate.centroid_rate, axis=1).max())
    res = np.linalg.norm(de + kappa * e, axis=1)
    k = int(np.argmax(res))
    value = float(res[k] / scale) if scale > 0 else float(res[k] > 0) * np.inf
    ok = bool(value <= TRACKING_FD_RTOL)
    return Outcome(ok, value, f"tracking: |e' + kappa e| / (kappa max|e| + max|dC/dt|) = {value:.3g} (needs <= "
                   f"{TRACKING_FD_RTOL:g}) at agent {k}, t={t:.6g} s, kappa={kappa:.6g} 1/s, condition number of "
                   f"I - dC/dz {cond:.3g}; e' by central differences over h={h:.3g} s and h/2",
                   {"tracking residual": value})


def _declares_tracking(subject: Subject) -> bool:
    return declares(subject, Claim.TRACKING)


TRACKING = Property(
    "tracking", "e = z - C(z, t) obeys e' = -kappa e at random states of random moving densities (e' by central "
    "differences along the controller's velocity; states where I - dC/dz is ill-conditioned not judged)",
    "|e' + kappa e| / scale", tracking_cases(), check_tracking, _declares_tracking, cost=0.5)
