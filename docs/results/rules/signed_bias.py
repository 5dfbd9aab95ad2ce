"""The signed bias of every measure per rule and h, from the committed tables alone.

    python docs/results/rules/signed_bias.py docs/results/rules/hooke

prints a Markdown table: for each measure, rule and h > 1, the mean over the samples of
e_i = (G_i - G_theory) / G_theory (G_theory: lambda(h) x the mean h = 1 value of the same
rule) with its 95 % interval that counts the uncertainty of that h = 1 mean (every e_i of a
rule divides by it), as the report's ``measures/<name>/bias.csv`` holds it, and beside it
the t-interval of the h samples alone, which does not. A signed bias says whether coarse
graining moves the answer, and which way; the folded mean |e_i| of errors.csv grows with the
scatter between samples even when there is no bias.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd


def signed_bias(results: Path) -> pd.DataFrame:
    rows = []
    for folder in sorted((results / "measures").iterdir()):
        bias = pd.read_csv(folder / "bias.csv")
        theory = next(c for c in bias.columns if c.startswith("theory"))
        level = "system" if bias.groupby("rule")[theory].nunique().max() == 1 else "particle"
        for r in bias[bias["h"] != 1].itertuples():
            rows.append(
                {
                    "measure": folder.name,
                    "level": level,
                    "rule": r.rule,
                    "h": r.h,
                    "n": r.n,
                    "bias": r.bias,
                    "lo": r.bias_total_lo,
                    "hi": r.bias_total_hi,
                    "lo_alone": r.bias_lo,
                    "hi_alone": r.bias_hi,
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    frame = signed_bias(Path(sys.argv[1]))
    print(
        "| measure | level | rule | h | n | signed bias [95 %, with the h = 1 reference] | "
        "[t-interval of the h samples alone] |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in frame.itertuples():
        print(
            f"| {r.measure} | {r.level} | {r.rule} | {r.h:g} | {r.n} | "
            f"{r.bias:+.3f} [{r.lo:+.3f}, {r.hi:+.3f}] | [{r.lo_alone:+.3f}, {r.hi_alone:+.3f}] |"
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
