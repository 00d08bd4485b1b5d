"""The barrier's true growth (coverage_ctrl.paper.barrier) and the tracked table it writes."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import Region, tessellate
from coverage_ctrl.control.blf import blf_values
from coverage_ctrl.paper import barrier as B

TABLE = Path(__file__).resolve().parents[1] / "reports" / "ledger"
SQUARE = Region.rectangle(0, 0, 1, 1)


@pytest.mark.parametrize("seed", range(6))
def test_the_line_family_formula_is_the_package_s_v(seed):
    """The one-dimensional V (written in gaps) against tessellate + blf_values of the same centres."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    y = np.sort(rng.uniform(0.01, 0.99, n))
    gaps = np.append(np.diff(y), 1 - y[-1])
    z = np.column_stack([np.full(n, 0.5), y])
    assert B.line_v(float(y[0]), gaps) == pytest.approx(float(blf_values(tessellate(z, SQUARE), SQUARE).sum()),
                                                         rel=1e-10, abs=1e-14)


def test_four_agents_at_slack_1e_8_keep_v_below_0_54_fresh_and_in_the_tracked_table():
    fresh = B.line_family(1e-8, 4)
    assert fresh.V <= 0.54 and fresh.V_package == pytest.approx(fresh.V, rel=1e-9)
    rows = pd.read_csv(TABLE / "barrier_min.csv")
    row = rows[(rows.n == 4) & np.isclose(rows.slack, 1e-8, rtol=1e-9, atol=0)].iloc[0]
    assert row.min_V_found <= 0.54
    assert row.V_line == pytest.approx(fresh.V, rel=1e-6)  # the table regenerates


def test_the_tracked_table_is_the_minimum_of_its_searches_and_its_fit_meets_the_derived_law_for_small_n():
    rows = pd.read_csv(TABLE / "barrier_min.csv")
    assert set(rows.n) == {2, 3, 4, 6, 8, 12, 16} and rows.slack.min() <= 1e-16
    searches = rows[["V_line", "V_line_2d", "V_random_2d"]].min(axis=1, skipna=True)
    assert np.allclose(rows.min_V_found, searches, rtol=0, atol=0)
    growth = pd.read_csv(TABLE / "barrier_growth.csv").set_index("n")
    for n in (2, 3):
        assert growth.loc[n, "b_fit"] == pytest.approx(B.growth_exponent(n), rel=0.02)
    # the fit is recomputed from the table, not trusted
    again = pd.DataFrame(B.fit_growth(rows)).set_index("n")
    assert np.allclose(again.b_fit, growth.b_fit, rtol=1e-9)
    # more agents, smaller V at the same slack: the barrier weakens with N
    tiny = rows[np.isclose(rows.slack, 1e-12, rtol=1e-9, atol=0)].sort_values("n")
    assert (np.diff(tiny.min_V_found.to_numpy()) < 0).all()


def test_the_derived_exponent_matches_a_fresh_fit_for_two_agents():
    rows = [{"n": 2, "slack": s, "V_line": B.line_family(s, 2).V} for s in (1e-10, 1e-12, 1e-14)]
    assert B.fit_growth(rows)[0]["b_fit"] == pytest.approx(1 / 3, rel=1e-3)


def test_bad_arguments_are_refused_with_the_range():
    with pytest.raises(ValueError, match=r"s must be in \[1e-30, 1/\(2N\)\) = \[1e-30, 0.125\); got 0.2"):
        B.line_family(0.2, 4)
    for bad in (0, -1, True, 1.5, 1025):
        with pytest.raises(ValueError, match=r"n must be an int in \[1, 1000\]"):
            B.growth_exponent(bad)
    with pytest.raises(ValueError, match="n must be an int"):
        B.line_family(0.01, 0)
    with pytest.raises(ValueError, match="starts must be an int >= 1"):
        B.line_family(0.01, 2, starts=0)
    with pytest.raises(ValueError, match="gaps must be"):
        B.line_v(0.1, [-0.2, 1.1])
    with pytest.raises(ValueError, match="gaps must sum to 1 - s"):
        B.line_v(0.1, [0.1, 0.1])
    with pytest.raises(ValueError, match=r"s must be in \(0, 1\)"):
        B.line_v(1.5, [0.5])
    with pytest.raises(ValueError, match="smallest must be an int >= 2"):
        B.fit_growth([{"n": 2, "slack": 1e-2, "V_line": 1.0}], smallest=1)
    with pytest.raises(ValueError, match="must not repeat"):
        B.fit_growth([{"n": 2, "slack": 1e-2, "V_line": 1.0}] * 2)
    with pytest.raises(ValueError, match="finite slack > 0"):
        B.fit_growth([{"n": 2, "slack": -1e-2, "V_line": 1.0}, {"n": 2, "slack": 1e-3, "V_line": 2.0}])
    with pytest.raises(ValueError, match="maxiter must be"):
        B.barrier_search(ns=(2,), slacks=(1e-2,), maxiter=0)
