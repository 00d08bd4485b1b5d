"""The claims ledger's slow experiments (``nox -s ledger``, about 10 minutes on one core).

Writes, atomically, under ``reports/ledger/`` (read back by ``coverage-ctrl verify`` for
``claims.md``):

* ``sliding_slow.csv``: one agent on its sliding surface, ``dt`` down to 1e-3, 10 s;
* ``sliding_paper.csv``: the paper scenario started 10 from its CVT on the sliding surface;
* ``sliding.png``: decay rate of V per second and the range of ``abs(z - C)`` against ``dt``;
* ``barrier_min.csv``, ``barrier_growth.csv``, ``barrier_min.png``: the smallest V found with one centre at
  slack s (unit square, N = 2 to 16, s = 1e-2 to 1e-16; the line family, exact, and a local optimiser
  from it and from random starts), the growth law fitted to it, and the figure
  (``coverage_ctrl.paper.barrier``);
* ``sampling.csv``: per-step V rises on the paper scenario (100 s), sign and sigmoid;
* ``large_dt.csv``: the paper scenario for dt up to 8 s (400 s), with the final state's CVT class;
* ``v_critical.csv``: a critical point of V that is not a CVT (g = 0, V > 0), found by minimising V
  from the paper run's final state;
* ``cvt_time.csv``, ``cvt_final.csv``, ``cvt_time.png``: H / best-known H against t for Lloyd,
  BLF-sign, BLF-sigmoid, naive clip and V-descent on one 100-agent swarm, and each run's final CVT class
  (with BLF-sign on the lab and sim6 settings added to ``cvt_final.csv``);
* ``simulation_runs.csv``: the headline runs of ``docs/controllers.md`` (paper, sim6 seeds 0-2 with sign and sigmoid
  switching, naive clipping), one row each (``coverage_ctrl.paper.experiments.SIMULATION_RUNS``);
* ``robot_log.csv``: the audit of the authors' robot log, written only when
  ``../shared/data/robot-log-1.log`` is present (``$COVERAGE_CTRL_SHARED/data/`` if set);
* ``basin.csv`` (and ``basin_runs.csv``, ``basin.png``) are written by ``benchmarks/basin.py`` (the basin
  study: 1 000 seeded starts per controller and scenario; ``nox -s ledger`` runs it after this script), and
  read here for claim 4;
* ``readme_claims.md``: the claims-at-a-glance table (also written into ``docs/ledger.md``
  between the ``claims-table`` markers). The ``simulation-table`` block of ``docs/controllers.md``
  and the ``audit-summary`` block of ``docs/cli.md`` are written from ``simulation_runs.csv`` and
  ``robot_log.csv`` (pages: ``benchmarks/doc_blocks.py``).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from coverage_ctrl._common.atomic import write_csv, write_figure, write_text
from coverage_ctrl.paper import barrier as B
from coverage_ctrl.paper import experiments as E
from coverage_ctrl.paper.ledger import readme_claims_table, robot_log_summary, simulation_table

from doc_blocks import write_block

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "reports" / "ledger"
ROBOT_LOG = Path(os.environ.get("COVERAGE_CTRL_SHARED", HERE.parents[1] / "shared")) / "data" / "robot-log-1.log"


def sliding_figure(rows: pd.DataFrame):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for case, g in rows.groupby("case", sort=False):
        g = g.sort_values("dt")
        axes[0].loglog(g.dt, g.rate_per_s.clip(lower=1e-8), "o-", label=case)
        axes[1].semilogx(g.dt, g.err_min / g.err_start, "v-", label=f"{case}: min")
    d = rows.dt.sort_values().unique()
    axes[0].loglog(d, d * 0.3, "k--", lw=0.8, label="slope 1 (rate ~ dt)")
    axes[0].set(xlabel="dt [s]", ylabel="-ln(V(T)/V(0)) / T [1/s]", title="Decay rate of V, started on sigma = 0")
    axes[1].set(xlabel="dt [s]", ylabel="min_t |z - C| / |z(0) - C|", title="How far the centre gets to C",
                ylim=(-0.05, 1.05))
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def barrier_figure(rows: pd.DataFrame, growth: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    fits = growth.set_index("n")
    for n, g in rows.groupby("n", sort=True):
        g = g.sort_values("slack")
        line = ax.loglog(g.slack, g.min_V_found, "o", ms=4, label=f"N = {n}")[0]
        if n in fits.index:
            b, c = fits.loc[n, "b_fit"], fits.loc[n, "c_fit"]
            ax.loglog(g.slack, c * g.slack ** (-b), "-", lw=0.8, color=line.get_color())
    ax.set(xlabel="slack s of centre 1 (unit square)", ylabel="smallest V found",
           title="How small V can be next to a wall (lines: c_N s^-b_N fitted to the three smallest s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def cvt_figure(curves: pd.DataFrame, scenario: str):
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for name, g in curves.groupby("controller", sort=False):
        ax.plot(g.t, g.H_over_best, lw=1.2, label=name)
    ax.set(xlabel="t [s]", ylabel="H / best-known H", title=f"Which CVT: {scenario}", yscale="log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (the docs pages are updated only "
                    "for the default)")
    ap.add_argument("--only", nargs="*", default=None, help="run only these experiments (file stems)")
    args = ap.parse_args(argv)
    out: Path = args.out

    def want(name: str) -> bool:
        return args.only is None or name in args.only

    def step(name: str, fn):
        t0 = time.perf_counter()
        res = fn()
        print(f"ledger: {name} in {time.perf_counter() - t0:.0f} s", flush=True)
        return res

    if want("sliding_slow"):
        rows = step("sliding_slow", lambda: E.sliding_one_agent(
            dts=(0.05, 0.01, 0.002, 0.001), duration=10.0, cases=(E.SLIDING_CASES[0], E.SLIDING_CASES[2])))
        write_csv(out / "sliding_slow.csv", pd.DataFrame(rows))
    if want("sliding_paper"):
        write_csv(out / "sliding_paper.csv", pd.DataFrame(step("sliding_paper", E.sliding_paper)))
    if want("barrier_min"):
        bmin = pd.DataFrame(step("barrier_min", B.barrier_search))
        growth = pd.DataFrame(B.fit_growth(bmin))
        write_csv(out / "barrier_min.csv", bmin)
        write_csv(out / "barrier_growth.csv", growth)
        write_figure(out / "barrier_min.png", barrier_figure(bmin, growth))
    if want("sampling"):
        smp = step("sampling", E.sampling)
        write_csv(out / "sampling.csv", pd.DataFrame([{"switching": k, **v} for k, v in smp.items()]))
    if want("large_dt"):
        write_csv(out / "large_dt.csv", pd.DataFrame(step("large_dt", E.large_dt)))
    if want("v_critical"):
        vc = step("v_critical", E.v_critical_point)
        write_csv(out / "v_critical.csv", pd.DataFrame([{**{k: v for k, v in vc.items() if k != "z"},
                                                          "z": " ".join(f"{c:.17g}" for c in vc["z"])}]))
    if want("cvt_time"):
        curves, finals = step("cvt_time", E.cvt_time)
        finals += step("cvt_scenarios", E.cvt_scenarios)
        curves, finals = pd.DataFrame(curves), pd.DataFrame(finals)
        write_csv(out / "cvt_time.csv", curves)
        write_csv(out / "cvt_final.csv", finals)
        write_figure(out / "cvt_time.png", cvt_figure(curves, finals.scenario.iloc[0]))
    if want("simulation_runs"):
        write_csv(out / "simulation_runs.csv", pd.DataFrame(step("simulation_runs", E.simulation_runs)))
    if want("robot_log"):
        if ROBOT_LOG.is_file():
            write_csv(out / "robot_log.csv", pd.DataFrame([step("robot_log", lambda: E.robot_log_audit(ROBOT_LOG))]))
        else:
            print(f"ledger: robot_log skipped ({ROBOT_LOG} not found; the stored file is kept)")
    stored = E.load_stored(out)
    parts = [stored[k] for k in ("sliding_slow", "sliding_paper") if k in stored]
    if parts:
        write_figure(out / "sliding.png", sliding_figure(pd.concat(parts, ignore_index=True)))
    md = readme_claims_table(stored)
    write_text(out / "readme_claims.md", md + "\n")
    if out.resolve() == DEFAULT_OUT.resolve():  # the docs cite the repository's reports only
        write_block("claims-table", md)
        if "simulation_runs" in stored:
            write_block("simulation-table", simulation_table(stored["simulation_runs"]))
        if "robot_log" in stored:
            write_block("audit-summary", robot_log_summary(stored["robot_log"]))
    print(f"wrote {out}/ and the docs' claims, simulation and audit blocks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
