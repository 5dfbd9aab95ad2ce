"""Read LIGGGHTS logs and screen files: thermo rows and ``CGSCALE`` marker lines.

A thermo block starts at a header line (the line of column names that a numeric row of the
same width follows, ``Step Atoms ke ...`` for ``thermo_style custom step atoms c_ke``) and ends
at ``Loop time of``. One block is printed per ``run`` command, so the block index is the run
index. Everything between blocks (echoed commands, ``print`` output, warnings, timing
summaries) is skipped.

Failure modes seen with LIGGGHTS 3.8 that shape the rules here:

- a run killed mid-write leaves a cut-off last line: it is dropped with a
  :class:`TruncatedLineWarning`;
- ``ERROR ...`` ends the useful output: reading stops there, keeping the rows before it;
- the first row of each run repeats the step of the previous run's last row, and its mesh
  forces are doubled (the wall forces are accumulated twice at run setup). That row is kept
  and flagged ``boundary = True`` so that analyses can drop it with ``df[~df.boundary]``.
"""

from __future__ import annotations

import gzip
import io
import re
import warnings
import zlib
from array import array
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, TextIO

import numpy as np
import pandas as pd

from cgscale.parse.errors import ParseError, TruncatedLineWarning

RUN_COLUMN = "run"
BOUNDARY_COLUMN = "boundary"
MARKER_PREFIX = "CGSCALE"


@dataclass(frozen=True)
class Marker:
    """One ``CGSCALE <event> key=value ...`` line printed by a deck.

    ``event`` is ``""`` when the first word after ``CGSCALE`` is already a ``key=value`` pair;
    ``text`` is the whole line without the ``CGSCALE`` prefix; ``line`` is 1-based.
    """

    event: str
    fields: dict[str, str]
    line: int
    text: str = ""


# Rows start:end of a table given by its columns (``columns[j]`` is column j, a 1-D array).
_Part = tuple[Sequence[np.ndarray], int, int]


class _Block:
    """The rows of one thermo block, in order: tables of rows parsed together (``parts``),
    then rows parsed one by one (``data``)."""

    __slots__ = ("columns", "data", "n_rows", "parts")

    def __init__(self, columns: tuple[str, ...]) -> None:
        self.columns = columns
        self.parts: list[_Part] = []
        self.data = array("d")
        self.n_rows = 0

    def add(self, values: list[float]) -> None:
        self.data.extend(values)
        self.n_rows += 1

    def add_table(self, columns: Sequence[np.ndarray], start: int, end: int) -> None:
        """Rows ``start:end`` of the table of these columns (which the block keeps)."""
        self._flush()
        self.parts.append((columns, start, end))
        self.n_rows += end - start

    def _flush(self) -> None:
        if self.data:
            values = np.frombuffer(self.data, dtype=np.float64).reshape(-1, len(self.columns))
            self.parts.append((values.T, 0, len(values)))
            self.data = array("d")

    def take_parts(self) -> list[_Part]:
        """The rows, handed over (the block keeps none)."""
        self._flush()
        parts, self.parts = self.parts, []
        return parts


def _open_text(path: Path) -> TextIO:
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace")
    return path.open("r", encoding="utf-8", errors="replace")


def _open_checked(path: Path) -> TextIO:
    try:
        return _open_text(path)
    except FileNotFoundError:
        raise ParseError(path, None, "file not found") from None
    except OSError as exc:
        raise ParseError(path, None, f"cannot open: {exc.strerror or exc}") from exc


# what reading a text file can raise besides a bug: a bad disk, a damaged .gz
_READ_ERRORS = (OSError, EOFError, zlib.error)


