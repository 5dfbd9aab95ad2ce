"""Paired comparison of a swept campaign's points on the same prepared samples (issue 21 item 4).

A sweep over a loading or numerics key whose preparation does not depend on it (the loading
rate; the loading's time step with preparation.timestep_fraction fixed) runs every point on
the same prepared samples (one state per (h, seed), cgscale.dispatch.prepared). The change
of the mean gradient between two points is then measured on pairs: for each h, with Y_i and
X_i the gradients of seed i at the point and at the reference, r = mean(Y) / mean(X) - 1,
its standard error by the delta method for a ratio of paired means,
se^2 = var(Y_i - (1 + r) X_i) / (n mean(X)^2), and a 95 % t-interval (n - 1 degrees of
freedom). The samples' own spread, which an unpaired comparison would carry, cancels.

Input: FOLDER/points/<point>/samples.csv (the `results/points/` of the campaign's report,
copied); the point's value is read from its directory name (`key=value_unit`). Writes
FOLDER/paired.csv and FOLDER/paired.md.

    python docs/results/paper/paired.py docs/results/paper/rate --reference "0.001 1/s" \
        --criterion rate
    python docs/results/paper/paired.py docs/results/paper/timestep --reference 0.05 \
        --criterion timestep
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd
from scipy import stats

#: the criteria of issue 21 item 4
RATE_MAX_CHANGE = 0.03
TIMESTEP_MAX_CHANGE = 0.01


def point_value(name: str) -> str:
    """``loading.axial_strain_rate=0.001_1_s`` -> ``0.001 1/s``."""
    value = name.split("=", 1)[1]
    number, _, unit = value.partition("_")
    return f"{number} {unit.replace('_', '/')}".strip()


def read_points(folder: Path) -> dict[str, pd.DataFrame]:
    points = {}
    for path in sorted((folder / "points").glob("*/samples.csv")):
        points[point_value(path.parent.name)] = pd.read_csv(path)
    if not points:
        raise SystemExit(f"{folder}/points/*/samples.csv: none found")
    return points


def paired_change(x: pd.Series, y: pd.Series) -> tuple[float, float, float, float]:
    """(r, se, lo, hi) of mean(y) / mean(x) - 1 over paired samples."""
    n = len(x)
    ratio = y.mean() / x.mean()
    resid = y - ratio * x
    se = math.sqrt(resid.var(ddof=1) / n) / x.mean() if n > 1 else float("nan")
    t = stats.t.ppf(0.975, n - 1) if n > 1 else float("nan")
    return ratio - 1.0, se, ratio - 1.0 - t * se, ratio - 1.0 + t * se


def compare(points: dict[str, pd.DataFrame], reference: str, column: str) -> pd.DataFrame:
    if reference not in points:
        raise SystemExit(f"--reference {reference!r}: the points are {', '.join(points)}")
    ref = points[reference]
    rows = []
    for value, df in points.items():
        merged = ref.merge(df, on=["h", "seed"], suffixes=("_ref", ""))
        for h, group in merged.groupby("h"):
            r, se, lo, hi = paired_change(group[f"{column}_ref"], group[column])
            rows.append(
                {
                    "point": value,
                    "reference": reference,
                    "h": h,
                    "n_pairs": len(group),
                    "same_preparation": bool(
                        (group["steps_preparation_ref"] == group["steps_preparation"]).all()
                        and (group["porosity_global_ref"] == group["porosity_global"]).all()
                    ),
                    "mean_gradient_N": group[column].mean(),
                    "mean_gradient_ref_N": group[f"{column}_ref"].mean(),
                    "change": r,
                    "change_se": se,
                    "change_lo": lo,
                    "change_hi": hi,
                    "window_transits_min": group["window_transits"].min()
                    if "window_transits" in group
                    else float("nan"),
                    "steps_loading_mean": group["steps_loading"].mean(),
                    "steps_preparation_mean": group["steps_preparation"].mean(),
                    "wall_s_mean": group["wall_s"].mean(),
                }
            )
        if value != reference and merged["h"].nunique() > 1:
            # every pair of every h, each as its own ratio (the mean of the per-pair changes):
            # the loading's dynamics are those of the system, not of the particles (plate
            # speed rate H and the packing's wave speed do not scale with h), so a rate or
            # time-step effect is one effect at every h, and the pairs of all h measure it
            each = merged[column] / merged[f"{column}_ref"] - 1.0
            n = len(each)
            se = each.std(ddof=1) / math.sqrt(n)
            t = stats.t.ppf(0.975, n - 1)
            rows.append(
                {
                    "point": value,
                    "reference": reference,
                    "h": "all",
                    "n_pairs": n,
                    "same_preparation": rows[-1]["same_preparation"],
                    "mean_gradient_N": float("nan"),
                    "mean_gradient_ref_N": float("nan"),
                    "change": each.mean(),
                    "change_se": se,
                    "change_lo": each.mean() - t * se,
                    "change_hi": each.mean() + t * se,
                    "window_transits_min": merged["window_transits"].min()
                    if "window_transits" in merged
                    else float("nan"),
                    "steps_loading_mean": float("nan"),
                    "steps_preparation_mean": float("nan"),
                    "wall_s_mean": float("nan"),
                }
            )
    return pd.DataFrame(rows)


def rate_criterion_met(change: float, lo: float, hi: float) -> bool:
    """Item 4's rate criterion: the change's interval includes 0 and it is at most 3 %."""
    return lo <= 0.0 <= hi and abs(change) <= RATE_MAX_CHANGE


def campaign_point(folder: Path) -> str:
    """The point a swept campaign file (the one ``*.yaml`` in ``folder``) runs unswept: its
    own value of the swept key, as :func:`point_value` names the points (``0.001 1/s``)."""
    import yaml

    (campaign,) = sorted(folder.glob("*.yaml"))
    raw = yaml.safe_load(campaign.read_text(encoding="utf-8"))
    (key,) = raw["sweep"]
    value: object = raw
    for part in key.split("."):
        value = value[part]  # type: ignore[index]
    return str(value)


def verdicts(table: pd.DataFrame, criterion: str) -> list[str]:
    """The criterion of item 4 per point and h, in words."""
    lines = []
    for _, row in table[table["point"] != table["reference"]].iterrows():
        inside = row["change_lo"] <= 0.0 <= row["change_hi"]
        if criterion == "rate":
            ok = rate_criterion_met(row["change"], row["change_lo"], row["change_hi"])
            lines.append(
                f"- h = {_h(row['h'])}: {row['point']} against {row['reference']}: "
                f"{row['change']:+.2%} [{row['change_lo']:+.2%}, {row['change_hi']:+.2%}] "
                f"({row['n_pairs']} pairs): "
                + ("the interval includes 0" if inside else "the interval excludes 0")
                + f", |change| {'<=' if abs(row['change']) <= RATE_MAX_CHANGE else '>'} 3 %: "
                + ("met" if ok else "NOT met")
            )
        else:
            ok = abs(row["change"]) <= TIMESTEP_MAX_CHANGE
            strict = max(abs(row["change_lo"]), abs(row["change_hi"])) <= TIMESTEP_MAX_CHANGE
            lines.append(
                f"- h = {_h(row['h'])}: {row['point']} against {row['reference']}: "
                f"{row['change']:+.2%} [{row['change_lo']:+.2%}, {row['change_hi']:+.2%}] "
                f"({row['n_pairs']} pairs): within 1 %: "
                + ("met" if ok else "NOT met")
                + (", the whole interval too" if strict else ", not the whole interval")
            )
    return lines


def _h(value: object) -> str:
    return str(value) if isinstance(value, str) else f"{value:g}"


def _num(value: float, spec: str) -> str:
    return "-" if value != value else format(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--reference", required=True, help="the point the others are compared to")
    parser.add_argument("--criterion", choices=["rate", "timestep"], required=True)
    parser.add_argument("--column", default="gradient_N")
    args = parser.parse_args()
    points = read_points(args.folder)
    table = compare(points, args.reference, args.column)
    table.to_csv(args.folder / "paired.csv", index=False, float_format="%.6g")
    header = (
        "| point | h | pairs | same preparation | mean G [N] | change against the reference "
        "[95 %] | fewest transits | loading steps | preparation steps | wall per run [s] |"
    )
    lines = [
        f"# Paired on the same prepared samples: {args.column} against {args.reference}",
        "",
        "Written by `docs/results/paper/paired.py` from `points/*/samples.csv`. Change:",
        "mean(G at the point) / mean(G at the reference) - 1 over the seeds of each h, 95 %",
        "t-interval of the paired ratio (delta method); h = all: the mean of every pair's own",
        "change over all h, with its t-interval (one rate or time-step effect at every h).",
        "",
        header,
        "|" + "---|" * (header.count("|") - 1),
    ]
    for _, row in table.iterrows():
        change = (
            "reference"
            if row["point"] == row["reference"]
            else f"{row['change']:+.2%} [{row['change_lo']:+.2%}, {row['change_hi']:+.2%}]"
        )
        lines.append(
            f"| {row['point']} | {_h(row['h'])} | {row['n_pairs']} | "
            f"{'yes' if row['same_preparation'] else 'NO'} | "
            f"{_num(row['mean_gradient_N'], '.4g')} | "
            f"{change} | {_num(row['window_transits_min'], '.1f')} | "
            f"{_num(row['steps_loading_mean'], '.0f')} | "
            f"{_num(row['steps_preparation_mean'], '.0f')} | {_num(row['wall_s_mean'], '.1f')} |"
        )
    lines += ["", "## The criterion (issue 21 item 4)", "", *verdicts(table, args.criterion), ""]
    (args.folder / "paired.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
