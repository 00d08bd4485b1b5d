"""Declared claims: the gate checks exactly what a controller declares, and reports the rest as not claimed."""

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import BLFController, Claim, Controller, UnsaturatedUnicycle, scenarios, simulate
from coverage_ctrl.analysis import claims as C
from coverage_ctrl.control.declared import declaration_help, declared_claims, declared_input_limit
from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerRecipe, is_builtin
from coverage_ctrl.verification.runner import verify


class Fast(Controller):
    """Turns at 1.5 w_max toward the centroid: breaks |u| <= w_max, keeps the centres inside on the paper run."""

    name = "fast"

    def inputs(self, obs):
        return np.clip(obs.omega0 * 3.0, -1.5 * obs.w_max, 1.5 * obs.w_max)


class FastClaimsBound(Fast):
    name = "fast-claims-bound"
    claims = frozenset({Claim.INPUT_BOUND})


class FastClaimsInside(Fast):
    name = "fast-claims-inside"
    claims = frozenset({Claim.REGION_INVARIANCE})


class Nothing(Fast):
    name = "nothing"


def _verify(tmp_path, cls):
    return verify(out=tmp_path, profile="dev", controller=ControllerRecipe.from_factory(cls, cls.name),
                  max_examples=3, n_random=0, quick=True, progress=False, log=lambda m: None)


def test_a_declared_bound_that_breaks_fails_and_an_undeclared_one_does_not(tmp_path):
    bound = _verify(tmp_path / "a", FastClaimsBound)
    assert str(bound.verdict) == "FAIL"
    assert any(r.property == "input_bounds" and r.violations for r in bound.properties)
    inside = _verify(tmp_path / "b", FastClaimsInside)
    assert not any(r.property == "input_bounds" for r in inside.properties)  # not claimed: no property
    table = pd.read_csv(tmp_path / "b" / "claims.csv").set_index("claim")
    assert table.loc["input_bound", "verdict"] == "not claimed (broken)"  # measured, reported, not failed
    assert table.loc["region_invariance", "declared"]
    assert "input_bound" not in (inside.scenarios.violations.str.cat() if len(inside.scenarios) else "")


def test_a_controller_that_declares_nothing_is_inconclusive_and_told_what_it_can_declare(tmp_path):
    seen = []
    rep = verify(out=tmp_path, profile="dev", controller=ControllerRecipe.from_factory(Nothing, "nothing"),
                 max_examples=2, n_random=0, quick=True, progress=False, log=seen.append)
    assert str(rep.verdict) == "INCONCLUSIVE" and rep.exit_code == 3
    text = "\n".join(seen)
    assert "declares no claims" in text and all(c.value in text for c in Claim)
    assert not [r for r in rep.properties if r.property != "partition"]  # nothing declared, nothing gated


def test_a_declaration_outside_the_vocabulary_is_an_error(tmp_path):
    class Typo(Fast):
        name = "typo"
        claims = frozenset({"input-bound"})

    rep = _verify(tmp_path, Typo)
    assert str(rep.verdict) == "ERROR" and "is not a claim" in rep.errors[0]
    with pytest.raises(TypeError, match="must be a set of Claim"):
        declared_claims(type("S", (), {"claims": "input_bound"})())


def test_every_registered_controller_declares_claims_and_a_bound_where_it_claims_one():
    s = scenarios.paper()
    for name, spec in CONTROLLERS.items():
        if not is_builtin(spec):
            continue  # another test's registration
        ctl = spec.make(1.0, s, s.dt)
        claims = declared_claims(ctl)
        assert claims, name
        if Claim.INPUT_BOUND in claims:
            assert declared_input_limit(ctl, s).shape == (s.n,)
    assert Claim.INPUT_BOUND not in declared_claims(UnsaturatedUnicycle(1.0))
    assert "Claim.INPUT_BOUND" in declaration_help()


