"""The barrier certificates against the Robotarium's own (``rps``, from ``robotarium-python-simulator``), the QP
solvers side by side, and the Robotarium-sized runs of issue 25.

``python benchmarks/robotarium_peer.py`` writes ``reports/robotarium/`` (tracked):

* ``parity.csv`` / ``parity.md``: at least 200 random states in the Robotarium's units (its asserts require
  them), fed to ``create_single_integrator_barrier_certificate_with_boundary`` and
  ``create_unicycle_barrier_certificate_with_boundary`` and to :func:`coverage_ctrl.certify` with the same
  settings: the largest differences of the filtered inputs, how far the peer's outputs violate its own
  constraints, how much worse its objective is than the optimum, and how far ours is from a tight solve;
* ``qp_solvers.csv`` / ``qp_solvers.md``: Clarabel, OSQP, cvxopt and quadprog (those installed) on the
  certificate QPs of random Robotarium states at N = 6, 20 and 100: time per solve and the largest
  distance from a tight reference solution, with the statuses they report;
* ``runs.csv`` / ``runs.md``: ``robotarium-lloyd`` and ``robotarium-lloyd-bc`` (and integrator Lloyd for
  reference) on the Robotarium scenario, N = 6 and 20, 20 random starts each, and 10 clustered starts of 20
  robots (:func:`clustered`), 60 s: final H, the closest robots, samples with a pair closer than ``r``,
  statuses.

``--quick`` takes 3 seeds, 60 states and fewer repeats into ``reports/robotarium-quick/``. The peer needs
``pip install robotarium-python-simulator cvxopt`` (the dev extra); without it the parity part is skipped
with a message. ``tests/test_robotarium_parity.py`` runs the same comparison.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import scipy.sparse as sp

import coverage_ctrl as cc
from coverage_ctrl._common.atomic import write_csv, write_text
from coverage_ctrl.analysis import claims as C
from coverage_ctrl.control.certificates import certificate_constraints, scale_to
from coverage_ctrl.control.dynamics import DiffDriveModel

from doc_blocks import write_block

ROOT = Path(__file__).resolve().parents[1]
ARENA = cc.Region.rectangle(-1.6, -1.0, 1.6, 1.0)
#: The peer's settings: barrier gain 100, safety radius 0.17 (single integrator), 0.12 + projection 0.05
#: (unicycle), magnitude limit 0.2 m/s, its arena.
GAIN, SI_RADIUS, UNI_RADIUS, PROJECTION, LIMIT = 100.0, 0.17, 0.12, 0.05, 0.2
#: The peer's solver tolerances: reltol 1e-2 (its module sets it) and cvxopt's default abstol 1e-7.
PEER_RELTOL, PEER_ABSTOL = 1e-2, 1e-7


class State(NamedTuple):
    """One random state in the Robotarium's units."""

    poses: np.ndarray  #: (N, 3) robot poses
    u_hat: np.ndarray  #: (N, 2) nominal single-integrator velocities of the look-ahead points (or points)
    dxu: np.ndarray  #: (N, 2) nominal unicycle inputs (v, omega)


def random_states(count: int, seed: int = 0) -> list[State]:
    """``count`` states: N in 2..20 robots uniform in the arena less 0.1 m, nominal inputs of 0.3 m/s scale
    (some above the magnitude limit), turn rates of 2 rad/s scale."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(2, 21))
        poses = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-0.9, 0.9, n), rng.uniform(-np.pi, np.pi, n)])
        out.append(State(poses, rng.normal(size=(n, 2)) * 0.3,
                         np.column_stack([rng.normal(size=n) * 0.15, rng.normal(size=n) * 2.0])))
    return out


class Parity(NamedTuple):
    """One state's comparison with the peer."""

    n: int
    si_max_diff: float  #: max |u_ours - u_peer| of the single-integrator certificate (m/s)
    si_peer_violation: float  #: the peer's largest violation of its own constraints (relative, as FEAS_TOL)
    si_peer_excess: float  #: (J_peer - J_ours) / |u_hat|^2 for J = |u - u_hat|^2 (>= 0: ours is the optimum)
    si_peer_status: str  #: what cvxopt said to the peer's call (its code never reads it)
    si_peer_gap: float  #: (f_peer - f*) / (reltol |f*| + abstol), f = |u|^2 - 2 u_hat.u: <= 1 within its tolerance
    si_tight_diff: float  #: max |u_ours - u_tight| against cvxopt at tolerances 1e-12
    si_changed: bool  #: whether the certificate changed u_hat (a constraint was active)
    uni_v_diff: float  #: max |v_ours - v_peer| of the unicycle certificate (m/s)
    uni_omega_diff: float  #: max |omega_ours - omega_peer| (rad/s)
    ours_status: str


