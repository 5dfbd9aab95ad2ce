"""Run LIGGGHTS in one run directory and record the result as ``DONE.json`` or ``FAILED.json``.

Contract of a run directory (written by the render stage): ``statepoint.json`` is a JSON object
with at least ``run_id`` and ``deck`` (the deck's file name in the directory), next to the deck
and its input files. Optional ``"completion": {"marker": "loading_done"}`` makes the run
complete only if ``CGSCALE loading_done step=E`` is on the screen and, when an earlier
``CGSCALE loading_start step=S n_load=N`` exists, ``E == S + N``. Without ``completion`` a clean
exit without any error is enough.

Outputs in the run directory: ``screen.txt`` (stdout, line-buffered with ``stdbuf -oL`` so an
MPI abort cannot swallow it), ``stderr.txt``, ``log.liggghts``, then exactly one record,
``DONE.json`` or ``FAILED.json``, written atomically. A valid ``DONE.json`` is final: a later
call returns it without running, and nothing here ever overwrites it. ``.cgscale.lock`` guards
the directory against two dispatchers at once.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import threading
import time
import warnings
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from cgscale.dispatch.errors import (
    DispatchError,
    ExecutableError,
    RecordError,
    RunBusyError,
    RunDirError,
)
from cgscale.parse import BOUNDARY_COLUMN, RUN_COLUMN, Marker, ParseError, parse_marker, read_log
from cgscale.parse.errors import TruncatedLineWarning

STATEPOINT = "statepoint.json"
DONE = "DONE.json"
FAILED = "FAILED.json"
INTERRUPTED = "INTERRUPTED.json"
SCREEN = "screen.txt"
STDERR = "stderr.txt"
LOG = "log.liggghts"
LOCK = ".cgscale.lock"
ATTEMPTS = "attempts"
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
    start_marker: str = "loading_start"
    length_key: str = "n_load"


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
            raise RunDirError(path, 'completion: must be an object like {"marker": "loading_done"}')
        extra = set(raw) - {"marker", "start_marker", "length_key"}
        if extra:
            raise RunDirError(
                path,
                f"completion: unknown key(s) {sorted(extra)}; valid: marker, "
                "start_marker, length_key",
            )
        completion = Completion(**{k: str(v) for k, v in raw.items()})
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
    )


def _read_json_record(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordError(path, f"unreadable record ({exc}); delete it to run again") from exc
    if not isinstance(data, dict) or data.get("status") not in ("done", "failed", "interrupted"):
        raise RecordError(path, "not a cgscale run record; delete it to run again")
    return data


def read_record(run_dir: str | Path) -> dict[str, Any] | None:
    """The run's DONE.json if it exists, else its FAILED.json, else its INTERRUPTED.json,
    else ``None``."""
    run_dir = Path(run_dir)
    for name in (DONE, FAILED, INTERRUPTED):
        record = _read_json_record(run_dir / name)
        if record is not None:
            return record
    return None


def write_json_atomic(path: Path, record: dict[str, Any]) -> None:
    """Write JSON to a temporary file beside ``path``, fsync it, ``os.replace`` it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            os.fchmod(fh.fileno(), 0o644)
            json.dump(record, fh, indent=2, allow_nan=False)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def _valid_done(spec: RunSpec, deck_sha256: str) -> dict[str, Any] | None:
    path = spec.run_dir / DONE
    record = _read_json_record(path)
    if record is None:
        return None
    hint = "cgscale never overwrites a DONE.json: delete it (or the run directory) to run again"
    if record.get("status") != "done":
        raise RecordError(path, f"status is {record.get('status')!r}, not 'done'; {hint}")
    if str(record.get("run_id")) != spec.run_id:
        raise RecordError(
            path,
            f"records run_id {record.get('run_id')!r} but {STATEPOINT} has {spec.run_id!r}; {hint}",
        )
    if record.get("deck_sha256") != deck_sha256:
        raise RecordError(path, f"the deck {spec.deck} changed since this run finished; {hint}")
    missing = [name for name in (SCREEN, LOG, *spec.outputs) if not (spec.run_dir / name).is_file()]
    if missing:
        raise RecordError(path, f"output(s) {', '.join(missing)} missing; {hint}")
    return record


