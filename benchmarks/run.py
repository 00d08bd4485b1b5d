"""Run the speed suites and write reports/bench/ (``python benchmarks/run.py [--quick]``).

Outputs (each written atomically):

* ``reports/bench/speed.json``: pytest-benchmark's raw JSON;
* ``reports/bench/speed.csv`` (tracked): one row per case, region, density and N with
  min/median/mean seconds, ``ratio_to_delaunay`` and ``ratio_to_shapely`` (min over min,
  same run);
* ``reports/bench/speed.png``: log-log time against N, with the Delaunay reference;
* ``reports/bench/speed_table.md`` (tracked): the speed table of ``docs/benchmarks.md`` and the
  numbers quoted with it, also written into that page between the ``speed-table`` markers
  (``--table-only`` rewrites both from an existing ``speed.csv``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from coverage_ctrl._common.atomic import write_csv, write_figure, write_text

from doc_blocks import write_block

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "reports" / "bench"
PIPELINE = "tessellate+jacobian+blf_gradient"
#: The same pipeline from the clip kernel (uniform densities; what the batch engine runs).
CLIP = "clip_cells"
REFERENCES = ("delaunay", "shapely")
CASES = ("delaunay", "shapely", "tessellate", "tessellate_reference", "consistency_check", "centroid_jacobian",
         "blf_gradient", "tessellate+jacobian+blf_gradient", "clip_cells", "controller_step", "simulation_step",
         "closed_loop_batch", "closed_loop_reference")
#: Cases that are not a function of N in one region (left out of the figure, quoted in the text).
SINGLE = ("ensemble_batch", "ensemble_batch_long", "ensemble_reference", "first_call_cold", "first_call_warm")
#: What the first-call cases time, in a fresh interpreter: import, then one short run (compiles the kernels).
FIRST_CALL = ("import time; t = time.perf_counter(); import coverage_ctrl as cc; "
              "cc.simulate(cc.scenarios.paper(), cc.BLFController(), dt=0.05, duration=0.5); "
              "print(time.perf_counter() - t)")
#: One colour per case in every panel, all distinct (matplotlib's default cycle has ten and repeats).
COLOR = dict(zip(CASES, plt.cm.tab20.colors[::2] + plt.cm.tab20.colors[1::2], strict=False))


def run_suite(quick: bool, extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "raw.json"
        cmd = [sys.executable, "-m", "pytest", str(HERE / "test_speed.py"), "-q", "-p", "no:cacheprovider",
               f"--benchmark-json={raw}", "--benchmark-min-rounds=5", "--benchmark-max-time=0.5",
               "-o", "addopts=", *(["--quick"] if quick else []), *extra]
        subprocess.run(cmd, check=True, cwd=HERE.parent)
        return json.loads(raw.read_text())


def speed_table(raw: dict) -> pd.DataFrame:
    rows = []
    for b in raw["benchmarks"]:
        info, st = b["extra_info"], b["stats"]
        per = info.get("per", 1)  # closed-loop cases time many steps (or agent-steps) per call
        rows.append({**{k: info[k] for k in ("case", "region", "density", "n")},
                     "min_s": st["min"] / per, "median_s": st["median"] / per, "mean_s": st["mean"] / per,
                     "rounds": st["rounds"], "per": per})
    df = pd.DataFrame(rows)
    for reference in REFERENCES:
        ref = df[df.case == reference].set_index(["region", "n"])["min_s"]
        df[f"ratio_to_{reference}"] = [r.min_s / ref.get((r.region, r.n), float("nan")) for r in df.itertuples()]
    tess = df[(df.case == "tessellate") & (df.density == "uniform")].set_index(["region", "n"])["min_s"]
    ref = df[df.case == "tessellate_reference"].set_index(["region", "n"])["min_s"]
    # the consistency check is the reference partition's: its share of that
    df["ratio_to_tessellate"] = [r.min_s / (ref if r.case == "consistency_check" else tess).get((r.region, r.n),
                                                                                               float("nan"))
                                 for r in df.itertuples()]
    return df.sort_values(["region", "density", "case", "n"]).reset_index(drop=True)


def _n(n: int) -> str:
    return f"{int(n):,}".replace(",", " ")


def speed_markdown(df: pd.DataFrame) -> str:
    """The docs' speed table and the numbers quoted with it, from ``speed.csv`` (:func:`speed_table`)."""
    uni = df[df.density == "uniform"]
    pipe = uni[uni.case == PIPELINE].set_index(["region", "n"])
    clip = uni[uni.case == CLIP].set_index(["region", "n"])
    regions = sorted(pipe.index.unique("region"), key=lambda r: r != "square")
    ns = sorted(n for n in pipe.index.unique("n") if n >= 100 or n in clip.index.unique("n"))
    suite = f"N = {_n(df.n.min())} to {_n(df.n.max())}" + (" (`--quick`)" if df.n.max() <= 1000 else "")
    lines = [f"Suite {suite}. Whole gradient pipeline (cells, centroid Jacobian, BLF gradient, uniform density), "
             "min time over rounds, as a ratio to `scipy.spatial.Delaunay` on the same points in the same run "
             "(target <= 2x): from the clip kernel (`clip_cells`, what the batch engine runs; validation and checks "
             "included) and from the numpy path on the public tessellation (`tessellate` + `centroid_jacobian` + "
             "`blf_gradient`, which also takes mixtures):", "",
             "| N | " + " | ".join(f"{r}: clip / Delaunay | numpy path / Delaunay | numpy path / shapely"
                                   for r in regions) + " |",
             "| --- |" + " --- | --- | --- |" * len(regions)]

    def ratio(table, key, ref):
        return f"{table.loc[key, f'ratio_to_{ref}']:.2g}x" if key in table.index else "-"

    for n in ns:
        cells = [c for r in regions for c in (ratio(clip, (r, n), "delaunay"), ratio(pipe, (r, n), "delaunay"),
                                               ratio(pipe, (r, n), "shapely"))]
        lines.append(f"| {_n(n)} | " + " | ".join(cells) + " |")
    tess = uni[uni.case == "tessellate"]
    tref = uni[uni.case == "tessellate_reference"]
    check = df[df.case == "consistency_check"]
    gmm = df[(df.case == "tessellate") & (df.density == "gmm")].set_index(["region", "n"]).min_s
    fixed = df[(df.case == "tessellate") & (df.density == "gmm-fixed")].set_index(["region", "n"]).min_s
    cost = (gmm / tess.set_index(["region", "n"]).min_s).dropna()
    fixed_cost = (fixed / tess.set_index(["region", "n"]).min_s).dropna()
    big = int(gmm.index.unique("n").max()) if len(gmm) else None
    lines += ["", "(`/ shapely`: against shapely's cells and centroids alone, which has no Jacobian or gradient.) "
              f"The smallest tessellation (N = {_n(tess.n.min())}) takes "
              f"{1e3 * tess[tess.n == tess.n.min()].min_s.min():.2g} ms on the public default (the clip kernel) and "
              f"{1e3 * tref[tref.n == tref.n.min()].min_s.min():.2g} ms on the reference partition, whose fixed "
              "cost is numpy call overhead. Its always-on consistency check costs at most "
              f"{check[check.n >= 100].ratio_to_tessellate.max():.2g} of the reference partition for N >= 100 "
              f"({check.ratio_to_tessellate.max():.2g} at any N). "
              + (f"A Gaussian mixture costs {cost[cost.index.get_level_values('n') >= 100].median():.2g}x a uniform "
                 "density (tessellate, median over N >= 100) at the default adaptive quadrature (rtol 1e-10): up to "
                 f"{gmm.xs(big, level='n').max():.2g} s per tessellation at N = {_n(big)}"
                 + (f"; the former fixed rule (degree 10 refined once, 144 nodes per fan triangle) costs "
                    f"{fixed_cost[fixed_cost.index.get_level_values('n') >= 100].median():.2g}x."
                    if len(fixed_cost) else ".")
                 if big else "")]
    return "\n".join(lines + _loop_markdown(df))


