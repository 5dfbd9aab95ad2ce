"""The recorded sample state, recomputed independently from each run's own dump and log."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from cgscale.deck.templates import load_template
from cgscale.parse.log import iter_markers
from cgscale.stats.state import coordination
from tests.conftest import ROOT, need_liggghts, run_and_report_tables
from tests.parse.test_parse_dump import tiny_campaign  # noqa: F401  (fixture)

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
#: the disc geometry the biaxial templates' state.porosity (disc_porosity) is made of
DISCS = load_template("biaxial2d").functions
disc_rectangle_area = DISCS["disc_rectangle_area"]


def porosity(x, y, r, region, cell=None, periodic=(False, False)):
    return DISCS["disc_rectangle_porosity"](x, y, r, region, cell or region, periodic)


# ---------------------------------------------------------------- geometry, no LIGGGHTS


def _grid_area(x: float, y: float, r: float, rect: tuple[float, float, float, float]) -> float:
    n = 1200
    gx = np.linspace(rect[0], rect[1], n, endpoint=False) + (rect[1] - rect[0]) / (2 * n)
    gy = np.linspace(rect[2], rect[3], n, endpoint=False) + (rect[3] - rect[2]) / (2 * n)
    xx, yy = np.meshgrid(gx, gy)
    inside = (xx - x) ** 2 + (yy - y) ** 2 <= r * r
    return float(inside.mean() * (rect[1] - rect[0]) * (rect[3] - rect[2]))


def test_disc_rectangle_area_against_a_fine_grid() -> None:
    rng = np.random.default_rng(7)
    cases = 0
    while cases < 60:
        r = rng.uniform(0.2, 1.0)
        x, y = rng.uniform(-1.2, 1.2, 2)
        rect = (-0.5, rng.uniform(-0.4, 1.5), -0.7, rng.uniform(-0.6, 1.2))
        if rect[1] <= rect[0] or rect[3] <= rect[2]:
            continue
        exact = disc_rectangle_area(np.array([x]), np.array([y]), np.array([r]), rect)[0]
        assert exact == pytest.approx(_grid_area(x, y, r, rect), abs=3e-4 * math.pi * r * r)
        cases += 1
    # inside, outside, half, quarter
    one = np.array([1.0])
    assert disc_rectangle_area(np.zeros(1), np.zeros(1), one, (-2, 2, -2, 2))[0] == pytest.approx(
        math.pi
    )
    assert disc_rectangle_area(np.zeros(1), np.zeros(1), one, (3, 4, 3, 4))[0] == 0.0
    assert disc_rectangle_area(np.zeros(1), np.zeros(1), one, (0, 2, -2, 2))[0] == pytest.approx(
        math.pi / 2
    )
    assert disc_rectangle_area(np.zeros(1), np.zeros(1), one, (0, 2, 0, 2))[0] == pytest.approx(
        math.pi / 4
    )


def test_periodic_images_count_whole_discs() -> None:
    x, y, r = np.array([0.05, 0.5]), np.array([0.5, 0.98]), np.array([0.1, 0.1])
    cell = (0.0, 1.0, 0.0, 1.0)
    assert porosity(x, y, r, cell, cell, (True, True)) == pytest.approx(1 - 2 * math.pi * 0.01)
    assert porosity(x, y, r, cell, cell) > 1 - 2 * math.pi * 0.01  # cut at the sides


def test_mechanical_coordination_drops_rattlers() -> None:
    ids = np.arange(1, 7)
    # a triangle 1-2-3, 4 hanging on 3, 5 and 6 free
    id1, id2 = np.array([1, 2, 3, 3]), np.array([2, 3, 1, 4])
    z, z_m = coordination(ids, id1, id2)
    assert z == pytest.approx(8 / 6)
    assert z_m == pytest.approx((8 - 1) / (6 - 2 - 1))


# ---------------------------------------------------------------- real runs


def _independent_state(run_dir: Path, walls: bool) -> dict[str, float]:
    """Porosities by a fine grid, coordination and overlaps by plain counting."""
    marker = next(m for m in iter_markers(run_dir / "log.liggghts") if m.event == "loading_start")
    cell = tuple(float(marker.fields[k]) for k in ("xlo", "xhi", "ylo", "yhi"))
    lines = (run_dir / "particles_start.dump").read_text().splitlines()
    columns = lines[8].split()[2:]
    atoms = pd.DataFrame([[float(v) for v in line.split()] for line in lines[9:]], columns=columns)
    r_max = atoms["radius"].max()
    margin = 4 * r_max if walls else 0.0
    bulk = (cell[0] + margin, cell[1] - margin, cell[2] + margin, cell[3] - margin)
    n = 2000

    def grid_porosity(rect: tuple[float, ...]) -> float:
        """Cover fraction of a fine grid of cell centres, disc by disc in its bounding box."""
        dx, dy = (rect[1] - rect[0]) / n, (rect[3] - rect[2]) / n
        gx = rect[0] + dx * (np.arange(n) + 0.5)
        gy = rect[2] + dy * (np.arange(n) + 0.5)
        covered = 0
        lx, ly = cell[1] - cell[0], cell[3] - cell[2]
        shifts = [(a, b) for a in (-lx, 0, lx) for b in (-ly, 0, ly)] if not walls else [(0, 0)]
        for p in atoms.itertuples():
            for sx, sy in shifts:
                cx, cy, r = p.x + sx, p.y + sy, p.radius
                i0, i1 = np.searchsorted(gx, [cx - r, cx + r])
                j0, j1 = np.searchsorted(gy, [cy - r, cy + r])
                if i0 >= i1 or j0 >= j1:
                    continue
                xx, yy = np.meshgrid(gx[i0:i1], gy[j0:j1])
                covered += int(((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r).sum())
        return 1.0 - covered / (n * n)  # overlapping discs counted twice, as cgscale does

    step = int(marker.fields["step"])
    text = (run_dir / "contacts.dump").read_text().splitlines()
    i = 0
    contacts: list[list[float]] = []
    while i < len(text):
        frame_step, count = int(text[i + 1]), int(text[i + 3])
        if frame_step == step:
            contacts = [[float(v) for v in line.split()] for line in text[i + 9 : i + 9 + count]]
            break
        i += 9 + count
    pairs = np.array(contacts)
    ids, radius = (
        atoms["id"].astype(int).to_numpy(),
        dict(zip(atoms["id"], atoms["radius"], strict=True)),
    )
    degree = {int(k): 0 for k in ids}
    for a, b in pairs[:, :2].astype(int):
        degree[a] += 1
        degree[b] += 1
    rattlers = [k for k, d in degree.items() if d < 2]
    n1 = sum(1 for k in rattlers if degree[k] == 1)
    overlap = [row[5] / (0.5 * (radius[row[0]] + radius[row[1]])) for row in contacts]
    return {
        "porosity_global": grid_porosity(cell),
        "porosity_bulk": grid_porosity(bulk),
        "coordination": 2 * len(pairs) / len(ids),
        "coordination_mechanical": (2 * len(pairs) - n1) / (len(ids) - len(rattlers)),
        "overlap_mean": float(np.mean(overlap)),
        "overlap_max": float(np.max(overlap)),
    }


@pytest.mark.liggghts
@pytest.mark.parametrize("template", ["biaxial2d", "biaxial2d_periodic"])
def test_state_recorded_and_recomputed(tmp_path: Path, template: str) -> None:
    need_liggghts()
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign="state", template=template, seeds=1, scale_factors=[1, 2])
    campaign = tmp_path / "state.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    root = run_and_report_tables(campaign, tmp_path)
    samples = pd.read_csv(root / "results" / "samples.csv")
    assert len(samples) == 2
    for row in samples.itertuples():
        run_dir = root / "runs" / row.run_id
        state = json.loads((run_dir / "state.json").read_text())
        mine = _independent_state(run_dir, walls=template == "biaxial2d")
        assert row.porosity == row.porosity_bulk  # the default basis
        assert row.porosity_global == pytest.approx(mine["porosity_global"], abs=1.5e-3)
        assert row.porosity_bulk == pytest.approx(mine["porosity_bulk"], abs=1.5e-3)
        for key in ("coordination", "coordination_mechanical", "overlap_mean", "overlap_max"):
            assert getattr(row, key) == pytest.approx(mine[key], rel=1e-9), key
        markers = {m.event: m for m in iter_markers(run_dir / "log.liggghts")}
        start = int(markers["loading_start"].fields["step"])
        assert row.steps_preparation == start
        assert row.steps_loading == int(markers["loading_done"].fields["step"]) - start
        for wall in ("s_left", "s_right"):
            assert abs(state["stress_ratios"][wall] - 1) < 0.03
        assert 0 <= state["values"]["kinetic_energy_ratio"] < 1
        if template == "biaxial2d_periodic":
            assert row.porosity_bulk == row.porosity_global  # no walls: the whole cell
        else:
            assert row.porosity_bulk != row.porosity_global
    table = pd.read_csv(root / "results" / "state.csv")
    assert {"porosity_bulk", "coordination", "preparation_share", "s_top_ratio"} <= set(
        table["quantity"]
    )
    at_1 = table[(table["h"] == 1) & (table["quantity"] == "porosity_bulk")]
    assert at_1["mean"].iloc[0] == pytest.approx(samples[samples.h == 1].porosity_bulk.iloc[0])
    assert "porosity bulk" in (root / "results" / "state.md").read_text()
    summary = json.loads((root / "results" / "summary.json").read_text())
    assert summary["state"]["porosity_basis"] == "bulk"


@pytest.mark.liggghts
def test_global_basis_reports_the_wall_to_wall_porosity(tmp_path: Path) -> None:
    need_liggghts()
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign="basis", seeds=1)
    raw["sample"]["porosity_basis"] = "global"
    campaign = tmp_path / "basis.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    samples = pd.read_csv(run_and_report_tables(campaign, tmp_path) / "results" / "samples.csv")
    assert (samples["porosity"] == samples["porosity_global"]).all()


@pytest.mark.liggghts
def test_a_lower_preparation_friction_makes_denser_samples(tmp_path: Path) -> None:
    """preparation.friction: growth and consolidation at mu_prep, mu restored (and the sample
    consolidated again) before loading; the same packings come out denser at mu_prep < mu."""
    need_liggghts()
    porosity = {}
    for name, prep in (("base", {}), ("low", {"friction": 0.1})):
        raw = yaml.safe_load(TINY.read_text())
        raw.update(campaign=name, seeds=2)
        if prep:  # beside the tiny campaign's porosity_control: false
            raw["preparation"] = {**raw["preparation"], **prep}
        campaign = tmp_path / f"{name}.yaml"
        campaign.write_text(yaml.safe_dump(raw))
        samples = pd.read_csv(run_and_report_tables(campaign, tmp_path) / "results" / "samples.csv")
        porosity[name] = samples.sort_values("seed")["porosity_bulk"].to_numpy()
        for run_id in samples["run_id"]:
            run_dir = tmp_path / name / "runs" / run_id
            events = {m.event for m in iter_markers(run_dir / "log.liggghts")}
            assert ("friction_restored" in events) == bool(prep)
            deck = (run_dir / "in.biaxial2d_prepare").read_text()  # the preparation's deck
            assert ("variable mu_prep         index 0.1\n" in deck) == bool(prep)
            # the loading starts at the test's friction, whatever the preparation's
            loading = (run_dir / "in.biaxial2d").read_text()
            assert "variable mu_start        index 0.5\n" in loading
    assert (porosity["low"] < porosity["base"] - 0.01).all(), porosity


def test_a_stiff_material_renders_hard_particles(tmp_path: Path) -> None:
    from cgscale.deck.render import render_campaign
    from cgscale.spec.load import parse_campaign

    for modulus, expected in (("100 MPa", False), ("2 GPa", True)):
        text = TINY.read_text().replace("youngs_modulus: 100 MPa", f"youngs_modulus: {modulus}")
        (run,) = render_campaign(parse_campaign(text, TINY), tmp_path / modulus.replace(" ", ""))
        assert ("hard_particles  yes" in (run.run_dir / "in.biaxial2d").read_text()) == expected


@pytest.mark.liggghts
def test_a_run_without_its_particle_dump_keeps_the_report(
    tiny_campaign: Path,  # noqa: F811
    tmp_path: Path,
) -> None:
    """A done run whose state cannot be recorded still gives its measures; its state
    columns are empty and a note says why."""
    import shutil

    from cgscale.stats import build_report

    campaign = tmp_path / "tiny"
    shutil.copytree(tiny_campaign, campaign)
    broken = sorted((campaign / "runs").iterdir())[0]
    (broken / "particles_start.dump").unlink()
    (broken / "state.json").unlink(missing_ok=True)
    summary = build_report(campaign, figures=False)
    samples = pd.read_csv(campaign / "results" / "samples.csv").set_index("run_id")
    assert math.isnan(samples.loc[broken.name, "porosity_global"])
    # (a bulk region can be empty: 2 largest diameters from each wall of a narrow h = 2 sample)
    assert samples.drop(index=broken.name)["porosity_global"].notna().all()
    assert samples.loc[broken.name, "gradient_N"] > 0
    assert any("without a recorded sample state" in n for n in summary.notes)
    assert not (broken / "state.json").exists()


@pytest.mark.liggghts
def test_a_run_recorded_before_its_template_named_a_porosity_function(
    tiny_campaign: Path,  # noqa: F811
    tmp_path: Path,
) -> None:
    """A run whose statepoint.json has no state.porosity (rendered before the template
    named one) gets the porosities of the function its template names now, the same as a
    run that names it; with no template to ask, one line says what is missing."""
    import shutil

    from cgscale.stats.errors import StatsError
    from cgscale.stats.state import sample_state

    run = tmp_path / "run"
    shutil.copytree(sorted((tiny_campaign / "runs").iterdir())[0], run)
    current = sample_state(run)
    record = json.loads((run / "statepoint.json").read_text())
    assert record["state"].pop("porosity") == "disc_porosity"
    (run / "statepoint.json").write_text(json.dumps(record))
    old = sample_state(run)
    for key in ("porosity_global", "porosity_bulk"):
        assert old[key] == current[key]
    record["template_path"] = str(tmp_path / "no_template_here")
    (run / "statepoint.json").write_text(json.dumps(record))
    with pytest.raises(StatsError, match="names no porosity function"):
        sample_state(run)
