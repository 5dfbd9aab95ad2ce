"""The state of every run of a campaign directory, from the files on disk alone."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import RecordError
from cgscale.dispatch.lock import is_locked
from cgscale.dispatch.run_one import DONE, FAILED, INTERRUPTED, LOCK, STATEPOINT
from cgscale.errors import PathProblem
from cgscale.fileio import read_json_object

CAMPAIGN_INDEX = "campaign.json"


class RunState(StrEnum):
    """What a run directory says about its run."""

    PENDING = "pending"
    """In the current expansion, not finished: never run, or killed without a record."""
    RUNNING = "running"
    """A cgscale process holds the run directory's lock right now."""
    DONE = "done"
    """A ``DONE.json``: finished and checked; never run again."""
    FAILED = "failed"
    """A ``FAILED.json`` with its reason; ``cgscale run --retries`` or a rerun tries again."""
    INTERRUPTED = "interrupted"
    """Stopped by SIGINT/SIGTERM of the campaign; the next ``cgscale run`` runs it again."""
    STALE = "stale"
    """A run directory the current campaign no longer has (the spec or template changed)."""


class CampaignDirError(PathProblem, ValueError):
    """Not a campaign directory, or one holding several campaigns."""

    exit_code = 2


@dataclass(frozen=True)
class RunStatus:
    run_id: str
    state: RunState
    factor: float | None
    seed: int | None
    rule: str | None
    wall_s: float | None
    attempt: int | None
    reason: str | None
    run_dir: Path

    def to_json(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "state": self.state.value,
            "rule": self.rule,
            "factor": self.factor,
            "seed": self.seed,
            "wall_s": self.wall_s,
            "attempt": self.attempt,
            "reason": self.reason,
        }


def find_campaign_dir(path: Path) -> Path:
    """``path`` itself if it holds campaign.json, else its single campaign subdirectory."""
    if (path / CAMPAIGN_INDEX).is_file():
        return path
    if not path.is_dir():
        raise CampaignDirError(path, "no such directory")
    found = sorted(p.parent for p in path.glob(f"*/{CAMPAIGN_INDEX}"))
    if len(found) == 1:
        return found[0]
    if not found:
        raise CampaignDirError(path, f"not a campaign directory (no {CAMPAIGN_INDEX} in it)")
    names = ", ".join(p.name for p in found)
    raise CampaignDirError(path, f"holds several campaigns ({names}); name one of them")


def _json(path: Path) -> dict[str, Any] | None:
    return read_json_object(path, RecordError)


def run_status(run_dir: Path, current: bool, plan: dict[str, Any] | None = None) -> RunStatus:
    """The state of one run directory (``current``: in the campaign's present expansion)."""
    info = plan or _json(run_dir / STATEPOINT) or {}
    record = None
    if not current:
        state = RunState.STALE
        record = _json(run_dir / DONE)
    elif is_locked(run_dir / LOCK):
        state = RunState.RUNNING
    elif (record := _json(run_dir / DONE)) is not None:
        state = RunState.DONE
    elif (record := _json(run_dir / FAILED)) is not None:
        state = RunState.FAILED
    elif (record := _json(run_dir / INTERRUPTED)) is not None:
        state = RunState.INTERRUPTED
    else:
        state = RunState.PENDING
    record = record or {}
    return RunStatus(
        run_id=run_dir.name,
        state=state,
        factor=info.get("factor"),
        seed=info.get("seed"),
        rule=info.get("rule"),
        wall_s=record.get("wall_s"),
        attempt=record.get("attempt"),
        reason=record.get("reason"),
        run_dir=run_dir,
    )


def campaign_status(campaign_dir: Path) -> list[RunStatus]:
    """Every run of the campaign (in expansion order), then the stale run directories."""
    index = _json(campaign_dir / CAMPAIGN_INDEX)
    if index is None:
        raise CampaignDirError(campaign_dir, f"no {CAMPAIGN_INDEX}; render or run the campaign")
    plans = {str(r["run_id"]): r for r in index.get("runs", [])}
    runs_root = campaign_dir / "runs"
    statuses = [run_status(runs_root / rid, True, plan) for rid, plan in plans.items()]
    if runs_root.is_dir():
        for run_dir in sorted(p for p in runs_root.iterdir() if p.is_dir()):
            if run_dir.name not in plans:
                statuses.append(run_status(run_dir, False))
    return statuses


def counts(statuses: list[RunStatus]) -> dict[str, int]:
    return {state.value: sum(s.state is state for s in statuses) for state in RunState}


def clean_stale(campaign_dir: Path, confirm: Callable[[list[Path]], bool]) -> list[Path] | None:
    """Remove the directories of the campaign's stale runs once ``confirm(paths)`` agrees.

    The campaign lock is held throughout, so no ``cgscale run`` starts or runs meanwhile.
    Returns the removed directories (``[]``: nothing stale), or None when refused.
    """
    from cgscale.dispatch.lock import acquire

    with acquire(campaign_dir):
        stale = [s.run_dir for s in campaign_status(campaign_dir) if s.state is RunState.STALE]
        if not stale:
            return []
        if not confirm(stale):
            return None
        for path in stale:
            shutil.rmtree(path)
    return stale