def _tight(u_hat: np.ndarray, G: sp.csc_matrix, h: np.ndarray) -> np.ndarray:
    from cvxopt import matrix, solvers

    saved = dict(solvers.options)  # the peer set its loose options globally: restore them after
    solvers.options.clear()
    solvers.options.update(show_progress=False, abstol=1e-12, reltol=1e-12, feastol=1e-12, maxiters=400)
    try:
        sol = solvers.qp(matrix(np.eye(u_hat.size)), matrix(-u_hat.ravel()), matrix(G.toarray()), matrix(h))
    finally:
        solvers.options.clear()
        solvers.options.update(saved)
    return np.asarray(sol["x"]).ravel()


def _peer_status(u_hat: np.ndarray, G: sp.csc_matrix, h: np.ndarray, peer: np.ndarray) -> str:
    """The status cvxopt gives the peer's own call (its options, as its module set them), checked to be that call."""
    from cvxopt import matrix, solvers

    sol = solvers.qp(matrix(2 * np.eye(u_hat.size)), matrix(-2 * u_hat.ravel()), matrix(G.toarray()), matrix(h))
    if not np.allclose(np.asarray(sol["x"]).ravel(), peer.ravel(), rtol=0, atol=1e-9):
        raise AssertionError("re-solving the peer's QP did not reproduce its answer: the comparison is not like "
                             "for like")
    return str(sol["status"])


def parity(state: State) -> Parity:
    """Compare one state's filtered inputs with the peer's (both of its certificates)."""
    from rps.utilities.barrier_certificates import (
        create_single_integrator_barrier_certificate_with_boundary,
        create_unicycle_barrier_certificate_with_boundary,
    )

    poses, u_hat, dxu = state
    x = poses[:, :2]
    cert = cc.BarrierCertificate(SI_RADIUS, gamma=GAIN, magnitude_limit=LIMIT)
    peer = create_single_integrator_barrier_certificate_with_boundary(barrier_gain=GAIN, safety_radius=SI_RADIUS,
                                                                        magnitude_limit=LIMIT)(u_hat.T.copy(),
                                                                                               x.T.copy()).T
    ours = cc.certify(u_hat, x, ARENA, cert)
    G, h = certificate_constraints(x, ARENA, cert)
    scaled = scale_to(u_hat, LIMIT)
    flat = peer.ravel()
    viol = float(np.max((G @ flat - h) / (1.0 + np.abs(h) + abs(G) @ np.abs(flat))))
    j_ours, j_peer = float(((ours.u - scaled) ** 2).sum()), float(((peer - scaled) ** 2).sum())
    tight = _tight(scaled, G, h)
    peer_status = _peer_status(scaled, G, h, peer)
    # the unicycle certificate: the look-ahead points, radius 0.12 + 0.05, then the map back with omega <= pi
    uni_peer = create_unicycle_barrier_certificate_with_boundary(barrier_gain=GAIN, safety_radius=UNI_RADIUS,
                                                                   projection_distance=PROJECTION)(dxu.T.copy(),
                                                                                                  poses.T.copy()).T
    look = np.full(len(x), PROJECTION)
    m = DiffDriveModel()
    pts = x + PROJECTION * np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    u_pts = m.centre_velocity(poses, look, np.ones(len(x)), dxu)  # l = v / |omega0| = 0.05
    filt = cc.certify(u_pts, pts, ARENA, cc.BarrierCertificate(UNI_RADIUS + PROJECTION, gamma=GAIN,
                                                               magnitude_limit=LIMIT))
    uni_ours = cc.near_identity(filt.u, poses[:, 2], PROJECTION, omega_max=np.pi)
    return Parity(len(x), float(np.abs(ours.u - peer).max()), viol,
                  (j_peer - j_ours) / max(float((scaled ** 2).sum()), 1e-300), peer_status,
                  (j_peer - j_ours) / (PEER_RELTOL * abs(j_ours - float((scaled ** 2).sum())) + PEER_ABSTOL),
                  float(np.abs(ours.u.ravel() - tight).max()), bool(np.abs(ours.u - scaled).max() > 1e-6),
                  float(np.abs(uni_ours[:, 0] - uni_peer[:, 0]).max()),
                  float(np.abs(uni_ours[:, 1] - uni_peer[:, 1]).max()), f"{ours.status}/{filt.status}")


