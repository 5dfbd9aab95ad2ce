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
over every sample with h > 1: a = sum(e_i (h_i - 1)) / sum((h_i - 1)^2), h_max = 1 + eps / |a|,
and the conservative h_max_lower = 1 + eps / B, B the largest |a| the 95 % intervals of a
allow; flagged ``extrapolated`` beyond the largest h tested. The intervals count the shared
h = 1 reference (delta method and a bootstrap over h = 1 and h > 1 samples, or a cluster
bootstrap where studies share packings); beside the line, the step model (one bias for every
h > 1) and a lack-of-fit test of each against the per-h means: see
:mod:`cgscale.stats.bias_model`. The residuals per h (``hmax`` figure) show where the line
does not hold.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

import numpy as np
import pandas as pd

from cgscale.stats.bias_model import MODEL_COLUMNS, Study, fit_models, slope_bound, t_quantile
from cgscale.stats.campaign import Settings, is_reference, reference_means
from cgscale.stats.markdown import number_or_dash, table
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
    *MODEL_COLUMNS,
    "h_max",
    "h_max_lower",
    "h_tested_max",
    "extrapolated",
)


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
            t = t_quantile(n - 1)
            row.update(bias_se=se, bias_lo=bias - t * se, bias_hi=bias + t * se)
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
                    bias_total_lo=bias - t_quantile(df) * total,
                    bias_total_hi=bias + t_quantile(df) * total,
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


def h_max(
    samples: pd.DataFrame,
    settings: Settings,
    tolerance: float,
    rule: str,
    *,
    reference: str | None = None,
    cluster: str | None = None,
    bootstrap: bool = True,
) -> dict[str, Any]:
    """The bias models of one rule (:mod:`cgscale.stats.bias_model`), and h_max(eps) of the
    line with its lower bound from the wider of its two intervals.

    ``reference`` names a column whose groups each divide by their own h = 1 mean (pooled
    replicates); ``cluster`` a column of shared packings (seeds) to resample whole;
    ``bootstrap=False`` gives the delta method's interval alone.
    """
    of_rule = samples[samples["rule"] == rule]
    factor = np.array(
        [settings.measure.factor(rule, float(h)) for h in of_rule["h"]], dtype=np.float64
    )
    study = Study.of(of_rule, factor, reference=reference, cluster=cluster)
    seed = zlib.crc32(f"{rule}/{settings.measure.name}".encode())
    return study_h_max(
        study, rule, settings.measure.name, tolerance, seed=seed, bootstrap=bootstrap
    )


def study_h_max(
    study: Study,
    rule: str,
    measure: str,
    tolerance: float,
    *,
    seed: int = 0,
    bootstrap: bool = True,
) -> dict[str, Any]:
    """:func:`h_max` of a :class:`~cgscale.stats.bias_model.Study` (:data:`HMAX_COLUMNS`)."""
    above = study.h[study.above]
    out: dict[str, Any] = dict.fromkeys(HMAX_COLUMNS, math.nan)
    out.update(
        rule=rule,
        measure=measure,
        tolerance=tolerance,
        h_tested_max=float(above.max()) if above.size else math.nan,
        extrapolated=False,
    )
    out.update(fit_models(study, seed=seed, bootstrap=bootstrap))
    a = out["slope"]
    if not math.isfinite(a):
        return out
    out["h_max"] = math.inf if a == 0 else 1.0 + tolerance / abs(a)
    out["h_max_lower"] = 1.0 + tolerance / slope_bound(out)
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
    """``hmax.md``: h_max(eps) per rule and measure, the line's intervals and the step model."""
    f = number_or_dash
    lines = [
        "# h_max(eps): how far particles can be enlarged",
        "",
        "Bias model e = a (h - 1), least squares through the origin over every sample with "
        "h > 1; h_max = 1 + eps / |a|. The interval of a counts the uncertainty of the h = 1 "
        "mean every error divides by (column 'interval'): the delta method (se(a), t-interval "
        "with Welch-Satterthwaite degrees of freedom) and a percentile bootstrap that resamples "
        "the h = 1 and h > 1 samples together; h_max_lower = 1 + eps / B with B the largest "
        "|a| of the wider interval. se(a) without the reference (errors taken as independent) "
        "is shown for comparison only. 'extrapolated': beyond the largest h tested.",
        "",
    ]
    head = ["measure", "rule", "eps", "samples h > 1 (h = 1)", "slope a [1/h]", "se(a)"]
    head += ["95 % delta", "95 % bootstrap", "se(a) independent", "h_max", "h_max_lower"]
    head += ["largest h tested", "interval"]
    rows = [
        [
            r.measure,
            r.rule,
            f"{r.tolerance:g}",
            f"{r.n} ({r.n_reference})",
            f(r.slope, "+.4f"),
            f(r.slope_se, ".4f"),
            f"[{f(r.slope_lo, '+.4f')}, {f(r.slope_hi, '+.4f')}]",
            f"[{f(r.slope_boot_lo, '+.4f')}, {f(r.slope_boot_hi, '+.4f')}]",
            f(r.slope_se_independent, ".4f"),
            _hmax_number(r.h_max) + (" (extrapolated)" if r.extrapolated else ""),
            _hmax_number(r.h_max_lower),
            f(r.h_tested_max, "g"),
            r.interval_method,
        ]
        for r in frame.itertuples(index=False)
    ]
    lines += table(head, rows)
    lines += [
        "",
        "## Is a line the right model?",
        "",
        "Beside the line, the step model e = b for every h > 1 (one bias whatever h), and a "
        "lack-of-fit test of each against the per-h means of e (generalised least squares with "
        "the h = 1 mean's share of every level's covariance, Welch's correction for spreads "
        "estimated per level). A "
        "small p says the model misses the per-h means; both models have one parameter, so "
        "the one with the smaller misfit is the one the data favour. h_max keeps the line's "
        "definition.",
        "",
    ]
    head = ["measure", "rule", "line: lack-of-fit p", "step b", "step 95 % delta"]
    head += ["step 95 % bootstrap", "step: lack-of-fit p", "favoured"]
    rows = [
        [
            r.measure,
            r.rule,
            f(r.line_lack_of_fit_p, ".3f"),
            f(r.step_bias, "+.4f"),
            f"[{f(r.step_bias_lo, '+.4f')}, {f(r.step_bias_hi, '+.4f')}]",
            f"[{f(r.step_boot_lo, '+.4f')}, {f(r.step_boot_hi, '+.4f')}]",
            f(r.step_lack_of_fit_p, ".3f"),
            favoured_text(r._asdict()),
        ]
        for r in frame.itertuples(index=False)
    ]
    lines += table(head, rows)
    return "\n".join(lines) + "\n"


def _hmax_number(value: float | None) -> str:
    if value is not None and math.isinf(value):
        return "inf"
    return number_or_dash(value, ".3f")


def favoured_text(fit: dict[str, Any]) -> str:
    """Which model the data favour, in words (``-`` where there is no test)."""
    p_line, p_step = fit.get("line_lack_of_fit_p"), fit.get("step_lack_of_fit_p")
    model = fit.get("favoured_model") or ""
    if not model or p_line is None or not math.isfinite(p_line):
        return "-"
    other = "step" if model == "line" else "line"
    p_model = p_line if model == "line" else p_step
    p_other = p_step if model == "line" else p_line
    if p_model < 0.05:
        return f"neither fits (p < 0.05); {model} misses less"
    if p_other >= 0.05:
        return f"{model}, {other} not rejected either"
    return f"{model} ({other} rejected, p = {p_other:.3f})"
