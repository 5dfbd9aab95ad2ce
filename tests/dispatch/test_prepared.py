"""Prepared samples reused (cgscale.dispatch.prepared), on real LIGGGHTS runs of the tiny
campaign: one preparation per (h, seed) for a sweep over a loading key, the loadings start
from identical stored states and equal, bit for bit, those of a campaign without reuse; a
killed or corrupted preparation is never used; status, dry run and clean know the states."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.dispatch.prepared import PREPARED_RECORD, STAGING_PREFIX
from cgscale.dispatch.run_one import run_one
from cgscale.parse import iter_markers, read_log
from tests.conftest import ROOT, need_liggghts, shared_dir

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
RATES = ["0.01 1/s", "0.02 1/s"]

pytestmark = pytest.mark.liggghts


def _campaign(tmp: Path, name: str, **changes: object) -> Path:
    raw = yaml.safe_load(TINY.read_text())
    raw["campaign"] = name
    raw["loading"] = {**raw["loading"], "max_axial_strain": 0.004}
    raw["analysis"] = {"strain_window": [0.0, 0.002], "sample_counts": [1]}
    raw["scale_factors"] = [1, 2]
    raw["seeds"] = 2
    raw.update(changes)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _run(path: Path, out: Path) -> Path:
    import cgscale

    result = cgscale.run_campaign(cgscale.load_campaign(path), out, report=False)
    assert result.all_done, [(r.run.plan.run_id, r.status, r.reason) for r in result.results]
    return result.campaign_dir


@pytest.fixture(scope="module")
def rates(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """h = 1, 2 x 2 seeds x two loading rates (a sweep): 8 runs, 4 preparations."""
    need_liggghts()

    def build(tmp: Path) -> Path:
        path = _campaign(tmp, "rates", sweep={"loading.axial_strain_rate": RATES})
        return _run(path, tmp / "out")

    return shared_dir(tmp_path_factory, "prepared_rates", build)


@pytest.fixture(scope="module")
def alone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The faster rate alone, in a campaign of its own: every run makes its own state."""
    need_liggghts()

    def build(tmp: Path) -> Path:
        raw = yaml.safe_load(TINY.read_text())
        loading = {**raw["loading"], "max_axial_strain": 0.004, "axial_strain_rate": RATES[1]}
        path = _campaign(tmp, "alone", loading=loading)
        return _run(path, tmp / "out")

    return shared_dir(tmp_path_factory, "prepared_alone", build)


def _done(run_dir: Path) -> dict:
    return json.loads((run_dir / "DONE.json").read_text())


def _by_sample(campaign: Path) -> dict[tuple[float, int, float], Path]:
    """(h, seed, rate) -> run directory."""
    out = {}
    for run_dir in sorted((campaign / "runs").iterdir()):
        sp = json.loads((run_dir / "statepoint.json").read_text())
        rate = sp["statepoint"]["parameters"]["axial_strain_rate"]
        out[(sp["factor"], sp["seed"], rate)] = run_dir
    return out


def _loading_rows(run_dir: Path) -> pd.DataFrame:
    """The thermo rows the loading deck wrote: its log after the preparation's."""
    done = _done(run_dir)
    prep_log = Path(done["prepared"]["directory"]) / "log.liggghts"
    whole = (run_dir / "log.liggghts").read_bytes()
    head = prep_log.read_bytes()
    assert whole.startswith(head)
    part = run_dir.parent / f"{run_dir.name}.loading.log"
    part.write_bytes(whole[len(head) :])
    try:
        return read_log(part)
    finally:
        part.unlink()


