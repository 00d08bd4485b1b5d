"""The properties: what each claim means as a check on one drawn example.

A :class:`Property` pairs a Hypothesis strategy of examples with a pure ``check(subject,
example) -> Outcome``. A :class:`Subject` is what is checked: the math backend
(``tessellate``, ``centroid_jacobian``, ``blf_gradient``) and, for controller properties,
a controller factory. The same check functions back the pytest tests in ``properties/``
and the programmatic runner used for mutants and for users' controllers.

Tolerances (all relative):

* partition: ``1e-8`` of the region's area / diameter (uniform density, exact formulas on
  both sides). A mixture is integrated with a degree-16 rule refined 3 times on our cells and
  a degree-20 rule refined 3 times on shapely's; the tolerance is ``max(1e-8, 10 q)`` with
  ``q`` the change of our masses and centroids between refinements 2 and 3 (an estimate of
  the quadrature error). The property checks the partition, not the quadrature (whose
  convergence ``tests/test_density.py`` measures). Hypothesis found bumps that a fixed
  tolerance cannot cover: 1.3e-6 at the default degree 10, 2.5e-7 at degree 16 twice refined;
* finite differences: ``1e-6`` (uniform) and ``1e-5`` (mixtures), against a fourth-order
  stencil with ``h = 1e-5 D``, relative to ``max(max |fd|, natural scale)`` (1 for the
  dimensionless ``dC/dz`` and ``dV/dz``, ``M D`` for ``dH/dz``), since at a CVT the true
  gradients vanish. A mixture is integrated with a degree-16, twice-refined rule here:
  the analytic formulas differentiate the exact integrals, and a coarse rule's error
  moves with the fan apex ``z_i`` (measured: 1e-4 for one agent at degree 10).
  Examples whose Voronoi topology changes within the stencil, or with an agent closer than
  ``100 h`` to the boundary, are rejected: the function is only piecewise smooth there;
* the controller claims (input bound, state constraint, BLF descent with its sampling
  allowance, distributedness, the baselines' descent) are the functions of
  :mod:`coverage_ctrl.claims`, with their tolerances; each trajectory property simulates
  and checks its claims at **every recorded sample**. Trajectories for the state and
  descent claims use ``dt`` at most :func:`local_safe_dt` (no centre moves more than 1% of
  the smaller of the inradius and the smallest initial slack in one step).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from hypothesis import assume, reject, target
from hypothesis import strategies as st
from numpy.typing import NDArray

from .. import checks
from .. import claims as C
from ..blf import blf_gradient, blf_values, coverage_cost, coverage_cost_gradient
from ..controllers import BLFController, Observation, UnsaturatedUnicycle
from ..density import Density, Uniform
from ..distributed import message_passing_inputs
from ..dynamics import poses_from_centers, virtual_centers
from ..errors import AgentError
from ..jacobian import centroid_jacobian
from ..quadrature import triangle_rule
from ..region import Region
from ..simulation import Scenario, simulate
from ..tessellation import Tessellation, tessellate
from . import strategies as S
from .degenerate import degenerate_configurations, skewed_regions
from .driver import Guarded, ScenarioRefused, make_guarded

__all__ = [
    "PROPERTIES",
    "GeometryCase",
    "Outcome",
    "Property",
    "Subject",
    "TrajectoryCase",
    "describe",
    "evaluate",
    "local_safe_dt",
    "observe",
    "safe_dt",
]


# ---- what is checked ---------------------------------------------------------------------

@dataclass(frozen=True)
class Subject:
    """What the properties run against.

    Attributes
    ----------
    name : str
    controller : callable or None
        Factory returning a fresh controller; ``None`` for a math-only subject.
    tessellate, centroid_jacobian, blf_gradient : callable
        The math backend (mutants replace these).
    reference : bool
        Whether a violation fails the gate (the paper's controller and the core math).
    note : str
    aimed_at : str
        For a mutant: the property (or ``"liveness"``, the scenario suite's) meant to catch it.
    """

    name: str
    controller: Callable[[], Any] | None = None
    tessellate: Callable[..., Tessellation] = tessellate
    centroid_jacobian: Callable[..., Any] = centroid_jacobian
    blf_gradient: Callable[..., Any] = blf_gradient
    reference: bool = False
    note: str = ""
    aimed_at: str = ""

    @property
    def kind(self) -> str:
        return "math" if self.controller is None else "controller"

    def make_controller(self) -> Guarded:
        """A fresh controller, guarded: its crashes raise
        :class:`~coverage_ctrl.verification.driver.ControllerError`."""
        if self.controller is None:
            raise ValueError(f"subject {self.name!r} has no controller")
        return make_guarded(self.controller)

    def raw_controller(self) -> Any:
        """The unguarded controller (for type checks)."""
        return self.make_controller().inner

    def agent(self) -> str | None:
        return None if self.controller is None else self.make_controller().agent


@dataclass(frozen=True)
class Outcome:
    """One example's verdict: ``ok``, the measured ``value`` (larger is worse), a ``detail``
    sentence, and values for :func:`hypothesis.target` to drive the search."""

    ok: bool
    value: float
    detail: str = ""
    targets: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Property:
    """A claim as a check over a strategy of examples."""

    name: str
    claim: str
    value: str
    strategy: st.SearchStrategy[Any]
    check: Callable[[Subject, Any], Outcome]
    applies: Callable[[Subject], bool]
    cost: float = 1.0  # relative cost per example: the runner divides max_examples by it


def evaluate(prop: Property, subject: Subject, case: Any, stats: dict[str, Any] | None = None) -> Outcome:
    """Check one example the way both the runner and the pytest properties do.

    A scenario the controller refuses (``validate``), or a geometry failure inside the
    verifier (any other :class:`ValueError`), rejects the example (:func:`hypothesis.reject`;
    counted in ``stats["rejected"]``, the first message in ``stats["rejected_detail"]``): it
    is no evidence either way and is never blamed on the controller. A crash of the
    controller propagates as :class:`~coverage_ctrl.verification.driver.ControllerError`.
    The outcome's targets are passed to :func:`hypothesis.target`.
    """
    try:
        out = prop.check(subject, case)
    except ValueError as exc:
        if stats is not None:
            stats["rejected"] = stats.get("rejected", 0) + 1
            if not isinstance(exc, ScenarioRefused) and not stats.get("rejected_detail"):
                stats["rejected_detail"] = f"{type(exc).__name__}: {exc}"
        reject()
    for label, val in out.targets.items():
        if np.isfinite(val):
            target(float(val), label=label)
    return out


# ---- examples ----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class GeometryCase:
    """A region, agents inside it and a density."""

    region: Region
    points: NDArray[np.float64]
    density: Density = field(default_factory=Uniform)


@dataclass(frozen=True, eq=False)
class TrajectoryCase:
    """A scenario simulated for ``steps`` steps of ``dt`` (as a fraction of :func:`safe_dt`)."""

    scenario: Scenario
    dt_fraction: float
    steps: int


@dataclass(frozen=True, eq=False)
class PerturbationCase:
    """A scenario, an agent ``k`` and moves (relative to the diameter) for the others."""

    scenario: Scenario
    k: int
    moves: NDArray[np.float64]
    radius_factor: float
    small_factor: float


def _fmt(arr: NDArray[np.float64]) -> str:
    return np.array2string(np.asarray(arr), precision=6, separator=", ", max_line_width=10_000)


def describe(example: Any) -> str:
    """A reproducible description of an example (for counterexample reports)."""
    if isinstance(example, GeometryCase):
        return (f"region vertices={_fmt(example.region.vertices)}, points={_fmt(example.points)}, "
                f"density={example.density!r}")
    if isinstance(example, Scenario):
        return (f"Scenario(region vertices={_fmt(example.region.vertices)}, pose0={_fmt(example.pose0)}, "
                f"v={_fmt(example.v)}, omega0={_fmt(example.omega0)}, w_max={_fmt(example.w_max)}, "
                f"density={example.density!r})")
    if isinstance(example, TrajectoryCase):
        return (f"{describe(example.scenario)}, dt={example.dt_fraction:.6g} x safe_dt "
                f"({example.dt_fraction * safe_dt(example.scenario):.6g} s), steps={example.steps}")
    if isinstance(example, PerturbationCase):
        return (f"{describe(example.scenario)}, agent k={example.k}, moves={_fmt(example.moves)}, "
                f"radius_factor={example.radius_factor:.4g}, small_factor={example.small_factor:.4g}")
    return repr(example)


def observe(scenario: Scenario, subject: Subject | None = None, pose: NDArray[np.float64] | None = None,
            t: float = 0.0) -> Observation:
    """The observation of ``scenario`` at ``pose`` (default: the initial one)."""
    tess_fn = tessellate if subject is None else subject.tessellate
    pose = scenario.pose0 if pose is None else pose
    z = virtual_centers(pose, scenario.v, scenario.omega0)
    return Observation(t=t, pose=pose, z=z, v=scenario.v, omega0=scenario.omega0, w_max=scenario.w_max,
                       region=scenario.region, tess=tess_fn(z, scenario.region, scenario.density))


def local_safe_dt(scenario: Scenario, fraction: float = 0.01) -> float:
    """:func:`safe_dt` for the state at hand: no virtual centre can move more than
    ``fraction`` of ``min(inradius, smallest initial slack, closest two centres)`` in one
    step. Near the boundary a step of 1% of the inradius can cross an edge before any law
    can react; next to another centre it can carry one past the other, where V (whose
    Hessian grows like one over their distance) is far from linear over the step and the
    derived allowance V_tol does not hold (found: two centres 1.7e-3 apart at the centre
    of a triangle of inradius 0.5, V rising 0.03 in the first step)."""
    z0 = scenario.z0
    scale = min(scenario.region.inradius, float(scenario.region.slack(z0).min()))
    if len(z0) > 1:
        gaps = np.hypot(*(z0[:, None, :] - z0[None, :, :]).transpose(2, 0, 1)) + np.diag(np.full(len(z0), np.inf))
        scale = min(scale, float(gaps.min()))
    return safe_dt(scenario, fraction) * scale / scenario.region.inradius


def safe_dt(scenario: Scenario, fraction: float = 0.01) -> float:
    """The documented safety margin on the sampling period.

    ``dt`` such that no virtual centre can move more than ``fraction`` of the region's
    inradius in one step under *any* admissible input: ``|z_k'| = v_k |1 - u_k/w0_k| <=
    v_k (1 + w_max_k / |w0_k|)``. The invariance property is asserted for ``dt`` up to it.
    """
    speed = float(np.max(scenario.v * (1.0 + scenario.w_max / np.abs(scenario.omega0))))
    return fraction * scenario.region.inradius / speed


# ---- 1. partition ------------------------------------------------------------------------

def _polygon_moments(poly: Any, density: Density, origin: NDArray[np.float64] | None = None,
                     ) -> tuple[float, NDArray[np.float64]]:
    """Mass and centroid of a shapely polygon given relative to ``origin`` (default 0): exact for
    uniform, a degree-20 rule refined 3 times on a fan from the vertex mean otherwise (the density
    is evaluated at ``origin + q``). The centroid is returned relative to ``origin`` too."""
    origin = np.zeros(2) if origin is None else origin
    if isinstance(density, Uniform):
        c = np.asarray(poly.centroid.coords[0]) if poly.area > 0 else np.full(2, np.nan)
        return density.value * poly.area, c
    v = np.asarray(poly.exterior.coords)[:-1]
    c0 = v.mean(axis=0)
    bary, w = triangle_rule(20, 3)
    a, b = v, np.roll(v, -1, axis=0)
    area = 0.5 * np.abs((a - c0)[:, 0] * (b - c0)[:, 1] - (a - c0)[:, 1] * (b - c0)[:, 0])
    pts = (bary[None, :, 0, None] * c0 + bary[None, :, 1, None] * a[:, None]
           + bary[None, :, 2, None] * b[:, None])
    phi = density(pts.reshape(-1, 2) + origin).reshape(len(a), -1) * w[None] * area[:, None]
    mass = phi.sum()
    return float(mass), np.einsum("tp,tpc->c", phi, pts) / mass


def check_partition(subject: Subject, case: GeometryCase) -> Outcome:
    """Cells against shapely, in the region's local frame (``origin = region.center``).

    shapely works on the caller's coordinates; far from the origin its Voronoi cells lose
    what rounding of the offset costs, so the reference is built from ``z - origin`` and
    ``vertices - origin`` (exact shifts when the offset dominates) and our results are
    shifted the same way. Positions are compared to ``1e-8 D`` plus four floating-point
    spacings of the largest coordinate: what representing them at the offset costs.
    """
    import shapely

    region, z, density = case.region, case.points, case.density
    origin = region.center
    if isinstance(density, Uniform):
        tol = 1e-8
        t = subject.tessellate(z, region, density)
    else:  # the tolerance follows the quadrature error, estimated by one more refinement
        coarse = subject.tessellate(z, region, replace(density, degree=16, refine=2))
        density = replace(density, degree=16, refine=3)
        t = subject.tessellate(z, region, density)
    whole = shapely.Polygon(region.vertices - origin)
    total, _ = _polygon_moments(whole, density, origin)
    if not isinstance(density, Uniform):
        q = max(float(np.max(np.abs(coarse.mass - t.mass))) / total,
                float(np.max(np.linalg.norm(coarse.centroid - t.centroid, axis=1))) / region.diameter)
        tol = max(1e-8, 10 * q)
    zl = z - origin
    floor = 4 * float(np.spacing(np.abs(region.vertices).max()))  # what representing a point there costs
    if len(z) == 1:
        ref = [whole]
    else:
        try:
            vor = shapely.voronoi_polygons(shapely.MultiPoint(zl), extend_to=whole, ordered=True)
            ref = [shapely.intersection(c, whole) for c in vor.geoms]
        except shapely.errors.GEOSException:  # GEOS gave up (seen on near-degenerate input): no reference
            ref = [shapely.Polygon(c - origin) for c in t.cells]  # compared with the exact clip below
    for i, r in enumerate(ref):  # GEOS can return a collection for a cell (found: 11 co-circular agents)
        if r.geom_type != "Polygon":
            exact = np.array([(float(x), float(y)) for x, y in checks._exact_cell(z, region, i)])
            ref[i] = shapely.Polygon(exact - origin)
    problems: list[tuple[float, str]] = []
    tiling = abs(float(np.sum(t.mass)) - total) / total
    problems.append((tiling, f"cell masses sum to {np.sum(t.mass):.12g}, region mass {total:.12g}"))
    D, n = region.diameter, len(z)
    ref_arr = np.asarray(ref, dtype=object)
    cells = np.asarray([shapely.Polygon(c - origin) for c in t.cells], dtype=object)
    try:
        with np.errstate(invalid="ignore"):  # GEOS can fail on slivers (found: coordinates ~1e-131)
            sym = shapely.area(shapely.symmetric_difference(cells, ref_arr)) / region.area
    except shapely.errors.GEOSException:  # "side location conflict" on near-degenerate cells: no evidence
        sym = np.full(n, np.nan)
    # Cell vertices are returned in the caller's coordinates: far from the origin each is rounded to
    # the spacing there, which moves a cell's area by up to its perimeter times that (masses and
    # centroids are computed before the shift and are not affected).
    rounding = shapely.length(cells) * floor / region.area
    sym = np.maximum(0.0, sym - rounding)
    if isinstance(density, Uniform):  # vectorised: exact polygon moments on both sides
        m_ref = density.value * shapely.area(ref_arr)
        c_ref = shapely.get_coordinates(shapely.centroid(ref_arr))
    else:
        moments = [_polygon_moments(r, density, origin) for r in ref]
        m_ref, c_ref = np.array([m for m, _ in moments]), np.array([c for _, c in moments])
    merr = np.abs(t.mass - m_ref) / total
    cerr = np.maximum(0.0, np.linalg.norm(t.centroid - origin - c_ref, axis=1) - floor) / D
    what = np.full(n, "shapely", dtype=object)
    for i in np.flatnonzero(np.fmax(merr, np.fmax(cerr, np.nan_to_num(sym))) > tol):
        # GEOS is not exact either: the exact rational clip of the same float inputs arbitrates
        area, c_ex = checks.exact_cell_moments(z, region, int(i))
        if abs(float(shapely.area(cells[i])) - area) / region.area <= tol + rounding[i]:
            sym[i] = np.nan  # our cell has the exact cell's area: shapely's shape is the odd one out
        if isinstance(density, Uniform):
            m_ref[i], c_ref[i], what[i] = density.value * area, c_ex - origin, "the exact rational clip"
            cerr[i] = max(0.0, float(np.linalg.norm(t.centroid[i] - c_ex)) - floor) / D
        else:  # the density integrated over the exact cell (found: GEOS gave agent 7 of 8 co-circular
            # agents its neighbour's cell, and with it a Gaussian bump's mass 0.25 against our 0.0077)
            exact = np.array([(float(x), float(y)) for x, y in checks._exact_cell(z, region, int(i))])
            m_ref[i], c_ref[i] = _polygon_moments(shapely.Polygon(exact - origin), density, origin)
            what[i] = "the exact rational clip, integrated"
            cerr[i] = max(0.0, float(np.linalg.norm(t.centroid[i] - origin - c_ref[i])) - floor) / D
        merr[i] = abs(t.mass[i] - m_ref[i]) / total
    for i in range(n):
        if np.isfinite(sym[i]):  # a failed reference is no evidence; mass and centroid are still compared
            problems.append((float(sym[i]), f"cell {i} differs from shapely's by area {sym[i]:.3g} of the region"))
        problems.append((float(merr[i]), f"mass of cell {i}: {t.mass[i]:.12g} vs {m_ref[i]:.12g} ({what[i]})"))
        problems.append((float(cerr[i]), f"centroid of cell {i}: {t.centroid[i]} vs {c_ref[i] + origin} "
                                         f"({what[i]}; {cerr[i]:.3g} D)"))
    # ours: whether they are the right cells is checked above. A distance, not a buffer: rounding the
    # vertices of a thin cell to the spacing at its offset can make it self-intersecting, and GEOS
    # buffers an invalid polygon into a fragment (found: a cell 1e-8 D wide 7e10 from the origin)
    valid = shapely.make_valid(cells)
    reach = 1e-9 * D + floor
    for i in np.flatnonzero(~(shapely.distance(valid, shapely.points(zl)) <= reach)):
        problems.append((np.inf, f"agent {i} is not in its own cell"))
    for i in np.flatnonzero(~(shapely.distance(valid, shapely.points(t.centroid - origin)) <= reach)):
        problems.append((np.inf, f"centroid {i} is not in its cell"))
    ours = {tuple(p) for p in t.neighbors.tolist()}
    ii, kk = np.triu_indices(n, k=1)
    try:
        shared_all = shapely.length(shapely.intersection(ref_arr[ii], ref_arr[kk])) / D if n > 1 else np.zeros(0)
    except shapely.errors.GEOSException:  # GEOS gave up: every pair goes to the exact cells
        shared_all = np.full(len(ii), np.nan)
    for i, k, shared in zip(ii.tolist(), kk.tolist(), shared_all.tolist(), strict=True):
        if not np.isfinite(shared) or (shared > 1e-7) != ((i, k) in ours) or (shared < 1e-11 and (i, k) in ours):
            # GEOS and we disagree (found: GEOS reporting a shared edge 1.25 D long): the exact cells decide
            shared = checks.exact_shared_edge(z, region, i, k) / D
        if shared > 1e-7 and (i, k) not in ours:
            problems.append((np.inf, f"agents {i}, {k} share an edge of {shared:.3g} D "
                                     "but are not neighbours"))
        if shared < 1e-11 and (i, k) in ours:
            problems.append((np.inf, f"agents {i}, {k} are neighbours but share no edge"))
    value, detail = max(problems, key=lambda p: p[0])
    return Outcome(ok=value <= tol, value=float(value), detail=detail)


@st.composite
def geometry_cases(draw: st.DrawFn, *, max_agents: int = 15, mixture: bool = True) -> GeometryCase:
    region = draw(S.convex_regions())
    z = draw(S.agent_configurations(region, max_agents=max_agents))
    return GeometryCase(region, z, draw(S.densities(region, allow_mixture=mixture)))


@st.composite
def degenerate_geometry_cases(draw: st.DrawFn, *, max_agents: int = 24, mixture: bool = True,
                              max_offset: float = 1e8, max_aspect: float = 1e4) -> GeometryCase:
    """A :class:`~coverage_ctrl.verification.properties.GeometryCase` with near-degenerate agents in an
    ordinary or a skewed, far-offset region; mostly uniform densities (one in four a mixture)."""
    region = draw(st.one_of(S.convex_regions(), skewed_regions(max_aspect=max_aspect, max_offset=max_offset)))
    z = draw(degenerate_configurations(region, max_agents=max_agents))
    density = draw(S.densities(region)) if mixture and draw(st.integers(0, 3)) == 0 else Uniform()
    return GeometryCase(region, z, density)


# ---- 2. finite differences ---------------------------------------------------------------

def check_finite_differences(subject: Subject, case: GeometryCase) -> Outcome:
    region, z, density = case.region, case.points, case.density
    if not isinstance(density, Uniform):
        density = replace(density, degree=16, refine=2)
    # The step follows the smallest length scale: FD_RSTEP times the diameter, or times 100 x the
    # closest two agents (found: agents 1e-3 D apart rotate their bisector by h / d per step, and a
    # step of 1e-5 D left a truncation error of 1.5e-5). The stencil (+-2h) must stay well inside:
    # slack >= 100 h. The reference must also have converged: three collinear agents d apart make
    # the middle one's centroid vary on a scale d^2 / D (found: dC/dz = 3.7e4, off by 1.7% at
    # h = 3.5e-7 and by 6e-7 at h = 3e-8), so the stencil is repeated at h / 4 and an example whose
    # two results disagree by more than the tolerance is rejected: it says nothing either way.
    scale = region.diameter
    if len(z) > 1:
        gaps = np.hypot(*(z[:, None, :] - z[None, :, :]).transpose(2, 0, 1)) + np.diag(np.full(len(z), np.inf))
        scale = min(scale, 100.0 * float(gaps.min()))
    h = checks.FD_RSTEP * scale
    assume(float(region.slack(z).min()) >= 100 * h)
    signatures: set[bytes] = set()

    def values(t: Tessellation) -> NDArray[np.float64]:
        # the topology: neighbour pairs, and how many boundary segments each cell has (a bisector
        # sweeping over a corner of the region changes the latter only; found with two agents
        # 1e-3 D apart whose bisector passed 9e-4 from a corner)
        signatures.add(t.neighbors.tobytes() + np.bincount(t.segment_cell, minlength=t.n).tobytes())
        return np.concatenate([t.centroid.ravel(), [coverage_cost(t)], blf_values(t, region)])

    fd = checks.fd_jacobian(values, z, region, density, h=h, tessellate_fn=subject.tessellate)  # (2N+1+N, N, 2)
    assume(len(signatures) == 1)  # the Voronoi topology must not change inside the stencil
    n = len(z)
    t = subject.tessellate(z, region, density)
    tol = 1e-6 if isinstance(density, Uniform) else 1e-5
    fine = checks.fd_jacobian(values, z, region, density, h=h / 4, tessellate_fn=subject.tessellate)
    assume(len(signatures) == 1)
    floors = np.concatenate([np.ones(2 * n), [float(t.mass.sum()) * region.diameter], np.ones(n)])
    assume(all(checks.compare(fd[r], fine[r], floor=float(floors[r])).error <= tol for r in range(len(fd))))
    fd = fine  # converged: the two stencils agree to the tolerance; the finer one is the reference
    fd_c = fd[: 2 * n].reshape(n, 2, n, 2).transpose(0, 2, 1, 3)
    fd_h = fd[2 * n]
    fd_v = fd[2 * n + 1:]
    results = {
        "dC/dz": checks.compare(subject.centroid_jacobian(t).to_dense(), fd_c, floor=1.0),
        "dH/dz": checks.compare(coverage_cost_gradient(t), fd_h, floor=float(t.mass.sum()) * region.diameter),
        "dV/dz": checks.compare(subject.blf_gradient(t, region).to_dense(), fd_v, floor=1.0),
    }
    name, worst = max(results.items(), key=lambda kv: kv[1].error)
    return Outcome(ok=worst.error <= tol, value=worst.error,
                   detail=f"{name}: relative error {worst.error:.3g} at index {worst.worst} "
                          f"(analytic {worst.analytic:.6g}, finite differences {worst.fd:.6g})")


# ---- 3. input bounds and 4. BLF invariance: claims along whole trajectories -----------

@st.composite
def degenerate_scenarios(draw: st.DrawFn, *, max_agents: int = 12, max_offset: float = 1e4) -> Scenario:
    """A scenario whose virtual centres start in a near-degenerate configuration (lined up,
    co-circular, a lattice, a cluster) in an ordinary or skewed region
    offset by up to ``max_offset`` times its scale (the simulation runs in global coordinates,
    so larger offsets cost the dynamics, not the geometry, its precision)."""
    region = draw(st.one_of(S.convex_regions(), skewed_regions(max_offset=max_offset)))
    # not "hugging": from a slack below one step's travel a sampled law cannot be held to the state
    # constraint at dt = safe_dt (the near-edge strategies scale dt to the slack instead)
    z = draw(degenerate_configurations(region, max_agents=max_agents,
                                       patterns=("collinear", "cocircular", "lattice", "cluster")))
    n = len(z)
    p = draw(S.agent_params(n, region))
    pose = poses_from_centers(z, draw(S.headings(n)), p.v, p.omega0)
    try:
        return Scenario(region, pose, p.v, p.omega0, p.w_max, name="hypothesis-degenerate")
    except AgentError:  # the pose round trip moved a centre hugging an edge onto it
        draw(st.nothing())
    raise AssertionError("unreachable")  # pragma: no cover


@st.composite
def trajectory_cases(draw: st.DrawFn, *, max_agents: int = 64, long_runs: bool = False) -> TrajectoryCase:
    """A scenario (up to 8 agents, 9 to ``max_agents``, 60% of ``max_agents`` to ``max_agents``,
    starting next to the boundary with headings pointing out, or in a near-degenerate
    configuration: :func:`degenerate_scenarios`), a ``dt`` fraction in
    [0.05, 1] and 10-40 steps (5-15 for more than 8 agents; with ``long_runs``, 260-320
    steps for half the small swarms, to reach late states)."""
    options = [S.scenarios(max_agents=min(8, max_agents)), S.boundary_scenarios(max_agents=min(16, max_agents)),
               degenerate_scenarios(max_agents=min(8, max_agents))]
    if max_agents > 8:  # large swarms, and a branch of its own for the largest (rare states)
        options[1:1] = [S.scenarios(min_agents=9, max_agents=max_agents),
                        S.scenarios(min_agents=max(9, (3 * max_agents) // 5), max_agents=max_agents)]
    scenario = draw(st.one_of(options))
    if scenario.n > 8:
        steps = draw(st.integers(5, 15))
    elif long_runs:
        steps = draw(st.one_of(st.integers(10, 40), st.integers(260, 320)))
    else:
        steps = draw(st.integers(10, 40))
    return TrajectoryCase(scenario, draw(st.floats(0.05, 1.0)), steps)


def _outcome(results: list[C.ClaimResult]) -> Outcome:
    """The first broken claim (or the first one), with every claim's targets."""
    targets = {k: v for r in results for k, v in r.targets.items()}
    bad = [r for r in results if not r.ok]
    r = bad[0] if bad else results[0]
    detail = "; ".join(f"{x.claim}: {x.detail}" for x in ([r] if bad else results))
    return Outcome(ok=not bad, value=r.value, detail=detail, targets=targets)


def _run(subject: Subject, case: TrajectoryCase, dt: float) -> Any:
    return simulate(case.scenario, subject.make_controller(), dt=dt, duration=case.steps * dt)


def check_input_bounds(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.claims.input_bound` along a run with ``dt`` up to :func:`safe_dt`
    (the bound is claimed for any ``dt``); the run may end early if a centre leaves."""
    res = _run(subject, case, case.dt_fraction * safe_dt(case.scenario))
    return _outcome([C.input_bound(res), _slack_target(res)])


def _slack_target(res: Any) -> C.ClaimResult:
    st_ = C.state_constraint(res)
    return C.ClaimResult("smallest slack", True, st_.value, st_.detail, targets=st_.targets)


def check_blf_invariance(subject: Subject, case: TrajectoryCase) -> Outcome:
    """The state constraint, BLF descent (``V_dot <= 0``, ``V <= V(0) + V_tol``) and, for a
    bounded controller, the input bound, at every sample of a run with ``dt`` up to
    :func:`local_safe_dt`."""
    res = _run(subject, case, case.dt_fraction * local_safe_dt(case.scenario))
    results = [C.state_constraint(res), C.blf_descent(res)]
    if getattr(subject.make_controller(), "bounded", True):
        results.append(C.input_bound(res))
    return _outcome(results)


# ---- 5. distributedness ------------------------------------------------------------------

@st.composite
def perturbation_cases(draw: st.DrawFn) -> PerturbationCase:
    scenario = draw(st.one_of(S.scenarios(min_agents=6, max_agents=14), S.scenarios(min_agents=15, max_agents=64),
                              S.scenarios(min_agents=40, max_agents=64)))
    k = draw(st.integers(0, scenario.n - 1))
    moves = np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                   min_size=scenario.n, max_size=scenario.n)))
    return PerturbationCase(scenario, k, moves * draw(S._log_uniform(1e-4, 0.2)),
                            draw(st.floats(1.0, 1.5)), draw(st.floats(0.2, 0.99)))


def _neighbour_sets(t: Tessellation) -> list[set[int]]:
    out: list[set[int]] = [set() for _ in range(t.n)]
    for i, k in t.neighbors.tolist():
        out[i].add(k)
        out[k].add(i)
    return out


def check_distributedness(subject: Subject, case: PerturbationCase) -> Outcome:
    s, k = case.scenario, case.k
    ctl = subject.make_controller()
    obs = observe(s, subject)
    nb = _neighbour_sets(obs.tess)
    hop1 = nb[k] | {k}
    hop2 = set().union(*(nb[i] for i in hop1)) | hop1
    outside = np.array(sorted(set(range(s.n)) - hop2), dtype=int)
    assume(outside.size > 0)
    shift = np.zeros_like(obs.z)
    shift[outside] = case.moves[outside] * s.region.diameter
    z2 = obs.z + shift
    assume(bool(np.all(s.region.contains(z2))))
    pose2 = np.array(s.pose0)
    pose2[:, :2] += shift
    obs2 = observe(s, subject, pose=pose2)
    nb2 = _neighbour_sets(obs2.tess)
    assume(all(nb2[i] == nb[i] for i in hop1))  # k's two-hop neighbourhood is unchanged
    r = C.distributedness(ctl.inputs(obs), ctl.inputs(obs2), k, outside)
    return Outcome(ok=r.ok, value=r.value, detail=r.detail)


def check_message_passing(subject: Subject, case: PerturbationCase) -> Outcome:
    s = case.scenario
    ctl = subject.make_controller()
    obs = observe(s, subject)
    u = np.asarray(ctl.inputs(obs), dtype=float)
    probe = message_passing_inputs(obs, ctl, radius=2 * s.region.diameter)
    cover = 2.0 * float(probe.cell_radius.max()) * case.radius_factor
    full = message_passing_inputs(obs, ctl, radius=cover)
    diff = float(np.max(np.abs(full.u - u)))
    problems = []
    if not full.certified.all():
        problems.append(f"agents {full.uncertified.tolist()} uncertified although R={cover:.6g} "
                        "covers every cell")
    if diff > C.DIST_RTOL * (1 + float(np.max(np.abs(u)))):
        problems.append(f"message-passing inputs differ from the centralised ones by {diff:.3g}")
    small = message_passing_inputs(obs, ctl, radius=cover * case.small_factor)
    silent = np.flatnonzero(small.certified & (np.abs(small.u - u) > C.DIST_RTOL * (1 + np.abs(u))))
    if silent.size:
        problems.append(f"with R={cover * case.small_factor:.6g} agents {silent.tolist()} erred silently")
    return Outcome(ok=not problems, value=diff, detail="; ".join(problems) or
                   f"R={cover:.6g}: inputs agree to {diff:.3g}; with R x {case.small_factor:.3g}, "
                   f"{small.uncertified.size} agents reported uncertified")


# ---- 6. baselines ------------------------------------------------------------------------

def check_lloyd_descent(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.claims.lloyd_descent` and the state constraint with ``gain dt <= 1``
    (a step is then a convex combination of ``z`` and ``C``)."""
    ctl = subject.make_controller()
    dt = case.dt_fraction / float(getattr(ctl, "gain", 1.0))
    res = simulate(case.scenario, ctl, dt=dt, duration=case.steps * dt)
    return _outcome([C.lloyd_descent(res), C.state_constraint(res)])


def check_unsaturated_descent(subject: Subject, case: TrajectoryCase) -> Outcome:
    """:func:`coverage_ctrl.claims.predecessor_descent` at every sample of a short run."""
    res = _run(subject, replace(case, steps=min(case.steps, 10)), case.dt_fraction * safe_dt(case.scenario))
    return _outcome([C.predecessor_descent(res)])


# ---- the registry ------------------------------------------------------------------------

def _unicycle(subject: Subject) -> bool:
    return subject.kind == "controller" and subject.agent() == "unicycle"


def _is_blf(subject: Subject) -> bool:
    return subject.kind == "controller" and isinstance(subject.raw_controller(), BLFController)


def _bounded(subject: Subject) -> bool:
    """Unicycle controllers that claim an input bound (``bounded``, default True)."""
    return _unicycle(subject) and bool(getattr(subject.make_controller(), "bounded", True))


PROPERTIES: dict[str, Property] = {p.name: p for p in (
    Property("partition", "cells tile the region, agents and centroids lie in their own cells, "
             "neighbours share edges, cells agree with shapely", "worst relative discrepancy",
             st.one_of(geometry_cases(), degenerate_geometry_cases()), check_partition,
             lambda s: s.kind == "math", cost=1.0),
    Property("finite_differences", "analytic dC/dz, dH/dz, dV/dz agree with central differences",
             "worst relative error",
             st.one_of(geometry_cases(max_agents=6), degenerate_geometry_cases(max_agents=8, max_offset=1e3)),
             check_finite_differences,
             lambda s: s.kind == "math", cost=3.0),
    Property("input_bounds", "|u_k| <= w_max at every recorded sample of runs from hard states "
             "(next to edges and vertices, up to 64 agents, up to 320 steps)", "max |u| / w_max",
             trajectory_cases(long_runs=True), check_input_bounds, _bounded, cost=1.5),
    Property("blf_invariance", "centres stay inside, V <= V(0) + V_tol, V_dot <= 0 (and |u| <= w_max "
             "if bounded) at every sample (dt <= local_safe_dt)", "worst relative excess",
             trajectory_cases(), check_blf_invariance, _unicycle, cost=2.0),
    Property("distributedness", "u_k does not change when agents outside k's two-hop neighbourhood move",
             "largest change of u_k", perturbation_cases(), check_distributedness,
             lambda s: s.kind == "controller", cost=2.0),
    Property("message_passing", "inputs from agents that hear only within R equal the centralised ones "
             "when R covers the cells, and are reported otherwise", "largest difference",
             perturbation_cases(), check_message_passing, _is_blf, cost=4.0),
    Property("lloyd_descent", "Lloyd's H never increases (gain dt <= 1)", "largest rise of H / H(0)",
             trajectory_cases(max_agents=8), check_lloyd_descent,
             lambda s: s.kind == "controller" and s.agent() == "integrator", cost=1.0),
    Property("unsaturated_descent", "the predecessor's law (clipped or not) has dH/dt <= 0 in "
             "continuous time at every sample", "dH/dt / scale", trajectory_cases(max_agents=16),
             check_unsaturated_descent,
             lambda s: _unicycle(s) and isinstance(s.raw_controller(), UnsaturatedUnicycle), cost=1.0),
)}
