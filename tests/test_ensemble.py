"""The batch engine (coverage_ctrl.simulation.ensemble) behind simulate and simulate_batch."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest

from coverage_ctrl import (
    BLFController,
    CBFFilter,
    ControllerFailure,
    GaussianMixture,
    Imperfections,
    LloydIntegrator,
    MovingGaussianMixture,
    NaiveClip,
    Region,
    RobotariumLloyd,
    Scenario,
    TVDCentralised,
    Uniform,
    UnsaturatedUnicycle,
    simulate,
    simulate_batch,
)
from coverage_ctrl.geometry._mixture_jit import mixture_arrays
from coverage_ctrl.geometry.cellclip import clip_cells
from coverage_ctrl.geometry.moving import MovingMixtureStack
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.simulation.ensemble import PointwiseObservation, batch_obstacles, is_pointwise

FIELDS = ("t", "pose", "z", "centroid", "u", "V_k", "V", "H", "min_slack", "V_dot", "V_tol")


def same(a, b):
    """Bit for bit, NaN where NaN, and the same status."""
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), f
    assert a.status == b.status and a.engine == b.engine


def close(a, b, rtol):
    """Trajectories that agree to ``rtol`` of the region's diameter (positions) or of the values' scale."""
    D = a.scenario.region.diameter
    assert a.status.code == b.status.code and len(a.t) == len(b.t)
    assert np.nanmax(np.abs(a.z - b.z)) <= rtol * D
    assert np.nanmax(np.abs(a.centroid - b.centroid)) <= rtol * D
    for f in ("V", "H"):
        x, y = getattr(a, f), getattr(b, f)
        assert np.nanmax(np.abs(x - y)) <= rtol * np.nanmax(np.abs(x)), f


MIXED = [
    (scenarios.sim6(seed=0), BLFController(), 0.05, 3.0),
    (scenarios.sim6(seed=1), BLFController(), 0.05, 3.0),
    (scenarios.paper(), BLFController(), 0.05, 3.0),  # three agents: another group
    (scenarios.sim6(seed=2), BLFController(), 0.1, 3.0),  # another dt
    (scenarios.sim6(seed=3), BLFController(switching="sigmoid", eps=2.0), 0.05, 2.0),
    (scenarios.sim6(seed=4), LloydIntegrator(1.0), 0.05, 3.0),
    (scenarios.paper(), NaiveClip(1e-3), 0.05, 40.0),  # leaves the region part way
    (scenarios.sim6(seed=5), CBFFilter(BLFController()), 0.05, 1.0),  # not pointwise: reference loop
]


def test_each_run_of_a_mixed_batch_is_its_single_run_bit_for_bit():
    out = simulate_batch([m[0] for m in MIXED], [m[1] for m in MIXED], dt=[m[2] for m in MIXED],
                         duration=[m[3] for m in MIXED])
    assert [r.engine for r in out] == ["batch"] * 7 + ["reference"]
    assert str(out[6].status.code) == "left_region" and np.isnan(out[6].u[-1]).all()
    for (s, c, dt, dur), res in zip(MIXED, out, strict=True):
        same(simulate(s, c, dt=dt, duration=dur), res)


def test_a_run_does_not_depend_on_its_company():
    # the same run alone, with 40 others before it, and with record_every: every sample it shares is equal
    s = scenarios.sim6(seed=7)
    alone = simulate(s, BLFController(), dt=0.05, duration=4.0)
    crowd = simulate_batch([scenarios.sim6(seed=k) for k in range(40)] + [s], BLFController(), dt=0.05,
                           duration=4.0)[-1]
    same(alone, crowd)
    sparse = simulate(s, BLFController(), dt=0.05, duration=4.0, record_every=7)
    assert np.array_equal(sparse.z, alone.z[np.r_[0:len(alone.t):7, len(alone.t) - 1]])


@pytest.mark.parametrize("controller", [BLFController(), BLFController(switching="sigmoid", eps=2.0),
                                        LloydIntegrator(0.5)], ids=["sign", "sigmoid", "lloyd"])
def test_the_engine_follows_the_reference_loop(controller):
    # the two loops round differently; over 2 s of the authors' scenario they agree to 1e-9 D
    s = scenarios.sim6(seed=3)
    close(simulate(s, controller, dt=0.05, duration=2.0, engine="reference"),
          simulate(s, controller, dt=0.05, duration=2.0, engine="batch"), 1e-9)


def test_the_engine_records_what_the_reference_records_when_a_centre_leaves():
    s = scenarios.paper()
    ref = simulate(s, UnsaturatedUnicycle(1e-3), dt=0.05, duration=40.0, engine="reference")
    eng = simulate(s, UnsaturatedUnicycle(1e-3), dt=0.05, duration=40.0)
    assert eng.engine == "batch" and str(eng.status.code) == "left_region"
    assert eng.status.agent == ref.status.agent and eng.status.time == ref.status.time
    assert np.isnan(eng.centroid[-1]).all() and eng.min_slack[-1] < 0
    close(ref, eng, 1e-9)


def test_runs_the_engine_does_not_take_go_through_the_reference_loop():
    s = scenarios.sim6(seed=0)
    # a fixed quadrature rule is any density's; the adaptive mixture is the kernel's (the next test)
    mixture = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max,
                       density=GaussianMixture([[400.0, 300.0]], [[[1e4, 0], [0, 1e4]]], [1.0], base=1e-3, degree=8))
    lossy = Imperfections(message_loss=0.5)
    out = simulate_batch([mixture, s, s], [BLFController(), BLFController(), CBFFilter(BLFController())],
                         dt=0.05, duration=0.5, imperfections=[None, lossy, None])
    assert [r.engine for r in out] == ["reference"] * 3
    with pytest.raises(ValueError, match="run 0 is not supported by the batch engine"):
        simulate_batch([mixture], BLFController(), dt=0.05, duration=0.5, engine="batch")


def test_an_adaptive_mixture_runs_in_the_engine_as_in_the_reference_loop():
    s = scenarios.sim6(seed=0)
    g = GaussianMixture([[400.0, 300.0], [200.0, 500.0]], [[[1e4, 0], [0, 1e4]], [[2e4, 5e3], [5e3, 1e4]]],
                        [1.0, 0.5], base=1e-3)
    mixture = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=g)
    out = simulate_batch([mixture, s, mixture], [BLFController(), BLFController(), LloydIntegrator(1.0)], dt=0.05,
                         duration=1.0)
    assert [r.engine for r in out] == ["batch"] * 3
    for res, ctrl in zip(out, [BLFController(), BLFController(), LloydIntegrator(1.0)], strict=True):
        ref = simulate(res.scenario, ctrl, dt=0.05, duration=1.0, engine="reference")
        assert ref.engine == "reference"
        close(ref, res, 1e-9)


def test_a_state_the_kernel_refuses_is_the_reference_loops_to_judge():
    # two agents 1e-10 D apart: the kernel does not certify them (the reference, exact predicates and all, does)
    region = Region.rectangle(0, 0, 1, 1)
    s = Scenario(region, [[0.5, 0.3, 0.0], [0.5 + 1e-10, 0.3, 0.0], [0.2, 0.7, 0.0]], v=0.1, omega0=0.5,
                 w_max=1.0)
    with pytest.raises(ValueError, match="SEPARATION_RTOL"):
        clip_cells(s.z0, region)
    res = simulate(s, BLFController(), dt=0.05, duration=0.5)
    assert res.engine == "reference"

    class NotPointwise(BLFController):  # the same law, which the reference loop always runs
        pass

    # the reference loop on the public tessellation, as a run the engine does not take; engine="reference" is
    # the reference loop on the reference partition (an independent oracle), within rounding of it
    fallback = simulate(s, NotPointwise(), dt=0.05, duration=0.5)
    same(res, replace(fallback, controller=res.controller))
    close(res, simulate(s, BLFController(), dt=0.05, duration=0.5, engine="reference"), 1e-12)


class _Broken(LloydIntegrator):
    pointwise = True

    def inputs(self, obs):
        u = super().inputs(obs)
        return np.where(obs.t > 0.2, np.nan, u)


def test_a_non_finite_input_sends_the_run_to_the_reference_loop_with_its_message():
    res = simulate(scenarios.sim6(seed=0), _Broken(1.0), dt=0.05, duration=1.0)
    assert res.engine == "reference" and str(res.status.code) == "invalid_input"
    assert "non-finite inputs" in res.status.message


def test_an_invalid_last_input_is_recorded_as_none_and_the_run_completes():
    res = simulate(scenarios.sim6(seed=0), _Broken(1.0), dt=0.05, duration=0.25)
    ref = simulate(scenarios.sim6(seed=0), _Broken(1.0), dt=0.05, duration=0.25, engine="reference")
    assert res.engine == "batch" and str(res.status.code) == "completed"
    assert res.status.message == ref.status.message and "never applied" in res.status.message
    assert np.isnan(res.u[-1]).all() and np.isnan(res.V_dot[-1]) and np.isfinite(res.u[:-1]).all()


def test_pointwise_must_be_declared_by_the_class_itself():
    class Mutant(BLFController):
        def gradient(self, obs):
            return -obs.g

    assert is_pointwise(BLFController()) and not is_pointwise(Mutant())
    assert simulate(scenarios.paper(), Mutant(), dt=0.05, duration=0.2).engine == "reference"


def test_a_gain_per_agent_applies_to_each_runs_agents():
    gamma = [0.3, 0.5, 0.7, 0.9, 1.1, 1.2]  # sim6: w_max - |omega0| = 1.2
    ctl = BLFController(gamma=gamma)
    runs = [scenarios.sim6(seed=s) for s in range(3)]
    out = simulate_batch(runs, ctl, dt=0.05, duration=2.0)
    assert [r.engine for r in out] == ["batch"] * 3
    for s, res in zip(runs, out, strict=True):
        same(simulate(s, ctl, dt=0.05, duration=2.0), res)
        close(simulate(s, ctl, dt=0.05, duration=0.5, engine="reference"),
              simulate(s, ctl, dt=0.05, duration=0.5), 1e-9)
    # the gain of agent k is gamma[k] in every run: |u - omega0| never exceeds it
    u = np.stack([r.u for r in out])
    assert np.all(np.abs(u - runs[0].omega0) <= np.array(gamma) * (1 + 1e-12))


def test_a_pointwise_observation_is_read_only_and_names_what_it_lacks():
    res = {}

    class Peek(LloydIntegrator):
        pointwise = True

        def inputs(self, obs):
            res["obs"] = obs
            return super().inputs(obs)

    simulate(scenarios.paper(), Peek(1.0), dt=0.05, duration=0.1)
    obs = res["obs"]
    assert isinstance(obs, PointwiseObservation)
    with pytest.raises(ValueError, match="read-only"):
        obs.z[0, 0] = 1.0
    with pytest.raises(AttributeError, match="not available to a pointwise controller"):
        _ = obs.tess


def test_bad_batch_arguments_name_the_run_and_the_argument():
    s = scenarios.paper()
    with pytest.raises(ValueError, match="run 1: dt must be finite and > 0"):
        simulate_batch([s, s], BLFController(), dt=[0.05, -1.0])
    with pytest.raises(ValueError, match="dt must be one value or one per run \\(2\\); got 3"):
        simulate_batch([s, s], BLFController(), dt=[0.05, 0.05, 0.05])
    with pytest.raises(ValueError, match="controllers must be one controller or one per run"):
        simulate_batch([s, s], [BLFController()])
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate(s, BLFController(), engine="fast")
    assert simulate_batch([], BLFController()) == []


def test_the_batch_arguments_are_named_when_they_are_of_the_wrong_kind():
    s = scenarios.paper()
    with pytest.raises(TypeError, match="got a single Scenario"):
        simulate_batch(s, BLFController())
    with pytest.raises(TypeError, match="progress must be True or False"):
        simulate_batch([], BLFController(), progress="yes")
    with pytest.raises(TypeError, match="controllers must be a controller or a sequence"):
        simulate_batch([s], 3.0)
    out = simulate_batch((x for x in [s, s]), (c for c in [BLFController(), LloydIntegrator(1.0)]),
                         dt=np.array([0.05, 0.1]), duration=0.5)
    assert [r.controller for r in out] == ["blf-sign", "lloyd"] and [r.dt for r in out] == [0.05, 0.1]


def test_controllers_that_compare_equal_but_differ_are_not_merged():
    from dataclasses import dataclass, field

    from coverage_ctrl import Controller

    @dataclass(frozen=True)
    class Gain(Controller):
        gain: float
        note: float = field(default=1.0, compare=False)  # used by the law, ignored by ==
        agent = "integrator"
        pointwise = True

        def inputs(self, obs):
            return -self.gain * self.note * (obs.z - obs.centroid)

    s = scenarios.sim6(seed=0)
    a, b = Gain(1.0, 1.0), Gain(1.0, 3.0)
    assert a == b
    out = simulate_batch([s, s], [a, b], dt=0.05, duration=1.0)
    same(simulate(s, a, dt=0.05, duration=1.0), out[0])
    same(simulate(s, b, dt=0.05, duration=1.0), out[1])
    assert not np.array_equal(out[0].z, out[1].z)


def test_two_close_agents_keep_their_bisector():
    # found: offsets taken from coordinates relative to the region's centre (each rounded) tilted the bisector of
    # two agents 1.6e-9 apart and moved a centroid by 1e-8; the kernel now agrees with the reference to rounding
    z = np.array([[0.08377243407719219, 0.04893115864905964], [0.08377243252752685, 0.048931158949392296],
                  [0.8, 0.7]])
    sq = Region.rectangle(0, 0, 1, 1)
    from coverage_ctrl import tessellate

    t = tessellate(z, sq)
    for sparse in (False, True):
        c = clip_cells(z, sq, sparse=sparse)
        assert np.abs(c.mass[0] - t.mass).max() <= 1e-15 and np.abs(c.centroid[0] - t.centroid).max() <= 1e-15


def test_a_large_swarm_takes_the_grid_kernel_and_follows_the_reference_loop():
    # above CLIP_MAX_AGENTS the cells come from a grid; 150 agents over 1 s agree with the reference loop
    from coverage_ctrl.geometry.cellclip import CLIP_MAX_AGENTS

    s = scenarios.swarm(150, seed=2)
    assert s.n > CLIP_MAX_AGENTS
    for ctl in (LloydIntegrator(0.5), BLFController(switching="sigmoid", eps=2.0)):
        eng = simulate(s, ctl, dt=0.05, duration=1.0)
        assert eng.engine == "batch"
        close(simulate(s, ctl, dt=0.05, duration=1.0, engine="reference"), eng, 1e-12)
    # and a run of a batch of large swarms is its single run
    runs = [scenarios.swarm(150, seed=k) for k in (2, 3)]
    for s, res in zip(runs, simulate_batch(runs, BLFController(), dt=0.05, duration=0.5), strict=True):
        same(simulate(s, BLFController(), dt=0.05, duration=0.5), res)


def test_a_large_swarm_under_a_mixture_takes_the_grid_kernel_and_follows_the_reference_loop():
    # above CLIP_MAX_AGENTS a mixture's cells come from the grid too (they took the reference loop before): 80 agents
    # under two Gaussians, one rotated, over 1 s, with the reference loop on the reference partition
    from coverage_ctrl.geometry.cellclip import CLIP_MAX_AGENTS

    sq = Region.rectangle(0, 0, 1, 1)
    g = GaussianMixture([[0.3, 0.35], [0.7, 0.6]], [np.diag([0.02, 0.04]), [[0.03, 0.01], [0.01, 0.02]]], [2.0, 1.0],
                        base=0.05)
    s = scenarios.random_scenario(sq, 80, seed=4, v=0.01, omega0=0.1, density=g)
    assert s.n > CLIP_MAX_AGENTS
    for ctl in (LloydIntegrator(0.5), BLFController()):
        eng = simulate(s, ctl, dt=0.05, duration=1.0)
        assert eng.engine == "batch"
        ref = simulate(s, ctl, dt=0.05, duration=1.0, engine="reference")
        close(ref, eng, 1e-9)
        assert not np.array_equal(eng.H, ref.H)  # two partitions and two quadratures: agreement, not identity
    # the test can fail: the same swarm on the uniform density moves elsewhere
    flat = simulate(replace(s, density=Uniform()), BLFController(), dt=0.05, duration=1.0)
    assert np.abs(flat.z[-1] - eng.z[-1]).max() > 1e-4
    # a run of a batch of mixture swarms is its single run, and a uniform one beside them keeps its own kernel
    runs = [s, scenarios.random_scenario(sq, 80, seed=5, v=0.01, omega0=0.1, density=g), replace(s, density=Uniform())]
    for one, res in zip(runs, simulate_batch(runs, BLFController(), dt=0.05, duration=0.5), strict=True):
        assert res.engine == "batch"
        same(simulate(one, BLFController(), dt=0.05, duration=0.5), res)


def test_the_grid_kernel_under_a_mixture_gives_the_dense_kernels_cells_and_the_references_jacobian():
    from coverage_ctrl import centroid_jacobian, random_points, tessellate

    sq = Region.rectangle(0, 0, 10, 10)
    g = GaussianMixture([[3, 3], [7, 6]], [np.diag([1.0, 2.0]), [[2.0, 0.5], [0.5, 1.0]]], [5.0, 3.0], base=0.05)
    for n in (30, 200):
        z = random_points(sq, n, seed=n, margin=0.01)
        grid = clip_cells(z, sq, g, sparse=True)
        ref = tessellate(z, sq, g, engine="reference")
        assert np.abs(grid.mass[0] / ref.mass - 1).max() < 1e-12
        assert np.abs(grid.centroid[0] - ref.centroid).max() < 1e-12 * 10
        J, Jr = grid.block_jacobian().to_dense(), centroid_jacobian(ref).to_dense()
        assert np.abs(J - Jr).max() < 1e-11 * np.abs(Jr).max()
        if n <= 48:
            dense = clip_cells(z, sq, g)
            assert np.abs(dense.jacobian[0] - J).max() < 1e-13 * np.abs(J).max()
            assert np.abs(dense.g - grid.g).max() < 1e-12 * np.abs(dense.g).max()


def test_a_square_lattice_under_a_mixture_stays_on_the_kernel():
    # attack find: four agents meet at each Voronoi vertex of a square lattice, leaving edges of rounding length whose
    # direction the centroid test read, so every mixture kernel refused 6 x 6, 10 x 10 and 20 x 20 lattices as a cell
    # of zero area (tessellate and the engine fell back to the reference, 10x slower)
    from coverage_ctrl import poses_from_centers, tessellate

    sq = Region.rectangle(0, 0, 1, 1)
    g = GaussianMixture([(0.5, 0.5)], [np.eye(2) * 1e-2], [1.0], base=1e-3)
    for m in (6, 10):
        x = (np.arange(m) + 0.5) / m
        z = np.column_stack([a.ravel() for a in np.meshgrid(x, x)])
        ref = tessellate(z, sq, g, engine="reference")
        assert tessellate(z, sq, g).engine == "clip"
        for sparse in (False, True) if len(z) <= 48 else (True,):
            c = clip_cells(z, sq, g, sparse=sparse)
            assert np.abs(c.mass[0] / ref.mass - 1).max() < 1e-13 and np.abs(c.centroid[0] - ref.centroid).max() < 1e-14
    s = Scenario(sq, poses_from_centers(z, 0.0, 0.05, 0.5), v=0.05, omega0=0.5, w_max=1.0, density=g)
    res = simulate(s, LloydIntegrator(1.0), dt=0.01, duration=0.2)
    assert res.engine == "batch"
    close(simulate(s, LloydIntegrator(1.0), dt=0.01, duration=0.2, engine="reference"), res, 1e-12)


def test_a_crowded_large_swarm_goes_to_the_reference_loop():
    # the grid refuses a tight cluster (it would be slower than the reference partition there)
    rng = np.random.default_rng(1)
    z = np.vstack([np.array([400.0, 300.0]) + rng.random((299, 2)), [[700.0, 500.0]]])
    s = Scenario(Region.rectangle(0, 0, 800, 600), np.column_stack([z, np.zeros(300)]), v=1.0, omega0=0.5, w_max=1.0)
    res = simulate(s, LloydIntegrator(0.5), dt=0.05, duration=0.5)
    assert res.engine == "reference"
    same(res, simulate(s, LloydIntegrator(0.5), dt=0.05, duration=0.5, engine="reference"))


def test_runs_with_equal_builtin_controllers_advance_together_and_others_apart(monkeypatch):
    # the engine groups runs by the controller's parameters (issue 21: no sharing of objects by the caller),
    # exactly: a gain 1e-16 apart is another controller, and a user's object only ever groups with itself
    from coverage_ctrl.simulation import ensemble, run

    groups = []
    real = ensemble.run_group
    monkeypatch.setattr(run, "run_group", lambda runs, progress=False: groups.append(len(runs)) or real(runs, progress))
    s = [scenarios.sim6(seed) for seed in range(3)]
    simulate_batch(s, [BLFController(gamma=0.5), BLFController(gamma=0.5), BLFController(gamma=0.5 + 1e-16)],
                   dt=0.05, duration=0.5)
    assert sorted(groups) == [1, 2]

    class Mine(BLFController):  # not the package's own class: grouped by object
        pointwise = True

    groups.clear()
    simulate_batch(s[:2], [Mine(gamma=0.5), Mine(gamma=0.5)], dt=0.05, duration=0.5)
    assert sorted(groups) == [1, 1]


# --- moving densities (issue 27) ------------------------------------------------------------------------------------

MOVING = [scenarios.moving_gaussian, scenarios.circling_gaussian, scenarios.splitting_mixture]


def _frozen(s: Scenario) -> Scenario:
    """``s`` with its density stopped at its t = 0 snapshot (what an engine that ignored the motion would run)."""
    return Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=s.density.at(0.0))


@pytest.mark.parametrize("controller", [LloydIntegrator(1.0), BLFController()], ids=["lloyd", "blf"])
def test_moving_mixtures_run_in_the_engine_as_in_the_reference_loop(controller):
    # a batch of the three moving scenarios (two seeds of one) and a static one: each run is its single run bit
    # for bit, and within 1e-9 D of the reference loop (which builds density.at(t) and integrates it adaptively)
    scs = [make(seed=k) for k, make in enumerate(MOVING)] + [scenarios.moving_gaussian(seed=5), scenarios.sim6(0)]
    out = simulate_batch(scs, controller, dt=0.05, duration=4.0)
    assert [r.engine for r in out] == ["batch"] * len(scs)
    for s, res in zip(scs, out, strict=True):
        same(res, simulate(s, controller, dt=0.05, duration=4.0))
        ref = simulate(s, controller, dt=0.05, duration=4.0, engine="reference")
        close(res, ref, 1e-9)
    # the comparison can fail: the runs on the t = 0 density are far from these (the density moves 20+ lengths)
    frozen = simulate(_frozen(scs[0]), LloydIntegrator(1.0), dt=0.05, duration=4.0)
    lloyd = out[0] if isinstance(controller, LloydIntegrator) else simulate(scs[0], LloydIntegrator(1.0), dt=0.05,
                                                                            duration=4.0)
    assert np.nanmax(np.abs(frozen.H - lloyd.H)) > 1e-3 * np.nanmax(np.abs(lloyd.H))


def test_a_moving_mixtures_snapshot_arrays_are_those_of_its_snapshot_bit_for_bit():
    rng = np.random.default_rng(7)
    dens = []
    for k in (1, 3, 2):
        a = rng.uniform(0.5, 2.0, (k, 2, 2))
        covs = a @ np.transpose(a, (0, 2, 1)) + 0.1 * np.eye(2)
        dens.append(MovingGaussianMixture(rng.uniform(0, 10, (k, 2)), covs, rng.uniform(0.1, 2, k),
                                          velocities=rng.normal(size=(k, 2)), radii=rng.uniform(0, 2, k),
                                          angular_rates=rng.normal(size=k), phases=rng.uniform(0, 6, k),
                                          growth=np.r_[-0.1, rng.uniform(0, 0.5, k - 1)], base=0.01))
    stack = MovingMixtureStack.of(dens)
    for t in (0.0, 0.05, 1.3, 7.0):
        arr = stack.at(t)
        for i, d in enumerate(dens):
            means, inv, log_norm, sigma, _ = mixture_arrays(d.at(t))
            k = len(means)
            for got, want in ((arr.means, means), (arr.inv, inv), (arr.log_norm, log_norm), (arr.sigma, sigma)):
                assert np.array_equal(got[i, :k], want)
            assert np.all(np.isneginf(arr.log_norm[i, k:]))  # padding: a component that is zero everywhere
    assert min(d.life for d in dens) == pytest.approx(10.0)
    with pytest.raises(ValueError, match="outside a density's life"):
        stack.at(10.0)
    with pytest.raises(TypeError, match="adaptive MovingGaussianMixture"):
        MovingMixtureStack.of([dens[0], dens[1].at(0.0)])


class _Turns:
    """A user's moving density: a drifting mixture whose snapshots turn to a fixed rule after ``t_switch``."""

    def __init__(self, g: MovingGaussianMixture, t_switch: float) -> None:
        self.g, self.t_switch = g, t_switch

    def at(self, t):
        snap = self.g.at(t)
        if t < self.t_switch:
            return snap
        return GaussianMixture(snap.means, snap.covs, snap.weights, base=snap.base, degree=8)

    def rate_values(self, q, t):
        return self.g.rate_values(q, t)


