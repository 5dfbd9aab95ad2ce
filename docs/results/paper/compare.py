"""Set our paper-scale results beside the paper's Table 3 and Figures 5-6.

    .venv/bin/python docs/results/paper/compare.py RESULTS_DIR [--out docs/results/paper]

Reads our ``errors.csv`` and ``bias.csv`` (from ``cgscale report``) and the paper's Table 3
as transcribed in ``paper_table3.csv`` (its theory values and its 5/10/20-sample averages, the
2D force per unit thickness in PFC2D units). Like for like: the paper gives per-h averages of
5, 10 and 20 samples, not its samples, so the quantity both can give is the error of the
n-sample mean, |G_average - G_theory| / G_theory; that is also what the paper's Fig. 5 plots
(its values lie below Table 3's per-sample spread, which a mean of per-sample |errors| never
does). Beside it: our signed bias of the 20-sample mean with its 95 % t-interval (the h = 1
reference's uncertainty propagated) and the spread of G_i / G_th beside its N^-1/2 growth.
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
        theory = paper["theory_N_per_m"]
        paper[f"paper_err_n{n}"] = (theory - paper[f"avg{n}_N_per_m"]).abs() / theory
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

    bias = pd.read_csv(args.results / "bias.csv")
    bias = bias[bias["rule"] == "exact"]
    lines = [
        "| h | paper: error of the mean, n = 5 / 10 / 20 | ours: error of the mean, "
        "n = 5 / 10 / 20 | ours: signed bias of the 20-sample mean [95 % CI] | ours: sd of "
        "G_i / G_th (N^-1/2 law) |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        b = bias[bias["h"].round(6) == round(float(r["h"]), 6)]
        if len(b) and float(r["h"]) != 1.0:
            x = b.iloc[0]
            lo, hi = x["bias_total_lo"], x["bias_total_hi"]
            signed = f"{100 * x['bias']:+.2f} % [{100 * lo:+.2f}, {100 * hi:+.2f}]"
            spread = f"{x['ratio_sd']:.4f} ({x['ratio_sd_expected']:.4f})"
        else:
            signed, spread = "(reference)", "-"
            if len(b):
                spread = f"{b.iloc[0]['ratio_sd']:.4f}"
        paper_text = " / ".join(fmt(r[f"paper err(mean) n={n}"]) for n in COUNTS)
        ours_text = " / ".join(fmt(r[f"ours err(mean) n={n}"]) for n in COUNTS)
        lines.append(f"| {r['h']:g} | {paper_text} | {ours_text} | {signed} | {spread} |")
    (args.out / "comparison.md").write_text("\n".join(lines) + "\n")

    fig, axes = plt.subplots(1, len(COUNTS), figsize=(12, 3.6), sharey=True)
    for ax, n in zip(axes, COUNTS, strict=True):
        p = paper[paper["h"] > 1]
        ax.plot(
            p["h"], 100 * p[f"paper_err_n{n}"], "s--", color="0.4", label="paper: error of mean"
        )
        ours = errors[(errors["n"] == n) & (errors["h"] > 1)].sort_values("h")
        ax.plot(ours["h"], 100 * ours["err_of_mean"], "o-", label="ours: error of mean")
        ax.axhline(0.0, color="0.7", lw=0.8)
        ax.set_title(f"n = {n} samples")
        ax.set_xlabel("scale factor h [-]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("error of the n-sample mean gradient [%]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "fig_compare_error.png", dpi=110)
    print(f"wrote {args.out / 'comparison.md'}, comparison.csv, fig_compare_error.png")


if __name__ == "__main__":
    main()
