"""The robots' separation: every two robots (their positions, not the centres) at least the declared distance
``r`` apart at every recorded sample of runs that start in the separated set, with ``dt`` up to
:func:`~.core.local_safe_dt`.

The starts are built from the trajectory cases (:mod:`~.trajectories`): each scenario gets the largest
``safety_radius`` ``r`` for which its centres are ``r + o_i + o_j`` apart and ``r / 2 + o_k`` from every
wall, times ``1 - delta`` (``delta`` drawn in [1e-3, 0.2]; ``o_k = v_k / |omega0_k|``, the distance from a
robot to its centre for unicycles and differential drives), its speeds scaled down where the orbits do
not fit. So every robot starts ``r`` from every other and ``r / 2`` inside, one pair or one wall at the
edge of that set: the states where a certificate has least room. A run the controller cannot continue
(``controller_failed``) from such a start fails the property: a claim made from this set must be kept
from it. The claim and its tolerance are :func:`coverage_ctrl.analysis.claims.separation` and
:data:`coverage_ctrl.analysis.claims.SEPARATION_RTOL`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import strategies as st

from ..analysis import claims as C
from ..control.declared import Claim
from ..control.dynamics import poses_from_centers
from ..control.problem import Scenario
from ._strategy_args import check_integer, validated
from .core import Outcome, Property, Subject, combine, declares, local_safe_dt
from .trajectories import TrajectoryCase, failed_run, run, trajectory_cases, with_dt

__all__ = ["SEPARATION", "check_separation", "separated_start", "separation_cases"]


def separated_start(scenario: Scenario, delta: float) -> Scenario | None:
    """``scenario`` with the largest ``safety_radius`` its start keeps (times ``1 - delta``), its speeds scaled
    down where the orbits do not fit; ``None`` if no ``r > 0`` fits (coincident or wall-hugging centres).

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> s = separated_start(scenarios.robotarium(6, seed=0), 0.01)
    >>> round(s.safety_radius, 4), s.name
    (0.3124, 'robotarium-6-seed0-separated')
    """
    z, n = scenario.z0, scenario.n
    if n < 2:
        return None
    off = scenario.v / np.abs(scenario.omega0)
    i, j = np.triu_indices(n, 1)
    gap = np.linalg.norm(z[i] - z[j], axis=1)
    slack = scenario.region.slack(z).min(axis=1)
    fit = min(float(np.min(gap / (off[i] + off[j]))), float(np.min(slack / off)))  # offsets that fit at all
    scale = min(1.0, 0.5 * fit)
    off = off * scale
    r = (1.0 - delta) * min(float(np.min(gap - off[i] - off[j])), 2.0 * float(np.min(slack - off)))
    if not (np.isfinite(r) and r > 0):
        return None
    v = scenario.v * scale
    return replace(scenario, pose0=poses_from_centers(z, scenario.pose0[:, 2], v, scenario.omega0), v=v,
                   safety_radius=r, name=f"{scenario.name}-separated")


def _separation_args(*, max_agents: int) -> None:
    check_integer("max_agents", max_agents, min_value=2)


@validated(_separation_args)
@st.composite
def separation_cases(draw: st.DrawFn, *, max_agents: int = 24) -> TrajectoryCase:
    """A :func:`~.trajectories.trajectory_cases` case made a separated start (:func:`separated_start`) of 2 to
    ``max_agents`` robots. Shrinks as the trajectory cases do, and ``delta`` towards 1e-3 (the edge).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = separation_cases(max_agents=6).example()
    >>> 2 <= case.scenario.n <= 6, case.scenario.safety_radius > 0
    (True, True)
    """
    case = draw(trajectory_cases(max_agents=max_agents))
    delta = draw(st.floats(1e-3, 0.2))
    start = separated_start(case.scenario, delta) if case.scenario.n >= 2 else None
    if start is None:
        draw(st.nothing())
    return replace(case, scenario=start)


def check_separation(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.analysis.claims.separation` along a run from a separated start, ``dt`` up to
    :func:`~.core.local_safe_dt`; a run that ends ``controller_failed`` fails.

    Examples
    --------
    >>> from coverage_ctrl import RobotariumLloydBC, scenarios
    >>> case = TrajectoryCase(separated_start(scenarios.robotarium(6, seed=0), 0.01), dt_fraction=0.5, steps=10)
    >>> out = check_separation(Subject("bc", controller=RobotariumLloydBC), case)
    >>> out.ok, out.detail.startswith("separation: closest robots")
    (True, True)
    """
    dt = case.dt_fraction * local_safe_dt(case.scenario)
    res = run(subject, case, dt)
    return with_dt(combine([C.separation(res), *failed_run(res)]), case, dt, "local_safe_dt")


def _declares_separation(subject: Subject) -> bool:
    return declares(subject, Claim.SEPARATION)


SEPARATION = Property(
    "separation", "every two robots at least the declared separation apart at every sample of runs from "
    "separated starts (one pair or wall at the edge)", "r / closest distance",
    separation_cases(), check_separation, _declares_separation, cost=1.0)