def test_a_moving_density_whose_snapshot_the_kernel_stops_taking_goes_to_the_reference_loop():
    s = scenarios.moving_gaussian()
    mine = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=_Turns(s.density, 0.5),
                    duration=s.duration)
    early = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=_Turns(s.density, 99.0),
                     duration=s.duration)
    assert batch_obstacles(mine, LloydIntegrator(1.0), None) == ()  # its snapshot at t = 0 is the kernel's
    out = simulate_batch([mine, early, s], LloydIntegrator(1.0), dt=0.05, duration=1.0)
    assert [r.engine for r in out] == ["reference", "batch", "batch"]
    close(out[0], simulate(mine, LloydIntegrator(1.0), dt=0.05, duration=1.0, engine="reference"), 1e-9)
    same(out[1], simulate(early, LloydIntegrator(1.0), dt=0.05, duration=1.0))
    close(out[1], out[2], 1e-12)  # a user's object with the same snapshots: the same run


def test_batch_obstacles_name_every_reason_a_run_is_the_reference_loops():
    s = scenarios.moving_gaussian()
    assert batch_obstacles(s, TVDCentralised(), None) == (
        "the controller (TVDCentralised) does not declare pointwise = True in its own class",)
    why = batch_obstacles(s, CBFFilter(BLFController()), Imperfections(message_loss=0.5, failed_agents=(1,), seed=3),
                          barrier="diameter", integrator="euler")
    assert why == ("the controller (CBFFilter) does not declare pointwise = True in its own class",
                   "it has message loss (message_loss=0.5), which only the reference loop applies",
                   "its controller declares the barrier 'diameter' (the engine computes the unit barrier)",
                   "it asks for the 'euler' integrator (the engine integrates exactly)")
    g = GaussianMixture([[0.5, 0.5]], [0.1 * np.eye(2)], [1.0], base=1e-3)
    crowd = scenarios.random_scenario(Region.rectangle(0, 0, 1, 1), 60, seed=0, v=0.01, omega0=0.1, density=g)
    assert batch_obstacles(crowd, BLFController(), None) == ()  # a mixture above 48 agents: the grid kernel's
    with pytest.raises(ValueError, match=r"run 0 is not supported by the batch engine: the controller \(CBFFilter\)"):
        simulate_batch([s], CBFFilter(BLFController()), dt=0.05, duration=0.5, engine="batch")


