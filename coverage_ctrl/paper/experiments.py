"""The ledger's experiments: sliding modes, the barrier at a wall, sampling, large steps, which CVT.

Each function is deterministic and returns plain rows (lists of dicts) that the ledger renders
and :mod:`benchmarks.ledger` stores under ``reports/ledger/``. The fast ones run inside
``coverage-ctrl verify`` (:func:`fast_experiments`, about 20 s); the slow ones (small ``dt``,
long horizons, optimisation) run in ``nox -s ledger`` and are read back by
:func:`load_stored`.

Sliding modes of eq. (11) (Filippov). With ``sigma_k = <g_k, e^{j theta_k}>``, the law gives
``z_k' = -c_k s(sigma_k) e^{j theta_k}`` and ``theta_k' = w0_k + gamma_k sgn(w0_k) s(sigma_k)``,
``c_k = v_k gamma_k / abs(w0_k)``. On ``sigma_k = 0`` the admissible motions replace ``s`` by any
``lambda in [-1, 1]``; along them ``V' = -c lambda sigma = 0``. For one agent with the heading
``e = eps J g / abs(g)`` (``J`` the rotation by +90 degrees) and ``kappa = e^T (d^2V/dz^2) e / abs(g)``
the curvature of the level curve of ``V`` through ``z``, ``sigma' = 0`` needs
``lambda = -abs(w0) / (c kappa + gamma)`` for ``eps = sgn(w0)`` and ``lambda = abs(w0) / (c kappa - gamma)``
for ``eps = -sgn(w0)``; the sliding motion exists (``abs(lambda) <= 1``) and attracts iff
``c kappa >= abs(w0) - gamma`` (first orientation) or ``c kappa >= abs(w0) + gamma`` (second).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LEDGER_DIR",
    "ROBOT_LOG_OMEGA_UNIT",
    "ROBOT_LOG_REGION",
    "ROBOT_LOG_W_MAX",
    "SIMULATION_RUNS",
    "SLIDING_CASES",
    "barrier_wall",
    "check_v_critical_point",
    "cvt_saddle_example",
    "cvt_scenarios",
    "cvt_time",
    "fast_experiments",
    "large_dt",
    "level_curvature",
    "load_stored",
    "printed_error",
    "robot_log_audit",
    "sampling",
    "simulation_runs",
    "sliding_one_agent",
    "sliding_paper",
    "v_critical_point",
]

#: Where ``nox -s ledger`` stores the slow experiments (relative to the working directory).
LEDGER_DIR = Path("reports") / "ledger"

#: One agent in ``[0, 100]^2`` (``v = 5``, ``w0 = 0.5``, ``w_max = 1``) at ``abs(z - C) = r``:
#: ``(label, gamma, r, orientation)``; orientation +1 is ``e = sgn(w0) J g / abs(g)``.
SLIDING_CASES = (
    ("gamma = abs(w0), r = 10", 0.5, 10.0, 1),
    ("gamma = abs(w0), r = 10, opposite", 0.5, 10.0, -1),
    ("gamma = 0.4 abs(w0), r = 5", 0.2, 5.0, 1),
    ("gamma = 0.4 abs(w0), r = 10", 0.2, 10.0, 1),
)


def level_curvature(z: NDArray[np.float64], region: Any, k: int, e: NDArray[np.float64],
                    density: Any = None) -> tuple[float, NDArray[np.float64]]:
    """``(kappa, g_k)``: curvature ``e^T (d^2 V / dz_k^2) e / abs(g_k)`` of V's level curve through z_k
    along the unit tangent ``e``, by central differences of ``g_k`` (others fixed).

    Examples
    --------
    >>> from coverage_ctrl.simulation.scenarios import PAPER_REGION
    >>> kappa, g = level_curvature(np.array([[100.0, 100.0], [400.0, 300.0]]), PAPER_REGION, 0, np.array([1.0, 0.0]))
    >>> isinstance(kappa, float), g.shape, bool(np.isfinite(kappa))
    (True, (2,), True)
    """
    from ..control.blf import blf_gradient
    from ..geometry.tessellation import tessellate

    def g_at(zz: NDArray[np.float64]) -> NDArray[np.float64]:
        return blf_gradient(tessellate(zz, region, density), region).total()[k]

    h = 1e-4 * np.sqrt(region.area / len(z))
    zp, zm = z.copy(), z.copy()
    zp[k] += h * e
    zm[k] -= h * e
    hess_e = (g_at(zp) - g_at(zm)) / (2 * h)
    g = g_at(z)
    return float(np.dot(e, hess_e) / np.linalg.norm(g)), g


def _on_surface(z: NDArray[np.float64], region: Any, v: NDArray[np.float64], omega0: NDArray[np.float64],
                orientation: int, density: Any = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Headings with ``sigma_k = 0`` for every agent, ``e_k = orientation sgn(w0_k) J g_k / abs(g_k)``,
    and each agent's level-curve curvature ``kappa_k``."""
    from ..control.blf import blf_gradient
    from ..geometry.tessellation import tessellate

    g = blf_gradient(tessellate(z, region, density), region).total()
    gh = g / np.linalg.norm(g, axis=1)[:, None]
    e = orientation * np.sign(omega0)[:, None] * np.column_stack([-gh[:, 1], gh[:, 0]])
    kappa = np.array([level_curvature(z, region, k, e[k], density)[0] for k in range(len(z))])
    return np.arctan2(e[:, 1], e[:, 0]), kappa


