"""Campaign statistics from the run directories alone: samples, Table 3, errors, trends.

Inputs are ``campaign.json`` (the spec and the planned runs) and ``runs/<run_id>/`` (each
with ``statepoint.json`` and, when finished, ``DONE.json`` and its outputs). Nothing else is
consulted, so the results can be rebuilt at any time.

**Theory value** (paper Sec. 4, Eqs. 34-35). For a rule and a scale factor h,
``G_theory(h) = lambda(h) * mean(G at h = 1)``, where the mean is over every finished h = 1
sample of the same rule and lambda is the scaling engine's factor of the measure's quantity
(declared by the template with its level and convention). A particle-level measure (a
contact force: h^2 under ``exact`` in 3D, Eq. 34, h per unit thickness, Eq. 35) scales with
the rule's factor; a system-level measure (a stress, a strain of the sample: what coarse
graining must preserve) has factor 1 in mode ``coarse_grain`` and the rule's factor in mode
``exact``.

**Relative error** (Eq. 36). Eq. 36 writes ``err = |G_theory - G_average| / G_theory`` with
G_average the mean of n samples (Table 3). Figures 5 and 6 plot "the average of the relative
error" and "the variance of the relative error", which only make sense over a set of
per-sample errors. So, for the first n samples (ordered by seed) at each h:

- ``err_i = |G_theory - G_i| / G_theory`` for every sample i;
- ``mean_err`` = the mean of the err_i (Fig. 5) and ``var_err`` their sample variance
  (ddof = 1, Fig. 6; NaN, written empty, for a single sample);
- ``err_of_mean`` = Eq. 36 read literally, |G_theory - mean_i G_i| / G_theory, kept beside
  them (it is <= mean_err by the triangle inequality);
- ``ci_lo``/``ci_hi``: the percentile bootstrap 95 % interval of mean_err
  (:data:`BOOTSTRAP_RESAMPLES` resamples, a generator seeded from :data:`BOOTSTRAP_SEED`,
  the rule, h and n: deterministic);
- the trend: OLS of the per-sample err_i against h over every h != 1 (at h = 1 the theory is
  built from the very samples it is compared with, so its "error" is their scatter, not a
  coarse-graining error), slope with a 95 % t-interval (n_points - 2 dof).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cgscale.deck.expressions import ExpressionError, evaluate
from cgscale.errors import CgscaleError
from cgscale.fileio import read_json_object
from cgscale.layout import RUNS_DIR, RunDir, load_statepoint, run_path
from cgscale.measure import Measure
from cgscale.stats.curve import (
    analysis_declarations,
    build_curve,
    fit_measure,
    read_statepoint,
    write_curve,
)
from cgscale.stats.entries import RunEntry, load_index  # noqa: F401 (cs.load_index)
from cgscale.stats.errors import StatsError
from cgscale.stats.state import STATE_COLUMNS, sample_state, write_state

BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 20_240_613
CONFIDENCE = 0.95

SAMPLE_COLUMNS = (
    "run_id",
    "rule",
    "h",
    "seed",
    "gradient",
    "gradient_se",
    "r2",
    "n_points",
    "series",
    "gradient_thermo",
    "rel_error",
    "n_particles",
    "wall_s",
    *STATE_COLUMNS,
)
ERROR_COLUMNS = (
    "rule",
    "h",
    "n",
    "n_used",
    "reference",
    "theory",
    "mean_gradient",
    "err_of_mean",
    "mean_err",
    "var_err",
    "ci_lo",
    "ci_hi",
    "trend_slope",
    "trend_slope_lo",
    "trend_slope_hi",
    "trend_intercept",
    "trend_r2",
    "trend_points",
)
TREND_COLUMNS = (
    "rule",
    "n",
    "n_points",
    "n_scales",
    "slope",
    "slope_se",
    "slope_lo",
    "slope_hi",
    "intercept",
    "r2",
    "p_value",
)


@dataclass(frozen=True)
class Settings:
    """What the analysis needs from the campaign's ``analysis`` keys (or the caller)."""

    window: tuple[float, float]
    sample_counts: tuple[int, ...]
    rules: tuple[str, ...]
    scale_factors: tuple[float, ...]
    measure: Measure
    series: str | None = None
    """A series of the measure to use alone; None: its first, with fallbacks."""
    tolerance: float = 0.05
    """eps of h_max(eps) (``analysis.tolerance``)."""


def is_reference(h: float) -> bool:
    return math.isclose(h, 1.0, rel_tol=0.0, abs_tol=1e-12)


