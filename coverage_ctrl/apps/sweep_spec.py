"""A sweep's spec: the TOML grid, checked against its schema and expanded into runs with stable ids.

The schema is a pair of pydantic models (:class:`SpecModel`, :class:`GridModel`): strict types
(``seeds = [1.7]``, ``n = true`` and ``duration = "long"`` are refused, an integer stands for a
float), ranges and unknown keys. Every refusal is a ``ValueError`` naming the key, the valid values
(:data:`TOP_KEYS`, :data:`GRID_KEYS`) and the value given.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import pydantic
from pydantic import BaseModel, ConfigDict, Field

from ..simulation import registry
from ..simulation.imperfections import imperfection_levels

__all__ = ["GRID_KEYS", "MAX_RUNS", "TOP_KEYS", "GridModel", "SpecModel", "SweepSpec", "describe_run", "load_spec",
           "run_id", "validate_spec"]

#: A grid of more runs than this is refused before it is expanded (found: 2e7 runs took 2.6 GB to expand).
MAX_RUNS = 1_000_000
#: Top-level keys of a spec and their valid values (for messages).
TOP_KEYS = {"name": "a non-empty string", "duration": "a number > 0 (s)", "eps": "a number in (0, 1]",
            "claims": "true or false (measure every claim of the vocabulary per run)", "grid": "a table"}
#: Grid keys: (default, description of the valid values).
GRID_KEYS: dict[str, tuple[list[Any], str]] = {
    "controllers": (["blf-sign"], "names of registered controllers"),
    "scenarios": (["paper"], "names of registered scenarios"),
    "seeds": ([0], "integers >= 0"),
    "dt": ([0.05], "numbers > 0 (s)"),
    "gains": ([1.0], "numbers > 0"),
    "n": ([6], "integers from 1 to 100000"),
}

_Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
_Seed = Annotated[int, Field(ge=0)]
_Agents = Annotated[int, Field(ge=1, le=100_000)]


def _listed(kind: Any) -> Any:
    """A grid entry: one value or a non-empty list of them (a scalar stands for a one-element list)."""
    return kind | Annotated[list[kind], Field(min_length=1)]


class GridModel(BaseModel):
    """The ``[grid]`` table: the values each run parameter takes (defaults: :data:`GRID_KEYS`).

    Examples
    --------
    >>> GridModel.model_validate({"seeds": [0, 1], "dt": 0.05}).seeds
    [0, 1]
    >>> try:
    ...     GridModel.model_validate({"seeds": [1.7]})
    ... except pydantic.ValidationError as exc:
    ...     print(exc.errors()[-1]["loc"], exc.errors()[-1]["msg"])
    ('seeds', 'list[constrained-int]', 0) Input should be a valid integer
    """

    model_config = ConfigDict(strict=True, extra="forbid")

    controllers: _listed(str) = GRID_KEYS["controllers"][0]
    scenarios: _listed(str) = GRID_KEYS["scenarios"][0]
    seeds: _listed(_Seed) = GRID_KEYS["seeds"][0]
    dt: _listed(_Positive) = GRID_KEYS["dt"][0]
    gains: _listed(_Positive) = GRID_KEYS["gains"][0]
    n: _listed(_Agents) = GRID_KEYS["n"][0]
    imperfections: dict[str, Any] | None = None


class SpecModel(BaseModel):
    """A whole spec: its name, horizon, convergence threshold and grid.

    Examples
    --------
    >>> SpecModel.model_validate({"name": "tiny", "grid": {}}).eps
    0.01
    """

    model_config = ConfigDict(strict=True, extra="forbid")

    name: Annotated[str, Field(min_length=1, pattern=r"\S")] | None = None
    duration: _Positive | None = None
    eps: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = 0.01
    claims: bool = False
    grid: GridModel


def _message(path: Any, err: dict[str, Any], errors: list[dict[str, Any]]) -> str:
    """One pydantic error as the spec's one-line message: the key, its valid values and the value given."""
    loc = [p for p in err["loc"] if not (isinstance(p, str) and (p.startswith(("list[", "function-")) or p in (
        "str", "int", "float", "bool")))]
    got = err.get("input")
    if err["type"] == "extra_forbidden":
        where = "grid keys" if loc[0] == "grid" else "top-level key(s)"
        valid = [*GRID_KEYS, "imperfections"] if loc[0] == "grid" else list(TOP_KEYS)
        unknown = sorted(str(e["loc"][-1]) for e in errors
                         if e["type"] == "extra_forbidden" and len(e["loc"]) == len(err["loc"]))
        return f"{path}: unknown {where} {unknown}; valid: {', '.join(valid)}"
    if loc == ["grid"] or (loc and loc[0] == "grid" and err["type"] == "missing"):
        return f"{path}: needs a [grid] table; got {'nothing' if err['type'] == 'missing' else repr(got)}"
    if loc[0] == "grid" and len(loc) >= 2 and loc[1] in GRID_KEYS:
        key = loc[1]
        if err["type"] == "too_short":
            return (f"{path}: grid.{key} is an empty list; give at least one value or leave it out "
                    f"(default {GRID_KEYS[key][0]})")
        return f"{path}: grid.{key} must hold {GRID_KEYS[key][1]}; got {got!r}"
    if loc[0] == "grid" and len(loc) >= 2 and loc[1] == "imperfections":
        return f"{path}: grid.imperfections must be a table of kinds and levels; got {got!r}"
    key = str(loc[0])
    extra = " (a fraction of the diameter)" if key == "eps" else ""
    return f"{path}: {key} must be {TOP_KEYS.get(key, 'valid')}{extra}; got {got!r}"


