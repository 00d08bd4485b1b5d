"""A user module that registers a controller at import time (for ``--plugin`` / ``plugins=``).

Its factory is a lambda, so the spec does not pickle: a spawned sweep worker can only get it
by importing this module.
"""

from __future__ import annotations

import numpy as np

from coverage_ctrl import Controller
from coverage_ctrl.simulation.registry import ControllerSpec, register_controller

NAME = "plugin-orbit"


class PluginOrbit(Controller):
    """``u = omega0``: every centre stands still."""

    name = NAME

    def inputs(self, obs):
        return np.array(obs.omega0, dtype=float)


register_controller(ControllerSpec(NAME, lambda gain, s, dt: PluginOrbit(), "no gain", verify=PluginOrbit,
                                   note="registered by tests/_plugin_controllers.py"), replace=True)
