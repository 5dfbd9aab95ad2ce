"""Relative errors of the gradients (paper Eq. 36, Figs. 5-6): bootstrap CI and trend vs h.

See :mod:`cgscale.stats.campaign` for the reading of Eq. 36 and of the theory value.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from cgscale.stats.bias_model import t_quantile
from cgscale.stats.campaign import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    CONFIDENCE,
    ERROR_COLUMNS,
    TREND_COLUMNS,
    Settings,
    first_samples,
    is_reference,
    reference_means,
    theory,
)


def bootstrap_ci(values: np.ndarray, rule: str, h: float, n: int) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean (:func:`scipy.stats.bootstrap`);
    deterministic for (rule, h, n)."""
    values = np.asarray(values, dtype=np.float64)
    if values.size < 2:
        return math.nan, math.nan
    if np.ptp(values) == 0.0:  # every resample's mean is the value
        return float(values[0]), float(values[0])
    seq = np.random.SeedSequence(
        [BOOTSTRAP_SEED, zlib.crc32(rule.encode()), round(h * 1_000_000), n]
    )
    result = sps.bootstrap(
        (values,),
        np.mean,
        n_resamples=BOOTSTRAP_RESAMPLES,
        batch=BOOTSTRAP_RESAMPLES,
        vectorized=True,
        confidence_level=CONFIDENCE,
        method="percentile",
        rng=np.random.default_rng(seq),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def trend(points_h: np.ndarray, points_err: np.ndarray) -> dict[str, float]:
    """OLS of error against h with a t-interval on the slope."""
    nan = dict.fromkeys(
        ("slope", "slope_se", "slope_lo", "slope_hi", "intercept", "r2", "p_value"), math.nan
    )
    if points_h.size < 2 or np.unique(points_h).size < 2:
        return nan
    fit = sps.linregress(points_h, points_err)
    out = {
        "slope": float(fit.slope),
        "slope_se": math.nan,
        "slope_lo": math.nan,
        "slope_hi": math.nan,
        "intercept": float(fit.intercept),
        "r2": float(fit.rvalue**2),
        "p_value": math.nan,
    }
    dof = points_h.size - 2
    if dof >= 1:
        t = t_quantile(dof)
        out["slope_se"] = float(fit.stderr)
        out["slope_lo"] = float(fit.slope - t * fit.stderr)
        out["slope_hi"] = float(fit.slope + t * fit.stderr)
        out["p_value"] = float(fit.pvalue)
    return out


def error_tables(samples: pd.DataFrame, settings: Settings) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(errors, trends)``; ``samples`` must carry ``rel_error`` (:func:`with_errors`)."""
    means = reference_means(samples)
    rows: list[dict[str, Any]] = []
    trend_rows: list[dict[str, Any]] = []
    for rule in sorted(set(samples["rule"])):
        if rule not in means:
            continue
        of_rule = samples[samples["rule"] == rule]
        for n in settings.sample_counts:
            hs: list[np.ndarray] = []
            errs: list[np.ndarray] = []
            block: list[dict[str, Any]] = []
            for h in sorted(set(of_rule["h"])):
                first = first_samples(of_rule[of_rule["h"] == h], n)
                err = first["rel_error"].to_numpy(np.float64)
                th = theory(settings, means, rule, h)
                mean_g = float(first["gradient"].mean())
                lo, hi = bootstrap_ci(err, rule, h, n)
                block.append(
                    {
                        "rule": rule,
                        "h": h,
                        "n": n,
                        "n_used": len(first),
                        "reference": is_reference(h),
                        "theory": th,
                        "mean_gradient": mean_g,
                        "err_of_mean": abs(th - mean_g) / th,
                        "mean_err": float(err.mean()),
                        "var_err": float(err.var(ddof=1)) if err.size > 1 else math.nan,
                        "ci_lo": lo,
                        "ci_hi": hi,
                    }
                )
                if not is_reference(h):
                    hs.append(np.full(err.size, h))
                    errs.append(err)
            x = np.concatenate(hs) if hs else np.empty(0)
            y = np.concatenate(errs) if errs else np.empty(0)
            fit = trend(x, y)
            trend_rows.append(
                {
                    "rule": rule,
                    "n": n,
                    "n_points": int(x.size),
                    "n_scales": int(np.unique(x).size),
                    **fit,
                }
            )
            for row in block:
                row.update(
                    {
                        "trend_slope": fit["slope"],
                        "trend_slope_lo": fit["slope_lo"],
                        "trend_slope_hi": fit["slope_hi"],
                        "trend_intercept": fit["intercept"],
                        "trend_r2": fit["r2"],
                        "trend_points": int(x.size),
                    }
                )
            rows.extend(block)
    errors = pd.DataFrame(rows, columns=list(ERROR_COLUMNS))
    errors = errors.sort_values(["rule", "h", "n"], kind="stable").reset_index(drop=True)
    trends = pd.DataFrame(trend_rows, columns=list(TREND_COLUMNS))
    return errors, trends.sort_values(["rule", "n"], kind="stable").reset_index(drop=True)
