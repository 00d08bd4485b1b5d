"""Parameter sweeps that survive crashes and scale out on Dask.

A sweep spec is a TOML file::

    name = "smoke"
    duration = 20.0          # s (optional: each scenario's own horizon otherwise)
    eps = 0.01               # convergence threshold, relative to the diameter
    [grid]
    controllers = ["blf-sign", "naive-clip", "lloyd"]
    scenarios = ["paper", "sim6", "random"]
    seeds = [0, 1]
    dt = [0.05]
    gains = [1.0]            # dimensionless, see CONTROLLERS
    n = [6]                  # agents, for "swarm" and "random"

Every combination is one *run* with a stable id (a hash of its parameters). A run is
stored durably the moment it finishes: ``DIR/runs/<id>.json``, written to a temporary
file, fsynced and renamed. Starting the same command again skips every stored run, so a
sweep killed at any point (even by SIGKILL) resumes without redoing finished work and
ends with the same ``DIR/table.csv`` as an uninterrupted one: each run is deterministic
and the table is built from the stored runs only, in grid order.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import threading
import time
import tomllib
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._atomic import write_csv, write_text
from ._progress import Progress
from ._validation import is_real
from .imperfections import imperfection_levels

__all__ = ["CONTROLLERS", "SCENARIOS", "ScaledController", "SweepSpec", "build_controller", "build_scenario",
           "load_spec", "run_one", "run_sweep"]

#: Controller names and how a dimensionless ``gain`` maps to each law's parameter.
CONTROLLERS = {
    "blf-sign": "BLFController, gamma = gain x (w_max - abs(w0)) (gain <= 1 keeps eq. 16)",
    "blf-sigmoid": "BLFController(switching='sigmoid', eps=2), gamma as above",
    "unsaturated": "UnsaturatedUnicycle(20 gain / (max v * diameter)): abs(u - w0) ~ 20 gain abs(w0) abs(z - C) / D",
    "naive-clip": "NaiveClip(20 gain / (max v * diameter)), clipped to +-w_max",
    "lloyd": "LloydIntegrator(gain / (10 dt)): gain dt <= 1 with gain <= 10",
    "cbf-predecessor": "CBFFilter(NaiveClip as above, alpha = min(1, 0.5 / dt) 1/s, dt): the predecessor's law "
                       "behind a CBF filter (alpha dt <= 0.5 keeps a sampled step's slack >= half the last one's)",
}
SCENARIOS = ("paper", "lab", "sim6", "swarm", "random")
#: Leading columns of ``table.csv`` (the run's parameters, then its outcome).
TABLE_COLUMNS = ("id", "controller", "scenario", "seed", "dt", "gain", "n", "duration", "eps", "scenario_name",
                 "n_agents", "status", "convergence_time", "final_H", "final_err_over_diameter", "max_u_over_w_max",
                 "min_slack_over_inradius", "state_violation", "input_violation", "control_effort", "switching_rate")


def build_scenario(name: str, seed: int, n: int):
    """A named scenario (``random``: ``n`` agents in the paper's pentagon)."""
    from . import scenarios as sc

    if name == "paper":
        return sc.paper()
    if name == "lab":
        return sc.lab(seed)
    if name == "sim6":
        return sc.sim6(seed)
    if name == "swarm":
        return sc.swarm(n, seed)
    if name == "random":
        d = sc.PAPER_REGION.diameter  # v / |w0|: orbit radii of 1% to 5% of the diameter
        return sc.random_scenario(sc.PAPER_REGION, n, seed, v=(0.006 * d, 0.015 * d), omega0=(0.3, 0.6),
                                  w_max=1.0, signs="random", name=f"random-{n}-seed{seed}", dt=0.05, duration=200.0)
    raise ValueError(f"scenario must be one of {SCENARIOS}; got {name!r}")


def build_controller(name: str, gain: float, scenario, dt: float):
    """A controller from its sweep name and dimensionless gain (see :data:`CONTROLLERS`)."""
    from .controllers import BLFController, LloydIntegrator, NaiveClip, UnsaturatedUnicycle

    if not (is_real(gain) and np.isfinite(gain) and gain > 0):
        raise ValueError(f"gain must be a finite number > 0 (dimensionless); got {gain!r}")
    if name in ("lloyd", "cbf-predecessor") and not (
            is_real(dt) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0 (s) for {name}; got {dt!r}")
    scale = float(np.max(scenario.v)) * scenario.region.diameter / 20.0
    if name in ("blf-sign", "blf-sigmoid"):
        gamma = gain * (scenario.w_max - np.abs(scenario.omega0))
        if name == "blf-sign":
            return BLFController(gamma=gamma)
        return BLFController(gamma=gamma, switching="sigmoid", eps=2.0)
    if name == "unsaturated":
        return UnsaturatedUnicycle(gain / scale)
    if name == "naive-clip":
        return NaiveClip(gain / scale)
    if name == "lloyd":
        return LloydIntegrator(gain / (10.0 * dt))
    if name == "cbf-predecessor":
        from .controllers import CBFFilter

        return CBFFilter(NaiveClip(gain / scale), alpha=min(1.0, 0.5 / dt), dt=dt)
    raise ValueError(f"controller must be one of {sorted(CONTROLLERS)}; got {name!r}")


@dataclass(frozen=True, repr=False)
class ScaledController:
    """A sweep controller (see :data:`CONTROLLERS`) whose dimensionless ``gain`` is mapped to
    each observation's scenario: its speeds, region, turn rates and step ``dt``.

    The verifier runs baselines this way, so one factory suits every scenario it draws
    (a fixed predecessor gain of 1 is fast on a unit square and too slow to converge on the
    lab's 3.5 m arena). Each call builds :func:`build_controller` ``(law, gain, obs, obs.dt)``.

    Examples
    --------
    >>> from coverage_ctrl import scenarios, simulate
    >>> ctl = ScaledController("cbf-predecessor")
    >>> ctl.name, ctl.agent, ctl.bounded
    ('cbf-predecessor', 'unicycle', True)
    >>> res = simulate(scenarios.paper(), ctl, dt=0.05, duration=1.0)
    >>> res.status.code
    'completed'
    """

    law: str
    gain: float = 1.0

    def __post_init__(self) -> None:
        if self.law not in CONTROLLERS:
            raise ValueError(f"law must be one of {sorted(CONTROLLERS)}; got {self.law!r}")
        if not (is_real(self.gain) and np.isfinite(self.gain)
                and self.gain > 0):
            raise ValueError(f"gain must be a finite number > 0 (dimensionless); got {self.gain!r}")

    def __repr__(self) -> str:
        return f"ScaledController({self.law!r}, gain={self.gain!r})"

    @property
    def name(self) -> str:
        return self.law

    @property
    def agent(self) -> str:
        return "integrator" if self.law == "lloyd" else "unicycle"

    @property
    def bounded(self) -> bool:
        return self.law != "unsaturated"

    def inputs(self, obs):
        """The input of ``build_controller(law, gain, obs, obs.dt)``; without ``obs.dt``,
        ``cbf-predecessor`` is the continuous-time filter (``alpha = 1``, ``dt = 0``) and
        ``lloyd`` raises."""
        if obs.dt is None and self.law == "lloyd":
            raise ValueError("lloyd needs the sampling step: obs.dt is None (simulate sets it)")
        if obs.dt is None and self.law == "cbf-predecessor":  # no step: the continuous-time filter
            from .controllers import CBFFilter

            return CBFFilter(build_controller("naive-clip", self.gain, obs, 0.0), alpha=1.0, dt=0.0).inputs(obs)
        return build_controller(self.law, self.gain, obs, 0.0 if obs.dt is None else obs.dt).inputs(obs)


@dataclass(frozen=True)
class SweepSpec:
    """A validated spec: its name and the expanded runs, in grid order."""

    name: str
    runs: list[dict[str, Any]]
    duration: float | None
    eps: float


#: Top-level keys of a spec: (type, description of the valid values).
TOP_KEYS = {"name": "a string", "duration": "a number > 0 (s)", "eps": "a number in (0, 1]",
            "grid": "a table"}
#: Grid keys: (element kind, default, description of the valid values).
GRID_KEYS: dict[str, tuple[str, list[Any], str]] = {
    "controllers": ("name", ["blf-sign"], f"names from {sorted(CONTROLLERS)}"),
    "scenarios": ("name", ["paper"], f"names from {list(SCENARIOS)}"),
    "seeds": ("int", [0], "integers >= 0"),
    "dt": ("number", [0.05], "numbers > 0 (s)"),
    "gains": ("number", [1.0], "numbers > 0"),
    "n": ("int", [6], "integers from 1 to 100000"),
}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_value(path: Any, key: str, v: Any) -> Any:
    """One grid element, checked against :data:`GRID_KEYS`; returns it converted."""
    kind, _, valid = GRID_KEYS[key]
    bad = ValueError(f"{path}: grid.{key} must hold {valid}; got {v!r}")
    if kind == "name":
        names = CONTROLLERS if key == "controllers" else SCENARIOS
        if not isinstance(v, str) or v not in names:
            what = "controller" if key == "controllers" else "scenario"
            raise ValueError(f"{path}: grid.{key}: {what} {v!r} is not one of "
                             f"{sorted(names) if key == 'controllers' else list(names)}")
        return v
    if kind == "int":
        if not isinstance(v, int) or isinstance(v, bool):  # 1.7, true, "3" are not integers
            raise bad
        if v < (1 if key == "n" else 0) or (key == "n" and v > 100_000):
            raise bad
        return int(v)
    if not _is_number(v) or not (np.isfinite(v) and v > 0):
        raise bad
    return float(v)


def validate_spec(raw: dict[str, Any], path: Any = "<spec>") -> dict[str, Any]:
    """Check a parsed spec against the schema; return ``{key: value}`` with the grid as lists.

    Every mistake is a ``ValueError`` naming the key and the value: unknown keys, wrong
    types (``seeds = [1.7]``, ``n = true``, ``duration = "long"``), values out of range,
    empty or repeated lists.

    Examples
    --------
    >>> validate_spec({"grid": {"seeds": [0, 1], "n": 4}})["grid"]["n"]
    [4]
    >>> validate_spec({"grid": {"seeds": [1.7]}})
    Traceback (most recent call last):
    ...
    ValueError: <spec>: grid.seeds must hold integers >= 0; got 1.7
    """
    unknown = sorted(set(raw) - set(TOP_KEYS))
    if unknown:
        raise ValueError(f"{path}: unknown top-level key(s) {unknown}; valid: {', '.join(TOP_KEYS)}")
    name = raw.get("name", Path(str(path)).stem)
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"{path}: name must be a non-empty string; got {name!r}")
    duration = raw.get("duration")
    if duration is not None and not (_is_number(duration) and np.isfinite(duration) and duration > 0):
        raise ValueError(f"{path}: duration must be {TOP_KEYS['duration']}; got {duration!r}")
    eps = raw.get("eps", 0.01)
    if not (_is_number(eps) and np.isfinite(eps) and 0 < eps <= 1):
        raise ValueError(f"{path}: eps must be {TOP_KEYS['eps']} (a fraction of the diameter); got {eps!r}")
    grid = raw.get("grid")
    if not isinstance(grid, dict):
        raise ValueError(f"{path}: needs a [grid] table; got {'nothing' if grid is None else repr(grid)}")
    unknown = sorted(set(grid) - set(GRID_KEYS) - {"imperfections"})
    if unknown:
        raise ValueError(f"{path}: unknown grid keys {unknown}; valid: {', '.join(GRID_KEYS)}, imperfections")
    imperfections = grid.get("imperfections")
    if imperfections is not None:
        imperfection_levels(imperfections, where=str(path))  # checked here: a bad table is a spec mistake
    out: dict[str, list[Any]] = {}
    for key, (_, default, _) in GRID_KEYS.items():
        vals = grid.get(key, default)
        vals = vals if isinstance(vals, list) else [vals]
        if not vals:
            raise ValueError(f"{path}: grid.{key} is an empty list; give at least one value or leave it out "
                             f"(default {default})")
        vals = [_check_value(path, key, v) for v in vals]
        if len(set(vals)) != len(vals):
            raise ValueError(f"{path}: grid.{key} repeats a value; got {vals}")
        out[key] = vals
    return {"name": name, "duration": None if duration is None else float(duration), "eps": float(eps),
            "grid": out, "imperfections": imperfections}


def load_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and validate a TOML sweep spec (:func:`validate_spec`); expand its grid in a fixed order."""
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"cannot read sweep spec {str(path)!r}: {exc}") from exc
    spec = validate_spec(raw, path)
    g, duration, eps = spec["grid"], spec["duration"], spec["eps"]
    ns, seeds = g["n"], g["seeds"]
    runs = []
    for c, s, seed, dt, gain, n in itertools.product(g["controllers"], g["scenarios"], seeds, g["dt"],
                                                     g["gains"], ns):
        if s in ("paper", "lab", "sim6") and n != ns[0]:
            continue  # these scenarios fix their own N: one run, not one per n
        if s == "paper" and seed != seeds[0]:
            continue  # and the paper scenario has no seed
        runs.append({"controller": c, "scenario": s, "seed": seed, "dt": dt, "gain": gain,
                     "n": n if s in ("swarm", "random") else None,
                     "duration": duration, "eps": eps})
    if spec["imperfections"] is not None:  # one imperfection at a time (coverage_ctrl.imperfections)
        levels = imperfection_levels(spec["imperfections"], where=str(path))
        seeded = [{**r, "seed": sd} for r in runs for sd in (seeds if r["scenario"] == "paper" else [r["seed"]])]
        runs = [{**r, "imperfection": kind, "level": level} for r in seeded for kind, level in levels]
    return SweepSpec(name=spec["name"], runs=runs, duration=duration, eps=eps)


def run_id(params: dict[str, Any]) -> str:
    """A stable id: the first 16 hex digits of the SHA-256 of the sorted parameters."""
    return hashlib.sha256(json.dumps(params, sort_keys=True).encode()).hexdigest()[:16]


def run_one(params: dict[str, Any]) -> dict[str, Any]:
    """Simulate one run and return its parameters and metrics (deterministic)."""
    from .metrics import summary
    from .simulation import simulate

    s = build_scenario(params["scenario"], params["seed"], params["n"] or 6)
    ctl = build_controller(params["controller"], params["gain"], s, params["dt"])
    duration = params["duration"] or s.duration
    imp = None
    if "imperfection" in params:
        from .imperfections import imperfection_for

        imp = imperfection_for(params["imperfection"], params["level"], s, params["seed"], duration)
    res = simulate(s, ctl, dt=params["dt"], duration=duration, record_every=1, imperfections=imp)
    metrics = summary(res, eps=params["eps"])
    if imp is not None:
        from .imperfections import claim_slacks

        metrics.update({f"{k}_slack": v for k, v in claim_slacks(res).items()})
    return {"id": run_id(params), **params, "scenario_name": s.name, "n_agents": s.n, **metrics,
            "status_message": str(res.status)}


def _stored(out: Path) -> dict[str, dict[str, Any]]:
    done = {}
    for f in (out / "runs").glob("*.json"):
        try:
            rec = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # cannot happen with atomic writes; tolerate foreign files
        done[f.stem] = rec
    return done


def _store(out: Path, rec: dict[str, Any]) -> None:
    write_text(out / "runs" / f"{rec['id']}.json", json.dumps(rec, sort_keys=True, default=float))


def _die_with_parent(parent: int, poll: float = 0.2) -> None:
    """Pool initializer: end this worker as soon as ``parent`` is gone (even after its SIGKILL).

    A daemon thread polls the parent pid every ``poll`` seconds: once the worker has been
    re-parented (to init or a subreaper), it exits at once, without finishing its run.
    (``prctl(PR_SET_PDEATHSIG)`` would fire when the *thread* that forked the worker ends,
    which need not be the sweep's end, so it is not used.)
    """
    if os.getppid() != parent:  # the parent died before this ran
        os._exit(1)

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(poll)

    threading.Thread(target=watch, name="coverage-ctrl-parent-watch", daemon=True).start()


def _local(todo: list[dict[str, Any]], workers: int) -> Iterator[dict[str, Any]]:
    if workers == 1:
        for p in todo:
            yield run_one(p)
        return
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_die_with_parent, initargs=(os.getpid(),))
    finished = False
    try:
        futures = [pool.submit(run_one, p) for p in todo]
        for fut in as_completed(futures):
            yield fut.result()
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # interrupted (Ctrl-C, an error, the consumer stopped): do not wait for runs in flight
            procs = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(timeout=5)


#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT = 10.0


def _check_reachable(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Fail fast, with a ``ValueError`` naming ``address``, if a ``tcp://host:port`` scheduler is not listening."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError as exc:  # a port that is not a number
        raise ValueError(f"--scheduler must be 'local' or an address like tcp://host:8786; got {address!r}") from exc
    if parts.scheme not in ("tcp", "tls") or not host or port is None:
        raise ValueError(f"--scheduler must be 'local' or an address like tcp://host:8786; got {address!r}")
    if parts.scheme == "tls":
        return  # needs the security settings Client reads itself; reachability is checked by the connection
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as exc:
        raise ValueError(f"--scheduler {address!r}: no Dask scheduler reachable at {host}:{port} ({exc})") from exc


def _dask(todo: list[dict[str, Any]], scheduler: str, workers: int) -> Iterator[dict[str, Any]]:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as exc:
        raise ValueError("--scheduler needs dask.distributed: pip install 'coverage-ctrl[dask]'") from exc
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) \
        if scheduler == "local" else None
    try:
        client = Client(cluster if cluster is not None else scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ValueError(f"--scheduler {scheduler!r}: cannot connect to the Dask scheduler: {exc}") from exc
    try:
        futures = client.map(run_one, todo, pure=False)
        for fut in dask_completed(futures):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(spec_path: str | os.PathLike[str], out: str | os.PathLike[str], *, scheduler: str | None = None,
              workers: int | None = None, progress: bool = True,
              on_stored: Callable[[dict[str, Any]], None] | None = None) -> Any:  # -> DataFrame
    """Run (or resume) a sweep; return the table of every run, in grid order.

    Parameters
    ----------
    spec_path : path-like
        The TOML spec.
    out : path-like
        Output folder: ``runs/<id>.json`` per finished run, ``table.csv``, ``spec.toml``.
    scheduler : str, optional
        ``None``: local processes; ``"local"``: a Dask LocalCluster; otherwise a Dask
        scheduler address (``tcp://host:8786``).
    workers : int, optional
        Local processes or LocalCluster workers (default: the machine's cores).
    """
    import pandas as pd

    spec = load_spec(spec_path)
    if scheduler is not None and scheduler != "local":
        _check_reachable(scheduler)  # before any work or output: an unreachable cluster is a usage mistake
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    for stale in (out / "runs").glob(".*.tmp"):  # left by a run killed mid-write: never renamed
        stale.unlink(missing_ok=True)
    write_text(out / "spec.toml", Path(spec_path).read_text())
    ids = [run_id(p) for p in spec.runs]
    done = _stored(out)
    todo = [p for p, i in zip(spec.runs, ids, strict=True) if i not in done]
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise ValueError(f"workers must be >= 1; got {workers}")
    bar = Progress(len(spec.runs), label=f"sweep {spec.name}", enabled=progress)
    bar.update(len(spec.runs) - len(todo))
    finished = len(spec.runs) - len(todo)
    stream = _local(todo, workers) if scheduler is None else _dask(todo, scheduler, workers)
    try:
        for rec in stream:
            _store(out, rec)  # durable before anything else happens
            finished += 1
            bar.update(finished)
            if on_stored:
                on_stored(rec)
    finally:
        bar.close()
    done = _stored(out)
    table = pd.DataFrame([done[i] for i in ids if i in done])
    if len(table):
        first = [c for c in TABLE_COLUMNS if c in table.columns]
        table = table[first + sorted(set(table.columns) - set(first))]
    write_csv(out / "table.csv", table)
    return table