# --- imperfections of what the robots do (issue 27) -----------------------------------------------------------------

#: Every kind the engine applies, and mixes (noise in units of the sim6 region, 1 000 wide; scaled for robotarium;
#: 5 000 puts measured centres outside, which are moved inside)
IMPERFECT = [Imperfections(delay=3), Imperfections(failed_agents=(1, 4), failure_time=0.7),
             Imperfections(failed_agents=(0,), failure_time=0.3, failure_mode="freeze"),
             Imperfections(turn_rate_scale=0.6),
             Imperfections(delay=2, failed_agents=(2,), failure_time=0.5, failure_mode="freeze", turn_rate_scale=0.8),
             Imperfections(delay=500), Imperfections(noise_z=2.0, seed=1), Imperfections(noise_theta=0.2, seed=2),
             Imperfections(noise_z=1.0, noise_theta=0.1, delay=2, failed_agents=(3,), failure_time=1.0, seed=3),
             Imperfections(noise_z=50.0, seed=4), Imperfections(noise_z=5000.0, seed=5), Imperfections()]


def _pointwise_off(controller):
    """The same law in a class that does not declare ``pointwise``: the reference loop runs it, its Channel applying
    the imperfections."""
    cls = type(f"Reference{type(controller).__name__}", (type(controller),), {})
    return cls(**{f.name: getattr(controller, f.name) for f in dataclasses.fields(controller) if f.init})


