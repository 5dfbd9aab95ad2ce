"""The command line through typer's CliRunner and as a subprocess."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale import __version__
from cgscale.cli import app
from tests.conftest import ROOT

runner = CliRunner()


def _json(args: list[str]) -> dict:
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_help_and_version() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0, result.output
    for command in ("rules", "scale", "expand", "pack"):
        assert command in result.stdout
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.stdout.strip() == f"cgscale {__version__}"


def test_scale_exact_h2_table1() -> None:
    data = _json(["scale", "--rule", "exact", "--factor", "2", "--json"])
    assert data["rule"] == "exact" and data["factor"] == 2.0 and data["plane"] is False
    q = data["quantities"]
    expected = {
        "length": 2,
        "time": 2,
        "density": 1,
        "force": 4,
        "stress": 1,
        "strain": 1,
        "kinetic_energy_density": 1,
        "strain_energy_density": 1,
        "mass": 8,
        "velocity": 1,
        "acceleration": 0.5,
        "gravity": 0.5,
        "stiffness": 2,
        "damping_coefficient": 4,
        "energy": 8,
        "time_step": 2,
    }
    for name, value in expected.items():
        assert q[name] == pytest.approx(value), name


def test_scale_plane_force_h() -> None:
    data = _json(["scale", "--rule", "exact", "--factor", "2", "--plane", "--json"])
    assert data["plane"] is True
    assert data["quantities"]["force"] == 2.0
    assert data["quantities"]["stress"] == 1.0


def test_scale_unit() -> None:
    result = runner.invoke(app, ["scale", "--rule", "exact", "--factor", "2", "--unit", "N/m"])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip().endswith("= 2")
    data = _json(["scale", "--rule", "exact", "--factor", "2", "--unit", "N*s/m", "--json"])
    assert data["value"] == 4.0 and data["exponent"] == "2"
    data = _json(["scale", "--rule", "dimensionless", "--factor", "4", "--unit", "s", "--json"])
    assert data["value"] == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["scale", "--rule", "exakt", "--factor", "2"], "did you mean 'exact'"),
        (["scale", "--rule", "exact", "--factor", "-1"], "--factor"),
        (["scale", "--rule", "exact", "--factor", "2", "--unit", "furlongz"], "furlongz"),
        (["scale", "--rule", "exact", "--factor", "2", "--unit", "K"], "temperature"),
    ],
)
def test_scale_bad_input(args: list[str], needle: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert needle in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_scale_table_marks_overrides() -> None:
    result = runner.invoke(app, ["scale", "--rule", "sakai_cgm", "--factor", "2"])
    assert result.exit_code == 0, result.output
    row = next(line for line in result.stdout.splitlines() if " contact_force " in line)
    assert "override" in row and " 8 " in row
    assert "[rho] [L]^4 [T]^-2" in row


def test_rules_json() -> None:
    data = _json(["rules", "--json"])
    names = [r["name"] for r in data["rules"]]
    assert "exact" in names and "sakai_cgm" in names
    sakai = next(r for r in data["rules"] if r["name"] == "sakai_cgm")
    assert sakai["overrides"]["contact_force"] == "3"
    assert sakai["overrides"]["time_step"] == "3/2"
    assert "Sakai" in sakai["citation"]
    result = runner.invoke(app, ["rules"])
    assert result.exit_code == 0 and "Kuwagi" in result.stdout


def test_expand_json(smoke_path: Path) -> None:
    data = _json(["expand", str(smoke_path), "--json"])
    assert data["campaign"] == "smoke"
    assert len(data["runs"]) == 6
    run = data["runs"][0]
    for key in ("run_id", "factor", "seed", "liggghts_seed", "n_particles", "timestep", "steps"):
        assert key in run
    assert {"growth", "consolidation_max", "loading", "thermo", "dump"} <= set(run["steps"])
    assert run["inertial_number"] < 1e-3


def test_expand_table(smoke_path: Path) -> None:
    result = runner.invoke(app, ["expand", str(smoke_path)])
    assert result.exit_code == 0, result.output
    data = _json(["expand", str(smoke_path), "--json"])
    for run in data["runs"]:
        assert run["run_id"] in result.stdout
    assert result.stderr == ""


def test_expand_warns_when_not_quasi_static(smoke_text: str, tmp_path: Path) -> None:
    path = tmp_path / "fast.yaml"
    path.write_text(smoke_text.replace("0.01 1/s", "5 1/s"))
    result = runner.invoke(app, ["expand", str(path)])
    assert result.exit_code == 0, result.output
    assert result.stderr.count("not quasi-static") == 6


def test_pack_json(tmp_path: Path) -> None:
    out = tmp_path / "p.txt"
    args = ["pack", "--width", "1.2", "--height", "2.4 m", "--porosity", "0.2"]
    args += ["--rmin", "2 cm", "--rmax", "0.04", "--factor", "2", "--seed", "3", "--out", str(out)]
    data = _json([*args, "--json"])
    assert set(data) == {"n_particles", "porosity", "rmin", "rmax", "mean_radius", "seconds"}
    assert 0.04 <= data["rmin"] <= data["rmax"] <= 0.08
    assert abs(data["porosity"] - 0.2) < 0.01
    first = out.read_bytes()
    result = runner.invoke(app, args)
    assert result.exit_code == 2 and "exists" in result.stderr  # nothing overwritten
    assert out.read_bytes() == first
    assert runner.invoke(app, [*args, "--force"]).exit_code == 0
    assert out.read_bytes() == first  # deterministic


def test_pack_bad_input(tmp_path: Path) -> None:
    args = ["pack", "--width", "1.2 s", "--height", "2.4", "--porosity", "0.2", "--rmin", "0.02"]
    args += ["--rmax", "0.04", "--out", str(tmp_path / "p.txt")]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert "--width" in result.stderr and "expected [L]" in result.stderr


def test_cgscale_executable_subprocess(smoke_path: Path) -> None:
    exe = shutil.which("cgscale", path=str(Path(sys.executable).parent)) or shutil.which("cgscale")
    assert exe is not None, "the cgscale entry point is not installed"
    env = {**os.environ, "COLUMNS": "200"}
    proc = subprocess.run(
        [exe, "expand", str(smoke_path), "--json"],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert len(json.loads(proc.stdout)["runs"]) == 6
    proc = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=60)
    assert proc.stdout.strip() == f"cgscale {__version__}"
