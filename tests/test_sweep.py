import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coverage_ctrl.sweep import load_spec, run_id, run_sweep

ROOT = Path(__file__).resolve().parents[1]

SLOW_SPEC = """
name = "resume-test"
duration = 30.0
[grid]
controllers = ["blf-sign", "naive-clip", "lloyd"]
scenarios = ["random"]
seeds = [0, 1, 2]
dt = [0.02]
n = [5]
"""


def _spec(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_grid_expansion_is_ordered_and_ids_are_stable(tmp_path):
    spec = load_spec(ROOT / "benchmarks" / "sweeps" / "smoke.toml")
    # paper takes no seed and no n: one paper run per controller; random: 2 seeds
    assert len(spec.runs) == 5 * (1 + 2)
    assert [r["controller"] for r in spec.runs[:3]] == ["blf-sign"] * 3
    assert run_id(spec.runs[0]) == run_id(dict(reversed(list(spec.runs[0].items()))))
    assert len({run_id(r) for r in spec.runs}) == len(spec.runs)


@pytest.mark.parametrize(
    ("text", "needle"),
    [("[grid]\ncontrollers = ['pid']", "controller 'pid'"), ("[grid]\nscenarios = ['moon']", "scenario 'moon'"),
     ("[grid]\ndt = [0.0]", "dt must be"), ("[grid]\ncolour = 1", "unknown grid keys"), ("name = 'x'", r"\[grid\]"),
     ("[grid\n", "cannot read")],
)
def test_bad_specs_are_explained(tmp_path, text, needle):
    with pytest.raises(ValueError, match=needle):
        load_spec(_spec(tmp_path, text))


def test_sigkill_then_resume_redoes_nothing_and_matches_an_uninterrupted_sweep(tmp_path):
    spec = _spec(tmp_path, SLOW_SPEC)
    total = len(load_spec(spec).runs)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "coverage_ctrl", "sweep", str(spec), "--out", str(out), "--workers", "1",
           "--no-progress"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "runs").glob("*.json"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {f.name: (f.stat().st_mtime_ns, f.read_bytes()) for f in (out / "runs").glob("*.json")}
    assert 2 <= len(before) < total, "the kill should land mid-sweep"
    assert not (out / "table.csv").exists()
    for rec in before.values():
        json.loads(rec[1])  # every stored run is complete JSON: nothing half-written
    rc = subprocess.run(cmd, capture_output=True, text=True)
    assert rc.returncode == 0, rc.stderr
    after = {f.name: (f.stat().st_mtime_ns, f.read_bytes()) for f in (out / "runs").glob("*.json")}
    assert len(after) == total
    for name, rec in before.items():
        assert after[name] == rec, f"{name} was redone"
    resumed = pd.read_csv(out / "table.csv")
    clean = run_sweep(spec, tmp_path / "clean", workers=2, progress=False)
    pd.testing.assert_frame_equal(resumed, pd.read_csv(tmp_path / "clean" / "table.csv"))
    assert len(clean) == total and list(resumed.id) == [run_id(r) for r in load_spec(spec).runs]


def test_a_finished_sweep_runs_nothing_again(tmp_path):
    spec = _spec(tmp_path, SLOW_SPEC.replace("seeds = [0, 1, 2]", "seeds = [0]").replace("30.0", "2.0"))
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    seen = []
    run_sweep(spec, tmp_path / "o", workers=1, progress=False, on_stored=seen.append)
    assert seen == []


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    pytest.importorskip("dask.distributed")
    spec = _spec(tmp_path, SLOW_SPEC.replace("30.0", "3.0").replace("seeds = [0, 1, 2]", "seeds = [0, 1]"))
    via_dask = run_sweep(spec, tmp_path / "dask", scheduler="local", workers=2, progress=False)
    local = run_sweep(spec, tmp_path / "local", workers=1, progress=False)
    pd.testing.assert_frame_equal(via_dask.reset_index(drop=True), local.reset_index(drop=True))
    assert len(local) == 6 and (local.status == "completed").all()


def test_sweep_cli_errors(tmp_path, capsys):
    from coverage_ctrl.cli import main

    assert main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path)]) == 2
    assert "not a file" in capsys.readouterr().err
    bad = _spec(tmp_path, "[grid]\ncontrollers = ['pid']")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "controller 'pid'" in capsys.readouterr().err
