"""Shared fixtures and helpers for the test suite.

Markers (registered in pyproject.toml): ``liggghts`` for every test that runs the real
LIGGGHTS binary, itself or through a fixture, and ``slurm`` for every test that uses a real
Slurm; ``make test-fast`` deselects both. A test that asks for one of the fixtures below that
run LIGGGHTS (:data:`LIGGGHTS_FIXTURES`) or start Slurm (:data:`SLURM_FIXTURES`) gets its
marker here; a test that calls :func:`need_liggghts` without the marker fails, so that no
real run hides in the fast loop.

``make test`` runs the suite on several pytest-xdist workers (``--dist loadgroup``): the
Slurm tests share one worker (one cluster at a time), the modules whose module-scoped
fixtures build a report run on one worker each (:data:`MODULE_GROUPS`), and a campaign that
several tests read is built once per session for all workers (:func:`shared_dir`).
"""

from __future__ import annotations

import fcntl
import functools
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml

from tests import slurm_env

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "campaigns"
BAD_CAMPAIGNS = Path(__file__).resolve().parent / "bad_campaigns"
TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
PYTHON = os.path.abspath(sys.executable)

#: Fixtures that run LIGGGHTS: every test whose fixture closure holds one is a liggghts test.
LIGGGHTS_FIXTURES = frozenset(
    {"tiny_campaign", "a_run", "two_rules", "real_run", "screen", "adapted"}
)
#: Fixtures that start (or use) a real Slurm.
SLURM_FIXTURES = frozenset({"slurm_up", "slurm"})
#: Modules whose module-scoped fixtures are dear (a report built on a real campaign, the
#: adaptive campaign, a wheel): all their tests go to one xdist worker, so that the fixture is
#: built once. Here and in :data:`SLOW_MODULES` a module is named by its file name, whichever
#: folder of tests/ it is in (the names are unique; a second file of such a name is an error).
MODULE_GROUPS = frozenset(
    {
        "test_adaptive.py",
        "test_packaging.py",
        "test_packing.py",
        "test_stats.py",
        "test_stats_rules_cost.py",
    }
)

#: Modules marked ``slow`` as a whole here (each test runs a study script over committed data;
#: a ``pytestmark`` in the file would do the same).
SLOW_MODULES = frozenset({"test_docs_results.py"})

_current: list[pytest.Item] = []  # the test being set up, run or torn down


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Markers from the fixtures, xdist groups, and the order: Slurm, then LIGGGHTS (the slow
    ones first), then the other slow tests, the quick ones last, so that the workers finish
    together (the order within each file is kept)."""
    for name in MODULE_GROUPS | SLOW_MODULES:
        paths = sorted({str(item.path) for item in items if item.path.name == name})
        if len(paths) > 1:
            raise pytest.UsageError(f"tests/conftest.py names {name}, which is {paths}")
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if names & SLURM_FIXTURES and item.get_closest_marker("slurm") is None:
            item.add_marker(pytest.mark.slurm)
        if names & LIGGGHTS_FIXTURES and item.get_closest_marker("liggghts") is None:
            item.add_marker(pytest.mark.liggghts)
        if item.path.name in SLOW_MODULES and item.get_closest_marker("slow") is None:
            item.add_marker(pytest.mark.slow)
        if item.get_closest_marker("slurm") is not None:
            item.add_marker(pytest.mark.xdist_group("slurm"))
        elif item.path.name in MODULE_GROUPS:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))

    def weight(item: pytest.Item) -> int:
        slurm, liggghts, slow = (
            item.get_closest_marker(m) is not None for m in ("slurm", "liggghts", "slow")
        )
        return 0 if slurm else 1 if liggghts and slow else 2 if liggghts else 3 if slow else 4

    items.sort(key=weight)  # stable: file order within each kind


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_protocol(item: pytest.Item) -> None:
    _current[:] = [item]


@pytest.fixture
def smoke_path() -> Path:
    return CAMPAIGNS / "smoke.yaml"


@pytest.fixture
def smoke_text(smoke_path: Path) -> str:
    return smoke_path.read_text(encoding="utf-8")


def need_liggghts() -> None:
    """Skip when LIGGGHTS is not installed; fail when the calling test is not marked."""
    if _current and not any(_current[0].get_closest_marker(m) for m in ("liggghts", "slurm")):
        pytest.fail(
            f"{_current[0].nodeid} runs LIGGGHTS but has no @pytest.mark.liggghts "
            "(make test-fast would run it)"
        )
    if shutil.which("liggghts") is None:
        pytest.skip("liggghts is not installed (make setup installs it)")


def shared_dir(factory: pytest.TempPathFactory, name: str, build: Callable[[Path], Path]) -> Path:
    """``build(root)`` once per test session, whatever the number of xdist workers: the
    first caller builds under a file lock in the session's common temporary directory, the
    others wait for it and get the same path. ``build`` returns a path inside ``root``; the
    tests must not change what is in it (they copy it)."""
    base = factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # pytest-N/, the parent of every worker's popen-gwK/
    root = base / f"shared-{name}"
    with (base / f"shared-{name}.lock").open("a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        built = root / ".built"
        if not built.is_file():
            shutil.rmtree(root, ignore_errors=True)
            root.mkdir()
            made = build(root)
            built.write_text(str(made.relative_to(root)), encoding="utf-8")
        return root / built.read_text(encoding="utf-8")


def tiny_raw(**changes: object) -> dict:
    """tests/campaigns/tiny.yaml as a mapping, with top-level keys or ``section.key`` entries
    changed (a value of None removes the key)."""
    raw = yaml.safe_load(TINY.read_text())
    for dotted, value in changes.items():
        node = raw
        *parents, last = dotted.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return raw


def write_yaml(path: Path, raw: dict) -> Path:
    """``raw`` written to ``path`` as YAML (keys in their order); the path."""
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def run_and_report_tables(campaign: Path, out: Path) -> Path:
    """Run every run of ``campaign`` under ``out`` (:func:`cgscale.run_campaign`; each must
    end done) and build its results without the figures (``cgscale report --no-figures``);
    the campaign directory. For the tests of what the runs record and the tables say: the
    figures cost about 15 s a report, and the tests of ``cgscale run`` itself and of the
    figures (test_campaign_run, test_api, test_sweep, test_stats*, test_templates) draw them."""
    import cgscale
    from cgscale.stats import build_report

    result = cgscale.run_campaign(cgscale.load_campaign(campaign), out, report=False)
    assert result.all_done, [(r.run.plan.run_id, r.status, r.reason) for r in result.results]
    build_report(result.campaign_dir, figures=False)
    return result.campaign_dir


def falling_spheres_deck(timestep: float, fix_integration: str = "nve/sphere") -> str:
    """The first part of a tiny real deck: 64 spheres on a simple cubic lattice in a 0.1 m box,
    falling under gravity onto a primitive floor (Hertz with history). Tests append their
    computes, thermo and runs."""
    return (
        """atom_style      sphere
