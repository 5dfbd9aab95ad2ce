"""biaxial2d's linear contact law (``material.contact: hooke``), real LIGGGHTS: the rules
scale the stiffness in the deck and the measured gradients differ accordingly."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import need_liggghts, run_and_report_tables, tiny_raw, write_yaml


@pytest.mark.liggghts
def test_hooke_rules_differ_in_deck_and_gradient(tmp_path: Path) -> None:
    need_liggghts()
    raw = tiny_raw(
        campaign="hooke",
        rule=["exact", "sakai_cgm"],
        scale_factors=[1, 2],
        seeds=1,
        **{
            "material.contact": "hooke",
            "material.normal_stiffness": "1e6 N/m",
            "material.youngs_modulus": None,
        },
    )
    root = run_and_report_tables(write_yaml(tmp_path / "hooke.yaml", raw), tmp_path)
    index = json.loads((root / "campaign.json").read_text())
    by = {(r["rule"], r["factor"]): r["run_id"] for r in index["runs"]}
    decks = {k: (root / "runs" / v / "in.biaxial2d").read_text() for k, v in by.items()}

    def value(deck: str, name: str) -> float:
        line = next(x for x in deck.splitlines() if x.startswith(f"variable {name} "))
        return float(line.split()[-1])

    for rule in ("exact", "sakai_cgm"):
        assert "hooke/stiffness" in decks[(rule, 2.0)] and "youngsModulus" not in decks[(rule, 2.0)]
    kn = {k: value(d, "kn") for k, d in decks.items()}
    assert kn[("exact", 2.0)] / kn[("exact", 1.0)] == pytest.approx(2.0)
    assert kn[("sakai_cgm", 2.0)] / kn[("sakai_cgm", 1.0)] == pytest.approx(1.0)
    assert decks[("exact", 2.0)] != decks[("sakai_cgm", 2.0)]
    samples = pd.read_csv(root / "results" / "samples.csv").set_index(["rule", "h"])
    g_exact, g_sakai = (
        samples.loc[("exact", 2.0), "gradient_N"],
        samples.loc[("sakai_cgm", 2.0), "gradient_N"],
    )
    assert not math.isclose(g_exact, g_sakai, rel_tol=1e-3)
    # the linear law's stiffness kept under sakai_cgm: a softer system than exact's
    assert g_sakai < g_exact
