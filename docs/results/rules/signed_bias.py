"""The signed bias of every measure per rule and h, from the committed tables alone.

    python docs/results/rules/signed_bias.py docs/results/rules/hooke

prints a Markdown table: for each measure, rule and h > 1, the mean over the samples of
e_i = (G_i - G_theory) / G_theory with its 95 % t-interval (G_theory from table3.csv:
lambda(h) x the mean h = 1 value of the same rule). A signed bias says whether coarse graining
moves the answer, and which way; the folded mean |e_i| of errors.csv grows with the scatter
between samples even when there is no bias.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pandas as pd
from scipy import stats

from cgscale.stats.columns import without_gradient_units


def signed_bias(results: Path) -> pd.DataFrame:
    rows = []
    summary = json.loads((results / "summary.json").read_text(encoding="utf-8"))
    for folder in sorted((results / "measures").iterdir()):
        # tables of either spelling (gradient_N, or gradient before the units) by bare names
        unit = summary["measures"][folder.name]["unit"]
        samples = without_gradient_units(pd.read_csv(folder / "samples.csv"), unit)
        table = without_gradient_units(pd.read_csv(folder / "table3.csv"), unit)
        level = "system" if set(table["lambda_F"]) == {1.0} else "particle"
        theory = {(r.rule, r.h): r.theory for r in table.itertuples()}
        for (rule, h), group in samples.groupby(["rule", "h"]):
            if h == 1:
                continue
            e = (group["gradient"] - theory[(rule, h)]) / theory[(rule, h)]
            n = len(e)
            half = stats.t.ppf(0.975, n - 1) * e.std(ddof=1) / math.sqrt(n) if n > 1 else math.nan
            rows.append(
                {
                    "measure": folder.name,
                    "level": level,
                    "rule": rule,
                    "h": h,
                    "n": n,
                    "bias": e.mean(),
                    "lo": e.mean() - half,
                    "hi": e.mean() + half,
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    frame = signed_bias(Path(sys.argv[1]))
    print("| measure | level | rule | h | n | signed bias [95 % t-interval] |")
    print("|---|---|---|---|---|---|")
    for r in frame.itertuples():
        print(
            f"| {r.measure} | {r.level} | {r.rule} | {r.h:g} | {r.n} | "
            f"{r.bias:+.3f} [{r.lo:+.3f}, {r.hi:+.3f}] |"
        )
    system = frame[frame["level"] == "system"]
    print()
    print("| rule | h | mean abs(signed bias) of the system-level measures |")
    print("|---|---|---|")
    summary = system.assign(abs_bias=system["bias"].abs()).groupby(["rule", "h"])["abs_bias"]
    for (rule, h), value in summary.mean().items():
        print(f"| {rule} | {h:g} | {value:.3f} |")


if __name__ == "__main__":
    main()
