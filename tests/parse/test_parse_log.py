"""read_log and iter_markers on real LIGGGHTS output and on damaged copies of it."""

from __future__ import annotations

import gzip
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cgscale.errors import CgscaleError
from cgscale.parse import ParseError, TruncatedLineWarning, iter_markers, read_log
from cgscale.parse import log as log_module
from tests.conftest import falling_spheres_deck, need_liggghts

DT = 1e-5
# 64 spheres on a simple cubic lattice falling under gravity onto a primitive floor; two runs
# (100 + 60 steps, thermo every 20) with a custom thermo_style of v_, c_ and c_[i] columns
DECK = (
    falling_spheres_deck(DT)
    + """\
compute ke all ke
variable az atom abs(z)
variable avz atom abs(vz)
compute zmx all reduce max v_az v_avz
variable phase equal 1
variable eps equal step*1e-3
thermo_style    custom step v_phase time v_eps atoms c_ke c_zmx[1]
thermo          20
thermo_modify   norm no
run 100
variable phase equal 2
print "CGSCALE loading_start step=$(step) n_load=60"
run 60
print "CGSCALE loading_done step=$(step) eps=$(v_eps)"
"""
)

COLUMNS = ["Step", "phase", "Time", "eps", "Atoms", "ke", "zmx[1]", "run", "boundary"]
STEPS = [0, 20, 40, 60, 80, 100, 100, 120, 140, 160]
RUNS = [0] * 6 + [1] * 4


@pytest.fixture(scope="module")
def real_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    need_liggghts()
    run_dir = tmp_path_factory.mktemp("liggghts")
    (run_dir / "in.tiny").write_text(DECK, encoding="utf-8")
    with (run_dir / "screen.txt").open("wb") as out:
        proc = subprocess.run(
            ["stdbuf", "-oL", "liggghts", "-in", "in.tiny", "-log", "log.liggghts"],
            cwd=run_dir,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.PIPE,
            timeout=120,
            check=False,
        )
    screen_text = (run_dir / "screen.txt").read_text(encoding="utf-8", errors="replace")
    assert proc.returncode == 0, screen_text[-2000:] + proc.stderr.decode(errors="replace")
    return run_dir


@pytest.fixture
def screen(real_run: Path) -> Path:
    return real_run / "screen.txt"


def _lines(path: Path) -> list[str]:
    return path.read_text(encoding="utf-8").splitlines(keepends=True)


def _row_index(lines: list[str], step: int, occurrence: int = 0) -> int:
    """0-based index of the thermo row of ``step`` (the n-th one, for a repeated step)."""
    hits = [i for i, line in enumerate(lines) if line.split()[:2] == [str(step), "1"]]
    hits += [i for i, line in enumerate(lines) if line.split()[:2] == [str(step), "2"]]
    return sorted(hits)[occurrence]


def _strict_read(path: Path) -> pd.DataFrame:
    with warnings.catch_warnings():
        warnings.simplefilter("error", TruncatedLineWarning)
        return read_log(path)


@pytest.mark.liggghts
def test_real_screen_values(screen: Path) -> None:
    df = _strict_read(screen)
    assert list(df.columns) == COLUMNS
    assert df["Step"].tolist() == STEPS
    assert df["run"].tolist() == RUNS
    assert df["boundary"].tolist() == [False] * 6 + [True] + [False] * 3
    assert df["phase"].tolist() == [1.0] * 6 + [2.0] * 4
    assert (df["Atoms"] == 64).all()
    np.testing.assert_allclose(df["eps"], df["Step"] * 1e-3, rtol=1e-6)
    np.testing.assert_allclose(df["Time"], df["Step"] * DT, rtol=1e-6)
    # spheres start at rest and fall: kinetic energy grows, the highest centre is 0.08 m
    assert df["ke"].iloc[0] == 0.0
    assert (np.diff(df["ke"].to_numpy()[:6]) > 0).all()
    assert df["zmx[1]"].iloc[0] == pytest.approx(0.08)
    # the repeated boundary row duplicates the last row of the previous run here
    assert df.loc[6, "ke"] == pytest.approx(df.loc[5, "ke"], rel=1e-6)
    assert df["Step"].dtype == np.float64
    assert df["run"].dtype == np.int64
    assert df["boundary"].dtype == bool


