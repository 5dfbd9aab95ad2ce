"""Launching LIGGGHTS the way a cluster wants (issue 11, item 3): execution.launcher with stub
launchers, --liggghts, and --runs-per-task (unit tests, then the real one-node Slurm)."""

from __future__ import annotations

import itertools
import json
import os
import shutil
import stat
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.dispatch import read_record
from cgscale.dispatch import slurm as sl
from cgscale.dispatch.errors import DispatchError, TaskError
from cgscale.dispatch.launch import OPEN_MPI_ROOT_FLAG, launch_argv
from cgscale.dispatch.run_one import build_argv
from cgscale.errors import SpecError
from cgscale.spec.load import load_campaign
from tests.conftest import ROOT, need_liggghts

runner = CliRunner()
TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
TINY8 = ROOT / "tests" / "campaigns" / "tiny8.yaml"
COMMAND = ["stdbuf", "-oL", "liggghts", "-in", "in.x", "-log", "log.liggghts"]


def stub(bin_dir: Path, name: str, version: str = "mpirun (Open MPI) 4.1.4") -> Path:
    """A launcher that answers --version, appends its argv to NAME.argv and then runs the
    command after its options (so one real LIGGGHTS process stands for the ranks)."""
    bin_dir.mkdir(parents=True, exist_ok=True)
    path = bin_dir / name
    path.write_text(
        "#!/bin/bash\n"
        f'if [ "$1" = "--version" ]; then echo "{version}"; exit 0; fi\n'
        f'echo "$0 $*" >> "{bin_dir}/{name}.argv"\n'
        'while [ $# -gt 0 ] && [ "${1##*/}" != "stdbuf" ]; do shift; done\n'
        'exec "$@"\n'
    )
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


@pytest.fixture
def stubs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    bin_dir = tmp_path / "bin"
    stub(bin_dir, "mpirun")
    stub(bin_dir, "mpiexec", "HYDRA build details: Version: 4.0 (MPICH)")
    stub(bin_dir, "srun", "slurm 22.05.8")
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    return bin_dir


def test_named_launchers(stubs: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    argv = launch_argv(COMMAND, "mpirun", 2)
    assert argv == [str(stubs / "mpirun"), OPEN_MPI_ROOT_FLAG, "-np", "2", *COMMAND]
    # mpiexec here is MPICH: no Open MPI flag, even as root
    assert launch_argv(COMMAND, "mpiexec", 3) == [str(stubs / "mpiexec"), "-n", "3", *COMMAND]
    assert launch_argv(COMMAND, "srun", 4) == [str(stubs / "srun"), "-n", "4", *COMMAND]
    monkeypatch.setattr(os, "geteuid", lambda: 1000)  # not root: Open MPI needs no flag
    assert OPEN_MPI_ROOT_FLAG not in launch_argv(COMMAND, "mpirun", 2)


def test_a_template_launcher_is_used_as_written(stubs: Path) -> None:
    template = f"{stubs / 'mpirun'} --bind-to core -np {{ranks}} {{command}} --tail"
    argv = launch_argv(COMMAND, template, 6)
    assert argv == [str(stubs / "mpirun"), "--bind-to", "core", "-np", "6", *COMMAND, "--tail"]
    with pytest.raises(DispatchError, match=r"with the word \{command\}"):
        launch_argv(COMMAND, "mpirun -np {ranks}", 2)
    with pytest.raises(DispatchError, match="first word must be the launching program"):
        launch_argv(COMMAND, "{command}", 2)
    # one rank: no launcher at all
    one = build_argv("in.x", liggghts="bash", mpi_ranks=1, launcher=template)
    assert str(stubs) not in " ".join(one) and one[-6:-4] == ["-oL", shutil.which("bash")]


def test_the_launcher_is_checked_in_the_campaign(tmp_path: Path) -> None:
    text = TINY.read_text().replace("  mpi_ranks: 1\n", "  mpi_ranks: 1\n  launcher: mpirnu\n")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SpecError, match=r"execution.launcher: launcher 'mpirnu': expected one of"):
        load_campaign(path)


def _campaign(tmp_path: Path, launcher: str, ranks: int = 2) -> Path:
    text = TINY.read_text().replace(
        "  mpi_ranks: 1\n", f"  mpi_ranks: {ranks}\n  launcher: {json.dumps(launcher)}\n"
    )
    path = tmp_path / "tiny.yaml"
    path.write_text(text)
    return path


@pytest.mark.liggghts
def test_run_through_a_stub_launcher_and_liggghts(stubs: Path, tmp_path: Path) -> None:
    """A real run: the template launcher and a --liggghts wrapper both show in the record."""
    need_liggghts()
    wrapper = stubs / "my-liggghts"
    wrapper.write_text(f'#!/bin/bash\necho "$*" >> "{stubs}/liggghts.argv"\nexec liggghts "$@"\n')
    wrapper.chmod(0o755)
    spec = _campaign(tmp_path, f"{stubs / 'mpirun'} -np {{ranks}} --oversubscribe {{command}}")
    out = tmp_path / "out"
    result = runner.invoke(
        app, ["run", str(spec), "--out", str(out), "--quiet", "--liggghts", str(wrapper)]
    )
    assert result.exit_code == 0, result.output
    (run_dir,) = (out / "tiny" / "runs").iterdir()
    record = read_record(run_dir)
    assert record is not None and record["status"] == "done" and record["mpi_ranks"] == 2
    assert (
        record["argv"][-9:]
        == [
            str(stubs / "mpirun"),
            "-np",
            "2",
            "--oversubscribe",
            shutil.which("stdbuf"),
            "-oL",
            str(wrapper),
            *("-in", "in.biaxial2d", "-log", "log.loading.liggghts"),  # the loading's
        ][-9:]
    )
    # two launches through both: the preparation, then the loading
    assert (stubs / "mpirun.argv").read_text().count("-np 2 --oversubscribe") == 2
    assert (stubs / "liggghts.argv").read_text().splitlines() == [
        "-in in.biaxial2d_prepare -log log.liggghts",
        "-in in.biaxial2d -log log.loading.liggghts",
    ]
    result = runner.invoke(app, ["run", str(spec), "--out", str(out), "--liggghts", "nope"])
    assert result.exit_code == 2 and "--liggghts: 'nope' is not an executable" in result.output


