"""The packing is the template's: the hooks a template's derive.py brings (packing.generate,
packing.count, state.porosity), checked when it loads and when cgscale calls them, and a
small 3D template of its own (spheres in a box) expanded, rendered and packed through them."""

from __future__ import annotations

import inspect
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.deck.sections import HOOKS, TemplateHooks
from cgscale.deck.templates import load_template, load_template_dir
from tests.conftest import ROOT, tiny_raw, write_yaml

BUILTIN = ROOT / "templates"
runner = CliRunner()


def _one_line(result, exit_code: int = 2) -> str:
    assert result.exit_code == exit_code, result.output
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1, line
    return line


def test_the_hooks_are_the_protocols_methods() -> None:
    """HOOKS (what the loader checks) is read off TemplateHooks (what is documented)."""
    for entry, params in HOOKS.items():
        method = getattr(TemplateHooks, entry.split(".", 1)[1])
        assert params == tuple(inspect.signature(method).parameters)[1:]
        assert method.__doc__ and f"``{entry}``" in method.__doc__
    assert HOOKS["packing.generate"] == ("values", "distribution", "seed")
    assert HOOKS["packing.count"] == ("values", "distribution")


def test_the_biaxial_templates_name_their_disc_hooks() -> None:
    for name in ("biaxial2d", "biaxial2d_periodic"):
        template = load_template(name)
        assert template.packing["generate"] == "disc_packing"
        assert template.packing["count"] == "disc_count"
        assert {"disc_packing", "disc_count"} <= set(template.functions)
    # LIGGGHTS inserts the triaxial test's spheres and the hopper's: no packing
    assert load_template("triaxial3d_periodic").packing == {}
    assert load_template("hopper3d").packing == {}


# ---------------------------------------------------------------- bad hooks, one line


def _broken(tmp_path: Path, packing: dict, derive: str = "") -> tuple[Path, Path]:
    """biaxial2d copied, its packing section edited and ``derive`` appended to its derive.py."""
    folder = tmp_path / "broken"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    raw["packing"].update(packing)
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    with (folder / "derive.py").open("a") as f:
        f.write(derive)
    return folder, write_yaml(tmp_path / "c.yaml", tiny_raw(template="./broken"))


@pytest.mark.parametrize(
    ("packing", "derive", "needle"),
    [
        ({"generate": "nope"}, "", "packing.generate: 'nope' is not a function of derive.py"),
        (
            {"count": "radius_mean"},
            "",
            "packing.count: radius_mean() must take 2 arguments (values, distribution)",
        ),
        (
            {"generate": "three"},
            "\n\ndef three(values, distribution):\n    return None\n",
            "packing.generate: three() must take 3 arguments (values, distribution, seed)",
        ),
        ({"width": "width"}, "", "packing.width: unknown key"),
        ({"generat": "disc_packing"}, "", "did you mean 'generate'"),
        ({"values": {"width": "widht"}}, "", "packing.values.width: 'widht' reads 'widht'"),
    ],
)
def test_a_bad_hook_fails_show_and_expand_in_one_line(
    tmp_path: Path, packing: dict, derive: str, needle: str
) -> None:
    folder, campaign = _broken(tmp_path, packing, derive)
    line = _one_line(runner.invoke(app, ["templates", "show", str(folder)]))
    assert needle in line and str(folder / "template.yaml") in line, line
    line = _one_line(runner.invoke(app, ["expand", str(campaign)]))
    assert needle in line and f"{campaign}:2: template:" in line, line


def test_a_packing_without_its_hooks_is_refused(tmp_path: Path) -> None:
    folder, _ = _broken(tmp_path, {})
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    del raw["packing"]["count"]
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    line = _one_line(runner.invoke(app, ["templates", "show", str(folder)]))
    assert "packing.count: required" in line, line


