"""Robustness suite: every unicycle controller against each imperfection on its own (``--quick`` for CI).

Runs ``benchmarks/sweeps/robustness.toml`` and ``robustness-swarm.toml`` (one seed, short horizons; or
``robustness-quick.toml``) through the resumable sweep engine and writes, atomically, under ``reports/bench/``
(``--study`` runs ``robustness-study.toml`` and ``robustness-study-margin.toml`` instead, ten seeds over ten
settling times of the ideal blf-sign runs (the median; the table's header gives every controller's ratio),
about 5 hours on two cores, into ``robustness_study.csv`` (tracked), ``robustness_study_*.png``
and ``robustness_study_breaking.md``; ``--docs`` writes its table into ``docs/benchmarks.md``):

* ``robustness.csv`` (tracked): one row per run: controller, scenario, seed, imperfection kind and level
  (``coverage_ctrl.simulation.imperfections.KINDS``), status, the signed slack of each claim
  (``coverage_ctrl.simulation.imperfections.CLAIMS``) and whether it is violated, convergence and effort;
* ``robustness_violations.png``: per claim (rows) and imperfection (columns), the share of runs
  that violate the claim against the level, one line per controller;
* ``robustness_slack.png``: the same panels with the smallest slack over the runs;
* ``robustness_breaking.md``: for each controller and claim, the smallest level of each
  imperfection at which some run (seed) violates the claim, with the share of seeds violating there and
  its Wilson 95% interval, and the horizon in settling times of the ideal runs; ``--docs`` also writes it into
  ``docs/benchmarks.md`` (``--table-only``: only these two, from an existing ``robustness.csv``);
* ``robustness_log_noise.csv`` (when the shared robot log ``../shared/data/robot-log-1.log`` is
  there; it is read, never copied): per robot, the jitter of the logged virtual centres and
  headings, marked on the noise panels of the figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from coverage_ctrl._common.atomic import write_csv, write_figure, write_text
from coverage_ctrl.analysis.audit import read_robot_log
from coverage_ctrl.analysis.basin import wilson_interval
from coverage_ctrl.apps.sweep import run_sweep
from coverage_ctrl.simulation.imperfections import CLAIMS, KINDS, violated
from coverage_ctrl.simulation.registry import build_scenario

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from doc_blocks import block, page, write_block  # noqa: E402
from quality import COLORS  # noqa: E402  (one colour per controller in every figure)

KIND_ORDER = [k for k in KINDS if k != "none"]
UNITS = {"noise_z": "x D", "noise_theta": "rad", "delay": "steps", "message_loss": "", "failure_orbit": "of N",
         "failure_freeze": "of N", "turn_rate": "of w_max"}
ROBOT_LOG = ROOT.parent / "shared" / "data" / "robot-log-1.log"
LAB_DIAMETER = float(np.hypot(4000 - 20, 2800 - 20))  # the lab rectangle [20, 4000] x [20, 2800] mm
DEFAULT_OUT = ROOT / "reports" / "bench"
MARK = "robustness-table"  # docs block: <!-- robustness-table:begin --> ... <!-- robustness-table:end -->
#: Output stem -> its docs block: the one-seed suite's table and the ten-seed study's.
MARKS = {"robustness": MARK, "robustness_study": "robustness-study-table"}
COLUMNS = ["spec", "controller", "scenario", "scenario_name", "seed", "dt", "duration", "imperfection", "level",
           "status", *[f"{c}_slack" for c in CLAIMS], *[f"{c}_violated" for c in CLAIMS], "convergence_time",
           "final_err_over_diameter", "control_effort", "id"]


def robustness_table(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """One table of every run of the given sweeps (name -> table), with the claims' verdicts."""
    df = pd.concat([t.assign(spec=name) for name, t in tables.items()], ignore_index=True)
    for claim in CLAIMS:
        df[f"{claim}_violated"] = violated(claim, df[f"{claim}_slack"].to_numpy())
    return df[COLUMNS]


def _by_level(df: pd.DataFrame, kind: str) -> pd.DataFrame:
    """The runs of one imperfection kind, with the ideal runs as its level 0."""
    return pd.concat([df[df.imperfection == "none"].assign(imperfection=kind), df[df.imperfection == kind]])


