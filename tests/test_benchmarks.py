"""The benchmark scripts produce what reports/README.md promises (reduced runs)."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("script", ["run.py", "quality.py"])
def test_bench_scripts_have_help(script):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "--quick" in out.stdout


def test_quality_quick_writes_table_and_figures(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "quality.py"), "--quick", "--out", str(tmp_path),
                          "--workers", "2"], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    q = pd.read_csv(tmp_path / "quality.csv")
    assert set(q.controller) == {"blf-sign", "blf-sigmoid", "unsaturated", "naive-clip", "lloyd"}
    need = {"convergence_time", "final_H_ratio", "max_u_over_w_max", "min_slack", "state_violation",
            "state_violation_time", "input_violation", "input_violation_time", "control_effort", "switching_rate"}
    assert need <= set(q.columns)
    assert (q.final_H_ratio >= 1 - 1e-6).all()  # best-known H is a lower reference
    blf = q[q.controller.str.startswith("blf")]
    assert (blf.state_violation == 0).all() and (blf.max_u_over_w_max <= 1 + 1e-12).all()
    assert set(q.cvt_class) <= {"local-minimum CVT", "saddle CVT", "degenerate CVT", "not converged"}
    assert (q.residual_over_cell >= 0).all()
    table = (tmp_path / "quality_table.md").read_text()
    assert "saddle CVT" in table and "converged (1% of D)" not in table
    for fig in ("quality_convergence.png", "quality_violations.png", "quality_effort.png"):
        assert (tmp_path / fig).read_bytes()[:4] == b"\x89PNG"


def test_docs_speed_table_is_the_generated_one():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import run

    from doc_blocks import block as doc_block

    block = doc_block("speed-table")
    assert block is not None
    table = ROOT / "reports" / "bench" / "speed_table.md"
    assert block == table.read_text().rstrip("\n")  # tracked: the docs quote the stored run
    df = pd.read_csv(ROOT / "reports" / "bench" / "speed.csv")  # tracked too (python benchmarks/run.py)
    assert "(`--quick`)" not in block  # the docs quote the full grid
    assert block == run.speed_markdown(df)


def test_docs_deep_run_sentence_is_the_generated_one():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import deep_partition

    from doc_blocks import block as doc_block

    block = doc_block("deep-run")
    assert block is not None
    assert block == (ROOT / "reports" / "deep" / "summary.md").read_text().rstrip("\n")  # tracked
    csv = ROOT / "reports" / "deep" / "partition.csv"
    if not csv.exists():
        pytest.skip("reports/deep/partition.csv not generated (python benchmarks/deep_partition.py)")
    assert block == deep_partition.summary_markdown(pd.read_csv(csv))


def test_docs_versus_sentence_is_the_generated_one():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import versus

    from doc_blocks import block as doc_block

    block = doc_block("versus")
    frame = pd.read_csv(ROOT / "reports" / "bench" / "versus.csv")  # tracked
    assert block == versus.summary_markdown(frame)
    assert set(frame["n"]) >= {1000, 10000} and (frame["new_over_ref"] <= 1.10).all(), frame  # issue 8's limit


def test_docs_fast_path_table_is_the_generated_one():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import fast_path

    from doc_blocks import block as doc_block

    frame = pd.read_csv(ROOT / "reports" / "bench" / "fast_path.csv")  # tracked
    md = fast_path.table(frame)
    assert doc_block("fast-path") == md and (ROOT / "reports" / "bench" / "fast_path.md").read_text() == md + "\n"
    # the measures the issue set, every size it named
    measured = frame.groupby("measure").n.apply(set).to_dict()
    assert measured["tessellate/delaunay"] == measured["mixture/uniform"] == {10, 100, 1000, 10000}
    assert measured["peer/mixture"] == {10, 100, 1000} and "ensemble-mixture agent-steps/s" in measured