def _lines(path: str | Path) -> Iterator[tuple[int, str]]:
    """Yield ``(1-based line number, raw line)``; read and decompression errors become
    :class:`ParseError` naming the file."""
    path = Path(path)
    fh = _open_checked(path)
    with fh:
        lineno = 0
        while True:
            try:
                raw = fh.readline()
            except _READ_ERRORS as exc:
                kind = "corrupt gzip file" if path.suffix == ".gz" else "read error"
                raise ParseError(path, None, f"{kind} after line {lineno}: {exc}") from exc
            if not raw:
                return
            lineno += 1
            yield lineno, raw


def _floats(tokens: list[str]) -> list[float] | None:
    """All tokens as floats (``nan``, ``-nan``, ``inf`` allowed), or ``None``."""
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        return None
    # float() accepts "1_000"; LIGGGHTS never prints that, so it is not a number here
    if any("_" in t for t in tokens):
        return None
    return values


def _all_floats(line: str, tokens: list[str]) -> bool:
    """``_floats(tokens) is not None`` for the tokens of ``line``, quicker."""
    if "_" in line:
        return False
    try:
        list(map(float, tokens))
    except ValueError:
        return False
    return True


def _is_number(token: str) -> bool:
    if "_" in token:
        return False
    try:
        float(token)
    except ValueError:
        return False
    return True


def _header(line: str | None) -> list[str] | None:
    """The column names on ``line`` if it can be a header: no token is a number."""
    if line is None:
        return None
    tokens = line.split()
    return None if any(_is_number(t) for t in tokens) else tokens


def _looks_like_row(tokens: list[str], n_columns: int) -> bool:
    """A line inside a block that was meant as a thermo row (as opposed to a warning)."""
    if _is_number(tokens[0]):
        return True
    numeric = sum(_is_number(t) for t in tokens)
    return len(tokens) == n_columns and 2 * numeric >= len(tokens)


def _unique_columns(header: list[str]) -> tuple[str, ...]:
    """Header names, made unique and kept apart from the ``run``/``boundary`` columns."""
    seen: set[str] = set()
    out: list[str] = []
    for name in header:
        base = f"thermo_{name}" if name in (RUN_COLUMN, BOUNDARY_COLUMN) else name
        candidate, k = base, 0
        while candidate in seen:
            k += 1
            candidate = f"{base}.{k}"
        seen.add(candidate)
        out.append(candidate)
    return tuple(out)


def _row_problem(tokens: list[str], n_columns: int, complete: bool) -> str:
    if len(tokens) != n_columns:
        return f"thermo row has {len(tokens)} fields, the header has {n_columns}"
    bad = next((t for t in tokens if not _is_number(t)), None)
    if bad is not None:
        return f"thermo row field {bad!r} is not a number"
    if not complete:
        return "thermo row has no line end (cut off)"
    return "malformed thermo row"


# First characters (after leading whitespace) of lines that can be neither a number
# (float() takes ASCII digits, signs, ".", inf/nan, and non-ASCII decimal digits) nor ERROR.
_PLAIN_START = frozenset(map(chr, range(128))) - frozenset("0123456789+-.iInNE")
_DIGITS = frozenset("0123456789")
# bytes per read: the memory of the scan beyond the result
_CHUNK_BYTES = 1 << 22

# The byte patterns by which :meth:`_Scan.fast` skips, without looking at them one by one in
# Python, the lines whose meaning their first byte (after spaces and tabs) already gives:
# - outside a block, a line is plain text (the next header candidate, nothing more) unless it
#   starts with what may start a number or ERROR, or with other whitespace or a non-ASCII
#   byte (what str.strip would remove, or a non-ASCII digit): those are looked at in Python;
# - inside a block, a line that starts with an ASCII digit is taken for a row (the parser
#   checks it, and the exact rules decide if it objects); the others are looked at in Python.
_MAYBE_NUMBER = rb"0-9+\-.iInNE\x0b\x0c\x1c-\x1f\x80-\xff"
_MAYBE_AT = re.compile(rb"[ \t]*+[" + _MAYBE_NUMBER + rb"]")
_NEXT_MAYBE = re.compile(rb"\n[ \t]*+[" + _MAYBE_NUMBER + rb"]")
_ROW_AT = re.compile(rb"[ \t]*+[0-9]")
_NEXT_NOT_ROW = re.compile(rb"\n[ \t]*+[^0-9 \t]")

