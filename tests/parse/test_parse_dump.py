"""The dump readers on real LIGGGHTS dumps (a tiny campaign run by the suite) and damaged copies.

The session fixture :func:`tiny_campaign` (also used by ``test_stats.py``, ``test_workflow.py``,
``test_bad_input.py`` and ``test_state.py``) renders ``tests/campaigns/tiny.yaml`` with scale
factors [1, 2] and 3 seeds and runs the 6 runs, two at a time, once per session for every
xdist worker (``tests.conftest.shared_dir``). Every test here reads it: the module is marked
``liggghts``.
"""

from __future__ import annotations

import gzip
import shutil
import subprocess
import warnings
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import BinaryIO

import numpy as np
import pandas as pd
import pytest

from cgscale.parse import ParseError, TruncatedLineWarning
from cgscale.parse import dump as dump_module
from cgscale.parse.dump import DumpFrame, TruncatedDumpWarning, read_dump, read_dump_local
from tests.conftest import ROOT, need_liggghts, shared_dir

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"
pytestmark = pytest.mark.liggghts


def make_tiny_campaign(root: Path) -> Path:
    """Render and run tiny.yaml with h = 1, 2 and 3 seeds under ``root``; the campaign dir."""
    from cgscale.deck.render import render_campaign
    from cgscale.dispatch.run_one import run_one
    from cgscale.spec.load import load_campaign

    text = TINY.read_text(encoding="utf-8")
    text = text.replace("scale_factors: [1]", "scale_factors: [1, 2]").replace(
        "seeds: 1\n", "seeds: 3\n"
    )
    assert "scale_factors: [1, 2]" in text and "seeds: 3\n" in text
    spec_path = root / "tiny.yaml"
    spec_path.write_text(text, encoding="utf-8")
    rendered = render_campaign(load_campaign(spec_path), root / "out")
    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(lambda r: run_one(r.run_dir, timeout=300), rendered))
    for r, outcome in zip(rendered, outcomes, strict=True):
        assert outcome.ok, (r.run_dir, outcome.reason)
    return root / "out" / "tiny"


