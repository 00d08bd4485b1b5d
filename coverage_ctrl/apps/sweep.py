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
    gains = [1.0]            # dimensionless, see coverage_ctrl.simulation.registry.CONTROLLERS
    n = [6]                  # agents, for "swarm" and "random"

Every combination is one *run* with a stable id (a hash of its parameters). A run is
stored durably the moment it finishes: ``DIR/runs/<id>.json``, written to a temporary
file, fsynced and renamed. Starting the same command again skips every stored run, so a
sweep killed at any point (even by SIGKILL) resumes without redoing finished work and
ends with the same ``DIR/table.csv`` as an uninterrupted one: each run is deterministic
and the table is built from the stored runs only, in grid order.

A user-registered controller or scenario (:mod:`coverage_ctrl.simulation.registry`) carries its
:func:`~coverage_ctrl.simulation.registry.fingerprint` into the parameters of its runs (column
``controller_fingerprint`` / ``scenario_fingerprint``, part of the run id), so a sweep
resumed after re-registering a name with another factory reruns those runs instead of
reusing the old results. Worker processes get the registrations they need: the modules
named in ``plugins`` are imported in every worker, and each user spec is sent to the workers
(pickled; one that does not pickle, e.g. a lambda, must be registered at import time of an
importable module, which is then imported in the workers too).

Before any run starts every run's scenario and controller are built once and the
controller's ``validate`` is called: a bad factory or a refused scenario is a
``ValueError`` (a usage error at the command line). A run that raises once started is a
:class:`RunError` (a ``RuntimeError`` naming the run): the runs stored so far stay, and the
same command resumes after the cause is fixed.
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import logging
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from .._common.progress import Progress
from ..analysis.metrics import claim_metrics, summary
from ..control.declared import Claim, declared_claims, declared_input_limit
from ..control.problem import Controller, Scenario
from ..simulation import registry
from ..simulation.ensemble import REFERENCE_ONLY
from ..simulation.imperfections import claim_slacks, imperfection_for
from ..simulation.plan import MEMORY_SHARE, available_memory, format_bytes, run_plan
from ..simulation.registry import build_controller, build_scenario
from ..simulation.run import simulate, simulate_batch
from .sweep_spec import GRID_KEYS, TOP_KEYS, SweepSpec, describe_run, load_spec, run_id, validate_spec
from .sweep_store import TABLE_COLUMNS, check_out, open_out, read_stored, store, write_table

__all__ = ["GRID_KEYS", "TABLE_COLUMNS", "TOP_KEYS", "RunError", "SweepSpec", "describe_run", "load_spec", "run_id",
           "run_many", "run_one", "run_sweep", "validate_spec"]



class RunError(RuntimeError):
    """A run of a sweep raised after it started (not a mistake in the spec): the message names the run.

    Parameters
    ----------
    message : str
    records : sequence of dict, optional
        Runs of the same batch that finished before it: the sweep stores them before it stops.

    Examples
    --------
    >>> err = RunError("run 0123 (blf-sign on paper): ZeroDivisionError: ...")
    >>> isinstance(err, RuntimeError), err.records
    (True, ())
    >>> import pickle
    >>> pickle.loads(pickle.dumps(RunError("boom", [{"id": "ab"}]))).records   # survives a worker process
    ({'id': 'ab'},)
    """

    def __init__(self, message: str, records: Sequence[dict[str, Any]] = ()) -> None:
        super().__init__(message)
        self.records = tuple(records)

    def __reduce__(self) -> tuple:
        return (type(self), (str(self), self.records))


class Prepared(NamedTuple):
    """A run ready to simulate (:func:`_prepare`)."""

    scenario: Scenario
    controller: Controller
    duration: float  #: the horizon (s)
    imperfections: Any  #: an Imperfections, or None
    integrator: str  #: the registered controller's (``ControllerSpec.integrator``)


def _prepare(params: dict[str, Any]) -> Prepared:
    """A run's scenario, controller, horizon, imperfections and integrator."""
    s = build_scenario(params["scenario"], params["seed"], params["n"] or 6)
    ctl = build_controller(params["controller"], params["gain"], s, params["dt"])
    duration = params["duration"] or s.duration
    imp = None
    if "imperfection" in params:
        imp = imperfection_for(params["imperfection"], params["level"], s, params["seed"], duration)
    return Prepared(s, ctl, duration, imp, registry.CONTROLLERS[params["controller"]].integrator)


