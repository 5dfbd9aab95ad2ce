"""The layout of an output directory: a campaign directory and its run directories.

DIR/<campaign>/
  campaign.json          the validated spec and the run matrix of the last render/run
  cgscale.log            one line per command on this campaign: arguments, version, outcome
  .cgscale-run.lock      the campaign lock
  runs/<run_id>/         statepoint.json, the deck, records (DONE/FAILED/INTERRUPTED.json)
  slurm/                 sbatch scripts, run lists, jobs.json, Slurm's logs
  results/               the statistics stage's tables and figures
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, ClassVar, TextIO

from cgscale import __version__
from cgscale.fileio import read_json_object, write_text_atomic

CAMPAIGN_INDEX = "campaign.json"
CAMPAIGN_LOG = "cgscale.log"
RUNS_DIR = "runs"


class RunDir:
    """One run directory: the name of every file cgscale writes or reads in it (the one place
    they are written; every stage refers to them through here), and which record it holds.

    Rendered: ``statepoint.json`` (what the run is), the decks and their inputs. Written by
    the runner: ``screen.txt``, ``stderr.txt``, ``log.liggghts`` (the preparation's log and
    the loading's, ``log.loading.liggghts`` while it runs), ``attempts``, the lock, and one
    record: ``DONE.json``, ``FAILED.json`` or ``INTERRUPTED.json``. Written by the report:
    ``curve.csv`` and ``state.json``.
    """

    STATEPOINT = "statepoint.json"
    DONE = "DONE.json"
    FAILED = "FAILED.json"
    INTERRUPTED = "INTERRUPTED.json"
    SCREEN = "screen.txt"
    STDERR = "stderr.txt"
    LOG = "log.liggghts"
    LOADING_LOG = "log.loading.liggghts"
    LOCK = ".cgscale.lock"
    ATTEMPTS = "attempts"
    CURVE = "curve.csv"
    STATE = "state.json"
    #: a run's records, each a JSON object: finished, failed, stopped (in that precedence)
    RECORDS = (DONE, FAILED, INTERRUPTED)
    #: the record of each status
    STATUS_RECORDS: ClassVar[dict[str, str]] = {
        "done": DONE,
        "failed": FAILED,
        "interrupted": INTERRUPTED,
    }

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)

    @classmethod
    def of(cls, campaign_dir: Path | str, run_id: str) -> RunDir:
        return cls(Path(campaign_dir) / RUNS_DIR / run_id)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def __fspath__(self) -> str:
        return str(self.path)

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    @property
    def run_id(self) -> str:
        return self.path.name

    @property
    def statepoint(self) -> Path:
        return self.path / self.STATEPOINT

    @property
    def done(self) -> Path:
        return self.path / self.DONE

    @property
    def failed(self) -> Path:
        return self.path / self.FAILED

    @property
    def interrupted(self) -> Path:
        return self.path / self.INTERRUPTED

    @property
    def screen(self) -> Path:
        return self.path / self.SCREEN

    @property
    def log(self) -> Path:
        return self.path / self.LOG

    @property
    def curve(self) -> Path:
        return self.path / self.CURVE

    @property
    def state_file(self) -> Path:
        return self.path / self.STATE

    def record(
        self, read: Callable[[Path], dict[str, Any] | None]
    ) -> tuple[str | None, dict[str, Any] | None]:
        """The run's record and its status, ``done``, ``failed`` or ``interrupted`` (a
        ``DONE.json`` first, then ``FAILED.json``, then ``INTERRUPTED.json``), read by
        ``read`` (the caller's reader: its error for a broken file); ``(None, None)``
        without one. Whether a DONE.json still matches its deck is the runner's question
        (:func:`cgscale.dispatch.run_one.run_one`)."""
        for status, name in self.STATUS_RECORDS.items():
            data = read(self.path / name)
            if data is not None:
                return status, data
        return None, None


STATEPOINT = RunDir.STATEPOINT
RECORDS = RunDir.RECORDS


def run_path(campaign_dir: Path, run_id: str) -> Path:
    """``campaign_dir/runs/<run_id>``."""
    return RunDir.of(campaign_dir, run_id).path


def write_index(campaign_dir: Path, index: dict[str, Any]) -> None:
    """Write ``campaign.json`` (two-space JSON, a final newline) atomically."""
    write_text_atomic(Path(campaign_dir) / CAMPAIGN_INDEX, json.dumps(index, indent=2) + "\n")


def write_statepoint(run_dir: Path, record: dict[str, Any]) -> None:
    """Write a run's ``statepoint.json`` (two-space JSON, a final newline) atomically."""
    write_text_atomic(Path(run_dir) / STATEPOINT, json.dumps(record, indent=2) + "\n")


def load_index_object(campaign_dir: Path, error: type[Exception]) -> dict[str, Any] | None:
    """``campaign.json``, None if absent; unreadable or not an object: ``error(path, problem)``."""
    return read_json_object(Path(campaign_dir) / CAMPAIGN_INDEX, error)


def load_statepoint(run_dir: Path, error: type[Exception]) -> dict[str, Any] | None:
    """A run's ``statepoint.json``, None if absent; unreadable: ``error(path, problem)``."""
    return read_json_object(Path(run_dir) / STATEPOINT, error)


def load_record(run_dir: Path, name: str, error: type[Exception]) -> dict[str, Any] | None:
    """A run's record ``name`` (one of :data:`RECORDS`), None if absent; unreadable:
    ``error(path, problem)``."""
    if name not in RECORDS:
        raise ValueError(f"{name!r} is not a run record (one of {', '.join(RECORDS)})")
    return read_json_object(Path(run_dir) / name, error)


def append_log(campaign_dir: Path, command: str, arguments: dict[str, Any], outcome: str) -> None:
    """Append one line to ``campaign_dir/cgscale.log`` (created with the directory's parent).

    One ``write`` of one line in append mode: lines of concurrent commands do not mix.
    """
    campaign_dir = Path(campaign_dir)
    if not campaign_dir.is_dir():
        return  # nothing was made: there is no campaign to log for
    stamp = datetime.now(UTC).isoformat(timespec="seconds")
    args = json.dumps(arguments, default=str, sort_keys=True)
    line = (
        f"{stamp} cgscale {__version__} pid {os.getpid()} on {socket.gethostname()}: "
        f"{command} {args} -> {' '.join(outcome.split())}\n"
    )
    fd = os.open(campaign_dir / CAMPAIGN_LOG, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode("utf-8"))
    finally:
        os.close(fd)


def read_index(campaign_dir: Path) -> dict[str, Any] | None:
    """``campaign.json`` of ``campaign_dir`` as a dict, None if absent or unreadable."""
    try:
        data = json.loads((Path(campaign_dir) / CAMPAIGN_INDEX).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def campaign_launcher(campaign_dir: Path) -> str:
    """The campaign's ``execution.launcher`` from its ``campaign.json`` (default ``mpirun``)."""
    index = read_index(campaign_dir) or {}
    execution = (index.get("spec") or {}).get("execution") or {}
    launcher = execution.get("launcher") if isinstance(execution, dict) else None
    return launcher if isinstance(launcher, str) and launcher else "mpirun"


def run_execution(run_dir: Path) -> dict[str, Any]:
    """The ``execution`` defaults of a run's ``statepoint.json`` (``{}`` if it has none).

    A broken statepoint gives ``{}`` too: the runner reports it when it loads it."""
    try:
        data = json.loads((Path(run_dir) / STATEPOINT).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return {}
    settings = data.get("execution") if isinstance(data, dict) else None
    return settings if isinstance(settings, dict) else {}


# ------------------------------------------------------------------ the one lock


def open_locked(path: Path, *, blocking: bool) -> TextIO | None:
    """``path`` opened for appending with an exclusive ``flock`` held on it; None when another
    process holds it (``blocking=False``). The kernel drops the lock when its holder dies."""
    handle = Path(path).open("a+", encoding="utf-8")  # noqa: SIM115  (returned, held open)
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        handle.close()
        return None
    return handle


def unlock(handle: TextIO) -> None:
    if not handle.closed:
        fcntl.flock(handle.fileno(), fcntl.LOCK_UN)
        handle.close()


@contextlib.contextmanager
def locked(
    path: Path, *, blocking: bool, busy: Callable[[], Exception] | None = None
) -> Iterator[TextIO]:
    """Hold the lock on ``path`` while inside; ``busy()`` is raised if another holds it."""
    handle = open_locked(path, blocking=blocking)
    if handle is None:
        raise (busy or (lambda: BlockingIOError(f"{path} is locked")))()
    try:
        yield handle
    finally:
        unlock(handle)


def is_locked(path: Path) -> bool:
    """True if a live process holds the lock on ``path`` (without keeping it)."""
    if not Path(path).exists():
        return False
    handle = open_locked(path, blocking=False)
    if handle is None:
        return True
    unlock(handle)
    return False
