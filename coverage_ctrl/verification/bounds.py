"""The input bound (eq. 16): ``|u_k| <= w_max_k`` at every recorded sample of runs from hard
states (next to edges and vertices, up to 64 agents, up to 640 steps), with ``dt`` up to
:func:`~.core.safe_dt` (the bound is claimed for any ``dt``). The claim and its tolerance
are :func:`coverage_ctrl.analysis.claims.input_bound` and :data:`coverage_ctrl.analysis.claims.INPUT_RTOL`;
the cases are :mod:`~.trajectories`'.
"""

from __future__ import annotations

from typing import Any

from ..analysis import claims as C
from ..control.declared import Claim
from .core import Outcome, Property, Subject, combine, declares, safe_dt
from .trajectories import TrajectoryCase, failed_run, run, trajectory_cases, with_dt

__all__ = ["INPUT_BOUNDS", "check_input_bounds", "is_bounded"]


def check_input_bounds(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.analysis.claims.input_bound` along a run with ``dt`` up to :func:`~.core.safe_dt`
    (the bound is claimed for any ``dt``); the run may end early if a centre leaves.

    Examples
    --------
    >>> from coverage_ctrl import BLFController
    >>> from coverage_ctrl import scenarios
    >>> from coverage_ctrl.verification.trajectories import TrajectoryCase
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> out = check_input_bounds(Subject("blf", controller=BLFController), case)
    >>> out.ok, bool(out.value <= 1), out.detail.endswith("(0.5 x safe_dt)")
    (True, True, True)
    """
    dt = case.dt_fraction * safe_dt(case.scenario)
    res = run(subject, case, dt)
    return with_dt(combine([C.input_bound(res), _slack_target(res), *failed_run(res)]), case, dt, "safe_dt")


def _slack_target(res: Any) -> C.ClaimResult:
    """The smallest slack, as a search target only (the state constraint is not claimed here)."""
    st_ = C.state_constraint(res)
    return C.ClaimResult("smallest slack", True, st_.value, st_.detail, targets=st_.targets)


def is_bounded(subject: Subject) -> bool:
    """Controllers that declare an input bound (:attr:`Claim.INPUT_BOUND <coverage_ctrl.control.declared.Claim>`).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, UnsaturatedUnicycle
    >>> is_bounded(Subject("blf", controller=BLFController))
    True
    >>> is_bounded(Subject("unsaturated", controller=lambda: UnsaturatedUnicycle(1e-3))), is_bounded(Subject("math"))
    (False, False)
    """
    return declares(subject, Claim.INPUT_BOUND)


INPUT_BOUNDS = Property(
    "input_bounds", "|u_k| <= its declared bound at every recorded sample of runs from hard states "
    "(next to edges and vertices, up to 64 agents, up to 640 steps)", "max |u| / bound",
    trajectory_cases(long_runs=True), check_input_bounds, is_bounded, cost=0.75)
