"""Write files so that a crash never leaves a half-written one behind.

Each writer puts the content in a temporary file beside the target, flushes and
fsyncs it, then renames it over the target (atomic on POSIX and Windows). The file gets
the permissions a plain ``open(target, "w")`` would (``0o666`` less the umask: 0644 under
the usual umask 022), not ``mkstemp``'s owner-only 0600, so CI artifacts and shared
report folders stay readable.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "current_umask", "write_csv", "write_figure", "write_text"]


def current_umask() -> int:
    """The process's umask, read without changing it where the OS allows (Linux ``/proc``).

    Elsewhere it is set and restored at once (``os.umask`` has no read-only form).
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path; on success it replaces ``target``, on error it is removed."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    tmp_path = Path(tmp)
    try:
        os.chmod(fd if os.chmod in os.supports_fd else tmp, 0o666 & ~current_umask())
    finally:
        os.close(fd)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp_path, target)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def _write(target: str | os.PathLike[str], writer: Callable[[Path], Any]) -> Path:
    with atomic_path(target) as tmp:
        writer(tmp)
    return Path(target)


def write_text(target: str | os.PathLike[str], text: str) -> Path:
    """Atomically write ``text`` (UTF-8) to ``target``."""
    return _write(target, lambda p: p.write_text(text, encoding="utf-8"))


def write_csv(target: str | os.PathLike[str], frame: Any) -> Path:
    """Atomically write a pandas DataFrame to ``target`` as CSV (no index)."""
    return _write(target, lambda p: frame.to_csv(p, index=False))


def write_figure(target: str | os.PathLike[str], fig: Any, **savefig_kw: Any) -> Path:
    """Atomically save a matplotlib figure; the format comes from ``target``'s suffix."""
    fmt = Path(target).suffix.lstrip(".") or "png"
    savefig_kw.setdefault("dpi", 150)
    savefig_kw.setdefault("bbox_inches", "tight")
    return _write(target, lambda p: fig.savefig(p, format=fmt, **savefig_kw))
