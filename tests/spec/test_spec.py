"""Campaign spec: the smoke campaign as it stands, and every bad file under bad_campaigns/."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.errors import SpecError
from cgscale.scaling.engine import Mode
from cgscale.spec.load import load_campaign, parse_campaign
from tests.conftest import BAD_CAMPAIGNS, ROOT

BAD_FILES = sorted(BAD_CAMPAIGNS.glob("*.yaml"))


def _expectations(path: Path) -> tuple[str, str]:
    lines = path.read_text(encoding="utf-8").splitlines()
    key = lines[0].removeprefix("# expect-key:").strip()
    text = lines[1].removeprefix("# expect-text:").strip()
    return key, text


def test_smoke_campaign_as_it_stands(smoke_path: Path) -> None:
    spec = load_campaign(smoke_path)
    assert spec.campaign == "smoke"
    assert spec.mode is Mode.COARSE_GRAIN
    assert spec.rule == ["exact"]
    assert spec.scale_factors == [1.0, 2.0]
    assert spec.seeds == [0, 1, 2]
    assert spec.sample.width == 1.2 and spec.sample.height == 2.4
    assert spec.sample.radius.min == pytest.approx(0.02)
    assert spec.material.youngs_modulus == pytest.approx(100e6)
    assert spec.material.density == pytest.approx(2650.0)
    assert spec.loading.confining_stress == pytest.approx(100e3)
    assert spec.loading.axial_strain_rate == pytest.approx(0.01)
    assert spec.execution.timeout == pytest.approx(1800.0)
    assert spec.analysis.strain_window == (0.0, 0.005)


def test_units_and_bare_numbers_are_si(smoke_text: str) -> None:
    text = smoke_text.replace("100 MPa", "1e8").replace("1.2 m", "120 cm")
    text = text.replace("30 min", "0.5 hour").replace("100 kPa", "0.1 MPa")
    spec = parse_campaign(text)
    assert spec.material.youngs_modulus == 1e8
    assert spec.sample.width == pytest.approx(1.2)
    assert spec.execution.timeout == pytest.approx(1800.0)
    assert spec.loading.confining_stress == pytest.approx(1e5)


def test_optional_forms(smoke_text: str) -> None:
    spec = parse_campaign(
        smoke_text.replace("seeds: 3 ", "seeds: [7, 11] ").replace(
            "rule: exact ", "rule: [exact, sakai_cgm] "
        )
    )
    assert spec.seeds == [7, 11]
    assert spec.rule == ["exact", "sakai_cgm"]
    minimal = "\n".join(
        line for line in smoke_text.splitlines() if not line.startswith(("numerics", "  timestep"))
    )
    assert parse_campaign(minimal).numerics.timestep_fraction == 0.1


def test_there_are_enough_bad_files() -> None:
    with_key = [p for p in BAD_FILES if _expectations(p)[0]]
    assert len(with_key) >= 15
    assert len(BAD_FILES) >= 30


@pytest.mark.parametrize("path", BAD_FILES, ids=[p.stem for p in BAD_FILES])
def test_bad_campaign_one_line_exit_2(path: Path) -> None:
    key, text = _expectations(path)
    result = CliRunner().invoke(app, ["expand", str(path)])
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    line = lines[0]
    assert "Traceback" not in result.stderr
    assert str(path) in line
    if key:
        assert f": {key}: " in line, line
    assert text in line, line


def test_bad_campaign_error_object_carries_its_parts() -> None:
    path = BAD_CAMPAIGNS / "width_wrong_dimension.yaml"
    with pytest.raises(SpecError) as info:
        load_campaign(path)
    assert info.value.key == "sample.width"
    assert info.value.path.endswith("width_wrong_dimension.yaml:10")
    assert isinstance(info.value, ValueError)


def test_missing_and_directory() -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["expand", "no/such/campaign.yaml"])
    assert result.exit_code == 2
    assert result.stderr.strip() == "error: no/such/campaign.yaml: no such file"
    result = runner.invoke(app, ["expand", str(ROOT / "campaigns")])
    assert result.exit_code == 2
    assert "is a directory" in result.stderr


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    result = CliRunner().invoke(app, ["expand", str(path)])
    assert result.exit_code == 2
    assert "UTF-8" in result.stderr


def test_bad_campaign_as_a_subprocess() -> None:
    """The real entry point: stderr has one line, no traceback, exit code 2."""
    path = BAD_CAMPAIGNS / "misspelt_nested_key.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", "expand", str(path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert "material.youngs_modulos" in proc.stderr
    assert "did you mean 'youngs_modulus'" in proc.stderr
