"""What statepoint.json tells the runner, and run records (the files' names: :class:`RunDir`).

``DONE.json``, ``FAILED.json`` and ``INTERRUPTED.json`` are written atomically (a temporary
file, fsync, rename, fsync of the directory) and read back by :func:`read_record`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from cgscale import fileio
from cgscale.dispatch.errors import RecordError, RunDirError
from cgscale.dispatch.prepared import PrepareSpec, default_cache
from cgscale.layout import RunDir

STATEPOINT = RunDir.STATEPOINT
DONE = RunDir.DONE
FAILED = RunDir.FAILED
INTERRUPTED = RunDir.INTERRUPTED
SCREEN = RunDir.SCREEN
STDERR = RunDir.STDERR
LOG = RunDir.LOG
LOCK = RunDir.LOCK
ATTEMPTS = RunDir.ATTEMPTS
SCREEN_TAIL_LINES = 30
KILL_GRACE_S = 5.0
#: How often a running LIGGGHTS is checked for a timeout or a cancellation.
POLL_S = 0.1

Status = Literal["done", "failed", "interrupted"]

_VERSION_RE = re.compile(r"^LIGGGHTS \(Version ([^,)]+)")
_MPI_SIGNAL_RE = re.compile(r"exited on signal (\d+)")


@dataclass(frozen=True)
class Completion:
    """When a run counts as complete: its end marker, and the start marker that sets its length."""

    marker: str
    start_marker: str | None = None
    """The marker whose ``step`` and ``length_key`` fields give the step ``marker`` must be at
    (a template's ``curve.start``: its measured phase's start and length); None: no check."""
    length_key: str | None = None
    failure: str = "run_failed"
    """The event of a marker by which the deck says why it stopped short (its text after
    the event is the run's reason): ``CGSCALE run_failed porosity_unreachable: ...``."""
    particles_may_leave: bool = False
    """The deck removes particles on purpose (a silo's outflow): a falling particle count is
    not a failure (LIGGGHTS' own "Lost atoms" error still is)."""


@dataclass(frozen=True)
class RunSpec:
    """What :func:`run_one` needs from ``statepoint.json``."""

    run_dir: Path
    run_id: str
    deck: str
    completion: Completion | None
    inputs: tuple[str, ...] = ()
    """Files the render stage wrote; everything else in the directory is an output."""
    outputs: tuple[str, ...] = ()
    """Files a finished run must have produced (besides the screen and the log)."""
    prepare: PrepareSpec | None = None
    """The preparation whose stored state the deck starts from (:mod:`.prepared`)."""
    prepared_cache: Path | None = None
    """Where prepared states are stored; None: ``<campaign>/prepared``."""

    @property
    def cache(self) -> Path:
        return self.prepared_cache or default_cache(self.run_dir)


@dataclass(frozen=True)
class RunOutcome:
    """The result of :func:`run_one`; ``reused`` is True when an existing DONE.json was returned."""

    status: Status
    reason: str | None
    record_path: Path
    record: dict[str, Any]
    reused: bool = False

    @property
    def ok(self) -> bool:
        return self.status == "done"


# ------------------------------------------------------------------ statepoint and records


def load_spec(run_dir: Path) -> RunSpec:
    """Read and check ``statepoint.json``; :class:`RunDirError` names the file and the key."""
    path = run_dir / STATEPOINT
    if not run_dir.is_dir():
        raise RunDirError(run_dir, "run directory does not exist")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunDirError(path, "missing; the render stage writes it") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunDirError(path, f"not readable JSON: {exc}") from exc
    if not isinstance(data, dict):
        raise RunDirError(path, "must be a JSON object")
    run_id, deck = data.get("run_id"), data.get("deck")
    if not isinstance(run_id, str | int) or isinstance(run_id, bool) or str(run_id) == "":
        raise RunDirError(path, "run_id: must be a non-empty string")
    if not isinstance(deck, str) or not deck or Path(deck).name != deck:
        raise RunDirError(path, "deck: must be the file name of the deck in the run directory")
    if not (run_dir / deck).is_file():
        raise RunDirError(path, f"deck: {deck!r} does not exist in {run_dir}")
    completion = None
    raw = data.get("completion")
    if raw not in (None, {}):  # absent, null or {}: a clean exit is enough
        if not isinstance(raw, dict) or not isinstance(raw.get("marker"), str) or not raw["marker"]:
            raise RunDirError(path, 'completion: must be an object like {"marker": "run_done"}')
        extra = set(raw) - {
            "marker",
            "start_marker",
            "length_key",
            "failure",
            "particles_may_leave",
        }
        if extra:
            raise RunDirError(
                path,
                f"completion: unknown key(s) {sorted(extra)}; valid: marker, "
                "start_marker, length_key, failure, particles_may_leave",
            )
        leave = str(raw.get("particles_may_leave", "false")).lower() == "true"
        completion = Completion(
            **{k: str(v) for k, v in raw.items() if k != "particles_may_leave"},
            particles_may_leave=leave,
        )
    names: dict[str, tuple[str, ...]] = {}
    for key in ("inputs", "outputs"):
        value = data.get(key, [])
        if not isinstance(value, list) or not all(
            isinstance(v, str) and v and Path(v).name == v for v in value
        ):
            raise RunDirError(path, f"{key}: must be a list of file names in the run directory")
        names[key] = tuple(value)
    return RunSpec(
        run_dir=run_dir,
        run_id=str(run_id),
        deck=deck,
        completion=completion,
        inputs=names["inputs"],
        outputs=names["outputs"],
        prepare=PrepareSpec.from_json(data.get("prepare"), path),
        prepared_cache=_prepared_cache(data, path),
    )


def _prepared_cache(data: dict[str, Any], path: Path) -> Path | None:
    execution = data.get("execution")
    value = execution.get("prepared_cache") if isinstance(execution, dict) else None
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise RunDirError(path, "execution.prepared_cache: must be a directory path or null")
    return Path(value)


def _read_json_record(path: Path) -> dict[str, Any] | None:
    hint = "delete it to run again"
    data = fileio.read_json_object(path, RecordError, what="record", hint=hint)
    if data is not None and data.get("status") not in ("done", "failed", "interrupted"):
        raise RecordError(path, f"not a cgscale run record; {hint}")
    return data


def read_record(run_dir: str | Path) -> dict[str, Any] | None:
    """The run's DONE.json if it exists, else its FAILED.json, else its INTERRUPTED.json,
    else ``None``."""
    return RunDir(run_dir).record(_read_json_record)[1]


def write_json_atomic(path: Path, record: dict[str, Any]) -> None:
    """Write JSON to a temporary file beside ``path``, fsync it, ``os.replace`` it into place,
    fsync the directory."""
    fileio.write_json_atomic(path, record, sync_dir=True)


@dataclass(frozen=True)
class _Execution:
    returncode: int
    timed_out: bool
    cancelled: bool
    wall_s: float
    started: str
    finished: str
