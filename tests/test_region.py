import numpy as np
import pytest

from coverage_ctrl import Region, RegionError, random_points


def test_from_vertices_either_orientation_gives_same_ccw_polygon():
    ccw = Region.from_vertices([(0, 0), (3, 0), (3, 2), (0, 2)])
    cw = Region.from_vertices([(0, 0), (0, 2), (3, 2), (3, 0)])
    assert np.allclose(ccw.vertices, cw.vertices)
    v = ccw.vertices
    signed = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert signed == pytest.approx(6.0)
    assert ccw.area == pytest.approx(6.0)


def test_halfplanes_have_unit_outward_normals_and_vertices_on_their_lines():
    r = Region.from_vertices([(0, 0), (300, 0), (800, 300), (300, 600), (0, 300)])
    assert np.allclose(np.linalg.norm(r.A, axis=1), 1.0)
    # each edge's two end points lie on its line; the centre is strictly inside
    s = r.slack(r.vertices)
    assert np.all(s > -1e-9)
    assert np.all((np.abs(s) < 1e-9).sum(axis=0) == 2)
    assert r.contains(r.center[None])[0]
    # outward: stepping along a normal from an edge midpoint leaves the region
    mids = (r.vertices + np.roll(r.vertices, -1, axis=0)) / 2
    assert not r.contains(mids + 1e-6 * r.A).any()


def test_halfplane_constructor_normalises_rows_and_finds_vertices():
    r = Region([[-2, 0], [0, -3], [5, 5]], [0, 0, 5])  # x, y >= 0, x + y <= 1
    assert np.allclose(np.linalg.norm(r.A, axis=1), 1)
    assert r.area == pytest.approx(0.5)
    assert np.allclose(np.sort(r.vertices, axis=0), np.sort([[0, 0], [1, 0], [0, 1]], axis=0))


def test_redundant_halfplanes_are_kept_but_do_not_change_the_polygon():
    r = Region([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1]], [1, 1, 1, 1, 10])
    assert r.m == 5
    assert r.area == pytest.approx(4.0)


def test_slack_and_strict_contains():
    r = Region.rectangle(0, 0, 2, 1)
    s = r.slack([(0.5, 0.5), (0.0, 0.5), (3.0, 0.5)])
    assert s.shape == (3, 4)
    assert np.allclose(s[0], [0.5, 1.5, 0.5, 0.5])
    assert r.contains([(0.5, 0.5), (0.0, 0.5), (3.0, 0.5)]).tolist() == [True, False, False]


def test_collinear_and_repeated_corners_are_dropped():
    r = Region.from_vertices([(0, 0), (1, 0), (2, 0), (2, 2), (2, 2), (0, 2), (0, 0)])
    assert len(r.vertices) == 4
    assert r.m == 4


@pytest.mark.parametrize(
    ("vertices", "needle"),
    [
        ([(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)], "corner 2"),  # reflex corner named
        ([(0, 0), (1, 1)], "at least 3"),
        ([(0, 0), (1, 1), (2, 2)], "zero area"),
        ([(0, 0), (1, np.nan), (0, 1)], "finite"),
        ([(0, 0), (1, np.inf), (0, 1)], "finite"),
        ([[0, 0, 0]], "shape"),
    ],
)
def test_bad_vertices_raise_region_error_naming_the_problem(vertices, needle):
    with pytest.raises(RegionError, match=needle):
        Region.from_vertices(vertices)


@pytest.mark.parametrize(
    ("A", "b", "needle"),
    [
        ([[1, 0], [-1, 0], [0, 1]], [1, 1, 1], "do not bound"),  # open downwards
        ([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, -2, 1, 1], "empty"),  # x <= 1 and x >= 2
        ([[1, 0], [-1, 0], [0, 1], [0, -1]], [0, 0, 1, 1], "zero-area"),  # a segment
        ([[0, 0], [-1, 0], [0, 1]], [1, 1, 1], "zero rows"),
        ([[1, 0], [-1, 0], [0, 1]], [1, np.nan, 1], "finite"),
        ([[1, 0], [-1, 0]], [1, 1, 1], "shape"),
    ],
)
def test_bad_halfplanes_raise_region_error(A, b, needle):
    with pytest.raises(RegionError, match=needle):
        Region(A, b)


