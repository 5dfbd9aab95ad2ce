"""Set our paper-scale results beside the paper's Table 3 and Figures 5-6.

    .venv/bin/python docs/results/paper/compare.py RESULTS_DIR [--out docs/results/paper]

Reads our ``table3.csv`` and ``errors.csv`` (from ``cgscale report``) and the paper's Table 3
as transcribed in ``paper_table3.csv`` (its theory values and its 5/10/20-sample averages, the
2D force per unit thickness in PFC2D units). The paper gives per-h averages, not its samples,
so only the error of the mean, |G_theory - G_average| / G_theory, can be computed for it; we
show that reading for both, beside our mean of the per-sample errors (Fig. 5's quantity) and
their variance (Fig. 6's).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

HERE = Path(__file__).resolve().parent
COUNTS = (5, 10, 20)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    paper = pd.read_csv(HERE / "paper_table3.csv")
    for n in COUNTS:
        paper[f"paper_err_n{n}"] = (paper["theory"] - paper[f"avg{n}"]).abs() / paper["theory"]
    errors = pd.read_csv(args.results / "errors.csv")
    errors = errors[errors["rule"] == "exact"]
    rows = []
    for h in sorted(paper["h"]):
        row: dict[str, object] = {"h": h}
        p = paper[paper["h"] == h].iloc[0]
        for n in COUNTS:
            ours = errors[(errors["h"].round(6) == round(h, 6)) & (errors["n"] == n)]
            o = ours.iloc[0] if len(ours) else None
            row[f"paper err(mean) n={n}"] = p[f"paper_err_n{n}"]
            row[f"ours err(mean) n={n}"] = None if o is None else o["err_of_mean"]
            row[f"ours mean err n={n}"] = None if o is None else o["mean_err"]
            row[f"ours var err n={n}"] = None if o is None else o["var_err"]
            row[f"ours used n={n}"] = None if o is None else int(o["n_used"])
        rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(args.out / "comparison.csv", index=False, float_format="%.6g")

    def fmt(value: object) -> str:
        if value is None or (isinstance(value, float) and pd.isna(value)):
            return "-"
        return f"{100 * float(value):.2f} %"

    lines = [
        "| h | paper, error of the 20-sample mean | ours, error of the 20-sample mean | "
        "ours, mean of per-sample errors (Fig. 5) | ours, variance of per-sample errors "
        "(Fig. 6) | our samples |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        var = r["ours var err n=20"]
        var_text = "-" if var is None or pd.isna(var) else f"{float(var):.2e}"
        lines.append(
            f"| {r['h']:g} | {fmt(r['paper err(mean) n=20'])} | {fmt(r['ours err(mean) n=20'])}"
            f" | {fmt(r['ours mean err n=20'])} | {var_text} | {r['ours used n=20'] or '-'} |"
        )
    (args.out / "comparison.md").write_text("\n".join(lines) + "\n")

    fig, axes = plt.subplots(1, len(COUNTS), figsize=(12, 3.6), sharey=True)
    for ax, n in zip(axes, COUNTS, strict=True):
        p = paper[paper["h"] > 1]
        ax.plot(
            p["h"], 100 * p[f"paper_err_n{n}"], "s--", color="0.4", label="paper: error of mean"
        )
        ours = errors[(errors["n"] == n) & (errors["h"] > 1)].sort_values("h")
        ax.plot(ours["h"], 100 * ours["err_of_mean"], "o-", label="ours: error of mean")
        ax.errorbar(
            ours["h"],
            100 * ours["mean_err"],
            yerr=[
                100 * (ours["mean_err"] - ours["ci_lo"]),
                100 * (ours["ci_hi"] - ours["mean_err"]),
            ],
            fmt="^:",
            capsize=3,
            label="ours: mean per-sample error (95 % CI)",
        )
        ax.set_title(f"n = {n} samples")
        ax.set_xlabel("scale factor h")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("relative error of the gradient [%]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "fig_compare_error.png", dpi=110)
    print(f"wrote {args.out / 'comparison.md'}, comparison.csv, fig_compare_error.png")


if __name__ == "__main__":
    main()