@pytest.mark.parametrize(
    ("returned", "needle"),
    [
        ("'many'", "packing.count: bad_count() returned 'many', not a particle count"),
        ("-3", "bad_count() returned -3, not a particle count"),
        ("2.5", "bad_count() returned 2.5, not a particle count"),
        ("True", "bad_count() returned True, not a particle count"),
        ("values['depth']", "packing.count: bad_count() failed: KeyError: 'depth'"),
    ],
)
def test_a_count_hook_returning_garbage_fails_expand(
    tmp_path: Path, returned: str, needle: str
) -> None:
    derive = f"\n\ndef bad_count(values, distribution):\n    return {returned}\n"
    folder, campaign = _broken(tmp_path, {"count": "bad_count"}, derive)
    assert runner.invoke(app, ["templates", "show", str(folder)]).exit_code == 0
    line = _one_line(runner.invoke(app, ["expand", str(campaign)]))
    assert needle in line and str(folder / "template.yaml") in line, line


GENERATE = """

def bad_packing(values, distribution, seed):
    import numpy as np
    from cgscale.packing import Packing

    n = 4
    positions = np.zeros((n, 2))
    radius = np.full(n, 0.01)
    kind = {kind!r}
    if kind == "list":
        return [(0.0, 0.0, 0.02)] * n
    if kind == "nan":
        positions[1, 0] = np.nan
    if kind == "radius":
        radius[2] = -1.0
    if kind == "empty":
        return Packing(positions=np.zeros((0, 2)), radius=[], seed=seed)
    if kind == "raise":
        raise ValueError("porosity 0.01 is too low for\\n these discs")
    if kind == "mismatch":
        return Packing(positions=positions, radius=radius[:3], seed=seed)
    return Packing(positions=positions, radius=radius, seed=seed)
"""


@pytest.mark.parametrize(
    ("kind", "needle"),
    [
        ("list", "bad_packing() returned list, not a cgscale.packing.Packing"),
        ("nan", "bad_packing() returned positions that are not all finite"),
        ("radius", "bad_packing() returned radii that are not all finite and > 0"),
        ("empty", "bad_packing() returned no particles"),
        ("raise", "packing.generate: bad_packing(): porosity 0.01 is too low for these discs"),
        ("mismatch", "4 positions but 3 radii"),
    ],
)
def test_a_generate_hook_returning_garbage_fails_render(
    tmp_path: Path, kind: str, needle: str
) -> None:
    folder, campaign = _broken(tmp_path, {"generate": "bad_packing"}, GENERATE.format(kind=kind))
    result = runner.invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    line = _one_line(result)
    assert needle in line and f"{folder / 'template.yaml'}: packing.generate" in line, line


def test_the_disc_hook_refuses_a_growth_ratio_that_does_not_undo_its_own(tmp_path: Path) -> None:
    values = {"width": "width", "height": "height", "porosity": "porosity"}
    values["growth_ratio"] = "2 * growth_ratio"
    _, campaign = _broken(tmp_path, {"values": values})
    line = _one_line(runner.invoke(app, ["render", str(campaign), "--out", str(tmp_path / "o")]))
    assert "packing.generate: disc_packing(): growth ratio" in line, line
    assert "does not undo the packing's" in line


# ---------------------------------------------------------------- a template of its own

SPHERES_YAML = """\
schema: 1
description: Spheres on a jittered lattice in a box, for the packing hooks' test.
deck: in.box
completion: {marker: box_done}
keys:
  box:
    keys:
      side: {unit: m, gt: 0}
      fill: {unit: "1", gt: 0, le: 1, default: 1.0}
      timestep: {unit: s, gt: 0, default: 1.0e-6}
  particles:
    keys:
      min: {unit: m, gt: 0}
      max: {unit: m, gt: 0}
parameters:
  side: {quantity: length, level: system, from: box.side}
  fill: {unit: "1", level: system, from: box.fill}
  radius_min: {quantity: length, level: particle, from: particles.min}
  radius_max: {quantity: length, level: particle, from: particles.max}
  timestep: {quantity: time_step, level: particle, from: box.timestep}
packing:
  generate: spheres
  count: sphere_count
  values: {width: side, height: side, depth: side, fill: fill}
  distribution: "'uniform'"
  radius: {min: radius_min, max: radius_max}
steps:
  run: 100
run:
  timestep: timestep
"""

