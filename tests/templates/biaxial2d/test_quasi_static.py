"""A preparation independent of the loading, a start without impact, and the window in
transits of the sample's own wave, on real LIGGGHTS runs of the tiny campaign."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.parse import iter_markers
from cgscale.stats import read_curve
from tests.conftest import ROOT, need_liggghts, run_and_report_tables

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
SIGMA_C = 1.0e5  # tiny.yaml's confining stress, Pa

pytestmark = pytest.mark.liggghts


def _campaign(tmp_path: Path, name: str, loading: dict, **changes: object) -> Path:
    raw = yaml.safe_load(TINY.read_text())
    raw["campaign"] = name
    raw["loading"] = {**raw["loading"], **loading}
    raw.update(changes)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _run(path: Path, out: Path) -> Path:
    return run_and_report_tables(path, out)  # the tables these tests read, not the figures


def _markers(run_dir: Path) -> dict[str, dict[str, str]]:
    return {m.event: dict(m.fields) for m in iter_markers(run_dir / "screen.txt")}


@pytest.fixture(scope="module")
def two_rates(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny campaign at two loading rates (a sweep), the plate's ramp on (default)."""
    need_liggghts()
    tmp = tmp_path_factory.mktemp("rates")
    path = _campaign(
        tmp,
        "rates",
        {"max_axial_strain": 0.004},
        sweep={"loading.axial_strain_rate": ["0.01 1/s", "0.02 1/s"]},
        analysis={"strain_window": [0.0, 0.002], "sample_counts": [1]},
    )
    return _run(path, tmp / "out")


def test_the_preparation_does_not_depend_on_the_loading_rate(two_rates: Path) -> None:
    """The consolidation's criteria are scales of the confinement: at two rates the same
    seed is prepared in the same steps to the same state, byte for byte."""
    runs = sorted((two_rates / "runs").iterdir())
    assert len(runs) == 2
    markers = [_markers(r) for r in runs]
    rates = {float(m["loading_start"]["v_load"]) for m in markers}
    assert len(rates) == 2  # two loadings ...
    for event in ("growth_done", "consolidation_done", "loading_start"):
        assert markers[0][event]["step"] == markers[1][event]["step"], event  # ... one preparation
    first, second = ((r / "particles_start.dump").read_bytes() for r in runs)
    assert first == second
    states = [json.loads((r / "state.json").read_text()) for r in runs]
    assert states[0]["steps_preparation"] == states[1]["steps_preparation"]
    assert states[0]["steps_loading"] != states[1]["steps_loading"]


def test_the_plate_starts_without_impact_and_the_window_counts_its_transits(
    two_rates: Path, tmp_path: Path
) -> None:
    """With the default ramp the first axial stress of the loading is within 2 % of sigma_c;
    started at full speed at the faster rate it is an impact. samples.csv records the
    packing's transit time H / sqrt(M / rho_b) (M the deviator stress's gradient over the
    window) and how many of them the window spans, ramp included."""
    samples = pd.read_csv(two_rates / "results" / "samples.csv")
    for run_id in samples["run_id"]:
        run_dir = two_rates / "runs" / run_id
        curve = read_curve(run_dir)
        first = curve[curve["s_top"].notna()]["s_top"].iloc[0]
        assert abs(first / SIGMA_C - 1.0) < 0.02, (run_id, first)
        record = json.loads((run_dir / "statepoint.json").read_text())
        p = record["statepoint"]["parameters"]
        assert "ramp_done" in _markers(run_dir)
        # the transit time by hand, from the deviator stress's gradient over [0, 0.2 %]
        inside = curve[curve["deviator_stress"].notna() & (curve["strain"] <= 0.002 + 1e-9)]
        x, y = inside["strain"].to_numpy(), inside["deviator_stress"].to_numpy()
        slope = ((x - x.mean()) * (y - y.mean())).sum() / ((x - x.mean()) ** 2).sum()
        transit = p["height"] / math.sqrt(slope / (p["density"] * (1 - p["porosity"])))
        row = samples[samples["run_id"] == run_id].iloc[0]
        assert row["transit_time_s"] == pytest.approx(transit, rel=1e-9)
        ramp, rate = p["ramp_duration"], p["axial_strain_rate"]
        end = (
            0.002 / rate + ramp / 2
            if rate * ramp / 2 <= 0.002
            else math.sqrt(0.002 * 2 * ramp / rate)
        )
        assert row["window_transits"] == pytest.approx(end / transit, rel=1e-9)
    state_md = (two_rates / "results" / "points").rglob("state.md")
    assert any("window_transits" in p.read_text() for p in state_md)

    # the same fast loading started at full speed: the plate strikes the sample
    need_liggghts()
    path = _campaign(
        tmp_path,
        "impact",
        {"axial_strain_rate": "0.1 1/s", "max_axial_strain": 0.004, "ramp_transits": 0},
        analysis={"strain_window": [0.0, 0.002], "sample_counts": [1]},
    )
    impact = _run(path, tmp_path / "out")
    (run_dir,) = (impact / "runs").iterdir()
    curve = read_curve(run_dir)
    assert curve[curve["s_top"].notna()]["s_top"].iloc[0] / SIGMA_C - 1.0 > 0.05
    assert "ramp_done" not in _markers(run_dir)