@pytest.mark.parametrize("controller", [BLFController(), LloydIntegrator(1.0), RobotariumLloyd()],
                         ids=["unicycle", "integrator", "diff-drive"])
def test_the_engine_applies_noise_delays_failures_and_weaker_bounds_as_the_reference_channel(controller):
    # the engine's sensing (each run's noise stream, measured centres moved inside, the measured cells) and actuation
    # (delay line, failures, clipped turn rates) against the reference loop's Channel: the same states, inputs held
    # and commanded, centroids and H bit for bit (V to rounding: the loops sum it apart)
    robot = isinstance(controller, RobotariumLloyd)
    imps = [replace(imp, noise_z=imp.noise_z * 2e-3) if robot else imp for imp in IMPERFECT]  # a 2-wide arena
    scs = [scenarios.robotarium(6, seed=k) if robot else scenarios.sim6(seed=k) for k in range(len(imps))]
    out = simulate_batch(scs, controller, dt=0.05, duration=2.0, imperfections=imps)
    assert [r.engine for r in out] == ["batch"] * len(scs)
    ref_ctrl = _pointwise_off(controller)
    for s, imp, res in zip(scs, imps, out, strict=True):
        ref = simulate(s, ref_ctrl, dt=0.05, duration=2.0, imperfections=imp)
        assert ref.engine == "reference" and res.status == ref.status
        for f in ("t", "pose", "z", "u", "centroid", "H"):
            assert np.array_equal(getattr(res, f), getattr(ref, f), equal_nan=True), (imp, f)
        # the smallest slack: the kernel's and Region.slack's, to rounding
        assert np.nanmax(np.abs(res.min_slack - ref.min_slack)) <= 1e-12 * s.region.diameter
        assert (res.u_command is None) == (ref.u_command is None) == imp.ideal
        if not imp.ideal:
            assert np.array_equal(res.u_command, ref.u_command, equal_nan=True)
            acts = imp.delay or imp.failed_agents or (imp.turn_rate_scale < 1 and res.agent != "integrator")
            if acts:  # an integrator does not turn; noise changes the command itself
                assert not np.array_equal(res.u, res.u_command)  # the imperfection acted (the test can fail)
            noisy = imp.noise_z > 0 or (imp.noise_theta > 0 and res.agent != "integrator")
            if noisy:  # against the same seed's ideal run: the measurements changed the commands
                same_start = simulate(s, controller, dt=0.05, duration=2.0)
                assert not np.array_equal(res.u_command, same_start.u)
        close(res, ref, 1e-12)
        same(res, simulate(s, controller, dt=0.05, duration=2.0, imperfections=imp))  # alone: the same run