SPHERES_DERIVE = '''\
"""Spheres on a cubic lattice of spacing 2 r_max in a box, jittered, radii drawn."""

from .lattice import sites


def spheres(values, distribution, seed):
    import numpy as np

    from cgscale.packing import Packing

    class Spheres(Packing):
        def columns(self):
            return {**super().columns(), "diameter": 2.0 * self.radius}

        def summary(self):
            volume = 4.0 / 3.0 * np.pi * float(np.sum(self.radius**3))
            box = self.box["width"] * self.box["height"] * self.box["depth"]
            return {**super().summary(), "porosity": 1.0 - volume / box}

    rng = np.random.default_rng(seed)
    lengths = [values.get("depth", values["width"]) if k == "depth" else values[k]
               for k in ("width", "height", "depth")]
    centres = sites(lengths, distribution.rmax, values.get("fill", 1.0))
    radius = distribution.sample(rng, len(centres))
    slack = distribution.rmax - radius
    centres = centres + rng.uniform(-1.0, 1.0, centres.shape) * slack[:, None] * 0.5
    box = dict(zip(("width", "height", "depth"), lengths))
    return Spheres(positions=centres, radius=radius, seed=seed, box=box)


def sphere_count(values, distribution):
    lengths = [values.get("depth", values["width"]) if k == "depth" else values[k]
               for k in ("width", "height", "depth")]
    n = 1
    for length in lengths:
        n *= int(length // (2.0 * distribution.rmax))
    return round(n * values.get("fill", 1.0))
'''

SPHERES_LATTICE = '''\
def sites(lengths, rmax, fill):
    """Centres of the cubic lattice of spacing 2 rmax inside the box, the first fill of them."""
    import numpy as np

    axes = [np.arange(int(L // (2.0 * rmax))) * 2.0 * rmax + rmax for L in lengths]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[: round(len(grid) * fill)]
'''

SPHERES_DECK = """\
read_data spheres.data
run {{ steps.run }}
print "CGSCALE box_done step=$(step)"
"""

SPHERES_DATA = """\
spheres of run {{ run.run_id }}

{{ particles|length }} atoms

0 {{ p.side }} xlo xhi
0 {{ p.side }} ylo yhi
0 {{ p.side }} zlo zhi

Atoms

{% for q in particles -%}
{{ loop.index }} 1 {{ q.diameter }} 2500 {{ q.x }} {{ q.y }} {{ q.z }}
{% endfor -%}
"""


@pytest.fixture
def spheres(tmp_path: Path) -> Path:
    folder = tmp_path / "spheres"
    folder.mkdir()
    (folder / "template.yaml").write_text(SPHERES_YAML)
    (folder / "derive.py").write_text(SPHERES_DERIVE)
    (folder / "lattice.py").write_text(SPHERES_LATTICE)  # imported by derive.py, relatively
    (folder / "in.box.j2").write_text(SPHERES_DECK)
    (folder / "spheres.data.j2").write_text(SPHERES_DATA)
    return folder


def _campaign(tmp_path: Path, mode: str = "coarse_grain", factors=(1, 2)) -> Path:
    raw = {
        "campaign": "box",
        "template": "./spheres",
        "mode": mode,
        "rule": "exact",
        "scale_factors": list(factors),
        "seeds": 1,
        "box": {"side": "0.125 m", "fill": 0.5},  # 8 lattice sites of 2 r_max along a side
        "particles": {"min": "6 mm", "max": "0.0078125 m"},
    }
    return write_yaml(tmp_path / f"box_{mode}.yaml", raw)


