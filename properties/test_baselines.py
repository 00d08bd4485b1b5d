"""Property 6: Lloyd's H never increases (gain dt <= 1); the predecessor's law, clipped or
not, has dH/dt <= 0 in continuous time at every sample."""

import pytest
from hypothesis import given

from coverage_ctrl.verification import PROPERTIES

from ._support import LLOYD, NAIVE_CLIP, UNSATURATED, check, scaled


@scaled("lloyd_descent")
@given(case=PROPERTIES["lloyd_descent"].strategy)
def test_lloyd_never_increases_the_coverage_cost(case):
    check("lloyd_descent", LLOYD, case)


@pytest.mark.parametrize("subject", [UNSATURATED, NAIVE_CLIP], ids=lambda s: s.name)
@scaled("unsaturated_descent")
@given(case=PROPERTIES["unsaturated_descent"].strategy)
def test_unsaturated_law_descends_h_in_continuous_time(subject, case):
    check("unsaturated_descent", subject, case)
