"""The sbatch script of a job array, its options, and how runs are split into arrays."""

from __future__ import annotations

import os
import re
import shlex
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cgscale.dispatch.errors import DispatchError

SLURM_DIR = "slurm"
LOGS_DIR = "logs"
SCRIPT_SUFFIX = ".sh"
LIST_SUFFIX = ".runs"
"""Tasks per array when ``scontrol show config`` cannot be asked (Slurm's MaxArraySize 1001)."""
TIME_MARGIN_S = 300.0
"""Added to a run's own timeout for the default job time limit, so that ``run_one`` times the
run out and writes ``FAILED.json`` before Slurm kills the task."""
ENTRY_MODULE = "cgscale"
"""The module the array task runs with ``python -m``."""

_SLURM_TIME = re.compile(
    r"^(?:\d+|\d+:\d{1,2}|\d+:\d{1,2}:\d{1,2}|\d+-\d+|\d+-\d+:\d{1,2}|\d+-\d+:\d{1,2}:\d{1,2}"
    r"|UNLIMITED|INFINITE)$",
    re.IGNORECASE,
)
_UNSAFE_PATH = re.compile(r"[\s\"'\\`$]")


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
            check_path(Path(self.liggghts))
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


def slurm_dir(campaign_dir: Path) -> Path:
    return Path(campaign_dir) / SLURM_DIR


def check_path(path: Path) -> None:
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
    check_path(campaign_dir)
    check_path(Path(python))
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
            f"time limit {text!r} is neither a Slurm time (minutes, HH:MM:SS, D-HH:MM:SS, "
            "UNLIMITED) nor a duration with a unit ('90 min')"
        ) from None
    if not seconds > 0:
        raise DispatchError(f"a time limit must be positive, got {text!r}")
    return slurm_time(seconds)
