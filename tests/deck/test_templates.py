"""Templates as self-describing plugins (cgscale.deck.templates): expressions, discovery,
schema, extends, a user's own template run with the real LIGGGHTS, and a core that names no
template. The physics of each built-in template is tested under tests/templates/<name>/."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.deck import templates as templates_module
from cgscale.deck.expressions import ExpressionError, evaluate, format_message, names_in
from cgscale.deck.render import render_campaign
from cgscale.deck.templates import load_template, resolve_template
from cgscale.errors import SpecError, TemplateError
from cgscale.spec.load import load_campaign, parse_campaign
from cgscale.stats import read_curve
from tests.conftest import ROOT, need_liggghts, tiny_raw, write_yaml

BUILTIN = ROOT / "templates"


# ---------------------------------------------------------------- expressions


def test_expressions_compute_and_refuse() -> None:
    scope = {"a": 2.0, "s": {"r": {"min": 0.5, "mean": None}}, "w": [0.0, 0.5]}
    assert evaluate("2 * s.r.min + a ** 2", scope) == 5.0
    assert evaluate("s.r.mean or 3", scope) == 3
    assert evaluate("1 if s.r.mean is None else 2", scope) == 1
    assert evaluate("w[1] <= a and not a < 1", scope) is True
    assert evaluate("sqrt(pi) * 0 + rayleigh_time(0.02, 2650, 1e8, 0.3)", scope) > 0
    assert evaluate("ceil_steps(3.0000000000001)", {}) == 3
    assert names_in("2 * s.r.min + sqrt(a)") == {"s.r.min", "a"}
    for bad, why in (
        ("a.__class__", "not allowed"),
        ("[x for x in w]", "not allowed"),
        ("max(a, key=a)", "keyword"),
        ("b + 1", "'b' is not defined"),
        ("s.r.max", "not defined"),
        ("a / 0", "division"),
        ("lambda: 1", "not allowed"),
        ("1 +", "not a valid expression"),
    ):
        with pytest.raises(ExpressionError, match=why):
            evaluate(bad, scope)
    assert format_message("{a / 4:.2f} m and {w[1]:g}", scope) == "0.50 m and 0.5"


# ---------------------------------------------------------------- discovery and listing


def test_templates_json_lists_the_builtins() -> None:
    result = CliRunner().invoke(app, ["templates", "--json"])
    assert result.exit_code == 0, result.output
    found = {t["name"]: t for t in json.loads(result.stdout)["templates"]}
    assert {"biaxial2d", "biaxial2d_periodic"} <= set(found)
    for name in ("biaxial2d", "biaxial2d_periodic"):
        assert found[name]["source"] == "builtin" and found[name]["error"] is None
        assert "average_contact_force" in found[name]["measures"]
        assert "deviator_stress" in found[name]["measures"]


def test_templates_show_prints_keys_parameters_and_measures() -> None:
    result = CliRunner().invoke(app, ["templates", "show", "biaxial2d", "--json"])
    assert result.exit_code == 0, result.output
    info = json.loads(result.stdout)
    keys = {k["key"]: k for k in info["keys"]}
    assert keys["material.contact"]["accepts"].startswith("one of hertz, hooke")
    assert "required" in keys["sample.width"]["accepts"]
    params = {p["name"]: p for p in info["parameters"]}
    assert params["normal_stiffness"]["when"] == "material.contact == 'hooke'"
    assert params["timestep"]["quantity"] == "time_step"
    assert info["measures"]["deviator_stress"]["level"] == "system"
    text = CliRunner().invoke(app, ["templates", "show", "biaxial2d_periodic"])
    assert text.exit_code == 0 and "volumetric_strain" in text.stdout
    missing = CliRunner().invoke(app, ["templates", "show", "biaxial3d"])
    assert missing.exit_code == 2 and "did you mean 'biaxial2d'" in missing.stderr


def test_template_path_variable_comes_before_the_builtins(tmp_path: Path, monkeypatch) -> None:
    shutil.copytree(BUILTIN / "biaxial2d", tmp_path / "mine" / "biaxial2d")
    shutil.copytree(BUILTIN / "biaxial2d", tmp_path / "mine" / "drum")
    monkeypatch.setenv("CGSCALE_TEMPLATE_PATH", str(tmp_path / "mine"))
    found = {f.name: f for f in templates_module.available()}
    assert found["biaxial2d"].source == "env"
    shadowed = [p.resolve() for p in found["biaxial2d"].shadowed]
    assert shadowed == [(BUILTIN / "biaxial2d").resolve()]
    assert found["drum"].path == tmp_path / "mine" / "drum"
    assert resolve_template("drum").source == "env"
    spec = parse_campaign(yaml.safe_dump(tiny_raw(template="drum")), tmp_path / "c.yaml")
    assert spec.template == "drum"


def test_an_edit_of_the_template_changes_the_run_ids(tmp_path: Path) -> None:
    folder = tmp_path / "mine"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    campaign = write_yaml(tmp_path / "c.yaml", tiny_raw(template="./mine"))
    from cgscale.expand import expand

    spec = load_campaign(campaign)
    first = [p.run_id for p in expand(spec)]
    deck = folder / "in.biaxial2d.j2"
    deck.write_text(deck.read_text() + "# an edit\n")
    assert [p.run_id for p in expand(spec)] != first
    assert expand(spec)[0].statepoint["template"] == "mine"


# ---------------------------------------------------------------- bad templates, bad keys


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda t: t.update(bogus=1), "unknown sections ['bogus']"),
        (lambda t: t["parameters"]["width"].pop("level"), "parameters.width: level must be"),
        (lambda t: t["parameters"]["width"].update({"from": "sample.width +"}), "not a valid"),
        (lambda t: t["keys"]["sample"]["keys"]["width"].pop("unit"), "give a unit"),
        (lambda t: t["measures"]["deviator_stress"].pop("gradient"), "give exactly one of"),
        # a secant takes the fraction of the peak it reaches, in (0, 1]; nothing else takes it
        (
            lambda t: t["measures"]["deviator_stress"].update(
                secant=t["measures"]["deviator_stress"].pop("gradient") | {"fraction": 1.5}
            ),
            "measures.deviator_stress.secant.fraction: the fraction of the peak, in (0, 1]",
        ),
        (
            lambda t: t["measures"]["deviator_stress"]["gradient"].update(fraction=0.5),
            "measures.deviator_stress.gradient.fraction: only a secant measure takes it",
        ),
        (lambda t: t["keys"].update(analysis={"keys": {"x": {"unit": "m"}}}), "cgscale owns"),
        (lambda t: t.update(deck="nothing"), "deck: must name the deck"),
        (lambda t: t["parameters"]["width"].update(quantity="lenght"), "did you mean 'length'"),
        # the sections read as mappings are typed too: a typo is named where it is
        (
            lambda t: t["state"].update(bulk_margn=2),
            "state.bulk_margn: unknown key (did you mean 'bulk_margin'?)",
        ),
        (
            lambda t: t["curve"].update(phase_colum="phase"),
            "curve.phase_colum: unknown key (did you mean 'phase_column'?)",
        ),
        (
            lambda t: t["completion"].update(markr="x"),
            "completion.markr: unknown key (did you mean 'marker'?)",
        ),
        (lambda t: t["curve"]["start"].update(stepz="n"), "curve.start.stepz: unknown key"),
        (lambda t: t["state"]["contacts"].pop("overlap"), "state.contacts.overlap: required"),
        (lambda t: t["state"].update(walls="xlo"), "state.walls: Input should be a valid list"),
        (lambda t: t["thermo"]["eps"].update(quantiy="strain"), "thermo.eps.quantiy: unknown"),
        (lambda t: t["verify"].update(measur="x"), "verify.measur: unknown key"),
        (lambda t: t["packing"]["radius"].update(maximum=1), "packing.radius.maximum: unknown"),
        # the packing is the template's: its hooks are functions of derive.py
        (
            lambda t: t["packing"].update(generate="nope"),
            "packing.generate: 'nope' is not a function of derive.py",
        ),
        (
            lambda t: t["packing"].update(count="radius_mean"),
            "packing.count: radius_mean() must take 2 arguments (values, distribution)",
        ),
        (lambda t: t["phases"].update(loading="three"), "phases.loading: the value of"),
        (lambda t: t["run"].update(dimension=4), "run.dimension: '4': 2 (a monolayer) or 3"),
        # a function a section names must be in derive.py and take what cgscale passes
        (
            lambda t: t["state"].update(porosity="nope"),
            "state.porosity: 'nope' is not a function of derive.py",
        ),
        (
            lambda t: t["state"].update(porosity="radius_mean"),
            "state.porosity: radius_mean() must take 4 arguments (particles, cell, bulk, walls)",
        ),
        # a parameter's expression must compute what the parameter is
        (
            lambda t: t["parameters"]["width"].update({"from": "sample.width * material.density"}),
            "parameters.width.from: 'sample.width * material.density' has dimension [rho] [L], "
            "but width is declared length ([L])",
        ),
        (
            lambda t: t["parameters"]["width"].update(
                {"from": "sample.width + loading.confining_stress"}
            ),
            "parameters.width.from: 'sample.width + loading.confining_stress': a sum of [L] and",
        ),
        (
            lambda t: t["parameters"]["width"].update({"from": "sqrt(sample.width)"}),
            "has dimension [L]^1/2, but width is declared length",
        ),
        (
            lambda t: t["parameters"]["width"].update({"from": "exp(sample.width)"}),
            "exp() of [L] (it takes a pure number)",
        ),
        (
            lambda t: t["run"].update(planed_steps="1"),
            "run.planed_steps: unknown key (did you mean 'planned_steps'?)",
        ),
    ],
)
def test_a_malformed_template_is_one_line_exit_2(tmp_path: Path, edit, needle: str) -> None:
    folder = tmp_path / "broken"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    edit(raw)
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    campaign = write_yaml(tmp_path / "c.yaml", tiny_raw(template="./broken"))
    result = CliRunner().invoke(app, ["expand", str(campaign)])
    assert result.exit_code == 2, result.output
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and needle in line, line
    assert f"{campaign}:2: template:" in line
    shown = CliRunner().invoke(app, ["templates", "show", str(folder)])
    assert shown.exit_code == 2, shown.output
    line = shown.stderr.strip()
    assert len(line.splitlines()) == 1 and needle in line, line
    assert str(folder / "template.yaml") in line


@pytest.mark.parametrize(
    ("changes", "key", "needle"),
    [
        ({"material.contact": "linear"}, "material.contact", "expected 'hertz' or 'hooke'"),
        ({"material.contact": "hooke"}, "material.normal_stiffness", "for contact hooke"),
        ({"material.youngs_modulus": None}, "material.youngs_modulus", "for contact hertz"),
        ({"material.normal_stiffness": "1e6 N/m"}, "material.normal_stiffness", "only contact"),
        (
            {"material.normal_stiffness": "1e6 Pa", "material.contact": "hooke"},
            "material.normal_stiffness",
            "dimension",
        ),
    ],
)
def test_template_keys_give_the_one_line_error(
    tmp_path: Path, changes: dict, key: str, needle: str
) -> None:
    campaign = write_yaml(tmp_path / "c.yaml", tiny_raw(**changes))
    with pytest.raises(SpecError) as info:
        load_campaign(campaign)
    assert info.value.key == key, str(info.value)
    assert needle in str(info.value)
    assert str(info.value).startswith(f"{campaign}:")


def test_undeclared_key_in_a_deck_fails_at_render(tmp_path: Path) -> None:
    folder = tmp_path / "mine"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    deck = folder / "in.biaxial2d.j2"
    deck.write_text(deck.read_text() + "# {{ keys.material.colour }}\n")
    campaign = write_yaml(tmp_path / "c.yaml", tiny_raw(template="./mine"))
    result = CliRunner().invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 1
    assert "colour" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_extends_merges_and_removes(tmp_path: Path) -> None:
    periodic = load_template("biaxial2d_periodic")
    walled = load_template("biaxial2d")
    assert set(walled.declarations) - set(periodic.declarations) == {
        "box_margin",
        "plate_overhang",
        "wall_friction",
        "loading_gain",
        "unreachable_factor",
    }
    assert periodic.keys.keys() == walled.keys.keys()
    assert periodic.measures.keys() == walled.measures.keys()
    assert periodic.functions.keys() == walled.functions.keys()
    assert periodic.content_hash != walled.content_hash
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(BUILTIN / "biaxial2d", a)
    shutil.copytree(BUILTIN / "biaxial2d", b)
    for me, other in ((a, "../b"), (b, "../a")):
        raw = yaml.safe_load((me / "template.yaml").read_text())
        raw["extends"] = other
        (me / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    with pytest.raises(TemplateError, match="cycle"):
        templates_module.load_template_dir(a)


def test_a_deck_extends_its_ancestors_deck_by_blocks(tmp_path: Path) -> None:
    """A template's files may extend (or include) the files of the templates it extends:
    by name when its own folder has none of that name, as ``<ancestor>/<file>`` when it
    has (here both its files are named as biaxial2d_periodic's). The rendered files are
    the ancestor's with the overridden blocks replaced, nothing else changed."""
    folder = tmp_path / "mine"
    folder.mkdir()
    write_yaml(folder / "template.yaml", {"extends": "biaxial2d_periodic", "description": "mine"})
    (folder / "in.biaxial2d_periodic.j2").write_text(
        '{% extends "biaxial2d_periodic/in.biaxial2d_periodic.j2" %}\n'
        "{% block boundary %}{{ super() }} # mine{% endblock %}\n"
    )
    (folder / "particles.data.j2").write_text(
        '{% include "biaxial2d_periodic/particles.data.j2" %}'
    )
    decks = {}
    for name, template in (("base", "biaxial2d_periodic"), ("mine", "./mine")):
        campaign = write_yaml(tmp_path / f"{name}.yaml", tiny_raw(template=template))
        (run,) = render_campaign(load_campaign(campaign), tmp_path / name)
        decks[name] = {
            file: [
                line
                for line in (run.run_dir / file).read_text().splitlines(True)
                if run.plan.run_id not in line
            ]
            for file in ("in.biaxial2d_periodic", "particles.data")
        }
    assert decks["mine"]["particles.data"] == decks["base"]["particles.data"]
    base, mine = decks["base"]["in.biaxial2d_periodic"], decks["mine"]["in.biaxial2d_periodic"]
    assert [i for i, (a, b) in enumerate(zip(base, mine, strict=True)) if a != b] == [
        base.index("boundary        p p f\n")
    ]
    assert "boundary        p p f # mine\n" in mine


# ---------------------------------------------------------------- a user's own template, for real


@pytest.mark.liggghts
def test_a_copied_renamed_edited_template_runs_by_relative_path(tmp_path: Path) -> None:
    """The researcher's case: biaxial2d copied out of the package, renamed, given a key and
    a measure of its own, run by a campaign that names it by a path relative to itself."""
    need_liggghts()
    folder = tmp_path / "studies" / "my_templates" / "squeeze"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    (folder / "in.squeeze.j2").write_text(
        (folder / "in.biaxial2d.j2").read_text().replace("biaxial2d", "squeeze")
    )
    (folder / "in.biaxial2d.j2").unlink()
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    raw["deck"] = "in.squeeze"
    # a key of its own (the platens' friction, under a new section), and a measure
    raw["keys"]["platens"] = {"keys": {"friction": {"unit": "1", "ge": 0, "default": 0.1}}}
    raw["parameters"]["wall_friction"]["from"] = "platens.friction"
    raw["measures"]["axial_stress_at_end"] = {
        "quantity": "stress",
        "level": "system",
        "unit": "Pa",
        "value": {"x": "strain", "at": 0.005, "series": {"thermo": "s_top"}},
    }
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    campaign = tmp_path / "studies" / "campaign.yaml"
    write_yaml(
        campaign,
        tiny_raw(
            campaign="mine",
            template="./my_templates/squeeze",
            scale_factors=[1, 2],
            seeds=2,
            **{"platens.friction": 0.2, "loading.max_axial_strain": 0.006},
        ),
    )
    result = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    root = tmp_path / "out" / "mine"
    runs = sorted((root / "runs").iterdir())
    assert len(runs) == 4
    record = json.loads((runs[0] / "statepoint.json").read_text())
    assert record["statepoint"]["template"] == "squeeze"
    assert record["template_source"] == "path"
    assert record["statepoint"]["parameters"]["wall_friction"] == 0.2
    assert "0.2" in (runs[0] / "in.squeeze").read_text().split("mu_wall")[1].split("\n")[0]
    summary = json.loads((root / "results" / "summary.json").read_text())
    assert "axial_stress_at_end" in summary["measures"]
    samples = pd.read_csv(root / "results" / "measures" / "axial_stress_at_end" / "samples.csv")
    assert len(samples) == 4
    for row in samples.itertuples():
        curve = read_curve(root / "runs" / row.run_id)
        curve = curve.dropna(subset=["s_top"]).sort_values("strain")
        assert row.gradient_Pa == pytest.approx(np.interp(0.005, curve.strain, curve.s_top))
    table = pd.read_csv(root / "results" / "measures" / "axial_stress_at_end" / "table3.csv")
    assert set(table["lambda_F"]) == {1.0}  # system level in coarse_grain: kept


# ---------------------------------------------------------------- the core and the README


def test_the_core_names_no_template() -> None:
    """No module of cgscale/ names a template or one of its parameters: deck knowledge lives
    in the template folders."""
    needles = ("biaxial2d", "s_left", "fn_mean", "confining_stress", "loading_start", "n_load")
    offenders = [
        f"{path.relative_to(ROOT)}: {needle}"
        for path in sorted((ROOT / "cgscale").rglob("*.py"))
        for needle in needles
        if needle in path.read_text(encoding="utf-8")
    ]
    assert offenders == []


def _readme_template() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Writing a template") :]
    return section[
        section.index("```yaml\n") + 8 : section.index("\n```", section.index("```yaml"))
    ]


def test_the_readme_template_example_is_a_valid_template(tmp_path: Path) -> None:
    """The worked example of the README loads, validates campaigns and plans runs."""
    folder = tmp_path / "drum"
    folder.mkdir()
    (folder / "template.yaml").write_text(_readme_template())
    (folder / "in.drum.j2").write_text(
        "variable R index {{ p.drum_radius }}\nrun {{ steps.run }}\n"
        'print "CGSCALE drum_done step=$(step)"\n'
    )
    template = templates_module.load_template_dir(folder)
    assert list(template.measures) == ["mean_torque"]
    assert template.conditions == {"kn": "material.contact == 'hooke'"}
    campaign = {
        "campaign": "drum",
        "template": "./drum",
        "mode": "coarse_grain",
        "rule": "exact",
        "scale_factors": [1, 2],
        "seeds": 1,
        "drum": {"radius": "0.5 m", "fill": 0.3},
        "particles": {"radius": "5 mm"},
        "material": {"density": "2500 kg/m^3", "youngs_modulus": "10 MPa"},
    }
    path = write_yaml(tmp_path / "drum.yaml", campaign)
    from cgscale.expand import expand

    plans = expand(load_campaign(path))
    assert [p.factor for p in plans] == [1.0, 2.0]
    assert plans[1].parameters["radius"] == 2 * plans[0].parameters["radius"]
    assert plans[1].parameters["drum_radius"] == 0.5  # system level kept
    assert "kn" not in plans[0].parameters
    assert plans[0].planned_steps == plans[0].steps["run"] > 0
    campaign["drum"]["fill"] = 0.8
    with pytest.raises(SpecError, match="leaves no room to tumble"):
        load_campaign(write_yaml(tmp_path / "full.yaml", campaign))
    campaign["drum"]["fill"] = 0.3
    campaign["material"]["contact"] = "hooke"
    with pytest.raises(SpecError, match="required for contact hooke"):
        load_campaign(write_yaml(tmp_path / "hooke.yaml", campaign))
    rendered = render_campaign(load_campaign(path), tmp_path / "out")
    assert (rendered[0].run_dir / "in.drum").read_text().startswith("variable R index 0.5\n")


@pytest.mark.parametrize(
    ("section", "entry", "text", "needle"),
    [
        ("parameters", "width", "sample.widht", "did you mean 'sample.width'"),
        ("parameters", "width", "samples.width", "not a campaign key"),
        ("steps", "thermo", "ceil_steps(thermo_intervall / timestep)", "thermo_interval"),
        ("run", "timestep", "time_step", "did you mean 'timestep'"),
    ],
)
def test_a_misspelt_name_in_an_expression_fails_when_loaded(
    tmp_path: Path, section: str, entry: str, text: str, needle: str
) -> None:
    folder = tmp_path / "typo"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    if section == "parameters":
        raw["parameters"][entry]["from"] = text
    else:
        raw[section][entry] = text
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    with pytest.raises(TemplateError) as info:
        templates_module.load_template_dir(folder)
    assert needle in str(info.value) and f"{section}.{entry}" in str(info.value)


def test_a_templates_readme_changes_no_run_id(tmp_path: Path) -> None:
    """The folder's README.md is documentation: editing it keeps the content hash (and so
    every run id); any other file changes it."""
    folder = tmp_path / "mine"
    shutil.copytree(BUILTIN / "biaxial2d", folder)
    assert (folder / "README.md").is_file()
    before = templates_module.content_hash(folder)
    (folder / "README.md").write_text("# edited\n")
    assert templates_module.content_hash(folder) == before
    (folder / "README.md").unlink()
    assert templates_module.content_hash(folder) == before
    (folder / "_setup.j2").write_text((folder / "_setup.j2").read_text() + "# an edit\n")
    assert templates_module.content_hash(folder) != before
