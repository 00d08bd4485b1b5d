"""The CBF safety filter: its closed form against a brute-force QP, feasibility everywhere, and whole runs."""

from dataclasses import replace

import numpy as np
import pytest

from coverage_ctrl import (
    CBFFilter,
    Controller,
    LloydIntegrator,
    NaiveClip,
    Observation,
    Region,
    Scenario,
    poses_from_centers,
    simulate,
    tessellate,
)
from coverage_ctrl.analysis.metrics import convergence_time, summary
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.verification.core import observe

ALPHA = 0.5


class Constant(Controller):
    """A nominal law that returns fixed inputs (any value: the filter must cope)."""

    name = "constant"

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def inputs(self, obs):
        return np.broadcast_to(self.u, (len(obs.z),)).copy()


class Outward(Controller):
    """The worst nominal law: drive every centre at full speed along its heading (s = 1 + w_max / |w0|)."""

    name = "outward"

    def inputs(self, obs):
        return -obs.w_max * np.sign(obs.omega0)


def _obs(region, z, theta, v, omega0, w_max, dt=None):
    z = np.asarray(z, dtype=float)
    pose = poses_from_centers(z, theta, v, omega0)
    n = len(z)
    return Observation(t=0.0, pose=pose, z=z, v=np.full(n, v), omega0=np.broadcast_to(omega0, (n,)).astype(float),
                       w_max=np.full(n, w_max), region=region, tess=tessellate(z, region), dt=dt)


def _near_boundary_states(region, n, rng, heading="out"):
    """Centres at slack 1e-9 .. 1e-1 of the inradius from a random edge, headings pointing out (or random)."""
    j = rng.integers(region.m, size=n)
    v = region.vertices
    # a point on edge j's segment, pulled inwards by a tiny slack
    a, b = region.A[j], region.b[j]
    c = region.center
    t = rng.uniform(0.2, 0.8, n)
    ends = np.array([[p for p in v if abs(region.b[k] - region.A[k] @ p) < 1e-9 * region.diameter][:2]
                     for k in range(region.m)])
    on_edge = ends[j, 0] * (1 - t[:, None]) + ends[j, 1] * t[:, None]
    slack = region.inradius * 10.0 ** rng.uniform(-9, -1, n)
    z = on_edge + (c - on_edge) * (slack / (b - a @ c))[:, None]
    theta = np.arctan2(a[:, 1], a[:, 0]) + (rng.uniform(-0.3, 0.3, n) if heading == "out"
                                             else rng.uniform(-np.pi, np.pi, n))
    return z, theta


def _brute_force_qp(obs, u_nom, alpha, dt):
    """Closest u on a fine grid of [-w_max, w_max] that satisfies every sampled CBF inequality, per agent."""
    out = np.empty(len(u_nom))
    m = 0.5 * dt * obs.v * obs.w_max
    h = obs.region.slack(obs.z)
    a_e = obs.heading @ obs.region.A.T
    for k in range(len(u_nom)):  # a reference implementation, deliberately naive
        u = np.linspace(-obs.w_max[k], obs.w_max[k], 20_001)
        u = np.append(u, obs.omega0[k])
        s = 1 - u / obs.omega0[k]
        ok = np.all(s[:, None] * obs.v[k] * a_e[k][None, :] + np.abs(s)[:, None] * m[k]
                    <= alpha * h[k][None, :] * (1 + 1e-12) + 1e-300, axis=1)
        assert ok.any()
        cand = u[ok]
        out[k] = cand[np.argmin(np.abs(cand - u_nom[k]))]
    return out


@pytest.mark.parametrize("region_name", ["pentagon", "thin"])
@pytest.mark.parametrize("dt", [0.0, 0.05])
def test_clip_is_the_qp_solution_and_always_feasible_near_the_boundary(region_name, dt):
    region = scenarios.PAPER_REGION if region_name == "pentagon" else Region.from_vertices(
        [(0.0, 0.0), (10.0, 0.5), (11.0, 1.3), (0.6, 0.9)])
    rng = np.random.default_rng(3)
    z, theta = _near_boundary_states(region, 6, rng)
    for omega0 in (0.3, -0.3):
        obs = _obs(region, z, theta, v=0.02 * region.diameter, omega0=omega0, w_max=0.5, dt=dt)
        f = CBFFilter(Constant(0.0), alpha=ALPHA)
        lo, hi = f.interval(obs)
        assert np.all(lo <= 0) and np.all(hi >= 0), "u = omega0 (s = 0) must always be feasible"
        for u_nom in (-0.5, -0.2, 0.0, 0.3, 0.5, 7.0, -7.0):
            u = CBFFilter(Constant(u_nom), alpha=ALPHA).inputs(obs)
            ref = _brute_force_qp(obs, np.full(len(z), u_nom), ALPHA, dt)
            assert np.all(np.abs(u) <= obs.w_max)
            # the grid has spacing 5e-5 rad/s: the closed form may be at most that much closer than the grid
            assert np.all(np.abs(u - u_nom) <= np.abs(ref - u_nom) + 1e-9)
            assert np.all(np.abs(u - u_nom) >= np.abs(ref - u_nom) - 5e-5)


