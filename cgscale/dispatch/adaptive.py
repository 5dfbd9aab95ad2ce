"""Seeds where they are needed: ``analysis.target_halfwidth`` and ``analysis.max_seeds``.

After the planned runs, the 95 % half-width of the primary measure's mean signed error
(``bias.csv``: ``bias_hi - bias``, a t-interval over the samples) is read for every rule,
sweep point and h. Where it is above the target and the h has fewer than ``max_seeds``
samples, the h gets more seeds: as many as the half-width's 1/sqrt(n) law asks for
(n x (half-width / target)^2, at least one more), capped at ``max_seeds``. The new runs are
ordinary runs (rendered, run, resumable); then the report is rebuilt and the plan
re-examined, until every h has met the target or reached the maximum. Every h takes a prefix
of one seed sequence (:func:`cgscale.expand.seeds_of`), so seeds stay shared across h. The
plan is kept in ``DIR/<campaign>/seeds.json``, so a rerun of the same command resumes it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cgscale.fileio import read_json_object, write_text_atomic
from cgscale.stats.errors import StatsError

if TYPE_CHECKING:
    from cgscale.spec.models import CampaignSpec

SEEDS_FILE = "seeds.json"
#: Rounds of adding seeds at the most (each round at least one more seed per open h).
MAX_ROUNDS = 20


@dataclass(frozen=True)
class Decision:
    """Where adaptive seeding stands for one rule, sweep point and h."""

    rule: str
    point: dict[str, Any]
    h: float
    n: int
    halfwidth: float
    status: str
    """``target met``, ``max seeds``, ``more seeds`` (next: ``planned``) or ``no estimate``."""
    planned: int

    def to_json(self) -> dict[str, Any]:
        hw = self.halfwidth
        return {
            "rule": self.rule,
            "point": self.point,
            "h": self.h,
            "n": self.n,
            "halfwidth": hw if math.isfinite(hw) else None,
            "status": self.status,
            "planned": self.planned,
        }


def max_seeds_of(spec: CampaignSpec) -> int:
    return spec.analysis.max_seeds or 4 * len(spec.seeds)


def next_counts(
    rows: Iterable[tuple[str, dict[str, Any], float, int, float]],
    counts: dict[str, int],
    target: float,
    max_seeds: int,
) -> tuple[dict[str, int], list[Decision]]:
    """The next plan from ``(rule, point, h, n samples, half-width)`` of every group."""
    from cgscale.expand import seed_key

    plan = dict(counts)
    decisions: list[Decision] = []
    for rule, point, h, n, hw in rows:
        key = seed_key(rule, point, h)
        if not math.isfinite(hw):
            status, planned = "no estimate", plan.get(key, n)
        elif hw <= target:
            status, planned = "target met", n
        elif n >= max_seeds:
            status, planned = "max seeds", n
        else:
            wanted = math.ceil(n * (hw / target) ** 2)
            planned = min(max_seeds, max(n + 1, wanted))
            status = "more seeds"
            plan[key] = planned
        decisions.append(Decision(rule, point, float(h), int(n), float(hw), status, planned))
    return plan, decisions


def load_plan(campaign_dir: Path) -> dict[str, int]:
    data = read_json_object(campaign_dir / SEEDS_FILE, StatsError) or {}
    return {str(k): int(v) for k, v in (data.get("counts") or {}).items()}


def save_plan(campaign_dir: Path, counts: dict[str, int], decisions: list[Decision]) -> None:
    data = {"counts": counts, "decisions": [d.to_json() for d in decisions]}
    campaign_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(campaign_dir / SEEDS_FILE, json.dumps(data, indent=2, sort_keys=True) + "\n")


def halfwidths(
    results: Path, keys: list[str]
) -> list[tuple[str, dict[str, Any], float, int, float]]:
    """``(rule, point, h, n, half-width)`` from a report's top-level ``bias.csv``."""
    path = results / "bias.csv"
    if not path.is_file():
        return []
    import pandas as pd

    frame = pd.read_csv(path)
    rows = []
    for r in frame.to_dict("records"):
        point = {k: r[k] for k in keys if k in r}
        hw = float(r["bias_hi"]) - float(r["bias"]) if pd.notna(r.get("bias_hi")) else math.nan
        rows.append((str(r["rule"]), point, float(r["h"]), int(r["n"]), hw))
    return rows


def run_adaptive(
    spec: CampaignSpec,
    campaign_dir: Path,
    run_round: Callable[[CampaignSpec], bool],
    measure_round: Callable[[], list[tuple[str, dict[str, Any], float, int, float]]],
    *,
    max_rounds: int = MAX_ROUNDS,
) -> list[Decision]:
    """Run, measure, add seeds where the half-width is above the target; repeat.

    ``run_round(spec)`` runs every run of ``spec`` (with its seed plan) and returns False to
    stop (interrupted); ``measure_round()`` rebuilds the report and gives the half-widths.
    """
    target = spec.analysis.target_halfwidth
    if target is None:
        raise ValueError("adaptive seeding needs analysis.target_halfwidth")
    limit = max_seeds_of(spec)
    counts = load_plan(campaign_dir)
    decisions: list[Decision] = []
    for _ in range(max_rounds):
        spec._seed_counts = counts
        if not run_round(spec):
            break
        counts_next, decisions = next_counts(measure_round(), counts, target, limit)
        save_plan(campaign_dir, counts_next, decisions)
        if counts_next == counts:
            break
        counts = counts_next
    spec._seed_counts = counts
    return decisions


def summary_lines(decisions: list[Decision], target: float) -> list[str]:
    """One line per group: where adaptive seeding stopped."""
    lines = []
    for d in decisions:
        where = ", ".join(f"{k} = {v}" for k, v in d.point.items())
        where = f" ({where})" if where else ""
        hw = "-" if not math.isfinite(d.halfwidth) else f"{d.halfwidth:.4f}"
        lines.append(
            f"{d.rule}{where} h = {d.h:g}: {d.n} seeds, half-width {hw} "
            f"(target {target:g}): {d.status}"
        )
    return lines


def adaptive_campaign(
    spec: CampaignSpec, out: Path, runner_for: Callable[[CampaignSpec], Any]
) -> tuple[Any, list[Decision]]:
    """Run a campaign with adaptive seeding on this machine: ``runner_for(spec)`` gives a
    runner (:class:`cgscale.dispatch.local.LocalCampaign`) whose ``run()`` runs what is not
    done; the report is rebuilt after each round. Returns the last round's result and where
    every group stopped."""
    from cgscale.stats.errors import NothingToReport
    from cgscale.stats.report import build_report

    campaign_dir = Path(out) / spec.campaign
    keys = list(dict.fromkeys(k for point, _ in spec.points() for k in point))
    last: dict[str, Any] = {}

    def run_round(current: CampaignSpec) -> bool:
        result = runner_for(current).run()
        last["result"] = result
        return not getattr(result, "interrupted", False) and not getattr(result, "stopped", None)

    def measure_round() -> list[tuple[str, dict[str, Any], float, int, float]]:
        try:
            build_report(campaign_dir)
        except NothingToReport:
            return []
        return halfwidths(campaign_dir / "results", keys)

    decisions = run_adaptive(spec, campaign_dir, run_round, measure_round)
    return last.get("result"), decisions
