"""The clip kernels (coverage_ctrl.geometry.cellclip): the grid path, its sparse Jacobian and its arguments.

The differential property (properties/test_clip_differential.py) compares both kernels with the
reference on drawn states; these are the cases worth naming.
"""

from __future__ import annotations

import numpy as np
import pytest

from coverage_ctrl import GaussianMixture, Region, random_points
from coverage_ctrl.geometry.cellclip import CLIP_MAX_AGENTS, ClipCells, RegionStack, clip_cells, clip_into
from coverage_ctrl.verification.partition import GeometryCase


def _against_reference(z, region):
    """The differential property's rule (reference, or the 50-digit oracle where they disagree) on one state."""
    from properties.test_clip_differential import _agree

    _agree(GeometryCase(region, np.asarray(z, dtype=float)), sparse=True)
    c = clip_cells(z, region, sparse=True)
    got = c.block_jacobian()
    assert got.n == len(z) and np.array_equal(got.rows[:len(z)], np.arange(len(z)))  # self blocks first
    return c


def test_the_default_kernel_is_chosen_by_the_number_of_agents():
    sq = Region.rectangle(0, 0, 1, 1)
    rng = np.random.default_rng(0)
    small, large = random_points(sq, CLIP_MAX_AGENTS, rng), random_points(sq, CLIP_MAX_AGENTS + 1, rng)
    assert clip_cells(small, sq).jacobian.shape == (1, CLIP_MAX_AGENTS, CLIP_MAX_AGENTS, 2, 2)
    big = clip_cells(large, sq)
    assert big.jacobian.shape == (1, 0, 0, 2, 2) and big.sparse
    # the dense Jacobian read as blocks is the grid's
    a, b = clip_cells(small, sq).block_jacobian(), clip_cells(small, sq, sparse=True).block_jacobian()
    assert np.abs(a.to_dense() - b.to_dense()).max() <= 1e-13 * np.abs(a.blocks).max()


def test_a_row_of_agents_spans_the_grid():
    # collinear: the bounding box has no area, so the bucket size comes from the row's length
    reg = Region.rectangle(0, 0, 10, 1)
    z = np.column_stack([np.linspace(0.05, 9.95, 200), np.full(200, 0.5)])
    c = _against_reference(z, reg)
    assert np.allclose(c.mass[0, 1:-1], 9.9 / 199, rtol=1e-12)  # the inner strips, 9.9 / 199 wide


def test_a_far_offset_skewed_region_with_a_lattice_and_a_cluster():
    reg = Region.from_vertices(np.array([(0, 0), (3, 0), (4, 2), (1, 3), (-0.5, 1.5)]) * 100 + 1e6)
    rng = np.random.default_rng(1)
    g = np.arange(1e6 - 50, 1e6 + 450, 20.0)
    lattice = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2) + 1e-9 * rng.uniform(-1, 1, (len(g) ** 2, 2))
    cluster = 1e6 + 150 + 1e-4 * rng.normal(size=(40, 2))
    z = np.vstack([lattice, cluster])
    z = z[reg.contains(z)]
    _against_reference(z, reg)


def test_one_agent_and_agents_hugging_the_walls():
    sq = Region.rectangle(0, 0, 1, 1)
    one = clip_cells([(0.3, 0.4)], sq, sparse=True)
    assert one.mass[0, 0] == pytest.approx(1.0, rel=1e-14) and one.block_jacobian().blocks.shape == (1, 2, 2)
    rng = np.random.default_rng(2)
    z = np.vstack([random_points(sq, 100, rng), np.column_stack([rng.uniform(0.01, 0.99, 30), np.full(30, 1e-9)])])
    _against_reference(z, sq)


def test_bad_arguments_are_named():
    sq = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(ValueError, match=r"N >= 1 agents and a Uniform density .* got Uniform and N = 0"):
        clip_cells(np.zeros((0, 2)), sq)
    g = GaussianMixture([[0.5, 0.5]], [np.eye(2)], [1.0])
    with pytest.raises(ValueError, match=r"an adaptive GaussianMixture; got GaussianMixture and N = 3"):
        clip_cells([(0.2, 0.2), (0.5, 0.5), (0.8, 0.3)], sq, GaussianMixture(g.means, g.covs, g.weights, degree=8))
    # an adaptive mixture at any N, from the grid above CLIP_MAX_AGENTS or when asked (they were refused before)
    from coverage_ctrl import tessellate
    for z, sparse in ((random_points(sq, 60, np.random.default_rng(1)), None), ([(0.2, 0.2), (0.5, 0.5), (0.8, 0.3)],
                                                                               True)):
        c = clip_cells(z, sq, g, sparse=sparse)
        assert c.sparse and np.abs(c.mass[0] / tessellate(z, sq, g, engine="reference").mass - 1).max() < 1e-12
    out = ClipCells.empty(2, 60)
    rng = np.random.default_rng(3)
    clip_into(out, np.stack([random_points(sq, 60, rng) for _ in range(2)]), RegionStack.of([sq, sq]), np.ones(2))
    assert out.ok.all()
    with pytest.raises(ValueError, match="needs a single run that passed its checks; got R = 2 runs"):
        out.block_jacobian()