def settings_from(
    index: dict[str, Any],
    *,
    measure: str | None = None,
    window: tuple[float, float] | None = None,
    sample_counts: tuple[int, ...] | None = None,
    series: str | None = None,
    measures: dict[str, Any] | None = None,
) -> Settings:
    """The analysis settings: the caller's, else the campaign spec's.

    ``measures`` is the template's catalogue (name -> declaration, as in statepoint.json);
    ``measure`` picks one (default: the first).
    """
    spec = index["spec"]
    analysis = spec.get("analysis") or {}
    where = "campaign.json: spec.analysis"
    try:
        win = tuple(float(v) for v in (window or analysis.get("strain_window") or (0.0, 0.005)))
        counts = tuple(int(v) for v in (sample_counts or analysis.get("sample_counts") or (5,)))
    except (TypeError, ValueError) as exc:
        raise StatsError(where, f"strain_window / sample_counts: {exc}") from None
    if len(win) != 2 or not 0 <= win[0] < win[1]:
        raise StatsError(where, f"strain_window must be [start, end], 0 <= start < end: {win}")
    if not counts or any(n < 1 for n in counts):
        raise StatsError(where, f"sample_counts must be integers >= 1: {counts}")
    rules = spec.get("rule") or []
    rules = (rules,) if isinstance(rules, str) else tuple(rules)
    catalogue = measures or {}
    if not catalogue:
        raise StatsError(where, "the runs declare no measures (the template's measures:)")
    name = measure or next(iter(catalogue))
    if series is None and measure is None:  # the campaign's choice, for its primary measure
        series = analysis.get("series")
    if name not in catalogue:
        raise StatsError(
            "measure", f"the runs' template has no measure {name!r}; valid: {', '.join(catalogue)}"
        )
    mode = str(spec.get("mode") or "coarse_grain")
    chosen = Measure.from_json(name, dict(catalogue[name]), mode)
    if series is not None and series not in chosen.series:
        raise StatsError(
            "series",
            f"measure {name} has no series {series!r}; valid: {', '.join(chosen.series)}",
        )
    return Settings(
        window=(win[0], win[1]),
        sample_counts=tuple(sorted(set(counts))),
        rules=tuple(rules),
        scale_factors=tuple(sorted(float(h) for h in spec.get("scale_factors") or ())),
        measure=chosen,
        series=series,
        tolerance=float(analysis.get("tolerance") or 0.05),
    )


def discover_runs(campaign_dir: Path, index: dict[str, Any]) -> tuple[list[RunEntry], list[str]]:
    """Every planned run with its status, and the run directories not in ``campaign.json``."""
    runs_dir = campaign_dir / RUNS_DIR
    entries: list[RunEntry] = []
    planned: set[str] = set()
    for plan in index["runs"]:
        run_id = str(plan["run_id"])
        planned.add(run_id)
        run_dir = runs_dir / run_id
        base = {
            "run_id": run_id,
            "rule": str(plan["rule"]),
            "h": float(plan["factor"]),
            "seed": int(plan["seed"]),
        }
        if not run_dir.is_dir():
            entries.append(RunEntry(**base, status="missing", reason="no run directory"))
            continue
        statepoint = load_statepoint(run_dir, StatsError) or {}
        n_particles = statepoint.get("n_particles")
        status, record = RunDir(run_dir).record(lambda path: read_json_object(path, StatsError))
        if status == "done":
            done = record or {}
            wall = done.get("wall_s")
            steps = done.get("steps")
            if statepoint.get("packing") is None and isinstance(done.get("atoms"), int):
                # no packing of cgscale's (LIGGGHTS inserted them): as many as the run had,
                # not the template's estimate
                n_particles = done["atoms"]
            entries.append(
                RunEntry(
                    **base,
                    status="done",
                    n_particles=int(n_particles) if n_particles is not None else None,
                    wall_s=float(wall) if wall is not None else None,
                    steps=int(steps) if isinstance(steps, int | float) else None,
                )
            )
            continue
        if status is not None and record is not None:
            reason = " ".join(str(record.get("reason") or status).split())
            entries.append(RunEntry(**base, status=status, reason=reason))
        else:
            entries.append(RunEntry(**base, status="pending", reason=f"no {RunDir.DONE}"))
    extra = (
        sorted(p.name for p in runs_dir.iterdir() if p.is_dir() and p.name not in planned)
        if runs_dir.is_dir()
        else []
    )
    entries.sort(key=lambda e: (e.rule, e.h, e.seed, e.run_id))
    return entries, extra


