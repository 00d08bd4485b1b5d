"""Differential property: the compiled clip kernel (:mod:`coverage_ctrl.cellclip`) against the
numpy reference (``tessellate`` + ``centroid_jacobian`` + ``blf_gradient``) on the same states,
ordinary and near-degenerate, to 1e-12 relative.

"Relative" is to each quantity's own scale (the region's mass, its diameter ``D``, the largest
Jacobian block, the largest BLF gradient term), times ``max(1, |offset| / D)``: coordinates at an
offset are themselves rounded to ``eps |offset|``, which both paths inherit. To that is added the
first-order effect of rounding the input, ``8 eps |z|`` times the quantity's sensitivity (the
centroid's, ``max |J|``; the Jacobian's, ``max |J| / d_min`` with ``d_min`` the closest two agents;
the gradient's, that plus ``2 / s_min``, the barrier's ``1 / s^2`` near a wall), and for the
Jacobian the blocks of the edges the reference drops as point contacts (``EDGE_RTOL``): for an ordinary state it is below 1e-15 and the bound is the 1e-12; for
agents 4e-8 apart on a line it is what lets two correct computations differ (found: a centroid
1.8e-11 D apart, the centroid Jacobian there being 1e7). A state the kernel refuses (agents closer
than ``SEPARATION_RTOL D``) goes to the reference in the engine; the property checks that a refusal
happens only for that reason.
"""

from __future__ import annotations

import numpy as np
from hypothesis import example, given

from coverage_ctrl import EDGE_RTOL, AgentError, Region, blf_gradient, centroid_jacobian, tessellate
from coverage_ctrl.cellclip import CLIP_MAX_AGENTS, SEPARATION_RTOL, clip_cells
from coverage_ctrl.verification.geometry import GeometryCase, degenerate_geometry_cases, geometry_cases

RTOL = 1e-12


def _scale(region: Region) -> float:
    return max(1.0, float(np.abs(region.vertices).max()) / region.diameter)


def _agree(case: GeometryCase) -> None:
    region, z = case.region, case.points
    try:
        ref = tessellate(z, region)
    except AgentError:
        return  # the reference refuses the state: the engine hands it the reference's verdict
    jac = centroid_jacobian(ref)
    g_ref = blf_gradient(ref, region, jacobian=jac).total()
    try:
        got = clip_cells(z, region)
    except AgentError as exc:
        gaps = np.where(np.eye(len(z), dtype=bool), np.inf, np.linalg.norm(z[:, None] - z[None], axis=2))
        assert "closer than SEPARATION_RTOL" in str(exc) and gaps.min() <= SEPARATION_RTOL * region.diameter * 1.01, (
            f"the kernel refused a state it should take: {exc}; smallest gap {gaps.min() / region.diameter:.3g} D")
        return
    tol = RTOL * _scale(region)
    D, mass = region.diameter, region.area
    J = jac.to_dense()
    s = region.slack(z)
    beta = (1.0 / s).sum(1)
    e = z - ref.centroid
    g_scale = float(np.max(beta * D * (1.0 + np.abs(J).max()) + (e**2).sum(1) * ((1.0 / s**2).sum(1))))
    j_scale = max(1.0, float(np.abs(J).max()))
    gaps = np.where(np.eye(len(z), dtype=bool), np.inf, np.linalg.norm(z[:, None] - z[None], axis=2))
    d_min = min(D, float(gaps.min()))
    rounding = 8 * np.finfo(float).eps * max(float(np.abs(region.vertices).max()), float(np.abs(z).max()))
    # the reference drops shared edges shorter than EDGE_RTOL D (point contacts) and with them their
    # Jacobian blocks, at most phi L D^2 / (M d) each (found: four agents 1.25e-10 off co-circular, the
    # reference's J 8e-11 from a 50-digit one, the kernel's 2.5e-16)
    dropped = EDGE_RTOL * D**3 / (float(ref.mass.min()) * d_min)
    checks = {  # name: (disagreement, scale, sensitivity to the input per unit length, reference's own budget)
        "mass": (np.abs(got.mass[0] - ref.mass).max(), mass, D / mass, 0.0),
        "centroid": (np.abs(got.centroid[0] - ref.centroid).max(), D, j_scale / D, 0.0),
        "cost": (np.abs(got.cost[0] - ref.cost).max(), mass * D * D, 1.0 / D, 0.0),
        "jacobian": (np.abs(got.jacobian[0] - J).max(), j_scale, j_scale / d_min, dropped),
        "g": (np.abs(got.g[0] - g_ref).max(), g_scale, j_scale / d_min + 2.0 / float(s.min()),
              float(beta.max()) * D * dropped),
    }
    bad = {k: f"{err / scale:.3g} (allowed {tol + rounding * sens + budget / scale:.3g})"
           for k, (err, scale, sens, budget) in checks.items()
           if not err <= (tol + rounding * sens) * scale + budget}
    assert not bad, (f"clip kernel and reference disagree (relative): {bad}; {case.describe()}; exactly: "
                     f"A={region.A.tolist()}, b={region.b.tolist()}, z={z.tolist()}")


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
#: Agents within 1e-9 of a wall, far from the origin.
HUGGING_FAR = GeometryCase(Region.rectangle(1e6, 1e6, 1e6 + 2, 1e6 + 1),
                           np.array([[1e6 + 0.5, 1e6 + 1e-9], [1e6 + 1.5, 1e6 + 1e-9], [1e6 + 1.0, 1e6 + 0.5]]))


@given(geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=False))
@example(COLLINEAR)
@example(COCIRCULAR)
@example(HUGGING_FAR)
@example(NEAR_COCIRCULAR)
def test_clip_kernel_matches_the_reference(case):
    _agree(case)


@given(degenerate_geometry_cases(max_agents=CLIP_MAX_AGENTS, mixture=False))
def test_clip_kernel_matches_the_reference_near_degeneracy(case):
    _agree(case)
