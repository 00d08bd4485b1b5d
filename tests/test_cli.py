import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import BLFController, simulate
from coverage_ctrl.analysis.audit import write_robot_log
from coverage_ctrl.apps.cli import main
from coverage_ctrl.simulation import scenarios


def test_every_command_has_help(capsys):
    for argv in (["--help"], ["reproduce", "--help"], ["audit", "--help"]):
        with pytest.raises(SystemExit) as ex:
            main(argv)
        assert ex.value.code == 0
        assert "usage" in capsys.readouterr().out


def test_reproduce_paper_writes_four_figures_with_their_tables(tmp_path, capsys):
    rc = main(["reproduce", "paper", "--out", str(tmp_path), "--duration", "20", "--no-progress"])
    assert rc == 0
    for stem in ("fig1_blf", "fig2_cvt", "fig3_trajectories", "fig4_inputs"):
        png = tmp_path / f"{stem}.png"
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(pd.read_csv(tmp_path / f"{stem}.csv")) > 0
    fig4 = pd.read_csv(tmp_path / "fig4_inputs.csv")
    assert (fig4.u.abs() <= fig4.w_max).all()
    fig1 = pd.read_csv(tmp_path / "fig1_blf.csv")
    assert {"t", "V", "V_1", "V_2", "V_3"} <= set(fig1)
    assert np.allclose(fig1.V, fig1[["V_1", "V_2", "V_3"]].sum(axis=1))
    assert not list(tmp_path.glob(".*.tmp"))  # nothing half-written left behind
    assert "completed" in capsys.readouterr().out


def test_audit_command_writes_summary(tmp_path, capsys):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=3.0)
    log = write_robot_log(res, tmp_path / "run.log", omega_unit="deg/s")
    out = tmp_path / "audit"
    rc = main(["audit", str(log), "--region", "20,20,4000,2800", "--omega-unit", "deg/s",
               "--w-max", "1.6", "--out", str(out), "--no-progress"])
    assert rc == 0
    summary = pd.read_csv(out / "summary.csv")
    assert {"agent", "frames", "centroid_err_median", "centroid_err_max", "u_max", "min_slack"} <= set(summary)
    assert len(summary) == 6
    assert (out / "V.png").is_file() and (out / "centroid_error.png").is_file()
    assert "PASS" in capsys.readouterr().out


def test_audit_accepts_a_vertices_file(tmp_path):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=1.0)
    log = write_robot_log(res, tmp_path / "run.log")
    verts = tmp_path / "region.csv"
    verts.write_text("# x, y\n20,20\n4000,20\n4000,2800\n20,2800\n")
    rc = main(["audit", str(log), "--region", str(verts), "--omega-unit", "deg/s", "--w-max", "1.6",
               "--out", str(tmp_path / "a"),
               "--no-progress"])
    assert rc == 0


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["audit", "LOG", "--region", "1,2,3", "--w-max", "1"], "X0,Y0,X1,Y1"),
     (["audit", "LOG", "--region", "0,0,1,1", "--w-max", "-2"], "> 0"),
     (["audit", "LOG", "--region", "5,0,1,1", "--w-max", "1"], "x0 < x1"),
     (["reproduce", "nothing"], "invalid choice")],
)
def test_bad_arguments_exit_2_with_a_message(argv, needle, capsys, tmp_path):
    argv = [str(tmp_path / "x.log") if a == "LOG" else a for a in argv]
    with pytest.raises(SystemExit) as ex:
        main(argv)
    assert ex.value.code == 2
    assert needle in capsys.readouterr().err


def test_missing_log_file(capsys, tmp_path):
    assert main(["audit", str(tmp_path / "none.log"), "--region", "0,0,1,1", "--w-max", "1"]) == 2
    assert "not a file" in capsys.readouterr().err


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "coverage_ctrl", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "reproduce" in out.stdout


# --- usage mistakes: one line on stderr, exit 2, no traceback (issue 14) ---------------------------------------

