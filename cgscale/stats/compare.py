"""Rules as an axis: ``rules.csv`` / ``rules.md``, the error vs h of every rule in one table.

One row per rule and h of the campaign (a single-rule campaign gives one rule's rows):
lambda_F(h) of the rule for the force measure, the theory value, the mean gradient, the mean
relative error (Eq. 36 per sample, as Fig. 5) with its bootstrap 95 % interval, all for the
largest sample count n of ``analysis.sample_counts`` (the first n samples by seed, or all of
them where fewer exist: ``n_used``), and the planned runs that gave no sample (failed,
interrupted, pending, missing or unusable: ``n_excluded``, listed by run in ``rules.md``).
The numbers are those of ``table3.csv`` and ``errors.csv``; nothing is recomputed here.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from cgscale.stats.campaign import RunEntry, Settings, is_reference
from cgscale.stats.markdown import number_or_dash, table

RULES_COLUMNS = (
    "rule",
    "h",
    "factor",
    "lambda_F",
    "reference_mean",
    "theory",
    "n_planned",
    "n_samples",
    "n_excluded",
    "n",
    "n_used",
    "reference",
    "mean_gradient",
    "mean_err",
    "ci_lo",
    "ci_hi",
    "var_err",
    "err_of_mean",
)


def rules_table(
    table: pd.DataFrame, errors: pd.DataFrame, entries: list[RunEntry], settings: Settings
) -> pd.DataFrame:
    """Per rule and h, from Table 3 and the errors at the largest sample count."""
    n = max(settings.sample_counts)
    rows: list[dict[str, Any]] = []
    for r in table.to_dict("records"):
        rule, h = r["rule"], r["h"]
        planned = [e for e in entries if e.rule == rule and e.h == h]
        err = errors[(errors["rule"] == rule) & (errors["h"] == h) & (errors["n"] == n)]
        e = err.iloc[0].to_dict() if len(err) else {}
        rows.append(
            {
                "rule": rule,
                "h": h,
                "factor": r["factor"],
                "lambda_F": r["lambda_F"],
                "reference_mean": r["reference_mean"],
                "theory": r["theory"],
                "n_planned": len(planned),
                "n_samples": r["n_samples"],
                "n_excluded": sum(1 for p in planned if p.status != "done"),
                "n": n,
                "n_used": r[f"used_n{n}"],
                "reference": is_reference(h),
                "mean_gradient": r[f"mean_n{n}"],
                **{
                    k: float(e.get(k, math.nan))
                    for k in ("mean_err", "ci_lo", "ci_hi", "var_err", "err_of_mean")
                },
            }
        )
    frame = pd.DataFrame(rows, columns=list(RULES_COLUMNS))
    for column in ("n_planned", "n_samples", "n_excluded", "n", "n_used"):
        frame[column] = frame[column].astype("int64")
    return frame.sort_values(["rule", "h"], kind="stable").reset_index(drop=True)


_fmt = number_or_dash


def rules_markdown(rules: pd.DataFrame, entries: list[RunEntry], settings: Settings) -> str:
    """``rules.md``: the comparison table and the runs that gave no sample."""
    m = settings.measure
    n = max(settings.sample_counts)
    lines = [
        "# Error vs scale factor per scaling rule",
        "",
        f"Measure: {m.name} (quantity {m.quantity}, {m.convention}); theory = lambda_F(h) of "
        "the rule x its mean h = 1 gradient; mean relative error over the first "
        f"n = {n} samples by seed (all of them where fewer exist), bootstrap 95 % interval. "
        "At h = 1 the error is the scatter of the reference samples about their own mean.",
        "",
    ]
    head = [
        "rule",
        "h",
        "lambda_F",
        "theory",
        "samples",
        "mean gradient",
        "mean rel. error",
        "95 % CI",
        "excluded",
    ]
    rows = []
    for r in rules.to_dict("records"):
        ci = (
            f"[{_fmt(r['ci_lo'], '.4g')}, {_fmt(r['ci_hi'], '.4g')}]"
            if math.isfinite(r["ci_lo"])
            else "-"
        )
        theory = _fmt(r["theory"], ".4E") if math.isfinite(r["theory"]) else "no h = 1"
        cells = [
            r["rule"],
            f"{r['h']:g}",
            f"{r['lambda_F']:.6g} ({r['factor']})",
            theory,
            f"{r['n_used']} of {r['n_planned']}",
            _fmt(r["mean_gradient"], ".4E"),
            _fmt(r["mean_err"], ".4g"),
            ci,
            str(r["n_excluded"]) if r["n_excluded"] else "",
        ]
        rows.append(cells)
    lines += table(head, rows)
    excluded = [e for e in entries if e.status != "done"]
    if excluded:
        lines += ["", "Runs without a sample (left out of the comparison):", ""]
        for e in excluded:
            where = f"{e.rule}, h = {e.h:g}, seed {e.seed}"
            lines.append(f"- {where}: {e.run_id} {e.status}: {e.reason}")
    return "\n".join(lines) + "\n"
