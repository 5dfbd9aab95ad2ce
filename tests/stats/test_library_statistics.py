"""The statistics stage's least squares (numpy's) and bootstrap (scipy's), with cgscale's edges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cgscale.stats.curve import least_squares
from cgscale.stats.precision import bootstrap_ci


def test_least_squares_against_the_textbook_formulas() -> None:
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 2e-3, 40)
    y = 3.0e4 * x + 12.0 + rng.normal(0.0, 0.5, x.size)
    slope, intercept, se, r2 = least_squares(x, y)
    # written out by hand: b = Sxy / Sxx, s^2 = SSE / (n - 2), se(b) = sqrt(s^2 / Sxx)
    xm, ym = x.mean(), y.mean()
    sxx = ((x - xm) ** 2).sum()
    b = ((x - xm) * (y - ym)).sum() / sxx
    a = ym - b * xm
    sse = ((y - a - b * x) ** 2).sum()
    assert slope == pytest.approx(b, rel=1e-12)
    assert intercept == pytest.approx(a, rel=1e-12)
    assert se == pytest.approx(math.sqrt(sse / (x.size - 2) / sxx), rel=1e-8)
    assert r2 == pytest.approx(1.0 - sse / ((y - ym) ** 2).sum(), rel=1e-12)


def test_least_squares_edges() -> None:
    assert all(math.isnan(v) for v in least_squares(np.array([1.0]), np.array([2.0])))
    assert all(math.isnan(v) for v in least_squares(np.ones(5), np.arange(5.0)))
    slope, intercept, se, r2 = least_squares(np.array([0.0, 1.0]), np.array([1.0, 3.0]))
    assert (slope, intercept, r2) == pytest.approx((2.0, 1.0, 1.0)) and math.isnan(se)
    slope, _, se, r2 = least_squares(np.arange(5.0), np.full(5, 4.0))
    assert slope == pytest.approx(0.0, abs=1e-12) and se == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(r2)


def test_bootstrap_ci_of_the_mean() -> None:
    values = np.random.default_rng(3).normal(1.0, 0.1, 30)
    lo, hi = bootstrap_ci(values, "exact", 2.0, 30)
    assert lo < values.mean() < hi
    # a percentile bootstrap of a mean is close to the normal interval for n = 30
    half = 1.96 * values.std(ddof=1) / math.sqrt(values.size)
    assert hi - lo == pytest.approx(2 * half, rel=0.15)
    assert bootstrap_ci(values, "exact", 2.0, 30) == (lo, hi)  # deterministic
    assert bootstrap_ci(values, "spa", 2.0, 30) != (lo, hi)  # seeded by rule, h, n
    assert all(math.isnan(v) for v in bootstrap_ci(values[:1], "exact", 2.0, 1))
    assert bootstrap_ci(np.full(4, 0.25), "exact", 2.0, 4) == (0.25, 0.25)
