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
