"""Audit of robot-experiment logs in the authors' format.

Format: frames separated by a line starting with ``Logging``; in a frame, one line
per robot::

    AgentID, Timestamp [ms], CoordX [mm], CoordY [mm], Theta [rad], VirtualMassX [mm],
    VirtualMassY [mm], CVTX [mm], CVTY [mm], W, Vk

Robots may come in any order. :func:`read_robot_log` never fails on bad content: a
line that does not parse, a frame that repeats a robot or lacks one, a line from a robot
that is not part of the experiment (an id seen in fewer than a tenth of the frames), are
counted and reported; a stray robot's lines are set aside, never the frames of the
known robots. A robot is known by every line whose id parses, usable or not, so a robot
whose lines are all unusable is missing from every frame, not dropped from the experiment.
A ``W`` of ``inf`` is a reading (an input-bound violation), not a malformed line.

:func:`audit_log` recomputes every complete frame's Voronoi centroids and BLF values from
the logged virtual centres and checks the input and state constraints. It counts against
what the log holds: its verdict is INCONCLUSIVE, not PASS, with the reasons named
(:meth:`AuditReport.inconclusive_reasons`), when fewer than :data:`MIN_CHECKED` of the
log's frames, or of its robot lines, could be checked, when a robot's lines are mostly
unusable, or when the robots declared (``n_agents``, ``robot_ids``) are not the robots
logged. :func:`write_robot_log` writes a simulation in the same format (for tests and
for comparing with real logs).
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._common.atomic import atomic_path
from .._common.progress import Progress
from ..control.blf import blf_values
from ..geometry.density import Density, Uniform
from ..geometry.region import Region
from ..geometry.tessellation import tessellate
from ..simulation.run import SimulationResult
from .verdicts import Verdict

__all__ = ["MIN_CHECKED", "OMEGA_UNITS", "AuditReport", "RobotLog", "audit_log", "read_robot_log", "write_robot_log"]

COLUMNS = ("agent_id", "t_ms", "x", "y", "theta", "z_x", "z_y", "c_x", "c_y", "w", "vk")
W_COLUMN = COLUMNS.index("w")
#: Columns of :attr:`AuditReport.frames`.
FRAME_COLUMNS = ("frame", "agent", "t_ms", "tessellated", "c_x", "c_y", "c_x_logged", "c_y_logged", "centroid_err",
                 "V_k", "V_k_logged", "V_err", "slack", "u_rad_s", "u_logged")
#: Factors from a log's turn-rate unit to rad/s.
OMEGA_UNITS = {"rad/s": 1.0, "deg/s": np.pi / 180.0}
#: Default smallest fraction of a log's frames that must be fully checked for a PASS.
MIN_CHECKED = 0.9
#: A robot id is one of the experiment's if it appears in at least this fraction of the non-empty frames.
KNOWN_ROBOT_SHARE = 0.1


@dataclass(frozen=True, eq=False)
class RobotLog:
    """A parsed log.

    Attributes
    ----------
    rows : pandas.DataFrame
        One row per parsed robot line, columns ``frame`` and :data:`COLUMNS`.
    n_frames : int
        Frames found (``Logging`` separators, plus a leading frame if data precedes one).
    complete : tuple of int
        Frames holding every robot exactly once.
    problems : dict
        Counts: ``malformed_lines``, ``incomplete_frames``, ``duplicate_agent_frames``,
        ``empty_frames``, ``unknown_robot_lines``.
    agents : tuple of int
        The experiment's robot IDs, sorted (``rows`` holds only their lines).
    unknown_agents : tuple of int
        IDs seen in too few frames to be one of the experiment's robots; their lines are
        counted in ``problems["unknown_robot_lines"]`` and left out of ``rows``.
    examples : tuple of str
        A few of the offending lines or frames, for the report.
    data_lines : int
        Non-empty lines that are not ``Logging`` separators: every robot line the log holds,
        usable or not (the denominator of :attr:`AuditReport.line_fraction`).
    lines_per_agent : dict
        Per robot of :attr:`agents`: its lines, usable or not (a line counts for a robot when its id parses).
    bad_lines_per_agent : dict
        Per robot of :attr:`agents`: its lines that were malformed.
    declared : int or None
        The number of robots declared (``n_agents``, or the length of ``robot_ids``); None if inferred.
    stray_rows : pandas.DataFrame or None
        The usable lines set aside (robots not of :attr:`agents`), columns as :attr:`rows`: still checked
        against the constraints, so that a stray that breaks one never hides behind a PASS.
    undeclared : tuple of int
        With robots declared: ids left out of the declaration although seen in at least
        :data:`KNOWN_ROBOT_SHARE` of the frames (robots of the experiment, by the log).

    Examples
    --------
    A log of two robots over two frames; the second frame lacks robot 2.

    >>> import tempfile
    >>> text = ("Logging\\n1, 0, 1, 1, 0, 1, 1, 1, 1, 0, 0\\n2, 0, 3, 3, 0, 3, 3, 3, 3, 0, 0\\n"
    ...         "Logging\\n1, 50, 1, 1, 0, 1, 1, 1, 1, 0, 0\\n")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with open(f"{d}/run.log", "w") as fh:
    ...         _ = fh.write(text)
    ...     log = read_robot_log(f"{d}/run.log")
    >>> isinstance(log, RobotLog), log.n_frames, log.agents, log.complete
    (True, 2, (1, 2), (0,))
    >>> log.problems["incomplete_frames"], len(log.rows)
    (1, 3)
    """

    rows: Any
    n_frames: int
    complete: tuple[int, ...]
    problems: dict[str, int]
    agents: tuple[int, ...]
    examples: tuple[str, ...] = field(default=())
    unknown_agents: tuple[int, ...] = field(default=())
    data_lines: int = 0
    lines_per_agent: dict[int, int] = field(default_factory=dict)
    bad_lines_per_agent: dict[int, int] = field(default_factory=dict)
    declared: int | None = None
    stray_rows: Any = None
    undeclared: tuple[int, ...] = field(default=())


def _known_robots(rows: Any, n_agents: int | None, robot_ids: tuple[int, ...] | None = None) -> tuple[int, ...]:
    """The experiment's robots: ids in at least :data:`KNOWN_ROBOT_SHARE` of the non-empty frames.

    ``rows`` holds the frame and id of every line whose id parses (usable or not). With ``robot_ids``,
    those; with ``n_agents``, the ``n_agents`` ids seen in the most frames (ties: smaller id first;
    fewer if fewer are logged).
    """
    if robot_ids is not None:
        return tuple(sorted(robot_ids))
    if not len(rows):
        return ()
    per_id = rows.groupby("agent_id").frame.nunique()
    if n_agents is not None:
        ranked = sorted(per_id.items(), key=lambda kv: (-kv[1], kv[0]))
        return tuple(sorted(int(k) for k, _ in ranked[:n_agents]))
    frames = rows.frame.nunique()
    return tuple(sorted(int(k) for k, c in per_id.items() if c >= KNOWN_ROBOT_SHARE * frames))


def _parse_id(field_text: str) -> int | None:
    try:
        v = float(field_text)
    except ValueError:
        return None
    return int(v) if np.isfinite(v) and v == int(v) else None


class _ParsedLines(NamedTuple):
    """What :func:`_parse_lines` read: usable lines, every line's id where it parses, counts, examples."""

    records: list[tuple]
    ids_seen: list[tuple[int, int, bool]]  # (frame, id, usable) of every line whose id parses
    data_lines: int
    n_frames: int
    malformed: int
    examples: list[str]


