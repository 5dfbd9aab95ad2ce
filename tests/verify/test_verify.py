"""`cgscale verify`: the exact-scaled twin reproduces the original; a breaking rule does not."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.deck.templates import load_template
from cgscale.scaling.engine import Mode
from cgscale.spec.load import load_campaign
from cgscale.verify import (
    Column,
    PairResult,
    VerifyInputError,
    column_factors,
    compare_thermo,
    parse_factors,
    summarise,
    thermo_columns,
    verification_spec,
)
from tests.conftest import CAMPAIGNS, need_liggghts

VERIFY = CAMPAIGNS / "verify.yaml"
BIAXIAL_COLUMNS = thermo_columns(load_template("biaxial2d"))


# ---------------------------------------------------------------- no LIGGGHTS


def test_parse_factors() -> None:
    assert parse_factors("2, 3.5") == [2.0, 3.5]
    for bad in ("0", "2,-1", "2,x", "inf", ""):
        with pytest.raises(VerifyInputError, match="scale factors"):  # no flag: core code
            parse_factors(bad)


def test_verification_spec_forces_exact_and_adds_the_reference(smoke_path: Path) -> None:
    smoke = load_campaign(smoke_path)
    assert smoke.mode is Mode.COARSE_GRAIN
    spec, notes = verification_spec(smoke, [3.0, 2.0, 1.0])
    assert spec.mode is Mode.EXACT
    assert spec.scale_factors == [1.0, 2.0, 3.0]
    assert spec.campaign == "smoke-verify"
    assert any("coarse_grain replaced by exact" in n for n in notes)
    same, notes = verification_spec(load_campaign(VERIFY))
    assert same.scale_factors == [1.0, 2.0] and notes == []


def test_thermo_table_covers_the_deck() -> None:
    """Every column of the deck's thermo_style has a quantity, and nothing else does."""
    deck = (load_template("biaxial2d").path / "_setup.j2").read_text()  # both decks include it
    style = re.search(r"^thermo_style\s+custom\s+(.*?)\n(?!\s)", deck, re.S | re.M)
    assert style is not None
    keywords = style.group(1).replace("&", " ").split()
    names = {"step": "Step", "time": "Time", "atoms": "Atoms"}
    columns = {names.get(k, re.sub(r"^[vc]_", "", k)) for k in keywords}
    assert columns == set(BIAXIAL_COLUMNS)


def _frame(steps: list[int], dt: float, columns: dict[str, Column]) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    data = {c: rng.uniform(1.0, 2.0, len(steps)) for c in columns}
    data["Step"] = np.asarray(steps, dtype=float)
    data["Time"] = data["Step"] * dt
    data["eps"] = np.zeros(len(steps))
    return pd.DataFrame(data)


def test_compare_thermo_exact_twin_and_a_broken_column() -> None:
    columns = BIAXIAL_COLUMNS
    ref = _frame([0, 10, 20, 30], 1e-4, columns)
    factors = column_factors("exact", 2.0, columns)
    assert factors["fn_mean"] == 4.0 and factors["fn_2d"] == 2.0 and factors["ke"] == 8.0
    twin = ref.copy()
    for c in columns:
        if c != "Step":
            twin[c] = ref[c] * factors[c]
    same = compare_thermo(ref, twin, factors, columns, 2.0)
    assert same.match == "step" and same.rows == 4
    assert same.worst[1] < 1e-15
    twin.loc[2, "s_top"] *= 1 + 3e-4
    twin.loc[1, "eps"] = 5e-14  # ref eps = 0: relative to the strain floor 1e-9
    broken = compare_thermo(ref, twin, factors, columns, 2.0)
    assert broken.worst[0] == "s_top"
    assert broken.worst[1] == pytest.approx(3e-4, rel=1e-6)
    assert broken.deviations["eps"] == pytest.approx(5e-5)
    early = compare_thermo(ref, twin, factors, columns, 2.0, horizon=15)  # steps 0, 10
    assert early.rows == 2 and early.deviations["s_top"] < 1e-15


def test_compare_thermo_matches_by_scaled_time_when_the_steps_differ() -> None:
    columns = BIAXIAL_COLUMNS
    ref = _frame([0, 10, 20, 30], 1e-4, columns)
    ref["s_top"] = 100.0 + ref["Time"] * 1e4  # linear in time: interpolation is exact
    factors = column_factors("spa", 2.0, columns)
    twin = ref.iloc[[0, 3]].copy()
    twin = pd.concat([twin, ref.iloc[[0]].assign(Step=15.0, Time=15e-4)]).reset_index(drop=True)
    for c in columns:
        twin[c] = ref[c].iloc[0] * factors[c] if c not in ("Step", "Time", "s_top") else twin[c]
    twin["Time"] = twin["Step"] * 1e-4 * 2.0  # twin's time, scaled by lambda_T = h
    twin["s_top"] = 100.0 + twin["Time"] / 2.0 * 1e4
    out = compare_thermo(ref, twin, factors, columns, 2.0)
    assert out.match == "time" and out.rows == 3
    assert out.deviations["Time"] < 1e-12 and out.deviations["s_top"] < 1e-12


def _pair(ratio: float, ok: bool = True) -> PairResult:
    return PairResult("exact", 2.0, 0, "a", "b", ok=ok, thermo_max=1e-9, ratio=ratio)


