"""Signed bias and h_max(eps), recomputed independently with numpy and scipy."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from cgscale.stats.bias import bias_table, h_max, residuals, signed_errors
from cgscale.stats.bias_model import ratio_of_means, slope_range
from cgscale.stats.campaign import Measure, Settings


def _settings(level: str = "system", tolerance: float = 0.05) -> Settings:
    measure = Measure("m", "stress", level=level, mode="coarse_grain")
    return Settings((0.0, 0.005), (5,), ("exact",), (1.0, 2.0, 3.0), measure, None, tolerance)


def _samples(seed: int = 3, n: int = 12, slope: float = -0.04) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for h, particles in ((1.0, 800), (2.0, 200), (3.0, 90)):
        for s in range(n):
            g = 100.0 * (1 + slope * (h - 1)) * (1 + rng.normal(0, 0.03 * h))
            rows.append(
                {
                    "run_id": f"{h}-{s}",
                    "rule": "exact",
                    "h": h,
                    "seed": s,
                    "gradient": g,
                    "n_particles": particles,
                }
            )
    return pd.DataFrame(rows)


def test_signed_bias_and_intervals_match_scipy() -> None:
    samples, settings = _samples(), _settings()
    table = bias_table(samples, settings).set_index("h")
    ref = samples[samples.h == 1]["gradient"]
    for h in (2.0, 3.0):
        g = samples[samples.h == h]["gradient"].to_numpy()
        e = (g - ref.mean()) / ref.mean()  # system level: lambda = 1
        row = table.loc[h]
        assert row["bias"] == pytest.approx(e.mean(), rel=1e-12)
        lo, hi = stats.t.interval(0.95, len(e) - 1, loc=e.mean(), scale=stats.sem(e))
        assert (row["bias_lo"], row["bias_hi"]) == pytest.approx((lo, hi), rel=1e-10)
        assert row["bias_boot_lo"] < e.mean() < row["bias_boot_hi"]  # n = 12 >= 10
        assert row["reference_rel_se"] == pytest.approx(stats.sem(ref) / ref.mean())
        total = math.sqrt(stats.sem(e) ** 2 + (1 + e.mean()) ** 2 * row["reference_rel_se"] ** 2)
        assert row["bias_se_total"] == pytest.approx(total)
        assert row["bias_total_hi"] - row["bias_total_lo"] > hi - lo
        assert row["ratio_sd"] == pytest.approx(np.std(1 + e, ddof=1))
    sd1 = table.loc[1.0, "ratio_sd"]
    assert table.loc[3.0, "ratio_sd_expected"] == pytest.approx(sd1 * math.sqrt(800 / 90))


def test_particle_level_theory_uses_the_rule_factor() -> None:
    """A contact force (particle level) has theory h^2 x G_1 under exact: a run whose
    gradient is exactly 4 x the h = 1 mean at h = 2 has no bias; a system-level measure of
    the same numbers is off by +300 %."""
    samples = _samples()
    ref = samples[samples.h == 1]["gradient"].mean()
    samples.loc[samples.h == 2, "gradient"] = 4.0 * ref
    force = Measure("f", "contact_force", level="particle", mode="coarse_grain")
    particle = Settings((0.0, 0.005), (5,), ("exact",), (1.0, 2.0), force)
    e = signed_errors(samples, particle)
    assert e[samples.h == 2].abs().max() < 1e-12
    assert signed_errors(samples, _settings())[samples.h == 2].mean() == pytest.approx(3.0)


def test_h_max_matches_a_fit_through_the_origin() -> None:
    samples, settings = _samples(slope=-0.04), _settings(tolerance=0.05)
    fit = h_max(samples, settings, 0.05, "exact")
    ref = samples[samples.h == 1]["gradient"]
    above = samples[samples.h > 1]
    x = above["h"].to_numpy() - 1
    y = (above["gradient"].to_numpy() - ref.mean()) / ref.mean()
    a = float(np.linalg.lstsq(x[:, None], y, rcond=None)[0][0])
    se_resid = math.sqrt(((y - a * x) ** 2).sum() / (len(x) - 1) / (x**2).sum())
    # the delta method by hand: d a / d G_1 = -sum x (1 + e) / (sum x^2 G_1)
    se_ref = abs((x * (1 + y)).sum() / (x**2).sum()) * stats.sem(ref) / ref.mean()
    assert fit["slope"] == pytest.approx(a, rel=1e-12)
    assert fit["slope_se_independent"] == pytest.approx(se_resid, rel=1e-12)
    assert fit["slope_se"] == pytest.approx(math.hypot(se_resid, se_ref), rel=1e-12)
    v_res, v_ref = se_resid**2, se_ref**2
    dof = (v_res + v_ref) ** 2 / (v_res**2 / (len(x) - 1) + v_ref**2 / (len(ref) - 1))
    t = stats.t.ppf(0.975, dof)
    assert fit["slope_dof"] == pytest.approx(dof)
    assert (fit["slope_lo"], fit["slope_hi"]) == pytest.approx(
        (a - t * fit["slope_se"], a + t * fit["slope_se"])
    )
    assert fit["slope_boot_lo"] < a < fit["slope_boot_hi"]
    bound = max(abs(fit[k]) for k in ("slope_lo", "slope_hi", "slope_boot_lo", "slope_boot_hi"))
    assert fit["h_max"] == pytest.approx(1 + 0.05 / abs(a))
    assert fit["h_max_lower"] == pytest.approx(1 + 0.05 / bound)
    assert fit["h_max_lower"] <= 1 + 0.05 / (abs(a) + 1.96 * fit["slope_se"])
    assert fit["h_max_lower"] < fit["h_max"]
    assert fit["n"] == len(x) and fit["n_reference"] == len(ref) and fit["h_tested_max"] == 3.0
    assert fit["extrapolated"] == (fit["h_max"] > 3.0)
    assert "bootstrap" in fit["interval_method"]
    res = residuals(samples, settings, fit).set_index("h")
    assert res.loc[2.0, "residual"] == pytest.approx((y[x == 1] - a).mean())
    # the step model: one bias for every h > 1, with the reference in its interval too
    assert fit["step_bias"] == pytest.approx(y.mean())
    step_ref = (1 + y).mean() * stats.sem(ref) / ref.mean()
    assert fit["step_bias_se"] == pytest.approx(math.hypot(stats.sem(y), step_ref))


def _paper_like(rng: np.random.Generator, slope: float, n: int = 20) -> pd.DataFrame:
    """A study shaped like the paper's: 9 scale factors, n seeds each, a spread growing with
    h, every error against one noisy h = 1 mean."""
    rows = []
    for h in (1.0, 2.0, 2.2, 2.42, 2.662, 2.9282, 3.221, 3.543, 4.0):
        sd = 0.05 + 0.02 * (h - 1)
        values = 100.0 * (1 + slope * (h - 1)) * (1 + rng.normal(0.0, sd, n))
        rows += [
            {"rule": "exact", "h": h, "seed": s, "gradient": v, "n_particles": 100}
            for s, v in enumerate(values)
        ]
    return pd.DataFrame(rows)


def _paper_settings() -> Settings:
    measure = Measure("m", "stress", level="system", mode="coarse_grain")
    return Settings((0.0, 0.005), (5,), ("exact",), (1.0,), measure, None, 0.05)


def test_the_slope_interval_covers_the_true_slope_with_a_shared_noisy_reference() -> None:
    """200 synthetic studies with a known slope: the reported 95 % interval (delta method
    with the reference) covers it in 93-97 % of them, the wider interval h_max_lower uses in
    at least as many, the bootstrap's near 95 %; the independent-errors interval, which
    ignores that every error divides by the same h = 1 mean, in far fewer."""
    rng = np.random.default_rng(20261217)
    true, settings = -0.02, _paper_settings()
    covered = dict.fromkeys(("delta", "wider", "bootstrap", "independent"), 0)
    repeats = 200
    for _ in range(repeats):
        fit = h_max(_paper_like(rng, true), settings, 0.05, "exact")
        a = fit["slope"]
        covered["delta"] += fit["slope_lo"] <= true <= fit["slope_hi"]
        covered["bootstrap"] += fit["slope_boot_lo"] <= true <= fit["slope_boot_hi"]
        lo, hi = slope_range(fit)
        covered["wider"] += lo <= true <= hi
        t = stats.t.ppf(0.975, fit["n"] - 1)
        covered["independent"] += abs(a - true) <= t * fit["slope_se_independent"]
    share = {k: v / repeats for k, v in covered.items()}
    assert 0.93 <= share["delta"] <= 0.97, share
    assert share["wider"] >= share["delta"], share
    assert 0.90 <= share["bootstrap"] <= 0.97, share
    assert share["independent"] < 0.85, share


def test_lack_of_fit_is_welchs_anova_for_the_step_and_calibrated_for_the_line() -> None:
    """Without reference uncertainty the step model's test is Welch's heteroscedastic ANOVA
    (scipy's f_oneway, equal_var=False) of the per-h errors; under a true line (reference
    noise included) the line's p falls below 0.05 in about 5 % of studies."""
    rng = np.random.default_rng(7)
    samples = _paper_like(rng, -0.03)
    samples.loc[samples.h == 1, "gradient"] = 100.0  # a reference without spread
    fit = h_max(samples, _paper_settings(), 0.05, "exact")
    e = samples["gradient"] / 100.0 - 1.0
    groups = [e[samples.h == h].to_numpy() for h in sorted(set(samples.h)) if h > 1]
    welch = stats.f_oneway(*groups, equal_var=False)
    assert fit["step_lack_of_fit_p"] == pytest.approx(welch.pvalue, rel=1e-9)
    assert fit["step_lack_of_fit_p"] < 0.05  # a slope of -3 % per unit h is not a step
    assert fit["favoured_model"] == "line"
    # exact per-h means on the line: no lack of fit at all
    exact = samples.copy()
    for h in set(exact.h):
        at = exact.h == h
        exact.loc[at, "gradient"] += 100.0 * (1 - 0.03 * (h - 1)) - exact.loc[at, "gradient"].mean()
    exact.loc[exact.h == 1, "gradient"] = 100.0
    assert h_max(exact, _paper_settings(), 0.05, "exact")["line_lack_of_fit_p"] == pytest.approx(
        1.0
    )
    rejected = 0
    for _ in range(300):
        fit = h_max(_paper_like(rng, -0.02), _paper_settings(), 0.05, "exact", bootstrap=False)
        rejected += fit["line_lack_of_fit_p"] < 0.05
    assert 0.02 <= rejected / 300 <= 0.09


