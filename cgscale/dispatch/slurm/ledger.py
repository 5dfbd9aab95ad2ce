"""``slurm/jobs.json``: every submission of a campaign, and the run lists of the arrays."""

from __future__ import annotations

import contextlib
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import DispatchError, TaskError
from cgscale.dispatch.run_one import write_json_atomic
from cgscale.dispatch.slurm.script import slurm_dir
from cgscale.layout import locked

JOBS_FILE = "jobs.json"
LOCK_FILE = ".submit.lock"
_ARRAY_NAME = re.compile(r"^array-(\d+)\.sh$")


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


def append_job(campaign_dir: Path, campaign: str, entry: dict[str, Any]) -> None:
    subs = read_jobs(campaign_dir)
    subs.append(entry)
    write_json_atomic(
        slurm_dir(campaign_dir) / JOBS_FILE, {"campaign": campaign, "submissions": subs}
    )


@contextlib.contextmanager
def submit_lock(campaign_dir: Path) -> Iterator[None]:
    with locked(slurm_dir(campaign_dir) / LOCK_FILE, blocking=True):
        yield


def next_number(campaign_dir: Path) -> int:
    root = slurm_dir(campaign_dir)
    numbers = [0]
    if root.is_dir():
        numbers += [int(m.group(1)) for p in root.iterdir() if (m := _ARRAY_NAME.match(p.name))]
    for sub in read_jobs(campaign_dir):
        m = _ARRAY_NAME.match(Path(str(sub.get("script", ""))).name)
        if m:
            numbers.append(int(m.group(1)))
    return max(numbers) + 1


def per_task(submission: dict[str, Any]) -> int:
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
