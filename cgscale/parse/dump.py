"""Read LIGGGHTS/LAMMPS text dumps one frame at a time: ``dump local`` and per-atom dumps.

A frame is a run of ``ITEM:`` sections::

    ITEM: TIMESTEP
    15130
    ITEM: NUMBER OF ENTRIES          (per-atom dumps: ITEM: NUMBER OF ATOMS)
    1463
    ITEM: BOX BOUNDS ff ff ff        (three lines follow; triclinic: xy xz yz, three values each)
    -0.3 1.5
    ...
    ITEM: ENTRIES c_pgl[1] c_pgl[2] ...   (per-atom dumps: ITEM: ATOMS id type x y ...)
    <count> lines of numbers

Frames are yielded one at a time and memory does not grow with the number of frames: the
file is read a chunk of a few MB at a time (``.gz`` files are decompressed on the fly). The
numbers of a run of consecutive frames with the same columns (a few MB of them) are handed
in one piece to pandas' C parser (split at single spaces, as LAMMPS writes them, its quicker
way; at any whitespace if that does not give a table of numbers) and the table is cut into
the frames: one parser call per run rather than per frame keeps the reader at about 140 MB
per CPU second on frames of a few hundred lines too (``bench/bench_parse.py``). A run in
which anything is unusual (a line that is not plain numbers, a NaN, a frame whose lines are
not followed right away by the next ``ITEM:`` line) is parsed again frame by frame by the
exact rules below, which are what decide every warning, error and line number: the result
is the same as reading the file one line and one frame at a time.

Failure modes and what they give:

- the file ends inside a frame (a run killed mid-write: fewer lines than the count, or a last
  line without its line end, possibly cut in the middle of a number): that frame is dropped
  with a :class:`TruncatedDumpWarning`, the frames before it are yielded;
- anything else that does not fit (a wrong number of fields, a word where a number belongs,
  a missing ``ITEM:`` line, a count that is not an integer) raises :class:`ParseError` naming
  the file and the 1-based line;
- a corrupt ``.gz`` (bad header, bad data, stream cut off) raises :class:`ParseError`.
"""

from __future__ import annotations

import gzip
import io
import re
import warnings
import zlib
from collections.abc import Iterator
from itertools import islice
from pathlib import Path
from typing import BinaryIO, NamedTuple

import numpy as np
import pandas as pd

from cgscale.parse.errors import ParseError, TruncatedLineWarning

#: Per-atom columns that are integers in LAMMPS; they are returned as int64.
INTEGER_ATOM_COLUMNS = frozenset({"id", "type", "mol", "proc", "procp1"})


class TruncatedDumpWarning(TruncatedLineWarning):
    """The last frame of a dump was cut off (a run killed mid-write) and was dropped."""


class DumpFrame(NamedTuple):
    """One frame: its time step and its table (``data.attrs["box"]``: the box bounds)."""

    timestep: int
    data: pd.DataFrame


class _Truncated(Exception):
    """Internal: the file ended inside a frame."""

    def __init__(self, line: int, problem: str) -> None:
        super().__init__(line, problem)
        self.line = line
        self.problem = problem


#: Errors of reading a file (``zlib.error``, ``EOFError``: a corrupt or cut-off ``.gz``).
_READ_ERRORS = (OSError, EOFError, zlib.error)
#: Bytes read at a time, and the amount of frame data parsed by one parser call.
_CHUNK_BYTES = 1 << 22
#: A ``.gz`` is read ahead by this much before frames are yielded or an error is raised, so
#: that a corrupt stream stops the reader where reading it a line at a time would have (that
#: reads ahead 8 KB, a ``BufferedReader``'s buffer); see :func:`_frames_chunked`.
_GZ_MARGIN = 1 << 20


class _ReadFailure(Exception):
    """Internal: reading a chunk failed; the error is reported by a line-by-line replay."""


