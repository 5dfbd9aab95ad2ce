"""The scaling engine against the paper: Table 1, Section 3, exact-scaling invariance."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import yaml

from cgscale.deck.parameters import base_values
from cgscale.deck.templates import load_template
from cgscale.errors import RuleError, TemplateError, UnknownNameError
from cgscale.scaling import Level, Mode, ParameterDecl, get_rule, rule_names, scale_parameters
from cgscale.scaling.quantities import catalogue, quantity
from cgscale.scaling.rules import _load_rule_file
from cgscale.spec.load import parse_campaign
from cgscale.units import Dimension
from tests.conftest import CAMPAIGNS

# Table 1 of the paper: quantity -> (dimension over rho, L, T; exponent of h).
TABLE_1 = {
    "length": ((0, 1, 0), 1),
    "time": ((0, 0, 1), 1),
    "density": ((1, 0, 0), 0),
    "force": ((1, 4, -2), 2),
    "strain": ((0, 0, 0), 0),
    "stress": ((1, 2, -2), 0),
    "kinetic_energy_density": ((1, 2, -2), 0),
    "strain_energy_density": ((1, 2, -2), 0),
}


@pytest.mark.parametrize("h", [2.0, 3.5430])
@pytest.mark.parametrize("name", list(TABLE_1))
def test_table1_exact_rule(name: str, h: float) -> None:
    (rho, length, time), exponent = TABLE_1[name]
    assert quantity(name).dimension == Dimension(L=length, rho=rho, T=time)
    assert get_rule("exact").factor(name, h) == pytest.approx(h**exponent, rel=1e-14)


def test_exact_rule_other_quantities_follow_dimensions() -> None:
    exact = get_rule("exact")
    h = 3.5430
    expected = {
        "mass": h**3,
        "velocity": 1.0,
        "acceleration": 1 / h,
        "gravity": 1 / h,
        "stiffness": h,
        "damping_coefficient": h**2,
        "energy": h**3,
        "time_step": h,
        "strain_rate": 1 / h,
        "angular_velocity": 1 / h,
        "youngs_modulus": 1.0,
    }
    for name, value in expected.items():
        assert exact.factor(name, h) == pytest.approx(value, rel=1e-14), name


def test_plane_force_per_unit_thickness() -> None:
    """Eq. 35: in 2D the average contact force has dimension rho L^3 T^-2 and factor h."""
    exact = get_rule("exact")
    assert quantity("force").dimension_in(plane=True) == Dimension(L=3, rho=1, T=-2)
    assert exact.factor("force", 2.0, plane=True) == 2.0
    assert exact.factor("contact_force", 3.5430, plane=True) == pytest.approx(3.5430)
    assert exact.factor("force", 2.0, plane=False) == 4.0
    # intensive quantities are the same in both conventions
    assert exact.factor("stress", 2.0, plane=True) == 1.0


def test_sakai_cgm_as_the_paper_reads_it() -> None:
    """Eq. 11: contact and body forces h^3, van der Waals h^2; Eq. 17: dt h^(3/2)."""
    sakai = get_rule("sakai_cgm")
    h = 2.42
    assert sakai.factor("contact_force", h) == pytest.approx(h**3)
    assert sakai.factor("body_force", h) == pytest.approx(h**3)
    assert sakai.factor("fluid_force", h) == pytest.approx(h**3)
    assert sakai.factor("van_der_waals_force", h) == pytest.approx(h**2)
    assert sakai.factor("time_step", h) == pytest.approx(h**1.5)
    # Eq. 17 is sqrt(m / k) with the mass h^3 and the original stiffness.
    assert sakai.exponent("time_step") == (sakai.exponent("mass") - sakai.exponent("stiffness")) / 2
    # body force = m g with g unscaled
    assert sakai.exponent("body_force") == sakai.exponent("mass") + sakai.exponent("gravity")
    # in 2D, h^2 original particles per coarse particle
    assert sakai.factor("contact_force", h, plane=True) == pytest.approx(h**2)


def test_spa_as_its_authors_state_it() -> None:
    """Eq. 9: all interaction forces h^3; velocity congruity (Eq. 10); dt not scaled."""
    spa = get_rule("spa")
    h = 2.0
    for name in ("force", "contact_force", "fluid_force", "cohesive_force", "body_force"):
        assert spa.factor(name, h) == 8.0, name
    assert spa.factor("velocity", h) == 1.0
    assert spa.factor("time_step", h) == 1.0
    # the paper's contradiction: with lengths h and velocities 1 the time is h ...
    assert spa.factor("time", h) == 2.0
    # ... and then the left-hand side m du/dt scales as h^2, not h^3
    lhs = spa.exponent("mass") + spa.exponent("velocity") - spa.exponent("time")
    assert lhs == 2 != spa.exponent("force")


def test_dimensionless_analysis_poeschel() -> None:
    """Section 3.2: L h, T sqrt(h): elastic constant B h, dissipative constant A sqrt(h)."""
    rule = get_rule("dimensionless")
    h = 3.0
    assert rule.factor("length", h) == pytest.approx(h)
    assert rule.factor("time", h) == pytest.approx(math.sqrt(h))
    assert rule.factor("elastic_constant", h) == pytest.approx(h)
    assert rule.factor("dissipative_constant", h) == pytest.approx(math.sqrt(h))
    assert rule.factor("force", h) == pytest.approx(h**3)


def test_bierwisch_scales_w_gamma_kappa_with_radius() -> None:
    """Eq. 30: w, gamma_n and kappa_t proportional to R, with E and rho kept."""
    rule = get_rule("bierwisch")
    assert rule.base == Dimension(L=1, rho=0, T=1)  # solved from length, density, E
    for h in (2.0, 3.5430):
        for name in ("surface_energy_density", "damping_parameter", "tangential_stiffness"):
            assert rule.factor(name, h) == pytest.approx(h), name
        assert rule.factor("youngs_modulus", h) == 1.0
        # the three dimensionless numbers of Eq. 29 are kept
        pi_1 = rule.factor("surface_energy_density", h) / (h * rule.factor("youngs_modulus", h))
        pi_2 = rule.factor("damping_parameter", h) / (
            h * math.sqrt(rule.factor("density", h) * rule.factor("youngs_modulus", h))
        )
        pi_3 = rule.factor("tangential_stiffness", h) / (h * rule.factor("youngs_modulus", h))
        assert (pi_1, pi_2, pi_3) == pytest.approx((1.0, 1.0, 1.0))


def test_modified_interaction_force_proportional_to_radius() -> None:
    rule = get_rule("modified_interaction")
    assert rule.factor("contact_force", 2.2) == pytest.approx(2.2)
    assert rule.factor("cohesive_force", 2.2) == pytest.approx(2.2)
    assert rule.factor("van_der_waals_force", 2.2) == pytest.approx(2.2)  # a cohesive force
    assert rule.factor("body_force", 2.2) == pytest.approx(2.2**2)  # by its dimensions


def test_every_rule_has_a_citation_and_reading() -> None:
    names = rule_names()
    assert {"exact", "spa", "sakai_cgm", "dimensionless", "bierwisch"} <= set(names)
    assert "modified_interaction" in names and "liggghts_pfm" in names
    for name in names:
        rule = get_rule(name)
        assert len(rule.citation) > 40 and "paper" in rule.citation, name
        assert rule.reading, name


def test_liggghts_pfm_is_the_exact_laws_with_gravity_and_kt_unscaled() -> None:
    """What LIGGGHTS-PFM's coarsegraining does (radii times cg, material kept, Hertz with no
    cg factor; fix gravity and hooke/stiffness's kt untouched), as exponents of h."""
    pfm, exact = get_rule("liggghts_pfm"), get_rule("exact")
    assert pfm.factor("contact_force", 3.0) == pytest.approx(9.0)  # h^2 at equal strain
    assert pfm.factor("normal_stiffness", 3.0) == pytest.approx(3.0)  # src: k_n = cg kn
    assert pfm.factor("damping_coefficient", 3.0) == pytest.approx(9.0)  # cg^2 gamma_n,abs
    assert pfm.factor("gravity", 3.0) == 1.0 and exact.factor("gravity", 3.0) == pytest.approx(
        1 / 3
    )
    assert pfm.factor("tangential_stiffness", 3.0) == 1.0
    for same in ("length", "time", "density", "stress", "youngs_modulus", "mass", "time_step"):
        assert pfm.factor(same, 3.0) == pytest.approx(exact.factor(same, 3.0)), same


