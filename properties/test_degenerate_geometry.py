"""Near-degenerate geometry (issue 8): lined-up, co-circular, lattice, clustered and edge-hugging
agents, thin regions far from the origin. The partition is checked against shapely and, where
shapely disagrees, against the exact rational clip; the derivatives against finite differences;
short closed-loop runs started from such states against the BLF claims."""

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from coverage_ctrl import Region
from coverage_ctrl.checks import exact_cell_moments
from coverage_ctrl.verification.geometry import GeometryCase, degenerate_geometry_cases
from coverage_ctrl.verification.trajectories import TrajectoryCase, degenerate_scenarios

from ._support import BLF_SIGN, CORE, check, scaled

#: The issue's case: four nearly collinear agents on the hull of the agent set (masses summed to 9.36).
HULL_SLIVER = GeometryCase(Region.rectangle(-1, -1, 2, 2), np.array([
    [0.4146558493556708, 0.7344835717887294], [0.5134848589003638, 0.800342276730279],
    [0.6123138684450569, 0.8662009816718286], [0.7111428779897498, 0.9320596866133782],
    [0.40481390053357, 0.9419999205531635], [0.5925726378155395, 0.9814905722386722]]))
#: Found while building the repair pass: agents 1e-9 from a wall, co-circular to 1e-18; Qhull's
#: diagonal drops a Voronoi edge 4e-8 long.
WALL_COCIRCULAR = GeometryCase(Region.from_vertices([(0, 0), (4, 0), (1, 3)]), np.array(
    [[1.0, 1e-9], [1.0 + 1e-9, 2e-9], [2.0, 1e-9], [3e-9, 1e-9], [1.0, 1.0], [2.0, 0.5]]))
#: A unit square 1e8 from the origin with a jittered lattice.
FAR_LATTICE = GeometryCase(Region.rectangle(1e8, 1e8, 1e8 + 1, 1e8 + 1), 1e8 + np.array(
    [[(i + 0.5) / 4, (j + 0.5) / 4] for i in range(4) for j in range(4)]) + 1e-13)


@given(degenerate_geometry_cases())
@example(HULL_SLIVER)
@example(WALL_COCIRCULAR)
@example(FAR_LATTICE)
def test_degenerate_cells_tile_the_region_and_agree_with_references(case):
    check("partition", CORE, case)


@given(st.sampled_from([HULL_SLIVER, WALL_COCIRCULAR]))
def test_regression_cases_equal_the_exact_rational_cells(case):
    from coverage_ctrl import tessellate

    t = tessellate(case.points, case.region)
    for i in range(len(case.points)):
        area, centroid = exact_cell_moments(case.points, case.region, i)
        assert abs(t.mass[i] - area) <= 1e-12 * case.region.area, i
        assert np.abs(t.centroid[i] - centroid).max() <= 1e-12 * case.region.diameter, i


@scaled("finite_differences")
@given(degenerate_geometry_cases(max_agents=8, max_offset=1e3))
def test_degenerate_configurations_have_exact_derivatives(case):
    check("finite_differences", CORE, case)


@scaled("blf_invariance")
@given(degenerate_scenarios(max_agents=8), st.floats(0.05, 1.0), st.integers(10, 30))
def test_blf_runs_from_degenerate_states_keep_the_claims(scenario, dt_fraction, steps):
    check("blf_invariance", BLF_SIGN, TrajectoryCase(scenario, dt_fraction, steps))
