"""verify's output stays clean: no Hypothesis deprecation warning about assume() (issue 14)."""

import warnings

import pytest

pytest.importorskip("hypothesis")

from hypothesis import assume
from hypothesis import strategies as st
from hypothesis.errors import HypothesisDeprecationWarning

from coverage_ctrl.verification.core import Outcome, Property, Subject
from coverage_ctrl.verification.runner import run_property


def _check(subject, x):
    assume(x % 7 != 3)  # as the real properties do (a stencil that changes topology, ...)
    return Outcome(ok=x < 50, value=float(x), detail=f"x={x}")


PROP = Property("synthetic", claim="x < 50", value="x", strategy=st.integers(0, 1000), check=_check,
                applies=lambda s: True)


def test_calling_a_check_outside_hypothesis_is_what_warns():
    with pytest.warns(HypothesisDeprecationWarning, match="assume"):
        _check(None, 5)


def test_minimising_a_counterexample_never_calls_assume_outside_hypothesis():
    with warnings.catch_warnings():
        warnings.simplefilter("error", HypothesisDeprecationWarning)
        res = run_property(PROP, Subject("s", note="synthetic"), profile="dev", max_examples=60, minimise=True)
    assert res.violations > 0
    assert res.counterexample.startswith("x=50 |")  # the minimal failing case, with its own outcome
