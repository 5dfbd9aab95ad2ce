"""Run LIGGGHTS in one run directory and record the result as ``DONE.json`` or ``FAILED.json``.

Contract of a run directory (written by the render stage): ``statepoint.json`` is a JSON object
with at least ``run_id`` and ``deck`` (the deck's file name in the directory), next to the deck
and its input files. Optional ``"completion": {"marker": "phase_done", "start_marker":
"phase_start", "length_key": "n_steps"}`` makes the run complete only if ``CGSCALE
phase_done step=E`` is on the screen and, when an earlier ``CGSCALE phase_start step=S
n_steps=N`` exists, ``E == S + N`` (the names are the template's: its ``completion``, the
start and length defaulting to its ``curve.start``); a marker
``CGSCALE run_failed <reason>`` (the event is ``completion.failure``) is the deck's own reason
for stopping short and becomes the run's. Without ``completion`` a clean exit without any
error is enough.

Optional ``"prepare": {"deck", "state", "marker", "inputs"}``: the run is two LIGGGHTS
processes. The preparation deck runs first, once per preparation key, in a staging directory
of the prepared-state cache (:mod:`cgscale.dispatch.prepared`; reused when stored and its
checksum holds); its end state is linked into the run directory as ``state`` and the deck
(the loading) starts from it. ``screen.txt``, ``stderr.txt`` and ``log.liggghts`` then hold
the preparation's output followed by the loading's, and the record says which state it used
(``prepared``: key, reused or made). A failed preparation fails the run with its reason
(``prepared.status`` is ``failed`` in ``FAILED.json``), its output copied into the run
directory; the timeout applies to each of the two processes.

Outputs in the run directory: ``screen.txt`` (stdout, line-buffered with ``stdbuf -oL`` so an
MPI abort cannot swallow it), ``stderr.txt``, ``log.liggghts``, then exactly one record,
``DONE.json`` or ``FAILED.json``, written atomically. A valid ``DONE.json`` is final: a later
call returns it without running, and nothing here ever overwrites it. ``.cgscale.lock`` guards
the directory against two dispatchers at once.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import socket
import subprocess
import threading
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import DispatchError, RecordError, RunBusyError
from cgscale.dispatch.launch import launch_argv, which
from cgscale.dispatch.prepared import (
    StoredState,
    key_lock,
    link_state,
    preparation_key,
    publish,
    read_stored,
    staging_dir,
)
from cgscale.dispatch.records import (
    ATTEMPTS,
    DONE,
    FAILED,
    INTERRUPTED,
    KILL_GRACE_S,
    LOCK,
    LOG,
    POLL_S,
    SCREEN,
    SCREEN_TAIL_LINES,
    STATEPOINT,
    STDERR,
    Completion,
    RunOutcome,
    RunSpec,
    Status,
    _Execution,
    _read_json_record,
    load_spec,
    read_record,
    write_json_atomic,
)
from cgscale.fileio import sha256_file
from cgscale.layout import RunDir, locked

#: The loading's own log while it runs; then joined after the preparation's into log.liggghts.
LOADING_LOG = RunDir.LOADING_LOG

__all__ = [
    "ATTEMPTS",
    "DONE",
    "FAILED",
    "INTERRUPTED",
    "LOCK",
    "LOG",
    "SCREEN",
    "SCREEN_TAIL_LINES",
    "STATEPOINT",
    "STDERR",
    "Completion",
    "RunOutcome",
    "RunSpec",
    "Status",
    "build_argv",
    "check_done",
    "load_spec",
    "read_record",
    "run_one",
    "write_json_atomic",
]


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
    if spec.prepare is not None:
        key = preparation_key(spec.run_dir, spec.prepare)
        if (record.get("prepared") or {}).get("key") != key:
            raise RecordError(
                path, f"the preparation {spec.prepare.deck} changed since this run finished; {hint}"
            )
    missing = [name for name in (SCREEN, LOG, *spec.outputs) if not (spec.run_dir / name).is_file()]
    if missing:
        raise RecordError(path, f"output(s) {', '.join(missing)} missing; {hint}")
    return record


def check_done(run_dir: Path) -> dict[str, Any] | None:
    """The run's valid DONE.json (as a rerun would accept it), None without one; reads only.

    :class:`RecordError` when the DONE.json no longer matches the directory."""
    spec = load_spec(Path(run_dir))
    return _valid_done(spec, sha256_file(spec.run_dir / spec.deck))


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


def _locked(run_dir: Path) -> contextlib.AbstractContextManager[object]:
    return locked(run_dir / LOCK, blocking=False, busy=lambda: RunBusyError(run_dir))


# ------------------------------------------------------------------ the process


def build_argv(
    deck: str, *, liggghts: str, mpi_ranks: int, launcher: str = "mpirun", log: str = LOG
) -> list[str]:
    """``[LAUNCHER -np N] stdbuf -oL liggghts -in DECK -log log.liggghts``.

    ``stdbuf`` wraps ``liggghts`` itself (every rank), since that is whose stdout must be
    line-buffered. The launcher (:mod:`cgscale.dispatch.launch`) is used for more than one
    rank only.
    """
    if mpi_ranks < 1:
        raise DispatchError(f"the number of MPI ranks must be at least 1, got {mpi_ranks}")
    exe = which(liggghts, "install LIGGGHTS (apt-get install liggghts) or give its path")
    stdbuf = which("stdbuf", "it is part of GNU coreutils")
    argv = [stdbuf, "-oL", exe, "-in", deck, "-log", log]
    if mpi_ranks > 1:
        argv = launch_argv(argv, launcher, mpi_ranks)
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


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _execute(
    argv: list[str],
    run_dir: Path,
    timeout: float | None,
    grace: float,
    cancel: threading.Event | None = None,
    *,
    append: bool = False,
) -> _Execution:
    """Run ``argv`` in ``run_dir``, its stdout to ``screen.txt`` (appended to with
    ``append``), its stderr to ``stderr.txt``."""
    started = _now()
    t0 = time.monotonic()
    timed_out = cancelled = False
    mode = "ab" if append else "wb"
    with (run_dir / SCREEN).open(mode) as out, (run_dir / STDERR).open(mode) as err:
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


# ------------------------------------------------------------------ the entry point


def run_one(
    run_dir: str | Path,
    *,
    liggghts: str = "liggghts",
    mpi_ranks: int = 1,
    timeout: float | None = None,
    launcher: str = "mpirun",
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
    deck_sha256 = sha256_file(run_dir / spec.deck)
    with _locked(run_dir):
        done = _valid_done(spec, deck_sha256)
        if done is not None:
            return RunOutcome("done", None, run_dir / DONE, done, reused=True)
        attempt = _set_aside_outputs(spec)
        prepared: dict[str, Any] | None = None
        wall_before = 0.0
        started = _now()  # the run's start: its preparation's, if it makes one
        made_here = False
        if spec.prepare is not None:
            made = _prepare(
                spec, liggghts, mpi_ranks, launcher, timeout, kill_grace, cancel, attempt
            )
            if isinstance(made, RunOutcome):
                return made
            stored, prepared = made
            made_here = not prepared["reused"]
            wall_before = float(prepared.get("wall_s") or 0.0) if made_here else 0.0
            link_state(stored, run_dir, spec.prepare.state)
            shutil.copyfile(stored.directory / SCREEN, run_dir / SCREEN)
            shutil.copyfile(stored.directory / STDERR, run_dir / STDERR)
        log_name = LOADING_LOG if spec.prepare is not None else LOG
        argv = build_argv(
            spec.deck, liggghts=liggghts, mpi_ranks=mpi_ranks, launcher=launcher, log=log_name
        )
        ex = _execute(argv, run_dir, timeout, kill_grace, cancel, append=spec.prepare is not None)
        if spec.prepare is not None:
            _join_logs(stored.directory / LOG, run_dir / LOADING_LOG, run_dir / LOG)
        # stopped by us, even if LIGGGHTS exited by itself first (it got the signal too)
        if ex.cancelled or (cancel is not None and cancel.is_set()):
            return _interrupted(spec, attempt, ex, prepared)
        from cgscale.dispatch.assess import _assess  # pandas: only once LIGGGHTS has run

        problems, screen, df, step_col = _assess(spec, ex, timeout)
        missing = [name for name in spec.outputs if not (run_dir / name).is_file()]
        if missing and not problems:
            problems.append(f"output(s) missing after a clean exit: {', '.join(missing)}")

        common = _record_fields(
            attempt,
            ex,
            df,
            step_col,
            screen,
            argv,
            deck={"deck": spec.deck, "deck_sha256": deck_sha256, "mpi_ranks": mpi_ranks},
            wall_s=ex.wall_s + wall_before,
        )
        if made_here:
            common["started"] = started  # wall_s counts the preparation: so does the span
        if prepared is not None:
            common["prepared"] = prepared
        if not problems:
            record = {"run_id": spec.run_id, "status": "done", **common}
            write_json_atomic(run_dir / DONE, record)
            return RunOutcome("done", None, run_dir / DONE, record)
        return _failed(spec, problems, ex, common, screen)


def _failed(
    spec: RunSpec, problems: list[str], ex: _Execution, common: dict[str, Any], screen: Any
) -> RunOutcome:
    from cgscale.dispatch.assess import _signal_name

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
    write_json_atomic(spec.run_dir / FAILED, record)
    return RunOutcome("failed", reason, spec.run_dir / FAILED, record)


def _interrupted(
    spec: RunSpec, attempt: int, ex: _Execution, prepared: dict[str, Any] | None
) -> RunOutcome:
    record = {
        "run_id": spec.run_id,
        "status": "interrupted",
        "reason": "interrupted: the campaign was stopped (SIGINT or SIGTERM)",
        "attempt": attempt,
        "wall_s": ex.wall_s,
        "started": ex.started,
        "finished": ex.finished,
        "host": socket.gethostname(),
        **({"prepared": prepared} if prepared is not None else {}),
    }
    write_json_atomic(spec.run_dir / INTERRUPTED, record)
    return RunOutcome("interrupted", record["reason"], spec.run_dir / INTERRUPTED, record)


# ------------------------------------------------------------------ the preparation


def _join_logs(first: Path, second: Path, out: Path) -> None:
    """``out`` = ``first`` then ``second`` (removed); a missing part is left out."""
    with out.open("wb") as dst:
        for part in (first, second):
            if part.is_file():
                with part.open("rb") as src:
                    shutil.copyfileobj(src, dst)
    second.unlink(missing_ok=True)


def _prepare(
    spec: RunSpec,
    liggghts: str,
    mpi_ranks: int,
    launcher: str,
    timeout: float | None,
    kill_grace: float,
    cancel: threading.Event | None,
    attempt: int,
) -> tuple[StoredState, dict[str, Any]] | RunOutcome:
    """The run's prepared state, reused when stored and valid, else made now (in a staging
    directory renamed into place under the key's lock). A failed or stopped preparation is the
    run's outcome (its record written, the preparation's screen and log copied beside it)."""
    prepare = spec.prepare
    assert prepare is not None
    run_dir, cache = spec.run_dir, spec.cache
    key = preparation_key(run_dir, prepare)
    with key_lock(cache, key, cancel) as held:
        if not held:
            ex = _Execution(0, False, True, 0.0, _now(), _now())
            return _interrupted(spec, attempt, ex, {"key": key, "reused": False})
        stored, broken = read_stored(cache, key)
        if stored is not None:
            return stored, _prepared_entry(stored, reused=True)
        staging = staging_dir(cache, key)
        for name in prepare.files:
            shutil.copyfile(run_dir / name, staging / name)
        argv = build_argv(prepare.deck, liggghts=liggghts, mpi_ranks=mpi_ranks, launcher=launcher)
        ex = _execute(argv, staging, timeout, kill_grace, cancel)
        entry = {"key": key, "reused": False, "wall_s": ex.wall_s, "remade": broken}
        if ex.cancelled or (cancel is not None and cancel.is_set()):
            shutil.rmtree(staging, ignore_errors=True)
            return _interrupted(spec, attempt, ex, entry)
        failure = spec.completion.failure if spec.completion is not None else "run_failed"
        prep_spec = RunSpec(
            run_dir=staging,
            run_id=spec.run_id,
            deck=prepare.deck,
            completion=Completion(
                marker=prepare.marker, start_marker=f"{prepare.marker}_start", failure=failure
            ),
            outputs=(prepare.state,),
        )
        from cgscale.dispatch.assess import _assess

        problems, screen, df, step_col = _assess(prep_spec, ex, timeout)
        if not (staging / prepare.state).is_file() and not problems:
            problems.append(f"the preparation wrote no {prepare.state}")
        common = _record_fields(
            attempt, ex, df, step_col, screen, argv, deck={"deck": prepare.deck}
        )
        if problems:
            for name in (SCREEN, LOG, STDERR):
                if (staging / name).is_file():
                    shutil.copyfile(staging / name, run_dir / name)
            shutil.rmtree(staging, ignore_errors=True)
            common["prepared"] = {**entry, "status": "failed"}
            return _failed(spec, problems, ex, common, screen)
        record = {
            "state": prepare.state,
            "deck": prepare.deck,
            "inputs": {name: sha256_file(staging / name) for name in prepare.files},
            "steps": common["steps"],
            "wall_s": ex.wall_s,
            "liggghts_version": screen.version,
            "mpi_ranks": mpi_ranks,
            "made_by": spec.run_id,
            "host": socket.gethostname(),
        }
        stored = publish(staging, cache, key, record)
        return stored, {**_prepared_entry(stored, reused=False), "remade": broken}


def _record_fields(
    attempt: int,
    ex: _Execution,
    df: Any,
    step_col: str | None,
    screen: Any,
    argv: list[str],
    *,
    deck: dict[str, Any],
    wall_s: float | None = None,
) -> dict[str, Any]:
    """What every record of a LIGGGHTS process says (a run's, or its failed preparation's):
    attempt, exit code, wall time, the last thermo step, the version, ``deck`` (the deck's
    name and what else the record says of it), when, where, how."""
    steps = None
    if step_col is not None and not df.empty and math.isfinite(df[step_col].iloc[-1]):
        steps = int(df[step_col].iloc[-1])
    return {
        "attempt": attempt,
        "exit_code": ex.returncode,
        "wall_s": round(ex.wall_s if wall_s is None else wall_s, 3),
        "steps": steps,
        "n_thermo_rows": len(df),
        "liggghts_version": screen.version,
        "atoms": screen.atoms,
        **deck,
        "started": ex.started,
        "finished": ex.finished,
        "host": socket.gethostname(),
        "argv": argv,
    }


def _prepared_entry(stored: StoredState, *, reused: bool) -> dict[str, Any]:
    """What a run's record says of its prepared state."""
    return {
        "key": stored.key,
        "reused": reused,
        "directory": str(stored.directory),
        "state_sha256": stored.record.get("state_sha256"),
        "steps": stored.record.get("steps"),
        "wall_s": stored.record.get("wall_s"),
    }
