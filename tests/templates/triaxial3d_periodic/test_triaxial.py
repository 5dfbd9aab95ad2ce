"""triaxial3d_periodic, the 3D triaxial test: a small campaign run for real at h = 1 and 2,
its measures and 3D state in results/, and the state checked against independent
computations from the particles LIGGGHTS wrote (issue 22 item 4)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.stats.curve import read_curve
from tests.conftest import ROOT, need_liggghts, run_and_report_tables, write_yaml

MEASURES = {
    "average_contact_force",
    "deviator_stress",
    "volumetric_strain",
    "e50",
    "peak_deviator_stress",
    "dilatancy_rate",
    "peak_friction_angle",
}

CAMPAIGN = {
    "campaign": "tri",
    "template": "triaxial3d_periodic",
    "mode": "coarse_grain",
    "rule": "exact",
    "scale_factors": [1, 2],
    "seeds": 1,
    "sample": {
        # about 850 spheres at h = 1, 100 at h = 2 (a smaller cell's h = 2 sample jams
        # looser than the target: 40 spheres could not be densified past 0.376)
        "width": "0.04 m",
        "height": "0.04 m",
        "porosity": 0.37,
        "radius": {"min": "0.001 m", "max": "0.002 m"},
    },
    "material": {
        "density": "2650 kg/m^3",
        "youngs_modulus": "1 GPa",
        "poisson_ratio": 0.3,
        "restitution": 0.5,
        "friction": 0.5,
    },
    "loading": {
        "confining_stress": "100 kPa",
        "axial_strain_rate": "0.5 1/s",  # the study's: faster, the servo lags (4 % at 2 1/s)
        "max_axial_strain": 0.045,
    },
    "preparation": {"friction": 0.3, "servo_speed_factor": 5},
    "numerics": {"timestep_fraction": 0.2},
    "output": {"thermo_strain_interval": 0.0002, "dump_strain_interval": 0.001},
    "analysis": {"strain_window": [0.0, 0.002], "series": "thermo", "sample_counts": [1]},
    "execution": {"workers": 2, "timeout": "10 min"},
}


def test_the_template_loads_with_its_measures() -> None:
    shown = CliRunner().invoke(app, ["templates", "show", "triaxial3d_periodic", "--json"])
    assert shown.exit_code == 0, shown.output
    assert set(json.loads(shown.stdout)["measures"]) == MEASURES


def test_the_deck_is_the_periodic_2d_deck_with_its_3d_blocks(tmp_path: Path) -> None:
    """in.triaxial3d_periodic.j2 extends biaxial2d_periodic's deck and overrides the blocks
    3D changes: what it leaves (the consolidation, porosity control and failure reasons of
    biaxial2d's _preparation.j2, the ramp, the contact dump) comes from that deck."""
    source = ROOT / "templates" / "triaxial3d_periodic" / "in.triaxial3d_periodic.j2"
    assert source.read_text().startswith('{% extends "in.biaxial2d_periodic.j2" %}\n')
    campaign = write_yaml(tmp_path / "tri.yaml", {**CAMPAIGN, "scale_factors": [1]})
    result = CliRunner().invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    (run,) = (tmp_path / "out" / "tri" / "runs").iterdir()
    assert sorted(p.name for p in run.iterdir()) == ["in.triaxial3d_periodic", "statepoint.json"]
    deck = (run / "in.triaxial3d_periodic").read_text()
    for line in (
        "boundary        p p p",  # its own blocks
        "fix mom all momentum 1 linear 1 1 1",
        "fix cell all deform 1 x variable v_dLx v_rate_x y variable v_dLy v_rate_y z variable "
        "v_dLz v_rate_z remap v",
        "variable vcap        equal 2.0*${vmax_prep}",  # the 2D deck's
        "label consol_done",
        "variable inramp  equal v_kst<=${n_ramp_stages}",
        "label finish",
    ):
        assert f"\n{line}\n" in deck, line
    for absent in ("read_data", "fix planar", "n_grow", "fix grow", "p p f", "{%", "{{"):
        assert absent not in deck, absent


def _atoms(path: Path) -> tuple[np.ndarray, pd.DataFrame]:
    """The box bounds and the atoms of a one-frame LAMMPS custom dump, read here by hand
    (not by cgscale's parser: an independent reading)."""
    lines = path.read_text().splitlines()
    at = lines.index(next(line for line in lines if line.startswith("ITEM: BOX BOUNDS")))
    box = np.array([[float(v) for v in lines[at + k].split()[:2]] for k in (1, 2, 3)])
    head = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[head].split()[2:]
    rows = [[float(v) for v in line.split()] for line in lines[head + 1 :] if line.strip()]
    return box, pd.DataFrame(rows, columns=names)


def _minimum_image_pairs(xyz: np.ndarray, r: np.ndarray, length: np.ndarray) -> int:
    """Pairs closer than r_i + r_j by the minimum-image distance (all pairs: a test cell)."""
    d = xyz[:, None, :] - xyz[None, :, :]
    d -= length * np.round(d / length)
    dist = np.sqrt((d**2).sum(axis=-1))
    touching = dist < (r[:, None] + r[None, :])
    np.fill_diagonal(touching, False)
    return int(touching.sum() // 2)


def _union_porosity(xyz: np.ndarray, r: np.ndarray, lo: np.ndarray, length: np.ndarray) -> float:
    """1 - the volume fraction of the union of the spheres and their periodic images, by
    Monte Carlo (200,000 points): overlaps counted once, unlike a sum of sphere volumes."""
    rng = np.random.default_rng(0)
    points = lo + rng.random((200_000, 3)) * length
    inside = np.zeros(len(points), dtype=bool)
    for centre, radius in zip(xyz, r, strict=True):
        d = points - centre
        d -= length * np.round(d / length)
        inside |= (d**2).sum(axis=1) < radius**2
    return 1.0 - float(inside.mean())


@pytest.mark.liggghts
def test_a_small_triaxial_campaign_at_two_scale_factors(tmp_path: Path) -> None:
    need_liggghts()
    root = run_and_report_tables(write_yaml(tmp_path / "tri.yaml", CAMPAIGN), tmp_path / "out")
    results = root / "results"
    samples = pd.read_csv(results / "samples.csv").set_index("run_id")
    assert sorted(samples["h"]) == [1.0, 2.0]
    assert {p.name for p in (results / "measures").iterdir()} == MEASURES
    values = {
        m: pd.read_csv(results / "measures" / m / "samples.csv").set_index("run_id")
        for m in MEASURES
    }
    for run_id, row in samples.iterrows():
        run = root / "runs" / str(run_id)
        # the sample is tested at the target porosity, held at sigma_c on every axis
        assert abs(row.porosity - 0.37) <= 0.01, row
        curve = read_curve(run).dropna(subset=["deviator_stress"])
        for lateral in ("s_left", "s_front"):
            assert (curve[lateral] / 1e5 - 1.0).abs().max() < 0.02, (lateral, run_id)
        # the triaxial measures of a dense sample: a peak, then dilation
        peak = values["peak_deviator_stress"].loc[run_id].filter(like="gradient_Pa").iloc[0]
        assert peak == pytest.approx(curve.deviator_stress.max())
        e50 = values["e50"].loc[run_id].filter(like="gradient_Pa").iloc[0]
        assert 0.5 * peak / 0.01 < e50 < 5e9 * 0.1, e50  # half the peak within 1 % strain
        angle = values["peak_friction_angle"].loc[run_id]["gradient"]
        # sin(phi) = q / (s1 + s3) = q / (q + 2 s3) at the peak (s3 held at sigma_c)
        assert np.degrees(np.arcsin(peak / (peak + 2e5))) == pytest.approx(angle, abs=0.5)
        assert 15.0 < angle < 40.0
        assert values["dilatancy_rate"].loc[run_id]["gradient"] > 0.0  # it dilates past the peak
        # the 3D state, against independent computations from the particles at the start
        # of loading: the union of the spheres with their images (Monte Carlo) ...
        box, atoms = _atoms(run / "particles_start.dump")
        xyz = atoms[["x", "y", "z"]].to_numpy()
        r = atoms["radius"].to_numpy()
        length = box[:, 1] - box[:, 0]
        assert row.porosity_global == pytest.approx(
            _union_porosity(xyz, r, box[:, 0], length), abs=0.006
        )
        # ... and the pairs in contact by the minimum-image distance, for the coordination
        # the state computed from the contact dump
        state = json.loads((run / "state.json").read_text())
        pairs = _minimum_image_pairs(xyz, r, length)
        assert state["coordination"] == pytest.approx(2.0 * pairs / len(r), abs=0.02)
        assert 0.001 < row.overlap_mean < 0.02
        # LIGGGHTS' count, as the template estimated it before the run
        done = json.loads((run / "DONE.json").read_text())
        point = json.loads((run / "statepoint.json").read_text())
        assert row.n_particles == done["atoms"] == len(r)
        assert point["expected_particles"] == pytest.approx(done["atoms"], rel=0.02)
    assert (
        samples.loc[samples.h == 1, "n_particles"].iloc[0]
        > 6 * samples.loc[samples.h == 2, "n_particles"].iloc[0]
    )
