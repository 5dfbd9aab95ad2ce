"""Units in CSV column names (cgscale.stats.columns): the spelling and its inverse."""

from __future__ import annotations

import pandas as pd
import pytest

from cgscale.stats.columns import (
    curve_units,
    gradient_unit,
    unit_suffix,
    value_unit,
    with_gradient_units,
    with_units,
    without_gradient_units,
    without_units,
)
from cgscale.units import Dimension


@pytest.mark.parametrize(
    ("unit", "suffix"),
    [
        ("N", "_N"),
        ("N/m", "_N_per_m"),
        ("kg/m^3", "_kg_per_m3"),
        ("N*m", "_N_m"),
        ("Pa", "_Pa"),
        ("1", ""),
        ("", ""),
        (None, ""),
    ],
)
def test_unit_suffix(unit: str | None, suffix: str) -> None:
    assert unit_suffix(unit) == suffix


def test_gradient_unit_is_the_measures_against_a_strain() -> None:
    assert gradient_unit("N") == "N"
    assert gradient_unit("Pa", "1") == "Pa"
    assert gradient_unit("N", "s") == "N/s"
    assert gradient_unit("1", "s") == "1/s"
    assert Dimension.of_unit(gradient_unit("N", "s")) == Dimension.of_unit("kg*m/s^3")


def test_value_unit_follows_the_method_and_x() -> None:
    units = {"f": "N", "time": "s"}  # curve_units: a strain column has none
    assert value_unit("N", "gradient", "strain", units) == "N"
    assert value_unit("N", "gradient", "time", units) == "N/s"
    assert value_unit("N", "value", "time", units) == "N"  # a value at some x, not a slope
    assert value_unit("N", "mean", "time", units) == "N"


def test_gradient_columns_round_trip() -> None:
    columns = [
        "run_id", "h", "gradient", "gradient_se", "gradient_thermo", "r2", "theory",
        "mean_gradient", "reference_mean", "mean_n5", "used_n5", "wall_s", "bias",
    ]  # fmt: skip
    frame = pd.DataFrame(columns=columns)
    named = with_gradient_units(frame, "N/m")
    assert list(named.columns) == [
        "run_id", "h", "gradient_N_per_m", "gradient_se_N_per_m", "gradient_thermo_N_per_m",
        "r2", "theory_N_per_m", "mean_gradient_N_per_m", "reference_mean_N_per_m",
        "mean_n5_N_per_m", "used_n5", "wall_s", "bias",
    ]  # fmt: skip
    assert list(without_gradient_units(named, "N/m").columns) == list(frame.columns)
    assert list(without_gradient_units(frame, "N/m").columns) == list(frame.columns)
    # a dimensionless measure keeps the bare names
    assert list(with_gradient_units(frame, "1").columns) == list(frame.columns)


def test_curve_units_from_declarations() -> None:
    declarations = {
        "measures": {
            "force": {"unit": "N", "series": {"dump": "f_exact", "thermo": "f"}},
            "dilatancy": {"unit": "1", "series": {"thermo": "ev"}},
        },
        "thermo": {
            "fz": {"quantity": "contact_force"},
            "f2": {"quantity": "contact_force", "plane": True},
            "sx": {"quantity": "stress"},
            "e": {"quantity": "strain"},
            "nc": {},
        },
        "curve": {"columns": {"f": "fz", "f_2d": "f2", "s": "sx", "strain": "e", "n": "nc"}},
    }
    units = curve_units(declarations)
    assert units == {"f_exact": "N", "f": "N", "f_2d": "N/m", "s": "Pa"}
    frame = pd.DataFrame(columns=["step", "strain", "f", "f_2d", "s", "n", "f_exact", "ev"])
    named = with_units(frame, units)
    assert list(named.columns) == [
        "step", "strain", "f_N", "f_2d_N_per_m", "s_Pa", "n", "f_exact_N", "ev",
    ]  # fmt: skip
    assert list(without_units(named, units).columns) == list(frame.columns)
    assert list(without_units(frame, units).columns) == list(frame.columns)


def test_peak_and_secant_measures_read_the_curve() -> None:
    """peak: the largest value in the window and where; secant: E50, from the window's first
    point to where the series first reaches half its peak rise (interpolated)."""
    import numpy as np
    import pandas as pd

    from cgscale.measure import Measure
    from cgscale.stats.curve import fit_measure

    strain = np.linspace(0.0, 0.1, 1001)
    # a hardening-softening curve: q = 2e7 e / (1 + e / 0.01)^2, peak 5e4 Pa at e = 0.01
    q = 2.0e7 * strain / (1.0 + strain / 0.01) ** 2
    curve = pd.DataFrame({"strain": strain, "q": q})
    peak_q = Measure("peak_q", "stress", method="peak", series={"thermo": "q"})
    peak = fit_measure(curve, peak_q, (0.0, 0.1))
    assert peak.value == pytest.approx(5.0e4) and peak.intercept == pytest.approx(0.01)
    secant = Measure("e50", "stress", method="secant", series={"thermo": "q"}, fraction=0.5)
    e50 = fit_measure(curve, secant, (0.0, 0.1))
    # q = 2.5e4 first at e = 0.01 (3 - sqrt(8)) = 0.0017157; the points are 1e-4 apart, so
    # the interpolation is off by the curve's curvature over one interval (0.2 %)
    x50 = 0.01 * (3.0 - 8.0**0.5)
    assert e50.intercept == pytest.approx(x50, rel=0.005)
    assert e50.value == pytest.approx(2.5e4 / x50, rel=0.005)
    # the window counts: over [0.02, 0.1] the series only falls, so there is no secant
    from cgscale.stats.errors import StatsError

    with pytest.raises(StatsError):
        fit_measure(curve, secant, (0.02, 0.1))


def test_a_value_just_before_the_curves_first_row_is_that_rows() -> None:
    """A curve starts one row after its marker: a value at x = 0 (the marker) within one
    row's spacing of the first row takes it; further out there is no value."""
    import numpy as np

    from cgscale.measure import Measure
    from cgscale.stats.curve import fit_measure
    from cgscale.stats.errors import StatsError

    def density(name: str, at: float) -> Measure:
        return Measure(name, "density", method="value", x="t", series={"thermo": "rho"}, at=at)

    curve = pd.DataFrame({"t": np.array([0.002, 0.004, 0.006]), "rho": [1300.0, 1301.0, 1302.0]})
    at_zero = density("rho0", 0.0)
    assert fit_measure(curve, at_zero, (0.0, 1.0)).value == 1300.0
    inside = density("rho", 0.003)
    assert fit_measure(curve, inside, (0.0, 1.0)).value == pytest.approx(1300.5)
    with pytest.raises(StatsError):
        far = density("rho", -0.003)
        fit_measure(curve, far, (0.0, 1.0))
