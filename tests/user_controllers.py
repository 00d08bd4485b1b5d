"""Controllers a user might write, for ``coverage-ctrl verify --controller`` tests.

One honest controller (:func:`honest`) and deliberately broken ones, each with the verdict
``verify`` must give it (``EXPECTED``): bounds violated only in rare states, information
from beyond the two-hop neighbourhood, no progress, crashes on some inputs, wrong shapes.
"""

import numpy as np

from coverage_ctrl import BLFController, Claim, Controller

#: What a user's BLF law claims: the paper's claims (declared the way the docs show).
BLF_CLAIMS = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND, Claim.V_DESCENT, Claim.CONVERGENCE,
                        Claim.DISTRIBUTED})


class Honest(Controller):
    """A user's own BLF law: ``u = w0 + gamma sign(w0) x / (|x| + eps)``, ``x = <g_k, e_k>``.

    Bounded (``|s| < 1``, ``gamma = w_max - |w0|``), ``V_dot = -sum v gamma x s(x) / |w0| <= 0``,
    and ``g_k`` is two-hop information.
    """

    name = "honest"
    claims = BLF_CLAIMS
    eps = 1e-3

    def law(self, obs, x):
        gamma = obs.w_max - np.abs(obs.omega0)
        return obs.omega0 + gamma * np.sign(obs.omega0) * x / (np.abs(x) + self.eps)

    def inputs(self, obs):
        return self.law(obs, np.einsum("ij,ij->i", obs.g, obs.heading))


class NearWallOvershoot(Honest):
    """Honest, except 1.05 w_max for a centre within 2% of the inradius of an edge (rare state)."""

    def inputs(self, obs):
        u = super().inputs(obs)
        near = obs.region.slack(obs.z).min(axis=1) < 0.02 * obs.region.inradius
        return np.where(near, 1.05 * obs.w_max * np.where(u < 0, -1.0, 1.0), u)


class CrowdOvershoot(Honest):
    """Honest, except 1% over the bound when more than 30 agents share the region (rare state)."""

    def inputs(self, obs):
        u = super().inputs(obs)
        return 1.01 * u if len(u) > 30 else u


class FarReader(Honest):
    """Honest in sign, but the switching argument is scaled by the swarm's mean position:
    information from agents far beyond the two-hop neighbourhood."""

    def inputs(self, obs):
        x = np.einsum("ij,ij->i", obs.g, obs.heading)
        mean = obs.z.mean(axis=0)
        return self.law(obs, x * (1.0 + 0.1 * np.tanh((mean[0] - obs.region.center[0]) / obs.region.diameter)))


class Frozen(Controller):
    """u = w0 for ever: bounded, safe, distributed, and the centres never move."""

    name = "frozen"
    claims = BLF_CLAIMS

    def inputs(self, obs):
        return obs.omega0.copy()


class Sluggish(Honest):
    """The honest law at 1% of its gain: the centres creep (no real progress)."""

    def law(self, obs, x):
        return obs.omega0 + 0.01 * (super().law(obs, x) - obs.omega0)


class CrashesWhenCrowded(Honest):
    """Raises on swarms of 5 or more agents."""

    def inputs(self, obs):
        if len(obs.z) >= 5:
            raise RuntimeError("lookup table only covers up to 4 agents")
        return super().inputs(obs)


class CrashesNearWall(Honest):
    """Divides by the slack minus a margin: blows up (ZeroDivisionError) next to an edge."""

    def inputs(self, obs):
        if obs.region.slack(obs.z).min() < 1e-3 * obs.region.inradius:
            raise ZeroDivisionError("float division by zero")
        return super().inputs(obs)


class WrongShape(Honest):
    """Returns a column (N, 1) instead of (N,)."""

    def inputs(self, obs):
        return super().inputs(obs)[:, None]


class NaNForLastAgent(Honest):
    """Returns NaN for the last agent when there are more than 3."""

    def inputs(self, obs):
        u = super().inputs(obs)
        if len(u) > 3:
            u[-1] = np.nan
        return u


class Greedy(Controller):
    """Turns at twice the bound toward the centroid: violates |u| <= w_max everywhere."""

    name = "greedy"
    claims = BLF_CLAIMS

    def inputs(self, obs):
        to_c = obs.centroid - obs.z
        err = np.arctan2(to_c[:, 1], to_c[:, 0]) - obs.pose[:, 2]
        return 2.0 * obs.w_max * np.sign(np.sin(err))


def honest():
    return Honest()


def near_wall_overshoot():
    return NearWallOvershoot()


def crowd_overshoot():
    return CrowdOvershoot()


def far_reader():
    return FarReader()


def frozen():
    return Frozen()


polite = frozen  # the old name: u = w0


def sluggish():
    return Sluggish()


class StallsAfter8s(Honest):
    """The honest law for 8 s, then u = omega0 for ever: the referee's controller that passed the old gate."""

    def inputs(self, obs):
        u = super().inputs(obs)
        return u if obs.t < 8.0 else obs.omega0.copy()


def stalls_after_8s():
    return StallsAfter8s()


def crashes_when_crowded():
    return CrashesWhenCrowded()


def crashes_near_wall():
    return CrashesNearWall()


def wrong_shape():
    return WrongShape()


def nan_for_last_agent():
    return NaNForLastAgent()


def greedy():
    return Greedy()


def factory_raises():
    raise RuntimeError("cannot open calibration file gains.toml")


def reference():
    return BLFController()


def not_a_controller():
    return 42


#: factory -> (verdict, what must catch it: a property, or "liveness" for the scenario suite)
EXPECTED = {
    "honest": ("PASS", ""),
    "near_wall_overshoot": ("FAIL", "input_bounds"),
    "crowd_overshoot": ("FAIL", "input_bounds"),
    "far_reader": ("FAIL", "distributedness"),
    "frozen": ("FAIL", "liveness"),
    "sluggish": ("FAIL", "liveness"),
    "stalls_after_8s": ("FAIL", "liveness"),
    "crashes_when_crowded": ("ERROR", ""),
    "crashes_near_wall": ("ERROR", ""),
    "wrong_shape": ("ERROR", ""),
    "nan_for_last_agent": ("ERROR", ""),
    "factory_raises": ("ERROR", ""),
    "not_a_controller": ("ERROR", ""),
    "greedy": ("FAIL", "input_bounds"),
}


def factory_exits():
    """A factory that calls sys.exit: the controller's failure, not the process's exit code."""
    raise SystemExit(7)
