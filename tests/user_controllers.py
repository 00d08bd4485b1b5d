"""Controllers a user might write, for ``coverage-ctrl verify --controller`` tests."""

import numpy as np

from coverage_ctrl import BLFController, Controller


class Polite(Controller):
    """Stays on its orbit: u = w0 (bounded, distributed, V constant)."""

    name = "polite"

    def inputs(self, obs):
        return obs.omega0.copy()


class Greedy(Controller):
    """Turns at twice the bound toward the centroid: violates |u| <= w_max."""

    name = "greedy"

    def inputs(self, obs):
        to_c = obs.centroid - obs.z
        err = np.arctan2(to_c[:, 1], to_c[:, 0]) - obs.pose[:, 2]
        return 2.0 * obs.w_max * np.sign(np.sin(err))


def polite():
    return Polite()


def greedy():
    return Greedy()


def reference():
    return BLFController()


def not_a_controller():
    return 42