class _Lines:
    """Binary line reader that counts lines and turns read errors into ParseError."""

    def __init__(self, path: Path, handle: BinaryIO) -> None:
        self.path = path
        self.handle = handle
        self.lineno = 0  # lines consumed so far

    def _error(self, exc: BaseException) -> ParseError:
        kind = "corrupt gzip file" if self.path.suffix == ".gz" else "read error"
        return ParseError(self.path, None, f"{kind} after line {self.lineno}: {exc}")

    def one(self) -> bytes:
        """The next line (with its line end), or ``b""`` at the end of the file."""
        try:
            raw = self.handle.readline()
        except _READ_ERRORS as exc:
            raise self._error(exc) from exc
        if raw:
            self.lineno += 1
        return raw

    def many(self, n: int) -> list[bytes]:
        """Up to ``n`` lines (fewer only at the end of the file)."""
        try:
            lines = list(islice(self.handle, n))
        except _READ_ERRORS as exc:
            raise self._error(exc) from exc
        self.lineno += len(lines)
        return lines


class _Chunks:
    """The file read ``_CHUNK_BYTES`` at a time, handed out as :class:`_Lines` does (the same
    lines, split at ``\\n`` only, and the same line count) or a block of lines at a time by
    :meth:`span`. A read error raises :class:`_ReadFailure`."""

    def __init__(self, path: Path, handle: BinaryIO) -> None:
        self.path = path
        self.handle = handle
        self.buf = b""
        self.pos = 0  # the unread rest of the file starts at buf[pos]
        self.lineno = 0  # lines consumed so far
        self.eof = False  # the end of the file was read (for a .gz: its checksums verified)
        # the bytes of a frame's box and table header lines -> (box, column names)
        self._seen: dict[bytes, tuple[_Box, list[str]]] = {}

    def more(self) -> bool:
        """Append the next chunk to the unread rest; False at the end of the file."""
        if self.eof:
            return False
        rest = len(self.buf) - self.pos
        try:
            data = self.handle.read(max(_CHUNK_BYTES, rest))  # a long frame: grows geometrically
        except _READ_ERRORS as exc:
            raise _ReadFailure from exc
        if not data:
            self.eof = True
            return False
        self.buf = self.buf[self.pos :] + data if rest else data
        self.pos = 0
        return True

    def read_ahead(self, n: int) -> None:
        """Read until ``n`` unread bytes are in the buffer or the file has ended."""
        while len(self.buf) - self.pos < n and self.more():
            pass

    def one(self) -> bytes:
        """The next line (with its line end), or ``b""`` at the end of the file."""
        i = self.buf.find(b"\n", self.pos)
        while i < 0:
            seen = len(self.buf) - self.pos
            if not self.more():
                raw = self.buf[self.pos :]
                self.pos = len(self.buf)
                if raw:
                    self.lineno += 1
                return raw
            i = self.buf.find(b"\n", seen)
        raw = self.buf[self.pos : i + 1]
        self.pos = i + 1
        self.lineno += 1
        return raw

    def many(self, n: int) -> list[bytes]:
        """Up to ``n`` lines (fewer only at the end of the file)."""
        lines = []
        for _ in range(n):
            raw = self.one()
            if not raw:
                break
            lines.append(raw)
        return lines

    def header(self, pattern: re.Pattern[bytes]) -> tuple[int, int, _Box, list[str]] | None:
        """The ``ITEM:`` lines of the next frame as :func:`_read_header` gives them, if they
        are in the buffer in the plain form of ``pattern`` (see :func:`_header_pattern`);
        else ``None`` and nothing is consumed. The column names are shared by the frames
        with the same header lines: not to be changed."""
        m = pattern.match(self.buf, self.pos)
        if m is None:
            return None
        # the box bounds and the columns, as the last frames had them (a fixed box, mostly)
        key = self.buf[m.start(3) : m.end(6)]
        seen = self._seen.get(key)
        if seen is None:
            try:
                box = tuple(tuple(float(v) for v in _text(m[k]).split()) for k in (3, 4, 5))
            except ValueError:
                return None  # for _read_header to report
            columns = m[6].decode("utf-8", errors="replace").split()
            if not columns:
                return None
            if len(self._seen) >= 1000:  # a moving box: no point in remembering
                self._seen.clear()
            seen = self._seen[key] = (box, columns)
        box, columns = seen
        self.pos = m.end()
        self.lineno += 9
        return int(m[1]), int(m[2]), box, columns

    def span(self, n: int) -> memoryview | None:
        """The next ``n`` (> 0) lines in one piece, if they are complete and an ``ITEM:`` line
        starts right after them (the usual case); else ``None`` and nothing is consumed."""
        buf, pos = self.buf, self.pos
        j = _find_item(buf, pos)
        while j < 0:
            if self.eof or buf.count(b"\n", pos) > n:
                return None  # the last frame, or the lines are followed by something else
            seen = len(buf) - pos
            self.more()
            buf, pos = self.buf, self.pos
            j = _find_item(buf, pos + max(0, seen - 5))
        if j == pos or buf[j - 1] != 0x0A or buf.count(b"\n", pos, j) != n:
            return None
        self.pos = j
        self.lineno += n
        return memoryview(buf)[pos:j]


