"""A sweep's stored runs: one JSON record per finished run (``DIR/runs/<id>.json``), checked against
the record schema (:class:`RunRecord`, pydantic) before it is reused, and the table built from them.

A record that does not validate (not a JSON object, a field missing or of the wrong type, an ``id``
that is not its file's name, bytes that are not UTF-8 JSON, content that does not match the SHA-256
:func:`store` wrote into it) is never reused and never reaches the table: :func:`read_stored` names it,
and the sweep runs it again. An output folder holds one sweep's runs: :func:`check_out` refuses
another sweep's folder unless forced.
"""

from __future__ import annotations

import hashlib
import json
import os
import tomllib
from pathlib import Path
from typing import Annotated, Any, NamedTuple

import pydantic
from pydantic import BaseModel, ConfigDict, Field

from .._common.atomic import write_csv, write_text
from ..simulation.outcome import StatusCode

__all__ = ["METRICS", "TABLE_COLUMNS", "BadRecord", "RunRecord", "Stored", "check_out", "open_out", "read_stored",
           "record_hash", "store", "write_table"]

#: Leading columns of ``table.csv`` (the run's parameters, then its outcome).
TABLE_COLUMNS = ("id", "controller", "scenario", "seed", "dt", "gain", "n", "duration", "eps", "scenario_name",
                 "n_agents", "status", "convergence_time", "final_H", "final_err_over_diameter", "max_u_over_w_max",
                 "min_slack_over_inradius", "state_violation", "input_violation", "control_effort", "switching_rate")

_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
_Metric = float  # NaN where a run has no value (not converged, no valid state); never a string


class RunRecord(BaseModel):
    """The schema of one stored run: its parameters (finite, in range), its outcome and metrics
    (:func:`~coverage_ctrl.analysis.metrics.summary`; NaN where a run has none), and the signed slacks
    of the imperfection sweeps' claims. Strict types: ``"3"`` is no integer, ``true`` no number.

    Examples
    --------
    >>> ok = {"id": "0123456789abcdef", "controller": "lloyd", "scenario": "paper", "seed": 0, "dt": 0.05,
    ...       "gain": 1.0, "n": None, "duration": 1.0, "eps": 0.02, "scenario_name": "paper", "n_agents": 3,
    ...       "status": "completed", "status_message": "completed", **dict.fromkeys(METRICS, 0.5),
    ...       "cvt_class": "saddle", "cvt_message": "", "cvt_negative_modes": 1, "sha256": "0" * 64}
    >>> RunRecord.model_validate(ok).controller
    'lloyd'
    """

    model_config = ConfigDict(strict=True, extra="forbid")

    id: Annotated[str, Field(pattern=r"^[0-9a-f]{16}$")]
    controller: str
    scenario: str
    seed: Annotated[int, Field(ge=0)]
    dt: _Positive
    gain: _Positive
    n: Annotated[int, Field(ge=1)] | None
    duration: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None
    eps: Annotated[float, Field(gt=0, le=1)]
    controller_fingerprint: str | None = None
    scenario_fingerprint: str | None = None
    imperfection: str | None = None
    level: _Finite | None = None
    scenario_name: str
    n_agents: Annotated[int, Field(ge=1)]
    status: str
    status_message: str
    convergence_time: _Metric
    final_H: _Metric
    final_H_ratio: _Metric
    final_err_over_diameter: _Metric
    max_u_over_w_max: _Metric
    min_slack: _Metric
    min_slack_over_inradius: _Metric
    state_violation: _Metric
    state_violation_time: _Metric
    input_violation: _Metric
    input_violation_time: _Metric
    control_effort: _Metric
    switching_rate: _Metric
    V_rise_fraction: _Metric
    residual_over_cell: _Metric
    cvt_H: _Metric
    cvt_min_eig: _Metric
    cvt_class: str
    cvt_message: str
    cvt_negative_modes: int
    state_slack: _Metric | None = None
    input_slack: _Metric | None = None
    descent_slack: _Metric | None = None
    claims: bool | None = None  # the spec's claims = true: the measures below were taken
    h_settle_time: _Metric | None = None
    max_u_over_bound: _Metric | None = None
    claim_region_invariance: str | None = None
    claim_input_bound: str | None = None
    claim_v_descent: str | None = None
    claim_h_descent: str | None = None
    claim_convergence: str | None = None
    claim_distributed: str | None = None
    claim_separation: str | None = None
    claim_tracking: str | None = None
    closest_robots: _Metric | None = None
    closest_over_r: _Metric | None = None
    sha256: Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")]  # record_hash of the rest, written by store

    @pydantic.field_validator("status")
    @classmethod
    def _known_status(cls, v: str) -> str:
        if v not in {c.value for c in StatusCode}:
            raise ValueError(f"status must be one of {[c.value for c in StatusCode]}; got {v!r}")
        return v


