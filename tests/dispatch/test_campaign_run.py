"""`cgscale run` and `cgscale status`: parallel runs, resume, faults, signals, the lock."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.dispatch.local import LocalCampaign
from cgscale.dispatch.lock import CampaignBusyError, acquire
from cgscale.spec.load import load_campaign, parse_campaign
from tests.conftest import ROOT, need_liggghts

TINY8 = ROOT / "tests" / "campaigns" / "tiny8.yaml"
TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


def _cgscale(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cgscale", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        **kwargs,
    )


def _records(campaign_dir: Path, name: str = "DONE.json") -> dict[str, bytes]:
    return {p.parent.name: p.read_bytes() for p in campaign_dir.glob(f"runs/*/{name}")}


def _liggghts_in(directory: Path, name: str = "liggghts") -> list[int]:
    """PIDs of live ``name`` processes whose working directory is below ``directory``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            comm = (entry / "comm").read_text().strip()
            cwd = os.readlink(entry / "cwd")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if comm == name and cwd.startswith(str(directory)) and state != "Z":
            found.append(int(entry.name))
    return found


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.mark.liggghts
def test_run_status_and_zero_change_rerun(tmp_path: Path) -> None:
    need_liggghts()
    result = CliRunner().invoke(app, ["run", str(TINY8), "--out", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    root = tmp_path / "tiny8"
    done = _records(root)
    assert len(done) == 8
    status = CliRunner().invoke(app, ["status", str(tmp_path), "--json"])
    data = json.loads(status.stdout)
    assert data["counts"]["done"] == 8 and data["counts"]["pending"] == 0
    assert {r["state"] for r in data["runs"]} == {"done"}
    assert all(r["wall_s"] > 0 for r in data["runs"])
    assert {r["factor"] for r in data["runs"]} == {1.0, 2.0}
    # a rerun runs nothing and overwrites nothing
    again = CliRunner().invoke(app, ["run", str(TINY8), "--out", str(tmp_path), "--quiet"])
    assert again.exit_code == 0, again.output
    assert "8 already done, 0 to run" in again.stdout
    assert _records(root) == done
    # the spec changes: the old runs become stale, new ones pending
    edited = tmp_path / "edited.yaml"
    edited.write_text(TINY8.read_text().replace("friction: 0.5", "friction: 0.4"))
    assert CliRunner().invoke(app, ["render", str(edited), "--out", str(tmp_path)]).exit_code == 0
    data = json.loads(CliRunner().invoke(app, ["status", str(root), "--json"]).stdout)
    assert data["counts"]["stale"] == 8 and data["counts"]["pending"] == 8
    assert _records(root) == done


@pytest.mark.liggghts
def test_kill_9_then_rerun_completes(tmp_path: Path) -> None:
    need_liggghts()
    proc = _cgscale("run", str(TINY8), "--out", str(tmp_path), "--quiet", start_new_session=True)
    root = tmp_path / "tiny8"
    _wait_for(lambda: len(_records(root)) >= 2, 120, "two finished runs")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    before = _records(root)
    assert 2 <= len(before) < 8
    # the children die with cgscale (parent-death signal), none is left running
    _wait_for(lambda: not _liggghts_in(tmp_path), 10, "liggghts processes to end")
    rerun = _cgscale("run", str(TINY8), "--out", str(tmp_path), "--quiet")
    out, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    after = _records(root)
    assert len(after) == 8
    for run_id, data in before.items():
        assert after[run_id] == data, run_id  # byte-identical: never rerun or rewritten
    assert "took over the lock" in out


@pytest.mark.liggghts
def test_sigint_stops_every_child(tmp_path: Path) -> None:
    need_liggghts()
    proc = _cgscale("run", str(TINY8), "--out", str(tmp_path), "--quiet", "--workers", "2")
    _wait_for(lambda: len(_liggghts_in(tmp_path)) == 2, 60, "two running liggghts")
    running = json.loads(CliRunner().invoke(app, ["status", str(tmp_path), "--json"]).stdout)
    assert running["counts"]["running"] == 2
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert not _liggghts_in(tmp_path)
    interrupted = _records(tmp_path / "tiny8", "INTERRUPTED.json")
    assert len(interrupted) == 2
    data = json.loads(CliRunner().invoke(app, ["status", str(tmp_path), "--json"]).stdout)
    assert data["counts"]["interrupted"] == 2
    assert "interrupted" in out


@pytest.mark.liggghts
def test_sigterm_exit_143(tmp_path: Path) -> None:
    need_liggghts()
    proc = _cgscale("run", str(TINY), "--out", str(tmp_path), "--quiet")
    _wait_for(lambda: len(_liggghts_in(tmp_path)) == 1, 60, "a running liggghts")
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert not _liggghts_in(tmp_path)
    # the interrupted run is simply run again next time (without the report: the same
    # LocalCampaign as `cgscale run`, whose report the other tests here draw)
    again = LocalCampaign(load_campaign(TINY), tmp_path).run()
    assert again.all_done, [(r.status, r.reason) for r in again.results]
    (done,) = (tmp_path / "tiny").glob("runs/*/DONE.json")
    assert json.loads(done.read_text())["attempt"] == 2
    assert (done.parent / "attempts" / "1" / "INTERRUPTED.json").is_file()


def test_second_concurrent_run_is_refused(tmp_path: Path) -> None:
    spec = load_campaign(TINY)
    with acquire(tmp_path / "tiny"):
        result = CliRunner().invoke(app, ["run", str(TINY), "--out", str(tmp_path), "--quiet"])
        assert result.exit_code == 1
        line = result.stderr.strip()
        assert "another cgscale run" in line and f"pid {os.getpid()}" in line
        assert len(line.splitlines()) == 1
        with pytest.raises(CampaignBusyError):
            LocalCampaign(spec, tmp_path).run()
    assert not list((tmp_path / "tiny").glob("runs/*/DONE.json"))


def _stub(tmp_path: Path, body: str) -> str:
    path = tmp_path / "fake-liggghts"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return str(path)


def test_failures_are_recorded_and_retried(tmp_path: Path) -> None:
    """A stub that segfaults: every run fails, is retried twice, the campaign goes on."""
    text = TINY8.read_text().replace("seeds: 4", "seeds: 2")
    spec = parse_campaign(text)
    stub = _stub(tmp_path, "echo 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, stub)'\nkill -SEGV $$\n")
    result = LocalCampaign(spec, tmp_path / "out", retries=2, liggghts=stub).run()
    assert not result.all_done
    assert len(result.failures) == 4
    for failure in result.failures:
        assert failure.attempts == 3
        assert "SIGSEGV" in (failure.reason or "")
        record = json.loads((failure.run.run_dir / "FAILED.json").read_text())
        assert record["attempt"] == 3
        assert sorted(p.name for p in (failure.run.run_dir / "attempts").iterdir()) == ["1", "2"]


def test_timeout_from_the_campaign(tmp_path: Path) -> None:
    text = TINY.read_text().replace("timeout: 30 min", "timeout: 1 s")
    stub = _stub(tmp_path, "sleep 600\n")
    result = LocalCampaign(parse_campaign(text), tmp_path, liggghts=stub).run()
    (failure,) = result.failures
    assert "timeout" in (failure.reason or "")
    assert not _liggghts_in(tmp_path, "sleep")


def test_run_bad_campaign_exit_2(tmp_path: Path) -> None:
    bad = ROOT / "tests" / "bad_campaigns" / "width_wrong_dimension.yaml"
    result = CliRunner().invoke(app, ["run", str(bad), "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "sample.width" in result.stderr
    assert not any(tmp_path.iterdir())


def test_status_of_a_non_campaign(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["status", str(tmp_path)])
    assert result.exit_code == 2
    assert "not a campaign directory" in result.stderr


def test_report_of_a_campaign_with_no_finished_run(tmp_path: Path) -> None:
    assert CliRunner().invoke(app, ["render", str(TINY8), "--out", str(tmp_path)]).exit_code == 0
    result = CliRunner().invoke(app, ["report", str(tmp_path / "tiny8")])
    # nothing to report (issue 11): exit 1, saying so, and no results/ full of empty files
    assert result.exit_code == 1, result.output
    assert "nothing to report: no run is done and usable (8 pending)" in result.output
    assert not (tmp_path / "tiny8" / "results").exists()


def test_eta_extrapolates_time_per_particle_step() -> None:
    from cgscale.dispatch.local import Progress

    p = Progress(total=3, workers=2)
    assert p.eta_s() is None
    p.done, p.wall_times, p.finished_cost, p.remaining_cost = 1, [10.0], 100.0, 50.0
    assert p.eta_s() == pytest.approx(2.5)  # 50 units x 0.1 s per unit / 2 workers
