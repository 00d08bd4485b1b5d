import numpy as np
import pytest

from coverage_ctrl import (
    BLFController,
    Controller,
    LloydIntegrator,
    NaiveClip,
    Observation,
    Region,
    Scenario,
    UnsaturatedUnicycle,
    simulate,
    tessellate,
)
from coverage_ctrl.simulation import scenarios


def _obs(scenario: Scenario, pose=None) -> Observation:
    from coverage_ctrl import virtual_centers

    pose = scenario.pose0 if pose is None else pose
    z = virtual_centers(pose, scenario.v, scenario.omega0)
    return Observation(t=0.0, pose=pose, z=z, v=scenario.v, omega0=scenario.omega0, w_max=scenario.w_max,
                       region=scenario.region, tess=tessellate(z, scenario.region))


def test_blf_sign_law_is_eq_11():
    s = scenarios.paper()
    obs = _obs(s)
    u = BLFController().inputs(obs)
    gamma = s.w_max - np.abs(s.omega0)
    x = np.sum(obs.g * np.column_stack([np.cos(s.pose0[:, 2]), np.sin(s.pose0[:, 2])]), axis=1)
    assert np.allclose(u, s.omega0 + gamma * np.sign(s.omega0) * np.sign(x))
    assert np.all(np.isin(np.round(np.abs(u - s.omega0), 12), np.round(gamma, 12)))


def test_blf_sigmoid_law_and_sign_of_zero():
    c = BLFController(switching="sigmoid", eps=2.0)
    assert np.allclose(c.switch(np.array([-2.0, 0.0, 6.0])), [-0.5, 0.0, 0.75])
    assert BLFController().switch(np.array([0.0]))[0] == 0.0


def test_blf_gamma_default_and_bound():
    s = scenarios.paper()
    assert np.allclose(BLFController().gains(s.omega0, s.w_max), 0.5 - np.abs(s.omega0))
    BLFController(gamma=0.2).validate(s)  # 0.2 <= every bound (0.25, 0.3, 0.2)
    with pytest.raises(ValueError, match=r"agent\(s\) 0, 2.*agent 0 has gamma=0.26.*bound 0.25"):
        BLFController(gamma=0.26).validate(s)
    with pytest.raises(ValueError, match="entries"):
        BLFController(gamma=[0.1, 0.1]).validate(s)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [({"switching": "tanh"}, "switching"), ({"switching": "sigmoid"}, "needs eps"),
     ({"eps": 1.0}, "only with"), ({"gamma": -1.0}, "gamma"), ({"gamma": np.nan}, "gamma")],
)
def test_blf_bad_arguments(kw, needle):
    with pytest.raises(ValueError, match=needle):
        BLFController(**kw)


@pytest.mark.parametrize("cls", [UnsaturatedUnicycle, NaiveClip, LloydIntegrator])
@pytest.mark.parametrize("gain", [0.0, -1.0, np.inf])
def test_baseline_gains_must_be_positive(cls, gain):
    with pytest.raises(ValueError, match="gain"):
        cls(gain)


def test_unsaturated_and_clip_laws():
    s = scenarios.paper()
    obs = _obs(s)
    proj = np.sum((obs.z - obs.centroid) * obs.heading, axis=1)
    u = UnsaturatedUnicycle(0.01).inputs(obs)
    assert np.allclose(u, s.omega0 + 0.01 * s.omega0 * s.v * proj)
    assert np.abs(u).max() > 0.5  # far from the CVT the predecessor's law exceeds w_max
    assert np.allclose(NaiveClip(0.01).inputs(obs), np.clip(u, -0.5, 0.5))


def test_unsaturated_law_gives_the_predecessors_centre_velocity():
    # z' = v e (1 - u / w0) = -g v^2 <z - C, e> e
    s = scenarios.paper()
    obs = _obs(s)
    u = UnsaturatedUnicycle(0.003).inputs(obs)
    zdot = s.v[:, None] * obs.heading * (1 - u / s.omega0)[:, None]
    proj = np.sum((obs.z - obs.centroid) * obs.heading, axis=1)
    assert np.allclose(zdot, -(0.003 * s.v**2 * proj)[:, None] * obs.heading)


