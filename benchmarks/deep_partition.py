"""A deep run of the partition property, mostly on near-degenerate geometry (issue 8).

``python benchmarks/deep_partition.py --examples 100000 --workers 2`` draws examples four to one
from :func:`~coverage_ctrl.verification.partition.degenerate_geometry_cases` (lined-up,
co-circular, lattice, clustered, edge-hugging agents; regions of aspect up to 1e4 offset up to
1e8 times their size) and the ordinary :func:`geometry_cases` (one example in twenty with a
Gaussian-mixture density, the rest uniform), runs
:func:`~coverage_ctrl.verification.partition.check_partition` on each (shapely, arbitrated by
the exact rational clip) and writes ``reports/deep/partition.csv`` (one row per worker: examples,
violations, exceptions, worst value, seconds) and ``reports/deep/partition_failures.txt`` (every
violation and exception with its inputs; ``failures-SEED.pkl`` holds the failing cases
themselves). Each worker has its own seed, so a rerun with the same arguments draws the same
examples. Exit status 1 if anything failed.

It also writes ``reports/deep/summary.md`` (tracked) and the ``deep-run`` block of ``docs/geometry.md`` from
``partition.csv``; ``--summary-only`` rewrites both from an existing ``partition.csv``.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from coverage_ctrl._common.atomic import atomic_path, write_csv, write_text
from coverage_ctrl.verification.core import describe
from coverage_ctrl.verification.partition import (
    PARTITION_RTOL,
    check_partition,
    degenerate_geometry_cases,
    geometry_cases,
)
from coverage_ctrl.verification.subjects import REFERENCE

from doc_blocks import write_block

# Mostly uniform densities: the run is about geometry, and a mixture example costs about ten
# uniform ones (two refined tessellations and a quadrature reference); one in twenty is a mixture.
CASES = st.one_of(degenerate_geometry_cases(mixture=False), degenerate_geometry_cases(mixture=False),
                  degenerate_geometry_cases(mixture=False), degenerate_geometry_cases(),
                  geometry_cases(mixture=False))


def _inputs(case) -> str:
    """The example to full precision, so that a failure can be replayed exactly."""
    full = {"precision": 17, "separator": ", ", "max_line_width": 10_000, "threshold": 100_000}
    return (f"{describe(case)}\nfull precision: vertices = {np.array2string(case.region.vertices, **full)}; "
            f"points = {np.array2string(case.points, **full)}; A = {np.array2string(case.region.A, **full)}; "
            f"b = {np.array2string(case.region.b, **full)} (replay with Region(A, b): vertices are derived)")


ROOT = Path(__file__).resolve().parent.parent


def summary_markdown(table: pd.DataFrame) -> str:
    """The docs' sentence on the deep run (``docs/geometry.md``), from ``partition.csv``."""
    total = table[["examples", "violations", "exceptions"]].sum()
    return (f"Last deep run (`reports/deep/partition.csv`): {int(total.examples):,} examples on "
            f"{len(table)} workers, {int(total.violations)} violations, {int(total.exceptions)} exceptions, "
            f"largest error {float(np.max(table.worst_value)):.3g} (cell masses relative to the total, "
            f"centroids relative to the diameter; tolerance {PARTITION_RTOL:g} for a uniform density), "
            f"{float(table.seconds.max()) / 60:.0f} min on the slowest worker.")


def write_summary(out: Path) -> str:
    """``summary.md`` in ``out`` and the docs' ``deep-run`` block, from ``out/partition.csv``."""
    text = summary_markdown(pd.read_csv(out / "partition.csv"))
    write_text(out / "summary.md", text + "\n")
    write_block("deep-run", text)
    return text


class _OutOfTime(Exception):
    pass


def run_worker(args: tuple[int, int, float, str]) -> dict:
    examples, worker_seed, minutes, out = args
    stats = {"worker": worker_seed, "examples": 0, "violations": 0, "exceptions": 0, "worst_value": 0.0}
    failures: list[str] = []
    cases: list = []  # the failing cases themselves, pickled: the printed inputs may not replay exactly
    start = time.perf_counter()
    partial = Path(out) / f"partial-{worker_seed}.json"

    @seed(worker_seed)
    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(CASES)
    def body(case):
        elapsed = time.perf_counter() - start
        if elapsed > 60 * minutes:
            raise _OutOfTime
        stats["examples"] += 1
        if stats["examples"] % 200 == 0:
            write_text(partial, json.dumps({**stats, "seconds": round(elapsed, 1), "failures": failures}))
            if cases:
                with atomic_path(partial.parent / f"failures-{worker_seed}.pkl") as tmp:
                    tmp.write_bytes(pickle.dumps(cases))
        try:
            out = check_partition(REFERENCE["core-math"], case)
        except Exception as exc:  # an exception on a valid input is a failure too: keep it
            stats["exceptions"] += 1
            failures.append(f"EXCEPTION {type(exc).__name__}: {exc}\n{traceback.format_exc()}\n{_inputs(case)}")
            cases.append(case)
            return
        stats["worst_value"] = max(stats["worst_value"], out.value)
        if not out.ok:
            stats["violations"] += 1
            failures.append(f"VIOLATION {out.detail}\n{_inputs(case)}")
            cases.append(case)

    try:
        body()
    except _OutOfTime:
        pass
    stats["seconds"] = round(time.perf_counter() - start, 1)
    stats["failures"] = failures
    return stats


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=100_000, help="examples in all (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default: %(default)s)")
    ap.add_argument("--minutes", type=float, default=float("inf"), help="stop each worker after this long")
    ap.add_argument("--out", type=Path, default=Path("reports/deep"), help="output folder (default: %(default)s)")
    ap.add_argument("--summary-only", action="store_true",
                    help="rewrite summary.md and the docs block from an existing partition.csv")
    args = ap.parse_args(argv)
    if args.summary_only:
        if not (args.out / "partition.csv").exists():
            ap.error(f"--summary-only: {args.out / 'partition.csv'} does not exist (run without it first)")
        print(write_summary(args.out))
        return 0
    if args.examples < 1 or args.workers < 1:
        ap.error(f"--examples and --workers must be >= 1; got {args.examples} and {args.workers}")
    share = [args.examples // args.workers + (i < args.examples % args.workers) for i in range(args.workers)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_worker, [(k, 8_000 + i, args.minutes, str(args.out)) for i, k in enumerate(share)]))
    failures = [f for r in rows for f in r.pop("failures")]
    table = pd.DataFrame(rows)
    write_csv(args.out / "partition.csv", table)
    write_text(args.out / "partition_failures.txt", "\n\n".join(failures) + ("\n" if failures else ""))
    print(table.to_string(index=False))
    total = table[["examples", "violations", "exceptions"]].sum()
    print(f"{int(total.examples)} examples, {int(total.violations)} violations, {int(total.exceptions)} exceptions; "
          f"worst value {float(np.max(table.worst_value)):.3g}; wrote {args.out}/partition.csv")
    write_summary(args.out)
    return 1 if total.violations or total.exceptions else 0


if __name__ == "__main__":
    sys.exit(main())