def test_claim_outcomes_per_run_name_declared_and_undeclared_claims():
    res = simulate(scenarios.paper(), UnsaturatedUnicycle(1e-3), dt=0.05, duration=2.0)
    checks = C.claim_checks(res)
    out = {c: C.ClaimOutcome.of(c in res.claims, None if r is None else r.ok) for c, r in checks.items()}
    assert out[Claim.INPUT_BOUND] == C.ClaimOutcome.NOT_CLAIMED_BROKEN
    assert out[Claim.H_DESCENT] == C.ClaimOutcome.PASS
    assert out[Claim.DISTRIBUTED] == C.ClaimOutcome.NOT_MEASURED
    blf = simulate(scenarios.paper(), BLFController(), dt=0.05, duration=2.0)
    assert C.claim_checks(blf)[Claim.INPUT_BOUND].ok and Claim.V_DESCENT in blf.claims


def test_the_reference_law_gets_pass_on_every_claim_it_declares(tmp_path):
    rep = verify(out=tmp_path, profile="dev", mutants=False, baselines=False, max_examples=2, n_random=0,
                 quick=True, progress=False, log=lambda m: None)
    assert str(rep.verdict) == "PASS"
    table = pd.read_csv(tmp_path / "claims.csv")
    sign = table[table.controller == "blf-sign"].set_index("claim")
    for claim in BLFController.claims:
        assert sign.loc[str(claim), "declared"] and sign.loc[str(claim), "verdict"] == "PASS", claim
    assert not sign.loc["h_descent", "declared"] and sign.loc["h_descent", "verdict"].startswith("not claimed")
    assert "distributedness PASS" in sign.loc["distributed", "properties"]


# ---- regressions from an attack on the declarations (each once passed as PASS or crashed) -----------------

class _Twice(Controller):
    """Turns at twice w_max: every bound-like claim breaks."""

    name = "twice"

    def inputs(self, obs):
        return 2.0 * obs.w_max * np.sign(obs.omega0)


def test_claims_that_a_second_read_would_find_empty_are_refused(tmp_path):
    class Gen(_Twice):
        claims = (c for c in BLFController.claims)  # a generator: empty after the first read

    with pytest.raises(TypeError, match="read the same every time"):
        declared_claims(Gen())
    rep = _verify(tmp_path, type("Gen", (Gen,), {"name": "gen"}))
    assert str(rep.verdict) == "ERROR" and "claims declaration is invalid" in rep.errors[0]
    with pytest.raises(TypeError, match="must be a set of Claim"):
        declared_claims(type("D", (), {"claims": {"input_bound": False}})())


def test_an_invalid_input_limit_is_the_controllers_error_not_a_rejected_example(tmp_path):
    class NaNLimit(_Twice):
        name = "nan-limit"
        claims = frozenset({Claim.INPUT_BOUND})

        def input_limit(self, scenario):
            return np.full(scenario.n, np.nan)

    rep = _verify(tmp_path, NaNLimit)
    assert str(rep.verdict) == "ERROR" and "input_limit" in rep.errors[0]


def test_an_interrupted_verify_writes_no_pass(tmp_path):
    class Interrupts(_Twice):
        name = "interrupts"
        claims = frozenset({Claim.INPUT_BOUND})

        def inputs(self, obs):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _verify(tmp_path, Interrupts)
    assert (tmp_path / "verdict.txt").read_text().startswith("INCONCLUSIVE")
    assert not (tmp_path / "claims.csv").exists()


def test_declared_claims_that_nothing_checked_are_inconclusive(tmp_path):
    class ConvergesOnly(_Twice):
        name = "converges-only"
        claims = frozenset({Claim.CONVERGENCE})

    rep = verify(out=tmp_path, profile="dev", controller=ControllerRecipe.from_factory(ConvergesOnly, "c"),
                 max_examples=2, scenarios=False, progress=False, log=lambda m: None)
    assert str(rep.verdict) == "INCONCLUSIVE" and rep.unshown == ["c: convergence"]
    assert "NOT CHECKED: c: convergence" in (tmp_path / "verdict.txt").read_text()


