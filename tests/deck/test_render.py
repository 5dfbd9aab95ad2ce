"""Rendering decks: layout, determinism, exact-mode packings, strictness, and a real run."""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.deck import templates as templates_module
from cgscale.deck.render import render_campaign
from cgscale.errors import TemplateError
from cgscale.spec.load import load_campaign, parse_campaign
from tests.conftest import ROOT, need_liggghts

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
RENDERED = {
    "in.biaxial2d",
    "in.biaxial2d_prepare",
    "particles.data",
    "bottom.stl",
    "top.stl",
    "left.stl",
    "right.stl",
}


def _atoms(data_file: Path) -> np.ndarray:
    """Rows (id, type, diameter, density, x, y, z) of a LIGGGHTS data file."""
    lines = data_file.read_text().splitlines()
    start = lines.index("Atoms") + 2
    return np.array([[float(v) for v in line.split()] for line in lines[start:] if line.strip()])


def test_render_layout(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["render", str(TINY), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    runs = sorted((tmp_path / "tiny" / "runs").iterdir())
    assert len(runs) == 1
    run = runs[0]
    assert {p.name for p in run.iterdir()} == RENDERED | {"statepoint.json"}
    record = json.loads((run / "statepoint.json").read_text())
    assert record["run_id"] == run.name
    assert record["deck"] == "in.biaxial2d"
    # the start and length the run's end is checked against: the template's curve.start
    assert record["completion"] == {
        "marker": "loading_done",
        "failure": "run_failed",
        "start_marker": "loading_start",
        "length_key": "n_load",
    }
    assert record["statepoint"]["template"] == "biaxial2d"
    assert record["inertial_number"] < 1e-3 and record["quasi_static"] is True
    atoms = _atoms(run / "particles.data")
    assert len(atoms) == record["n_particles"]
    assert abs(record["n_particles"] - record["expected_particles"]) <= 0.03 * record["n_particles"]
    # every number in the deck comes from the statepoint's parameters
    deck = (run / "in.biaxial2d").read_text()
    p = record["statepoint"]["parameters"]
    assert f"variable dt              index {p['timestep']!r}" in deck
    assert f"variable sigma_c         index {p['confining_stress']!r}" in deck
    assert f"variable n_load          index {record['steps']['loading']}" in deck
    assert (tmp_path / "tiny" / "campaign.json").is_file()


def test_render_is_deterministic(tmp_path: Path) -> None:
    spec = load_campaign(TINY)
    render_campaign(spec, tmp_path / "a")
    render_campaign(spec, tmp_path / "b")
    for a in sorted((tmp_path / "a" / "tiny" / "runs").rglob("*")):
        if a.is_file():
            b = tmp_path / "b" / a.relative_to(tmp_path / "a")
            assert a.read_bytes() == b.read_bytes(), a.name


def test_exact_mode_packing_is_the_h1_packing_scaled(tmp_path: Path) -> None:
    text = TINY.read_text().replace("mode: coarse_grain", "mode: exact")
    text = text.replace("scale_factors: [1]", "scale_factors: [1, 2, 2.2]")
    runs = render_campaign(parse_campaign(text), tmp_path)
    one, two, other = (_atoms(r.run_dir / "particles.data") for r in runs)
    assert len(one) == len(two) == len(other)
    assert np.array_equal(two[:, 4:6], 2.0 * one[:, 4:6])  # exactly, positions
    assert np.array_equal(two[:, 2], 2.0 * one[:, 2])  # and diameters
    assert np.allclose(other[:, 4:6], 2.2 * one[:, 4:6], rtol=1e-15, atol=0)
    # the deck of the twin: lengths and time step doubled, stresses kept
    p1 = json.loads((runs[0].run_dir / "statepoint.json").read_text())["statepoint"]["parameters"]
    p2 = json.loads((runs[1].run_dir / "statepoint.json").read_text())["statepoint"]["parameters"]
    assert p2["width"] == 2 * p1["width"] and p2["timestep"] == 2 * p1["timestep"]
    assert p2["confining_stress"] == p1["confining_stress"]


def test_coarse_grain_packing_enlarges_particles_in_the_same_domain(tmp_path: Path) -> None:
    text = TINY.read_text().replace("scale_factors: [1]", "scale_factors: [1, 2]")
    one, two = (
        json.loads((r.run_dir / "statepoint.json").read_text())
        for r in render_campaign(parse_campaign(text), tmp_path)
    )
    assert one["packing"]["width"] == two["packing"]["width"]
    assert two["packing"]["rmin"] >= 0.04 and one["packing"]["rmax"] <= 0.04
    assert two["n_particles"] == pytest.approx(one["n_particles"] / 4, rel=0.1)


def test_finished_run_is_not_rewritten(tmp_path: Path) -> None:
    spec = load_campaign(TINY)
    (run,) = render_campaign(spec, tmp_path)
    done = run.run_dir / "DONE.json"
    done.write_text('{"status": "done"}\n')
    deck = run.run_dir / "in.biaxial2d"
    deck.write_text("# finished, keep me\n")
    (again,) = render_campaign(spec, tmp_path)
    assert not again.written
    assert deck.read_text() == "# finished, keep me\n"


def test_undeclared_parameter_fails_at_render_time(tmp_path: Path, monkeypatch) -> None:
    copy = tmp_path / "templates"
    shutil.copytree(templates_module.templates_dir(), copy)
    deck = copy / "biaxial2d" / "in.biaxial2d.j2"
    deck.write_text(deck.read_text() + "variable extra index {{ p.rolling_friction }}\n")
    monkeypatch.setattr(templates_module, "templates_dir", lambda: copy)
    with pytest.raises(TemplateError, match=r"rolling_friction.*declared in template\.yaml"):
        render_campaign(load_campaign(TINY), tmp_path / "out")
    result = CliRunner().invoke(app, ["render", str(TINY), "--out", str(tmp_path / "out")])
    assert result.exit_code == 1
    assert "rolling_friction" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_servo_speed_limit_checked_before_liggghts(tmp_path: Path) -> None:
    text = TINY.read_text().replace("100 kPa", "50 MPa")
    with pytest.raises(TemplateError, match=r"skin / \(2 dt\) = .* of the loading"):
        render_campaign(parse_campaign(text), tmp_path)
    # the preparation's walls against the preparation's (thicker) skin: its own check
    text = TINY.read_text().replace(
        "  porosity_control: false", "  porosity_control: false\n  servo_speed_factor: 1000"
    )
    with pytest.raises(TemplateError, match="the preparation's servo velocity"):
        render_campaign(parse_campaign(text), tmp_path / "prep")


def test_preparation_servo_gain_holds_the_walls_correction_per_step(tmp_path: Path) -> None:
    """kp of the preparation's walls is 5 while kp vel_max dt is at most its value at
    servo_speed_factor 5 and 0.2 of the contact time, lowered in proportion above; the
    loading's stays 5."""

    def gains(fraction: str, speed: str = "5") -> tuple[float, float]:
        text = TINY.read_text().replace(
            "  porosity_control: false",
            f"  porosity_control: false\n  timestep_fraction: {fraction}"
            f"\n  servo_speed_factor: {speed}",
        )
        (run,) = render_campaign(parse_campaign(text), tmp_path / f"{fraction}_{speed}")
        found = []
        for deck in ("in.biaxial2d_prepare", "in.biaxial2d"):
            (line,) = [
                x
                for x in (run.run_dir / deck).read_text().splitlines()
                if x.startswith("variable kp_servo ")
            ]
            found.append(float(line.split()[-1]))
        return found[0], found[1]

    assert gains("0.1") == (5.0, 5.0)
    assert gains("0.2") == (5.0, 5.0)
    prepare, load = gains("0.3")
    assert prepare == pytest.approx(5.0 * 0.2 / 0.3) and load == 5.0
    # slower walls leave room for a longer step, faster ones need a lower gain
    assert gains("0.3", speed="1") == (5.0, 5.0)
    assert gains("0.2", speed="10")[0] == pytest.approx(2.5)


def _thermo(screen: Path) -> tuple[list[str], np.ndarray]:
    """Thermo rows of a screen file, the first (repeated) row of each run dropped."""
    names: list[str] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    skip_first = False
    for line in screen.read_text().splitlines():
        fields = line.split()
        if fields[:1] == ["Step"]:
            header = names = fields
            skip_first = True
        elif line.startswith("Loop time"):
            header = None
        elif header and len(fields) == len(header):
            if not skip_first:
                rows.append([float(v) for v in fields])
            skip_first = False
    return names, np.array(rows)


@pytest.mark.liggghts
def test_tiny_biaxial_runs_by_hand(tmp_path: Path) -> None:
    """The rendered decks run with plain `liggghts -in` in their directory, without cgscale:
    the preparation (it writes prepared.restart there), then the loading."""
    need_liggghts()
    (run,) = render_campaign(load_campaign(TINY), tmp_path)
    start = time.monotonic()
    with (run.run_dir / "screen.txt").open("w") as screen:
        for deck, log in (("in.biaxial2d_prepare", "log.liggghts"), ("in.biaxial2d", "log.2")):
            proc = subprocess.run(
                ["stdbuf", "-oL", "liggghts", "-in", deck, "-log", log],
                cwd=run.run_dir,
                stdout=screen,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                timeout=120,
            )
            if proc.returncode != 0:
                break
    wall = time.monotonic() - start
    text = (run.run_dir / "screen.txt").read_text(errors="replace")
    assert proc.returncode == 0, text[-2000:]
    assert (run.run_dir / "prepared.restart").is_file()
    assert "ERROR" not in text
    assert wall < 60
    assert "CGSCALE consolidation_done" in text and "CGSCALE loading_done" in text
    names, rows = _thermo(run.run_dir / "screen.txt")
    col = {n: i for i, n in enumerate(names)}
    loading = rows[rows[:, col["phase"]] == 3]
    assert len(loading) >= 50
    eps, force = loading[:, col["eps"]], loading[:, col["fn_mean"]]
    assert eps[-1] >= 0.01
    slope = np.polyfit(eps, force, 1)[0]
    assert slope > 0 and force[-1] > force[0]
    sigma_c = 1e5
    for wall_name in ("s_left", "s_right"):
        assert np.abs(loading[:, col[wall_name]] / sigma_c - 1).max() < 0.05, wall_name
    assert loading[:, col["zmax"]].max() == 0.0  # planar
    assert len(set(rows[:, col["Atoms"]])) == 1  # nothing lost
    assert (run.run_dir / "contacts.dump").stat().st_size > 0


@pytest.mark.liggghts
def test_run_one_cli_done_then_kept(tmp_path: Path) -> None:
    need_liggghts()
    (run,) = render_campaign(load_campaign(TINY), tmp_path)
    result = CliRunner().invoke(app, ["run-one", str(run.run_dir)])
    assert result.exit_code == 0, result.output
    done = json.loads((run.run_dir / "DONE.json").read_text())
    assert done["status"] == "done" and done["liggghts_version"].startswith("LIGGGHTS")
    record = json.loads((run.run_dir / "statepoint.json").read_text())
    markers = (run.run_dir / "screen.txt").read_text()
    assert f"n_load={record['steps']['loading']}" in markers
    before = (run.run_dir / "DONE.json").read_bytes()
    screen_mtime = (run.run_dir / "screen.txt").stat().st_mtime_ns
    again = CliRunner().invoke(app, ["run-one", str(run.run_dir), "--json"])
    assert again.exit_code == 0
    assert json.loads(again.stdout) == done  # the existing record, returned as it is
    assert (run.run_dir / "DONE.json").read_bytes() == before
    assert (run.run_dir / "screen.txt").stat().st_mtime_ns == screen_mtime  # not run again
    plain = CliRunner().invoke(app, ["run-one", str(run.run_dir)])
    assert "done (already done)" in plain.stdout


@pytest.mark.liggghts
def test_run_one_cli_quotes_liggghts_error(tmp_path: Path) -> None:
    """A deck with a deliberate error: FAILED.json quotes LIGGGHTS's ERROR line."""
    need_liggghts()
    (run,) = render_campaign(load_campaign(TINY), tmp_path)
    deck = run.run_dir / "in.biaxial2d"
    deck.write_text(
        deck.read_text().replace("fix integr all nve/sphere", "fix integr all nve/spheer")
    )
    result = CliRunner().invoke(app, ["run-one", str(run.run_dir)])
    assert result.exit_code == 1
    failed = json.loads((run.run_dir / "FAILED.json").read_text())
    assert failed["status"] == "failed"
    assert 'ERROR: Invalid fix style: "nve/spheer"' in failed["reason"]
    assert "\n" not in failed["reason"]
    assert 0 < len(failed["screen_tail"]) <= 30
    assert "Invalid fix style" in result.stderr
    assert not (run.run_dir / "DONE.json").exists()
    # fixed and retried: the first attempt's outputs are kept aside, the record counts attempts
    deck.write_text(deck.read_text().replace("nve/spheer", "nve/sphere"))
    assert CliRunner().invoke(app, ["run-one", str(run.run_dir)]).exit_code == 0
    done = json.loads((run.run_dir / "DONE.json").read_text())
    assert done["attempt"] == 2
    first = run.run_dir / "attempts" / "1"
    assert json.loads((first / "FAILED.json").read_text())["reason"] == failed["reason"]
    assert "Invalid fix style" in (first / "screen.txt").read_text(errors="replace")
    assert not (run.run_dir / "FAILED.json").exists()
    assert (run.run_dir / "particles.data").exists()  # inputs stay in place


@pytest.mark.liggghts
def test_unconsolidated_run_fails(tmp_path: Path) -> None:
    """Consolidation cut short by its maximum duration: no loading, the run is not done."""
    need_liggghts()
    text = TINY.read_text() + "consolidation:\n  max_duration: 2 ms\n"
    (run,) = render_campaign(parse_campaign(text), tmp_path)
    result = CliRunner().invoke(app, ["run-one", str(run.run_dir), "--timeout", "2 min"])
    assert result.exit_code == 1
    failed = json.loads((run.run_dir / "FAILED.json").read_text())
    assert "consolidation_failed" in failed["reason"]