def parity_table(rows: list[Parity] | pd.DataFrame) -> str:
    """The markdown summary of :func:`parity` over many states (its rows, or ``parity.csv`` read back)."""
    df = pd.DataFrame(rows)
    lines = [f"States compared: {len(df)} (N = {df.n.min()} to {df.n.max()} robots); a constraint was active in "
             f"{int(df.si_changed.sum())}. Our status: {', '.join(sorted(set(df.ours_status)))}.", "",
             "| quantity | largest | median |", "|---|---|---|"]
    for col, what in (("si_max_diff", "single integrator: max abs(u_ours - u_peer) (m/s)"),
                      ("si_peer_violation", "the peer's violation of its own constraints (relative)"),
                      ("si_peer_excess", "the peer's objective over the optimum, relative to abs(u_hat)^2"),
                      ("si_peer_gap", "the peer's objective gap over what its tolerances allow"),
                      ("si_tight_diff", "ours against a tight cvxopt solve: max abs(du) (m/s)"),
                      ("uni_v_diff", "unicycle: max abs(v_ours - v_peer) (m/s)"),
                      ("uni_omega_diff", "unicycle: max abs(omega_ours - omega_peer) (rad/s)")):
        lines.append(f"| {what} | {df[col].max():.3g} | {df[col].median():.3g} |")
    said = df.si_peer_status.value_counts()
    lines += ["", f"Peer states violating a constraint by more than 1e-7 (relative): "
              f"{int((df.si_peer_violation > 1e-7).sum())} of {len(df)}. What its solver said (its code never reads "
              f"it): " + ", ".join(f"{k} {v}" for k, v in said.items()) + "."]
    return "\n".join(lines) + "\n"


def _solvers() -> dict:
    """The QP solvers installed: name -> solve(P, q, G, h) returning (x, status)."""
    out = {}
    import clarabel

    def _clarabel(P, q, G, h):
        st = clarabel.DefaultSettings()
        st.verbose = False
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
        sol = clarabel.DefaultSolver(P, q, G, h, [clarabel.NonnegativeConeT(len(h))], st).solve()
        return np.asarray(sol.x), str(sol.status)

    out["clarabel"] = _clarabel
    try:
        import osqp

        def _osqp(P, q, G, h):
            m = osqp.OSQP()
            m.setup(P=P, q=q, A=G, l=np.full(len(h), -np.inf), u=h, verbose=False, eps_abs=1e-10, eps_rel=1e-10,
                    max_iter=20000, polishing=True)
            r = m.solve()
            return np.asarray(r.x), str(r.info.status)

        out["osqp"] = _osqp
    except ImportError:
        pass
    try:
        from cvxopt import matrix, solvers

        def _cvxopt(P, q, G, h):
            solvers.options.update(show_progress=False, abstol=1e-10, reltol=1e-10, feastol=1e-10, maxiters=200)
            r = solvers.qp(matrix(P.toarray()), matrix(q), matrix(G.toarray()), matrix(h))
            return np.asarray(r["x"]).ravel(), str(r["status"])

        out["cvxopt"] = _cvxopt
    except ImportError:
        pass
    try:
        import quadprog

        def _quadprog(P, q, G, h):
            return quadprog.solve_qp(P.toarray(), -q, -G.toarray().T, -h, 0)[0], "solved"

        out["quadprog"] = _quadprog
    except ImportError:
        pass
    return out


#: The row of :func:`solver_rows` for :func:`coverage_ctrl.certify` itself (rows built, solved, checked).
CERTIFY = "certify (Clarabel, checked)"


