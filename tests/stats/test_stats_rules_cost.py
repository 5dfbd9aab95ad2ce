"""Rules as an axis (rules.csv) and the cost table (cost.csv) on a real two-rule campaign.

The session fixture runs ``tests/campaigns/tiny.yaml`` with rules [exact, sakai_cgm], h = 1, 2
and 2 seeds: 8 rows of the run matrix, 6 simulations (two at a time), because at h = 1 every
factor is 1 and the two rules share the run. The expected numbers are recomputed here from
samples.csv, DONE.json and statepoint.json with plain pandas, and the scaling laws are the
textbook ones written out by hand (exact: force h^2, time step h; Sakai's CGM: force h^3,
time step h^(3/2)), not taken from the code under test.
"""

from __future__ import annotations

import json
import math
import shutil
from concurrent.futures import ThreadPoolExecutor
from fractions import Fraction
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cgscale.stats import build_report
from cgscale.stats.cost import cost_exponents, cost_ratio
from tests.conftest import CAMPAIGNS, ROOT, need_liggghts, shared_dir

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
RULES = ("exact", "sakai_cgm")
#: lambda_F of the 3D contact force and the cost law in mode coarse_grain, by hand.
FORCE_EXPONENT = {"exact": 2, "sakai_cgm": 3}
COST_EXPONENT = {"exact": -3.0, "sakai_cgm": -3.5}
LARGEST_N = 20  # max of tiny.yaml's analysis.sample_counts


def _run_all(root: Path) -> Path:
    from cgscale.deck.render import render_campaign
    from cgscale.dispatch.run_one import run_one
    from cgscale.spec.load import load_campaign

    text = TINY.read_text(encoding="utf-8")
    for old, new in (
        ("rule: exact ", "rule: [exact, sakai_cgm] "),
        ("scale_factors: [1]", "scale_factors: [1, 2]"),
        ("seeds: 1\n", "seeds: 2\n"),
    ):
        assert old in text
        text = text.replace(old, new)
    spec_path = root / "tiny2.yaml"
    spec_path.write_text(text, encoding="utf-8")
    rendered = render_campaign(load_campaign(spec_path), root / "out")
    assert len(rendered) == 6  # 8 rows; each seed's h = 1 run serves both rules
    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(lambda r: run_one(r.run_dir, timeout=300), rendered))
    for r, outcome in zip(rendered, outcomes, strict=True):
        assert outcome.ok, (r.run_dir, outcome.reason)
    return root / "out" / "tiny"


