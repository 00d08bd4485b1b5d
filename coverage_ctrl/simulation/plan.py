"""One run plan: ``(scenario, dt, duration, record_every)`` turned into steps, recorded rows and
bytes, in one place for :func:`~coverage_ctrl.simulate`, ``coverage-ctrl reproduce`` and
``coverage-ctrl sweep`` (which refuses, before any run starts, a plan that cannot fit in memory).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .._common.validation import is_integer, is_real
from ..control.problem import Scenario, check_rate
from ..geometry.moving import density_life, is_moving

__all__ = ["MAX_STEPS", "MEMORY_SHARE", "REFERENCE_AGENT_STEP_S", "REFERENCE_STEP_S", "RunPlan", "available_memory",
           "format_bytes", "format_seconds", "recording_bytes", "run_plan"]

#: A run of more steps than this is refused outright (the step count itself would lose precision).
MAX_STEPS = 1e15
#: Share of the available memory a run's recording may take.
MEMORY_SHARE = 0.5
#: Seconds per step of the reference loop (:func:`~coverage_ctrl.simulate`), fixed part and per agent: a fit to
#: ``closed_loop_reference`` in ``reports/bench/speed.csv`` (1.3 ms at 3 agents, 9.6 ms at 1 000, one core of the
#: benchmark machine; ``tests/test_simulation.py`` holds the fit within a factor 2 of that file). For estimates
#: of the order of a run's time, never for timing claims.
REFERENCE_STEP_S = 1.3e-3
REFERENCE_AGENT_STEP_S = 8.3e-6
#: A recording this small always fits: its plan does not read the system's available memory.
_SMALL = 64 << 20


def recording_bytes(n_agents: int, n_steps: int, record_every: int) -> int:
    """Bytes :func:`~coverage_ctrl.simulate` needs to record a run (an estimate, from above).

    Each recorded sample holds ``t, pose (n, 3), z, centroid (n, 2), u (n,), V_k (n,), H,
    min_slack, V_dot, V_tol`` as float64, plus about 100 bytes of bookkeeping per sample
    (the set and list of recorded steps); the figures and tables written afterwards hold
    about one more copy.

    Parameters
    ----------
    n_agents, n_steps, record_every : int
        Agents, steps and the recording stride.

    Examples
    --------
    >>> round(recording_bytes(3, 8000, 1) / 1e6, 1)   # the paper run: 8000 steps of 3 agents, in MB
    4.9
    """
    samples = (n_steps // record_every) + 2
    return int(samples * (2 * 8 * (9 * n_agents + 5) + 100))


def available_memory() -> int:
    """Bytes of memory available to a new allocation (Linux ``MemAvailable``; else physical memory).

    Examples
    --------
    >>> available_memory() > 0
    True
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def format_bytes(n: float) -> str:
    """``n`` bytes in decimal units, three significant digits.

    Examples
    --------
    >>> format_bytes(4.9e6), format_bytes(512)
    ('4.9 MB', '512 B')
    """
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"  # pragma: no cover


