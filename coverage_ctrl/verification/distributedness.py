"""Distributedness (III-B): ``u_k`` does not change when agents outside ``k``'s two-hop
neighbourhood move (without changing it), and agents that hear only within a radius ``R``
compute the centralised inputs when ``R`` covers the cells, and report it otherwise. The
claim and its tolerance are :func:`coverage_ctrl.analysis.claims.distributedness` and
:data:`coverage_ctrl.analysis.claims.DIST_RTOL`; the case type is :class:`PerturbationCase`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from numpy.typing import NDArray

from ..analysis import claims as C
from ..control.controllers import BLFController
from ..control.declared import Claim, declared_hops
from ..control.distributed import message_passing_inputs
from ..control.dynamics import poses_from_centers
from ..control.problem import Scenario
from ..geometry.tessellation import Tessellation
from . import strategies as S
from .core import Outcome, Property, Subject, declares, describe, format_array, observe

__all__ = [
    "DISTRIBUTEDNESS",
    "MESSAGE_PASSING",
    "PerturbationCase",
    "check_distributedness",
    "check_message_passing",
    "perturbation_cases",
]


@dataclass(frozen=True, eq=False)
class PerturbationCase:
    """A scenario, an agent ``k`` and moves (relative to the diameter) for the others.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, Region, Scenario
    >>> from coverage_ctrl.control.dynamics import poses_from_centers
    >>> z = np.column_stack([np.arange(8) + 0.5, np.full(8, 0.5)])   # eight agents in a row
    >>> v, w0 = np.full(8, 0.1), np.full(8, 1.0)
    >>> s = Scenario(Region.rectangle(0, 0, 8, 1), poses_from_centers(z, np.zeros(8), v, w0), v, w0, 2.0)
    >>> moves = np.zeros((8, 2))
    >>> moves[5:, 1] = 0.01                                          # far from agent 0
    >>> case = PerturbationCase(s, 0, moves, radius_factor=1.2, small_factor=0.5)
    >>> case.scenario.n, case.k, case.describe().endswith("radius_factor=1.2, small_factor=0.5")
    (8, 0, True)
    """

    scenario: Scenario
    k: int
    moves: NDArray[np.float64]
    radius_factor: float
    small_factor: float

    def describe(self) -> str:
        """A reproducible description (for counterexample reports)."""
        return (f"{describe(self.scenario)}, agent k={self.k}, moves={format_array(self.moves)}, "
                f"radius_factor={self.radius_factor:.4g}, small_factor={self.small_factor:.4g}")


@st.composite
def perturbation_cases(draw: st.DrawFn) -> PerturbationCase:
    """A scenario of 6-14, 15-64 or 40-64 agents (half of them with a density that moves:
    :func:`~.strategies.moving_densities`, fixed rule), an agent ``k``, moves of the others up to
    ``10**U(-4, log10 0.2)`` of the diameter, a radius factor in [1, 1.5] and a small factor in
    [0.2, 0.99] (for :func:`check_message_passing`). Shrinks towards six agents and ``k = 0``.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = perturbation_cases().example()
    >>> isinstance(case, PerturbationCase), 6 <= case.scenario.n <= 64, case.moves.shape == (case.scenario.n, 2)
    (True, True, True)
    """
    scenario = draw(st.one_of(S.scenarios(min_agents=6, max_agents=14), S.scenarios(min_agents=15, max_agents=64),
                              S.scenarios(min_agents=40, max_agents=64)))
    if draw(st.booleans()):  # found by an attack: a law that read every agent's dC/dt passed on static densities
        scenario = replace(scenario, density=draw(S.moving_densities(scenario.region, fixed_rule=True)),
                           duration=0.9 / S.MAX_SHRINK)
    k = draw(st.integers(0, scenario.n - 1))
    moves = np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                   min_size=scenario.n, max_size=scenario.n)))
    return PerturbationCase(scenario, k, moves * draw(S._log_uniform(1e-4, 0.2)),
                            draw(st.floats(1.0, 1.5)), draw(st.floats(0.2, 0.99)))


def _neighbour_sets(t: Tessellation) -> list[set[int]]:
    out: list[set[int]] = [set() for _ in range(t.n)]
    for i, k in t.neighbors.tolist():
        out[i].add(k)
        out[k].add(i)
    return out


def check_distributedness(subject: Subject, case: PerturbationCase) -> Outcome:
    """:func:`coverage_ctrl.analysis.claims.distributedness`: move and turn every agent beyond ``k``'s declared
    hops (examples that change that neighbourhood or leave the region are rejected) and compare ``u_k`` before
    and after, at ``t = 0`` and at half the horizon, each input from a fresh controller. A law that reads far
    agents only at other times, or reads their ``v`` or ``omega0`` (fixed per agent), is not caught.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, Region, Scenario
    >>> from coverage_ctrl.control.dynamics import poses_from_centers
    >>> z = np.column_stack([np.arange(8) + 0.5, np.full(8, 0.5)])   # eight agents in a row
    >>> v, w0 = np.full(8, 0.1), np.full(8, 1.0)
    >>> s = Scenario(Region.rectangle(0, 0, 8, 1), poses_from_centers(z, np.zeros(8), v, w0), v, w0, 2.0)
    >>> moves = np.zeros((8, 2))
    >>> moves[5:, 1] = 0.01                                          # far from agent 0
    >>> case = PerturbationCase(s, 0, moves, radius_factor=1.2, small_factor=0.5)
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # hypothesis.assume outside a test
    ...     out = check_distributedness(Subject("blf", controller=BLFController), case)
    >>> out.ok, out.value, out.detail
    (True, 0.0, "agent 0's input changed by 0 when agents [3, 4, 5, 6, 7] outside its two-hop neighbourhood moved")
    """
    s, k = case.scenario, case.k
    obs = observe(s, subject)
    ctl = subject.make_controller(s, obs.dt)
    nb = _neighbour_sets(obs.tess)
    hops = declared_hops(ctl)
    inner = {k}  # the agents within hops - 1 of k: their neighbour sets must not change
    for _ in range(hops - 1):
        inner = inner | set().union(*(nb[i] for i in inner))
    reach = inner | set().union(*(nb[i] for i in inner))  # within hops of k
    outside = np.array(sorted(set(range(s.n)) - reach), dtype=int)
    assume(outside.size > 0)
    shift = np.zeros_like(obs.z)
    shift[outside] = case.moves[outside] * s.region.diameter
    z2 = obs.z + shift
    assume(bool(np.all(s.region.contains(z2))))
    pose2 = np.array(s.pose0)
    pose2[:, :2] += shift
    if np.isfinite(pose2[:, 2]).all():  # far agents turn as well as move (found: a law reading every heading passed)
        pose2[outside, 2] += 1.0 + np.pi * case.moves[outside, 0] / max(float(np.abs(case.moves).max()), 1e-300)
        pose2 = poses_from_centers(z2, pose2[:, 2], s.v, s.omega0)
    obs2 = observe(s, subject, pose=pose2)
    nb2 = _neighbour_sets(obs2.tess)
    assume(all(nb2[i] == nb[i] for i in inner))  # k's neighbourhood of the declared hops is unchanged
    # at t = 0 and mid-horizon, a fresh controller for every call (found: a law that read far agents only for
    # t > 0 passed, and so did one that memoised its inputs by obs.t)
    late = 0.5 * s.duration
    pairs = ((obs, obs2), (observe(s, subject, t=late), observe(s, subject, pose=pose2, t=late)))
    results = [C.distributedness(subject.make_controller(s, obs.dt).inputs(a),
                                 subject.make_controller(s, obs.dt).inputs(b), k, outside, hops) for a, b in pairs]
    r = max(results, key=lambda x: (not x.ok, x.value))
    return Outcome(ok=r.ok, value=r.value, detail=r.detail)


def check_message_passing(subject: Subject, case: PerturbationCase) -> Outcome:
    """Message-passing inputs with a radius covering every cell equal the centralised ones
    (to :data:`coverage_ctrl.analysis.claims.DIST_RTOL`) and are all certified; with a smaller radius
    no agent errs without being reported uncertified.

    Examples
    --------
    >>> from coverage_ctrl import BLFController, Region, Scenario
    >>> from coverage_ctrl.control.dynamics import poses_from_centers
    >>> z = np.column_stack([np.arange(8) + 0.5, np.full(8, 0.5)])   # eight agents in a row
    >>> v, w0 = np.full(8, 0.1), np.full(8, 1.0)
    >>> s = Scenario(Region.rectangle(0, 0, 8, 1), poses_from_centers(z, np.zeros(8), v, w0), v, w0, 2.0)
    >>> moves = np.zeros((8, 2))
    >>> moves[5:, 1] = 0.01                                          # far from agent 0
    >>> case = PerturbationCase(s, 0, moves, radius_factor=1.2, small_factor=0.5)
    >>> out = check_message_passing(Subject("blf", controller=BLFController), case)
    >>> out.ok, out.value, out.detail.endswith("8 agents reported uncertified")
    (True, 0.0, True)
    """
    s = case.scenario
    obs = observe(s, subject)
    ctl = subject.make_controller(s, obs.dt)
    u = np.asarray(ctl.inputs(obs), dtype=float)
    probe = message_passing_inputs(obs, ctl, radius=2 * s.region.diameter)
    cover = 2.0 * float(probe.cell_radius.max()) * case.radius_factor
    full = message_passing_inputs(obs, ctl, radius=cover)
    diff = float(np.max(np.abs(full.u - u)))
    problems = []
    if not full.certified.all():
        problems.append(f"agents {full.uncertified.tolist()} uncertified although R={cover:.6g} "
                        "covers every cell")
    if diff > C.DIST_RTOL * (1 + float(np.max(np.abs(u)))):
        problems.append(f"message-passing inputs differ from the centralised ones by {diff:.3g}")
    small = message_passing_inputs(obs, ctl, radius=cover * case.small_factor)
    silent = np.flatnonzero(small.certified & (np.abs(small.u - u) > C.DIST_RTOL * (1 + np.abs(u))))
    if silent.size:
        problems.append(f"with R={cover * case.small_factor:.6g} agents {silent.tolist()} erred silently")
    return Outcome(ok=not problems, value=diff, detail="; ".join(problems) or
                   f"R={cover:.6g}: inputs agree to {diff:.3g}; with R x {case.small_factor:.3g}, "
                   f"{small.uncertified.size} agents reported uncertified")


def _is_blf(subject: Subject) -> bool:
    return declares(subject, Claim.DISTRIBUTED) and isinstance(subject.raw_controller(), BLFController)


def _distributed(subject: Subject) -> bool:
    return declares(subject, Claim.DISTRIBUTED)


DISTRIBUTEDNESS = Property(
    "distributedness", "u_k does not change when agents beyond k's declared hops (two for the BLF laws) move",
    "largest change of u_k", perturbation_cases(), check_distributedness, _distributed, cost=2.0)
MESSAGE_PASSING = Property(
    "message_passing", "inputs from agents that hear only within R equal the centralised ones "
    "when R covers the cells, and are reported otherwise", "largest difference",
    perturbation_cases(), check_message_passing, _is_blf, cost=4.0)