@pytest.mark.liggghts
def test_log_file_gives_the_same_table(real_run: Path) -> None:
    # the log also echoes every input command, including the thermo_style line
    pd.testing.assert_frame_equal(
        _strict_read(real_run / "log.liggghts"), _strict_read(real_run / "screen.txt")
    )


@pytest.mark.liggghts
def test_markers(screen: Path) -> None:
    markers = list(iter_markers(screen))
    assert [m.event for m in markers] == ["loading_start", "loading_done"]
    assert markers[0].fields == {"step": "100", "n_load": "60"}
    assert markers[1].fields["step"] == "160"
    assert float(markers[1].fields["eps"]) == pytest.approx(0.16)
    lines = _lines(screen)
    for marker in markers:
        assert lines[marker.line - 1].startswith(f"CGSCALE {marker.event} ")


@pytest.mark.liggghts
def test_truncated_in_a_number(screen: Path, tmp_path: Path) -> None:
    lines = _lines(screen)
    i = _row_index(lines, 140)
    row = lines[i]
    third = row.index(row.split()[2])  # the Time field
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join(lines[:i]) + row[: third + 4], encoding="utf-8")
    with pytest.warns(TruncatedLineWarning, match=rf"screen\.txt:{i + 1}:"):
        df = read_log(damaged)
    assert df["Step"].tolist() == STEPS[:-2]
    assert df["run"].tolist() == RUNS[:-2]


@pytest.mark.liggghts
def test_cut_in_the_last_field_without_line_end(screen: Path, tmp_path: Path) -> None:
    # every field is there but the last number is partial: the missing line end tells
    lines = _lines(screen)
    i = _row_index(lines, 160)
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join(lines[:i]) + lines[i].rstrip()[:-2], encoding="utf-8")
    with pytest.warns(TruncatedLineWarning):
        df = read_log(damaged)
    assert df["Step"].tolist() == STEPS[:-1]


@pytest.mark.liggghts
def test_stops_at_error(screen: Path, tmp_path: Path) -> None:
    lines = _lines(screen)
    i = _row_index(lines, 40)
    error = (
        "ERROR on proc 0: vel_max < skin/(2.*dt) required (./src/mesh_module_stress_servo.cpp)\n"
    )
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join([*lines[: i + 1], error, *lines[i + 1 :]]), encoding="utf-8")
    df = _strict_read(damaged)
    assert df["Step"].tolist() == [0, 20, 40]
    assert df["run"].tolist() == [0, 0, 0]


@pytest.mark.liggghts
def test_corrupt_middle_row_names_file_and_line(screen: Path, tmp_path: Path) -> None:
    lines = _lines(screen)
    i = _row_index(lines, 60)
    fields = lines[i].split()
    fields[3] = "0.0.6"
    lines[i] = " ".join(fields) + "\n"
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join(lines), encoding="utf-8")
    with pytest.raises(ParseError) as info:
        read_log(damaged)
    assert isinstance(info.value, CgscaleError)
    assert isinstance(info.value, ValueError)
    assert info.value.line == i + 1
    assert str(info.value).startswith(f"{damaged}:{i + 1}: ")
    assert "'0.0.6'" in str(info.value)


@pytest.mark.liggghts
def test_short_middle_row_raises(screen: Path, tmp_path: Path) -> None:
    lines = _lines(screen)
    i = _row_index(lines, 100, occurrence=1)  # the boundary row of the second run
    lines[i] = " ".join(lines[i].split()[:4]) + "\n"
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join(lines), encoding="utf-8")
    with pytest.raises(ParseError, match=rf":{i + 1}: thermo row has 4 fields, the header has 7"):
        read_log(damaged)