def _declared(n_agents: int | None, robot_ids: Any) -> tuple[tuple[int, ...] | None, int | None]:
    """``robot_ids`` checked and as ints, and the number of robots declared (None: inferred)."""
    if n_agents is not None and (isinstance(n_agents, bool) or not isinstance(n_agents, int) or n_agents < 1):
        raise ValueError(f"n_agents must be an integer >= 1; got {n_agents!r}")
    if robot_ids is None:
        return None, n_agents
    ids = tuple(robot_ids)
    if not ids or any(isinstance(i, bool) or not isinstance(i, int | np.integer) for i in ids) \
            or len(set(ids)) != len(ids):
        raise ValueError(f"robot_ids must be distinct integers, at least one; got {robot_ids!r}")
    if n_agents is not None and n_agents != len(ids):
        raise ValueError(f"n_agents ({n_agents}) must equal the number of robot_ids ({len(ids)}) when both are given")
    return tuple(int(i) for i in ids), len(ids)


def _parse_lines(path: str | os.PathLike[str]) -> _ParsedLines:
    """Every line of a log: frames split at ``Logging``, robot lines parsed or counted as malformed."""
    examples: list[str] = []
    records: list[tuple] = []
    ids_seen: list[tuple[int, int, bool]] = []
    data_lines = malformed = 0
    frame, seen_separator = 0, False
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, raw in enumerate(fh, 1):
            line = raw.strip()
            if not line:
                continue
            if line.startswith("Logging"):
                if seen_separator or records:
                    frame += 1
                seen_separator = True
                if line[len("Logging"):].strip():  # a robot line glued onto the separator: counted, never lost
                    data_lines += 1
                    malformed += 1
                    if len(examples) < 5:
                        examples.append(f"line {lineno}: text after the Logging separator: {line[:120]!r}")
                continue
            data_lines += 1
            parts = [p.strip() for p in line.split(",")]
            rid = _parse_id(parts[0])
            try:
                vals = _parse_values(parts, rid)
            except ValueError as exc:
                malformed += 1
                if rid is not None:
                    ids_seen.append((frame, rid, False))
                if len(examples) < 5:
                    examples.append(f"line {lineno}: {exc}: {line[:120]!r}")
                continue
            ids_seen.append((frame, rid, True))
            records.append((frame, rid, *vals[1:], lineno))
    n_frames = frame + 1 if (ids_seen or records or seen_separator) else 0
    return _ParsedLines(records, ids_seen, data_lines, n_frames, malformed, examples)