#: What :func:`prefetch` parsed of finished runs while the campaign ran: by run directory
#: and the identity of its DONE.json, the curve and the sample state (or the error of each).
_PREFETCHED: dict[tuple[str, int, int], dict[str, Any]] = {}
_PREFETCH_LOCK = threading.Lock()


def _done_key(run_dir: Path) -> tuple[str, int, int] | None:
    try:
        stat = (run_dir / RunDir.DONE).stat()
    except OSError:
        return None
    return str(run_dir.resolve()), stat.st_mtime_ns, stat.st_size


def prefetch(run_dir: Path) -> None:
    """Parse a finished run now (its loading curve, its sample state), for the report this
    process builds later (``cgscale run``: while the other runs go on). The report takes what
    is here, once, for a run whose DONE.json is the one parsed; anything else it parses."""
    run_dir = Path(run_dir)
    key = _done_key(run_dir)
    if key is None:
        return
    parsed: dict[str, Any] = {}
    for what, parse in (("curve", build_curve), ("state", sample_state)):
        try:
            parsed[what] = parse(run_dir)
        except CgscaleError as exc:  # the report's reason, raised again where it is used
            parsed[what] = exc
    with _PREFETCH_LOCK:
        _PREFETCHED[key] = parsed


def _parsed(run_dir: Path, what: str, parse: Any) -> Any:
    """``parse(run_dir)``, or what :func:`prefetch` got for it (taken: used once)."""
    key = _done_key(run_dir)
    with _PREFETCH_LOCK:
        found = _PREFETCHED.get(key, {}).pop(what, None) if key is not None else None
    if found is None:
        return parse(run_dir)
    if isinstance(found, BaseException):
        raise found
    return found


def analyse_runs(
    campaign_dir: Path,
    entries: list[RunEntry],
    settings: Settings,
    *,
    write: bool = True,
    curves_cache: dict[str, pd.DataFrame] | None = None,
    states: dict[str, dict[str, Any]] | None = None,
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame], list[RunEntry]]:
    """Curves and gradients of the done runs: ``(samples, curves by run id, entries)``.

    A done run whose outputs cannot be parsed becomes ``unusable`` (with the reason) in the
    returned entries and is left out of the samples.
    """
    rows: list[dict[str, Any]] = []
    curves: dict[str, pd.DataFrame] = {}
    out: list[RunEntry] = []
    for entry in entries:
        if entry.status != "done":
            out.append(entry)
            continue
        run_dir = run_path(campaign_dir, entry.run_id)
        try:
            seen = entry.run_id in curves  # a run shared by rules: read once
            curve = curves.get(entry.run_id)
            if curve is None and curves_cache is not None:
                curve = curves_cache.get(entry.run_id)
            if curve is None:
                curve = _parsed(run_dir, "curve", build_curve)
            measure = settings.measure
            g = fit_measure(curve, measure, settings.window, series=settings.series, where=run_dir)
            gt = (
                fit_measure(curve, measure, settings.window, series="thermo", where=run_dir).value
                if "thermo" in measure.series
                else math.nan
            )
        except CgscaleError as exc:
            reason = " ".join(str(exc).split())
            out.append(RunEntry(**{**entry.to_json(), "status": "unusable", "reason": reason}))
            continue
        if write and not seen:
            write_curve(run_dir, curve)
        curves[entry.run_id] = curve
        out.append(entry)
        state_columns = _state_columns(run_dir, entry.run_id, states, write)
        values = window_values(run_dir, curve, settings.window)
        if states is not None and values:
            state = states.setdefault(entry.run_id, {})
            if "error" not in state:
                state["values"] = {**(state.get("values") or {}), **values}
        rows.append(
            {
                "run_id": entry.run_id,
                "rule": entry.rule,
                "h": entry.h,
                "seed": entry.seed,
                "gradient": g.value,
                "gradient_se": g.stderr,
                "r2": g.r2,
                "n_points": g.n_points,
                "series": g.series,
                "gradient_thermo": gt,
                "rel_error": math.nan,
                "n_particles": entry.n_particles,
                "wall_s": entry.wall_s,
                **state_columns,
                **values,
            }
        )
    extra = list(dict.fromkeys(k for row in rows for k in row if k not in SAMPLE_COLUMNS))
    samples = pd.DataFrame(rows, columns=[*SAMPLE_COLUMNS, *extra])
    samples["n_particles"] = samples["n_particles"].astype("Int64")
    samples["n_points"] = samples["n_points"].astype("Int64")
    samples = samples.sort_values(["rule", "h", "seed", "run_id"], kind="stable")
    return samples.reset_index(drop=True), curves, out


