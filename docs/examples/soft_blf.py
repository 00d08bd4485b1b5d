"""A user's controller for coverage-ctrl: the BLF law with a smooth switch.

u_k = w0_k + gamma_k sgn(w0_k) tanh(x_k / eps), with x_k = <g_k, e^{j theta_k}>
and gamma_k = w_max_k - |w0_k|. |tanh| < 1 keeps |u_k| < w_max_k, and
V' = -sum_k v_k gamma_k x_k tanh(x_k / eps) / |w0_k| <= 0. Agent k's input
reads row k of the observation only: the law is pointwise (batch engine).

Verify it from this folder: coverage-ctrl verify --controller soft_blf:make
"""

import numpy as np

from coverage_ctrl import Claim, Controller
from coverage_ctrl.simulation.registry import ControllerSpec, register_controller


class SoftBLF(Controller):
    """The BLF law with ``tanh(x / eps)`` in place of ``sign(x)``."""

    name = "soft-blf"
    pointwise = True  # row k of the observation decides agent k's input
    # what the law promises, and so what the gate checks (the bound is w_max: the default input_limit)
    claims = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND, Claim.V_DESCENT, Claim.CONVERGENCE,
                        Claim.DISTRIBUTED})

    def __init__(self, eps: float = 1.0) -> None:
        if not eps > 0:
            raise ValueError(f"eps must be > 0, got {eps!r}")
        self.eps = eps

    def inputs(self, obs):
        x = np.einsum("ij,ij->i", obs.g, obs.heading)  # <g_k, e^{j theta_k}>
        gamma = obs.w_max - np.abs(obs.omega0)
        return obs.omega0 + gamma * np.sign(obs.omega0) * np.tanh(x / self.eps)


def make() -> SoftBLF:
    """The factory that ``verify --controller soft_blf:make`` calls."""
    return SoftBLF()


def register() -> ControllerSpec:
    """Make ``soft-blf`` a controller of sweeps, figures and the verifier."""
    spec = ControllerSpec(
        "soft-blf",
        lambda gain, scenario, dt: SoftBLF(eps=1.0 / gain),
        "eps = 1 / gain",
        verify=make,
        note="BLF law, tanh switch",
        color="C8",
        label="BLF, tanh",
    )
    return register_controller(spec, replace=True)