# What rows may hold for pandas' C reader to take them: on these bytes it splits fields where
# str.split does and, for a field it reads as a number other than NaN, gives what float()
# gives (pandas >= 3.1 converts with fast_float, correctly rounded; before, "round_trip"
# asks for Python's own conversion). Rows with a NaN are read again by float() (``-nan``,
# ``NA``); any other byte (``1_000``, ``True``, a quote, a word) leaves the chunk to the
# exact rules.
_NUMBER_BYTES = b"0123456789 \t\n.+-eE"
_NAN_INF_BYTES = b"nNaAiIfF"
_PANDAS_VERSION = tuple(map(int, re.findall(r"\d+", pd.__version__)[:2]))
_READ_CSV: dict[str, object] = {
    "header": None,
    "dtype": np.float64,
    "engine": "c",
    "skip_blank_lines": False,
    "low_memory": False,  # a chunk at a time already: no second split and concatenation
    **({} if _PANDAS_VERSION >= (3, 1) else {"float_precision": "round_trip"}),
}
# Fields split at runs of spaces, the quicker of pandas' two ways, tried first: a field with a
# tab in it, or a row with more fields than the first one, fails and the rows are read the
# other way (at any whitespace). Only an empty field is NaN here (the space LIGGGHTS writes
# after the last value gives an empty last field; "nan" fails), so that a row with a NaN is
# always read the other way.
_READ_SPACES = {
    **_READ_CSV,
    "sep": " ",
    "skipinitialspace": True,
    "keep_default_na": False,
    "na_values": [""],
}
_READ_WHITESPACE = {**_READ_CSV, "sep": r"\s+"}


def _read_table(data: bytes, n_rows: int, n_columns: int) -> list[np.ndarray] | None:
    """The numbers of ``data`` by pandas' C reader as ``n_columns`` columns of ``n_rows``
    values (NaN where pandas sees one; pandas' own arrays, not to be changed), or ``None``
    if its fields do not make that table."""
    try:
        table = pd.read_csv(io.BytesIO(data), **_READ_SPACES)
    except ValueError:
        table = None
    if table is not None and table.shape[0] == n_rows:
        columns = _columns(table)
        if len(columns) == n_columns + 1 and np.isnan(columns[-1]).all():
            columns.pop()  # the empty field after a trailing space
        if len(columns) == n_columns:
            if not (n_rows and _has_nan(columns)):
                return columns
            if np.isnan(np.column_stack(columns)).all(axis=1).any():
                return None  # a blank line, which is no row either way
    try:
        table = pd.read_csv(io.BytesIO(data), **_READ_WHITESPACE)
    except ValueError:  # a word, a wrong width: the exact rules say what is wrong
        return None
    return _columns(table) if table.shape == (n_rows, n_columns) else None


def _columns(table: pd.DataFrame) -> list[np.ndarray]:
    """The columns of ``table`` as they are (no copy: pandas keeps each one apart)."""
    return [column.to_numpy(dtype=np.float64, copy=False) for _, column in table.items()]


def _has_nan(columns: list[np.ndarray]) -> bool:
    return any(np.isnan(column.min()) for column in columns)


