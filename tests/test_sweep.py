import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coverage_ctrl.apps.sweep import load_spec, run_id, run_sweep

ROOT = Path(__file__).resolve().parents[1]

# cbf-predecessor runs in the reference loop (the batch engine takes the others in well under a second),
# so the sweep is still running when the tests kill it
SLOW_SPEC = """
name = "resume-test"
duration = 30.0
[grid]
controllers = ["blf-sign", "naive-clip", "cbf-predecessor"]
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
     ("[grid]\ndt = [0.0]", "grid.dt must hold numbers > 0 (s); got 0.0"),
     ("[grid]\ncolour = 1", "unknown grid keys ['colour']"), ("name = 'x'", "[grid]"),
     ("[grid\n", "cannot read"),
     # the cases a new user hit: each names the key and the value
     ("[grid]\ncontrollers = []", "grid.controllers is an empty list"),
     ("[grid]\nseeds = []", "grid.seeds is an empty list"),
     ("duration = 'long'\n[grid]", "duration must be a number > 0 (s); got 'long'"),
     ("[grid]\nseeds = [1.7]", "grid.seeds must hold integers >= 0; got 1.7"),
     ("[grid]\nseeds = [-1]", "grid.seeds must hold integers >= 0; got -1"),
     ("[grid]\nn = true", "grid.n must hold integers from 1 to 100000; got True"),
     ("[grid]\nn = [0]", "grid.n must hold integers from 1 to 100000; got 0"),
     ("[grid]\ngains = ['big']", "grid.gains must hold numbers > 0; got 'big'"),
     ("[grid]\ndt = [0.05, 0.05]", "grid.dt repeats a value"),
     ("[grid]\ncontrollers = [1]", "grid.controllers must hold names of registered controllers; got 1"),
     ("eps = -0.01\n[grid]", "eps must be a number in (0, 1]"), ("eps = true\n[grid]", "eps must be"),
     ("duration = inf\n[grid]", "duration must be a number > 0 (s); got inf"),
     ("name = 3\n[grid]", "name must be a non-empty string; got 3"),
     ("grid = 3", "needs a [grid] table; got 3"),
     ("colour = 'red'\n[grid]", "unknown top-level key(s) ['colour']")],
)
def test_bad_specs_are_explained(tmp_path, text, needle):
    import re

    with pytest.raises(ValueError, match=re.escape(needle)):
        load_spec(_spec(tmp_path, text))


def test_a_spec_that_is_not_utf8_is_explained(tmp_path):
    p = tmp_path / "spec.toml"
    p.write_bytes(b"name = '\xff\xfe'\n[grid]\n")
    with pytest.raises(ValueError, match="cannot read sweep spec"):
        load_spec(p)


def test_scalars_stand_for_one_element_lists(tmp_path):
    spec = load_spec(_spec(tmp_path, "duration = 2\n[grid]\nscenarios = 'random'\nseeds = 3\nn = 4\ndt = 1"))
    assert spec.runs == [{"controller": "blf-sign", "scenario": "random", "seed": 3, "dt": 1.0, "gain": 1.0,
                          "n": 4, "duration": 2.0, "eps": 0.01}]
    assert isinstance(spec.runs[0]["dt"], float) and isinstance(spec.runs[0]["seed"], int)


def test_the_shipped_specs_are_valid():
    for p in sorted((ROOT / "benchmarks" / "sweeps").glob("*.toml")):
        assert load_spec(p).runs, p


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
    from coverage_ctrl.apps.cli import main

    assert main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path)]) == 2
    assert "not a file" in capsys.readouterr().err
    bad = _spec(tmp_path, "[grid]\ncontrollers = ['pid']")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "controller 'pid'" in capsys.readouterr().err


def _children(pid: int) -> set[int]:
    """Pids whose parent is ``pid`` (Linux /proc)."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited; only its parent's reaping is left


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs Linux /proc to find the workers")
def test_sigkill_of_a_sweep_leaves_no_worker_alive(tmp_path):
    # runs of 600 s (30 000 steps each): the sweep cannot finish before the Ctrl-C however fast the machine
    # (at 60 s it took 16-19 s here and still finished first once in the full suite)
    spec = _spec(tmp_path, SLOW_SPEC.replace("30.0", "600.0"))
    cmd = [sys.executable, "-m", "coverage_ctrl", "sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "2",
           "--no-progress"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: set[int] = set()
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(workers) < 2:
            workers = _children(proc.pid)  # the pool's worker processes (no other children)
            time.sleep(0.1)
        assert len(workers) >= 2, "the sweep should have started its pool"
        time.sleep(1.0)  # the workers are inside their runs now
        assert all(_alive(w) for w in workers)
        os.kill(proc.pid, signal.SIGKILL)  # the parent only, as kill -9 PID does
        proc.wait()
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        survivors = [w for w in workers if _alive(w)]
        assert not survivors, f"workers {survivors} outlived their parent"
    finally:
        for w in workers:  # never leave our own processes behind, even when the test fails
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)


