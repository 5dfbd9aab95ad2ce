"""Workflow conveniences (issue 11, item 2): run --dry-run, clean --stale, init, the campaign
log, -h and an example in every command's help, shell completion."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.layout import CAMPAIGN_LOG
from cgscale.spec.load import load_campaign
from tests.conftest import CAMPAIGNS, ROOT
from tests.parse.test_parse_dump import tiny_campaign  # noqa: F401  (fixture)

runner = CliRunner()
TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


@pytest.fixture
def finished(tiny_campaign: Path, tmp_path: Path) -> tuple[Path, Path]:  # noqa: F811
    """A copy of the finished tiny campaign (6 runs done): (its spec file, its OUT dir)."""
    spec = tmp_path / "tiny.yaml"
    shutil.copy(tiny_campaign.parent.parent / "tiny.yaml", spec)
    shutil.copytree(tiny_campaign, tmp_path / "out" / "tiny")
    return spec, tmp_path / "out"


def plan(spec: Path, out: Path) -> tuple[str, str]:
    result = runner.invoke(app, ["run", str(spec), "--out", str(out), "--dry-run"])
    assert result.exit_code == 0, result.output
    return result.output, result.output.strip().splitlines()[-1]


# ---------------------------------------------------------------- run --dry-run


def test_dry_run_of_a_new_campaign_creates_nothing(tmp_path: Path) -> None:
    _, last = plan(TINY, tmp_path / "out")
    assert last.startswith("dry run: 1 would run (1 new), 0 done, 0 stale")
    assert last.endswith("nothing rendered or run")
    assert not (tmp_path / "out").exists()


def test_dry_run_says_what_is_done_failed_stale_and_broken(finished: tuple[Path, Path]) -> None:
    spec, out = finished
    runs = sorted((out / "tiny" / "runs").iterdir())
    _, last = plan(spec, out)
    assert last.startswith("dry run: 0 would run, 6 done, 0 stale, 0 running, 0 with an invalid")
    # one failed run, one DONE.json that no longer matches its deck, one stale directory
    (runs[0] / "DONE.json").unlink()
    (runs[0] / "FAILED.json").write_text(json.dumps({"status": "failed", "reason": "boom"}))
    with (runs[1] / runs[1].name).open("w"):
        pass
    deck = json.loads((runs[1] / "statepoint.json").read_text())["deck"]
    (runs[1] / deck).write_text("# edited by hand\n")
    shutil.copytree(runs[2], runs[2].parent / "0000000000000000")
    before = sorted(p.name for p in runs[0].iterdir())
    _, last = plan(spec, out)
    assert last.startswith("dry run: 1 would run (1 failed), 4 done, 1 stale, 0 running, 1 with")
    result = runner.invoke(app, ["run", str(spec), "--out", str(out), "--dry-run", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["counts"] == {"run": 1, "done": 4, "running": 0, "error": 1, "stale": 1}
    by_id = {r["run_id"]: r for r in data["runs"]}
    assert by_id[runs[0].name]["state"] == "failed" and by_id[runs[0].name]["reason"] == "boom"
    assert "changed since this run finished" in by_id[runs[1].name]["reason"]
    assert by_id["0000000000000000"]["action"] == "stale"
    assert sorted(p.name for p in runs[0].iterdir()) == before  # nothing executed or moved
    # a physics change: every run gets a new id, the old ones are stale
    edited = spec.read_text().replace("friction: 0.5", "friction: 0.4")
    spec.write_text(edited)
    _, last = plan(spec, out)
    assert last.startswith("dry run: 6 would run (6 new), 0 done, 7 stale")


# ---------------------------------------------------------------- clean --stale


def test_clean_stale_lists_asks_and_removes(finished: tuple[Path, Path]) -> None:
    _, out = finished
    root = out / "tiny"
    runs = sorted((root / "runs").iterdir())
    stale = [root / "runs" / "0000000000000000", root / "runs" / "1111111111111111"]
    for path in stale:
        shutil.copytree(runs[0], path)
    result = runner.invoke(app, ["clean", str(root)])
    assert result.exit_code == 2 and "--stale" in result.output
    result = runner.invoke(app, ["clean", str(root), "--stale"], input="n\n")
    assert result.exit_code == 1 and "nothing removed" in result.output
    assert all(str(p) in result.output for p in stale)
    assert all(p.is_dir() for p in stale)
    result = runner.invoke(app, ["clean", str(root), "--stale"])  # no answer (no terminal)
    assert result.exit_code == 1 and all(p.is_dir() for p in stale)
    result = runner.invoke(app, ["clean", str(out), "--stale"], input="y\n")
    assert result.exit_code == 0, result.output
    assert "removed 2 stale run directories" in result.output
    assert not any(p.exists() for p in stale)
    assert sorted((root / "runs").iterdir()) == runs  # the current runs untouched
    result = runner.invoke(app, ["clean", str(root), "--stale", "--yes"])
    assert result.exit_code == 0 and "no stale runs" in result.output


def test_clean_refuses_while_a_run_holds_the_campaign(finished: tuple[Path, Path]) -> None:
    from cgscale.dispatch.lock import acquire

    _, out = finished
    shutil.copytree(next((out / "tiny" / "runs").iterdir()), out / "tiny" / "runs" / ("0" * 16))
    with acquire(out / "tiny"):
        result = runner.invoke(app, ["clean", str(out / "tiny"), "--stale", "--yes"])
    assert result.exit_code == 1 and "another cgscale run" in result.output
    assert (out / "tiny" / "runs" / ("0" * 16)).is_dir()


# ---------------------------------------------------------------- init


def test_init_writes_a_commented_starter_that_loads(tmp_path: Path) -> None:
    result = runner.invoke(app, ["init", str(tmp_path / "study")])
    assert result.exit_code == 0, result.output
    path = tmp_path / "study" / "smoke.yaml"
    text = path.read_text()
    assert text.startswith("# A starter campaign, written by `cgscale init`")
    assert f"cgscale run {path} --out {tmp_path / 'study' / 'runs'} --dry-run" in text
    started = load_campaign(path)
    shipped = load_campaign(CAMPAIGNS / "smoke.yaml")
    assert started.model_dump() == shipped.model_dump()
    result = runner.invoke(app, ["init", str(tmp_path / "study")])
    assert result.exit_code == 2 and "exists; nothing was written" in result.output
    assert runner.invoke(app, ["init", str(tmp_path / "study"), "--force"]).exit_code == 0
    result = runner.invoke(app, ["init", str(tmp_path), "--from", "smok"])
    assert result.exit_code == 2 and "did you mean 'smoke'" in result.output
    result = runner.invoke(app, ["init", str(tmp_path / "p"), "--from", "paper"])
    assert result.exit_code == 0 and (tmp_path / "p" / "paper.yaml").is_file()


# ---------------------------------------------------------------- the campaign log


def test_every_command_on_a_campaign_is_logged(finished: tuple[Path, Path]) -> None:
    spec, out = finished
    root = out / "tiny"
    log = root / CAMPAIGN_LOG
    assert runner.invoke(app, ["status", str(root)]).exit_code == 0
    assert runner.invoke(app, ["render", str(spec), "--out", str(out)]).exit_code == 0
    assert runner.invoke(app, ["report", str(root), "--series", "bar"]).exit_code == 2
    lines = log.read_text().splitlines()
    assert len(lines) == 3
    assert " cgscale 0.1.0 pid " in lines[0]
    assert 'cgscale status {"as_json": false, "directory": "' in lines[0]
    assert lines[0].split(" -> ")[1].startswith("exit 0 (")
    assert "cgscale render {" in lines[1] and '"yes": false' in lines[1]
    assert "cgscale report {" in lines[2] and '"series": "bar"' in lines[2]
    assert " -> exit 2: " in lines[2] and "no series 'bar'" in lines[2]
    # commands that made nothing leave no log behind
    assert runner.invoke(app, ["status", str(out / "nowhere")]).exit_code == 2
    assert not (out / "nowhere").exists()


# ---------------------------------------------------------------- help and completion


def _commands() -> list[list[str]]:
    import typer.main

    group = typer.main.get_group(app)
    words = []
    for name, cmd in group.commands.items():
        words.append([name])
        for sub in getattr(cmd, "commands", {}):
            words.append([name, sub])
    return words


def test_every_command_has_h_and_an_example() -> None:
    commands = _commands()
    assert {"run", "clean", "init", "verify", "submit", "report"} <= {c[0] for c in commands}
    assert ["templates", "show"] in commands
    top = runner.invoke(app, ["-h"])
    assert top.exit_code == 0 and "clean" in top.output and "init" in top.output
    for words in commands:
        result = runner.invoke(app, [*words, "-h"], terminal_width=200)
        assert result.exit_code == 0, (words, result.output)
        assert f"Example: cgscale {' '.join(words)}" in result.output, words


def test_shell_completion() -> None:
    env = {**os.environ, "_CGSCALE_COMPLETE": "complete_bash", "COMP_WORDS": "cgscale cl"}
    env["COMP_CWORD"] = "1"
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale"], env=env, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0 and proc.stdout.split() == ["clean"], proc.stderr
    result = runner.invoke(app, ["--help"])
    assert "--install-completion" in result.output and "--show-completion" in result.output
