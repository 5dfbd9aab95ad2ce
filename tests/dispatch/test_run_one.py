"""run_one with the real liggghts on tiny decks, and stub binaries for faults it can't show."""

from __future__ import annotations

import fcntl
import hashlib
import json
import re
import shutil
import sys
from datetime import datetime
from pathlib import Path

import pytest

from cgscale.dispatch import (
    DONE,
    FAILED,
    RecordError,
    RunBusyError,
    RunDirError,
    read_record,
    run_one,
)
from tests.conftest import falling_spheres_deck, need_liggghts

DONE_KEYS = {
    "run_id",
    "status",
    "attempt",
    "exit_code",
    "wall_s",
    "steps",
    "n_thermo_rows",
    "liggghts_version",
    "atoms",
    "deck",
    "deck_sha256",
    "mpi_ranks",
    "started",
    "finished",
    "host",
    "argv",
}
FAILED_KEYS = DONE_KEYS | {"reason", "problems", "signal", "timed_out", "screen_tail"}


def tiny_deck(
    *, fix_style: str = "nve/sphere", n_load: int = 100, n_run: int = 100, done: bool = True
) -> str:
    """A few dozen spheres under gravity: a settling run, then a 'loading' run with markers."""
    end = 'print "CGSCALE loading_done step=$(step)"\n' if done else ""
    return (
        falling_spheres_deck(1e-5, fix_style)
        + f"""\
compute ke all ke
thermo_style    custom step atoms c_ke time
thermo          25
run 50
print "CGSCALE loading_start step=$(step) n_load={n_load}"
run {n_run}
{end}"""
    )


def make_run_dir(root: Path, deck_text: str, *, completion: bool = True, name: str = "run") -> Path:
    run_dir = root / name
    run_dir.mkdir()
    (run_dir / "in.tiny").write_text(deck_text, encoding="utf-8")
    statepoint: dict = {"run_id": f"id-{name}", "deck": "in.tiny"}
    if completion:
        statepoint["completion"] = {
            "marker": "loading_done",
            "start_marker": "loading_start",
            "length_key": "n_load",
        }
    (run_dir / "statepoint.json").write_text(json.dumps(statepoint), encoding="utf-8")
    return run_dir


def stub(root: Path, name: str, body: str, *, python: bool = False) -> str:
    """An executable script standing in for liggghts."""
    path = root / name
    shebang = f"#!{sys.executable}" if python else "#!/bin/sh"
    path.write_text(f"{shebang}\n{body}", encoding="utf-8")
    path.chmod(0o755)
    return str(path)