def _sliding_row(scenario: Any, gamma: NDArray[np.float64], kappa: NDArray[np.float64], orientation: int,
                 dt: float, duration: float) -> dict[str, Any]:
    from ..control.controllers import BLFController
    from ..simulation.run import simulate

    res = simulate(scenario, BLFController(gamma=gamma), dt=dt, duration=duration)
    w0 = np.abs(scenario.omega0)
    c = scenario.v * gamma / w0
    need = w0 - gamma if orientation > 0 else w0 + gamma
    err = np.linalg.norm(res.z - res.centroid, axis=2).max(axis=1)
    ratio = float(res.V[-1] / res.V[0])
    return {"dt": dt, "duration": float(res.t[-1]), "c_kappa": float(np.min(c * kappa)),
            "threshold": float(np.max(need)), "predicted_sliding": bool(np.all(c * kappa >= need)),
            "V_ratio": ratio, "rate_per_s": float(-np.log(max(ratio, 1e-300)) / res.t[-1]),
            "err_start": float(err[0]), "err_min": float(err.min()), "err_max": float(err.max()),
            "err_end": float(err[-1]), "status": res.status.code.value}


def sliding_one_agent(dts: tuple[float, ...] = (0.04, 0.02, 0.01), duration: float = 4.0,
                      cases: tuple = SLIDING_CASES) -> list[dict[str, Any]]:
    """One agent started on its sliding surface (each of :data:`SLIDING_CASES`) at each ``dt``.

    Rows: ``case, gamma, r, orientation, dt, c_kappa, threshold, predicted_sliding, V_ratio``
    (``V(T) / V(0)``), ``rate_per_s`` (``-ln(V(T)/V(0)) / T``), ``err_*`` (``abs(z - C)``).

    Examples
    --------
    >>> rows = sliding_one_agent(dts=(0.04, 0.02), duration=0.2, cases=SLIDING_CASES[:1])
    >>> [r["dt"] for r in rows], rows[0]["case"], {r["predicted_sliding"] for r in rows} <= {True, False}
    ([0.04, 0.02], 'gamma = abs(w0), r = 10', True)
    """
    from ..control.dynamics import poses_from_centers
    from ..control.problem import Scenario
    from ..geometry.region import Region

    sq = Region.rectangle(0, 0, 100, 100)
    v, w0, w_max = np.array([5.0]), np.array([0.5]), np.array([1.0])
    rows = []
    for label, gamma, r, orient in cases:
        z = np.array([[50.0 + r, 50.0]])
        theta, kappa = _on_surface(z, sq, v, w0, orient)
        s = Scenario(sq, poses_from_centers(z, theta, v, w0), v, w0, w_max, name=f"sliding {label}")
        for dt in dts:
            rows.append({"case": label, "gamma": gamma, "r": r, "orientation": orient,
                         **_sliding_row(s, np.array([gamma]), kappa, orient, dt, duration)})
    return rows


