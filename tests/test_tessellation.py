import numpy as np
import pytest
import shapely

from coverage_ctrl import (
    AgentError,
    GaussianMixture,
    Region,
    TessellationError,
    ZeroMassError,
    random_points,
    tessellate,
)
from coverage_ctrl.geometry.exact import exact_cell

from _helpers import agents, density_for, exact_cell_moments, make_region


def shapely_cells(points: np.ndarray, region: Region) -> list:
    """Reference cells: shapely's Voronoi polygons clipped to the region."""
    poly = region.to_shapely()
    if len(points) == 1:
        return [poly]
    vor = shapely.voronoi_polygons(shapely.MultiPoint(points), extend_to=poly, ordered=True)
    return [shapely.intersection(c, poly) for c in vor.geoms]


def assert_matches_shapely(t, region, rtol=1e-9):
    ref = shapely_cells(t.points, region)
    scale = region.area
    for i, (cell, r) in enumerate(zip(t.cells, ref, strict=True)):
        mine = shapely.Polygon(cell)
        assert mine.is_valid, i
        assert shapely.symmetric_difference(mine, r).area <= rtol * scale, i
        assert t.mass[i] == pytest.approx(r.area, rel=1e-9, abs=1e-12 * scale)
        assert np.allclose(t.centroid[i], np.asarray(r.centroid.coords[0]),
                           atol=1e-9 * region.diameter)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 30, 200])
def test_cells_equal_shapely_and_tile_the_region(region, n):
    t = tessellate(agents(region, n, seed=n), region)
    assert_matches_shapely(t, region)
    assert t.mass.sum() == pytest.approx(region.area, rel=1e-12)
    # each agent and its centroid lie in its own cell
    for i, cell in enumerate(t.cells):
        poly = shapely.Polygon(cell)
        assert poly.buffer(1e-9 * region.diameter).contains(shapely.Point(t.points[i]))
        assert poly.buffer(1e-9 * region.diameter).contains(shapely.Point(t.centroid[i]))


def test_cells_are_counter_clockwise_without_repeats(region):
    t = tessellate(agents(region, 25, seed=5), region)
    for cell in t.cells:
        x, y = cell[:, 0], cell[:, 1]
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
        assert np.all(np.linalg.norm(cell - np.roll(cell, 1, axis=0), axis=1) > 0)


def test_neighbors_share_an_edge_on_the_bisector(region):
    t = tessellate(agents(region, 40, seed=6), region)
    i, k = t.neighbors.T
    assert np.all(i < k)
    assert len(np.unique(t.neighbors, axis=0)) == len(t.neighbors)
    zi, zk = t.points[i], t.points[k]
    for end in (t.edges[:, 0], t.edges[:, 1]):  # equidistant from both agents
        assert np.allclose(np.linalg.norm(end - zi, axis=1), np.linalg.norm(end - zk, axis=1),
                           rtol=1e-9, atol=1e-12 * region.diameter)
    assert np.all(np.linalg.norm(t.edges[:, 1] - t.edges[:, 0], axis=1) > 0)
    # canonical orientation: agent i on the left of each edge (CCW around cell i)
    d, w = t.edges[:, 1] - t.edges[:, 0], zi - t.edges[:, 0]
    assert np.all(d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0] > 0)
    # the relation matches shapely's: cells that touch along a segment
    ref = shapely_cells(t.points, region)
    pairs = set(map(tuple, t.neighbors.tolist()))
    for a in range(t.n):
        for b in range(a + 1, t.n):
            shared = shapely.intersection(ref[a], ref[b]).length
            assert ((a, b) in pairs) == (shared > 1e-9 * region.diameter), (a, b, shared)


def test_cost_matches_an_independent_quadrature(region):
    z = agents(region, 9, seed=7)
    t = tessellate(z, region)
    # polar moment of each shapely cell about its agent, by a fine triangle-fan Gauss rule
    from coverage_ctrl import triangle_rule

    bary, w = triangle_rule(4)
    for i, cell in enumerate(shapely_cells(z, region)):
        tri = shapely.delaunay_triangles(cell)
        h = 0.0
        for g in tri.geoms:
            a, b, c = np.asarray(g.exterior.coords)[:3]
            pts = bary @ np.array([a, b, c])
            h += g.area * np.sum(w * ((pts - z[i]) ** 2).sum(1))
        assert t.cost[i] == pytest.approx(h, rel=1e-10)


# ---- legal but awkward inputs -------------------------------------------------------------

def test_single_agent_owns_the_region(region):
    t = tessellate(region.center[None], region)
    assert t.mass[0] == pytest.approx(region.area, rel=1e-13)
    assert len(t.neighbors) == 0
    assert shapely.symmetric_difference(shapely.Polygon(t.cells[0]), region.to_shapely()).area < 1e-12


def test_two_agents_split_a_square_exactly():
    sq = Region.rectangle(0, 0, 1, 1)
    t = tessellate([(0.2, 0.5), (0.6, 0.5)], sq)
    assert np.allclose(t.mass, [0.4, 0.6])
    assert np.allclose(t.centroid, [[0.2, 0.5], [0.7, 0.5]])
    assert t.neighbors.tolist() == [[0, 1]]


def test_collinear_agents_give_strips():
    sq = Region.rectangle(0, 0, 4, 1)
    z = np.column_stack([np.array([0.5, 1.5, 2.5, 3.5]), np.full(4, 0.5)])
    t = tessellate(z, sq)
    assert np.allclose(t.mass, 1.0)
    assert np.allclose(t.centroid, z)
    assert t.neighbors.tolist() == [[0, 1], [1, 2], [2, 3]]


def test_four_cocircular_agents_have_no_zero_length_neighbour_edge():
    sq = Region.rectangle(-1, -1, 1, 1)
    z = 0.5 * np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=float)
    t = tessellate(z, sq)
    assert np.allclose(t.mass, 1.0)
    # opposite agents meet only at the degenerate vertex (0, 0): not neighbours
    assert t.neighbors.tolist() == [[0, 1], [0, 3], [1, 2], [2, 3]]
    assert_matches_shapely(t, sq)


def test_agent_a_nanometre_from_the_boundary():
    region = make_region("pentagon")
    z = agents(region, 10, seed=8)
    # push agent 0 to 1e-9 from the first edge
    z[0] = z[0] + (region.slack(z[:1])[0, 0] - 1e-9) * region.A[0]
    assert region.slack(z[:1])[0, 0] == pytest.approx(1e-9, abs=1e-10)
    t = tessellate(z, region)
    assert np.all(np.isfinite(t.centroid)) and np.all(t.mass > 0)
    assert_matches_shapely(t, region)


def test_two_agents_1e7_apart():
    region = make_region("rectangle")
    z = agents(region, 10, seed=9)
    z[1] = z[0] + [1e-7, 0.0]
    t = tessellate(z, region)
    assert np.all(np.isfinite(t.centroid)) and np.all(t.mass > 0)
    assert [0, 1] in t.neighbors.tolist()
    assert_matches_shapely(t, region, rtol=1e-8)