def test_a_rate_sweep_prepares_each_sample_once(rates: Path) -> None:
    runs = _by_sample(rates)
    assert len(runs) == 8
    stored = sorted(p for p in (rates / "prepared").iterdir() if p.is_dir())
    assert len(stored) == 4  # one per (h, seed), not per run
    assert not list((rates / "prepared").glob(f"{STAGING_PREFIX}*"))
    for (h, seed, rate), run_dir in runs.items():
        if rate != min(r for (hh, s, r) in runs if (hh, s) == (h, seed)):
            continue
        other = next(d for (hh, s, r), d in runs.items() if (hh, s) == (h, seed) and r != rate)
        a, b = _done(run_dir)["prepared"], _done(other)["prepared"]
        assert a["key"] == b["key"]
        assert sorted([a["reused"], b["reused"]]) == [False, True]  # one made it, one reused it
        for d in (run_dir, other):  # a record's span is its wall time, a preparation made in it too
            done = _done(d)
            span = datetime.fromisoformat(done["finished"]) - datetime.fromisoformat(
                done["started"]
            )
            assert abs(span.total_seconds() - done["wall_s"]) < 1.0, done
        # both loadings start from one stored file, whose checksum its record holds
        state_a = (run_dir / "prepared.restart").resolve()
        state_b = (other / "prepared.restart").resolve()
        assert state_a == state_b and state_a.parent.name == a["key"]
        record = json.loads((state_a.parent / PREPARED_RECORD).read_text())
        assert hashlib.sha256(state_a.read_bytes()).hexdigest() == record["state_sha256"]
        # ... and no growth or consolidation of their own: every loading row is phase 3
        for d in (run_dir, other):
            rows = _loading_rows(d)
            assert set(rows["phase"].unique()) == {3.0}, d
            assert "fix adapt" not in (d / "in.biaxial2d").read_text()
            events = [m.event for m in iter_markers(d / "screen.txt")]
            assert events.count("growth_done") == 1 and events.count("prepared") == 1
            assert events.index("prepared") < events.index("loading_start")
        assert (
            _markers_of(run_dir)["loading_start"]["v_load"]
            != (_markers_of(other)["loading_start"]["v_load"])
        )


def _markers_of(run_dir: Path) -> dict[str, dict[str, str]]:
    return {m.event: dict(m.fields) for m in iter_markers(run_dir / "screen.txt")}


def test_runs_with_and_without_reuse_are_the_same_bit_for_bit(rates: Path, alone: Path) -> None:
    """The faster rate's runs of the sweep (half of them on a reused state) against the same
    runs in a campaign of their own (each made its state): the same state files, the same
    contact dumps and particle dumps, the same thermo rows."""
    swept = _by_sample(rates)
    fast = max(r for (_, _, r) in swept)
    single = _by_sample(alone)
    assert len(single) == 4
    reused = 0
    for (h, seed, rate), run_dir in single.items():
        assert rate == fast
        twin = swept[(h, seed, rate)]
        reused += _done(twin)["prepared"]["reused"]
        assert not _done(run_dir)["prepared"]["reused"]
        assert (run_dir / "prepared.restart").read_bytes() == (
            twin / "prepared.restart"
        ).read_bytes()
        for name in ("contacts.dump", "particles_start.dump", "particles_end.dump"):
            assert (run_dir / name).read_bytes() == (twin / name).read_bytes(), name
        a, b = read_log(run_dir / "log.liggghts"), read_log(twin / "log.liggghts")
        assert a.equals(b)
    assert reused >= 1  # the comparison covers reuse, not only two fresh preparations