@pytest.mark.liggghts
def test_nan_inf_and_warning_lines(screen: Path, tmp_path: Path) -> None:
    lines = _lines(screen)
    i = _row_index(lines, 60)
    fields = lines[i].split()
    fields[5], fields[6] = "-nan", "inf"
    lines[i] = " ".join(fields) + "\n"
    lines.insert(i + 1, "WARNING: Lost atoms: original 64 current 64 (../thermo.cpp:441)\n")
    damaged = tmp_path / "screen.txt"
    damaged.write_text("".join(lines), encoding="utf-8")
    df = _strict_read(damaged)
    assert df["Step"].tolist() == STEPS
    assert np.isnan(df.loc[3, "ke"])
    assert df.loc[3, "zmx[1]"] == np.inf


@pytest.mark.liggghts
def test_gzip_copy(screen: Path, tmp_path: Path) -> None:
    packed = tmp_path / "screen.txt.gz"
    with screen.open("rb") as src, gzip.open(packed, "wb") as dst:
        shutil.copyfileobj(src, dst)
    pd.testing.assert_frame_equal(_strict_read(packed), _strict_read(screen))
    assert [m.fields for m in iter_markers(packed)] == [m.fields for m in iter_markers(screen)]


@pytest.mark.liggghts
@pytest.mark.parametrize("damage", ["flip", "cut", "not_gzip"])
def test_corrupt_gzip(screen: Path, tmp_path: Path, damage: str) -> None:
    data = bytearray(gzip.compress(screen.read_bytes()))
    if damage == "flip":
        for k in range(len(data) // 2, len(data) // 2 + 16):
            data[k] ^= 0xFF
    elif damage == "cut":
        data = data[: len(data) // 2]
    else:
        data = bytearray(screen.read_bytes())
    packed = tmp_path / "screen.txt.gz"
    packed.write_bytes(bytes(data))
    with pytest.raises(ParseError, match=re.escape(str(packed))):
        read_log(packed)


def test_empty_file(tmp_path: Path) -> None:
    empty = tmp_path / "log.liggghts"
    empty.write_text("", encoding="utf-8")
    df = _strict_read(empty)
    assert df.empty
    assert list(df.columns) == ["run", "boundary"]
    assert list(iter_markers(empty)) == []


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ParseError, match="file not found"):
        read_log(tmp_path / "nope.txt")


def test_text_that_only_looks_like_a_header_is_skipped(tmp_path: Path) -> None:
    # "Setting atom values ..." followed by "204 settings made for density" (real LIGGGHTS
    # output) must not start a block; a changed thermo_style joins on column names
    text = (
        "Setting atom values ...\n"
        "  204 settings made for density\n"
        "Step Atoms ke\n"
        "0 204 0\n"
        "10 204 1.5\n"
        "Loop time of 0.1 on 1 procs for 10 steps with 204 atoms\n"
        "CGSCALE WARNING consolidation not converged after 100 checks\n"
        "Step Atoms run\n"
        "10 204 7\n"
        "Loop time of 0.1 on 1 procs for 0 steps with 204 atoms\n"
    )
    path = tmp_path / "screen.txt"
    path.write_text(text, encoding="utf-8")
    df = _strict_read(path)
    assert list(df.columns) == ["Step", "Atoms", "ke", "thermo_run", "run", "boundary"]
    assert df["Step"].tolist() == [0, 10, 10]
    assert df["run"].tolist() == [0, 0, 1]
    assert df["thermo_run"].isna().tolist() == [True, True, False]
    (marker,) = iter_markers(path)
    assert marker.event == "WARNING"
    assert marker.fields == {}
    assert marker.line == 7


def _synthetic_log(n_runs: int = 12, n_rows: int = 40) -> str:
    """A LIGGGHTS-like log: echoed commands, runs with two thermo styles, warnings and blank
    lines inside runs, nan and inf values."""
    out = ["LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)\n", "Setting atom values ...\n"]
    out.append("  204 settings made for density\n")
    step = 0
    for run in range(n_runs):
        wide = run % 3 == 0
        out.append(f"run {n_rows}\nMemory usage per processor = 17.6 Mbytes\n")
        out.append("    Step Atoms ke zmax \n" if wide else "Step Atoms ke\n")
        for i in range(n_rows):
            values = [f"{step:8d}", "204", f"{0.5 * i + run:.10g}"]
            if wide:
                values.append("-nan" if i == 3 else "inf" if i == 4 else f"{1e-3 * i:.6g}")
            out.append(" ".join(values) + " \n")
            if i == 7:
                out.append("WARNING: Lost atoms: original 204 current 204 (../thermo.cpp:441)\n")
            if i == 9:
                out.append("\n")
            step += 10
        step -= 10
        out.append(f"Loop time of 0.1 on 1 procs for {n_rows} steps with 204 atoms\n\n")
    return "".join(out)


def _line_by_line(path: Path) -> pd.DataFrame:
    """read_log's table from the one-line-at-a-time rules alone (no chunked fast path)."""
    return log_module._frame(log_module._scan_lines(path).blocks)


@pytest.mark.parametrize("chunk", [1, 7, 100, 4096, 1 << 20])
def test_chunked_reading_matches_line_by_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, chunk: int
) -> None:
    path = tmp_path / "log.liggghts"
    path.write_text(_synthetic_log(), encoding="utf-8")
    monkeypatch.setattr(log_module, "_CHUNK_BYTES", chunk)
    df = _strict_read(path)
    pd.testing.assert_frame_equal(df, _line_by_line(path), check_exact=True)
    assert list(df.columns) == ["Step", "Atoms", "ke", "zmax", "run", "boundary"]
    assert len(df) == 12 * 40
    assert df["run"].tolist() == [k for k in range(12) for _ in range(40)]
    assert df["boundary"].sum() == 11
    wide = df["run"] % 3 == 0
    assert df.loc[~wide, "zmax"].isna().all()
    assert np.signbit(df.loc[3, "zmax"]) and np.isnan(df.loc[3, "zmax"])
    assert df.loc[4, "zmax"] == np.inf