def _parse_rows(data: bytes, n_rows: int, n_columns: int) -> list[np.ndarray] | None:
    """``data`` (``n_rows`` lines, each with its line end) as ``n_columns`` float64 columns
    of ``n_rows`` values if every line is a complete thermo row of that width, else ``None``.

    ``data`` is made of the bytes of :func:`_clean`, on which the values of pandas' C reader
    are those of ``float()`` on each field; rows with a NaN are converted again by ``float()``.
    """
    columns = _read_table(data, n_rows, n_columns)
    if columns is None:
        return None
    if n_rows and _has_nan(columns):
        # a NaN is "nan", "-nan" (whose sign float() keeps), "NA", a missing field ...
        values = np.column_stack(columns)
        ends = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == 0x0A)
        for k in np.flatnonzero(np.isnan(values).any(axis=1)):
            start = int(ends[k - 1]) + 1 if k else 0
            exact = _floats(data[start : int(ends[k])].decode("ascii").split())
            if exact is None or len(exact) != n_columns:
                return None
            values[k] = exact
        columns = list(values.T)
    return columns


def _clean(data: bytes) -> bool:
    """Whether ``data`` holds only the bytes of numbers (``_NUMBER_BYTES``, ``nan``, ``inf``)."""
    rest = data.translate(None, _NUMBER_BYTES)
    return not rest or not rest.translate(None, _NAN_INF_BYTES)


def _row_bytes(raw: bytes, line: str) -> bytes | None:
    """A row line for :func:`_parse_rows`: as it is, or its fields one space apart if it
    holds other whitespace (which pandas would not split at); ``None`` if its fields are
    not made of the bytes of numbers (see :func:`_clean`)."""
    if _clean(raw):
        return raw
    fields = (" ".join(line.split()) + " \n").encode("utf-8")
    return fields if _clean(fields) else None


class _Rows:
    """Row lines of one width, gathered for one :func:`_parse_rows` call."""

    __slots__ = ("count", "pieces")

    def __init__(self) -> None:
        self.pieces: list[bytes] = []
        self.count = 0

    def add(self, piece: bytes, count: int) -> None:
        self.pieces.append(piece)
        self.count += count


def _last_text(buf: bytes, lo: int, hi: int) -> str | None:
    """The last non-blank line of ``buf[lo:hi]`` (whole lines), stripped, or ``None``."""
    end = hi - 1  # the line end of the last line
    while end >= lo:
        k = buf.rfind(b"\n", lo, end)
        start = lo if k < 0 else k + 1
        raw = buf[start:end]
        if raw.strip():
            text = raw.decode("utf-8", errors="replace").strip()
            if text:
                return text
        end = start - 1
    return None


