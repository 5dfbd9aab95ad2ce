"""(b) and the verdict: each twin against its h = 1 run, summarised per rule and h."""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cgscale.errors import CgscaleError
from cgscale.expand import template_of
from cgscale.layout import RunDir
from cgscale.measure import Measure
from cgscale.parse import read_log
from cgscale.scaling.rules import get_rule
from cgscale.spec.models import CampaignSpec
from cgscale.stats import build_curve, fit_measure
from cgscale.verify.errors import (
    GROWTH_PHASE,
    HORIZON_STEPS,
    LOG_FILE,
    THERMO_TOLERANCE,
    VerifyError,
    is_reference,
)
from cgscale.verify.results import FactorSummary, PairResult, VerifyResult
from cgscale.verify.thermo import check_columns, column_factors, compare_thermo, growth_rows


@dataclass
class VerifyRun:
    """One run of a verification campaign: its id, status, reason and directory."""

    run_id: str
    status: str
    reason: str
    run_dir: Path


def _gradient(run: VerifyRun, window: tuple[float, float], measure: Measure) -> float:
    curve = build_curve(run.run_dir)
    return fit_measure(curve, measure, window, where=run.run_dir).value


def _compare_pair(
    spec: CampaignSpec,
    rule: str,
    h: float,
    seed: int,
    ref: VerifyRun | None,
    twin: VerifyRun | None,
    measure: Measure,
    horizon: int,
) -> PairResult:
    base = {
        "rule": rule,
        "h": h,
        "seed": seed,
        "run_id": twin.run_id if twin else None,
        "reference_run_id": ref.run_id if ref else None,
    }
    lambda_f = get_rule(rule).factor(measure.quantity, h, plane=measure.plane)
    if ref is None or twin is None or ref.status != "done" or twin.status != "done":
        for label, run in (("h = 1 run", ref), (f"h = {h:g} run", twin)):
            if run is None or run.status != "done":
                state = f"{run.status}: {run.reason}" if run else "missing: not run"
                return PairResult(**base, ok=False, reason=f"{label} {state}", lambda_f=lambda_f)
    try:
        log_1 = read_log(ref.run_dir / LOG_FILE)
        log_h = read_log(twin.run_dir / LOG_FILE)
        template = template_of(spec)
        reference = json.loads((ref.run_dir / RunDir.STATEPOINT).read_text(encoding="utf-8"))
        parameters = dict(reference["statepoint"]["parameters"])
        columns = check_columns(log_1, template, ref.run_dir / LOG_FILE, parameters)
        check_columns(log_h, template, twin.run_dir / LOG_FILE)
        phase = float(template.verify.get("phase", GROWTH_PHASE))
        phase_column = str(template.curve.get("phase_column", "phase"))
        comparison = compare_thermo(
            growth_rows(log_1, phase, phase_column),
            growth_rows(log_h, phase, phase_column),
            column_factors(rule, h, columns),
            columns,
            get_rule(rule).factor("time", h),
            horizon,
        )
        window = spec.analysis.strain_window
        g1 = _gradient(ref, window, measure)
        gh = _gradient(twin, window, measure)
    except VerifyError:
        raise
    except CgscaleError as exc:
        reason = " ".join(str(exc).split())
        return PairResult(**base, ok=False, reason=f"unusable output: {reason}", lambda_f=lambda_f)
    column, worst = comparison.worst
    ratio = gh / (lambda_f * g1) if g1 != 0 else math.nan
    reason = "" if comparison.rows else "no growth-phase thermo rows to compare"
    return PairResult(
        **base,
        ok=comparison.rows > 0,
        reason=reason,
        thermo_max=worst,
        thermo_column=column,
        thermo_rows=comparison.rows,
        match=comparison.match,
        deviations=comparison.deviations,
        lambda_f=lambda_f,
        gradient=gh,
        gradient_reference=g1,
        ratio=ratio,
    )


def summarise(
    rule: str, h: float, pairs: list[PairResult], tolerance: float, thermo_tolerance: float
) -> FactorSummary:
    ok = [p for p in pairs if p.ok]
    failed = [p for p in pairs if not p.ok]
    ratios = [p.ratio for p in ok if math.isfinite(p.ratio)]
    mean = statistics.fmean(ratios) if ratios else math.nan
    se = statistics.stdev(ratios) / math.sqrt(len(ratios)) if len(ratios) > 1 else math.nan
    bound = tolerance + (2.0 * se if math.isfinite(se) else 0.0)
    devs = [p.thermo_max for p in ok]
    worst = max(ok, key=lambda p: p.thermo_max) if ok else None
    thermo_max = max(devs) if devs else math.nan
    reason = "; ".join(f"seed {p.seed}: {p.reason}" for p in failed)
    return FactorSummary(
        rule=rule,
        h=h,
        n_seeds=len(pairs),
        n_ok=len(ok),
        thermo_max=thermo_max,
        thermo_column=worst.thermo_column if worst else None,
        mean_ratio=mean,
        se_ratio=se,
        bound=bound,
        thermo_pass=math.isfinite(thermo_max) and thermo_max <= thermo_tolerance,
        gradient_pass=math.isfinite(mean) and abs(mean - 1.0) <= bound,
        reason=reason,
    )


def analyse(
    spec: CampaignSpec,
    root: Path,
    runs: dict[tuple[str, float, int], VerifyRun],
    *,
    tolerance: float,
    thermo_tolerance: float = THERMO_TOLERANCE,
    horizon_steps: int = HORIZON_STEPS,
    skipped: dict[tuple[str, float], str] | None = None,
    notes: Sequence[str] = (),
    interrupted: bool = False,
    wall_s: float = 0.0,
) -> VerifyResult:
    """Compare every (rule, h != 1, seed) with its h = 1 run; ``spec`` is the verify spec."""
    skipped = skipped or {}
    template = template_of(spec)
    measure_name = str(template.verify.get("measure") or template.primary_measure)
    if measure_name not in template.measures:
        raise VerifyError(
            str(template.path / "template.yaml"), f"declares no measure {measure_name!r}"
        )
    measure = template.measures[measure_name]
    pairs: list[PairResult] = []
    summaries: list[FactorSummary] = []
    for rule in spec.rule:
        for h in spec.scale_factors:
            if is_reference(h):
                continue
            group: list[PairResult] = []
            for seed in spec.seeds:
                why = skipped.get((rule, h)) or skipped.get((rule, 1.0))
                if why is not None:
                    group.append(
                        PairResult(rule, h, seed, None, None, ok=False, reason=f"not run: {why}")
                    )
                    continue
                group.append(
                    _compare_pair(
                        spec,
                        rule,
                        h,
                        seed,
                        runs.get((rule, 1.0, seed)),
                        runs.get((rule, h, seed)),
                        measure,
                        horizon_steps,
                    )
                )
            pairs += group
            summaries.append(summarise(rule, h, group, tolerance, thermo_tolerance))
    return VerifyResult(
        campaign=spec.campaign,
        campaign_dir=root,
        rules=tuple(spec.rule),
        factors=tuple(spec.scale_factors),
        tolerance=tolerance,
        thermo_tolerance=thermo_tolerance,
        measure=measure_name,
        window=tuple(spec.analysis.strain_window),  # type: ignore[arg-type]
        notes=tuple(notes),
        pairs=tuple(pairs),
        summaries=tuple(summaries),
        horizon_steps=horizon_steps,
        interrupted=interrupted,
        wall_s=wall_s,
    )