def _awkward_cases():
    rect, pent = make_region("rectangle"), make_region("pentagon")
    near_bnd = agents(pent, 10, seed=8)
    near_bnd[0] = near_bnd[0] + (pent.slack(near_bnd[:1])[0, 0] - 1e-9) * pent.A[0]
    close = agents(rect, 10, seed=9)
    close[1] = close[0] + [1e-7, 0.0]
    close_diag = agents(rect, 10, seed=19)
    close_diag[3] = close_diag[2] + [7e-8, -7e-8]
    sq = Region.rectangle(-1, -1, 1, 1)
    return {
        "nanometre_from_boundary": (near_bnd, pent),
        "1e-7_apart": (close, rect),
        "1e-7_apart_diagonal": (close_diag, rect),
        "cocircular": (0.5 * np.array([[1.0, 0], [0, 1], [-1, 0], [0, -1]]), sq),
        "collinear": (np.column_stack([np.linspace(-0.9, 0.9, 5), np.full(5, 0.3)]), sq),
        "two": (np.array([[0.1, 0.2], [0.3, -0.5]]), sq),
    }


@pytest.mark.parametrize("case", sorted(_awkward_cases()))
def test_awkward_inputs_match_exact_rational_cells(case):
    z, region = _awkward_cases()[case]
    t = tessellate(z, region)
    for i in range(len(z)):
        area, centroid = exact_cell_moments(z, region, i)
        assert t.mass[i] == pytest.approx(area, rel=1e-12), i
        assert np.abs(t.centroid[i] - centroid).max() <= 1e-12 * region.diameter, i


def test_region_far_from_the_origin_keeps_precision():
    base = np.array([1e4, -2e4])
    region = Region.from_vertices(np.array([(0, 0), (3, 0), (3, 2), (0, 2)]) + base)
    z = agents(Region.rectangle(0, 0, 3, 2), 12, seed=10) + base
    t = tessellate(z, region)
    ref = tessellate(z - base, Region.rectangle(0, 0, 3, 2))
    assert np.allclose(t.mass, ref.mass, rtol=1e-9)
    assert np.allclose(t.centroid - base, ref.centroid, atol=1e-9)


def test_results_are_deterministic_and_inputs_untouched(region):
    z = agents(region, 50, seed=11)
    z_copy = z.copy()
    a, b = tessellate(z, region), tessellate(z, region)
    assert np.array_equal(a.centroid, b.centroid) and np.array_equal(a.neighbors, b.neighbors)
    assert np.array_equal(z, z_copy) and z.flags.writeable


# ---- bad inputs --------------------------------------------------------------------------

def test_agent_outside_is_named():
    sq = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(AgentError, match=r"agent\(s\) 2 .*agent 2 at \(1\.5, 0\.5\)") as err:
        tessellate([(0.2, 0.2), (0.5, 0.5), (1.5, 0.5)], sq)
    assert err.value.agents == (2,)


def test_agent_on_the_boundary_is_rejected():
    with pytest.raises(AgentError, match="strictly inside"):
        tessellate([(0.0, 0.5), (0.5, 0.5)], Region.rectangle(0, 0, 1, 1))


@pytest.mark.parametrize("gap", [0.0, 1e-15])
def test_duplicate_agents_are_named(gap):
    sq = Region.rectangle(0, 0, 1, 1)
    z = [(0.2, 0.2), (0.5, 0.5), (0.7, 0.2), (0.5 + gap, 0.5)]
    with pytest.raises(AgentError, match="agents 1 and 3") as err:
        tessellate(z, sq)
    assert set(err.value.agents) == {1, 3}


def test_nan_agent_is_named():
    with pytest.raises(AgentError, match=r"rows 1 hold NaN"):
        tessellate([(0.2, 0.2), (np.nan, 0.5)], Region.rectangle(0, 0, 1, 1))


def test_bad_shapes_and_types():
    sq = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(AgentError, match="shape"):
        tessellate(np.zeros((3, 3)), sq)
    with pytest.raises(AgentError, match="at least one"):
        tessellate(np.zeros((0, 2)), sq)
    with pytest.raises(TypeError, match="Region"):
        tessellate([(0.5, 0.5)], sq.vertices)
    with pytest.raises(TypeError, match="density"):
        tessellate([(0.5, 0.5)], sq, density=3.0)


def test_zero_mass_cell_is_an_error_naming_the_agent():
    sq = Region.rectangle(0, 0, 100, 100)
    tiny = GaussianMixture([[1.0, 1.0]], [np.eye(2) * 0.5], [1.0], base=0.0, degree=4)
    with pytest.raises(ZeroMassError, match="agents 1 ") as err:
        tessellate([(1.0, 1.0), (99.0, 99.0)], sq, tiny)
    assert err.value.agents == (1,)


def test_gaussian_mixture_cells_tile_the_density_mass(region):
    d = density_for("gmm", region)
    z = agents(region, 15, seed=12)
    t = tessellate(z, region, d)
    whole = tessellate(region.center[None], region, d)
    assert t.mass.sum() == pytest.approx(whole.mass[0], rel=1e-9)


# ---- issue 8: near-degenerate agents, far offsets, densities, the consistency check -------

#: From the issue: four nearly collinear agents on the hull of the agent set. Qhull returns
#: slivers whose circumcentres lie ~1e14 away; the old edge extents summed the masses to 9.36.
HULL_SLIVER_SQUARE = (Region.rectangle(-1, -1, 2, 2), np.array([
    [0.4146558493556708, 0.7344835717887294], [0.5134848589003638, 0.800342276730279],
    [0.6123138684450569, 0.8662009816718286], [0.7111428779897498, 0.9320596866133782],
    [0.40481390053357, 0.9419999205531635], [0.5925726378155395, 0.9814905722386722]]))
#: Its triangle twin (found by the same probe): the old code raised a spurious ZeroMassError.
HULL_SLIVER_TRIANGLE = (Region.from_vertices([(-1, -1), (2, -1), (0.5, 2)]), np.array([
    [-0.5413606339164143, -0.8639739945126594], [-0.39085171221172577, -0.8064737366786198],
    [-0.24034279050703722, -0.7489734788445802], [-0.08983386880234867, -0.6914732210105405],
    [1.1858017918072905, 0.20952801089329398], [0.6076124421540785, -0.3174090620583673]]))


def assert_exact(t, region, z, rtol=1e-12):
    """Every cell against the exact rational clip, and the masses tile the region."""
    assert t.mass.sum() == pytest.approx(region.area, rel=1e-12)
    for i in range(len(z)):
        area, centroid = exact_cell_moments(z, region, i)
        assert t.mass[i] == pytest.approx(area, rel=rtol, abs=1e-14 * region.area), i
        assert np.abs(t.centroid[i] - centroid).max() <= rtol * region.diameter, i


def assert_exact_moments(t, region, z, centroid_rtol=1e-10):
    """Every cell's mass to 1e-12 of the region's area (not of the cell's: the regression cells
    below are 1e-10 of the region and smaller) and its centroid to ``centroid_rtol`` D, against
    the exact rational clip."""
    for i in range(len(z)):
        area, centroid = exact_cell_moments(z, region, i)
        assert abs(t.mass[i] - area) <= 1e-12 * region.area, i
        assert np.abs(t.centroid[i] - centroid).max() <= centroid_rtol * region.diameter, i


@pytest.mark.parametrize("case", [HULL_SLIVER_SQUARE, HULL_SLIVER_TRIANGLE], ids=["square", "triangle"])
def test_nearly_collinear_hull_agents_give_exact_cells(case):
    region, z = case
    assert_exact(tessellate(z, region), region, z)