class _Still:
    """``u = omega0`` (module level, so its spec pickles)."""

    name = "test-spawn-still"
    agent = "unicycle"

    def inputs(self, obs):
        import numpy as np

        return np.array(obs.omega0, dtype=float)


def _build_still(gain, scenario, dt):
    return _Still()


def test_registrations_reach_spawned_workers(tmp_path):
    """A spec registered here (it pickles) and one a plugin module registers at import (a lambda:
    it does not) both run in workers started with spawn, which inherit no registration."""
    import sys

    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    register_controller(ControllerSpec("test-spawn-still", _build_still, "no gain"))
    try:
        spec = _spec(tmp_path, 'duration = 0.2\n[grid]\ncontrollers = ["test-spawn-still", "plugin-orbit"]\n')
        table = run_sweep(spec, tmp_path / "o", workers=2, progress=False, plugins=["_plugin_controllers"],
                          start_method="spawn")
        assert table.controller.tolist() == ["test-spawn-still", "plugin-orbit"]
        assert (table.status == "completed").all()
        assert table.controller_fingerprint.notna().all()
    finally:
        CONTROLLERS.pop("test-spawn-still", None)
        CONTROLLERS.pop("plugin-orbit", None)
        sys.modules.pop("_plugin_controllers", None)


def test_a_spec_registered_in_main_only_is_refused_before_a_spawned_sweep(tmp_path, monkeypatch):
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    build = eval("lambda gain, s, dt: None", {"__name__": "__main__"})  # as if typed at the prompt
    register_controller(ControllerSpec("test-main-only", build, "no gain"))
    monkeypatch.setattr("coverage_ctrl.apps.sweep._preflight", lambda runs: None)  # the factory is not the point
    try:
        spec = _spec(tmp_path, 'duration = 0.2\n[grid]\ncontrollers = ["test-main-only"]\nseeds = [0, 1]\n'
                     'scenarios = ["random"]\n')
        with pytest.raises(ValueError, match="'test-main-only' cannot reach the sweep's worker processes"):
            run_sweep(spec, tmp_path / "o", workers=2, progress=False, start_method="spawn")
        assert not (tmp_path / "o").exists()
    finally:
        CONTROLLERS.pop("test-main-only", None)


def test_a_bad_factory_is_found_before_any_run(tmp_path):
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    def build(gain, s, dt):
        if s.n > 3:
            raise ZeroDivisionError("the factory's own bug")
        return _Still()

    register_controller(ControllerSpec("test-spawn-still", build, "no gain"))
    try:
        spec = _spec(tmp_path, 'duration = 0.2\n[grid]\ncontrollers = ["blf-sign", "test-spawn-still"]\n'
                     'scenarios = ["paper", "lab"]\n')
        with pytest.raises(ValueError) as info:
            run_sweep(spec, tmp_path / "o", workers=1, progress=False)
        msg = str(info.value)
        assert "test-spawn-still on lab" in msg and "ZeroDivisionError: the factory's own bug" in msg
        assert not (tmp_path / "o" / "runs").exists()  # no run started
    finally:
        CONTROLLERS.pop("test-spawn-still", None)


