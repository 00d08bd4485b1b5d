"""Argument checks for the verification strategies, in the manner of Hypothesis' own.

Every strategy checks its arguments when it is *built* (not when it is drawn from) with
these helpers, and a bad argument raises one error type, :class:`StrategyArgumentError`:
a :class:`hypothesis.errors.InvalidArgument` (what Hypothesis' strategies raise) that is
also a :class:`ValueError` (what coverage-ctrl's argument errors are). Each message names
the argument, shows the bad value and states the valid range.
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

from hypothesis.errors import InvalidArgument

__all__ = [
    "StrategyArgumentError",
    "check_choice",
    "check_count_range",
    "check_integer",
    "check_interval",
    "check_number",
    "check_type",
    "validated",
]

F = TypeVar("F", bound=Callable[..., Any])


class StrategyArgumentError(InvalidArgument, ValueError):
    """A strategy was called with an invalid argument (raised at once, when it is built).

    Examples
    --------
    >>> from coverage_ctrl.verification.strategies import scenarios
    >>> try:
    ...     scenarios(min_agents=0)
    ... except StrategyArgumentError as exc:
    ...     print(exc)
    min_agents=0 is invalid: need integers 1 <= min_agents <= max_agents (max_agents=8)
    >>> issubclass(StrategyArgumentError, InvalidArgument) and issubclass(StrategyArgumentError, ValueError)
    True
    """


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_type(name: str, value: Any, kind: type | tuple[type, ...], *, allow_none: bool = False) -> None:
    """``value`` is an instance of ``kind`` (or ``None`` when ``allow_none``)."""
    if value is None and allow_none:
        return
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise StrategyArgumentError(f"{name}={value!r} is invalid: must be a {names}"
                                    + (" or None" if allow_none else "") + f", not {type(value).__name__}")


def check_integer(name: str, value: Any, *, min_value: int = 1, max_value: int | None = None) -> None:
    """``value`` is an integer in ``[min_value, max_value]`` (no upper bound when ``None``)."""
    if not _is_int(value) or value < min_value or (max_value is not None and value > max_value):
        span = f">= {min_value}" if max_value is None else f"in [{min_value}, {max_value}]"
        raise StrategyArgumentError(f"{name}={value!r} is invalid: must be an integer {span}")


def check_number(name: str, value: Any, *, min_value: float = -math.inf, max_value: float = math.inf,
                 exclude_min: bool = False, exclude_max: bool = False) -> None:
    """``value`` is a real number (not NaN) in the interval given; infinite only if the interval allows."""
    ok = _is_real(value) and not math.isnan(value)
    if ok:
        ok = (value > min_value if exclude_min else value >= min_value) and (
            value < max_value if exclude_max else value <= max_value)
    if not ok:
        lo, hi = "(" if exclude_min else "[", ")" if exclude_max else "]"
        raise StrategyArgumentError(f"{name}={value!r} is invalid: must be a number in {lo}{min_value:g}, "
                                    f"{max_value:g}{hi}")


def check_interval(lo_name: str, lo: Any, hi_name: str, hi: Any, *, min_value: float = -math.inf,
                   max_value: float = math.inf, exclude_min: bool = False, exclude_max: bool = False) -> None:
    """Both ends are numbers in the interval given and ``lo <= hi``."""
    check_number(lo_name, lo, min_value=min_value, max_value=max_value, exclude_min=exclude_min,
                 exclude_max=exclude_max)
    check_number(hi_name, hi, min_value=min_value, max_value=max_value, exclude_min=exclude_min,
                 exclude_max=exclude_max)
    if lo > hi:
        raise StrategyArgumentError(f"{lo_name}={lo!r} is invalid: need {lo_name} <= {hi_name} "
                                    f"({hi_name}={hi!r})")


def check_count_range(min_name: str, min_count: Any, max_name: str, max_count: Any, *, least: int = 1) -> None:
    """Integer counts with ``least <= min_count <= max_count``."""
    rule = f"need integers {least} <= {min_name} <= {max_name}"
    for name, value, other, ovalue in ((min_name, min_count, max_name, max_count),
                                       (max_name, max_count, min_name, min_count)):
        if not _is_int(value):
            raise StrategyArgumentError(f"{name}={value!r} is invalid: {rule} ({other}={ovalue!r})")
    if min_count < least:
        raise StrategyArgumentError(f"{min_name}={min_count!r} is invalid: {rule} ({max_name}={max_count!r})")
    if min_count > max_count:
        raise StrategyArgumentError(f"{max_name}={max_count!r} is invalid: {rule} ({min_name}={min_count!r})")


def check_choice(name: str, value: Any, choices: Iterable[Any]) -> None:
    """``value`` is one of ``choices``."""
    options = tuple(choices)
    if value not in options:
        raise StrategyArgumentError(f"{name}={value!r} is invalid: must be one of "
                                    + ", ".join(repr(c) for c in options))


def validated(check: Callable[..., None]) -> Callable[[F], F]:
    """Run ``check`` on a strategy's arguments when it is built, not when it is drawn from.

    ``check`` is called with every argument of the strategy by name (``draw`` excluded),
    the strategy's own defaults filled in, and raises :class:`StrategyArgumentError`.
    """
    def deco(fn: F) -> F:
        signature = inspect.signature(fn)

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            check(**bound.arguments)
            return fn(*args, **kwargs)
        return wrapper  # type: ignore[return-value]
    return deco