#: The run parameters a record carries (what its id is the hash of).
_PARAMS = ("controller", "scenario", "seed", "dt", "gain", "n", "duration", "eps", "controller_fingerprint",
           "scenario_fingerprint", "imperfection", "level", "claims")
#: The metric fields of a record (every float field that may be NaN).
METRICS = tuple(name for name, f in RunRecord.model_fields.items() if f.annotation is float and not f.metadata)


class BadRecord(NamedTuple):
    """A stored file that was not reused: where it is and why.

    Examples
    --------
    >>> BadRecord(Path("runs/0123456789abcdef.json"), "id: Field required").reason
    'id: Field required'
    """

    path: Path
    reason: str


class Stored(NamedTuple):
    """What :func:`read_stored` found: the valid records by id, and the files refused.

    Examples
    --------
    >>> Stored({}, []).records
    {}
    """

    records: dict[str, dict[str, Any]]
    bad: list[BadRecord]


def _first_error(exc: pydantic.ValidationError) -> str:
    err = exc.errors(include_url=False)[0]
    where = ".".join(str(p) for p in err["loc"]) or "the record"
    return f"{where}: {err['msg']} (got {err.get('input')!r})" if err["loc"] else f"{err['msg']}"


def _param_mismatch(stored: dict[str, Any], expected: dict[str, Any]) -> str | None:
    """The first run parameter (but ``duration``) whose stored value or type is not the run's, as text."""
    for key in _PARAMS:
        got, want = stored.get(key), expected.get(key)
        if key != "duration" and (got != want or type(got) is not type(want)):
            return f"its parameter {key} = {got!r} is not its run's ({want!r})"
    return None


def read_stored(out: str | os.PathLike[str], runs: dict[str, dict[str, Any]] | None = None) -> Stored:
    """Every stored run of ``out/runs`` that validates; the others named with their reason.

    Parameters
    ----------
    out : path-like
        The sweep's output folder.
    runs : dict, optional
        The spec's run parameters by id: only these runs are read (other files are left alone and not
        reported), and a record whose parameters differ from its run's (edited, or another run's record
        under this id) is refused. ``duration`` is not compared: a record holds the
        time its run ended there (:func:`~coverage_ctrl.analysis.metrics.summary`).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     (Path(d) / "runs").mkdir()
    ...     _ = (Path(d) / "runs" / "0123456789abcdef.json").write_text("{}")
    ...     found = read_stored(d)
    >>> found.records, [b.reason.split(":")[0] for b in found.bad]
    ({}, ['id'])
    """
    records: dict[str, dict[str, Any]] = {}
    bad: list[BadRecord] = []
    folder = Path(out) / "runs"
    for f in sorted(folder.glob("*.json")) if folder.is_dir() else ():
        if runs is not None and f.stem not in runs:
            continue
        try:
            data = f.read_bytes()
            rec = RunRecord.model_validate_json(data)
        except OSError as exc:
            bad.append(BadRecord(f, f"cannot be read: {exc}"))
            continue
        except pydantic.ValidationError as exc:
            bad.append(BadRecord(f, _first_error(exc)))
            continue
        if rec.id != f.stem:
            bad.append(BadRecord(f, f"its id {rec.id!r} is not its file's name"))
            continue
        stored = json.loads(data)  # as stored (the table keeps the fields a record has)
        if record_hash(stored) != stored.pop("sha256"):
            bad.append(BadRecord(f, "its content does not match the sha256 written with it (edited since)"))
            continue
        mismatch = None if runs is None else _param_mismatch(stored, runs[f.stem])
        if mismatch:
            bad.append(BadRecord(f, mismatch))
            continue
        records[f.stem] = stored
    return Stored(records, bad)


def _canonical(rec: dict[str, Any]) -> str:
    return json.dumps(rec, sort_keys=True, default=float)


def record_hash(rec: dict[str, Any]) -> str:
    """The SHA-256 (hex) of a record's canonical JSON, its ``sha256`` field left out.

    Examples
    --------
    >>> h = record_hash({"id": "0123456789abcdef", "x": 1.5})
    >>> len(h), h == record_hash({"x": 1.5, "id": "0123456789abcdef", "sha256": "anything"})
    (64, True)
    """
    return hashlib.sha256(_canonical({k: v for k, v in rec.items() if k != "sha256"}).encode()).hexdigest()


