import os
from pathlib import Path

import numpy as np
import pytest

from coverage_ctrl import BLFController, Region, simulate
from coverage_ctrl.analysis.audit import MIN_CHECKED, audit_log, read_robot_log, write_robot_log
from coverage_ctrl.simulation import scenarios

REAL_LOG = Path(os.environ.get("COVERAGE_CTRL_SHARED", Path(__file__).resolve().parents[2] / "shared")) \
    / "data" / "robot-log-1.log"
LAB_REGION = Region.rectangle(20, 20, 4000, 2800)


@pytest.fixture(scope="module")
def lab_run():
    return simulate(scenarios.lab(1), BLFController(switching="sigmoid", eps=2.0), duration=8.0)


def test_audit_of_a_simulated_log_recovers_the_simulation(tmp_path, lab_run):
    path = write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s")
    log = read_robot_log(path)
    assert log.n_frames == len(lab_run.t) and len(log.complete) == log.n_frames
    assert log.problems == {"malformed_lines": 0, "incomplete_frames": 0, "duplicate_agent_frames": 0,
                            "empty_frames": 0, "unknown_robot_lines": 0}
    rep = audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6)
    s = rep.summary
    assert s.agent.tolist() == list(range(20001, 20007)) and (s.frames == len(lab_run.t)).all()
    # logged with 6 decimals: recomputed centroids and V_k agree to rounding
    assert s.centroid_err_max.max() < 1e-5
    assert s.V_err_max.max() < 1e-4
    assert np.allclose(s.u_max_rad_s, np.abs(lab_run.u).max(axis=0), atol=1e-7)
    slack = LAB_REGION.slack(lab_run.z.reshape(-1, 2)).min(axis=1).reshape(lab_run.z.shape[:2]).min(axis=0)
    assert np.allclose(s.min_slack, slack, atol=1e-5)
    assert rep.ok and s.input_ok.all() and s.state_ok.all()


def test_malformed_and_incomplete_frames_are_counted_not_fatal(tmp_path, lab_run):
    path = write_robot_log(lab_run, tmp_path / "sim.log")
    lines = path.read_text().splitlines()
    frame_starts = [i for i, line in enumerate(lines) if line.startswith("Logging")]
    # frame 2: drop a robot; frame 4: garble a line; frame 6: repeat a robot; shuffle frame 8
    lines[frame_starts[4] + 3] = "20003, 12, not-a-number"
    lines[frame_starts[6] + 2] = lines[frame_starts[6] + 1]
    f8 = frame_starts[8]
    lines[f8 + 1:f8 + 7] = lines[f8 + 1:f8 + 7][::-1]
    del lines[frame_starts[2] + 5]
    lines.append("garbage at the end")
    bad = tmp_path / "bad.log"
    bad.write_text("\n".join(lines))
    log = read_robot_log(bad)
    assert log.problems["malformed_lines"] == 2
    assert log.problems["incomplete_frames"] == 2  # frame 2 and the garbled frame 4
    assert log.problems["duplicate_agent_frames"] == 1
    assert 8 in log.complete and 2 not in log.complete
    rep = audit_log(log, LAB_REGION, omega_unit="rad/s", w_max=1.6)
    assert rep.summary.frames.iloc[0] == log.n_frames - 3
    assert rep.summary.centroid_err_max.max() < 1e-5  # the shuffled frame is fine too
    assert any("not-a-number" in e for e in log.examples)


def test_wrong_unit_flags_the_input_bound(tmp_path, lab_run):
    log = read_robot_log(write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s"))
    rep = audit_log(log, LAB_REGION, omega_unit="rad/s", w_max=1.6)  # deg/s read as rad/s
    assert not rep.summary.input_ok.all() and not rep.ok


def test_audit_arguments_are_checked(tmp_path, lab_run):
    log = read_robot_log(write_robot_log(lab_run, tmp_path / "sim.log"))
    with pytest.raises(ValueError, match="omega_unit"):
        audit_log(log, LAB_REGION, omega_unit="rpm", w_max=1.6)
    with pytest.raises(ValueError, match="w_max"):
        audit_log(log, LAB_REGION, w_max=-1.0)


@pytest.mark.skipif(not REAL_LOG.is_file(), reason=f"real robot log not present at {REAL_LOG}")
def test_real_robot_log_centroids_match_within_2mm():
    log = read_robot_log(REAL_LOG)
    assert len(log.complete) > 800
    rep = audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6)
    # measured values: reports/ledger/robot_log.csv (the audit paragraph of docs/cli.md)
    assert rep.frames.centroid_err.median() < 2.0
    assert (rep.summary.centroid_err_median < 2.0).all()
    assert rep.summary.input_ok.all() and rep.summary.state_ok.all()
    # the robots' V does rise between frames, against eq. (14)
    assert rep.v_rises()["rises"] > 0