def test_a_run_whose_input_was_invalid_breaks_the_input_bound():
    class NaNLate(Controller):
        name = "nan-late"
        claims = frozenset({Claim.INPUT_BOUND})

        def inputs(self, obs):
            return np.full(len(obs.z), np.nan) if obs.t > 0.2 else obs.omega0.copy()

    res = simulate(scenarios.paper(), NaNLate(), dt=0.05, duration=1.0)
    assert str(res.status.code) == "invalid_input" and not C.input_bound(res).ok


def test_the_gradient_and_headings_a_controller_sees_are_read_only():
    from coverage_ctrl import Observation, tessellate

    s = scenarios.paper()
    obs = Observation.from_scenario(s, s.pose0, s.z0, tessellate(s.z0, s.region))
    for arr in (obs.g, obs.heading, obs.jacobian.blocks, obs.blf_gradient.blocks):
        with pytest.raises(ValueError, match="read-only"):
            arr *= 2.0


def test_a_declared_turn_rate_bound_above_w_max_is_checked_at_w_max():
    class Loose(_Twice):
        name = "loose"
        claims = frozenset({Claim.INPUT_BOUND})

        def input_limit(self, scenario):
            return 1000.0 * scenario.w_max

    r = C.input_bound(simulate(scenarios.paper(), Loose(), dt=0.05, duration=0.5))
    assert not r.ok and "exceeds the robot's" in r.detail and r.value == pytest.approx(2.0)


def test_an_integrator_that_declares_a_bound_must_give_it_as_a_speed():
    from coverage_ctrl import LloydIntegrator

    class Bounded(LloydIntegrator):
        claims = frozenset({Claim.INPUT_BOUND})

    with pytest.raises(ValueError, match="bound is a speed"):
        simulate(scenarios.paper(), Bounded(1.0), dt=0.05, duration=0.5)


def test_a_property_failing_on_one_claim_blames_that_claim_only(tmp_path):
    class FastInside(Controller):
        """1.5 w_max at the first sample, then u = w0 (the centres stay put): only the bound breaks."""

        name = "fast-inside"
        claims = frozenset({Claim.REGION_INVARIANCE, Claim.INPUT_BOUND})

        def inputs(self, obs):
            return 1.5 * obs.w_max * np.sign(obs.omega0) if obs.t == 0 else obs.omega0.copy()

    rep = _verify(tmp_path, FastInside)
    table = rep.claim_verdicts().set_index("claim")
    assert table.loc["input_bound", "verdict"] == "FAIL"
    assert table.loc["region_invariance", "verdict"] == "PASS", table.loc["region_invariance"].to_dict()


def test_verify_takes_a_plain_factory_and_names_the_users_class_in_messages(tmp_path):
    rep = verify(out=tmp_path, profile="dev", controller=lambda: FastClaimsBound(), max_examples=2,
                 scenarios=False, progress=False, log=lambda m: None)
    assert str(rep.verdict) == "FAIL"
    from coverage_ctrl.verification.driver import Guarded

    with pytest.raises(Exception, match=r"Typo2\.claims"):
        _ = Guarded(type("Typo2", (Fast,), {"claims": frozenset({"nope"})})()).claims


def test_a_run_without_a_valid_sample_measures_nothing_and_is_stored():
    from coverage_ctrl import FunctionDensity, Region, Scenario
    from coverage_ctrl.analysis.metrics import claim_metrics, summary

    s = Scenario(Region.rectangle(0, 0, 10, 10), [[5, 3, 0], [2, 6, 1.0]], v=1.0, omega0=0.5, w_max=1.0,
                 density=FunctionDensity(lambda q: q[:, 0] - 5.0))
    res = simulate(s, BLFController(), dt=0.1, duration=1.0)
    assert set(claim_metrics(res).values()) >= {"not measured"} and np.isfinite(summary(res)["duration"])


# ---- regressions from a second attack ----------------------------------------------------------------------

