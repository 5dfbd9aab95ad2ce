"""``cgscale verify``: does a rule's exact-scaled twin reproduce the original system?

The campaign is run in mode ``exact`` (the whole system scaled by h: domain, particles,
loading, durations; paper Sec. 2, Eq. 5), at the requested scale factors plus h = 1 as the
reference, with :class:`~cgscale.dispatch.local.LocalCampaign` under
``OUT/<campaign>-verify/`` (resumable; records like any campaign, apart from the study).
Then, for every rule, seed and h != 1, the twin is compared with the h = 1 run of the same
seed in two ways.

(a) **Thermo, step by step.** Every thermo column over its own factor
lambda_q(h) (the quantity of each column is declared in :data:`THERMO_QUANTITIES`) against
the h = 1 value, within the *deterministic horizon*: the rows of the growth phase
(``phase == 1``, boundary rows dropped) up to step :data:`HORIZON_STEPS` of the h = 1 run
(``--horizon``). Beyond it, rounding differences grow exponentially: an exact twin of the
805-sphere smoke sample at h = 1.5 agreed to 1e-8-1e-7 up to step 2,500, 1e-6 at ~3,400 and
5e-4 at 4,400 (end of growth); a factor that is a power of 2 scales every float exactly and
agrees to the printed digits throughout. Exact scaling keeps the step count, so rows are
matched at equal ``Step``; a rule that changes the number of steps (a time step that does
not scale like time, as ``sakai_cgm``'s h^(3/2) or ``spa``'s 1) is matched at equal scaled
time instead, interpolating the h = 1 rows linearly. The deviation of a value is
``|x_h / lambda - x_1| / max(|x_1|, floor)``, ``floor`` the larger of the column's absolute
floor (for columns that are ~0: strain, the z drift) and :data:`RELATIVE_FLOOR` times the
column's largest h = 1 magnitude. Criterion: the largest deviation over every column and
row is at most :data:`THERMO_TOLERANCE` (1e-6, fixed). It does not depend on ``T``: an exact
twin agrees to rounding (the thermo output has 10 significant digits, ~5e-10), any rule
that breaks similarity or changes time step / Rayleigh time is off by far more than 1e-6.

(b) **The measure, statistically.** The template's ``verify.measure`` G (for the biaxial
tests the gradient of the average contact force against axial strain,
:func:`cgscale.stats.fit_measure` over ``analysis.strain_window``), over lambda_F(h), the
rule's factor of the measure's quantity:
``r = G_h / (lambda_F(h) G_1)`` per seed, their mean and standard error over seeds.
Criterion: ``|mean r - 1| <= T + 2 SE``. The slack: after the deterministic horizon the
chaotic granular dynamics amplify rounding differences (a factor h that is not a power of 2
makes every product round differently), so each seed's twin wanders off its original (ratios
0.95-1.16 were seen for 805 spheres) while staying the same system statistically. 2 SE is
the ~95 % band of the mean over seeds; with one seed there is no SE and no slack.

A run that fails (LIGGGHTS error, lost particles, a deck that cannot be rendered) is a
failure of that rule at that h, reported with its reason, never a crash.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

# check_numerics: the render-time check, run per factor so that one bad h fails alone
from cgscale.deck.expressions import ExpressionError, evaluate
from cgscale.deck.render import campaign_dir, check_numerics, write_atomic
from cgscale.deck.templates import MeasureDecl, Template
from cgscale.dispatch.local import CampaignResult, Event, LocalCampaign
from cgscale.errors import CgscaleError, PathProblem, SpecError
from cgscale.expand import expand, template_of
from cgscale.parse import BOUNDARY_COLUMN, RUN_COLUMN, read_log
from cgscale.scaling.engine import Mode
from cgscale.scaling.rules import get_rule
from cgscale.spec.models import CampaignSpec
from cgscale.stats import MeasureSpec, build_curve, fit_measure

DEFAULT_TOLERANCE = 0.1
#: Criterion (a): largest relative thermo deviation of an exact twin in the growth phase.
THERMO_TOLERANCE = 1e-6
#: A value's deviation is relative to at least this fraction of the column's largest |x_1|.
RELATIVE_FLOOR = 1e-3
#: The deterministic horizon: the thermo rows of this phase, up to this step of the h = 1 run.
GROWTH_PHASE = 1
HORIZON_STEPS = 2500
SUFFIX = "-verify"
RESULT_FILE = "verify.json"
LOG_FILE = "log.liggghts"


@dataclass(frozen=True)
class Column:
    """What a thermo column is: a named quantity (None: a pure number) and its floor."""

    quantity: str | None
    plane: bool = False
    floor: float = 0.0
    """Absolute floor of the denominator, in the column's h = 1 SI unit."""


