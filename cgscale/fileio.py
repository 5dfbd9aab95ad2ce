"""Atomic writes: a temporary file in the same directory, fsync, rename.

A reader (or a crash at any moment, kill -9 included) sees the old file or the new one,
never a part of one. Every file cgscale writes for others to read goes through here.

Inside :func:`batched_sync` (the report, which builds a whole directory beside the old one
and renames it into place) the files are renamed into place at once and fsynced together
when the block ends, many at a time: one journal commit for them all, not one each.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import json
import os
import tempfile
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

#: The files written in the current :func:`batched_sync` block, fsynced when it ends.
_PENDING: contextvars.ContextVar[list[Path] | None] = contextvars.ContextVar(
    "cgscale_pending_sync", default=None
)
#: fsyncs issued at once at the end of a :func:`batched_sync` block.
SYNC_THREADS = 16


def fsync_paths(paths: list[Path]) -> None:
    """fsync every file of ``paths`` (missing ones skipped), :data:`SYNC_THREADS` at a time."""

    def sync(path: Path) -> None:
        try:
            fd = os.open(path, os.O_RDONLY)
        except FileNotFoundError:
            return
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    unique = list(dict.fromkeys(paths))
    if len(unique) <= 1:
        for path in unique:
            sync(path)
        return
    with ThreadPoolExecutor(max_workers=min(SYNC_THREADS, len(unique))) as pool:
        list(pool.map(sync, unique))


@contextlib.contextmanager
def batched_sync() -> Iterator[list[Path]]:
    """Defer the fsync of every atomic write in this block (this thread) to its end, where
    they are issued together, with those of the paths added to the list it yields; nothing
    is fsynced if the block raises. Blocks nest (the outer one syncs)."""
    if _PENDING.get() is not None:
        pending = _PENDING.get()
        assert pending is not None
        yield pending
        return
    pending: list[Path] = []
    token = _PENDING.set(pending)
    try:
        yield pending
    finally:
        _PENDING.reset(token)
    fsync_paths(pending)


def write_text_atomic(path: Path, text: str, *, mode: int = 0o644, sync_dir: bool = False) -> None:
    """Write ``text`` (UTF-8, line ends as given) to ``path`` atomically; ``sync_dir`` also
    fsyncs the directory entry."""
    write_bytes_atomic(path, text.encode("utf-8"), mode=mode)
    if sync_dir:
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def write_bytes_atomic(path: Path, data: bytes, *, mode: int = 0o644) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file beside it, fsync, rename
    (in a :func:`batched_sync` block: the fsync at the end of the block)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    pending = _PENDING.get()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            if pending is None:
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if pending is not None:
        pending.append(path)


def write_json_atomic(path: Path, data: Any, *, sync_dir: bool = True) -> None:
    """JSON with two-space indents, no NaN, a final newline; atomically."""
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    write_text_atomic(path, text, sync_dir=sync_dir)


def read_json_object(
    path: Path, error: type[Exception], *, what: str = "JSON", hint: str = ""
) -> dict[str, Any] | None:
    """The JSON object in ``path``, None if the file does not exist.

    An unreadable file or one that is not a JSON object raises ``error(path, problem)``
    (one of the package's path errors, so the message names the file); ``hint`` says what to
    do about it.
    """
    tail = f"; {hint}" if hint else ""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise error(path, f"unreadable {what} ({exc}){tail}") from exc
    if not isinstance(data, dict):
        raise error(path, f"not a {what} object{tail}")
    return data


def sha256_file(path: Path) -> str:
    """SHA-256 of a file's bytes (hex), read in 1 MiB chunks."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def staging_dir(target: Path) -> Path:
    """A fresh, not yet existing path beside ``target`` to build its replacement in."""
    return target.parent / f".{target.name}.new-{os.getpid()}-{os.urandom(4).hex()}"


def replace_dir(new: Path, target: Path) -> None:
    """Put the directory ``new`` in the place of ``target`` (which may not exist).

    The old directory is renamed aside first and removed only after ``new`` took its place,
    so ``target`` is always either the old tree or the new one, never a mixture.
    """
    import shutil

    old = target.parent / f".{target.name}.old-{os.getpid()}-{os.urandom(4).hex()}"
    if target.exists():
        os.replace(target, old)
    try:
        os.replace(new, target)
    except BaseException:
        if old.exists() and not target.exists():
            os.replace(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _fast_yaml_loader() -> type:
    import yaml

    return getattr(yaml, "CSafeLoader", yaml.SafeLoader)


#: PyYAML's safe loader in C (libyaml) where it is built in, else the Python one: the same
#: documents, parsed 10-20 times faster (templates and rules are read at every command).
FAST_LOADER = _fast_yaml_loader()