@pytest.mark.parametrize("shape", ["square", "triangle"])
def test_four_evenly_spaced_agents_on_a_segment_plus_two(shape):
    # the probe of the issue: 7 of 300 such configurations gave wrong masses before
    region = HULL_SLIVER_SQUARE[0] if shape == "square" else HULL_SLIVER_TRIANGLE[0]
    rng = np.random.default_rng(8)
    lo, hi = region.vertices.min(0), region.vertices.max(0)
    done = 0
    while done < 40:
        a = rng.uniform(lo, hi)
        line = a + np.linspace(0, 1, 4)[:, None] * rng.uniform(-0.5, 0.5, 2)
        z = np.vstack([line, rng.uniform(lo, hi, (2, 2))])
        if not region.contains(z).all():
            continue
        assert_exact(tessellate(z, region), region, z, rtol=1e-10)
        done += 1


@pytest.mark.parametrize("eps", [1e-15, 1e-12, 1e-9, 1e-6, 1e-3])
def test_collinear_agents_with_tiny_perturbations(eps):
    region = Region.rectangle(0, 0, 1, 1)
    rng = np.random.default_rng(int(-np.log10(eps)))
    x = np.linspace(0.1, 0.9, 7)
    z = np.column_stack([x, 0.5 + 0.3 * (x - 0.5)]) + eps * rng.standard_normal((7, 2))
    assert_exact(tessellate(z, region), region, z, rtol=1e-10)


@pytest.mark.parametrize("jitter", [0.0, 1e-13, 1e-9])
@pytest.mark.parametrize("lattice", ["square", "hexagonal"])
def test_lattices_with_tiny_jitter(lattice, jitter):
    region = Region.rectangle(0, 0, 1, 1)
    g = (np.arange(6) + 0.5) / 6
    X, Y = np.meshgrid(g, g)
    if lattice == "hexagonal":
        X = X + (np.arange(6)[:, None] % 2) * 0.5 / 6 - 0.25 / 6
    z = np.column_stack([X.ravel(), Y.ravel()])
    z = z + jitter * np.random.default_rng(1).standard_normal(z.shape)
    t = tessellate(z, region)
    assert_exact(t, region, z, rtol=1e-10)


def test_agents_hugging_an_edge_and_a_corner():
    region = Region.from_vertices([(0, 0), (4, 0), (1, 3)])
    z = np.array([[1.0, 1e-9], [1.0 + 1e-9, 2e-9], [2.0, 1e-9], [1e-9 * 3, 1e-9], [1.0, 1.0], [2.0, 0.5]])
    assert_exact(tessellate(z, region), region, z, rtol=1e-9)


@pytest.mark.parametrize("offset", [1e4, 1e8])
def test_far_offset_region_is_as_accurate_as_at_the_origin(offset):
    base = np.array([offset, -0.5 * offset])
    local = Region.from_vertices([(0, 0), (3, 0), (3.5, 2), (0, 2)])
    region = Region.from_vertices(local.vertices + base)
    z = agents(local, 12, seed=10) + base
    t = tessellate(z, region)
    ref = tessellate(z - base, local)  # z - base is exact here (Sterbenz), so this is the same problem
    assert t.mass.sum() == pytest.approx(region.area, rel=1e-12)
    assert np.allclose(t.mass, ref.mass, rtol=1e-12, atol=0)
    ulp = np.spacing(offset)
    assert np.abs(t.centroid - base - ref.centroid).max() <= 2 * ulp + 1e-12


def test_negative_density_at_a_node_names_the_agent_and_point():
    from coverage_ctrl import DensityError, FunctionDensity

    sq = Region.rectangle(0, 0, 1, 1)
    strip = FunctionDensity(lambda q: np.where(np.abs(q[:, 0] - 0.8) < 0.05, -1.0, 1.0), degree=6)
    with pytest.raises(DensityError, match=r"density must be finite and >= 0.*is -1\.0 at \(0\.[78].*agent 1") as err:
        tessellate([(0.25, 0.5), (0.75, 0.5)], sq, strip)
    assert err.value.agents == (1,)
    nan = FunctionDensity(lambda q: np.where(q[:, 1] > 0.9, np.nan, 1.0), degree=6)
    with pytest.raises(DensityError, match="nan"):
        tessellate([(0.25, 0.5), (0.75, 0.5)], sq, nan)


def test_a_corrupted_tessellation_raises_instead_of_returning(monkeypatch):
    from coverage_ctrl import TessellationError
    from coverage_ctrl.geometry import tessellation as tmod

    real = tmod._edge_extents

    def too_long(*args, **kw):  # every Voronoi edge overshoots its far end by 5%
        ext = real(*args, **kw)
        return ext._replace(hi=ext.hi + 0.05 * np.where(np.isfinite(ext.hi - ext.lo), ext.hi - ext.lo, 0.0))

    monkeypatch.setattr(tmod, "_edge_extents", too_long)
    region, z = HULL_SLIVER_SQUARE
    with pytest.raises(TessellationError, match=r"consistency check.*nothing was returned") as err:
        tessellate(z, region, engine="reference")
    assert len(err.value.agents) > 0


#: Deep-run finds (issue 8): agents 1e-9 D apart on a line (the same y), whose distances to a
#: boundary piece ~1 D away differ by 1e-19 and tie to rounding: the middle agent's two boundary
#: pieces went to a neighbour and the check raised TessellationError on a valid input.
LINED_UP_CLOSE = [
    ([(1.0, 0.0), (6.0715321659188248e-17, 1.0), (-0.93767602558554985, -0.34751067759435433),
      (-1.8388068845354155e-16, -1.0)],
     [(0.01558099360361251, -0.0868776693985886), (0.0155809947929566, -0.0868776693985886),
      (0.01558099405550432, -0.0868776693985886)]),
    ([(0.27344196898922163, 0.25582423627643247), (0.5323439988884568, 0.7905414405893108),
      (0.0, 1.1858079247984865), (-0.7439963011150574, 0.9394127636512957),
      (-0.7281181485562129, 0.8818390283854411), (0.0, 0.25582423627643247)],
     [(0.0158291695882438, 0.5656215402254781), (0.01582916929949203, 0.5656215399853657),
      (0.0158291697171067, 0.5656215403326343)]),
    ([(43.97475432898019, 8.677654518905209), (48.3576760567302, 20.890773670273887),
      (40.064646926878844, 6.25337143307479), (30.69639439726708, -15.576256734449387),
      (31.369941061235494, -15.111478297324627)],
     [(36.62298597398259, -4.138718615629518), (36.62298591415666, -4.138718615629518),
      (36.6229859325971, -4.138718615629518), (36.53958878749479, -3.9392153349355716),
      (36.50426146109628, -3.9096609662446244), (36.62194796565381, -4.1146170655827685),
      (36.62298592553726, -4.138718615629518), (36.34266103288228, -4.138718615629518),
      (42.07610488535223, 8.20507313667488)]),
]