def test_a_ramp_longer_than_the_loading_is_one_line(tmp_path: Path) -> None:
    """A ramp that would not end before max_axial_strain is reached fails the render."""
    path = _campaign(tmp_path, "long", {"axial_strain_rate": "0.1 1/s", "ramp_transits": 30})
    result = CliRunner().invoke(app, ["render", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code != 0
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert "ramp" in lines[0] and "loading.ramp_transits" in lines[0]


def test_failure_shape_sets_numbers_aside_and_ignores_the_machines_failures() -> None:
    from cgscale.dispatch.local import failure_shape
    from cgscale.dispatch.run_one import RunOutcome

    def failed(reason: str, **record: object) -> RunOutcome:
        return RunOutcome("failed", reason, Path("FAILED.json"), {"reason": reason, **record})

    a = failure_shape(failed("porosity 0.1734 is denser than 0.19 at friction 0.2"))
    b = failure_shape(failed("porosity 0.1702 is denser than 0.19 at friction 0.2"))
    assert a == b == "porosity # is denser than # at friction #"
    assert failure_shape(failed("timed out after 30 s", timed_out=True)) is None
    assert failure_shape(failed("killed by SIGKILL", signal="SIGKILL")) is None
    assert failure_shape(RunOutcome("done", None, Path("DONE.json"), {})) is None


def test_a_target_the_material_cannot_hold_stops_the_campaign(tmp_path: Path) -> None:
    """A porosity too loose for the friction fails every sample the same way: the campaign
    stops after its first two failures with one line and exits 1; --keep-going runs all."""
    need_liggghts()
    path = _campaign(
        tmp_path,
        "unreachable",
        {"max_axial_strain": 0.002, "ramp_transits": 0},
        seeds=5,
        sample={**yaml.safe_load(TINY.read_text())["sample"], "porosity": 0.3},
        preparation={"porosity_control": True},
        analysis={"strain_window": [0.0, 0.002], "sample_counts": [1]},
    )
    args = ["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--workers", "2"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 1, result.output
    stopped = [line for line in result.output.splitlines() if "failed alike" in line]
    assert len(stopped) == 1 and "--keep-going" in stopped[0], result.output
    assert "cannot" in stopped[0] or "porosity" in stopped[0]  # the deck's own reason
    # the third may have started while the second was still running (two workers)
    not_started = int(re.search(r"(\d+) runs not started", stopped[0])[1])
    runs = tmp_path / "out" / "unreachable" / "runs"
    failed = sorted(p.parent.name for p in runs.glob("*/FAILED.json"))
    assert not_started >= 2 and len(failed) == 5 - not_started
    before = {name: (runs / name / "FAILED.json").read_bytes() for name in failed}
    result = CliRunner().invoke(app, [*args, "--keep-going"])
    assert result.exit_code == 1
    assert "failed alike" not in result.output
    assert len(list(runs.glob("*/FAILED.json"))) == 5
    # the first two were run again: their earlier records are kept as attempts/1/
    for name in failed:
        assert (runs / name / "attempts" / "1" / "FAILED.json").read_bytes() == before[name]
