"""Figures and tables drawn from simulation results (reporting only reads results).

Every ``*_figure`` function returns ``(figure, table)``: the matplotlib figure and the
tidy :class:`pandas.DataFrame` it was drawn from, so that each PNG can ship with its
CSV. :func:`write_paper_figures` writes the paper's Figures 1-4.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._common.atomic import write_csv, write_figure
from ..geometry.moving import density_at
from ..geometry.tessellation import tessellate
from ..simulation.run import SimulationResult

__all__ = [
    "PAPER_FIGURES",
    "audit_blf_figure",
    "audit_centroid_error_figure",
    "blf_figure",
    "cvt_figure",
    "inputs_figure",
    "robots_figure",
    "tracking_frames_figure",
    "trajectories_figure",
    "write_paper_figures",
]


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _agent_label(k: int, res: SimulationResult) -> str:
    s = res.scenario
    return f"agent {k + 1} (v={s.v[k]:g}, w0={s.omega0[k]:+g})"


def _region_outline(ax: Any, res: SimulationResult) -> None:
    v = res.scenario.region.vertices
    closed = np.vstack([v, v[:1]])
    ax.plot(closed[:, 0], closed[:, 1], "k-", lw=1.5, label="region")
    ax.set_aspect("equal")


def blf_figure(res: SimulationResult):
    """Figure 1: the BLF ``V`` and every ``V_k`` against time (log scale).

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)
    >>> fig, table = blf_figure(res)
    >>> list(table.columns), len(table) == len(res.t)
    (['t', 'V', 'V_1', 'V_2', 'V_3'], True)
    >>> bool(np.allclose(table.V, table[["V_1", "V_2", "V_3"]].sum(axis=1)))
    True
    >>> plt.close(fig)
    """
    import pandas as pd

    plt = _plt()
    table = pd.DataFrame({"t": res.t, "V": res.V, **{f"V_{k + 1}": res.V_k[:, k] for k in range(res.n)}})
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(res.t, res.V, "k-", lw=2, label="V (sum)")
    for k in range(res.n):
        ax.semilogy(res.t, res.V_k[:, k], lw=1, label=f"V_{k + 1}: {_agent_label(k, res)}")
    ax.set(xlabel="t [s]", ylabel="BLF value", title=f"Fig. 1: BLF V and V_k ({res.controller})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig, table


def cvt_figure(res: SimulationResult, sample: int = -1):
    """Figure 2: the Voronoi tessellation at ``sample`` (default: the last valid one).

    Parameters
    ----------
    res : SimulationResult
        The run.
    sample : int, optional
        Index among the samples with a valid tessellation (negative from the end).

    Examples
    --------
    One row per cell vertex, with the cell's centre and centroid:

    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)
    >>> fig, table = cvt_figure(res, sample=0)
    >>> sorted(set(table.agent)), bool(np.allclose(table.groupby("agent").c_x.first(), res.centroid[0, :, 0]))
    ([1, 2, 3], True)
    >>> plt.close(fig)
    """
    import pandas as pd

    plt = _plt()
    valid = np.flatnonzero(np.isfinite(res.centroid[:, 0, 0]))
    i = int(valid[sample])
    tess = tessellate(res.z[i], res.scenario.region, density_at(res.scenario.density, float(res.t[i])))
    rows = []
    for k, cell in enumerate(tess.cells):
        for j, (x, y) in enumerate(cell):
            rows.append({"agent": k + 1, "vertex": j, "x": x, "y": y,
                         "z_x": res.z[i, k, 0], "z_y": res.z[i, k, 1],
                         "c_x": tess.centroid[k, 0], "c_y": tess.centroid[k, 1]})
    table = pd.DataFrame(rows)
    fig, ax = plt.subplots(figsize=(6, 5))
    _region_outline(ax, res)
    for k, cell in enumerate(tess.cells):
        closed = np.vstack([cell, cell[:1]])
        ax.fill(closed[:, 0], closed[:, 1], alpha=0.15, color=f"C{k % 10}")
        ax.plot(closed[:, 0], closed[:, 1], "-", color="0.4", lw=0.8)
    ax.plot(res.z[i, :, 0], res.z[i, :, 1], "o", color="C3", label="virtual centres z_k")
    ax.plot(tess.centroid[:, 0], tess.centroid[:, 1], "x", color="k", ms=8, label="centroids C_k")
    ax.set(title=f"Fig. 2: Voronoi tessellation at t = {res.t[i]:.1f} s", xlabel="x", ylabel="y")
    ax.legend(fontsize=8, loc="best")
    return fig, table


def trajectories_figure(res: SimulationResult):
    """Figure 3: virtual-centre trajectories with the region's boundary.

    Parameters
    ----------
    res : SimulationResult
        The run.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)
    >>> fig, table = trajectories_figure(res)
    >>> table.shape, list(table.columns)
    ((63, 4), ['t', 'agent', 'z_x', 'z_y'])
    >>> plt.close(fig)
    """
    import pandas as pd

    plt = _plt()
    T, N = res.z.shape[:2]
    table = pd.DataFrame({"t": np.repeat(res.t, N), "agent": np.tile(np.arange(1, N + 1), T),
                          "z_x": res.z[:, :, 0].ravel(), "z_y": res.z[:, :, 1].ravel()})
    fig, ax = plt.subplots(figsize=(6, 5))
    _region_outline(ax, res)
    for k in range(N):
        ax.plot(res.z[:, k, 0], res.z[:, k, 1], "-", lw=1, color=f"C{k % 10}", label=_agent_label(k, res))
        ax.plot(*res.z[0, k], "o", color=f"C{k % 10}", mfc="none")
        ax.plot(*res.z[-1, k], "o", color=f"C{k % 10}")
    ax.set(title="Fig. 3: virtual-centre trajectories (open: start, filled: end)", xlabel="x", ylabel="y")
    ax.legend(fontsize=8, loc="best")
    return fig, table


def robots_figure(results: list[SimulationResult]):
    """The robots' paths (their positions, solid) and their centres' (thin), one panel per run, with the closest
    approach of two robots marked and given over the scenario's safety radius.

    Parameters
    ----------
    results : list of SimulationResult
        Runs to draw side by side (e.g. one start under several controllers).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import RobotariumLloyd, scenarios, simulate
    >>> res = simulate(scenarios.robotarium(4, seed=0), RobotariumLloyd(), duration=1.0)
    >>> fig, table = robots_figure([res])
    >>> sorted(table.columns), len(table) == len(res.t) * 4
    (['agent', 'controller', 'p_x', 'p_y', 't', 'z_x', 'z_y'], True)
    >>> plt.close(fig)
    """
    import pandas as pd

    from ..analysis.claims import closest_robots

    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 4.4), squeeze=False)
    tables = []
    for ax, res in zip(axes[0], results, strict=True):
        T, N = res.z.shape[:2]
        tables.append(pd.DataFrame({"controller": res.controller, "t": np.repeat(res.t, N),
                                    "agent": np.tile(np.arange(1, N + 1), T), "p_x": res.pose[:, :, 0].ravel(),
                                    "p_y": res.pose[:, :, 1].ravel(), "z_x": res.z[:, :, 0].ravel(),
                                    "z_y": res.z[:, :, 1].ravel()}))
        _region_outline(ax, res)
        for k in range(N):
            c = f"C{k % 10}"
            ax.plot(res.pose[:, k, 0], res.pose[:, k, 1], "-", lw=1, color=c)
            ax.plot(res.z[:, k, 0], res.z[:, k, 1], "-", lw=0.4, color=c, alpha=0.6)
            ax.plot(*res.pose[0, k, :2], "o", color=c, mfc="none", ms=4)
            ax.plot(*res.pose[-1, k, :2], "o", color=c, ms=4)
        title = f"{res.controller}: {res.status.code}"
        if N > 1:
            close = closest_robots(res.pose[:, :, :2])
            if np.isfinite(close.distance).any():
                i = int(np.nanargmin(close.distance))
                a, b = res.pose[i, close.first[i], :2], res.pose[i, close.second[i], :2]
                ax.plot([a[0], b[0]], [a[1], b[1]], "r-", lw=2, label="closest robots")
                r = res.scenario.safety_radius
                rel = f" = {close.distance[i] / r:.2f} r" if r > 0 else ""
                title += f"\nclosest {close.distance[i]:.3g}{rel} at t = {res.t[i]:.3g} s"
        ax.set(title=title, xlabel="x", ylabel="y")
        ax.title.set_fontsize(9)
    fig.suptitle("robots (solid; open: start, filled: end) and their centres (thin)", fontsize=9)
    fig.tight_layout()
    return fig, pd.concat(tables, ignore_index=True)


#: :func:`tracking_frames_figure`: the density is drawn on a grid of this many points along the longer side.
FRAME_GRID = 60


def tracking_frames_figure(results: list[SimulationResult], frames: int = 5):
    """A strip of frames of each run following its density: at ``frames`` recorded times from the start to the
    end, the density of that time (shaded), the cells (thin), the centres (dots) and their centroids (crosses),
    with ``max_k |z_k - C_k| / D`` in each frame's title; one row per run.

    Parameters
    ----------
    results : list of SimulationResult
        Runs to draw one above the other (e.g. one start under several controllers); each needs at least one
        recorded sample with finite centres.
    frames : int, optional
        Frames per run, >= 1 (default 5); a run with fewer finite samples shows each once.

    Raises
    ------
    ValueError
        No runs, ``frames`` not an integer >= 1, or a run with no finite sample.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import LloydIntegrator, TVDCentralised, scenarios, simulate
    >>> s = scenarios.moving_gaussian()
    >>> runs = [simulate(s, c, duration=1.0) for c in (TVDCentralised(), LloydIntegrator(1.0))]
    >>> fig, table = tracking_frames_figure(runs, frames=3)
    >>> sorted(table.columns), len(table) == 2 * 3 * s.n, len(fig.axes)
    (['agent', 'c_x', 'c_y', 'controller', 'error_over_diameter', 't', 'z_x', 'z_y'], True, 6)
    >>> plt.close(fig)
    """
    import pandas as pd

    from .._common.validation import is_integer

    if not results:
        raise ValueError("results must hold at least one run; got none")
    if not (is_integer(frames) and frames >= 1):
        raise ValueError(f"frames must be an integer >= 1; got {frames!r}")
    plt = _plt()
    fig, axes = plt.subplots(len(results), frames, figsize=(2.6 * frames, 2.4 * len(results)), squeeze=False)
    rows = []
    for r, res in enumerate(results):
        valid = np.flatnonzero(np.isfinite(res.z).all(axis=(1, 2)) & np.isfinite(res.centroid).all(axis=(1, 2)))
        if not valid.size:
            raise ValueError(f"results[{r}] ({res.controller}) recorded no sample with finite centres")
        s = res.scenario
        lo, hi = s.region.vertices.min(0), s.region.vertices.max(0)
        side = (hi - lo) / float((hi - lo).max())
        gx, gy = (np.linspace(lo[a], hi[a], max(2, int(FRAME_GRID * side[a]))) for a in (0, 1))
        X, Y = np.meshgrid(gx, gy)
        q = np.column_stack([X.ravel(), Y.ravel()])
        inside = s.region.contains(q)
        picks = valid[np.unique(np.linspace(0, len(valid) - 1, frames).round().astype(int))]
        for j, ax in enumerate(axes[r]):
            if j >= len(picks):
                ax.set_axis_off()
                continue
            i = int(picks[j])
            t = float(res.t[i])
            density = density_at(s.density, t)
            phi = np.where(inside, np.asarray(density(q), dtype=float), np.nan).reshape(X.shape)
            ax.pcolormesh(X, Y, phi, shading="auto", cmap="Greys", alpha=0.6)
            _region_outline(ax, res)
            for cell in tessellate(res.z[i], s.region, density).cells:
                closed = np.vstack([cell, cell[:1]])
                ax.plot(closed[:, 0], closed[:, 1], "-", lw=0.5, color="0.3")
            err = np.linalg.norm(res.z[i] - res.centroid[i], axis=1) / s.region.diameter
            ax.plot(res.z[i, :, 0], res.z[i, :, 1], "o", ms=3, color="C0")
            ax.plot(res.centroid[i, :, 0], res.centroid[i, :, 1], "x", ms=4, color="C3")
            ax.set_title(f"{res.controller}, t = {t:.3g} s\nmax |z - C| / D = {err.max():.2g}", fontsize=7)
            ax.set_xticks([])
            ax.set_yticks([])
            rows.append(pd.DataFrame({"controller": res.controller, "t": t, "agent": np.arange(1, s.n + 1),
                                      "z_x": res.z[i, :, 0], "z_y": res.z[i, :, 1], "c_x": res.centroid[i, :, 0],
                                      "c_y": res.centroid[i, :, 1], "error_over_diameter": err}))
    fig.suptitle("following the density: shaded, the density at each time; dots, the centres; crosses, their "
                 "centroids", fontsize=8)
    fig.tight_layout()
    return fig, pd.concat(rows, ignore_index=True)


def inputs_figure(res: SimulationResult):
    """Figure 4: every input ``u_k(t)`` with the ``+-w_max`` lines.

    Parameters
    ----------
    res : SimulationResult
        The run.

    Raises
    ------
    ValueError
        The run used integrator agents (their inputs are velocities, not turn rates).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, LloydIntegrator, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)
    >>> fig, table = inputs_figure(res)
    >>> bool((table.u.abs() <= table.w_max).all())
    True
    >>> plt.close(fig)
    >>> inputs_figure(simulate(scenarios.paper(), LloydIntegrator(1.0), dt=0.1, duration=1.0))
    Traceback (most recent call last):
    ...
    ValueError: inputs_figure needs unicycle inputs (turn rates); this run used integrators
    """
    import pandas as pd

    plt = _plt()
    if res.u.ndim != 2:
        raise ValueError("inputs_figure needs unicycle inputs (turn rates); this run used integrators")
    T, N = res.u.shape
    table = pd.DataFrame({"t": np.repeat(res.t, N), "agent": np.tile(np.arange(1, N + 1), T),
                          "u": res.u.ravel(), "w_max": np.tile(res.scenario.w_max, T)})
    fig, axes = plt.subplots(N, 1, figsize=(7, 1.6 * N + 1), sharex=True, squeeze=False)
    for k, ax in enumerate(axes[:, 0]):
        wm = res.scenario.w_max[k]
        ax.step(res.t, res.u[:, k], where="post", lw=0.6, color=f"C{k % 10}", label=_agent_label(k, res))
        for s in (-1, 1):
            ax.axhline(s * wm, color="r", ls="--", lw=1)
        ax.set_ylim(-1.15 * wm, 1.15 * wm)
        ax.set_ylabel("u [rad/s]")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title("Fig. 4: inputs u_k (held over each step) and the bounds +-w_max")
    return fig, table


#: The stems of the paper's figures, as :func:`write_paper_figures` writes them (``.png`` and ``.csv``).
PAPER_FIGURES = ("fig1_blf", "fig2_cvt", "fig3_trajectories", "fig4_inputs")


def write_paper_figures(res: SimulationResult, out: str | Path) -> list[Path]:
    """Write ``fig1_blf``, ``fig2_cvt``, ``fig3_trajectories``, ``fig4_inputs`` (.png and .csv).

    Parameters
    ----------
    res : SimulationResult
        The run.
    out : path-like
        The folder (created if needed).

    Returns
    -------
    list of Path
        The files written, each PNG before its CSV.

    Examples
    --------
    >>> import tempfile
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> res = simulate(scenarios.paper(), BLFController(), dt=0.1, duration=2.0)
    >>> with tempfile.TemporaryDirectory() as out:
    ...     [f.name for f in write_paper_figures(res, out)][:4]
    ['fig1_blf.png', 'fig1_blf.csv', 'fig2_cvt.png', 'fig2_cvt.csv']
    """
    plt = _plt()
    out = Path(out)
    written = []
    makers = {"fig1_blf": blf_figure, "fig2_cvt": cvt_figure, "fig3_trajectories": trajectories_figure,
              "fig4_inputs": inputs_figure}
    for stem, make in ((stem, makers[stem]) for stem in PAPER_FIGURES):
        fig, table = make(res)
        written.append(write_figure(out / f"{stem}.png", fig))
        written.append(write_csv(out / f"{stem}.csv", table))
        plt.close(fig)
    return written


def audit_blf_figure(report: Any):
    """V(t) of an audited log: recomputed from the logged centres against the robots' own.

    Examples
    --------
    >>> import tempfile
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, Region, simulate
    >>> from coverage_ctrl.analysis.audit import audit_log, read_robot_log, write_robot_log
    >>> from coverage_ctrl.simulation.scenarios import random_scenario
    >>> s = random_scenario(Region.rectangle(0, 0, 10, 10), 2, seed=0)
    >>> res = simulate(s, BLFController(), duration=0.1)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     log = read_robot_log(write_robot_log(res, f"{d}/run.log", omega_unit="rad/s"))
    >>> report = audit_log(log, s.region, w_max=float(s.w_max[0]))
    >>> fig, table = audit_blf_figure(report)
    >>> list(table.columns), len(table) == len(res.t), float(table.t_s.iloc[0])
    (['frame', 't_ms', 't_s', 'V', 'V_logged'], True, 0.0)
    >>> bool(np.allclose(table.V, table.V_logged, rtol=1e-5))   # the log has 6 decimals
    True
    >>> plt.close(fig)
    """
    plt = _plt()
    fr = report.frames
    table = fr.groupby("frame").agg(t_ms=("t_ms", "first"), V=("V_k", "sum"),
                                    V_logged=("V_k_logged", "sum")).reset_index()
    t = (table.t_ms - table.t_ms.min()) / 1000.0
    table.insert(2, "t_s", t)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(t, table.V, "k-", lw=1.5, label="V recomputed from logged virtual centres")
    ax.semilogy(t, table.V_logged, "C1--", lw=1, label="V logged (sum of robots' Vk)")
    ax.set(xlabel="t [s] (from first audited frame)", ylabel="V [length unit of the log]",
           title="Audit: BLF V(t)")
    ax.grid(True, which="both", alpha=0.3)
    _legend_or_empty(ax, fontsize=8, empty=not len(table))
    return fig, table


def _legend_or_empty(ax: Any, empty: bool | None = None, **kw: Any) -> None:
    """A legend, or (nothing audited: no complete frame) a note saying so across the axes."""
    if empty is None:
        empty = not ax.get_legend_handles_labels()[0]
    if empty:
        ax.text(0.5, 0.5, "no complete frame: nothing audited", transform=ax.transAxes, ha="center", va="center")
    else:
        ax.legend(**kw)


def audit_centroid_error_figure(report: Any):
    """Per robot, |recomputed - logged| centroid against time.

    Examples
    --------
    >>> import tempfile
    >>> import matplotlib.pyplot as plt
    >>> from coverage_ctrl import BLFController, Region, simulate
    >>> from coverage_ctrl.analysis.audit import audit_log, read_robot_log, write_robot_log
    >>> from coverage_ctrl.simulation.scenarios import random_scenario
    >>> s = random_scenario(Region.rectangle(0, 0, 10, 10), 2, seed=0)
    >>> res = simulate(s, BLFController(), duration=0.1)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     log = read_robot_log(write_robot_log(res, f"{d}/run.log", omega_unit="rad/s"))
    >>> report = audit_log(log, s.region, w_max=float(s.w_max[0]))
    >>> fig, table = audit_centroid_error_figure(report)
    >>> list(table.columns), len(table) == 2 * len(res.t), len(fig.axes[0].lines)
    (['frame', 'agent', 't_ms', 'centroid_err'], True, 2)
    >>> plt.close(fig)
    """
    plt = _plt()
    fr = report.frames
    t0 = fr.t_ms.min()
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, (agent, g) in enumerate(fr.groupby("agent")):
        ax.semilogy((g.t_ms - t0) / 1000.0, np.maximum(g.centroid_err, 1e-6), lw=0.8,
                    color=f"C{k % 10}", label=f"robot {agent}")
    ax.set(xlabel="t [s]", ylabel="|C recomputed - C logged| [length unit]",
           title="Audit: recomputed vs logged centroids")
    ax.grid(True, which="both", alpha=0.3)
    _legend_or_empty(ax, fontsize=7, ncol=2)
    return fig, fr[["frame", "agent", "t_ms", "centroid_err"]]
