"""Basin statistics: the end classes, Wilson intervals, seeded restarts, the study and its tracked table."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

from coverage_ctrl import Region, simulate
from coverage_ctrl.analysis.basin import EndClass, classify_end, wilson_interval
from coverage_ctrl.paper import basin_study as B
from coverage_ctrl.paper.experiments import load_stored
from coverage_ctrl.simulation import scenarios as sc

LEDGER = Path(__file__).resolve().parents[1] / "reports" / "ledger"


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (1, 1000), (500, 1000), (999, 1000)])
def test_wilson_interval_is_the_score_interval(k, n):
    lo, hi = wilson_interval(k, n)
    assert 0 <= lo <= k / n <= hi <= 1
    # the score interval is where the two-sided score test does not reject: scipy's own implementation
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert (float(lo), float(hi)) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_wilson_interval_refuses_impossible_counts():
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(5, 4)
    with pytest.raises(ValueError, match="confidence must be in"):
        wilson_interval(1, 4, confidence=1.0)


def test_classify_end_names_the_paper_s_non_cvt_minimum_of_v():
    """The paper run's end (sign law, 400 s) is near the strict local minimum of V that is no CVT."""
    s = sc.paper()
    res = simulate(s, __import__("coverage_ctrl").BLFController(), record_every=100)
    rep = classify_end(res.z[-1], s.region)
    assert rep.kind is EndClass.V_CRITICAL, rep.message
    stored = load_stored(LEDGER).get("v_critical")
    if stored is not None:  # the ledger's stored critical point is the one found here
        assert rep.V_found == pytest.approx(float(stored.V.iloc[0]), rel=1e-6)


def test_classify_end_refuses_bad_input_and_flags_states_outside():
    sq = Region.rectangle(0, 0, 1, 1)
    with pytest.raises(ValueError, match="shape"):
        classify_end(np.zeros(3), sq)
    with pytest.raises(ValueError, match="near must be"):
        classify_end([(0.5, 0.5)], sq, near=0.0)
    assert classify_end([(0.5, 1.5)], sq).kind is EndClass.NOT_CONVERGED


def test_restart_is_seeded_inside_and_refuses_an_impossible_disc():
    base = sc.lab(0)
    a, b, c = sc.restart(base, 7), sc.restart(base, 7), sc.restart(base, 8)
    assert np.array_equal(a.pose0, b.pose0) and not np.array_equal(a.pose0, c.pose0)
    assert np.all(a.region.slack(a.z0).min(axis=1) >= 0.02 * base.region.diameter)
    assert (a.v == base.v).all() and a.dt == base.dt and a.duration == base.duration
    near = sc.restart(base, 1, around=B.lab_grid(), radius=100.0, margin=150.0)
    assert np.all(np.linalg.norm(near.z0 - B.lab_grid(), axis=1) <= 100.0)
    with pytest.raises(ValueError, match="radius must be"):
        sc.restart(base, 1, around=B.lab_grid(), radius=-1.0)
    with pytest.raises(ValueError, match=r"around must have shape \(6, 2\)"):
        sc.restart(base, 1, around=B.lab_grid()[:2], radius=1.0)
    with pytest.raises(ValueError, match="no point of the disc"):
        sc.restart(base, 1, around=B.lab_grid() * 0 + 25.0, radius=1.0, margin=150.0)


def test_the_study_is_the_same_on_dask_and_the_lab_starts_include_the_grid():
    local = B.basin_runs(["blf-sign"], ["paper"], starts=4, chunk=2, progress=False)
    dask = B.basin_runs(["blf-sign"], ["paper"], starts=4, chunk=2, scheduler="local", progress=False)
    assert pd.DataFrame(local).equals(pd.DataFrame(dask))
    strata = [k for k, _ in B.basin_starts("lab", 1000)]
    assert strata.count("grid+100") == 100 and strata.count("grid+300") == 100 and strata.count("uniform") == 800
    with pytest.raises(ValueError, match="controllers must be registered"):
        B.basin_runs(["nope"], ["paper"], starts=1)


def test_the_tracked_basin_table_has_1000_runs_per_cell_with_intervals_recomputed_from_its_runs():
    runs = pd.read_csv(LEDGER / "basin_runs.csv")
    table = pd.read_csv(LEDGER / "basin.csv")
    per_cell = runs.groupby(["controller", "scenario"]).size()
    assert len(per_cell) == len(B.BASIN_CONTROLLERS) * len(B.BASIN_SCENARIOS) and (per_cell >= 1000).all()
    assert set(runs.kind) <= {k.value for k in EndClass}
    again = B.basin_table(runs)
    pd.testing.assert_frame_equal(again.reset_index(drop=True), table.reset_index(drop=True), check_dtype=False)
    lab = runs[runs.scenario == "lab-seed0"]
    assert {"grid+100", "grid+300"} <= set(lab.stratum)  # the referee's near-grid starts are among them
    # the same starts for every controller: the comparison is paired
    starts = runs.groupby("controller").apply(lambda g: tuple(sorted(zip(g.scenario, g.start, strict=True))))
    assert starts.nunique() == 1