def _one_line_error(capsys, needle: str) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert needle in err, err
    return err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["reproduce", "paper", "--out", "FILE"], "is an existing file; give a folder"),
        (["reproduce", "paper", "--out", "FILE/sub"], "inside"),
        (["reproduce", "paper", "--out", "DANGLING"], "is a symbolic link to"),
        (["sweep", "SPEC:[grid]", "--out", "DANGLING/sub"], "which does not exist; remove the link"),
        (["reproduce", "paper", "--dt", "1e-7"], "needs about"),
        (["audit", "FILE", "--region", "0,0,1,1", "--w-max", "1", "--out", "FILE"], "is an existing file"),
        (["audit", "FILE", "--region", "0,0,1,1", "--w-max", "1", "--out", "DIR"], "no robot line"),
        (["audit", "DIR", "--region", "0,0,1,1", "--w-max", "1"], "is not a file"),
        (["verify", "--out", "FILE"], "is an existing file"),
        (["verify", "--controller", "no_such_module_14:make", "--out", "DIR"], "cannot import 'no_such_module_14'"),
        (["verify", "--controller", "coverage_ctrl:nothing", "--out", "DIR"], "has no attribute 'nothing'"),
        # a factory that raises or builds no controller is the controller's failure: verdict ERROR,
        # exit 3 (issue 10; tests/test_verification.py, factory_raises and not_a_controller)
        (["verify", "--controller", "coverage_ctrl", "--out", "DIR"], "package.module:factory"),
        (["sweep", "SPEC:[grid]\ncontrollers = []", "--out", "DIR"], "grid.controllers is an empty list"),
        (["sweep", "SPEC:duration = 'long'\n[grid]", "--out", "DIR"], "duration must be a number > 0 (s); got 'long'"),
        (["sweep", "SPEC:[grid]\nseeds = [1.7]", "--out", "DIR"], "grid.seeds must hold integers >= 0; got 1.7"),
        (["sweep", "SPEC:[grid]", "--out", "FILE"], "is an existing file"),
        (["sweep", "SPEC:[grid]", "--out", "DIR", "--scheduler", "tcp://127.0.0.1:1"], "no Dask scheduler reachable"),
        (["sweep", "SPEC:[grid]", "--out", "DIR", "--scheduler", "nowhere"], "address like tcp://host:8786"),
        (["sweep", "DIR", "--out", "DIR"], "is not a file"),
        (["sweep", "SPEC:[grid]", "--out", "DIR/o", "--plugin", ""], "an empty module name"),  # was a traceback
        (["verify", "--plugin", " ", "--out", "DIR/v"], "an empty module name"),
        (["report", "--out", "DIR"], "is a folder"),
        (["report", "--out", "FILE"], "must name an .html file"),  # was: a figure overwritten by the report
        (["report", "--out", "DANGLING"], "must name an .html file"),
        (["report", "--verify", "DIR/none", "--bench", "DIR/none2", "--out", "DIR/r.html"], "nothing to report"),
    ],
)
def test_usage_mistakes_are_one_line_and_exit_2(argv, needle, tmp_path, capsys):
    afile = tmp_path / "a.txt"
    afile.write_text("not a robot log\n")
    (tmp_path / "dangling").symlink_to(tmp_path / "gone")  # issue 23: gave "[Errno 17] File exists"
    spec = tmp_path / "spec.toml"
    args = []
    for a in argv:
        if a.startswith("SPEC:"):
            spec.write_text(a[5:])
            a = str(spec)
        args.append(a.replace("FILE", str(afile)).replace("DANGLING", str(tmp_path / "dangling"))
                    .replace("DIR", str(tmp_path)))
    assert main(args) == 2
    _one_line_error(capsys, needle)
    assert not (tmp_path / "runs").exists()  # a refused sweep starts nothing


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["reproduce", "paper", "--record-every", "0"], "whole number >= 1"),
     (["sweep", "S", "--out", "o", "--workers", "0"], "whole number >= 1"),
     (["audit", "L", "--region", "0,0,1,1", "--w-max", "1", "--min-checked", "1.5"], "fraction in [0, 1]"),
     (["audit", "L", "--region", "0,0,1,1", "--w-max", "1", "--robots", "x"], "whole number"),
     (["audit", "L", "--region", "0,0,1,1", "--w-max", "1", "--robot-ids", "1,2,1"], "an id repeats"),
     (["audit", "L", "--region", "0,0,1,1", "--w-max", "1", "--robot-ids", "1,x"], "integers separated"),
     (["audit", "L", "--region", "0,0,1,1", "--w-max", "1", "--out", ""], "an empty path"),  # was: the cwd
     (["sweep", "S", "--out", " "], "an empty path")],
)
def test_argument_type_mistakes_exit_2(argv, needle, capsys):
    with pytest.raises(SystemExit) as ex:
        main(argv)
    assert ex.value.code == 2
    assert needle in capsys.readouterr().err


