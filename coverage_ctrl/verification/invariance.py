"""The state constraint (III-D) and BLF descent (eq. 14 under sampling): centres stay inside,
``V_dot <= 0`` and ``V <= V(0) + V_tol`` (and, for a bounded controller, ``|u| <= w_max``) at
every sample of runs with ``dt`` up to :func:`~.core.local_safe_dt` (no centre moves more
than 1% of the smaller of the inradius, the smallest initial slack and the closest two
centres in one step). The claims and their tolerances are
:func:`coverage_ctrl.analysis.claims.state_constraint`, :func:`coverage_ctrl.analysis.claims.blf_descent` and
:func:`coverage_ctrl.analysis.claims.input_bound`; the cases are :mod:`~.trajectories`'.
"""

from __future__ import annotations

from ..analysis import claims as C
from ..control.declared import Claim, declared_claims
from .core import Outcome, Property, Subject, combine, declares, local_safe_dt
from .driver import ControllerError
from .trajectories import TrajectoryCase, failed_run, run, trajectory_cases, with_dt

__all__ = ["BLF_INVARIANCE", "check_blf_invariance"]


def check_blf_invariance(subject: Subject, case: TrajectoryCase) -> Outcome:
    """Of the claims the controller declares: the state constraint, BLF descent (``V_dot <= 0``,
    ``V <= V(0) + V_tol``) and the input bound, at every sample of a run with ``dt`` up to
    :func:`~.core.local_safe_dt`.

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> from coverage_ctrl import scenarios
    >>> from coverage_ctrl.verification.trajectories import TrajectoryCase
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> out = check_blf_invariance(Subject("blf", controller=BLFController), case)
    >>> out.ok, out.detail.startswith("state_constraint: "), out.detail.endswith("(0.5 x local_safe_dt)")
    (True, True, True)
    """
    dt = case.dt_fraction * local_safe_dt(case.scenario)
    res = run(subject, case, dt)
    claims = declared_claims(subject.make_controller(case.scenario, dt))
    results = [check(res) for claim, check in ((Claim.REGION_INVARIANCE, C.state_constraint),
                                               (Claim.V_DESCENT, C.blf_descent), (Claim.INPUT_BOUND, C.input_bound))
               if claim in claims]
    if not results:  # the property applies by the probe scenario's declaration: this one declares otherwise
        raise ControllerError(f"it declares {sorted(map(str, claims))} on {case.scenario.name}, none of the claims "
                              "it declared on the paper scenario that this property checks: a controller's claims "
                              "must not depend on the scenario", "invalid output")
    return with_dt(combine([*results, *failed_run(res)]), case, dt, "local_safe_dt")


def _claims_invariance(subject: Subject) -> bool:
    return declares(subject, Claim.REGION_INVARIANCE, Claim.V_DESCENT)


BLF_INVARIANCE = Property(
    "blf_invariance", "of the declared claims: centres stay inside, V <= V(0) + V_tol and V_dot <= 0, "
    "|u| <= its bound, at every sample (dt <= local_safe_dt)", "worst relative excess",
    trajectory_cases(), check_blf_invariance, _claims_invariance, cost=1.0)
