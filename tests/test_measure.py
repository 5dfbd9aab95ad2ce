"""The one measure type: the template's declaration, the run record, the fit and the factor."""

from __future__ import annotations

import pytest

from cgscale.deck.templates import resolve_template
from cgscale.measure import Measure
from cgscale.scaling.engine import Level


def test_a_template_measure_is_its_record_read_back() -> None:
    """What statepoint.json records of a declared measure reads back as the same measure."""
    template = resolve_template("biaxial2d")
    for name, measure in template.measures.items():
        assert Measure.from_json(name, measure.to_json()) == measure
        assert measure.mode == "coarse_grain"
        assert measure.in_mode("exact").to_json() == measure.to_json()


def test_an_older_record_takes_the_defaults() -> None:
    """A record with only a quantity, a level and a series (what MeasureSpec read) loads."""
    m = Measure.from_json("f", {"quantity": "contact_force", "series": {"thermo": "f"}}, "exact")
    assert (m.method, m.x, m.window, m.at, m.fraction) == ("gradient", "strain", None, None, None)
    assert m.level is Level.PARTICLE and m.mode == "exact" and not m.kept
    assert "fraction" not in m.to_json()


def test_the_level_compares_and_prints_as_its_value() -> None:
    m = Measure("q", "stress", level="system")
    assert m.level is Level.SYSTEM and m.level == "system" and f"{m.level}" == "system"
    assert m.kept and m.factor("exact", 2.0) == 1.0 and m.factor_text("exact") == "1"
    assert m.in_mode("exact").factor("exact", 2.0) == pytest.approx(1.0)  # a stress: h^0
    assert m.describe("exact") == "q, stress, 3D, 1 (system level)"
    force = Measure("f", "contact_force", level="particle", plane=True)
    assert force.factor_text("exact") == "h" and force.convention == "2D"
    secant = Measure("e50", "stress", method="secant", series={"thermo": "q"}, fraction=0.5)
    assert secant.to_json()["fraction"] == 0.5