def test_status_dry_run_and_clean_know_the_prepared_states(rates: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["status", str(rates), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["prepared"]["needed"] == 4 and data["prepared"]["made"] == 4
    assert data["prepared"]["runs_made"] == 4 and data["prepared"]["runs_reused"] == 4
    assert {r["prepared"] for r in data["runs"]} == {"made", "reused"}
    result = runner.invoke(app, ["status", str(rates)])
    assert "4 needed, 4 made, 0 to make" in result.output

    # a new loading rate on the same samples: the dry run says every state is reused
    copy = tmp_path / "out"
    shutil.copytree(rates.parent, copy, symlinks=True)
    path = _campaign(tmp_path, "rates", sweep={"loading.axial_strain_rate": [*RATES, "0.03 1/s"]})
    result = runner.invoke(app, ["run", str(path), "--out", str(copy), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "prepared states: 0 to make, 4 runs would reuse one" in result.output

    # another preparation (a changed friction): the old states become stale, clean removes them
    path = _campaign(
        tmp_path,
        "rates",
        preparation={"porosity_control": False, "friction": 0.3},
        sweep={"loading.axial_strain_rate": RATES},
    )
    result = runner.invoke(app, ["run", str(path), "--out", str(copy), "--dry-run"])
    assert "prepared states: 4 to make, 4 runs would reuse one" in result.output
    runner.invoke(app, ["render", str(path), "--out", str(copy)])
    result = runner.invoke(app, ["status", str(copy / "rates"), "--json"])
    prepared = json.loads(result.output)["prepared"]
    assert prepared["made"] == 0 and len(prepared["stale"]) == 4
    result = runner.invoke(app, ["clean", str(copy / "rates"), "--stale", "--yes"])
    assert result.exit_code == 0, result.output
    assert "removed 8 stale run directories and 4 stale or partial prepared states" in (
        result.output
    )
    assert not [p for p in (copy / "rates" / "prepared").iterdir() if p.is_dir()]


def test_a_killed_preparation_is_never_used(tmp_path: Path) -> None:
    """kill -9 of cgscale during a preparation leaves a staging directory, never a state a
    run reads; the next run prepares again (removing the leftover) and finishes."""
    need_liggghts()
    raw = yaml.safe_load(TINY.read_text())
    sample = {**raw["sample"], "width": "1.2 m", "height": "2.4 m"}  # ~800 spheres: seconds
    path = _campaign(tmp_path, "killed", scale_factors=[1], seeds=1, sample=sample)
    out = tmp_path / "out"
    assert CliRunner().invoke(app, ["render", str(path), "--out", str(out)]).exit_code == 0
    (run_dir,) = (out / "killed" / "runs").iterdir()
    cache = out / "killed" / "prepared"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cgscale", "run-one", str(run_dir)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    staging: list[Path] = []
    while time.monotonic() < deadline and proc.poll() is None:
        staging = list(cache.glob(f"{STAGING_PREFIX}*")) if cache.is_dir() else []
        if staging and "growth_done" in _screen(staging[0]):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the preparation ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(0.5)  # LIGGGHTS dies with its parent (pdeathsig)
    assert staging and staging[0].is_dir()
    assert not [p for p in cache.iterdir() if p.is_dir() and not p.name.startswith(".")]
    result = CliRunner().invoke(app, ["status", str(out / "killed"), "--json"])
    prepared = json.loads(result.output)["prepared"]
    assert prepared["made"] == 0 and len(prepared["leftovers"]) == 1

    outcome = run_one(run_dir)
    assert outcome.ok, outcome.reason
    assert not outcome.record["prepared"]["reused"]
    assert not list(cache.glob(f"{STAGING_PREFIX}*"))
    assert (cache / outcome.record["prepared"]["key"] / PREPARED_RECORD).is_file()


def _screen(staging: Path) -> str:
    try:
        return (staging / "screen.txt").read_text(errors="replace")
    except OSError:
        return ""


def test_a_corrupted_state_is_remade_and_a_changed_preparation_refused(
    rates: Path, tmp_path: Path
) -> None:
    """A stored state whose checksum fails is not used: the next run that needs it prepares
    again (and says why). A finished run whose preparation deck changed is refused."""
    copy = tmp_path / "out"
    shutil.copytree(rates.parent, copy, symlinks=True)
    runs = _by_sample(copy / "rates")
    run_dir = next(iter(runs.values()))
    key = _done(run_dir)["prepared"]["key"]
    state = copy / "rates" / "prepared" / key / "prepared.restart"
    original = state.read_bytes()
    state.write_bytes(original[:-1] + bytes([original[-1] ^ 1]))
    for name in ("DONE.json", "screen.txt", "log.liggghts"):
        (run_dir / name).unlink()
    outcome = run_one(run_dir)
    assert outcome.ok, outcome.reason
    assert "SHA-256" in outcome.record["prepared"]["remade"]
    assert state.read_bytes() == original  # the same preparation, made again

    other = next(d for d in runs.values() if d != run_dir)
    deck = other / "in.biaxial2d_prepare"
    deck.write_text(deck.read_text() + "# edited\n")
    from cgscale.dispatch.errors import RecordError

    with pytest.raises(RecordError, match=r"preparation in\.biaxial2d_prepare changed"):
        run_one(other)


def test_a_shared_cache_serves_two_campaigns(rates: Path, tmp_path: Path) -> None:
    """execution.prepared_cache: a second campaign with other loading keys reuses the states
    the first one made."""
    need_liggghts()
    cache = tmp_path / "states"
    first = _campaign(
        tmp_path, "first", scale_factors=[1], seeds=1, execution={"prepared_cache": str(cache)}
    )
    a = _run(first, tmp_path / "out")
    raw = yaml.safe_load(TINY.read_text())
    second = _campaign(
        tmp_path,
        "second",
        scale_factors=[1],
        seeds=1,
        loading={**raw["loading"], "max_axial_strain": 0.003},
        execution={"prepared_cache": "states"},  # relative to the campaign file
    )
    b = _run(second, tmp_path / "out")
    (run_a,) = (a / "runs").iterdir()
    (run_b,) = (b / "runs").iterdir()
    assert not _done(run_a)["prepared"]["reused"]
    assert _done(run_b)["prepared"]["reused"]
    assert _done(run_a)["prepared"]["key"] == _done(run_b)["prepared"]["key"]
    assert not (a / "prepared").exists() and not (b / "prepared").exists()
    result = CliRunner().invoke(app, ["status", str(b), "--json"])
    prepared = json.loads(result.output)["prepared"]
    assert prepared["shared"] and prepared["stale"] == []