def thermo_columns(
    template: Template, parameters: dict[str, float] | None = None
) -> dict[str, Column]:
    """The template's thermo columns (``thermo:`` of template.yaml) as :class:`Column`.

    A ``floor`` may be an expression over the h = 1 run's ``parameters``
    (``1e-3 * some_stress``); without them such a floor counts as 0.
    """
    out: dict[str, Column] = {}
    for name, decl in template.thermo.items():
        floor = decl.get("floor", 0.0)
        if isinstance(floor, str):
            try:
                floor = evaluate(floor, parameters) if parameters is not None else 0.0
            except ExpressionError as exc:
                raise VerifyError(
                    str(template.path / "template.yaml"), f"thermo.{name}.floor: {exc}"
                ) from None
        out[name] = Column(
            quantity=decl.get("quantity"),
            plane=bool(decl.get("plane", False)),
            floor=float(floor),
        )
    return out


class VerifyError(PathProblem, ValueError):
    """This campaign cannot be verified (not a failed verification: that is a result)."""

    exit_code = 2


# ---------------------------------------------------------------- input


def parse_factors(text: str) -> list[float]:
    """``"2,3.5"`` -> ``[2.0, 3.5]``; one line naming ``--factors`` for anything else."""
    values: list[float] = []
    for item in text.split(","):
        try:
            value = float(item.strip())
        except ValueError:
            raise SpecError(
                "command line", "--factors", f"{item.strip()!r} is not a number (e.g. 2,3)"
            ) from None
        values.append(value)
    return check_factors(values)


def check_factors(values: Sequence[float]) -> list[float]:
    if not values:
        raise SpecError("command line", "--factors", "give at least one scale factor")
    for h in values:
        if not math.isfinite(h) or h <= 0:
            raise SpecError("command line", "--factors", f"must be finite and > 0, got {h:g}")
    return [float(h) for h in values]


def check_tolerance(tolerance: float) -> float:
    if not math.isfinite(tolerance) or tolerance <= 0:
        raise SpecError("command line", "--tolerance", f"must be finite and > 0, got {tolerance}")
    return float(tolerance)


def is_reference(h: float) -> bool:
    return math.isclose(h, 1.0, rel_tol=0.0, abs_tol=1e-12)


def verification_spec(
    spec: CampaignSpec, factors: Sequence[float] | None = None
) -> tuple[CampaignSpec, list[str]]:
    """The campaign in mode exact at ``[1, *factors]`` under ``<campaign>-verify``; notes."""
    notes: list[str] = []
    template = template_of(spec)
    if not template.thermo:
        raise VerifyError(
            str(template.path / "template.yaml"),
            "declares no thermo columns (thermo:), so nothing can be compared",
        )
    if not template.verify.get("measure") or template.verify["measure"] not in template.measures:
        raise VerifyError(
            str(template.path / "template.yaml"),
            f"verify.measure must name one of its measures: {', '.join(template.measures)}",
        )
    chosen = check_factors(list(factors)) if factors is not None else list(spec.scale_factors)
    others = sorted({h for h in chosen if not is_reference(h)})
    if spec.mode is not Mode.EXACT:
        notes.append(
            f"campaign mode {spec.mode.value} replaced by exact: verify scales the whole "
            "system by h (domain, particles, loading), the exact-scaled twin"
        )
    if not others:
        where, key = (
            ("command line", "--factors")
            if factors is not None
            else (
                f"campaign {spec.campaign}",
                "scale_factors",
            )
        )
        raise SpecError(where, key, "verify needs a scale factor other than 1 (the reference)")
    updated = spec.model_copy(
        update={
            "campaign": spec.campaign + SUFFIX,
            "mode": Mode.EXACT,
            "scale_factors": [1.0, *others],
        }
    )
    return updated, notes


def unrenderable(spec: CampaignSpec) -> dict[tuple[str, float], str]:
    """(rule, h) whose decks cannot be rendered (a numerics check), with the reason."""
    template = template_of(spec)
    bad: dict[tuple[str, float], str] = {}
    for plan in expand(spec):
        key = (plan.rule, plan.factor)
        if key in bad:
            continue
        try:
            check_numerics(plan, template, spec)
        except CgscaleError as exc:
            bad[key] = " ".join(str(exc).split())
    return bad