_LineSource = _Lines | _Chunks


def _find_item(buf: bytes, start: int) -> int:
    """Where the first ``ITEM: `` at or after ``start`` begins, or -1 (by ``memchr`` for the
    ``I``, which numbers have only in ``inf``: faster than searching for the whole word)."""
    j = buf.find(b"I", start)
    while j >= 0 and not buf.startswith(b"ITEM: ", j):
        j = buf.find(b"I", j + 1)
    return j


def _header_pattern(count_item: str, table_item: str) -> re.Pattern[bytes]:
    """The ``ITEM:`` lines of a frame as LAMMPS and LIGGGHTS write them: time step, count,
    box bounds and the table's header, each line exactly as :func:`_read_header` takes it
    (the same values), no blank line, no ``ITEM: UNITS`` or ``TIME``. Groups: time step,
    count, the three box lines, the column names."""
    return re.compile(
        rb"ITEM: TIMESTEP\n([0-9]+)\n"
        + b"ITEM: "
        + count_item.encode()
        + rb"\n([0-9]+)\n"
        + rb"ITEM: BOX BOUNDS[^\n]*\n([^\n]*)\n([^\n]*)\n([^\n]*)\n"
        + b"ITEM: "
        + table_item.encode()
        + rb"([^\n]*)\n"
    )


def _open(path: Path) -> BinaryIO:
    try:
        if path.suffix == ".gz":
            return gzip.open(path, "rb")  # type: ignore[return-value]
        return path.open("rb")
    except FileNotFoundError:
        raise ParseError(path, None, "file not found") from None
    except OSError as exc:
        raise ParseError(path, None, f"cannot open: {exc.strerror or exc}") from exc


def _text(raw: bytes) -> str:
    return raw.decode("utf-8", errors="replace").strip()


def _need(lines: _LineSource, what: str) -> str:
    """The next line, which must exist and be complete (else the frame is truncated)."""
    raw = lines.one()
    if not raw:
        raise _Truncated(lines.lineno, f"the file ends where {what} was expected")
    if not raw.endswith(b"\n"):
        raise _Truncated(lines.lineno, f"cut-off {what} line")
    return _text(raw)


def _int_line(lines: _LineSource, what: str) -> int:
    text = _need(lines, what)
    try:
        value = int(text)
    except ValueError:
        raise ParseError(
            lines.path, lines.lineno, f"{what}: expected an integer, got {text!r}"
        ) from None
    if value < 0:
        raise ParseError(lines.path, lines.lineno, f"{what}: negative count {value}")
    return value


