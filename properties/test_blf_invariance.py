"""Property 4: along sampled trajectories (dt <= safe_dt), no virtual centre leaves the
region, V <= V(0) + V_tol, and V_dot <= 0 at every sample. ``hypothesis.target`` drives
the search toward the smallest slack and the largest rise of V."""

import pytest
from hypothesis import given

from coverage_ctrl.verification.properties import check_blf_invariance, trajectory_cases

from ._support import BLF_SIGMOID, BLF_SIGN, check


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID], ids=lambda s: s.name)
@given(case=trajectory_cases())
def test_blf_controller_keeps_the_state_constraint_and_v(subject, case):
    check(check_blf_invariance(subject, case))