def window_values(
    run_dir: Path, curve: pd.DataFrame, window: tuple[float, float]
) -> dict[str, float]:
    """The template's ``state.window_values`` of one run: expressions over its parameters,
    the value of each of its measures over the analysis window (by the measure's name) and
    ``window_start`` / ``window_end``, in declaration order (each may use the ones before);
    NaN where one cannot be computed (a measure with too few points, a negative root)."""
    record = read_statepoint(run_dir)
    decl = analysis_declarations(run_dir, record)
    wanted = dict((decl.get("state") or {}).get("window_values") or {})
    if not wanted:
        return {}
    params = dict((record.get("statepoint") or {}).get("parameters") or {})
    scope: dict[str, Any] = {**params, "window_start": window[0], "window_end": window[1]}
    for name, data in dict(decl.get("measures") or {}).items():
        measure = Measure.from_json(str(name), dict(data))
        try:
            scope[str(name)] = fit_measure(curve, measure, window, where=run_dir).value
        except CgscaleError:
            scope[str(name)] = math.nan
    out: dict[str, float] = {}
    for name, text in wanted.items():
        try:
            value = float(evaluate(str(text), scope))
        except (ExpressionError, ValueError, ZeroDivisionError, TypeError):
            value = math.nan
        out[str(name)] = value
        scope[str(name)] = value
    return out


def _state_columns(
    run_dir: Path, run_id: str, states: dict[str, dict[str, Any]] | None, write: bool
) -> dict[str, Any]:
    """The run's sample state (computed once per report; NaN where it cannot be)."""
    if states is not None and run_id in states:
        state = states[run_id]
    else:
        try:
            state = _parsed(run_dir, "state", sample_state)
            if write:
                write_state(run_dir, state)
        except CgscaleError as exc:
            state = {"error": " ".join(str(exc).split())}
        if states is not None:
            states[run_id] = state
    return {c: state.get(c, math.nan) for c in STATE_COLUMNS}


def reference_means(samples: pd.DataFrame) -> dict[str, float]:
    """Mean h = 1 gradient of every rule that has h = 1 samples."""
    ref = samples.loc[samples["h"].map(is_reference).astype(bool)]
    return {str(rule): float(g.mean()) for rule, g in ref.groupby("rule")["gradient"]}


def theory(settings: Settings, means: dict[str, float], rule: str, h: float) -> float:
    if rule not in means:
        return math.nan
    return settings.measure.factor(rule, h) * means[rule]


def with_errors(samples: pd.DataFrame, settings: Settings) -> pd.DataFrame:
    """``samples`` with ``rel_error`` filled where the rule has a theory value."""
    means = reference_means(samples)
    out = samples.copy()
    th = np.array(
        [theory(settings, means, r, h) for r, h in zip(out["rule"], out["h"], strict=True)],
        dtype=np.float64,
    )
    out["rel_error"] = np.abs(th - out["gradient"].to_numpy(np.float64)) / th
    return out


def first_samples(group: pd.DataFrame, n: int) -> pd.DataFrame:
    return group.sort_values(["seed", "run_id"], kind="stable").head(n)


def table3(samples: pd.DataFrame, settings: Settings) -> pd.DataFrame:
    """Per rule and h: theory value and the mean gradient of the first n samples."""
    means = reference_means(samples)
    rows: list[dict[str, Any]] = []
    pairs = {(r, h) for r in settings.rules for h in settings.scale_factors}
    pairs |= {(str(r), float(h)) for r, h in zip(samples["rule"], samples["h"], strict=True)}
    for rule, h in sorted(pairs):
        group = samples[(samples["rule"] == rule) & (samples["h"] == h)]
        row: dict[str, Any] = {
            "rule": rule,
            "h": h,
            "measure": settings.measure.name,
            "quantity": settings.measure.quantity,
            "convention": settings.measure.convention,
            "factor": settings.measure.factor_text(rule),
            "lambda_F": settings.measure.factor(rule, h),
            "n_samples": len(group),
            "reference_mean": means.get(rule, math.nan),
            "theory": theory(settings, means, rule, h),
        }
        for n in settings.sample_counts:
            first = first_samples(group, n)
            row[f"mean_n{n}"] = float(first["gradient"].mean()) if len(first) else math.nan
            row[f"used_n{n}"] = len(first)
        rows.append(row)
    return pd.DataFrame(rows)
