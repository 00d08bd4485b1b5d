"""Property 3: |u_k| <= w_max at every reachable state."""

import pytest
from hypothesis import given

from coverage_ctrl.verification.properties import check_input_bounds
from coverage_ctrl.verification.strategies import scenarios

from ._support import BLF_SIGMOID, BLF_SIGN, NAIVE_CLIP, check


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID, NAIVE_CLIP], ids=lambda s: s.name)
@given(scenario=scenarios())
def test_inputs_stay_within_w_max(subject, scenario):
    check(check_input_bounds(subject, scenario))