def test_a_run_that_raises_is_a_run_error_and_the_stored_runs_stay(tmp_path):
    from coverage_ctrl.apps.sweep import RunError
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    class Late(_Still):
        def inputs(self, obs):
            if obs.t > 0.1:
                raise ValueError("a bug in the controller, mid-run")
            return super().inputs(obs)

    register_controller(ControllerSpec("test-spawn-still", lambda gain, s, dt: Late(), "no gain"))
    try:
        spec = _spec(tmp_path, 'duration = 0.5\n[grid]\ncontrollers = ["blf-sign", "test-spawn-still"]\n')
        with pytest.raises(RunError, match=r"test-spawn-still on paper.*failed: ValueError: a bug in the controller"):
            run_sweep(spec, tmp_path / "o", workers=1, progress=False)
        assert len(list((tmp_path / "o" / "runs").glob("*.json"))) == 1  # blf-sign's run is kept
    finally:
        CONTROLLERS.pop("test-spawn-still", None)


def test_resume_after_re_registration_reruns_that_controller_only(tmp_path):
    from coverage_ctrl.control.controllers import NaiveClip
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    class Clip(NaiveClip):
        name = "test-spawn-still"

    def register(gain_factor):
        register_controller(ControllerSpec("test-spawn-still", lambda gain, s, dt: Clip(gain_factor * gain),
                                           "gain"), replace=True)

    spec = _spec(tmp_path, 'duration = 5.0\n[grid]\ncontrollers = ["blf-sign", "test-spawn-still"]\n')
    try:
        register(0.01)
        first = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
        register(1.0)  # same name, another law: its old result must not be reused
        seen = []
        second = run_sweep(spec, tmp_path / "o", workers=1, progress=False, on_stored=seen.append)
        direct = run_sweep(spec, tmp_path / "fresh", workers=1, progress=False)
    finally:
        CONTROLLERS.pop("test-spawn-still", None)
    assert [r["controller"] for r in seen] == ["test-spawn-still"]  # blf-sign is resumed, the new law rerun
    assert first.id[0] == second.id[0] and first.id[1] != second.id[1]
    assert second.control_effort[1] != first.control_effort[1]
    pd.testing.assert_frame_equal(second, direct)


def test_a_sweep_in_this_process_keeps_the_registered_spec_objects(tmp_path):
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    spec = register_controller(ControllerSpec("test-spawn-still", _build_still, "no gain"))
    try:
        run_sweep(_spec(tmp_path, 'duration = 0.2\n[grid]\ncontrollers = ["test-spawn-still"]\n'), tmp_path / "o",
                  workers=1, progress=False)
        assert CONTROLLERS["test-spawn-still"] is spec
    finally:
        CONTROLLERS.pop("test-spawn-still", None)