def _parse_values(parts: list[str], rid: int | None) -> list[float]:
    """A robot line's fields as numbers, or ``ValueError`` saying what is wrong (``W`` may be infinite)."""
    if len(parts) != len(COLUMNS):
        raise ValueError(f"{len(parts)} fields, expected {len(COLUMNS)}")
    vals = [float(p) for p in parts]
    finite = np.isfinite(vals)
    finite[W_COLUMN] = not np.isnan(vals[W_COLUMN])  # an infinite input is a reading, out of bounds
    if not finite.all():
        bad = ", ".join(c for c, ok in zip(COLUMNS, finite, strict=True) if not ok)
        raise ValueError(f"non-finite value in {bad}")
    if rid is None:
        raise ValueError(f"robot id {parts[0]!r} is not an integer")
    return vals


def _complete_frames(rows: Any, n_frames: int, n_agents: int, problems: Counter, examples: list[str]) -> list[int]:
    """The frames holding every one of ``n_agents`` robots exactly once; the others counted in ``problems``."""
    complete = []
    counts = rows.groupby("frame").agent_id.agg(["size", "nunique"]) if len(rows) else None
    for f in range(n_frames):
        if counts is None or f not in counts.index:
            problems["empty_frames"] += 1
            continue
        size, uniq = counts.loc[f]
        if size != uniq:
            problems["duplicate_agent_frames"] += 1
            if len(examples) < 5:
                examples.append(f"frame {f}: a robot appears more than once")
        elif uniq < n_agents:
            problems["incomplete_frames"] += 1
            if len(examples) < 5:
                examples.append(f"frame {f}: {uniq} of {n_agents} robots")
        else:
            complete.append(f)
    return complete


