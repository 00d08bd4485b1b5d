"""Quality suite: each controller on each scenario over seeds and step sizes (``--quick`` for CI).

Runs ``benchmarks/sweeps/quality.toml`` (or ``quality-quick.toml``) through the resumable
sweep engine, adds the best-known coverage cost of each scenario (discrete Lloyd from many
random starts) and writes, atomically, under ``reports/bench/``:

* ``quality.csv`` (tracked): one row per run: parameters, status, convergence time (settling of
  ``max abs(z_k - C_k) <= eps * diameter``), final H / best-known H, ``max abs(u) / w_max``,
  min slack, state and input violation (worst magnitude and time; sign conventions in
  ``coverage_ctrl.analysis.metrics``), control effort ``int sum abs(u - w0) dt``, switching rate;
* ``quality_convergence.png``: ``max abs(z - C) / diameter`` against t per controller (paper scenario);
* ``quality_violations.png``: share of runs with state / input violations, worst magnitudes;
* ``quality_effort.png``: control effort against convergence time;
* ``quality_table.md``: per controller, violations and which CVT the runs ended at
  (local-minimum / saddle CVT / not converged, :func:`coverage_ctrl.analysis.metrics.cvt_quality`), with
  the final residual ``max abs(z - C)`` in cell sizes ``sqrt(area / N)``; also written into
  ``docs/benchmarks.md`` between the ``quality-table`` markers (saying which suite produced it).
  ``--table-only`` rewrites both from an existing ``quality.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from coverage_ctrl import StatusCode, simulate
from coverage_ctrl._common.atomic import write_csv, write_figure, write_text
from coverage_ctrl.analysis.metrics import best_known_cost
from coverage_ctrl.apps.sweep import load_spec, run_sweep
from coverage_ctrl.simulation import scenarios
from coverage_ctrl.simulation.registry import CONTROLLERS, build_controller, build_scenario

from doc_blocks import write_block

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "reports" / "bench"
#: Every registered controller's colour and legend label (coverage_ctrl.simulation.registry.CONTROLLERS).
COLORS = {c.name: c.color or f"C{i % 10}" for i, c in enumerate(CONTROLLERS.values())}
LABELS = {c.name: c.label or c.name for c in CONTROLLERS.values()}


def classification_table(table: pd.DataFrame, suite: str = "full") -> str:
    """The docs' quality table (markdown): one row per controller, counts over its runs."""
    scen = ", ".join(sorted(table.scenario.unique()))
    head = (f"{suite.capitalize()} suite ({len(table)} runs; scenarios {scen}; dt "
            f"{', '.join(f'{d:g}' for d in sorted(table.dt.unique()))}; agents per scenario "
            f"{', '.join(str(int(n)) for n in sorted(table.n_agents.unique()))}):\n\n"
            "| controller | left the region | input bound violated | local-minimum CVT | saddle CVT | not converged "
            "| median final residual / cell | median final H / best H |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- |")
    rows = []
    for name in COLORS:
        g = table[table.controller == name]
        if not len(g):
            continue
        n = len(g)
        left = int((g.status == StatusCode.LEFT_REGION).sum())
        inp = int((g.input_violation > 0).sum())
        cls = g.cvt_class.value_counts()
        worst_u = f" (up to {g.max_u_over_w_max.max():.2g} w_max)" if inp else ""
        bound = "-" if g.max_u_over_w_max.isna().all() else f"{inp} / {n}{worst_u}"  # integrators: no bound
        rows.append(f"| {LABELS[name]} | {left} / {n} | {bound} | {int(cls.get('local-minimum CVT', 0))} "
                    f"| {int(cls.get('saddle CVT', 0))} | {int(cls.get('not converged', 0))} "
                    f"| {g.residual_over_cell.median():.2g} | {g.final_H_ratio.median():.3g} |")
    other = int((~table.cvt_class.isin(["local-minimum CVT", "saddle CVT", "not converged"])).sum())
    foot = f"\n\n({other} runs ended at a degenerate CVT.)" if other else ""
    return head + "\n" + "\n".join(rows) + foot


def stored_suite(out: Path, default: str) -> str:
    """``"quick"`` or ``"full"``: the suite whose sweep left ``out/quality_runs/spec.toml`` (``default`` if none),
    so that ``--table-only`` labels the table by the runs it reads, not by the flag it was given."""
    import tomllib

    spec = out / "quality_runs" / "spec.toml"
    if not spec.is_file():
        return default
    return "quick" if tomllib.loads(spec.read_text()).get("name") == "quality-quick" else "full"


