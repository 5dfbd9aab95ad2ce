"""What a ``cgscale run`` would do, decided from the spec and the files alone; nothing runs.

Every run of the current expansion is ``done`` (a valid ``DONE.json``: the same check as
a real run makes), ``run`` (never rendered, pending, failed or interrupted: it would run),
``running`` (another process holds its lock) or ``error`` (a ``DONE.json`` that no longer
matches its directory: the real run would refuse it); every other run directory is
``stale`` (the spec or the template changed since it was rendered).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from cgscale.dispatch.errors import RecordError, RunDirError
from cgscale.dispatch.prepared import PREPARED_DIR, key_state, preparation_key
from cgscale.dispatch.records import STATEPOINT, read_record
from cgscale.dispatch.run_one import check_done
from cgscale.dispatch.state import RunState, run_status
from cgscale.expand import RunPlan, expand, unique_runs
from cgscale.spec.models import CampaignSpec

ACTIONS = ("run", "done", "running", "error", "stale")


@dataclass(frozen=True)
class PlannedRun:
    run_id: str
    action: str
    """One of :data:`ACTIONS`."""
    state: str
    """What its directory says: new (not rendered), pending, failed, interrupted, done ..."""
    rule: str | None
    factor: float | None
    seed: int | None
    reason: str | None = None
    prepared: str | None = None
    """Its prepared state: ``make`` (the first run of the plan that needs it, not stored),
    ``reuse`` (stored, or made by an earlier run of the plan), ``made``/``reused`` (a finished
    run's record); None for a template without a preparation."""

    def to_json(self) -> dict[str, Any]:
        return {
            "prepared": self.prepared,
            "run_id": self.run_id,
            "action": self.action,
            "state": self.state,
            "rule": self.rule,
            "factor": self.factor,
            "seed": self.seed,
            "reason": self.reason,
        }


def _planned(plan: RunPlan, run_dir: Path) -> PlannedRun:
    base = {"run_id": plan.run_id, "rule": plan.rule, "factor": plan.factor, "seed": plan.seed}
    if not run_dir.is_dir():
        return PlannedRun(**base, action="run", state="new")
    try:
        status = run_status(run_dir, True)
    except RecordError as exc:
        return PlannedRun(**base, action="error", state="unreadable", reason=str(exc))
    if status.state is RunState.RUNNING:
        return PlannedRun(**base, action="running", state="running")
    if status.state is RunState.DONE:
        try:
            check_done(run_dir)
        except (RecordError, RunDirError) as exc:
            return PlannedRun(**base, action="error", state="done", reason=str(exc))
        return PlannedRun(**base, action="done", state="done")
    return PlannedRun(**base, action="run", state=status.state.value, reason=status.reason)


def _key(spec: CampaignSpec, plan: RunPlan, run_dir: Path) -> str | None:
    from cgscale.deck.render import preparation_key_of_plan
    from cgscale.dispatch.records import load_spec

    if (run_dir / STATEPOINT).is_file():
        rendered = load_spec(run_dir)
        if rendered.prepare is None:
            return None
        return preparation_key(run_dir, rendered.prepare)
    return preparation_key_of_plan(spec, plan)


def _with_prepared(
    spec: CampaignSpec, plans: list[RunPlan], planned: list[PlannedRun], runs_root: Path
) -> list[PlannedRun]:
    from cgscale.deck.render import prepared_cache_dir

    cache = prepared_cache_dir(spec) or runs_root.parent / PREPARED_DIR
    out, coming = [], set()
    for plan, p in zip(plans, planned, strict=True):
        if p.action == "done":
            record = (read_record(runs_root / p.run_id) or {}).get("prepared")
            label = (
                None
                if not isinstance(record, dict)
                else ("reused" if record.get("reused") else "made")
            )
            out.append(replace(p, prepared=label))
            continue
        if p.action != "run":
            out.append(p)
            continue
        try:
            key = _key(spec, plan, runs_root / p.run_id)
        except (RunDirError, OSError):
            key = None
        if key is None:
            out.append(p)
            continue
        stored = key_state(cache, key) == "made" or key in coming
        coming.add(key)
        out.append(replace(p, prepared="reuse" if stored else "make"))
    return out


def plan_campaign(spec: CampaignSpec, out: Path) -> list[PlannedRun]:
    """The campaign's runs in expansion order (once per run id: rules that give a run the
    same parameters share it), then the stale run directories."""
    runs_root = Path(out) / spec.campaign / "runs"
    plans = unique_runs(expand(spec))
    current = {p.run_id for p in plans}
    planned = _with_prepared(
        spec, plans, [_planned(p, runs_root / p.run_id) for p in plans], runs_root
    )
    if runs_root.is_dir():
        for run_dir in sorted(p for p in runs_root.iterdir() if p.is_dir()):
            if run_dir.name not in current:
                s = run_status(run_dir, False)
                planned.append(PlannedRun(run_dir.name, "stale", "stale", s.rule, s.factor, s.seed))
    return planned


def plan_counts(planned: list[PlannedRun]) -> dict[str, int]:
    return {action: sum(p.action == action for p in planned) for action in ACTIONS}
