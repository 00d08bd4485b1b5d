"""Basin statistics (``coverage_ctrl.paper.basin_study``): blf-sign, blf-sigmoid and Lloyd from 1 000 seeded
starts on each of the paper pentagon, the lab rectangle (with starts near its 3 x 2 grid) and a 20-agent random
region; each run's end classified; each class's share with its Wilson 95% interval.

Writes, atomically, under ``reports/ledger/`` (tracked; the ledger's claim 4 quotes ``basin.csv``):

* ``basin_runs.csv``: one row per run (controller, scenario, stratum, start, status, engine, V0, V_end, H_end,
  end class, residual, distance, V at the critical point found, negative modes, message);
* ``basin.csv``: the table of shares and intervals (``basin_table``);
* ``basin.png``: the shares with their intervals.

``--quick`` runs 20 starts per cell into ``reports/bench-quick/`` (CI); ``--scheduler local`` (or an address)
runs the chunks on Dask, with the same rows. About 25 minutes on two cores for the full study.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from coverage_ctrl._common.atomic import write_csv, write_figure
from coverage_ctrl.analysis.basin import EndClass
from coverage_ctrl.paper.basin_study import BASIN_CONTROLLERS, BASIN_SCENARIOS, basin_runs, basin_table

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "reports" / "ledger"
QUICK_OUT = HERE.parent / "reports" / "bench-quick"


def basin_figure(table: pd.DataFrame):
    t = table[table.stratum == "all"]
    scen = list(dict.fromkeys(t.scenario))
    fig, axes = plt.subplots(1, len(scen), figsize=(4.2 * len(scen), 4.2), sharey=True, squeeze=False)
    kinds = [k.value for k in EndClass]
    for ax, s in zip(axes[0], scen, strict=True):
        g = t[t.scenario == s]
        ctls = list(dict.fromkeys(g.controller))
        width = 0.8 / len(kinds)
        for j, kind in enumerate(kinds):
            h = g[g.kind == kind].set_index("controller").reindex(ctls)
            x = np.arange(len(ctls)) + (j - (len(kinds) - 1) / 2) * width
            ax.bar(x, h.share, width, label=kind)
            err = [(h.share - h.low).clip(lower=0), (h.high - h.share).clip(lower=0)]
            ax.errorbar(x, h.share, yerr=err, fmt="none", ecolor="k", lw=0.8)
        ax.set_xticks(np.arange(len(ctls)), ctls)
        ax.set(title=f"{s} ({int(g.runs.iloc[0])} starts)", ylim=(0, 1))
        ax.grid(True, axis="y", alpha=0.3)
    axes[0][0].set_ylabel("share of runs (Wilson 95%)")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--starts", type=int, default=None, help="seeded starts per scenario (default 1000; --quick 20)")
    ap.add_argument("--quick", action="store_true", help="20 starts per cell into reports/bench-quick/")
    ap.add_argument("--out", type=Path, default=None, help="output folder")
    ap.add_argument("--scheduler", default=None, help="'local' (a Dask LocalCluster) or a scheduler address")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    ap.add_argument("--controllers", nargs="*", default=list(BASIN_CONTROLLERS))
    ap.add_argument("--scenarios", nargs="*", default=list(BASIN_SCENARIOS))
    args = ap.parse_args(argv)
    starts = args.starts if args.starts is not None else (20 if args.quick else 1000)
    if starts < 1:
        ap.error(f"--starts must be >= 1; got {starts}")
    out: Path = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    t0 = time.perf_counter()
    try:
        rows = basin_runs(args.controllers, args.scenarios, starts, scheduler=args.scheduler, workers=args.workers)
    except ValueError as exc:
        ap.error(str(exc))
    runs = pd.DataFrame(rows)
    table = basin_table(runs)
    write_csv(out / "basin_runs.csv", runs)
    write_csv(out / "basin.csv", table)
    write_figure(out / "basin.png", basin_figure(table))
    print(f"basin: {len(runs)} runs in {time.perf_counter() - t0:.0f} s; wrote {out}/basin.csv, basin_runs.csv, "
          "basin.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