def test_replicates_on_shared_packings_are_pooled_by_a_cluster_bootstrap() -> None:
    """Two replicates that are the same packings twice (the second a copy of the first)
    carry no more information than one: the cluster bootstrap by seed gives the single
    study's interval, while resampling the samples as if independent narrows it by about
    sqrt(2). Each replicate is divided by its own h = 1 mean."""
    rng = np.random.default_rng(11)
    one = _paper_like(rng, -0.02)
    both = pd.concat(
        [one.assign(replicate="a"), one.assign(replicate="b", gradient=one.gradient * 1.5)],
        ignore_index=True,
    )
    settings = _paper_settings()
    single = h_max(one, settings, 0.05, "exact", cluster="seed")
    pooled = h_max(both, settings, 0.05, "exact", reference="replicate", cluster="seed")
    naive = h_max(both, settings, 0.05, "exact", reference="replicate")
    assert pooled["slope"] == pytest.approx(single["slope"], rel=1e-12)
    assert "cluster bootstrap by seed" in pooled["interval_method"]
    width = pooled["slope_boot_hi"] - pooled["slope_boot_lo"]
    assert width == pytest.approx(single["slope_boot_hi"] - single["slope_boot_lo"], rel=0.1)
    narrow = naive["slope_boot_hi"] - naive["slope_boot_lo"]
    assert narrow < width / 1.25
    assert pooled["h_max_lower"] < naive["h_max_lower"]


