import numpy as np
import pytest

from coverage_ctrl import integrator_step, poses_from_centers, unicycle_step, virtual_centers


def test_step_matches_the_closed_form_arc():
    rng = np.random.default_rng(0)
    pose = np.column_stack([rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50), rng.uniform(-np.pi, np.pi, 50)])
    v = rng.uniform(0.1, 3, 50)
    u = rng.uniform(-2, 2, 50)
    dt = 0.37
    new = unicycle_step(pose, v, u, dt)
    # centre of curvature c = r + (v/u) j e^{j theta}; the arc rotates r about c by u dt
    c = pose[:, :2] + (v / u)[:, None] * np.column_stack([-np.sin(pose[:, 2]), np.cos(pose[:, 2])])
    rel = pose[:, :2] - c
    ang = u * dt
    rot = np.column_stack([rel[:, 0] * np.cos(ang) - rel[:, 1] * np.sin(ang),
                           rel[:, 0] * np.sin(ang) + rel[:, 1] * np.cos(ang)])
    assert np.allclose(new[:, :2], c + rot, rtol=0, atol=1e-12)
    assert np.allclose(new[:, 2], pose[:, 2] + u * dt, rtol=0, atol=1e-15)


def test_zero_turn_rate_is_a_straight_line():
    new = unicycle_step([[1.0, 2.0, np.pi / 6]], 2.0, 0.0, 3.0)
    assert np.allclose(new, [[1 + 6 * np.cos(np.pi / 6), 2 + 6 * np.sin(np.pi / 6), np.pi / 6]], atol=1e-14)


def test_tiny_turn_rates_are_continuous_with_zero():
    a = unicycle_step([[0.0, 0.0, 0.3]], 1.0, 1e-12, 10.0)
    b = unicycle_step([[0.0, 0.0, 0.3]], 1.0, 0.0, 10.0)
    assert np.allclose(a, b, atol=1e-10)


@pytest.mark.parametrize("dt", [1e-3, 0.1, 2.0, 17.0])
def test_orbiting_at_omega0_keeps_the_virtual_centre_fixed(dt):
    rng = np.random.default_rng(1)
    n = 20
    pose = np.column_stack([rng.uniform(-1e3, 1e3, n), rng.uniform(-1e3, 1e3, n), rng.uniform(-np.pi, np.pi, n)])
    v = rng.uniform(1, 200, n)
    w0 = rng.uniform(0.2, 2, n) * rng.choice([-1, 1], n)
    z0 = virtual_centers(pose, v, w0)
    p = pose
    for _ in range(50):
        p = unicycle_step(p, v, w0, dt)
    z = virtual_centers(p, v, w0)
    assert np.max(np.abs(z - z0)) <= 1e-12 * np.max(np.abs(z0))
    # and the unicycle stays on its orbit of radius v/|w0|
    assert np.allclose(np.linalg.norm(p[:, :2] - z0, axis=1), v / np.abs(w0), rtol=1e-12)


def test_virtual_centre_displacement_formula():
    # z(dt) - z = (1 - u / w0) (r(dt) - r): the integral of eq. (8)
    rng = np.random.default_rng(2)
    pose = np.column_stack([rng.normal(size=10), rng.normal(size=10), rng.uniform(-3, 3, 10)])
    v, w0, u = rng.uniform(0.5, 2, 10), rng.uniform(0.3, 1, 10), rng.uniform(-1, 1, 10)
    new = unicycle_step(pose, v, u, 0.8)
    dz = virtual_centers(new, v, w0) - virtual_centers(pose, v, w0)
    assert np.allclose(dz, (1 - u / w0)[:, None] * (new[:, :2] - pose[:, :2]), atol=1e-13)


def test_poses_from_centers_inverts_virtual_centers():
    rng = np.random.default_rng(3)
    z = rng.normal(size=(7, 2))
    th = rng.uniform(-3, 3, 7)
    pose = poses_from_centers(z, th, 2.0, -0.7)
    assert np.allclose(virtual_centers(pose, 2.0, -0.7), z, atol=1e-14)
    assert np.allclose(pose[:, 2], th)


def test_integrator_step():
    assert np.allclose(integrator_step([[0.0, 0.0], [1.0, 1.0]], [[1.0, 2.0], [0.0, -1.0]], 0.5),
                       [[0.5, 1.0], [1.0, 0.5]])
