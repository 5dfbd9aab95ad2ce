"""Signed statistics and the paper's question as a number: h_max(eps).

**Signed bias.** For a rule, measure and h, every sample's signed error is
e_i = (G_i - G_th) / G_th, G_th = lambda(h) x mean(G at h = 1). Its mean is the bias: whether
coarse graining moves the answer, and which way. (The folded mean |e_i| of ``errors.csv``
grows with the scatter between samples even without any bias: the spread of G_i grows like
N^-1/2 with the particle count N, which falls like h^-2 at a fixed domain.) Reported per
rule and h (``bias.csv``):

- the mean signed error with its 95 % t-interval over the samples (n - 1 degrees of freedom),
  and for n >= :data:`BOOTSTRAP_MIN` the percentile bootstrap interval beside it;
- the uncertainty of the h = 1 reference mean propagated into G_th (delta method: the
  relative standard error of the h = 1 mean), and the interval with both (Welch-Satterthwaite
  degrees of freedom);
- the standard deviation of G_i / G_th beside its expected growth from the h = 1 samples,
  sd_1 x sqrt(N_1 / N_h), N the mean particle count.

**h_max(eps).** The bias model e = a (h - 1), fitted by least squares through the origin
over every sample with h > 1: a = sum(e_i (h_i - 1)) / sum((h_i - 1)^2),
se(a) = sqrt(sum((e_i - a (h_i - 1))^2) / (n - 1) / sum((h_i - 1)^2)); h_max = 1 + eps / |a|
and the conservative h_max_lower = 1 + eps / (|a| + t(0.975, n - 1) se(a)), flagged
``extrapolated`` beyond the largest h tested. A linear bias in h - 1 is a first-order model:
the residuals per h (``hmax`` figure) show where it does not hold.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from cgscale.stats.campaign import CONFIDENCE, Settings, is_reference, reference_means
from cgscale.stats.precision import bootstrap_ci

#: The bootstrap interval of the bias is given from this many samples on.
BOOTSTRAP_MIN = 10
DEFAULT_TOLERANCE = 0.05

BIAS_COLUMNS = (
    "rule",
    "h",
    "n",
    "n_particles",
    "theory",
    "reference_rel_se",
    "bias",
    "bias_se",
    "bias_lo",
    "bias_hi",
    "bias_boot_lo",
    "bias_boot_hi",
    "bias_se_total",
    "bias_total_lo",
    "bias_total_hi",
    "ratio_sd",
    "ratio_sd_expected",
)
HMAX_COLUMNS = (
    "rule",
    "measure",
    "tolerance",
    "n",
    "slope",
    "slope_se",
    "h_max",
    "h_max_lower",
    "h_tested_max",
    "extrapolated",
)


def _t(df: float) -> float:
    return float(sps.t.ppf(0.5 + CONFIDENCE / 2.0, df)) if df >= 1 else math.nan


def signed_errors(samples: pd.DataFrame, settings: Settings) -> pd.Series:
    """e_i = (G_i - G_th) / G_th per sample (NaN where the rule has no h = 1 samples)."""
    means = reference_means(samples)
    th = np.array(
        [
            settings.measure.factor(r, h) * means[r] if r in means else math.nan
            for r, h in zip(samples["rule"], samples["h"], strict=True)
        ],
        dtype=np.float64,
    )
    return pd.Series((samples["gradient"].to_numpy(np.float64) - th) / th, index=samples.index)


def bias_table(samples: pd.DataFrame, settings: Settings) -> pd.DataFrame:
    """Per rule and h: the signed bias, its intervals and the spread of G_i / G_th."""
    e = signed_errors(samples, settings)
    means = reference_means(samples)
    rows: list[dict[str, Any]] = []
    for (rule, h), group in samples.groupby(["rule", "h"], sort=True):
        ref = samples[(samples["rule"] == rule) & samples["h"].map(is_reference).astype(bool)]
        values = e.loc[group.index].to_numpy(np.float64)
        values = values[np.isfinite(values)]
        n, n1 = values.size, len(ref)
        row: dict[str, Any] = dict.fromkeys(BIAS_COLUMNS, math.nan)
        row.update(rule=rule, h=float(h), n=n)
        row["n_particles"] = float(group["n_particles"].astype(float).mean())
        if rule in means:
            row["theory"] = settings.measure.factor(rule, float(h)) * means[rule]
        if n1 > 1:
            row["reference_rel_se"] = float(ref["gradient"].std(ddof=1) / math.sqrt(n1)) / abs(
                means[rule]
            )
        if n:
            bias = float(values.mean())
            row["bias"] = bias
        if n > 1:
            se = float(values.std(ddof=1) / math.sqrt(n))
            row.update(bias_se=se, bias_lo=bias - _t(n - 1) * se, bias_hi=bias + _t(n - 1) * se)
            if n >= BOOTSTRAP_MIN:
                row["bias_boot_lo"], row["bias_boot_hi"] = bootstrap_ci(values, rule, float(h), 0)
            ratio = 1.0 + values
            row["ratio_sd"] = float(ratio.std(ddof=1))
            if not is_reference(float(h)) and n1 > 1 and math.isfinite(row["reference_rel_se"]):
                v_h = se**2
                v_1 = (1.0 + bias) ** 2 * row["reference_rel_se"] ** 2
                total = math.sqrt(v_h + v_1)
                df = (v_h + v_1) ** 2 / (v_h**2 / (n - 1) + v_1**2 / (n1 - 1))
                row.update(
                    bias_se_total=total,
                    bias_total_lo=bias - _t(df) * total,
                    bias_total_hi=bias + _t(df) * total,
                )
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(BIAS_COLUMNS))
    # the expected spread: the h = 1 spread of G_i / G_th, grown like N^-1/2
    for _rule, group in frame.groupby("rule"):
        ref = group[group["h"].map(is_reference).astype(bool)]
        if ref.empty or not math.isfinite(ref["ratio_sd"].iloc[0]):
            continue
        sd1, n1 = ref["ratio_sd"].iloc[0], ref["n_particles"].iloc[0]
        frame.loc[group.index, "ratio_sd_expected"] = sd1 * np.sqrt(n1 / group["n_particles"])
    return frame


def h_max(samples: pd.DataFrame, settings: Settings, tolerance: float, rule: str) -> dict[str, Any]:
    """The bias model e = a (h - 1) of one rule, and h_max(eps) with its lower bound."""
    e = signed_errors(samples, settings)
    of_rule = samples["rule"] == rule
    above = of_rule & (samples["h"] > 1.0 + 1e-12) & e.notna()
    x = samples.loc[above, "h"].to_numpy(np.float64) - 1.0
    y = e[above].to_numpy(np.float64)
    out: dict[str, Any] = {
        "rule": rule,
        "measure": settings.measure.name,
        "tolerance": tolerance,
        "n": int(x.size),
        "slope": math.nan,
        "slope_se": math.nan,
        "h_max": math.nan,
        "h_max_lower": math.nan,
        "h_tested_max": float(x.max() + 1.0) if x.size else math.nan,
        "extrapolated": False,
    }
    sxx = float((x * x).sum())
    if x.size < 2 or sxx == 0:
        return out
    a = float((x * y).sum() / sxx)
    se = math.sqrt(float(((y - a * x) ** 2).sum()) / (x.size - 1) / sxx)
    out.update(slope=a, slope_se=se)
    out["h_max"] = math.inf if a == 0 else 1.0 + tolerance / abs(a)
    out["h_max_lower"] = 1.0 + tolerance / (abs(a) + _t(x.size - 1) * se)
    out["extrapolated"] = bool(out["h_max"] > out["h_tested_max"])
    return out


def residuals(samples: pd.DataFrame, settings: Settings, fit: dict[str, Any]) -> pd.DataFrame:
    """Mean residual e - a (h - 1) per h of the rule (the check of the linear model)."""
    e = signed_errors(samples, settings)
    rows = []
    of_rule = samples[samples["rule"] == fit["rule"]]
    for h, group in of_rule.groupby("h"):
        values = e.loc[group.index].dropna().to_numpy(np.float64)
        if not values.size or not math.isfinite(fit["slope"]):
            continue
        res = values - fit["slope"] * (float(h) - 1.0)
        se = float(res.std(ddof=1) / math.sqrt(res.size)) if res.size > 1 else math.nan
        rows.append({"h": float(h), "residual": float(res.mean()), "residual_se": se})
    return pd.DataFrame(rows, columns=["h", "residual", "residual_se"])


def hmax_markdown(frame: pd.DataFrame) -> str:
    """``hmax.md``: h_max(eps) per rule and measure."""
    lines = [
        "# h_max(eps): how far particles can be enlarged",
        "",
        "Bias model e = a (h - 1), least squares through the origin over every sample with "
        "h > 1; h_max = 1 + eps / |a|, h_max_lower = 1 + eps / (|a| + t(0.975, n - 1) se(a)). "
        "'extrapolated': beyond the largest h tested. A first-order model: see the residuals "
        "in fig_hmax.",
        "",
        "| measure | rule | eps | samples | slope a [1/h] | se(a) | h_max | h_max_lower | "
        "largest h tested |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in frame.itertuples(index=False):

        def fmt(v: float | None, spec: str = ".3f") -> str:
            if v is None or math.isnan(v):
                return "-"
            return "inf" if math.isinf(v) else f"{v:{spec}}"

        flag = " (extrapolated)" if r.extrapolated else ""
        lines.append(
            f"| {r.measure} | {r.rule} | {r.tolerance:g} | {r.n} | {fmt(r.slope, '+.4f')} | "
            f"{fmt(r.slope_se, '.4f')} | {fmt(r.h_max)}{flag} | {fmt(r.h_max_lower)} | "
            f"{fmt(r.h_tested_max, 'g')} |"
        )
    return "\n".join(lines) + "\n"