def log_noise(path: Path = ROBOT_LOG) -> pd.DataFrame | None:
    """Per robot, a robust estimate of the logged centres' and headings' noise (None without the log).

    For white noise of standard deviation ``sigma`` on samples of a smooth path, the second
    difference ``x[i+1] - 2 x[i] + x[i-1]`` has standard deviation ``sqrt(6) sigma`` plus the
    path's own ``x'' dt^2``; ``sigma`` is estimated as ``1.4826 MAD / sqrt(6)`` of the second
    differences, an upper bound on the noise (the robots' own motion and the log's 0.01 mm /
    0.01 rad rounding are included). ``noise_z_over_D`` is the mean of the two coordinates over
    the lab's diameter, the unit of the sweep's ``noise_z`` level.
    """
    if not path.exists():
        return None
    rows = []
    for aid, g in read_robot_log(path).rows.groupby("agent_id"):
        g = g.sort_values("t_ms")
        z = g[["z_x", "z_y"]].to_numpy(dtype=float)
        th = np.unwrap(g.theta.to_numpy(dtype=float))

        def sigma(x: np.ndarray) -> np.ndarray:
            d2 = x[2:] - 2 * x[1:-1] + x[:-2]
            return 1.4826 * np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0) / np.sqrt(6)

        sz = sigma(z)
        rows.append({"agent_id": int(aid), "frames": len(g), "noise_z_mm": float(sz.mean()),
                     "noise_z_over_D": float(sz.mean()) / LAB_DIAMETER, "noise_theta_rad": float(sigma(th))})
    return pd.DataFrame(rows)


def figures(df: pd.DataFrame, noise: pd.DataFrame | None = None):
    marks = {} if noise is None else {"noise_z": float(noise.noise_z_over_D.median()),
                                      "noise_theta": float(noise.noise_theta_rad.median())}
    out = []
    for what in ("violations", "slack"):
        fig, axes = plt.subplots(len(CLAIMS), len(KIND_ORDER), figsize=(3.0 * len(KIND_ORDER), 2.6 * len(CLAIMS)),
                                 squeeze=False, sharey="row")
        for i, claim in enumerate(CLAIMS):
            for j, kind in enumerate(KIND_ORDER):
                ax = axes[i, j]
                sub = _by_level(df, kind)
                for c, (ctl, g) in enumerate(sub.groupby("controller")):
                    col = f"{claim}_violated" if what == "violations" else f"{claim}_slack"
                    agg = g.groupby("level")[col].mean() if what == "violations" else g.groupby("level")[col].min()
                    if agg.notna().any():  # styles differ too: coinciding lines stay visible
                        ax.plot(agg.index, agg.to_numpy(dtype=float), marker="os^v"[c % 4], ms=5 - c, lw=1,
                                ls=("-", "--", "-.", ":")[c % 4], color=COLORS.get(ctl), label=ctl)
                if kind in marks:
                    ax.axvline(marks[kind], color="0.4", ls=":", lw=1,
                               label="robot log jitter (upper bound)" if i == 0 else None)
                if what == "slack":
                    ax.axhline(0.0, color="k", lw=0.6)
                    ax.set_yscale("symlog", linthresh=1e-3)
                else:
                    ax.set_ylim(-0.05, 1.05)
                if i == 0:
                    ax.set_title(f"{kind} [{UNITS[kind]}]" if UNITS[kind] else kind, fontsize=9)
                if j == 0:
                    ax.set_ylabel(f"{claim}: " + ("share violated" if what == "violations" else "smallest slack"),
                                  fontsize=8)
                if i == len(CLAIMS) - 1:
                    ax.set_xlabel("level", fontsize=8)
                ax.grid(True, alpha=0.3)
                ax.tick_params(labelsize=7)
        axes[0, 0].legend(fontsize=7)
        if marks:
            axes[0, 1].legend(fontsize=7)
        fig.suptitle(f"Robustness ({', '.join(sorted(df.spec.unique()))}; {len(df)} runs): "
                     + ("share of runs violating each claim" if what == "violations" else
                        "smallest signed slack of each claim (< 0: violated)"), fontsize=10)
        fig.tight_layout()
        out.append((f"robustness_{what}.png", fig))
    return out


#: :func:`breaking_levels`' value for an imperfection the controller was not run with.
NOT_RUN = -1.0
#: :func:`breaking_levels`' value for an imperfection whose every run is the ideal run of its seed, slack for
#: slack (message loss on a controller that reads no neighbour message): it never reached the controller.
NO_EFFECT = -2.0


def _no_effect(runs: pd.DataFrame, kind: str) -> bool:
    """Every run of ``kind`` has exactly the claims' slacks of the ideal run of its scenario and seed."""
    slacks, key = [f"{c}_slack" for c in CLAIMS], ["scenario", "seed"]
    if not set(key) <= set(runs.columns):  # nothing to pair the runs by
        return False
    ideal = runs[runs.imperfection == "none"][key + slacks]
    imp = runs[runs.imperfection == kind][key + slacks]
    if ideal.empty or imp.empty or ideal.duplicated(key).any():
        return False
    paired = imp.merge(ideal, on=key, how="left", suffixes=("", "_ideal"))
    return bool(all((paired[c] == paired[f"{c}_ideal"]).all() for c in slacks))


