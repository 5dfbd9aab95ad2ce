"""What Slurm says about the array tasks (squeue, sacct), reduced to what cgscale acts on."""

from __future__ import annotations

import shlex
import subprocess
from collections.abc import Iterator, Sequence
from enum import Enum
from pathlib import Path

from cgscale.dispatch.errors import ExecutableError, SlurmError
from cgscale.dispatch.slurm.ledger import per_task, read_jobs

COMMAND_TIMEOUT_S = 60.0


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


def tail(text: str, lines: int = 3) -> str:
    kept = [line.strip() for line in text.splitlines() if line.strip()]
    return " | ".join(kept[-lines:])


def _call(argv: Sequence[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        list(argv),
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=COMMAND_TIMEOUT_S,
        check=False,
    )


def ask_command(argv: Sequence[str]) -> subprocess.CompletedProcess[str] | None:
    """An optional question to Slurm: ``None`` if the command is missing or does not answer."""
    try:
        return _call(argv)
    except (FileNotFoundError, subprocess.TimeoutExpired):
        return None


def run_command(argv: Sequence[str], hint: str) -> subprocess.CompletedProcess[str]:
    try:
        return _call(argv)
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
        proc = run_command(argv, "check that slurmctld answers (sinfo), or start it")
        if proc.returncode != 0:
            if "Invalid job id" in proc.stderr:  # none of these jobs is known any more
                continue
            raise SlurmError(
                shlex.join(argv),
                tail(proc.stderr),
                "check that slurmctld answers (sinfo); cgscale needs it to know what is queued",
            )
        states.update(parse_state_lines(proc.stdout))
    return states


def sacct_states(job_ids: Sequence[str]) -> dict[tuple[str, int | None], JobState] | None:
    """States from ``sacct -n -X -P -o JobID,State -j IDS``; ``None`` without accounting."""
    states: dict[tuple[str, int | None], JobState] = {}
    for chunk in _chunks(sorted(set(job_ids))):
        argv = ["sacct", "-n", "-X", "-P", "-o", "JobID,State", "-j", ",".join(chunk)]
        proc = ask_command(argv)
        if proc is None:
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
        if any((str(s["job_id"]), i // per_task(s)) not in live for i in range(len(s["run_ids"])))
    ]
    accounted = (sacct_states(missing) or {}) if missing else {}
    result: dict[str, JobState] = {}
    for sub in subs:  # oldest first: a later submission of a run overrides an earlier one
        job = str(sub["job_id"])
        for index, run_id in enumerate(sub["run_ids"]):
            key = (job, index // per_task(sub))
            result[str(run_id)] = live.get(key) or accounted.get(key) or JobState.UNKNOWN
    return result
