"""The verification suite: Hypothesis strategies, properties, mutants, runner and ledger.

Needs Hypothesis (``pip install coverage-ctrl[verify]``; the ``dev`` extra has it too).
"""

from __future__ import annotations

try:
    import hypothesis  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "coverage_ctrl.verification needs Hypothesis: pip install 'coverage-ctrl[verify]'"
    ) from exc

from .driver import ControllerError, ScenarioRefused
from .mutants import MUTANTS
from .profiles import PROFILES, register_profiles
from .properties import (
    PROPERTIES,
    GeometryCase,
    Outcome,
    Property,
    Subject,
    TrajectoryCase,
    describe,
    evaluate,
    local_safe_dt,
    safe_dt,
)
from .runner import (
    BASELINES,
    EXIT_CODES,
    REFERENCE,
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
