"""Property 2: analytic dC/dz, dH/dz and dV/dz agree with fourth-order central differences
(tolerances and why: coverage_ctrl.verification.partition)."""

from hypothesis import example, given

from coverage_ctrl.verification.partition import geometry_cases

from ._support import CORE, ONE_AGENT_MIXTURE, check


@given(geometry_cases(max_agents=6))
@example(ONE_AGENT_MIXTURE)  # crashed centroid_jacobian; then showed the rule's moving error
def test_analytic_jacobians_match_finite_differences(case):
    check("finite_differences", CORE, case)
