"""The leaderboard (``coverage-ctrl compare``): rows per run, intervals, claims, figures, resuming."""

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl.apps.cli import main
from coverage_ctrl.apps.compare import FAMILIES, compare, leaderboard_rows, mean_ci

CTLS = ["lloyd-capped", "blf-sign"]


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    rows = compare(out, quick=True, controllers=CTLS, families=["authors-cases", "pentagon"], seeds=3,
                   duration=1.0, workers=1, progress=False, log=lambda m: None)
    return out, rows


def test_compare_writes_one_row_per_controller_scenario_and_seed(board):
    out, rows = board
    assert len(rows) == len(CTLS) * (3 + 3)  # the authors' three cases, and three seeds of the pentagon
    table = pd.read_csv(out / "leaderboard.csv")
    assert set(table.controller) == set(CTLS) and set(table.family) == {"authors-cases", "pentagon"}
    assert sorted(table[table.family == "authors-cases"].seed.unique().tolist()) == [1, 2, 3]
    ratio = table.H_over_best.to_numpy()
    assert np.all(ratio >= 1 - 1e-12) and np.any(np.isclose(ratio, 1.0))  # the best of each start is 1
    for claim in ("region_invariance", "input_bound", "convergence"):
        assert set(table[f"claim_{claim}"]) <= {"PASS", "FAIL", "not claimed (held)", "not claimed (broken)",
                                                "not measured"}
    assert (table[table.controller == "blf-sign"].claim_h_descent.str.startswith("not claimed")).all()
    assert (out / "leaderboard-authors-cases.png").stat().st_size > 0


def test_the_table_gives_means_with_intervals_and_every_claims_verdict(board):
    out, rows = board
    text = (out / "leaderboard.md").read_text()
    assert "## authors-cases" in text and "## pentagon" in text
    cell = rows[(rows.family == "pentagon") & (rows.controller == "blf-sign")]
    m, half, k = mean_ci(cell.H_over_best)
    assert k == 3 and f"{m:.3g} [{m - half:.3g}, {m + half:.3g}]" in text
    assert "PASS 3/3" in text or "FAIL" in text


def test_a_second_compare_resumes_from_the_stored_runs(board):
    out, rows = board
    stored = {p: p.stat().st_mtime_ns for p in out.glob("sweeps/*/runs/*.json")}
    again = compare(out, quick=True, controllers=CTLS, families=["authors-cases", "pentagon"], seeds=3,
                    duration=1.0, workers=1, progress=False, log=lambda m: None)
    assert {p: p.stat().st_mtime_ns for p in out.glob("sweeps/*/runs/*.json")} == stored  # nothing rerun
    pd.testing.assert_frame_equal(again, rows)


def test_best_known_is_per_start_and_ignores_runs_that_did_not_complete():
    t = pd.DataFrame({"family": "f", "controller": ["a", "b", "c"], "scenario": "s", "scenario_name": "s-0",
                      "seed": 0, "n_agents": 6, "status": ["completed", "completed", "left_region"],
                      "final_H": [2.0, 4.0, 1.0]})
    assert leaderboard_rows(t).H_over_best.tolist() == [1.0, 2.0, 0.5]


@pytest.mark.parametrize(("argv", "needle"), [
    (["--controllers", "no-such"], "not registered"),
    (["--families", "moon"], "unknown; valid: " + ", ".join(FAMILIES)),
])
def test_bad_arguments_are_usage_errors(tmp_path, capsys, argv, needle):
    assert main(["compare", "--quick", "--out", str(tmp_path / "o"), *argv]) == 2
    assert needle in capsys.readouterr().err


def test_one_seed_is_refused(tmp_path):
    with pytest.raises(ValueError, match="--seeds must be an integer >= 2"):
        compare(tmp_path, seeds=1, progress=False)


def test_repeats_and_foreign_folders_are_refused_and_a_quick_folder_takes_a_full_run(tmp_path):
    with pytest.raises(ValueError, match="--families repeats"):
        compare(tmp_path / "a", families=["pentagon", "pentagon"], progress=False)
    with pytest.raises(ValueError, match="--controllers repeats"):
        compare(tmp_path / "a", controllers=["lloyd", "lloyd"], progress=False)
    sweep_dir = tmp_path / "sweep"
    (sweep_dir / "runs").mkdir(parents=True)
    with pytest.raises(ValueError, match="holds a sweep's runs"):
        compare(sweep_dir, progress=False)
    out = tmp_path / "c"
    kw = dict(controllers=["lloyd-capped"], families=["authors-cases"], workers=1, progress=False, log=lambda m: None)
    compare(out, quick=True, duration=0.1, **kw)
    rows = compare(out, quick=False, duration=0.2, **kw)  # the same sweep folders, other runs
    assert len(rows) == 3 and (rows.duration > 0.15).all()
    from coverage_ctrl.apps.sweep_store import check_out

    with pytest.raises(ValueError, match="holds a comparison"):
        check_out(out, "something")