@pytest.mark.parametrize("suffix", ["", ".gz"])
def test_damage_far_into_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, suffix: str
) -> None:
    # the fast path reads many chunks before the damage: the error still names the line
    monkeypatch.setattr(log_module, "_CHUNK_BYTES", 1000)
    lines = _synthetic_log().splitlines(keepends=True)
    i = next(k for k, line in enumerate(lines) if line.startswith("    3000 "))
    corrupt = [*lines[:i], lines[i].replace(" 204 ", " 2.0.4 "), *lines[i + 1 :]]
    stopped = [*lines[:i], "ERROR: Lost atoms: original 204 current 200\n", *lines[i:]]
    cut = [*lines[: i + 1], lines[i + 1][:12]]

    def write(name: str, chunks: list[str]) -> Path:
        path = tmp_path / (name + suffix)
        data = "".join(chunks).encode("utf-8")
        path.write_bytes(gzip.compress(data) if suffix else data)
        return path

    with pytest.raises(ParseError, match=rf":{i + 1}: thermo row field '2\.0\.4' is not"):
        read_log(write("corrupt", corrupt))
    df = _strict_read(write("stopped", stopped))
    assert df["Step"].iloc[-1] == 2990
    with pytest.warns(TruncatedLineWarning, match=rf":{i + 2}: dropped a cut-off last line"):
        df = read_log(write("cut", cut))
    assert df["Step"].iloc[-1] == 3000


def _big_block(n_rows: int = 3000) -> list[str]:
    """Echoed commands, then one thermo block as LIGGGHTS prints it (the step right-aligned,
    a space after every value) with values of every kind: integers, 10 and 17 significant
    digits, exponents down to -300, -0."""
    rng = np.random.default_rng(7)
    out = ["LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)\n", "neighbor 0.002 bin\n"]
    out += ["include in.settings\n", "  204 settings made for density\n", "run 12000\n"]
    out.append("    Step  Atoms  ke  fn_mean  Time  tiny \n")
    for i in range(n_rows):
        ke, fn = rng.normal(size=2) * 10.0 ** rng.integers(-8, 8, size=2)
        tiny = rng.random() * 10.0 ** -int(rng.integers(20, 300))
        values = [f"{4 * i:8d}", "     204", f"{ke:.10g}", repr(float(fn)), f"{i * 5.6e-5:.10g}"]
        values.append("-0" if i % 97 == 0 else f"{tiny:.10g}")
        out.append(" ".join(values) + " \n")
    out.append(f"Loop time of 1.5 on 1 procs for {4 * n_rows} steps with 204 atoms\n\n")
    out.append("Total wall time: 0:00:02\n")
    return out