def _record(params: dict[str, Any], res: Any) -> dict[str, Any]:
    """A run's stored record: its parameters and the metrics of its result."""
    metrics = summary(res, eps=params["eps"])
    if params.get("claims"):
        metrics.update(claim_metrics(res))
    if "imperfection" in params:
        metrics.update({f"{k}_slack": v for k, v in claim_slacks(res).items()})
    return {"id": run_id(params), **params, "scenario_name": res.scenario.name, "n_agents": res.scenario.n,
            **metrics, "status_message": str(res.status)}


def run_one(params: dict[str, Any]) -> dict[str, Any]:
    """Simulate one run and return its parameters and metrics (deterministic).

    Parameters
    ----------
    params : dict
        One of :attr:`SweepSpec.runs`.

    Examples
    --------
    >>> rec = run_one({"controller": "lloyd", "scenario": "paper", "seed": 0, "dt": 0.05, "gain": 1.0,
    ...                "n": None, "duration": 1.0, "eps": 0.02})
    >>> rec["controller"], rec["status"], rec["n_agents"]
    ('lloyd', 'completed', 3)
    """
    with _one_blas_thread():
        p = _prepare(params)
        res = simulate(p.scenario, p.controller, dt=params["dt"], duration=p.duration, record_every=1,
                       imperfections=p.imperfections, integrator=p.integrator)
        return _record(params, res)


