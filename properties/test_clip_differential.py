"""Differential property: the compiled clip kernels (:mod:`coverage_ctrl.geometry.cellclip`, both the dense
all-pairs one and the grid one with a sparse Jacobian) against the numpy reference (``tessellate`` +
``centroid_jacobian`` + ``blf_gradient``) on the same states, ordinary, near-degenerate and swarms of
up to a few thousand agents (uniform, jittered lattices, tight clusters, rows, agents hugging the
walls), to 1e-12 relative.

"Relative" is to each quantity's own scale (the region's mass, its diameter ``D``, the largest
Jacobian block, the largest BLF gradient term), times ``max(1, |offset| / D)``: coordinates at an
offset are themselves rounded to ``eps |offset|``, which both paths inherit. To that is added the
first-order effect of rounding the input, ``8 eps |z|`` times the quantity's sensitivity (the
centroid's, ``max |J|``; the Jacobian's, ``max |J| / d_min`` with ``d_min`` the closest two agents;
the gradient's, that plus ``2 / s_min``, the barrier's ``1 / s^2`` near a wall): for an ordinary
state it is below 1e-15 and the bound is the 1e-12; for agents 4e-8 apart on a line it is what lets
two correct computations differ (found: a centroid 1.8e-11 D apart, the centroid Jacobian there
being 1e7).

Where the two still disagree, a 50-digit oracle (:class:`coverage_ctrl.geometry.exact.Oracle50`: the cell as the region
clipped by every bisector, derivatives by central differences) decides at the agents concerned,
and the kernel must be within the same bound of it. The reference has been the one off, twice, at
near-co-circular agents (see :data:`NEAR_COCIRCULAR` and :data:`SLIVER_COCIRCULAR`). A state the
kernel refuses (agents closer than ``SEPARATION_RTOL D``) goes to the reference in the engine; the
property checks that a refusal happens only for that reason.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from coverage_ctrl import (
    AgentError,
    BlockJacobian,
    DensityError,
    GaussianMixture,
    Region,
    Uniform,
    ZeroMassError,
    blf_gradient,
    centroid_jacobian,
    tessellate,
)
from coverage_ctrl.geometry.cellclip import CLIP_MAX_AGENTS, SEPARATION_RTOL, clip_cells
from coverage_ctrl.geometry.exact import Oracle50
from coverage_ctrl.verification.degenerate import skewed_regions
from coverage_ctrl.verification.partition import GeometryCase, degenerate_geometry_cases, geometry_cases

RTOL = 1e-12


def _scale(region: Region) -> float:
    return max(1.0, float(np.abs(region.vertices).max()) / region.diameter)


def _matrix(J: BlockJacobian):
    """The Jacobian as a sparse ``(2n, 2n)`` matrix (duplicate blocks summed, as ``to_dense`` does)."""
    r = (2 * J.rows[:, None, None] + np.arange(2)[None, :, None]).repeat(2, axis=2)
    c = (2 * J.cols[:, None, None] + np.arange(2)[None, None, :]).repeat(2, axis=1)
    return coo_matrix((J.blocks.ravel(), (r.ravel(), c.ravel())), shape=(2 * J.n, 2 * J.n)).tocsr()


def _closest(z: np.ndarray) -> float:
    """The distance between the closest two agents (inf for one)."""
    return float(cKDTree(z).query(z, k=2)[0][:, 1].min()) if len(z) > 1 else np.inf


def _agree(case: GeometryCase, sparse: bool) -> None:
    region, z = case.region, case.points
    try:
        ref = tessellate(z, region, engine="reference")  # the public default is the clip kernel itself
    except AgentError:
        return  # the reference refuses the state: the engine hands it the reference's verdict
    jac = centroid_jacobian(ref)
    g_ref = blf_gradient(ref, region, jacobian=jac).total()
    try:
        got = clip_cells(z, region, sparse=sparse)
    except AgentError as exc:
        gap = _closest(z)
        assert "closer than SEPARATION_RTOL" in str(exc) and gap <= SEPARATION_RTOL * region.diameter * 1.01, (
            f"the kernel refused a state it should take: {exc}; smallest gap {gap / region.diameter:.3g} D")
        return
    tol = RTOL * _scale(region)
    D, mass = region.diameter, region.area
    s = region.slack(z)
    beta = (1.0 / s).sum(1)
    e = z - ref.centroid
    j_max = float(np.abs(jac.blocks).max())
    g_scale = float(np.max(beta * D * (1.0 + j_max) + (e**2).sum(1) * ((1.0 / s**2).sum(1))))
    j_scale = max(1.0, j_max)
    d_min = min(D, _closest(z))
    rounding = 8 * np.finfo(float).eps * max(float(np.abs(region.vertices).max()), float(np.abs(z).max()))
    J_got, J_ref = _matrix(got.block_jacobian()), _matrix(jac)
    jdiff = abs(J_got - J_ref).max(axis=1).toarray().ravel()
    checks = {  # name: (disagreement per agent, scale, sensitivity to the input per unit length)
        "mass": (np.abs(got.mass[0] - ref.mass), mass, D / mass),
        "centroid": (np.abs(got.centroid[0] - ref.centroid).max(axis=1), D, j_scale / D),
        "cost": (np.abs(got.cost[0] - ref.cost), mass * D * D, 1.0 / D),
        "jacobian": (np.maximum(jdiff[0::2], jdiff[1::2]), j_scale, j_scale / d_min),
        "g": (np.abs(got.g[0] - g_ref).max(axis=1), g_scale, j_scale / d_min + 2.0 / float(s.min())),
    }
    allowed = {k: (tol + rounding * sens) * scale for k, (_, scale, sens) in checks.items()}
    bad = {k: np.flatnonzero(~(err <= allowed[k])) for k, (err, _, _) in checks.items()}
    bad = {k: v for k, v in bad.items() if len(v)}
    if not bad:
        return
    # the two disagree: the 50-digit oracle decides, at the agents where they do (the reference has been
    # the one off: four agents 1.25e-10 off co-circular, where it drops a short edge by design, its J
    # 8e-11 from the oracle's and the kernel's 2.5e-16; five agents 1e-11 off co-circular in a sliver of
    # a triangle, its centroid 2.5e-12 off, its J 1e-7, the kernel's 1e-16 and 3e-13)
    reach = np.array([np.hypot(*(c - p).T).max() for c, p in zip(ref.cells, z, strict=True)]) * 1.1 + 1e-9 * D
    exact = Oracle50(region, z, reach)
    wrong = {}
    for k, agents in bad.items():
        worst = agents[np.argsort(-checks[k][0][agents])][:MAX_ARBITRATED]
        err = max(_oracle_error(k, exact, got, abs(J_got) + abs(J_ref), int(i)) for i in worst)
        if not err <= allowed[k]:
            wrong[k] = f"{err / checks[k][1]:.3g} (allowed {allowed[k] / checks[k][1]:.3g})"
    kernel = "grid (sparse)" if sparse else "dense"
    assert not wrong, (f"{kernel} clip kernel is off the 50-digit oracle where it disagrees with the reference "
                       f"(relative): {wrong}; {case.describe()}; exactly: A={region.A.tolist()}, "
                       f"b={region.b.tolist()}, z={z.tolist()}")


#: The agents per quantity the oracle checks when the kernel and the reference disagree (the worst first).
MAX_ARBITRATED = 4


def _oracle_error(check: str, exact: Oracle50, got, either, i: int) -> float:
    """How far the kernel's ``check`` at agent ``i`` is from the 50-digit oracle's (``either``: a matrix with the
    blocks of both Jacobians, whose row ``i`` names the neighbours to differentiate by)."""
    if check == "g":
        return float(np.abs(got.g[0, i] - exact.g(i)).max())
    if check == "jacobian":
        J = _matrix(got.block_jacobian())
        cols = sorted(set((either[2 * i:2 * i + 2].indices // 2).tolist()) | {i})
        row = exact.centroid_row(i, cols)
        return max(float(np.abs(J[2 * i:2 * i + 2, 2 * k:2 * k + 2].toarray() - row[k]).max()) for k in cols)
    m, c, cost = exact.moments(exact.z, i)
    value = {"mass": float(m), "centroid": np.array([float(c[0]), float(c[1])]), "cost": float(cost)}[check]
    return float(np.abs(getattr(got, check)[0, i] - value).max())


#: Three agents through the centre of a unit square: collinear, the cells are strips.
COLLINEAR = GeometryCase(Region.rectangle(0, 0, 1, 1), np.array([[0.2, 0.5], [0.5, 0.5], [0.8, 0.5]]))
#: Four agents on a circle about the square's centre: one Voronoi vertex of degree four.
COCIRCULAR = GeometryCase(Region.rectangle(0, 0, 1, 1),
                          np.array([[0.25, 0.5], [0.75, 0.5], [0.5, 0.25], [0.5, 0.75]]))
#: Four agents 1.25e-10 off co-circular about a triangle's centre: the reference drops the short edge.
NEAR_COCIRCULAR = GeometryCase(
    Region(np.array([[0.5000000000000001, 0.8660254037844386], [-1.0, 3.5254315917032006e-16],
                     [0.4999999999999997, -0.8660254037844387]]), np.array([0.5, 0.5000000000000001, 0.4999999999999997])),
    np.array([[0.2499999999999999, 1.1102230246251565e-16], [-9.571421747317374e-17, 0.2500000000000001],
              [-0.2500000000000001, 1.416384724411995e-16], [-1.5694655745350352e-16, -0.2500000001249999]]))
#: Five agents 1e-11 off co-circular near the tip of a sliver triangle (found by a deep run): the
#: reference's centroid of one cell is 2.5e-12 off and its Jacobian row 1e-7; the kernel's 1e-16 and 3e-13.
SLIVER_COCIRCULAR = GeometryCase(
    Region(np.array([[0.0018257388154550636, 0.9999983333374999], [-1.0, 1.1148393564894885e-13],
                     [0.0018257388154550623, -0.9999983333375]]),
           np.array([0.0018257388154550634, 0.5000000000000001, 0.0018257388154550623])),
    np.array([[0.5006834043379691, 2.168404344971009e-19], [0.500369244939645, 0.0005750649212929046],
              [0.49943922617563286, -0.0003906074846438958], [0.4998559412362432, -0.0006680483229078384],
              [0.4995532971135691, -0.000517202108796531], [-1.1102230246251565e-16, 4.336808689942018e-19]]))
#: Agents within 1e-9 of a wall, far from the origin.
HUGGING_FAR = GeometryCase(Region.rectangle(1e6, 1e6, 1e6 + 2, 1e6 + 1),
                           np.array([[1e6 + 0.5, 1e6 + 1e-9], [1e6 + 1.5, 1e6 + 1e-9], [1e6 + 1.0, 1e6 + 0.5]]))


KERNELS = pytest.mark.parametrize("sparse", [False, True], ids=["dense", "grid"])


@KERNELS
@given(geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=False))
@example(COLLINEAR)
@example(COCIRCULAR)
@example(HUGGING_FAR)
@example(NEAR_COCIRCULAR)
@example(SLIVER_COCIRCULAR)
def test_clip_kernel_matches_the_reference(sparse, case):
    _agree(case, sparse)


@KERNELS
@given(degenerate_geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=False))
def test_clip_kernel_matches_the_reference_near_degeneracy(sparse, case):
    _agree(case, sparse)


SWARM_PATTERNS = ("uniform", "lattice", "clusters", "rows", "hugging")


@st.composite
def swarm_cases(draw: st.DrawFn, max_agents: int = 3000) -> GeometryCase:
    """A region (:func:`skewed_regions`, offsets up to 1e6 of its size) and 100 to ``max_agents`` agents in
    one of :data:`SWARM_PATTERNS`, from a drawn seed (thousands of points are numpy's to draw):

    * ``uniform``: uniform over the region's bounding box, those inside kept;
    * ``lattice``: a square or hexagonal lattice, rotated, jittered by ``10**U(-15, -3)`` of its spacing;
    * ``clusters``: 2-8 clusters of ``10**U(-6, -2)`` of the diameter, with a uniform background;
    * ``rows``: agents on 2-6 lines, moved off them by ``10**U(-15, -4)`` of the diameter;
    * ``hugging``: a uniform swarm with a tenth of its agents ``10**U(-9, -3)`` of the diameter from walls.
    """
    region = draw(skewed_regions(max_aspect=100.0, max_offset=1e6))
    n = draw(st.integers(100, max_agents))
    pattern = draw(st.sampled_from(SWARM_PATTERNS))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    D, lo, hi = region.diameter, region.vertices.min(0), region.vertices.max(0)
    local = region.vertices - region.center
    uniform = rng.uniform(lo, hi, size=(4 * n, 2)) - region.center
    if pattern == "lattice":
        spacing = np.sqrt(region.area / n)
        g = np.arange(-D, D, spacing)
        X, Y = np.meshgrid(g, g * (np.sqrt(3) / 2 if draw(st.booleans()) else 1.0))
        a = draw(st.floats(0, np.pi / 2))
        pts = np.column_stack([X.ravel(), Y.ravel()]) @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        pts = pts + 10.0 ** rng.uniform(-15, -3) * spacing * rng.uniform(-1, 1, pts.shape)
    elif pattern == "clusters":
        k = int(rng.integers(2, 9))
        centres = uniform[rng.integers(0, len(uniform), k)]
        pts = np.vstack([centres[rng.integers(0, k, n)] + 10.0 ** rng.uniform(-6, -2) * D * rng.normal(size=(n, 2)),
                         uniform[: n // 4]])
    elif pattern == "rows":
        k = int(rng.integers(2, 7))
        ends = uniform[rng.integers(0, len(uniform), (k, 2))]
        t = rng.uniform(0, 1, (k, n // k + 1, 1))
        pts = (ends[:, :1] + t * (ends[:, 1:] - ends[:, :1])).reshape(-1, 2)
        pts = pts + 10.0 ** rng.uniform(-15, -4) * D * rng.uniform(-1, 1, pts.shape)
    else:
        pts = uniform
        if pattern == "hugging":
            w = rng.integers(0, len(local), n // 10)
            t = rng.uniform(0, 1, (len(w), 1))
            edge = local[w] + t * (np.roll(local, -1, axis=0)[w] - local[w])
            pts = np.vstack([(edge - 10.0 ** rng.uniform(-9, -3, (len(w), 1)) * D * edge / np.linalg.norm(
                edge, axis=1, keepdims=True)), pts])
    z = pts + region.center
    z = z[region.contains(z) & (region.slack(z).min(axis=1) > 0)]
    z = z[np.unique(np.round(z / (1e-9 * D)), axis=0, return_index=True)[1]] if len(z) else z
    order = rng.permutation(len(z))[:n]
    return GeometryCase(region, z[order] if len(order) else region.center[None])


@given(swarm_cases())
def test_grid_kernel_matches_the_reference_for_swarms(case):
    _agree(case, sparse=True)


# ---- the public tessellation (engine "auto": the clip kernel's polygons) and the kernel under mixtures ------

#: A shared edge the reference and the kernel may disagree on: shorter than this times the diameter (Qhull's
#: topology near co-circular agents drops such edges by design, see module tessellation).
EDGE_DISAGREE_RTOL = 1e-7


def _adaptive(case: GeometryCase) -> GeometryCase:
    """The case with its mixture (the strategies draw a fixed rule) in adaptive mode, what the kernel takes."""
    if isinstance(case.density, GaussianMixture):
        return GeometryCase(case.region, case.points, replace(case.density, degree=None, refine=None))
    return case


def _agree_public(case: GeometryCase) -> None:
    """``tessellate`` (auto) against the reference partition: the same refusals; masses, centroids and costs
    to the kernel's tolerance (uniform: that of :func:`_agree`, which checks the kernel against the reference
    and the oracle; a mixture: four times its ``rtol``, each being within ``rtol`` of the truth); the same
    neighbours but for edges shorter than ``EDGE_DISAGREE_RTOL D``; shared edges and segments that close every
    cell."""
    region, z, density = case.region, case.points, _adaptive(case).density
    try:
        ref = tessellate(z, region, density, engine="reference")
    except (AgentError, ZeroMassError, DensityError) as exc:
        with pytest.raises(type(exc)):
            tessellate(z, region, density)
        return
    got = tessellate(z, region, density)
    D, n = region.diameter, len(z)
    mixture = not isinstance(density, Uniform)
    if not mixture and got.engine == "clip":
        # uniform: the kernel's cells, which _agree holds to the reference or, where they disagree, the oracle
        # (the reference is the one off near co-circular agents); the public result must be those cells
        _agree(GeometryCase(region, z), sparse=len(z) > CLIP_MAX_AGENTS)
        ref = replace(ref, **{k: getattr(clip_cells(z, region, density, sparse=len(z) > CLIP_MAX_AGENTS), k)[0]
                              for k in ("mass", "centroid", "cost")})
    tol = (4 * density.rtol if mixture else RTOL) * _scale(region)
    j_scale = max(1.0, float(np.abs(centroid_jacobian(ref).blocks).max())) if n > 1 else 1.0
    rounding = 8 * np.finfo(float).eps * max(float(np.abs(region.vertices).max()), float(np.abs(z).max()))
    total = float(ref.mass.sum())
    size = np.sqrt(ref.mass / total) * D  # a cell's length scale
    assert np.all(np.abs(got.mass - ref.mass) <= (tol + rounding * D / region.area) * total), case.describe()
    assert np.all(np.abs(got.centroid - ref.centroid).max(axis=1) <= (tol + rounding * j_scale / D) * D), \
        case.describe()
    assert np.all(np.abs(got.cost - ref.cost) <= (tol + rounding / D) * ref.mass * np.maximum(size, 1e-300) ** 2
                  + (tol + rounding / D) * total * D * D * 1e-3), case.describe()
    # neighbours: the same pairs, but for edges either finds shorter than EDGE_DISAGREE_RTOL D
    def pairs(t):
        length = np.hypot(*(t.edges[:, 1] - t.edges[:, 0]).T)
        return {tuple(p): float(ln) for p, ln in zip(t.neighbors.tolist(), length, strict=True)}
    a, b = pairs(got), pairs(ref)
    for p in set(a) ^ set(b):
        assert max(a.get(p, 0.0), b.get(p, 0.0)) <= EDGE_DISAGREE_RTOL * D, (p, a.get(p), b.get(p), case.describe())
    # every cell closes, its segments in order, counter-clockwise
    for i, cell in enumerate(got.cells):
        assert len(cell) >= 3, (i, case.describe())
    p, q = (got.segment[:, k] - got.points[got.segment_cell] for k in (0, 1))
    cross = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    assert np.all(cross >= -1e-9 * D * D), case.describe()


@given(geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=True))
@example(GeometryCase(COLLINEAR.region, COLLINEAR.points, GaussianMixture([[0.5, 0.5]], [0.01 * np.eye(2)], [1.0],
                                                                          base=0.1)))
@example(COCIRCULAR)
@example(NEAR_COCIRCULAR)
@example(SLIVER_COCIRCULAR)
@example(HUGGING_FAR)
def test_the_public_tessellation_matches_the_reference(case):
    _agree_public(case)


@given(degenerate_geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=True))
def test_the_public_tessellation_matches_the_reference_near_degeneracy(case):
    _agree_public(case)


@given(swarm_cases(max_agents=1500))
def test_the_public_tessellation_matches_the_reference_for_swarms(case):
    _agree_public(case)


def _agree_mixture(case: GeometryCase) -> None:
    """The dense kernel under an adaptive mixture (what the batch engine runs) against the reference's
    tessellation, centroid Jacobian and BLF gradient (four times ``rtol`` of each quantity's scale)."""
    region, z, density = case.region, case.points, _adaptive(case).density
    try:
        ref = tessellate(z, region, density, engine="reference")
    except (AgentError, ZeroMassError, DensityError):
        return
    try:
        got = clip_cells(z, region, density)
    except AgentError as exc:  # a refusal only for the kernel's own reasons, which the engine hands on
        assert any(w in str(exc) for w in ("SEPARATION_RTOL", "split limit", "zero area", "do not sum")), exc
        return
    jac = centroid_jacobian(ref)
    g_ref = blf_gradient(ref, region, jacobian=jac).total()
    tol = 4 * density.rtol * _scale(region)
    rounding = 8 * np.finfo(float).eps * max(float(np.abs(region.vertices).max()), float(np.abs(z).max()))
    d_min = min(region.diameter, _closest(z))
    j_scale = max(1.0, float(np.abs(jac.blocks).max()))
    D = region.diameter
    assert np.abs(got.centroid[0] - ref.centroid).max() <= (tol + rounding * j_scale / D) * D, case.describe()
    J = _matrix(got.block_jacobian())
    assert abs(J - _matrix(jac)).max() <= (tol + rounding / d_min) * j_scale * 10, case.describe()
    s = region.slack(z)
    g_scale = float(np.max((1.0 / s).sum(1) * D * (1.0 + j_scale)))
    assert np.abs(got.g[0] - g_ref).max() <= (tol + rounding * (j_scale / d_min + 2 / float(s.min()))) * g_scale * 10, \
        case.describe()


@given(geometry_cases(max_agents=16, mixture=True).filter(lambda c: not isinstance(c.density, Uniform)))
def test_the_dense_kernel_under_a_mixture_matches_the_reference(case):
    _agree_mixture(case)
