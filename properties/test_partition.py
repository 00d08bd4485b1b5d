"""Property 1: cells tile the region, agents and centroids lie in their own cells, the
neighbour relation is symmetric and matches shared edges, cells agree with shapely."""

from hypothesis import example, given

from coverage_ctrl.verification.partition import geometry_cases

from ._support import (
    CORE,
    CORRELATED_BUMP,
    ONE_AGENT_MIXTURE,
    SHARP_CORNER_BUMP,
    THIN_BUMP_NEAR_AGENT,
    TWO_AGENTS_UNIFORM,
    check,
)


@given(geometry_cases())
@example(SHARP_CORNER_BUMP)
@example(CORRELATED_BUMP)
@example(THIN_BUMP_NEAR_AGENT)
@example(ONE_AGENT_MIXTURE)
@example(TWO_AGENTS_UNIFORM)
def test_cells_tile_the_region_and_agree_with_shapely(case):
    check("partition", CORE, case)
