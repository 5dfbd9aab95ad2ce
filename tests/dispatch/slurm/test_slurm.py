"""Slurm submission: the sbatch script, chunking, job ids, state mapping and run selection
without Slurm; then a real one-node Slurm (scripts/slurm-up.sh) running the smoke campaign."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.dispatch import DONE, FAILED, read_record, run_one
from cgscale.dispatch import slurm as sl
from cgscale.dispatch.errors import DispatchError, SlurmError, TaskError
from cgscale.dispatch.slurm import (
    ACTIVE_STATES,
    FAILING_STATES,
    Execution,
    JobState,
    SlurmOptions,
    job_state,
    parse_job_id,
    parse_state_lines,
    plan_arrays,
    runs_to_submit,
    sbatch_script,
    slurm_states,
    submit,
)
from tests.conftest import CAMPAIGNS

runner = CliRunner()
GOLDEN = Path(__file__).resolve().parent / "golden"
PYTHON = os.path.abspath(sys.executable)


# ------------------------------------------------------------------ the script (no Slurm)


def _check_golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("CGSCALE_REGENERATE_GOLDEN") == "1":  # on purpose: record it anew
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    if not path.exists():  # a missing golden file must fail, not be written silently
        pytest.fail(
            f"tests/dispatch/slurm/golden/{name} is missing; CGSCALE_REGENERATE_GOLDEN=1 "
            "writes it from the current output (check it before committing)"
        )
    recorded = path.read_text(encoding="utf-8")
    assert text == recorded, (
        f"the sbatch script differs from tests/dispatch/slurm/golden/{name}; "
        f"rerun with CGSCALE_REGENERATE_GOLDEN=1 to record it if this change is intended\n"
        f"--- recorded\n{recorded}--- rendered now\n{text}"
    )


def _placeholders(text: str, campaign_dir: Path) -> str:
    return text.replace(str(campaign_dir), "{CAMPAIGN_DIR}").replace(PYTHON, "{PYTHON}")


def test_sbatch_script_golden(tmp_path: Path) -> None:
    cdir = tmp_path / "out" / "smoke"
    (plan,) = plan_arrays(cdir, ["a1", "b2", "c3", "d4", "e5"], array_limit=1000)
    options = SlurmOptions(partition="debug", throttle=2, extra=("--mem=2G", "--account=proj"))
    text = sbatch_script(
        plan,
        campaign="smoke",
        campaign_dir=cdir,
        options=options,
        execution=Execution(mpi_ranks=2, timeout_s=1800.0),
    )
    _check_golden("sbatch_array.sh", _placeholders(text, cdir))
    # the parts that matter, asserted directly as well
    lines = text.splitlines()
    assert lines[0] == "#!/bin/bash"
    assert "#SBATCH --job-name=cgscale-smoke" in lines
    assert "#SBATCH --array=0-4%2" in lines
    assert f"#SBATCH --output={cdir}/slurm/logs/%A_%a.out" in lines
    assert "#SBATCH --time=0-00:35:00" in lines  # 1800 s + 300 s margin
    assert "#SBATCH --ntasks=2" in lines and "#SBATCH --cpus-per-task=1" in lines
    assert lines[-1] == (
        f"exec {PYTHON} -m cgscale run-task {cdir} --list {cdir}/slurm/array-0001.runs"
        ' --index "$SLURM_ARRAY_TASK_ID"'
    )
    assert "set -euo pipefail" in lines and f"cd {cdir}" in lines
    assert subprocess.run(["bash", "-n"], input=text, text=True).returncode == 0


def test_sbatch_script_defaults(tmp_path: Path) -> None:
    cdir = tmp_path / "smoke"
    (plan,) = plan_arrays(cdir, ["a1", "b2"], array_limit=10)
    text = sbatch_script(
        plan, campaign="smoke", campaign_dir=cdir, options=SlurmOptions(), execution=Execution()
    )
    assert "#SBATCH --array=0-1\n" in text
    assert "--partition" not in text and "--time" not in text  # Slurm's defaults
    assert "#SBATCH --ntasks=1\n" in text
    explicit = sbatch_script(
        plan,
        campaign="smoke",
        campaign_dir=cdir,
        options=SlurmOptions(time="1:30:00"),
        execution=Execution(timeout_s=1800.0),
    )
    assert "#SBATCH --time=1:30:00\n" in explicit  # the user's limit wins over the default


def test_paths_slurm_cannot_hold_are_refused(tmp_path: Path) -> None:
    cdir = tmp_path / "with space" / "smoke"
    (plan,) = plan_arrays(cdir, ["a1"], array_limit=10)
    with pytest.raises(DispatchError, match="plainer --out"):
        sbatch_script(
            plan, campaign="smoke", campaign_dir=cdir, options=SlurmOptions(), execution=Execution()
        )


def test_chunking_at_the_array_limit(tmp_path: Path) -> None:
    ids = [f"r{i}" for i in range(7)]
    plans = plan_arrays(tmp_path, ids, array_limit=3, first_number=4)
    assert [p.run_ids for p in plans] == [("r0", "r1", "r2"), ("r3", "r4", "r5"), ("r6",)]
    assert [p.script.name for p in plans] == ["array-0004.sh", "array-0005.sh", "array-0006.sh"]
    assert [p.list_file.name for p in plans] == [
        "array-0004.runs",
        "array-0005.runs",
        "array-0006.runs",
    ]
    assert [p.array_spec(None) for p in plans] == ["0-2", "0-2", "0-0"]
    assert [p.array_spec(2) for p in plans] == ["0-2%2", "0-2%2", "0-0%2"]
    assert len(plan_arrays(tmp_path, ids, array_limit=7)) == 1
    assert len(plan_arrays(tmp_path, ids, array_limit=6)) == 2


def test_options_are_checked() -> None:
    for bad in (
        {"throttle": 0},
        {"array_limit": 0},
        {"time": "soon"},
        {"partition": "a b"},
        {"extra": ("mem=2G",)},
        {"extra": ("--mem=2G\n#SBATCH --x",)},
    ):
        with pytest.raises(DispatchError):
            SlurmOptions(**bad)  # type: ignore[arg-type]
    assert sl.parse_time_limit("90 min") == "0-01:30:00"
    assert sl.parse_time_limit("2-00:00:00") == "2-00:00:00"
    assert sl.parse_time_limit("45") == "45"
    assert sl.slurm_time(61) == "0-00:02:00"
    with pytest.raises(DispatchError, match="neither a Slurm time"):
        sl.parse_time_limit("3 kg")


@pytest.mark.parametrize(
    ("reply", "expected"),
    [
        ("123\n", ("123", None)),
        ("123;cluster\n", ("123", "cluster")),
        ("sbatch: warning: something\n456;c2\n", ("456", "c2")),
    ],
)
def test_parse_job_id(reply: str, expected: tuple[str, str | None]) -> None:
    assert parse_job_id(reply) == expected


@pytest.mark.parametrize("reply", ["", "Submitted batch job 12\n", "12;\n", "abc"])
def test_parse_job_id_refuses(reply: str) -> None:
    with pytest.raises(SlurmError, match="expected a job id"):
        parse_job_id(reply)


# ------------------------------------------------------------------ states (no Slurm)

EVERY_CODE = {
    "PENDING": "PENDING", "PD": "PENDING", "CONFIGURING": "PENDING", "CF": "PENDING",
    "REQUEUED": "PENDING", "RQ": "PENDING", "REQUEUE_HOLD": "PENDING", "RH": "PENDING",
    "REQUEUE_FED": "PENDING", "RF": "PENDING", "RESV_DEL_HOLD": "PENDING", "RD": "PENDING",
    "RUNNING": "RUNNING", "R": "RUNNING", "COMPLETING": "RUNNING", "CG": "RUNNING",
    "SIGNALING": "RUNNING", "SI": "RUNNING", "STAGE_OUT": "RUNNING", "SO": "RUNNING",
    "RESIZING": "RUNNING", "RS": "RUNNING",
    "SUSPENDED": "SUSPENDED", "S": "SUSPENDED", "STOPPED": "SUSPENDED", "ST": "SUSPENDED",
    "COMPLETED": "COMPLETED", "CD": "COMPLETED",
    "FAILED": "FAILED", "F": "FAILED", "SPECIAL_EXIT": "FAILED", "SE": "FAILED",
    "CANCELLED": "CANCELLED", "CA": "CANCELLED", "REVOKED": "CANCELLED", "RV": "CANCELLED",
    "CANCELLED by 0": "CANCELLED", "CANCELLED by 1234": "CANCELLED", "CANCELLED+": "CANCELLED",
    "TIMEOUT": "TIMEOUT", "TO": "TIMEOUT", "DEADLINE": "TIMEOUT", "DL": "TIMEOUT",
    "NODE_FAIL": "NODE_FAIL", "NF": "NODE_FAIL", "BOOT_FAIL": "NODE_FAIL", "BF": "NODE_FAIL",
    "OUT_OF_MEMORY": "OUT_OF_MEMORY", "OOM": "OUT_OF_MEMORY",
    "PREEMPTED": "PREEMPTED", "PR": "PREEMPTED",
    " running ": "RUNNING", "": "UNKNOWN", "SOMETHING_NEW": "UNKNOWN", "UNKNOWN": "UNKNOWN",
}  # fmt: skip


@pytest.mark.parametrize(("code", "expected"), sorted(EVERY_CODE.items()))
def test_state_mapping(code: str, expected: str) -> None:
    assert job_state(code) is JobState[expected]


def test_every_slurm_code_is_mapped_and_tested() -> None:
    assert set(sl._STATE_CODES) <= set(EVERY_CODE)
    assert {JobState[v] for v in EVERY_CODE.values()} == set(JobState)  # each member reachable


def test_failing_and_active_states() -> None:
    assert FAILING_STATES == (
        JobState.FAILED,
        JobState.CANCELLED,
        JobState.TIMEOUT,
        JobState.NODE_FAIL,
        JobState.OUT_OF_MEMORY,
        JobState.PREEMPTED,
    )
    assert not set(FAILING_STATES) & set(ACTIVE_STATES)
    assert JobState.COMPLETED not in FAILING_STATES and JobState.UNKNOWN not in FAILING_STATES


def test_parse_state_lines() -> None:
    squeue = "12_0 RUNNING\n12_[1-3,7%2] PENDING\n13 COMPLETED\nnonsense\n"
    assert parse_state_lines(squeue) == {
        ("12", 0): JobState.RUNNING,
        ("12", 1): JobState.PENDING,
        ("12", 2): JobState.PENDING,
        ("12", 3): JobState.PENDING,
        ("12", 7): JobState.PENDING,
        ("13", None): JobState.COMPLETED,
    }
    sacct = "20_0|COMPLETED\n20_1|CANCELLED by 0\n20_2|OUT_OF_MEMORY\n"
    assert parse_state_lines(sacct, separator="|") == {
        ("20", 0): JobState.COMPLETED,
        ("20", 1): JobState.CANCELLED,
        ("20", 2): JobState.OUT_OF_MEMORY,
    }


# ------------------------------------------------------------------ run selection (no Slurm)


def _fake_campaign(root: Path, records: dict[str, str | None]) -> Path:
    """Run directories with a DONE.json, a FAILED.json, both, or no record."""
    for run_id, kind in records.items():
        run_dir = root / "runs" / run_id
        run_dir.mkdir(parents=True)
        (run_dir / "statepoint.json").write_text(
            json.dumps({"run_id": run_id, "execution": {"timeout_s": 60.0, "mpi_ranks": 1}})
        )
        for name in {"done": [DONE], "failed": [FAILED], "both": [DONE, FAILED]}.get(kind, []):
            status = "done" if name == DONE else "failed"
            (run_dir / name).write_text(json.dumps({"run_id": run_id, "status": status}))
    return root


def _fake_jobs(root: Path, submissions: list[tuple[str, list[str]]]) -> None:
    (root / "slurm").mkdir(parents=True, exist_ok=True)
    subs = [{"job_id": job, "run_ids": ids} for job, ids in submissions]
    (root / "slurm" / "jobs.json").write_text(json.dumps({"submissions": subs}))


def test_runs_to_submit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    records = {"a": "done", "b": "failed", "c": None, "d": None, "e": "failed", "f": "both"}
    root = _fake_campaign(tmp_path / "c", records)
    ids = list(records)
    # no jobs.json: Slurm is not asked at all
    monkeypatch.setattr(sl.states, "squeue_states", lambda ids: pytest.fail("squeue asked"))
    assert runs_to_submit(root, ids, resubmit_failed=False) == ["b", "c", "d", "e"]
    assert runs_to_submit(root, ids, resubmit_failed=True) == ["b", "c", "d", "e"]
    # d is pending and e running in the latest submission; c's old task failed
    _fake_jobs(root, [("7", ["c", "d", "e"]), ("9", ["d", "e"])])
    live = {
        ("7", 0): JobState.FAILED,
        ("7", 1): JobState.COMPLETED,
        ("9", 0): JobState.PENDING,
        ("9", 1): JobState.RUNNING,
    }
    monkeypatch.setattr(sl.states, "squeue_states", lambda ids: live)
    monkeypatch.setattr(sl.states, "sacct_states", lambda ids: None)
    assert runs_to_submit(root, ids, resubmit_failed=False) == ["b", "c", "d", "e"]
    assert runs_to_submit(root, ids, resubmit_failed=True) == ["b", "c"]
    assert sl.active_runs(root, ids) == {"d": JobState.PENDING, "e": JobState.RUNNING}
    # a DONE.json is never submitted, whatever Slurm says
    assert "a" not in runs_to_submit(root, ["a"], resubmit_failed=True)


def test_slurm_states_latest_submission_wins(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "c"
    _fake_jobs(root, [("7", ["x", "y", "z"]), ("9", ["y"])])
    monkeypatch.setattr(sl.states, "squeue_states", lambda ids: {("9", 0): JobState.RUNNING})
    asked: list[list[str]] = []

    def sacct(ids: list[str]) -> dict:
        asked.append(sorted(ids))
        return {("7", 0): JobState.COMPLETED, ("7", 1): JobState.CANCELLED}

    monkeypatch.setattr(sl.states, "sacct_states", sacct)
    assert slurm_states(root) == {
        "x": JobState.COMPLETED,  # from accounting
        "y": JobState.RUNNING,  # job 9 overrides job 7's CANCELLED
        "z": JobState.UNKNOWN,  # neither knows it
    }
    assert asked == [["7"]]  # only jobs squeue does not fully know
    monkeypatch.setattr(sl.states, "sacct_states", lambda ids: None)  # accounting disabled
    assert slurm_states(root)["x"] is JobState.UNKNOWN
    assert slurm_states(tmp_path / "nothing-submitted") == {}


def _tree(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in path.rglob("*") if p.is_file()}


def _stub_sbatch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An sbatch that only notes that it was called."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    calls = tmp_path / "sbatch-calls"
    stub = bin_dir / "sbatch"
    stub.write_text(f'#!/bin/sh\necho "$@" >> {calls}\necho 99\n')
    stub.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    return calls


def test_dry_run_writes_and_submits_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _stub_sbatch(tmp_path, monkeypatch)
    root = _fake_campaign(tmp_path / "out" / "smoke", {"a": None, "b": None, "c": None})
    before = _tree(root)
    result = submit(root, ["a", "b", "c"], SlurmOptions(array_limit=2, throttle=1), dry_run=True)
    assert result.dry_run and result.job_ids == ()
    assert [a.plan.run_ids for a in result.arrays] == [("a", "b"), ("c",)]
    assert result.arrays[0].command == ("sbatch", "--parsable", str(root / "slurm/array-0001.sh"))
    assert "#SBATCH --array=0-1%1" in result.arrays[0].script_text
    assert "#SBATCH --time=0-00:06:00" in result.arrays[0].script_text  # 60 s + 300 s
    assert _tree(root) == before and not (root / "slurm").exists()
    assert not calls.exists()

    # the command: no render, nothing written anywhere under --out
    out = tmp_path / "dry"
    result = runner.invoke(
        app, ["submit", str(CAMPAIGNS / "smoke.yaml"), "--out", str(out), "--dry-run"]
    )
    assert result.exit_code == 0, result.output
    assert not out.exists() and not calls.exists()
    assert result.output.count("#!/bin/bash") == 1
    assert f"sbatch --parsable {out.absolute()}/smoke/slurm/array-0001.sh" in result.output
    assert "dry run: 6 of 6 runs in 1 array(s); nothing rendered, written or submitted" in (
        result.output
    )


def test_submit_with_a_stub_records_jobs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _stub_sbatch(tmp_path, monkeypatch)
    root = _fake_campaign(tmp_path / "out" / "smoke", {"a": None, "b": None, "c": None})
    result = submit(root, ["a", "b", "c"], SlurmOptions(array_limit=2))
    assert result.job_ids == ("99", "99")
    jobs = json.loads((root / "slurm" / "jobs.json").read_text())
    assert [s["run_ids"] for s in jobs["submissions"]] == [["a", "b"], ["c"]]
    assert jobs["submissions"][1]["script"] == "slurm/array-0002.sh"
    assert (root / "slurm" / "array-0002.runs").read_text() == "c\n"
    assert (root / "slurm" / "logs").is_dir()
    assert calls.read_text().splitlines() == [
        f"--parsable {root}/slurm/array-0001.sh",
        f"--parsable {root}/slurm/array-0002.sh",
    ]
    again = submit(root, ["b"], SlurmOptions())  # numbering continues
    assert again.arrays[0].plan.script.name == "array-0003.sh"
    assert len(json.loads((root / "slurm" / "jobs.json").read_text())["submissions"]) == 3


def test_plain_submit_refuses_runs_already_queued(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _stub_sbatch(tmp_path, monkeypatch)
    from cgscale.expand import expand
    from cgscale.spec.load import load_campaign

    campaign = _small_campaign(tmp_path, "busy")
    ids = [p.run_id for p in expand(load_campaign(campaign))]
    out = tmp_path / "out"
    _fake_jobs(out / "busy", [("41", ids)])
    monkeypatch.setattr(sl.states, "squeue_states", lambda job_ids: {("41", 0): JobState.RUNNING})
    monkeypatch.setattr(sl.states, "sacct_states", lambda job_ids: None)
    result = runner.invoke(app, ["submit", str(campaign), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert f"1 of these runs are already queued or running in Slurm ({ids[0]} (RUNNING))" in (
        result.output
    )
    assert not calls.exists()
    result = runner.invoke(app, ["submit", str(campaign), "--out", str(out), "--resubmit-failed"])
    assert result.exit_code == 0, result.output
    assert calls.read_text().count("--parsable") == 1
    subs = json.loads((out / "busy" / "slurm" / "jobs.json").read_text())["submissions"]
    assert subs[-1]["run_ids"] == [ids[1]] and subs[-1]["job_id"] == "99"


def test_run_task_errors(tmp_path: Path) -> None:
    listing = tmp_path / "c" / "slurm" / "array-0001.runs"
    listing.parent.mkdir(parents=True)
    listing.write_text("r1\nr2\n")
    assert sl.task_run_id(listing, 1) == "r2"
    with pytest.raises(TaskError, match="index 2 is out of range: the list holds 2"):
        sl.task_run_id(listing, 2)
    cases = [
        (["--list", str(tmp_path / "nope.runs"), "--index", "0"], "no such run list"),
        (["--list", str(listing), "--index", "5"], "out of range"),
        (["--list", str(listing), "--index", "0"], "is not rendered"),
    ]
    for args, text in cases:
        result = runner.invoke(app, ["run-task", str(tmp_path / "c"), *args])
        assert result.exit_code == 2, result.output
        assert text in result.output and len(result.output.strip().splitlines()) == 1


# ------------------------------------------------------------------ a real Slurm
# (the fixtures slurm_up and slurm are in tests/conftest.py; these tests are marked slurm and
# run on one xdist worker)


def _wait_for_records(root: Path, run_ids: list[str], timeout: float = 150.0) -> dict[str, dict]:
    deadline = time.monotonic() + timeout
    while True:
        records = {r: read_record(root / "runs" / r) for r in run_ids}
        if all(records.values()):
            return records  # type: ignore[return-value]
        if time.monotonic() > deadline:
            logs = sorted((root / "slurm" / "logs").glob("*"))
            tails = {p.name: p.read_text()[-300:] for p in logs[-4:]}
            pytest.fail(
                f"no record after {timeout:g} s for {[r for r, v in records.items() if not v]}; "
                f"states {slurm_states(root)}; logs {tails}"
            )
        time.sleep(1.0)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slurm
@pytest.mark.liggghts
@pytest.mark.slow
def test_smoke_campaign_as_an_array_matches_local_runs(slurm: None, tmp_path: Path) -> None:
    t0 = time.monotonic()
    result = runner.invoke(
        app, ["submit", str(CAMPAIGNS / "smoke.yaml"), "--out", str(tmp_path / "slurm")]
    )
    assert result.exit_code == 0, result.output
    root = tmp_path / "slurm" / "smoke"
    jobs = json.loads((root / "slurm" / "jobs.json").read_text())
    (sub,) = jobs["submissions"]
    assert jobs["campaign"] == "smoke" and sub["job_id"].isdigit()
    assert f"job {sub['job_id']}: 6 runs" in result.output
    run_ids = sub["run_ids"]
    assert sorted(run_ids) == sorted(p.name for p in (root / "runs").iterdir())

    # the same runs locally, in another directory, while Slurm works
    from cgscale.deck.render import render_campaign
    from cgscale.spec.load import load_campaign

    local = {
        r.plan.run_id: run_one(r.run_dir, timeout=600).record
        for r in render_campaign(load_campaign(CAMPAIGNS / "smoke.yaml"), tmp_path / "local")
    }
    records = _wait_for_records(root, run_ids)
    assert sorted(local) == sorted(run_ids)
    for run_id in run_ids:
        got, want = records[run_id], local[run_id]
        assert got["status"] == "done", got.get("reason")
        assert want["status"] == "done", want.get("reason")
        assert (got["run_id"], got["steps"], got["deck_sha256"]) == (
            want["run_id"],
            want["steps"],
            want["deck_sha256"],
        )
        # each array task prepared its sample (or waited for the task preparing it) and
        # loaded it: the same stored state as the local run's, in the campaign's own cache
        for key in ("key", "state_sha256", "steps"):
            assert got["prepared"][key] == want["prepared"][key], key
        assert Path(got["prepared"]["directory"]).parent == root / "prepared"
    states = slurm_states(root)
    assert set(states) == set(run_ids)
    assert set(states.values()) <= {JobState.COMPLETED, JobState.UNKNOWN}
    for index in range(len(run_ids)):
        out = root / "slurm" / "logs" / f"{sub['job_id']}_{index}.out"
        assert f"run-task {index}: {root / 'runs' / run_ids[index]}: done" in out.read_text()

    again = runner.invoke(
        app, ["submit", str(CAMPAIGNS / "smoke.yaml"), "--out", str(tmp_path / "slurm")]
    )
    assert again.exit_code == 0, again.output
    assert "nothing to submit (6 of 6 runs done)" in again.output
    assert len(json.loads((root / "slurm" / "jobs.json").read_text())["submissions"]) == 1
    print(f"smoke array + local runs: {time.monotonic() - t0:.1f} s")


def _small_campaign(tmp_path: Path, name: str) -> Path:
    """The smoke campaign at h = 2 only, two seeds: two runs of about a second each."""
    text = (CAMPAIGNS / "smoke.yaml").read_text()
    for old, new in (
        ("campaign: smoke", f"campaign: {name}"),
        ("scale_factors: [1, 2]", "scale_factors: [2]"),
        ("seeds: 3", "seeds: 2"),
    ):
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


@pytest.mark.slurm
@pytest.mark.liggghts
@pytest.mark.slow
def test_resubmit_failed_submits_only_the_failed_run(slurm: None, tmp_path: Path) -> None:
    from cgscale.deck.render import render_campaign
    from cgscale.spec.load import load_campaign

    campaign = _small_campaign(tmp_path, "retry")
    out = tmp_path / "out"
    rendered = render_campaign(load_campaign(campaign), out)
    root = out / "retry"
    ids = [r.plan.run_id for r in rendered]
    bad = ids[1]
    deck = rendered[1].run_dir / "in.biaxial2d"
    good_sha = _sha256(deck)
    deck.write_text("not_a_liggghts_command\n" + deck.read_text())

    submit(root, ids, SlurmOptions())
    records = _wait_for_records(root, ids)
    assert records[ids[0]]["status"] == "done"
    assert records[bad]["status"] == "failed"
    assert "ERROR" in records[bad]["reason"], records[bad]["reason"]
    states = slurm_states(root)  # run-task exits 1 for a failed run
    assert states[bad] in (JobState.FAILED, JobState.UNKNOWN)
    assert runs_to_submit(root, ids, resubmit_failed=True) == [bad]

    # the command renders again (repairing the deck of the unfinished run) and submits it alone
    result = runner.invoke(app, ["submit", str(campaign), "--out", str(out), "--resubmit-failed"])
    assert result.exit_code == 0, result.output
    assert _sha256(deck) == good_sha
    subs = json.loads((root / "slurm" / "jobs.json").read_text())["submissions"]
    assert len(subs) == 2 and subs[-1]["run_ids"] == [bad]
    assert subs[-1]["script"] == "slurm/array-0002.sh"
    deadline = time.monotonic() + 120
    while not (root / "runs" / bad / DONE).exists():
        assert time.monotonic() < deadline, f"no DONE.json; states {slurm_states(root)}"
        time.sleep(1.0)
    done = read_record(root / "runs" / bad)
    assert done is not None and done["deck_sha256"] == good_sha and done["attempt"] == 2
    assert (root / "runs" / bad / "attempts" / "1" / FAILED).is_file()
    nothing = runner.invoke(app, ["submit", str(campaign), "--out", str(out), "--resubmit-failed"])
    assert nothing.exit_code == 0 and "nothing to submit (2 of 2 runs done)" in nothing.output


@pytest.mark.slurm
def test_sbatch_error_is_one_line_with_its_stderr(
    slurm: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("SBATCH_PARTITION", raising=False)  # it would override the script's
    root = _fake_campaign(tmp_path / "out" / "c", {"a": None})
    with pytest.raises(SlurmError) as info:
        submit(root, ["a"], SlurmOptions(partition="no-such-partition"))
    message = str(info.value)
    assert "Invalid partition name specified" in message
    assert "sinfo" in message and "cgscale submit" in message and "\n" not in message
    assert not (root / "slurm" / "jobs.json").exists()


@pytest.mark.slurm
def test_states_from_a_real_squeue(slurm: None, tmp_path: Path) -> None:
    """A throttled array of sleeps: task 0 runs, 1 and 2 wait; then scancel."""
    root = _fake_campaign(tmp_path / "out" / "c", {"r0": None, "r1": None, "r2": None})
    proc = subprocess.run(
        ["sbatch", "--parsable", "--array=0-2%1", "--output=/dev/null", "--wrap", "sleep 60"],
        capture_output=True,
        text=True,
        check=True,
    )
    job_id, _ = parse_job_id(proc.stdout)
    try:
        _fake_jobs(root, [(job_id, ["r0", "r1", "r2"])])
        want = {"r0": JobState.RUNNING, "r1": JobState.PENDING, "r2": JobState.PENDING}
        deadline = time.monotonic() + 30
        while (states := slurm_states(root)) != want:
            assert time.monotonic() < deadline, states
            time.sleep(0.5)
        assert runs_to_submit(root, ["r0", "r1", "r2"], resubmit_failed=True) == []
        assert runs_to_submit(root, ["r0", "r1", "r2"], resubmit_failed=False) == [
            "r0",
            "r1",
            "r2",
        ]
    finally:
        subprocess.run(["scancel", job_id], check=True)
    deadline = time.monotonic() + 30
    while set((states := slurm_states(root)).values()) & set(ACTIVE_STATES):
        assert time.monotonic() < deadline, states
        time.sleep(0.5)
    assert set(states.values()) <= {JobState.CANCELLED, JobState.UNKNOWN}
    assert runs_to_submit(root, ["r0", "r1", "r2"], resubmit_failed=True) == ["r0", "r1", "r2"]


@pytest.mark.slurm
@pytest.mark.liggghts
@pytest.mark.slow
def test_scancel_leaves_a_record(slurm: None, tmp_path: Path) -> None:
    """SIGTERM from scancel reaches run-task, which stops LIGGGHTS and records the run."""
    from cgscale.deck.render import render_campaign
    from cgscale.spec.load import load_campaign

    text = (CAMPAIGNS / "smoke.yaml").read_text()
    text = text.replace("campaign: smoke", "campaign: cancel").replace(
        "scale_factors: [1, 2]", "scale_factors: [1]"
    )
    (tmp_path / "cancel.yaml").write_text(text.replace("seeds: 3", "seeds: 1"))
    (run,) = render_campaign(load_campaign(tmp_path / "cancel.yaml"), tmp_path / "out")
    root = tmp_path / "out" / "cancel"
    result = submit(root, [run.plan.run_id], SlurmOptions())
    (job_id,) = result.job_ids
    deadline = time.monotonic() + 30
    while not (run.run_dir / "screen.txt").is_file():  # LIGGGHTS has started (~6 s run)
        assert time.monotonic() < deadline, slurm_states(root)
        time.sleep(0.2)
    time.sleep(1.0)
    subprocess.run(["scancel", job_id], check=True)
    (record,) = _wait_for_records(root, [run.plan.run_id], timeout=30).values()
    assert record["status"] in ("interrupted", "failed"), record
    (err,) = (root / "slurm" / "logs").glob(f"{job_id}_0.err")
    assert "SIGTERM from Slurm" in err.read_text()
    assert not (run.run_dir / DONE).exists()
    assert slurm_states(root)[run.plan.run_id] in (JobState.CANCELLED, JobState.UNKNOWN)
    assert runs_to_submit(root, [run.plan.run_id], resubmit_failed=True) == [run.plan.run_id]


def test_a_missing_golden_file_fails(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(sys.modules[__name__], "GOLDEN", tmp_path)
    monkeypatch.delenv("CGSCALE_REGENERATE_GOLDEN", raising=False)
    with pytest.raises(pytest.fail.Exception, match="is missing"):
        _check_golden("nothing.sh", "#!/bin/bash\n")
    assert not (tmp_path / "nothing.sh").exists()
    monkeypatch.setenv("CGSCALE_REGENERATE_GOLDEN", "1")
    _check_golden("nothing.sh", "#!/bin/bash\n")
    assert (tmp_path / "nothing.sh").read_text() == "#!/bin/bash\n"
