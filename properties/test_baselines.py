"""Property 6: Lloyd's H never increases (gain dt <= 1); the predecessor's law, clipped or
not, has dH/dt <= 0 in continuous time."""

import pytest
from hypothesis import given

from coverage_ctrl.verification.properties import (
    check_lloyd_descent,
    check_unsaturated_descent,
    trajectory_cases,
)
from coverage_ctrl.verification.strategies import scenarios

from ._support import LLOYD, NAIVE_CLIP, UNSATURATED, check


@given(case=trajectory_cases())
def test_lloyd_never_increases_the_coverage_cost(case):
    check(check_lloyd_descent(LLOYD, case))


@pytest.mark.parametrize("subject", [UNSATURATED, NAIVE_CLIP], ids=lambda s: s.name)
@given(scenario=scenarios())
def test_unsaturated_law_descends_h_in_continuous_time(subject, scenario):
    check(check_unsaturated_descent(subject, scenario))