def breaking_levels(df: pd.DataFrame) -> pd.DataFrame:
    """For each controller and claim (rows) and imperfection (columns): the smallest level at which
    some run violates the claim; ``0`` if the ideal runs already do, NaN if no level tried does, and
    :data:`NOT_RUN` if the controller was not run with that imperfection."""
    rows = []
    for ctl in sorted(df.controller.unique()):
        for claim in CLAIMS:
            row = {"controller": ctl, "claim": claim}
            for kind in KIND_ORDER:
                sub = _by_level(df[df.controller == ctl], kind)
                bad = sub[sub[f"{claim}_violated"]]
                if not ((df.controller == ctl) & (df.imperfection == kind)).any():
                    row[kind] = NOT_RUN  # even if the ideal runs break it: that column was not tried
                    continue
                if _no_effect(df[df.controller == ctl], kind):
                    row[kind] = NO_EFFECT  # the imperfection never reached this controller: no evidence either way
                    continue
                row[kind] = float(bad.level.min()) if len(bad) else float("nan")
            rows.append(row)
    return pd.DataFrame(rows)


def breaking_shares(df: pd.DataFrame, levels: pd.DataFrame | None = None) -> pd.DataFrame:
    """:func:`breaking_levels` (or ``levels``, already computed from ``df``) with, at that level, how many runs
    (seeds) violate the claim out of how many, and the Wilson 95% interval of that share: one row per
    controller, claim and imperfection."""
    rows = []
    for r in (breaking_levels(df) if levels is None else levels).itertuples(index=False):
        for kind in KIND_ORDER:
            level = getattr(r, kind)
            sub = _by_level(df[df.controller == r.controller], kind)
            at = sub[sub.level == level] if np.isfinite(level) and level >= 0 else sub.iloc[:0]
            k, n = int(at[f"{r.claim}_violated"].sum()), len(at)
            lo, hi = wilson_interval(k, n) if n else (np.nan, np.nan)
            rows.append({"controller": r.controller, "claim": r.claim, "imperfection": kind, "level": level,
                         "violating": k, "runs": n, "low": float(lo), "high": float(hi)})
    return pd.DataFrame(rows)


def settling_ratio(df: pd.DataFrame, controller: str = "blf-sign") -> float:
    """The horizon over the median convergence time of ``controller``'s ideal runs.

    A run that never converges counts as infinitely slow (it is not dropped, which would flatter the
    median), so the ratio is 0 once half the ideal runs never converge; NaN if ``controller`` has no ideal run.
    """
    ideal = df[(df.imperfection == "none") & (df.controller == controller)]
    if not len(ideal):
        return float("nan")
    t = float(np.median(ideal.convergence_time.fillna(np.inf).to_numpy(dtype=float)))
    return float(ideal.duration.median() / t) if np.isfinite(t) else 0.0


def _settling_text(df: pd.DataFrame) -> str:
    """The header's horizon, per controller: horizon over median ideal convergence time, with how many converged."""
    parts = []
    for ctl in sorted(df.controller.unique()):
        ideal = df[(df.imperfection == "none") & (df.controller == ctl)]
        if len(ideal):
            conv = int(ideal.convergence_time.notna().sum())
            ratio = settling_ratio(df, ctl)
            parts.append(f"{ctl} {ratio:.3g}" if ratio > 0 else f"{ctl} unsettled")
            parts[-1] += f" ({conv}/{len(ideal)} converged)"
    return ("horizon over the median convergence time of the ideal runs, a run that never converges counting as "
            "infinitely slow: " + ", ".join(parts))


def _failed_agents(df: pd.DataFrame, kind: str, levels: list[float]) -> str:
    """For a failure kind on one scenario: the agents each level fails (``ceil(level N)``, so two levels can
    fail as many), and when (:func:`~coverage_ctrl.simulation.imperfections.imperfection_for`: a quarter of
    the horizon); else ''."""
    if not kind.startswith("failure") or not levels or df.scenario.nunique() != 1:
        return ""
    try:
        n = build_scenario(str(df.scenario.iloc[0]), 0, None).n
    except ValueError:  # not a registered scenario: its agent count is unknown here
        return ""
    counts = [min(n, int(np.ceil(lv * n))) for lv in levels]
    return f": {', '.join(map(str, counts))} of {n} agents, failing at a quarter of the horizon"


