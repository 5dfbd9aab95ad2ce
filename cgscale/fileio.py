"""Atomic writes: a temporary file in the same directory, fsync, rename.

A reader (or a crash at any moment, kill -9 included) sees the old file or the new one,
never a part of one. Every file cgscale writes for others to read goes through here.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_text_atomic(path: Path, text: str, *, mode: int = 0o644, sync_dir: bool = False) -> None:
    """Write ``text`` to ``path`` atomically; ``sync_dir`` also fsyncs the directory entry."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if sync_dir:
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def write_json_atomic(path: Path, data: Any, *, sync_dir: bool = True) -> None:
    """JSON with two-space indents, no NaN, a final newline; atomically."""
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    write_text_atomic(path, text, sync_dir=sync_dir)