class _Scan:
    """The state of reading one file: advanced a line at a time by :meth:`feed` (the rules
    of the module docstring, exactly) or a chunk of lines at a time by :meth:`fast`."""

    def __init__(self, path: str | Path) -> None:
        self.path = path
        self.blocks: list[_Block] = []
        self.block: _Block | None = None
        # the last non-blank line outside a block (the header candidate), stripped
        self.header_line: str | None = None
        # a malformed row: fine only at the end of the file or right before ERROR
        self.pending: tuple[int, str] | None = None
        self.lineno = 0  # the last line fed
        # header line -> (its header, the block columns): the same header starts every run
        self._headers: dict[str | None, tuple[list[str], tuple[str, ...]]] = {}

    def _header_of(self, line: str | None) -> tuple[list[str] | None, tuple[str, ...]]:
        """``_header(line)`` and the columns of a block under it."""
        entry = self._headers.get(line)
        if entry is None:
            header = _header(line)
            if header is None:
                return None, ()
            if len(self._headers) >= 1000:  # not a LIGGGHTS log: no point in remembering
                self._headers.clear()
            entry = self._headers[line] = (header, _unique_columns(header))
        return entry

    def feed(self, lineno: int, raw: str) -> bool:
        """One raw line; False when reading stops (an ``ERROR`` line)."""
        self.lineno = lineno
        complete = raw.endswith("\n")
        line = raw.strip()
        if not line:
            return True
        if self.pending is not None:
            if line.startswith("ERROR"):
                return False  # an abort right after a cut-off row: same as the end of the file
            raise ParseError(self.path, self.pending[0], self.pending[1])
        if line.startswith("ERROR"):
            return False
        tokens = line.split()
        block = self.block
        if block is None:
            header = _header(self.header_line)
            values = _floats(tokens) if complete else None
            if header is not None and values is not None and len(values) == len(header):
                block = self.block = _Block(_unique_columns(header))
                self.blocks.append(block)
                block.add(values)
            elif header is not None and header[0].lower() == "step" and _is_number(tokens[0]):
                # the first row of a block is already malformed
                block = self.block = _Block(_unique_columns(header))
                self.blocks.append(block)
                self.pending = (lineno, _row_problem(tokens, len(header), complete))
            self.header_line = line
            return True
        if line.startswith("Loop time of"):
            self.block = None
            self.header_line = None
            return True
        n_columns = len(block.columns)
        values = _floats(tokens) if complete else None
        if values is not None and len(values) == n_columns:
            block.add(values)
        elif _looks_like_row(tokens, n_columns):
            self.pending = (lineno, _row_problem(tokens, n_columns, complete))
        # else: a text line inside a run (a WARNING, for instance): skipped
        return True

    def fast(self, buf: bytes, *, optimistic: bool = True) -> int | None:
        """Complete lines (``buf`` ends with a line end; no carriage returns) the way
        :meth:`feed` would take them: their number; or, if one of them is not plain
        (``ERROR``, a malformed row), nothing at all: ``None``, and the state is unchanged
        for :meth:`feed` to take the same lines one by one.

        The lines whose first byte decides what they are (see ``_MAYBE_AT``) are passed
        over by regular expressions and the rows are converted at the end by one call of
        :func:`_parse_rows` per table width, which also checks them. ``optimistic`` takes
        the lines of a block up to its ``Loop time of`` line for rows in one go if they are
        made of the bytes of numbers (see :func:`_clean`); if the parser then objects (an
        empty line, a line of dashes), the lines are taken again without that shortcut.
        """
        if self.pending is not None:
            return None
        block = self.block
        header_line = self.header_line
        new_blocks: list[_Block] = []
        rows_by_width: dict[int, _Rows] = {}
        # (block, width, first, end): block's rows are the rows first:end of that width
        segments: list[tuple[_Block, int, int, int]] = []
        n_columns = 0
        rows = _Rows()
        first = 0
        if block is not None:
            n_columns = len(block.columns)
            rows = rows_by_width.setdefault(n_columns, _Rows())
        plain, digits = _PLAIN_START, _DIGITS
        n = len(buf)
        n_lines = 0
        p = 0  # the start of the next line
        while p < n:
            if block is not None:
                # inside a block, up to its "Loop time of" line
                if _ROW_AT.match(buf, p):
                    if optimistic:
                        # the lines up to the block's end, rows if made of numbers; a chunk
                        # inside a big block is all rows, which one look at it tells
                        whole = p == 0 and _clean(buf)
                        k = -1 if whole else buf.find(b"\nLoop time of", p)
                        q = n if k < 0 else k + 1
                        piece = buf[p:q]
                        # (a whole chunk that is not all numbers needs no second look)
                        if whole or (not (p == 0 and k < 0) and _clean(piece)):
                            count = piece.count(b"\n")
                            rows.add(piece, count)
                            n_lines += count
                            p = q
                            continue
                    m = _NEXT_NOT_ROW.search(buf, p)
                    q = n if m is None else m.start() + 1
                    piece = buf[p:q]
                    if not _clean(piece):
                        return None  # a line that starts with a digit and is not a row
                    count = piece.count(b"\n")
                    rows.add(piece, count)
                    n_lines += count
                    p = q
                    continue
                e = buf.index(b"\n", p) + 1
                raw = buf[p:e]
                line = raw.decode("utf-8", errors="replace").strip()
                p = e
                n_lines += 1
                c = line[:1]
                if not c:
                    continue
                if c in digits:
                    piece = _row_bytes(raw, line)
                    if piece is None:
                        return None
                    rows.add(piece, 1)
                elif line.startswith("Loop time of"):
                    segments.append((block, n_columns, first, rows.count))
                    block = None
                    header_line = None
                elif line.startswith("ERROR"):
                    return None
                else:
                    tokens = line.split()
                    values = _floats(tokens)
                    if values is not None and len(values) == n_columns:
                        piece = _row_bytes(raw, line)
                        if piece is None:
                            return None
                        rows.add(piece, 1)
                    elif _looks_like_row(tokens, n_columns):
                        return None
                continue
            # outside a block: plain text up to the next line that may start with a number
            if not _MAYBE_AT.match(buf, p):
                m = _NEXT_MAYBE.search(buf, p)
                q = n if m is None else m.start() + 1
                text = _last_text(buf, p, q)
                if text is not None:
                    header_line = text
                n_lines += buf.count(b"\n", p, q)
                p = q
                if p == n:
                    break
            e = buf.index(b"\n", p) + 1
            raw = buf[p:e]
            line = raw.decode("utf-8", errors="replace").strip()
            p = e
            n_lines += 1
            c = line[:1]
            if not c:
                continue
            if c in plain or (c in "iInN" and line[:3].lower() not in ("inf", "nan")):
                header_line = line
                continue
            if c == "E":
                if line.startswith("ERROR"):
                    return None
                header_line = line
                continue
            # the line may start with a number: the rules of feed, in a cheaper order
            header, columns = self._header_of(header_line)
            header_line = line
            if header is None:
                continue
            tokens = line.split()
            if len(tokens) == len(header) and _all_floats(line, tokens):
                block = _Block(columns)
                new_blocks.append(block)
                n_columns = len(header)
                rows = rows_by_width.setdefault(n_columns, _Rows())
                first = rows.count
                piece = _row_bytes(raw, line)
                if piece is None:
                    return None
                rows.add(piece, 1)
            elif header[0].lower() == "step" and _is_number(tokens[0]):
                return None
        if block is not None:
            segments.append((block, n_columns, first, rows.count))
        tables: dict[int, list[np.ndarray]] = {}
        for width, found in rows_by_width.items():
            if found.count:
                table = _parse_rows(b"".join(found.pieces), found.count, width)
                if table is None:
                    return self.fast(buf, optimistic=False) if optimistic else None
                tables[width] = table
        self.blocks.extend(new_blocks)
        for owner, width, start, end in segments:
            if end > start:
                owner.add_table(tables[width], start, end)
        self.block = block
        self.header_line = header_line
        return n_lines