def test_lloyd_is_an_integrator_law():
    s = scenarios.paper()
    obs = _obs(s)
    assert LloydIntegrator.agent == "integrator"
    assert np.allclose(LloydIntegrator(0.5).inputs(obs), -0.5 * (obs.z - obs.centroid))


def test_a_user_controller_in_a_few_lines_runs():
    class TowardCentroid(Controller):
        name = "toward-centroid"

        def inputs(self, obs):
            to_c = obs.centroid - obs.z
            err = np.arctan2(to_c[:, 1], to_c[:, 0]) - obs.pose[:, 2]
            return np.clip(obs.omega0 + 0.2 * np.sin(err), -obs.w_max, obs.w_max)

    res = simulate(scenarios.paper(), TowardCentroid(), dt=0.1, duration=5.0)
    assert res.ok and res.controller == "toward-centroid" and np.abs(res.u).max() <= 0.5


def test_duck_typed_controller_without_base_class():
    class Spin:
        def inputs(self, obs):
            return obs.omega0.copy()

    res = simulate(scenarios.paper(), Spin(), dt=0.1, duration=3.0)
    assert res.ok
    assert np.allclose(res.z, res.z[0], atol=1e-9)  # u = w0: centres stay put


def test_observation_caches_expensive_terms():
    obs = _obs(scenarios.paper())
    assert obs.jacobian is obs.jacobian and obs.blf_gradient is obs.blf_gradient
    assert obs.g.shape == (3, 2)
    sq = Region.rectangle(0, 0, 1, 1)
    assert isinstance(sq, Region)


@pytest.mark.parametrize(("change", "error", "needle"), [
    ({"z": np.zeros((3, 3))}, ValueError, "Observation.z must have shape (N, 2) with N >= 1; got shape (3, 3)"),
    ({"pose": np.zeros((2, 3))}, ValueError, "Observation.pose must have shape (3, 3) (one per agent of z)"),
    ({"v": np.ones(2)}, ValueError, "Observation.v must have shape (3,) (one per agent of z); got shape (2,)"),
    ({"w_max": np.array([0.5, np.nan, 0.5])}, ValueError, "Observation.w_max must be finite; rows 1 hold NaN"),
    ({"z": np.array([[1.0, 1.0], [np.inf, 2.0], [3.0, 3.0]])}, ValueError, "Observation.z must be finite; rows 1"),
    ({"pose": np.array([[1.0, 1.0, np.inf]] * 3)}, ValueError, "Observation.pose must be finite; rows 0, 1, 2"),
    ({"t": np.nan}, ValueError, "Observation.t must be a finite number (s); got nan"),
    ({"dt": -0.1}, ValueError, "Observation.dt must be None or a finite number >= 0 (s; 0: continuous time); got -0.1"),
    ({"dt": True}, ValueError, "Observation.dt must be None or a finite number >= 0"),
    ({"region": "pentagon"}, TypeError, "Observation.region must be a Region; got str"),
])
def test_an_observation_checks_its_fields_when_made(change, error, needle):
    from dataclasses import replace

    s = scenarios.paper()
    obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region), dt=0.05)
    with pytest.raises(error) as info:
        replace(obs, **change)
    assert needle in str(info.value)


def test_an_observation_accepts_integrators_without_a_heading_and_a_partition_must_match():
    from dataclasses import replace

    s = scenarios.paper()
    obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region))
    pose = np.column_stack([s.z0, np.full(s.n, np.nan)])  # what simulate gives integrator agents
    assert np.isnan(replace(obs, pose=pose).pose[:, 2]).all()
    with pytest.raises(ValueError, match=r"Observation\.tess must be the partition of the 3 agents of z"):
        replace(obs, tess=tessellate(s.z0[:2], s.region))