def test_memory_refusal_is_immediate_and_names_the_estimate(tmp_path):
    """`reproduce paper --dt 1e-7` used to die of MemoryError after 2.4 GB; now a one-line refusal."""
    out = subprocess.run([sys.executable, "-m", "coverage_ctrl", "reproduce", "paper", "--dt", "1e-7",
                          "--out", str(tmp_path / "p")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    line = out.stderr.strip()
    assert len(line.splitlines()) == 1 and "4e+09 steps" in line and "TB" in line and "--record-every" in line
    assert "(about 61 days on the reference loop)" in line  # the memory is not the only thing it lacks
    assert not (tmp_path / "p").exists()


def test_recording_estimate_bounds_the_real_recording():
    from coverage_ctrl.simulation.plan import recording_bytes

    res = simulate(scenarios.paper(), BLFController(), duration=10.0, record_every=3)
    arrays = sum(getattr(res, k).nbytes for k in ("t", "pose", "z", "centroid", "u", "V_k", "H", "min_slack",
                                                  "V_dot", "V_tol"))
    est = recording_bytes(res.n, 200, 3)
    assert arrays <= est <= 4 * arrays + 100 * len(res.t)


def test_every_long_command_has_no_progress():
    from coverage_ctrl.apps.cli import build_parser

    ap = build_parser()
    for argv in (["reproduce", "paper"], ["audit", "L", "--region", "0,0,1,1", "--w-max", "1"], ["verify"],
                 ["sweep", "S", "--out", "o"]):
        assert ap.parse_args(argv).progress is True
        assert ap.parse_args([*argv, "--no-progress"]).progress is False


def _log_with_dropped_robot(tmp_path, keep_fraction: float):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=4.0)
    lines = write_robot_log(res, tmp_path / "run.log", omega_unit="deg/s").read_text().splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("Logging")]
    for s in reversed(starts[int(len(starts) * keep_fraction):]):
        del lines[s + 1]
    path = tmp_path / "dropped.log"
    path.write_text("\n".join(lines) + "\n")
    return path, len(starts)


def test_audit_with_too_few_complete_frames_is_inconclusive_exit_3(tmp_path, capsys):
    log, n = _log_with_dropped_robot(tmp_path, 0.3)
    argv = ["audit", str(log), "--region", "20,20,4000,2800", "--omega-unit", "deg/s", "--w-max", "1.6",
            "--out", str(tmp_path / "a"), "--no-progress"]
    assert main(argv) == 3
    out = capsys.readouterr().out
    assert "\nINCONCLUSIVE: over the" in out and "not a PASS: only" in out and "\nPASS" not in out
    assert f"{n} frames" in out and f"{n - int(n * 0.3)} incomplete" in out
    assert main([*argv, "--min-checked", "0.25"]) == 0
    assert "\nPASS:" in capsys.readouterr().out