def _previous_attempts(run_dir: Path) -> int:
    root = run_dir / ATTEMPTS
    if not root.is_dir():
        return 0
    return max((int(p.name) for p in root.iterdir() if p.name.isdigit()), default=0)


def _set_aside_outputs(spec: RunSpec) -> int:
    """Move the outputs of an earlier attempt to ``attempts/<n>/``; return this attempt's number.

    Without an ``inputs`` list (a hand-made run directory) only the known output files move.
    """
    keep = {STATEPOINT, spec.deck, *spec.inputs, ATTEMPTS, LOCK, DONE}
    if spec.inputs:
        leftovers = [
            p for p in spec.run_dir.iterdir() if p.name not in keep and not p.name.startswith(".")
        ]
    else:
        leftovers = [spec.run_dir / n for n in (FAILED, SCREEN, STDERR, LOG, *spec.outputs)]
        leftovers = [p for p in leftovers if p.exists()]
    previous = _previous_attempts(spec.run_dir)
    if leftovers:
        target = spec.run_dir / ATTEMPTS / str(previous + 1)
        target.mkdir(parents=True)
        for item in leftovers:
            os.replace(item, target / item.name)
        previous += 1
    return previous + 1


@contextlib.contextmanager
def _locked(run_dir: Path) -> Iterator[None]:
    with (run_dir / LOCK).open("a") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunBusyError(run_dir) from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


# ------------------------------------------------------------------ the process


def _which(name: str, hint: str) -> str:
    found = shutil.which(name)
    if found is None:
        raise ExecutableError(name, hint)
    return str(Path(found).resolve()) if os.sep in name else found


def build_argv(deck: str, *, liggghts: str, mpi_ranks: int, mpirun: str = "mpirun") -> list[str]:
    """``[mpirun --allow-run-as-root -np N] stdbuf -oL liggghts -in DECK -log log.liggghts``.

    ``stdbuf`` wraps ``liggghts`` itself (every rank), since that is whose stdout must be
    line-buffered. ``--allow-run-as-root`` is an Open MPI option.
    """
    if mpi_ranks < 1:
        raise DispatchError(f"mpi_ranks must be at least 1, got {mpi_ranks}")
    exe = _which(liggghts, "install LIGGGHTS (apt-get install liggghts) or pass its path")
    stdbuf = _which("stdbuf", "it is part of GNU coreutils")
    argv = [stdbuf, "-oL", exe, "-in", deck, "-log", LOG]
    if mpi_ranks > 1:
        mpi = _which(mpirun, "install Open MPI (apt-get install openmpi-bin) or use mpi_ranks=1")
        argv = [mpi, "--allow-run-as-root", "-np", str(mpi_ranks), *argv]
    # die with the thread that started it, even on a kill -9 of cgscale (Linux only)
    setpriv = shutil.which("setpriv")
    if setpriv is not None:
        argv = [setpriv, "--pdeathsig", "KILL", *argv]
    return argv


def _group_members(pgid: int) -> list[int]:
    """Live (non-zombie) processes in process group ``pgid``."""
    proc = Path("/proc")
    if not proc.is_dir():
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return []
        except PermissionError:
            return [pgid]
        return [pgid]
    members = []
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue  # the process ended while we looked
        # "pid (comm) state ppid pgrp ...": comm may contain spaces and parentheses
        fields = stat[stat.rfind(")") + 2 :].split()
        if len(fields) >= 3 and int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(entry.name))
    return members


def _signal_group(pgid: int, sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError):  # the whole group has already gone
        os.killpg(pgid, sig)


def _stop_group(proc: subprocess.Popen[bytes], grace: float) -> None:
    """SIGTERM the process group, SIGKILL whatever is left after ``grace`` seconds, reap."""
    pgid = proc.pid
    if proc.poll() is None or _group_members(pgid):
        _signal_group(pgid, signal.SIGTERM)
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline:
            if proc.poll() is not None and not _group_members(pgid):
                break
            time.sleep(0.05)
        else:
            _signal_group(pgid, signal.SIGKILL)
    proc.wait()