def solver_rows(ns: tuple[int, ...], states: int, seed: int = 0) -> list[dict]:
    """Each solver on ``states`` certificate QPs per N (robots random in the arena, 0.25 m apart, nominal Lloyd-like
    inputs of 0.2 m/s scale, the input box): the median time per solve and the largest distance from the most
    accurate answer (quadprog's active set where installed, else Clarabel's); then :func:`coverage_ctrl.certify` on
    the same states, which also builds the rows and checks its answer (the time a step of the controller pays)."""
    rng = np.random.default_rng(seed)
    solvers_ = _solvers()
    ref_name = "quadprog" if "quadprog" in solvers_ else "clarabel"
    rows = []
    for n in ns:
        times: dict[str, list[float]] = {k: [] for k in solvers_}
        diffs: dict[str, float] = dict.fromkeys(solvers_, 0.0)
        statuses: dict[str, set] = {k: set() for k in solvers_}
        for _ in range(states):
            sep = min(0.25, 0.6 * np.sqrt(ARENA.area / n))
            x = cc.random_points(ARENA, n, rng, margin=0.12, min_separation=sep)
            theta = rng.uniform(-np.pi, np.pi, n)
            e = np.column_stack([np.cos(theta), np.sin(theta)])
            box = cc.InputBox(e, np.full(n, 0.15), np.full(n, PROJECTION * 3.64))
            G, h = certificate_constraints(x, ARENA, cc.BarrierCertificate(UNI_RADIUS, gamma=GAIN), box,
                                           np.full(n, PROJECTION))
            q = -(rng.normal(size=(n, 2)) * 0.2).ravel()
            P = sp.identity(2 * n, format="csc")
            answers = {}
            for name, solve in solvers_.items():
                t0 = time.perf_counter()
                u, status = solve(P, q, G, h)
                times[name].append(time.perf_counter() - t0)
                answers[name], _ = u, statuses[name].add(status)
            # the path a user takes: certify() builds the rows, solves with Clarabel and checks (polishes) the answer
            t0 = time.perf_counter()
            out = cc.certify((-q).reshape(-1, 2), x, ARENA, cc.BarrierCertificate(UNI_RADIUS, gamma=GAIN), box,
                             np.full(n, PROJECTION))
            times.setdefault(CERTIFY, []).append(time.perf_counter() - t0)
            answers[CERTIFY] = out.u.ravel()
            statuses.setdefault(CERTIFY, set()).add(str(out.status))
            for name in answers:
                diffs[name] = max(diffs.get(name, 0.0), float(np.abs(answers[name] - answers[ref_name]).max()))
        for name in [*solvers_, CERTIFY]:
            rows.append({"solver": name, "N": n, "constraints": int(G.shape[0]),
                         "ms_per_solve": 1e3 * float(np.median(times[name])),
                         "ratio_to_clarabel": float(np.median(times[name]) / np.median(times["clarabel"])),
                         "max_diff_vs_" + "reference": diffs[name], "reference": ref_name,
                         "statuses": "/".join(sorted(statuses[name]))})
    return rows


def solver_table(df: pd.DataFrame) -> str:
    """The markdown table of :func:`solver_rows`."""
    lines = ["| solver | N | constraints | ms per solve (median) | / Clarabel | max abs(u - reference) | statuses |",
             "|---|---|---|---|---|---|---|"]
    for r in df.itertuples():
        lines.append(f"| {r.solver} | {r.N} | {r.constraints} | {r.ms_per_solve:.3g} | {r.ratio_to_clarabel:.3g} | "
                     f"{r.max_diff_vs_reference:.2g} ({r.reference}) | {r.statuses} |")
    return "\n".join(lines) + "\n"


def clustered(seed: int) -> cc.Scenario:
    """20 robots whose look-ahead points are on a 5 x 4 grid of 0.23 m (jittered by up to 3 mm) in the arena's
    lower-left corner, random headings: just inside the certificate's safe set (0.22 m apart, 0.11 m from the
    walls), so that the robots must spread out past each other."""
    base = cc.scenarios.robotarium(20, seed)
    rng = np.random.default_rng([seed, 23])
    grid = np.array([[i, j] for i in range(5) for j in range(4)], float) * 0.23 + [-1.47, -0.87]
    z = grid + rng.uniform(-0.003, 0.003, grid.shape)
    pose = cc.poses_from_centers(z, rng.uniform(-np.pi, np.pi, 20), base.v, base.omega0)
    return dataclasses.replace(base, pose0=pose, name=f"robotarium-clustered-seed{seed}")