def test_random_states_and_headings_never_make_the_filter_infeasible():
    region = scenarios.PAPER_REGION
    rng = np.random.default_rng(11)
    for trial in range(20):
        z, theta = _near_boundary_states(region, 40, rng, heading="random" if trial % 2 else "out")
        omega0 = rng.choice([-1, 1], 40) * rng.uniform(0.05, 0.49, 40)
        obs = _obs(region, z, theta, v=rng.uniform(1, 30), omega0=omega0, w_max=0.5, dt=0.05)
        lo, hi = CBFFilter(Outward(), alpha=ALPHA).interval(obs)
        assert np.all(lo <= 0) and np.all(hi >= 0)
        u = CBFFilter(Outward(), alpha=ALPHA).inputs(obs)
        s = 1 - u / omega0
        h, p = region.slack(z), obs.v[:, None] * (obs.heading @ region.A.T)
        m = 0.5 * 0.05 * obs.v * obs.w_max
        # s is recovered from u = w0 (1 - s): an absolute rounding error of a few ulps of (1 + w_max / |w0|)
        tol = 1e-13 * (np.abs(p) + m[:, None])
        assert np.all(s[:, None] * p + np.abs(s)[:, None] * m[:, None] <= ALPHA * h * (1 + 1e-12) + tol)


def test_heading_straight_at_a_wall_is_slowed_to_the_cbf_rate():
    region = Region.rectangle(0, 0, 10, 10)
    obs = _obs(region, [[9.0, 5.0]], [0.0], v=1.0, omega0=0.5, w_max=1.0, dt=0.0)
    u = CBFFilter(Outward(), alpha=0.2).inputs(obs)
    # h = 1, h' = -s v <a, e> = -s, so h' = -alpha h gives s = 0.2 and u = w0 (1 - s)
    assert u[0] == pytest.approx(0.5 * 0.8, rel=1e-12)
    # heading away from the wall: the nominal input passes untouched
    # heading at the far wall (h = 9): s = 3 <= alpha h / p = 9 passes untouched
    away = _obs(region, [[9.0, 5.0]], [np.pi], v=1.0, omega0=0.5, w_max=1.0, dt=0.0)
    assert CBFFilter(Outward(), alpha=1.0).inputs(away)[0] == -1.0


def test_worst_nominal_law_from_the_boundary_keeps_every_constraint_along_the_whole_run():
    region = scenarios.PAPER_REGION
    rng = np.random.default_rng(5)
    z, theta = _near_boundary_states(region, 6, rng)
    z = z + 0.0  # distinct points along different edges
    v = np.array([15.0, 20.0, 25.0, 15.0, 20.0, 25.0])
    omega0 = np.array([0.25, -0.2, 0.3, -0.25, 0.2, -0.3])
    s = Scenario(region, poses_from_centers(z, theta, v, omega0), v, omega0, 0.5, name="edge", dt=0.05)
    alpha, dt = 1.0, 0.05
    res = simulate(s, CBFFilter(Outward(), alpha=alpha), dt=dt, duration=60.0)
    assert res.ok, res.status
    assert np.all(np.abs(res.u) <= s.w_max)
    h = np.stack([region.slack(zz) for zz in res.z])  # (T, N, m)
    assert np.all(h > 0)
    # the discrete-time barrier: each slack decays by at most (1 - alpha dt) per step
    assert np.all(h[1:] >= (1 - alpha * dt) * h[:-1] * (1 - 1e-9))