def test_a_failing_run_keeps_the_runs_its_batch_finished(tmp_path):
    # found: a run that raised discarded the runs of its batch that had finished; they were redone on resume
    from coverage_ctrl.apps.sweep import RunError
    from coverage_ctrl.simulation.registry import CONTROLLERS, ControllerSpec, register_controller

    class OneSeedFails(_Still):
        pointwise = True

        def __init__(self, name):
            self.fails = name.endswith("seed1")

        def inputs(self, obs):
            if self.fails and obs.t > 0.1:
                raise ZeroDivisionError("seed 1 only")
            return super().inputs(obs)

    register_controller(ControllerSpec("test-spawn-still", lambda gain, s, dt: OneSeedFails(s.name), "no gain"))
    try:  # 12 runs on one worker: batches of 3, seeds 0-2 first
        spec = _spec(tmp_path, 'duration = 0.5\n[grid]\ncontrollers = ["test-spawn-still"]\nscenarios = ["sim6"]\n'
                               f'seeds = {list(range(12))}\n')
        with pytest.raises(RunError, match=r"seed=1.*ZeroDivisionError: seed 1 only") as err:
            run_sweep(spec, tmp_path / "o", workers=1, progress=False)
        assert len(err.value.records) == 1  # seed 0 finished in the same batch ...
        stored = [json.loads(f.read_text())["seed"] for f in (tmp_path / "o" / "runs").glob("*.json")]
        assert stored == [0]  # ... and is stored
    finally:
        CONTROLLERS.pop("test-spawn-still", None)


def test_runs_share_a_controller_only_when_its_fields_are_exactly_equal(tmp_path):
    # found: controllers were shared by repr, which np.set_printoptions(precision=2) made equal for two gains
    import numpy as np

    from coverage_ctrl.apps.sweep import run_many, run_one

    base = {"controller": "blf-sign", "scenario": "random", "dt": 0.05, "gain": 1.0, "n": 1, "duration": 2.0,
            "eps": 0.02}
    runs = [{**base, "seed": s} for s in (27, 2, 9)]
    old = np.get_printoptions()
    try:
        np.set_printoptions(precision=2)
        got = run_many(runs)
    finally:
        np.set_printoptions(**old)
    for params, rec in zip(runs, got, strict=True):
        assert rec["final_H"] == run_one(params)["final_H"], params["seed"]


def test_a_repeated_imperfection_level_is_refused(tmp_path):
    from coverage_ctrl.simulation.imperfections import imperfection_levels

    with pytest.raises(ValueError, match="delay repeats a level"):
        imperfection_levels({"delay": [2, 2.0]})


def test_a_sweep_that_cannot_fit_in_memory_is_refused_before_any_run():
    # one run plan for simulate, reproduce and sweep (issue 21): the sweep checks its batches' recordings
    from coverage_ctrl import scenarios
    from coverage_ctrl.apps.sweep import _check_memory
    from coverage_ctrl.simulation.plan import run_plan

    run = {"controller": "blf-sign", "scenario": "paper", "seed": 0, "n": None, "dt": 0.05, "duration": 400.0,
           "gain": 1.0}
    need = run_plan(scenarios.paper(), 0.05, 400.0).bytes
    _check_memory([[run, run]], workers=1, available=8 * need)  # two runs in a quarter of the share: fine
    with pytest.raises(ValueError, match=r"the batch of 2 runs starting with .* needs about .* shorter duration$"):
        _check_memory([[run, run]], workers=1, available=3 * need)  # share 1.5 runs: refused
    with pytest.raises(ValueError, match=r"each of 4 worker.*or fewer workers"):
        _check_memory([[run]], workers=4, available=4 * need)


@pytest.mark.parametrize("content", [b"{}", b"null", b"[1, 2]", b"NaN", b"\xff\xfe garbage", "ID", "OTHER-ID",
                                     "EDITED-TYPE", "EDITED-PARAM", "INT-DT", "ANOTHER-RUN", "EDITED-VALUE",
                                     "NO-HASH"])
