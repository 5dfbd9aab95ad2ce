"""One run's loading curve (``curve.csv``) and its measures (gradient, value, mean).

The curve of a run is built from its parsed outputs only, as the template's ``curve:``
declaration (copied into the run's ``statepoint.json``) says:

- the thermo rows of the loading phase (``phase_column == phase``, from the step of the
  ``start.marker`` marker for its ``start.steps`` steps), the ``boundary`` row dropped
  (LIGGGHTS doubles the wall forces on it), with the thermo columns renamed as in
  ``columns``;
- optionally a dump local (``dump.file``, every frame between the same steps): per frame
  the arithmetic mean of the norm of the per-entry vector ``dump.vector`` (``mean_norm``)
  and the number of entries (``count``). The x value of a dump frame (the strain) is the
  thermo value at the same step (interpolated in the step if the steps do not coincide);
  the boundary row's x is used for this, since only its wall *forces* are wrong;
- ``derived`` columns, expressions over the curve's columns and the run's parameters.

For the biaxial templates this gives the exact arithmetic mean of |f_n| from the contact
dump beside the deck's centre-distance weighted thermo mean; a measure's ``series`` says
which column is its estimator (the first) and which are cross-checks and fallbacks (used
when the first has fewer than :data:`MIN_POINTS` points in the window). The ``series``
column of ``samples.csv`` says which one was used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cgscale.deck.expressions import ExpressionError, evaluate
from cgscale.errors import CgscaleError
from cgscale.fileio import write_text_atomic
from cgscale.layout import STATEPOINT, RunDir, load_statepoint
from cgscale.measure import Measure
from cgscale.parse import read_log
from cgscale.parse.dump import read_dump_local
from cgscale.parse.log import BOUNDARY_COLUMN, iter_markers
from cgscale.stats.columns import curve_units, with_units, without_units
from cgscale.stats.errors import StatsError

CURVE_FILE = RunDir.CURVE
LOG_FILE = RunDir.LOG
SCREEN_FILE = RunDir.SCREEN
STATEPOINT_FILE = STATEPOINT

#: Fewest points a gradient is fitted to.
MIN_POINTS = 3
#: Strains within this of a window bound count as inside (the first frame's strain is
#: a rounding error like -1.7e-15, not a negative strain).
WINDOW_TOLERANCE = 1e-9
#: Float format of every CSV this stage writes (byte-identical reruns).
FLOAT_FORMAT = "%.12g"


@dataclass(frozen=True)
class Gradient:
    """Least-squares slope of a force series against axial strain over a strain window."""

    value: float
    """The slope (the measure's unit per unit of x), or the value or mean."""
    stderr: float
    """Its standard error, sqrt(s^2 / Sxx) with s^2 the residual variance (n - 2 dof)."""
    r2: float
    intercept: float
    n_points: int
    series: str
    """The name of the measure's series it was obtained from (``dump``, ``thermo`` ...)."""


def least_squares(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """``(slope, intercept, standard error of the slope, R^2)`` of y = a + b x, by
    :func:`numpy.polyfit` (the standard error from its covariance, the residual variance on
    n - 2 degrees of freedom); NaN where a value is undefined (fewer than 2 points or one x:
    everything; 2 points: the standard error; one y: R^2). (``scipy.stats.linregress``
    gives the same numbers 12 times slower: its p-value is computed on every call.)"""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.size < 2 or np.ptp(x) == 0.0:
        return math.nan, math.nan, math.nan, math.nan
    if x.size > 2:
        (slope, intercept), cov = np.polyfit(x, y, 1, cov=True)
        se = math.sqrt(max(float(cov[0, 0]), 0.0))
    else:
        slope, intercept = np.polyfit(x, y, 1)
        se = math.nan
    resid = y - (intercept + slope * x)
    syy = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float(resid @ resid) / syy if syy > 0.0 else math.nan
    return float(slope), float(intercept), se, r2


def secant_to_fraction(x: np.ndarray, y: np.ndarray, fraction: float) -> tuple[float, float]:
    """The secant from the first point (x0, y0) to where y - y0 first reaches ``fraction``
    of its peak rise (linear interpolation between the two points around it), and that x:
    E50 of a triaxial test at fraction 0.5 (deviator stress against axial strain). NaN when
    y never rises above y0."""
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    rise = y - y[0]
    peak = float(rise.max()) if rise.size else math.nan
    if not peak > 0.0:
        return math.nan, math.nan
    target = fraction * peak
    k = int(np.argmax(rise >= target))  # the first point at or past the target
    if k == 0:
        return math.nan, math.nan
    t = (target - rise[k - 1]) / (rise[k] - rise[k - 1])
    x_f = float(x[k - 1] + t * (x[k] - x[k - 1]))
    return (target / (x_f - x[0]) if x_f > x[0] else math.nan), x_f


def _obtain(
    method: str, x: np.ndarray, y: np.ndarray, at: float | None, fraction: float | None = None
) -> Gradient | None:
    if method == "peak":
        k = int(np.argmax(y))
        return Gradient(float(y[k]), math.nan, math.nan, float(x[k]), len(x), "")
    if method == "secant":
        assert fraction is not None
        value, x_f = secant_to_fraction(x, y, fraction)
        if not math.isfinite(value):
            return None
        return Gradient(value, math.nan, math.nan, x_f, len(x), "")
    if method == "gradient":
        slope, intercept, se, r2 = least_squares(x, y)
        return Gradient(slope, se, r2, intercept, len(x), "") if math.isfinite(slope) else None
    if method == "mean":
        n = len(y)
        se = float(np.std(y, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
        return Gradient(float(np.mean(y)), se, math.nan, math.nan, n, "")
    order = np.argsort(x, kind="stable")
    assert at is not None
    if not x.size:
        return None
    xs, ys = x[order], y[order]
    # a curve starts one row after its marker (the boundary row is dropped) and may end one
    # row short: an x within one row's spacing beyond either end (rounding allowed for)
    # takes that end's value
    slack = 1.0 + 1e-6
    if at < xs[0]:
        if xs.size < 2 or xs[0] - at > slack * (xs[1] - xs[0]):
            return None
        at = float(xs[0])
    if at > xs[-1]:
        if xs.size < 2 or at - xs[-1] > slack * (xs[-1] - xs[-2]):
            return None
        at = float(xs[-1])
    return Gradient(float(np.interp(at, xs, ys)), math.nan, math.nan, math.nan, len(x), "")


def fit_measure(
    curve: pd.DataFrame,
    measure: Measure,
    window: tuple[float, float],
    *,
    series: str | None = None,
    where: str | Path = "curve",
) -> Gradient:
    """The measure of one curve: the gradient of a series against x over the window (least
    squares), its value at x = ``at``, its mean or its peak over the window, or the secant
    to a fraction of its peak (:func:`secant_to_fraction`; ``intercept`` holds the peak's
    or the fraction's x for these two).

    ``series=None`` uses the measure's first series, falling back to the next ones when it
    has fewer than :data:`MIN_POINTS` points in the window; a named series is used alone.
    The measure's own window, where it declares one, wins over ``window``.

    Raises
    ------
    StatsError
        No series has enough points, or the curve lacks the columns.
    """
    if series is not None and series not in measure.series:
        raise StatsError(
            where,
            f"measure {measure.name} has no series {series!r}; valid: {', '.join(measure.series)}",
        )
    lo, hi = measure.window or window
    if measure.x not in curve.columns:
        raise StatsError(where, f"the curve has no column {measure.x!r} (x of {measure.name})")
    xs = curve[measure.x]
    inside = (xs >= lo - WINDOW_TOLERANCE) & (xs <= hi + WINDOW_TOLERANCE)
    if measure.method == "value":
        inside = xs.notna()
    names = [series] if series is not None else list(measure.series)
    minimum = 2 if measure.method == "value" else MIN_POINTS
    for name in names:
        column = measure.series[name]
        if column not in curve.columns:
            raise StatsError(where, f"the curve has no column {column!r} ({measure.name})")
        rows = curve.loc[inside & curve[column].notna() & xs.notna()]
        if len(rows) >= minimum:
            result = _obtain(
                measure.method,
                rows[measure.x].to_numpy(np.float64),
                rows[column].to_numpy(np.float64),
                measure.at,
                measure.fraction,
            )
            if result is not None:
                return Gradient(
                    result.value,
                    result.stderr,
                    result.r2,
                    result.intercept,
                    result.n_points,
                    name,
                )
    what = (
        f"at {measure.x} = {measure.at:g}"
        if measure.method == "value"
        else (f"in the window [{lo:g}, {hi:g}] of {measure.x}")
    )
    raise StatsError(
        where,
        f"fewer than {minimum} points of "
        f"{measure.name} {what}; widen analysis.strain_window or output more often",
    )


def read_statepoint(run_dir: Path) -> dict[str, Any]:
    """A run directory's ``statepoint.json`` (a StatsError naming it if missing or bad)."""
    record = load_statepoint(run_dir, StatsError)
    if record is None:
        raise StatsError(run_dir / STATEPOINT_FILE, "missing: not a rendered run directory")
    return record


def analysis_declarations(run_dir: Path, record: dict[str, Any] | None = None) -> dict[str, Any]:
    """The run's ``curve``, ``measures``, ``thermo``, ``verify`` and ``state`` declarations.

    Written into ``statepoint.json`` at render time; a run rendered before they were is
    analysed with the declarations of the built-in template of the same name.
    """
    record = record if record is not None else read_statepoint(run_dir)
    if isinstance(record.get("curve"), dict) and record["curve"]:
        return {k: record.get(k) or {} for k in ("curve", "measures", "thermo", "verify", "state")}
    from cgscale.deck.templates import resolve_template

    name = str((record.get("statepoint") or {}).get("template", ""))
    try:
        template = resolve_template(name) if name else None
    except CgscaleError:
        template = None
    if template is None or not template.curve:
        raise StatsError(
            run_dir / STATEPOINT_FILE,
            f"no curve declaration, and no template {name!r} to take one from; re-render the run",
        )
    return template.analysis_record()


def _loading_marker(run_dir: Path, start: dict[str, Any]) -> tuple[int, int]:
    event = str(start.get("marker", ""))
    step_key, steps_key = str(start.get("step", "step")), str(start.get("steps", ""))
    for name in (LOG_FILE, SCREEN_FILE):
        path = run_dir / name
        if not path.is_file():
            continue
        for marker in iter_markers(path):
            if marker.event == event:
                try:
                    return int(marker.fields[step_key]), int(marker.fields[steps_key])
                except (KeyError, ValueError):
                    raise StatsError(
                        path, f"line {marker.line}: malformed {event} marker"
                    ) from None
    raise StatsError(run_dir, f"no 'CGSCALE {event}' marker: that phase never started")


def build_curve(run_dir: str | Path) -> pd.DataFrame:
    """The loading curve of one finished run, as its template's ``curve:`` declares.

    One row per step that has a thermo row or a dump frame, sorted by step; the thermo
    columns are NaN at a dump-only step (the loading start, whose thermo row is the dropped
    boundary row) and the dump columns are NaN where there is no dump frame.
    """
    run_dir = Path(run_dir)
    record = read_statepoint(run_dir)
    decl = analysis_declarations(run_dir, record)["curve"]
    params = dict((record.get("statepoint") or {}).get("parameters") or {})
    start, length = _loading_marker(run_dir, dict(decl.get("start") or {}))
    end = start + length
    columns = {str(k): str(v) for k, v in dict(decl.get("columns") or {}).items()}
    x_name = str(decl.get("x", "strain"))
    phase_column = str(decl.get("phase_column", "phase"))
    log = read_log(run_dir / LOG_FILE)
    missing = [c for c in ("Step", phase_column, *columns.values()) if c not in log.columns]
    if missing:
        raise StatsError(run_dir / LOG_FILE, f"thermo output lacks {', '.join(missing)}")
    loading = log[(log[phase_column] == decl.get("phase")) & log["Step"].between(start, end)]
    loading = loading.sort_values("Step", kind="stable")
    # x at every step (a boundary row's x is right, only its wall forces are doubled); the
    # rows are the others: a run's last row, not the next run's first at the same step
    x_rows = loading.drop_duplicates("Step", keep="last")
    x_source = columns.get(x_name)
    strain_steps = x_rows["Step"].to_numpy(dtype=np.float64)
    strain_values = x_rows[x_source].to_numpy(dtype=np.float64) if x_source is not None else None
    rows = loading[~loading[BOUNDARY_COLUMN].astype(bool)].drop_duplicates("Step", keep="last")
    curve = pd.DataFrame({"step": rows["Step"].to_numpy(dtype=np.int64)})
    for name, source in columns.items():
        curve[name] = rows[source].to_numpy(dtype=np.float64)

    dump_decl = decl.get("dump")
    if dump_decl:
        curve = curve.merge(
            _dump_series(run_dir, dict(dump_decl), start, end), on="step", how="outer", sort=True
        )
    if strain_values is not None and strain_steps.size:
        interpolated = np.interp(curve["step"].to_numpy(np.float64), strain_steps, strain_values)
        curve[x_name] = curve[x_name].where(curve[x_name].notna(), interpolated)
    scope = {**params, **{c: curve[c] for c in curve.columns}}
    for name, text in dict(decl.get("derived") or {}).items():
        try:
            curve[str(name)] = evaluate(str(text), scope)
        except ExpressionError as exc:
            raise StatsError(run_dir / STATEPOINT_FILE, f"curve.derived.{name}: {exc}") from None
        scope[str(name)] = curve[str(name)]
    if dump_decl and dump_decl.get("count"):
        count = str(dump_decl["count"])
        curve[count] = curve[count].astype("Int64")
    order = [str(c) for c in decl.get("order") or ()] or list(curve.columns)
    absent = [c for c in order if c not in curve.columns]
    if absent:
        raise StatsError(run_dir / STATEPOINT_FILE, f"curve.order names unknown columns {absent}")
    order += [c for c in curve.columns if c not in order]
    return curve[order].reset_index(drop=True)


def _dump_series(run_dir: Path, decl: dict[str, Any], start: int, end: int) -> pd.DataFrame:
    """Per dump frame between ``start`` and ``end``: the mean norm of the vector, the count."""
    file = run_dir / str(decl.get("file", ""))
    vector = [str(c) for c in decl.get("vector") or ()]
    mean_name = str(decl.get("mean_norm", "mean_norm"))
    count_name = str(decl.get("count", "count"))
    steps: list[int] = []
    means: list[float] = []
    counts: list[int] = []
    for timestep, frame in read_dump_local(file):
        if not start <= timestep <= end:
            continue
        absent = [c for c in vector if c not in frame.columns]
        if absent:
            raise StatsError(file, f"the dump has no column {absent[0]}")
        values = frame[vector].to_numpy(dtype=np.float64)
        magnitude = np.sqrt((values * values).sum(axis=1))
        steps.append(timestep)
        means.append(float(magnitude.mean()) if magnitude.size else math.nan)
        counts.append(int(magnitude.size))
    return pd.DataFrame(
        {
            "step": np.asarray(steps, dtype=np.int64),
            mean_name: np.asarray(means, dtype=np.float64),
            count_name: np.asarray(counts, dtype=np.int64),
        }
    ).drop_duplicates("step", keep="last")


def write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write a CSV atomically with the stage's fixed float format (NaN as empty)."""
    text = frame.to_csv(index=False, float_format=FLOAT_FORMAT, na_rep="", lineterminator="\n")
    write_text(path, text)


def write_text(path: Path, text: str) -> None:
    """Write a text file through a temporary file in the same directory, then rename."""
    write_text_atomic(path, text)


def write_curve(
    run_dir: str | Path, curve: pd.DataFrame | None = None, units: dict[str, str] | None = None
) -> Path:
    """Build (unless given) and write ``curve.csv`` into the run directory, its columns named
    with their ``units`` (default: from the run's declarations, :func:`curve_units`)."""
    run_dir = Path(run_dir)
    if curve is None:
        curve = build_curve(run_dir)
    path = run_dir / CURVE_FILE
    if units is None:
        units = curve_units(analysis_declarations(run_dir))
    write_csv(with_units(curve, units), path)
    return path


def read_curve(path: str | Path) -> pd.DataFrame:
    """A ``curve.csv`` back as a DataFrame (a run directory or the file itself), its columns
    by the bare names the template declares (``force``, as its measures' series name them;
    the file names them with their units, ``force_N``)."""
    path = Path(path)
    if path.is_dir():
        path = path / CURVE_FILE
    try:
        frame = pd.read_csv(path, dtype={"step": np.int64})
    except FileNotFoundError:
        raise StatsError(path, "missing; `cgscale report` writes it") from None
    try:
        units = curve_units(analysis_declarations(path.parent))
    except CgscaleError:  # a curve without its run directory: as written
        return frame
    return without_units(frame, units)