def store(out: str | os.PathLike[str], rec: dict[str, Any]) -> None:
    """Write one run's record durably (atomically: a temporary file, fsynced and renamed), with the
    :func:`record_hash` of its content as its ``sha256`` field.

    Parameters
    ----------
    out : path-like
        The sweep's output folder.
    rec : dict
        The record (:class:`RunRecord`'s fields).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     (Path(d) / "runs").mkdir()
    ...     store(d, {"id": "0123456789abcdef", "x": float("nan")})
    ...     stored = json.loads((Path(d) / "runs" / "0123456789abcdef.json").read_text())
    >>> sorted(stored), stored["sha256"] == record_hash({"id": "0123456789abcdef", "x": float("nan")})
    (['id', 'sha256', 'x'], True)
    """
    write_text(Path(out) / "runs" / f"{rec['id']}.json", _canonical({**rec, "sha256": record_hash(rec)}))


def check_out(out: str | os.PathLike[str], name: str, force: bool = False) -> None:
    """Refuse an output folder that holds another sweep's runs (its ``spec.toml`` names another sweep).

    A folder of the same sweep, even with an edited grid, is resumed: a run whose parameters did not change
    keeps its stored record. Nothing is written here.

    Parameters
    ----------
    out : path-like
        The sweep's output folder.
    name : str
        The sweep's name (its spec's ``name``, or the spec file's stem).
    force : bool, optional
        Take the folder over: this sweep's ``spec.toml`` and ``table.csv`` replace the other's (whose stored
        runs stay, reused only by a run of the same parameters; running the other sweep there again then
        needs ``--force`` too).

    Raises
    ------
    ValueError
        ``out`` holds the runs of another sweep, or a ``spec.toml`` that cannot be read, and ``force`` is False.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "spec.toml").write_text('name = "first"')
    ...     check_out(d, "first")
    ...     try:
    ...         check_out(d, "second")
    ...     except ValueError as exc:
    ...         print(str(exc).split(" (")[0].split("holds ")[1])
    the runs of sweep 'first'
    """
    held = Path(out) / "spec.toml"
    if not force and (Path(out) / "specs").is_dir() and (Path(out) / "sweeps").is_dir():
        raise ValueError(f"out folder {out} holds a comparison (specs/, sweeps/ of coverage-ctrl compare): choose "
                         "another --out, or pass --force to run this sweep there")
    if force or not held.is_file():
        return
    try:
        other = tomllib.loads(held.read_text()).get("name") or "(unnamed)"
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"out folder {out} holds a spec.toml that cannot be read ({exc}): choose another --out, "
                         "or pass --force to run this sweep there") from exc
    if other != name:
        raise ValueError(f"out folder {out} holds the runs of sweep {other!r} ({held}), not of {name!r}: choose "
                         "another --out, or pass --force to take the folder over (this sweep's spec.toml and "
                         "table.csv replace the other's; the other's stored runs stay, reused only by a run of the "
                         "same parameters)")


def open_out(out: str | os.PathLike[str], spec_path: str | os.PathLike[str], name: str | None = None) -> None:
    """Create ``out/runs``, drop temporaries left by a killed write, keep a copy of the spec
    (``out/spec.toml``; with a first line ``name = ...`` if the spec has no name of its own, so that
    :func:`check_out` knows whose runs the folder holds).

    Parameters
    ----------
    out : path-like
        The sweep's output folder.
    spec_path : path-like
        The TOML spec, copied to ``out/spec.toml``.
    name : str, optional
        The sweep's name, written into the copy when the spec has none (default: the spec file's stem).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     open_out(Path(d) / "o", "benchmarks/sweeps/smoke.toml")
    ...     sorted(p.name for p in (Path(d) / "o").iterdir())
    ['runs', 'spec.toml']
    """
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    for stale in (out / "runs").glob(".*.tmp"):  # left by a run killed mid-write: never renamed
        stale.unlink(missing_ok=True)
    text = Path(spec_path).read_text()
    if "name" not in tomllib.loads(text):
        label = name if name is not None else Path(spec_path).stem
        text = f"name = {json.dumps(label)}  # the spec file's name (added by coverage-ctrl)\n" + text
    write_text(out / "spec.toml", text)


def write_table(out: str | os.PathLike[str], records: list[dict[str, Any]]) -> Any:
    """``out/table.csv``: the records in the order given, :data:`TABLE_COLUMNS` first; returns the table.

    Parameters
    ----------
    out : path-like
        The sweep's output folder.
    records : list of dict
        The runs, in grid order.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     list(write_table(d, [{"final_H": 2.0, "id": "a", "controller": "lloyd"}]).columns)
    ['id', 'controller', 'final_H']
    """
    import pandas as pd

    table = pd.DataFrame(records)
    if len(table):
        first = [c for c in TABLE_COLUMNS if c in table.columns]
        table = table[first + sorted(set(table.columns) - set(first))]
    write_csv(Path(out) / "table.csv", table)
    return table
