"""coverage-ctrl: verify and benchmark coverage controllers for robot swarms.

The public API is flat: import everything from ``coverage_ctrl`` (``from coverage_ctrl import
Region, tessellate, simulate``). Behind it the package is cut by concern into subpackages
that each import only the ones listed above them (``tests/test_architecture.py`` holds the
order):

* ``_common``: errors, argument checks, atomic writes, progress bars: what every layer needs and
  nothing of coverage control (private).
* ``geometry``: the problem's mathematics without time or agents' dynamics: convex regions,
  densities and their quadrature, the bounded Voronoi partition (the reference ``tessellate``
  and the compiled clip kernel), the centroid Jacobian, the robust predicates, consistency
  checks and the exact oracle.
* ``control``: agents and controllers: the agent models, the contract (``Scenario``,
  ``Observation``, ``Controller``), the barrier-Lyapunov function, the controllers and the CBF
  filter, message passing.
* ``simulation``: running controllers: the reference loop and the compiled batch engine, their
  outcome and statuses, imperfections, scenarios and the registries of controllers and
  scenarios.
* ``analysis``: reading runs: the claims, metrics, CVT classification, robot-log audits and the
  finite-difference references.
* ``verification``: the generic verifier: Hypothesis strategies, properties, mutants and the
  runner of the gate (any controller, any claim; nothing of one paper).
* ``paper``: the seed paper's claims ledger and its experiments.
* ``apps``: what a user runs: the command line, sweeps, figures and the HTML report.

Why this order: a layer may use everything below it and nothing above, so the geometry can
be trusted (and tested) without any controller, a controller without the simulator, and the
verifier judges any controller through the contract alone; the paper's ledger is one user of
the verifier, and the applications only compose. ``paper`` sits above ``verification``
because its ledger is written from a verify report.
"""

from ._common.errors import AgentError, ControllerFailure, DensityError, RegionError, TessellationError, ZeroMassError
from ._common.version import __version__ as __version__
from .analysis import checks, claims
from .analysis.cvt import CVT_CLASSES, CVTReport, VDescentIntegrator, classify_state, cost_hessian, newton_cvt
from .analysis.verdicts import Verdict
from .control import problem
from .control.blf import blf_gradient, blf_values, coverage_cost, coverage_cost_gradient
from .control.certificates import BarrierCertificate, CertificateStatus, Certified, InputBox, certify
from .control.controllers import (
    AuthorsBLF,
    BLFController,
    CappedLloyd,
    CBFFilter,
    LloydIntegrator,
    NaiveClip,
    UnsaturatedUnicycle,
)
from .control.declared import Claim
from .control.dynamics import (
    DiffDriveModel,
    integrator_step,
    near_identity,
    poses_from_centers,
    unicycle_step,
    virtual_centers,
)
from .control.lifted import RobotariumLloyd, RobotariumLloydBC
from .control.problem import INPUT_RTOL, Controller, Observation, Scenario
from .control.tracking import TVDCentralised, TVDCentralisedDiffDrive, TVDDistributed, TVDDistributedDiffDrive
from .geometry.density import Density, FunctionDensity, GaussianMixture, Uniform
from .geometry.jacobian import BlockJacobian, centroid_jacobian
from .geometry.moving import (
    CentroidRate,
    MovingFunctionDensity,
    MovingGaussianMixture,
    TimeVaryingDensity,
    centroid_rate,
    density_at,
    density_life,
)
from .geometry.quadrature import segment_rule, triangle_rule
from .geometry.region import Region, random_points
from .geometry.tessellation import EDGE_RTOL, Tessellation, tessellate
from .simulation import scenarios
from .simulation.imperfections import Imperfections
from .simulation.run import STATUS_CODES, SimulationResult, Status, StatusCode, simulate, simulate_batch

__all__ = [
    "CVT_CLASSES",
    "EDGE_RTOL",
    "INPUT_RTOL",
    "STATUS_CODES",
    "AgentError",
    "AuthorsBLF",
    "BLFController",
    "BarrierCertificate",
    "BlockJacobian",
    "CBFFilter",
    "CVTReport",
    "CappedLloyd",
    "CentroidRate",
    "CertificateStatus",
    "Certified",
    "Claim",
    "Controller",
    "ControllerFailure",
    "Density",
    "DensityError",
    "DiffDriveModel",
    "FunctionDensity",
    "GaussianMixture",
    "Imperfections",
    "InputBox",
    "LloydIntegrator",
    "MovingFunctionDensity",
    "MovingGaussianMixture",
    "NaiveClip",
    "Observation",
    "Region",
    "RegionError",
    "RobotariumLloyd",
    "RobotariumLloydBC",
    "Scenario",
    "SimulationResult",
    "Status",
    "StatusCode",
    "TVDCentralised",
    "TVDCentralisedDiffDrive",
    "TVDDistributed",
    "TVDDistributedDiffDrive",
    "Tessellation",
    "TessellationError",
    "TimeVaryingDensity",
    "Uniform",
    "UnsaturatedUnicycle",
    "VDescentIntegrator",
    "Verdict",
    "ZeroMassError",
    "blf_gradient",
    "blf_values",
    "centroid_jacobian",
    "centroid_rate",
    "certify",
    "checks",
    "claims",
    "classify_state",
    "cost_hessian",
    "coverage_cost",
    "coverage_cost_gradient",
    "density_at",
    "density_life",
    "integrator_step",
    "near_identity",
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