def test_filtered_predecessor_converges_inside_with_bounded_input_on_the_paper_scenario():
    from coverage_ctrl.simulation.registry import build_controller

    s = scenarios.paper()
    ctl = build_controller("cbf-predecessor", 1.0, s, 0.05)
    assert isinstance(ctl, CBFFilter) and isinstance(ctl.nominal, NaiveClip)
    res = simulate(s, ctl, dt=0.05, duration=100.0)
    m = summary(res, eps=0.02)
    assert res.ok and m["state_violation"] == 0 and m["input_violation"] == 0
    assert np.all(res.min_slack > 0) and np.all(np.abs(res.u) <= s.w_max)
    assert np.isfinite(convergence_time(res, 0.02)), "the filtered law should settle on the paper scenario"
    # the naive clip of the same law leaves the pentagon: the filter is what keeps it in
    bare = simulate(s, NaiveClip(ctl.nominal.gain), dt=0.05, duration=100.0)
    assert bare.status.code == "left_region"


def test_filter_rejects_bad_arguments_and_states():
    with pytest.raises(ValueError, match="alpha"):
        CBFFilter(Outward(), alpha=0.0)
    with pytest.raises(ValueError, match="unicycle"):
        CBFFilter(LloydIntegrator(1.0))
    with pytest.raises(TypeError, match="nominal"):
        CBFFilter(object())
    region = Region.rectangle(0, 0, 10, 10)
    obs = _obs(region, [[5.0, 5.0]], [0.0], v=1.0, omega0=0.5, w_max=1.0, dt=0.5)
    with pytest.raises(ValueError, match="alpha \\* dt"):
        CBFFilter(Outward(), alpha=2.0).inputs(obs)
    pose = np.array([[10.0, 3.0, 0.0]])
    z = np.array([[10.0, 5.0]])  # on the wall
    edge = Observation(t=0.0, pose=pose, z=z, v=np.ones(1), omega0=np.full(1, 0.5), w_max=np.ones(1),
                       region=region, tess=tessellate(np.array([[9.0, 5.0]]), region))
    with pytest.raises(ValueError, match="strictly inside"):
        CBFFilter(Outward()).inputs(edge)


def test_registered_as_a_baseline_in_the_verifier_sweep_and_figures():
    from benchmarks.quality import COLORS
    from coverage_ctrl.simulation.registry import CONTROLLERS
    from coverage_ctrl.verification.subjects import BASELINES

    assert "cbf-predecessor" in CONTROLLERS and "cbf-predecessor" in COLORS
    from coverage_ctrl.simulation.registry import build_controller

    # the verifier's baseline is the sweep's controller, made for each scenario and step it meets
    for s in (scenarios.paper(), scenarios.lab(0)):
        ctl = BASELINES["cbf-predecessor"].make_controller(s, 0.05)
        ctl = getattr(ctl, "inner", ctl)  # the verifier guards every controller (verification.driver.Guarded)
        assert ctl.bounded and ctl.name == "cbf-predecessor"
        obs = replace(observe(s), dt=0.05)
        assert isinstance(build_controller("cbf-predecessor", 1.0, s, 0.05), CBFFilter)
        np.testing.assert_array_equal(ctl.inputs(obs), build_controller("cbf-predecessor", 1.0, s, 0.05).inputs(obs))


def test_alpha_follows_a_long_step():
    # the verifier draws steps of seconds on slow scenarios: alpha = min(1, 0.5/dt) keeps alpha dt <= 0.5
    # (a fixed alpha = 1 raised "alpha * dt must be < 1" there and the baseline's properties ended in ERROR)
    from coverage_ctrl.simulation.registry import build_controller

    s = scenarios.paper()
    for dt in (0.05, 0.5, 2.0, 30.0):
        ctl = build_controller("cbf-predecessor", 1.0, s, dt)
        assert ctl.alpha * dt <= 0.5 + 1e-15 and ctl.alpha == min(1.0, 0.5 / dt)
        u = ctl.inputs(replace(observe(s), dt=dt))
        assert np.all(np.abs(u) <= s.w_max)


def test_the_filter_is_only_as_safe_as_its_measurements():
    # a find of the robustness sweep, kept: the filter lets centres approach a wall at h' = -alpha h, so
    # a measurement error of 0.1% of the diameter is enough for a true centre to cross it (t ~ 21 s)
    from coverage_ctrl import Imperfections
    from coverage_ctrl.simulation.registry import build_controller

    s = scenarios.paper()
    ctl = build_controller("cbf-predecessor", 1.0, s, 0.05)
    noisy = simulate(s, ctl, dt=0.05, duration=25.0,
                     imperfections=Imperfections(noise_z=1e-3 * s.region.diameter, seed=0))
    assert noisy.status.code == "left_region" and noisy.status.time > 10.0
    ideal = simulate(s, ctl, dt=0.05, duration=25.0)
    assert ideal.ok and np.all(ideal.min_slack > 0)


