"""Property 5: u_k depends only on k's two-hop Voronoi neighbourhood, and the message-passing
implementation equals the centralised one whenever R covers the cells (and reports when not)."""

import pytest
from hypothesis import given

from coverage_ctrl.verification.properties import (
    check_distributedness,
    check_message_passing,
    perturbation_cases,
)

from ._support import BLF_SIGMOID, BLF_SIGN, LLOYD, NAIVE_CLIP, check


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID, NAIVE_CLIP, LLOYD], ids=lambda s: s.name)
@given(case=perturbation_cases())
def test_inputs_ignore_agents_beyond_two_hops(subject, case):
    check(check_distributedness(subject, case))


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID], ids=lambda s: s.name)
@given(case=perturbation_cases())
def test_message_passing_matches_centralised_or_reports(subject, case):
    check(check_message_passing(subject, case))
