"""Progress of long runs, drawn by tqdm.

On a terminal, a tqdm bar redrawn in place. When the stream is not a terminal (CI logs, a
file, a pipe), no carriage-return redraws: one plain line at the start, at most one per
``line_interval`` seconds while running, and one at the end, each in tqdm's format
(``verify:  52%|...| 520/1000 [00:03<00:02, 160.1it/s]``). ``enabled=False`` (the
``--no-progress`` flag) draws nothing at all.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

from tqdm import tqdm

__all__ = ["Progress"]


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or stream-like without isatty
        return False


class Progress:
    """Progress of ``total`` units of work.

    Parameters
    ----------
    total : int
        Units of work (steps, runs, properties).
    label : str
        Shown before the bar.
    enabled : bool
        False: a no-op.
    stream : text stream, optional
        Default ``sys.stderr``.
    interval : float
        Minimum seconds between redraws on a terminal.
    line_interval : float
        Minimum seconds between lines when ``stream`` is not a terminal.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with Progress(4, label="demo", stream=out) as bar:
    ...     for i in range(1, 5):
    ...         bar.update(i)
    >>> lines = out.getvalue().splitlines()   # not a terminal: whole lines, no redraws
    >>> lines[0].startswith("demo:   0%"), lines[-1].startswith("demo: 100%"), "\\r" in out.getvalue()
    (True, True, False)
    """

    def __init__(self, total: int, label: str = "", enabled: bool = True, stream: TextIO | None = None,
                 interval: float = 0.2, line_interval: float = 30.0) -> None:
        self.total, self.label, self.enabled = max(int(total), 1), label, bool(enabled)
        self.stream = stream if stream is not None else sys.stderr
        self.terminal = self.enabled and _is_terminal(self.stream)
        self.line_interval = float(line_interval)
        self.done = 0
        self.start = self._last_line = time.perf_counter()
        self._bar: Any = None
        self._closed = False
        if self.terminal:
            self._bar = tqdm(total=self.total, desc=label, file=self.stream, mininterval=interval,
                             dynamic_ncols=True, leave=True)
        elif self.enabled:
            self._line()

    def _line(self) -> None:
        elapsed = time.perf_counter() - self.start
        self.stream.write(tqdm.format_meter(min(self.done, self.total), self.total, elapsed, ncols=80,
                                            prefix=self.label, ascii=True) + "\n")
        self.stream.flush()
        self._last_line = time.perf_counter()

    def update(self, done: int) -> None:
        """Record that ``done`` units are finished (absolute, not an increment)."""
        done = int(done)
        if self._bar is not None:
            self._bar.update(max(done - self.done, 0))
        self.done = max(done, self.done)
        if self.enabled and not self.terminal and time.perf_counter() - self._last_line >= self.line_interval:
            self._line()

    def close(self) -> None:
        """Draw the final state (once)."""
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif self.enabled:
            self._line()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
