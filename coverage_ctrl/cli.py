"""The ``coverage-ctrl`` command line.

Commands:

* ``coverage-ctrl reproduce paper [--out DIR]``: the paper's Figures 1-4 from a real run;
* ``coverage-ctrl audit LOG --region X0,Y0,X1,Y1 --omega-unit deg/s --w-max 1.6 --out DIR``;
* ``coverage-ctrl verify [--controller package.module:factory] [--profile ci] [--out DIR]``;
* ``coverage-ctrl sweep SPEC --out DIR [--scheduler ADDRESS|local] [--workers N]``.

Every command has ``--help``; long runs draw a progress bar on stderr
(``--no-progress`` turns it off).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["main"]


def _region_arg(text: str):
    """``X0,Y0,X1,Y1`` (a rectangle) or a file of ``x,y`` vertex lines (CSV, '#' comments)."""
    from .region import Region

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
    from .controllers import BLFController
    from .reporting import write_paper_figures
    from .scenarios import paper
    from .simulation import simulate

    scenario = paper()
    res = simulate(scenario, BLFController(), dt=args.dt, duration=args.duration,
                   record_every=args.record_every, progress=args.progress)
    files = write_paper_figures(res, args.out)
    err = np.linalg.norm(res.z[-1] - res.centroid[-1], axis=1)
    print(f"{res.status}")
    print(f"V: {res.V[0]:.6g} -> {res.V[-1]:.6g}; max |u| = {np.nanmax(np.abs(res.u)):.6g} rad/s "
          f"(w_max = {scenario.w_max.max():g}); min slack = {np.nanmin(res.min_slack):.6g}; "
          f"final |z - C| = {', '.join(f'{e:.3g}' for e in err)}")
    for f in files:
        print(f"wrote {f}")
    return 0 if res.ok else 1


def _cmd_audit(args: argparse.Namespace) -> int:
    from ._atomic import write_csv, write_figure
    from .audit import audit_log, read_robot_log
    from .reporting import audit_blf_figure, audit_centroid_error_figure

    log = read_robot_log(args.log)
    if not log.complete:
        print(f"no complete frame in {args.log}: {log.n_frames} frames, problems {log.problems}",
              file=sys.stderr)
        return 2
    report = audit_log(log, args.region, omega_unit=args.omega_unit, w_max=args.w_max,
                       progress=args.progress)
    out = Path(args.out)
    write_csv(out / "summary.csv", report.summary)
    write_csv(out / "frames.csv", report.frames)
    import matplotlib.pyplot as plt

    for stem, make in (("V", audit_blf_figure), ("centroid_error", audit_centroid_error_figure)):
        fig, _ = make(report)
        write_figure(out / f"{stem}.png", fig)
        plt.close(fig)
    p = log.problems
    print(f"{args.log}: {log.n_frames} frames, {len(log.complete)} complete and audited "
          f"({report.unusable_frames} of them not tessellable); "
          f"skipped: {p['incomplete_frames']} incomplete, "
          f"{p['duplicate_agent_frames']} with a repeated robot, {p['empty_frames']} empty; "
          f"{p['malformed_lines']} malformed lines")
    for ex in log.examples:
        print(f"  e.g. {ex}")
    print(f"W read as {args.omega_unit}; w_max = {args.w_max:g} rad/s")
    with np.printoptions(precision=4):
        print(report.summary.to_string(index=False))
    r = report.v_rises()
    print(f"V: {r['V_first']:.6g} -> {r['V_last']:.6g}; it rose in {int(r['rises'])} of "
          f"{int(r['transitions'])} frame transitions (largest rise {r['max_rise']:.4g}, total "
          f"{r['total_rise']:.4g}): eq. (14) claims it never rises")
    verdict = "PASS" if report.ok else "FAIL"
    print(f"{verdict}: input bound {'kept' if report.summary.input_ok.all() else 'VIOLATED'}, "
          f"state constraint {'kept' if report.summary.state_ok.all() else 'VIOLATED'}")
    print(f"wrote {out}/summary.csv, frames.csv, V.png, centroid_error.png")
    return 0 if report.ok else 1


def _cmd_verify(args: argparse.Namespace) -> int:
    try:
        from .verification import verify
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
                        quick=args.quick, max_examples=args.max_examples, n_random=args.random_scenarios,
                        fail_fast=args.fail_fast, shrink_seconds=args.shrink_seconds)
    except ValueError as exc:  # a usage error: the --controller spec cannot be loaded
        print(f"coverage-ctrl verify: {exc}", file=sys.stderr)
        return 2
    print(f"verify ({args.profile} profile, {report.seconds:.0f} s)")
    for r in report.properties:
        mark = {"PASS": "ok  ", "FAIL": "FAIL", "ERROR": "ERR "}[r.verdict]
        if r.subject not in report.gating and r.verdict != "PASS":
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
        print(f"  scenario suite: {len(report.scenarios)} runs, {len(bad)} with violations by gating controllers")
    elif not args.scenarios:
        print("  scenario suite skipped (--no-scenarios): liveness was not checked")
    for _, row in bad.iterrows():
        print(f"VIOLATION: {row.controller} on {row.scenario}: {row.violations}")
    for m in report.uncaught:
        print(f"UNCAUGHT MUTANT: {m.mutant}: {m.detail}")
    print(f"{report.verdict}; wrote {args.out}/")
    return report.exit_code


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import run_sweep

    if not args.spec.is_file():
        print(f"coverage-ctrl sweep: SPEC {str(args.spec)!r} is not a file", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print(f"coverage-ctrl sweep: --workers must be >= 1; got {args.workers}", file=sys.stderr)
        return 2
    try:
        table = run_sweep(args.spec, args.out, scheduler=args.scheduler, workers=args.workers,
                          progress=args.progress)
    except ValueError as exc:
        print(f"coverage-ctrl sweep: {exc}", file=sys.stderr)
        return 2
    failed = table[table.status != "completed"] if len(table) else table
    print(f"{len(table)} runs in {args.out}/table.csv ({len(failed)} did not complete: "
          f"{', '.join(sorted(set(failed.status))) or 'none'})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="coverage-ctrl",
        description="Verify and benchmark constrained coverage controllers for unicycle swarms.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    rp = sub.add_parser("reproduce", help="regenerate the paper's Figures 1-4 from a real run",
                        description="Simulate the paper scenario with the BLF controller and write "
                                    "fig1_blf, fig2_cvt, fig3_trajectories, fig4_inputs (PNG + CSV).")
    rp.add_argument("target", choices=["paper"], help="what to reproduce")
    rp.add_argument("--out", type=Path, default=Path("reports/paper"),
                    help="output folder (default: %(default)s)")
    rp.add_argument("--dt", type=_positive, default=None,
                    help="sampling period in s (default: the scenario's, 0.05)")
    rp.add_argument("--duration", type=_positive, default=None, help="horizon in s (default: 400)")
    rp.add_argument("--record-every", type=int, default=1, help="record every K steps (default: 1)")
    rp.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    rp.set_defaults(func=_cmd_reproduce)

    au = sub.add_parser("audit", help="audit a robot-experiment log",
                        description="Recompute each frame's centroids and V_k from the logged virtual "
                                    "centres; check the input bound and the state constraint.")
    au.add_argument("log", type=Path, help="log file in the authors' format")
    au.add_argument("--region", type=_region_arg, required=True,
                    help="X0,Y0,X1,Y1 for a rectangle, or a file of 'x,y' vertex lines")
    au.add_argument("--omega-unit", choices=["rad/s", "deg/s"], default="rad/s",
                    help="unit of the log's W column (default: %(default)s)")
    au.add_argument("--w-max", type=_positive, required=True, help="turn-rate bound in rad/s")
    au.add_argument("--out", type=Path, default=Path("reports/audit"),
                    help="output folder (default: %(default)s)")
    au.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    au.set_defaults(func=_cmd_audit)

    ve = sub.add_parser("verify", help="run the property suite, mutants and scenario suite (the CI gate)",
                        description="Check the reference controller (or yours, with --controller) against "
                                    "every property, prove the suite catches the mutants, run the scenario "
                                    "suite, and write summary.csv, mutants.csv, scenarios.csv and claims.md "
                                    "(always, with whatever completed). Exit status: 0 PASS; 1 FAIL (a claim "
                                    "violated by a gating controller: minimal counterexample printed; or an "
                                    "uncaught mutant); 3 ERROR (the controller or its factory raised, or returned "
                                    "the wrong shape or non-finite values: exception and smallest example "
                                    "printed); 2 usage error (e.g. a --controller spec that cannot be loaded).")
    ve.add_argument("--controller", metavar="MODULE:FACTORY", default=None,
                    help="verify your controller: a factory returning an object with inputs(obs) "
                         "(see coverage_ctrl.controllers); mutants and baselines are skipped")
    ve.add_argument("--profile", choices=["dev", "ci", "deep"], default="ci",
                    help="Hypothesis profile (default: %(default)s)")
    ve.add_argument("--out", type=Path, default=Path("reports/verify"), help="output folder (default: %(default)s)")
    ve.add_argument("--no-mutants", dest="mutants", action="store_false", help="skip the mutant check")
    ve.add_argument("--no-scenarios", dest="scenarios", action="store_false", help="skip the scenario suite")
    ve.add_argument("--no-baselines", dest="baselines", action="store_false", help="skip the baselines")
    ve.add_argument("--quick", action="store_true", help="scenario suite on a quarter of each horizon")
    ve.add_argument("--max-examples", type=int, default=None, metavar="N",
                    help="examples per property, overriding the profile's (for quick checks)")
    ve.add_argument("--random-scenarios", type=int, default=20, metavar="N",
                    help="seeded random scenarios in the suite besides paper, lab, sim6 (default: %(default)s)")
    ve.add_argument("--fail-fast", action="store_true",
                    help="stop at the first failing property or scenario (quicker verdict, shorter report)")
    ve.add_argument("--shrink-seconds", type=_positive, default=30.0, metavar="S",
                    help="time spent shrinking each crash or violation to a smaller example (default: %(default)s)")
    ve.set_defaults(func=_cmd_verify)

    sw = sub.add_parser("sweep", help="run a parameter sweep from a TOML spec (resumes after a crash)",
                        description="Run every combination of a TOML grid (see coverage_ctrl.sweep). Each finished "
                                    "run is stored at once in OUT/runs/; running the same command again resumes "
                                    "without redoing finished runs. OUT/table.csv holds every run in grid order.")
    sw.add_argument("spec", type=Path, help="the TOML spec (e.g. benchmarks/sweeps/smoke.toml)")
    sw.add_argument("--out", type=Path, required=True, help="output folder")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run on Dask: a scheduler address (tcp://host:8786) or 'local' for a LocalCluster "
                         "(needs coverage-ctrl[dask]); default: local processes")
    sw.add_argument("--workers", type=int, default=None, help="processes / LocalCluster workers (default: cores)")
    sw.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``coverage-ctrl``; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.command == "audit" and not args.log.is_file():
        print(f"coverage-ctrl audit: LOG {str(args.log)!r} is not a file", file=sys.stderr)
        return 2
    if getattr(args, "record_every", 1) < 1:
        print(f"coverage-ctrl: --record-every must be >= 1; got {args.record_every}", file=sys.stderr)
        return 2
    return int(args.func(args))


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
