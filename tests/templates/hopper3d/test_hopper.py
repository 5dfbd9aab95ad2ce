"""hopper3d, the first gravity-driven template: a slot silo filled by LIGGGHTS, settled
with its gate closed, discharged; run for real at h = 1 and 2 (two seeds), its discharge
rate and settled state in samples.csv."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.stats.curve import read_curve
from tests.conftest import need_liggghts, run_and_report_tables, write_yaml

CAMPAIGN = {
    "campaign": "hop",
    "template": "hopper3d",
    "mode": "coarse_grain",
    "rule": "exact",
    "scale_factors": [1, 2],
    "seeds": 2,
    "silo": {"width": "0.1 m", "thickness": "0.03 m", "orifice": "0.04 m", "fill_height": "0.06 m"},
    "particles": {"radius": "0.0025 m"},
    "material": {"density": "2500 kg/m^3", "youngs_modulus": "10 MPa"},
    "discharge": {"settle_time": "0.3 s", "duration": "0.3 s"},
    # the rate's window: time since the opening, s
    "analysis": {"strain_window": [0.1, 0.25], "sample_counts": [2]},
    "execution": {"workers": 2, "timeout": "10 min"},
}


def test_the_template_is_listed_and_loads() -> None:
    result = CliRunner().invoke(app, ["templates", "--json"])
    assert result.exit_code == 0, result.output
    assert "hopper3d" in [t["name"] for t in json.loads(result.stdout)["templates"]]
    shown = json.loads(CliRunner().invoke(app, ["templates", "show", "hopper3d", "--json"]).stdout)
    assert set(shown["measures"]) == {"discharge_rate", "bulk_density"}


@pytest.mark.liggghts
def test_a_small_silo_discharges_at_two_scale_factors(tmp_path: Path) -> None:
    need_liggghts()
    root = run_and_report_tables(write_yaml(tmp_path / "hop.yaml", CAMPAIGN), tmp_path / "out")
    samples = pd.read_csv(root / "results" / "samples.csv").set_index("run_id")
    assert sorted(samples["h"]) == [1.0, 1.0, 2.0, 2.0]
    for run_id, row in samples.iterrows():
        curve = read_curve(root / "runs" / str(run_id)).dropna(subset=["discharged_mass"])
        # the rate is the slope of the discharged mass over the window: steady flow
        window = curve[curve.time_since_opening.between(0.1, 0.25)]
        slope = np.polyfit(window.time_since_opening, window.discharged_mass, 1)[0]
        assert row.gradient_kg_per_s == pytest.approx(slope, rel=1e-6)
        assert row.r2 > 0.95 and 0.1 < row.gradient_kg_per_s < 2.0, row
        # nothing had left before the opening, and mass only leaves
        assert curve.discharged_mass.iloc[0] == pytest.approx(0.0, abs=1e-9)
        assert (np.diff(curve.discharged_mass) >= -1e-9).all()
        # the settled bed (state at the opening): a random packing of spheres
        assert 0.33 < row.porosity < 0.47 and row.coordination > 3.0, row
        # the particles: LIGGGHTS' count at the opening, about h^-3 as many at h = 2
        done = json.loads((root / "runs" / str(run_id) / "DONE.json").read_text())
        assert row.n_particles == done["atoms"] > (1000 if row.h == 1 else 90)
        # ... which the template's run.particles estimated before the run
        point = json.loads((root / "runs" / str(run_id) / "statepoint.json").read_text())
        assert point["expected_particles"] == pytest.approx(done["atoms"], rel=0.05)
    density = pd.read_csv(root / "results" / "measures" / "bulk_density" / "samples.csv")
    # the bed's bulk density at the opening, every run's: the deck's mass over W T z_top is
    # (1 - porosity) rho of the state's bed (the silo up to the top sphere), to within the
    # one thermo row between them; a random packing's at h = 1 (at h = 2 the bed is six
    # spheres deep and its rough top counts: porosity 0.58 wall to top, 0.38-0.40 inside)
    assert len(density) == 4
    rho_b = density["gradient_kg_per_m3"]
    assert rho_b.to_numpy() == pytest.approx(2500.0 * (1.0 - density["porosity_global"]), rel=0.01)
    assert rho_b[density.h == 1].between(1200, 1800).all()
    # the orifice is 8 diameters wide at h = 1 and 4 at h = 2: coarse graining slows the
    # discharge (Beverloo's empty annulus k d grows with d)
    rates = samples.groupby("h")["gradient_kg_per_s"].mean()
    assert rates[2.0] < rates[1.0]
    # a clogged slot would be a finding of its own: the end marker's flag, counted per h in
    # the state table (here every slot flows: 0 of 2 at each h)
    state = pd.read_csv(root / "results" / "state.csv")
    clogged = state[state["quantity"] == "clogged"].set_index("h")
    assert list(clogged["n"]) == [2, 2] and list(clogged["max"]) == [0.0, 0.0]


@pytest.mark.parametrize("rolling", [0.0, 0.2])
def test_rolling_resistance_is_optional(tmp_path: Path, rolling: float) -> None:
    """material.rolling_friction > 0 switches LIGGGHTS' epsd2 rolling model on, for every
    contact (pair and walls); 0 leaves the contact law Hertz-Mindlin alone."""
    raw = {**CAMPAIGN, "scale_factors": [1], "seeds": 1}
    raw["material"] = {**CAMPAIGN["material"], "rolling_friction": rolling}
    campaign = tmp_path / "hop.yaml"
    campaign.write_text(yaml.safe_dump(raw, sort_keys=False))
    result = CliRunner().invoke(app, ["render", str(campaign), "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    (deck,) = (tmp_path / "out" / "hop" / "runs").glob("*/in.hopper3d")
    text = deck.read_text()
    granular = [line for line in text.splitlines() if "model hertz tangential history" in line]
    assert len(granular) == 7  # the pair style, four planes, the bottom with and without gate
    assert all(("rolling_friction epsd2" in line) == (rolling > 0) for line in granular)
    assert ("coefficientRollingFriction" in text) == (rolling > 0)


def test_the_beverloo_fit_recovers_a_known_law() -> None:
    """derive.py's beverloo_fit on rates made by the law itself (C 0.58, k 1.5), with 2 %
    noise: both back within their 95 % intervals, which are not wide."""
    from cgscale.deck.templates import load_template

    fit = load_template("hopper3d").functions["beverloo_fit"]
    rng = np.random.default_rng(7)
    d, thickness, g = 0.005, 0.03, 9.81
    orifice = np.repeat([6, 10, 15, 25], 3) * d
    rho_b = rng.normal(1500.0, 20.0, orifice.size)
    exact = 0.58 * rho_b * np.sqrt(g) * thickness * (orifice - 1.5 * d) ** 1.5
    rate = exact * (1.0 + rng.normal(0.0, 0.02, orifice.size))
    out = fit(orifice, rate, rho_b, g, thickness, d)
    assert out["C_lo"] < 0.58 < out["C_hi"] and out["k_lo"] < 1.5 < out["k_hi"], out
    assert out["C_hi"] - out["C_lo"] < 0.1 and out["k_hi"] - out["k_lo"] < 1.5, out
    assert out["n"] == 12 and len(out["residuals"]) == 12
    # the law's 95 % band at each run's D, by the delta method: against a Monte Carlo of
    # (C, k) drawn from the fit's covariance, and the prediction band wider by the scatter
    draws = rng.multivariate_normal([out["C"], out["k"]], out["cov"], 20_000)
    scale = rho_b * np.sqrt(g) * thickness
    at = 6  # one run of D / d = 15
    law = draws[:, 0] * scale[at] * (orifice[at] - draws[:, 1] * d) ** 1.5
    t = out["band"][at] / np.std(law)  # the band is t x the delta method's se
    assert 1.9 < t < 2.6, t
    assert out["prediction"][at] > out["band"][at]
    inside = np.abs(np.asarray(out["residuals"])) <= np.asarray(out["prediction"])
    assert inside.sum() >= 10  # 95 % of 12, give or take


@pytest.mark.parametrize("scaling", ["rule", "kept"])
def test_a_rule_that_scales_gravity_stretches_the_settling(tmp_path: Path, scaling: str) -> None:
    """The settling is gravity-driven: under the exact laws' g / h it lasts sqrt(h) times
    as long (to a thermo interval); with g kept, as long as at h = 1."""
    from cgscale.expand import expand
    from cgscale.spec.load import load_campaign

    campaign = {**CAMPAIGN, "scale_factors": [1, 2, 3], "seeds": 1}
    campaign["gravity"] = {"g": "9.81 m/s^2", "scaling": scaling}
    plans = {p.factor: p for p in expand(load_campaign(write_yaml(tmp_path / "h.yaml", campaign)))}
    for h, plan in plans.items():
        dt = plan.parameters["timestep"]
        g = plan.parameters["g_rule" if scaling == "rule" else "g_kept"]
        assert g == pytest.approx(9.81 / h if scaling == "rule" else 9.81, rel=1e-12)
        settle = plan.steps["settle"] * dt
        stretch = h**0.5 if scaling == "rule" else 1.0
        assert 0.3 * stretch <= settle < 0.3 * stretch + plan.steps["thermo"] * dt + 1e-12, h