@pytest.mark.parametrize("vertices, points", LINED_UP_CLOSE)
def test_close_agents_on_a_line_own_their_boundary_pieces(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    # a Voronoi vertex where nearly parallel bisectors meet is ill-conditioned (3e-11 D in the
    # second case); the strip cell's centroid was 5e-8 D off before its pieces shared its edges' ends
    assert_exact_moments(tessellate(z, region), region, z)


#: Deep-run finds (issue 8): a region vertex nearly on the line of its neighbours (1e-11 off in
#: the first, collinear to rounding in the second). A Voronoi edge's end point 0.1 D down one edge
#: was also within tolerance of its nearly parallel neighbour's line and ended that edge's piece:
#: a cell's boundary did not close and tessellate raised TessellationError on a valid input.
FLAT_VERTEX = [
    ([(0.27001561016644748, 0.0), (-0.26852365671875489, 8.8166973721826025e-12), (-0.70839195176054592, 0.0),
      (-1.3185016685671438, -8.4992380057895001e-03), (-1.5204014944009971, -0.8558980049241639),
      (-0.32573214655799998, -0.37594375376450756)],
     [(-0.33663948672947874, -0.36901412186450444), (-0.7052918887286038, -0.09801633696867386),
      (-0.13279856935841206, -0.0364228962554925)]),
    ([(0.34793912192977794, 1.4755532283225588), (-0.01597218898671575, 1.530610463946786),
      (0.0, 1.4755532283225588), (0.09556367398555032, 1.146138661609466)],
     [(0.06678818678046917, 1.2468191854306283), (0.0988407798631629, 1.488820269848622)]),
    ([(0.9389551964869525, 3.981956279426912), (-0.04310285593976754, 4.130534792837106),
      (0.0, 3.981956279426912), (0.2578899658838222, 3.0929918034052095)],
     [(0.18023588348917902, 3.3646901985226978), (1.0755260789186982e-03, 3.9822682911919638),
      (0.26673362674080181, 4.0177589724779663)]),
]


@pytest.mark.parametrize("vertices, points", FLAT_VERTEX)
def test_a_nearly_flat_region_vertex_does_not_cut_its_neighbour_edge(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z)


#: Deep-run finds (issue 8, second 100 000 run), each raised TessellationError on a valid input:
#: agents 1e-9 D apart and collinear to 4e-17 D, whose three edges put their common Voronoi vertex
#: up to 5e-10 D apart (the cross product that places it cancelled; now error-free products), and
#: a corner of 3e-4 rad with an edge 2e-11 D long across it, whose ends were cut into both of the
#: corner's edges (a cut point now lies on its nearest edge, and on the other only at the corner).
CANCELLING_VERTEX = [
    ([(0.8190754546529108, 0.5736858021470703), (0.09516674396141477, 0.9954613457306027), (-0.5000000000000004, -0.8660254037844383)],
     [(0.1380807328714417, 0.23437391469774493), (0.13808073023946196, 0.2343739168990176), (0.1380807307197268, 0.23437391649734512)]),
    ([(0.36233795707335115, -8.133619316291592), (2.245041285832909, -8.84233176406166), (1.3, -7.183139310138948)],
     [(1.0824763257446737, -8.255344281952748), (1.0824763313048598, -8.255344269276176), (1.0824763140245606, -8.25534430867323), (1.08247635046874, -8.255344225584778), (1.082476326326616, -8.255344280625987), (1.0139891939629133, -8.22530453623169), (0.9517079062882455, -8.197986801364184), (0.9075360992801678, -8.178612161599403)]),
    ([(54.348232975253325, 101.10974977949802), (56.152702745363065, 101.74657398513023), (55.76269072175809, 101.60905859261139)],
     [(55.30054702543392, 101.44583620612676), (54.41895586336928, 101.13471521791374), (56.152702650514705, 101.7465739516721), (56.152702585358135, 101.74657392868788), (55.762691983481574, 101.60905501627927), (55.57200452558327, 101.54166887201144), (55.59248589742598, 101.54894061723026), (54.626864260004545, 101.20809902342245), (55.513643487150375, 101.52110503012955)]),
    ([(-0.4056630519954538, -0.912799425709416), (1.1643470995354483, 0.2698686891449482), (6.686102943409544e-06, 7.436129869115016e-06), (0.0, 0.0)],
     [(-0.07711777536096401, -0.4977586778986594), (-0.07711777340813933, -0.4977586794445108), (-0.07711777903137343, -0.4977586749931719)]),
    ([(-0.4056630519954539, -0.912799425709416), (1.1643470995354483, 0.2698686891449482), (0.0, 0.0)],
     [(-0.04222773238786059, -0.5273273136487029), (-0.0422277305756899, -0.5273273153572748), (-0.04222773579390549, -0.5273273104373759)]),
]


@pytest.mark.parametrize("vertices, points", CANCELLING_VERTEX)
def test_nearly_collinear_close_agents_and_sharp_corners_close_their_cells(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-9)


def test_partition_check_compares_a_cell_too_thin_to_represent_by_its_moments():
    # deep-run find: agents one coordinate spacing apart at 3e7; their cells round to fewer than
    # three vertices in the caller's coordinates and the partition check raised building polygons
    from coverage_ctrl import Uniform
    from coverage_ctrl.verification.partition import GeometryCase, check_partition
    from coverage_ctrl.verification.subjects import REFERENCE

    vertices, points = (
[(-33851417.64389435, -25912678.622564886), (-33851417.83952646, -25912679.033399787), (-33851418.28814666, -25912679.976228945), (-33851418.50286069, -25912680.427789543), (-33851418.3924078, -25912680.19589571), (-33851417.788100645, -25912678.925886992)],
     [(-33851417.92802702, -25912679.21950275), (-33851417.92802702, -25912679.219502747), (-33851417.92802702, -25912679.219502743), (-33851417.92802701, -25912679.219502747), (-33851418.083963, -25912679.547639266), (-33851418.0350433, -25912679.444541402), (-33851418.36749138, -25912680.14328715), (-33851417.77785721, -25912678.9040977)]
    )
    region, z = Region.from_vertices(vertices), np.array(points)
    assert min(len(c) for c in tessellate(z, region).cells) < 3  # the case still exercises the collapse
    out = check_partition(REFERENCE["core-math"], GeometryCase(region, z, Uniform()))
    assert out.ok, out.detail


#: Attack find (issue 8): six agents 1e-8 D apart, 0.23 D from the region's centre, inside a
#: corner of 2.3e-4 rad at an offset of 1e3. Qhull, fed the agents in the region's frame, lost
#: two of them from its joggled triangulation without reporting them; their strip cells were
#: closed by boundary pieces alone, every invariant held and centroids were 9e-8 D off.
CLUSTER_IN_A_CORNER = (
    [(-797.7017841660588, -1097.7581815276253), (-797.2952695202488, -1097.728311599968),
     (-797.4172289909046, -1097.7372035984433)],
    [(-797.701079008519, -1097.7581296878793), (-797.7010789930351, -1097.7581297042605),
     (-797.7010789946163, -1097.7581297025877), (-797.7010790336948, -1097.7581296612445),
     (-797.7010790102801, -1097.7581296860162), (-797.7010789903198, -1097.758129707133)],
)


def test_a_cluster_far_from_the_centre_is_triangulated_about_itself():
    vertices, points = CLUSTER_IN_A_CORNER
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z)


def test_an_agent_left_out_of_the_triangulation_is_never_returned_silently(monkeypatch):
    # the triangulation as it was (in the region's frame): the consistency check must see the
    # agents without a Voronoi edge and repair (or refuse), not return the strip cells
    from scipy.spatial import Delaunay

    from coverage_ctrl import TessellationError
    from coverage_ctrl.geometry import tessellation as tmod

    def uncentred(zl, diameter, joggle=False):
        return Delaunay(zl, qhull_options="QJ Qbb" if joggle else None), zl

    monkeypatch.setattr(tmod, "_delaunay", uncentred)
    vertices, points = CLUSTER_IN_A_CORNER
    region, z = Region.from_vertices(vertices), np.array(points)
    assert len(np.unique(tmod._triangulate(z, z - region.local_frame[0], region)[0].simplices)) < len(z)
    try:
        t = tessellate(z, region)
    except TessellationError:
        return
    assert_exact_moments(t, region, z)


