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
from .core import Outcome, Property, Subject, combine, is_unicycle, local_safe_dt
from .trajectories import TrajectoryCase, run, trajectory_cases, with_dt

__all__ = ["BLF_INVARIANCE", "check_blf_invariance"]


def check_blf_invariance(subject: Subject, case: TrajectoryCase) -> Outcome:
    """The state constraint, BLF descent (``V_dot <= 0``, ``V <= V(0) + V_tol``) and, for a
    bounded controller, the input bound, at every sample of a run with ``dt`` up to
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
    results = [C.state_constraint(res), C.blf_descent(res)]
    if getattr(subject.make_controller(case.scenario, dt), "bounded", True):
        results.append(C.input_bound(res))
    return with_dt(combine(results), case, dt, "local_safe_dt")


BLF_INVARIANCE = Property(
    "blf_invariance", "centres stay inside, V <= V(0) + V_tol, V_dot <= 0 (and |u| <= w_max "
    "if bounded) at every sample (dt <= local_safe_dt)", "worst relative excess",
    trajectory_cases(), check_blf_invariance, is_unicycle, cost=1.0)
