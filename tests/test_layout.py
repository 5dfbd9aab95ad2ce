"""One owner of a run directory (cgscale.layout.RunDir): every file name of a run directory
is written there and nowhere else in cgscale/, and one precedence of records decides a
run's status for the runner, ``status`` and the statistics."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from cgscale.dispatch.errors import RecordError
from cgscale.dispatch.records import read_record
from cgscale.dispatch.state import RunState, run_status
from cgscale.fileio import read_json_object
from cgscale.layout import RunDir
from tests.conftest import ROOT

NAMES = [value for name, value in vars(RunDir).items() if name.isupper() and isinstance(value, str)]


def test_every_run_file_name_is_written_in_one_module() -> None:
    assert {"DONE.json", "statepoint.json", "screen.txt", "curve.csv"} <= set(NAMES)
    sources = sorted((ROOT / "cgscale").rglob("*.py"))
    layout = (ROOT / "cgscale" / "layout.py").read_text()
    for name in NAMES:
        assert f'"{name}"' in layout, name
        # elsewhere: a name with an extension nowhere; a bare word ("attempts") not as a path
        text = rf"[\"']{re.escape(name)}[\"']"
        quoted = re.compile(text if "." in name else rf"/\s*{text}")
        writers = [p.relative_to(ROOT).as_posix() for p in sources if quoted.search(p.read_text())]
        assert [w for w in writers if w != "cgscale/layout.py"] == [], (name, writers)


def _record(run_dir: Path, name: str, status: str) -> None:
    (run_dir / name).write_text(json.dumps({"run_id": run_dir.name, "status": status}))


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        ({}, None),
        ({RunDir.INTERRUPTED: "interrupted"}, "interrupted"),
        ({RunDir.FAILED: "failed", RunDir.INTERRUPTED: "interrupted"}, "failed"),
        ({RunDir.DONE: "done", RunDir.FAILED: "failed"}, "done"),
    ],
)
def test_one_precedence_of_records_for_every_reader(
    tmp_path: Path, files: dict[str, str], expected: str | None
) -> None:
    run_dir = tmp_path / "0123456789abcdef"
    run_dir.mkdir()
    for name, status in files.items():
        _record(run_dir, name, status)
    status, record = RunDir(run_dir).record(lambda p: read_json_object(p, RecordError))
    assert status == expected
    assert (record or {}).get("status") == expected
    assert (read_record(run_dir) or {}).get("status") == expected
    state = run_status(run_dir, current=True)
    assert state.state == (RunState.PENDING if expected is None else RunState(expected))


def test_a_broken_record_is_the_readers_error(tmp_path: Path) -> None:
    run_dir = RunDir(tmp_path / "r")
    run_dir.path.mkdir()
    run_dir.done.write_text("{not json")
    with pytest.raises(RecordError, match=r"DONE\.json"):
        RunDir(run_dir.path).record(lambda p: read_json_object(p, RecordError))
    assert RunDir.of(tmp_path, "r").path == tmp_path / "runs" / "r" and run_dir.run_id == "r"
