"""Registries and agent models (issue 9): one place to add a controller, a scenario or an agent model."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_ctrl import Controller
from coverage_ctrl.apps.sweep import load_spec, run_one
from coverage_ctrl.control.declared import declared_claims
from coverage_ctrl.control.dynamics import AGENT_MODELS, agent_model
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.simulation.registry import (
    CONTROLLERS,
    SCENARIOS,
    ControllerSpec,
    build_controller,
    is_builtin,
    register_controller,
)
from coverage_ctrl.verification.subjects import registered_subjects


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_registered_controller_is_named_by_its_key_and_has_its_agent_model(name):
    spec = CONTROLLERS[name]
    for s in (scenarios.paper(), scenarios.lab(0)):
        ctl = build_controller(name, 0.5, s, 0.05)
        assert ctl.name == name and ctl.agent == spec.agent
        assert declared_claims(ctl) or not is_builtin(spec)  # every built-in declares its claims
    if spec.verify is not None:
        assert spec.verifier().make(scenarios.paper(), 0.05).name == name


def test_verifier_subjects_are_the_registered_controllers_with_their_role():
    ref, base = registered_subjects("reference"), registered_subjects("baseline")
    assert set(ref) == {n for n, c in CONTROLLERS.items() if c.role == "reference" and c.verify}
    assert set(base) == {n for n, c in CONTROLLERS.items() if c.role == "baseline" and c.verify}
    assert all(s.reference for s in ref.values()) and not any(s.reference for s in base.values())


class _Still(Controller):
    name = "test-still"

    def inputs(self, obs):
        return np.array(obs.omega0, dtype=float)


def test_a_registered_user_controller_reaches_the_sweep_and_the_verifier(tmp_path):
    spec = ControllerSpec("test-still", lambda gain, s, dt: _Still(), "no gain", verify=_Still, note="user")
    register_controller(spec)
    try:
        with pytest.raises(ValueError, match="registered already"):
            register_controller(spec)
        path = tmp_path / "spec.toml"
        path.write_text('duration = 0.5\n[grid]\ncontrollers = ["test-still"]\n')
        (run,) = load_spec(path).runs
        rec = run_one(run)
        assert rec["controller"] == "test-still" and rec["status"] == "completed"
        assert "test-still" in registered_subjects("baseline")
    finally:
        CONTROLLERS.pop("test-still", None)
    with pytest.raises(ValueError, match="test-still"):
        load_spec(path)


def test_a_controller_whose_name_is_not_its_key_is_refused():
    spec = ControllerSpec("test-misnamed", lambda gain, s, dt: _Still(), "no gain")
    with pytest.raises(ValueError, match="registry key"):
        spec.make(1.0, scenarios.paper(), 0.05)


def test_scenarios_say_whether_they_use_the_seed_and_n():
    assert SCENARIOS["paper"].build(0, 6).name == SCENARIOS["paper"].build(5, 9).name == "paper"
    assert SCENARIOS["random"].build(1, 4).n == 4 and SCENARIOS["random"].build(2, 5).n == 5
    assert SCENARIOS["lab"].build(1, 99).n == 6  # lab fixes its own N


@pytest.mark.parametrize("name", list(AGENT_MODELS))
def test_agent_models_centre_velocity_is_the_derivative_of_their_exact_step(name):
    model = agent_model(name)
    s = scenarios.paper()
    rng = np.random.default_rng(3)
    u = rng.uniform(-0.5, 0.5, model.input_shape(s.n))
    pose, z = model.initial(s.pose0, s.v, s.omega0)
    np.testing.assert_array_equal(model.centres(pose, s.v, s.omega0), z)
    h = 1e-6
    _, z_h = model.step(pose, s.v, s.omega0, u, h)
    _, z_mh = model.step(pose, s.v, s.omega0, u, -h)
    zdot = model.centre_velocity(pose, s.v, s.omega0, u)
    np.testing.assert_allclose((z_h - z_mh) / (2 * h), zdot, rtol=1e-6, atol=1e-6)
    held = model.hold_input(s.omega0)  # the input that keeps every centre still
    np.testing.assert_allclose(model.step(pose, s.v, s.omega0, held, 0.7)[1], z, atol=1e-9)


@pytest.mark.parametrize(("kw", "error", "needle"), [
    ({"agent": ["unicycle"]}, TypeError, "ControllerSpec.agent must be str; got ['unicycle']"),
    ({"agent": "boat"}, ValueError, "ControllerSpec.agent must be one of ['diff-drive', 'integrator', 'unicycle']; got 'boat'"),
    ({"integrator": 1}, TypeError, "ControllerSpec.integrator must be str; got 1 (int)"),
    ({"integrator": "rk4"}, ValueError, "ControllerSpec.integrator must be one of ('exact', 'euler'); got 'rk4'"),
    ({"needs_dt": None}, TypeError, "ControllerSpec.needs_dt must be bool; got None"),
    ({"color": 3}, TypeError, "ControllerSpec.color must be str or None; got 3"),
])
def test_controller_spec_checks_agent_integrator_and_the_other_fields(kw, error, needle):
    with pytest.raises(error) as info:
        ControllerSpec("test-bad", lambda gain, s, dt: _Still(), "no gain", **kw)
    assert needle in str(info.value)


@pytest.mark.parametrize(("kw", "needle"), [
    ({"build": _Still()}, "build must be a callable build(gain, scenario, dt)"),
    ({"build": lambda gain: _Still()}, "build must accept 3 positional argument(s) (gain, scenario, dt)"),
    ({"build": lambda gain, s, dt: _Still(), "verify": lambda x: _Still()},
     "verify must be callable with no arguments or with (scenario, dt)"),
    ({"build": lambda gain, s, dt: _Still(), "verify": "_Still"},
     "verify must be callable with no arguments or with (scenario, dt)"),
])
def test_a_bad_factory_is_refused_when_the_spec_is_made(kw, needle):
    with pytest.raises(TypeError) as info:
        ControllerSpec("test-bad", gain_mapping="no gain", **kw)
    assert needle in str(info.value) and "'test-bad'" in str(info.value)


def test_scenario_spec_checks_its_factory_and_flags():
    from coverage_ctrl.simulation.registry import ScenarioSpec

    with pytest.raises(TypeError, match=r"build must accept 2 positional argument\(s\) \(seed, n\)"):
        ScenarioSpec("test-bad", lambda seed: scenarios.paper())
    with pytest.raises(TypeError, match=r"ScenarioSpec\.seeded must be bool; got 'no'"):
        ScenarioSpec("test-bad", lambda seed, n: scenarios.paper(), seeded="no")


def test_fingerprint_tells_factories_and_parameters_apart():
    from coverage_ctrl.control.controllers import NaiveClip
    from coverage_ctrl.simulation.registry import fingerprint, is_builtin

    def spec(k, **kw):
        return ControllerSpec("test-fp", lambda gain, s, dt: NaiveClip(k * gain), "gain", **kw)

    assert fingerprint(spec(1.0)) == fingerprint(spec(1.0))  # same code, same closure value
    assert fingerprint(spec(1.0)) != fingerprint(spec(2.0))  # a closure value changed
    assert fingerprint(spec(1.0)) != fingerprint(spec(1.0, needs_dt=True))  # a field changed
    assert is_builtin(CONTROLLERS["lloyd"]) and not is_builtin(spec(1.0))


def test_a_built_controller_must_have_the_agent_model_its_spec_says():
    spec = ControllerSpec("test-still", lambda gain, s, dt: _Still(), "no gain", agent="integrator")
    with pytest.raises(ValueError, match="built one with agent='unicycle'; its spec says agent='integrator'"):
        spec.make(1.0, scenarios.paper(), 0.05)