def _paper_cvt() -> NDArray[np.float64]:
    from ..analysis.cvt import newton_cvt
    from ..geometry.tessellation import tessellate
    from ..simulation.scenarios import paper

    s = paper()
    z = np.array(s.z0)
    for _ in range(60):  # discrete Lloyd to get near, then Newton to the exact CVT
        z = np.array(tessellate(z, s.region).centroid)
    zs, _, ok = newton_cvt(z, s.region)
    if not ok:
        raise RuntimeError("Newton did not converge to the paper scenario's CVT")
    return zs


def sliding_paper(dts: tuple[float, ...] = (0.05, 0.01, 0.002), duration: float = 10.0,
                  offset: float = 10.0) -> list[dict[str, Any]]:
    """The paper scenario started ``offset`` from its CVT (each agent), every heading on its
    attractive sliding surface; rows as :func:`sliding_one_agent` (``c_kappa``: the smallest over
    agents, ``threshold``: the largest ``abs(w0) - gamma``).

    Examples
    --------
    >>> rows = sliding_paper(dts=(0.05,), duration=0.2)
    >>> len(rows), rows[0]["case"], rows[0]["dt"], rows[0]["r"]
    (1, 'paper, 10 from the CVT', 0.05, 10.0)
    """
    from ..control.controllers import BLFController
    from ..control.dynamics import poses_from_centers
    from ..control.problem import Scenario
    from ..simulation.scenarios import paper

    s = paper()
    zc = _paper_cvt()
    ang = np.array([0.3, 2.2, 4.1])
    z = zc + offset * np.column_stack([np.cos(ang), np.sin(ang)])
    theta, kappa = _on_surface(z, s.region, s.v, s.omega0, 1)
    s2 = Scenario(s.region, poses_from_centers(z, theta, s.v, s.omega0), s.v, s.omega0, s.w_max,
                  name="paper near its CVT, on the sliding surface")
    gamma = BLFController().gains(s.omega0, s.w_max)
    return [{"case": f"paper, {offset:g} from the CVT", "gamma": "eq. 16 bound", "r": offset, "orientation": 1,
             **_sliding_row(s2, gamma, kappa, 1, dt, duration)} for dt in dts]


def barrier_wall(slacks: tuple[float, ...] = (1e-2, 1e-4, 1e-6)) -> list[dict[str, Any]]:
    """A centre at its own centroid next to a wall: unit square, ``z_1 = (0.5, s)``, ``z_2 = (0.5, 3 s)``
    (so cell 1 is the strip ``0 <= y <= 2 s``), two more agents at ``(0.25, 0.7)``, ``(0.75, 0.7)``.

    Examples
    --------
    >>> rows = barrier_wall()
    >>> [r["slack"] for r in rows], all(r["V_1"] < 1e-6 for r in rows)   # V_1 does not blow up
    ([0.01, 0.0001, 1e-06], True)
    """
    from ..control.blf import blf_values
    from ..geometry.region import Region
    from ..geometry.tessellation import tessellate

    sq = Region.rectangle(0, 0, 1, 1)
    rows = []
    for s in slacks:
        z = np.array([[0.5, s], [0.5, 3 * s], [0.25, 0.7], [0.75, 0.7]])
        t = tessellate(z, sq)
        vk = blf_values(t, sq)
        rows.append({"slack": s, "err_1": float(np.linalg.norm(z[0] - t.centroid[0])), "V_1": float(vk[0]),
                     "V": float(vk.sum())})
    return rows


def printed_error() -> float:
    """Relative error of the printed appendix gradient against finite differences, fixed 4-agent case.

    Examples
    --------
    >>> round(printed_error(), 2)
    0.65
    """
    from ..analysis import checks
    from ..control.blf import blf_gradient
    from ..geometry.tessellation import tessellate
    from ..simulation.scenarios import PAPER_REGION

    z = np.array([[100.0, 100.0], [400.0, 300.0], [200.0, 450.0], [250.0, 150.0]])
    fd = checks.fd_blf_gradient(z, PAPER_REGION)
    t = tessellate(z, PAPER_REGION)
    return float(checks.compare(blf_gradient(t, variant="printed").to_dense(), fd).error)


