"""Tracking a moving density (issue 26): TVD-C, TVD-D1, integrator Lloyd and TVD-C without its ``dC/dt`` term
(the mutant) on the three moving-density scenarios; and for differential drives, TVD-C and TVD-D1 through the
near-identity map (unsaturated) and the Robotarium's Lloyd (saturated at the robots' speed).

``python benchmarks/tracking.py`` writes ``reports/tracking/`` (tracked): ``runs.csv`` (one row per run) and
``runs.md`` (per scenario and controller: the tracking claim's outcomes, the fitted decay rates of
``|z - C(t)|`` over windows of one time constant, the tracking error, relative to the region's diameter,
at the end and averaged over the second half of the completed runs, with 95% intervals over the seeds, and the
largest condition number of ``I - dC/dz`` met on the recorded states), and the docs
block ``tracking-runs`` of ``docs/controllers.md``. Every controller runs with ``kappa`` (Lloyd: its gain)
= 1 1/s, ``dt = 0.02`` s, 20 s, 6 agents, seeds 0 to 4 (``--quick``: seeds 0 and 1, 6 s, into
``reports/tracking-quick/``, no docs block).

What it can show: on these starts, whether the error decays at ``kappa`` within the sampling allowance and
how far each law lags. It cannot show TVD-D1's behaviour elsewhere (no guarantee is claimed), nor TVD-C's
where ``I - dC/dz`` becomes singular (such a run ends ``controller_failed`` and is counted).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import coverage_ctrl as cc
from coverage_ctrl._common.atomic import write_csv, write_text
from coverage_ctrl.analysis import claims as C
from coverage_ctrl.apps.compare import mean_ci
from coverage_ctrl.verification.mutants import WithoutFeedForward

from doc_blocks import write_block

ROOT = Path(__file__).resolve().parents[1]
KAPPA = 1.0
CONTROLLERS = {"tvd-c": lambda: cc.TVDCentralised(kappa=KAPPA), "tvd-d1": lambda: cc.TVDDistributed(kappa=KAPPA),
               "lloyd": lambda: cc.LloydIntegrator(KAPPA), "tvd-c-without-dc-dt": lambda: WithoutFeedForward(KAPPA),
               "tvd-c-dd": lambda: cc.TVDCentralisedDiffDrive(kappa=KAPPA),
               "tvd-d1-dd": lambda: cc.TVDDistributedDiffDrive(kappa=KAPPA),
               "robotarium-lloyd": lambda: cc.RobotariumLloyd(gain=KAPPA)}


def max_condition(res: cc.SimulationResult, every: int = 10) -> float:
    """The largest condition number of ``I - dC/dz`` at every ``every``-th recorded sample (from the states)."""
    s, worst = res.scenario, 1.0
    for k in range(0, len(res.t), every):
        if not np.isfinite(res.z[k]).all() or not s.region.contains(res.z[k]).all():
            continue
        tess = cc.tessellate(res.z[k], s.region, cc.density_at(s.density, float(res.t[k])))
        J = cc.centroid_jacobian(tess).to_matrix()
        worst = max(worst, float(np.linalg.cond(np.eye(len(J)) - J)))
    return worst


def run_rows(seeds: int, duration: float) -> list[dict]:
    """One row per scenario, controller and seed."""
    rows = []
    for name, make in cc.scenarios.MOVING_SCENARIOS.items():
        for seed in range(seeds):
            s = make(6, seed)
            D = s.region.diameter
            for ctl, build in CONTROLLERS.items():
                res = cc.simulate(s, build(), duration=duration)
                fit = C.tracking_fit(res, KAPPA)
                claim = C.tracking(res)
                e = fit.error / D
                half = e[len(e) // 2:]
                rows.append({"scenario": name, "controller": ctl, "seed": seed, "status": str(res.status.code),
                             "claim": (("not measured" if C.Claim.TRACKING in res.claims else "not claimed")
                                       if claim is None else ("PASS" if claim.ok else "FAIL")),
                             "windows": len(fit.rates),
                             "rate_median": float(np.median(fit.rates)) if len(fit.rates) else np.nan,
                             "error_start": float(e[0]), "error_end": float(e[-1]),
                             "error_second_half": float(np.nanmean(half)) if np.isfinite(half).any() else np.nan,
                             "t_end": float(res.t[-1]), "max_condition": max_condition(res)})
                print(f"{name} seed {seed} {ctl}: {rows[-1]['status']}, claim {rows[-1]['claim']}, "
                      f"|e|/D end {rows[-1]['error_end']:.3g}", flush=True)
    return rows


def _ci(v: pd.Series, digits: int = 3) -> str:
    m, half, k = mean_ci(v)
    if not k:
        return "-"
    return f"{m:.{digits}g}" if not np.isfinite(half) else f"{m:.{digits}g} ± {half:.2g}"


def runs_table(df: pd.DataFrame) -> str:
    """The markdown summary of :func:`run_rows`."""
    lines = ["| scenario | controller | runs | statuses | tracking claim | windows judged | fitted rate (1/s) | "
             "abs(e) / D at the end | mean abs(e) / D, second half | largest cond(I - dC/dz) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (sc, ctl), g in df.groupby(["scenario", "controller"], sort=False):
        def counts(col: pd.Series) -> str:
            return ", ".join(f"{k} {int(v)}" for k, v in col.value_counts().sort_index().items())
        done = g.status == "completed"
        lines.append(f"| {sc} | {ctl} | {len(g)} | {counts(g.status)} | {counts(g.claim)} | {int(g.windows.sum())} | "
                     f"{_ci(g.rate_median)} | {_ci(g.error_end[done])} | {_ci(g.error_second_half[done])} | "
                     f"{g.max_condition.max():.3g} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 seeds, 6 s, into reports/tracking-quick/")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    out = args.out or ROOT / "reports" / ("tracking-quick" if args.quick else "tracking")
    out.mkdir(parents=True, exist_ok=True)
    df = pd.DataFrame(run_rows(2 if args.quick else 5, 6.0 if args.quick else 20.0))
    write_csv(out / "runs.csv", df)
    write_text(out / "runs.md", runs_table(df))
    if not args.quick:
        write_block("tracking-runs", (out / "runs.md").read_text())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