def test_unknown_rule_suggests() -> None:
    with pytest.raises(UnknownNameError, match="did you mean 'exact'"):
        get_rule("exakt")


def test_malformed_rule_files(tmp_path) -> None:
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: broken\ntitle: t\ncitation: c\nbase: {length: 1, density: 0}\n")
    with pytest.raises(RuleError, match="exactly three"):
        _load_rule_file(bad)
    bad.write_text(
        "name: broken\ntitle: t\ncitation: c\nbase: {length: 1, time: 1, stiffness: 0}\n"
    )
    # length, time and stiffness are independent (stiffness brings density): fine
    assert _load_rule_file(bad).base == Dimension(L=1, rho=Fraction(-1), T=1)  # 0 = rho + 3 - 2
    bad.write_text("name: broken\ntitle: t\ncitation: c\nbase: {length: 1, mass: 3, density: 0}\n")
    with pytest.raises(RuleError, match="not independent"):
        _load_rule_file(bad)
    bad.write_text("name: other\ntitle: t\ncitation: c\nbase: {length: 1, density: 0, time: 1}\n")
    with pytest.raises(RuleError, match="differs from the file name"):
        _load_rule_file(bad)
    bad.write_text(
        "name: broken\ntitle: t\ncitation: c\nbase: {length: 1, density: 0, time: 1}\n"
        "overrides: {forse: 3}\n"
    )
    with pytest.raises(RuleError, match="forse"):
        _load_rule_file(bad)