def _best_error(exc: pydantic.ValidationError) -> dict[str, Any]:
    """The error to report: for a grid entry (one value or a list), the one about the list's element."""
    errors = exc.errors(include_url=False)
    for err in errors:  # a union of scalar | list: prefer the error inside the list (it names the element)
        if any(isinstance(p, int) for p in err["loc"]) or err["type"] in ("too_short", "extra_forbidden"):
            return err
    return errors[-1] if errors[0]["loc"][:1] == ("grid",) and len(errors) > 1 else errors[0]


def validate_spec(raw: dict[str, Any], path: Any = "<spec>") -> dict[str, Any]:
    """Check a parsed spec against the schema; return ``{key: value}`` with the grid as lists.

    Every mistake is a ``ValueError`` naming the key and the value: unknown keys, wrong
    types (``seeds = [1.7]``, ``n = true``, ``duration = "long"``), values out of range,
    empty or repeated lists, and controllers or scenarios that are not registered.

    Parameters
    ----------
    raw : dict
        The parsed TOML.
    path : str or path-like, optional
        Where it came from, for messages (and the default name).

    Examples
    --------
    >>> validate_spec({"grid": {"seeds": [0, 1], "n": 4}})["grid"]["n"]
    [4]
    >>> validate_spec({"grid": {"seeds": [1.7]}})
    Traceback (most recent call last):
    ...
    ValueError: <spec>: grid.seeds must hold integers >= 0; got 1.7
    """
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: a spec is a table of keys; got {raw!r}")
    try:
        spec = SpecModel.model_validate(raw)
    except pydantic.ValidationError as exc:
        raise ValueError(_message(path, _best_error(exc), exc.errors(include_url=False))) from None
    grid: dict[str, list[Any]] = {}
    for key in GRID_KEYS:
        vals = getattr(spec.grid, key)
        vals = vals if isinstance(vals, list) else [vals]
        vals = [float(v) for v in vals] if key in ("dt", "gains") else vals
        if len(set(vals)) != len(vals):
            raise ValueError(f"{path}: grid.{key} repeats a value; got {vals}")
        grid[key] = vals
    for key, table, what in (("controllers", registry.CONTROLLERS, "controller"),
                             ("scenarios", registry.SCENARIOS, "scenario")):
        for name in grid[key]:
            if name not in table:
                names = sorted(table) if key == "controllers" else list(table)
                raise ValueError(f"{path}: grid.{key}: {what} {name!r} is not one of {names}")
    imperfections = spec.grid.imperfections
    if imperfections is not None:
        imperfection_levels(imperfections, where=str(path))  # checked here: a bad table is a spec mistake
    name = spec.name if spec.name is not None else Path(str(path)).stem
    return {"name": name, "duration": spec.duration, "eps": float(spec.eps), "grid": grid,
            "imperfections": imperfections, "claims": spec.claims}


@dataclass(frozen=True)
class SweepSpec:
    """A validated spec: its name and the expanded runs, in grid order.

    Attributes
    ----------
    name : str
        The sweep's name.
    runs : list of dict
        Each run's parameters (``controller``, ``scenario``, ``seed``, ``dt``, ``gain``, ``n``, ...).
    duration : float or None
        The horizon of every run (s); ``None``: each scenario's own.
    eps : float
        The convergence threshold, relative to the region's diameter.

    Examples
    --------
    The paper scenario is unseeded, so two seeds give one run per controller:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with open(f"{d}/tiny.toml", "w") as fh:
    ...         _ = fh.write('name = "tiny"\\nduration = 1.0\\n[grid]\\n'
    ...                      'controllers = ["lloyd", "blf-sign"]\\nseeds = [0, 1]\\n')
    ...     spec = load_spec(f"{d}/tiny.toml")
    >>> isinstance(spec, SweepSpec), spec.name, spec.duration, len(spec.runs)
    (True, 'tiny', 1.0, 2)
    >>> [(r["controller"], r["scenario"], r["seed"]) for r in spec.runs]
    [('lloyd', 'paper', 0), ('blf-sign', 'paper', 0)]
    """

    name: str
    runs: list[dict[str, Any]]
    duration: float | None
    eps: float