def cvt_saddle_example() -> dict[str, Any]:
    """Two agents on the unit square's diagonal CVT: V = 0 there, yet it is a saddle of H.

    Examples
    --------
    >>> ex = cvt_saddle_example()
    >>> ex["kind"], ex["negative_modes"], bool(abs(ex["V"]) < 1e-12), round(ex["H"], 9), round(ex["H_min"], 9)
    ('saddle CVT', 1, True, 0.111111111, 0.104166667)
    """
    from ..analysis.cvt import classify_state
    from ..control.blf import blf_values
    from ..geometry.region import Region
    from ..geometry.tessellation import tessellate

    sq = Region.rectangle(0, 0, 1, 1)
    rep = classify_state([(1 / 3, 2 / 3), (2 / 3, 1 / 3)], sq)
    vert = classify_state([(0.25, 0.5), (0.75, 0.5)], sq)
    return {"kind": rep.kind, "negative_modes": rep.negative_modes, "min_eig": float(rep.eigenvalues[0]),
            "V": float(blf_values(tessellate(rep.z, sq), sq).sum()), "H": rep.H, "H_min": vert.H,
            "min_kind": vert.kind}


def sampling(duration: float = 100.0) -> dict[str, dict[str, float]]:
    """Per-step V rises on the paper scenario, sign against the authors' sigmoid (eps = 2).

    Examples
    --------
    >>> out = sampling(duration=0.5)
    >>> sorted(out), sorted(out["sign"])
    (['sigmoid', 'sign'], ['V0', 'V_end', 'allowance_ratio', 'max_rise', 'rise_fraction', 'u_zero_fraction_agent1'])
    """
    from ..control.controllers import BLFController
    from ..simulation.run import simulate
    from ..simulation.scenarios import paper

    out = {}
    for label, ctl in (("sign", BLFController()), ("sigmoid", BLFController(switching="sigmoid", eps=2.0))):
        r = simulate(paper(), ctl, duration=duration)
        d = np.diff(r.V)
        rem = d - r.V_dot[:-1] * r.dt
        out[label] = {"rise_fraction": float(np.mean(d > 0)), "max_rise": float(d.max()),
                      "allowance_ratio": float(np.max(rem / np.maximum(np.diff(r.V_tol), 1e-300))),
                      "V0": float(r.V[0]), "V_end": float(r.V[-1]),
                      "u_zero_fraction_agent1": float(np.mean(np.abs(r.u[:, 0]) < 1e-12))}
    return out


def large_dt(dts: tuple[float, ...] = (0.05, 0.5, 1.0, 2.0, 4.0, 8.0), duration: float = 400.0) -> list[dict[str, Any]]:
    """The paper scenario with ever larger sampling periods: when does the constraint break?

    Examples
    --------
    >>> rows = large_dt(dts=(0.5,), duration=2.0)
    >>> rows[0]["dt"], rows[0]["status"], rows[0]["message"]
    (0.5, 'completed', 'completed: ran 4 steps of dt=0.5 s')
    """
    from ..analysis.metrics import cvt_quality
    from ..control.controllers import BLFController
    from ..simulation.run import simulate
    from ..simulation.scenarios import paper

    s = paper()
    speed = float(np.max(s.v * (1.0 + s.w_max / np.abs(s.omega0))))
    safe = 0.01 * s.region.inradius / speed  # properties.safe_dt
    rows = []
    for dt in dts:
        r = simulate(s, BLFController(), dt=dt, duration=duration)
        q = cvt_quality(r) if r.ok else {"cvt_class": "-", "residual_over_cell": float("nan")}
        err = np.linalg.norm(r.z[-1] - r.centroid[-1], axis=1) if r.ok else np.full(s.n, np.nan)
        rows.append({"dt": dt, "dt_over_safe": dt / safe, "status": r.status.code.value,
                     "min_slack": float(np.nanmin(r.min_slack)), "message": str(r.status),
                     "final_err_max": float(np.max(err)), "chatter_step": float(np.max(
                         dt * (s.w_max - np.abs(s.omega0)) * s.v / np.abs(s.omega0))), **q})
    return rows


