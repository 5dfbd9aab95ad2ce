"""Seeds where they are needed: the plan, and the loop on a synthetic campaign."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats

from cgscale.dispatch.adaptive import load_plan, next_counts, run_adaptive, summary_lines
from cgscale.expand import expand, seed_key
from cgscale.spec.load import parse_campaign
from tests.conftest import ROOT, need_liggghts

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


def _spec(target: float, max_seeds: int | None = None, seeds: int = 3):
    text = TINY.read_text().replace("scale_factors: [1]", "scale_factors: [1, 2, 4]")
    text = text.replace("seeds: 1", f"seeds: {seeds}")
    extra = f"\n  target_halfwidth: {target}" + (f"\n  max_seeds: {max_seeds}" if max_seeds else "")
    text = text.replace("  sample_counts: [5, 10, 20]", "  sample_counts: [5, 10, 20]" + extra)
    return parse_campaign(text, TINY)


def _tiny_adaptive(tmp_path: Path, name: str) -> Path:
    """The tiny campaign at h = 1, 2 with 2 seeds, a target it cannot meet, max 3 seeds."""
    text = TINY.read_text().replace("scale_factors: [1]", "scale_factors: [1, 2]")
    text = text.replace("seeds: 1", "seeds: 2").replace("campaign: tiny", f"campaign: {name}")
    text = text.replace(
        "  sample_counts: [5, 10, 20]",
        "  sample_counts: [5, 10, 20]\n  target_halfwidth: 0.0001\n  max_seeds: 3",
    )
    campaign = tmp_path / f"{name}.yaml"
    campaign.write_text(text)
    return campaign


def test_next_counts_follows_the_square_root_law() -> None:
    rows = [("exact", {}, 1.0, 4, 0.004), ("exact", {}, 2.0, 4, 0.02), ("exact", {}, 4.0, 8, 0.1)]
    plan, decisions = next_counts(rows, {}, target=0.01, max_seeds=40)
    assert [d.status for d in decisions] == ["target met", "more seeds", "more seeds"]
    assert plan[seed_key("exact", {}, 2.0)] == 16  # 4 x (0.02 / 0.01)^2
    assert plan[seed_key("exact", {}, 4.0)] == 40  # 8 x 100, capped at 40
    again, decisions = next_counts([("exact", {}, 4.0, 40, 0.05)], plan, 0.01, 40)
    assert decisions[0].status == "max seeds" and again == plan


def _synthetic(spec, sd_of_h: dict[float, float]):
    """A fake campaign: each run's signed error drawn once per (h, seed), so a rerun with
    more seeds keeps the old samples; the measure's half-width is the t-interval's."""
    rng = np.random.default_rng(11)
    draws = {(h, s): float(rng.normal(0, sd_of_h[h])) for h in sd_of_h for s in range(200)}
    ran: list[int] = []

    def run_round(current) -> bool:
        ran.append(len(expand(current)))
        return True

    def measure_round():
        by_h: dict[float, list[float]] = {}
        for plan in expand(spec):
            by_h.setdefault(plan.factor, []).append(draws[(plan.factor, plan.seed)])
        rows = []
        for h, e in sorted(by_h.items()):
            n = len(e)
            hw = stats.t.ppf(0.975, n - 1) * np.std(e, ddof=1) / math.sqrt(n)
            rows.append(("exact", {}, h, n, float(hw)))
        return rows

    return run_round, measure_round, ran


def test_adaptive_seeding_stops_at_the_target(tmp_path: Path) -> None:
    spec = _spec(target=0.02, max_seeds=200)
    run_round, measure_round, ran = _synthetic(spec, {1.0: 0.01, 2.0: 0.03, 4.0: 0.06})
    decisions = run_adaptive(spec, tmp_path, run_round, measure_round)
    assert {d.status for d in decisions} == {"target met"}
    assert all(d.halfwidth <= 0.02 for d in decisions)
    by_h = {d.h: d.n for d in decisions}
    assert by_h[1.0] == 3 and by_h[2.0] > 3 and by_h[4.0] > by_h[2.0]  # seeds where needed
    plans = expand(spec)
    at = {h: sorted(p.seed for p in plans if p.factor == h) for h in (1.0, 2.0, 4.0)}
    assert at[2.0] == at[4.0][: len(at[2.0])] and at[1.0] == [0, 1, 2]  # shared prefixes
    assert ran[0] == 9 and ran[-1] == len(plans) and len(ran) >= 2
    saved = json.loads((tmp_path / "seeds.json").read_text())
    assert saved["counts"] == load_plan(tmp_path)
    assert all(line.endswith("target met") for line in summary_lines(decisions, 0.02))


def test_adaptive_seeding_stops_at_max_seeds_when_unreachable(tmp_path: Path) -> None:
    spec = _spec(target=0.001, max_seeds=12)
    run_round, measure_round, _ = _synthetic(spec, {1.0: 0.05, 2.0: 0.05, 4.0: 0.05})
    decisions = run_adaptive(spec, tmp_path, run_round, measure_round)
    assert {d.status for d in decisions} == {"max seeds"}
    assert {d.n for d in decisions} == {12}
    assert len(expand(spec)) == 3 * 12


def test_adaptive_keys_are_validated() -> None:
    from cgscale.errors import SpecError

    with pytest.raises(SpecError, match="target_halfwidth"):
        _spec(target=2.0)


@pytest.fixture(scope="module")
def adapted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Any]:
    """The adaptive tiny campaign run once through the API (4 runs, then 2 more seeds):
    its spec, its OUT directory and the result. The CLI test runs a copy of it."""
    from cgscale import api

    need_liggghts()
    out = tmp_path_factory.mktemp("adaptive")
    campaign = _tiny_adaptive(out, "adapt")
    return campaign, out, api.run_campaign(api.load_campaign(campaign), out)


@pytest.mark.liggghts
def test_run_campaign_adds_real_seeds_until_max_seeds(adapted: tuple[Path, Path, Any]) -> None:
    from cgscale import api

    campaign, out, result = adapted
    assert result.all_done
    root = out / "adapt"
    index = json.loads((root / "campaign.json").read_text())
    assert sorted((r["factor"], r["seed"]) for r in index["runs"]) == [
        (1.0, 0),
        (1.0, 1),
        (1.0, 2),
        (2.0, 0),
        (2.0, 1),
        (2.0, 2),
    ]
    saved = json.loads((root / "seeds.json").read_text())
    assert {d["status"] for d in saved["decisions"]} == {"max seeds"}
    samples = api.load_results(root).samples
    assert len(samples) == 6
    again = api.run_campaign(api.load_campaign(campaign), out)  # resumes: nothing to run
    assert again.all_done and len(again.results) == 6


@pytest.mark.liggghts
def test_cli_run_says_where_seeding_stopped_and_status_shows_the_plan(
    adapted: tuple[Path, Path, Any], tmp_path: Path
) -> None:
    """`cgscale run` on a copy of the API's campaign (its seeds were added there)."""
    from typer.testing import CliRunner

    from cgscale.cli import app

    campaign, out, _ = adapted
    shutil.copytree(out / "adapt", tmp_path / "adapt")
    result = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "seeds: exact h = 2: 3 seeds" in result.output and "max seeds" in result.output
    status = CliRunner().invoke(app, ["status", str(tmp_path / "adapt"), "--json"])
    data = json.loads(status.stdout)
    assert data["counts"]["done"] == 6 and len(data["seeds"]["decisions"]) == 2
    plan = CliRunner().invoke(app, ["run", str(campaign), "--out", str(tmp_path), "--dry-run"])
    assert plan.exit_code == 0 and "6" in plan.output