@pytest.fixture(scope="session")
def two_rules(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The finished two-rule campaign directory (built once per session for every xdist
    worker; never modified: tests copy it)."""
    need_liggghts()
    return shared_dir(tmp_path_factory, "two_rules", _run_all)


def copy_of(src: Path, dst: Path) -> Path:
    out = dst / src.name
    shutil.copytree(src, out)
    return out


@pytest.fixture(scope="module")
def reported(two_rules: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    campaign = copy_of(two_rules, tmp_path_factory.mktemp("reported_rules"))
    build_report(campaign)
    return campaign


def results(campaign: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(campaign / "results" / name)


def run_records(campaign: Path) -> pd.DataFrame:
    """One row per row of the run matrix (``campaign.json``) whose run has a DONE.json,
    read plainly: a run two rules share is a row of each."""
    rows = []
    for plan in json.loads((campaign / "campaign.json").read_text())["runs"]:
        run_dir = campaign / "runs" / plan["run_id"]
        done_path = run_dir / "DONE.json"
        if not done_path.is_file():
            continue
        done = json.loads(done_path.read_text())
        sp = json.loads((run_dir / "statepoint.json").read_text())
        rows.append(
            {
                "rule": plan["rule"],
                "h": sp["factor"],
                "wall_s": done["wall_s"],
                "steps": done["steps"],
                "n_particles": sp["n_particles"],
                "loading_steps": sp["steps"]["loading"],
            }
        )
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- the cost law


def test_cost_law_comes_from_the_engine() -> None:
    # exact in coarse_grain: particles h^-2 (domain kept), steps h^-1 (time step h)
    assert cost_exponents("exact", "coarse_grain") == (Fraction(-2), Fraction(-1))
    # Sakai's CGM: the time step claimed to grow as h^(3/2), so steps h^(-3/2)
    assert cost_exponents("sakai_cgm", "coarse_grain") == (Fraction(-2), Fraction(-3, 2))
    # SPA does not scale the time step: steps do not shrink
    assert cost_exponents("spa", "coarse_grain") == (Fraction(-2), Fraction(0))
    # mode exact scales the domain and the durations too: the same particles and steps
    assert cost_exponents("exact", "exact") == (Fraction(0), Fraction(0))
    for h in (1.0, 1.5, 2.0, 4.0):
        assert cost_ratio("exact", "coarse_grain", h) == pytest.approx(h**-3, rel=1e-14)
        assert cost_ratio("sakai_cgm", "coarse_grain", h) == pytest.approx(h**-3.5, rel=1e-14)
    assert cost_ratio("sakai_cgm", "coarse_grain", 2.0) != pytest.approx(2.0**-3)


def test_cost_law_matches_the_rendered_step_counts(two_rules: Path) -> None:
    runs = run_records(two_rules)
    for rule in RULES:
        of_rule = runs[runs["rule"] == rule]
        at = {h: g["loading_steps"].mean() for h, g in of_rule.groupby("h")}
        _, steps_exp = cost_exponents(rule, "coarse_grain")
        # loading steps are rounded up to whole dump intervals: within 2 %
        assert at[2.0] / at[1.0] == pytest.approx(2.0 ** float(steps_exp), rel=0.02)


# ---------------------------------------------------------------- rules.csv


def test_rules_csv_recomputed_from_samples(reported: Path) -> None:
    samples = results(reported, "samples.csv")
    rules = results(reported, "rules.csv")
    assert len(samples) == 8
    assert list(zip(rules["rule"], rules["h"], strict=True)) == [
        (r, h) for r in RULES for h in (1.0, 2.0)
    ]
    for row in rules.to_dict("records"):
        of_rule = samples[samples["rule"] == row["rule"]]
        ref = of_rule[of_rule["h"] == 1.0]["gradient_N"].mean()
        lam = row["h"] ** FORCE_EXPONENT[row["rule"]]
        theory = lam * ref
        group = of_rule[of_rule["h"] == row["h"]].sort_values("seed").head(LARGEST_N)
        err = (theory - group["gradient_N"]).abs() / theory
        assert row["lambda_F"] == pytest.approx(lam, rel=1e-10)
        assert row["factor"] == f"h^{FORCE_EXPONENT[row['rule']]}"
        assert row["theory_N"] == pytest.approx(theory, rel=1e-10)
        assert (row["n"], row["n_used"], row["n_planned"], row["n_excluded"]) == (20, 2, 2, 0)
        assert bool(row["reference"]) == (row["h"] == 1.0)
        assert row["mean_gradient_N"] == pytest.approx(group["gradient_N"].mean(), rel=1e-10)
        assert row["mean_err"] == pytest.approx(err.mean(), rel=1e-9)
        assert row["var_err"] == pytest.approx(err.var(ddof=1), rel=1e-8)
        eps = 1e-9 * err.max()
        assert err.min() - eps <= row["ci_lo"] <= row["mean_err"] <= row["ci_hi"]
        assert row["ci_hi"] <= err.max() + eps
    # at h = 1 every factor is 1: the rules share the run, so the same gradients
    ref = rules[rules["h"] == 1.0].set_index("rule")["reference_mean_N"]
    assert ref["sakai_cgm"] == ref["exact"]
    at1 = samples[samples["h"] == 1.0]
    assert sorted(at1.groupby("run_id")["rule"].apply(sorted)) == [list(RULES)] * 2
    assert len(set(samples["run_id"])) == 6
    plans = json.loads((reported / "campaign.json").read_text())["runs"]
    assert {tuple(p["rules"]) for p in plans if p["factor"] == 1.0} == {RULES, RULES[::-1]}
    assert {tuple(p["rules"]) for p in plans if p["factor"] == 2.0} == {("exact",), ("sakai_cgm",)}
    md = (reported / "results" / "rules.md").read_text()
    assert "| sakai_cgm | 2 | 8 (h^3) |" in md and "| exact | 2 | 4 (h^2) |" in md


# ---------------------------------------------------------------- cost.csv


def test_cost_csv_recomputed_from_done_json(reported: Path) -> None:
    runs = run_records(reported)
    cost = results(reported, "cost.csv")
    assert len(runs) == 8 and len(cost) == 4  # the shared h = 1 runs count in each rule's
    runs["work"] = runs["n_particles"] * runs["steps"]
    means = runs.groupby(["rule", "h"]).agg(
        wall=("wall_s", "mean"),
        sd=("wall_s", "std"),
        steps=("steps", "mean"),
        particles=("n_particles", "mean"),
        work=("work", "mean"),
        n=("wall_s", "size"),
    )
    for row in cost.to_dict("records"):
        m = means.loc[(row["rule"], row["h"])]
        ref = means.loc[(row["rule"], 1.0)]
        assert row["mode"] == "coarse_grain" and row["n_runs"] == m["n"] == 2
        assert row["mean_wall_s"] == pytest.approx(m["wall"], rel=1e-10)
        assert row["sd_wall_s"] == pytest.approx(m["sd"], rel=1e-9)
        assert row["mean_steps"] == pytest.approx(m["steps"], rel=1e-10)
        assert row["mean_particles"] == pytest.approx(m["particles"], rel=1e-10)
        assert row["wall_ratio"] == pytest.approx(m["wall"] / ref["wall"], rel=1e-9)
        assert row["speedup"] == pytest.approx(ref["wall"] / m["wall"], rel=1e-9)
        assert row["steps_ratio"] == pytest.approx(m["steps"] / ref["steps"], rel=1e-9)
        assert row["particles_ratio"] == pytest.approx(m["particles"] / ref["particles"], rel=1e-9)
        assert row["particle_steps_ratio"] == pytest.approx(m["work"] / ref["work"], rel=1e-9)
        law = row["h"] ** COST_EXPONENT[row["rule"]]
        assert row["cost_ratio_theory"] == pytest.approx(law, rel=1e-10)
        assert row["speedup_theory"] == pytest.approx(1 / law, rel=1e-10)
        assert row["particles_ratio_theory"] == pytest.approx(row["h"] ** -2, rel=1e-10)
    # the measured particle count follows h^-2 (a packing's count, within 10 %)
    for row in cost[cost["h"] == 2.0].to_dict("records"):
        assert row["particles_ratio"] == pytest.approx(0.25, rel=0.1)
    laws = dict(zip(cost["rule"], cost["cost_law"], strict=True))
    assert laws == {"exact": "h^-3", "sakai_cgm": "h^-7/2"}
    assert "| exact | 2 | 2 of 2 |" in (reported / "results" / "cost.md").read_text()


def test_summary_and_figures(reported: Path) -> None:
    summary = json.loads((reported / "results" / "summary.json").read_text())
    rules = results(reported, "rules.csv")
    cost = results(reported, "cost.csv")
    assert [r["mean_err"] for r in summary["rules"]] == pytest.approx(
        rules["mean_err"].tolist(), rel=1e-11
    )
    assert [c["speedup"] for c in summary["cost"]] == pytest.approx(
        cost["speedup"].tolist(), rel=1e-11
    )
    assert "cost" in summary["readings"]
    for name in ("fig_rules_error_vs_scale.png", "fig_cost_vs_scale.png"):
        assert (reported / "results" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- rebuilds and failures


def snapshot(campaign: Path) -> dict[str, bytes]:
    results = campaign / "results"
    files = sorted(p for p in results.rglob("*") if p.is_file())
    return {str(p.relative_to(results)): p.read_bytes() for p in files}


def test_reports_are_byte_identical(reported: Path, tmp_path: Path) -> None:
    """The module's report, rebuilt in a copy of its campaign (with the copied curve.csv)."""
    campaign = copy_of(reported, tmp_path)
    first = snapshot(campaign)
    shutil.rmtree(campaign / "results")
    build_report(campaign)
    second = snapshot(campaign)
    assert {"rules.csv", "rules.md", "cost.csv", "cost.md", "summary.json"} <= first.keys()
    assert first.keys() == second.keys()
    assert {k for k in first if first[k] != second[k]} == set()


def test_failed_rule_runs_are_listed_and_the_others_compared(
    two_rules: Path, tmp_path: Path
) -> None:
    campaign = copy_of(two_rules, tmp_path)
    index = json.loads((campaign / "campaign.json").read_text())
    failed = sorted(
        r["run_id"] for r in index["runs"] if r["rule"] == "sakai_cgm" and r["factor"] == 2.0
    )
    for run_id in failed:
        (campaign / "runs" / run_id / "DONE.json").unlink()
        (campaign / "runs" / run_id / "FAILED.json").write_text(
            json.dumps({"status": "failed", "reason": "LIGGGHTS: lost atoms"})
        )
    build_report(campaign)
    rules = results(campaign, "rules.csv").set_index(["rule", "h"])
    bad = rules.loc[("sakai_cgm", 2.0)]
    assert (bad["n_planned"], bad["n_samples"], bad["n_excluded"], bad["n_used"]) == (2, 0, 2, 0)
    assert math.isnan(bad["mean_err"]) and math.isnan(bad["mean_gradient_N"])
    assert not math.isnan(rules.loc[("exact", 2.0), "mean_err"])
    assert rules.loc[("sakai_cgm", 1.0), "n_samples"] == 2
    md = (campaign / "results" / "rules.md").read_text()
    for run_id in failed:
        assert f"{run_id} failed: LIGGGHTS: lost atoms" in md
    cost = results(campaign, "cost.csv").set_index(["rule", "h"])
    assert cost.loc[("sakai_cgm", 2.0), "n_runs"] == 0
    assert math.isnan(cost.loc[("sakai_cgm", 2.0), "speedup"])
    assert cost.loc[("sakai_cgm", 2.0), "cost_ratio_theory"] == pytest.approx(2.0**-3.5)
    assert (campaign / "results" / "fig_rules_error_vs_scale.png").is_file()


def test_single_rule_campaign_still_gets_the_tables(two_rules: Path, tmp_path: Path) -> None:
    campaign = copy_of(two_rules, tmp_path)
    index = json.loads((campaign / "campaign.json").read_text())
    index["spec"]["rule"] = ["exact"]
    index["runs"] = [r for r in index["runs"] if r["rule"] == "exact"]
    (campaign / "campaign.json").write_text(json.dumps(index))
    build_report(campaign)
    rules = results(campaign, "rules.csv")
    assert rules["rule"].tolist() == ["exact", "exact"]
    assert results(campaign, "cost.csv")["rule"].tolist() == ["exact", "exact"]
    assert (campaign / "results" / "fig_cost_vs_scale.png").is_file()


# ---------------------------------------------------------------- the rules campaign


def test_rules_campaign_is_quasi_static_and_small() -> None:
    from cgscale.expand import expand
    from cgscale.spec.load import load_campaign

    plans = expand(load_campaign(CAMPAIGNS / "rules.yaml"))
    assert {p.rule for p in plans} == {"exact", "sakai_cgm", "spa", "modified_interaction"}
    assert len(plans) == 4 * 3 * 6
    assert all(p.quasi_static for p in plans)
    assert max(p.n_particles for p in plans) < 1000
    assert np.isclose(sorted({p.factor for p in plans}), [1.0, 1.5, 2.0]).all()