@pytest.fixture(scope="session")
def tiny_campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The finished tiny campaign directory (built once per session, shared by modules and
    xdist workers; never modified: tests copy it)."""
    need_liggghts()
    return shared_dir(tmp_path_factory, "tiny_campaign", make_tiny_campaign)


@pytest.fixture(scope="session")
def a_run(tiny_campaign: Path) -> Path:
    return sorted((tiny_campaign / "runs").iterdir())[0]


def plain_frames(path: Path, count_item: str) -> list[tuple[int, list[str], list[list[float]]]]:
    """Reference reader, written plainly: (timestep, columns, rows)."""
    lines = path.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        assert lines[i] == "ITEM: TIMESTEP"
        step = int(lines[i + 1])
        assert lines[i + 2] == f"ITEM: {count_item}"
        n = int(lines[i + 3])
        assert lines[i + 4].startswith("ITEM: BOX BOUNDS")
        columns = lines[i + 8].split()[2:]
        rows = [[float(v) for v in line.split()] for line in lines[i + 9 : i + 9 + n]]
        out.append((step, columns, rows))
        i += 9 + n
    return out


def frame_starts(path: Path) -> list[int]:
    """0-based line index of every 'ITEM: TIMESTEP'."""
    return [k for k, line in enumerate(path.read_text().splitlines()) if line == "ITEM: TIMESTEP"]


# ---------------------------------------------------------------- real dumps


def test_dump_local_matches_plain_reader(a_run: Path) -> None:
    path = a_run / "contacts.dump"
    expected = plain_frames(path, "NUMBER OF ENTRIES")
    frames = list(read_dump_local(path))
    assert len(frames) == len(expected) >= 3
    for (step, columns, rows), frame in zip(expected, frames, strict=True):
        assert frame.timestep == step
        assert list(frame.data.columns) == columns
        assert columns == ["c_pgl[1]", "c_pgl[2]", "c_pgl[4]", "c_pgl[5]", "c_pgl[6]", "c_pgl[7]"]
        assert len(frame.data) == len(rows) > 0
        np.testing.assert_array_equal(frame.data.to_numpy(), np.array(rows))
    assert frames[0].data.attrs["box"][2][0] < 0 < frames[0].data.attrs["box"][2][1]


def test_dump_local_frames_follow_the_loading(a_run: Path) -> None:
    from cgscale.parse import iter_markers

    start = next(m for m in iter_markers(a_run / "screen.txt") if m.event == "loading_start")
    steps = [f.timestep for f in read_dump_local(a_run / "contacts.dump")]
    assert steps[0] == int(start.fields["step"])
    # a frame at the loading's start (dump_modify first), then at every multiple of the dump
    # interval up to the loading's end: the first and the last gaps may be shorter
    end = int(start.fields["step"]) + int(start.fields["n_load"])
    interval = steps[2] - steps[1]
    assert len(set(np.diff(steps[1:]))) == 1 and steps[1] - steps[0] <= interval
    assert steps[-1] <= end < steps[-1] + interval


def test_per_atom_dump_keeps_file_order_and_int_ids(a_run: Path) -> None:
    import json

    path = a_run / "particles_start.dump"
    ((step, columns, rows),) = plain_frames(path, "NUMBER OF ATOMS")
    (frame,) = list(read_dump(path))
    assert frame.timestep == step
    assert (
        list(frame.data.columns)
        == columns[:]
        == ["id", "type", "x", "y", "z", "radius", "vx", "vy"]
    )
    n_particles = json.loads((a_run / "statepoint.json").read_text())["n_particles"]
    assert len(frame.data) == n_particles
    assert frame.data["id"].dtype == np.int64 and frame.data["type"].dtype == np.int64
    ids = [int(r[0]) for r in rows]
    assert frame.data["id"].tolist() == ids
    assert ids != sorted(ids)  # LIGGGHTS writes them unsorted; the reader must not sort
    np.testing.assert_array_equal(frame.data["x"].to_numpy(), [r[2] for r in rows])


def test_per_atom_counts_vary_between_frames(a_run: Path, tmp_path: Path) -> None:
    start = (a_run / "particles_start.dump").read_text().splitlines(keepends=True)
    end = (a_run / "particles_end.dump").read_text().splitlines(keepends=True)
    n = int(end[3])
    keep = n - 17
    end = [*end[:3], f"{keep}\n", *end[4 : 9 + keep]]  # a frame with fewer atoms
    path = tmp_path / "two.dump"
    path.write_text("".join(start + end))
    frames = list(read_dump(path))
    assert [len(f.data) for f in frames] == [int(start[3]), keep]
    assert frames[1].data["id"].tolist() == [int(line.split()[0]) for line in end[9:]]


# ---------------------------------------------------------------- zero-entry frames

ZERO_DECK = """\
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region reg block 0 1 0 1 0 1 units box
create_box 1 reg
neighbor 0.01 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 1e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-5
create_atoms 1 single 0.4055 0.5 0.5 units box
create_atoms 1 single 0.5945 0.5 0.5 units box
set group all diameter 0.1 density 2500
group a id 1
group b id 2
velocity a set 1 0 0 units box
velocity b set -1 0 0 units box
fix integr all nve/sphere
compute pgl all pair/gran/local id force_normal delta
dump dc all local 100 contacts.dump c_pgl[1] c_pgl[2] c_pgl[4] c_pgl[5] c_pgl[6] c_pgl[7]
dump_modify dc format "%.0f %.0f %.17g %.17g %.17g %.17g"
run 6000
"""


def test_zero_entry_frames_from_a_real_collision(tmp_path: Path) -> None:
    """Two spheres that approach, touch and fly apart: most frames have no contact."""
    need_liggghts()
    (tmp_path / "in.zero").write_text(ZERO_DECK)
    with (tmp_path / "screen.txt").open("wb") as screen:
        subprocess.run(
            ["liggghts", "-in", "in.zero", "-log", "log.zero"],
            cwd=tmp_path,
            stdout=screen,
            stderr=subprocess.STDOUT,
            check=True,
            timeout=120,
        )
    path = tmp_path / "contacts.dump"
    expected = plain_frames(path, "NUMBER OF ENTRIES")
    frames = list(read_dump_local(path))
    assert [f.timestep for f in frames] == list(range(0, 6001, 100))
    counts = [len(f.data) for f in frames]
    assert counts == [len(rows) for _, _, rows in expected]
    assert 0 in counts and 1 in counts  # both kinds of frame are there
    empty = frames[counts.index(0)].data
    assert list(empty.columns) == [
        "c_pgl[1]",
        "c_pgl[2]",
        "c_pgl[4]",
        "c_pgl[5]",
        "c_pgl[6]",
        "c_pgl[7]",
    ]
    assert empty.shape == (0, 6) and all(t == np.float64 for t in empty.dtypes)
    touching = frames[counts.index(1)].data
    assert touching["c_pgl[7]"].iloc[0] > 0  # an overlap


def test_zero_entry_frame_edited_into_a_real_dump(a_run: Path, tmp_path: Path) -> None:
    lines = (a_run / "contacts.dump").read_text().splitlines(keepends=True)
    starts = frame_starts(a_run / "contacts.dump")
    s1, s2 = starts[1], starts[2]
    edited = [*lines[: s1 + 3], "0\n", *lines[s1 + 4 : s1 + 9], *lines[s2:]]
    path = tmp_path / "edited.dump"
    path.write_text("".join(edited))
    frames = list(read_dump_local(path))
    assert len(frames) == len(starts)
    assert len(frames[1].data) == 0 and len(frames[2].data) == int(lines[s2 + 3])


# ---------------------------------------------------------------- damage


def test_truncated_in_the_middle_of_a_number_drops_the_last_frame(
    a_run: Path, tmp_path: Path
) -> None:
    text = (a_run / "contacts.dump").read_text()
    n_frames = len(frame_starts(a_run / "contacts.dump"))
    # cut inside the mantissa of a force in the middle of the last frame
    last = text.rindex("ITEM: TIMESTEP")
    middle = text.index("\n", last + (len(text) - last) // 2) + 1
    cut = text.index(".", middle) + 4
    path = tmp_path / "cut.dump"
    path.write_text(text[:cut])
    with pytest.warns(TruncatedDumpWarning, match=r"cut\.dump:\d+: dropped a truncated last frame"):
        frames = list(read_dump_local(path))
    assert len(frames) == n_frames - 1
    assert issubclass(TruncatedDumpWarning, TruncatedLineWarning)


def test_truncated_last_line_without_line_end(a_run: Path, tmp_path: Path) -> None:
    text = (a_run / "contacts.dump").read_text()
    path = tmp_path / "cut.dump"
    path.write_text(text.rstrip("\n")[:-3])  # the very last number cut, no line end
    with pytest.warns(TruncatedDumpWarning):
        frames = list(read_dump_local(path))
    assert len(frames) == len(frame_starts(a_run / "contacts.dump")) - 1


def test_complete_file_gives_no_warning(a_run: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(list(read_dump_local(a_run / "contacts.dump"))) > 0


def test_corrupt_number_in_the_middle_names_the_line(a_run: Path, tmp_path: Path) -> None:
    lines = (a_run / "contacts.dump").read_text().splitlines(keepends=True)
    starts = frame_starts(a_run / "contacts.dump")
    bad = starts[2] + 9 + 5  # 0-based index of an entry line of frame 2
    fields = lines[bad].split()
    fields[3] = "1.2.3"
    lines[bad] = " ".join(fields) + "\n"
    path = tmp_path / "bad.dump"
    path.write_text("".join(lines))
    frames = read_dump_local(path)
    assert next(frames).timestep == int(lines[1])  # streaming: frames before the error arrive
    next(frames)
    with pytest.raises(ParseError) as info:
        next(frames)
    assert info.value.line == bad + 1
    assert str(info.value).startswith(f"{path}:{bad + 1}: field '1.2.3' is not a number")


def test_missing_line_in_the_middle_is_an_error(a_run: Path, tmp_path: Path) -> None:
    lines = (a_run / "contacts.dump").read_text().splitlines(keepends=True)
    starts = frame_starts(a_run / "contacts.dump")
    del lines[starts[1] + 9 + 3]  # frame 1 now has one entry line fewer than its count
    path = tmp_path / "short.dump"
    path.write_text("".join(lines))
    with pytest.raises(ParseError) as info:
        list(read_dump_local(path))
    # frame 1's block swallows frame 2's 'ITEM: TIMESTEP' line (now at 0-based starts[2] - 1)
    assert info.value.line == starts[2]
    assert "fields" in info.value.problem


def test_extra_field_in_the_middle_is_an_error(a_run: Path, tmp_path: Path) -> None:
    lines = (a_run / "contacts.dump").read_text().splitlines(keepends=True)
    starts = frame_starts(a_run / "contacts.dump")
    k = starts[1] + 9
    lines[k] = lines[k].rstrip("\n") + " 7\n"
    path = tmp_path / "wide.dump"
    path.write_text("".join(lines))
    with pytest.raises(
        ParseError, match=rf"wide\.dump:{k + 1}: 7 fields, the ENTRIES header has 6"
    ):
        list(read_dump_local(path))


def test_garbage_between_frames_is_an_error(a_run: Path, tmp_path: Path) -> None:
    lines = (a_run / "contacts.dump").read_text().splitlines(keepends=True)
    starts = frame_starts(a_run / "contacts.dump")
    lines.insert(starts[1], "WARNING: something\n")
    path = tmp_path / "garbage.dump"
    path.write_text("".join(lines))
    with pytest.raises(
        ParseError, match=rf"garbage\.dump:{starts[1] + 1}: expected 'ITEM: TIMESTEP'"
    ):
        list(read_dump_local(path))


def test_gz_reads_the_same(a_run: Path, tmp_path: Path) -> None:
    src = a_run / "contacts.dump"
    gz = tmp_path / "contacts.dump.gz"
    with src.open("rb") as fin, gzip.open(gz, "wb") as fout:
        shutil.copyfileobj(fin, fout)
    plain = list(read_dump_local(src))
    packed = list(read_dump_local(gz))
    assert [f.timestep for f in packed] == [f.timestep for f in plain]
    for a, b in zip(plain, packed, strict=True):
        pd.testing.assert_frame_equal(a.data, b.data)


def test_corrupt_gz_is_a_parse_error(a_run: Path, tmp_path: Path) -> None:
    data = bytearray(gzip.compress((a_run / "contacts.dump").read_bytes()))
    mid = len(data) // 2
    data[mid : mid + 64] = bytes(64)  # zeroed block inside the deflate stream
    path = tmp_path / "corrupt.dump.gz"
    path.write_bytes(bytes(data))
    # depending on the bytes, zlib fails or decodes garbage: a ParseError either way
    with pytest.raises(ParseError, match=r"corrupt\.dump\.gz(: corrupt gzip file|:\d+: )"):
        list(read_dump_local(path))


def test_gz_with_a_bad_checksum_is_a_parse_error(a_run: Path, tmp_path: Path) -> None:
    data = bytearray(gzip.compress((a_run / "contacts.dump").read_bytes()))
    data[-8] ^= 0xFF  # the CRC32 of the trailer
    path = tmp_path / "crc.dump.gz"
    path.write_bytes(bytes(data))
    with pytest.raises(ParseError, match=r"crc\.dump\.gz: corrupt gzip file after line \d+: CRC"):
        list(read_dump_local(path))


def test_cut_gz_and_not_gz_are_parse_errors(a_run: Path, tmp_path: Path) -> None:
    data = gzip.compress((a_run / "contacts.dump").read_bytes())
    cut = tmp_path / "cut.dump.gz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ParseError, match="corrupt gzip file"):
        list(read_dump_local(cut))
    fake = tmp_path / "fake.dump.gz"
    fake.write_bytes((a_run / "contacts.dump").read_bytes()[:1000])
    with pytest.raises(ParseError, match="corrupt gzip file"):
        list(read_dump_local(fake))


def test_missing_file_and_wrong_kind(a_run: Path, tmp_path: Path) -> None:
    with pytest.raises(ParseError, match="file not found"):
        list(read_dump_local(tmp_path / "nope.dump"))
    # a per-atom dump read as a dump local names what it expected
    with pytest.raises(ParseError, match="expected 'ITEM: NUMBER OF ENTRIES'"):
        list(read_dump_local(a_run / "particles_start.dump"))


# ---------------------------------------------------------------- chunked reading


def _by_line(path: Path, per_atom: bool = False) -> Iterator[DumpFrame]:
    """The frames read a line and a frame at a time (each frame's table parsed on its own):
    the reference the chunked reader must agree with."""
    if per_atom:
        return dump_module._frames(path, "NUMBER OF ATOMS", "ATOMS", by_line=True)
    return dump_module._frames(path, "NUMBER OF ENTRIES", "ENTRIES", by_line=True)


def _outcome(frames: Iterator[DumpFrame]) -> tuple[list[DumpFrame], str | None, list[str]]:
    """The frames yielded, the error that stopped them (type and text) and the warnings."""
    got: list[DumpFrame] = []
    error = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            for frame in frames:
                got.append(frame)
        except ParseError as exc:
            error = f"ParseError: {exc}"
    return got, error, [f"{w.category.__name__}: {w.message}" for w in caught]


def _assert_same(a: list[DumpFrame], b: list[DumpFrame]) -> None:
    assert [f.timestep for f in a] == [f.timestep for f in b]
    for x, y in zip(a, b, strict=True):
        pd.testing.assert_frame_equal(x.data, y.data, check_exact=True)
        assert x.data.attrs == y.data.attrs
        np.testing.assert_array_equal(np.signbit(x.data.to_numpy()), np.signbit(y.data.to_numpy()))


def _assert_same_outcome(path: Path, per_atom: bool = False) -> tuple[list[DumpFrame], str | None]:
    reader = read_dump if per_atom else read_dump_local
    frames, error, caught = _outcome(reader(path))
    ref_frames, ref_error, ref_caught = _outcome(_by_line(path, per_atom))
    assert (error, caught) == (ref_error, ref_caught)
    _assert_same(frames, ref_frames)
    return frames, error


def _write(path: Path, text: str | bytes) -> Path:
    data = text.encode() if isinstance(text, str) else text
    path.write_bytes(gzip.compress(data) if path.suffix == ".gz" else data)
    return path


def _frame_texts(path: Path) -> list[str]:
    text = path.read_text()
    return ["ITEM: TIMESTEP\n" + part for part in text.split("ITEM: TIMESTEP\n")[1:]]


def _unusual_dump(a_run: Path) -> str:
    """Real frames, and frames that take the per-frame path: a blank line before a frame,
    ITEM: UNITS and TIME, no entries, a NaN, other and repeated columns, spaces around the
    ITEM lines, CRLF line ends, inf and -0."""
    frames = _frame_texts(a_run / "contacts.dump")
    assert len(frames) >= 10
    out = [frames[0], "\n", frames[1]]
    lines = frames[2].splitlines(keepends=True)
    out.append("".join([*lines[:2], "ITEM: UNITS\nsi\nITEM: TIME\n0.5\n", *lines[2:]]))
    lines = frames[3].splitlines(keepends=True)
    out.append("".join([*lines[:3], "0\n", *lines[4:9]]))  # no entries
    lines = frames[4].splitlines(keepends=True)
    fields = lines[12].split()
    fields[3] = "nan"
    lines[12] = " ".join(fields) + "\n"
    out.append("".join(lines))
    lines = frames[5].splitlines(keepends=True)
    lines[8] = "ITEM: ENTRIES i j fx fx fz delta\n"  # other columns, one name twice
    out.append("".join(lines))
    lines = frames[6].splitlines(keepends=True)
    out.append("".join(f"  {line.rstrip()}  \n" if k < 9 else line for k, line in enumerate(lines)))
    out.append(frames[7].replace("\n", "\r\n"))
    lines = frames[8].splitlines(keepends=True)
    fields = lines[10].split()
    fields[2], fields[3], fields[4] = "inf", "-inf", "-0"
    lines[10] = " ".join(fields) + "\n"
    out.append("".join(lines))
    out.extend(frames[9:])
    out.append("\n\n")
    return "".join(out)


CHUNKS = [1, 7, 100, 4096, 1 << 16, dump_module._CHUNK_BYTES]


@pytest.mark.parametrize("suffix", ["", ".gz"])
@pytest.mark.parametrize("chunk", CHUNKS)
def test_chunked_reading_matches_frame_by_frame(
    a_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, chunk: int, suffix: str
) -> None:
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", chunk)
    monkeypatch.setattr(dump_module, "_GZ_MARGIN", min(chunk, dump_module._GZ_MARGIN))
    real = a_run / "contacts.dump"
    copy = _write(tmp_path / ("real.dump" + suffix), real.read_bytes() * 3)
    frames, error = _assert_same_outcome(copy)
    assert error is None
    expected = plain_frames(real, "NUMBER OF ENTRIES") * 3
    assert [f.timestep for f in frames] == [step for step, _, _ in expected]
    for frame, (_, columns, rows) in zip(frames, expected, strict=True):
        assert list(frame.data.columns) == columns
        np.testing.assert_array_equal(frame.data.to_numpy(), np.array(rows))

    unusual = _write(tmp_path / ("unusual.dump" + suffix), _unusual_dump(a_run))
    frames, error = _assert_same_outcome(unusual)
    assert error is None
    assert len(frames) == len(frame_starts(real))
    assert len(frames[3].data) == 0 and list(frames[3].data.columns) == columns
    assert frames[4].data.isna().sum().sum() == 1
    assert list(frames[5].data.columns) == ["i", "j", "fx", "fx.1", "fz", "delta"]
    assert np.isinf(frames[8].data.iloc[1, 2]) and np.signbit(frames[8].data.iloc[1, 4])


@pytest.mark.parametrize("chunk", [1, 100, 1 << 16, dump_module._CHUNK_BYTES])
def test_chunked_per_atom_reading_matches_frame_by_frame(
    a_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, chunk: int
) -> None:
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", chunk)
    start = (a_run / "particles_start.dump").read_text()
    end = (a_run / "particles_end.dump").read_text().splitlines(keepends=True)
    keep = int(end[3]) - 17
    shorter = "".join([*end[:3], f"{keep}\n", *end[4 : 9 + keep]])
    path = _write(tmp_path / "atoms.dump", (start + shorter) * 4 + start)
    frames, error = _assert_same_outcome(path, per_atom=True)
    assert error is None
    n_start = int(start.splitlines()[3])
    assert [len(f.data) for f in frames] == [n_start, keep] * 4 + [n_start]
    assert all(f.data["id"].dtype == np.int64 for f in frames)


def _deep_damage(lines: list[str], starts: list[int], kind: str) -> tuple[list[str], int | None]:
    """``lines`` damaged in a frame far into the file; the 1-based line the error names."""
    s = starts[-3]
    if kind == "number":
        k = s + 9 + 5
        fields = lines[k].split()
        fields[3] = "1.2.3"
        return [*lines[:k], " ".join(fields) + "\n", *lines[k + 1 :]], k + 1
    if kind == "missing line":
        del lines[s + 9 + 3]
        return lines, starts[-2]  # the block swallows the next frame's ITEM: TIMESTEP
    if kind == "extra field":
        k = s + 9 + 4
        return [*lines[:k], lines[k].rstrip("\n") + " 7\n", *lines[k + 1 :]], k + 1
    if kind == "garbage":
        return [*lines[:s], "WARNING: something\n", *lines[s:]], s + 1
    if kind == "bad count":
        return [*lines[: s + 3], "12x\n", *lines[s + 4 :]], s + 4
    if kind == "bad box":
        return [*lines[: s + 6], "-0.6 three\n", *lines[s + 7 :]], s + 7
    if kind == "nan":  # not an error: read frame by frame
        k = s + 9 + 2
        fields = lines[k].split()
        fields[2] = "nan"
        return [*lines[:k], " ".join(fields) + "\n", *lines[k + 1 :]], None
    raise AssertionError(kind)


DAMAGE = ["number", "missing line", "extra field", "garbage", "bad count", "bad box", "nan"]


@pytest.mark.parametrize("suffix", ["", ".gz"])
@pytest.mark.parametrize("chunk", [4096, 1 << 16])
@pytest.mark.parametrize("kind", DAMAGE)
def test_damage_deep_in_the_file_names_its_line(
    a_run: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    kind: str,
    chunk: int,
    suffix: str,
) -> None:
    # the damage is many chunks into the file: the error still names the line, and the
    # frames before it are all yielded first
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", chunk)
    text = (a_run / "contacts.dump").read_text() * 6
    lines = text.splitlines(keepends=True)
    starts = [k for k, line in enumerate(lines) if line == "ITEM: TIMESTEP\n"]
    damaged, line = _deep_damage(lines, starts, kind)
    path = _write(tmp_path / ("damaged.dump" + suffix), "".join(damaged))
    frames, error = _assert_same_outcome(path)
    if line is None:
        assert error is None and len(frames) == len(starts)
        return
    assert error is not None and error.startswith(f"ParseError: {path}:{line}: ")
    assert len(frames) == len(starts) - 3


@pytest.mark.parametrize("suffix", ["", ".gz"])
@pytest.mark.parametrize("chunk", [100, 4096, dump_module._CHUNK_BYTES])
def test_truncated_after_many_chunks(
    a_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, chunk: int, suffix: str
) -> None:
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", chunk)
    text = (a_run / "contacts.dump").read_text() * 4
    n_frames = text.count("ITEM: TIMESTEP\n")
    middle = text.index("\n", len(text) - 3000) + 1
    for cut in (text.index(".", middle) + 4, text.rindex("ITEM: ENTRIES") + 5, len(text) - 1):
        path = _write(tmp_path / ("cut.dump" + suffix), text[:cut])
        frames, error = _assert_same_outcome(path)
        assert error is None and len(frames) == n_frames - 1
        with pytest.warns(TruncatedDumpWarning, match=r"cut\.dump(\.gz)?:\d+: dropped"):
            list(read_dump_local(path))


def _corruptions(data: bytes) -> list[bytes]:
    """A .gz of ``data`` damaged in different ways, at different depths."""
    packed = gzip.compress(data)
    out = []
    for where in (0.2, 0.5, 0.8):
        k = int(len(packed) * where)
        zeroed = bytearray(packed)
        zeroed[k : k + 64] = bytes(64)
        flipped = bytearray(packed)
        flipped[k] ^= 0x55
        out += [bytes(zeroed), bytes(flipped), packed[:k]]
    crc = bytearray(packed)
    crc[-8] ^= 0xFF
    return [*out, bytes(crc), b"not a gzip file at all\n"]


@pytest.mark.parametrize(
    ("chunk", "margin"), [(dump_module._CHUNK_BYTES, dump_module._GZ_MARGIN), (4096, 65536)]
)
def test_corrupt_gz_gives_the_frames_and_error_of_reading_line_by_line(
    a_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, chunk: int, margin: int
) -> None:
    # a read error loses a whole chunk: the frames up to the error and the error itself come
    # from reading the file a line at a time from the first frame not yielded yet
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", chunk)
    monkeypatch.setattr(dump_module, "_GZ_MARGIN", margin)
    raw = (a_run / "contacts.dump").read_bytes()
    # more than one 4 MB chunk; at 4 KB two copies already span some 300 chunks
    data = raw * (8 if chunk > len(raw) else 2)
    for k, damaged in enumerate(_corruptions(data)):
        path = tmp_path / f"corrupt{k}.dump.gz"
        path.write_bytes(damaged)
        _, error = _assert_same_outcome(path)
        # zlib fails, or decodes garbage that is not a dump: a ParseError either way
        assert error is not None and error.startswith(f"ParseError: {path}")


def test_memory_is_bounded_by_the_chunk(
    a_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # streaming: the first frames arrive after reading about a chunk, not the whole file
    monkeypatch.setattr(dump_module, "_CHUNK_BYTES", 1 << 16)
    data = (a_run / "contacts.dump").read_bytes()
    path = _write(tmp_path / "long.dump", data * 40)
    handles: list[BinaryIO] = []
    real_open = dump_module._open

    def spy(p: Path) -> BinaryIO:
        handles.append(real_open(p))
        return handles[-1]

    monkeypatch.setattr(dump_module, "_open", spy)
    frames = read_dump_local(path)
    first = next(frames)
    assert first.timestep == int(data.split(b"\n")[1])
    assert handles[0].tell() <= 3 * (1 << 16) + len(data)
    assert sum(1 for _ in frames) == 40 * len(frame_starts(a_run / "contacts.dump")) - 1


def _table_lines_edited(text: str, edit: str) -> str:
    """``text`` (a dump) with its table lines changed in a way the single-space reader of
    ``_parse_joined`` (``_READ_SPACES``) must leave to the other way, or read the same."""
    lines = text.splitlines(keepends=True)
    table = [k for k, line in enumerate(lines) if line[:1].isdigit() and line.count(" ") > 2]
    k = table[len(table) // 3]
    body = lines[k].rstrip("\n")
    # one field too many where the trailing space was (a NaN there would look like the empty
    # field after it): an error
    if edit == "extra_nan":
        lines[k] = body + "nan\n"
    elif edit == "extra_number":
        lines[k] = body + "7\n"
    elif edit == "double_space":
        lines[k] = body.replace(" ", "  ", 1) + "\n"
    elif edit == "leading_space":
        lines[k] = " " + body + "\n"
    elif edit == "tab":
        lines[k] = body.replace(" ", "\t", 1) + "\n"
    elif edit == "one_without_trailing_space":
        lines[k] = body.rstrip() + "\n"
    elif edit == "none_with_trailing_space":  # another writer
        lines = [line.rstrip(" \n") + "\n" if j in table else line for j, line in enumerate(lines)]
    else:
        raise AssertionError(edit)
    return "".join(lines)


SPACING_EDITS = [
    "extra_nan",
    "extra_number",
    "double_space",
    "leading_space",
    "tab",
    "one_without_trailing_space",
    "none_with_trailing_space",
]


@pytest.mark.parametrize("edit", SPACING_EDITS)
def test_spacing_of_table_lines(a_run: Path, tmp_path: Path, edit: str) -> None:
    # the frames are parsed in runs by the quicker single-space reader where it gives a table
    # of numbers, else the other way: the frames and errors of reading a frame at a time
    real = a_run / "contacts.dump"
    path = _write(tmp_path / "edited.dump", _table_lines_edited(real.read_text() * 2, edit))
    frames, error = _assert_same_outcome(path)
    if edit.startswith("extra"):
        assert error is not None and "7 fields, the ENTRIES header has 6" in error
        return
    assert error is None
    expected = plain_frames(real, "NUMBER OF ENTRIES") * 2
    assert len(frames) == len(expected)
    for frame, (_, _, rows) in zip(frames, expected, strict=True):
        np.testing.assert_array_equal(frame.data.to_numpy(), np.array(rows))
