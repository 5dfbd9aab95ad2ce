"""Coarse graining through a slot: the rate against h per rule, beside Beverloo's prediction.

    .venv/bin/python docs/results/hopper/cg.py

Reads the two coarse-graining studies' reports in this folder, ``cg_narrow/`` (D / d = 10
at h = 1, ``campaigns/hopper_cg_narrow.yaml``) and ``cg_wide/`` (D / d = 20,
``campaigns/hopper_cg_wide.yaml``): their curves (``curves.csv.gz``: every run's discharged
mass against the time since the opening), ``samples.csv``, ``summary.json`` and
``state.csv`` (the clogged runs), and the h = 1 Beverloo fit's runs (``beverloo/beverloo.csv``).
Every run's discharge rate and bulk density are fitted again from its curve
(:class:`cgscale.stats.archive.Archive`), so the tables below come from the committed curves:

- per width, rule and h: the runs, the clogged ones, the mean rate, the signed bias of the
  mean rate against the h = 1 mean with its 95 % interval (the h = 1 reference's
  uncertainty counted: every rule's errors divide by the same h = 1 runs) and its
  half-width, the bias of the bulk density, and Beverloo's prediction of the bias:
  ((D - k h d) / (D - k d))^(3/2) - 1 with the k fitted at h = 1 (its interval from k's),
  times h^(-1/2) where the rule scales gravity by 1/h; and the same with the empty annulus
  along the slot's length too, times (T - k h d) / (T - k d): the rectangular orifice's
  form W ~ (T - k d) (D - k d)^(3/2), since this slot ends at the front and back walls
  (at h = 1 the factor is the same for every D, so the fit's C holds it);
- per width and rule: h_max(5 %) of the line e = a (h - 1) with its lower bound (the
  report's statistics); the chord's, 1 + (h_1 - 1) eps / |e(h_1)| from the smallest h_1 > 1
  tested (its range from e(h_1)'s interval): where |e| grows more slowly than h - 1, as
  here, the chord lies below the curve and its crossing bounds h_max from above; beside
  them Beverloo's, the h at which each prediction reaches -eps
  (gravity kept and the slot alone: (D / d - (1 - eps)^(2/3) (D / d - k)) / k);
- per width and h > 1: gravity's share, the exact laws' mean rate under g / h over the same
  laws' with g kept, beside Beverloo's h^(-1/2).

Writes ``cg.md``, ``cg.csv`` and ``fig_cg.png`` / ``.svg`` in this folder.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from cgscale.deck.templates import load_template
from cgscale.scaling.rules import get_rule
from cgscale.spec.load import load_campaign
from cgscale.starter import campaigns_dir
from cgscale.stats.archive import Archive
from cgscale.stats.bias import bias_table, h_max
from cgscale.stats.bias_model import ratio_of_means
from cgscale.stats.markdown import number_or_dash, table

HERE = Path(__file__).resolve().parent
#: (folder, its campaign file)
STUDIES = (("cg_narrow", "hopper_cg_narrow.yaml"), ("cg_wide", "hopper_cg_wide.yaml"))
TEMPLATE = "hopper3d"


def _campaign_values(read) -> float:
    """One value both studies' campaign files agree on (``read(spec)``)."""
    values = {read(load_campaign(campaigns_dir() / campaign)) for _, campaign in STUDIES}
    if len(values) != 1:
        raise SystemExit(f"the studies' campaigns differ: {sorted(values)}")
    return values.pop()


#: eps of h_max(eps): the campaigns' analysis.tolerance
EPS = _campaign_values(lambda spec: float(spec.analysis.tolerance))
RATE, DENSITY = "discharge_rate", "bulk_density"
#: the rule whose runs are the exact laws with g kept: with ``gravity.scaling: kept`` the
#: exact laws give hopper3d the parameters this rule does (``cgscale expand`` gives the two
#: the same run ids), so the exact laws' rate under g / h over this rule's is gravity's share
G_KEPT_TWIN = "liggghts_pfm"


def beverloo_k() -> dict[str, float]:
    """k (and its 95 % interval) of the h = 1 fit, refitted from ``beverloo/beverloo.csv``."""
    spec = load_campaign(campaigns_dir() / "hopper_beverloo.yaml")
    runs = pd.read_csv(HERE / "beverloo" / "beverloo.csv")
    fit = load_template(TEMPLATE).functions["beverloo_fit"]
    out = fit(
        runs.orifice_m,
        runs.rate_kg_per_s,
        runs.rho_b,
        spec.gravity.g,
        spec.silo.thickness,
        2.0 * spec.particles.radius,
    )
    return {"k": out["k"], "k_lo": out["k_lo"], "k_hi": out["k_hi"], "d": 2 * spec.particles.radius}


