"""Property 3: |u_k| <= w_max at every recorded sample of runs from hard states (next to
edges and vertices with headings pointing out, up to 64 agents, up to 400 steps)."""

import pytest
from hypothesis import given

from coverage_ctrl.verification import PROPERTIES

from ._support import BLF_SIGMOID, BLF_SIGN, NAIVE_CLIP, check, scaled


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID, NAIVE_CLIP], ids=lambda s: s.name)
@scaled("input_bounds")
@given(case=PROPERTIES["input_bounds"].strategy)
def test_inputs_stay_within_w_max(subject, case):
    check("input_bounds", subject, case)