def test_region_error_is_a_value_error():
    assert issubclass(RegionError, ValueError)


def test_region_is_immutable():
    r = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(ValueError):
        r.A[0, 0] = 5.0
    with pytest.raises(AttributeError):
        r.b = np.zeros(4)


def test_random_points_are_inside_seeded_and_separated():
    r = Region.from_vertices([(0, 0), (4, 0), (1, 3)])
    p = random_points(r, 30, seed=3, margin=0.05, min_separation=0.2)
    assert p.shape == (30, 2)
    assert np.all(r.slack(p) > 0.05)
    d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(30) * 9
    assert d.min() >= 0.2
    assert np.array_equal(p, random_points(r, 30, seed=3, margin=0.05, min_separation=0.2))
    assert not np.array_equal(p, random_points(r, 30, seed=4, margin=0.05, min_separation=0.2))


@pytest.mark.parametrize(("kw", "needle"), [({"n": 0}, "n must"), ({"n": 3, "margin": -1}, "margin"),
                                            ({"n": 500, "min_separation": 1.0}, "could not place")])
def test_random_points_bad_arguments(kw, needle):
    with pytest.raises(ValueError, match=needle):
        random_points(Region.rectangle(0, 0, 1, 1), seed=0, max_tries=20, **kw)


def test_require_inside_returns_slack_or_names_the_agent():
    from coverage_ctrl import AgentError

    r = Region.rectangle(0, 0, 2, 1)
    s = r.require_inside([(0.5, 0.5), (1.5, 0.25)])
    assert np.allclose(s, r.slack([(0.5, 0.5), (1.5, 0.25)]))
    with pytest.raises(AgentError, match=r"centres must lie strictly inside the region; agent\(s\) 1 do not "
                                         r"\(agent 1 at \(2, 0\.5\) has slack 0") as err:
        r.require_inside([(0.5, 0.5), (2.0, 0.5)], "centres")
    assert err.value.agents == (1,)


# ---- issue 8: self-intersecting lists, far offsets, one rule for tiny regions ----------------

def test_self_intersecting_vertex_lists_name_the_crossing_edges():
    ang = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
    pentagram = np.column_stack([np.cos(ang), np.sin(ang)])[[0, 2, 4, 1, 3]]
    with pytest.raises(RegionError, match=r"not form a simple polygon: edge 0 \(corner 0 to 1\) and edge 2"):
        Region.from_vertices(pentagram)
    twice = [(0, 0), (1, 0), (1, 1), (0, 1)] * 2
    with pytest.raises(RegionError, match=r"simple polygon: edge 0 .* meet at"):
        Region.from_vertices(twice)
    bowtie = [(0, 0), (1, 1), (1, 0), (0, 1)]
    with pytest.raises(RegionError, match="simple polygon"):
        Region.from_vertices(bowtie)


@pytest.mark.parametrize("offset", [1e8, 1e12])
def test_valid_regions_far_from_the_origin_are_accepted(offset):
    r = Region.rectangle(offset, offset, offset + 1, offset + 1)
    assert r.area == 1.0 and r.inradius == pytest.approx(0.5)
    assert np.allclose(r.slack([(offset + 0.5, offset + 0.25)]), [[0.25, 0.5, 0.75, 0.5]], atol=1e-12)
    h = Region([[1, 0], [-1, 0], [0, 1], [0, -1]], [offset + 1, -offset, offset + 1, -offset])
    assert h.area == pytest.approx(1.0, rel=1e-9) and h.inradius == pytest.approx(0.5, rel=1e-9)
    with pytest.raises(RegionError, match=r"corner 2 .* is reflex"):  # and bad ones get the right message
        Region.from_vertices(np.array([(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)]) + offset)


