"""Write files so that a crash never leaves a half-written one behind.

Each writer puts the content in a temporary file beside the target, flushes and
fsyncs it, then renames it over the target (atomic on POSIX and Windows).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "write_csv", "write_figure", "write_text"]


@contextmanager
def atomic_path(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path; on success it replaces ``target``, on error it is removed."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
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
