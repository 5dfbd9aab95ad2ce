"""A template written from the documentation alone (docs/templates.md, "A complete small
template"): a 3D, gravity-driven test with no packing, no sample state, a curve over time
and a value measure, built from the page's blocks in a temporary folder, run for real at
h = 1 and 2, its measure in results/."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.stats.curve import read_curve
from tests.conftest import ROOT, need_liggghts

PAGE = ROOT / "docs" / "templates.md"


def _blocks() -> dict[str, str]:
    """The page's blocks marked ``<!-- settle3d: NAME -->``, by NAME."""
    text = PAGE.read_text(encoding="utf-8")
    found = re.findall(r"<!-- settle3d: (\S+) -->\n```\w*\n(.*?)\n```", text, flags=re.S)
    return {name: body + "\n" for name, body in found}


def test_the_page_holds_the_whole_template() -> None:
    assert set(_blocks()) == {"template.yaml", "in.settle.j2", "derive.py", "settle.yaml"}


@pytest.mark.liggghts
def test_a_template_from_the_documentation_runs_at_two_scale_factors(tmp_path: Path) -> None:
    need_liggghts()
    blocks = _blocks()
    folder = tmp_path / "settle3d"
    folder.mkdir()
    (folder / "template.yaml").write_text(blocks["template.yaml"])
    (folder / "in.settle.j2").write_text(blocks["in.settle.j2"])
    (folder / "derive.py").write_text(blocks["derive.py"])
    campaign = tmp_path / "settle.yaml"
    campaign.write_text(blocks["settle.yaml"])
    shown = CliRunner().invoke(app, ["templates", "show", str(folder), "--json"])
    assert shown.exit_code == 0, shown.output
    assert "bed_height" in json.loads(shown.stdout)["measures"]

    result = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    root = tmp_path / "out" / "settle"
    samples = pd.read_csv(root / "results" / "measures" / "bed_height" / "samples.csv")
    assert sorted(samples["h"]) == [1.0, 1.0, 2.0, 2.0]
    for row in samples.itertuples():
        # the measure is the curve's bed height at 0.45 s of settling, a fraction of the box
        curve = read_curve(root / "runs" / row.run_id).dropna(subset=["bed_height"])
        assert row.gradient_m == pytest.approx(np.interp(0.45, curve.time, curve.bed_height))
        assert 0.02 < row.gradient_m < 0.3
        # gravity at particle level: scaled by the exact laws, g / h
        point = json.loads((root / "runs" / row.run_id / "statepoint.json").read_text())
        gravity = point["statepoint"]["parameters"]["gravity"]
        assert gravity == pytest.approx(9.81 / row.h)
        # LIGGGHTS inserted the particles: about h^-3 as many at h = 2
        screen = (root / "runs" / row.run_id / "screen.txt").read_text()
        inserted = int(re.findall(r"^\s*\d+\s+\d\s+\S+\s+(\d+)\s", screen, flags=re.M)[-1])
        assert (800 < inserted < 1600) if row.h == 1 else (100 < inserted < 200), inserted
        # ... and the run's record and the samples count them (no packing of cgscale's)
        done = json.loads((root / "runs" / row.run_id / "DONE.json").read_text())
        assert done["atoms"] == inserted == row.n_particles
    # the state in 3D, by the template's own function, recomputed here from its dump
    state = pd.read_csv(root / "results" / "samples.csv").set_index("run_id")
    for run_id, row in state.iterrows():
        dump = (root / "runs" / str(run_id) / "bed.dump").read_text().splitlines()
        start = [line.strip() for line in dump].index("ITEM: ATOMS id x y z radius") + 1
        spheres = np.array([[float(v) for v in line.split()] for line in dump[start:]])
        x, y, z, r = spheres[:, 1], spheres[:, 2], spheres[:, 3], spheres[:, 4]
        screen = (root / "runs" / str(run_id) / "screen.txt").read_text()
        top = float(re.findall(r"CGSCALE settle_done .* zhi=(\S+)", screen)[-1])
        assert top == pytest.approx(float((z + r).max()), abs=1e-6)  # the highest top
        d = 2.0 * r.max()
        inside = (x >= d) & (x <= 0.1 - d) & (y >= d) & (y <= 0.1 - d) & (z >= d) & (z <= top - d)
        volume = (0.1 - 2 * d) ** 2 * (top - 2 * d)
        expected = 1.0 - (4.0 / 3.0) * np.pi * (r[inside] ** 3).sum() / volume
        assert row.porosity == pytest.approx(expected, rel=1e-6), run_id
        assert 0.3 < row.porosity < 0.5 and row.coordination != row.coordination  # no contacts
    assert (root / "results" / "index.html").is_file()
