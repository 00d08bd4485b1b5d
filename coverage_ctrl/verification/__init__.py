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
    safe_dt,
)
from .runner import (
    BASELINES,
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
    "MUTANTS",
    "PROFILES",
    "PROPERTIES",
    "REFERENCE",
    "GeometryCase",
    "MutantResult",
    "Outcome",
    "Property",
    "PropertyResult",
    "Subject",
    "TrajectoryCase",
    "VerifyReport",
    "describe",
    "load_controller",
    "register_profiles",
    "run_mutants",
    "run_property",
    "run_subject",
    "safe_dt",
    "scenario_suite",
    "verify",
]
