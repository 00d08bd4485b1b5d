"""coverage-ctrl: verify and benchmark constrained coverage controllers for unicycle swarms.

The public API is flat: import everything from ``coverage_ctrl``.
"""

from . import (
    checks,
    claims,
    scenarios,
)
from .blf import blf_gradient, blf_values, coverage_cost, coverage_cost_gradient
from .controllers import (
    BLFController,
    Controller,
    LloydIntegrator,
    NaiveClip,
    Observation,
    UnsaturatedUnicycle,
)
from .density import Density, FunctionDensity, GaussianMixture, Uniform
from .dynamics import integrator_step, poses_from_centers, unicycle_step, virtual_centers
from .errors import AgentError, RegionError, ZeroMassError
from .jacobian import BlockJacobian, centroid_jacobian
from .quadrature import segment_rule, triangle_rule
from .region import Region, random_points
from .simulation import STATUS_CODES, Scenario, SimulationResult, Status, simulate
from .tessellation import EDGE_RTOL, Tessellation, tessellate

__all__ = [
    "EDGE_RTOL",
    "STATUS_CODES",
    "AgentError",
    "BLFController",
    "BlockJacobian",
    "Controller",
    "Density",
    "FunctionDensity",
    "GaussianMixture",
    "LloydIntegrator",
    "NaiveClip",
    "Observation",
    "Region",
    "RegionError",
    "Scenario",
    "SimulationResult",
    "Status",
    "Tessellation",
    "Uniform",
    "UnsaturatedUnicycle",
    "ZeroMassError",
    "blf_gradient",
    "blf_values",
    "centroid_jacobian",
    "checks",
    "claims",
    "coverage_cost",
    "coverage_cost_gradient",
    "integrator_step",
    "poses_from_centers",
    "random_points",
    "scenarios",
    "segment_rule",
    "simulate",
    "tessellate",
    "triangle_rule",
    "unicycle_step",
    "virtual_centers",
]

__version__ = "0.1.0"