def test_cost_and_settling_means_leave_out_runs_that_did_not_complete():
    from coverage_ctrl.apps.compare import leaderboard_tables

    t = pd.DataFrame({"family": "convex", "controller": "c", "n_agents": 6,
                      "status": ["completed", "completed", "left_region"], "H_over_best": [1.0, 1.2, 0.5],
                      "h_settle_time": [3.0, 5.0, 0.1], "min_slack_over_inradius": [0.1, 0.1, -0.01],
                      "max_u_over_bound": np.nan, "max_u_over_w_max": np.nan,
                      **{"claim_region_invariance": ["PASS", "PASS", "FAIL"]}})
    text, _ = leaderboard_tables(leaderboard_rows(t.assign(scenario="s", scenario_name=["a", "b", "c"], seed=0,
                                                           final_H=1.0)).assign(H_over_best=t.H_over_best))
    line = next(x for x in text.splitlines() if x.startswith("| c | 6 |"))
    assert line.startswith("| c | 6 | 3 | 2 | 1.1 [") and "| 4 [" in line  # 0.5 and 0.1 s left out
    assert "FAIL 1/3" in text


def test_the_tracked_quick_leaderboard_is_the_table_of_its_rows():
    from pathlib import Path

    from coverage_ctrl.apps.compare import leaderboard_tables

    folder = Path(__file__).resolve().parents[1] / "reports" / "compare"
    rows = pd.read_csv(folder / "leaderboard.csv")
    text, _ = leaderboard_tables(rows, quick=True)
    assert (folder / "leaderboard.md").read_text() == text
    assert set(rows.family) == set(FAMILIES)  # every family, every registered controller on each
    from coverage_ctrl.simulation.registry import CONTROLLERS, is_builtin

    assert set(rows.controller) == {n for n, s in CONTROLLERS.items() if is_builtin(s)}
    assert rows.groupby(["family", "controller"]).size().min() >= 3


def test_on_dask_the_leaderboard_is_the_local_one(tmp_path, board):
    pytest.importorskip("dask.distributed")
    _, local = board
    kw = dict(quick=True, controllers=CTLS, families=["authors-cases"], duration=1.0, progress=False,
              log=lambda m: None)
    via_dask = compare(tmp_path, scheduler="local", workers=2, **kw)
    pd.testing.assert_frame_equal(via_dask, local[local.family == "authors-cases"].reset_index(drop=True))


def test_a_moving_family_gets_its_strip_of_frames_and_static_claims_not_covered(tmp_path):
    from coverage_ctrl.apps.html_report import write_report

    out = tmp_path / "compare"
    rows = compare(out, quick=True, controllers=["lloyd", "tvd-c"], families=["moving-gaussian"], seeds=2,
                   duration=1.0, workers=1, progress=False, log=lambda m: None)
    assert set(rows.claim_h_descent) == {"not covered (density moves)"}
    assert set(rows[rows.controller == "tvd-c"].claim_tracking) <= {"PASS", "FAIL", "not measured"}
    text = (out / "leaderboard.md").read_text()
    assert "not covered: density moves (2 runs)" in text
    frames = out / "leaderboard-moving-gaussian-frames.png"
    assert frames.read_bytes().startswith(b"\x89PNG")
    html, _ = write_report(tmp_path / "report.html", verify=tmp_path / "verify", bench=tmp_path / "bench")
    assert 'data-figure="leaderboard-moving-gaussian-frames.png"' in html.read_text()


def test_a_claim_not_measured_on_some_runs_says_so():
    # found by an attack: "PASS 1/1" hid a declared tracking claim not measured on the other run
    from coverage_ctrl.apps.compare import _claim_cell

    assert _claim_cell(pd.Series(["PASS", "not measured"])) == "PASS 1/1; not measured on 1 runs"
    assert _claim_cell(pd.Series(["not measured"] * 2)) == "-"
    assert _claim_cell(pd.Series(["not covered (density moves)"] * 3)) == "not covered: density moves (3 runs)"