def test_a_delayed_run_that_leaves_records_the_exit_as_the_reference_loop():
    s, imp = scenarios.paper(), Imperfections(delay=4, turn_rate_scale=0.9)
    eng = simulate(s, UnsaturatedUnicycle(1e-3), dt=0.05, duration=40.0, imperfections=imp)
    ref = simulate(s, _pointwise_off(UnsaturatedUnicycle(1e-3)), dt=0.05, duration=40.0, imperfections=imp)
    assert eng.engine == "batch" and ref.engine == "reference" and str(eng.status.code) == "left_region"
    assert eng.status == ref.status
    for f in ("t", "pose", "z", "u", "u_command", "centroid"):
        assert np.array_equal(getattr(eng, f), getattr(ref, f), equal_nan=True), f
    assert np.nanmax(np.abs(eng.min_slack - ref.min_slack)) <= 1e-12 * s.region.diameter
    assert np.isnan(eng.u_command[-1]).all() and not np.isnan(eng.u_command[-2]).any()


def test_message_loss_stays_the_reference_loops():
    s = scenarios.sim6(seed=0)
    for imp in (Imperfections(message_loss=0.2), Imperfections(message_loss=0.2, delay=1, noise_z=0.5)):
        assert simulate(s, BLFController(), dt=0.05, duration=0.3, imperfections=imp).engine == "reference"
        assert batch_obstacles(s, BLFController(), imp) == (
            "it has message loss (message_loss=0.2), which only the reference loop applies",)
    with pytest.raises(ValueError, match=r"run 0 is not supported by the batch engine: it has message loss "
                                         r"\(message_loss=0.2\)"):
        simulate_batch([s], BLFController(), dt=0.05, duration=0.3, imperfections=Imperfections(message_loss=0.2),
                       engine="batch")


