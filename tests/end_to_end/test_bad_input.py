"""Bad input never hangs, crashes or destroys (issue 11, item 1).

Each test was seen failing before the fix: a billion seeds allocated a billion-element list
(over a minute, a MemoryError under a memory limit), `report` rebuilt results/ in place
(a failure half-way left a mixture; nothing to report replaced good results with empty
ones, exit 0), and `run --workers 0` silently used the campaign's value.
"""

from __future__ import annotations

import hashlib
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.errors import SpecError
from cgscale.spec import load as spec_load
from cgscale.spec.load import CampaignSizeError, load_campaign
from tests.conftest import ROOT
from tests.parse.test_parse_dump import tiny_campaign  # noqa: F401  (fixture)
from tests.stats.test_stats import copy_campaign

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
runner = CliRunner()


def campaign_with(tmp_path: Path, **keys: str) -> Path:
    """tiny.yaml with some of its top-level lines replaced (``seeds="1000"``)."""
    lines = TINY.read_text(encoding="utf-8").splitlines()
    for key, value in keys.items():
        index = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
        lines[index] = f"{key}: {value}"
    path = tmp_path / "campaign.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def one_error_line(output: str) -> str:
    lines = [line for line in output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), output
    assert "Traceback" not in output
    return lines[0]


# ---------------------------------------------------------------- counts that explode


def test_a_billion_seeds_is_refused_at_once(tmp_path: Path) -> None:
    path = campaign_with(tmp_path, seeds="1000000000")
    start = time.perf_counter()
    with pytest.raises(CampaignSizeError) as caught:
        load_campaign(path)
    assert time.perf_counter() - start < 1.0
    assert caught.value.key == "seeds" and not caught.value.confirmable
    assert "1,000,000,000 seeds: at most 100,000" in str(caught.value)
    assert f"{path}:7" in str(caught.value)  # the file and the line of the key
    result = runner.invoke(app, ["expand", str(path), "--yes"])  # --yes does not lift it
    assert result.exit_code == 2
    assert "at most 100,000" in one_error_line(result.output)


def test_a_billion_seeds_under_a_memory_limit_is_one_line(tmp_path: Path) -> None:
    """As a user saw it: `cgscale expand` under ulimit -v, in its own process."""
    path = campaign_with(tmp_path, seeds="1000000000")

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", "expand", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=limit,
    )
    assert proc.returncode == 2, proc.stderr
    assert "MemoryError" not in proc.stderr
    assert "at most 100,000" in one_error_line(proc.stderr)


def test_too_many_runs_need_yes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = campaign_with(tmp_path, scale_factors="[1, 2, 3]", seeds="4000")
    with pytest.raises(CampaignSizeError) as caught:
        load_campaign(path)
    assert caught.value.confirmable
    assert "1 rule(s) x 3 scale factor(s) x 4,000 seed(s) = 12,000 runs" in str(caught.value)
    result = runner.invoke(app, ["expand", str(path)])
    assert result.exit_code == 2
    line = one_error_line(result.output)
    assert "more than the limit of 10,000 runs" in line and line.endswith("pass --yes to go on")
    for command in (["render", "--out", str(tmp_path / "o")], ["run", "--out", str(tmp_path)]):
        result = runner.invoke(app, [command[0], str(path), *command[1:]])
        assert result.exit_code == 2 and "pass --yes" in result.output
    assert not (tmp_path / "o").exists()
    # --yes lifts the limit; the limit itself is a module constant (small here, for speed)
    monkeypatch.setattr(spec_load, "MAX_RUNS", 2)
    small = campaign_with(tmp_path, scale_factors="[1, 2]", seeds="2")
    assert runner.invoke(app, ["expand", str(small)]).exit_code == 2
    result = runner.invoke(app, ["expand", str(small), "--yes", "--json"])
    assert result.exit_code == 0, result.output
    assert result.output.count('"run_id"') == 4


def test_scale_factor_count_is_bounded(tmp_path: Path) -> None:
    factors = "[" + ", ".join(str(1 + i / 1000) for i in range(1001)) + "]"
    with pytest.raises(SpecError, match=r"1,001 scale factors: at most 1,000"):
        load_campaign(campaign_with(tmp_path, scale_factors=factors), max_runs=None)