def test_a_stored_run_that_is_not_valid_is_named_and_run_again_never_reused(tmp_path, content):
    # issue 21/23: stored records are checked against their schema before reuse; a bad one never reaches the table
    spec = _spec(tmp_path, SLOW_SPEC.replace("seeds = [0, 1, 2]", "seeds = [0]").replace("30.0", "2.0"))
    good = run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    path = sorted((tmp_path / "o" / "runs").glob("*.json"))[0]
    rec = json.loads(path.read_text())
    if content == "ID":
        content = json.dumps({"id": path.stem}).encode()
    elif content == "OTHER-ID":
        content = json.dumps({**rec, "id": "0" * 16}).encode()
    elif content == "EDITED-TYPE":
        content = json.dumps({**rec, "seed": "zero"}).encode()
    elif content == "EDITED-PARAM":  # valid types, but not this run's parameters
        content = json.dumps({**rec, "controller": "lloyd" if rec["controller"] != "lloyd" else "blf-sign"}).encode()
    elif content == "INT-DT":
        content = json.dumps({**rec, "dt": int(rec["dt"]) or 1}).encode()
    elif content == "ANOTHER-RUN":  # another run's record under this id
        other = json.loads(sorted((tmp_path / "o" / "runs").glob("*.json"))[1].read_text())
        content = json.dumps({**other, "id": path.stem}).encode()
    elif content == "EDITED-VALUE":  # every field valid and this run's, but a result changed: the hash differs
        content = json.dumps({**rec, "final_H": rec["final_H"] * 0.5}).encode()
    elif content == "NO-HASH":
        content = json.dumps({k: v for k, v in rec.items() if k != "sha256"}).encode()
    path.write_bytes(content)
    notes, seen = [], []
    again = run_sweep(spec, tmp_path / "o", workers=1, progress=False, log=notes.append, on_stored=seen.append)
    assert [r["id"] for r in seen] == [path.stem]  # that run, and only that run, was redone
    assert len(notes) == 1 and str(path) in notes[0] and "running it again" in notes[0]
    pd.testing.assert_frame_equal(again, good)
    assert json.loads(path.read_text()) == rec


def test_an_out_folder_of_another_sweep_is_refused_before_anything_is_written_unless_forced(tmp_path):
    # issue 23: two specs run one after the other into one --out mixed their runs silently
    first = _spec(tmp_path, 'name = "first"\nduration = 0.5\n[grid]\ncontrollers = ["lloyd"]\n', "a.toml")
    second = _spec(tmp_path, 'name = "second"\nduration = 0.5\n[grid]\ncontrollers = ["blf-sign"]\n', "b.toml")
    run_sweep(first, tmp_path / "o", workers=1, progress=False)
    before = {f.name: f.read_bytes() for f in (tmp_path / "o").rglob("*") if f.is_file()}
    with pytest.raises(ValueError, match=r"holds the runs of sweep 'first' .*not of 'second'.*--force"):
        run_sweep(second, tmp_path / "o", workers=1, progress=False)
    assert {f.name: f.read_bytes() for f in (tmp_path / "o").rglob("*") if f.is_file()} == before
    table = run_sweep(second, tmp_path / "o", workers=1, progress=False, force=True)
    assert list(table.controller) == ["blf-sign"]  # its table holds its own runs only
    assert len(list((tmp_path / "o" / "runs").glob("*.json"))) == 2


def test_an_unnamed_spec_resumes_into_its_folder_and_an_edited_grid_of_the_same_sweep_too(tmp_path):
    spec = _spec(tmp_path, 'duration = 0.5\n[grid]\ncontrollers = ["lloyd"]\n', "unnamed.toml")
    run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert (tmp_path / "o" / "spec.toml").read_text().startswith('name = "unnamed"')
    spec.write_text('duration = 0.5\n[grid]\ncontrollers = ["lloyd", "blf-sign"]\n')
    seen = []
    table = run_sweep(spec, tmp_path / "o", workers=1, progress=False, on_stored=seen.append)
    assert list(table.controller) == ["lloyd", "blf-sign"] and [r["controller"] for r in seen] == ["blf-sign"]


def test_a_grid_too_large_to_expand_is_refused_before_it_is(tmp_path):
    spec = _spec(tmp_path, "[grid]\nseeds = " + str(list(range(2000))) + "\nn = " + str(list(range(1, 1001))))
    with pytest.raises(ValueError, match=r"up to 2,000,000 runs \(1 controllers x 1 scenarios x 2000 seeds"):
        load_spec(spec)