def test_h_max_is_flagged_beyond_the_tested_range() -> None:
    samples = _samples(slope=-0.002, seed=5)
    samples["gradient"] = np.where(samples.h == 1, 100.0, 100.0 * (1 - 0.002 * (samples.h - 1)))
    samples.loc[samples.index[::3], "gradient"] += 0.01  # a little scatter
    fit = h_max(samples, _settings(), 0.05, "exact")
    assert fit["h_max"] > 3.0 and fit["extrapolated"] is True


def test_a_swept_report_pools_its_points_by_seed(tmp_path) -> None:
    """The top of a swept report: every point's samples in one fit, each against its own
    point's h = 1 mean, resampled by seed (the points share their seeds)."""
    from cgscale.stats.sweep import _pooled_hmax

    rng = np.random.default_rng(3)
    summaries, frames = [], []
    for k, friction in enumerate((0.3, 0.6)):
        folder = tmp_path / f"p{k}"
        (folder / "measures" / "m").mkdir(parents=True)
        samples = _paper_like(rng, -0.02).assign(gradient=lambda f, k=k: f.gradient * (1 + k))
        samples.rename(columns={"gradient": "gradient_Pa"}).to_csv(
            folder / "measures" / "m" / "samples.csv", index=False
        )
        table = pd.DataFrame({"rule": "exact", "h": sorted(set(samples.h)), "lambda_F": 1.0})
        table.to_csv(folder / "measures" / "m" / "table3.csv", index=False)
        pd.DataFrame({"tolerance": [0.05]}).to_csv(folder / "hmax.csv", index=False)
        summaries.append(({"material.friction": friction}, None, folder))
        frames.append(samples.assign(point=str(k)))
    pooled = _pooled_hmax(summaries)
    assert pooled is not None and len(pooled) == 1
    row = pooled.iloc[0]
    direct = h_max(
        pd.concat(frames, ignore_index=True),
        _paper_settings(),
        0.05,
        "exact",
        reference="point",
        cluster="seed",
    )
    assert row["slope"] == pytest.approx(direct["slope"], rel=1e-12)
    assert row["interval_method"] == "delta method + cluster bootstrap by seed"
    assert row["n"] == 2 * 160 and row["n_reference"] == 2 * 20
    assert _pooled_hmax(summaries[:1]) is None


def test_ratio_of_means_by_the_delta_method_with_welch_dof() -> None:
    """Two samples of 5, each with a relative standard error 0.1 / sqrt(5): the ratio's
    relative se is sqrt(2 x 0.002), Welch-Satterthwaite gives 8 dof (t 2.306)."""
    linear = ratio_of_means((10.0, 1.0, 5), (5.0, 0.5, 5))
    half = 2.306004135 * math.sqrt(0.004)
    assert linear.ratio == pytest.approx(2.0)
    assert linear.dof == pytest.approx(8.0)
    assert (linear.lo, linear.hi) == pytest.approx((2.0 * (1 - half), 2.0 * (1 + half)))
    log = ratio_of_means((10.0, 1.0, 5), (5.0, 0.5, 5), log=True)
    assert (log.lo, log.hi) == pytest.approx((2.0 * math.exp(-half), 2.0 * math.exp(half)))
    # the more uncertain sample dominates the dof: n - 1 of it when the other is exact
    assert ratio_of_means((10.0, 1.0, 5), (5.0, 1e-12, 50)).dof == pytest.approx(4.0)