def test_measured_centres_the_kernel_flags_send_the_run_to_the_reference_loop(monkeypatch):
    # two agents 1e-10 D apart in their measurements: the true cells are fine, the measured ones are not the kernel's
    region = Region.rectangle(0, 0, 1, 1)
    s = Scenario(region, [[0.2, 0.3, 0.0], [0.8, 0.3, 0.0], [0.5, 0.7, 0.0]], v=0.1, omega0=0.5, w_max=1.0)

    class Collide(BLFController):  # the measurement's effect, as a noise that puts agent 1 on agent 0
        pointwise = True

    from coverage_ctrl.simulation import ensemble

    real = ensemble._Sensing.measure

    def measure(self, z, pose, v, omega0, live, stack):
        z_seen, pose_seen = real(self, z, pose, v, omega0, live, stack)
        z_seen[1] = z_seen[0] + [1e-10, 0.0]
        return z_seen, pose_seen

    monkeypatch.setattr(ensemble._Sensing, "measure", measure)
    res = simulate(s, Collide(), dt=0.05, duration=0.2, imperfections=Imperfections(noise_z=1e-3))
    assert res.engine == "reference"  # the reference loop ran it, on its own measurements


# --- an attack's finds on the engine's moving densities and imperfections (issue 27) --------------------------------