def test_a_sweep_refused_for_memory_writes_nothing(tmp_path):
    spec = _spec(tmp_path, "duration = 400.0\n[grid]\ndt = [1e-7]\n")
    with pytest.raises(ValueError, match=r"needs about .* to record"):
        run_sweep(spec, tmp_path / "o", workers=1, progress=False)
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs Linux /proc to find the workers")
def _default_sigint() -> None:
    """In a child before it executes: SIGINT at its default, whatever this process inherited (a shell script's
    background job has it ignored, and an ignored signal stays ignored across exec)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_on_a_dask_sweep_prints_one_line_keeps_the_runs_and_leaves_no_worker(tmp_path):
    # issue 23: Ctrl-C on --scheduler local printed 72 lines (worker tracebacks, "Worker process still alive").
    # The sweep starts with SIGINT at its default (issue 27: a suite run as a background job of a shell script
    # inherits SIGINT ignored, and so did the sweep, which ran to its end and exited 0), and the Ctrl-C is sent
    # once a run is stored (a Ctrl-C while the cluster starts is lost: SIGINT is ignored then, so that the workers
    # inherit it; see _sigint_ignored)
    pytest.importorskip("dask.distributed")
    # blf-sign's three runs (the batch engine's) come first and are stored within seconds; cbf-predecessor's (not
    # pointwise: the reference loop, 30 000 steps of a few ms each) cannot end before the Ctrl-C
    spec = _spec(tmp_path, SLOW_SPEC.replace("30.0", "600.0").replace(
        '["blf-sign", "naive-clip", "cbf-predecessor"]', '["blf-sign", "cbf-predecessor"]'))
    assert '["blf-sign", "cbf-predecessor"]' in spec.read_text()
    cmd = [sys.executable, "-m", "coverage_ctrl", "sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "2",
           "--scheduler", "local", "--no-progress"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)
    workers: set[int] = set()
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(workers) < 2:
            workers = _children(proc.pid)
            time.sleep(0.2)
        assert len(workers) >= 2, "the sweep should have started its cluster"
        runs = tmp_path / "o" / "runs"
        while time.time() < deadline + 120 and not list(runs.glob("*.json")):
            time.sleep(0.2)
        assert list(runs.glob("*.json")), "a run should have been stored"
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends: the whole foreground group
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 130
        assert err.strip().splitlines() == [f"coverage-ctrl sweep: interrupted; the finished runs are stored in "
                                            f"{tmp_path / 'o'}/runs/ (the same command resumes)"], err
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)]
    finally:
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_runs_with_message_loss_are_batches_of_one_and_the_others_share_batches():
    # the reference loop gains nothing from a batch: 40 such runs in one kept the progress bar at 0 for 15 min;
    # since issue 27 the engine applies noise, delays, failures and weaker bounds: those runs batch as ideal ones do
    from coverage_ctrl.apps.sweep import _batches

    base = {"controller": "blf-sign", "gain": 1.0, "dt": 0.05, "duration": 10.0, "n": None}
    ideal = [{**base, "seed": s, "imperfection": "none", "level": 0.0} for s in range(6)]
    noisy = [{**base, "seed": s, "imperfection": "message_loss", "level": 0.1} for s in range(6)]
    late = [{**base, "seed": s, "imperfection": "delay", "level": 2.0} for s in range(6)]
    batches = _batches(ideal + noisy + late, workers=1)
    # 12 batchable runs in batches of ceil(12 / 4) = 3, per kind
    assert sorted(len(b) for b in batches) == [1] * 6 + [3] * 4
    assert all(len(b) == 1 for b in batches if b[0]["imperfection"] == "message_loss")
    assert all(len({p["imperfection"] for p in b}) == 1 for b in batches)
    assert sorted(id(p) for b in batches for p in b) == sorted(id(p) for p in ideal + noisy + late)
