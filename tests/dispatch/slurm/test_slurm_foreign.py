"""A Slurm configuration that scripts/slurm-up.sh did not write (issue 12): the real-Slurm
tests are skipped with a one-line reason and the rest of tests/dispatch/slurm/test_slurm.py
passes; the script refuses to replace that configuration, and with --private runs a Slurm of
its own beside it, used through SLURM_CONF."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from cgscale.dispatch import slurm as sl
from cgscale.dispatch.slurm import JobState, SlurmOptions, slurm_states, submit
from tests import slurm_env
from tests.conftest import ROOT

FOREIGN = "# the site's Slurm\nClusterName=site\nSlurmctldHost=login1\nNodeName=n[1-4] CPUs=64\n"
REAL_SLURM_TESTS = {
    "test_smoke_campaign_as_an_array_matches_local_runs",
    "test_resubmit_failed_submits_only_the_failed_run",
    "test_sbatch_error_is_one_line_with_its_stderr",
    "test_states_from_a_real_squeue",
    "test_scancel_leaves_a_record",
}
SCRIPTS = ROOT / "scripts"


def _foreign_etc(tmp_path: Path) -> Path:
    """A stand-in for /etc/slurm holding another Slurm's slurm.conf; returns that file."""
    conf = tmp_path / "etc" / "slurm" / "slurm.conf"
    conf.parent.mkdir(parents=True)
    conf.write_text(FOREIGN)
    return conf


def _clean_env(**extra: str) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("CGSCALE_TEST_SLURM", "CGSCALE_SLURM_"))
        and k not in ("SLURM_CONF", "SBATCH_PARTITION")
    }
    env.update(extra)
    return env