def _scan_lines(path: str | Path) -> _Scan:
    """The scan one line at a time (``readline``), the reference for :func:`_scan_chunks`."""
    scan = _Scan(path)
    for lineno, raw in _lines(path):
        if not scan.feed(lineno, raw):
            break
    return scan


def _check_readable(path: Path, n_lines: int) -> None:
    """Raise the :class:`ParseError` of :func:`_lines` if it cannot read ``n_lines`` lines.

    A chunk read asks the decompressor for more data at a time than ``readline`` does, so a
    damaged ``.gz`` can let a chunk through up to a line that ``readline`` would not reach:
    there, the reading error comes first.
    """
    for lineno, _ in _lines(path):
        if lineno >= n_lines:
            return


def _open_binary(path: Path) -> BinaryIO:
    try:
        if path.suffix == ".gz":
            return gzip.open(path, "rb")  # type: ignore[return-value]
        return path.open("rb")
    except FileNotFoundError:
        raise ParseError(path, None, "file not found") from None
    except OSError as exc:
        raise ParseError(path, None, f"cannot open: {exc.strerror or exc}") from exc


def _universal(data: bytes) -> bytes:
    """Line ends as text mode reads them (``\\r\\n`` and ``\\r`` become ``\\n``)."""
    if b"\r" in data:
        return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    return data