def _loop_markdown(df: pd.DataFrame) -> list[str]:
    """The closed-loop and ensemble numbers (issue 12's targets), from the same ``speed.csv``."""
    loop = df[df.case.str.startswith("closed_loop_")]
    if not len(loop):
        return []
    regions = sorted(loop.region.unique(), key=lambda r: r != "square")
    lines = ["", "A whole closed-loop step of `simulate` (cells, Jacobian, gradient, the paper's controller, exact "
             "step, recording; 200 steps per call, 20 at N = 1 000), time per step and its ratio to "
             "`scipy.spatial.Delaunay` on the same points where the suite times Delaunay (target <= 2x at N = 3):", "",
             "| N | " + " | ".join(f"{r}: batch engine | reference loop" for r in regions) + " |",
             "| --- |" + " --- | --- |" * len(regions)]
    by = loop.set_index(["region", "case", "n"])
    for n in sorted(loop.n.unique()):
        cells = []
        for r in regions:
            for e in ("batch", "reference"):
                row = by.loc[(r, f"closed_loop_{e}", n)]
                ratio = "" if pd.isna(row.ratio_to_delaunay) else f" ({row.ratio_to_delaunay:.2g}x)"
                cells.append(f"{1e3 * row.min_s:.2g} ms{ratio}")
        lines.append(f"| {_n(n)} | " + " | ".join(cells) + " |")
    ens = df[df.case.str.startswith("ensemble_")].set_index("case").min_s
    first = df[df.case.str.startswith("first_call_")].set_index("case").min_s
    if "ensemble_batch" in ens:
        long = (f" in runs of 20 steps and {1 / ens['ensemble_batch_long']:.3g} in runs of 200, where each run's "
                "set-up and result weigh less" if "ensemble_batch_long" in ens else "")
        lines += ["", f"An ensemble of 1 000 runs of the six-agent `sim6` scenario advances at "
                  f"{1 / ens['ensemble_batch']:.3g} agent-steps per second on one core{long} (target 1e6), "
                  + (f"against {1 / ens['ensemble_reference']:.3g} for the reference loop "
                     f"({ens['ensemble_reference'] / ens['ensemble_batch']:.0f}x)" if "ensemble_reference" in ens
                     else "")
                  + (f". The compiled kernels (numba) make a fresh interpreter's first run take "
                     f"{first['first_call_cold']:.2g} s with an empty cache and {first['first_call_warm']:.2g} s "
                     "once it is cached." if len(first) == 2 else ".")]
    return lines


