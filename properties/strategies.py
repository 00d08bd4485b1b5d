"""Reusable, typed Hypothesis strategies for coverage control.

They live in :mod:`coverage_ctrl.verification.strategies` so that ``coverage-ctrl verify``
can use them on an installed package; this module is their home in the test tree::

    from properties.strategies import convex_regions, agent_configurations, scenarios
"""

from coverage_ctrl.verification import strategies as _strategies
from coverage_ctrl.verification.strategies import *  # noqa: F403 - the public strategies

__all__ = list(_strategies.__all__)
