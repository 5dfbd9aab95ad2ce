"""What the report needs before it computes anything: the campaign's index and its runs.

Light on purpose (no numpy, pandas or matplotlib): :func:`cgscale.stats.report.build_report`
decides from these alone whether ``results/`` is current, so that a rerun with nothing
changed imports nothing it does not use.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cgscale.layout import CAMPAIGN_INDEX, load_index_object
from cgscale.stats.errors import StatsError

CAMPAIGN_FILE = CAMPAIGN_INDEX


@dataclass(frozen=True)
class RunEntry:
    """One planned run and what its directory says about it."""

    run_id: str
    rule: str
    h: float
    seed: int
    status: str
    """``done``, ``failed``, ``interrupted``, ``pending`` (rendered, no record), ``missing``
    (no directory) or ``unusable`` (done, but its outputs cannot be analysed)."""
    reason: str = ""
    n_particles: int | None = None
    wall_s: float | None = None
    steps: int | None = None
    """Steps LIGGGHTS ran (``DONE.json``), for the cost table."""

    def to_json(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "rule": self.rule,
            "h": self.h,
            "seed": self.seed,
            "status": self.status,
            "reason": self.reason,
        }


def load_index(campaign_dir: Path) -> dict[str, Any]:
    """``campaign.json`` of a rendered campaign directory."""
    index = load_index_object(campaign_dir, StatsError)
    if index is None:
        raise StatsError(
            campaign_dir,
            f"no {CAMPAIGN_FILE}: not a campaign directory (`cgscale render` writes it)",
        )
    if not isinstance(index.get("spec"), dict) or not isinstance(index.get("runs"), list):
        raise StatsError(campaign_dir / CAMPAIGN_FILE, "needs 'spec' and 'runs'")
    return index