def _alive(pid: int) -> bool:
    """Running, not a zombie (a reparented zombie waits for an init that may never reap it)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat[stat.rfind(")") + 2] != "Z"


def _group_alive(pgid: int) -> list[int]:
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rfind(")") + 2 :].split()
            if int(fields[2]) == pgid and fields[0] != "Z":
                members.append(int(entry.name))
    return members


# ------------------------------------------------------------------ real liggghts


@pytest.mark.liggghts
def test_valid_deck_done(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck())
    outcome = run_one(run_dir)
    assert outcome.status == "done", outcome.reason
    assert outcome.ok and outcome.reason is None and not outcome.reused
    assert outcome.record_path == run_dir / DONE
    on_disk = json.loads((run_dir / DONE).read_text(encoding="utf-8"))
    assert on_disk == outcome.record
    assert set(on_disk) == DONE_KEYS
    # LIGGGHTS' own count of the particles of the deck's runs
    counts = re.findall(
        r"^Loop time of .* with (\d+) atoms", (run_dir / "screen.txt").read_text(), re.M
    )
    assert on_disk["atoms"] == max(int(c) for c in counts) > 0
    assert on_disk["run_id"] == "id-run"
    assert on_disk["status"] == "done"
    assert on_disk["exit_code"] == 0
    assert on_disk["steps"] == 150
    assert on_disk["n_thermo_rows"] == 3 + 5  # 0,25,50 and 50,75,...,150
    assert on_disk["liggghts_version"] == "LIGGGHTS-PUBLIC 3.8.0"
    deck_bytes = (run_dir / "in.tiny").read_bytes()
    assert on_disk["deck_sha256"] == hashlib.sha256(deck_bytes).hexdigest()
    assert on_disk["argv"][-4:] == ["-in", "in.tiny", "-log", "log.liggghts"]
    argv = on_disk["argv"]
    if Path(argv[0]).name == "setpriv":  # dies with cgscale, even on kill -9
        assert argv[1:3] == ["--pdeathsig", "KILL"]
        argv = argv[3:]
    assert Path(argv[0]).name == "stdbuf" and argv[1] == "-oL"
    assert 0 < on_disk["wall_s"] < 120
    started = datetime.fromisoformat(on_disk["started"])
    assert started <= datetime.fromisoformat(on_disk["finished"])
    assert on_disk["host"]
    assert not (run_dir / FAILED).exists()
    assert (run_dir / "log.liggghts").stat().st_size > 0
    assert read_record(run_dir) == on_disk
    assert list(run_dir.glob(".*.tmp")) == []


@pytest.mark.liggghts
def test_done_is_never_run_again_nor_overwritten(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck())
    first = run_one(run_dir)
    assert first.status == "done", first.reason
    done_bytes = (run_dir / DONE).read_bytes()
    screen_mtime = (run_dir / "screen.txt").stat().st_mtime_ns
    counter = tmp_path / "calls"
    counting = stub(tmp_path, "counting.sh", f'echo x >> "{counter}"\nexit 0\n')

    again = run_one(run_dir, liggghts=counting)
    assert again.status == "done" and again.reused
    assert again.record == first.record
    assert not counter.exists(), "liggghts was started although DONE.json exists"
    assert (run_dir / DONE).read_bytes() == done_bytes
    assert (run_dir / "screen.txt").stat().st_mtime_ns == screen_mtime

    # a deck edited after the run: refuse, and leave the record alone
    with (run_dir / "in.tiny").open("a", encoding="utf-8") as fh:
        fh.write("# edited\n")
    with pytest.raises(RecordError, match="changed since this run finished"):
        run_one(run_dir, liggghts=counting)
    assert (run_dir / DONE).read_bytes() == done_bytes
    assert not counter.exists()


@pytest.mark.liggghts
def test_invalid_fix_style_failed(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(fix_style="nve/spheer"))
    outcome = run_one(run_dir)
    assert outcome.status == "failed"
    assert outcome.record_path == run_dir / FAILED
    record = json.loads((run_dir / FAILED).read_text(encoding="utf-8"))
    assert set(record) == FAILED_KEYS
    assert record["reason"] == outcome.reason
    assert record["reason"].startswith('ERROR: Invalid fix style: "nve/spheer" (')
    assert "\n" not in record["reason"]
    assert record["exit_code"] == 1
    assert record["signal"] is None
    assert record["status"] == "failed"
    # LIGGGHTS 3.8 sometimes prints the error a second time with garbage bytes in place of
    # the message (a dangling string); the first, intact line is the one quoted
    assert any(line.startswith("ERROR: Invalid fix style") for line in record["screen_tail"])
    assert len(record["screen_tail"]) <= 30
    assert record["steps"] is None
    assert not (run_dir / DONE).exists()
    assert read_record(run_dir) == record


@pytest.mark.liggghts
def test_missing_completion_marker_failed(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(done=False))
    outcome = run_one(run_dir)
    assert outcome.status == "failed"
    assert outcome.reason == (
        "incomplete: no 'CGSCALE loading_done' marker on screen.txt; "
        "last marker: loading_start step=50 n_load=100; last thermo step 150"
    )
    assert outcome.record["exit_code"] == 0


@pytest.mark.liggghts
def test_run_shorter_than_n_load_failed(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(n_load=100, n_run=75))
    outcome = run_one(run_dir)
    assert outcome.status == "failed"
    assert outcome.reason == (
        "incomplete: loading_done at step 125, expected loading_start step 50 + n_load 100 = 150"
    )


@pytest.mark.liggghts
def test_the_length_is_checked_only_against_the_named_start_marker(tmp_path: Path) -> None:
    """cgscale assumes no marker of its own: a completion without a start marker checks the
    end marker alone (the same short run as above is then done)."""
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(n_load=100, n_run=75))
    record = json.loads((run_dir / "statepoint.json").read_text())
    record["completion"] = {"marker": "loading_done"}
    (run_dir / "statepoint.json").write_text(json.dumps(record))
    outcome = run_one(run_dir)
    assert outcome.status == "done", outcome.reason


@pytest.mark.liggghts
def test_no_completion_rule_clean_exit_is_enough(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(done=False), completion=False)
    outcome = run_one(run_dir)
    assert outcome.status == "done", outcome.reason
    assert outcome.record["steps"] == 150


@pytest.mark.liggghts
def test_retry_removes_stale_failed(tmp_path: Path) -> None:
    need_liggghts()
    run_dir = make_run_dir(tmp_path, tiny_deck(fix_style="nve/spheer"))
    assert run_one(run_dir).status == "failed"
    (run_dir / "in.tiny").write_text(tiny_deck(), encoding="utf-8")  # the fix
    outcome = run_one(run_dir)
    assert outcome.status == "done", outcome.reason
    assert not (run_dir / FAILED).exists()


@pytest.mark.liggghts
def test_mpi_two_ranks(tmp_path: Path) -> None:
    need_liggghts()
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun is not installed")
    run_dir = make_run_dir(tmp_path, tiny_deck())
    outcome = run_one(run_dir, mpi_ranks=2, timeout=120)
    assert outcome.status == "done", outcome.reason
    argv = outcome.record["argv"]
    if Path(argv[0]).name == "setpriv":  # the parent-death wrapper
        assert argv[1:3] == ["--pdeathsig", "KILL"]
        argv = argv[3:]
    assert Path(argv[0]).name == "mpirun" and argv[1:4] == ["--allow-run-as-root", "-np", "2"]
    assert Path(argv[4]).name == "stdbuf"
    assert outcome.record["steps"] == 150
    assert outcome.record["mpi_ranks"] == 2
    assert "1 by 1 by 2 MPI processor grid" in (run_dir / "screen.txt").read_text()


# ------------------------------------------------------------------ stubs


def test_segfault_names_signal(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    fake = stub(
        tmp_path,
        "segv.sh",
        'echo "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, stub)"\nkill -SEGV $$\n',
    )
    outcome = run_one(run_dir, liggghts=fake)
    assert outcome.status == "failed"
    assert outcome.reason == "killed by SIGSEGV (signal 11)"
    assert outcome.record["signal"] == "SIGSEGV"
    assert outcome.record["exit_code"] == -11
    assert outcome.record["liggghts_version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert outcome.record["screen_tail"] == ["LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, stub)"]


def test_timeout_kills_the_process_group(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    fake = stub(tmp_path, "hang.sh", "echo $$ > stub.pid\nsleep 600 &\necho $! > child.pid\nwait\n")
    outcome = run_one(run_dir, liggghts=fake, timeout=2, kill_grace=2)
    assert outcome.status == "failed"
    assert outcome.reason == "timeout: still running after the limit of 2 s; killed"
    assert outcome.record["timed_out"] is True
    assert outcome.record["wall_s"] < 10
    leader = int((run_dir / "stub.pid").read_text())
    child = int((run_dir / "child.pid").read_text())
    assert not _alive(leader)
    assert not _alive(child)
    assert _group_alive(leader) == []


def test_timeout_escalates_to_sigkill(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    fake = stub(
        tmp_path, "stubborn.sh", "trap '' TERM\necho $$ > stub.pid\nwhile :; do sleep 0.1; done\n"
    )
    outcome = run_one(run_dir, liggghts=fake, timeout=1, kill_grace=1)
    assert outcome.status == "failed" and outcome.reason.startswith("timeout")
    assert outcome.record["signal"] == "SIGKILL"
    assert _group_alive(int((run_dir / "stub.pid").read_text())) == []


FAKE_LOG = """\
print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled by a stub)")
print("Memory usage per processor = 7.5 Mbytes")
print("    Step    Atoms             ke           Time ")
print("       0       64              0              0 ")
print("      10       {a10}    1.2e-05          0.0001 ")
print("      20       {a20}    {ke20}          0.0002 ")
print("Loop time of 0.1 on 1 procs for 20 steps with 64 atoms")
"""


def test_nan_in_thermo(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    fake = stub(tmp_path, "nan.py", FAKE_LOG.format(a10=64, a20=64, ke20="-nan"), python=True)
    outcome = run_one(run_dir, liggghts=fake)
    assert outcome.status == "failed"
    assert outcome.reason == "NaN in thermo column 'ke' at step 20 (run 0)"
    assert outcome.record["exit_code"] == 0
    assert outcome.record["steps"] == 20


def test_lost_particles(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    fake = stub(tmp_path, "lost.py", FAKE_LOG.format(a10=64, a20=61, ke20="1e-5"), python=True)
    outcome = run_one(run_dir, liggghts=fake)
    assert outcome.status == "failed"
    assert outcome.reason == "particles lost: Atoms fell from 64 to 61 at step 20 (run 0)"


def test_mpi_abort_on_stderr_only(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    body = (
        "echo 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, stub)'\n"
        "echo 'MPI_ABORT was invoked on rank 0 in communicator MPI_COMM_WORLD' >&2\n"
        "exit 1\n"
    )
    outcome = run_one(run_dir, liggghts=stub(tmp_path, "abort.sh", body))
    assert outcome.status == "failed"
    assert outcome.reason == (
        "MPI_ABORT in stderr.txt: MPI_ABORT was invoked on rank 0 in communicator MPI_COMM_WORLD"
    )
    assert "exit code 1; last stderr line: MPI_ABORT was invoked" in outcome.record["problems"][1]


def test_error_on_proc_quoted_from_screen(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    error = (
        "ERROR on proc 0: vel_max < skin/(2.*dt) required (./src/mesh_module_stress_servo.cpp:368)"
    )
    body = f"echo '{error}'\necho 'MPI_ABORT was invoked on rank 0' >&2\nexit 1\n"
    outcome = run_one(run_dir, liggghts=stub(tmp_path, "proc.sh", body))
    assert outcome.reason == f"{error} [screen.txt]"


def test_bad_run_dirs(tmp_path: Path) -> None:
    with pytest.raises(RunDirError, match=r"statepoint\.json: missing"):
        run_one(tmp_path)
    (tmp_path / "statepoint.json").write_text('{"run_id": "x", "deck": "in.nope"}')
    with pytest.raises(RunDirError, match=r"deck: 'in\.nope' does not exist"):
        run_one(tmp_path)
    (tmp_path / "statepoint.json").write_text('{"run_id": "x", "deck": "in.x", "completion": 3}')
    (tmp_path / "in.x").write_text("")
    with pytest.raises(RunDirError, match="completion: must be an object"):
        run_one(tmp_path)
    (tmp_path / "statepoint.json").write_text('{"run_id": "x", "deck": "in.x", "completion": {}}')
    assert read_record(tmp_path) is None
    fake = stub(tmp_path, "quiet.sh", "exit 0\n")
    assert run_one(tmp_path, liggghts=fake).status == "done"  # {}: a clean exit is enough
    assert read_record(tmp_path)["status"] == "done"


def test_corrupt_done_is_refused_not_overwritten(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    (run_dir / DONE).write_text('{"status": "done", "run_id"')
    counter = tmp_path / "calls"
    fake = stub(tmp_path, "counting.sh", f'echo x >> "{counter}"\n')
    with pytest.raises(RecordError, match=r"DONE\.json: unreadable record"):
        run_one(run_dir, liggghts=fake)
    assert (run_dir / DONE).read_text() == '{"status": "done", "run_id"'
    assert not counter.exists()


def test_busy_run_dir(tmp_path: Path) -> None:
    run_dir = make_run_dir(tmp_path, "# stub\n", completion=False)
    with (run_dir / ".cgscale.lock").open("a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        with pytest.raises(RunBusyError):
            run_one(run_dir, liggghts=stub(tmp_path, "quiet.sh", "exit 0\n"))
    assert not (run_dir / DONE).exists()


@pytest.mark.liggghts
@pytest.mark.parametrize(
    ("marker", "reason"),
    [
        ("run_failed porosity_unreachable: porosity 0.21", "porosity_unreachable: porosity 0.21"),
        # a failure marker without a text: the reason quotes the marker
        ("run_failed", "the deck stopped ('CGSCALE run_failed')"),
    ],
)
def test_the_decks_failure_marker_is_the_reason(tmp_path: Path, marker: str, reason: str) -> None:
    """A deck that says why it stopped (``completion.failure``): that is the run's reason,
    first, before the missing completion marker."""
    need_liggghts()
    deck = tiny_deck(done=False) + f'print "CGSCALE {marker}"\n'
    run_dir = make_run_dir(tmp_path, deck)
    statepoint = json.loads((run_dir / "statepoint.json").read_text())
    statepoint["completion"]["failure"] = "run_failed"
    (run_dir / "statepoint.json").write_text(json.dumps(statepoint), encoding="utf-8")
    outcome = run_one(run_dir)
    assert outcome.status == "failed"
    assert outcome.reason == reason
    failed = json.loads((run_dir / "FAILED.json").read_text())
    assert failed["reason"] == reason
    assert any(p.startswith("incomplete: no 'CGSCALE loading_done'") for p in failed["problems"])