@dataclass(frozen=True)
class _Execution:
    returncode: int
    timed_out: bool
    cancelled: bool
    wall_s: float
    started: str
    finished: str


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _execute(
    argv: list[str],
    run_dir: Path,
    timeout: float | None,
    grace: float,
    cancel: threading.Event | None = None,
) -> _Execution:
    started = _now()
    t0 = time.monotonic()
    timed_out = cancelled = False
    with (run_dir / SCREEN).open("wb") as out, (run_dir / STDERR).open("wb") as err:
        proc = subprocess.Popen(
            argv,
            cwd=run_dir,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=err,
            start_new_session=True,
        )
        try:
            while proc.poll() is None:
                if cancel is not None and cancel.is_set():
                    cancelled = True
                    break
                if timeout is not None and time.monotonic() - t0 > timeout:
                    timed_out = True
                    break
                with contextlib.suppress(subprocess.TimeoutExpired):
                    proc.wait(timeout=POLL_S)
        finally:
            # also on KeyboardInterrupt; and leftovers of a clean exit (children of the deck)
            _stop_group(proc, grace)
    return _Execution(
        returncode=proc.returncode,
        timed_out=timed_out,
        cancelled=cancelled,
        wall_s=round(time.monotonic() - t0, 3),
        started=started,
        finished=_now(),
    )


# ------------------------------------------------------------------ judging the output


@dataclass
class _TextScan:
    first_error: str | None = None
    lost_atoms: str | None = None
    mpi_abort: str | None = None
    mpi_signal: int | None = None
    version: str | None = None
    last_line: str | None = None
    markers: list[Marker] = field(default_factory=list)
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=SCREEN_TAIL_LINES))


def _scan_text(path: Path) -> _TextScan:
    scan = _TextScan()
    if not path.is_file():
        return scan
    with path.open("r", encoding="utf-8", errors="replace") as fh:
        for lineno, raw in enumerate(fh, 1):
            line = raw.rstrip("\r\n")
            scan.tail.append(line)
            stripped = line.strip()
            if not stripped:
                continue
            if any(ch.isalnum() for ch in stripped):  # not a "-----" banner rule
                scan.last_line = stripped
            if scan.version is None and lineno <= 50:
                match = _VERSION_RE.match(stripped)
                if match:
                    scan.version = match.group(1).strip()
            if scan.first_error is None and stripped.startswith("ERROR"):
                scan.first_error = stripped
            if scan.lost_atoms is None and "Lost atoms" in stripped:
                scan.lost_atoms = stripped
            if scan.mpi_abort is None and "MPI_ABORT" in stripped:
                scan.mpi_abort = stripped
            if scan.mpi_signal is None:
                match = _MPI_SIGNAL_RE.search(stripped)
                if match:
                    scan.mpi_signal = int(match.group(1))
            if stripped.startswith("CGSCALE") and raw.endswith("\n"):
                marker = parse_marker(line, lineno)
                if marker is not None:
                    scan.markers.append(marker)
    return scan


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _thermo_problems(df: pd.DataFrame, step_col: str | None) -> list[str]:
    problems: list[str] = []
    columns = [c for c in df.columns if c not in (RUN_COLUMN, BOUNDARY_COLUMN)]
    if df.empty or not columns:
        return problems

    def at(i: int) -> str:
        step = df[step_col].iloc[i] if step_col else None
        where = f"step {step:.0f}" if step is not None and np.isfinite(step) else f"row {i + 1}"
        return f"{where} (run {df[RUN_COLUMN].iloc[i]})"

    values = df[columns].to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        word = "NaN" if np.isnan(values[i, j]) else f"{values[i, j]}"
        problems.append(f"{word} in thermo column {columns[j]!r} at {at(i)}")
    atoms_col = next((c for c in columns if c.lower() == "atoms"), None)
    if atoms_col is not None:
        atoms = df[atoms_col].to_numpy(dtype=float)
        drops = np.flatnonzero(np.diff(atoms) < 0)
        if drops.size:
            k = int(drops[0])
            problems.append(
                f"particles lost: {atoms_col} fell from {atoms[k]:.0f} to {atoms[k + 1]:.0f} "
                f"at {at(k + 1)}"
            )
    return problems


