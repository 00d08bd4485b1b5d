"""Property 4: along sampled trajectories (dt <= local_safe_dt), no virtual centre leaves the
region, V <= V(0) + V_tol, V_dot <= 0 and |u| <= w_max at every sample. ``hypothesis.target``
drives the search toward the smallest slack, the largest |u| / w_max and the largest rise of V."""

import pytest
from hypothesis import given

from coverage_ctrl.verification import PROPERTIES

from ._support import BLF_SIGMOID, BLF_SIGN, check, scaled


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID], ids=lambda s: s.name)
@scaled("blf_invariance")
@given(case=PROPERTIES["blf_invariance"].strategy)
def test_blf_controller_keeps_the_state_constraint_and_v(subject, case):
    check("blf_invariance", subject, case)
