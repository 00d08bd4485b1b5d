"""Geometry claims: the partition (cells against shapely and the exact rational clip) and the
analytic derivatives (``dC/dz``, ``dH/dz``, ``dV/dz`` against finite differences), with their
case type :class:`GeometryCase`, its strategies and the two :class:`~.core.Property` objects.

Tolerances (all relative):

* partition: :data:`PARTITION_RTOL` ``= 1e-8`` of the region's area / diameter (uniform
  density, exact formulas on both sides). A mixture is integrated with a degree-16 rule
  refined 3 times on our cells and a degree-20 rule refined 3 times on shapely's; the
  tolerance is ``max(PARTITION_RTOL, 10 q)`` with ``q`` the change of our masses and
  centroids between refinements 2 and 3 (an estimate of the quadrature error). The
  property checks the partition, not the quadrature (whose convergence
  ``tests/test_density.py`` measures). Hypothesis found bumps that a fixed tolerance cannot
  cover: 1.3e-6 at the default degree 10, 2.5e-7 at degree 16 twice refined;
* finite differences: :data:`FD_RTOL` ``= 1e-6`` (uniform) and :data:`FD_RTOL_MIXTURE`
  ``= 1e-5`` (mixtures), against a fourth-order stencil with ``h = 1e-5 D``, relative to
  ``max(max |fd|, natural scale)`` (1 for the dimensionless ``dC/dz`` and ``dV/dz``,
  ``M D`` for ``dH/dz``), since at a CVT the true gradients vanish. A mixture is
  integrated with a degree-16, twice-refined rule here: the analytic formulas
  differentiate the exact integrals, and a coarse rule's error moves with the fan apex
  ``z_i`` (measured: 1e-4 for one agent at degree 10). Examples whose Voronoi topology
  changes within the stencil, or with an agent closer than ``100 h`` to the boundary, are
  rejected: the function is only piecewise smooth there.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from numpy.typing import NDArray

from ..analysis import checks
from ..control.blf import blf_values, coverage_cost, coverage_cost_gradient
from ..geometry.density import Density, Uniform
from ..geometry.exact import exact_cell
from ..geometry.quadrature import triangle_rule
from ..geometry.region import Region
from ..geometry.tessellation import Tessellation
from . import strategies as S
from ._strategy_args import check_integer, check_number, check_type, validated
from .core import Outcome, Property, Subject, format_array, is_math
from .degenerate import degenerate_configurations, skewed_regions

__all__ = [
    "FD_RTOL",
    "FD_RTOL_MIXTURE",
    "FINITE_DIFFERENCES",
    "PARTITION",
    "PARTITION_RTOL",
    "GeometryCase",
    "centroid_allowance",
    "check_finite_differences",
    "check_partition",
    "degenerate_geometry_cases",
    "geometry_cases",
]

#: Partition: worst discrepancy of masses, centroids and cell shapes (relative to the region's
#: mass, diameter and area) for a uniform density; the floor of the mixtures' tolerance.
PARTITION_RTOL = 1e-8
#: Finite differences: worst relative error of the analytic derivatives, uniform density.
FD_RTOL = 1e-6
#: ... and for a Gaussian mixture (integrated with a degree-16, twice-refined rule).
FD_RTOL_MIXTURE = 1e-5


@dataclass(frozen=True, eq=False)
class GeometryCase:
    """A region, agents inside it and a density.

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> case = GeometryCase(Region.rectangle(0, 0, 2, 1), np.array([[0.4, 0.5], [1.5, 0.5]]))
    >>> len(case.points), case.density, case.describe().startswith("region vertices=")
    (2, Uniform(value=1.0, degree=None, refine=0), True)
    """

    region: Region
    points: NDArray[np.float64]
    density: Density = field(default_factory=Uniform)

    def describe(self) -> str:
        """A reproducible description (for counterexample reports)."""
        return (f"region vertices={format_array(self.region.vertices)}, points={format_array(self.points)}, "
                f"density={self.density!r}")


# ---- strategies ----------------------------------------------------------------------------

def _geometry_args(*, max_agents: int, mixture: bool) -> None:
    check_integer("max_agents", max_agents, min_value=1)
    check_type("mixture", mixture, bool)


def _degenerate_geometry_args(*, max_agents: int, mixture: bool, max_offset: float, max_aspect: float) -> None:
    check_integer("max_agents", max_agents, min_value=1, max_value=10_000)
    check_type("mixture", mixture, bool)
    check_number("max_offset", max_offset, min_value=0.0, max_value=1e12)
    check_number("max_aspect", max_aspect, min_value=1.0, max_value=1e8)


@validated(_geometry_args)
@st.composite
def geometry_cases(draw: st.DrawFn, *, max_agents: int = 15, mixture: bool = True) -> GeometryCase:
    """A convex region (:func:`~.strategies.convex_regions`), 1 to ``max_agents`` agents inside
    (:func:`~.strategies.agent_configurations`) and a density (uniform, or a Gaussian mixture
    when ``mixture``). Shrinks towards one agent in a region of unit scale near the origin.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = geometry_cases(max_agents=3, mixture=False).example()
    >>> isinstance(case, GeometryCase), 1 <= len(case.points) <= 3, isinstance(case.density, Uniform)
    (True, True, True)
    >>> bool(np.all(case.region.contains(case.points)))
    True
    """
    region = draw(S.convex_regions())
    z = draw(S.agent_configurations(region, max_agents=max_agents))
    return GeometryCase(region, z, draw(S.densities(region, allow_mixture=mixture)))


@validated(_degenerate_geometry_args)
@st.composite
def degenerate_geometry_cases(draw: st.DrawFn, *, max_agents: int = 24, mixture: bool = True,
                              max_offset: float = 1e8, max_aspect: float = 1e4) -> GeometryCase:
    """A :class:`GeometryCase` with near-degenerate agents (:func:`~.degenerate.degenerate_configurations`)
    in an ordinary or a skewed, far-offset region; mostly uniform densities (one in four a
    mixture, when ``mixture``). Shrinks towards an ordinary convex region and the first
    pattern (agents lined up).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # .example() is meant for interactive use
    ...     case = degenerate_geometry_cases(max_agents=3, mixture=False).example()
    >>> isinstance(case, GeometryCase), 1 <= len(case.points) <= 3, isinstance(case.density, Uniform)
    (True, True, True)
    >>> bool(np.all(case.region.contains(case.points)))
    True
    """
    region = draw(st.one_of(S.convex_regions(), skewed_regions(max_aspect=max_aspect, max_offset=max_offset)))
    z = draw(degenerate_configurations(region, max_agents=max_agents))
    density = draw(S.densities(region)) if mixture and draw(st.integers(0, 3)) == 0 else Uniform()
    return GeometryCase(region, z, density)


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


def _reference_cells(z: np.ndarray, region: Region, whole: Any, t: Tessellation, origin: np.ndarray) -> list[Any]:
    """shapely's Voronoi cells of ``z`` clipped to ``whole`` (local frame); the exact rational clip where
    GEOS returns no polygon, our own cells where it gives up altogether (compared with the exact clip)."""
    import shapely

    zl = z - origin
    if len(z) == 1:
        ref = [whole]
    else:
        try:
            vor = shapely.voronoi_polygons(shapely.MultiPoint(zl), extend_to=whole, ordered=True)
            ref = [shapely.intersection(c, whole) for c in vor.geoms]
        except shapely.errors.GEOSException:  # GEOS gave up (seen on near-degenerate input): no reference
            ref = [shapely.Polygon(c - origin) if len(c) >= 3 else shapely.Point() for c in t.cells]
            # (compared with the exact clip below)
    for i, r in enumerate(ref):  # GEOS can return a collection for a cell (found: 11 co-circular agents)
        if r.geom_type != "Polygon":
            exact = np.array([(float(x), float(y)) for x, y in exact_cell(z, region, i)])
            ref[i] = shapely.Polygon(exact - origin)
    return ref


def _membership_problems(t: Tessellation, cells: np.ndarray, zl: np.ndarray, origin: np.ndarray,
                         reach: float) -> list[tuple[float, str]]:
    """Each agent and each centroid within ``reach`` of its own cell (local frame).

    A distance, not a buffer: rounding the vertices of a thin cell to the spacing at its offset can
    make it self-intersecting, and GEOS buffers an invalid polygon into a fragment (found: a cell
    1e-8 D wide 7e10 from the origin). A cell rounded to fewer than 3 vertices (empty) is skipped:
    the caller has checked that its reference cell is that thin too."""
    import shapely

    valid = shapely.make_valid(cells)
    shown = ~shapely.is_empty(cells)
    problems: list[tuple[float, str]] = []
    for i in np.flatnonzero(~(shapely.distance(valid, shapely.points(zl)) <= reach) & shown):
        problems.append((np.inf, f"agent {i} is not in its own cell"))
    for i in np.flatnonzero(~(shapely.distance(valid, shapely.points(t.centroid - origin)) <= reach) & shown):
        problems.append((np.inf, f"centroid {i} is not in its cell"))
    return problems


def _neighbour_problems(t: Tessellation, ref_arr: np.ndarray, z: np.ndarray,
                        region: Region) -> list[tuple[float, str]]:
    """Our neighbour pairs against the edges the reference cells share (the exact cells arbitrate)."""
    import shapely

    D, n = region.diameter, len(z)
    problems: list[tuple[float, str]] = []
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
    return problems


def centroid_allowance(cells: Any, floor: float) -> NDArray[np.float64]:
    """What rounding each vertex of a cell by ``floor`` costs its centroid: ``floor max(1, P^2 /
    (16 A))`` for a cell (shapely polygons, shape (N,)) of perimeter ``P`` and area ``A``.

    ``floor`` for a square cell; ``1e-6 D`` for a strip ``2e-12 D`` wide and ``1 D`` long, whose
    exact cell rounded to floats is already that far off (the accuracy contract of
    :mod:`coverage_ctrl.geometry.tessellation`).

    Examples
    --------
    >>> import shapely
    >>> square, strip = shapely.box(0, 0, 1, 1), shapely.box(0, 0, 1, 1e-6)
    >>> centroid_allowance(np.array([square, strip]), 1e-16)   # floor (1 + 1e-6)^2 / (4e-6) for the strip
    array([1.000000e-16, 2.500005e-11])
    """
    import shapely

    area = shapely.area(cells)
    with np.errstate(divide="ignore", invalid="ignore"):
        thin = np.where(area > 0, shapely.length(cells) ** 2 / (16 * area), 1.0)
    return floor * np.maximum(1.0, thin)


def check_partition(subject: Subject, case: GeometryCase) -> Outcome:
    """Cells against shapely, in the region's local frame (``origin = region.center``).

    shapely works on the caller's coordinates; far from the origin its Voronoi cells lose
    what rounding of the offset costs, so the reference is built from ``z - origin`` and
    ``vertices - origin`` (exact shifts when the offset dominates) and our results are
    shifted the same way. Positions are compared to ``1e-8 D`` plus four floating-point
    spacings of the largest coordinate: what representing them at the offset costs; a centroid
    to that times ``max(1, P^2 / (16 A))`` of its reference cell, what rounding a thin cell's
    vertices costs its centroid (see :mod:`coverage_ctrl.geometry.tessellation`).

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> case = GeometryCase(Region.rectangle(0, 0, 2, 1), np.array([[0.4, 0.5], [1.5, 0.5]]))
    >>> out = check_partition(Subject("core math"), case)
    >>> out.ok, bool(out.value < 1e-12), out.detail
    (True, True, 'cell masses sum to 2, region mass 2')
    """
    import shapely

    region, z, density = case.region, case.points, case.density
    origin = region.center
    if isinstance(density, Uniform):
        tol = PARTITION_RTOL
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
        tol = max(PARTITION_RTOL, 10 * q)
    zl = z - origin
    floor = 4 * float(np.spacing(np.abs(region.vertices).max()))  # what representing a point there costs
    ref = _reference_cells(z, region, whole, t, origin)
    problems: list[tuple[float, str]] = []
    tiling = abs(float(np.sum(t.mass)) - total) / total
    problems.append((tiling, f"cell masses sum to {np.sum(t.mass):.12g}, region mass {total:.12g}"))
    D, n = region.diameter, len(z)
    ref_arr = np.asarray(ref, dtype=object)
    # far from the origin a cell narrower than the coordinates' spacing can round to fewer than 3
    # vertices (found: agents one spacing apart at 3e7): no shape to compare, only if the reference
    # cell is that thin too; its mass and centroid (computed before the shift) are still compared
    cells = np.asarray([shapely.Polygon(c - origin) if len(c) >= 3 else shapely.Polygon() for c in t.cells],
                       dtype=object)
    collapsed = shapely.is_empty(cells)
    for i in np.flatnonzero(collapsed & ~(shapely.area(ref_arr) <= shapely.length(ref_arr) * floor)):
        problems.append((np.inf, f"cell {i} has fewer than 3 vertices, but its reference cell has area "
                                 f"{shapely.area(ref_arr[i]):.3g}"))
    try:
        with np.errstate(invalid="ignore"):  # GEOS can fail on slivers (found: coordinates ~1e-131)
            sym = shapely.area(shapely.symmetric_difference(cells, ref_arr)) / region.area
    except shapely.errors.GEOSException:  # "side location conflict" on near-degenerate cells: no evidence
        sym = np.full(n, np.nan)
    # Cell vertices are returned in the caller's coordinates: far from the origin each is rounded to
    # the spacing there, which moves a cell's area by up to its perimeter times that (masses and
    # centroids are computed before the shift and are not affected).
    rounding = shapely.length(cells) * floor / region.area
    sym = np.where(collapsed, np.nan, np.maximum(0.0, sym - rounding))
    if isinstance(density, Uniform):  # vectorised: exact polygon moments on both sides
        m_ref = density.value * shapely.area(ref_arr)
        c_ref = shapely.get_coordinates(shapely.centroid(ref_arr))
    else:
        moments = [_polygon_moments(r, density, origin) for r in ref]
        m_ref, c_ref = np.array([m for m, _ in moments]), np.array([c for _, c in moments])
    merr, allow = np.abs(t.mass - m_ref) / total, centroid_allowance(ref_arr, floor)
    cerr = np.maximum(0.0, np.linalg.norm(t.centroid - origin - c_ref, axis=1) - allow) / D
    what = np.full(n, "shapely", dtype=object)
    for i in np.flatnonzero(np.fmax(merr, np.fmax(cerr, np.nan_to_num(sym))) > tol):
        # GEOS is not exact either: the exact rational clip of the same float inputs arbitrates
        area, c_ex = checks.exact_cell_moments(z, region, int(i))
        if abs(float(shapely.area(cells[i])) - area) / region.area <= tol + rounding[i]:
            sym[i] = np.nan  # our cell has the exact cell's area: shapely's shape is the odd one out
        if isinstance(density, Uniform):
            m_ref[i], c_ref[i], what[i] = density.value * area, c_ex - origin, "the exact rational clip"
            cerr[i] = max(0.0, float(np.linalg.norm(t.centroid[i] - c_ex)) - allow[i]) / D
        else:  # the density integrated over the exact cell (found: GEOS gave agent 7 of 8 co-circular
            # agents its neighbour's cell, and with it a Gaussian bump's mass 0.25 against our 0.0077)
            exact = np.array([(float(x), float(y)) for x, y in exact_cell(z, region, int(i))])
            m_ref[i], c_ref[i] = _polygon_moments(shapely.Polygon(exact - origin), density, origin)
            what[i] = "the exact rational clip, integrated"
            cerr[i] = max(0.0, float(np.linalg.norm(t.centroid[i] - origin - c_ref[i])) - allow[i]) / D
        merr[i] = abs(t.mass[i] - m_ref[i]) / total
    for i in range(n):
        if np.isfinite(sym[i]):  # a failed reference is no evidence; mass and centroid are still compared
            problems.append((float(sym[i]), f"cell {i} differs from shapely's by area {sym[i]:.3g} of the region"))
        problems.append((float(merr[i]), f"mass of cell {i}: {t.mass[i]:.12g} vs {m_ref[i]:.12g} ({what[i]})"))
        problems.append((float(cerr[i]), f"centroid of cell {i}: {t.centroid[i]} vs {c_ref[i] + origin} "
                                         f"({what[i]}; {cerr[i]:.3g} D)"))
    # ours: whether they are the right cells is checked above
    problems += _membership_problems(t, cells, zl, origin, 1e-9 * D + floor)
    problems += _neighbour_problems(t, ref_arr, z, region)
    value, detail = max(problems, key=lambda p: p[0])
    return Outcome(ok=value <= tol, value=float(value), detail=detail)


# ---- 2. finite differences ---------------------------------------------------------------

def check_finite_differences(subject: Subject, case: GeometryCase) -> Outcome:
    """Analytic ``dC/dz``, ``dH/dz`` and ``dV/dz`` against converged central differences (see the
    module docstring for the tolerances and the examples rejected).

    Examples
    --------
    >>> from coverage_ctrl import Region
    >>> case = GeometryCase(Region.rectangle(0, 0, 2, 1), np.array([[0.4, 0.5], [1.5, 0.5]]))
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")   # hypothesis.assume outside a test
    ...     out = check_finite_differences(Subject("core math"), case)
    >>> out.ok, bool(out.value < 1e-8), out.detail.startswith("dC/dz: relative error")
    (True, True, True)
    """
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
    tol = FD_RTOL if isinstance(density, Uniform) else FD_RTOL_MIXTURE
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


# ---- the properties ----------------------------------------------------------------------

PARTITION = Property(
    "partition", "cells tile the region, agents and centroids lie in their own cells, "
    "neighbours share edges, cells agree with shapely", "worst relative discrepancy",
    st.one_of(geometry_cases(), degenerate_geometry_cases()), check_partition, is_math, cost=1.0)
FINITE_DIFFERENCES = Property(
    "finite_differences", "analytic dC/dz, dH/dz, dV/dz agree with central differences", "worst relative error",
    st.one_of(geometry_cases(max_agents=6), degenerate_geometry_cases(max_agents=8, max_offset=1e3)),
    check_finite_differences, is_math, cost=3.0)