def _digest(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


# ------------------------------------------------------------------ the choice (no Slurm)


def test_choice_of_slurm(tmp_path: Path) -> None:
    foreign = _foreign_etc(tmp_path)
    system = {"CGSCALE_SLURM_SYSTEM_CONF": str(foreign)}
    reason = slurm_env.choose(system)
    assert reason == slurm_env.skip_reason(foreign)
    assert isinstance(reason, str) and "\n" not in reason
    assert reason.startswith(f"{foreign} is a Slurm configuration not written by ")
    assert "CGSCALE_TEST_SLURM=private" in reason
    assert "CGSCALE_TEST_SLURM=existing CGSCALE_TEST_SLURM_PARTITION=<partition>" in reason

    ours = tmp_path / "ours" / "slurm.conf"
    ours.parent.mkdir()
    ours.write_text(f"{slurm_env.MARKER}\nClusterName=cgscale\n")
    assert slurm_env.choose({"CGSCALE_SLURM_SYSTEM_CONF": str(ours)}) == slurm_env.SlurmChoice(
        "up", str(ours)
    )
    missing = tmp_path / "none" / "slurm.conf"  # no Slurm configured: slurm-up.sh writes one
    assert slurm_env.choose({"CGSCALE_SLURM_SYSTEM_CONF": str(missing)}) == (
        slurm_env.SlurmChoice("up", str(missing))
    )
    # a cgroup.conf of another Slurm, or a SLURM_CONF naming another Slurm's file, counts too
    (ours.parent / "cgroup.conf").write_text("CgroupPlugin=cgroup/v2\n")
    assert slurm_env.foreign_config({"CGSCALE_SLURM_SYSTEM_CONF": str(ours)}) == (
        ours.parent / "cgroup.conf"
    )
    both = {"CGSCALE_SLURM_SYSTEM_CONF": str(missing), "SLURM_CONF": str(foreign)}
    assert slurm_env.foreign_config(both) == foreign

    private = slurm_env.choose({**system, "CGSCALE_TEST_SLURM": "private"})
    assert private == slurm_env.SlurmChoice(
        "private", "/tmp/cgscale-slurm/etc/slurm.conf", ("--private",)
    )
    own = {**system, "CGSCALE_TEST_SLURM": "private", "CGSCALE_SLURM_DIR": str(tmp_path / "s")}
    assert slurm_env.choose(own) == slurm_env.SlurmChoice(
        "private", str(tmp_path / "s" / "etc" / "slurm.conf"), ("--private",)
    )
    existing = {**system, "CGSCALE_TEST_SLURM": "existing", "CGSCALE_TEST_SLURM_PARTITION": "gpu"}
    assert slurm_env.choose(existing) == slurm_env.SlurmChoice("existing", partition="gpu")
    with pytest.raises(ValueError, match="needs CGSCALE_TEST_SLURM_PARTITION"):
        slurm_env.choose({**system, "CGSCALE_TEST_SLURM": "existing"})
    with pytest.raises(ValueError, match="is not one of"):
        slurm_env.choose({"CGSCALE_TEST_SLURM": "yes"})


@pytest.mark.slow  # a child pytest of tests/dispatch/slurm/test_slurm.py
def test_foreign_config_skips_the_real_slurm_tests_and_the_rest_passes(tmp_path: Path) -> None:
    """tests/dispatch/slurm/test_slurm.py in a child pytest, with another Slurm's slurm.conf
    in a stand-in for /etc/slurm: exit 0, the five real-Slurm tests skipped with the one-line
    reason, every other test passed, and the foreign file untouched."""
    foreign = _foreign_etc(tmp_path)
    report = tmp_path / "report.xml"
    env = _clean_env(CGSCALE_SLURM_SYSTEM_CONF=str(foreign))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
            f"--junitxml={report}",
            "tests/dispatch/slurm/test_slurm.py",
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    cases = {c.get("name", ""): c for c in ET.parse(report).getroot().iter("testcase")}
    skipped = {name for name, c in cases.items() if c.find("skipped") is not None}
    bad = {name for name, c in cases.items() if c.find("failure") is not None}
    bad |= {name for name, c in cases.items() if c.find("error") is not None}
    assert skipped == REAL_SLURM_TESTS and not bad
    passed = set(cases) - skipped
    assert len(passed) >= 20, sorted(passed)  # the tests that need no Slurm ran
    reason = slurm_env.skip_reason(foreign)
    for name in REAL_SLURM_TESTS:
        element = cases[name].find("skipped")
        assert element is not None and element.get("message") == reason
    # pytest's own summary (-rs): one line per skipped test, each ending with the reason
    lines = [line for line in proc.stdout.splitlines() if line.startswith("SKIPPED")]
    assert len(lines) == 5, lines
    child = "tests/dispatch/slurm/test_slurm.py"
    assert all(
        line.startswith(f"SKIPPED [1] {child}:") and line.endswith(f": {reason}") for line in lines
    ), lines
    summary = proc.stdout.strip().splitlines()[-1]
    assert f"{len(passed)} passed, 5 skipped" in summary, summary
    assert foreign.read_text() == FOREIGN
    assert sorted(p.name for p in foreign.parent.iterdir()) == ["slurm.conf"]


# ------------------------------------------------------------------ the script (root, Slurm)


def _need_a_slurm_to_start() -> None:
    missing = [
        e for e in ("sbatch", "squeue", "slurmctld", "slurmd", "munged") if not shutil.which(e)
    ]
    if missing:
        pytest.skip(
            f"Slurm is not installed ({', '.join(missing)} missing); scripts/setup.sh installs it"
        )
    if os.geteuid() != 0:
        pytest.skip("starting slurmctld, slurmd and munged needs root (scripts/slurm-up.sh)")
    # do not start daemons beside a real Slurm of this machine unless asked to
    choice = slurm_env.choose({k: v for k, v in os.environ.items() if k != "SLURM_CONF"})
    if isinstance(choice, str):
        pytest.skip(choice)
    if choice.mode == "existing":
        pytest.skip("CGSCALE_TEST_SLURM=existing: no Slurm of its own is started")


def _script(name: str, *args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", str(SCRIPTS / name), *args],
        env=env,
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )


def _alive(pid_file: Path) -> bool:
    try:
        os.kill(int(pid_file.read_text()), 0)
    except (OSError, ValueError):
        return False
    return True


@pytest.mark.slurm  # a second Slurm: on the slurm tests' xdist worker, not beside them
def test_slurm_up_beside_a_foreign_config(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _need_a_slurm_to_start()
    foreign = _foreign_etc(tmp_path)
    own = tmp_path / "own"
    real_etc = Path(slurm_env.SYSTEM_CONF).parent
    before = {n: _digest(real_etc / n) for n in ("slurm.conf", "cgroup.conf")}
    env = _clean_env(
        CGSCALE_SLURM_SYSTEM_CONF=str(foreign),
        CGSCALE_SLURM_DIR=str(own),
        # other ports than the Slurm the other tests may have started (6817, or 6827 private)
        CGSCALE_SLURM_CTLD_PORT="6837",
        CGSCALE_SLURM_SLURMD_PORT="6838",
    )

    # without --private: one line on stderr, and nothing written anywhere
    refused = _script("slurm-up.sh", env=env)
    assert refused.returncode == 1 and refused.stdout == ""
    assert refused.stderr.strip() == (
        f"slurm-up: error: {foreign} exists and was not written by this script (a real Slurm, "
        "left alone); run 'scripts/slurm-up.sh --private' for a Slurm of its own beside it, "
        f"used with SLURM_CONF={own}/etc/slurm.conf"
    )
    assert not own.exists() and foreign.read_text() == FOREIGN

    conf = own / "etc" / "slurm.conf"
    try:
        up = _script("slurm-up.sh", "--private", env=env)
        assert up.returncode == 0, up.stdout + up.stderr
        assert f"{foreign} is another Slurm's; leaving it alone (--private)" in up.stdout
        assert up.stdout.strip().splitlines()[-1] == (
            f"slurm-up: use it with: export SLURM_CONF={conf}"
        )
        text = conf.read_text().splitlines()
        assert slurm_env.MARKER in text
        assert "SlurmctldPort=6837" in text and "SlurmdPort=6838" in text
        assert f"StateSaveLocation={own}/state" in text
        assert (own / "etc" / "cgroup.conf").is_file()
        assert _alive(own / "run" / "slurmctld.pid") and _alive(own / "run" / "slurmd.pid")
        again = _script("slurm-up.sh", "--private", env=env)
        assert again.returncode == 0, again.stdout + again.stderr
        assert "already running" in again.stdout and "started" not in again.stdout

        # cgscale submit and its state queries reach this Slurm through SLURM_CONF
        monkeypatch.setenv("SLURM_CONF", str(conf))
        monkeypatch.delenv("SBATCH_PARTITION", raising=False)  # it would beat the script's
        root = tmp_path / "out" / "c"
        run_dir = root / "runs" / "r0"
        run_dir.mkdir(parents=True)
        (run_dir / "statepoint.json").write_text('{"execution": {"timeout_s": 60}}')
        (job_id,) = submit(root, ["r0"], SlurmOptions(partition="debug")).job_ids
        deadline = time.monotonic() + 60
        while (state := slurm_states(root)["r0"]) in sl.ACTIVE_STATES:
            assert time.monotonic() < deadline, state
            time.sleep(0.5)
        # not rendered: run-task refuses it and exits 2 (or, before cgscale.cli imports
        # cgscale.cli_batch, python -m cgscale has no run-task), so the task failed
        assert state == JobState.FAILED
        log = (own / "log" / "slurmctld.log").read_text()
        assert f"JobId={job_id}_0(" in log or f"JobId={job_id} " in log, log[-2000:]
        assert (root / "slurm" / "logs" / f"{job_id}_0.err").is_file()
    finally:
        down = _script("slurm-down.sh", env=env)
    assert down.returncode == 0, down.stdout + down.stderr
    assert "stopped slurmctld" in down.stdout and "stopped slurmd" in down.stdout
    assert not _alive(own / "run" / "slurmctld.pid") and not _alive(own / "run" / "slurmd.pid")
    assert foreign.read_text() == FOREIGN
    assert sorted(p.name for p in foreign.parent.iterdir()) == ["slurm.conf"]
    assert {n: _digest(real_etc / n) for n in ("slurm.conf", "cgroup.conf")} == before