def _atoms(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    start = lines.index("Atoms") + 2
    return np.array([[float(v) for v in line.split()] for line in lines[start:] if line])


def test_a_template_with_its_own_3d_packing_expands_and_renders(
    tmp_path: Path, spheres: Path
) -> None:
    template = load_template_dir(spheres)
    assert {"spheres", "sphere_count"} <= set(template.functions)
    assert "sites" not in template.functions  # imported, not the template's own
    campaign = _campaign(tmp_path)
    shown = runner.invoke(app, ["expand", str(campaign), "--json"])
    assert shown.exit_code == 0, shown.output
    counts = [run["n_particles"] for run in json.loads(shown.stdout)["runs"]]
    assert counts == [256, 32]  # 8^3 sites at h = 1, 4^3 at h = 2, half of them
    result = runner.invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    runs = sorted((tmp_path / "out" / "box" / "runs").iterdir())
    by_h = {}
    for run in runs:
        record = json.loads((run / "statepoint.json").read_text())
        by_h[record["factor"]] = (record, _atoms(run / "spheres.data"))
    for h, (record, atoms) in by_h.items():
        assert record["n_particles"] == record["expected_particles"] == len(atoms)
        assert set(record["packing"]) == {
            "n_particles",
            "rmin",
            "rmax",
            "mean_radius",
            "porosity",
            "seconds",
            "width",
            "height",
            "depth",
        }
        assert record["packing"]["width"] == 0.125  # coarse_grain: the box kept
        assert 0.006 * h <= atoms[:, 2].min() / 2 <= atoms[:, 2].max() / 2 <= 0.0078125 * h
        assert (atoms[:, 4:7] > 0).all() and (atoms[:, 4:7] < 0.125).all()
        assert len(np.unique(atoms[:, 6])) > 1  # a third axis
    # the same seed, the same packing: rendering again writes the same bytes
    again = runner.invoke(app, ["render", str(campaign), "--out", str(tmp_path / "again")])
    assert again.exit_code == 0
    for run in runs:
        other = tmp_path / "again" / "box" / "runs" / run.name / "spheres.data"
        assert other.read_bytes() == (run / "spheres.data").read_bytes()


def test_mode_exact_scales_the_templates_h1_packing(tmp_path: Path, spheres: Path) -> None:
    campaign = _campaign(tmp_path, mode="exact", factors=(1, 2))
    result = runner.invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    records = {}
    for run in (tmp_path / "out" / "box" / "runs").iterdir():
        record = json.loads((run / "statepoint.json").read_text())
        records[record["factor"]] = (record, _atoms(run / "spheres.data"))
    (one, a1), (two, a2) = records[1.0], records[2.0]
    assert len(a1) == len(a2) == one["n_particles"]
    assert np.array_equal(a2[:, 4:7], 2.0 * a1[:, 4:7]) and np.array_equal(a2[:, 2], 2 * a1[:, 2])
    assert two["packing"]["depth"] == 2 * one["packing"]["depth"]


def test_cgscale_pack_goes_through_the_hook(tmp_path: Path, spheres: Path) -> None:
    out = tmp_path / "p.txt"
    args = ["pack", "--template", str(spheres), "--width", "0.125", "--height", "0.0625"]
    args += ["--porosity", "0.5", "--rmin", "6 mm", "--rmax", "0.0078125", "--out", str(out)]
    result = runner.invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert set(summary) == {"n_particles", "rmin", "rmax", "mean_radius", "porosity", "seconds"}
    assert summary["n_particles"] == 8 * 4 * 8  # depth: the width, no fill given
    text = out.read_text().splitlines()
    assert text[:4] == ["# cgscale packing v1", "# width 0.125", "# height 0.0625", "# depth 0.125"]
    assert "# columns: x y z r" in text and len(text) == 7 + 256
    # the default: the first built-in template with a packing (the disc packing, as before)
    disc = tmp_path / "d.txt"
    args = ["pack", "--width", "0.6", "--height", "1.2", "--porosity", "0.2"]
    args += ["--rmin", "0.02", "--rmax", "0.04", "--seed", "3", "--out", str(disc)]
    assert runner.invoke(app, args).exit_code == 0
    assert "columns: x y r (final radius; initial radius = r * growth_ratio)" in disc.read_text()
    line = _one_line(runner.invoke(app, [*args, "--force", "--template", "hopper3d"]))
    assert "--template: hopper3d has no packing" in line


def test_the_core_assumes_no_discs() -> None:
    """No module of cgscale/ computes disc areas or hands the deck (x, y, d) tuples: the
    packing is the template's (the normal density's and the Rayleigh time's pi are not)."""
    patterns = [
        r"pi \* (r \* r|\(m \* m|np\.sum|\(hi)",  # a disc's area, E[pi r^2]
        r"\(x, y, (d\b|init)",  # the (x, y, initial diameter) tuple
        r"x, y, d\b",
        r"packing\.(width|height|x|y|r)\b",
        r"generate_packing|expected_count\(width",
    ]
    offenders = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in sorted((ROOT / "cgscale").rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if any(re.search(p, line) for p in patterns)
    ]
    assert offenders == []