def gravity_exponent(rule: str, scaling: str) -> float:
    """The exponent of h in the rule's gravity, as the campaign applied it."""
    return float(get_rule(rule).exponent("gravity")) if scaling == "rule" else 0.0


def predicted_bias(
    ratio_d: float, k: float, h: float, g_exponent: float, ratio_t: float | None = None
) -> float:
    """Beverloo's signed bias of the rate at h: the slot D / d = ``ratio_d`` (exponent 3/2),
    gravity ~ h^g_exponent, and with ``ratio_t`` = T / d the walled slot's length too."""
    length = 1.0 if ratio_t is None else (ratio_t - k * h) / (ratio_t - k)
    if ratio_d - k * h <= 0 or length <= 0:
        return -1.0
    return ((ratio_d - k * h) / (ratio_d - k)) ** 1.5 * length * h ** (0.5 * g_exponent) - 1.0


def predicted_hmax(
    ratio_d: float, k: float, g_exponent: float, ratio_t: float | None = None
) -> float:
    """The h at which Beverloo's prediction reaches -EPS (bisection; prediction falls in h)."""
    lo, hi = 1.0, min(ratio_d, ratio_t or ratio_d) / k
    if predicted_bias(ratio_d, k, hi, g_exponent, ratio_t) > -EPS:
        return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if predicted_bias(ratio_d, k, mid, g_exponent, ratio_t) > -EPS:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def clogged(folder: Path) -> dict[tuple[str, float], int]:
    """Clogged runs per (rule, h): the mean of the 0/1 marker over the runs, times n."""
    state = pd.read_csv(folder / "state.csv")
    rows = state[state.quantity == "clogged"]
    return {(r.rule, float(r.h)): round(r.mean * r.n) for r in rows.itertuples()}


def study(folder: Path, campaign: str, beverloo: dict[str, float]) -> tuple[list, list]:
    spec = load_campaign(campaigns_dir() / campaign)
    ratio_d = spec.silo.orifice / beverloo["d"]
    ratio_t = spec.silo.thickness / beverloo["d"]
    archive = Archive.read(folder, TEMPLATE)
    rate_settings = archive.settings(RATE)
    rate = archive.measure_samples(rate_settings)
    bias = bias_table(rate, rate_settings).set_index(["rule", "h"])
    density_settings = archive.settings(DENSITY)
    density = bias_table(archive.measure_samples(density_settings), density_settings)
    density = density.set_index(["rule", "h"])
    stuck = clogged(folder)
    rows, fits = [], []
    for rule in sorted(set(rate.rule)):
        g_exp = gravity_exponent(rule, spec.gravity.scaling)
        for h in sorted(set(rate[rate.rule == rule].h)):
            b = bias.loc[(rule, h)]
            at = rate[(rate.rule == rule) & (rate.h == h)]
            reference = h == 1.0
            lo = b.bias_lo if reference else b.bias_total_lo
            hi = b.bias_hi if reference else b.bias_total_hi
            ks = ("k", "k_hi", "k_lo")
            pred = [predicted_bias(ratio_d, beverloo[k], h, g_exp) for k in ks]
            walls = [predicted_bias(ratio_d, beverloo[k], h, g_exp, ratio_t) for k in ks]
            rows.append(
                {
                    "orifice_over_d": ratio_d,
                    "rule": rule,
                    "gravity_exponent": g_exp,
                    "h": h,
                    "runs": len(at),
                    "clogged": stuck.get((rule, h), 0),
                    "mean_rate_kg_per_s": at.gradient.mean(),
                    "sd_rate_kg_per_s": at.gradient.std(ddof=1),
                    "bias": b.bias,
                    "bias_lo": lo,
                    "bias_hi": hi,
                    "half_width": 0.5 * (hi - lo),
                    "density_bias": density.loc[(rule, h)].bias,
                    "beverloo_bias": pred[0],
                    "beverloo_lo": pred[1],
                    "beverloo_hi": pred[2],
                    "walls_bias": walls[0],
                    "walls_lo": walls[1],
                    "walls_hi": walls[2],
                }
            )
        fit = h_max(rate, rate_settings, EPS, rule)
        first = min(h for h in set(rate[rate.rule == rule].h) if h > 1.0)
        chord = bias.loc[(rule, first)]
        fits.append(
            {
                "orifice_over_d": ratio_d,
                "rule": rule,
                "gravity_exponent": g_exp,
                "slope": fit["slope"],
                "slope_lo": min(fit["slope_lo"], fit["slope_boot_lo"]),
                "slope_hi": max(fit["slope_hi"], fit["slope_boot_hi"]),
                "h_max": fit["h_max"],
                "h_max_lower": fit["h_max_lower"],
                "extrapolated": fit["extrapolated"],
                "chord_h": first,
                "chord_h_max": 1.0 + (first - 1.0) * EPS / abs(chord.bias),
                "chord_h_max_lo": 1.0 + (first - 1.0) * EPS / abs(chord.bias_total_lo),
                "chord_h_max_hi": 1.0 + (first - 1.0) * EPS / abs(chord.bias_total_hi),
                "beverloo_h_max": predicted_hmax(ratio_d, beverloo["k"], g_exp),
                # h_max falls as k grows: the interval's ends from k's
                "beverloo_h_max_lo": predicted_hmax(ratio_d, beverloo["k_hi"], g_exp),
                "beverloo_h_max_hi": predicted_hmax(ratio_d, beverloo["k_lo"], g_exp),
                "walls_h_max": predicted_hmax(ratio_d, beverloo["k"], g_exp, ratio_t),
                "walls_h_max_lo": predicted_hmax(ratio_d, beverloo["k_hi"], g_exp, ratio_t),
                "walls_h_max_hi": predicted_hmax(ratio_d, beverloo["k_lo"], g_exp, ratio_t),
            }
        )
    return rows, fits


