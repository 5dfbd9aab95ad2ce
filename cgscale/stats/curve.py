"""One run's loading curve (``curve.csv``) and the gradient of its average contact force.

The curve of a run is built from its parsed outputs only:

- the thermo rows of the loading phase (``phase == 3``, from the ``loading_start`` step to
  ``loading_start + n_load``), the ``boundary`` row dropped (LIGGGHTS doubles the wall forces
  on it): axial strain, the four wall stresses, the number of contacts and the deck's mean
  normal contact force ``fn_mean`` (3D) and ``fn_2d`` (per unit thickness). The deck's mean
  is weighted by the centre distance (it is sum(f d) / sum(d) from per-atom stresses), within
  about 0.5 % of the arithmetic mean;
- the contact dump (``contacts.dump``, every dump interval from the ``loading_start`` step):
  the exact arithmetic mean of |f_n| over the contacts of each frame (``fn_mean_exact``,
  ``fn_2d_exact`` = over the thickness t) and their number. The strain of a dump frame is the
  thermo strain at the same step (interpolated in the step if the steps do not coincide); the
  boundary row's strain is used for this, since only its wall *forces* are wrong.

**Which series the gradient uses.** The paper's measure is the average contact force, i.e.
the arithmetic mean of the normal force magnitudes. The gradient is therefore fitted to the
exact dump series (``series = "dump"``). The thermo series has about five times as many
points, but its centre-distance weighting makes it a different estimator whose offset from
the arithmetic mean depends on the packing: 0.1-1.1 % in the smoke and tiny runs, of either
sign from sample to sample, and drifting along the curve (which moves the slope by a few
tenths of a percent). That is a random, sample-dependent error of the order of the 2-3 %
effect being measured. The thermo gradient is still reported beside it as a cross-check
(``gradient_thermo``), and it is used instead when the strain window holds fewer than
:data:`MIN_POINTS` dump frames (a coarse ``output.dump_strain_interval``); the ``series``
column says which one was used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cgscale.fileio import write_text_atomic
from cgscale.parse import read_log
from cgscale.parse.dump import read_dump_local
from cgscale.parse.log import BOUNDARY_COLUMN, iter_markers
from cgscale.stats.errors import StatsError

CURVE_FILE = "curve.csv"
LOG_FILE = "log.liggghts"
SCREEN_FILE = "screen.txt"
DUMP_FILE = "contacts.dump"
STATEPOINT_FILE = "statepoint.json"

#: The loading phase's value of the deck's ``phase`` thermo column.
LOADING_PHASE = 3
#: The normal force components in the contact dump (``compute pair/gran/local id
#: force_normal delta``: c_pgl[1..3] are the ids and the periodic flag).
FORCE_COLUMNS = ("c_pgl[4]", "c_pgl[5]", "c_pgl[6]")
#: Thermo columns copied into the curve, and their names there.
THERMO_COLUMNS = {
    "eps": "strain",
    "fn_mean": "fn_mean",
    "fn_2d": "fn_2d",
    "s_left": "s_left",
    "s_right": "s_right",
    "s_top": "s_top",
    "s_bot": "s_bot",
    "nc": "n_contacts",
}
#: Every column of ``curve.csv``, in order.
CURVE_COLUMNS = (
    "step",
    "strain",
    "fn_mean",
    "fn_2d",
    "s_left",
    "s_right",
    "s_top",
    "s_bot",
    "n_contacts",
    "fn_mean_exact",
    "fn_2d_exact",
    "n_contacts_exact",
)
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
    """The slope, in newtons (or N/m per unit thickness) per unit strain."""
    stderr: float
    """Its standard error, sqrt(s^2 / Sxx) with s^2 the residual variance (n - 2 dof)."""
    r2: float
    intercept: float
    n_points: int
    series: str
    """``"dump"`` (exact arithmetic mean) or ``"thermo"`` (the deck's weighted mean)."""


def least_squares(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """``(slope, intercept, standard error of the slope, R^2)`` of y = a + b x."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = x.size
    if n < 2:
        return math.nan, math.nan, math.nan, math.nan
    xm, ym = x.mean(), y.mean()
    sxx = float(((x - xm) ** 2).sum())
    if sxx == 0.0:
        return math.nan, math.nan, math.nan, math.nan
    slope = float(((x - xm) * (y - ym)).sum() / sxx)
    intercept = float(ym - slope * xm)
    resid = y - (intercept + slope * x)
    sse = float((resid**2).sum())
    syy = float(((y - ym) ** 2).sum())
    se = math.sqrt(sse / (n - 2) / sxx) if n > 2 else math.nan
    r2 = 1.0 - sse / syy if syy > 0 else math.nan
    return slope, intercept, se, r2


def force_columns(plane: bool) -> tuple[str, str]:
    """The curve's (exact dump, thermo) columns of a force measure: 3D or per thickness."""
    return ("fn_2d_exact", "fn_2d") if plane else ("fn_mean_exact", "fn_mean")


def fit_gradient(
    curve: pd.DataFrame,
    window: tuple[float, float],
    *,
    plane: bool = False,
    series: str = "dump",
    where: str | Path = "curve",
) -> Gradient:
    """The gradient of the average contact force vs axial strain over ``window``.

    ``series="dump"`` fits the exact arithmetic mean (falling back to the thermo series when
    the window holds fewer than :data:`MIN_POINTS` dump frames); ``series="thermo"`` fits
    the deck's weighted mean. ``plane`` selects the force per unit thickness.

    Raises
    ------
    StatsError
        Neither series has :data:`MIN_POINTS` points in the window.
    """
    if series not in ("dump", "thermo"):
        raise StatsError(where, f"unknown force series {series!r}; valid: dump, thermo")
    exact, thermo = force_columns(plane)
    lo, hi = window
    inside = (curve["strain"] >= lo - WINDOW_TOLERANCE) & (curve["strain"] <= hi + WINDOW_TOLERANCE)
    order = [(exact, "dump"), (thermo, "thermo")] if series == "dump" else [(thermo, "thermo")]
    for column, name in order:
        rows = curve.loc[inside & curve[column].notna() & curve["strain"].notna()]
        if len(rows) >= MIN_POINTS:
            slope, intercept, se, r2 = least_squares(
                rows["strain"].to_numpy(), rows[column].to_numpy()
            )
            if math.isfinite(slope):
                return Gradient(slope, se, r2, intercept, len(rows), name)
    raise StatsError(
        where,
        f"fewer than {MIN_POINTS} points of the average contact force in the strain window "
        f"[{lo:g}, {hi:g}]; widen analysis.strain_window or lower output.dump_strain_interval",
    )


def _loading_marker(run_dir: Path) -> tuple[int, int]:
    for name in (LOG_FILE, SCREEN_FILE):
        path = run_dir / name
        if not path.is_file():
            continue
        for marker in iter_markers(path):
            if marker.event == "loading_start":
                try:
                    return int(marker.fields["step"]), int(marker.fields["n_load"])
                except (KeyError, ValueError):
                    raise StatsError(
                        path, f"line {marker.line}: malformed loading_start marker"
                    ) from None
    raise StatsError(run_dir, "no 'CGSCALE loading_start' marker: the loading never started")


def _thickness(run_dir: Path) -> float:
    import json

    path = run_dir / STATEPOINT_FILE
    try:
        record: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        t = float(record["statepoint"]["parameters"]["thickness"])
    except FileNotFoundError:
        raise StatsError(path, "missing: not a rendered run directory") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StatsError(path, f"no statepoint.parameters.thickness ({exc})") from None
    if not t > 0:
        raise StatsError(path, f"statepoint.parameters.thickness must be > 0, got {t}")
    return t


def build_curve(run_dir: str | Path) -> pd.DataFrame:
    """The loading curve of one finished run (the columns of :data:`CURVE_COLUMNS`).

    One row per step that has a thermo row or a dump frame, sorted by step; the thermo
    columns are NaN at a dump-only step (the loading start, whose thermo row is the dropped
    boundary row) and the ``*_exact`` columns are NaN where there is no dump frame.
    """
    run_dir = Path(run_dir)
    start, n_load = _loading_marker(run_dir)
    end = start + n_load
    thickness = _thickness(run_dir)
    log = read_log(run_dir / LOG_FILE)
    missing = [c for c in ("Step", "phase", *THERMO_COLUMNS) if c not in log.columns]
    if missing:
        raise StatsError(run_dir / LOG_FILE, f"thermo output lacks {', '.join(missing)}")
    loading = log[(log["phase"] == LOADING_PHASE) & log["Step"].between(start, end)]
    loading = loading.sort_values("Step", kind="stable").drop_duplicates("Step", keep="last")
    strain_steps = loading["Step"].to_numpy(dtype=np.float64)
    strain_values = loading["eps"].to_numpy(dtype=np.float64)
    rows = loading[~loading[BOUNDARY_COLUMN].astype(bool)]
    thermo = pd.DataFrame({"step": rows["Step"].to_numpy(dtype=np.int64)})
    for source, name in THERMO_COLUMNS.items():
        thermo[name] = rows[source].to_numpy(dtype=np.float64)

    steps: list[int] = []
    means: list[float] = []
    counts: list[int] = []
    for timestep, frame in read_dump_local(run_dir / DUMP_FILE):
        if not start <= timestep <= end:
            continue
        absent = [c for c in FORCE_COLUMNS if c not in frame.columns]
        if absent:
            raise StatsError(run_dir / DUMP_FILE, f"the dump has no column {absent[0]}")
        forces = frame[list(FORCE_COLUMNS)].to_numpy(dtype=np.float64)
        magnitude = np.sqrt((forces * forces).sum(axis=1))
        steps.append(timestep)
        means.append(float(magnitude.mean()) if magnitude.size else math.nan)
        counts.append(int(magnitude.size))
    dump = pd.DataFrame(
        {
            "step": np.asarray(steps, dtype=np.int64),
            "fn_mean_exact": np.asarray(means, dtype=np.float64),
            "n_contacts_exact": np.asarray(counts, dtype=np.int64),
        }
    ).drop_duplicates("step", keep="last")
    dump["fn_2d_exact"] = dump["fn_mean_exact"] / thickness

    curve = thermo.merge(dump, on="step", how="outer", sort=True)
    if strain_steps.size:
        interpolated = np.interp(curve["step"].to_numpy(np.float64), strain_steps, strain_values)
        curve["strain"] = curve["strain"].where(curve["strain"].notna(), interpolated)
    curve["n_contacts_exact"] = curve["n_contacts_exact"].astype("Int64")
    return curve[list(CURVE_COLUMNS)].reset_index(drop=True)


def write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write a CSV atomically with the stage's fixed float format (NaN as empty)."""
    text = frame.to_csv(index=False, float_format=FLOAT_FORMAT, na_rep="", lineterminator="\n")
    write_text(path, text)


def write_text(path: Path, text: str) -> None:
    """Write a text file through a temporary file in the same directory, then rename."""
    write_text_atomic(path, text)


def write_curve(run_dir: str | Path, curve: pd.DataFrame | None = None) -> Path:
    """Build (unless given) and write ``curve.csv`` into the run directory."""
    run_dir = Path(run_dir)
    if curve is None:
        curve = build_curve(run_dir)
    path = run_dir / CURVE_FILE
    write_csv(curve, path)
    return path


def read_curve(path: str | Path) -> pd.DataFrame:
    """A ``curve.csv`` back as a DataFrame (a run directory or the file itself)."""
    path = Path(path)
    if path.is_dir():
        path = path / CURVE_FILE
    try:
        return pd.read_csv(path, dtype={"step": np.int64})
    except FileNotFoundError:
        raise StatsError(path, "missing; `cgscale report` writes it") from None