def read_robot_log(path: str | os.PathLike[str], n_agents: int | None = None,
                   robot_ids: tuple[int, ...] | None = None) -> RobotLog:
    """Parse a robot log; never raises on malformed content.

    Parameters
    ----------
    path : path-like
    n_agents : int, optional
        Robots per complete frame; default: the robots seen in at least a tenth of the
        non-empty frames (an id seen less often is a stray: its lines are set aside and
        counted, the frames it appears in are kept). A frame is complete only with
        ``n_agents`` robots: if the log holds fewer, no frame is.
    robot_ids : tuple of int, optional
        The experiment's robot ids (implies ``n_agents = len(robot_ids)``); lines of other ids are strays.

    Examples
    --------
    A malformed line is counted, not raised:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with open(f"{d}/run.log", "w") as fh:
    ...         _ = fh.write("Logging\\n7, 0, 1, 1, 0, 1, 1, 1, 1, 0, 0\\n7, 0, oops\\n")
    ...     log = read_robot_log(f"{d}/run.log")
    >>> log.n_frames, log.agents, log.complete, log.problems["malformed_lines"]
    (1, (7,), (0,), 1)
    >>> log.examples
    ("line 3: 3 fields, expected 11: '7, 0, oops'",)
    """
    import pandas as pd

    robot_ids, declared = _declared(n_agents, robot_ids)
    problems = Counter(malformed_lines=0, incomplete_frames=0, duplicate_agent_frames=0, empty_frames=0,
                       unknown_robot_lines=0)
    parsed = _parse_lines(path)
    problems["malformed_lines"] = parsed.malformed
    examples = list(parsed.examples)
    records, ids_seen, data_lines, n_frames = parsed.records, parsed.ids_seen, parsed.data_lines, parsed.n_frames
    rows = pd.DataFrame.from_records(records, columns=("frame", *COLUMNS, "lineno"))
    seen = pd.DataFrame.from_records(ids_seen, columns=("frame", "agent_id", "usable"))
    agents = _known_robots(seen, n_agents, robot_ids)
    mine = seen[seen.agent_id.isin(agents)]
    lines_per_agent = {a: int((mine.agent_id == a).sum()) for a in agents}
    bad_per_agent = {a: int(((mine.agent_id == a) & ~mine.usable).sum()) for a in agents}
    stray = rows[~rows.agent_id.isin(agents)] if len(rows) else rows
    unknown = tuple(sorted(int(a) for a in stray.agent_id.unique())) if len(stray) else ()
    # robots the log itself would call the experiment's (the inferred rule) but the declaration leaves out
    undeclared = tuple(sorted(set(_known_robots(seen, None)) - set(agents))) if declared is not None else ()
    if len(stray):
        problems["unknown_robot_lines"] = len(stray)
        why = "not one of the declared robots" if declared is not None else \
            f"not one of the experiment's {len(agents)} robots (seen in too few frames)"
        for r in stray.head(max(0, 5 - len(examples))).itertuples():
            examples.append(f"line {r.lineno}: robot {r.agent_id} is {why}; line set aside")
        rows = rows[rows.agent_id.isin(agents)]
    rows = rows.drop(columns="lineno").reset_index(drop=True)
    n_agents = declared if declared is not None else len(agents)  # a frame needs every declared robot
    complete = _complete_frames(rows, n_frames, n_agents, problems, examples)
    return RobotLog(rows=rows, n_frames=n_frames, complete=tuple(complete), problems=dict(problems),
                    agents=agents, examples=tuple(examples), unknown_agents=unknown, data_lines=data_lines,
                    lines_per_agent=lines_per_agent, bad_lines_per_agent=bad_per_agent, declared=declared,
                    stray_rows=stray.drop(columns="lineno").reset_index(drop=True) if len(stray) else None,
                    undeclared=undeclared)