# ---------------------------------------------------------------- (a) thermo


@dataclass(frozen=True)
class ThermoComparison:
    deviations: dict[str, float]
    rows: int
    match: str
    """``step`` (equal Step) or ``time`` (equal scaled time, h = 1 interpolated)."""

    @property
    def worst(self) -> tuple[str | None, float]:
        if not self.deviations:
            return None, math.nan
        column = max(self.deviations, key=lambda c: self.deviations[c])
        return column, self.deviations[column]


def growth_rows(
    log: pd.DataFrame, phase: float = GROWTH_PHASE, phase_column: str = "phase"
) -> pd.DataFrame:
    """Thermo rows of the horizon phase, boundary rows dropped, one per step."""
    rows = log[(log[phase_column] == phase) & ~log[BOUNDARY_COLUMN].astype(bool)]
    return rows.drop_duplicates("Step", keep="last").sort_values("Step").reset_index(drop=True)


def _deviation(x1: np.ndarray, xh: np.ndarray, floor: float) -> float:
    both_nan = np.isnan(x1) & np.isnan(xh)
    scale = np.nanmax(np.abs(x1)) if np.isfinite(x1).any() else 0.0
    denominator = np.maximum(np.abs(x1), max(floor, RELATIVE_FLOOR * scale, 1e-300))
    with np.errstate(invalid="ignore"):
        d = np.abs(xh - x1) / denominator
    d = np.where(both_nan, 0.0, np.where(np.isnan(d), np.inf, d))
    return float(d.max()) if d.size else math.nan


def compare_thermo(
    reference: pd.DataFrame,
    twin: pd.DataFrame,
    factors: dict[str, float],
    columns: dict[str, Column],
    time_factor: float,
    horizon: int | None = None,
) -> ThermoComparison:
    """Max relative deviation per column of ``twin / factor`` from ``reference``.

    Both frames hold the rows to compare (the growth phase). Rows are matched at equal
    ``Step`` when both have the same steps, else at equal scaled time ``Time / time_factor``
    (the reference interpolated, only inside its time range). Only reference rows up to
    step ``horizon`` (and twin rows up to the same step, or the same scaled time) count.
    """
    same_steps = set(reference["Step"]) == set(twin["Step"])
    if horizon is not None:
        reference = reference[reference["Step"] <= horizon]
        if same_steps:
            twin = twin[twin["Step"] <= horizon]
    names = [c for c in columns if c in reference.columns and c in twin.columns and c != "Step"]
    if same_steps:
        ref = reference.set_index("Step").sort_index()
        tw = twin.set_index("Step").loc[ref.index]
        data = {c: (ref[c].to_numpy(float), tw[c].to_numpy(float) / factors[c]) for c in names}
        match, rows = "step", len(ref)
    else:
        t1 = reference["Time"].to_numpy(float)
        th = twin["Time"].to_numpy(float) / time_factor
        inside = (th >= t1.min() - 1e-12 * abs(t1.max())) & (th <= t1.max() * (1 + 1e-12))
        th = np.clip(th[inside], t1.min(), t1.max())
        data = {
            c: (
                np.interp(th, t1, reference[c].to_numpy(float)),
                twin[c].to_numpy(float)[inside] / factors[c],
            )
            for c in names
        }
        match, rows = "time", int(inside.sum())
    deviations = {c: _deviation(x1, xh, columns[c].floor) for c, (x1, xh) in data.items()}
    return ThermoComparison(deviations=deviations, rows=rows, match=match)


def column_factors(rule: str, h: float, columns: dict[str, Column]) -> dict[str, float]:
    r = get_rule(rule)
    return {
        name: 1.0 if col.quantity is None else r.factor(col.quantity, h, plane=col.plane)
        for name, col in columns.items()
    }


def check_columns(
    log: pd.DataFrame,
    template: Template,
    path: Path,
    parameters: dict[str, float] | None = None,
) -> dict[str, Column]:
    """The column table of the template; every thermo column of the log must be in it."""
    columns = thermo_columns(template, parameters)
    unknown = [
        c for c in log.columns if c not in columns and c not in (RUN_COLUMN, BOUNDARY_COLUMN)
    ]
    if unknown:
        raise VerifyError(
            path,
            f"thermo column(s) {', '.join(unknown)} have no entry in the thermo: section of "
            f"{template.path / 'template.yaml'}; declare them there",
        )
    phase_column = str(template.curve.get("phase_column", "phase"))
    missing = [c for c in ("Step", phase_column, "Time") if c not in log.columns]
    if missing:
        raise VerifyError(path, f"thermo output lacks {', '.join(missing)}")
    return columns


