"""Property 5: u_k depends only on k's two-hop Voronoi neighbourhood (up to 64 agents), and the
message-passing implementation equals the centralised one whenever R covers the cells (and
reports when not)."""

import pytest
from hypothesis import given

from coverage_ctrl.verification import PROPERTIES

from ._support import BLF_SIGMOID, BLF_SIGN, LLOYD, NAIVE_CLIP, check, scaled


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID, NAIVE_CLIP, LLOYD], ids=lambda s: s.name)
@scaled("distributedness")
@given(case=PROPERTIES["distributedness"].strategy)
def test_inputs_ignore_agents_beyond_two_hops(subject, case):
    check("distributedness", subject, case)


@pytest.mark.parametrize("subject", [BLF_SIGN, BLF_SIGMOID], ids=lambda s: s.name)
@scaled("message_passing")
@given(case=PROPERTIES["message_passing"].strategy)
def test_message_passing_matches_centralised_or_reports(subject, case):
    check("message_passing", subject, case)
