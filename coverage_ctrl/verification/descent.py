"""The baselines' descent claims: Lloyd's ``H`` never increases (``gain dt <= 1``), and the
predecessor's law [3] (clipped or not) has ``dH/dt <= 0`` in continuous time at every
sample. The claims and their tolerances are :func:`coverage_ctrl.analysis.claims.lloyd_descent` and
:func:`coverage_ctrl.analysis.claims.predecessor_descent`; the cases are :mod:`~.trajectories`'.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._common.validation import is_real
from ..analysis import claims as C
from ..control.declared import Claim, declared_claims
from ..control.dynamics import agent_model
from ..simulation.run import simulate
from .core import Outcome, Property, Subject, combine, declares, is_unicycle, safe_dt
from .trajectories import TrajectoryCase, failed_run, run, same_claims, trajectory_cases, with_dt

__all__ = ["LLOYD_DESCENT", "UNSATURATED_DESCENT", "check_lloyd_descent", "check_unsaturated_descent"]


def check_lloyd_descent(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.analysis.claims.lloyd_descent` and the state constraint with ``gain dt <= 1``
    (a step is then a convex combination of ``z`` and ``C``).

    Examples
    --------
    >>> from coverage_ctrl import LloydIntegrator
    >>> from coverage_ctrl import scenarios
    >>> from coverage_ctrl.verification.trajectories import TrajectoryCase
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> out = check_lloyd_descent(Subject("lloyd", controller=lambda: LloydIntegrator(1.0)), case)
    >>> out.ok, bool(out.value <= 0), out.detail.endswith("run with dt=0.5 s (0.5 x 1/gain (gain=1))")
    (True, True, True)
    """
    gain = getattr(subject.make_controller(case.scenario, case.scenario.dt), "gain", None)
    if is_real(gain) and np.isfinite(gain) and gain > 0:  # a Lloyd gain (1/s): steps with gain dt <= 1
        dt, unit = case.dt_fraction / float(gain), f"1/gain (gain={float(gain):.6g})"
    else:  # no usable gain (found: None or 0 crashed the verifier): the property's step
        dt, unit = case.dt_fraction * safe_dt(case.scenario), "safe_dt"
    ctl = subject.make_controller(case.scenario, dt)
    same_claims(subject, ctl, case.scenario)
    res = simulate(case.scenario, ctl, dt=dt, duration=case.steps * dt)
    # the state constraint only where it is declared: robotarium-lloyd's robots may be l outside, and blaming
    # that on H's descent would be a false FAIL of h_descent
    inside = [C.state_constraint(res)] if Claim.REGION_INVARIANCE in declared_claims(ctl) else []
    return with_dt(combine([C.lloyd_descent(res), *inside, *failed_run(res)]), case, dt, unit)


def check_unsaturated_descent(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.analysis.claims.predecessor_descent` at every sample of a short run.

    Examples
    --------
    >>> from coverage_ctrl import UnsaturatedUnicycle
    >>> from coverage_ctrl import scenarios
    >>> from coverage_ctrl.verification.trajectories import TrajectoryCase
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> out = check_unsaturated_descent(Subject("unsaturated", controller=lambda: UnsaturatedUnicycle(1e-3)), case)
    >>> out.ok, bool(out.value <= 0)
    (True, True)
    """
    dt = case.dt_fraction * safe_dt(case.scenario)
    res = run(subject, replace(case, steps=min(case.steps, 10)), dt)
    return with_dt(combine([C.predecessor_descent(res), *failed_run(res)]), case, dt, "safe_dt")


def _integrator(subject: Subject) -> bool:
    """A controller whose centres move as commanded (integrators, look-ahead points) that declares H's descent."""
    return declares(subject, Claim.H_DESCENT) and agent_model(subject.agent()).steers_centre


def _predecessor(subject: Subject) -> bool:
    """A constant-speed unicycle controller that declares H's descent (in continuous time); not one whose centres
    move as commanded (differential drives' look-ahead points: ``lloyd_descent`` holds those to a descent per
    step; dH/dt at the samples was negative by construction for them, a vacuous check)."""
    return (is_unicycle(subject) and not agent_model(subject.agent()).steers_centre
            and declares(subject, Claim.H_DESCENT))


LLOYD_DESCENT = Property(
    "lloyd_descent", "a law of integrators or look-ahead points that declares H's descent (Lloyd, gain dt <= 1) "
    "never raises H",
    "largest rise of H / H(0)",
    trajectory_cases(max_agents=8), check_lloyd_descent, _integrator, cost=0.5)
UNSATURATED_DESCENT = Property(
    "unsaturated_descent", "a unicycle law that declares H's descent (the predecessor's, clipped or not) has "
    "dH/dt <= 0 in continuous time at every sample", "dH/dt / scale", trajectory_cases(max_agents=16),
    check_unsaturated_descent, _predecessor, cost=0.5)
