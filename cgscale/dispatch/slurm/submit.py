"""Submitting: render nothing, write each array's script and list, sbatch it, record it."""

from __future__ import annotations

import json
import re
import shlex
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from cgscale.dispatch.errors import DispatchError, SlurmError
from cgscale.dispatch.run_one import DONE
from cgscale.dispatch.slurm.ledger import (
    JOBS_FILE,
    append_job,
    next_number,
    read_jobs,
    submit_lock,
)
from cgscale.dispatch.slurm.script import (
    LOGS_DIR,
    ArrayPlan,
    Execution,
    SlurmOptions,
    check_path,
    plan_arrays,
    sbatch_script,
    slurm_dir,
)
from cgscale.dispatch.slurm.states import (
    ACTIVE_STATES,
    JobState,
    ask_command,
    run_command,
    slurm_states,
    tail,
)
from cgscale.fileio import write_text_atomic
from cgscale.layout import RunDir

DEFAULT_ARRAY_LIMIT = 1000
_JOB_ID = re.compile(r"^(\d+)(?:;(\S+))?$")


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


def max_array_size() -> int | None:
    """``MaxArraySize`` from ``scontrol show config``, or ``None`` if it cannot be asked."""
    proc = ask_command(["scontrol", "show", "config"])
    if proc is None:
        return None
    match = re.search(r"^MaxArraySize\s*=\s*(\d+)", proc.stdout, re.MULTILINE)
    return int(match.group(1)) if proc.returncode == 0 and match else None


def default_array_limit() -> int:
    size = max_array_size()
    return max(1, size - 1) if size is not None else DEFAULT_ARRAY_LIMIT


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
        path = RunDir.of(campaign_dir, run_id).statepoint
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
    check_path(campaign_dir)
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
            campaign_dir, run_ids, limit, next_number(campaign_dir), options.runs_per_task
        )
        return SubmitResult(campaign_dir, tuple(job(p) for p in plans), True, execution)

    (root / LOGS_DIR).mkdir(parents=True, exist_ok=True)
    done: list[ArrayJob] = []
    with submit_lock(campaign_dir):
        plans = plan_arrays(
            campaign_dir, run_ids, limit, next_number(campaign_dir), options.runs_per_task
        )
        for plan in plans:
            array = job(plan)
            write_text_atomic(plan.list_file, "".join(f"{r}\n" for r in plan.run_ids), mode=0o644)
            write_text_atomic(plan.script, array.script_text, mode=0o755)
            proc = run_command(array.command, "check that slurmctld answers (sinfo)")
            if proc.returncode != 0:
                earlier = ""
                if done:
                    ids = ", ".join(a.job_id or "?" for a in done)
                    earlier = (
                        f"; the earlier job(s) {ids} were submitted and are in {root / JOBS_FILE}"
                    )
                raise SlurmError(
                    array.command_line,
                    tail(proc.stderr or proc.stdout),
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
            append_job(campaign_dir, campaign, entry)
            done.append(ArrayJob(plan, array.script_text, array.command, job_id, cluster))
    return SubmitResult(campaign_dir, tuple(done), False, execution)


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
