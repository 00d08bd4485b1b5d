"""The registry of properties: what each claim means as a check on one drawn example.

Each property lives with its case type, strategy and check in the module of its claim
family; this module only collects them, in the order the runner checks them, into
:data:`PROPERTIES`, and re-exports what used to be defined here (so that
``from coverage_ctrl.verification.catalog import GeometryCase`` keeps working):

========================  ===========================================================
family (module)           properties
========================  ===========================================================
:mod:`~.geometry`         ``partition``, ``finite_differences``
:mod:`~.bounds`           ``input_bounds``
:mod:`~.invariance`       ``blf_invariance`` (state constraint and BLF descent)
:mod:`~.distributedness`  ``distributedness``, ``message_passing``
:mod:`~.descent`          ``lloyd_descent``, ``unsaturated_descent`` (the baselines)
:mod:`~.separation`       ``separation`` (robots apart, from separated starts)
:mod:`~.tracking`         ``tracking`` (``e' = -kappa e`` on moving densities)
========================  ===========================================================

The shared core (:class:`~.core.Subject`, :class:`~.core.Outcome`,
:class:`~.core.Property`, :func:`~.core.evaluate`, :func:`~.core.describe`,
:func:`~.core.safe_dt`, :func:`~.core.local_safe_dt`) is :mod:`~.core`; the trajectory
cases shared by three families are :mod:`~.trajectories`. The controller claims and their
tolerances are the functions and constants of :mod:`coverage_ctrl.analysis.claims`; each trajectory
property simulates and checks its claims at **every recorded sample**. Each family's
module docstring states its tolerances.
"""

from __future__ import annotations

from .bounds import INPUT_BOUNDS, check_input_bounds
from .core import Outcome, Property, Subject, describe, evaluate, local_safe_dt, observe, safe_dt
from .descent import LLOYD_DESCENT, UNSATURATED_DESCENT, check_lloyd_descent, check_unsaturated_descent
from .distributedness import (
    DISTRIBUTEDNESS,
    MESSAGE_PASSING,
    PerturbationCase,
    check_distributedness,
    check_message_passing,
    perturbation_cases,
)
from .invariance import BLF_INVARIANCE, check_blf_invariance
from .partition import (
    FINITE_DIFFERENCES,
    PARTITION,
    GeometryCase,
    check_finite_differences,
    check_partition,
    degenerate_geometry_cases,
    geometry_cases,
)
from .separation import SEPARATION, check_separation, separation_cases
from .tracking import TRACKING, check_tracking, tracking_cases
from .trajectories import TrajectoryCase, degenerate_scenarios, trajectory_cases

__all__ = [
    "PROPERTIES",
    "GeometryCase",
    "Outcome",
    "PerturbationCase",
    "Property",
    "Subject",
    "TrajectoryCase",
    "check_blf_invariance",
    "check_distributedness",
    "check_finite_differences",
    "check_input_bounds",
    "check_lloyd_descent",
    "check_message_passing",
    "check_partition",
    "check_separation",
    "check_tracking",
    "check_unsaturated_descent",
    "degenerate_geometry_cases",
    "degenerate_scenarios",
    "describe",
    "evaluate",
    "geometry_cases",
    "local_safe_dt",
    "observe",
    "perturbation_cases",
    "safe_dt",
    "separation_cases",
    "tracking_cases",
    "trajectory_cases",
]

#: Every property by name, in the order the runner checks them (and reports them).
PROPERTIES: dict[str, Property] = {p.name: p for p in (
    PARTITION,
    FINITE_DIFFERENCES,
    INPUT_BOUNDS,
    BLF_INVARIANCE,
    DISTRIBUTEDNESS,
    MESSAGE_PASSING,
    LLOYD_DESCENT,
    UNSATURATED_DESCENT,
    SEPARATION,
    TRACKING,
)}