@pytest.mark.parametrize("field", ["centroid", "g", "jacobian"])
def test_the_differential_property_fails_a_kernel_off_by_a_little(monkeypatch, field):
    # the 50-digit oracle arbitrates a disagreement; it must not excuse a kernel that is itself off
    from dataclasses import replace

    import properties.test_clip_differential as diff

    def off(points, region, density=None, *, sparse=None):
        c = clip_cells(points, region, density, sparse=sparse)
        if field == "jacobian":
            J = c.jacobian.copy()
            J[0, 0, 0, 0, 0] *= 1 + 1e-9
            return replace(c, jacobian=J)
        a = getattr(c, field).copy()
        a[0, 0, 0] += 1e-10 * region.diameter * max(1.0, float(np.abs(a).max()))
        return replace(c, **{field: a})

    monkeypatch.setattr(diff, "clip_cells", off)
    with pytest.raises(AssertionError, match="off the 50-digit oracle"):
        diff._agree(diff.COCIRCULAR, sparse=False)


@pytest.mark.parametrize("field", ["mass", "centroid", "cost", "neighbors", "segment"])
@pytest.mark.parametrize("mixture", [False, True], ids=["uniform", "mixture"])
def test_the_public_tessellation_property_fails_a_result_off_by_a_little(monkeypatch, field, mixture):
    # negative control of _agree_public: the public result a little off (or a neighbour pair, or a cell's
    # segment, lost) while the reference and the kernel's own cells are right
    from dataclasses import replace

    import properties.test_clip_differential as diff

    real = diff.tessellate

    def off(points, region, density=None, *, engine="auto"):
        t = real(points, region, density, engine=engine)
        if engine == "reference":
            return t
        if field == "neighbors":
            return replace(t, neighbors=t.neighbors[1:], edges=t.edges[1:])
        a = getattr(t, field).copy()
        if field == "segment":  # the longest segment turned clockwise (the first is a point: co-circular agents)
            k = int(np.argmax(np.hypot(*(a[:, 1] - a[:, 0]).T)))
            a[k] = a[k, ::-1]
        else:  # a mixture's cost is judged against rtol M D_i^2 (its contract), about 1e-8 of H_i here
            step = (1e-7 if field == "cost" else 1e-8) if mixture else 1e-10
            a[0] += step * (region.diameter if field == "centroid" else np.abs(a).max())
        return replace(t, **{field: a})

    monkeypatch.setattr(diff, "tessellate", off)
    g = GaussianMixture([[0.4, 0.5]], [0.02 * np.eye(2)], [1.0], base=0.1)
    case = GeometryCase(diff.COCIRCULAR.region, diff.COCIRCULAR.points, g if mixture else diff.COCIRCULAR.density)
    with pytest.raises(AssertionError):
        diff._agree_public(case)


def test_a_crowded_swarm_is_refused_by_default_and_clipped_when_asked():
    # found: 3 999 agents in a box of 1e-3 and one far away took the grid 18 s (tessellate: 0.02 s), a row of
    # 20 000 agents 137 s (0.35 s): by default the grid refuses such swarms, so the engine hands them to the
    # reference loop; sparse=True (or False) clips them anyway, and correctly
    from coverage_ctrl import AgentError

    sq = Region.rectangle(0, 0, 1, 1)
    rng = np.random.default_rng(0)
    cluster = np.vstack([0.1 + 1e-3 * rng.random((299, 2)), [[0.9, 0.9]]])
    row = np.column_stack([np.linspace(0.01, 0.99, 300), np.full(300, 0.5)])
    for z in (cluster, row):
        with pytest.raises(AgentError, match="clustered or collinear"):
            clip_cells(z, sq)
        _against_reference(z, sq)  # sparse=True: no budget
    assert clip_cells(random_points(sq, 2000, rng), sq).ok[0]  # an ordinary swarm stays well inside the budget


def test_inputs_of_the_wrong_kind_are_named():
    sq = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(TypeError, match="region must be a Region; got NoneType"):
        clip_cells([(0.5, 0.5)], None)
    with pytest.raises(ValueError, match="points must be real coordinates; got complex"):
        clip_cells(np.array([[0.5 + 1j, 0.5]]), sq)
    for bad in (1, 0.0, "yes"):
        with pytest.raises(ValueError, match="sparse must be None, True or False"):
            clip_cells([(0.5, 0.5)], sq, sparse=bad)
    with pytest.raises(Exception, match=r"agents 0 and 2 are 1e-10 apart"):
        clip_cells([(0.3, 0.3), (0.6, 0.6), (0.3 + 1e-10, 0.3)], sq)


def test_a_thin_strip_at_45_degrees_is_not_crowded():
    # found: the grid was axis-aligned, so a 1000 x 1 strip at 45 degrees put its agents in the diagonal buckets and
    # an ordinary swarm of 2 000 was refused as crowded; buckets now follow the agents' principal axes
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    strip = np.array([(0, 0), (1000, 0), (1000, 1), (0, 1)]) @ np.array([[c, s], [-s, c]])
    region = Region.from_vertices(strip)
    z = random_points(region, 2000, np.random.default_rng(4))
    assert clip_cells(z, region).ok[0]
    _against_reference(z, region)