def cvt_time(n: int = 100, seed: int = 0, dt: float = 0.05, duration: float = 60.0,
             record_every: int = 10) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """H / best-known H against t for Lloyd, BLF-sign, BLF-sigmoid, naive clip and V-descent on
    ``swarm(n, seed)``; returns ``(curves, finals)``: curve samples and each run's final classification.

    The default is the issue's 100-agent swarm (about 25 s on one core for the five runs, 60 s each).

    Examples
    --------
    >>> curves, finals = cvt_time(n=2, duration=0.2, record_every=1)
    >>> [f["controller"] for f in finals]
    ['lloyd', 'blf-sign', 'blf-sigmoid', 'naive-clip', 'v-descent']
    >>> len(curves), all(c["H_over_best"] >= 1 - 1e-9 for c in curves)   # 5 runs of 5 samples
    (25, True)
    """
    from ..analysis.cvt import VDescentIntegrator
    from ..analysis.metrics import best_known_cost, cvt_quality
    from ..simulation.registry import build_controller
    from ..simulation.run import simulate
    from ..simulation.scenarios import swarm

    s = swarm(n, seed)
    best = best_known_cost(s.region, s.n, s.density, restarts=20, seed=seed)
    ctls = {name: build_controller(name, 1.0, s, dt) for name in ("lloyd", "blf-sign", "blf-sigmoid", "naive-clip")}
    ctls["v-descent"] = VDescentIntegrator(gain=25.0, max_speed=float(np.max(s.v)))
    curves, finals = [], []
    for name, ctl in ctls.items():
        r = simulate(s, ctl, dt=dt, duration=duration, record_every=record_every)
        ok = np.isfinite(r.H)
        curves.extend({"controller": name, "t": float(t), "H_over_best": float(h / best)}
                      for t, h in zip(r.t[ok], r.H[ok], strict=True))
        q = cvt_quality(r)
        finals.append({"controller": name, "scenario": s.name, "status": r.status.code.value,
                       "final_H_over_best": float(r.H[ok][-1] / best), "cvt_H_over_best": q["cvt_H"] / best, **q})
    return curves, finals