# ---------------------------------------------------------------- results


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


# ---------------------------------------------------------------- analysis


@dataclass
class _Run:
    run_id: str
    status: str
    reason: str
    run_dir: Path


def _gradient(run: _Run, window: tuple[float, float], measure: MeasureDecl) -> float:
    curve = build_curve(run.run_dir)
    spec = MeasureSpec.from_json(measure.name, measure.to_json())
    return fit_measure(curve, spec, window, where=run.run_dir).value


def _compare_pair(
    spec: CampaignSpec,
    rule: str,
    h: float,
    seed: int,
    ref: _Run | None,
    twin: _Run | None,
    measure: MeasureDecl,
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
        reference = json.loads((ref.run_dir / "statepoint.json").read_text(encoding="utf-8"))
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
    runs: dict[tuple[str, float, int], _Run],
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


# ---------------------------------------------------------------- the whole thing


class Verification:
    """One ``cgscale verify``: run the exact-scaled campaign, compare, record ``verify.json``."""

    def __init__(
        self,
        spec: CampaignSpec,
        out: Path,
        *,
        factors: Sequence[float] | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
        thermo_tolerance: float = THERMO_TOLERANCE,
        horizon_steps: int = HORIZON_STEPS,
        workers: int | None = None,
        liggghts: str = "liggghts",
        on_event: Callable[[Event], None] | None = None,
    ) -> None:
        self.tolerance = check_tolerance(tolerance)
        if horizon_steps < 1:
            raise SpecError("command line", "--horizon", f"must be >= 1 step, got {horizon_steps}")
        self.horizon_steps = horizon_steps
        if workers is not None and workers < 1:
            raise SpecError("command line", "--workers", f"must be >= 1, got {workers}")
        self.thermo_tolerance = thermo_tolerance
        self.spec, self.notes = verification_spec(spec, factors)
        self.root = campaign_dir(out, self.spec)
        """The verify campaign's directory, ``OUT/<campaign>-verify``."""
        self.out = out
        self.workers = workers
        self.liggghts = liggghts
        self.on_event = on_event
        self._runner: LocalCampaign | None = None
        self._stopped = False

    def stop(self) -> None:
        self._stopped = True
        if self._runner is not None:
            self._runner.stop()

    def run(self) -> tuple[VerifyResult, CampaignResult | None]:
        rules = list(self.spec.rule)
        skipped = unrenderable(self.spec)
        notes = list(self.notes)
        for (rule, h), why in sorted(skipped.items()):
            notes.append(f"rule {rule} at h = {h:g} cannot be rendered: {why}")
        # one campaign for every rule: a factor some rule cannot render is run for none
        dropped: dict[tuple[str, float], str] = {}
        for h in self.spec.scale_factors:
            culprits = [r for r in rules if (r, h) in skipped]
            for rule in rules if culprits else ():
                dropped[(rule, h)] = skipped.get(
                    (rule, h), f"h = {h:g} dropped: rule {culprits[0]} cannot be rendered at it"
                )
        runnable = [h for h in self.spec.scale_factors if (rules[0], h) not in dropped]
        root = campaign_dir(self.out, self.spec)
        result: CampaignResult | None = None
        runs: dict[tuple[str, float, int], _Run] = {}
        if any(is_reference(h) for h in runnable) and len(runnable) > 1 and not self._stopped:
            spec = self.spec.model_copy(update={"scale_factors": runnable})
            self._runner = LocalCampaign(
                spec,
                self.out,
                workers=self.workers,
                liggghts=self.liggghts,
                on_event=self.on_event,
            )
            result = self._runner.run()
            for r in result.results:
                plan = r.run.plan
                runs[(plan.rule, plan.factor, plan.seed)] = _Run(
                    plan.run_id, r.status, " ".join((r.reason or "").split()), r.run.run_dir
                )
        verdict = analyse(
            self.spec,
            root,
            runs,
            tolerance=self.tolerance,
            thermo_tolerance=self.thermo_tolerance,
            horizon_steps=self.horizon_steps,
            skipped=dropped,
            notes=notes,
            interrupted=bool(result and result.interrupted) or self._stopped,
            wall_s=result.wall_s if result else 0.0,
        )
        root.mkdir(parents=True, exist_ok=True)
        write_atomic(root / RESULT_FILE, json.dumps(verdict.to_json(), indent=2) + "\n")
        return verdict, result
