"""Prepared samples: a template's preparation run once per preparation key and reused.

A template with a ``prepare:`` section (``deck``, ``state``, ``marker``, ``inputs``) renders a
preparation deck beside its loading deck. The preparation's **key** is the SHA-256 of that
deck and of the rendered files it reads (``inputs``), so it holds everything the preparation
depends on (template, its parameters, packing, seed, h, rule, mode: all are in those files)
and nothing it does not (loading and analysis keys are in the loading deck only). Its state
(a LIGGGHTS restart file) and its screen and log are stored once per key::

    <cache>/<key>/            the deck, its inputs, the state, screen.txt, log.liggghts,
                              PREPARED.json (key, the state's SHA-256, steps, wall time)
    <cache>/<key>.lock        held while the key is checked or made
    <cache>/.staging.<key>.<pid>/   a preparation under way (renamed into place when done)

``<cache>`` is ``OUT/<campaign>/prepared`` unless ``execution.prepared_cache`` names a
directory shared by campaigns. A state is used only after its SHA-256 matches its record, and
a preparation is written beside and renamed into place under the key's lock, so a kill -9
during a preparation leaves a staging directory no run ever reads (the next preparation of
the key removes it). Every run's loading deck starts from a stored state, made or reused, so
runs with and without reuse give the same numbers bit for bit.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import RunDirError
from cgscale.fileio import read_json_object, sha256_file
from cgscale.layout import RunDir, open_locked, unlock

PREPARED_DIR = "prepared"
PREPARED_RECORD = "PREPARED.json"
STAGING_PREFIX = ".staging."
#: Bump when what a key covers changes: states made under another format are not reused.
KEY_FORMAT = 1
#: How often a run waiting for another's preparation of the same key looks again.
WAIT_POLL_S = 0.2


@dataclass(frozen=True)
class PrepareSpec:
    """A run's ``prepare`` entry of ``statepoint.json``."""

    deck: str
    state: str
    marker: str
    inputs: tuple[str, ...]

    @classmethod
    def from_json(cls, raw: Any, path: Path) -> PrepareSpec | None:
        if raw is None:
            return None
        if not isinstance(raw, dict):
            raise RunDirError(path, "prepare: must be an object with deck, state, marker, inputs")
        for key in ("deck", "state", "marker"):
            value = raw.get(key)
            if not isinstance(value, str) or not value or Path(value).name != value:
                raise RunDirError(path, f"prepare.{key}: must be a file or marker name")
        inputs = raw.get("inputs") or []
        if not isinstance(inputs, list) or not all(
            isinstance(v, str) and v and Path(v).name == v for v in inputs
        ):
            raise RunDirError(path, "prepare.inputs: must be a list of file names")
        return cls(str(raw["deck"]), str(raw["state"]), str(raw["marker"]), tuple(inputs))

    @property
    def files(self) -> tuple[str, ...]:
        """The files a preparation needs, the deck first."""
        return (self.deck, *self.inputs)


def preparation_key(run_dir: Path, prepare: PrepareSpec) -> str:
    """SHA-256 (first 24 hex digits) over the preparation deck and its inputs, by name."""
    digests = {}
    for name in prepare.files:
        path = Path(run_dir) / name
        if not path.is_file():
            raise RunDirError(path, f"missing: the preparation ({prepare.deck}) reads it")
        digests[name] = sha256_file(path)
    return _key(prepare, digests)


def preparation_key_of_texts(prepare: PrepareSpec, texts: dict[str, str]) -> str:
    """The key of a run not rendered yet, from its rendered files' texts (as written)."""
    return _key(
        prepare, {n: hashlib.sha256(texts[n].encode("utf-8")).hexdigest() for n in prepare.files}
    )


def _key(prepare: PrepareSpec, digests: dict[str, str]) -> str:
    digest = hashlib.sha256(f"cgscale-prepared/{KEY_FORMAT}\n".encode())
    for name in prepare.files:
        digest.update(f"{name}\n{digests[name]}\n".encode())
    return digest.hexdigest()[:24]


def default_cache(run_dir: Path) -> Path:
    """``<campaign>/prepared`` of a run directory ``<campaign>/runs/<run_id>``."""
    return Path(run_dir).resolve().parent.parent / PREPARED_DIR


@dataclass(frozen=True)
class StoredState:
    """A verified prepared state."""

    key: str
    directory: Path
    record: dict[str, Any]

    @property
    def state_path(self) -> Path:
        return self.directory / str(self.record["state"])


def read_stored(cache: Path, key: str) -> tuple[StoredState | None, str | None]:
    """The stored state of ``key`` if it is complete and its checksum holds; else why not
    (None when there is none at all)."""
    directory = Path(cache) / key
    if not directory.is_dir():
        return None, None
    try:
        record = read_json_object(directory / PREPARED_RECORD, RunDirError)
    except RunDirError as exc:
        return None, f"its record is unreadable ({exc})"
    if record is None:
        return None, f"{PREPARED_RECORD} is missing"
    if record.get("key") != key or not isinstance(record.get("state"), str):
        return None, f"{PREPARED_RECORD} does not describe key {key}"
    state = directory / record["state"]
    if not state.is_file():
        return None, f"the state {record['state']} is missing"
    actual = sha256_file(state)
    if actual != record.get("state_sha256"):
        return None, f"the state's SHA-256 {actual[:12]}... differs from its record's"
    return StoredState(key, directory, record), None


