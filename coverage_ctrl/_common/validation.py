"""Argument checks shared by every module (one idea, one place).

Each check raises :class:`ValueError` (or the subclass passed in) with a message
that names the argument, shows the bad value and states the valid range.
"""

from __future__ import annotations

import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["as_points", "check_finite", "check_positive", "describe_indices", "fmt_point", "is_integer", "is_real",
           "per_agent"]


def is_real(val: object) -> bool:
    """Whether ``val`` is a real number and not a bool (``True`` is no noise level or gain)."""
    return isinstance(val, numbers.Real) and not isinstance(val, bool | np.bool_)


def is_integer(val: object) -> bool:
    """Whether ``val`` is an integer and not a bool."""
    return isinstance(val, numbers.Integral) and not isinstance(val, bool | np.bool_)


def check_positive(name: str, val: object, *, zero: bool = False, unit: str = "") -> None:
    """A ``ValueError`` unless ``val`` is a finite real number > 0 (>= 0 with ``zero``; not a bool), naming
    ``name``, the range and ``unit`` (e.g. ``"1/s"``).

    Examples
    --------
    >>> check_positive("kappa", 1.0)
    >>> try:
    ...     check_positive("kappa", -1.0, unit="1/s")
    ... except ValueError as exc:
    ...     print(exc)
    kappa must be a finite number > 0 (1/s); got -1.0
    """
    ok = is_real(val) and bool(np.isfinite(val)) and (val >= 0 if zero else val > 0)  # type: ignore[operator]
    if not ok:
        raise ValueError(f"{name} must be a finite number {'>= 0' if zero else '> 0'}"
                         f"{f' ({unit})' if unit else ''}; got {val!r}")


def describe_indices(idx: NDArray[np.intp], limit: int = 5) -> str:
    """Return ``"3, 7, 9"`` or ``"3, 7, 9, ... (12 in all)"`` for an index array."""
    idx = np.asarray(idx).ravel()
    shown = ", ".join(str(int(i)) for i in idx[:limit])
    return shown if idx.size <= limit else f"{shown}, ... ({idx.size} in all)"


def fmt_point(p: ArrayLike) -> str:
    """Format a 2-D point as ``(x, y)`` with 6 significant digits."""
    x, y = np.asarray(p, dtype=float).ravel()[:2]
    return f"({x:.6g}, {y:.6g})"


def check_finite(name: str, arr: NDArray[np.float64], error: type[ValueError] = ValueError) -> None:
    """Raise ``error`` if ``arr`` holds NaN or inf, naming the first bad rows."""
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.flatnonzero(bad.reshape(arr.shape[0], -1).any(axis=1)) if arr.ndim else [0]
        raise error(
            f"{name} must be finite; rows {describe_indices(np.asarray(rows))} hold NaN or inf "
            f"(first bad value: {arr[bad].ravel()[0]!r})"
        )


def as_points(name: str, points: ArrayLike, error: type[ValueError] = ValueError) -> NDArray[np.float64]:
    """Return ``points`` as a C-contiguous float array of shape (n, 2), checked real and finite."""
    if np.iscomplexobj(points):  # float() of a complex array drops the imaginary part with only a warning
        raise error(f"{name} must be real coordinates; got complex values (dtype {np.asarray(points).dtype})")
    arr = np.ascontiguousarray(points, dtype=float)
    if arr.ndim == 1 and arr.shape == (2,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise error(f"{name} must have shape (n, 2); got shape {arr.shape}")
    check_finite(name, arr, error)
    return arr


def per_agent(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    """``value`` (a scalar or ``n`` entries) as a read-only float array of shape (n,), checked finite."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or arr.size not in (1, n):
        raise ValueError(f"{name} must be a scalar or have {n} entries (one per agent); got shape {arr.shape}")
    arr = np.array(np.broadcast_to(arr, (n,)))
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name} must be finite; agent(s) {describe_indices(bad)} have {arr[bad[0]]!r}")
    arr.setflags(write=False)
    return arr