@dataclass(frozen=True, eq=False)
class AuditReport:
    """Result of :func:`audit_log`.

    Attributes
    ----------
    summary : pandas.DataFrame
        One row per robot: ``agent, lines, frames, centroid_err_median, centroid_err_max,
        V_err_median, V_err_max, u_max, u_max_rad_s, w_max_rad_s, input_ok, min_slack,
        state_ok`` (lengths in the log's units, ``u_max`` in the log's turn-rate unit): the input
        and the slack over every usable line (``lines``), the errors over the ``frames`` checked.
    frames : pandas.DataFrame
        Per audited frame and robot: time, recomputed and logged centroid and ``V_k``,
        their differences, the slack and the input in rad/s.
    log : RobotLog
    unusable_frames : int
        Complete frames that could not be tessellated (a centre outside, duplicates).
    omega_unit : str
    min_checked : float
        Smallest fraction of the log's frames that must be fully checked for a PASS.
    stray_findings : tuple of str
        Constraints broken by the lines of robots set aside as strays (each an inconclusive reason).

    Examples
    --------
    >>> import tempfile
    >>> from coverage_ctrl import BLFController, Region, simulate
    >>> from coverage_ctrl.simulation.scenarios import random_scenario
    >>> s = random_scenario(Region.rectangle(0, 0, 10, 10), 2, seed=0)
    >>> res = simulate(s, BLFController(), duration=0.1)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     log = read_robot_log(write_robot_log(res, f"{d}/run.log", omega_unit="rad/s"))
    >>> rep = audit_log(log, s.region, w_max=float(s.w_max[0]))
    >>> isinstance(rep, AuditReport), rep.frames_checked, rep.checked_fraction
    (True, 11, 1.0)
    >>> str(rep.verdict), rep.ok, sum(rep.skipped().values())
    ('PASS', True, 0)
    """

    summary: Any
    frames: Any
    log: RobotLog
    unusable_frames: int
    omega_unit: str
    min_checked: float = MIN_CHECKED
    stray_findings: tuple[str, ...] = ()

    @property
    def frames_checked(self) -> int:
        """Frames fully checked: complete (every robot once) and tessellable."""
        return len(self.log.complete) - self.unusable_frames

    @property
    def checked_fraction(self) -> float:
        """``frames_checked`` over every frame of the log (0 for an empty log)."""
        return self.frames_checked / self.log.n_frames if self.log.n_frames else 0.0

    @property
    def lines_checked(self) -> int:
        """Robot lines in the frames fully checked."""
        return int(self.frames.tessellated.sum()) if len(self.frames) else 0

    @property
    def line_fraction(self) -> float:
        """``lines_checked`` over every robot line the log holds, usable or not (0 for an empty log): a log
        whose separators were garbled, or whose lines are mostly unusable, has few frames but many lines."""
        return self.lines_checked / self.log.data_lines if self.log.data_lines else 0.0

    def inconclusive_reasons(self) -> list[str]:
        """Why the log does not support a PASS, one sentence each (empty: it does).

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as d:
        ...     with open(f"{d}/run.log", "w") as fh:
        ...         _ = fh.write("Logging\\n1, 0, 1, 1, 0, 1, 1, 1, 1, 0, 0\\n2, 0, 3, 3, 0, 3, 3, 3, 3, nan, 0\\n")
        ...     rep = audit_log(read_robot_log(f"{d}/run.log"), Region.rectangle(0, 0, 4, 4), w_max=1.0)
        >>> rep.verdict.name, rep.inconclusive_reasons()[-1]
        ('INCONCLUSIVE', 'robot 2: 1 of its 1 lines are unusable')
        """
        log, need = self.log, self.min_checked
        reasons = []
        if log.declared is not None and len(log.lines_per_agent) and min(log.lines_per_agent.values()) == 0:
            missing = [a for a, n in log.lines_per_agent.items() if n == 0]
            reasons.append(f"robots {missing} were declared but have no line in the log")
        elif log.declared is not None and len(log.agents) < log.declared:
            reasons.append(f"{log.declared} robots were declared but the log holds {len(log.agents)} "
                           f"({list(log.agents)})")
        if self.frames_checked == 0 or self.checked_fraction < need:
            reasons.append(f"only {self.frames_checked} of the log's {log.n_frames} frames could be checked "
                           f"({self.checked_fraction:.1%}; a PASS needs {need:.0%})")
        if self.line_fraction < need:
            reasons.append(f"only {self.lines_checked} of the log's {log.data_lines} robot lines are in checked "
                           f"frames ({self.line_fraction:.1%}; a PASS needs {need:.0%})")
        for a in log.agents:
            bad, total = log.bad_lines_per_agent.get(a, 0), log.lines_per_agent.get(a, 0)
            if total and bad > (1 - need) * total:
                reasons.append(f"robot {a}: {bad} of its {total} lines are unusable")
        if log.undeclared:
            reasons.append(f"robots {list(log.undeclared)} are in at least {KNOWN_ROBOT_SHARE:.0%} of the frames "
                           "but not among the robots declared")
        reasons += list(self.stray_findings)
        return reasons

    def skipped(self) -> dict[str, int]:
        """Frames not fully checked, by reason (the counts add up to ``n_frames - frames_checked``)."""
        p = self.log.problems
        return {"incomplete": p["incomplete_frames"], "repeated robot": p["duplicate_agent_frames"],
                "empty": p["empty_frames"], "not tessellable": self.unusable_frames}

    @property
    def violated(self) -> bool:
        """Some robot of the experiment broke the input bound or the state constraint on a usable line, in any
        frame (neither check needs the cells, nor a complete frame)."""
        s = self.summary
        return bool(len(s) and not (s.input_ok.all() and s.state_ok.all()))

    @property
    def verdict(self) -> Verdict:
        """``FAIL`` on any violation by a robot of the experiment; else ``INCONCLUSIVE`` when there is any
        :meth:`inconclusive_reasons`; else ``PASS``."""
        if self.violated:
            return Verdict.FAIL
        if self.inconclusive_reasons():
            return Verdict.INCONCLUSIVE
        return Verdict.PASS

    def v_rises(self) -> dict[str, float]:
        """How often and how much the recomputed ``V = sum_k V_k`` rose between audited frames.

        The paper claims ``V' <= 0`` (eq. 14); a real, sampled system need not comply.
        Returns ``transitions``, ``rises`` (count), ``max_rise``, ``total_rise`` and
        ``V_first``, ``V_last`` (length units of the log).
        """
        V = self.frames.groupby("frame").V_k.sum(min_count=1).dropna().to_numpy()  # untessellable: no V
        d = np.diff(V)
        rises = d[d > 0]
        return {"transitions": float(d.size), "rises": float(rises.size),
                "max_rise": float(rises.max()) if rises.size else 0.0,
                "total_rise": float(rises.sum()), "V_first": float(V[0]) if V.size else float("nan"),
                "V_last": float(V[-1]) if V.size else float("nan")}

    @property
    def ok(self) -> bool:
        """The verdict is PASS: enough frames checked, every robot kept both constraints."""
        return self.verdict.is_pass


