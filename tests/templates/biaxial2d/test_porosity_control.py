"""The porosity control of the biaxial decks, with real LIGGGHTS runs.

Every sample is brought to ``sample.porosity`` before loading (the mean of each h within
0.003 of it, every sample within ``preparation.porosity_tolerance``), whatever the friction
and the target; a target the material cannot hold fails the run with the porosity reached.
The porosities are recomputed independently (a fine grid over the cell) from each run's
particle dump.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.parse import read_log
from cgscale.parse.log import iter_markers
from tests.conftest import ROOT, need_liggghts, run_and_report_tables
from tests.stats.test_state import _independent_state

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
SMOKE = ROOT / "campaigns" / "smoke.yaml"

#: (friction, target global porosity): two frictions, three targets, all below the loosest
#: state these soft discs (E = 100 MPa) take at that friction (measured with the earlier
#: preparation: global porosity 0.164-0.181 at friction 0.5 and 0.153-0.174 at 0.3, h = 1
#: and 2.5; with the controlled one, 9 of 12 samples needed densifying). A target of 0.145 at
#: 0.3 was reached at h = 1 but not by every h = 2.5 sample (about 100 particles, whose wall
#: layer is a large share): those fail with porosity_unreachable, which is right, but it
#: would make this test depend on the seeds.
POINTS = [(0.5, 0.16), (0.5, 0.155), (0.3, 0.15)]


def _controlled_campaign(tmp_path: Path) -> Path:
    raw = yaml.safe_load(SMOKE.read_text())
    raw.update(campaign="control", scale_factors=[1, 2.5], seeds=2)
    raw["sample"]["porosity_basis"] = "global"
    raw["preparation"] = {"porosity_control": True}
    raw["loading"]["max_axial_strain"] = 0.0005
    raw["loading"]["ramp_transits"] = 0  # the loading is a token one: the state is tested
    raw["analysis"].update(strain_window=[0.0, 0.0005], sample_counts=[2])
    raw["sweep"] = [{"material.friction": mu, "sample.porosity": n} for mu, n in POINTS]
    campaign = tmp_path / "control.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    return campaign


@pytest.mark.liggghts
def test_every_sample_is_tested_at_the_target_porosity(tmp_path: Path) -> None:
    need_liggghts()
    # the tables without the figures (three sweep points: three sets of them)
    root = run_and_report_tables(_controlled_campaign(tmp_path), tmp_path)
    samples = pd.read_csv(root / "results" / "samples.csv")
    assert len(samples) == len(POINTS) * 2 * 2
    assert (samples["porosity"] == samples["porosity_global"]).all()
    densified = 0
    for (mu, target), group in samples.groupby(["material.friction", "sample.porosity"]):
        for h, at_h in group.groupby("h"):
            error = at_h["porosity"] - target
            assert abs(error.mean()) <= 0.003, (mu, target, h, error.tolist())
            assert (error.abs() <= 0.01).all(), (mu, target, h, error.tolist())
        for row in group.itertuples():
            run_dir = root / "runs" / row.run_id
            events = [m.event for m in iter_markers(run_dir / "log.liggghts")]
            densified += "densify_done" in events
            # the deck's own porosity (thermo column phi) at the start of loading is the
            # recorded one, and both agree with a fine grid over the wall-to-wall cell
            start = next(
                m for m in iter_markers(run_dir / "log.liggghts") if m.event == "loading_start"
            )
            thermo = read_log(run_dir / "log.liggghts")
            at_start = thermo[thermo["Step"] == int(start.fields["step"])]
            # (the particle dump has 6 digits, so the two agree to about 1e-6)
            assert at_start["phi"].iloc[-1] == pytest.approx(row.porosity_global, abs=1e-5)
    assert densified >= len(samples) // 2  # the control acted, not luck
    for row in samples.sort_values("seed").groupby("h").head(1).itertuples():
        mine = _independent_state(root / "runs" / row.run_id, walls=True)
        assert row.porosity_global == pytest.approx(mine["porosity_global"], abs=1.5e-3)
        assert row.porosity_bulk == pytest.approx(mine["porosity_bulk"], abs=1.5e-3)
    state = pd.read_csv(root / "results" / "state.csv")
    assert "porosity" in set(state["quantity"])


def _failed_run(tmp_path: Path, name: str, **sample: float) -> tuple[Path, str]:
    """Run the tiny campaign with the control on (and these sample keys): it must fail;
    its FAILED.json and the reason in it."""
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign=name, seeds=1)
    raw["sample"].update(sample)
    raw["preparation"] = {"porosity_control": True}
    campaign = tmp_path / f"{name}.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    result = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path)])
    assert result.exit_code != 0
    (failed,) = (tmp_path / name / "runs").glob("*/FAILED.json")
    return failed, json.loads(failed.read_text())["reason"]


@pytest.mark.liggghts
def test_a_target_looser_than_the_material_holds_fails_the_run(tmp_path: Path) -> None:
    """Friction 0.5 holds these soft discs at a bulk porosity near 0.167, not 0.2."""
    need_liggghts()
    failed, reason = _failed_run(tmp_path, "loose")
    assert "\n" not in reason
    match = re.match(
        r"porosity_unreachable: porosity (\S+) after consolidation at the preparation "
        r"friction 0.5 is below the target 0.2 - 0.01",
        reason,
    )
    assert match, reason
    reached = float(match.group(1))
    assert 0.12 < reached < 0.19
    # it never tested another density: no loading, no particle dump of its start
    assert not (failed.parent / "particles_start.dump").exists()
    assert not (failed.parent / "DONE.json").exists()
    # the record says it was the preparation that failed, and after how many steps
    record = json.loads(failed.read_text())
    assert record["prepared"]["status"] == "failed" and not record["prepared"]["reused"]
    assert record["deck"].endswith("_prepare") and record["steps"] > 0
    # and no state of it is stored, staged or left for a later run to use (only its key's
    # lock file remains)
    left = list((tmp_path / "loose" / "prepared").iterdir())
    assert [p.suffix for p in left] == [".lock"] and left[0].is_file(), left


@pytest.mark.liggghts
def test_a_target_denser_than_the_particles_pack_fails_the_run(tmp_path: Path) -> None:
    need_liggghts()
    _, reason = _failed_run(tmp_path, "dense", porosity=0.12)
    assert reason.startswith("porosity_unreachable: porosity "), reason
    assert "above the target 0.12" in reason, reason
    assert np.isfinite(float(reason.split()[2]))


@pytest.mark.liggghts
def test_a_densification_that_overshoots_the_band_fails_the_run(tmp_path: Path) -> None:
    """At a densifying friction of 0.01 these soft discs collapse by more than a band of
    +-0.0005 between two probes: the run fails, saying it overshot while densifying."""
    need_liggghts()
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign="overshoot", seeds=1)
    raw["sample"].update(porosity=0.15)
    raw["preparation"] = {
        "porosity_control": True,
        "porosity_tolerance": 0.0005,
        "porosity_aim": 0.0002,
        "densify_friction": 0.01,
    }
    campaign = tmp_path / "overshoot.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    result = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path)])
    assert result.exit_code != 0
    (failed,) = (tmp_path / "overshoot" / "runs").glob("*/FAILED.json")
    reason = json.loads(failed.read_text())["reason"]
    match = re.match(
        r"porosity_off_target: porosity (\S+) after densifying at friction 0.01 overshot "
        r"below the target 0.15 - 0.0005",
        reason,
    )
    assert match, reason
    assert float(match.group(1)) < 0.15 - 0.0005
    assert not (failed.parent / "particles_start.dump").exists()
