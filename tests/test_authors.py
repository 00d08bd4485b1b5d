"""The authors' published law (``blf-authors``), their wall normalisation, forward Euler, and capped Lloyd.

The trajectory test re-implements the authors' per-step computation from the formulas in
``NOTES.md`` ("The authors' published implementation"), on top of ``tessellate`` and
``centroid_jacobian`` only: none of ``blf_gradient``, ``barrier_rows``, ``AuthorsBLF`` or the
simulator's Euler step is used to compute the expected values.
"""

import numpy as np
import pytest

from coverage_ctrl import (
    AuthorsBLF,
    BLFController,
    CappedLloyd,
    Region,
    Scenario,
    blf_gradient,
    blf_values,
    centroid_jacobian,
    scenarios,
    simulate,
    tessellate,
)
from coverage_ctrl.analysis import claims as C
from coverage_ctrl.control.declared import Claim


def _authors_step(pose, region, v, w0, gamma_rel, eps, dt):
    """One step of the authors' code, written from NOTES.md: centres, rows, gradient, law, Euler."""
    x, y, th = pose[:, 0], pose[:, 1], pose[:, 2]
    z = np.column_stack([x - (v / w0) * np.sin(th), y + (v / w0) * np.cos(th)])
    t = tessellate(z, region)
    J = centroid_jacobian(t).to_dense()  # J[i, k] = dC_i/dz_k, numerator layout
    n_unit, d = region.A, region.b  # <n_j, q> <= d_j, unit normals
    norm = np.sqrt(1.0 + d**2)
    a, b = n_unit / norm[:, None], d / norm
    h = b[None, :] - z @ a.T  # (N, m)
    e = z - t.centroid
    inv = (1.0 / h).sum(axis=1)
    n = len(z)
    g = np.zeros((n, 2))
    for k in range(n):
        own = sum(((np.eye(2) - J[k, k]).T @ e[k] + a[j] * (e[k] @ e[k]) / (2 * h[k, j])) / h[k, j]
                  for j in range(len(b)))
        g[k] = own
        for i in range(n):
            if i != k and np.any(J[i, k] != 0):
                g[k] += -J[i, k].T @ e[i] * inv[i]
    xk = np.einsum("ij,ij->i", g, np.column_stack([np.cos(th), np.sin(th)]))
    u = w0 + gamma_rel * w0 * xk / (np.abs(xk) + eps)
    new = np.column_stack([x + dt * v * np.cos(th), y + dt * v * np.sin(th), th + dt * u])
    return new, u, 0.5 * (e**2).sum(axis=1) * inv


def test_authors_law_reproduces_their_case_1_step_for_step():
    s = scenarios.authors_case(1)
    steps, dt = 60, 0.01
    res = simulate(s, AuthorsBLF(), dt=dt, duration=steps * dt, integrator="euler")
    assert res.engine == "reference" and res.integrator == "euler" and res.barrier == "authors"
    pose = np.array(s.pose0)
    for i in range(steps):
        new, u, Vk = _authors_step(pose, s.region, 40.0, 0.8, 1.0, 2.0, dt)
        np.testing.assert_allclose(res.pose[i], pose, rtol=0, atol=1e-9 * 800)
        np.testing.assert_allclose(res.u[i], u, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res.V_k[i], Vk, rtol=1e-10)
        pose = new
    np.testing.assert_allclose(res.pose[steps], pose, rtol=0, atol=1e-9 * 800)
    assert np.abs(res.u).max() > 0.81  # the law did turn the robots


def test_the_authors_barrier_gradient_matches_finite_differences():
    region = Region.rectangle(0, 0, 800, 600)
    rng = np.random.default_rng(3)
    z = rng.uniform([40, 40], [760, 560], (7, 2))
    t = tessellate(z, region)
    g = blf_gradient(t, region, barrier="authors").to_dense()  # g[i, k] = dV_i/dz_k
    h = 1e-4
    for k in range(len(z)):
        for c in range(2):
            zp, zm = z.copy(), z.copy()
            zp[k, c] += h
            zm[k, c] -= h
            fd = (blf_values(tessellate(zp, region), region, "authors")
                  - blf_values(tessellate(zm, region), region, "authors")) / (2 * h)
            np.testing.assert_allclose(g[:, k, c], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())
    # and it is not the unit barrier's: the walls x = 800 and y = 600 weigh about 1/800 and 1/600
    assert not np.allclose(blf_values(t, region, "authors"), blf_values(t, region))


def _shifted(s, offset):
    region = Region.from_vertices(s.region.vertices + offset)
    pose = np.array(s.pose0)
    pose[:, :2] += offset
    return Scenario(region, pose, s.v, s.omega0, s.w_max, name=s.name + "-shifted", dt=s.dt, duration=s.duration)


def test_the_authors_law_depends_on_the_origin_and_the_papers_does_not():
    s = scenarios.authors_case(2)
    moved = _shifted(s, np.array([1000.0, -500.0]))
    for ctl, same in ((AuthorsBLF(), False), (BLFController(switching="sigmoid", eps=2.0), True)):
        a = simulate(s, ctl, dt=0.01, duration=3.0, engine="reference")
        b = simulate(moved, ctl, dt=0.01, duration=3.0, engine="reference")
        gap = float(np.abs(a.z[-1] - (b.z[-1] - [1000.0, -500.0])).max())
        assert (gap < 1e-6) == same, (ctl.name, gap)


def test_euler_is_an_option_and_exact_arcs_stay_the_default():
    s = scenarios.authors_case(3)
    exact = simulate(s, AuthorsBLF(), dt=0.01, duration=1.0)
    euler = simulate(s, AuthorsBLF(), dt=0.01, duration=1.0, integrator="euler")
    assert exact.integrator == "exact" and euler.integrator == "euler"
    assert not np.allclose(exact.pose, euler.pose)
    with pytest.raises(ValueError, match="integrator must be one of"):
        simulate(s, AuthorsBLF(), dt=0.01, duration=1.0, integrator="rk4")


def test_the_authors_law_declares_their_bound_and_keeps_it():
    s = scenarios.authors_case(1)
    res = simulate(s, AuthorsBLF(), dt=0.01, duration=5.0, integrator="euler")
    assert Claim.INPUT_BOUND in res.claims
    np.testing.assert_allclose(res.input_limit, 1.6)
    r = C.input_bound(res)
    assert r.ok and 0.5 < r.value < 1
    with pytest.raises(ValueError, match="gamma_rel must be a finite number > 0"):
        AuthorsBLF(gamma_rel=0.0)


def test_capped_lloyd_moves_each_agent_by_the_smaller_of_its_distance_and_v_max_dt():
    s = scenarios.paper()
    dt, v_max = 0.5, 12.0
    res = simulate(s, CappedLloyd(v_max), dt=dt, duration=10 * dt)
    for i in range(10):
        d = res.centroid[i] - res.z[i]
        dist = np.linalg.norm(d, axis=1)
        step = np.minimum(dist, v_max * dt)
        np.testing.assert_allclose(res.z[i + 1], res.z[i] + d * (step / dist)[:, None], rtol=0, atol=1e-9)
    assert C.input_bound(res).ok and C.lloyd_descent(res).ok and C.state_constraint(res).ok
    slow = simulate(s, CappedLloyd(1e3), dt=dt, duration=dt)  # uncapped: one step lands on the centroid
    np.testing.assert_allclose(slow.z[1], slow.centroid[0], atol=1e-9)
    with pytest.raises(ValueError, match="needs the step"):
        from coverage_ctrl import Observation
        CappedLloyd(1.0).inputs(Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region)))