def breaking_markdown(df: pd.DataFrame) -> str:
    """The docs' table: :func:`breaking_shares` with the tried range in the header."""
    breaking = breaking_levels(df)
    shares = breaking_shares(df, breaking).set_index(["controller", "claim", "imperfection"])
    levels = {k: sorted(df[df.imperfection == k].level.unique()) for k in KIND_ORDER}
    head = [f"{k} ({', '.join(f'{v:g}' for v in levels[k])}{' ' + UNITS[k] if UNITS[k] else ''}"
            f"{_failed_agents(df, k, levels[k])})" for k in KIND_ORDER]
    seeds = df.groupby(["controller", "imperfection", "level"]).size()
    per = f"{int(seeds.min())}" if seeds.min() == seeds.max() else f"{int(seeds.min())} to {int(seeds.max())}"
    horizon = _settling_text(df)
    lines = [f"Sweep {' + '.join(sorted(df.spec.unique()))}, {len(df)} runs "
             f"({', '.join(sorted(df.scenario.unique()))}; {per} runs per cell; {horizon}). "
             "Smallest level that breaks each claim, with the share of runs broken there and its Wilson 95% "
             "interval (`ideal`: broken without imperfection; `-`: not broken at any level tried"
             + ("; `not run`: that controller was not run with that imperfection" if (
                 breaking[KIND_ORDER] == NOT_RUN).any().any() else "")
             + ("; `no effect`: every run with that imperfection is the ideal run of its seed, so it never reached "
                "the controller" if (breaking[KIND_ORDER] == NO_EFFECT).any().any() else "") + "):", "",
             "| controller | claim | " + " | ".join(head) + " |", "| --- | --- |" + " --- |" * len(head)]
    for (ctl, claim), g in shares.groupby(level=[0, 1], sort=True):
        cells = []
        for k in KIND_ORDER:
            r = g.loc[(ctl, claim, k)]
            if r.level == NOT_RUN:
                cells.append("not run")
            elif r.level == NO_EFFECT:
                cells.append("no effect")
            elif np.isnan(r.level):
                cells.append("-")
            else:
                where = "ideal" if r.level == 0 else f"{r.level:g}"
                cells.append(f"{where}: {int(r.violating)}/{int(r.runs)} [{r.low:.2f}, {r.high:.2f}]")
        lines.append(f"| {ctl} | {claim} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def update_docs(table_md: str, stem: str = "robustness") -> Path:
    """Write ``table_md`` between the markers of ``stem``'s block (:data:`MARKS`) on its docs page
    (``doc_blocks.PAGES``)."""
    return write_block(MARKS[stem], table_md)


def docs_table(stem: str = "robustness") -> str | None:
    """``stem``'s table between its markers on its docs page (None if absent), as :func:`breaking_markdown`
    writes it."""
    text = block(MARKS[stem])
    return None if text is None else text + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the reduced suite (robustness-quick.toml)")
    ap.add_argument("--study", action="store_true", help="the ten-seed study over ten settling times "
                    "(robustness-study.toml and robustness-study-margin.toml; about 5 hours on two cores, resumable)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    ap.add_argument("--docs", action="store_true", help=f"write the breaking-level table into {page(MARK).name}")
    ap.add_argument("--table-only", action="store_true", help="only rewrite robustness_breaking.md (with --study: "
                    "robustness_study_breaking.md) and (for the default --out) the docs' table from an existing "
                    "robustness.csv (robustness_study.csv)")
    args = ap.parse_args(argv)
    if args.quick and args.study:
        ap.error("--quick and --study are exclusive: --quick runs robustness-quick.toml, --study robustness-study.toml")
    stem = "robustness_study" if args.study else "robustness"
    if args.table_only:
        md = breaking_markdown(pd.read_csv(args.out / f"{stem}.csv"))
        write_text(args.out / f"{stem}_breaking.md", md)
        if args.out.resolve() == DEFAULT_OUT.resolve():  # the docs cite the repository's reports only
            update_docs(md, stem)
        print(md)
        return 0
    names = ["robustness-quick"] if args.quick else (["robustness-study", "robustness-study-margin"] if args.study
                                                     else ["robustness", "robustness-swarm"])
    tables = {n: run_sweep(HERE / "sweeps" / f"{n}.toml", args.out / "robustness_runs" / n, workers=args.workers)
              for n in names}
    df = robustness_table(tables)
    write_csv(args.out / f"{stem}.csv", df)
    noise = log_noise()
    if noise is not None:
        write_csv(args.out / "robustness_log_noise.csv", noise)
        print(f"robot log jitter (median over robots): centres {noise.noise_z_mm.median():.3g} mm = "
              f"{noise.noise_z_over_D.median():.3g} D, headings {noise.noise_theta_rad.median():.3g} rad")
    for fname, fig in figures(df, noise):
        write_figure(args.out / fname.replace("robustness", stem), fig)
    md = breaking_markdown(df)
    write_text(args.out / f"{stem}_breaking.md", md)
    if args.docs and not args.quick:
        update_docs(md, stem)
    print(md)
    print(f"{len(df)} runs; wrote {args.out}/{stem}.csv, {stem}_*.png, {stem}_breaking.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