def _edited(lines: list[str], edit: str) -> str:
    """The block of :func:`_big_block` with one kind of line the fast path must hand to the
    exact rules, or take the same way, two thirds into it."""
    lines = list(lines)
    k = 6 + 2 * (len(lines) - 9) // 3  # a row
    fields = lines[k].split()
    if edit == "warning":
        lines.insert(k, "WARNING: Lost atoms: original 204 current 204 (../thermo.cpp:441)\n")
    elif edit == "blank":
        lines[k : k + 1] = ["\n", lines[k], "   \n"]
    elif edit == "dashes":
        lines.insert(k, "------------------------------------\n")
    elif edit == "nan":
        fields[2], fields[3] = "-nan", "nan"
        lines[k] = " ".join(fields) + " \n"
    elif edit == "tabs":
        lines[k] = "\t".join(fields) + "\t\n"
    elif edit == "vertical_tab":  # whitespace to str.split, not to pandas
        lines[k] = "\v" + " ".join(fields) + " \n"
    elif edit == "crlf":
        return "".join(lines).replace("\n", "\r\n")
    elif edit == "error":
        lines.insert(k, "ERROR: Lost atoms: original 204 current 200 (../thermo.cpp:441)\n")
    elif edit == "corrupt":
        fields[4] = "1.2.3"
        lines[k] = " ".join(fields) + " \n"
    elif edit == "extra_field":
        lines[k] = " ".join([*fields, "nan"]) + "\n"
    elif edit == "cut":
        return "".join(lines[:k]) + lines[k][:20]
    elif edit != "plain":
        raise AssertionError(edit)
    return "".join(lines)


def _outcome(read: object, path: Path) -> tuple[object, list[str]]:
    """The table or the error, and the warnings, of ``read(path)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result: object = read(path)  # type: ignore[operator]
        except ParseError as exc:
            result = f"ParseError: {exc}"
    return result, [str(w.message) for w in caught]


def _line_by_line_outcome(path: Path) -> tuple[object, list[str]]:
    def read(p: Path) -> pd.DataFrame:
        scan = log_module._scan_lines(p)
        if scan.pending is not None:
            line, problem = scan.pending
            warnings.warn(f"{p}:{line}: dropped a cut-off last line ({problem})", stacklevel=1)
        return log_module._frame(scan.blocks)

    return _outcome(read, path)


BLOCK_EDITS = [
    "plain",
    "warning",
    "blank",
    "dashes",
    "nan",
    "tabs",
    "vertical_tab",
    "crlf",
    "error",
    "corrupt",
    "extra_field",
    "cut",
]


@pytest.mark.parametrize("chunk", [4096, 1 << 16, log_module._CHUNK_BYTES])
@pytest.mark.parametrize("edit", BLOCK_EDITS)
def test_big_block_matches_line_by_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, edit: str, chunk: int
) -> None:
    # the rows of a block are handed to pandas' C reader in big pieces: what it cannot take
    # as the exact rules would is taken by them, with the same values, errors and warnings
    monkeypatch.setattr(log_module, "_CHUNK_BYTES", chunk)
    path = tmp_path / "log.liggghts"
    path.write_bytes(_edited(_big_block(), edit).encode("utf-8"))
    got, got_warnings = _outcome(read_log, path)
    expected, expected_warnings = _line_by_line_outcome(path)
    assert got_warnings == expected_warnings
    if isinstance(expected, str):
        assert got == expected
        assert re.search(r"log\.liggghts:\d+: thermo row", expected)
        return
    assert isinstance(got, pd.DataFrame) and isinstance(expected, pd.DataFrame)
    pd.testing.assert_frame_equal(got, expected, check_exact=True)
    values = got.drop(columns=["run", "boundary"]).to_numpy()
    np.testing.assert_array_equal(np.signbit(values), np.signbit(expected.iloc[:, :6].to_numpy()))
    n_rows = 1999 if edit in ("error", "cut") else 3000
    assert len(got) == n_rows
    if edit == "nan":
        assert got.isna().sum().sum() == 2 and np.signbit(got["ke"]).sum() > 0
