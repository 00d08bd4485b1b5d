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
* input bounds: ``|u| <= w_max (1 + 1e-12)``;
* distributedness: ``|u_k' - u_k| <= 1e-12 (1 + |u_k|)``;
* invariance: ``V(t) <= V(0) + V_tol(t) + 1e-9 V(0) + 1e-12 D`` and
  ``V_dot <= 1e-12 max(V(0), D) / dt`` at every sample, with ``dt`` at most
  :func:`safe_dt` (``V`` has units of length, so ``D`` is its natural scale when
  ``V(0)`` is about 0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from numpy.typing import NDArray

from .. import checks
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

__all__ = [
    "PROPERTIES",
    "GeometryCase",
    "Outcome",
    "Property",
    "Subject",
    "TrajectoryCase",
    "describe",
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
    """

    name: str
    controller: Callable[[], Any] | None = None
    tessellate: Callable[..., Tessellation] = tessellate
    centroid_jacobian: Callable[..., Any] = centroid_jacobian
    blf_gradient: Callable[..., Any] = blf_gradient
    reference: bool = False
    note: str = ""

    @property
    def kind(self) -> str:
        return "math" if self.controller is None else "controller"

    def make_controller(self) -> Any:
        if self.controller is None:
            raise ValueError(f"subject {self.name!r} has no controller")
        return self.controller()

    def agent(self) -> str | None:
        return None if self.controller is None else getattr(self.make_controller(), "agent", "unicycle")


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
    problems: list[tuple[float, str]] = []
    tiling = abs(float(np.sum(t.mass)) - total) / total
    problems.append((tiling, f"cell masses sum to {np.sum(t.mass):.12g}, region mass {total:.12g}"))
    D, n = region.diameter, len(z)
    ref_arr = np.asarray(ref, dtype=object)
    cells = np.asarray([shapely.Polygon(c - origin) for c in t.cells], dtype=object)
    with np.errstate(invalid="ignore"):  # GEOS can fail on slivers (found: coordinates ~1e-131)
        sym = shapely.area(shapely.symmetric_difference(cells, ref_arr)) / region.area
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
            merr[i] = abs(t.mass[i] - m_ref[i]) / total
            cerr[i] = max(0.0, float(np.linalg.norm(t.centroid[i] - c_ex)) - floor) / D
    for i in range(n):
        if np.isfinite(sym[i]):  # a failed reference is no evidence; mass and centroid are still compared
            problems.append((float(sym[i]), f"cell {i} differs from shapely's by area {sym[i]:.3g} of the region"))
        problems.append((float(merr[i]), f"mass of cell {i}: {t.mass[i]:.12g} vs {m_ref[i]:.12g} ({what[i]})"))
        problems.append((float(cerr[i]), f"centroid of cell {i}: {t.centroid[i]} vs {c_ref[i] + origin} "
                                         f"({what[i]}; {cerr[i]:.3g} D)"))
    grown = shapely.buffer(cells, 1e-9 * D + floor)  # ours: whether they are the right cells is checked above
    for i in np.flatnonzero(~shapely.contains(grown, shapely.points(zl))):
        problems.append((np.inf, f"agent {i} is not in its own cell"))
    for i in np.flatnonzero(~shapely.contains(grown, shapely.points(t.centroid - origin))):
        problems.append((np.inf, f"centroid {i} is not in its cell"))
    ours = {tuple(p) for p in t.neighbors.tolist()}
    ii, kk = np.triu_indices(n, k=1)
    shared_all = shapely.length(shapely.intersection(ref_arr[ii], ref_arr[kk])) / D if n > 1 else np.zeros(0)
    for i, k, shared in zip(ii.tolist(), kk.tolist(), shared_all.tolist(), strict=True):
        if ((shared > 1e-7) != ((i, k) in ours) or (shared < 1e-11 and (i, k) in ours)) and isinstance(
                case.density, Uniform):  # GEOS and we disagree: the exact rational cells decide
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
    # slack >= 100 h.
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
    fd_c = fd[: 2 * n].reshape(n, 2, n, 2).transpose(0, 2, 1, 3)
    fd_h = fd[2 * n]
    fd_v = fd[2 * n + 1:]
    results = {
        "dC/dz": checks.compare(subject.centroid_jacobian(t).to_dense(), fd_c, floor=1.0),
        "dH/dz": checks.compare(coverage_cost_gradient(t), fd_h, floor=float(t.mass.sum()) * region.diameter),
        "dV/dz": checks.compare(subject.blf_gradient(t, region).to_dense(), fd_v, floor=1.0),
    }
    name, worst = max(results.items(), key=lambda kv: kv[1].error)
    tol = 1e-6 if isinstance(density, Uniform) else 1e-5
    return Outcome(ok=worst.error <= tol, value=worst.error,
                   detail=f"{name}: relative error {worst.error:.3g} at index {worst.worst} "
                          f"(analytic {worst.analytic:.6g}, finite differences {worst.fd:.6g})")


# ---- 3. input bounds ---------------------------------------------------------------------

def check_input_bounds(subject: Subject, scenario: Scenario) -> Outcome:
    ctl = subject.make_controller()
    validate = getattr(ctl, "validate", None)
    if callable(validate):
        validate(scenario)
    obs = observe(scenario, subject)
    u = np.asarray(ctl.inputs(obs), dtype=float)
    ratio = np.abs(u) / scenario.w_max
    k = int(np.argmax(ratio))
    return Outcome(ok=bool(np.all(ratio <= 1 + 1e-12)), value=float(ratio[k]),
                   detail=f"agent {k}: u={u[k]:.9g} rad/s, w_max={scenario.w_max[k]:.6g} ({ratio[k]:.6g} x)",
                   targets={"max |u| / w_max": float(ratio[k])})


# ---- 4. BLF invariance -------------------------------------------------------------------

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
def trajectory_cases(draw: st.DrawFn, *, max_agents: int = 5) -> TrajectoryCase:
    scenario = draw(st.one_of(S.scenarios(max_agents=max_agents), degenerate_scenarios(max_agents=max_agents)))
    return TrajectoryCase(scenario, draw(st.floats(0.05, 1.0)), draw(st.integers(10, 40)))


def check_blf_invariance(subject: Subject, case: TrajectoryCase) -> Outcome:
    s = case.scenario
    dt = case.dt_fraction * safe_dt(s)
    res = simulate(s, subject.make_controller(), dt=dt, duration=case.steps * dt)
    D = s.region.diameter
    slack_rel = float(np.nanmin(res.min_slack)) / s.region.inradius
    V0 = float(res.V[0])
    finite = np.isfinite(res.V)
    excess = float(np.max(res.V[finite] - V0 - res.V_tol[finite]))
    rise = float(np.max(res.V[finite]) - V0) / D  # the value: largest rise of V, in diameters
    v_ratio = float(np.max(res.V[finite]) / V0) if V0 > 1e-12 * D else float("nan")
    vdot = float(np.nanmax(res.V_dot)) if np.any(np.isfinite(res.V_dot)) else 0.0
    ok = (res.status.code == "completed" and excess <= 1e-9 * V0 + 1e-12 * D
          and vdot <= 1e-12 * max(V0, D) / dt)
    detail = (f"status {res.status}; smallest slack {slack_rel:.4g} x inradius; max V/V(0) {v_ratio:.6g}; "
              f"largest rise of V {rise:.3g} D; max V - V(0) - V_tol = {excess:.3g}; max V_dot {vdot:.3g}")
    targets = {"smallest slack / inradius (negated)": -slack_rel, "max (V(t) - V(0)) / D": rise}
    return Outcome(ok=ok, value=rise, detail=detail, targets=targets)


# ---- 5. distributedness ------------------------------------------------------------------

@st.composite
def perturbation_cases(draw: st.DrawFn) -> PerturbationCase:
    scenario = draw(S.scenarios(min_agents=6, max_agents=14))
    k = draw(st.integers(0, scenario.n - 1))
    moves = np.array(draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                   min_size=scenario.n, max_size=scenario.n)))
    return PerturbationCase(scenario, k, moves * draw(st.floats(1e-4, 2e-2)),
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
    u1 = np.asarray(ctl.inputs(obs), dtype=float)
    u2 = np.asarray(ctl.inputs(obs2), dtype=float)
    diff = float(np.max(np.abs(u2[k] - u1[k])))
    return Outcome(ok=diff <= 1e-12 * (1 + float(np.max(np.abs(u1[k])))), value=diff,
                   detail=f"agent {k}'s input changed by {diff:.3g} when agents {outside.tolist()} "
                          "outside its two-hop neighbourhood moved")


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
    if diff > 1e-12 * (1 + float(np.max(np.abs(u)))):
        problems.append(f"message-passing inputs differ from the centralised ones by {diff:.3g}")
    small = message_passing_inputs(obs, ctl, radius=cover * case.small_factor)
    silent = np.flatnonzero(small.certified & (np.abs(small.u - u) > 1e-12 * (1 + np.abs(u))))
    if silent.size:
        problems.append(f"with R={cover * case.small_factor:.6g} agents {silent.tolist()} erred silently")
    return Outcome(ok=not problems, value=diff, detail="; ".join(problems) or
                   f"R={cover:.6g}: inputs agree to {diff:.3g}; with R x {case.small_factor:.3g}, "
                   f"{small.uncertified.size} agents reported uncertified")


# ---- 6. baselines ------------------------------------------------------------------------

def check_lloyd_descent(subject: Subject, case: TrajectoryCase) -> Outcome:
    ctl = subject.make_controller()
    gain = float(getattr(ctl, "gain", 1.0))
    dt = case.dt_fraction / gain  # gain dt <= 1: a step is a convex combination of z and C
    res = simulate(case.scenario, ctl, dt=dt, duration=case.steps * dt)
    rise = float(np.max(np.diff(res.H)) / res.H[0]) if len(res.H) > 1 else 0.0
    ok = res.status.code == "completed" and rise <= 1e-9
    return Outcome(ok=ok, value=rise, detail=f"status {res.status}; largest rise of H {rise:.3g} x H(0)")


def check_unsaturated_descent(subject: Subject, scenario: Scenario) -> Outcome:
    ctl = subject.make_controller()
    obs = observe(scenario, subject)
    u = np.asarray(ctl.inputs(obs), dtype=float)
    zdot = scenario.v[:, None] * obs.heading * (1 - u / scenario.omega0)[:, None]
    dH = float(np.sum(coverage_cost_gradient(obs.tess) * zdot))
    scale = float(np.sum(np.abs(coverage_cost_gradient(obs.tess)) * np.abs(zdot))) + 1e-300
    return Outcome(ok=dH <= 1e-12 * scale, value=dH / scale, detail=f"continuous-time dH/dt = {dH:.6g}")


# ---- the registry ------------------------------------------------------------------------

def _unicycle(subject: Subject) -> bool:
    return subject.kind == "controller" and subject.agent() == "unicycle"


def _is_blf(subject: Subject) -> bool:
    return subject.kind == "controller" and isinstance(subject.make_controller(), BLFController)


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
    Property("input_bounds", "|u_k| <= w_max at every reachable state", "max |u| / w_max",
             S.scenarios(), check_input_bounds, _bounded, cost=0.3),
    Property("blf_invariance", "centres stay inside, V <= V(0) + V_tol, V_dot <= 0 at every sample "
             "(dt <= safe_dt)", "largest rise of V / D", trajectory_cases(), check_blf_invariance, _unicycle,
             cost=2.0),
    Property("distributedness", "u_k does not change when agents outside k's two-hop neighbourhood move",
             "largest change of u_k", perturbation_cases(), check_distributedness,
             lambda s: s.kind == "controller", cost=1.0),
    Property("message_passing", "inputs from agents that hear only within R equal the centralised ones "
             "when R covers the cells, and are reported otherwise", "largest difference",
             perturbation_cases(), check_message_passing, _is_blf, cost=4.0),
    Property("lloyd_descent", "Lloyd's H never increases (gain dt <= 1)", "largest rise of H / H(0)",
             trajectory_cases(), check_lloyd_descent,
             lambda s: s.kind == "controller" and s.agent() == "integrator", cost=1.0),
    Property("unsaturated_descent", "the predecessor's law (clipped or not) has dH/dt <= 0 in "
             "continuous time", "dH/dt / scale", S.scenarios(), check_unsaturated_descent,
             lambda s: _unicycle(s) and isinstance(s.make_controller(), UnsaturatedUnicycle), cost=0.3),
)}