def _scan_chunks(path: str | Path) -> _Scan:
    """The scan, reading the file a chunk of bytes at a time: the same result as
    :func:`_scan_lines` (which it falls back to on a reading error, to fail the same way).

    Lines are split at ``\\n`` after the line ends of text mode (universal newlines) are
    applied, so they and their numbers are those of ``readline``; each chunk of whole lines
    goes to :meth:`_Scan.fast`, or to :meth:`_Scan.feed` a line at a time if that declines.
    """
    file = Path(path)
    gz = file.suffix == ".gz"
    scan = _Scan(path)
    lineno = 0  # lines taken so far
    carry: list[bytes] = []  # the start of a line that goes on in the next chunk

    def take(chunk: bytes) -> bool:
        """Whole lines; False if reading stops there (an ERROR line)."""
        nonlocal lineno
        taken = scan.fast(chunk)
        if taken is None:
            lines = chunk.decode("utf-8", errors="replace").split("\n")
            lines.pop()  # after the last line end
            try:
                stopped = not all(
                    scan.feed(k, line + "\n") for k, line in enumerate(lines, lineno + 1)
                )
            except ParseError:
                if gz:
                    _check_readable(file, scan.lineno)
                raise
            if stopped:  # at an ERROR line
                if gz:
                    _check_readable(file, scan.lineno)
                return False
            taken = len(lines)
        lineno += taken
        return True

    with _open_binary(file) as fh:
        while True:
            try:
                data = fh.read(_CHUNK_BYTES)
            except _READ_ERRORS:
                break
            if not data:
                rest = _universal(b"".join(carry))
                cut = rest.rfind(b"\n") + 1
                if cut and not take(rest[:cut]):
                    return scan
                if rest[cut:]:  # the last line has no line end
                    scan.feed(lineno + 1, rest[cut:].decode("utf-8", errors="replace"))
                return scan
            if b"\n" not in data and b"\r" not in data:
                carry.append(data)
                continue
            text = b"".join([*carry, data]) if carry else data
            # a carriage return at the end may be the first half of a \r\n
            held = text[-1:] if text.endswith(b"\r") else b""
            text = _universal(text[: len(text) - len(held)])
            cut = text.rfind(b"\n") + 1
            carry = [text[cut:], held] if cut else [text, held]
            if cut and not take(text[:cut]):
                return scan
    return _scan_lines(path)


def _scan(path: str | Path) -> list[_Block]:
    scan = _scan_chunks(path)
    pending = scan.pending
    if pending is not None:
        warnings.warn(
            f"{path}:{pending[0]}: dropped a cut-off last line ({pending[1]})",
            TruncatedLineWarning,
            stacklevel=3,
        )
    return scan.blocks


def _empty_frame() -> pd.DataFrame:
    return pd.DataFrame(
        {RUN_COLUMN: pd.Series(dtype="int64"), BOUNDARY_COLUMN: pd.Series(dtype="bool")}
    )


