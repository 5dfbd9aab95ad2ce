"""Submit the runs of a rendered campaign to Slurm as job arrays, and ask Slurm about them.

Layout, under a campaign directory ``OUT/<campaign>/`` (``campaign.json``, ``runs/<run_id>/``)::

    slurm/array-0001.sh      the sbatch script of one array
    slurm/array-0001.runs    its run ids, one a line: array task i runs line i + 1
    slurm/jobs.json          every submission (job id, script, list file, run ids, time, command)
    slurm/logs/%A_%a.out     Slurm's stdout / stderr of each task (.err)

A task is ``python -m cgscale run-task CAMPAIGN_DIR --list FILE --index $SLURM_ARRAY_TASK_ID``
with the Python that submitted, so the job uses the same environment. The run's own record
(``DONE.json`` / ``FAILED.json``, written by :func:`cgscale.dispatch.run_one.run_one`) decides
whether it succeeded; Slurm's state only says whether it is still queued or running.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shlex
import subprocess
import sys
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from enum import Enum
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import DispatchError, ExecutableError, SlurmError, TaskError
from cgscale.dispatch.run_one import DONE, STATEPOINT, write_json_atomic
from cgscale.fileio import write_text_atomic

SLURM_DIR = "slurm"
LOGS_DIR = "logs"
JOBS_FILE = "jobs.json"
LOCK_FILE = ".submit.lock"
SCRIPT_SUFFIX = ".sh"
LIST_SUFFIX = ".runs"
DEFAULT_ARRAY_LIMIT = 1000
"""Tasks per array when ``scontrol show config`` cannot be asked (Slurm's MaxArraySize 1001)."""
TIME_MARGIN_S = 300.0
"""Added to a run's own timeout for the default job time limit, so that ``run_one`` times the
run out and writes ``FAILED.json`` before Slurm kills the task."""
COMMAND_TIMEOUT_S = 60.0
ENTRY_MODULE = "cgscale"
"""The module the array task runs with ``python -m``."""

_ARRAY_NAME = re.compile(r"^array-(\d+)\.sh$")
_SLURM_TIME = re.compile(
    r"^(?:\d+|\d+:\d{1,2}|\d+:\d{1,2}:\d{1,2}|\d+-\d+|\d+-\d+:\d{1,2}|\d+-\d+:\d{1,2}:\d{1,2}"
    r"|UNLIMITED|INFINITE)$",
    re.IGNORECASE,
)
_JOB_ID = re.compile(r"^(\d+)(?:;(\S+))?$")
_UNSAFE_PATH = re.compile(r"[\s\"'\\`$]")


# ------------------------------------------------------------------ states


class JobState(Enum):
    """What Slurm says about one array task, reduced to what cgscale acts on."""

    PENDING = "PENDING"
    """Queued, not started yet (also requeued, held, or its node still configuring)."""
    RUNNING = "RUNNING"
    """Started and not finished (also completing, signaling, staging out)."""
    SUSPENDED = "SUSPENDED"
    """Started, then suspended or stopped by Slurm or an administrator; it may resume."""
    COMPLETED = "COMPLETED"
    """The task's script exited 0. For cgscale this means ``run-task`` found the run done."""
    FAILED = "FAILED"
    """The task's script exited non-zero (``run-task`` exits 1 for a failed run)."""
    CANCELLED = "CANCELLED"
    """Cancelled by a user or an administrator (scancel; sacct shows "CANCELLED by UID")."""
    TIMEOUT = "TIMEOUT"
    """Killed at the job's time limit (or its deadline)."""
    NODE_FAIL = "NODE_FAIL"
    """Its node failed or did not boot."""
    OUT_OF_MEMORY = "OUT_OF_MEMORY"
    """Killed for using more memory than it asked for."""
    PREEMPTED = "PREEMPTED"
    """Preempted by a job of higher priority (and not requeued)."""
    UNKNOWN = "UNKNOWN"
    """Slurm does not know the task (finished and forgotten, accounting off) or the code is new."""


_STATE_CODES: dict[str, JobState] = {
    # long names (squeue %T, sacct State) and the short codes of squeue %t
    "PENDING": JobState.PENDING,
    "PD": JobState.PENDING,
    "CONFIGURING": JobState.PENDING,
    "CF": JobState.PENDING,
    "REQUEUED": JobState.PENDING,
    "RQ": JobState.PENDING,
    "REQUEUE_HOLD": JobState.PENDING,
    "RH": JobState.PENDING,
    "REQUEUE_FED": JobState.PENDING,
    "RF": JobState.PENDING,
    "RESV_DEL_HOLD": JobState.PENDING,
    "RD": JobState.PENDING,
    "RUNNING": JobState.RUNNING,
    "R": JobState.RUNNING,
    "COMPLETING": JobState.RUNNING,
    "CG": JobState.RUNNING,
    "SIGNALING": JobState.RUNNING,
    "SI": JobState.RUNNING,
    "STAGE_OUT": JobState.RUNNING,
    "SO": JobState.RUNNING,
    "RESIZING": JobState.RUNNING,
    "RS": JobState.RUNNING,
    "SUSPENDED": JobState.SUSPENDED,
    "S": JobState.SUSPENDED,
    "STOPPED": JobState.SUSPENDED,
    "ST": JobState.SUSPENDED,
    "COMPLETED": JobState.COMPLETED,
    "CD": JobState.COMPLETED,
    "FAILED": JobState.FAILED,
    "F": JobState.FAILED,
    "SPECIAL_EXIT": JobState.FAILED,
    "SE": JobState.FAILED,
    "CANCELLED": JobState.CANCELLED,
    "CA": JobState.CANCELLED,
    "REVOKED": JobState.CANCELLED,
    "RV": JobState.CANCELLED,
    "TIMEOUT": JobState.TIMEOUT,
    "TO": JobState.TIMEOUT,
    "DEADLINE": JobState.TIMEOUT,
    "DL": JobState.TIMEOUT,
    "NODE_FAIL": JobState.NODE_FAIL,
    "NF": JobState.NODE_FAIL,
    "BOOT_FAIL": JobState.NODE_FAIL,
    "BF": JobState.NODE_FAIL,
    "OUT_OF_MEMORY": JobState.OUT_OF_MEMORY,
    "OOM": JobState.OUT_OF_MEMORY,
    "PREEMPTED": JobState.PREEMPTED,
    "PR": JobState.PREEMPTED,
}

FAILING_STATES: tuple[JobState, ...] = (
    JobState.FAILED,
    JobState.CANCELLED,
    JobState.TIMEOUT,
    JobState.NODE_FAIL,
    JobState.OUT_OF_MEMORY,
    JobState.PREEMPTED,
)
"""States in which a task ended without its run finishing (the run's record may say more)."""

ACTIVE_STATES: tuple[JobState, ...] = (JobState.PENDING, JobState.RUNNING, JobState.SUSPENDED)
"""States in which a task may still run: its run must not be submitted again."""


def job_state(code: str) -> JobState:
    """Map a Slurm state code (``squeue %T``/``%t``, ``sacct State``) to a :class:`JobState`.

    ``sacct`` decorations are dropped: ``"CANCELLED by 0"`` and ``"CANCELLED+"`` are CANCELLED.
    An empty or unrecognised code is UNKNOWN.
    """
    words = code.strip().split()
    if not words:
        return JobState.UNKNOWN
    return _STATE_CODES.get(words[0].rstrip("+").upper(), JobState.UNKNOWN)


# ------------------------------------------------------------------ options and plans


@dataclass(frozen=True)
class SlurmOptions:
    """How to submit: all optional; ``None`` means Slurm's or cgscale's default."""

    partition: str | None = None
    time: str | None = None
    """Per-task time limit in a Slurm format (``90``, ``1:30:00``, ``2-00:00:00``); default:
    the campaign's per-run timeout plus :data:`TIME_MARGIN_S`."""
    array_limit: int | None = None
    """Most tasks in one array; default: ``MaxArraySize - 1`` from ``scontrol show config``."""
    throttle: int | None = None
    """At most this many tasks of an array run at once (``--array=0-N%K``)."""
    extra: tuple[str, ...] = ()
    """More sbatch options, one per ``#SBATCH`` line (``--mem=2G``, ``--account=proj``)."""
    runs_per_task: int = 1
    """K runs in one array task, one after the other (each with its own record)."""
    liggghts: str | None = None
    """The LIGGGHTS executable the tasks run (an absolute path); default ``liggghts``."""

    def __post_init__(self) -> None:
        if self.partition is not None and (
            not self.partition or any(ch.isspace() for ch in self.partition)
        ):
            raise DispatchError(f"a Slurm partition name has no spaces, got {self.partition!r}")
        if self.time is not None and not _SLURM_TIME.match(self.time):
            raise DispatchError(
                f"time limit {self.time!r} is not a Slurm time; valid: minutes, MM:SS, "
                "HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or UNLIMITED"
            )
        for what, value in (
            ("array limit", self.array_limit),
            ("throttle", self.throttle),
            ("number of runs per task", self.runs_per_task),
        ):
            if value is not None and value < 1:
                raise DispatchError(f"the {what} must be at least 1, got {value}")
        if self.liggghts is not None:
            _check_path(Path(self.liggghts))
        for line in self.extra:
            if not line.startswith("-") or "\n" in line or "\r" in line:
                raise DispatchError(
                    f"extra sbatch option {line!r} must be one option starting with '-'"
                )


def slurm_time(seconds: float) -> str:
    """Seconds as a Slurm time ``D-HH:MM:SS``, rounded up to a whole minute."""
    minutes = max(1, -(-int(seconds) // 60))
    days, rest = divmod(minutes, 24 * 60)
    return f"{days}-{rest // 60:02d}:{rest % 60:02d}:00"


@dataclass(frozen=True)
class ArrayPlan:
    """One job array: its number in ``slurm/``, its runs, and where its files go."""

    number: int
    run_ids: tuple[str, ...]
    script: Path
    list_file: Path
    runs_per_task: int = 1

    @property
    def tasks(self) -> int:
        return -(-len(self.run_ids) // self.runs_per_task)

    def array_spec(self, throttle: int | None) -> str:
        spec = f"0-{self.tasks - 1}"
        return f"{spec}%{throttle}" if throttle is not None else spec


@dataclass(frozen=True)
class Execution:
    """What every task of a campaign needs: MPI ranks and the per-run timeout."""

    mpi_ranks: int = 1
    timeout_s: float | None = None


@dataclass(frozen=True)
class ArrayJob:
    """An array as submitted (or, in a dry run, as it would be)."""

    plan: ArrayPlan
    script_text: str
    command: tuple[str, ...]
    job_id: str | None = None
    cluster: str | None = None

    @property
    def command_line(self) -> str:
        return shlex.join(self.command)


@dataclass(frozen=True)
class SubmitResult:
    campaign_dir: Path
    arrays: tuple[ArrayJob, ...]
    dry_run: bool
    execution: Execution = field(default_factory=Execution)

    @property
    def job_ids(self) -> tuple[str, ...]:
        return tuple(a.job_id for a in self.arrays if a.job_id is not None)


def slurm_dir(campaign_dir: Path) -> Path:
    return Path(campaign_dir) / SLURM_DIR


def _check_path(path: Path) -> None:
    if _UNSAFE_PATH.search(str(path)):
        raise DispatchError(
            f"{path}: Slurm scripts cannot hold a path with spaces, quotes, '\\', '`' or '$'; "
            "render the campaign under a plainer --out directory"
        )


def plan_arrays(
    campaign_dir: Path,
    run_ids: Sequence[str],
    array_limit: int,
    first_number: int = 1,
    runs_per_task: int = 1,
) -> list[ArrayPlan]:
    """Split ``run_ids`` into arrays of at most ``array_limit`` tasks of ``runs_per_task``
    runs each, numbered from ``first_number`` (``slurm/array-0001.sh``, ...)."""
    if array_limit < 1 or runs_per_task < 1:
        raise DispatchError(
            f"array limit and runs per task must be at least 1, got {array_limit}, {runs_per_task}"
        )
    root = slurm_dir(Path(campaign_dir))
    plans = []
    size = array_limit * runs_per_task
    for k, start in enumerate(range(0, len(run_ids), size)):
        number = first_number + k
        plans.append(
            ArrayPlan(
                number=number,
                run_ids=tuple(run_ids[start : start + size]),
                script=root / f"array-{number:04d}{SCRIPT_SUFFIX}",
                list_file=root / f"array-{number:04d}{LIST_SUFFIX}",
                runs_per_task=runs_per_task,
            )
        )
    return plans


def sbatch_script(
    plan: ArrayPlan,
    *,
    campaign: str,
    campaign_dir: Path,
    options: SlurmOptions,
    execution: Execution,
    python: str | None = None,
) -> str:
    """The bash script of one array; every path in it is absolute.

    ``--ntasks`` is the campaign's MPI ranks with one CPU each (``run_one`` calls ``mpirun``
    inside the allocation, and Open MPI takes its slots from Slurm's task count).
    """
    campaign_dir = Path(campaign_dir).absolute()
    python = python or os.path.abspath(sys.executable)  # not resolved: a venv's python is a link
    _check_path(campaign_dir)
    _check_path(Path(python))
    logs = str(slurm_dir(campaign_dir) / LOGS_DIR).replace("%", "%%")
    time_limit = options.time
    k = plan.runs_per_task
    if time_limit is None and execution.timeout_s is not None:
        time_limit = slurm_time(k * execution.timeout_s + TIME_MARGIN_S)
    task_line = (
        f"# task i runs the run id on line i + 1 of {plan.list_file.name}"
        if k == 1
        else f"# task i runs the run ids on lines {k} i + 1 .. {k} i + {k} of "
        f"{plan.list_file.name}, one after the other"
    )
    tail = [*(["--runs-per-task", str(k)] if k > 1 else [])]
    if options.liggghts is not None:
        tail += ["--liggghts", shlex.quote(options.liggghts)]
    lines = [
        "#!/bin/bash",
        f"# cgscale: campaign {campaign}, array {plan.number}, {len(plan.run_ids)} runs;",
        task_line,
        f"#SBATCH --job-name=cgscale-{campaign}",
        f"#SBATCH --array={plan.array_spec(options.throttle)}",
        f"#SBATCH --output={logs}/%A_%a.out",
        f"#SBATCH --error={logs}/%A_%a.err",
    ]
    if time_limit is not None:
        lines.append(f"#SBATCH --time={time_limit}")
    if options.partition is not None:
        lines.append(f"#SBATCH --partition={options.partition}")
    lines += [
        f"#SBATCH --ntasks={execution.mpi_ranks}",
        "#SBATCH --cpus-per-task=1",
        *(f"#SBATCH {line}" for line in options.extra),
        "set -euo pipefail",
        f"cd {shlex.quote(str(campaign_dir))}",
        " ".join(
            [
                "exec",
                shlex.quote(python),
                "-m",
                ENTRY_MODULE,
                "run-task",
                shlex.quote(str(campaign_dir)),
                "--list",
                shlex.quote(str(plan.list_file.absolute())),
                "--index",
                '"$SLURM_ARRAY_TASK_ID"',
                *tail,
            ]
        ),
    ]
    return "\n".join(lines) + "\n"


def parse_job_id(text: str) -> tuple[str, str | None]:
    """The job id and cluster name from ``sbatch --parsable``: ``"123"`` or ``"123;cluster"``."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    match = _JOB_ID.match(lines[-1]) if lines else None
    if match is None:
        raise SlurmError(
            "sbatch --parsable",
            f"printed {text.strip()[-200:]!r}" if text.strip() else "printed nothing",
            "expected a job id like '123' or '123;cluster'; check with squeue whether the job "
            "was queued before submitting again",
        )
    return match.group(1), match.group(2)


# ------------------------------------------------------------------ running Slurm's commands


def _tail(text: str, lines: int = 3) -> str:
    kept = [line.strip() for line in text.splitlines() if line.strip()]
    return " | ".join(kept[-lines:])


def _run(argv: Sequence[str], hint: str) -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(
            list(argv),
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=COMMAND_TIMEOUT_S,
            check=False,
        )
    except FileNotFoundError:
        raise ExecutableError(
            argv[0],
            "install Slurm's client commands (apt-get install slurm-wlm), or start a one-node "
            "Slurm with scripts/slurm-up.sh",
        ) from None
    except subprocess.TimeoutExpired:
        raise SlurmError(
            shlex.join(argv), f"no answer within {COMMAND_TIMEOUT_S:g} s", hint
        ) from None


def max_array_size() -> int | None:
    """``MaxArraySize`` from ``scontrol show config``, or ``None`` if it cannot be asked."""
    try:
        proc = subprocess.run(
            ["scontrol", "show", "config"],
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=COMMAND_TIMEOUT_S,
            check=False,
        )
    except (FileNotFoundError, subprocess.TimeoutExpired):
        return None
    match = re.search(r"^MaxArraySize\s*=\s*(\d+)", proc.stdout, re.MULTILINE)
    return int(match.group(1)) if proc.returncode == 0 and match else None


def default_array_limit() -> int:
    size = max_array_size()
    return max(1, size - 1) if size is not None else DEFAULT_ARRAY_LIMIT


# ------------------------------------------------------------------ jobs.json


def read_jobs(campaign_dir: Path) -> list[dict[str, Any]]:
    """Every submission recorded in ``slurm/jobs.json``, oldest first (``[]`` if none)."""
    path = slurm_dir(Path(campaign_dir)) / JOBS_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DispatchError(f"{path}: unreadable ({exc}); restore it or move it aside") from None
    subs = data.get("submissions") if isinstance(data, dict) else None
    if not isinstance(subs, list) or not all(
        isinstance(s, dict)
        and isinstance(s.get("job_id"), str)
        and isinstance(s.get("run_ids"), list)
        for s in subs
    ):
        raise DispatchError(f"{path}: not a cgscale jobs file (no 'submissions' list)")
    return subs


def _append_job(campaign_dir: Path, campaign: str, entry: dict[str, Any]) -> None:
    subs = read_jobs(campaign_dir)
    subs.append(entry)
    write_json_atomic(
        slurm_dir(campaign_dir) / JOBS_FILE, {"campaign": campaign, "submissions": subs}
    )


def _write_text_atomic(path: Path, text: str, mode: int) -> None:
    write_text_atomic(path, text, mode=mode)


@contextlib.contextmanager
def _submit_lock(campaign_dir: Path) -> Iterator[None]:
    with (slurm_dir(campaign_dir) / LOCK_FILE).open("a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _next_number(campaign_dir: Path) -> int:
    root = slurm_dir(campaign_dir)
    numbers = [0]
    if root.is_dir():
        numbers += [int(m.group(1)) for p in root.iterdir() if (m := _ARRAY_NAME.match(p.name))]
    for sub in read_jobs(campaign_dir):
        m = _ARRAY_NAME.match(Path(str(sub.get("script", ""))).name)
        if m:
            numbers.append(int(m.group(1)))
    return max(numbers) + 1


# ------------------------------------------------------------------ submitting


def campaign_name(campaign_dir: Path) -> str:
    """The campaign's name from ``campaign.json``, else the directory's name (the layout's)."""
    try:
        data = json.loads((Path(campaign_dir) / "campaign.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return Path(campaign_dir).absolute().name
    name = data.get("campaign") if isinstance(data, dict) else None
    return name if isinstance(name, str) and name else Path(campaign_dir).absolute().name


def campaign_execution(campaign_dir: Path, run_ids: Iterable[str]) -> Execution:
    """The largest ``mpi_ranks`` and ``timeout_s`` in the runs' ``statepoint.json``."""
    ranks, timeout = 1, None
    for run_id in run_ids:
        path = Path(campaign_dir) / "runs" / run_id / STATEPOINT
        try:
            settings = json.loads(path.read_text(encoding="utf-8")).get("execution") or {}
        except FileNotFoundError:
            continue
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError) as exc:
            raise DispatchError(f"{path}: unreadable ({exc}); render the campaign again") from None
        ranks = max(ranks, int(settings.get("mpi_ranks") or 1))
        if settings.get("timeout_s") is not None:
            timeout = max(timeout or 0.0, float(settings["timeout_s"]))
    return Execution(mpi_ranks=ranks, timeout_s=timeout)


def submit(
    campaign_dir: str | Path,
    run_ids: Sequence[str],
    options: SlurmOptions,
    dry_run: bool = False,
    *,
    execution: Execution | None = None,
    python: str | None = None,
) -> SubmitResult:
    """Write one script and list file per array, ``sbatch --parsable`` each, record it.

    ``execution`` defaults to the runs' statepoints (:func:`campaign_execution`). With
    ``dry_run`` nothing is written and nothing submitted: the result holds the scripts and the
    exact commands, with the paths they would have. A submission is appended to
    ``slurm/jobs.json`` as soon as sbatch accepted it, so an error in a later array leaves the
    earlier ones recorded.
    """
    campaign_dir = Path(campaign_dir).absolute()
    if len(set(run_ids)) != len(run_ids):
        raise DispatchError("the same run id is listed twice; submit each run once")
    if not campaign_dir.is_dir() and not dry_run:
        raise DispatchError(f"{campaign_dir}: no such campaign directory; render it first")
    _check_path(campaign_dir)
    campaign = campaign_name(campaign_dir)
    execution = execution or campaign_execution(campaign_dir, run_ids)
    limit = options.array_limit or default_array_limit()
    if not run_ids:
        return SubmitResult(campaign_dir, (), dry_run, execution)
    root = slurm_dir(campaign_dir)

    def job(plan: ArrayPlan) -> ArrayJob:
        text = sbatch_script(
            plan,
            campaign=campaign,
            campaign_dir=campaign_dir,
            options=options,
            execution=execution,
            python=python,
        )
        return ArrayJob(plan, text, ("sbatch", "--parsable", str(plan.script)))

    if dry_run:
        plans = plan_arrays(
            campaign_dir, run_ids, limit, _next_number(campaign_dir), options.runs_per_task
        )
        return SubmitResult(campaign_dir, tuple(job(p) for p in plans), True, execution)

    (root / LOGS_DIR).mkdir(parents=True, exist_ok=True)
    done: list[ArrayJob] = []
    with _submit_lock(campaign_dir):
        plans = plan_arrays(
            campaign_dir, run_ids, limit, _next_number(campaign_dir), options.runs_per_task
        )
        for plan in plans:
            array = job(plan)
            _write_text_atomic(plan.list_file, "".join(f"{r}\n" for r in plan.run_ids), 0o644)
            _write_text_atomic(plan.script, array.script_text, 0o755)
            proc = _run(array.command, "check that slurmctld answers (sinfo)")
            if proc.returncode != 0:
                earlier = ""
                if done:
                    ids = ", ".join(a.job_id or "?" for a in done)
                    earlier = (
                        f"; the earlier job(s) {ids} were submitted and are in {root / JOBS_FILE}"
                    )
                raise SlurmError(
                    array.command_line,
                    _tail(proc.stderr or proc.stdout),
                    f"check the partition and time limit against `sinfo`, fix the cause and run "
                    f"`cgscale submit` again (the script is kept at {plan.script}){earlier}",
                )
            job_id, cluster = parse_job_id(proc.stdout)
            entry = {
                "job_id": job_id,
                "cluster": cluster,
                "array": plan.array_spec(options.throttle),
                "script": str(plan.script.relative_to(campaign_dir)),
                "list": str(plan.list_file.relative_to(campaign_dir)),
                "run_ids": list(plan.run_ids),
                "submitted": datetime.now(UTC).isoformat(timespec="seconds"),
                "command": list(array.command),
                "partition": options.partition,
                "time": options.time,
                "throttle": options.throttle,
                "mpi_ranks": execution.mpi_ranks,
                "runs_per_task": plan.runs_per_task,
            }
            _append_job(campaign_dir, campaign, entry)
            done.append(ArrayJob(plan, array.script_text, array.command, job_id, cluster))
    return SubmitResult(campaign_dir, tuple(done), False, execution)


# ------------------------------------------------------------------ asking Slurm


def _expand_task_ids(field_text: str) -> list[tuple[str, int | None]]:
    """``"12_3"`` -> [("12", 3)]; ``"12_[4-6,9%2]"`` -> 4, 5, 6, 9; ``"12"`` -> [("12", None)]."""
    job, sep, rest = field_text.partition("_")
    if not job.isdigit():
        return []
    if not sep:
        return [(job, None)]
    if rest.isdigit():
        return [(job, int(rest))]
    if not (rest.startswith("[") and rest.endswith("]")):
        return []
    out: list[tuple[str, int | None]] = []
    for part in rest[1:-1].split("%")[0].split(","):
        lo, dash, hi = part.partition("-")
        if lo.isdigit() and (not dash or hi.isdigit()):
            out += [(job, i) for i in range(int(lo), int(hi if dash else lo) + 1)]
    return out


def parse_state_lines(
    text: str, separator: str | None = None
) -> dict[tuple[str, int | None], JobState]:
    """``JOBID STATE`` lines (squeue ``%i %T``, or sacct ``-P`` with ``separator="|"``)."""
    states: dict[tuple[str, int | None], JobState] = {}
    for line in text.splitlines():
        parts = line.strip().split(separator, 1) if separator else line.split(None, 1)
        if len(parts) != 2:
            continue
        state = job_state(parts[1])
        for key in _expand_task_ids(parts[0].strip()):
            states[key] = state
    return states


def _chunks(items: list[str], size: int = 200) -> Iterator[list[str]]:
    for start in range(0, len(items), size):
        yield items[start : start + size]


def squeue_states(job_ids: Sequence[str]) -> dict[tuple[str, int | None], JobState]:
    """Live states from ``squeue -h -r -t all -o "%i %T" -j IDS`` (``-t all``: finished tasks
    too, while slurmctld still keeps them, MinJobAge)."""
    states: dict[tuple[str, int | None], JobState] = {}
    for chunk in _chunks(sorted(set(job_ids))):
        argv = ["squeue", "-h", "-r", "-t", "all", "-o", "%i %T", "-j", ",".join(chunk)]
        proc = _run(argv, "check that slurmctld answers (sinfo), or start it")
        if proc.returncode != 0:
            if "Invalid job id" in proc.stderr:  # none of these jobs is known any more
                continue
            raise SlurmError(
                shlex.join(argv),
                _tail(proc.stderr),
                "check that slurmctld answers (sinfo); cgscale needs it to know what is queued",
            )
        states.update(parse_state_lines(proc.stdout))
    return states


def sacct_states(job_ids: Sequence[str]) -> dict[tuple[str, int | None], JobState] | None:
    """States from ``sacct -n -X -P -o JobID,State -j IDS``; ``None`` without accounting."""
    states: dict[tuple[str, int | None], JobState] = {}
    for chunk in _chunks(sorted(set(job_ids))):
        argv = ["sacct", "-n", "-X", "-P", "-o", "JobID,State", "-j", ",".join(chunk)]
        try:
            proc = subprocess.run(
                argv,
                capture_output=True,
                text=True,
                stdin=subprocess.DEVNULL,
                timeout=COMMAND_TIMEOUT_S,
                check=False,
            )
        except (FileNotFoundError, subprocess.TimeoutExpired):
            return None  # accounting is optional: squeue and the records still decide
        if proc.returncode != 0:
            return None  # "Slurm accounting storage is disabled", or no slurmdbd
        states.update(parse_state_lines(proc.stdout, separator="|"))
    return states


def slurm_states(campaign_dir: str | Path) -> dict[str, JobState]:
    """run id -> state of its latest submission, for every run in ``slurm/jobs.json``.

    squeue is asked first (live), sacct fills in what squeue no longer knows when accounting
    is on; a task neither knows is UNKNOWN. A run's record (DONE.json / FAILED.json) decides
    whether it succeeded, never this state alone.
    """
    subs = read_jobs(Path(campaign_dir))
    if not subs:
        return {}
    ids = [str(s["job_id"]) for s in subs]
    live = squeue_states(ids)
    missing = [
        str(s["job_id"])
        for s in subs
        if any((str(s["job_id"]), i // _per_task(s)) not in live for i in range(len(s["run_ids"])))
    ]
    accounted = (sacct_states(missing) or {}) if missing else {}
    result: dict[str, JobState] = {}
    for sub in subs:  # oldest first: a later submission of a run overrides an earlier one
        job = str(sub["job_id"])
        for index, run_id in enumerate(sub["run_ids"]):
            key = (job, index // _per_task(sub))
            result[str(run_id)] = live.get(key) or accounted.get(key) or JobState.UNKNOWN
    return result


def runs_to_submit(
    campaign_dir: str | Path, all_run_ids: Sequence[str], resubmit_failed: bool
) -> list[str]:
    """The runs to submit, in the given order. A run with a DONE.json is never submitted.

    Without ``resubmit_failed``: every run with no DONE.json. With it: runs whose record is a
    FAILED.json, or that have no record, and that are not PENDING, RUNNING or SUSPENDED in
    Slurm according to ``slurm/jobs.json`` and squeue.
    """
    campaign_dir = Path(campaign_dir)
    runs = campaign_dir / "runs"
    candidates = [r for r in all_run_ids if not (runs / r / DONE).exists()]
    if not resubmit_failed or not candidates:
        return candidates
    states = slurm_states(campaign_dir)
    # every candidate has a FAILED.json or no record at all: drop those Slurm may still run
    return [r for r in candidates if states.get(r, JobState.UNKNOWN) not in ACTIVE_STATES]


def active_runs(campaign_dir: str | Path, run_ids: Iterable[str]) -> dict[str, JobState]:
    """Those of ``run_ids`` that are queued or running in Slurm (empty without jobs.json)."""
    wanted = set(run_ids)
    if not read_jobs(Path(campaign_dir)):
        return {}
    return {
        r: s for r, s in slurm_states(campaign_dir).items() if r in wanted and s in ACTIVE_STATES
    }


# ------------------------------------------------------------------ the array task


def _per_task(submission: dict[str, Any]) -> int:
    k = submission.get("runs_per_task", 1)
    return k if isinstance(k, int) and k >= 1 else 1


def task_run_ids(list_file: str | Path, index: int, runs_per_task: int = 1) -> list[str]:
    """The run ids of array task ``index``: lines ``K index + 1 .. K index + K``."""
    path = Path(list_file)
    ids = _list_ids(path)
    first = index * runs_per_task
    if not 0 <= first < len(ids):
        raise TaskError(
            path,
            f"task {index} is out of range: the list holds {len(ids)} run ids, "
            f"{runs_per_task} per task",
        )
    return ids[first : first + runs_per_task]


def _list_ids(path: Path) -> list[str]:
    try:
        ids = [line.strip() for line in path.read_text(encoding="utf-8").splitlines()]
    except FileNotFoundError:
        raise TaskError(path, "no such run list; submit writes it under slurm/") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(path, f"unreadable run list ({exc})") from None
    return [i for i in ids if i]


def task_run_id(list_file: str | Path, index: int) -> str:
    """The run id on line ``index + 1`` of an array's list file."""
    path = Path(list_file)
    ids = _list_ids(path)
    if not 0 <= index < len(ids):
        raise TaskError(path, f"index {index} is out of range: the list holds {len(ids)} run ids")
    return ids[index]


def parse_time_limit(text: str) -> str:
    """A Slurm time as given (``90``, ``1:30:00``, ``1-00:00:00``), or a quantity with a unit
    (``"90 min"``, ``"1.5 h"``) turned into one."""
    from cgscale.errors import UnitError
    from cgscale.units import parse_quantity

    text = text.strip()
    if _SLURM_TIME.match(text):
        return text
    try:
        seconds = parse_quantity(text, "s")
    except UnitError:
        raise DispatchError(
            f"--time {text!r} is neither a Slurm time (minutes, HH:MM:SS, D-HH:MM:SS, "
            "UNLIMITED) nor a duration with a unit ('90 min')"
        ) from None
    if not seconds > 0:
        raise DispatchError(f"--time must be positive, got {text!r}")
    return slurm_time(seconds)
