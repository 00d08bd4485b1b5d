import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from coverage_ctrl import BLFController, scenarios, simulate
from coverage_ctrl.audit import write_robot_log
from coverage_ctrl.cli import main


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
