"""Beverloo's law at h = 1, fitted to the hopper_beverloo campaign (issue 23 item 3).

    .venv/bin/python docs/results/hopper/beverloo.py docs/results/hopper/beverloo

Reads FOLDER/points/<silo.orifice=...>/measures/{discharge_rate,bulk_density}/samples.csv
and FOLDER/points/<...>/curves.csv.gz (the campaign's ``results/points/``, copied: the
curves for each run's steadiness, its rate over the two halves of the window) and the
campaign file
(``campaigns/hopper_beverloo.yaml``: T, g and d), fits W = C rho_b sqrt(g) T (D - k d)^(3/2)
(``templates/hopper3d/derive.py``, ``beverloo_fit``) and writes FOLDER/beverloo.md,
FOLDER/beverloo.csv (each run: D, W, rho_b, the law's W, the residual) and
FOLDER/fig_beverloo.png / .svg (W / (rho_b sqrt(g) T) against D - k d on log axes, the
law's slope 3/2 through the fit).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from cgscale.deck.templates import load_template
from cgscale.spec.load import load_campaign
from cgscale.starter import campaigns_dir
from cgscale.stats.columns import without_gradient_units

CAMPAIGN = campaigns_dir() / "hopper_beverloo.yaml"
#: the campaign's analysis window (time since the opening, s)
WINDOW = tuple(float(v) for v in load_campaign(CAMPAIGN).analysis.strain_window)


def orifice_of(name: str) -> float:
    """``silo.orifice=0.05_m`` -> 0.05 (metres)."""
    value = name.split("=", 1)[1]
    number, _, unit = value.partition("_")
    if unit not in ("m", ""):
        raise SystemExit(f"{name}: the orifice's unit is {unit!r}, not m")
    return float(number)


#: a run's flow is steady when its rate over the window's two halves differs by at most this
STEADY = 0.05


def steadiness(curves: pd.DataFrame, window: tuple[float, float]) -> pd.DataFrame:
    """Per run, the discharge rate over each half of the window (least squares of the
    discharged mass against the time since the opening) and their ratio minus 1."""
    import numpy as np

    lo, hi = window
    mid = 0.5 * (lo + hi)
    rows = []
    for run_id, curve in curves.groupby("run_id"):
        t, m = curve["time_since_opening_s"], curve["discharged_mass_kg"]
        first = (t >= lo) & (t <= mid)
        second = (t >= mid) & (t <= hi)
        a = float(np.polyfit(t[first], m[first], 1)[0])
        b = float(np.polyfit(t[second], m[second], 1)[0])
        rows.append({"run_id": run_id, "rate_first_half": a, "rate_second_half": b})
    out = pd.DataFrame(rows)
    out["half_change"] = out.rate_second_half / out.rate_first_half - 1.0
    return out


def runs(folder: Path) -> pd.DataFrame:
    frames = []
    for point in sorted((folder / "points").glob("silo.orifice=*")):
        rate = without_gradient_units(
            pd.read_csv(point / "measures" / "discharge_rate" / "samples.csv"), "kg/s"
        )
        density = without_gradient_units(
            pd.read_csv(point / "measures" / "bulk_density" / "samples.csv"), "kg/m^3"
        )
        merged = rate[["run_id", "seed", "gradient"]].merge(
            density[["run_id", "gradient"]], on="run_id", suffixes=("", "_rho")
        )
        curves = pd.read_csv(point / "curves.csv.gz")
        merged = merged.merge(steadiness(curves, WINDOW), on="run_id", how="left")
        frames.append(
            merged.rename(columns={"gradient": "rate_kg_per_s", "gradient_rho": "rho_b"}).assign(
                orifice_m=orifice_of(point.name)
            )
        )
    if not frames:
        raise SystemExit(f"{folder}/points/silo.orifice=*: none found")
    return pd.concat(frames, ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    args = parser.parse_args()
    spec = load_campaign(CAMPAIGN)
    thickness, g = spec.silo.thickness, spec.gravity.g
    d = 2.0 * spec.particles.radius
    table = runs(args.folder)
    fit = load_template("hopper3d").functions["beverloo_fit"]
    out = fit(table.orifice_m, table.rate_kg_per_s, table.rho_b, g, thickness, d)
    table["law_kg_per_s"] = table.rate_kg_per_s - pd.Series(out["residuals"])
    table["residual_rel"] = out["residuals"] / table.law_kg_per_s
    table["band_kg_per_s"] = out["band"]
    table["prediction_kg_per_s"] = out["prediction"]
    table["in_prediction_band"] = (table.rate_kg_per_s - table.law_kg_per_s).abs() <= table[
        "prediction_kg_per_s"
    ]
    table.to_csv(args.folder / "beverloo.csv", index=False, float_format="%.6g")
    lines = [
        "# Beverloo's law at h = 1 (slot): W = C rho_b sqrt(g) T (D - k d)^(3/2)",
        "",
        f"Written by `docs/results/hopper/beverloo.py` from `points/*/measures/`: {out['n']} "
        f"runs, T = {thickness:g} m, g = {g:g} m/s^2, d = {d:g} m.",
        "",
        "| parameter | value | 95 % interval (t, n - 2 dof) |",
        "|---|---|---|",
        f"| C | {out['C']:.4f} | [{out['C_lo']:.4f}, {out['C_hi']:.4f}] |",
        f"| k | {out['k']:.3f} | [{out['k_lo']:.3f}, {out['k_hi']:.3f}] |",
        "",
        f"Residuals: sd {out['residual_sd']:.4g} kg/s; per D / d, the mean relative residual:",
        "",
        "| D / d | runs | W [kg/s] | law [kg/s] | mean residual | law's 95 % band +- | runs in "
        "the 95 % prediction band | rate, second half of the window / first - 1 (largest) "
        "| steady |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for orifice, group in table.groupby("orifice_m"):
        worst = group.half_change.abs().max()
        lines.append(
            f"| {orifice / d:.3g} | {len(group)} | {group.rate_kg_per_s.mean():.4g} "
            f"| {group.law_kg_per_s.mean():.4g} | {group.residual_rel.mean():+.1%} "
            f"| {group.band_kg_per_s.mean():.3g} "
            f"| {int(group.in_prediction_band.sum())} of {len(group)} (+- "
            f"{group.prediction_kg_per_s.mean():.3g}) "
            f"| {group.half_change.loc[group.half_change.abs().idxmax()]:+.1%} "
            f"| {'yes' if worst <= STEADY else 'NO'} |"
        )
    lines += [
        "",
        f"Steady: the rate over the window's second half within {STEADY:.0%} of the first's "
        f"(window [{WINDOW[0]:g}, {WINDOW[1]:g}] s after the opening) in every run of the width. "
        "Band: the fitted law's 95 % interval at the width (delta method through the covariance "
        "of C and k); prediction band: a run's, the band and the residual scatter together.",
    ]
    (args.folder / "beverloo.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    figure(table, out, thickness, g, d, args.folder / "fig_beverloo.png")


def figure(
    table: pd.DataFrame, out: dict, thickness: float, g: float, d: float, path: Path
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cgscale.stats.figures import _save_png_svg as save_png_svg

    x = table.orifice_m - out["k"] * d
    y = table.rate_kg_per_s / (table.rho_b * math.sqrt(g) * thickness)
    fig, ax = plt.subplots(figsize=(4.5, 3.5))
    ax.loglog(x, y, "o", label="runs")
    line = pd.Series(sorted(x))
    ax.loglog(line, out["C"] * line**1.5, "-", label=f"C = {out['C']:.3f}, k = {out['k']:.2f}")
    ax.set_xlabel("D - k d [m]")
    ax.set_ylabel("W / (rho_b sqrt(g) T) [m^1.5]")
    ax.legend(fontsize=8)
    save_png_svg(fig, path)
    plt.close(fig)


if __name__ == "__main__":
    main()