def _marker_int(marker: Marker, key: str) -> int | str:
    """The integer value of ``key`` in ``marker``, or a problem sentence."""
    text = marker.fields.get(key)
    if text is None:
        return f"marker {marker.event!r} on {SCREEN} line {marker.line} has no {key}="
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not np.isfinite(value) or value != int(value):
        return f"marker {marker.event!r} on {SCREEN} line {marker.line} has {key}={text!r}"
    return int(value)


def _completion_problem(
    completion: Completion, markers: list[Marker], last_step: int | None
) -> str | None:
    ends = [m for m in markers if m.event == completion.marker]
    if not ends:
        last = f"; last marker: {markers[-1].text}" if markers else "; no CGSCALE marker at all"
        at = f"; last thermo step {last_step}" if last_step is not None else ""
        return f"incomplete: no 'CGSCALE {completion.marker}' marker on {SCREEN}{last}{at}"
    end = ends[-1]
    starts = [
        m
        for m in markers
        if m.event == completion.start_marker
        and m.line < end.line
        and completion.length_key in m.fields
    ]
    if not starts:
        return None
    start = starts[-1]
    values: list[int] = []
    for marker, key in ((end, "step"), (start, "step"), (start, completion.length_key)):
        value = _marker_int(marker, key)
        if isinstance(value, str):
            return f"incomplete: {value}"
        values.append(value)
    e, s, n = values
    if e != s + n:
        return (
            f"incomplete: {completion.marker} at step {e}, expected {completion.start_marker} "
            f"step {s} + {completion.length_key} {n} = {s + n}"
        )
    return None


def _assess(
    spec: RunSpec, ex: _Execution, timeout: float | None
) -> tuple[list[str], _TextScan, pd.DataFrame, str | None]:
    """Every problem found, most decisive first; plus the screen scan and thermo table."""
    run_dir = spec.run_dir
    screen = _scan_text(run_dir / SCREEN)
    log = _scan_text(run_dir / LOG)
    stderr = _scan_text(run_dir / STDERR)
    problems: list[str] = []

    if ex.timed_out:
        problems.append(f"timeout: still running after the limit of {timeout:g} s; killed")
    for name, scan in ((SCREEN, screen), (LOG, log), (STDERR, stderr)):
        if scan.first_error is not None:
            problems.append(f"{scan.first_error} [{name}]")
            break
    if ex.returncode < 0 and not ex.timed_out:
        number = -ex.returncode
        problems.append(f"killed by {_signal_name(number)} (signal {number})")
    if stderr.mpi_signal is not None:
        problems.append(f"an MPI rank died of {_signal_name(stderr.mpi_signal)} [{STDERR}]")
    if stderr.mpi_abort is not None:
        problems.append(f"MPI_ABORT in {STDERR}: {stderr.mpi_abort}")
    if ex.returncode > 0:
        last = f"; last stderr line: {stderr.last_line}" if stderr.last_line else ""
        problems.append(f"exit code {ex.returncode}{last}")

    df = pd.DataFrame()
    if (run_dir / SCREEN).is_file():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TruncatedLineWarning)  # expected after a kill
                df = read_log(run_dir / SCREEN)
        except ParseError as exc:
            problems.append(f"unreadable thermo output: {exc}")
    step_col = next((c for c in df.columns if str(c).lower() == "step"), None)
    problems.extend(_thermo_problems(df, step_col))
    lost_text = screen.lost_atoms or log.lost_atoms
    if lost_text is not None and not any(p.startswith("particles lost") for p in problems):
        problems.append(f"particles lost: {lost_text}")

    last_step = None
    if step_col is not None and not df.empty and np.isfinite(df[step_col].iloc[-1]):
        last_step = int(df[step_col].iloc[-1])
    if spec.completion is not None:
        problem = _completion_problem(spec.completion, screen.markers, last_step)
        if problem is not None:
            problems.append(problem)
    return problems, screen, df, step_col