def test_a_region_too_small_for_its_distance_from_the_origin_says_so():
    for make in (lambda: Region.rectangle(1e13, 1e13, 1e13 + 1, 1e13 + 1),
                 lambda: Region([[1, 0], [-1, 0], [0, 1], [0, -1]], [1e13 + 1, -1e13, 1e13 + 1, -1e13])):
        with pytest.raises(RegionError, match="floating-point spacings across; translate it nearer the origin"):
            make()


@pytest.mark.parametrize("width", [2e-12, 1e-6])
def test_one_rule_for_tiny_regions_in_both_constructors(width):
    v = Region.rectangle(0, 0, width, width)
    h = Region([[1, 0], [-1, 0], [0, 1], [0, -1]], [width, 0, width, 0])
    assert v.area == pytest.approx(width**2) and h.area == pytest.approx(width**2)
    assert h.inradius == pytest.approx(width / 2) and v.inradius == pytest.approx(width / 2)


def test_one_rule_for_too_thin_regions_in_both_constructors():
    msgs = []
    for make in (lambda: Region.rectangle(0, 0, 1, 1e-11),
                 lambda: Region([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, 0, 1e-11, 0])):
        with pytest.raises(RegionError, match=r"too thin.*aspect ratio") as err:
            make()
        msgs.append(str(err.value))
    assert msgs[0] == msgs[1]
    with pytest.raises(RegionError, match="extent is 1e-300"):
        Region.rectangle(0, 0, 1e-300, 1e-300)


def _random_points_by_every_pair(region, n, seed, margin, min_separation, max_tries=1000):
    """The placement compared with every accepted point (the O(n^2) original): the oracle for the grid."""
    rng = np.random.default_rng(seed)
    lo, hi = region.vertices.min(axis=0), region.vertices.max(axis=0)
    out = np.empty((0, 2))
    for _ in range(max_tries):
        cand = rng.uniform(lo, hi, size=(max(4 * (n - len(out)), 16), 2))
        cand = cand[np.all(region.slack(cand) > margin, axis=1)]
        for p in cand:
            if len(out) == n:
                break
            if len(out) == 0 or np.min(np.linalg.norm(out - p, axis=1)) >= min_separation:
                out = np.vstack([out, p])
        if len(out) == n:
            return out
    raise AssertionError("the oracle could not place the points")


@pytest.mark.parametrize(("region", "n", "sep"), [
    (Region.rectangle(0, 0, 10, 10), 40, "default"),
    (Region.rectangle(0, 0, 1024, 1024), 600, "default"),
    (Region.rectangle(0, 0, 1000, 0.5), 50, "default"),  # a sliver: cells far larger than the height
    (Region.from_vertices(3.0 * np.column_stack([np.cos(np.arange(5) * 1.2566), np.sin(np.arange(5) * 1.2566)])),
     200, 1e-6),  # a separation far below the cell size
    (Region.rectangle(0, 0, 1, 1), 30, 0.15),  # crowded: many rejections, near the packing limit
])
def test_random_points_with_a_separation_are_the_every_pair_placement_at_grid_cost(region, n, sep):
    # issue 23: the every-pair test made a 20 000-agent scenario take 10.5 s; the grid gives the same points
    sep = 0.2 * np.sqrt(region.area / n) if sep == "default" else sep
    margin = min(0.01 * region.diameter, 0.1 * region.inradius)
    for seed in range(3):
        got = random_points(region, n, seed=seed, margin=margin, min_separation=sep)
        want = _random_points_by_every_pair(region, n, seed, margin, sep)
        assert np.array_equal(got, want)
        d = np.linalg.norm(got[:, None] - got[None], axis=-1) + np.eye(n) * 1e300
        assert d.min() >= sep
