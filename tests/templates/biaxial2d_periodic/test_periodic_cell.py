"""The periodic cell (template biaxial2d_periodic), real LIGGGHTS: its x length holds the
lateral stress, and its exact-scaled twins pass ``cgscale verify``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.deck.render import render_campaign
from cgscale.spec.load import load_campaign
from cgscale.stats import read_curve
from tests.conftest import need_liggghts, run_and_report_tables, tiny_raw, write_yaml


@pytest.mark.liggghts
def test_periodic_cell_holds_the_lateral_stress(tmp_path: Path) -> None:
    need_liggghts()
    campaign = write_yaml(
        tmp_path / "p.yaml", tiny_raw(campaign="periodic", template="biaxial2d_periodic", seeds=2)
    )
    rendered = render_campaign(load_campaign(campaign), tmp_path)
    files = {p.name for p in rendered[0].run_dir.iterdir()}
    assert "in.biaxial2d_periodic" in files and not any(f.endswith(".stl") for f in files)
    data = (rendered[0].run_dir / "particles.data").read_text()
    assert "\n0.0 0.6 xlo xhi" in data
    run_and_report_tables(campaign, tmp_path)  # its figures are biaxial2d's (same measures)
    for run in rendered:
        curve = read_curve(run.run_dir).dropna(subset=["s_left"])
        assert len(curve) >= 50
        assert (curve["s_left"] / 1e5 - 1).abs().max() < 0.02  # lateral held within 2 %
        assert curve["s_top"].iloc[-1] > 1.1e5  # loaded axially
        assert curve["volumetric_strain"].abs().max() > 0
        q = curve["s_top"] - 0.5 * (curve["s_left"] + curve["s_right"])
        assert np.allclose(curve["deviator_stress"], q, rtol=1e-6, atol=1.0)


@pytest.mark.liggghts
def test_periodic_exact_twins_pass_verify(tmp_path: Path) -> None:
    need_liggghts()
    campaign = write_yaml(
        tmp_path / "p.yaml",
        tiny_raw(
            campaign="pv",
            template="biaxial2d_periodic",
            seeds=2,
            mode="exact",
            **{"loading.max_axial_strain": 0.005},
        ),
    )
    args = ["verify", str(campaign), "--out", str(tmp_path), "--factors", "2", "--json"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["passed"] and data["measure"] == "average_contact_force"
    for pair in data["pairs"]:
        assert pair["ok"] and pair["thermo_max_deviation"] < 1e-7
        # the cell's remapping is not exact in binary at h = 2 (the walled deck is): the
        # twins drift apart after the deterministic horizon, a little
        assert pair["ratio"] == pytest.approx(1.0, abs=0.05)
