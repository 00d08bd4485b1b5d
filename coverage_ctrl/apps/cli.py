"""The ``coverage-ctrl`` command line.

Commands:

* ``coverage-ctrl reproduce paper [--out DIR]``: the paper's Figures 1-4 from a real run;
* ``coverage-ctrl audit LOG --region X0,Y0,X1,Y1 --omega-unit deg/s --w-max 1.6 --out DIR``;
* ``coverage-ctrl verify [--controller package.module:factory] [--plugin MODULE] [--profile ci] [--out DIR]``;
* ``coverage-ctrl sweep SPEC --out DIR [--plugin MODULE] [--scheduler ADDRESS|local] [--workers N] [--force]``;
* ``coverage-ctrl compare --out DIR [--quick] [--controllers NAME ...] [--families F ...] [--seeds N]
  [--scheduler ADDRESS|local] [--workers N]``: the leaderboard (:mod:`coverage_ctrl.apps.compare`);
* ``coverage-ctrl report [--verify DIR] [--bench DIR] [--out FILE]``: one self-contained HTML page.

Every command has ``--help``; long runs draw a progress bar on stderr (plain lines when
stderr is not a terminal; ``--no-progress`` turns it off). ``--plugin MODULE`` (``verify``
and ``sweep``, repeatable) imports a module of yours that registers controllers or
scenarios (:mod:`coverage_ctrl.simulation.registry`) before the command starts, here and in every
sweep worker. Exit codes: 0 PASS / done, 1 FAIL, 2 a usage mistake found before any work
starts (a one-line message on stderr, never a traceback), 3 an audit that is INCONCLUSIVE
(too few frames could be checked), a ``verify`` ERROR, or a sweep run that raised once
started (:class:`~coverage_ctrl.apps.sweep.RunError`: the runs stored so far stay).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..analysis.verdicts import Verdict

__all__ = ["EXIT_ERROR", "EXIT_FAIL", "EXIT_INCONCLUSIVE", "EXIT_OK", "EXIT_USAGE", "UsageError", "main"]

EXIT_OK, EXIT_FAIL, EXIT_INCONCLUSIVE = Verdict.PASS.exit_code, Verdict.FAIL.exit_code, Verdict.INCONCLUSIVE.exit_code
#: A mistake found before anything ran (a bad argument, spec or file): never a verdict.
EXIT_USAGE = 2
#: The files ``audit`` writes into its --out folder.
AUDIT_FILES = ("summary.csv", "frames.csv", "V.png", "centroid_error.png")
#: A reproduce run estimated to take longer than this (s) says so before it starts.
LONG_RUN_S = 60.0
#: A run failed once started (a sweep run raised, a verified controller crashed): not a usage mistake.
EXIT_ERROR = Verdict.ERROR.exit_code


class UsageError(ValueError):
    """A mistake in the command line: reported as one line on stderr, exit status 2.

    Examples
    --------
    It is a :class:`ValueError`, so library callers may catch either:

    >>> try:
    ...     raise UsageError("--w-max must be > 0")
    ... except ValueError as exc:
    ...     print(type(exc).__name__, exc)
    UsageError --w-max must be > 0
    """


def _refuse_broken_link(p: Path, out: Path, flag: str = "--out") -> None:
    """A usage error if ``p`` (``out`` or a folder on its path) is a symbolic link to nothing."""
    if p.is_symlink() and not p.exists():
        where = "" if p == out else f" on its path, {str(p)!r},"
        raise UsageError(f"{flag} {str(out)!r}{where} is a symbolic link to {os.readlink(p)!r}, which does not "
                         "exist; remove the link or give another path")


def _check_out_dir(out: Path, flag: str = "--out") -> None:
    """``out`` must be a folder or creatable as one: no existing file, and no broken link, on its path."""
    for p in (out, *out.parents):
        _refuse_broken_link(p, out, flag)
        if p.exists():
            if not p.is_dir():
                what = "is an existing file" if p == out else f"is inside {str(p)!r}, an existing file"
                raise UsageError(f"{flag} {str(out)!r} {what}; give a folder")
            if not os.access(p, os.W_OK | os.X_OK):
                raise UsageError(f"{flag} {str(out)!r}: {str(p)!r} is not writable")
            return


def _out_path(text: str) -> Path:
    """``--out``: a path, never empty (``Path("")`` would silently mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; give a folder or file to write")
    return Path(text)


def _region_arg(text: str):
    """``X0,Y0,X1,Y1`` (a rectangle) or a file of ``x,y`` vertex lines (CSV, '#' comments)."""
    from ..geometry.region import Region

    path = Path(text)
    if path.is_file():
        try:
            pts = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"cannot read vertices from {text!r}: {exc}") from exc
        try:
            return Region.from_vertices(pts)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"vertices in {text!r}: {exc}") from exc
    try:
        x0, y0, x1, y1 = (float(p) for p in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"--region must be X0,Y0,X1,Y1 (four numbers) or a vertices file; got {text!r}"
        ) from exc
    try:
        return Region.rectangle(x0, y0, x1, y1)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def _positive(text: str) -> float:
    try:
        val = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from exc
    if not (np.isfinite(val) and val > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return val


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..control.controllers import BLFController
    from ..simulation.plan import run_plan
    from ..simulation.run import simulate
    from ..simulation.scenarios import paper
    from .figures import write_paper_figures
    from .html_report import write_provenance

    scenario = paper()
    try:
        plan = run_plan(scenario, args.dt, args.duration, args.record_every)
    except (TypeError, ValueError) as exc:
        raise UsageError("--" + str(exc).replace("record_every", "record-every")) from None  # names the option
    problem = plan.memory_problem(flags=("--dt", "--record-every"))
    if problem:
        raise UsageError(problem)
    if plan.seconds > LONG_RUN_S:
        from ..simulation.plan import format_seconds

        print(f"coverage-ctrl reproduce: {plan.n_steps:.3g} steps will take about {format_seconds(plan.seconds)} "
              "(Ctrl-C stops it; a larger --dt is faster)", file=sys.stderr)
    res = simulate(scenario, BLFController(), dt=args.dt, duration=args.duration,
                   record_every=args.record_every, progress=args.progress)
    files = write_paper_figures(res, args.out)
    err = np.linalg.norm(res.z[-1] - res.centroid[-1], axis=1)
    over = "" if plan.record_every == 1 else f" over the {len(res.t)} recorded samples of {plan.n_steps} steps"
    run = (f"{res.status}; V: {res.V[0]:.6g} -> {res.V[-1]:.6g}; max |u| = {np.nanmax(np.abs(res.u)):.6g} rad/s "
           f"(w_max = {scenario.w_max.max():g}); min slack = {np.nanmin(res.min_slack):.6g}{over}; "
           f"final |z - C| = {', '.join(f'{e:.3g}' for e in err)}")
    files.append(write_provenance(args.out, run=f"the paper run, dt {plan.dt:g} s over {plan.duration:g} s: {run}",
                                  dt=plan.dt, duration=plan.duration, record_every=plan.record_every,
                                  status=str(res.status.code)))
    print(run.replace("; V: ", "\nV: ", 1))
    for f in files:
        print(f"wrote {f}")
    return 0 if res.ok else 1


def _cmd_audit(args: argparse.Namespace) -> int:
    from .._common.atomic import write_csv, write_figure
    from ..analysis.audit import audit_log, read_robot_log
    from .figures import audit_blf_figure, audit_centroid_error_figure

    if args.robots is not None and args.robot_ids is not None and args.robots != len(args.robot_ids):
        raise UsageError(f"--robots {args.robots} and --robot-ids (of {len(args.robot_ids)} robots) disagree; "
                         "give one of them")
    written = [Path(args.out) / f for f in AUDIT_FILES]
    if any(f.exists() and f.samefile(args.log) for f in written):
        raise UsageError(f"--out {str(args.out)!r} would overwrite the log being audited, {str(args.log)!r}; give "
                         "another folder")
    log = read_robot_log(args.log, n_agents=args.robots, robot_ids=args.robot_ids)
    if not log.agents or not log.data_lines:
        raise UsageError(f"no robot line in {str(args.log)!r} (is it a robot log?): {log.n_frames} frames, "
                         f"{log.data_lines} lines, problems {log.problems}")
    report = audit_log(log, args.region, omega_unit=args.omega_unit, w_max=args.w_max,
                       progress=args.progress, min_checked=args.min_checked)
    out = Path(args.out)
    write_csv(out / "summary.csv", report.summary)
    write_csv(out / "frames.csv", report.frames)
    import matplotlib.pyplot as plt

    for stem, make in (("V", audit_blf_figure), ("centroid_error", audit_centroid_error_figure)):
        fig, _ = make(report)
        write_figure(out / f"{stem}.png", fig)
        plt.close(fig)
    p = log.problems
    skipped = report.skipped()
    stray = f" {list(log.unknown_agents)}" if log.unknown_agents else ""
    print(f"{args.log}: {log.n_frames} frames and {log.data_lines} robot lines, robots {list(log.agents)}; "
          f"{len(log.complete)} frames complete, {report.frames_checked} of them tessellated and fully checked "
          f"({report.checked_fraction:.1%} of the frames, {report.line_fraction:.1%} of the lines; a PASS needs "
          f"{report.min_checked:.0%} of each); skipped: " + ", ".join(f"{v} {k}" for k, v in skipped.items())
          + f"; {p['malformed_lines']} malformed lines and {p['unknown_robot_lines']} lines of unknown "
          f"robots{stray} set aside")
    for ex in log.examples:
        print(f"  e.g. {ex}")
    print(f"W read as {args.omega_unit}; w_max = {args.w_max:g} rad/s")
    with np.printoptions(precision=4):
        print(report.summary.to_string(index=False))
    r = report.v_rises()
    if r["transitions"]:
        print(f"V: {r['V_first']:.6g} -> {r['V_last']:.6g}; it rose in {int(r['rises'])} of "
              f"{int(r['transitions'])} frame transitions (largest rise {r['max_rise']:.4g}, total "
              f"{r['total_rise']:.4g}): eq. (14) claims it never rises")
    verdict = report.verdict
    reasons = report.inconclusive_reasons()
    summ = report.summary
    if len(summ):
        print(f"{verdict}: over the {int(summ.lines.sum())} usable lines of the experiment's robots, input bound "
              f"{'kept' if summ.input_ok.all() else 'VIOLATED'}, state constraint "
              f"{'kept' if summ.state_ok.all() else 'VIOLATED'} ({len(log.complete)} complete frames, "
              f"{report.frames_checked} tessellated)"
              + (f"; not a PASS: {'; '.join(reasons)}" if reasons and verdict is not Verdict.FAIL else ""))
    else:
        print(f"{verdict}: no usable line of the experiment's robots, nothing checked: {'; '.join(reasons)}")
    print(f"wrote {out}/{', '.join(AUDIT_FILES)}")
    return verdict.exit_code


def _cmd_verify(args: argparse.Namespace) -> int:
    try:
        from ..paper.ledger import write_claims
        from ..verification import verify
    except ImportError as exc:
        print(f"coverage-ctrl verify: {exc}", file=sys.stderr)
        return 2
    if args.max_examples is not None and args.max_examples < 1:
        print(f"coverage-ctrl verify: --max-examples must be >= 1; got {args.max_examples}", file=sys.stderr)
        return 2
    if args.random_scenarios < 0:
        print(f"coverage-ctrl verify: --random-scenarios must be >= 0; got {args.random_scenarios}",
              file=sys.stderr)
        return 2
    try:
        report = verify(out=args.out, profile=args.profile, controller=args.controller,
                        mutants=args.mutants, scenarios=args.scenarios, baselines=args.baselines,
                        quick=args.quick, progress=args.progress, max_examples=args.max_examples,
                        n_random=args.random_scenarios, fail_fast=args.fail_fast, shrink_seconds=args.shrink_seconds,
                        ledger=write_claims)
    except ValueError as exc:  # --controller was loaded in _check_args: this one arose while verifying
        print(f"coverage-ctrl verify: ERROR: {type(exc).__name__} while verifying: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"verify ({args.profile} profile, {report.seconds:.0f} s)")
    for r in report.properties:
        mark = {Verdict.PASS: "ok  ", Verdict.FAIL: "FAIL", Verdict.ERROR: "ERR "}[r.verdict]
        if r.subject not in report.gating and not r.verdict.is_pass:
            mark = "viol"
        print(f"  {mark} {r.subject:<24} {r.property:<20} {r.examples:4d} examples, {r.violations} violations, "
              f"worst {r.worst:.3g}" + (f", {r.rejected} rejected" if r.rejected else ""))
    for r in report.reference_violations:
        print(f"\nVIOLATION: {r.subject} / {r.property}\n  minimal counterexample: {r.counterexample}")
    for e in report.errors:
        print(f"\nERROR: {e}")
    for m in report.mutants:
        print(f"  mutant {m.mutant:<28} {'caught by ' + m.by if m.caught else 'NOT CAUGHT'}")
    bad = report.scenario_violations
    if len(report.scenarios):
        refused = int((report.scenarios.status == "refused").sum()) if "status" in report.scenarios else 0
        what = (f"{len(report.scenarios) - refused} runs checked, {refused} refused (the controller's validate or "
                f"start_outside: nothing checked on them)" if refused else f"{len(report.scenarios)} runs")
        print(f"  scenario suite: {what}, {len(bad)} with violations by gating controllers")
    elif not args.scenarios:
        print("  scenario suite skipped (--no-scenarios): liveness was not checked")
    for _, row in bad.iterrows():
        print(f"VIOLATION: {row.controller} on {row.scenario}: {row.violations}")
    for m in report.uncaught:
        print(f"UNCAUGHT MUTANT: {m.mutant}: {m.detail}")
    claims = report.claim_verdicts()
    for name, rows in claims.groupby("controller", sort=False):  # every claim's verdict, declared or not
        cells = [f"{r.claim} {r.verdict}" for r in rows.itertuples() if r.declared]
        others = [f"{r.claim}: {r.verdict}" for r in rows.itertuples()
                  if not r.declared and r.verdict != "not measured"]
        print(f"  claims of {name}: " + ("; ".join(cells) or "none declared")
              + (f" | {'; '.join(others)}" if others else ""))
    for name in report.undeclared:
        if name in report.gating:
            print(f"INCONCLUSIVE: {name} declares no claims (see the message above for what it can declare)")
    try:  # the report is a view of the verdict: failing to write it must not change the verdict
        _report_step(Path(args.out), verdict=report.verdict, command="verify",
                     profile=args.profile,
                     controller=args.controller.name if args.controller else "reference, baselines and mutants",
                     quick=args.quick, random_scenarios=args.random_scenarios,
                     **({"max_examples": args.max_examples} if args.max_examples is not None else {}))
    except (OSError, ValueError) as exc:
        print(f"coverage-ctrl verify: could not write the HTML report: {exc}", file=sys.stderr)
    print(f"{report.verdict}; wrote {args.out}/")  # the verdict is the last line
    return report.exit_code


def _report_step(verify_dir: Path, *, verdict: str | None = None, **provenance: object) -> None:
    """After ``verify``: record the run's provenance and write ``report.html`` in the verify folder.

    The bench tables are taken from the sibling ``bench`` folder when there is one (the
    default layout, ``reports/verify`` and ``reports/bench``); nothing is written outside
    ``verify_dir``.
    """
    from ..verification.profiles import PROFILES
    from .html_report import write_provenance, write_report

    prof = PROFILES.get(str(provenance.get("profile")), {})
    seed = "derandomised (fixed per property)" if prof.get("derandomize") else "random (Hypothesis' own)"
    provenance.setdefault("max_examples", prof.get("max_examples"))  # --max-examples, else the profile's
    write_provenance(verify_dir, **({"verdict": str(verdict)} if verdict else {}), hypothesis_seed=seed,
                     **provenance)
    out, missing = write_report(verify_dir / "report.html", verify=verify_dir,
                                bench=verify_dir.parent / "bench")
    print(f"wrote {out}" + (f" ({len(missing)} expected files missing, listed in it)" if missing else ""))


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..simulation.run import StatusCode
    from .sweep import RunError, run_sweep

    try:
        table = run_sweep(args.spec, args.out, scheduler=args.scheduler, workers=args.workers,
                          progress=args.progress, plugins=args.plugin, force=args.force)
    except RunError as exc:  # a run raised once started: the runs stored so far stay, the command resumes
        print(f"coverage-ctrl sweep: ERROR: {exc}; the finished runs are stored in {args.out}/runs/ "
              "(the same command resumes)", file=sys.stderr)
        return EXIT_ERROR
    except ValueError as exc:  # found before any run started: the spec, the factories, the scheduler
        print(f"coverage-ctrl sweep: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        raise UsageError(str(exc)) from exc
    failed = table[table.status != StatusCode.COMPLETED] if len(table) and "status" in table else table.iloc[:0]
    print(f"{len(table)} runs in {args.out}/table.csv ({len(failed)} did not complete: "
          f"{', '.join(sorted(set(failed.get('status', [])))) or 'none'})")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from .html_report import write_report

    if args.out.is_dir():
        raise UsageError(f"--out {str(args.out)!r} is a folder; give the HTML file to write")
    if args.out.suffix.lower() not in (".html", ".htm"):  # never over one of its own inputs (a figure, a table)
        raise UsageError(f"--out {str(args.out)!r} must name an .html file")
    _refuse_broken_link(args.out, args.out)
    _check_out_dir(args.out.parent, "--out")
    if not args.verify.is_dir() and not args.bench.is_dir() and not args.paper.is_dir():
        raise UsageError(f"nothing to report: none of --verify {str(args.verify)!r}, --bench {str(args.bench)!r}, "
                         f"--paper {str(args.paper)!r} is a folder (run coverage-ctrl reproduce paper, coverage-ctrl "
                         "verify or nox -s bench first)")
    out, missing = write_report(args.out, verify=args.verify, bench=args.bench, paper=args.paper)
    for m in missing:
        print(f"missing: {m}", file=sys.stderr)
    print(f"wrote {out}")
    return 0


def _fraction(text: str) -> float:
    try:
        val = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1], got {text!r}") from exc
    if not 0 <= val <= 1:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1], got {text!r}")
    return val


def _ids(text: str) -> tuple[int, ...]:
    """``--robot-ids``: distinct integers separated by commas."""
    try:
        ids = tuple(int(p) for p in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected distinct integers separated by commas, got {text!r}") from exc
    if len(set(ids)) != len(ids):
        raise argparse.ArgumentTypeError(f"expected distinct integers, got {text!r} (an id repeats)")
    return ids


def _whole(text: str, least: int, why: str = "") -> int:
    """A whole number ``>= least`` (``why``: the reason, for the message), or an ``ArgumentTypeError``."""
    try:
        val = int(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from exc
    if val < least:
        raise argparse.ArgumentTypeError(f"expected a whole number >= {least}{why}, got {text!r}")
    return val


def _count(text: str) -> int:
    return _whole(text, 1)


def _add_reproduce(sub: argparse._SubParsersAction) -> None:
    """The ``reproduce`` subcommand."""
    rp = sub.add_parser("reproduce", help="regenerate the paper's Figures 1-4 from a real run",
                        description="Simulate the paper scenario with the BLF controller and write "
                                    "fig1_blf, fig2_cvt, fig3_trajectories, fig4_inputs (PNG + CSV).")
    rp.add_argument("target", choices=["paper"], help="what to reproduce")
    rp.add_argument("--out", type=_out_path, default=Path("reports/paper"),
                    help="output folder (default: %(default)s)")
    rp.add_argument("--dt", type=_positive, default=None,
                    help="sampling period in s (default: the scenario's, 0.05)")
    rp.add_argument("--duration", type=_positive, default=None, help="horizon in s (default: 400)")
    rp.add_argument("--record-every", type=_count, default=1, help="record every K steps (default: 1)")
    rp.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    rp.set_defaults(func=_cmd_reproduce)


def _add_audit(sub: argparse._SubParsersAction) -> None:
    """The ``audit`` subcommand."""
    au = sub.add_parser("audit", help="audit a robot-experiment log",
                        description="Recompute each frame's centroids and V_k from the logged virtual "
                                    "centres; check the input bound and the state constraint.")
    au.add_argument("log", type=Path, help="log file in the authors' format")
    au.add_argument("--region", type=_region_arg, required=True,
                    help="X0,Y0,X1,Y1 for a rectangle, or a file of 'x,y' vertex lines")
    au.add_argument("--omega-unit", choices=["rad/s", "deg/s"], default="rad/s",
                    help="unit of the log's W column (default: %(default)s)")
    au.add_argument("--w-max", type=_positive, required=True, help="turn-rate bound in rad/s")
    au.add_argument("--out", type=_out_path, default=Path("reports/audit"),
                    help="output folder (default: %(default)s)")
    au.add_argument("--min-checked", type=_fraction, default=None, metavar="FRACTION",
                    help="verdict INCONCLUSIVE (exit 3) when fewer than this fraction of the frames could be "
                         "checked (default: 0.9)")
    au.add_argument("--robots", type=_count, default=None, metavar="N",
                    help="robots in the experiment: a frame is complete only with N robots, and a log of fewer "
                         "is INCONCLUSIVE (default: the ids seen in at least a tenth of the frames; others are "
                         "strays, set aside)")
    au.add_argument("--robot-ids", type=_ids, default=None, metavar="ID,ID,...",
                    help="the experiment's robot ids: every frame needs each of them, other ids are strays")
    au.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    au.set_defaults(func=_cmd_audit)


def _add_plugin(parser: argparse.ArgumentParser) -> None:
    """The ``--plugin MODULE`` option (repeatable) of ``parser``."""
    parser.add_argument("--plugin", metavar="MODULE", action="append", default=[],
                        help="import MODULE first (repeatable; the current directory is searched): a module of "
                             "yours that registers controllers or scenarios with coverage_ctrl.simulation.registry at "
                             "import")


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    """``--plugin``, ``--scheduler``, ``--workers`` and ``--no-progress``: how ``sweep`` and ``compare`` run."""
    _add_plugin(parser)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on Dask: a scheduler address (tcp://host:8786) or 'local' for a LocalCluster "
                             "(needs coverage-ctrl[dask]); default: local processes")
    parser.add_argument("--workers", type=_count, default=None,
                        help="processes / LocalCluster workers (default: cores)")
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def _add_verify(sub: argparse._SubParsersAction) -> None:
    """The ``verify`` subcommand."""
    ve = sub.add_parser("verify", help="run the property suite, mutants and scenario suite (the CI gate)",
                        description="Check the reference controller (or yours, with --controller) against "
                                    "every property, prove the suite catches the mutants, run the scenario "
                                    "suite, and write, with whatever completed and whatever the verdict, summary.csv, "
                                    "scenarios.csv (unless --no-scenarios) and mutants.csv (unless --no-mutants or "
                                    "--controller, which runs no mutants); claims.md after a complete run of the "
                                    "package's controllers; and verdict.txt with --controller (which writes no "
                                    "ledger). Exit status: 0 PASS; 1 FAIL (a claim "
                                    "violated by a gating controller: minimal counterexample printed; or an "
                                    "uncaught mutant); 3 ERROR (the controller or its factory raised, or returned "
                                    "the wrong shape or non-finite values: exception and smallest example "
                                    "printed); 2 usage error (e.g. a --controller spec that cannot be loaded).")
    ve.add_argument("--controller", metavar="MODULE:FACTORY", default=None,
                    help="verify your controller: a factory returning an object with inputs(obs) "
                         "(see coverage_ctrl.control.controllers); mutants and baselines are skipped")
    _add_plugin(ve)
    ve.add_argument("--profile", choices=["dev", "ci", "deep"], default="ci",
                    help="Hypothesis profile (default: %(default)s)")
    ve.add_argument("--out", type=_out_path, default=Path("reports/verify"),
                    help="output folder (default: %(default)s)")
    ve.add_argument("--no-mutants", dest="mutants", action="store_false", help="skip the mutant check")
    ve.add_argument("--no-scenarios", dest="scenarios", action="store_false", help="skip the scenario suite")
    ve.add_argument("--no-baselines", dest="baselines", action="store_false", help="skip the baselines")
    ve.add_argument("--quick", action="store_true", help="scenario suite on a quarter of each horizon")
    ve.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    ve.add_argument("--max-examples", type=int, default=None, metavar="N",
                    help="examples per property, overriding the profile's (for quick checks)")
    ve.add_argument("--random-scenarios", type=int, default=40, metavar="N",
                    help="seeded random scenarios in the suite besides paper, lab, sim6 (default: %(default)s)")
    ve.add_argument("--fail-fast", action="store_true",
                    help="stop at the first failing property or scenario (quicker verdict, shorter report)")
    ve.add_argument("--shrink-seconds", type=_positive, default=30.0, metavar="S",
                    help="time spent shrinking each crash or violation to a smaller example (default: %(default)s)")
    ve.set_defaults(func=_cmd_verify)


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand."""
    sw = sub.add_parser("sweep", help="run a parameter sweep from a TOML spec (resumes after a crash)",
                        description="Run every combination of a TOML grid (see coverage_ctrl.apps.sweep). Each "
                                    "finished run is stored at once in OUT/runs/; running the same command again "
                                    "resumes without redoing finished runs. OUT/table.csv holds every run in grid "
                                    "order.")
    sw.add_argument("spec", type=Path, help="the TOML spec (e.g. benchmarks/sweeps/smoke.toml)")
    sw.add_argument("--out", type=_out_path, required=True, help="output folder")
    _add_run_options(sw)
    sw.add_argument("--force", action="store_true", help="take over an OUT that holds another sweep's runs "
                    "(refused by default): this sweep's spec.toml and table.csv replace the other's")
    sw.set_defaults(func=_cmd_sweep)


def _seeds(text: str) -> int:
    """``--seeds``: a whole number >= 2 (a confidence interval needs two)."""
    return _whole(text, 2, " (a confidence interval needs two)")


def _cmd_compare(args: argparse.Namespace) -> int:
    from .compare import compare
    from .sweep import RunError

    try:
        rows = compare(args.out, quick=args.quick, controllers=args.controllers, families=args.families,
                       seeds=args.seeds, duration=args.duration, scheduler=args.scheduler, workers=args.workers,
                       plugins=args.plugin,
                       progress=args.progress)
    except RunError as exc:
        print(f"coverage-ctrl compare: ERROR: {exc}; the finished runs are stored under {args.out}/sweeps/ "
              "(the same command resumes)", file=sys.stderr)
        return EXIT_ERROR
    except ValueError as exc:
        print(f"coverage-ctrl compare: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print(f"{len(rows)} runs in {args.out}/leaderboard.csv; the table is {args.out}/leaderboard.md")
    return 0


def _add_compare(sub: argparse._SubParsersAction) -> None:
    """The ``compare`` subcommand."""
    co = sub.add_parser("compare", help="the leaderboard: every registered controller on the standard suite",
                        description="Run every registered controller (or --controllers) on the standard suite "
                                    "(coverage_ctrl.apps.compare.FAMILIES) over many seeds, with the sweep "
                                    "machinery (resumes after a kill), and write OUT/leaderboard.csv, "
                                    "OUT/leaderboard.md (means with 95% intervals, every claim's verdict) and a "
                                    "figure per family.")
    co.add_argument("--out", type=_out_path, required=True, help="output folder")
    co.add_argument("--quick", action="store_true", help="5 seeds, N = 6, short horizons (minutes, not hours)")
    co.add_argument("--controllers", nargs="+", default=None, metavar="NAME", help="registered controllers "
                    "(default: all)")
    co.add_argument("--families", nargs="+", default=None, metavar="FAMILY", help="scenario families (default: all)")
    co.add_argument("--seeds", type=_seeds, default=None, help="seeds per family, >= 2 (default 20, 5 with --quick)")
    co.add_argument("--duration", type=_positive, default=None, help="horizon of every run, s (default: each "
                    "family's)")
    _add_run_options(co)
    co.set_defaults(func=_cmd_compare)


def _add_report(sub: argparse._SubParsersAction) -> None:
    """The ``report`` subcommand."""
    re_ = sub.add_parser("report", help="one self-contained HTML report of the paper, verify and bench folders",
                         description="Read whatever exists in the paper reproduction, verify and bench folders "
                                     "(figures, CSV tables, claims.md) and write one HTML file with everything "
                                     "embedded; expected files that are missing are named in it.")
    re_.add_argument("--verify", type=Path, default=Path("reports/verify"), help="verify folder (default: %(default)s)")
    re_.add_argument("--bench", type=Path, default=Path("reports/bench"), help="bench folder (default: %(default)s)")
    re_.add_argument("--paper", type=Path, default=Path("reports/paper"),
                     help="paper reproduction folder (default: %(default)s)")
    re_.add_argument("--out", type=_out_path, default=Path("reports/report.html"),
                     help="HTML file (default: %(default)s)")
    re_.set_defaults(func=_cmd_report)


def build_parser() -> argparse.ArgumentParser:
    """The command line: ``reproduce``, ``audit``, ``verify``, ``sweep``, ``compare``, ``report``."""
    ap = argparse.ArgumentParser(
        prog="coverage-ctrl",
        description="Verify and benchmark constrained coverage controllers for unicycle swarms.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (_add_reproduce, _add_audit, _add_verify, _add_sweep, _add_compare, _add_report):
        add(sub)
    return ap


def _check_args(args: argparse.Namespace) -> None:
    """The checks argparse cannot make; raise :class:`UsageError` before any work starts."""
    if args.command == "audit" and not args.log.is_file():
        raise UsageError(f"LOG {str(args.log)!r} is not a file")
    if args.command == "sweep" and not args.spec.is_file():
        raise UsageError(f"SPEC {str(args.spec)!r} is not a file")
    if args.command in ("reproduce", "audit", "verify", "sweep", "compare"):
        _check_out_dir(Path(args.out))
    if getattr(args, "plugin", None):
        from ..simulation.registry import import_plugins

        try:
            import_plugins(args.plugin, where="--plugin")
        except ValueError as exc:
            raise UsageError(str(exc)) from exc
    if args.command == "audit" and args.min_checked is None:
        from ..analysis.audit import MIN_CHECKED

        args.min_checked = MIN_CHECKED
    if args.command == "verify" and args.controller is not None:
        from ..verification.runner import load_controller

        try:  # loaded once, here: verify takes the recipe (a factory that raises is found there, verdict ERROR)
            args.controller = load_controller(args.controller)
        except ValueError as exc:
            raise UsageError(str(exc)) from exc


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``coverage-ctrl``; returns the exit status.

    A usage mistake (a bad argument, an unreadable input, an output path that cannot be
    written) is one line on stderr and exit status 2, never a traceback.

    Examples
    --------
    A log that does not exist is a usage mistake, found before any work starts:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     status = main(["audit", f"{d}/no-such.log", "--region", "0,0,10,10", "--w-max", "1",
    ...                    "--out", f"{d}/out"])
    >>> status == EXIT_USAGE == 2
    True
    """
    args = build_parser().parse_args(argv)
    try:
        _check_args(args)
        return int(args.func(args))
    except UsageError as exc:
        print(f"coverage-ctrl {args.command}: {exc}", file=sys.stderr)
    except MemoryError:
        print(f"coverage-ctrl {args.command}: out of memory; use a shorter run, a larger --dt or --record-every",
              file=sys.stderr)
    except OSError as exc:  # a file that cannot be read or written: the user's to fix
        print(f"coverage-ctrl {args.command}: {exc.strerror or exc}"
              + (f": {exc.filename!r}" if getattr(exc, "filename", None) else ""), file=sys.stderr)
    except KeyboardInterrupt:
        kept = (f"; the finished runs are stored in {args.out}/runs/ (the same command resumes)"
                if args.command == "sweep" else f"; the finished runs are stored under {args.out}/sweeps/ (the same "
                "command resumes)" if args.command == "compare" else "")
        print(f"coverage-ctrl {args.command}: interrupted{kept}", file=sys.stderr)
        return 130
    return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
