"""The generic verifier: Hypothesis strategies, properties, mutants and the runner of the gate.

Layout: :mod:`.core` (subject, outcome, property, evaluation), one module per claim family
(:mod:`.partition`, :mod:`.bounds`, :mod:`.invariance`, :mod:`.distributedness`,
:mod:`.descent`; trajectory cases shared in :mod:`.trajectories`), their catalogue
:mod:`.catalog`, the subjects checked (:mod:`.subjects`: reference, baselines, mutants),
the strategies (:mod:`.strategies`, :mod:`.degenerate`, their argument checks in
``_strategy_args``), the controller guard (:mod:`.driver`) and :mod:`.runner`. The seed
paper's claims ledger, written from a verify report, is :mod:`coverage_ctrl.paper.ledger`.

Needs Hypothesis (``pip install coverage-ctrl[verify]``; the ``dev`` extra has it too).
"""

from __future__ import annotations

try:
    import hypothesis  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "coverage_ctrl.verification needs Hypothesis: pip install 'coverage-ctrl[verify]'"
    ) from exc

from .catalog import PROPERTIES
from .core import Outcome, Property, Subject, UnresolvedSampling, describe, evaluate, local_safe_dt, safe_dt
from .driver import ControllerError, ScenarioRefused
from .partition import GeometryCase
from .profiles import PROFILES, register_profiles
from .runner import (
    EXIT_CODES,
    MutantResult,
    PropertyResult,
    VerifyReport,
    load_controller,
    run_mutants,
    run_property,
    run_subject,
    scenario_suite,
    verify,
)
from .subjects import BASELINES, MUTANTS, REFERENCE
from .trajectories import TrajectoryCase

__all__ = [
    "BASELINES",
    "EXIT_CODES",
    "MUTANTS",
    "PROFILES",
    "PROPERTIES",
    "REFERENCE",
    "ControllerError",
    "GeometryCase",
    "MutantResult",
    "Outcome",
    "Property",
    "PropertyResult",
    "ScenarioRefused",
    "Subject",
    "TrajectoryCase",
    "UnresolvedSampling",
    "VerifyReport",
    "describe",
    "evaluate",
    "load_controller",
    "local_safe_dt",
    "register_profiles",
    "run_mutants",
    "run_property",
    "run_subject",
    "safe_dt",
    "scenario_suite",
    "verify",
]