def test_a_region_5e_6_of_its_diameter_wide_sums_its_cells_to_rounding():
    # deep-run find: the cells' areas summed to 1.5e-12 of the region's area off, which the check
    # took for a wrong partition; the rounding of the end points moves it by eps D x the perimeter
    region = Region.from_vertices([(9.7361999626007389e-02, 8.7270949095870129), (-1.6943586802813104e-05, 8.6592624287342499),
                                   (0.0, 8.6592620457573197)])
    z = np.array([(-2.1697843946288931e-06, 8.6592621017974700), (1.3084154561911272e-02, 8.6683795163482138)])
    t = tessellate(z, region)
    for i in range(len(z)):
        area, _ = exact_cell_moments(z, region, i)
        assert abs(t.mass[i] - area) <= 1e-11 * region.area, i


def test_cells_of_agents_within_rounding_of_their_boundary_are_simple_polygons():
    # deep-run find: three agents one coordinate spacing apart at 1e8; their cells' vertices sorted
    # by angle about the agent (within rounding of the cell's corner) made a self-intersecting cell
    region = Region.from_vertices([(95533649.29251824, -29552021.422723826), (95533648.5522469, -29552019.858223204),
                                   (95533648.66830835, -29552020.22850215)])
    z = np.array([(95533648.78853321, -29552020.42344205), (95533648.7885332, -29552020.42344205),
                  (95533648.7885332, -29552020.423442055), (95533648.83769114, -29552020.50314973)])
    t = tessellate(z, region)
    origin = region.center
    for i, cell in enumerate(t.cells):
        poly = shapely.Polygon(cell - origin)
        assert poly.is_valid, (i, cell)
        assert abs(poly.area - t.mass[i]) <= 1e-7 * region.area, i  # vertices rounded to the spacing at 1e8


def test_a_cut_point_near_a_corner_makes_no_spur():
    # deep-run find: three agents 4e-10 D apart; one Voronoi edge ends 6e-11 D from a corner, and the
    # point was cut into both of the corner's edges: a tiny piece there and back, whose reversed
    # half put the thin cell's (correct) centroid on its outer side, and the check refused it
    region = Region(
        [[0.37646989349212856, 0.9264288527966006], [-0.9150198239301363, -0.40340887671797987],
         [0.7670971356743443, -0.6415309691980712]],
        [0.4431097983580596, 0.305543822862223, 0.718207038523968],
    )
    z = np.array([[0.8827963905448731, 0.055411476792745475], [0.8827963909428164, 0.05541147420385096],
                  [0.8827963904697805, 0.05541147728127447]])
    assert_exact_moments(tessellate(z, region), region, z)


