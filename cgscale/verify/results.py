"""What a verification found: per seed, per (rule, h), and the whole verdict."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cgscale.scaling.engine import Mode
from cgscale.verify.errors import GROWTH_PHASE, HORIZON_STEPS, RELATIVE_FLOOR


@dataclass(frozen=True)
class PairResult:
    """One seed at one h != 1 against the same seed at h = 1."""

    rule: str
    h: float
    seed: int
    run_id: str | None
    reference_run_id: str | None
    ok: bool
    reason: str = ""
    thermo_max: float = math.nan
    thermo_column: str | None = None
    thermo_rows: int = 0
    match: str = ""
    deviations: dict[str, float] = field(default_factory=dict)
    lambda_f: float = math.nan
    gradient: float = math.nan
    gradient_reference: float = math.nan
    ratio: float = math.nan

    def to_json(self) -> dict[str, Any]:
        return {
            "rule": self.rule,
            "h": self.h,
            "seed": self.seed,
            "run_id": self.run_id,
            "reference_run_id": self.reference_run_id,
            "ok": self.ok,
            "reason": self.reason,
            "thermo_max_deviation": _num(self.thermo_max),
            "thermo_column": self.thermo_column,
            "thermo_rows": self.thermo_rows,
            "thermo_match": self.match,
            "thermo_deviations": {k: _num(v) for k, v in self.deviations.items()},
            "lambda_F": _num(self.lambda_f),
            "gradient": _num(self.gradient),
            "gradient_reference": _num(self.gradient_reference),
            "ratio": _num(self.ratio),
        }


@dataclass(frozen=True)
class FactorSummary:
    """Verdict for one rule at one h over its seeds."""

    rule: str
    h: float
    n_seeds: int
    n_ok: int
    thermo_max: float
    thermo_column: str | None
    mean_ratio: float
    se_ratio: float
    bound: float
    """T + 2 SE: the allowed |mean r - 1|."""
    thermo_pass: bool
    gradient_pass: bool
    reason: str = ""

    @property
    def passed(self) -> bool:
        return self.thermo_pass and self.gradient_pass and not self.reason

    def to_json(self) -> dict[str, Any]:
        return {
            "rule": self.rule,
            "h": self.h,
            "n_seeds": self.n_seeds,
            "n_ok": self.n_ok,
            "thermo_max_deviation": _num(self.thermo_max),
            "thermo_column": self.thermo_column,
            "thermo_pass": self.thermo_pass,
            "mean_ratio": _num(self.mean_ratio),
            "se_ratio": _num(self.se_ratio),
            "ratio_bound": _num(self.bound),
            "gradient_pass": self.gradient_pass,
            "passed": self.passed,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class VerifyResult:
    campaign: str
    campaign_dir: Path
    rules: tuple[str, ...]
    factors: tuple[float, ...]
    tolerance: float
    thermo_tolerance: float
    measure: str
    window: tuple[float, float]
    notes: tuple[str, ...]
    pairs: tuple[PairResult, ...]
    summaries: tuple[FactorSummary, ...]
    horizon_steps: int = HORIZON_STEPS
    interrupted: bool = False
    wall_s: float = 0.0

    @property
    def passed(self) -> bool:
        return (
            bool(self.summaries) and not self.interrupted and all(s.passed for s in self.summaries)
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "campaign": self.campaign,
            "campaign_dir": str(self.campaign_dir),
            "mode": Mode.EXACT.value,
            "rules": list(self.rules),
            "factors": list(self.factors),
            "tolerance": self.tolerance,
            "thermo_tolerance": self.thermo_tolerance,
            "relative_floor": RELATIVE_FLOOR,
            "horizon": f"phase {GROWTH_PHASE} (growth) thermo rows up to step "
            f"{self.horizon_steps} of the h = 1 run",
            "horizon_steps": self.horizon_steps,
            "measure": self.measure,
            "strain_window": list(self.window),
            "criteria": {
                "thermo": "max relative deviation <= thermo_tolerance",
                "gradient": "|mean r - 1| <= tolerance + 2 SE, r = G_h / (lambda_F(h) G_1)",
            },
            "notes": list(self.notes),
            "passed": self.passed,
            "interrupted": self.interrupted,
            "wall_s": round(self.wall_s, 3),
            "summaries": [s.to_json() for s in self.summaries],
            "pairs": [p.to_json() for p in self.pairs],
        }


def _num(value: float) -> float | None:
    """JSON has no NaN: None for a number that does not exist."""
    return None if value is None or not math.isfinite(value) else float(value)