STRAY = "99999, 1642944466862, 1.0, 1.0, 0.0, 100.0, 100.0, 100.0, 100.0, 0.0, 0.0"


def _with_stray_line(src: Path, dst: Path, at_frame: int = 3) -> Path:
    """``src`` with one well-formed line from an unknown robot added to frame ``at_frame``."""
    lines = src.read_text().splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("Logging")]
    lines.insert(starts[at_frame] + 1, STRAY)
    dst.write_text("\n".join(lines) + "\n")
    return dst


def test_an_unknown_robot_id_never_discards_the_known_robots_frames(tmp_path, lab_run):
    clean = write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s")
    log = read_robot_log(_with_stray_line(clean, tmp_path / "stray.log"))
    assert log.agents == tuple(range(20001, 20007)) and log.unknown_agents == (99999,)
    assert len(log.complete) == log.n_frames == len(lab_run.t)  # frame 3 too: the stray is set aside
    assert log.problems["unknown_robot_lines"] == 1 and log.problems["incomplete_frames"] == 0
    assert any("robot 99999" in e for e in log.examples)
    rep = audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6)
    assert rep.verdict == "PASS" and rep.frames_checked == log.n_frames
    assert 99999 not in set(rep.frames.agent) and rep.summary.centroid_err_max.max() < 1e-5


def test_too_few_checked_frames_is_inconclusive_not_pass(tmp_path, lab_run):
    path = write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s")
    lines = path.read_text().splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("Logging")]
    keep = len(starts) // 4  # drop one robot from the last three quarters of the frames
    for s in reversed(starts[keep:]):
        del lines[s + 1]
    short = tmp_path / "short.log"
    short.write_text("\n".join(lines) + "\n")
    log = read_robot_log(short)
    assert len(log.complete) == keep and log.problems["incomplete_frames"] == len(starts) - keep
    rep = audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6)
    assert not rep.violated and rep.frames_checked == keep
    assert rep.checked_fraction < MIN_CHECKED and rep.verdict == "INCONCLUSIVE" and not rep.ok
    assert rep.skipped()["incomplete"] == len(starts) - keep
    assert sum(rep.skipped().values()) + rep.frames_checked == log.n_frames
    # the stated fraction is the user's to choose; a violation is a FAIL whatever the fraction
    assert audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6, min_checked=0.2).verdict == "PASS"
    assert audit_log(log, LAB_REGION, omega_unit="rad/s", w_max=1.6).verdict == "FAIL"
    with pytest.raises(ValueError, match="min_checked"):
        audit_log(log, LAB_REGION, w_max=1.6, min_checked=1.5)


def test_untessellable_frames_count_as_skipped_and_carry_no_V(tmp_path, lab_run):
    path = write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s")
    log = read_robot_log(path)
    # a region that leaves every virtual centre outside: nothing can be tessellated
    rep = audit_log(log, Region.rectangle(5000, 5000, 6000, 6000), omega_unit="deg/s", w_max=1.6)
    assert rep.unusable_frames == len(log.complete) and rep.frames_checked == 0
    assert rep.skipped()["not tessellable"] == len(log.complete)
    assert rep.verdict == "FAIL"  # the centres are outside: the state constraint is broken
    assert rep.v_rises()["transitions"] == 0  # no recomputed V, not a V of 0