def first_call_times() -> pd.DataFrame:
    """Seconds from a fresh interpreter to the end of a short run: cold (empty numba cache), then warm."""
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for case in ("first_call_cold", "first_call_warm"):
            out = subprocess.run([sys.executable, "-c", FIRST_CALL], check=True, capture_output=True, text=True,
                                 env=env)
            rows.append({"case": case, "region": "none", "density": "uniform", "n": 3,
                         "min_s": float(out.stdout.split()[-1]), "rounds": 1, "per": 1})
    return pd.DataFrame(rows)


def speed_figure(df: pd.DataFrame):
    df = df[~df.case.isin(SINGLE)]
    regions = sorted(df.region.unique())
    densities = sorted(df.density.unique(), key=lambda d: d != "uniform")
    fig, axes = plt.subplots(len(densities), len(regions), figsize=(6 * len(regions), 4.5 * len(densities)),
                             squeeze=False)
    for r, density in enumerate(densities):
        for ax, region in zip(axes[r], regions, strict=True):
            sub = df[(df.region == region) & ((df.density == density) | df.case.isin(REFERENCES))]
            for case, g in sub.groupby("case"):
                style = "--" if case in REFERENCES else "-"
                ax.loglog(g.n, g.min_s, style, marker="o", label=case, color=COLOR.get(case))
            ax.set(title=f"{region}, {density} density", xlabel="agents N",
                   ylabel="time per call [s] (min of rounds)")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("coverage-ctrl speed; dashed = references (Delaunay, shapely) measured in the same run")
    fig.tight_layout()
    return fig


def write_tables(df: pd.DataFrame, out: Path) -> None:
    """``speed_table.md`` in ``out`` and, for the default folder, the docs' ``speed-table`` block."""
    md = speed_markdown(df)
    write_text(out / "speed_table.md", md + "\n")
    if out.resolve() == DEFAULT_OUT.resolve():  # the docs cite the repository's reports only
        write_block("speed-table", md)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="reduced grid (N <= 1000)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (docs/benchmarks.md is updated only "
                    "for the default)")
    ap.add_argument("--table-only", action="store_true",
                    help="only rewrite speed_table.md and the docs' speed table from an existing speed.csv")
    args, extra = ap.parse_known_args(argv)
    if args.table_only:
        write_tables(pd.read_csv(args.out / "speed.csv"), args.out)
        return 0
    raw = run_suite(args.quick, extra)
    df = pd.concat([speed_table(raw), first_call_times()], ignore_index=True)
    write_text(args.out / "speed.json", json.dumps(raw, indent=1))
    write_csv(args.out / "speed.csv", df)
    write_figure(args.out / "speed.png", speed_figure(df))
    write_tables(df, args.out)
    pipe = df[df.case.isin([PIPELINE, CLIP]) & (df.density == "uniform")][
        ["case", "region", "n", "ratio_to_delaunay", "ratio_to_shapely"]]
    print("\ngradient pipeline / Delaunay (min times, same run; target <= 2x):")
    print(pipe.to_string(index=False))
    check = df[df.case == "consistency_check"][["region", "n", "ratio_to_tessellate"]]
    print("\nconsistency check / tessellate (min times, same run; target < 0.05):")
    print(check.to_string(index=False))
    mix = df[(df.case == "tessellate") & (df.density != "uniform")][["region", "density", "n", "ratio_to_tessellate"]]
    print("\nGaussian mixture tessellate / uniform tessellate (min times, same run; target <= 5 at N = 1000):")
    print(mix.to_string(index=False))
    print(f"\nwrote {args.out}/speed.csv, speed.json, speed.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
