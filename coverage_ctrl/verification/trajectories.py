"""The trajectory cases shared by the claims checked along whole runs (:mod:`~.bounds`,
:mod:`~.invariance`, :mod:`~.descent`): the case type :class:`TrajectoryCase`, the
strategies that reach the hard states, and :func:`run`, which simulates a case.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from hypothesis import strategies as st

from .._common.errors import AgentError
from .._common.validation import check_positive, is_integer
from ..analysis import claims as C
from ..control.declared import declared_claims
from ..control.dynamics import poses_from_centers
from ..control.problem import Scenario
from ..simulation.run import StatusCode, simulate
from . import strategies as S
from ._strategy_args import check_integer, check_number, check_type, validated
from .core import Outcome, Subject, describe
from .degenerate import degenerate_configurations, skewed_regions
from .driver import ControllerError

__all__ = ["TrajectoryCase", "degenerate_scenarios", "failed_run", "run", "same_claims", "trajectory_cases",
           "with_dt"]


@dataclass(frozen=True, eq=False)
class TrajectoryCase:
    """A scenario simulated for ``steps`` steps of ``dt``, a fraction of the step each property
    derives (:func:`~.core.safe_dt`, :func:`~.core.local_safe_dt`, ``1 / gain``): the dt a run
    actually used is in its outcome's detail (:func:`with_dt`), not here.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> case.scenario.n, case.steps, case.describe().endswith("dt_fraction=0.5 (of the property's step), steps=10")
    (3, 10, True)
    """

    scenario: Scenario
    dt_fraction: float
    steps: int

    def __post_init__(self) -> None:  # found by an attack: steps=2.5, True or 0 and dt_fraction=inf were taken
        if not isinstance(self.scenario, Scenario):
            raise TypeError(f"scenario must be a Scenario; got {type(self.scenario).__name__}")
        if not (is_integer(self.steps) and self.steps >= 1):
            raise ValueError(f"steps must be an integer >= 1; got {self.steps!r}")
        check_positive("dt_fraction", self.dt_fraction)

    def describe(self) -> str:
        """A reproducible description (for counterexample reports)."""
        return (f"{describe(self.scenario)}, dt_fraction={self.dt_fraction:.6g} (of the property's step), "
                f"steps={self.steps}")


def with_dt(outcome: Outcome, case: TrajectoryCase, dt: float, basis: str) -> Outcome:
    """``outcome`` with the step the run used in its detail: ``dt=... s (fraction x basis)``.

    Parameters
    ----------
    outcome : Outcome
        The outcome of the run.
    case : TrajectoryCase
        The case run.
    dt : float
        The step the run used (s).
    basis : str
        What ``case.dt_fraction`` multiplied, e.g. ``"local_safe_dt"``.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> with_dt(Outcome(True, 0.0, "fine"), case, 0.05, "safe_dt").detail
    'fine; run with dt=0.05 s (0.5 x safe_dt)'
    """
    return replace(outcome, detail=f"{outcome.detail}; run with dt={dt:.6g} s ({case.dt_fraction:.6g} x {basis})")


def _degenerate_scenario_args(*, max_agents: int, max_offset: float) -> None:
    check_integer("max_agents", max_agents, min_value=1, max_value=10_000)
    check_number("max_offset", max_offset, min_value=0.0, max_value=1e12)


def _trajectory_args(*, max_agents: int, long_runs: bool) -> None:
    check_integer("max_agents", max_agents, min_value=1)
    check_type("long_runs", long_runs, bool)


@validated(_degenerate_scenario_args)
@st.composite
def degenerate_scenarios(draw: st.DrawFn, *, max_agents: int = 12, max_offset: float = 1e4) -> Scenario:
    """A scenario whose virtual centres start in a near-degenerate configuration (lined up,
    co-circular, a lattice, a cluster) in an ordinary or skewed region
    offset by up to ``max_offset`` times its scale (the simulation runs in global coordinates,
    so larger offsets cost the dynamics, not the geometry, its precision).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     s = degenerate_scenarios(max_agents=4).example()
    >>> isinstance(s, Scenario), 1 <= s.n <= 4, bool(s.region.contains(s.z0).all())
    (True, True, True)
    """
    region = draw(st.one_of(S.convex_regions(), skewed_regions(max_offset=max_offset)))
    # not "hugging": from a slack below one step's travel a sampled law cannot be held to the state
    # constraint at dt = safe_dt (the near-edge strategies scale dt to the slack instead)
    z = draw(degenerate_configurations(region, max_agents=max_agents,
                                       patterns=("collinear", "cocircular", "lattice", "cluster")))
    n = len(z)
    p = draw(S.agent_params(n, region))
    pose = poses_from_centers(z, draw(S.headings(n)), p.v, p.omega0)
    try:
        return Scenario(region, pose, p.v, p.omega0, p.w_max, name="hypothesis-degenerate")
    except AgentError:  # the pose round trip moved a centre hugging an edge onto it
        draw(st.nothing())
    raise AssertionError("unreachable")  # pragma: no cover


@validated(_trajectory_args)
@st.composite
def trajectory_cases(draw: st.DrawFn, *, max_agents: int = 64, long_runs: bool = False) -> TrajectoryCase:
    """A scenario (up to 8 agents, 9 to ``max_agents``, 60% of ``max_agents`` to ``max_agents``,
    starting next to the boundary with headings pointing out, or in a near-degenerate
    configuration: :func:`degenerate_scenarios`), a ``dt`` fraction in
    [0.05, 1] and 20-80 steps (10-30 for more than 8 agents; with ``long_runs``, 520-640
    steps for half the small swarms, to reach late states). (Twice the steps the reference loop
    could afford: the paper's controllers run in the batch engine.) Shrinks towards the first branch
    (an ordinary scenario of up to 8 agents), few agents, ``dt`` at 0.05 ``safe_dt`` and the
    fewest steps.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = trajectory_cases(max_agents=4).example()
    >>> isinstance(case, TrajectoryCase), 1 <= case.scenario.n <= 4, 20 <= case.steps <= 80
    (True, True, True)
    >>> 0.05 <= case.dt_fraction <= 1
    True
    """
    options = [S.scenarios(max_agents=min(8, max_agents)), S.boundary_scenarios(max_agents=min(16, max_agents)),
               degenerate_scenarios(max_agents=min(8, max_agents))]
    if max_agents > 8:  # large swarms, and a branch of its own for the largest (rare states)
        options[1:1] = [S.scenarios(min_agents=9, max_agents=max_agents),
                        S.scenarios(min_agents=max(9, (3 * max_agents) // 5), max_agents=max_agents)]
    scenario = draw(st.one_of(options))
    if scenario.n > 8:
        steps = draw(st.integers(10, 30))
    elif long_runs:
        steps = draw(st.one_of(st.integers(20, 80), st.integers(520, 640)))
    else:
        steps = draw(st.integers(20, 80))
    return TrajectoryCase(scenario, draw(st.floats(0.05, 1.0)), steps)


def same_claims(subject: Subject, ctl: Any, scenario: Any) -> None:
    """Raise :class:`~coverage_ctrl.verification.driver.ControllerError` if ``ctl`` (made for ``scenario``) declares
    other claims than ``subject``'s controller made for the probe scenario: which properties apply is read
    off the probe, so a declaration that changes with the scenario would leave a claim unchecked (found: one
    that dropped v_descent on the verifier's scenarios passed while V rose).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> same_claims(Subject("blf", controller=BLFController), BLFController(), scenarios.lab(0))   # no error
    """
    here, probe = declared_claims(ctl), declared_claims(subject.make_controller())
    if here != probe:
        raise ControllerError(f"it declares {sorted(map(str, here))} on {getattr(scenario, 'name', 'a scenario')} but "
                              f"{sorted(map(str, probe))} on the paper scenario: a controller's claims must not depend "
                              "on the scenario", "invalid output")


def run(subject: Subject, case: TrajectoryCase, dt: float) -> Any:
    """Simulate ``case`` with ``subject``'s (guarded) controller for ``case.steps`` steps of ``dt``.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios
    >>> case = TrajectoryCase(scenarios.paper(), dt_fraction=0.5, steps=10)
    >>> res = run(Subject("blf", controller=BLFController), case, dt=0.05)
    >>> res.controller, len(res.t), float(res.t[-1])
    ('blf-sign', 11, 0.5)
    """
    ctl = subject.make_controller(case.scenario, dt)
    same_claims(subject, ctl, case.scenario)
    return simulate(case.scenario, ctl, dt=dt, duration=case.steps * dt)


def failed_run(res: Any) -> list[C.ClaimResult]:
    """``[ClaimResult]`` failing if ``res`` ended ``controller_failed``, else ``[]``: every trajectory property adds it,
    because the verifier draws only starts the controller's claims cover (:meth:`Controller.start_outside
    <coverage_ctrl.control.problem.Controller.start_outside>`), and from those a law that cannot go on has
    broken its promise (no claim holds for the rest of the horizon).

    Examples
    --------
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> failed_run(simulate(scenarios.paper(), BLFController(), dt=0.05, duration=0.5))
    []
    """
    if res.status.code is not StatusCode.CONTROLLER_FAILED:
        return []
    return [C.ClaimResult("controller_failed", False, float("inf"),
                          f"from a start its claims cover, the controller could not go on: {res.status}",
                          max(len(res.t) - 1, 0))]
