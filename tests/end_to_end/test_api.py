"""The public Python interface: load, expand, run and read results without the CLI."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml

import cgscale
from cgscale.errors import CgscaleError, SpecError
from tests.conftest import ROOT, need_liggghts

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


def test_api_validates_and_expands(tmp_path: Path) -> None:
    spec = cgscale.load_campaign(TINY)
    plans = cgscale.expand_runs(spec)
    assert [p.factor for p in plans] == [1.0]
    assert plans[0].parameters["radius_min"] == 0.02
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY.read_text().replace("porosity: 0.2", "porosity: 2"))
    with pytest.raises(SpecError, match=r"sample\.porosity"):
        cgscale.load_campaign(bad)
    with pytest.raises(CgscaleError, match=r"no summary\.json"):
        cgscale.load_results(tmp_path)
    with pytest.raises(AttributeError):
        cgscale.no_such_thing  # noqa: B018


@pytest.mark.liggghts
def test_api_runs_and_reads_results(tmp_path: Path) -> None:
    need_liggghts()
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign="api", scale_factors=[1, 2], seeds=2)
    campaign = tmp_path / "api.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    events: list[str] = []
    outcome = cgscale.run_campaign(
        cgscale.load_campaign(campaign), tmp_path, on_event=lambda e: events.append(e.kind)
    )
    assert outcome.all_done and events.count("started") == 4
    results = cgscale.load_results(tmp_path / "api")
    on_disk = pd.read_csv(tmp_path / "api" / "results" / "samples.csv")
    pd.testing.assert_frame_equal(results.samples, on_disk)
    assert len(results.samples) == 4 and set(results.samples["h"]) == {1, 2}
    assert set(results.measures) == {
        "average_contact_force",
        "average_contact_force_2d",
        "deviator_stress",
        "volumetric_strain",
    }
    deviator = results.measures["deviator_stress"]
    assert set(deviator.table3["lambda_F"]) == {1.0}
    assert results.summary["measure"]["name"] == "average_contact_force"
    assert set(results.overview["measure"]) == set(results.measures)
    curve = results.curve(results.samples["run_id"][0])
    assert {"strain", "fn_mean_exact_N", "deviator_stress_Pa"} <= set(curve.columns)  # as on disk
    again = cgscale.report(tmp_path / "api", measure="deviator_stress", figures=False)
    assert again.summary["measure"]["name"] == "deviator_stress"
    assert again.samples["gradient_Pa"].tolist() == deviator.samples["gradient_Pa"].tolist()
