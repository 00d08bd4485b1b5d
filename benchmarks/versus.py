"""``tessellate`` against an earlier commit, each as a ratio to ``scipy.spatial.Delaunay``.

``python benchmarks/versus.py --ref b1bb958 --n 1000 10000`` extracts ``coverage_ctrl/`` at
``--ref`` (``git archive``) and measures, for each N (uniformly random agents in an 800 x 600
rectangle, seed 1), the cost of one ``tessellate`` call at ``--ref`` and at the working tree (its reference
partition, ``engine="reference"``, where there is a choice),
and of one ``Delaunay`` call, in the same run:

* ``--mode callgrind`` (default): instructions counted by ``valgrind --tool=callgrind``
  (a run with the calls minus a run without them, per call). Deterministic, and unaffected by
  other load on the machine, which wall-clock timing on a shared 2-core machine is not.
* ``--mode time``: the minimum over ``--repeats`` wall-clock timings, each in a fresh
  interpreter, the two versions alternating.

Writes ``reports/bench/versus.csv`` (tracked: N, mode, delaunay, ref, new, ref/delaunay,
new/delaunay, new/ref) and the ``versus`` block of ``docs/benchmarks.md`` from it (``--summary-only`` rewrites the
block from an existing CSV). Issue 8's target: ``new/ref <= 1.10`` at N = 1 000 and 10 000
against the commit before it (b1bb958).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

import pandas as pd

from coverage_ctrl._common.atomic import write_csv

from doc_blocks import write_block

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

PROBE = """
import sys, time
sys.path.insert(0, sys.argv[1])
import coverage_ctrl as cc
from scipy.spatial import Delaunay
n, reps, what = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
R = cc.Region.rectangle(0, 0, 800, 600)
z = cc.random_points(R, n, seed=1)
import inspect
# the reference partition, where there are two engines (issue 27): what issue 8's robust edges are part of
kw = {"engine": "reference"} if "engine" in inspect.signature(cc.tessellate).parameters else {}
cc.tessellate(z, R, **kw); Delaunay(z)
call = (lambda: cc.tessellate(z, R, **kw)) if what == "t" else (lambda: Delaunay(z))
best = float("inf")
for _ in range(reps):
    t0 = time.perf_counter(); call(); best = min(best, time.perf_counter() - t0)