def _check_fields(path: Path, first_line: int, block: list[bytes], n_columns: int) -> np.ndarray:
    """Slow path: every line checked; the values, or the error naming the first bad line."""
    values = np.empty((len(block), n_columns), dtype=np.float64)
    for k, raw in enumerate(block):
        line = first_line + k
        tokens = raw.split()
        problem: str | None = None
        if len(tokens) != n_columns:
            problem = f"{len(tokens)} fields, the ENTRIES header has {n_columns}"
        else:
            try:
                if any(b"_" in t for t in tokens):
                    raise ValueError("underscore")
                values[k] = [float(t) for t in tokens]
            except ValueError:
                bad = next(t for t in tokens if not _is_number(t))
                problem = f"field {bad.decode('utf-8', 'replace')!r} is not a number"
        if problem is not None:
            raise ParseError(path, line, problem)
    return values


def _is_number(token: bytes) -> bool:
    if b"_" in token:
        return False
    try:
        float(token)
    except ValueError:
        return False
    return True


#: How pandas' C parser reads the table lines (in _parse_block and _parse_joined alike).
_READ_CSV = {
    "sep": r"\s+",
    "header": None,
    "dtype": np.float64,
    "engine": "c",
    "skip_blank_lines": False,
    "low_memory": False,  # a few MB at a time already: no second split and concatenation
}
#: The quicker way of the same parser that _parse_joined tries first: fields split at each
#: space (LAMMPS writes one after every field, the last one too: an empty last field). A run
#: of spaces or a leading space makes an empty field, a tab stays in its field (which then
#: fails), and a row that begins with more fields than the first fails; an empty field is
#: NaN, which is the only NaN where no token can be one of pandas' NA words (all of which
#: hold an "n" or an "N"): a run it does not give a table of numbers for is read the other way.
_READ_SPACES = {**_READ_CSV, "sep": " "}


def _parse_block(
    path: Path, first_line: int, block: list[bytes], columns: list[str]
) -> pd.DataFrame:
    """The numbers of one frame as a float64 DataFrame with ``columns``."""
    n_columns = len(columns)
    if not block:
        return pd.DataFrame(np.empty((0, n_columns), dtype=np.float64), columns=columns)
    try:
        table = pd.read_csv(io.BytesIO(b"".join(block)), **_READ_CSV)
    except (ValueError, pd.errors.EmptyDataError):
        table = None
    if (
        table is None
        or table.shape != (len(block), n_columns)
        or np.isnan(table.to_numpy(dtype=np.float64, copy=False)).any()
    ):
        # a short or long line, a blank line, a word, or a NaN that may be a missing field
        values = _check_fields(path, first_line, block, n_columns)
        return pd.DataFrame(values, columns=columns, copy=False)
    table.columns = columns
    return table


_Box = tuple[tuple[float, ...], ...]


def _read_header(
    lines: _LineSource, count_item: str, table_item: str
) -> tuple[int, int, _Box, list[str]] | None:
    """The ``ITEM:`` lines of the next frame: (time step, count, box, column names), or
    ``None`` at the end of the file (blank lines between frames are skipped)."""
    path = lines.path
    while True:
        raw = lines.one()
        if not raw:
            return None
        head = _text(raw)
        if head:
            break
    if head != "ITEM: TIMESTEP":
        if not raw.endswith(b"\n"):
            raise _Truncated(lines.lineno, "cut-off ITEM line")
        raise ParseError(path, lines.lineno, f"expected 'ITEM: TIMESTEP', got {head[:60]!r}")
    timestep = _int_line(lines, "time step")
    count: int | None = None
    box: list[tuple[float, ...]] = []
    while True:
        item = _need(lines, "an ITEM line")
        if item == f"ITEM: {count_item}":
            count = _int_line(lines, count_item.lower())
        elif item.startswith("ITEM: BOX BOUNDS"):
            for _ in range(3):
                bounds = _need(lines, "box bounds")
                try:
                    box.append(tuple(float(v) for v in bounds.split()))
                except ValueError:
                    raise ParseError(
                        path, lines.lineno, f"box bounds: not numbers: {bounds!r}"
                    ) from None
        elif item in ("ITEM: UNITS", "ITEM: TIME"):
            _need(lines, item.removeprefix("ITEM: ").lower())
        elif item.startswith(f"ITEM: {table_item}"):
            break
        else:
            raise ParseError(
                path,
                lines.lineno,
                f"expected 'ITEM: {count_item}', 'ITEM: BOX BOUNDS' or "
                f"'ITEM: {table_item} ...', got {item[:60]!r}",
            )
    columns = item.removeprefix(f"ITEM: {table_item}").split()
    if count is None:
        raise ParseError(path, lines.lineno, f"no 'ITEM: {count_item}' before this table")
    if not columns:
        raise ParseError(path, lines.lineno, f"'ITEM: {table_item}' names no columns")
    return timestep, count, tuple(box), columns