def test_catalogue_dimensions_come_from_units() -> None:
    kinds = catalogue()
    assert kinds["stiffness"].dimension == Dimension(L=3, rho=1, T=-2)
    assert kinds["damping_coefficient"].dimension == Dimension(L=3, rho=1, T=-1)
    assert kinds["dissipative_constant"].dimension == Dimension(T=1)
    assert kinds["mass"].dimension == Dimension(L=3, rho=1)
    for kind in kinds.values():
        if kind.parent:
            assert kinds[kind.parent].dimension == kind.dimension


# --------------------------------------------------------------------------
# modes, levels and the biaxial test's dimensionless groups


def test_levels_in_modes() -> None:
    exact = get_rule("exact")
    radius = ParameterDecl("r", Level.PARTICLE, quantity="length")
    width = ParameterDecl("w", Level.SYSTEM, quantity="length")
    assert radius.factor(exact, 2.0, Mode.COARSE_GRAIN) == 2.0
    assert width.factor(exact, 2.0, Mode.COARSE_GRAIN) == 1.0
    assert width.factor(exact, 2.0, Mode.EXACT) == 2.0
    unit_decl = ParameterDecl("k", Level.PARTICLE, unit="N/m")
    assert unit_decl.factor(exact, 2.0, Mode.EXACT) == 2.0


def test_undeclared_parameter_is_an_error() -> None:
    decls = {"r": ParameterDecl("r", Level.PARTICLE, quantity="length")}
    with pytest.raises(TemplateError, match="without a declaration: skin"):
        scale_parameters(decls, {"r": 1.0, "skin": 0.1}, get_rule("exact"), 2.0, Mode.EXACT)
    with pytest.raises(TemplateError, match="without a value: r"):
        scale_parameters(decls, {}, get_rule("exact"), 2.0, Mode.EXACT)
    with pytest.raises(TemplateError):
        ParameterDecl("x", Level.PARTICLE)  # neither quantity nor unit


HOOKE = {"contact": "hooke", "normal_stiffness": "1e6 N/m", "youngs_modulus": None}


def _campaign(material: dict[str, object] | None = None):
    """The smoke campaign, with material keys replaced (None removes one)."""
    raw = yaml.safe_load((CAMPAIGNS / "smoke.yaml").read_text())
    for key, value in (material or {}).items():
        if value is None:
            raw["material"].pop(key, None)
        else:
            raw["material"][key] = value
    return parse_campaign(yaml.safe_dump(raw), CAMPAIGNS / "smoke.yaml")


def _biaxial_parameters(
    rule: str, h: float, mode: Mode, material: dict[str, object] | None = None
) -> dict[str, float]:
    spec = _campaign(material)
    template = load_template("biaxial2d")
    base = base_values(spec, template)
    decls = {name: template.declarations[name] for name in base}
    return scale_parameters(decls, base, get_rule(rule), h, mode)


def _dimension_matrix(material: dict[str, object] | None = None) -> tuple[list[str], np.ndarray]:
    template = load_template("biaxial2d")
    one = _biaxial_parameters("exact", 1.0, Mode.EXACT, material)
    names = [n for n in one if one[n] != 0]  # log of a zero is no group
    dims = [template.declarations[n].dimension for n in names]
    return names, np.array([[float(d.L), float(d.rho), float(d.T)] for d in dims])


def _pi_groups(material: dict[str, object] | None = None) -> tuple[list[str], np.ndarray]:
    """A basis of the dimensionless groups (Buckingham pi) of the template's parameters."""
    names, matrix = _dimension_matrix(material)
    _, s, vt = np.linalg.svd(matrix.T)
    rank = int((s > 1e-10).sum())
    return names, vt[rank:]  # rows: exponent vectors with zero dimension