def gravity_share(frame: pd.DataFrame) -> list[dict[str, float]]:
    """Per width and h > 1: the mean rate of the rule that scales g by 1 / h over its twin's
    with g kept (:data:`G_KEPT_TWIN`), with a 95 % interval (delta method for a ratio of
    two independent means, t with Welch's degrees of freedom), beside Beverloo's h^(-1/2)."""
    out = []
    scaled = frame[(frame.gravity_exponent == -1) & (frame.h > 1.0)]
    for r in scaled.itertuples():
        twin = frame[
            (frame.orifice_over_d == r.orifice_over_d)
            & (frame.rule == G_KEPT_TWIN)
            & (frame.h == r.h)
        ].iloc[0]
        ratio = ratio_of_means(
            *((x.mean_rate_kg_per_s, x.sd_rate_kg_per_s, x.runs) for x in (r, twin))
        )
        out.append(
            {
                "orifice_over_d": r.orifice_over_d,
                "rule": r.rule,
                "h": r.h,
                "ratio": ratio.ratio,
                "lo": ratio.lo,
                "hi": ratio.hi,
                "sqrt_g": r.h ** (0.5 * r.gravity_exponent),
            }
        )
    return out


def main() -> None:
    beverloo = beverloo_k()
    rows, fits = [], []
    for folder, campaign in STUDIES:
        r, f = study(HERE / folder, campaign, beverloo)
        rows += r
        fits += f
    frame = pd.DataFrame(rows)
    slot_length = _campaign_values(lambda spec: spec.silo.thickness / beverloo["d"])
    frame.to_csv(HERE / "cg.csv", index=False, float_format="%.6g")
    f = number_or_dash
    lines = [
        "# Coarse graining through a slot: the discharge rate against h",
        "",
        "Written by `docs/results/hopper/cg.py` from `cg_narrow/` and `cg_wide/` (each run's "
        "rate refitted from its curve) and `beverloo/beverloo.csv` (k refitted: "
        f"{beverloo['k']:.3f} [{beverloo['k_lo']:.3f}, {beverloo['k_hi']:.3f}]). Bias: the "
        "mean rate at h over the h = 1 mean, minus 1; 95 % interval with the h = 1 "
        "reference's uncertainty (at h = 1: the reference's own). Beverloo: "
        "((D - k h d) / (D - k d))^(3/2) h^(g/2) - 1, g the exponent of h in the gravity the "
        "rule gave the runs; in brackets its range over k's interval; walled: times "
        "(T - k h d) / (T - k d), the empty annulus along the slot's length, which ends at "
        f"the front and back walls (T = {slot_length:g} d at h = 1). Density: the bias of the "
        "bulk density "
        "at the opening.",
        "",
    ]
    head = ["D / d", "rule", "g ~ h^", "h", "runs (clogged)", "rate [kg/s] mean +- sd"]
    head += ["bias [95 %]", "+- half-width", "density bias", "Beverloo", "Beverloo, walled"]
    lines += table(
        head,
        [
            [
                f"{r.orifice_over_d:.3g}",
                r.rule,
                f"{r.gravity_exponent:g}",
                f"{r.h:g}",
                f"{r.runs} ({r.clogged})",
                f"{r.mean_rate_kg_per_s:.4g} +- {f(r.sd_rate_kg_per_s, '.2g')}",
                f"{f(r.bias, '+.1%')} [{f(r.bias_lo, '+.1%')}, {f(r.bias_hi, '+.1%')}]",
                f(r.half_width, ".1%"),
                f(r.density_bias, "+.1%"),
                f"{r.beverloo_bias:+.1%} [{r.beverloo_lo:+.1%}, {r.beverloo_hi:+.1%}]",
                f"{r.walls_bias:+.1%} [{r.walls_lo:+.1%}, {r.walls_hi:+.1%}]",
            ]
            for r in frame.itertuples()
        ],
    )
    lines += [
        "",
        f"h_max({EPS:.0%}) of the line e = a (h - 1) fitted to every sample with h > 1 (the "
        "report's statistics: slope interval the wider of the delta method's and the "
        "bootstrap's, the reference counted; lower bound from it); the chord's from the "
        "smallest h tested, which bounds it from above where |e| grows more slowly than "
        "h - 1 (as here: the report's lack-of-fit tests reject the line in most rows of "
        "`cg_*/hmax.md`); beside them Beverloo's from k and its interval:",
        "",
    ]
    head = ["D / d", "rule", "g ~ h^", "slope a [95 %]", "h_max", "at least"]
    head += ["chord's h_max [95 %]", "Beverloo h_max", "Beverloo, walled"]
    lines += table(
        head,
        [
            [
                f"{r['orifice_over_d']:.3g}",
                r["rule"],
                f"{r['gravity_exponent']:g}",
                f"{r['slope']:+.4f} [{r['slope_lo']:+.4f}, {r['slope_hi']:+.4f}]",
                f(r["h_max"], ".2f") + (" (extrapolated)" if r["extrapolated"] else ""),
                f(r["h_max_lower"], ".2f"),
                f"{r['chord_h_max']:.2f} [{r['chord_h_max_lo']:.2f}, {r['chord_h_max_hi']:.2f}] "
                f"(h = {r['chord_h']:g})",
                f"{r['beverloo_h_max']:.2f} [{r['beverloo_h_max_lo']:.2f}, "
                f"{r['beverloo_h_max_hi']:.2f}]",
                f"{r['walls_h_max']:.2f} [{r['walls_h_max_lo']:.2f}, {r['walls_h_max_hi']:.2f}]",
            ]
            for r in fits
        ],
    )
    lines += [
        "",
        "Gravity's share: the mean rate of the rule that scales g by 1 / h over that of "
        f"`{G_KEPT_TWIN}`, the same laws with g kept (95 % interval: delta method for a ratio "
        "of two independent means, Welch's t; clogged runs counted), beside Beverloo's "
        "sqrt(g) factor:",
        "",
    ]
    lines += table(
        ["D / d", "rule", "h", f"rate / {G_KEPT_TWIN}'s [95 %]", "h^(-1/2)"],
        [
            [
                f"{r['orifice_over_d']:.3g}",
                r["rule"],
                f"{r['h']:g}",
                f"{r['ratio']:.3f} [{r['lo']:.3f}, {r['hi']:.3f}]",
                f"{r['sqrt_g']:.3f}",
            ]
            for r in gravity_share(frame)
        ],
    )
    (HERE / "cg.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    figure(frame, HERE / "fig_cg.png")


def figure(frame: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cgscale.stats.figures import _save_png_svg as save_png_svg

    widths = sorted(set(frame.orifice_over_d))
    fig, axes = plt.subplots(1, len(widths), figsize=(5.0 * len(widths), 3.8), sharey=True)
    for ax, width in zip(list(axes) if len(widths) > 1 else [axes], widths, strict=True):
        at = frame[frame.orifice_over_d == width]
        for i, (rule, group) in enumerate(at.groupby("rule")):
            shift = (i - 1.5) * 0.03
            ax.errorbar(
                group.h + shift,
                group.bias,
                yerr=[group.bias - group.bias_lo, group.bias_hi - group.bias],
                fmt="o",
                capsize=2,
                label=rule,
            )
        for g_exp, style in ((0.0, "-"), (-1.0, "--")):
            kept = at[at.gravity_exponent == g_exp].drop_duplicates("h").sort_values("h")
            if kept.empty:
                continue
            label = "Beverloo, g kept" if g_exp == 0 else "Beverloo, g / h"
            ax.plot(kept.h, kept.beverloo_bias, style, color="0.3", label=label)
            ax.fill_between(kept.h, kept.beverloo_lo, kept.beverloo_hi, color="0.85")
            ax.plot(kept.h, kept.walls_bias, style, color="0.6", label=f"{label}, walled")
        ax.axhspan(-EPS, EPS, color="0.93", zorder=0)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_title(f"D / d = {width:.3g} at h = 1")
        ax.set_xlabel("h")
    (axes[0] if len(widths) > 1 else axes).set_ylabel("signed bias of the mean rate")
    (axes[-1] if len(widths) > 1 else axes).legend(fontsize=7)
    fig.tight_layout()
    save_png_svg(fig, path)
    plt.close(fig)


if __name__ == "__main__":
    main()
