"""coverage-ctrl: verify and benchmark constrained coverage controllers for unicycle swarms.

The public API is flat: import everything from ``coverage_ctrl``.
"""

from . import (
    checks,
    claims,
    problem,
    scenarios,
)
from .blf import blf_gradient, blf_values, coverage_cost, coverage_cost_gradient
from .controllers import (
    BLFController,
    CBFFilter,
    LloydIntegrator,
    NaiveClip,
    UnsaturatedUnicycle,
)
from .cvt import CVT_CLASSES, CVTReport, VDescentIntegrator, classify_state, cost_hessian, newton_cvt
from .density import Density, FunctionDensity, GaussianMixture, Uniform
from .dynamics import integrator_step, poses_from_centers, unicycle_step, virtual_centers
from .errors import AgentError, DensityError, RegionError, TessellationError, ZeroMassError
from .imperfections import Imperfections
from .jacobian import BlockJacobian, centroid_jacobian
from .problem import INPUT_RTOL, Controller, Observation, Scenario
from .quadrature import segment_rule, triangle_rule
from .region import Region, random_points
from .simulation import STATUS_CODES, SimulationResult, Status, StatusCode, simulate, simulate_batch
from .tessellation import EDGE_RTOL, Tessellation, tessellate

__all__ = [
    "CVT_CLASSES",
    "EDGE_RTOL",
    "INPUT_RTOL",
    "STATUS_CODES",
    "AgentError",
    "BLFController",
    "BlockJacobian",
    "CBFFilter",
    "CVTReport",
    "Controller",
    "Density",
    "DensityError",
    "FunctionDensity",
    "GaussianMixture",
    "Imperfections",
    "LloydIntegrator",
    "NaiveClip",
    "Observation",
    "Region",
    "RegionError",
    "Scenario",
    "SimulationResult",
    "Status",
    "StatusCode",
    "Tessellation",
    "TessellationError",
    "Uniform",
    "UnsaturatedUnicycle",
    "VDescentIntegrator",
    "ZeroMassError",
    "blf_gradient",
    "blf_values",
    "centroid_jacobian",
    "checks",
    "claims",
    "classify_state",
    "cost_hessian",
    "coverage_cost",
    "coverage_cost_gradient",
    "integrator_step",
    "newton_cvt",
    "poses_from_centers",
    "problem",
    "random_points",
    "scenarios",
    "segment_rule",
    "simulate",
    "simulate_batch",
    "tessellate",
    "triangle_rule",
    "unicycle_step",
    "virtual_centers",
]

__version__ = "0.1.0"