@pytest.mark.skipif(not REAL_LOG.is_file(), reason=f"real robot log not present at {REAL_LOG}")
def test_real_log_with_one_stray_line_still_audits_every_frame(tmp_path):
    clean = read_robot_log(REAL_LOG)
    log = read_robot_log(_with_stray_line(REAL_LOG, tmp_path / "stray.log", at_frame=10))
    assert log.unknown_agents == (99999,) and log.complete == clean.complete and len(log.complete) > 800
    assert log.rows.equals(clean.rows)  # the known robots' lines, every one of them
    rep = audit_log(log, LAB_REGION, omega_unit="deg/s", w_max=1.6)
    assert rep.frames_checked == len(clean.complete) and rep.verdict == "PASS"  # was: 854 of 855 skipped


# issue 23: the audit counts against what the log holds, not against what parsed


def _edit(path: Path, dst: Path, edit) -> Path:
    """``path`` with ``edit(lineno, line) -> line or None`` (None drops the line) applied to every line."""
    out = []
    for i, line in enumerate(path.read_text().splitlines()):
        new = edit(i, line)
        if new is not None:
            out.append(new)
    dst.write_text("\n".join(out) + "\n")
    return dst


def _robot(line: str) -> str:
    return line.split(",")[0].strip()


def _with_w(line: str, w: str) -> str:
    parts = line.split(",")
    parts[9] = f" {w}"
    return ",".join(parts)


@pytest.fixture
def lab_log(tmp_path, lab_run):
    return write_robot_log(lab_run, tmp_path / "sim.log", omega_unit="deg/s")


def _audit(path: Path, **kw):
    return audit_log(read_robot_log(path, **kw), LAB_REGION, omega_unit="deg/s", w_max=1.6)


def test_a_robot_whose_every_line_is_unusable_is_missing_from_every_frame_not_dropped(tmp_path, lab_log):
    bad = _edit(lab_log, tmp_path / "nan.log", lambda i, s: _with_w(s, "nan") if _robot(s) == "20002" else s)
    rep = _audit(bad)
    assert 20002 in rep.log.agents and rep.log.bad_lines_per_agent[20002] == rep.log.lines_per_agent[20002] > 0
    assert rep.frames_checked == 0 and rep.verdict == "INCONCLUSIVE"
    assert any(r.startswith("robot 20002:") and "unusable" in r for r in rep.inconclusive_reasons())


def test_a_robot_with_most_of_its_lines_unusable_is_inconclusive_and_named(tmp_path, lab_log):
    count = iter(range(10**6))
    bad = _edit(lab_log, tmp_path / "most.log",
                lambda i, s: (_with_w(s, "nan") if next(count) % 20 else s) if _robot(s) == "20002" else s)
    rep = _audit(bad)
    assert 20002 in rep.log.agents and rep.log.unknown_agents == ()  # not a stray: its lines are there
    assert rep.verdict == "INCONCLUSIVE"
    assert any(r.startswith("robot 20002:") for r in rep.inconclusive_reasons())


def test_lines_the_parser_cannot_split_count_against_the_log(tmp_path, lab_log):
    semi = _edit(lab_log, tmp_path / "semi.log", lambda i, s: s.replace(",", ";") if _robot(s) == "20003" else s)
    rep = _audit(semi)
    assert rep.verdict == "INCONCLUSIVE" and rep.line_fraction < MIN_CHECKED
    garbage = _edit(lab_log, tmp_path / "garbage.log", lambda i, s: "garbage," + s if i >= 200 and s else s)
    rep = _audit(garbage)
    assert rep.log.n_frames < 40 and rep.checked_fraction == 1.0  # what parsed is all checked ...
    assert rep.verdict == "INCONCLUSIVE" and rep.line_fraction < 0.2  # ... but it is a sliver of the log
    assert any("robot lines are in checked frames" in r for r in rep.inconclusive_reasons())


def test_the_declared_robot_count_and_ids_are_held(tmp_path, lab_log):
    assert _audit(lab_log, n_agents=6).verdict == "PASS"
    rep = _audit(lab_log, n_agents=7)
    assert rep.verdict == "INCONCLUSIVE" and rep.frames_checked == 0
    assert any("7 robots were declared but the log holds 6" in r for r in rep.inconclusive_reasons())
    gone = _edit(lab_log, tmp_path / "gone.log", lambda i, s: None if _robot(s) == "20002" else s)
    assert _audit(gone).verdict == "PASS"  # nothing says a sixth robot should be there
    assert _audit(gone, n_agents=6).verdict == "INCONCLUSIVE"
    rep = _audit(gone, robot_ids=tuple(range(20001, 20007)))
    assert rep.verdict == "INCONCLUSIVE" and any("[20002]" in r for r in rep.inconclusive_reasons())
    with pytest.raises(ValueError, match="robot_ids"):
        read_robot_log(lab_log, robot_ids=(1, 1))
    with pytest.raises(ValueError, match=r"n_agents .*robot_ids"):
        read_robot_log(lab_log, n_agents=5, robot_ids=(1, 2))


