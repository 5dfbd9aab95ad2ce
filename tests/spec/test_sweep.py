"""Sweeps over campaign keys: points, validation, run ids, and one study per point."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.errors import SpecError
from cgscale.expand import expand
from cgscale.spec.load import load_campaign, parse_campaign
from cgscale.spec.sweep import label
from tests.conftest import ROOT, need_liggghts

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


def _campaign(tmp_path: Path, sweep: object, **changes: object) -> Path:
    raw = yaml.safe_load(TINY.read_text())
    raw.update(changes)
    raw["sweep"] = sweep
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def test_cartesian_and_explicit_points(tmp_path: Path) -> None:
    spec = load_campaign(
        _campaign(tmp_path, {"material.friction": [0.3, 0.5], "sample.width": ["0.6 m", "1 m"]})
    )
    points = [p for p, _ in spec.points()]
    assert points == [
        {"material.friction": 0.3, "sample.width": "0.6 m"},
        {"material.friction": 0.3, "sample.width": "1 m"},
        {"material.friction": 0.5, "sample.width": "0.6 m"},
        {"material.friction": 0.5, "sample.width": "1 m"},
    ]
    assert [s.sample.width for _, s in spec.points()] == [0.6, 1.0, 0.6, 1.0]
    plans = expand(spec)
    assert len(plans) == 4 and len({p.run_id for p in plans}) == 4
    assert plans[3].parameters["friction"] == 0.5 and plans[3].parameters["width"] == 1.0
    assert plans[3].statepoint["point"] == {"material.friction": 0.5, "sample.width": "1 m"}
    explicit = load_campaign(
        _campaign(
            tmp_path,
            [
                {"sample.width": "0.6 m", "sample.height": "1.2 m"},
                {"sample.width": "1.2 m", "sample.height": "2.4 m"},
            ],
        )
    )
    assert [(s.sample.width, s.sample.height) for _, s in explicit.points()] == [
        (0.6, 1.2),
        (1.2, 2.4),
    ]


def test_unswept_run_ids_carry_no_point(smoke_path: Path) -> None:
    plans = expand(load_campaign(smoke_path))
    assert all("point" not in p.statepoint and p.point == {} for p in plans)
    # the same physics swept over one value: the same parameters, a run id of its own
    raw = yaml.safe_load(smoke_path.read_text())
    raw["sweep"] = {"material.friction": [0.5]}
    swept = expand(parse_campaign(yaml.safe_dump(raw), smoke_path))
    assert [p.parameters for p in swept] == [p.parameters for p in plans]
    assert not {p.run_id for p in swept} & {p.run_id for p in plans}


@pytest.mark.parametrize(
    ("sweep", "key", "needle"),
    [
        ({"material.fricton": [0.3]}, "sweep.material.fricton", "did you mean 'friction'"),
        ({"material.friction": [0.3, -1]}, "sweep.material.friction", "point 1"),
        ({"seeds": [1, 2]}, "sweep.seeds", "cannot be swept"),
        ({"material.friction": []}, "sweep.material.friction", "non-empty list"),
        ([{"sample.width": "0.01 m"}], "sweep[0]", "sample.radius.max: a particle"),
        ({"material.friction": [0.3, 0.3]}, "sweep[1]", "the same point twice"),
        ("friction", "sweep", "expected a mapping"),
    ],
)
def test_bad_sweeps_are_one_line_exit_2(tmp_path: Path, sweep, key: str, needle: str) -> None:
    path = _campaign(tmp_path, sweep)
    with pytest.raises(SpecError) as info:
        load_campaign(path)
    assert info.value.key == key and needle in str(info.value), str(info.value)
    result = CliRunner().invoke(app, ["expand", str(path)])
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1


@pytest.mark.liggghts
def test_each_point_is_its_own_study(tmp_path: Path) -> None:
    need_liggghts()
    path = _campaign(
        tmp_path,
        {"material.friction": [0.3, 0.6]},
        campaign="sw",
        scale_factors=[1, 2],
        seeds=2,
        loading={
            "confining_stress": "100 kPa",
            "axial_strain_rate": "0.01 1/s",
            "max_axial_strain": 0.006,
        },
    )
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    results = tmp_path / "sw" / "results"
    samples = pd.read_csv(results / "samples.csv")
    table = pd.read_csv(results / "table3.csv")
    assert list(samples.columns[:1]) == ["material.friction"]
    assert set(samples["material.friction"]) == {0.3, 0.6}
    for friction, group in samples.groupby("material.friction"):
        reference = group[group["h"] == 1]["gradient_N"].mean()
        rows = table[table["material.friction"] == friction].set_index("h")
        assert rows.loc[1.0, "theory_N"] == pytest.approx(reference, rel=1e-10)
        assert rows.loc[2.0, "theory_N"] == pytest.approx(4.0 * reference, rel=1e-10)
    means = samples[samples.h == 1].groupby("material.friction")["gradient_N"].mean()
    assert means[0.3] != pytest.approx(means[0.6], rel=1e-6)  # two different references
    summary = json.loads((results / "summary.json").read_text())
    assert [p["point"] for p in summary["points"]] == [
        {"material.friction": 0.3},
        {"material.friction": 0.6},
    ]
    assert {json.dumps(h["point"]) for h in summary["h_max"]} == {
        '{"material.friction": 0.3}',
        '{"material.friction": 0.6}',
    }
    for point in summary["points"]:
        assert (results / point["directory"] / "table3.md").is_file()
    hmax = pd.read_csv(results / "hmax.csv")
    assert hmax.columns[0] == "material.friction" and len(hmax) == 2 * 4  # points x measures
    # one page at the top, the answer per point (the swept key in front)
    readme = (results / "README.md").read_text(encoding="utf-8")
    assert (results / "index.html").is_file() and "| material.friction | measure |" in readme
    # every curve of every point, the swept key in front, as each point's own archive
    curves = pd.read_csv(results / "curves.csv.gz")
    assert list(curves.columns[:5]) == ["material.friction", "run_id", "rule", "h", "seed"]
    for friction, group in curves.groupby("material.friction"):
        own = pd.read_csv(
            results / "points" / label({"material.friction": friction}) / "curves.csv.gz"
        )
        pd.testing.assert_frame_equal(
            group.drop(columns="material.friction").reset_index(drop=True), own
        )
    assert set(curves["run_id"]) == set(samples["run_id"])


def test_sweep_points_count_in_the_run_limit(tmp_path: Path) -> None:
    path = _campaign(tmp_path, {"material.friction": [0.1 * k for k in range(1, 12)]})
    with pytest.raises(SpecError, match=r"x 11 sweep point\(s\) = 11 runs"):
        parse_campaign(path.read_text(), path, max_runs=10)
    assert len(expand(parse_campaign(path.read_text(), path, max_runs=11))) == 11
