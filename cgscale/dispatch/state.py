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
from cgscale.dispatch.records import DONE, LOCK, STATEPOINT
from cgscale.errors import PathProblem
from cgscale.fileio import read_json_object
from cgscale.layout import RunDir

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
    prepared: str | None = None
    """A finished run's prepared state: ``made`` (by this run) or ``reused``; None without."""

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
            "prepared": self.prepared,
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
    else:
        status, record = RunDir(run_dir).record(_json)
        state = RunState.PENDING if status is None else RunState(status)
    record = record or {}
    prepared = record.get("prepared") if isinstance(record.get("prepared"), dict) else None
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
        prepared=None if prepared is None else ("reused" if prepared.get("reused") else "made"),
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


@dataclass(frozen=True)
class PreparedSummary:
    """The prepared states of a campaign (:mod:`cgscale.dispatch.prepared`)."""

    cache: Path
    shared: bool
    """``execution.prepared_cache`` (or a cache directory that is a symbolic link): other
    campaigns may use its states."""
    needed: int
    """Keys the campaign's current rendered runs need."""
    made: int
    """Of those, stored (and whole, by size)."""
    broken: int
    """Of those, stored but failing their record (remade by the next run that needs them)."""
    runs_made: int
    runs_reused: int
    """Finished runs that made their state, and that reused one."""
    stale: tuple[Path, ...]
    """Stored states no current run needs (the campaign's own cache only)."""
    leftovers: tuple[Path, ...]
    """Staging directories of killed preparations."""

    def to_json(self) -> dict[str, Any]:
        return {
            "cache": str(self.cache),
            "shared": self.shared,
            "needed": self.needed,
            "made": self.made,
            "to_make": self.needed - self.made,
            "broken": self.broken,
            "runs_made": self.runs_made,
            "runs_reused": self.runs_reused,
            "stale": [str(p) for p in self.stale],
            "leftovers": [str(p) for p in self.leftovers],
        }

    def line(self) -> str:
        text = (
            f"prepared states ({self.cache}{', shared' if self.shared else ''}): "
            f"{self.needed} needed, {self.made} made, {self.needed - self.made} to make; "
            f"{self.runs_made} runs made theirs, {self.runs_reused} reused one"
        )
        extra = [
            f"{n} {what}"
            for n, what in (
                (self.broken, "broken (remade when needed)"),
                (len(self.stale), "stale"),
                (len(self.leftovers), "left by a killed preparation"),
            )
            if n
        ]
        return text + ("; " + ", ".join(extra) if extra else "")


def prepared_summary(
    campaign_dir: Path, statuses: list[RunStatus] | None = None
) -> PreparedSummary | None:
    """The campaign's prepared states; None if none of its runs has a preparation."""
    from cgscale.dispatch.prepared import (
        default_cache,
        key_state,
        needed_keys,
        staging_leftovers,
        stored_keys,
    )

    statuses = campaign_status(campaign_dir) if statuses is None else statuses
    current = [s.run_dir for s in statuses if s.state is not RunState.STALE]
    rendered = [d for d in current if (d / STATEPOINT).is_file()]
    keys = needed_keys(rendered)
    if not keys:
        return None
    first = _json(rendered[0] / STATEPOINT) or {}
    shared_path = (first.get("execution") or {}).get("prepared_cache")
    cache = Path(shared_path) if shared_path else default_cache(rendered[0])
    # a campaign's own cache linked to another's is shared as well: never clean it
    shared = bool(shared_path) or cache.is_symlink()
    states = {key: key_state(cache, key) for key in keys}
    stale: tuple[Path, ...] = ()
    if not shared:
        stale = tuple(cache / k for k in stored_keys(cache) if k not in keys)
    return PreparedSummary(
        cache=cache,
        shared=shared,
        needed=len(keys),
        made=sum(v == "made" for v in states.values()),
        broken=sum(v == "broken" for v in states.values()),
        runs_made=sum(s.prepared == "made" for s in statuses if s.state is RunState.DONE),
        runs_reused=sum(s.prepared == "reused" for s in statuses if s.state is RunState.DONE),
        stale=stale,
        leftovers=tuple(staging_leftovers(cache)),
    )


def clean_stale(campaign_dir: Path, confirm: Callable[[list[Path]], bool]) -> list[Path] | None:
    """Remove the directories of the campaign's stale runs, its stale prepared states (those
    no current run needs; never in a shared ``execution.prepared_cache``) and the staging
    directories of killed preparations, once ``confirm(paths)`` agrees.

    The campaign lock is held throughout, so no ``cgscale run`` starts or runs meanwhile.
    Returns the removed directories (``[]``: nothing stale), or None when refused.
    """
    from cgscale.dispatch.lock import acquire

    with acquire(campaign_dir):
        statuses = campaign_status(campaign_dir)
        stale = [s.run_dir for s in statuses if s.state is RunState.STALE]
        prepared = prepared_summary(campaign_dir, statuses)
        if prepared is not None:
            stale += [*prepared.stale, *prepared.leftovers]
        if not stale:
            return []
        if not confirm(stale):
            return None
        for path in stale:
            shutil.rmtree(path)
        for path in prepared.stale if prepared is not None else ():
            (path.parent / f"{path.name}.lock").unlink(missing_ok=True)
    return stale