def audit_log(log: RobotLog, region: Region, *, omega_unit: str = "rad/s", w_max: float,
              density: Density | None = None, progress: bool = False,
              min_checked: float = MIN_CHECKED) -> AuditReport:
    """Recompute centroids and ``V_k`` of every complete frame; check the constraints.

    Parameters
    ----------
    log : RobotLog
    region : Region
        The experiment's region, in the log's length unit.
    omega_unit : {"rad/s", "deg/s"}
        Unit of the log's ``W`` column.
    w_max : float
        Turn-rate bound in rad/s.
    density : Density, optional
    progress : bool
    min_checked : float
        In [0, 1]: the verdict is INCONCLUSIVE when fewer than this fraction of the log's
        frames could be checked (default :data:`MIN_CHECKED`).

    Examples
    --------
    Audit the log of a simulated run (written in the authors' format): the recomputed
    centroids agree with the logged ones and both constraints hold.

    >>> import tempfile
    >>> from coverage_ctrl import BLFController, scenarios, simulate
    >>> s = scenarios.lab(1)
    >>> res = simulate(s, BLFController(switching="sigmoid", eps=2.0), duration=1.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     log = read_robot_log(write_robot_log(res, f"{d}/run.log", omega_unit="deg/s"))
    >>> rep = audit_log(log, s.region, omega_unit="deg/s", w_max=1.6)
    >>> len(rep.summary), bool(rep.summary.input_ok.all() and rep.summary.state_ok.all())
    (6, True)
    >>> bool(rep.summary.centroid_err_max.max() < 1e-5)   # lengths in mm, logged to 6 decimals
    True
    """
    import pandas as pd


    if omega_unit not in OMEGA_UNITS:
        raise ValueError(f"omega_unit must be one of {sorted(OMEGA_UNITS)}; got {omega_unit!r}")
    if not (np.isfinite(w_max) and w_max > 0):
        raise ValueError(f"w_max must be finite and > 0 (rad/s); got {w_max!r}")
    if not (isinstance(min_checked, int | float) and 0 <= min_checked <= 1):
        raise ValueError(f"min_checked must be a fraction in [0, 1]; got {min_checked!r}")
    density = Uniform() if density is None else density
    to_rad = OMEGA_UNITS[omega_unit]
    rows = log.rows[log.rows.frame.isin(log.complete)].sort_values(["frame", "agent_id"])
    out, unusable = [], 0
    groups = rows.groupby("frame", sort=True)
    with Progress(len(log.complete), label="audit", enabled=progress) as bar:
        for done, (_, fr) in enumerate(groups, 1):
            z = fr[["z_x", "z_y"]].to_numpy()
            slack = region.slack(z).min(axis=1)
            try:
                tess = tessellate(z, region, density)
                c = tess.centroid
                vk = blf_values(tess, region)
            except ValueError:
                unusable += 1
                c = np.full_like(z, np.nan)
                vk = np.full(len(z), np.nan)
            logged_c = fr[["c_x", "c_y"]].to_numpy()
            out.append(pd.DataFrame({
                "frame": fr.frame.to_numpy(), "agent": fr.agent_id.to_numpy(), "t_ms": fr.t_ms.to_numpy(),
                "tessellated": np.isfinite(c[:, 0]),
                "c_x": c[:, 0], "c_y": c[:, 1], "c_x_logged": logged_c[:, 0], "c_y_logged": logged_c[:, 1],
                "centroid_err": np.hypot(*(c - logged_c).T),
                "V_k": vk, "V_k_logged": fr.vk.to_numpy(), "V_err": np.abs(vk - fr.vk.to_numpy()),
                "slack": slack, "u_rad_s": fr.w.to_numpy() * to_rad, "u_logged": fr.w.to_numpy(),
            }))
            bar.update(done)
    frames = pd.concat(out, ignore_index=True) if out else pd.DataFrame(
        {c: pd.Series(dtype=bool if c == "tessellated" else float) for c in FRAME_COLUMNS})
    checked = frames.groupby("agent").agg(
        frames=("frame", "size"),
        centroid_err_median=("centroid_err", "median"), centroid_err_max=("centroid_err", "max"),
        V_err_median=("V_err", "median"), V_err_max=("V_err", "max"),
    )
    # the input bound and the state constraint need no cells and no complete frame: every usable line counts
    lines = _line_checks(log.rows, region, to_rad)
    summary = lines.join(checked, how="left").reset_index()
    summary["frames"] = summary["frames"].fillna(0).astype(int)
    summary["w_max_rad_s"] = w_max
    summary["input_ok"] = summary.u_max_rad_s <= w_max
    summary["state_ok"] = summary.min_slack > 0
    cols = ["agent", "lines", "frames", "centroid_err_median", "centroid_err_max", "V_err_median", "V_err_max",
            "u_max", "u_max_rad_s", "w_max_rad_s", "input_ok", "min_slack", "state_ok"]
    strays = []
    if log.stray_rows is not None:
        for agent, r in _line_checks(log.stray_rows, region, to_rad).iterrows():
            broken = [what for what, bad in (("the input bound", r.u_max_rad_s > w_max),
                                             ("the state constraint", r.min_slack <= 0)) if bad]
            if broken:
                strays.append(f"robot {agent}, set aside as a stray ({int(r.lines)} lines), breaks "
                              f"{' and '.join(broken)}: declare it with --robot-ids if it is one of the experiment's")
    return AuditReport(summary=summary[cols], frames=frames, log=log, unusable_frames=unusable,
                       omega_unit=omega_unit, min_checked=float(min_checked), stray_findings=tuple(strays))