@pytest.mark.parametrize("h", [2.0, 3.5430])
def test_exact_rule_keeps_every_dimensionless_group(h: float) -> None:
    names, groups = _pi_groups()
    assert groups.shape[0] == len(names) - 3  # length, density and time are all present
    one = _biaxial_parameters("exact", 1.0, Mode.EXACT)
    scaled = _biaxial_parameters("exact", h, Mode.EXACT)
    log_ratio = np.array([math.log(scaled[n] / one[n]) for n in names])
    assert np.abs(groups @ log_ratio).max() < 1e-12
    # and some named groups of the test, computed directly
    for p in (one, scaled):
        p["E/sigma"] = p["youngs_modulus"] / p["confining_stress"]
        p["rate*dt"] = p["axial_strain_rate"] * p["timestep"]
        p["r/W"] = p["radius_min"] / p["width"]
        p["I"] = (
            p["axial_strain_rate"]
            * p["radius_mean"]
            * math.sqrt(p["density"] / p["confining_stress"])
        )
    for group in ("E/sigma", "rate*dt", "r/W", "I"):
        assert scaled[group] == pytest.approx(one[group], rel=1e-13), group


@pytest.mark.parametrize("h", [2.0, 3.5430])
def test_exact_rule_keeps_every_group_of_the_linear_contact_law(h: float) -> None:
    names, groups = _pi_groups(HOOKE)
    assert {"normal_stiffness", "normal_damping", "tangential_damping"} <= set(names)
    assert "youngs_modulus" not in names
    one = _biaxial_parameters("exact", 1.0, Mode.EXACT, HOOKE)
    scaled = _biaxial_parameters("exact", h, Mode.EXACT, HOOKE)
    log_ratio = np.array([math.log(scaled[n] / one[n]) for n in names])
    assert np.abs(groups @ log_ratio).max() < 1e-12


def test_linear_contact_constants_scale_by_the_rule() -> None:
    """k_n(h) / k_n(1) at h = 2: 2 under exact, 1 under sakai_cgm and spa, 4 under
    dimensionless; the damping follows each rule's damping_coefficient."""
    expected = {"exact": 2.0, "sakai_cgm": 1.0, "spa": 1.0, "dimensionless": 4.0}
    for rule, factor in expected.items():
        one = _biaxial_parameters(rule, 1.0, Mode.COARSE_GRAIN, HOOKE)
        two = _biaxial_parameters(rule, 2.0, Mode.COARSE_GRAIN, HOOKE)
        assert two["normal_stiffness"] / one["normal_stiffness"] == pytest.approx(factor), rule
        assert two["tangential_stiffness"] / one["tangential_stiffness"] == pytest.approx(factor)
        damping = get_rule(rule).factor("damping_coefficient", 2.0)
        assert two["normal_damping"] / one["normal_damping"] == pytest.approx(damping), rule
    one = _biaxial_parameters("exact", 1.0, Mode.COARSE_GRAIN, HOOKE)
    # Mindlin's ratio by default, the restitution 0.5 through the damping ratio
    assert one["tangential_stiffness"] == pytest.approx(1e6 * 2 * 0.7 / 1.7)
    mass = 2650 * 4 / 3 * math.pi * 0.03**3
    zeta = -math.log(0.5) / math.sqrt(math.pi**2 + math.log(0.5) ** 2)
    assert one["normal_damping"] == pytest.approx(2 * zeta * math.sqrt(mass / 2 * 1e6))
    collision = math.pi * math.sqrt(2650 * 4 / 3 * math.pi * 0.02**3 / 2 / 1e6)
    assert one["timestep"] == pytest.approx(0.1 * collision)


def test_similarity_breaking_rule_changes_groups() -> None:
    """The check above can fail: Sakai's time step breaks the group rate x dt."""
    names, groups = _pi_groups()
    one = _biaxial_parameters("sakai_cgm", 1.0, Mode.EXACT)
    scaled = _biaxial_parameters("sakai_cgm", 2.0, Mode.EXACT)
    log_ratio = np.array([math.log(scaled[n] / one[n]) for n in names])
    assert np.abs(groups @ log_ratio).max() > 0.1


def test_coarse_grain_keeps_system_level_parameters() -> None:
    one = _biaxial_parameters("exact", 1.0, Mode.COARSE_GRAIN)
    two = _biaxial_parameters("exact", 2.0, Mode.COARSE_GRAIN)
    template = load_template("biaxial2d")
    for name, decl in template.declarations.items():
        if name in template.conditions and name not in one:
            continue  # not a parameter of this campaign (its `when` is false)
        if decl.level is Level.SYSTEM:
            assert two[name] == one[name], name
    assert two["radius_min"] == 2 * one["radius_min"]
    assert two["timestep"] == 2 * one["timestep"]
    assert two["youngs_modulus"] == one["youngs_modulus"]