class Push(Controller):
    """Always asks for the centre's full forward speed: the filter alone keeps it inside."""

    name = "push"

    def inputs(self, obs):
        return -np.sign(obs.omega0) * obs.w_max


@pytest.mark.parametrize("offset", [0.0, 1e4, 1e8])
def test_a_centre_pushed_at_a_wall_forever_stays_strictly_inside(offset):
    # found by an attack on issue 13: the slack shrinks by (1 - alpha dt) per step and, without a
    # margin, reached the rounding of z = r + (v / w0) j e^{j theta}: slack exactly 0 after 66 steps
    region = Region.rectangle(offset, offset, offset + 1.0, offset + 1.0)
    s = Scenario(region, poses_from_centers([[offset + 0.5, offset + 0.5]], [0.3], [0.2], [0.5]),
                 v=[0.2], omega0=[0.5], w_max=[1.0])
    res = simulate(s, CBFFilter(Push(), alpha=10.0), dt=0.05, duration=30.0)
    assert res.status.code == "completed" and np.nanmin(res.min_slack) > 0
    paper = simulate(scenarios.paper(), CBFFilter(Push(), alpha=10.0), dt=0.05, duration=30.0)
    assert paper.status.code == "completed" and np.nanmin(paper.min_slack) > 0


def test_a_nominal_that_returns_the_wrong_thing_is_named():
    s = scenarios.paper()
    obs = replace(observe(s), dt=0.05)
    for bad, match in ((np.array([0.1, 0.2]), r"shape \(2,\)"), (np.full((3, 1), 0.1), r"shape \(3, 1\)"),
                       (np.array([np.nan, 0.1, 0.1]), "non-finite"), (np.array([np.inf, 0.1, 0.1]), "non-finite"),
                       (None, "shape"), ([], r"shape \(0,\)")):
        with pytest.raises(ValueError, match=match):
            CBFFilter(_Returns(bad)).inputs(obs)


class _Returns(Controller):
    """Returns ``value`` as it is, whatever the observation."""

    name = "returns"

    def __init__(self, value):
        self.value = value

    def inputs(self, obs):
        return self.value


def test_observations_the_filter_cannot_honour_are_refused():
    s = scenarios.paper()
    obs = replace(observe(s), dt=0.05)
    with pytest.raises(ValueError, match="omega0"):
        CBFFilter(Push()).inputs(replace(obs, omega0=obs.w_max * 1.5))
    for field, val, match in (("dt", np.nan, "dt"), ("dt", -0.1, "dt"), ("v", np.full(3, np.nan), "v"),
                              ("v", -obs.v, "v")):
        with pytest.raises(ValueError, match=match):
            CBFFilter(Push()).inputs(replace(obs, **{field: val}))
    pose = obs.pose.copy()
    pose[1, 2] = np.nan
    with pytest.raises(ValueError, match="heading"):
        CBFFilter(Push()).inputs(replace(obs, pose=pose))


def test_filter_parameters_are_checked_when_built():
    assert CBFFilter(Push(), alpha=np.int64(2)).alpha == 2
    for kwargs, match in (({"alpha": True}, "alpha"), ({"alpha": "1"}, "alpha"), ({"dt": "0.1"}, "dt"),
                          ({"dt": 1j}, "dt"), ({"alpha": 100.0, "dt": 0.05}, r"alpha \* dt")):
        with pytest.raises(ValueError, match=match):
            CBFFilter(Push(), **kwargs)
    from coverage_ctrl.simulation.registry import CONTROLLERS, build_controller

    s = scenarios.paper()
    for kwargs, match in (({"dt": np.inf}, "dt"), ({"dt": "0.05"}, "dt"), ({"gain": "1"}, "gain"),
                          ({"gain": None}, "gain")):
        args = {"gain": 1.0, "dt": 0.05, **kwargs}
        with pytest.raises(ValueError, match=match):
            build_controller("cbf-predecessor", args["gain"], s, args["dt"])
    with pytest.raises(ValueError, match="gain"):
        CONTROLLERS["cbf-predecessor"].recipe(gain="1")