def test_summary_statistical_slack() -> None:
    # the 805-sphere ratios of the notes: a mean 0.057 off, within 0.1 + 2 SE
    wander = summarise("exact", 2.0, [_pair(r) for r in (1.16, 0.95, 1.07)], 0.1, 1e-6)
    assert wander.passed and wander.bound == pytest.approx(0.1 + 2 * 0.0608, abs=1e-3)
    halved = summarise("exact", 2.0, [_pair(r) for r in (0.52, 0.45, 0.41)], 0.1, 1e-6)
    assert halved.thermo_pass and not halved.gradient_pass and not halved.passed
    one = summarise("exact", 2.0, [_pair(1.09)], 0.1, 1e-6)
    assert math.isnan(one.se_ratio) and one.bound == 0.1 and one.passed
    failed = summarise("exact", 2.0, [_pair(1.0), _pair(math.nan, ok=False)], 0.1, 1e-6)
    assert not failed.passed and failed.n_ok == 1


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--factors", "0"], "--factors"),
        (["--factors", "2,two"], "--factors"),
        (["--factors", "1"], "a scale factor other than 1"),
        (["--tolerance", "-0.1"], "--tolerance"),
        (["--workers", "0"], "--workers"),
        (["--horizon", "0"], "--horizon"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path: Path, args: list[str], needle: str) -> None:
    result = CliRunner().invoke(app, ["verify", str(VERIFY), "--out", str(tmp_path), *args])
    assert result.exit_code == 2, result.output
    assert needle in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "verify-verify").exists()  # nothing was run


# ---------------------------------------------------------------- real LIGGGHTS


@pytest.mark.liggghts
@pytest.mark.slow
def test_exact_twin_passes(tmp_path: Path) -> None:
    need_liggghts()
    args = ["verify", str(VERIFY), "--out", str(tmp_path), "--factors", "1.5,2"]
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    root = tmp_path / "verify-verify"
    assert json.loads((root / "verify.json").read_text()) == data
    assert data["passed"] and data["mode"] == "exact" and data["factors"] == [1.0, 1.5, 2.0]
    pairs = {(p["h"], p["seed"]): p for p in data["pairs"]}
    assert len(pairs) == 6 and all(p["ok"] and p["thermo_match"] == "step" for p in pairs.values())
    for p in pairs.values():
        assert p["thermo_rows"] >= 20  # the whole growth phase (2,200 steps)
        assert set(p["thermo_deviations"]) == set(BIAXIAL_COLUMNS) - {"Step"}
        assert p["lambda_F"] == p["h"] ** 2
        assert 0 < p["thermo_max_deviation"] < 1e-7
    for seed in range(3):
        # h = 2 scales every float exactly: agreement to the 10 printed digits, no chaos
        assert pairs[2.0, seed]["thermo_max_deviation"] < 1e-9
        assert abs(pairs[2.0, seed]["ratio"] - 1.0) < 1e-6
    # h = 1.5 rounds differently: the loading (after the horizon) wanders off, seed by seed
    assert max(abs(pairs[1.5, seed]["ratio"] - 1.0) for seed in range(3)) > 1e-3
    summaries = {s["h"]: s for s in data["summaries"]}
    assert summaries[1.5]["passed"] and summaries[2.0]["passed"]
    assert summaries[1.5]["se_ratio"] > 1e-4 and summaries[2.0]["se_ratio"] < 1e-9
    # a rerun resumes: nothing is run again, the same numbers come out
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 0, again.output
    assert "9 already done, 0 to run" in again.stdout
    assert "verify passed" in again.stdout
    rerun = json.loads((root / "verify.json").read_text())
    assert [p["ratio"] for p in rerun["pairs"]] == [p["ratio"] for p in data["pairs"]]


@pytest.mark.liggghts
@pytest.mark.slow
def test_sakai_cgm_breaks_similarity(tmp_path: Path) -> None:
    """Lengths h, E kept, but dt h^(3/2) and a claimed contact force h^3 (it is h^2)."""
    need_liggghts()
    text = VERIFY.read_text()
    text = text.replace("rule: exact ", "rule: sakai_cgm ").replace("seeds: 3", "seeds: 2")
    text = text.replace("mode: exact ", "mode: coarse_grain ")
    campaign = tmp_path / "sakai.yaml"
    campaign.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["verify", str(campaign), "--out", str(out), "--json"])
    assert result.exit_code == 1, result.output
    data = json.loads(result.stdout)
    assert not data["passed"] and data["rules"] == ["sakai_cgm"]
    assert any("coarse_grain replaced by exact" in n for n in data["notes"])
    for p in data["pairs"]:
        assert p["ok"], p["reason"]  # LIGGGHTS runs it (dt / Rayleigh time 0.14 at h = 2)
        assert p["thermo_match"] == "time"  # fewer steps: matched at equal scaled time
        assert p["lambda_F"] == 8.0
        # the claimed h^3 is twice the real h^2: the mean force is half off, row by row
        assert p["thermo_deviations"]["fn_mean"] > 0.4
        assert p["thermo_max_deviation"] > 0.4
        assert 0.3 < p["ratio"] < 0.65
    (summary,) = data["summaries"]
    assert not summary["thermo_pass"] and not summary["gradient_pass"]
    assert abs(summary["mean_ratio"] - 1.0) > summary["ratio_bound"]