def v_critical_point(duration: float = 400.0, dt: float = 0.05) -> dict[str, Any]:
    """A critical point of V that is not a CVT, near where the paper run ends.

    Runs the paper scenario (BLF, sign) for ``duration``, then minimises V from the final virtual
    centres (BFGS with the analytic gradient). Returns the point (``z``, flattened), V there,
    ``abs(g)`` analytic and by finite differences, ``max abs(z - C)``, the distance from the run's final
    state, and the smallest eigenvalue of V's Hessian (finite differences of g). At such a point
    ``g_k = 0`` for every k, so ``u = w0`` and ``z' = 0``: an equilibrium of the closed loop.

    Examples
    --------
    A one-second run is enough to show the returned fields (the minimisation then finds the
    CVT itself, where ``V = 0``):

    >>> c = v_critical_point(duration=1.0)
    >>> len(c["z"]), bool(c["V"] < 1e-12 * c["V_run_end"]), bool(c["grad_norm"] < 1e-9)
    (6, True, True)
    """
    from scipy.optimize import minimize

    from ..control.blf import blf_gradient, blf_values
    from ..control.controllers import BLFController
    from ..geometry.tessellation import tessellate
    from ..simulation.run import simulate
    from ..simulation.scenarios import paper

    s = paper()
    r = simulate(s, BLFController(), dt=dt, duration=duration, record_every=100)
    z0 = np.array(r.z[-1])
    n = s.n

    def f(p: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        t = tessellate(p.reshape(n, 2), s.region)
        return float(blf_values(t, s.region).sum()), blf_gradient(t, s.region).total().ravel()

    opt = minimize(f, z0.ravel(), jac=True, method="BFGS", options={"gtol": 1e-12, "maxiter": 5000})
    return {"z": opt.x.tolist(), "V_run_end": float(r.V[-1]), **check_v_critical_point(opt.x.reshape(n, 2)),
            "distance_from_run_end": float(np.max(np.linalg.norm(opt.x.reshape(n, 2) - z0, axis=1)))}


def check_v_critical_point(z: NDArray[np.float64]) -> dict[str, float]:
    """V, ``abs(g)`` (analytic and by finite differences), ``max abs(z - C)`` and the smallest eigenvalue
    of V's Hessian at ``z`` in the paper's region (fast: a few dozen tessellations).

    Examples
    --------
    >>> c = check_v_critical_point(np.array([[100.0, 100.0], [300.0, 300.0], [500.0, 300.0]]))
    >>> sorted(c)
    ['V', 'err_max', 'grad_norm', 'grad_norm_fd', 'hess_max_eig', 'hess_min_eig']
    >>> bool(abs(c["grad_norm"] - c["grad_norm_fd"]) < 1e-6 * c["grad_norm"])   # analytic = finite differences
    True
    """
    from ..analysis import checks
    from ..control.blf import blf_gradient, blf_values
    from ..geometry.tessellation import tessellate
    from ..simulation.scenarios import PAPER_REGION

    z = np.asarray(z, dtype=float).reshape(-1, 2)
    n = len(z)
    t = tessellate(z, PAPER_REGION)
    g = blf_gradient(t, PAPER_REGION).total()
    g_fd = checks.fd_blf_gradient(z, PAPER_REGION).sum(axis=0)
    h = 1e-3
    hess = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        zp, zm = z.copy().ravel(), z.copy().ravel()
        zp[j] += h
        zm[j] -= h
        gp = blf_gradient(tessellate(zp.reshape(n, 2), PAPER_REGION), PAPER_REGION).total().ravel()
        gm = blf_gradient(tessellate(zm.reshape(n, 2), PAPER_REGION), PAPER_REGION).total().ravel()
        hess[:, j] = (gp - gm) / (2 * h)
    eig = np.linalg.eigvalsh(0.5 * (hess + hess.T))
    return {"V": float(blf_values(t, PAPER_REGION).sum()), "grad_norm": float(np.linalg.norm(g)),
            "grad_norm_fd": float(np.linalg.norm(g_fd)),
            "err_max": float(np.max(np.linalg.norm(z - t.centroid, axis=1))),
            "hess_min_eig": float(eig[0]), "hess_max_eig": float(eig[-1])}


def cvt_scenarios(dt: float = 0.05) -> list[dict[str, Any]]:
    """BLF (sign) on the authors' lab and sim6 settings (seed 0) over their horizons (sim6: 150 s),
    each final state classified; rows as the ``finals`` of :func:`cvt_time`.

    Examples
    --------
    At a coarse step (about 15 s; the ledger's own runs use ``dt = 0.05``):

    >>> rows = cvt_scenarios(dt=0.5)
    >>> [(r["scenario"], r["controller"]) for r in rows]
    [('lab-seed0', 'blf-sign'), ('sim6-seed0', 'blf-sign')]
    >>> sorted(rows[0])
    ['controller', 'cvt_H', 'cvt_H_over_best', 'cvt_class', 'cvt_message', 'cvt_min_eig', 'cvt_negative_modes',
     'final_H_over_best', 'residual_over_cell', 'scenario', 'status']
    """
    from ..analysis.metrics import best_known_cost, cvt_quality
    from ..control.controllers import BLFController
    from ..simulation.run import simulate
    from ..simulation.scenarios import lab, sim6

    rows = []
    for s, horizon in ((lab(0), 120.0), (sim6(0), 150.0)):
        best = best_known_cost(s.region, s.n, s.density, restarts=20, seed=0)
        r = simulate(s, BLFController(), dt=dt, duration=horizon, record_every=20)
        q = cvt_quality(r)
        rows.append({"controller": "blf-sign", "scenario": s.name, "status": r.status.code.value,
                     "final_H_over_best": float(r.H[-1] / best), "cvt_H_over_best": q["cvt_H"] / best, **q})
    return rows


#: The runs the docs' "What the runs show" table quotes: ``(scenario, seed, controller, duration)``;
#: every run uses the scenario's own ``dt``.
SIMULATION_RUNS = (
    ("paper", 0, "blf-sign", 400.0),
    ("sim6", 0, "blf-sign", 150.0), ("sim6", 1, "blf-sign", 150.0), ("sim6", 2, "blf-sign", 150.0),
    ("sim6", 0, "blf-sigmoid", 150.0), ("sim6", 1, "blf-sigmoid", 150.0), ("sim6", 2, "blf-sigmoid", 150.0),
    ("paper", 0, "naive-clip(0.01)", 60.0),
)


def _simulation_controller(name: str) -> Any:
    from ..control.controllers import BLFController, NaiveClip

    if name == "blf-sign":
        return BLFController()
    if name == "blf-sigmoid":
        return BLFController(switching="sigmoid", eps=2.0)
    if name == "naive-clip(0.01)":
        return NaiveClip(0.01)
    raise ValueError(f"unknown controller {name!r}")


def simulation_runs(runs: tuple[tuple[str, int, str, float], ...] = SIMULATION_RUNS) -> list[dict[str, Any]]:
    """The docs' headline runs (:data:`SIMULATION_RUNS`), one row each.

    Columns: the run (``scenario``, ``controller``, ``dt``, ``duration``), how it ended (``status``,
    ``t_end``), ``V0`` and ``V_end``, ``max_u_over_w_max``, ``min_slack``, the final ``abs(z_k - C_k)``
    of every agent (``final_err``, space-separated; empty if the run did not complete) and its maximum,
    the chattering step ``dt gamma v / abs(w0)`` (largest over agents), the share of steps at which V
    rose, the largest rise of ``V - V_tol`` over ``V0`` (``<= 0``: the derived allowance covers every
    step) and the largest step remainder over its allowance (``allowance_ratio``).

    Examples
    --------
    >>> rows = simulation_runs(runs=(("paper", 0, "blf-sign", 1.0),))
    >>> r = rows[0]
    >>> r["scenario"], r["controller"], r["status"], bool(r["max_u_over_w_max"] <= 1 + 1e-12)
    ('paper', 'blf-sign', 'completed', True)
    """
    from ..simulation import scenarios
    from ..simulation.run import simulate

    rows = []
    for scen, seed, name, duration in runs:
        s = scenarios.paper() if scen == "paper" else getattr(scenarios, scen)(seed)
        r = simulate(s, _simulation_controller(name), duration=duration)
        ok = np.isfinite(r.V)
        V = r.V[ok]
        d = np.diff(V)
        rem = d - r.V_dot[ok][:-1] * r.dt
        err = np.linalg.norm(r.z[-1] - r.centroid[-1], axis=1) if r.ok else np.full(s.n, np.nan)
        rows.append({
            "scenario": s.name, "controller": name, "dt": r.dt, "duration": duration, "status": r.status.code.value,
            "t_end": float(r.status.time) if not r.ok else float(r.t[-1]),
            "V0": float(V[0]), "V_end": float(V[-1]),
            "max_u_over_w_max": float(np.nanmax(np.abs(r.u) / s.w_max)),
            "min_slack": float(np.nanmin(r.min_slack)),
            "final_err": " ".join(f"{e:.17g}" for e in err) if r.ok else "",
            "final_err_max": float(np.max(err)),
            "chatter_step": float(np.max(r.dt * (s.w_max - np.abs(s.omega0)) * s.v / np.abs(s.omega0))),
            "rise_fraction": float(np.mean(d > 0)),
            "W_max_rise_over_V0": float(np.max(np.diff(V - r.V_tol[ok])) / V[0]),
            "allowance_ratio": float(np.max(rem / np.maximum(np.diff(r.V_tol[ok]), 1e-300))),
        })
    return rows


#: The authors' robot log as the docs' ``audit`` example reads it: the arena, the unit of
#: ``W`` and the turn-rate bound (rad/s).
ROBOT_LOG_REGION = (20.0, 20.0, 4000.0, 2800.0)
ROBOT_LOG_OMEGA_UNIT = "deg/s"
ROBOT_LOG_W_MAX = 1.6


def robot_log_audit(path: str | Path) -> dict[str, Any]:
    """The audit of the authors' robot log at ``path`` (``coverage-ctrl audit`` with
    :data:`ROBOT_LOG_REGION`, :data:`ROBOT_LOG_OMEGA_UNIT`, :data:`ROBOT_LOG_W_MAX`) as one row:
    frames (in the log, checked), centroid error (median over all, per-robot medians' range, max),
    the largest ``abs(W)`` (log unit and rad/s), the smallest slack, and V's rises between frames
    (:meth:`~coverage_ctrl.analysis.audit.AuditReport.v_rises`).

    Examples
    --------
    A half-second simulation of the lab, written in the robots' format (mm, deg/s):

    >>> import tempfile
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> from coverage_ctrl.analysis.audit import write_robot_log
    >>> res = simulate(scenarios.lab(1), BLFController(switching="sigmoid", eps=2.0), duration=0.5)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     row = robot_log_audit(write_robot_log(res, f"{d}/run.log"))
    >>> row["frames"], row["frames_checked"], row["robots"], row["verdict"], row["omega_unit"]
    (11, 11, 6, 'PASS', 'deg/s')
    """
    from ..analysis.audit import audit_log, read_robot_log
    from ..geometry.region import Region

    rep = audit_log(read_robot_log(path), Region.rectangle(*ROBOT_LOG_REGION), omega_unit=ROBOT_LOG_OMEGA_UNIT,
                    w_max=ROBOT_LOG_W_MAX)
    s = rep.summary
    return {"frames": rep.log.n_frames, "frames_checked": rep.frames_checked, "robots": len(s),
            "centroid_err_median": float(rep.frames.centroid_err.median()),
            "centroid_err_robot_median_min": float(s.centroid_err_median.min()),
            "centroid_err_robot_median_max": float(s.centroid_err_median.max()),
            "centroid_err_max": float(s.centroid_err_max.max()),
            "u_max_log_unit": float(s.u_max.max()), "omega_unit": ROBOT_LOG_OMEGA_UNIT,
            "u_max_rad_s": float(s.u_max_rad_s.max()), "w_max_rad_s": ROBOT_LOG_W_MAX,
            "min_slack": float(s.min_slack.min()), "verdict": str(rep.verdict), **rep.v_rises()}


def fast_experiments() -> dict[str, Any]:
    """The evidence computed inside ``coverage-ctrl verify`` (about 20 s on one core).

    Examples
    --------
    >>> found = fast_experiments()
    >>> sorted(found)
    ['barrier_wall', 'cvt_saddle', 'printed_error', 'sliding']
    """
    return {"sliding": sliding_one_agent(), "barrier_wall": barrier_wall(), "printed_error": printed_error(),
            "cvt_saddle": cvt_saddle_example()}


#: The slow experiments' files under :data:`LEDGER_DIR` (written by ``nox -s ledger``).
STORED = ("sliding_slow", "sliding_paper", "barrier_min", "barrier_growth", "sampling", "large_dt", "cvt_time",
          "cvt_final", "basin",
          "v_critical", "simulation_runs", "robot_log")


def load_stored(folder: str | Path | None = None) -> dict[str, Any]:
    """The slow experiments' tables (pandas DataFrames) found in ``folder``; missing ones are absent.

    Default: :data:`LEDGER_DIR` under the working directory if it exists, else under the checkout
    this package was installed from (editable installs).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     empty = load_stored(d)
    ...     _ = (Path(d) / "large_dt.csv").write_text("dt,status\\n0.5,completed\\n")
    ...     one = load_stored(d)
    >>> empty, sorted(one), one["large_dt"].status.tolist()
    ({}, ['large_dt'], ['completed'])
    """
    import pandas as pd

    if folder is None:
        folder = LEDGER_DIR if LEDGER_DIR.exists() else Path(__file__).resolve().parents[2] / LEDGER_DIR
    folder = Path(folder)
    out: dict[str, Any] = {}
    for name in STORED:
        f = folder / f"{name}.csv"
        if f.exists():
            out[name] = pd.read_csv(f)
    return out
