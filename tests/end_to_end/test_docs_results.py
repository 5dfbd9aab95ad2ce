"""Every table of docs/results/ that a study script writes is what the script writes today.

Each study script is run on a copy of the committed results (its inputs: samples, curves,
the paper's transcribed Table 3) and its Markdown and CSV outputs must equal the committed
files byte for byte: the committed numbers are recomputable from committed files alone. A
``summary.json`` is an input (the report's settings) whose h_max entries a script rewrites:
they are blanked in the copy and must come back as committed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

RESULTS = ROOT / "docs" / "results"

#: (script under docs/results, its arguments (RESULTS stands for the copy), the files it writes)
SCRIPTS = [
    (
        "paper/dynamic/hmax.py",
        [],
        [
            "paper/dynamic/hmax.md",
            "paper/dynamic/bias.csv",
            "paper/dynamic/hmax.csv",
            "paper/dynamic/summary.json",
        ],
    ),
    (
        "refit.py",
        [],
        [
            f"{folder}/{name}"
            for folder in (
                "rules",
                "rules/hooke",
                "causes/hooke",
                "causes/periodic",
                "causes/size",
                "paper/dynamic/rate_check/slow",
                "paper",
                "paper/prep_fast",
                "paper/prep_gain",
                "triaxial3d",
                "hopper/cg_narrow",
                "hopper/cg_wide",
            )
            for name in ("hmax.csv", "hmax.md", "summary.json")
        ],
    ),
    (
        "windows.py",
        ["RESULTS/paper/dynamic"],
        ["paper/dynamic/windows.md", "paper/dynamic/windows.csv"],
    ),
    ("windows.py", ["RESULTS/paper"], ["paper/windows.md", "paper/windows.csv"]),
    (
        "windows.py",
        ["RESULTS/triaxial3d", "--template", "triaxial3d_periodic"],
        ["triaxial3d/windows.md", "triaxial3d/windows.csv"],
    ),
    ("triaxial3d/summary.py", [], ["triaxial3d/summary.md"]),
    ("paper/rate_windows.py", [], ["paper/rate/windows.md", "paper/rate/windows.csv"]),
    (
        "hopper/beverloo.py",
        ["RESULTS/hopper/beverloo"],
        ["hopper/beverloo/beverloo.md", "hopper/beverloo/beverloo.csv"],
    ),
    ("hopper/cg.py", [], ["hopper/cg.md", "hopper/cg.csv"]),
    ("triaxial3d/rate.py", [], ["triaxial3d/rate/paired.md", "triaxial3d/rate/paired.csv"]),
    (
        "paper/quasistatic.py",
        [],
        [
            "paper/quasistatic.md",
            "paper/quasistatic.csv",
            "paper/versus_dynamic.md",
            "paper/versus_dynamic.csv",
            "paper/versus_prep_fast.md",
            "paper/versus_prep_fast.csv",
            "paper/versus_prep_gain.md",
            "paper/versus_prep_gain.csv",
            "paper/prep_fast/quasistatic.md",
            "paper/prep_fast/quasistatic.csv",
            "paper/prep_gain/quasistatic.md",
            "paper/prep_gain/quasistatic.csv",
        ],
    ),
    (
        "paper/compare.py",
        ["RESULTS/paper", "--out", "RESULTS/paper"],
        ["paper/comparison.md", "paper/comparison.csv"],
    ),
    ("paper/dynamic/wave.py", [], ["paper/dynamic/wave.md", "paper/dynamic/wave.csv"]),
    (
        "paper/compare.py",
        ["RESULTS/paper/dynamic", "--out", "RESULTS/paper/dynamic"],
        ["paper/dynamic/comparison.md", "paper/dynamic/comparison.csv"],
    ),
    (
        "causes/analyze.py",
        [],
        ["causes/causes.md", "causes/causes.csv", "causes/hmax.csv", "causes/effects.csv"],
    ),
    (
        "paper/dynamic/rate_check/rate_check.py",
        [],
        [
            "paper/dynamic/rate_check/rate_check.md",
            "paper/dynamic/rate_check/rate_check.csv",
            "paper/dynamic/rate_check/slow_bias.csv",
            "paper/dynamic/rate_check/fast_slow_ratio.csv",
        ],
    ),
    (
        "paper/paired.py",
        ["RESULTS/paper/rate", "--reference", "0.001 1/s", "--criterion", "rate"],
        ["paper/rate/paired.md", "paper/rate/paired.csv"],
    ),
    (
        "paper/paired.py",
        ["RESULTS/paper/timestep", "--reference", "0.05", "--criterion", "timestep"],
        ["paper/timestep/paired.md", "paper/timestep/paired.csv"],
    ),
    (
        "paper/paired.py",
        ["RESULTS/paper/rate_fast", "--reference", "0.001 1/s", "--criterion", "rate"],
        ["paper/rate_fast/paired.md", "paper/rate_fast/paired.csv"],
    ),
]


def _id(script: str, args: list[str]) -> str:
    """The script, and the folder it is run on when it is run on several."""
    several = ("paper/paired.py", "paper/compare.py", "windows.py")
    return f"{script}:{args[0].rsplit('/', 1)[-1]}" if script in several else script


@pytest.mark.parametrize(("script", "args", "outputs"), SCRIPTS, ids=[_id(*s[:2]) for s in SCRIPTS])
def test_study_script_reproduces_its_committed_tables(
    script: str, args: list[str], outputs: list[str], tmp_path: Path
) -> None:
    copy = tmp_path / "results"
    shutil.copytree(RESULTS, copy, ignore=shutil.ignore_patterns("*.png", "*.svg"))
    for output in outputs:
        if output.endswith("summary.json"):
            # an input too (the report's settings): only its h_max entries are rewritten, so
            # they are blanked here and must come back
            record = json.loads((copy / output).read_text(encoding="utf-8"))
            record["h_max"] = []
            (copy / output).write_text(json.dumps(record), encoding="utf-8")
        else:
            (copy / output).unlink()
    argv = [a.replace("RESULTS", str(copy)) for a in args]
    done = subprocess.run(
        [sys.executable, str(copy / script), *argv],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},  # this checkout's cgscale
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    for output in outputs:
        assert (copy / output).read_bytes() == (RESULTS / output).read_bytes(), output