def format_seconds(t: float) -> str:
    """A duration in the largest unit that keeps it at least 1 (s, min, h, days, years), two significant digits.

    Examples
    --------
    >>> format_seconds(0.5), format_seconds(90.0), format_seconds(5.2e6), format_seconds(4e9)
    ('0.5 s', '1.5 min', '60 days', '1.3e+02 years')
    """
    for unit, size in (("years", 365.25 * 86400), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if t >= size:
            return f"{t / size:.2g} {unit}"
    return f"{t:.2g} s"


@dataclass(frozen=True)
class RunPlan:
    """What a run will take: its step, horizon, steps, recorded rows and memory.

    Attributes
    ----------
    dt : float
        The step (s).
    duration : float
        The horizon (s).
    n_steps : int
        Steps: ``duration / dt`` to the nearest whole step, halves up (to ``1e-9`` of a step, so that a
        quotient rounded just below a half counts as the half), at least one.
    record_every : int
        Record every this many steps (and the last).
    n_agents : int
        The scenario's agents.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> plan = run_plan(scenarios.paper(), dt=0.05, duration=400.0)
    >>> plan.n_steps, plan.rows, format_bytes(plan.bytes)
    (8000, 8001, '4.9 MB')
    """

    dt: float
    duration: float
    n_steps: int
    record_every: int
    n_agents: int

    @property
    def rows(self) -> int:
        """Recorded samples: the start, every ``record_every``-th step and the last."""
        return 1 + self.n_steps // self.record_every + (1 if self.n_steps % self.record_every else 0)

    @property
    def bytes(self) -> int:
        """The recording's memory, estimated from above (:func:`recording_bytes`)."""
        return recording_bytes(self.n_agents, self.n_steps, self.record_every)

    @property
    def seconds(self) -> float:
        """The run's time on the reference loop, about (:data:`REFERENCE_STEP_S`; the batch engine is faster).

        Examples
        --------
        >>> from coverage_ctrl import scenarios
        >>> format_seconds(run_plan(scenarios.paper(), dt=1e-7, duration=400.0).seconds)
        '61 days'
        """
        return self.n_steps * (REFERENCE_STEP_S + REFERENCE_AGENT_STEP_S * self.n_agents)

    def memory_problem(self, *, available: float | None = None, share: float = MEMORY_SHARE,
                       flags: tuple[str, str] = ("dt", "record_every")) -> str | None:
        """Why the recording would not fit in ``share`` of the ``available`` memory, or ``None`` if it does.

        Parameters
        ----------
        available : float, optional
            Bytes available (default: :func:`available_memory`).
        share : float, optional
            The share of it one run may take.
        flags : (str, str), optional
            How the caller names the step and the stride (``("--dt", "--record-every")`` on the command
            line), for the message.

        Examples
        --------
        >>> from coverage_ctrl import scenarios
        >>> plan = run_plan(scenarios.paper(), dt=1e-7, duration=400.0)
        >>> plan.memory_problem(available=8e9).split(";")[0]
        'dt 1e-07 over 400 s is 4e+09 steps (about 61 days on the reference loop)'
        >>> run_plan(scenarios.paper()).memory_problem() is None
        True
        """
        need = self.bytes
        if available is None and need <= _SMALL:  # no need to ask the system (a run of the batch engine's many)
            return None
        have = share * (available_memory() if available is None else available)
        if need <= have:
            return None
        k = int(-(-need * self.record_every // have)) + 1
        dt_flag, every_flag = flags
        return (f"{dt_flag} {self.dt:g} over {self.duration:g} s is {self.n_steps:.3g} steps (about "
                f"{format_seconds(self.seconds)} on the reference loop); recording every {self.record_every} needs "
                f"about {format_bytes(need)}, more than the {format_bytes(have)} one run may use ({share:.0%} of "
                f"the available memory): use {every_flag} {k} or more, or a larger {dt_flag}")


def run_plan(scenario: Scenario, dt: float | None = None, duration: float | None = None,
             record_every: int = 1) -> RunPlan:
    """The :class:`RunPlan` of ``scenario`` at ``dt`` over ``duration`` (each defaulting to the scenario's).

    Parameters
    ----------
    scenario : Scenario
        The scenario to run.
    dt, duration : float, optional
        Step and horizon (s), finite and ``> 0``; default the scenario's.
    record_every : int, optional
        Record every this many steps, ``>= 1``.

    Raises
    ------
    TypeError
        ``dt`` or ``duration`` is not a number, ``record_every`` not an integer.
    ValueError
        A value out of range, ``dt`` longer than ``duration``, or more than :data:`MAX_STEPS` steps.

    Examples
    --------
    >>> from coverage_ctrl import scenarios
    >>> run_plan(scenarios.paper(), dt=0.1, duration=1.05, record_every=4).rows   # 11 steps: 0, 4, 8, 11
    4
    >>> run_plan(scenarios.paper(), dt=0.0)
    Traceback (most recent call last):
    ...
    ValueError: dt must be finite and > 0 (s); got 0.0
    """
    dt = scenario.dt if dt is None else dt
    duration = scenario.duration if duration is None else duration
    for name, val in (("dt", dt), ("duration", duration)):
        if not is_real(val):
            raise TypeError(f"{name} must be a number of seconds; got {val!r} ({type(val).__name__})")
        if not (math.isfinite(val) and val > 0):  # math, not numpy: a run's fixed cost in the batch engine
            raise ValueError(f"{name} must be finite and > 0 (s); got {val!r}")
    if not is_integer(record_every):
        raise TypeError(f"record_every must be an integer >= 1; got {record_every!r} ({type(record_every).__name__})")
    if record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1; got {record_every!r}")
    steps = duration / dt
    if steps > MAX_STEPS:
        raise ValueError(f"dt {dt:g} over {duration:g} s is {steps:.3g} steps (more than {MAX_STEPS:g}); "
                         "choose a larger dt or a shorter duration")
    if dt > duration * (1 + 1e-12):
        raise ValueError(f"dt must be at most the duration; got dt {dt:g} s over {duration:g} s (one step would "
                         f"overshoot the horizon)")
    n_steps = max(1, math.floor(steps + 0.5 + 1e-9))  # nearest whole step, halves up (0.075 / 0.05 is 2)
    life = density_life(scenario.density)
    if n_steps * dt >= life:  # found: a shrinking Gaussian's snapshot raised out of simulate mid-run
        horizon = "" if n_steps * dt == duration else f" ({duration:g} s to whole steps of {dt:g} s)"
        raise ValueError(f"duration {n_steps * dt:g} s{horizon} reaches the end of the density's life at t={life:g} s "
                         f"(a covariance scale 1 + growth t reaches 0 there): choose a duration below {life:g} s")
    if is_moving(scenario.density) and n_steps * dt > scenario.duration:  # found: a rate wrong only beyond the
        check_rate(scenario.density, scenario.region, scenario.z0, float(scenario.duration), n_steps * dt)  # scenario's
    return RunPlan(float(dt), float(duration), n_steps, int(record_every), scenario.n)