def _read_block(lines: _LineSource, count: int, table_item: str) -> list[bytes]:
    """The ``count`` lines of a frame's table, all complete (else the frame is truncated)."""
    block = lines.many(count)
    if len(block) < count:
        raise _Truncated(lines.lineno, f"{len(block)} of {count} {table_item.lower()} lines")
    if block and not block[-1].endswith(b"\n"):
        # a last line without its line end: the number in it may be cut
        raise _Truncated(lines.lineno, "last line has no line end (cut off)")
    return block


def _finish(frame: pd.DataFrame, box: _Box, table_item: str) -> pd.DataFrame:
    """Integer per-atom columns as int64, and the box in ``attrs``."""
    if table_item == "ATOMS":
        for name in frame.columns:
            if name in INTEGER_ATOM_COLUMNS:
                frame[name] = frame[name].to_numpy().astype(np.int64)
    frame.attrs["box"] = box
    return frame


def _frames(
    path: str | Path, count_item: str, table_item: str, *, by_line: bool = False
) -> Iterator[DumpFrame]:
    """The frames of ``path``, read in chunks, or a line and a frame at a time (``by_line``:
    the reference the chunked reading is tested against; the same frames, errors, warnings)."""
    path = Path(path)
    handle = _open(path)
    with handle:
        try:
            if by_line:
                yield from _frames_by_line(_Lines(path, handle), count_item, table_item)
            else:
                yield from _frames_chunked(path, handle, count_item, table_item)
        except _Truncated as cut:
            warnings.warn(
                f"{path}:{cut.line}: dropped a truncated last frame ({cut.problem})",
                TruncatedDumpWarning,
                stacklevel=3,
            )


def _frames_by_line(lines: _Lines, count_item: str, table_item: str) -> Iterator[DumpFrame]:
    """The exact rules: one frame at a time, its lines parsed by :func:`_parse_block`."""
    while (header := _read_header(lines, count_item, table_item)) is not None:
        timestep, count, box, columns = header
        first = lines.lineno + 1
        block = _read_block(lines, count, table_item)
        frame = _parse_block(lines.path, first, block, _unique(columns))
        yield DumpFrame(timestep, _finish(frame, box, table_item))


def _replay(path: Path, skip: int, count_item: str, table_item: str) -> Iterator[DumpFrame]:
    """:func:`_frames_by_line` from line ``skip + 1`` on, in a fresh handle: after a read
    error, the frames and the error of reading the file a line at a time from there."""
    with _open(path) as handle:
        lines = _Lines(path, handle)
        while lines.lineno < skip and lines.one():
            pass
        yield from _frames_by_line(lines, count_item, table_item)


class _Columns(NamedTuple):
    names: list[str]  # made unique
    index: pd.Index


class _Pending(NamedTuple):
    """A frame read but not parsed yet."""

    timestep: int
    box: _Box
    columns: _Columns
    first: int  # line number of its first table line
    count: int
    data: bytes | memoryview  # its table lines