def _frame(blocks: list[_Block]) -> pd.DataFrame:
    """The table of :func:`read_log` from its blocks (which it empties): what ``pd.concat``
    of one frame per non-empty block gives, without building those frames."""
    filled = [(k, block) for k, block in enumerate(blocks) if block.n_rows]
    if not filled:
        return _empty_frame()
    names: dict[str, int] = {}  # column -> position, in order of first appearance
    for columns in dict.fromkeys(block.columns for _, block in filled):
        for name in columns:
            names.setdefault(name, len(names))
    n_rows = sum(block.n_rows for _, block in filled)
    same = all(block.columns == filled[0][1].columns for _, block in filled)
    # one row per column, so that each column of the frame is contiguous
    shape = (len(names), n_rows)
    table = np.empty(shape) if same else np.full(shape, np.nan)
    counts = [block.n_rows for _, block in filled]
    ks = np.array([k for k, _ in filled], dtype=np.int64)
    run = np.repeat(ks, counts)
    boundary = np.zeros(n_rows, dtype=bool)
    boundary[np.cumsum([0, *counts[:-1]])] = ks > 0
    start = 0
    i = 0
    while i < len(filled):
        # the rows of consecutive blocks with the same columns are copied together, a column
        # at a time, adjacent rows of one table (blocks read in one chunk) in one piece
        columns = filled[i][1].columns
        rows = [names[name] for name in columns]
        pieces: list[_Part] = []
        n_batch = 0
        while i < len(filled) and filled[i][1].columns == columns:
            block = filled[i][1]
            for part in block.take_parts():
                if pieces and pieces[-1][0] is part[0] and pieces[-1][2] == part[1]:
                    pieces[-1] = (part[0], pieces[-1][1], part[2])
                else:
                    pieces.append(part)
            n_batch += block.n_rows
            i += 1
        for j, row in enumerate(rows):
            target = table[row, start : start + n_batch]
            if len(pieces) == 1:
                source, first, end = pieces[0]
                target[...] = source[j][first:end]
            else:
                np.concatenate([source[j][first:end] for source, first, end in pieces], out=target)
        start += n_batch
    df = pd.DataFrame(table.T, columns=list(names), copy=False)
    df[RUN_COLUMN] = run
    df[BOUNDARY_COLUMN] = boundary
    return df


def read_log(path: str | Path) -> pd.DataFrame:
    """Every thermo row of a LIGGGHTS log or screen file (``.gz`` read transparently).

    Columns are named from the thermo header (``Step``, ``Atoms``, ``ke`` ...; a name that
    repeats gets ``.1``, ``.2``; a thermo column literally called ``run`` or ``boundary``
    becomes ``thermo_run``/``thermo_boundary``), all as float64, plus

    - ``run`` (int): 0-based index of the thermo block, i.e. of the ``run`` command;
    - ``boundary`` (bool): True for the first row of every block after the first. That row
      repeats the step of the previous block's last row, and LIGGGHTS reports mesh (wall)
      forces twice too large on it, so analyses of wall forces should drop it.

    Blocks with different headers (``thermo_style`` changed between runs) are joined on
    their column names; a column missing from a block is NaN there. A file without thermo
    output gives an empty DataFrame with only ``run`` and ``boundary``.

    Raises
    ------
    ParseError
        A malformed thermo row before the end of the file (naming the file and the 1-based
        line), a missing file, or a corrupt ``.gz``.

    Warns
    -----
    TruncatedLineWarning
        The last row was cut off (fewer fields, a partial number, no line end) and dropped.
    """
    return _frame(_scan(path))


def parse_marker(text: str, line: int = 0) -> Marker | None:
    """The marker on one line, or ``None`` if the line is not a ``CGSCALE`` line."""
    tokens = text.split()
    if not tokens or tokens[0] != MARKER_PREFIX:
        return None
    rest = tokens[1:]
    event = ""
    if rest and "=" not in rest[0]:
        event, rest = rest[0], rest[1:]
    fields: dict[str, str] = {}
    for token in rest:
        key, sep, value = token.partition("=")
        if sep and key:
            fields[key] = value
    body = text.strip()[len(MARKER_PREFIX) :].strip()
    return Marker(event=event, fields=fields, line=line, text=body)


def iter_markers(path: str | Path) -> Iterator[Marker]:
    """Every ``CGSCALE <event> key=value ...`` line of a file, in order.

    A marker on a cut-off last line (no line end) is skipped with a
    :class:`TruncatedLineWarning`: its last value may be a partial number.
    """
    for lineno, raw in _lines(path):
        if not raw.startswith(MARKER_PREFIX):
            continue
        marker = parse_marker(raw, lineno)
        if marker is None:
            continue
        if not raw.endswith("\n"):
            warnings.warn(
                f"{path}:{lineno}: skipped a cut-off marker line",
                TruncatedLineWarning,
                stacklevel=2,
            )
            continue
        yield marker
