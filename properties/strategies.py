"""Reusable, typed Hypothesis strategies for coverage control.

They live in :mod:`coverage_ctrl.verification.strategies` so that ``coverage-ctrl verify``
can use them on an installed package; this module is their home in the test tree::

    from properties.strategies import convex_regions, agent_configurations, scenarios
"""

from coverage_ctrl.verification.strategies import (
    AgentParams,
    agent_configurations,
    agent_params,
    convex_regions,
    densities,
    gain_fractions,
    headings,
    scenarios,
)

__all__ = [
    "AgentParams",
    "agent_configurations",
    "agent_params",
    "convex_regions",
    "densities",
    "gain_fractions",
    "headings",
    "scenarios",
]