print(best if reps else 0.0)
"""


def _extract(ref: str, dest: Path) -> Path:
    """``coverage_ctrl/`` at commit ``ref`` under ``dest`` (what to put on ``sys.path``)."""
    try:
        blob = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "coverage_ctrl"], check=True,
                              capture_output=True).stdout
    except subprocess.CalledProcessError as exc:
        raise SystemExit(f"--ref: git cannot archive {ref!r}: {exc.stderr.decode().strip()}") from None
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(dest, filter="data")
    return dest


#: Each count is a run with the calls minus one without them, so both must do the same work besides:
#: no bytecode written (the first run of a fresh tree compiled it and the second did not, which
#: took the compilation off the calls: found, the same commit at 3.4e7 and 4.1e7 instructions per
#: call in two runs), one BLAS thread (callgrind serialises threads, and idle OpenBLAS workers
#: spin), a fixed hash seed.
_QUIET = {"PYTHONDONTWRITEBYTECODE": "1", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
          "MKL_NUM_THREADS": "1", "PYTHONHASHSEED": "0"}


def _instructions(path: Path, probe: Path, n: int, reps: int, what: str) -> int:
    out = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
                          str(probe), str(path), str(n), str(reps), what], capture_output=True, text=True,
                         env={**os.environ, **_QUIET})
    found = re.search(r"Collected\s*:\s*(\d+)", out.stderr)
    if out.returncode or not found:
        raise SystemExit(f"valgrind failed (exit {out.returncode}): {out.stderr[-500:]}")
    return int(found.group(1))


def _seconds(path: Path, probe: Path, n: int, reps: int, what: str) -> float:
    out = subprocess.run([sys.executable, str(probe), str(path), str(n), str(reps), what],
                         check=True, capture_output=True, text=True)
    return float(out.stdout.strip())


def measure(ref_path: Path, probe: Path, n: int, mode: str, repeats: int) -> dict:
    """One row: the cost per call of Delaunay, ``tessellate`` at the reference and now."""
    if mode == "callgrind":
        reps = 5 if n <= 2000 else 2
        per = {}
        for label, path, what in (("delaunay", ROOT, "d"), ("ref", ref_path, "t"), ("new", ROOT, "t")):
            base = _instructions(path, probe, n, 0, what)
            per[label] = (_instructions(path, probe, n, reps, what) - base) / reps
    else:
        per = {"delaunay": _seconds(ROOT, probe, n, repeats, "d"), "ref": float("inf"), "new": float("inf")}
        for _ in range(3):  # alternate the versions so that drifting load hits both
            per["ref"] = min(per["ref"], _seconds(ref_path, probe, n, repeats, "t"))
            per["new"] = min(per["new"], _seconds(ROOT, probe, n, repeats, "t"))
    return {"n": n, "mode": mode, **per, "ref_over_delaunay": per["ref"] / per["delaunay"],
            "new_over_delaunay": per["new"] / per["delaunay"], "new_over_ref": per["new"] / per["ref"]}


def summary_markdown(frame: pd.DataFrame) -> str:
    """The docs' sentence on the comparison (``docs/benchmarks.md``), from ``versus.csv``."""
    unit = {"callgrind": "instructions counted by callgrind", "time": "minimum wall-clock time"}
    parts = [f"N = {int(r.n):,}: {r.ref_over_delaunay:.3f}x Delaunay at {r.ref_commit}, {r.new_over_delaunay:.3f}x now "
             f"(now / then {r.new_over_ref:.3f})" for r in frame.itertuples()]
    modes = " and ".join(sorted({unit[m] for m in frame["mode"]}))
    return (f"`tessellate`'s reference partition (`engine=\"reference\"`; the one engine before issue 27) against the "
            f"commit before issue 8's robust edges (`python benchmarks/versus.py`, "
            f"`reports/bench/versus.csv`; {modes}, same run): " + "; ".join(parts) + ".")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="b1bb958", help="commit to compare with (default: %(default)s)")
    ap.add_argument("--n", type=int, nargs="+", default=[1000, 10000], help="agents (default: 1000 10000)")
    ap.add_argument("--mode", choices=("callgrind", "time"), default="callgrind")
    ap.add_argument("--repeats", type=int, default=20, help="timings per interpreter in --mode time")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench" / "versus.csv")
    ap.add_argument("--summary-only", action="store_true", help="rewrite the docs block from --out")
    args = ap.parse_args(argv)
    if args.summary_only:
        if not args.out.exists():
            ap.error(f"--summary-only: {args.out} does not exist (run without it first)")
        text = summary_markdown(pd.read_csv(args.out))
        write_block("versus", text)
        print(text)
        return 0
    bad = [n for n in args.n if n < 2]
    if bad:
        ap.error(f"--n must be at least 2; got {bad[0]}")
    if args.repeats < 1:
        ap.error(f"--repeats must be at least 1; got {args.repeats}")
    if args.mode == "callgrind" and shutil.which("valgrind") is None:
        ap.error("--mode callgrind needs valgrind on PATH (apt-get install -y valgrind), or use --mode time")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        ref_path = _extract(args.ref, Path(tmp))
        probe = Path(tmp) / "probe.py"
        probe.write_text(PROBE)
        for n in args.n:
            row = measure(ref_path, probe, n, args.mode, args.repeats)
            rows.append(row)
            print(f"N={n}: Delaunay {row['delaunay']:.4g}, {args.ref} {row['ref']:.4g} "
                  f"({row['ref_over_delaunay']:.3f} x), now {row['new']:.4g} ({row['new_over_delaunay']:.3f} x), "
                  f"now / {args.ref} = {row['new_over_ref']:.3f}", flush=True)
    frame = pd.DataFrame(rows).assign(ref_commit=args.ref)
    write_csv(args.out, frame)
    if args.out == ROOT / "reports" / "bench" / "versus.csv":
        write_block("versus", summary_markdown(frame))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