def test_audit_with_a_stray_robot_line_audits_every_frame(tmp_path, capsys):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=2.0)
    log = write_robot_log(res, tmp_path / "run.log", omega_unit="deg/s")
    with open(log, "a") as fh:
        fh.write("99999, 1642944466862, 1.0, 1.0, 0.0, 100.0, 100.0, 100.0, 100.0, 0.0, 0.0\n")
    rc = main(["audit", str(log), "--region", "20,20,4000,2800", "--omega-unit", "deg/s", "--w-max", "1.6",
               "--out", str(tmp_path / "a"), "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0 and "PASS" in out
    assert f"{len(res.t)} of them tessellated and fully checked (100.0% of the frames" in out
    assert "1 lines of unknown robots [99999]" in out


def test_audit_holds_the_declared_robots_and_says_why_it_is_inconclusive(tmp_path, capsys):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=1.0)
    log = write_robot_log(res, tmp_path / "run.log", omega_unit="deg/s")
    argv = ["audit", str(log), "--region", "20,20,4000,2800", "--omega-unit", "deg/s", "--w-max", "1.6",
            "--out", str(tmp_path / "a"), "--no-progress"]
    assert main([*argv, "--robots", "7"]) == 3
    out = capsys.readouterr().out
    assert "INCONCLUSIVE: over the" in out and "(0 complete frames, 0 tessellated)" in out
    assert "not a PASS: 7 robots were declared but the log holds 6" in out
    assert main([*argv, "--robot-ids", "20001,20002,20003,20004,20005,20009"]) == 3
    assert "robots [20009] were declared but have no line in the log" in capsys.readouterr().out
    assert main([*argv, "--robot-ids", ",".join(str(20001 + k) for k in range(6))]) == 0
    capsys.readouterr()
    assert main([*argv, "--robots", "5", "--robot-ids", "20001,20002"]) == 2
    _one_line_error(capsys, "disagree")
    # a robot outside the region in every frame: nothing tessellates, the state check still speaks
    assert main([*argv[:2], "--region", "5000,5000,6000,6000", *argv[4:]]) == 1
    out = capsys.readouterr().out
    assert "FAIL: over the" in out and "0 tessellated)" in out and "state constraint VIOLATED" in out


def test_verify_controller_is_found_in_the_current_directory(tmp_path):
    """A console script's sys.path holds its own folder, not the cwd: load_controller adds the cwd."""
    (tmp_path / "my_ctl_14.py").write_text(
        "from coverage_ctrl import BLFController\n\ndef make():\n    return BLFController()\n")
    elsewhere = tmp_path / "bin"
    elsewhere.mkdir()
    probe = elsewhere / "probe.py"
    probe.write_text(
        "import importlib.util, sys\n"
        "print('plain import finds it:', importlib.util.find_spec('my_ctl_14') is not None)\n"
        "from coverage_ctrl.verification.runner import load_controller\n"
        "from coverage_ctrl import scenarios\n"
        "print(type(load_controller('my_ctl_14:make').make(scenarios.paper(), 0.05)).__name__)\n")
    out = subprocess.run([sys.executable, str(probe)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["plain import finds it: False", "BLFController"]


PLUGIN = '''
import numpy as np
from coverage_ctrl import Claim, Controller
from coverage_ctrl.simulation.registry import ControllerSpec, register_controller

class Still(Controller):
    name = "myplug-still"
    claims = frozenset({{Claim.REGION_INVARIANCE, Claim.INPUT_BOUND}})
    def inputs(self, obs):
        if obs.t > {crash_after}:
            raise ValueError("a bug inside the run")
        return np.array(obs.omega0, dtype=float)

register_controller(ControllerSpec("myplug-still", lambda gain, s, dt: Still(), "no gain", verify=Still),
                    replace=True)
'''


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    """A folder holding a user module that registers ``myplug-still``; it is the current directory."""
    from coverage_ctrl.simulation.registry import CONTROLLERS

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))
    yield tmp_path
    CONTROLLERS.pop("myplug-still", None)
    for mod in ("myplug", "myplug_crash"):
        sys.modules.pop(mod, None)


def test_sweep_plugin_option_loads_a_user_registered_controller(plugin_dir, capsys):
    (plugin_dir / "myplug.py").write_text(PLUGIN.format(crash_after=1e9))
    spec = plugin_dir / "spec.toml"
    spec.write_text('duration = 0.2\n[grid]\ncontrollers = ["myplug-still"]\n')
    argv = ["sweep", str(spec), "--out", str(plugin_dir / "o"), "--workers", "1", "--no-progress"]
    assert main(argv) == 2  # without the plugin the name is unknown: a usage mistake
    assert "controller 'myplug-still' is not one of" in capsys.readouterr().err
    assert main([*argv, "--plugin", "myplug"]) == 0
    table = pd.read_csv(plugin_dir / "o" / "table.csv")
    assert table.controller.tolist() == ["myplug-still"] and table.status.tolist() == ["completed"]


def test_a_plugin_that_cannot_be_imported_is_a_usage_error(plugin_dir, capsys):
    spec = plugin_dir / "spec.toml"
    spec.write_text('[grid]\ncontrollers = ["blf-sign"]\n')
    assert main(["sweep", str(spec), "--out", str(plugin_dir / "o"), "--plugin", "no_such_plugin_9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("coverage-ctrl sweep: --plugin: cannot import 'no_such_plugin_9'") and "\n" not in err


def test_a_value_error_inside_a_sweep_run_is_an_error_not_a_usage_mistake(plugin_dir, capsys):
    (plugin_dir / "myplug_crash.py").write_text(PLUGIN.format(crash_after=0.1))
    spec = plugin_dir / "spec.toml"
    spec.write_text('duration = 0.5\n[grid]\ncontrollers = ["blf-sign", "myplug-still"]\n')
    rc = main(["sweep", str(spec), "--out", str(plugin_dir / "o"), "--workers", "1", "--no-progress",
               "--plugin", "myplug_crash"])
    err = capsys.readouterr().err
    assert rc == 3, err
    assert "ERROR: run" in err and "myplug-still on paper" in err and "ValueError: a bug inside the run" in err
    assert len(list((plugin_dir / "o" / "runs").glob("*.json"))) == 1  # blf-sign's run is kept


def test_verify_plugin_option_verifies_a_registered_controller(plugin_dir, capsys):
    (plugin_dir / "myplug.py").write_text(PLUGIN.format(crash_after=1e9))
    rc = main(["verify", "--plugin", "myplug", "--no-mutants", "--no-scenarios", "--profile", "dev",
               "--max-examples", "2", "--out", str(plugin_dir / "v"), "--no-progress"])
    summary = pd.read_csv(plugin_dir / "v" / "summary.csv")
    assert rc in (0, 1), capsys.readouterr().err
    assert "myplug-still" in set(summary.controller)


def test_a_value_error_while_verifying_is_an_error_not_a_usage_mistake(tmp_path, monkeypatch, capsys):
    import coverage_ctrl.verification as V

    def broken(**kw):
        raise ValueError("a geometry bug deep inside the scenario suite")

    monkeypatch.setattr(V, "verify", broken)
    assert main(["verify", "--out", str(tmp_path / "v"), "--no-progress"]) == 3
    assert "ERROR: ValueError while verifying: a geometry bug" in capsys.readouterr().err


def test_audit_refuses_an_out_folder_that_would_overwrite_the_log(tmp_path, capsys):
    res = simulate(scenarios.lab(2), BLFController(switching="sigmoid", eps=2.0), duration=0.5)
    log = write_robot_log(res, tmp_path / "frames.csv", omega_unit="deg/s")  # a log named like an output
    before = log.read_bytes()
    assert main(["audit", str(log), "--region", "20,20,4000,2800", "--omega-unit", "deg/s", "--w-max", "1.6",
                 "--out", str(tmp_path), "--no-progress"]) == 2
    _one_line_error(capsys, "would overwrite the log being audited")
    assert log.read_bytes() == before
