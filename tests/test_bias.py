"""Signed bias and h_max(eps), recomputed independently with numpy and scipy."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from cgscale.stats.bias import bias_table, h_max, residuals, signed_errors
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
    ref = samples[samples.h == 1]["gradient"].mean()
    above = samples[samples.h > 1]
    x = above["h"].to_numpy() - 1
    y = (above["gradient"].to_numpy() - ref) / ref
    a = float(np.linalg.lstsq(x[:, None], y, rcond=None)[0][0])
    se = math.sqrt(((y - a * x) ** 2).sum() / (len(x) - 1) / (x**2).sum())
    assert fit["slope"] == pytest.approx(a, rel=1e-12)
    assert fit["slope_se"] == pytest.approx(se, rel=1e-12)
    assert fit["h_max"] == pytest.approx(1 + 0.05 / abs(a))
    t = stats.t.ppf(0.975, len(x) - 1)
    assert fit["h_max_lower"] == pytest.approx(1 + 0.05 / (abs(a) + t * se))
    assert fit["h_max_lower"] < fit["h_max"]
    assert fit["n"] == len(x) and fit["h_tested_max"] == 3.0
    assert fit["extrapolated"] == (fit["h_max"] > 3.0)
    res = residuals(samples, settings, fit).set_index("h")
    assert res.loc[2.0, "residual"] == pytest.approx((y[x == 1] - a).mean())


def test_h_max_is_flagged_beyond_the_tested_range() -> None:
    samples = _samples(slope=-0.002, seed=5)
    samples["gradient"] = np.where(samples.h == 1, 100.0, 100.0 * (1 - 0.002 * (samples.h - 1)))
    samples.loc[samples.index[::3], "gradient"] += 0.01  # a little scatter
    fit = h_max(samples, _settings(), 0.05, "exact")
    assert fit["h_max"] > 3.0 and fit["extrapolated"] is True
