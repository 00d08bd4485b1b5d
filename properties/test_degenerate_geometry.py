"""Near-degenerate geometry (issue 8): lined-up, co-circular, lattice, clustered and edge-hugging
agents, thin regions far from the origin. The partition is checked against shapely and, where
shapely disagrees, against the exact rational clip; the derivatives against finite differences;
short closed-loop runs started from such states against the BLF claims."""

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from coverage_ctrl import GaussianMixture, Region, Scenario
from coverage_ctrl.analysis.checks import exact_cell_moments
from coverage_ctrl.verification.partition import GeometryCase, degenerate_geometry_cases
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

#: Deep-run find: seven nearly collinear agents; Qhull reported its point at infinity (index 7)
#: as coplanar and the twin search indexed past the agents (IndexError).
LINED_UP_SEVEN = GeometryCase(Region.from_vertices(
    [(2.435721164080319, -2.2900197646541143), (1.9033954806048576, -4.507947871690119),
     (2.2560006369703243, -4.481970870473408), (2.553755724235085, -2.874925539464985)]), np.array(
    [[2.445541510293535, -3.1444244711398874], [2.416508989151496, -3.2900690502556094],
     [2.3874764680094587, -3.4357136293713313], [2.3584439468674177, -3.5813582084870528],
     [2.329411425725377, -3.7270027876027743], [2.3003789045833396, -3.872647366718496],
     [2.2713463834412995, -4.018291945834218]]))
#: Deep-run find: eight co-circular agents and a Gaussian bump; GEOS gave agent 7 its
#: neighbour's cell (and the bump's mass): the reference must be the exact cell, integrated.
COCIRCULAR_BUMP = GeometryCase(Region.from_vertices(
    [(22.843689280417898, -0.2513204395544064), (11.818734571303327, 0.0),
     (13.725704578674112, -4.7495369921688795), (23.2767497112766, -5.650812943283308)]), np.array(
    [[20.242825786057736, -2.1103639251426918], [19.936306753878192, -1.3703615205293656],
     [19.196304349264867, -1.063807236663543], [18.45630194465154, -1.3703615205293653],
     [18.149782912472, -2.1103639251426918], [18.456090466394958, -2.850577808012599],
     [19.196304349264867, -3.157513274797636], [19.936306753878192, -2.8503663297560182]]),
    GaussianMixture([[14.76880227, -0.93341839]], [[[1.31286111, 0.0], [0.0, 1.31286111]]], [0.27287709],
                    base=0.0009702646925544514, degree=10, refine=1))

#: Deep-run find: eleven co-circular agents round no centre; GEOS returned a GeometryCollection
#: for one cell and the mixture's reference quadrature crashed on it.
COCIRCULAR_ELEVEN = GeometryCase(Region.from_vertices(
    [(1.5802542541654332, 0.9318937821243571), (0.08780601790838638, 1.6752550169340032),
     (0.11242613998502693, -0.07055102522887358)]), np.array(
    [[0.5760578285874465, 0.9525181421999727], [0.5676500414238843, 0.98115243565594],
     [0.5450960929458342, 1.0006955432583577], [0.5155567024399015, 1.0049426664335774],
     [0.48841041767597937, 0.9925453735741049], [0.4722759922590966, 0.9674397175749284],
     [0.4722759922590966, 0.937596566825017], [0.4884104176759793, 0.9124909108258406],
     [0.5155567024390186, 0.9000936179602276], [0.5450960929474101, 0.9043407411381369],
     [0.5676500414224697, 0.9238838487449146]]),
    GaussianMixture([[0.08780602, -0.07055103]], [[[0.03047839, 0.0], [0.0, 0.03047839]]], [0.2],
                    base=0.03865147322624792, degree=10, refine=1))
#: Deep-run find: a cluster 1e-8 D wide 7e10 from the origin; its cells are right (to 1e-14 of the
#: exact ones) but rounding a thin cell's vertices there made it self-intersecting, and the
#: reference's buffer of it lost the agent.
FAR_THIN_CLUSTER = GeometryCase(Region.from_vertices(
    [(7.0975878883297760e+10, -6.9129442147401892e+02), (7.0975878918996231e+10, -5.3754865371857238e+02),
     (7.0975879036475693e+10, -3.1036159122337416e+01), (7.0975879188080414e+10, 6.2293494277020352e+02),
     (7.0975879199354538e+10, 6.7176514350229843e+02), (7.0975879051447128e+10, 3.4155711998602683e+01),
     (7.0975878930883194e+10, -4.8586506121763023e+02)]), np.array(
    [[7.0975879095917816e+10, 2.2550545820640440e+02], [7.0975879095917786e+10, 2.2550547168849454e+02],
     [7.0975879095917831e+10, 2.2550548650027645e+02], [7.0975879095917862e+10, 2.2550546836004276e+02],
     [7.0975879095917831e+10, 2.2550545820640440e+02], [7.0975879095917831e+10, 2.2550546762355094e+02],
     [7.0975879045313370e+10, 7.6138301358278824e+00], [7.0975879025170853e+10, -7.9628477566583683e+01],
     [7.0975879006891785e+10, -1.5850221744787007e+02]]))


@given(degenerate_geometry_cases())
@example(COCIRCULAR_ELEVEN)
@example(FAR_THIN_CLUSTER)
@example(LINED_UP_SEVEN)
@example(COCIRCULAR_BUMP)
@example(HULL_SLIVER)
@example(WALL_COCIRCULAR)
@example(FAR_LATTICE)
def test_degenerate_cells_tile_the_region_and_agree_with_references(case):
    check("partition", CORE, case)


@given(st.sampled_from([HULL_SLIVER, WALL_COCIRCULAR, LINED_UP_SEVEN, FAR_THIN_CLUSTER]))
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


#: Found in the full test run (issue 25's CI): three centres in a line, the middle one exactly
#: between the others, 1.25e-4 from each. Its cell is a strip that a move of 1e-8 off the line
#: turns into a wedge (centroid Jacobian 8e6); blf-sign must leave the line at full speed, and at
#: 1% of the closest gap per step V rose by a third of V(0) in one step. local_safe_dt now also
#: bounds each centroid's first-order move.
COLLINEAR_MIDPOINT = Scenario(
    Region(np.array([[0.5000000000000001, 0.8660254037844386], [-1.0, 3.5254315917032006e-16],
                     [0.4999999999999997, -0.8660254037844387]]), np.array([0.5, 0.5000000000000001, 0.4999999999999997])),
    np.array([[0.2499999999999999, 0.1732050807568879, 0.0], [0.25024999999999986, 0.1732050807568879, 0.0],
              [0.10437795012177026, 0.09358310452102395, 1.0]]),
    np.full(3, 0.08660254037844389), np.full(3, -0.5), np.ones(3), name="hypothesis-degenerate")


@scaled("blf_invariance")
@given(degenerate_scenarios(max_agents=8), st.floats(0.05, 1.0), st.integers(10, 30))
@example(COLLINEAR_MIDPOINT, 1.0, 10)
def test_blf_runs_from_degenerate_states_keep_the_claims(scenario, dt_fraction, steps):
    check("blf_invariance", BLF_SIGN, TrajectoryCase(scenario, dt_fraction, steps))