def test_an_infinite_input_is_an_input_bound_violation_not_a_skipped_line(tmp_path, lab_log):
    inf = _edit(lab_log, tmp_path / "inf.log", lambda i, s: _with_w(s, "inf") if i == 3 else s)
    rep = _audit(inf)
    assert rep.log.problems["malformed_lines"] == 0 and rep.frames_checked == rep.log.n_frames
    assert rep.verdict == "FAIL" and not rep.summary.input_ok.all()


# attack finds (issue 23 review): violations that no complete frame holds, and robots left out


def test_a_violation_in_an_incomplete_or_repeated_frame_is_a_fail_not_skipped(tmp_path, lab_log):
    lines = lab_log.read_text().splitlines()
    starts = [i for i, s in enumerate(lines) if s.startswith("Logging")]
    f = starts[5]
    lines[f + 1] = _with_w(lines[f + 1], "5000")  # robot 20001 far over the bound ...
    del lines[f + 2]  # ... in a frame that lacks a robot
    path = tmp_path / "incomplete.log"
    path.write_text("\n".join(lines) + "\n")
    rep = _audit(path)
    assert 5 not in rep.log.complete and rep.verdict == "FAIL" and not rep.summary.input_ok.all()
    lines = lab_log.read_text().splitlines()
    f = [i for i, s in enumerate(lines) if s.startswith("Logging")][5]
    outside = lines[f + 1].split(",")
    outside[5] = " -500.0"  # a virtual centre outside, on a repeated robot's extra line
    lines.insert(f + 1, ",".join(outside))
    path.write_text("\n".join(lines) + "\n")
    rep = _audit(path)
    assert rep.log.problems["duplicate_agent_frames"] == 1 and rep.verdict == "FAIL"
    assert not rep.summary.state_ok.all()


def test_a_robot_left_out_of_the_declaration_is_inconclusive_not_a_stray(tmp_path, lab_log):
    rep = _audit(lab_log, n_agents=5)
    assert rep.log.undeclared and rep.verdict == "INCONCLUSIVE"
    assert any("not among the robots declared" in r for r in rep.inconclusive_reasons())
    rep = audit_log(read_robot_log(lab_log, n_agents=5), LAB_REGION, omega_unit="deg/s", w_max=1.6, min_checked=0.5)
    assert rep.verdict == "INCONCLUSIVE"  # not only for the share of lines checked
    assert any("not one of the declared robots" in e for e in rep.log.examples)


def test_a_stray_robot_that_breaks_a_bound_keeps_the_audit_from_passing(tmp_path, lab_log):
    lines = lab_log.read_text().splitlines()
    starts = [i for i, s in enumerate(lines) if s.startswith("Logging")]
    for f in reversed(starts[:1]):  # a few lines of robot 99999, far over the bound
        lines.insert(f + 1, _with_w(STRAY, "9999"))
    path = tmp_path / "stray.log"
    path.write_text("\n".join(lines) + "\n")
    rep = _audit(path)
    assert rep.log.unknown_agents == (99999,) and rep.summary.input_ok.all()
    assert rep.verdict == "INCONCLUSIVE" and any(r.startswith("robot 99999, set aside as a stray")
                                                 for r in rep.inconclusive_reasons())


def test_a_robot_line_glued_onto_a_separator_is_counted_not_lost(tmp_path, lab_log):
    lines = lab_log.read_text().splitlines()
    f = [i for i, s in enumerate(lines) if s.startswith("Logging")][3]
    lines[f] = "Logging " + lines[f + 1]
    del lines[f + 1]
    path = tmp_path / "glued.log"
    path.write_text("\n".join(lines) + "\n")
    log = read_robot_log(path)
    assert log.problems["malformed_lines"] == 1 and log.data_lines == len(read_robot_log(lab_log).rows)
    assert any("after the Logging separator" in e for e in log.examples)
