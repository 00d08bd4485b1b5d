"""A fuzz test of the command line (issue 23): Hypothesis builds arguments, good and bad, for every subcommand
(including the cases the attacks found: broken links as --out, non-finite numbers, declared robot counts that
do not match, specs of another sweep, garbled logs) and runs ``main`` on them in a scratch folder.

Whatever it builds, the command must end with an exit code in {0, 1, 2, 3, 130}, print no traceback, and write
no file outside the output it was given (or its default one). Examples: three times the loaded Hypothesis
profile's (``HYPOTHESIS_PROFILE``: 45 for ``dev``, 300 for ``ci``, 3 000 for ``deep``). Arguments that would
start a long run (``verify`` with valid arguments, a tiny ``--dt`` over a short horizon) are not built.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from coverage_ctrl import BLFController, simulate
from coverage_ctrl.analysis.audit import write_robot_log
from coverage_ctrl.apps.cli import main
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.verification import register_profiles

EXIT_CODES = {0, 1, 2, 3, 130}
_LOG = None


def _good_log_text() -> str:
    """A short lab run in the robot-log format (made once)."""
    global _LOG
    if _LOG is None:
        res = simulate(scenarios.lab(1), BLFController(switching="sigmoid", eps=2.0), duration=0.5)
        with tempfile.TemporaryDirectory() as d:
            _LOG = write_robot_log(res, Path(d) / "run.log", omega_unit="deg/s").read_text()
    return _LOG


def _logs(text: str) -> dict[str, str]:
    lines = text.splitlines()
    nan_robot = [",".join([*ln.split(",")[:9], " nan", ln.split(",")[10]]) if ln.startswith("20002") else ln
                 for ln in lines]
    return {"good": text, "nan-robot": "\n".join(nan_robot) + "\n",
            "garbled": "\n".join("garbage," + ln if i > 10 else ln for i, ln in enumerate(lines)) + "\n",
            "semicolons": text.replace(",", ";"), "empty": "", "binary": "\x00\xff\xfe not a log",
            "inf-input": text.replace(", 0.000000, ", ", inf, ", 1)}


TINY_SPEC = 'name = "fuzz"\nduration = 0.3\n[grid]\ncontrollers = ["lloyd"]\n'
SPECS = {"tiny": TINY_SPEC, "other-name": TINY_SPEC.replace('"fuzz"', '"other"'), "bad-toml": "duration = [",
         "unknown-controller": '[grid]\ncontrollers = ["no-such"]\n', "empty-grid": "[grid]\ncontrollers = []\n",
         "negative-duration": "duration = -1\n[grid]\n", "nan-duration": "duration = nan\n[grid]\n"}

def _mostly(good: list[str], bad: list[str]) -> st.SearchStrategy[str]:
    """A good value three times in four (so that most examples get past the argument checks), else a bad one."""
    return st.sampled_from(good * (3 * max(1, len(bad)) // max(1, len(good))) + bad)


OUTS = _mostly(["out", "out/deeper", "reports/x"], ["FILE", "DANGLING", "DANGLING/sub"])
NUMBER = st.sampled_from(["0.05", "0.1", "0", "-1", "nan", "inf", "abc", "1e400", ""])


@st.composite
def reproduce_args(draw) -> list[str]:
    args = ["reproduce", draw(_mostly(["paper"], ["nothing"]))]
    if draw(st.booleans()):
        args += ["--out", draw(OUTS)]
    dt = draw(_mostly([None, "0.05", "0.1"], ["0", "-1", "nan", "abc", "1e-7"]))
    if dt is not None:
        args += ["--dt", dt]
    if dt != "1e-7":  # a tiny dt is refused for memory only over the default 400 s: never a short long run
        args += ["--duration", draw(_mostly(["0.2", "0.5"], ["0", "-3", "inf", "abc"]))]
    if draw(st.booleans()):
        args += ["--record-every", draw(_mostly(["1", "2"], ["0", "-1", "x", "1.5"]))]
    return [*args, "--no-progress"]


@st.composite
def audit_args(draw) -> list[str]:
    args = ["audit", draw(st.sampled_from(["LOG:good", "LOG:nan-robot", "LOG:garbled", "LOG:semicolons",
                                            "LOG:empty", "LOG:binary", "LOG:inf-input", "missing.log", "."]))]
    args += ["--region", draw(_mostly(["20,20,4000,2800", "5000,5000,6000,6000"],
                                      ["0,0,1", "a,b,c,d", "5,5,1,1", "nan,0,1,1"]))]
    args += ["--w-max", draw(_mostly(["1.6", "0.5"], ["0", "-1", "x", "inf"]))]
    for flag, strategy in (("--omega-unit", _mostly(["deg/s", "rad/s"], ["rpm"])),
                           ("--robots", _mostly(["6", "7", "5"], ["0", "x"])),
                           ("--robot-ids", _mostly(["20001,20002,20003,20004,20005,20006", "1,2", "20002"],
                                                   ["1,1", "x,"])),
                           ("--min-checked", _mostly(["0.5", "1", "0"], ["2", "-0.1", "x"])), ("--out", OUTS)):
        if draw(st.booleans()):
            args += [flag, draw(strategy)]
    return [*args, "--no-progress"]


@st.composite
def sweep_args(draw) -> list[str]:
    args = ["sweep", draw(_mostly(["SPEC:tiny", "SPEC:other-name"],
                                  [f"SPEC:{k}" for k in SPECS if k not in ("tiny", "other-name")] + ["missing.toml"]))]
    if draw(st.integers(0, 9)):  # --out is required: leave it out now and then
        args += ["--out", draw(OUTS)]
    args += ["--workers", draw(_mostly(["1"], ["0", "x", "-2"]))]  # never the default: no pool per example
    if not draw(st.integers(0, 5)):
        args += ["--scheduler", draw(st.sampled_from(["nowhere", "tcp://127.0.0.1:1", "tcp://host:port"]))]
    if draw(st.booleans()):
        args += ["--force"]
    if not draw(st.integers(0, 5)):
        args += ["--plugin", draw(st.sampled_from(["no_such_plugin_module", "os", ""]))]
    return [*args, "--no-progress"]


@st.composite
def report_args(draw) -> list[str]:
    args = ["report"]
    for flag in ("--verify", "--bench", "--paper"):
        if draw(st.booleans()):
            args += [flag, draw(st.sampled_from(["empty", "missing", "FILE", "DANGLING"]))]
    if draw(st.booleans()):
        args += ["--out", draw(st.sampled_from(["r.html", "out", "FILE/r.html", "DANGLING/r.html", "empty"]))]
    return args


VERIFY_BAD = st.sampled_from([["--controller", "no_such_module_fuzz:make"], ["--controller", "os"],
                              ["--profile", "zzz"], ["--out", "FILE"], ["--max-examples", "x"],
                              ["--shrink-seconds", "-1"], ["--random-scenarios", "many"], ["--bogus-flag"]])
JUNK = st.lists(st.sampled_from(["bogus", "--help-me", "-x", "paper", "--out", "", "--", "nan"]), max_size=4)


@st.composite
def command_lines(draw) -> list[str]:
    kind = draw(st.sampled_from(["reproduce", "audit", "sweep", "report", "verify", "junk"]))
    if kind == "verify":
        return ["verify", *draw(VERIFY_BAD), "--no-progress"]
    if kind == "junk":
        return draw(JUNK)
    return draw({"reproduce": reproduce_args(), "audit": audit_args(), "sweep": sweep_args(),
                 "report": report_args()}[kind])


def _materialise(argv: list[str], root: Path) -> list[str]:
    """Put the files the arguments name in ``root``; return the arguments with their paths."""
    (root / "FILE").write_text("an existing file\n")
    (root / "DANGLING").symlink_to(root / "gone")
    (root / "empty").mkdir()
    logs = _logs(_good_log_text())
    out = []
    for a in argv:
        if a.startswith("LOG:"):
            path = root / f"{a[4:]}.log"
            path.write_text(logs[a[4:]], errors="surrogateescape")
            a = str(path)
        elif a.startswith("SPEC:"):
            path = root / f"{a[5:]}.toml"
            path.write_text(SPECS[a[5:]])
            a = str(path)
        out.append(a)
    return out


def _outputs(argv: list[str]) -> list[str]:
    """Where the command may write: its --out (or its default), relative to the scratch folder."""
    defaults = {"reproduce": "reports/paper", "audit": "reports/audit", "report": "reports/report.html",
                "verify": "reports/verify"}
    outs = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
    if not outs and argv and argv[0] in defaults:
        outs = [defaults[argv[0]]]
    return outs


def _files(root: Path) -> set[Path]:
    return {p.relative_to(root) for p in root.rglob("*") if p.is_file() or p.is_symlink()}


register_profiles()
#: Three times the examples of the profile the property tests load (the suite may import this file first).
FUZZ_EXAMPLES = 3 * settings.get_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev")).max_examples


@settings(max_examples=FUZZ_EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(command_lines())
def test_the_command_line_never_crashes_and_writes_only_where_it_was_told(argv):
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        args = _materialise(argv, root)
        before = _files(root)
        here = os.getcwd()
        err, out = io.StringIO(), io.StringIO()
        os.chdir(root)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), np.errstate(all="ignore"):
                try:
                    code = main(args)
                except SystemExit as exc:  # argparse's usage errors and --help
                    code = exc.code if isinstance(exc.code, int) else 2
        finally:
            os.chdir(here)
        text = err.getvalue() + out.getvalue()
        event(f"{argv[0] if argv else 'nothing'}: exit {code}")  # pytest --hypothesis-show-statistics
        assert code in EXIT_CODES, (code, text)
        assert "Traceback" not in text, text
        allowed = [Path(o) for o in _outputs(argv)]
        new = _files(root) - before
        stray = [p for p in new if not any(p == a or a in p.parents for a in allowed)]
        assert not stray, (stray, allowed)