def with_best_cost(table: pd.DataFrame, restarts: int) -> pd.DataFrame:
    best = {}
    for key in table[["scenario", "seed", "n_agents"]].drop_duplicates().itertuples(index=False, name=None):
        scen, seed, n = key
        s = build_scenario(scen, int(seed), int(n))
        best[key] = best_known_cost(s.region, s.n, s.density, restarts=restarts, seed=int(seed))
    table = table.copy()
    table["best_H"] = [best[(r.scenario, r.seed, r.n_agents)] for r in table.itertuples()]
    table["final_H_ratio"] = table.final_H / table.best_H
    return table


def convergence_figure(horizon: float, dt: float):
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    s = scenarios.paper()
    rows = []
    for name, color in COLORS.items():
        res = simulate(s, build_controller(name, 1.0, s, dt), dt=dt, duration=horizon)
        ok = np.isfinite(res.centroid[:, 0, 0])
        err = np.linalg.norm(res.z[ok] - res.centroid[ok], axis=2).max(axis=1) / s.region.diameter
        label = name + ("" if res.ok else f" ({res.status.code} at t={res.status.time:.1f} s)")
        ax.semilogy(res.t[ok], err, color=color, lw=1, label=label)
        rows.append(pd.DataFrame({"controller": name, "t": res.t[ok], "max_err_over_diameter": err}))
    ax.set(xlabel="t [s]", ylabel="max_k |z_k - C_k| / diameter",
           title=f"Convergence on the paper scenario (dt = {dt} s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig, pd.concat(rows, ignore_index=True)


def violations_figure(table: pd.DataFrame):
    g = table.groupby("controller")
    share = pd.DataFrame({"state": g.state_violation.apply(lambda s: float(np.mean(s > 0))),
                          "input": g.input_violation.apply(lambda s: float(np.mean(s > 0)))})
    worst = pd.DataFrame({"state (length)": g.state_violation.max(), "input (rad/s)": g.input_violation.max()})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    share.plot.bar(ax=axes[0], rot=20)
    axes[0].set(ylabel="share of runs", title="Runs with a violation", ylim=(0, 1.05))
    worst.plot.bar(ax=axes[1], rot=20, logy=bool((worst.to_numpy() > 0).any()))
    axes[1].set(ylabel="worst violation (signed: > 0 is a violation)", title="Worst violation magnitude")
    fig.tight_layout()
    return fig


def effort_figure(table: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, g in table.groupby("controller"):
        conv = g.convergence_time.fillna(g.duration * 1.05)  # never converged: drawn at the right edge
        ax.scatter(conv, g.control_effort, s=18, color=COLORS.get(name), label=name, alpha=0.8)
    ax.set(xlabel="convergence time [s] (right edge: did not converge)", ylabel="control effort",
           title="Control effort against convergence time", yscale="symlog")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the reduced suite (quality-quick.toml)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (docs/benchmarks.md is updated only "
                    "for the default)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    ap.add_argument("--table-only", action="store_true",
                    help="only rewrite quality_table.md and the docs' table from an existing quality.csv")
    args = ap.parse_args(argv)
    if args.table_only:
        table = pd.read_csv(args.out / "quality.csv")
        md = classification_table(table, stored_suite(args.out, "quick" if args.quick else "full"))
        write_text(args.out / "quality_table.md", md + "\n")
        if args.out.resolve() == DEFAULT_OUT.resolve():
            write_block("quality-table", md)
        return 0
    spec = HERE / "sweeps" / ("quality-quick.toml" if args.quick else "quality.toml")
    table = run_sweep(spec, args.out / "quality_runs", workers=args.workers)
    table = with_best_cost(table, restarts=4 if args.quick else 20)
    write_csv(args.out / "quality.csv", table)
    fig, curves = convergence_figure(horizon=60.0 if args.quick else 400.0, dt=0.05)
    write_figure(args.out / "quality_convergence.png", fig)
    write_csv(args.out / "quality_convergence.csv", curves)
    write_figure(args.out / "quality_violations.png", violations_figure(table))
    write_figure(args.out / "quality_effort.png", effort_figure(table))
    md = classification_table(table, "quick" if args.quick else "full")
    write_text(args.out / "quality_table.md", md + "\n")
    if args.out.resolve() == DEFAULT_OUT.resolve():  # the docs cite the repository's reports only
        write_block("quality-table", md)
    cols = ["controller", "status", "convergence_time", "final_H_ratio", "max_u_over_w_max", "state_violation",
            "input_violation", "control_effort", "switching_rate"]
    print(table.groupby("controller")[cols[2:]].median(numeric_only=True).to_string())
    print(f"\n{len(load_spec(spec).runs)} runs; wrote {args.out}/quality.csv and figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