def key_state(cache: Path, key: str) -> str:
    """``made`` (stored and valid), ``broken`` (stored, fails its check) or ``missing``;
    reads the record and the state's size only (no checksum: for ``status``)."""
    directory = Path(cache) / key
    if not directory.is_dir():
        return "missing"
    try:
        record = json.loads((directory / PREPARED_RECORD).read_text(encoding="utf-8"))
        state = directory / str(record["state"])
        if record.get("key") == key and state.stat().st_size == record.get("state_bytes"):
            return "made"
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return "broken"


@contextlib.contextmanager
def key_lock(cache: Path, key: str, cancel: threading.Event | None) -> Iterator[bool]:
    """Hold ``<cache>/<key>.lock``, waiting for another process's preparation of the same
    key; yields False (without the lock) if ``cancel`` is set while waiting."""
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"{key}.lock"
    handle = open_locked(path, blocking=False)
    while handle is None:
        if cancel is not None and cancel.is_set():
            yield False
            return
        time.sleep(WAIT_POLL_S)
        handle = open_locked(path, blocking=False)
    try:
        yield True
    finally:
        unlock(handle)


def staging_dir(cache: Path, key: str) -> Path:
    """A fresh staging directory for ``key`` (leftovers of killed preparations removed)."""
    for old in cache.glob(f"{STAGING_PREFIX}{key}.*"):
        shutil.rmtree(old, ignore_errors=True)
    path = cache / f"{STAGING_PREFIX}{key}.{os.getpid()}"
    path.mkdir(parents=True)
    return path


def publish(staging: Path, cache: Path, key: str, record: dict[str, Any]) -> StoredState:
    """Write the record into ``staging`` and rename it to ``<cache>/<key>`` (under the key's
    lock); a broken earlier state of the key is moved away first."""
    state = staging / str(record["state"])
    record = {
        **record,
        "key": key,
        "state_sha256": sha256_file(state),
        "state_bytes": state.stat().st_size,
        "created": datetime.now(UTC).isoformat(timespec="milliseconds"),
    }
    (staging / PREPARED_RECORD).write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    fd = os.open(staging, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    final = cache / key
    if final.exists():
        trash = cache / f"{STAGING_PREFIX}{key}.broken.{os.getpid()}"
        os.replace(final, trash)
        shutil.rmtree(trash, ignore_errors=True)
    os.replace(staging, final)
    return StoredState(key, final, record)


def link_state(stored: StoredState, run_dir: Path, name: str) -> None:
    """``run_dir/<name>`` a symbolic link to the stored state (relative when it can be)."""
    target = stored.state_path
    link = Path(run_dir) / name
    if link.is_symlink() or link.exists():
        link.unlink()
    try:
        rel = os.path.relpath(target, link.parent)
    except ValueError:  # another drive (Windows)
        rel = str(target)
    os.symlink(rel, link)


def needed_keys(run_dirs: list[Path]) -> dict[str, list[Path]]:
    """Preparation key -> the run directories that need it (runs without ``prepare`` left
    out; a run whose files are missing is skipped)."""
    keys: dict[str, list[Path]] = {}
    for run_dir in run_dirs:
        try:
            raw = json.loads((run_dir / RunDir.STATEPOINT).read_text(encoding="utf-8"))
            prepare = PrepareSpec.from_json(raw.get("prepare"), run_dir / RunDir.STATEPOINT)
            if prepare is None:
                continue
            keys.setdefault(preparation_key(run_dir, prepare), []).append(run_dir)
        except (OSError, ValueError, RunDirError):
            continue
    return keys


def stored_keys(cache: Path) -> list[str]:
    """Keys with a directory in ``cache`` (complete or not); staging directories left out."""
    if not Path(cache).is_dir():
        return []
    return sorted(
        p.name for p in Path(cache).iterdir() if p.is_dir() and not p.name.startswith(".")
    )


def staging_leftovers(cache: Path) -> list[Path]:
    """Staging directories no live preparation holds (a killed preparation's)."""
    if not Path(cache).is_dir():
        return []
    out = []
    for path in Path(cache).glob(f"{STAGING_PREFIX}*"):
        key = path.name[len(STAGING_PREFIX) :].split(".")[0]
        lock = Path(cache) / f"{key}.lock"
        handle = open_locked(lock, blocking=False) if lock.exists() else None
        if lock.exists() and handle is None:
            continue  # its key is being prepared right now
        if handle is not None:
            unlock(handle)
        out.append(path)
    return sorted(out)
