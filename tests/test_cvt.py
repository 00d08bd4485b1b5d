"""CVT refinement, the Hessian of H at a CVT, and the classification of final states."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_ctrl import (
    Region,
    VDescentIntegrator,
    blf_values,
    classify_state,
    cost_hessian,
    coverage_cost,
    coverage_cost_gradient,
    newton_cvt,
    random_points,
    simulate,
    tessellate,
)
from coverage_ctrl.analysis import checks
from coverage_ctrl.analysis.cvt import EIG_TOL
from coverage_ctrl.simulation import scenarios

from _helpers import gaussian_mixture_for, make_region

SQUARE = Region.rectangle(0, 0, 1, 1)


def _lloyd(z, region, density=None, iterations=80):
    for _ in range(iterations):
        z = np.array(tessellate(z, region, density).centroid)
    return z


def _fd_hessian(z, region, density=None):
    """Central differences of the analytic gradient 2 M (z - C): the full Hessian, dM terms included."""
    n = len(z)
    fd = checks.fd_jacobian(lambda t: coverage_cost_gradient(t), z, region, density)  # (N, 2, N, 2)
    return fd.reshape(2 * n, 2 * n)


@pytest.mark.parametrize(("name", "n", "gmm"), [("pentagon", 5, False), ("rectangle", 7, False),
                                                ("thin_skewed", 3, False), ("pentagon", 4, True)])
def test_cost_hessian_at_a_cvt_matches_finite_differences_of_the_gradient(name, n, gmm):
    region = make_region(name)
    density = gaussian_mixture_for(region) if gmm else None
    z0 = random_points(region, n, seed=3, margin=0.02 * region.inradius)
    zs, _, ok = newton_cvt(_lloyd(z0, region, density), region, density)
    assert ok
    t = tessellate(zs, region, density)
    fd = _fd_hessian(zs, region, density)
    err = checks.compare(cost_hessian(t), fd).error
    assert err < (1e-5 if gmm else 1e-7), err
    # Away from a CVT the formula misses 2 (z - C) dM/dz^T: the same comparison must then fail.
    zoff = zs + 0.05 * np.sqrt(region.area / n) * np.random.default_rng(0).normal(size=zs.shape)
    assert checks.compare(cost_hessian(tessellate(zoff, region, density)), _fd_hessian(zoff, region, density)
                          ).error > 10 * err


def test_the_diagonal_split_of_a_square_is_a_saddle_of_H_with_V_zero():
    rep = classify_state([(0.34, 0.66), (0.66, 0.34)], SQUARE)
    assert rep.kind == "saddle CVT" and rep.negative_modes == 1
    t = tessellate(rep.z, SQUARE)
    assert np.allclose(rep.z, [(1 / 3, 2 / 3), (2 / 3, 1 / 3)], atol=1e-9)
    assert blf_values(t, SQUARE).sum() < 1e-20  # V = 0 at the saddle
    # Independent check: H falls along the eigenvector of the negative eigenvalue ...
    w, vecs = np.linalg.eigh(cost_hessian(t))
    d = vecs[:, 0].reshape(2, 2)
    h0 = coverage_cost(t)
    for h in (1e-3, 1e-2):
        assert coverage_cost(tessellate(rep.z + h * d, SQUARE)) < h0 - 0.1 * abs(w[0]) * h**2 / 2
    # ... and the vertical split, a minimum, has lower H.
    assert classify_state([(0.25, 0.5), (0.75, 0.5)], SQUARE).H < rep.H


def test_a_local_minimum_rises_in_every_direction():
    region = make_region("pentagon")
    z = _lloyd(random_points(region, 6, seed=1, margin=20.0), region, iterations=300)
    rep = classify_state(z, region)
    assert rep.kind == "local-minimum CVT" and rep.eigenvalues[0] > EIG_TOL
    rng = np.random.default_rng(5)
    h0 = rep.H
    for _ in range(5):
        d = rng.normal(size=z.shape)
        d *= 0.5 / np.linalg.norm(d)
        assert coverage_cost(tessellate(rep.z + d, region)) > h0


def test_states_far_from_any_cvt_are_not_converged_never_an_error():
    # clustered in a corner; one agent 1e-9 from a wall; two agents 1e-7 apart
    for z in ([(0.1, 0.1), (0.2, 0.1), (0.15, 0.2)], [(0.5, 1e-9), (0.5, 0.7)],
              [(0.5, 0.5), (0.5, 0.5 + 1e-7), (0.2, 0.8)]):
        rep = classify_state(z, SQUARE)
        assert rep.kind == "not converged" and rep.z is None and rep.eigenvalues.size == 0
        assert rep.residual > 0.1


def test_newton_refuses_bad_input_and_reports_failure():
    with pytest.raises(ValueError, match="shape"):
        newton_cvt([1.0, 2.0], SQUARE)
    with pytest.raises(ValueError, match="tol"):
        newton_cvt([(0.5, 0.5)], SQUARE, tol=0.0)
    with pytest.raises(ValueError, match="near"):
        classify_state([(0.5, 0.5)], SQUARE, near=-1.0)
    _, it, ok = newton_cvt([(0.5, 1.5)], SQUARE)  # outside: no step, no exception
    assert not ok and it == 0
    _, it, ok = newton_cvt([(0.3, 0.4), (0.7, 0.6)], SQUARE, max_iter=0)
    assert not ok


def test_a_cvt_beyond_near_is_not_counted():
    z = np.array([(0.25, 0.52), (0.75, 0.48)])  # about 0.028 cell sizes from the minimum
    assert classify_state(z, SQUARE, near=0.5).kind == "local-minimum CVT"
    rep = classify_state(z, SQUARE, near=0.02)
    assert rep.kind == "not converged"


def test_v_descent_lowers_V_and_validates_its_gain():
    s = scenarios.paper()
    res = simulate(s, VDescentIntegrator(gain=200.0, max_speed=20.0), dt=0.05, duration=20.0)
    assert res.ok and res.agent == "integrator"
    assert res.V[-1] < 0.2 * res.V[0]
    assert np.all(np.linalg.norm(res.u[:-1], axis=2) <= 20.0 * (1 + 1e-12))
    with pytest.raises(ValueError, match="gain"):
        VDescentIntegrator(gain=0.0)
    with pytest.raises(ValueError, match="max_speed"):
        VDescentIntegrator(gain=1.0, max_speed=-1.0)


def test_newton_from_two_nearly_coincident_agents_finds_the_split():
    # 2e-6 apart at the centre: I - J is far from the CVT's and a full step overshoots; the
    # backtracking must still reach the vertical split (the geometry's answer), not raise.
    rep = classify_state([(0.5 - 1e-6, 0.5), (0.5 + 1e-6, 0.5)], SQUARE, near=10.0)
    assert rep.kind == "local-minimum CVT"
    assert np.allclose(rep.z, [(0.25, 0.5), (0.75, 0.5)], atol=1e-9)