# ---------------------------------------------------------------- --runs-per-task


def test_runs_per_task_script_and_lists(tmp_path: Path) -> None:
    cdir = tmp_path / "c"
    ids = [f"r{i}" for i in range(7)]
    plans = sl.plan_arrays(cdir, ids, array_limit=2, runs_per_task=3)
    assert [p.run_ids for p in plans] == [tuple(ids[:6]), tuple(ids[6:])]
    assert [p.array_spec(None) for p in plans] == ["0-1", "0-0"]
    options = sl.SlurmOptions(runs_per_task=3, liggghts="/opt/liggghts/bin/lmp")
    text = sl.sbatch_script(
        plans[0],
        campaign="c",
        campaign_dir=cdir,
        options=options,
        execution=sl.Execution(timeout_s=600.0),
    )
    assert "#SBATCH --array=0-1\n" in text
    assert "#SBATCH --time=0-00:35:00\n" in text  # 3 runs x 600 s + 300 s margin
    assert "# task i runs the run ids on lines 3 i + 1 .. 3 i + 3 of array-0001.runs" in text
    assert text.rstrip().endswith(
        '--index "$SLURM_ARRAY_TASK_ID" --runs-per-task 3 --liggghts /opt/liggghts/bin/lmp'
    )
    listing = tmp_path / "list.runs"
    listing.write_text("".join(f"{r}\n" for r in ids))
    assert sl.task_run_ids(listing, 0, 3) == ids[:3]
    assert sl.task_run_ids(listing, 2, 3) == ids[6:]
    with pytest.raises(TaskError, match="task 3 is out of range: the list holds 7 run ids"):
        sl.task_run_ids(listing, 3, 3)
    with pytest.raises(DispatchError, match="runs per task must be at least 1"):
        sl.SlurmOptions(runs_per_task=0)


def test_states_of_bundled_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "slurm").mkdir()
    subs = [{"job_id": "7", "run_ids": ["a", "b", "c", "d", "e"], "runs_per_task": 2}]
    (tmp_path / "slurm" / "jobs.json").write_text(json.dumps({"submissions": subs}))
    live = {("7", 0): sl.JobState.COMPLETED, ("7", 1): sl.JobState.RUNNING}
    live[("7", 2)] = sl.JobState.PENDING
    monkeypatch.setattr(sl.states, "squeue_states", lambda ids: live)
    monkeypatch.setattr(sl.states, "sacct_states", lambda ids: None)
    states = sl.slurm_states(tmp_path)
    assert states == {
        "a": sl.JobState.COMPLETED,
        "b": sl.JobState.COMPLETED,
        "c": sl.JobState.RUNNING,
        "d": sl.JobState.RUNNING,
        "e": sl.JobState.PENDING,
    }


@pytest.mark.slurm
@pytest.mark.liggghts
@pytest.mark.slow
def test_runs_per_task_on_a_real_slurm(slurm: None, tmp_path: Path) -> None:
    """Eight short runs in two array tasks of four: each run has its own record."""
    out = tmp_path / "out"
    result = runner.invoke(app, ["submit", str(TINY8), "--out", str(out), "--runs-per-task", "4"])
    assert result.exit_code == 0, result.output
    root = out / "tiny8"
    (sub,) = json.loads((root / "slurm" / "jobs.json").read_text())["submissions"]
    assert sub["array"] == "0-1" and sub["runs_per_task"] == 4 and len(sub["run_ids"]) == 8
    deadline = time.monotonic() + 300
    while not all((root / "runs" / r / "DONE.json").exists() for r in sub["run_ids"]):
        failed = [r for r in sub["run_ids"] if (root / "runs" / r / "FAILED.json").exists()]
        assert not failed, failed
        assert time.monotonic() < deadline, sl.slurm_states(root)
        time.sleep(1.0)
    records = [read_record(root / "runs" / r) for r in sub["run_ids"]]
    assert all(r is not None and r["status"] == "done" for r in records)
    while len(list((root / "slurm" / "logs").glob("*.out"))) < 2:
        assert time.monotonic() < deadline
        time.sleep(0.5)
    logs = sorted((root / "slurm" / "logs").glob(f"{sub['job_id']}_*.out"))
    assert [p.name for p in logs] == [f"{sub['job_id']}_0.out", f"{sub['job_id']}_1.out"]
    for task, log in enumerate(logs):
        expected = sub["run_ids"][4 * task : 4 * task + 4]
        deadline_log = time.monotonic() + 30
        while log.read_text().count(": done") < 4:
            assert time.monotonic() < deadline_log, log.read_text()
            time.sleep(0.5)
        text = log.read_text()
        assert [line.split("/runs/")[1].split(":")[0] for line in text.splitlines()] == expected
    # one after the other within a task: each run started after the previous one finished
    first = [records[i] for i in range(4)]
    for before, after in itertools.pairwise(first):
        assert before["finished"] <= after["started"]
    status = runner.invoke(app, ["status", str(root), "--json"])
    assert json.loads(status.output)["counts"]["done"] == 8