class _UniformSnapshots:
    """A user's moving density whose snapshots are ``Uniform(value)``."""

    def __init__(self, value: float) -> None:
        self.value = value

    def at(self, t):
        return Uniform(self.value)

    def rate_values(self, q, t):
        return np.zeros(len(q))


def test_a_moving_density_with_uniform_snapshots_gives_the_reference_loops_h():
    # found: H was 1/3 of the reference loop's for snapshots Uniform(3) (the kernel read phi = 1)
    s = replace(scenarios.paper(), density=_UniformSnapshots(3.0))
    a = simulate(s, BLFController(), dt=0.1, duration=2.0)
    b = simulate(s, BLFController(), dt=0.1, duration=2.0, engine="reference")
    assert a.engine == "batch"
    close(a, b, 1e-12)
    static = simulate(replace(scenarios.paper(), density=Uniform(3.0)), BLFController(), dt=0.1, duration=2.0)
    same(a, static)  # the run on the static density it always is


class _Jump:
    """A pointwise integrator law that puts agent 0 exactly on the paper region's lower-right edge at t = 0.1 s."""

    pointwise = True
    name = "jump"
    claims = frozenset()
    agent = "integrator"
    U0 = np.array([float.fromhex("0x1.abfb8e195a4e8p+11"), float.fromhex("0x1.aca220f362f1dp+7")])

    def inputs(self, obs):
        u = np.zeros((len(obs.z), 2))
        if obs.t == 0:
            u[::3] = self.U0
        return u