atom_modify     map array
boundary        f f f
newton          off
communicate     single vel yes
units           si
region          box block 0 0.1 0 0.1 0 0.1 units box
create_box      1 box
neighbor        0.002 bin
neigh_modify    delay 0
fix m1 all property/global youngsModulus peratomtype 5.e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style      gran model hertz tangential history
pair_coeff      * *
"""
        + f"timestep        {timestep}\n"
        + """lattice         sc 0.02
region          fill block 0.01 0.09 0.01 0.09 0.01 0.09 units box
create_atoms    1 region fill
set             group all diameter 0.008 density 2500
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0
"""
        + f"fix integr all {fix_integration}\n"
    )


# ------------------------------------------------------------------ a real Slurm


@functools.cache
def _wired() -> bool:
    """Does ``python -m cgscale`` know run-task (cgscale.cli registers cgscale.cli.batch)?"""
    proc = subprocess.run(
        [PYTHON, "-m", "cgscale", "run-task", "--help"], capture_output=True, cwd=ROOT
    )
    return proc.returncode == 0


def _slurm_up(args: tuple[str, ...], timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", str(ROOT / "scripts" / "slurm-up.sh"), *args],
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=timeout,
    )


@pytest.fixture(scope="session")
def slurm_up() -> Iterator[str]:
    """The Slurm of the real tests (tests/slurm_env.py says which, or why none): a one-node
    Slurm from scripts/slurm-up.sh, or with CGSCALE_TEST_SLURM=existing the machine's own.
    Every Slurm command of the tests and of cgscale gets its SLURM_CONF (or SBATCH_PARTITION)
    through the environment; yields the script's output. Its tests are marked ``slurm`` and
    run on one xdist worker, so one session starts one Slurm."""
    try:
        choice = slurm_env.choose(os.environ)
    except ValueError as exc:
        pytest.fail(str(exc))
    if isinstance(choice, str):
        pytest.skip(choice)
    need_liggghts()
    needed = ("sbatch", "squeue", "scancel", "sinfo")
    if choice.mode != "existing":
        needed += ("slurmctld", "slurmd", "munged")
    missing = [e for e in needed if not shutil.which(e)]
    if missing:
        pytest.skip(
            f"Slurm is not installed ({', '.join(missing)} missing); "
            "scripts/setup.sh installs slurm-wlm and munge"
        )
    with pytest.MonkeyPatch.context() as env:
        if choice.mode == "existing":
            assert choice.partition is not None
            env.setenv("SBATCH_PARTITION", choice.partition)
            proc = subprocess.run(
                ["sinfo", "-h", "-p", choice.partition, "-o", "%a"],
                capture_output=True,
                text=True,
                timeout=60,
            )
            if proc.returncode != 0 or "up" not in proc.stdout.split():
                pytest.fail(
                    f"CGSCALE_TEST_SLURM=existing: partition {choice.partition!r} is not up "
                    f"(sinfo: {(proc.stderr or proc.stdout).strip() or 'nothing'})"
                )
            yield ""
            return
        if os.geteuid() != 0:
            pytest.skip("starting slurmctld, slurmd and munged needs root (scripts/slurm-up.sh)")
        assert choice.slurm_conf is not None
        env.setenv("SLURM_CONF", choice.slurm_conf)
        proc = _slurm_up(choice.up_args, timeout=120)
        if proc.returncode != 0:
            pytest.fail(f"scripts/slurm-up.sh failed:\n{proc.stdout}{proc.stderr}")
        second = _slurm_up(choice.up_args, timeout=60)
        assert second.returncode == 0, second.stdout + second.stderr
        assert "already running" in second.stdout and "started" not in second.stdout  # idempotent
        yield proc.stdout


@pytest.fixture
def slurm(slurm_up: str, monkeypatch: pytest.MonkeyPatch) -> None:
    from cgscale.dispatch import slurm as sl

    if not _wired():  # until the lead's import line is in cgscale/cli.py
        monkeypatch.setattr(sl.script, "ENTRY_MODULE", "cgscale.cli")