def _line_checks(rows: Any, region: Region, to_rad: float) -> Any:
    """Per robot (index ``agent``) over every usable line: ``lines``, ``u_max`` (log's unit), ``u_max_rad_s``,
    ``min_slack`` (of the virtual centre)."""
    import pandas as pd

    if not len(rows):
        return pd.DataFrame({"lines": pd.Series(dtype=int), "u_max": pd.Series(dtype=float),
                             "u_max_rad_s": pd.Series(dtype=float), "min_slack": pd.Series(dtype=float)},
                            index=pd.Index([], name="agent"))
    work = pd.DataFrame({"agent": rows.agent_id.to_numpy(), "u": np.abs(rows.w.to_numpy()),
                         "slack": region.slack(rows[["z_x", "z_y"]].to_numpy()).min(axis=1)})
    out = work.groupby("agent").agg(lines=("u", "size"), u_max=("u", "max"), min_slack=("slack", "min"))
    out["u_max_rad_s"] = out.u_max * to_rad
    return out[["lines", "u_max", "u_max_rad_s", "min_slack"]]


def write_robot_log(res: SimulationResult, path: str | os.PathLike[str], *, omega_unit: str = "deg/s",
                    first_id: int = 20001, t0_ms: int = 1_642_944_466_862) -> Path:
    """Write a simulation in the robot-log format (atomically).

    Each recorded sample becomes a frame; ``W`` is the input held from that sample,
    in ``omega_unit``; ``CVTX/Y`` the centroids and ``Vk`` the BLF terms. Rows use 6
    decimals (the real logs use 2).

    Examples
    --------
    >>> import tempfile
    >>> from coverage_ctrl import BLFController, Region, simulate
    >>> from coverage_ctrl.simulation.scenarios import random_scenario
    >>> s = random_scenario(Region.rectangle(0, 0, 10, 10), 2, seed=0)
    >>> res = simulate(s, BLFController(), duration=0.1)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = write_robot_log(res, f"{d}/run.log", first_id=1)
    ...     first = path.read_text().splitlines()[:3]
    ...     log = read_robot_log(path)
    >>> first[0].strip(), [line.split(",")[0] for line in first[1:]]
    ('Logging', ['1', '2'])
    >>> log.n_frames == len(res.t), log.agents
    (True, (1, 2))
    """
    if omega_unit not in OMEGA_UNITS:
        raise ValueError(f"omega_unit must be one of {sorted(OMEGA_UNITS)}; got {omega_unit!r}")
    if res.u.ndim != 2:
        raise ValueError("write_robot_log needs a unicycle run (turn-rate inputs)")
    T = int(np.sum(np.isfinite(res.centroid[:, 0, 0])))
    lines = []
    scale = 1.0 / OMEGA_UNITS[omega_unit]
    for i in range(T):
        lines.append("Logging ")
        t_ms = t0_ms + round(res.t[i] * 1000)
        for k in range(res.n):
            x, y, th = res.pose[i, k]
            vals = (x, y, th, *res.z[i, k], *res.centroid[i, k], res.u[i, k] * scale, res.V_k[i, k])
            lines.append(f"{first_id + k}, {t_ms}, " + ", ".join(f"{v:.6f}" for v in vals))
        lines.append("")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Path(path)