# ------------------------------------------------------------------ the entry point


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def run_one(
    run_dir: str | Path,
    *,
    liggghts: str = "liggghts",
    mpi_ranks: int = 1,
    timeout: float | None = None,
    mpirun: str = "mpirun",
    kill_grace: float = KILL_GRACE_S,
    cancel: threading.Event | None = None,
) -> RunOutcome:
    """Run the deck of ``run_dir`` once and write its DONE.json or FAILED.json.

    An existing valid DONE.json is returned without running (``reused=True``); a DONE.json
    that no longer matches the directory raises :class:`RecordError` rather than being
    overwritten. A stale FAILED.json (a retry) is removed before the run starts. A failed
    simulation is not an exception: it is ``status == "failed"`` with a one-line ``reason``.
    """
    run_dir = Path(run_dir).resolve()
    if timeout is not None and not timeout > 0:
        raise DispatchError(f"timeout must be a positive number of seconds, got {timeout}")
    spec = load_spec(run_dir)
    deck_sha256 = _sha256(run_dir / spec.deck)
    with _locked(run_dir):
        done = _valid_done(spec, deck_sha256)
        if done is not None:
            return RunOutcome("done", None, run_dir / DONE, done, reused=True)
        argv = build_argv(spec.deck, liggghts=liggghts, mpi_ranks=mpi_ranks, mpirun=mpirun)
        attempt = _set_aside_outputs(spec)

        ex = _execute(argv, run_dir, timeout, kill_grace, cancel)
        # stopped by us, even if LIGGGHTS exited by itself first (it got the signal too)
        if ex.cancelled or (cancel is not None and cancel.is_set()):
            record = {
                "run_id": spec.run_id,
                "status": "interrupted",
                "reason": "interrupted: the campaign was stopped (SIGINT or SIGTERM)",
                "attempt": attempt,
                "wall_s": ex.wall_s,
                "started": ex.started,
                "finished": ex.finished,
                "host": socket.gethostname(),
            }
            write_json_atomic(run_dir / INTERRUPTED, record)
            return RunOutcome("interrupted", record["reason"], run_dir / INTERRUPTED, record)
        problems, screen, df, step_col = _assess(spec, ex, timeout)
        missing = [name for name in spec.outputs if not (run_dir / name).is_file()]
        if missing and not problems:
            problems.append(f"output(s) missing after a clean exit: {', '.join(missing)}")

        steps = None
        if step_col is not None and not df.empty and np.isfinite(df[step_col].iloc[-1]):
            steps = int(df[step_col].iloc[-1])
        common = {
            "attempt": attempt,
            "exit_code": ex.returncode,
            "wall_s": ex.wall_s,
            "steps": steps,
            "n_thermo_rows": len(df),
            "liggghts_version": screen.version,
            "deck": spec.deck,
            "deck_sha256": deck_sha256,
            "mpi_ranks": mpi_ranks,
            "started": ex.started,
            "finished": ex.finished,
            "host": socket.gethostname(),
            "argv": argv,
        }
        if not problems:
            record = {"run_id": spec.run_id, "status": "done", **common}
            write_json_atomic(run_dir / DONE, record)
            return RunOutcome("done", None, run_dir / DONE, record)

        reason = " ".join(problems[0].split())  # one line, whatever the deck printed
        record = {
            "run_id": spec.run_id,
            "status": "failed",
            "reason": reason,
            "problems": [" ".join(p.split()) for p in problems],
            "signal": _signal_name(-ex.returncode) if ex.returncode < 0 else None,
            "timed_out": ex.timed_out,
            **common,
            "screen_tail": list(screen.tail),
        }
        write_json_atomic(run_dir / FAILED, record)
        return RunOutcome("failed", reason, run_dir / FAILED, record)
