"""Deliberately broken variants: the suite is only worth what it catches.

Each mutant is a :class:`~coverage_ctrl.verification.core.Subject` with one thing
wrong; ``verify`` fails unless every one is caught by at least one property.
:mod:`~coverage_ctrl.verification.subjects` gathers them with the reference controllers
and the baselines (import :data:`MUTANTS` from there).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..control.blf import blf_gradient
from ..control.controllers import BLFController, Controller, Observation
from ..control.tracking import TVDCentralised
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation, tessellate
from .core import Subject

__all__ = ["MUTANTS", "WithoutFeedForward"]


@dataclass(frozen=True, repr=False)
class WithoutFeedForward(TVDCentralised):
    """TVD-C without its ``dC/dt`` term (issue 26's mutant), still declaring the tracking claim.

    Caught by the verifier's ``tracking`` property (:mod:`~coverage_ctrl.verification.tracking`); on runs of the
    moving-density scenarios, by the tracking claim (``tests/test_moving.py``, ``benchmarks/tracking.py``).

    Examples
    --------
    >>> WithoutFeedForward(kappa=1.0).name
    'tvd-c-without-dc-dt'
    """

    name = "tvd-c-without-dc-dt"

    def inputs(self, obs: Observation) -> np.ndarray:
        J = obs.jacobian.to_matrix()
        return np.linalg.solve(np.eye(len(J)) - J, (self.kappa * (obs.centroid - obs.z)).ravel()).reshape(-1, 2)


@dataclass(frozen=True, repr=False)
class PrintedGradientBLF(BLFController):
    """eq. (11) fed with the paper's appendix gradient as printed."""

    name = "printed-appendix-controller"

    def gradient(self, obs: Observation) -> np.ndarray:
        return blf_gradient(obs.tess, obs.region, variant="printed").total()


@dataclass(frozen=True, repr=False)
class OverGainBLF(BLFController):
    """gamma = 1.5 (w_max - |w0|): above eq. (16), with the check switched off."""

    name = "gamma-above-eq16"

    def validate(self, scenario) -> None:  # the mutant hides its bad gain
        pass

    def gains(self, omega0, w_max):
        return 1.5 * (w_max - np.abs(omega0))


@dataclass(frozen=True, repr=False)
class GlobalStateBLF(BLFController):
    """Sigmoid BLF whose switching argument also reads every agent's state (not distributed)."""

    name = "non-neighbour-state"

    def inputs(self, obs: Observation) -> np.ndarray:
        x = self.switching_argument(obs, obs.g)
        far = np.argmax(np.linalg.norm(obs.z[:, None] - obs.z[None], axis=-1), axis=1)
        x = x * (1.0 + 0.05 * np.tanh(obs.z[far, 0] / obs.region.diameter))  # the farthest agent's x
        return self.law(obs, x)


@dataclass(frozen=True, repr=False)
class BoundaryOvershootBLF(BLFController):
    """eq. (11), but 1.1 w_max for every agent whose centre is within 1% of the inradius of an edge."""

    name = "boundary-overshoot"

    def inputs(self, obs: Observation) -> np.ndarray:
        u = super().inputs(obs)
        near = obs.region.slack(obs.z).min(axis=1) < 0.01 * obs.region.inradius
        return np.where(near, 1.1 * obs.w_max * np.where(u < 0, -1.0, 1.0), u)


@dataclass(frozen=True, repr=False)
class HighIndexBLF(BLFController):
    """eq. (11) with the switching sign flipped (ascent) for agents with index >= 7."""

    name = "high-index-ascent"

    def inputs(self, obs: Observation) -> np.ndarray:
        x = self.switching_argument(obs)
        return self.law(obs, np.where(np.arange(len(x)) >= 7, -x, x))


class NeverMoves(Controller):
    """u = omega0 for ever: the centres never move (bounded, safe, distributed, useless)."""

    name = "never-moves"
    claims = BLFController.claims  # a mutant of the reference law makes its claims

    def inputs(self, obs: Observation) -> np.ndarray:
        return np.array(obs.omega0, dtype=float)


class LateOvershoot(Controller):
    """eq. (11), but agent 0 gets 1.1 w_max from its 251st call on (late in a run)."""

    name = "late-overshoot"
    claims = BLFController.claims
    LATE = 250

    def __init__(self) -> None:
        self.calls = 0
        self.law = BLFController()

    def inputs(self, obs: Observation) -> np.ndarray:
        self.calls += 1
        u = np.array(self.law.inputs(obs), dtype=float)
        if self.calls > self.LATE:
            u[0] = 1.1 * obs.w_max[0]
        return u


@dataclass(frozen=True, repr=False)
class StallBLF(BLFController):
    """eq. (11) until ``t_stop``, then ``u = omega0`` for ever: every centre frozen where it is (bounded,
    safe and distributed: only liveness can catch it)."""

    name = "stall"
    t_stop: float = float("inf")

    def inputs(self, obs: Observation) -> np.ndarray:
        u = super().inputs(obs)
        return np.where(obs.t < self.t_stop, u, np.asarray(obs.omega0, dtype=float))


def _stall_at(fraction: float | None, seconds: float | None = None):
    """A factory of ``(scenario, dt)``: a :class:`StallBLF` that stops at ``seconds`` or at ``fraction`` of
    the scenario's horizon."""

    def make(scenario, dt) -> StallBLF:
        t = seconds if seconds is not None else fraction * scenario.duration
        return StallBLF(t_stop=float(t))

    return make


def _vertex_mean_tessellate(points, region, density=None) -> Tessellation:
    """Centroids as the mean of each cell's vertices instead of the density-weighted one."""
    t = tessellate(points, region, density)
    return replace(t, centroid=np.array([c.mean(axis=0) for c in t.cells]))


def _unclipped_tessellate(points, region: Region, density=None) -> Tessellation:
    """Voronoi cells clipped to a region three times larger, not to the region itself."""
    big = Region.from_vertices(region.center + 3.0 * (region.vertices - region.center))
    t = tessellate(points, big, density)
    return replace(t, region=region)


MUTANTS: dict[str, Subject] = {s.name: s for s in (
    Subject("printed-appendix-gradient", blf_gradient=partial(blf_gradient, variant="printed"),
            note="BLF gradient as printed in the appendix (math)", aimed_at="finite_differences"),
    Subject("printed-appendix-controller", controller=PrintedGradientBLF,
            note="eq. (11) driven by the printed gradient", aimed_at="blf_invariance"),
    Subject("gamma-above-eq16", controller=OverGainBLF, note="gamma = 1.5 (w_max - |w0|)",
            aimed_at="input_bounds"),
    Subject("non-neighbour-state", controller=partial(GlobalStateBLF, switching="sigmoid", eps=1e-3),
            note="u_k also reads the farthest agent's state", aimed_at="distributedness"),
    Subject("boundary-overshoot", controller=BoundaryOvershootBLF,
            note="1.1 w_max when a centre is within 1% of the inradius of an edge", aimed_at="input_bounds"),
    Subject("high-index-ascent", controller=HighIndexBLF, note="switching sign flipped for agents >= 7",
            aimed_at="blf_invariance"),
    Subject("never-moves", controller=NeverMoves, note="u = omega0: the centres never move", aimed_at="liveness"),
    Subject("stall-3s", controller=_stall_at(None, 3.0), note="eq. (11) for 3 s, then every centre frozen",
            aimed_at="liveness"),
    Subject("stall-half", controller=_stall_at(0.5), note="eq. (11) for half the horizon, then frozen",
            aimed_at="liveness"),
    Subject("stall-late", controller=_stall_at(0.9), note="eq. (11) for 90% of the horizon, then frozen",
            aimed_at="liveness"),
    Subject("late-overshoot", controller=LateOvershoot, note="1.1 w_max for agent 0 after 250 steps",
            aimed_at="input_bounds"),
    Subject("vertex-mean-centroid", tessellate=_vertex_mean_tessellate,
            note="centroid = mean of the cell's vertices", aimed_at="partition"),
    Subject("unclipped-voronoi-cell", tessellate=_unclipped_tessellate,
            note="cells not clipped to the region", aimed_at="partition"),
    Subject("tvd-c-without-dc-dt", controller=WithoutFeedForward, note="TVD-C without its dC/dt term",
            aimed_at="tracking"),
)}
