"""coverage-ctrl: verify and benchmark constrained coverage controllers for unicycle swarms.

The public API is flat: import everything from ``coverage_ctrl``.
"""

from . import checks
from .blf import blf_gradient, blf_values, coverage_cost, coverage_cost_gradient
from .density import Density, FunctionDensity, GaussianMixture, Uniform
from .errors import AgentError, RegionError, ZeroMassError
from .jacobian import BlockJacobian, centroid_jacobian
from .quadrature import segment_rule, triangle_rule
from .region import Region, random_points
from .tessellation import EDGE_RTOL, Tessellation, tessellate

__all__ = [
    "EDGE_RTOL",
    "AgentError",
    "BlockJacobian",
    "Density",
    "FunctionDensity",
    "GaussianMixture",
    "Region",
    "RegionError",
    "Tessellation",
    "Uniform",
    "ZeroMassError",
    "blf_gradient",
    "blf_values",
    "centroid_jacobian",
    "checks",
    "coverage_cost",
    "coverage_cost_gradient",
    "random_points",
    "segment_rule",
    "tessellate",
    "triangle_rule",
]

__version__ = "0.1.0"