def run_many(batch: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Simulate runs together (:func:`~coverage_ctrl.simulate_batch`); each record is :func:`run_one`'s.

    Parameters
    ----------
    batch : sequence of dict
        Runs of :attr:`SweepSpec.runs`.

    Examples
    --------
    >>> base = {"controller": "blf-sign", "scenario": "sim6", "dt": 0.05, "gain": 1.0, "n": None,
    ...         "duration": 1.0, "eps": 0.02}
    >>> recs = run_many([{**base, "seed": 0}, {**base, "seed": 1}])
    >>> one = run_one({**base, "seed": 1})
    >>> [recs[1][k] == one[k] for k in ("status", "final_H", "control_effort")]
    [True, True, True]
    """
    with _one_blas_thread():
        return _run_many(batch)


def _one_blas_thread() -> Any:
    """BLAS on one thread while a run is simulated and measured. A run's numbers then do not depend on the
    machine's thread count or on how the sweep was scheduled (found: the Newton CVT classification took 34
    iterations on one thread and 39 on two, so a local and a Dask sweep differed in ``cvt_message``), and
    local worker processes do not oversubscribe the cores (found: 95 s against 14 s on 2 cores)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def _run_many(batch: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    built = [_prepare(p) for p in batch]  # the engine batches runs whose controllers' parameters are equal
    if len({b.integrator for b in built}) > 1:  # never in a sweep's batches (one controller each): run apart
        return [r for p in batch for r in _run_many([p])]
    results = simulate_batch([b.scenario for b in built], [b.controller for b in built], dt=[p["dt"] for p in batch],
                             duration=[b.duration for b in built], record_every=1,
                             imperfections=[b.imperfections for b in built], integrator=built[0].integrator)
    return [_record(p, res) for p, res in zip(batch, results, strict=True)]


#: At most this many runs share a batch (:func:`run_many`); fewer when that leaves a worker idle.
BATCH_MAX = 64


def _batches(todo: list[dict[str, Any]], workers: int) -> list[list[dict[str, Any]]]:
    """``todo`` in batches of runs the batch engine can advance together (same controller, dt, horizon, n).

    A run with an imperfection only the reference loop applies
    (:data:`~coverage_ctrl.simulation.ensemble.REFERENCE_ONLY`: message loss) gains nothing from a batch, so it is
    a batch of its own: stored as soon as it ends, and the progress bar moves with it (a batch of 40 such runs of
    300 s kept the bar at 0 for a quarter of an hour, and a kill lost them all). Noise, delays, failures and a
    weaker turn-rate bound are the engine's, and batch as ideal runs do.
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    alone: list[list[dict[str, Any]]] = []
    for p in todo:
        if p.get("imperfection") in REFERENCE_ONLY and p.get("level"):  # a sweep's kinds name the fields they set
            alone.append([p])
            continue
        key = (p["controller"], p["gain"], p["dt"], p["duration"], p["n"], p.get("imperfection"))
        groups.setdefault(key, []).append(p)
    batched = sum(len(g) for g in groups.values())
    size = max(1, min(BATCH_MAX, -(-batched // (4 * workers))))
    return [g[i:i + size] for g in groups.values() for i in range(0, len(g), size)] + alone


def _preflight(runs: list[dict[str, Any]]) -> None:
    """Build every run's scenario and controller once and call its ``validate``: a ``ValueError``
    naming the run for a factory that raises or builds no controller, or a refused scenario."""
    seen = set()
    for p in runs:
        key = (p["controller"], p["scenario"], p["seed"], p["n"], p["dt"], p["gain"])
        if key in seen:
            continue
        seen.add(key)
        try:
            s = build_scenario(p["scenario"], p["seed"], p["n"] or 6)
            ctl = build_controller(p["controller"], p["gain"], s, p["dt"])
            if not callable(getattr(ctl, "inputs", None)):
                raise TypeError(f"the factory built {type(ctl).__name__}, which has no inputs(obs) method")
            validate = getattr(ctl, "validate", None)
            if callable(validate):
                validate(s)
            claims = declared_claims(ctl)  # a declaration outside the vocabulary, or a bad bound: before any run
            if Claim.INPUT_BOUND in claims:
                declared_input_limit(ctl, s, getattr(ctl, "agent", "unicycle"))
        except Exception as exc:  # a user's factory can raise anything: the spec cannot run
            raise ValueError(f"{describe_run(p)} cannot start: {type(exc).__name__}: {exc}") from exc


def _check_memory(batches: list[list[dict[str, Any]]], workers: int, available: float | None = None) -> None:
    """Refuse, before any run starts, a sweep whose batches cannot fit in memory: ``workers`` batches run at
    once, each recording all of its runs (:class:`~coverage_ctrl.simulation.plan.RunPlan`), and together
    they may take :data:`~coverage_ctrl.simulation.plan.MEMORY_SHARE` of the available memory."""
    have = MEMORY_SHARE * (available_memory() if available is None else available) / workers
    sizes: dict[tuple, int] = {}
    for batch in batches:
        need = 0
        for p in batch:
            key = (p["scenario"], p["seed"], p["n"], p["dt"], p["duration"])
            if key not in sizes:
                s = build_scenario(p["scenario"], p["seed"], p["n"] or 6)
                sizes[key] = run_plan(s, p["dt"], p["duration"] or s.duration).bytes
            need += sizes[key]
        if need > have:
            raise ValueError(f"the batch of {len(batch)} runs starting with {describe_run(batch[0])} needs about "
                             f"{format_bytes(need)} to record, more than the {format_bytes(have)} each of "
                             f"{workers} worker(s) may use ({MEMORY_SHARE:.0%} of the available memory in all): use "
                             "a larger dt or a shorter duration" + (" or fewer workers" if workers > 1 else ""))


_LOADED: set[str] = set()  # what this worker process has registered already (by hash of the payload)


@dataclass(frozen=True)
class _Worker:
    """``run_one`` in a worker process, after importing ``plugins`` and registering ``specs``
    (pickled user specs: a spawned or remote worker starts with the package's own only); an
    exception in the run becomes a :class:`RunError` naming it."""

    plugins: tuple[str, ...] = ()
    specs: tuple[bytes, ...] = ()

    def _load(self) -> None:
        key = hashlib.sha256(repr(self.plugins).encode() + b"".join(self.specs)).hexdigest()
        if key in _LOADED:
            return
        registry.import_plugins(self.plugins, where="plugins")
        for blob in self.specs:
            spec = pickle.loads(blob)
            is_controller = isinstance(spec, registry.ControllerSpec)
            if (registry.CONTROLLERS if is_controller else registry.SCENARIOS).get(spec.name) == spec:
                continue  # this process has it already (the parent, a forked worker): keep its own object
            (registry.register_controller if is_controller else registry.register_scenario)(spec, replace=True)
        _LOADED.add(key)

    def __call__(self, batch: list[dict[str, Any]]) -> list[dict[str, Any]]:
        self._load()
        try:
            return run_many(batch)
        except Exception:  # which run raised? run them one by one to name it
            out = []
            for params in batch:
                try:
                    out.append(run_one(params))
                except Exception as exc:  # the runs finished before it travel with the error, to be stored
                    raise RunError(f"{describe_run(params)} failed: {type(exc).__name__}: {exc}", out) from exc
            return out


def _worker_for(runs: list[dict[str, Any]], plugins: Sequence[str], forked: bool) -> _Worker:
    """The :class:`_Worker` that gives worker processes the user specs ``runs`` use.

    A spec that does not pickle reaches a worker through the module that registers it (added to
    the plugins); one registered in ``__main__`` only cannot reach a worker that is not forked:
    a ``ValueError`` saying so.
    """
    plugins, blobs = list(plugins), []
    used = {("c", p["controller"]) for p in runs} | {("s", p["scenario"]) for p in runs}
    for kind, name in sorted(used):
        spec = (registry.CONTROLLERS if kind == "c" else registry.SCENARIOS)[name]
        if registry.is_builtin(spec):
            continue
        try:
            blobs.append(pickle.dumps(spec))
            continue
        except (pickle.PicklingError, AttributeError, TypeError):
            pass
        module = getattr(inspect.getmodule(spec.build), "__name__", "__main__")
        if module != "__main__":
            plugins += [] if module in plugins else [module]
        elif not forked:
            raise ValueError(f"{'controller' if kind == 'c' else 'scenario'} {name!r} cannot reach the sweep's "
                             f"worker processes: it is registered in __main__ and its spec does not pickle "
                             f"({spec.build!r}); register it at import time of a module and pass that module "
                             "in plugins (--plugin MODULE), or run with workers=1")
    return _Worker(tuple(plugins), tuple(blobs))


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


def _local(todo: list[list[dict[str, Any]]], workers: int, worker: _Worker,
           context: multiprocessing.context.BaseContext) -> Iterator[list[dict[str, Any]]]:
    if workers == 1:
        for p in todo:
            yield worker(p)
        return
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_die_with_parent,
                               initargs=(os.getpid(),))
    finished = False
    try:
        futures = [pool.submit(worker, p) for p in todo]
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


def _dask(todo: list[list[dict[str, Any]]], scheduler: str, workers: int,
          worker: _Worker) -> Iterator[list[dict[str, Any]]]:
    try:
        from dask.distributed import Client, LocalCluster
        from dask.distributed import as_completed as dask_completed
    except ImportError as exc:
        raise ValueError("--scheduler needs dask.distributed: pip install 'coverage-ctrl[dask]'") from exc
    # the cluster's own messages (a cancelled task, a worker killed at close) are noise to a sweep: a run's
    # failure, and a worker's death (KilledWorker), reach it through its future. Only CRITICAL prints (found:
    # under load, a worker busy in a run when an interrupted sweep closed the scheduler logged "Failed to
    # communicate with scheduler during heartbeat" with tracebacks, at ERROR)
    cluster = client = None
    finished, futures = False, []
    try:
        if scheduler == "local":
            with _sigint_ignored():  # the workers inherit it: Ctrl-C reaches this process, which closes them
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.CRITICAL)
        try:
            client = Client(cluster if cluster is not None else scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"--scheduler {scheduler!r}: cannot connect to the Dask scheduler: {exc}") from exc
        futures = client.map(worker, todo, pure=False)
        for fut in dask_completed(futures):
            yield fut.result()
        finished = True
    finally:
        with _quiet_dask(not finished):  # interrupted (Ctrl-C, an error): tear down without a word
            if client is not None:
                if not finished and futures:
                    client.cancel(futures)
                client.close()
            if cluster is not None:
                cluster.close()


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored while processes are started (an ignored signal stays ignored across fork and exec, and
    Python then installs no KeyboardInterrupt handler): Ctrl-C, which a terminal sends to the whole foreground
    process group, then reaches only this process, which closes the workers quietly. No-op off the main thread,
    where signals cannot be set.

    Known limit: a Ctrl-C pressed while the cluster starts (a few seconds) is lost, and the sweep goes on until
    the next one. Holding it instead (SIGINT blocked in this thread while ignored) does not work: threads that
    exist before the cluster (numpy's BLAS pool) do not block it, take it and drop it (tried in issue 27)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _quiet_dask(quiet: bool) -> Iterator[None]:
    """Silence every ``distributed`` logger in this process while an interrupted sweep closes its cluster (the
    nanny logs workers it must kill, and tracebacks of the cancelled closing itself); restore them after."""
    if not quiet:
        yield
        return
    loggers = [logging.getLogger("distributed")] + [
        lg for name, lg in logging.Logger.manager.loggerDict.items()
        if name.startswith("distributed.") and isinstance(lg, logging.Logger)]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


def _start_method(start_method: str | None) -> multiprocessing.context.BaseContext:
    """The multiprocessing context of the local workers (``None``: the platform's default)."""
    methods = multiprocessing.get_all_start_methods()
    if start_method is not None and start_method not in methods:
        raise ValueError(f"start_method must be None or one of {methods}; got {start_method!r}")
    return multiprocessing.get_context(start_method)


def run_sweep(spec_path: str | os.PathLike[str], out: str | os.PathLike[str], *, scheduler: str | None = None,
              workers: int | None = None, progress: bool = True,
              on_stored: Callable[[dict[str, Any]], None] | None = None, plugins: Sequence[str] = (),
              start_method: str | None = None, force: bool = False,
              log: Callable[[str], None] = lambda m: print(m, file=sys.stderr)) -> Any:  # -> DataFrame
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
    progress : bool, optional
        Draw a progress bar on stderr (default ``True``).
    on_stored : callable, optional
        Called with each run's record once it is stored.
    plugins : sequence of str, optional
        Modules that register controllers or scenarios at import time
        (:func:`~coverage_ctrl.simulation.registry.import_plugins`): imported here, before the spec is
        read, and in every worker process.
    start_method : {"fork", "spawn", "forkserver"} or None, optional
        How local worker processes start (default: the platform's). Registrations reach
        them either way (see the module docstring).
    force : bool, optional
        Run into an ``out`` that holds another sweep's runs (refused by default: :func:`check_out`).
    log : callable, optional
        Where one-line notices go (a stored run that is not valid and is run again); default stderr.

    Raises
    ------
    ValueError
        A mistake found before any run starts: the spec, ``workers``, ``plugins``,
        an ``out`` holding another sweep's runs, an unreachable scheduler, a controller factory
        that fails or a scenario a controller refuses.
    RunError
        A run raised once started (the runs stored before stay; rerunning resumes).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     spec = Path(out) / "tiny.toml"
    ...     _ = spec.write_text('duration = 0.5\\n[grid]\\ncontrollers = ["lloyd", "blf-sign"]\\n')
    ...     table = run_sweep(spec, Path(out) / "sweep", workers=1, progress=False)
    ...     table[["controller", "scenario", "status"]].values.tolist()
    [['lloyd', 'paper', 'completed'], ['blf-sign', 'paper', 'completed']]
    """

    registry.import_plugins(plugins, where="plugins")
    spec = load_spec(spec_path)
    workers = workers or os.cpu_count() or 1
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    context = _start_method(start_method)
    if scheduler is not None and scheduler != "local":
        _check_reachable(scheduler)  # before any work or output: an unreachable cluster is a usage mistake
    out = Path(out)
    check_out(out, spec.name, force=force)
    ids = [run_id(p) for p in spec.runs]
    runs = dict(zip(ids, spec.runs, strict=True))
    found = read_stored(out, runs)
    for bad in found.bad:  # never reused, never in the table: run again
        log(f"sweep: {bad.path} is not a valid stored run ({bad.reason}); running it again")
    done = found.records
    todo = [p for p, i in zip(spec.runs, ids, strict=True) if i not in done]
    _preflight(todo)
    batches = _batches(todo, workers)
    _check_memory(batches, workers)  # every refusal before anything is written
    forked = scheduler is None and (workers == 1 or context.get_start_method() == "fork")
    worker = _worker_for(todo, plugins, forked=forked)
    open_out(out, spec_path, spec.name)
    bar = Progress(len(spec.runs), label=f"sweep {spec.name}", enabled=progress)
    finished = len(spec.runs) - len(todo)
    bar.update(finished)
    stream = (_local(batches, workers, worker, context) if scheduler is None
              else _dask(batches, scheduler, workers, worker))
    def keep(recs: Sequence[dict[str, Any]]) -> None:
        nonlocal finished
        for rec in recs:
            store(out, rec)  # durable before anything else happens
            finished += 1
            bar.update(finished)
            if on_stored:
                on_stored(rec)

    try:
        for recs in stream:
            keep(recs)
    except RunError as exc:  # keep what the failing run's batch finished (found: it was redone on resume)
        keep(exc.records)
        raise
    finally:
        bar.close()
    done = read_stored(out, runs).records
    return write_table(out, [done[i] for i in ids if i in done])