def run_rows(seeds: int, ns: tuple[int, ...], duration: float = 60.0, clustered_seeds: int = 10) -> list[dict]:
    """The Robotarium scenario, ``seeds`` random starts per N, and ``clustered_seeds`` :func:`clustered` starts
    (N = 20, ``start = "clustered"``), each controller for ``duration`` s."""
    rows = []
    ctls = {"robotarium-lloyd": cc.RobotariumLloyd(), "robotarium-lloyd-bc": cc.RobotariumLloydBC(),
            "lloyd": cc.LloydIntegrator(1.0)}
    cases = [(n, "random", [cc.scenarios.robotarium(n, seed) for seed in range(seeds)]) for n in ns]
    cases.append((20, "clustered", [clustered(seed) for seed in range(clustered_seeds)]))
    for n, start, scen in cases:
        for name, ctl in ctls.items():
            for s, res in zip(scen, cc.simulate_batch(scen, ctl, duration=duration, progress=True), strict=True):
                close = C.closest_robots(res.pose[:, :, :2])
                r = s.safety_radius
                rows.append({"controller": name, "N": n, "start": start, "seed": int(s.name.rsplit("seed", 1)[1]),
                             "status": str(res.status.code), "H_final": float(res.H[-1]),
                             "closest": float(np.nanmin(close.distance)),
                             "samples_below_r": int(np.sum(close.distance < r)),
                             "min_slack": float(np.nanmin(res.min_slack)), "t_end": float(res.t[-1])})
    return rows


def runs_table(df: pd.DataFrame) -> str:
    """The markdown summary of :func:`run_rows`."""
    lines = ["| controller | N | starts | runs | completed | final H / robotarium-lloyd's (mean, max) | closest robots "
             "/ r (min over runs) | runs with a pair closer than r |", "|---|---|---|---|---|---|---|---|"]
    key = ["N", "start", "seed"]
    base = df[df.controller == "robotarium-lloyd"].set_index(key).H_final
    for (ctl, n, start), g in df.groupby(["controller", "N", "start"], sort=False):
        ratio = g.set_index(key).H_final / base
        lines.append(f"| {ctl} | {n} | {start} | {len(g)} | {int((g.status == 'completed').sum())} | "
                     f"{ratio.mean():.4f}, {ratio.max():.4f} | {g.closest.min() / 0.12:.3f} | "
                     f"{int((g.samples_below_r > 0).sum())} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 seeds, 60 states, few repeats")
    ap.add_argument("--out", type=Path, default=None, help="default reports/robotarium (quick: robotarium-quick)")
    ap.add_argument("--parity-only", type=int, default=None, metavar="STATES",
                    help="only the parity with the peer, on STATES states, into --out (the parity test runs this in a "
                         "process of its own: the peer's cvxopt loads its own OpenBLAS)")
    args = ap.parse_args(argv)
    if args.parity_only is not None:
        out = args.out or ROOT / "reports" / "robotarium-parity"
        out.mkdir(parents=True, exist_ok=True)
        write_csv(out / "parity.csv", pd.DataFrame([parity(s) for s in random_states(args.parity_only, seed=1)]))
        return
    out = args.out or ROOT / "reports" / ("robotarium-quick" if args.quick else "robotarium")
    out.mkdir(parents=True, exist_ok=True)
    try:
        import rps  # noqa: F401

        rows = [parity(s) for s in random_states(60 if args.quick else 250, seed=1)]
        write_csv(out / "parity.csv", pd.DataFrame(rows))
        write_text(out / "parity.md", parity_table(rows))
    except ImportError:
        print("robotarium-python-simulator (rps) is not installed: the parity part is skipped")
    sol = pd.DataFrame(solver_rows((6, 20, 100), 5 if args.quick else 30))
    write_csv(out / "qp_solvers.csv", sol)
    write_text(out / "qp_solvers.md", solver_table(sol))
    runs = pd.DataFrame(run_rows(3 if args.quick else 20, (6, 20), clustered_seeds=2 if args.quick else 10))
    write_csv(out / "runs.csv", runs)
    write_text(out / "runs.md", runs_table(runs))
    if not args.quick:  # the docs quote the full run
        for name, md in (("robotarium-solvers", "qp_solvers.md"), ("robotarium-parity", "parity.md"),
                         ("robotarium-runs", "runs.md")):
            if (out / md).exists():
                write_block(name, (out / md).read_text())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