def _frames_chunked(
    path: Path, handle: BinaryIO, count_item: str, table_item: str
) -> Iterator[DumpFrame]:
    """The frames, read by :class:`_Chunks`: the ``ITEM:`` lines of each frame by the exact
    rules of :func:`_read_header`, the tables of up to ``_CHUNK_BYTES`` of frames at a time
    by :func:`_parse_runs`. The same frames, errors and warnings as :func:`_frames_by_line`:

    - a ``ParseError`` or truncation in the ``ITEM:`` lines is raised (or the frame dropped)
      after the frames before it are parsed and yielded, as reading a frame at a time would;
    - a read error loses a whole chunk: the frames not yielded yet, then the error, come from
      :func:`_replay`, which reads the file from the first of them on a line at a time. For a
      ``.gz`` that way of reading would stop at the corrupt spot as soon as it reads (ahead)
      into it, so frames and other errors are yielded or raised only once ``_GZ_MARGIN``
      bytes beyond them have been decompressed without error (or the end of the file read).
    """
    src = _Chunks(path, handle)
    gz = path.suffix == ".gz"
    pattern = _header_pattern(count_item, table_item)
    known: dict[tuple[str, ...], _Columns] = {}
    pending: list[_Pending] = []
    size = 0  # bytes of table lines in pending
    restart = 0  # lines before the first pending frame
    while True:
        start = src.lineno
        failure: ParseError | _Truncated | None = None
        try:
            header = src.header(pattern) or _read_header(src, count_item, table_item)
            if header is None:
                break
            timestep, count, box, names = header
            first = src.lineno + 1
            data: bytes | memoryview | None = src.span(count) if count else b""
            if data is None:
                data = b"".join(_read_block(src, count, table_item))
        except _ReadFailure:
            yield from _replay(path, restart if pending else start, count_item, table_item)
            return
        except (ParseError, _Truncated) as exc:
            failure = exc
        if failure is not None:
            if gz:
                try:
                    src.read_ahead(_GZ_MARGIN)
                except _ReadFailure:
                    yield from _replay(path, restart if pending else start, count_item, table_item)
                    return
            yield from _parse_runs(path, pending, table_item)
            raise failure
        key = tuple(names)
        columns = known.get(key)
        if columns is None:
            if len(known) >= 1000:  # a new header in every frame: no point in remembering
                known.clear()
            unique = _unique(names)
            columns = known[key] = _Columns(unique, pd.Index(unique))
        if not pending:
            restart = start
        pending.append(_Pending(timestep, box, columns, first, count, data))
        size += len(data)
        if size >= _CHUNK_BYTES and (not gz or len(src.buf) - src.pos >= _GZ_MARGIN or src.eof):
            yield from _parse_runs(path, pending, table_item)
            pending, size = [], 0
    yield from _parse_runs(path, pending, table_item)


def _parse_runs(path: Path, pending: list[_Pending], table_item: str) -> Iterator[DumpFrame]:
    """The pending frames, a run of consecutive frames with the same columns at a time."""
    i = 0
    while i < len(pending):
        columns = pending[i].columns
        j = i + 1
        while j < len(pending) and pending[j].columns is columns:
            j += 1
        yield from _parse_run(path, pending[i:j], columns, table_item)
        i = j


def _parse_run(
    path: Path, run: list[_Pending], columns: _Columns, table_item: str
) -> Iterator[DumpFrame]:
    """The frames of ``run``: their table lines in one :func:`pandas.read_csv` call, cut into
    frames; a frame with a NaN in it, or every frame if that call does not give a row of
    numbers per line, by :func:`_parse_block`."""
    table, has_nan = _parse_joined(run, len(columns.names))
    offset = 0
    for p in run:
        end = offset + p.count
        if table is None or not p.count or (has_nan is not None and has_nan[offset:end].any()):
            frame = _parse_block(path, p.first, _split_lines(p.data), columns.names)
        else:
            # a copy: a frame kept does not keep the run's table alive (its values are laid
            # out column by column, as read_csv does); a view of the columns: setting their
            # name does not name those of the other frames
            values = np.array(table[offset:end], order="F")
            frame = pd.DataFrame(values, columns=columns.index.view(), copy=False)
        offset = end
        yield DumpFrame(p.timestep, _finish(frame, p.box, table_item))