#: Attack finds (issue 8): cells thinner than the old fixed tolerance for "this end point is on
#: the boundary" (EDGE_RTOL D = 1e-10 D) against a wall. Voronoi vertices within it of the wall
#: were cut into the wall, so the cell's boundary pieces ran up its sides and along its top: some
#: raised TessellationError, some returned a wrong cell that passed the consistency check (a mass
#: of 4e-26 against 9e-13, a centroid 1.5e7 D off). The fifth: a bisector 6e-12 from a vertex bent
#: by 2e-9, whose end was cut into the neighbouring (nearly parallel) edge beyond its end and raised.
THIN_CELLS_AGAINST_A_WALL = [
    ([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
     [(0.5, 4.191903286859631e-13), (0.5, 6.860524677631454e-12), (0.25, 3.195078327139746e-05),
      (0.75, 1.8589651513476643e-05)]),
    ([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
     [(0.5, 1.1276518116983e-12), (0.5, 2.8823744876202337e-12), (0.25, 6.983805696073958e-06)]),
    ([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
     [(0.5, 5.180283952853701e-12), (0.5, 7.773051590324956e-12), (0.25, 4.499324810751407e-06)]),
    ([(0.0, 0.0), (0.5, -1.379896197306607e-12), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
     [(0.5, 5.180283952853701e-12), (0.5, 7.773051590324956e-12), (0.25, 4.499324810751407e-06)]),
    ([(0.0, 0.0), (0.5, -2.312697255923979e-09), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
     [(0.25, 0.5), (0.7500000000117367, 0.5)]),
]


@pytest.mark.parametrize("vertices, points", THIN_CELLS_AGAINST_A_WALL)
def test_cells_thinner_than_the_old_boundary_tolerance(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-10)


def test_stacked_agents_on_a_wall_get_exact_cells():
    # the family the first case above came from: two agents stacked within 1e-10 D of a wall and
    # one or two more beside them (before the fix: of 12 127 such inputs 10 920 raised, 916 wrong)
    region, rng, done = Region.rectangle(0.0, 0.0, 1.0, 1.0), np.random.default_rng(23), 0
    while done < 40:
        h = 10 ** rng.uniform(-12.5, -10)
        z = [[0.5, h], [0.5, h + 10 ** rng.uniform(-12, -10)], [0.25, 10 ** rng.uniform(-12, -3)]]
        z = np.array(z + ([[0.75, 10 ** rng.uniform(-12, -3)]] if rng.random() < 0.5 else []))
        if np.hypot(*(z[1] - z[0])) <= 1e-12 * region.diameter:
            continue  # not a valid input: closer than MIN_SEPARATION_RTOL
        assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)  # the gate's PARTITION_RTOL
        done += 1


def test_a_strip_cell_2e_12_wide_has_its_centroid_to_the_rounding_of_its_vertices():
    # Three exactly collinear agents 1.9e-12 D apart: the middle one's cell is a strip 2e-12 wide and
    # 1.2 D long. Its corners are coordinates ~0.5, each rounded by ~5e-17, i.e. 2e-5 of the strip's
    # width where it meets a wall: even the exact cell, rounded to floats, has its centroid ~1e-6 D
    # off. The bound is the module docstring's: spacing(coordinates) x perimeter^2 / (16 area)
    # (four spacings for a square cell), from the exact cell.
    region = Region.from_vertices([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    z = np.array([(0.3605595827365021, 0.7281992923875643), (0.36055958273827127, 0.7281992923884972),
                  (0.3605595827400404, 0.7281992923894302)])
    t = tessellate(z, region)
    spacing = float(np.spacing(np.abs(region.vertices).max()))
    for i in range(3):
        poly = np.array([(float(x), float(y)) for x, y in exact_cell(z, region, i)])
        area, centroid = exact_cell_moments(z, region, i)
        perimeter = np.hypot(*(np.roll(poly, -1, axis=0) - poly).T).sum()
        assert abs(t.mass[i] - area) <= 1e-12 * region.area, i
        bound = 4 * spacing * max(1.0, perimeter**2 / (16 * area))
        assert np.linalg.norm(t.centroid[i] - centroid) <= bound, (i, bound)
        if i == 1:  # the point of the case: the strip's centroid is ill-conditioned, not just off
            assert bound > 1e-8 * region.diameter


#: Attack finds (issue 8; wrong before this session too): four or five agents ~1e-9 D apart,
#: collinear to ~1e-9, in a rotated square. Qhull's triangulation of the sliver misses a Delaunay
#: edge (0-2, whose exact Voronoi edge is 0.018 D long); the strip cells then ran past the lost
#: Voronoi vertex and still closed, contained their agents and centroids and summed to the area, so
#: the check passed: centroids 3e-3 to 5e-3 D off, masses 1% off. A sliver now also runs the repair.
COLLINEAR_SLIVERS_IN_A_ROTATED_SQUARE = [
    ([(0.677784171079939, -0.20151579946366485), (0.20151579946366485, 0.677784171079939),
      (-0.677784171079939, 0.20151579946366485), (-0.20151579946366485, -0.677784171079939)],
     [(0.10049818895426062, 0.03256242204691659), (0.10049819014557312, 0.03256242229873764),
      (0.10049819133688562, 0.03256242255055869), (0.10049819371951062, 0.032562423054200776)]),
    ([(-0.3145399239690699, -0.633296641574493), (0.633296641574493, -0.3145399239690699),
      (0.3145399239690699, 0.633296641574493), (-0.633296641574493, 0.3145399239690699)],
     [(-0.00439207365892284, -0.14843978939846655), (-0.00439207804503782, -0.14843978854702178),
      (-0.0043920824311527995, -0.14843978769557703), (-0.004392086817267779, -0.14843978684413228),
      (-0.004392091203382759, -0.1484397859926875)]),
    ([(-0.18740500673763266, -0.6994050067376326), (0.6994050067376326, -0.18740500673763266),
      (0.18740500673763266, 0.6994050067376326), (-0.6994050067376326, 0.18740500673763266)],
     [(0.26604300506221945, 0.15359999990560522), (0.2660430040425795, 0.15359999999999996),
      (0.2660430030229396, 0.1536000000943947), (0.2660430020032996, 0.15360000018878944)]),
]

#: Attack finds (issue 8): collinear agents whose vertex the rounding of their differences moved.
#: Three agents 7e-10 D apart through the centre of a diamond, the middle one 1e-18 from the origin
#: (cells open by 1.6e-8 D); nine agents 1e-6 D apart on a line in a rotated square at 1e4, a sine
#: of 1e-6 between them (open by 1.9e-10 D). Both raised TessellationError.
COLLINEAR_ORIENTATION = [
    ([(-5.551115123125783e-17, -0.7071067811865475), (0.7071067811865475, -5.551115123125783e-17),
      (5.551115123125783e-17, 0.7071067811865475), (-0.7071067811865475, 5.551115123125783e-17)],
     [(2.762872591296556e-10, -9.610751007686988e-10), (8.552066029348741e-19, -1.3371622491481486e-19),
      (-2.7628725977950025e-10, 9.610751017862544e-10)]),
    ([(9999.709440670878, 9999.35534871732), (10000.64465128268, 9999.709440670878),
      (10000.290559329122, 10000.64465128268), (9999.35534871732, 10000.290559329122)],
     [(10000.28056630651, 10000.106225086658), (10000.280565525769, 10000.10622571151),
      (10000.280564745026, 10000.106226336362), (10000.280563964283, 10000.106226961216),
      (10000.28056318354, 10000.106227586068), (10000.280562402797, 10000.10622821092),
      (10000.280561622054, 10000.106228835773), (10000.280560841311, 10000.106229460625),
      (10000.28056006057, 10000.106230085477)]),
]


def test_co_circular_agents_centred_on_a_rotated_wall():
    # Attack find (118 of 3634 such trials raised "an agent lies outside its own cell"): the Voronoi
    # vertex lies on the wall, two cut points there came out 7e-17 apart, and the piece between
    # them, 5e-10 D from its agent, was "behind" it by rounding, past the relative tolerance alone.
    region = Region.from_vertices([(0.0, 0.0), (0.9354900444741437, 0.3533530482248094),
                                   (0.5821369962493343, 1.2888430926989531), (-0.3533530482248094, 0.9354900444741437)])
    z = np.array([(0.2712280807783786, 0.10244819814058066), (0.27122808011336164, 0.10244819849491536),
                  (0.27122807915053804, 0.10244819801096022), (0.22039788848190928, 0.8315195552526204)])
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)


@pytest.mark.parametrize("vertices, points", COLLINEAR_SLIVERS_IN_A_ROTATED_SQUARE)
def test_collinear_slivers_in_a_rotated_square(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)


def test_a_sliver_runs_the_repair_pass_even_when_the_first_result_passes(monkeypatch):
    # two defences against this find: the sliver rule, and the boundary-piece owner check (added
    # later), which also refuses the first result. The mutant removes both and requires the old
    # wrong answer back; removing the sliver rule alone still gives the exact cells.
    from coverage_ctrl.geometry import tessellation as tmod

    real = tmod._edge_extents
    monkeypatch.setattr(tmod, "_edge_extents", lambda *a, **k: real(*a, **k)._replace(sliver=False))
    vertices, points = COLLINEAR_SLIVERS_IN_A_ROTATED_SQUARE[0]
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)
    monkeypatch.setattr(tmod, "misowned", lambda *a: (np.empty(0, dtype=np.intp), ""))
    t = tessellate(z, region)
    _, centroid = exact_cell_moments(z, region, 1)
    assert np.linalg.norm(t.centroid[1] - centroid) > 1e-3 * region.diameter  # the other checks miss it


@pytest.mark.parametrize("vertices, points", COLLINEAR_ORIENTATION)
def test_collinear_agents_take_their_orientation_from_their_own_coordinates(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)


def test_qhulls_point_at_infinity_left_in_a_triangle_is_not_an_agent():
    # Deep-run find (issue 8): six collinear agents in a thin rotated region; Qhull's triangulation
    # kept its point at infinity ("Qz", index 6 of 6 points) in two triangles, and the edge
    # extents indexed agent 6: IndexError. Such a triangulation is now redone with guards.
    region = Region.from_vertices([(3371.7096164792583, -523.6415499483194), (2267.8719803518684, 1500.9210100145788),
                                   (730.7012415983093, 4317.427967464687), (2064.6722611138866, 1870.70317513337)])
    z = np.array([(1959.1626868397943, 2065.5400039633378), (1992.3711041519916, 2004.692163498668),
                  (2025.5795214641914, 1943.8443230339994), (2058.7879387763874, 1882.996482569329),
                  (2091.9963560885835, 1822.1486421046586), (2125.20477340078, 1761.3008016399885)])
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-10)


def test_orientation_of_three_agents_is_rounded_once_even_where_it_cancels():
    # the exact orientation behind nearly collinear agents' Voronoi vertices, against rationals:
    # collinear to 1e-18 .. 1e-6 of their spacing, 1e-10 .. 1 apart, at offsets 0 .. 1e8
    from fractions import Fraction

    from coverage_ctrl.geometry._predicates import orientation

    rng = np.random.default_rng(12)
    rows = []
    for _ in range(400):
        off = rng.choice([0.0, 1e-3, 1.0, 1e4, 1e8]) * rng.standard_normal(2)
        spacing = 10.0 ** rng.uniform(-10, 0)
        d = rng.standard_normal(2)
        d /= np.hypot(*d)
        p = off + np.outer([-1.0, rng.uniform(-1, 1), 1.0], d) * spacing
        p[1] += 10.0 ** rng.uniform(-18, -6) * spacing * np.array([-d[1], d[0]])
        rows.append(p)
    u, v, w = np.array(rows).transpose(1, 2, 0)
    got = orientation(u[0], u[1], v[0], v[1], w[0], w[1])
    plain = (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    exact = np.array([float((Fraction(b0) - Fraction(a0)) * (Fraction(c1) - Fraction(a1))
                            - (Fraction(b1) - Fraction(a1)) * (Fraction(c0) - Fraction(a0)))
                      for a0, a1, b0, b1, c0, c1 in zip(u[0], u[1], v[0], v[1], w[0], w[1], strict=True)])
    nonzero = exact != 0
    assert nonzero.sum() > 300
    rel = np.abs(got - exact)[nonzero] / np.abs(exact[nonzero])
    assert rel.max() <= 4 * np.finfo(float).eps
    assert np.all((got == 0) == ~nonzero)
    # and the plain formula is far off on these: the test draws cases that need the exact sum
    assert (np.abs(plain - exact)[nonzero] / np.abs(exact[nonzero])).max() > 1e-3


#: Attack find (issue 8): four agents 1e-11 D apart on a line, 1.4e-5 D above a wall. The piece of
#: the wall between the cut points of edges (0, 1) and (1, 2), 8e-11 D long, went to agent 2: its
#: distances to the agents differ by 4e-12 relative, below the local frame's rounding, so agent 1
#: ranked third. Agent 1's cell was open by less than EDGE_RTOL D and passed, centroid 2e-6 D off.
PIECE_OWNER_RANKED_THIRD = (
    [(0.0, 0.0), (2.0, 0.0), (0.3, 1.2)],
    [(0.23936396854420622, 6.552982215711945e-06), (0.23936396855338196, 6.552999963212796e-06),
     (0.23936396856255768, 6.5530177107136454e-06), (0.23936396857173342, 6.553035458214496e-06)],
)


def test_a_boundary_piece_goes_to_its_nearest_agent_even_when_rounding_ranks_it_third():
    vertices, points = PIECE_OWNER_RANKED_THIRD
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-10)


def test_a_boundary_piece_given_to_the_wrong_agent_fails_the_consistency_check(monkeypatch):
    # the mutant: the old tie rule (relative only) gives the piece to agent 2; the check must refuse
    # the result, and without the check the wrong answer comes back
    from coverage_ctrl.geometry import tessellation as tmod

    vertices, points = PIECE_OWNER_RANKED_THIRD
    region, z = Region.from_vertices(vertices), np.array(points)
    monkeypatch.setattr(tmod, "_TIE_DTOL", 0.0)
    with pytest.raises(TessellationError, match="boundary piece"):
        tessellate(z, region)
    monkeypatch.setattr(tmod, "misowned", lambda *a: (np.empty(0, dtype=np.intp), ""))
    t = tessellate(z, region)
    _, centroid = exact_cell_moments(z, region, 1)
    assert np.linalg.norm(t.centroid[1] - centroid) > 1e-6 * region.diameter


def test_a_tight_cluster_among_more_agents_than_the_brute_force_repair_takes():
    # Attack find (issue 8): six agents 1e-8 D apart among 59 others raised TessellationError (cells
    # open by 1e-8 D) at N >= 65 and passed at N <= 64: Qhull's joggled triangulation of the cluster
    # was wrong, and the two-hop repair bounded its pairs by the wrong neighbours. The repair now
    # takes every pair near the failed cells, bounded by every agent near them.
    from coverage_ctrl.geometry import tessellation as tmod

    region = Region.rectangle(-1.0, -1.0, 1.0, 1.0)
    g = (np.arange(8) + 0.5) / 4 - 1
    grid = np.array([(x, y) for x in g for y in g])
    cluster = np.array([0.1, 0.2]) + 1e-8 * np.array([(0.0, 0.0), (1.0, 0.3), (0.2, 1.1), (-0.9, 0.4),
                                                      (-0.3, -1.2), (0.8, -0.7)])
    for m in (58, 59, 64):
        z = np.vstack([grid[:m], cluster])
        assert len(z) > tmod._BRUTE_FORCE_MAX or m == 58
        t = tessellate(z, region)
        assert abs(t.mass.sum() - region.area) <= 1e-12 * region.area
        for i in range(m, len(z)):  # the cluster's cells, against the exact clip
            area, centroid = exact_cell_moments(z, region, i)
            assert abs(t.mass[i] - area) <= 1e-12 * region.area, (m, i)
            assert np.abs(t.centroid[i] - centroid).max() <= 1e-8 * region.diameter, (m, i)


#: Attack finds (issue 8): three agents ~1e-6 apart, 1e-8 D above the wall of a long rectangle. Their
#: Voronoi vertex, 15 eps D above the wall, was taken to lie on it (a margin of 64 eps D), and a
#: sliver of a cell came out behind its agent: TessellationError on a valid input.
THREE_AGENTS_HUGGING_A_LONG_WALL = [
    ([(-23.5401106679398, -1.0), (23.5401106679398, -1.0), (23.5401106679398, 1.0), (-23.5401106679398, 1.0)],
     [(5.251234685403335e-07, -0.9999991222232835), (5.7050553284957096e-08, -0.9999989787302377),
      (-8.080801163783098e-07, -0.9999993729010097)]),
    ([(-5040.637472289963, -1000.0), (5040.637472289963, -1000.0), (5040.637472289963, 1000.0),
      (-5040.637472289963, 1000.0)],
     [(5040.637470033763, 0.0005370787067440289), (5040.636960801246, 0.00016382180391436339),
      (5040.63715842903, -0.00043583126105901205)]),
]


@pytest.mark.parametrize("vertices, points", THREE_AGENTS_HUGGING_A_LONG_WALL)
def test_three_agents_hugging_a_long_wall(vertices, points):
    region, z = Region.from_vertices(vertices), np.array(points)
    assert_exact_moments(tessellate(z, region), region, z, centroid_rtol=1e-8)


def test_without_the_local_repair_the_cluster_raises(monkeypatch):
    # the mutant of the test above: the two-hop repair alone raises on that valid input
    from coverage_ctrl.geometry import tessellation as tmod

    monkeypatch.setattr(tmod, "_LOCAL_BRUTE_MAX", 0)
    region = Region.rectangle(-1.0, -1.0, 1.0, 1.0)
    g = (np.arange(8) + 0.5) / 4 - 1
    grid = np.array([(x, y) for x in g for y in g])
    cluster = np.array([0.1, 0.2]) + 1e-8 * np.array([(0.0, 0.0), (1.0, 0.3), (0.2, 1.1), (-0.9, 0.4),
                                                      (-0.3, -1.2), (0.8, -0.7)])
    with pytest.raises(TessellationError):
        tessellate(np.vstack([grid[:59], cluster]), region, engine="reference")


def test_edges_are_bounded_in_chunks_with_the_same_result(monkeypatch):
    # found: 1 903 agents on six nearly straight rows (Delaunay vertices of degree 166) made the repair pass's
    # padded (candidates x two-hop pairs) arrays take more than 24 GB; they are now built and used in chunks
    # of _EXTENT_CHUNK entries, which must not change a bit of the result
    from coverage_ctrl.geometry import tessellation as T

    rng = np.random.default_rng(1)
    region = Region.from_vertices(np.array([(0, 0), (3, 0), (4, 2), (1, 3), (-0.5, 1.5)]) + np.array([-4665.0, -3645.0]))
    ends = random_points(region, 12, rng)
    z = np.vstack([a + rng.uniform(0, 1, (40, 1)) * (b - a) for a, b in zip(ends[0::2], ends[1::2], strict=True)])
    z = z + 1e-9 * rng.uniform(-1, 1, z.shape)  # six rows of 40, each straight to 1e-9
    calls = []
    real = T._neighbour_candidates
    monkeypatch.setattr(T, "_neighbour_candidates", lambda *a: calls.append(1) or real(*a))
    whole = tessellate(z, region)
    monkeypatch.setattr(T, "_EXTENT_CHUNK", 64)
    chunked = tessellate(z, region)
    assert calls, "the repair pass (two-hop pairs, Delaunay candidates) did not run: the case lost its point"
    assert np.array_equal(whole.mass, chunked.mass) and np.array_equal(whole.centroid, chunked.centroid)
    assert np.array_equal(whole.neighbors, chunked.neighbors)


@pytest.mark.xfail(strict=True, reason="known, not fixed: a ring of co-circular agents without a centre agent meets "
                   "in one Voronoi vertex of degree N, and tessellate's cells zig-zag about it (found by an attack: "
                   "1 000 agents, centroids 2.7e-11 D off; 5 000, 3.3e-9 D, masses 3e-11 over the area, which the "
                   "consistency check passes)")
def test_a_ring_of_co_circular_agents_without_a_centre():
    # the clip kernel (no topology to decide) agreed with exact Fraction clipping to 4e-15 D on such rings; tessellate
    # must agree with it to the geometry's contract (these cells are compact: 4 e max(1, P^2 / 16 A) ~ 1e-15)
    from coverage_ctrl.geometry.cellclip import clip_cells

    region = Region.rectangle(-1, -1, 1, 1)
    t = 2 * np.pi * np.arange(1000) / 1000
    z = 0.5 * np.column_stack([np.cos(t), np.sin(t)])
    exact = clip_cells(z, region, sparse=True).centroid[0]
    assert np.abs(tessellate(z, region).centroid - exact).max() <= 1e-12 * region.diameter


def test_a_crowded_ring_the_reference_refuses_is_the_kernels_without_its_budget():
    # attack find: agents on a circle (radial noise 1e-15) are CROWDED for the grid, and the reference's check
    # fails (TessellationError); the kernel, given all the time it needs, clips them, and its cells are exact
    from coverage_ctrl import TessellationError
    from coverage_ctrl.geometry.exact import Oracle50

    rng = np.random.default_rng(0)
    th = rng.uniform(0, 2 * np.pi, 300)
    r = 4 * (1 + 1e-15 * rng.normal(size=300))
    z = 5 + np.column_stack([r * np.cos(th), r * np.sin(th)])
    reg = Region.rectangle(0, 0, 10, 10)
    with pytest.raises(TessellationError):
        tessellate(z, reg, engine="reference")
    t = tessellate(z, reg)
    assert t.engine == "clip" and abs(t.mass.sum() - reg.area) <= 1e-12 * reg.area
    reach = np.array([np.hypot(*(c - p).T).max() for c, p in zip(t.cells, z, strict=True)]) * 1.1 + 1e-9
    exact = Oracle50(reg, z, reach)
    for i in (0, 1, 2):
        m, c, _ = exact.moments(exact.z, i)
        assert abs(t.mass[i] - float(m)) <= 1e-12 * reg.area
        assert np.abs(t.centroid[i] - [float(c[0]), float(c[1])]).max() <= 1e-12 * reg.diameter


@pytest.mark.parametrize("engine", ["auto", "reference"])
@pytest.mark.parametrize("case", ["subnormal-gaussian", "subnormal-gaussian-2", "overflow", "underflow"])
def test_a_subnormal_or_overflowing_mass_is_refused_on_both_engines(engine, case):
    # attack finds: a cell of mass 2e-323 in a narrow Gaussian's tail got a centroid outside the cell (the kernel)
    # or 0.11 off (the reference); Uniform(1e301) gave infinite masses, Uniform(5e-324) zero ones (the kernel)
    from coverage_ctrl import GaussianMixture, Uniform, ZeroMassError

    sq, big = Region.rectangle(0, 0, 1, 1), Region.rectangle(0, 0, 1e4, 1e4)
    z, region, density = {
        "subnormal-gaussian": ([[0.05, 0.05], [0.7, 0.7]], sq, GaussianMixture([[0, 0]], [0.0138**2 * np.eye(2)], [1.0])),
        "subnormal-gaussian-2": ([[0.05, 0.05], [0.7, 0.7]], sq,
                                 GaussianMixture([[0, 0]], [0.01385**2 * np.eye(2)], [1.0])),
        "overflow": ([[5e3, 5e3], [2e3, 1e3]], big, Uniform(1e301)),
        "underflow": ([[0.1, 0.1], [0.5, 0.5], [0.9, 0.2]], sq, Uniform(5e-324)),
    }[case]
    with pytest.raises(ZeroMassError, match="zero, subnormal or non-finite mass"), np.errstate(all="ignore"):
        tessellate(z, region, density, engine=engine)


@pytest.mark.parametrize("engine", ["auto", "reference"])
def test_a_subnormal_second_moment_is_refused_on_both_engines(engine):
    # attack find: a Gaussian of weight 1e-290 over a region 1e-6 wide: normal masses (1e-303), subnormal costs
    # (1e-316), which both engines returned 1.7e-9 of M D^2 off (17 rtol); the same cells at weight 1 are fine
    from coverage_ctrl import GaussianMixture, ZeroMassError

    reg, z = Region.rectangle(0.0, 0.0, 1e-6, 1e-6), [(0.3e-6, 0.6e-6), (0.7e-6, 0.2e-6)]
    with pytest.raises(ZeroMassError, match=r"agents 0, 1 have a subnormal second moment .* mass 9\.4"):
        tessellate(z, reg, GaussianMixture([[0.5e-6, 0.5e-6]], [np.eye(2)], [1e-290]), engine=engine)
    t = tessellate(z, reg, GaussianMixture([[0.5e-6, 0.5e-6]], [np.eye(2)], [1.0]), engine=engine)
    assert np.all(t.cost > 1e-30)


def test_a_density_class_instead_of_an_instance_is_named():
    from coverage_ctrl import Uniform

    with pytest.raises(TypeError, match=r"got the class Uniform \(call it"):
        tessellate([(0.5, 0.5)], Region.rectangle(0, 0, 1, 1), Uniform)


def test_an_edge_at_the_neighbour_threshold_is_not_asymmetric():
    # second attack find: on a ring of 4 000 agents one shared edge is 1.415e-10 D from one side and 1.4137e-10 D
    # from the other, across EDGE_RTOL D; the kernel called it asymmetric, the reference failed, tessellate raised
    rng = np.random.default_rng(1)
    th = 2 * np.pi * np.arange(4000) / 4000
    r = 0.37 * (1 + 1e-15 * rng.standard_normal(4000))
    z = np.column_stack([0.5 + r * np.cos(th), 0.5 + r * np.sin(th)])
    t = tessellate(z, Region.rectangle(0, 0, 1, 1))
    assert t.engine == "clip" and abs(t.mass.sum() - 1.0) <= 1e-12