def load_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """Read and validate a TOML sweep spec (:func:`validate_spec`); expand its grid in a fixed order.

    Parameters
    ----------
    path : path-like
        The TOML file.

    Raises
    ------
    ValueError
        The file cannot be read or parsed, or the spec is invalid (the message names the key).

    Examples
    --------
    >>> spec = load_spec("benchmarks/sweeps/smoke.toml")
    >>> spec.name, len(spec.runs), spec.runs[0]["controller"]
    ('smoke', 15, 'blf-sign')
    """
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"cannot read sweep spec {str(path)!r}: {exc}") from exc
    spec = validate_spec(raw, path)
    g, duration, eps = spec["grid"], spec["duration"], spec["eps"]
    bound = math.prod(len(v) for v in g.values())  # an upper bound on the runs, before expanding anything
    if bound > MAX_RUNS:
        sizes = " x ".join(f"{len(v)} {k}" for k, v in g.items())
        raise ValueError(f"{path}: the grid has up to {bound:,} runs ({sizes}), more than {MAX_RUNS:,}: split it "
                         "into several sweeps")
    ns, seeds = g["n"], g["seeds"]
    scenarios = registry.SCENARIOS
    runs = []
    for c, s, seed, dt, gain, n in itertools.product(g["controllers"], g["scenarios"], seeds, g["dt"],
                                                     g["gains"], ns):
        if not scenarios[s].sized and n != ns[0]:
            continue  # these scenarios fix their own N: one run, not one per n
        if not scenarios[s].seeded and seed != seeds[0]:
            continue  # and an unseeded one (the paper's) has one run, not one per seed
        runs.append({"controller": c, "scenario": s, "seed": seed, "dt": dt, "gain": gain,
                     "n": n if scenarios[s].sized else None,
                     "duration": duration, "eps": eps, **_fingerprints(c, s),
                     **({"claims": True} if spec["claims"] else {})})  # absent otherwise: old run ids stay
    if spec["imperfections"] is not None:  # one imperfection at a time (coverage_ctrl.simulation.imperfections)
        levels = imperfection_levels(spec["imperfections"], where=str(path))
        seeded = [{**r, "seed": sd} for r in runs
                  for sd in (seeds if not scenarios[r["scenario"]].seeded else [r["seed"]])]
        runs = [{**r, "imperfection": kind, "level": level} for r in seeded for kind, level in levels]
    return SweepSpec(name=spec["name"], runs=runs, duration=duration, eps=eps)


def _fingerprints(controller: str, scenario: str) -> dict[str, str]:
    """The fingerprints of the user-registered specs a run uses (none for the package's own)."""
    out = {}
    for key, spec in (("controller_fingerprint", registry.CONTROLLERS[controller]),
                      ("scenario_fingerprint", registry.SCENARIOS[scenario])):
        if not registry.is_builtin(spec):
            out[key] = registry.fingerprint(spec)
    return out


def run_id(params: dict[str, Any]) -> str:
    """A stable id: the first 16 hex digits of the SHA-256 of the sorted parameters.

    Parameters
    ----------
    params : dict
        One of :attr:`SweepSpec.runs`.

    Examples
    --------
    >>> run_id({"a": 1, "b": 2.0}) == run_id({"b": 2.0, "a": 1})
    True
    """
    return hashlib.sha256(json.dumps(params, sort_keys=True).encode()).hexdigest()[:16]


def describe_run(params: dict[str, Any]) -> str:
    """``run <id> (controller on scenario, seed, dt, gain[, n])``, for messages.

    Parameters
    ----------
    params : dict
        One of :attr:`SweepSpec.runs`.

    Examples
    --------
    >>> describe_run({"controller": "lloyd", "scenario": "paper", "seed": 0, "dt": 0.05, "gain": 1.0})[21:]
    '(lloyd on paper, seed=0, dt=0.05, gain=1)'
    """
    n = f", n={params['n']}" if params.get("n") is not None else ""
    return (f"run {run_id(params)} ({params['controller']} on {params['scenario']}, seed={params['seed']}, "
            f"dt={params['dt']:g}, gain={params['gain']:g}{n})")