def _parse_joined(
    run: list[_Pending], n_columns: int
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The table lines of ``run`` as one ``(lines, n_columns)`` float64 array, and which of
    its rows have a NaN (``None``: none has); ``(None, None)`` unless every line, and no more,
    gave a row of ``n_columns`` fields.

    The rows without a NaN are then lines of ``n_columns`` numbers, which :func:`_parse_block`
    (the same parser call, which converts each field on its own) takes as they are: the same
    values. A quote or a carriage return (which would let rows and lines differ) or a NUL
    leaves the whole run to :func:`_parse_block`."""
    total = sum(p.count for p in run)
    if not total:
        return None, None
    joined = b"".join([p.data for p in run])
    if b'"' in joined or b"\r" in joined or b"\0" in joined:
        return None, None
    values = _read_spaces(joined, total, n_columns)
    if values is not None:
        return values, None
    try:
        table = pd.read_csv(io.BytesIO(joined), **_READ_CSV)
    except Exception:  # whatever the parser objects to, _parse_block decides frame by frame
        return None, None
    if table.shape != (total, n_columns):
        return None, None
    values = table.to_numpy(dtype=np.float64, copy=False)
    nan = np.isnan(values)
    return values, (nan.any(axis=1) if nan.any() else None)


def _read_spaces(joined: bytes, total: int, n_columns: int) -> np.ndarray | None:
    """``joined`` read by ``_READ_SPACES`` as a ``(total, n_columns)`` array without a NaN,
    or ``None``. Where it gives one, each line had its ``n_columns`` numbers one space apart
    (and maybe a space after the last one): the fields of ``_READ_CSV``, and the same values
    (the same converter)."""
    if b"n" in joined or b"N" in joined:
        return None  # nan, inf, a NA word: an empty field could not be told from them
    try:
        table = pd.read_csv(io.BytesIO(joined), **_READ_SPACES)
    except Exception:  # a tab, a word, a long row: the other way decides
        return None
    values = table.to_numpy(dtype=np.float64, copy=False)
    if values.shape == (total, n_columns + 1) and np.isnan(values[:, -1]).all():
        values = values[:, :-1]  # the empty field after the last space
    if values.shape != (total, n_columns) or np.isnan(values.min()):
        return None
    return values


def _split_lines(data: bytes | memoryview) -> list[bytes]:
    """Complete lines, each with its line end."""
    parts = bytes(data).split(b"\n")
    parts.pop()  # after the last line end
    return [part + b"\n" for part in parts]


def _unique(columns: list[str]) -> list[str]:
    unique: list[str] = []
    for name in columns:
        candidate, k = name, 0
        while candidate in unique:
            k += 1
            candidate = f"{name}.{k}"
        unique.append(candidate)
    return unique


def read_dump_local(path: str | Path) -> Iterator[DumpFrame]:
    """Iterate over the frames of a ``dump local`` file (``.gz`` read transparently).

    Yields ``DumpFrame(timestep, data)`` tuples, one frame at a time. ``data`` has the
    columns named by the frame's ``ITEM: ENTRIES`` header (float64; a repeated name gets
    ``.1``, ``.2``), one row per entry in file order; a frame with 0 entries gives an empty
    DataFrame with those columns.

    Raises
    ------
    ParseError
        A malformed frame before the end of the file (file and 1-based line), a missing
        file, or a corrupt ``.gz``.

    Warns
    -----
    TruncatedDumpWarning
        The file ends inside a frame; that frame is dropped.
    """
    return _frames(path, "NUMBER OF ENTRIES", "ENTRIES")


def read_dump(path: str | Path) -> Iterator[DumpFrame]:
    """Iterate over the frames of a per-atom ``dump custom``/``atom`` file.

    The same as :func:`read_dump_local` for ``ITEM: NUMBER OF ATOMS`` and
    ``ITEM: ATOMS id type x ...``: the atom count may change between frames, rows keep the
    file's order (not sorted by id), and ``id``, ``type``, ``mol`` are int64.
    """
    return _frames(path, "NUMBER OF ATOMS", "ATOMS")