def test_a_centre_on_the_wall_by_region_slack_has_left_in_both_loops():
    # found: the kernel's slack was 2.8e-14 where Region.slack (the reference loop's) was 0: the engine's run
    # completed, the reference loop's left the region at t = 0.1 s
    p = scenarios.paper()
    a = simulate(p, _Jump(), dt=0.1, duration=1.0)
    b = simulate(p, _Jump(), dt=0.1, duration=1.0, engine="reference")
    assert a.engine == "batch" and str(b.status.code) == "left_region"
    assert a.status == b.status
    for f in ("t", "pose", "z", "min_slack"):
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f


class _Guarded:
    """A pointwise law that refuses (ControllerFailure) to act on a huge BLF gradient."""

    pointwise = True
    name = "guarded"
    claims = frozenset()
    law = UnsaturatedUnicycle(1e-3)

    def inputs(self, obs):
        if np.abs(obs.g).max() > 1e5:
            raise ControllerFailure("gradient too large")
        return self.law.inputs(obs)


def test_one_runs_controller_failure_leaves_the_other_runs_to_the_engine():
    # found: one run's ControllerFailure sent its whole batch to the reference loop (its company changed the others)
    p = scenarios.paper()
    q = scenarios.restart(p, seed=3)
    alone = simulate(q, _Guarded(), dt=0.1, duration=25.0)
    both = simulate_batch([p, q], _Guarded(), dt=0.1, duration=25.0)
    assert [r.engine for r in both] == ["reference", "batch"] and alone.engine == "batch"
    assert str(both[0].status.code) == "controller_failed"
    same(both[1], alone)


def test_a_bad_failed_agent_index_names_its_run():
    p = scenarios.paper()
    with pytest.raises(ValueError, match=r"run 1: failed_agents must be < 3 \(the number of agents\); got \[5\]"):
        simulate_batch([p, p], BLFController(), dt=0.1, duration=0.3,
                       imperfections=[None, Imperfections(failed_agents=(5,))])


def test_a_moving_density_whose_snapshot_is_not_a_density_is_refused_in_both_loops():
    # found: a snapshot of None tessellated as the default uniform density in the reference loop, silently
    g = scenarios.moving_gaussian().density

    class Gap:
        def at(self, t):
            return None if 0.2 <= t < 1.0 else g.at(t)

        def rate_values(self, q, t):
            return g.rate_values(q, t)

    s = scenarios.moving_gaussian()
    gap = Scenario(s.region, s.pose0, v=s.v, omega0=s.omega0, w_max=s.w_max, density=Gap(), duration=s.duration)
    for engine in ("auto", "reference"):
        with pytest.raises(TypeError, match=r"density.at\(0.2\) must return a Density \(e.g. a GaussianMixture\); "
                                            r"got NoneType"):
            simulate(gap, LloydIntegrator(1.0), dt=0.05, duration=0.5, engine=engine)


@dataclasses.dataclass(frozen=True)
class _FailsOnSlowRobots(BLFController):
    """A pointwise BLF law that refuses to act on robots slower than 1.8 rad/s from t = 0.5 s."""

    pointwise = True

    def inputs(self, obs):
        if obs.t >= 0.5 and np.any(np.asarray(obs.w_max) < 1.8):
            raise ControllerFailure("motor too weak")
        return super().inputs(obs)


def test_a_noisy_run_that_stops_mid_run_leaves_its_batch_going():
    # found: the stopped run's centres turned NaN and the next step's measurement refused them, for the whole batch
    fast = scenarios.sim6(seed=0)
    slow = replace(scenarios.sim6(seed=1), w_max=scenarios.sim6(seed=1).w_max * 0.85)
    noisy = Imperfections(noise_theta=0.01, seed=1)
    for imps in ([Imperfections(), noisy], [noisy, noisy]):
        out = simulate_batch([fast, slow], _FailsOnSlowRobots(), dt=0.05, duration=2.0, imperfections=imps)
        assert [(r.engine, str(r.status.code)) for r in out] == [("batch", "completed"),
                                                                  ("reference", "controller_failed")]
        same(out[0], simulate(fast, _FailsOnSlowRobots(), dt=0.05, duration=2.0, imperfections=imps[0]))