# ---------------------------------------------------------------- options out of range


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["run", str(TINY), "--workers", "0"], "--workers: must be at least 1, got 0"),
        (["run", str(TINY), "--retries", "-1"], "--retries: must be at least 0, got -1"),
        (["verify", str(TINY), "--workers", "0"], "--workers: must be at least 1"),
        (["verify", str(TINY), "--tolerance", "0"], "--tolerance: must be finite and > 0"),
        (["verify", str(TINY), "--tolerance", "nan"], "--tolerance: must be finite and > 0"),
        (["verify", str(TINY), "--horizon", "0"], "--horizon: must be at least 1"),
        (["submit", str(TINY), "--throttle", "0", "--dry-run"], "--throttle: must be at least"),
        (["submit", str(TINY), "--array-limit", "0", "--dry-run"], "--array-limit: must be"),
        (["run-task", "x", "--list", "y", "--index", "-1"], "--index: must be at least 0"),
        (["run-one", "x", "--mpi-ranks", "0"], "--mpi-ranks: must be at least 1"),
        (["run-one", "x", "--timeout", "0 s"], "--timeout: must be a positive duration"),
    ],
)
def test_out_of_range_options_exit_2(tmp_path: Path, args: list[str], text: str) -> None:
    args = [a if a != str(TINY) else str(TINY) for a in args]
    result = runner.invoke(app, [*args, *(["--out", str(tmp_path)] if args[0] == "run" else [])])
    assert result.exit_code == 2, result.output
    assert text in one_error_line(result.output)
    assert not any(tmp_path.iterdir())  # nothing rendered, nothing run


# ---------------------------------------------------------------- report never destroys


def snapshot(results: Path) -> dict[str, str]:
    return {
        str(p.relative_to(results)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(results.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def reported(tiny_campaign: Path, tmp_path: Path) -> Path:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path)
    result = runner.invoke(app, ["report", str(campaign), "--no-figures"])
    assert result.exit_code == 0, result.output
    return campaign


def test_report_bad_series_leaves_results(reported: Path) -> None:
    before = snapshot(reported / "results")
    result = runner.invoke(app, ["report", str(reported), "--series", "bar"])
    assert result.exit_code == 2
    assert "no series 'bar'" in one_error_line(result.output)
    assert snapshot(reported / "results") == before


def test_report_with_nothing_to_report_exits_1_and_keeps_results(reported: Path) -> None:
    before = snapshot(reported / "results")
    assert before  # the good results of the fixture
    for done in (reported / "runs").glob("*/DONE.json"):
        done.unlink()  # as after an accidental clean-up: no finished run any more
    result = runner.invoke(app, ["report", str(reported), "--no-figures"])
    assert result.exit_code == 1, result.output
    line = one_error_line(result.output)
    assert "nothing to report: no run is done and usable (6 pending)" in line
    assert snapshot(reported / "results") == before
    assert [p.name for p in reported.iterdir() if p.name.startswith(".results")] == []


def test_report_on_a_fresh_campaign_writes_nothing(tmp_path: Path) -> None:
    result = runner.invoke(app, ["render", str(TINY), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["report", str(tmp_path / "tiny")])
    assert result.exit_code == 1
    assert "nothing to report" in one_error_line(result.output)
    assert not (tmp_path / "tiny" / "results").exists()


def test_report_failing_half_way_keeps_the_old_results(
    reported: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from cgscale.stats import build as build_module
    from cgscale.stats import report as report_module

    before = snapshot(reported / "results")

    def broken(*args: object, **kwargs: object) -> str:
        raise RuntimeError("disk full (simulated)")

    monkeypatch.setattr(build_module, "measures_markdown", broken)
    with pytest.raises(RuntimeError, match="simulated"):
        report_module.build_report(reported, measure="deviator_stress", figures=False)
    assert snapshot(reported / "results") == before
    assert [p.name for p in reported.iterdir() if p.name.startswith(".results")] == []
    monkeypatch.undo()
    summary = report_module.build_report(reported, measure="deviator_stress", figures=False)
    assert summary.results_dir == reported / "results"
    assert all(p.is_file() and p.is_relative_to(summary.results_dir) for p in summary.files)
    after = snapshot(reported / "results")
    assert after.keys() == before.keys() and after["samples.csv"] != before["samples.csv"]
