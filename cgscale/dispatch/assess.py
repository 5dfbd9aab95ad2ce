"""Judging a finished LIGGGHTS process: errors, signals, NaN, lost particles, completion.

Every problem is one sentence; the first (most decisive) becomes the run's reason.
"""

from __future__ import annotations

import re
import signal
import warnings
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.dispatch.records import (
    _MPI_SIGNAL_RE,
    _VERSION_RE,
    LOG,
    SCREEN,
    SCREEN_TAIL_LINES,
    STDERR,
    Completion,
    RunSpec,
    _Execution,
)
from cgscale.parse import BOUNDARY_COLUMN, RUN_COLUMN, Marker, ParseError, parse_marker, read_log
from cgscale.parse.errors import TruncatedLineWarning

_LOOP_RE = re.compile(r"^Loop time of \S+ on \d+ procs for \d+ steps with (\d+) atoms")

# ------------------------------------------------------------------ judging the output


@dataclass
class _TextScan:
    first_error: str | None = None
    lost_atoms: str | None = None
    mpi_abort: str | None = None
    mpi_signal: int | None = None
    version: str | None = None
    atoms: int | None = None
    """The most particles a ``run`` ended with (its ``Loop time ... with N atoms`` lines)."""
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
            if stripped.startswith("Loop time of "):
                match = _LOOP_RE.match(stripped)
                if match:  # the most the run had (a silo's outflow removes some)
                    scan.atoms = max(scan.atoms or 0, int(match.group(1)))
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


def _thermo_problems(
    df: pd.DataFrame, step_col: str | None, *, particles_may_leave: bool = False
) -> list[str]:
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
    if atoms_col is not None and not particles_may_leave:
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
    leave = spec.completion is not None and spec.completion.particles_may_leave
    problems.extend(_thermo_problems(df, step_col, particles_may_leave=leave))
    lost_text = screen.lost_atoms or log.lost_atoms
    if lost_text is not None and not any(p.startswith("particles lost") for p in problems):
        problems.append(f"particles lost: {lost_text}")

    last_step = None
    if step_col is not None and not df.empty and np.isfinite(df[step_col].iloc[-1]):
        last_step = int(df[step_col].iloc[-1])
    if spec.completion is not None:
        failed = [m for m in screen.markers if m.event == spec.completion.failure]
        if failed:  # the deck's own reason comes first: it says why the run stopped
            body = failed[-1].text[len(spec.completion.failure) :].strip()
            problems.insert(0, body or f"the deck stopped ('CGSCALE {failed[-1].text}')")
        problem = _completion_problem(spec.completion, screen.markers, last_step)
        if problem is not None:
            problems.append(problem)
    return problems, screen, df, step_col
