"""Is the triaxial study quasi-static? Every measure at two loading rates, paired by sample.

    .venv/bin/python docs/results/triaxial3d/rate.py

Reads ``rate/points/<point>/measures/<measure>/samples.csv`` (the rate campaign's report,
`cgscale report runs/triaxial3d_rate`, copied without the run directories) and, for every
measure, compares the point at half the rate with the study's rate on the same samples
(the same seed at both rates: the same preparation, checked) by the paired ratio of
``docs/results/paper/paired.py``: per h, and pooled over every pair of every h. The
criterion of the 2D study (issue 21 item 4): the pooled change's 95 % interval includes 0
and the change is at most 3 %. Writes ``rate/paired.csv`` and ``rate/paired.md``.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd
from scipy import stats

from cgscale.stats.columns import value_column

HERE = Path(__file__).resolve().parent
FOLDER = HERE / "rate"


def _paired() -> object:
    spec = importlib.util.spec_from_file_location("paired", HERE.parent / "paper" / "paired.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    paired = _paired()
    reference = paired.campaign_point(FOLDER)  # the study's rate, 0.5 1/s
    points = sorted((FOLDER / "points").glob("*"))
    if not points:
        raise SystemExit(f"{FOLDER}/points: none")
    measures = sorted(p.name for p in (points[0] / "measures").iterdir() if p.is_dir())
    tables = []
    for measure in measures:
        frames = {
            paired.point_value(p.name): pd.read_csv(p / "measures" / measure / "samples.csv")
            for p in points
        }
        column = value_column(next(iter(frames.values())))
        table = paired.compare(frames, reference, column)
        # the measure's own 95 % interval of its mean over the seeds at the reference rate,
        # relative (per h; pooled: the narrowest h's): what the change is set against
        ref = frames[reference].groupby("h")[column]
        spread = {
            h: stats.t.ppf(0.975, len(g) - 1) * g.std(ddof=1) / (len(g) ** 0.5 * abs(g.mean()))
            for h, g in ref
        }
        table["own_half_width"] = [
            min(spread.values()) if h == "all" else spread[h] for h in table["h"]
        ]
        tables.append(table.assign(measure=measure))
    table = pd.concat(tables, ignore_index=True)
    table = table[table["point"] != table["reference"]]
    table.to_csv(FOLDER / "paired.csv", index=False, float_format="%.6g")
    lines = [
        f"# Every measure at half the rate, against {reference}, on the same samples",
        "",
        "Written by `docs/results/triaxial3d/rate.py` from `points/*/measures/*/samples.csv`.",
        "Change: mean(measure at the point) / mean(measure at the reference) - 1 over the",
        "seeds of each h, 95 % t-interval of the paired ratio; h = all: the mean of every",
        "pair's own change over all h (one rate effect at every h). Criterion (the 2D study's):",
        "the pooled interval includes 0 and the change is at most 3 %. Beside it, the measure's",
        f"own 95 % interval (half-width, relative) of its mean over the seeds at {reference} "
        "(pooled:",
        "the narrowest h's), and whether the change is smaller than that.",
        "",
        "| measure | point | h | pairs | same preparation | change [95 %] | own interval "
        "+- | change < own interval | criterion |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        met = paired.rate_criterion_met(row["change"], row["change_lo"], row["change_hi"])
        verdict = "met" if met else "NOT met"
        lines.append(
            f"| {row['measure']} | {row['point']} | {paired._h(row['h'])} | {row['n_pairs']} | "
            f"{'yes' if row['same_preparation'] else 'NO'} | {row['change']:+.2%} "
            f"[{row['change_lo']:+.2%}, {row['change_hi']:+.2%}] | "
            f"{row['own_half_width']:.2%} | "
            f"{'yes' if abs(row['change']) < row['own_half_width'] else 'no'} | "
            + (verdict if row["h"] == "all" else "-")
            + " |"
        )
    (FOLDER / "paired.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {FOLDER / 'paired.md'}, paired.csv")


if __name__ == "__main__":
    main()