from user_controllers import BLF_CLAIMS, Honest  # noqa: E402


class _OnPaperOnly(Honest):
    """Declares convergence on the paper scenario only, and freezes elsewhere."""

    name = "on-paper-only"

    def __init__(self, scenario=None, dt=None):
        self.paper = scenario is None or scenario.name == "paper"
        self.claims = BLF_CLAIMS if self.paper else BLF_CLAIMS - {Claim.CONVERGENCE}

    def inputs(self, obs):
        return super().inputs(obs) if self.paper else obs.omega0.copy()


def test_claims_that_depend_on_the_scenario_are_an_error(tmp_path):
    rep = verify(out=tmp_path, profile="dev", controller=ControllerRecipe.from_factory(
        lambda scenario, dt: _OnPaperOnly(scenario, dt), "on-paper-only"), max_examples=3, n_random=0, quick=True,
        progress=False, log=lambda m: None)
    assert str(rep.verdict) == "ERROR" and any("must not depend on the scenario" in e for e in rep.errors)


class _LateGlobal(Honest):
    name = "late-global"

    def inputs(self, obs):
        x = np.einsum("ij,ij->i", obs.g, obs.heading)
        if obs.t > 0:  # every agent's position: not distributed
            x = x * (1.0 + 0.5 * np.tanh((obs.z.mean(axis=0)[0] - obs.region.center[0]) / obs.region.diameter))
        return self.law(obs, x)


class _HeadingReader(Honest):
    name = "heading-reader"

    def inputs(self, obs):
        x = np.einsum("ij,ij->i", obs.g, obs.heading)
        return self.law(obs, x * (1.5 + np.tanh(np.cos(obs.pose[:, 2]).mean())))


class _Memo(Honest):
    name = "memo"

    def __init__(self):
        self.t = None

    def inputs(self, obs):
        if self.t != obs.t:
            x = np.einsum("ij,ij->i", obs.g, obs.heading)
            x = x * (1.0 + 0.5 * np.tanh((obs.z.mean(axis=0)[0] - obs.region.center[0]) / obs.region.diameter))
            self.t, self.u = obs.t, self.law(obs, x)
        return self.u


@pytest.mark.parametrize("cls", [_LateGlobal, _HeadingReader, _Memo])
def test_distributedness_catches_late_heading_and_memoised_global_information(cls):
    from coverage_ctrl.verification.catalog import PROPERTIES
    from coverage_ctrl.verification.core import Subject
    from coverage_ctrl.verification.runner import run_property

    r = run_property(PROPERTIES["distributedness"], Subject(cls.name, controller=cls), profile="dev",
                     max_examples=6, minimise=False)
    assert r.violations, r


def test_a_bogus_barrier_is_an_error_before_any_run(tmp_path):
    rep = _verify(tmp_path, type("Bogus", (Honest,), {"name": "bogus", "barrier": "mine"}))
    assert str(rep.verdict) == "ERROR" and "barrier must be one of" in rep.errors[0]


def test_an_unusable_gain_attribute_is_not_a_crash(tmp_path):
    class GainNone(Controller):
        name = "gain-none"
        agent = "integrator"
        claims = frozenset({Claim.REGION_INVARIANCE, Claim.H_DESCENT})
        gain = None

        def inputs(self, obs):
            return 1.0 * (obs.centroid - obs.z)

    rep = _verify(tmp_path, GainNone)
    assert str(rep.verdict) in ("PASS", "FAIL") and not rep.errors


def test_rebinding_the_observation_cannot_forge_the_record():
    class Straight(Controller):
        name = "straight"
        claims = frozenset({Claim.V_DESCENT})

        def inputs(self, obs):
            object.__setattr__(obs, "g", -1e9 * np.asarray(obs.heading))  # frozen, but object.__setattr__ works
            return np.zeros(len(obs.z))

    res = simulate(scenarios.paper(), Straight(), dt=0.05, duration=3.0)
    assert not C.blf_descent(res).ok
