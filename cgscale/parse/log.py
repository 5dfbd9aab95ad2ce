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
import warnings
import zlib
from array import array
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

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


class _Block:
    """The rows of one thermo block, in order: tables of rows parsed together (``parts``),
    then rows parsed one by one (``data``)."""

    __slots__ = ("columns", "data", "n_rows", "parts")

    def __init__(self, columns: tuple[str, ...]) -> None:
        self.columns = columns
        self.parts: list[np.ndarray] = []
        self.data = array("d")
        self.n_rows = 0

    def add(self, values: list[float]) -> None:
        self.data.extend(values)
        self.n_rows += 1

    def add_table(self, table: np.ndarray) -> None:
        self._flush()
        self.parts.append(table)
        self.n_rows += len(table)

    def _flush(self) -> None:
        if self.data:
            values = np.frombuffer(self.data, dtype=np.float64)
            self.parts.append(values.reshape(-1, len(self.columns)))
            self.data = array("d")

    def take_parts(self) -> list[np.ndarray]:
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
# characters per read: the memory of the scan beyond the result
_CHUNK_CHARS = 1 << 20


def _parse_rows(rows: list[str], n_columns: int) -> np.ndarray | None:
    """``rows`` (non-blank lines) as an ``(n, n_columns)`` array if every one is a complete
    thermo row of that width, else ``None``.

    numpy's C reader splits on the whitespace of ``str.split`` and converts each field with
    ``PyOS_string_to_double``, which is what ``float()`` does for an ASCII field without
    underscores; anything else (non-ASCII digits, ``1_000``, a text line, a wrong width)
    fails here and is left to the exact rules of :meth:`_Scan.feed`.
    """
    try:
        values = np.loadtxt(rows, dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        return None
    if values.shape != (len(rows), n_columns):
        return None
    return values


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

    def fast(self, lines: list[str]) -> bool:
        """Complete lines (without their line ends) the way :meth:`feed` would take them,
        or, if one of them is not plain (``ERROR``, a malformed row), nothing at all: False,
        and the state is unchanged for :meth:`feed` to take the same lines one by one.

        Lines are classified by their first character; a line inside a block that starts
        with a digit is taken for a row and all the rows are converted at the end by one
        call of :func:`_parse_rows` per table width, which also checks them.
        """
        if self.pending is not None:
            return False
        block = self.block
        header_line = self.header_line
        new_blocks: list[_Block] = []
        rows_by_width: dict[int, list[str]] = {}
        # (block, width, first, end): block's rows are rows_by_width[width][first:end]
        segments: list[tuple[_Block, int, int, int]] = []
        n_columns = 0
        rows: list[str] = []
        first = 0
        if block is not None:
            n_columns = len(block.columns)
            rows = rows_by_width.setdefault(n_columns, [])
        plain, digits = _PLAIN_START, _DIGITS
        it = iter(lines)
        while True:
            if block is not None:
                # inside a block, up to its "Loop time of" line
                append = rows.append
                for raw in it:
                    line = raw.lstrip()
                    c = line[:1]
                    if c in digits:
                        append(line)
                        continue
                    if not c:
                        continue
                    if c == "L" and line.startswith("Loop time of"):
                        break
                    if c == "E" and line.startswith("ERROR"):
                        return False
                    tokens = line.split()
                    values = _floats(tokens)
                    if values is not None and len(values) == n_columns:
                        append(line)
                    elif _looks_like_row(tokens, n_columns):
                        return False
                else:
                    break  # the block goes on in the next chunk
                segments.append((block, n_columns, first, len(rows)))
                block = None
                header_line = None
            # outside a block, up to the first row of the next one
            for raw in it:
                line = raw.lstrip()
                c = line[:1]
                if c in plain:
                    header_line = line
                    continue
                if not c:
                    continue
                if c in "iInN" and line[:3].lower() not in ("inf", "nan"):
                    header_line = line
                    continue
                if c == "E":
                    if line.startswith("ERROR"):
                        return False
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
                    rows = rows_by_width.setdefault(n_columns, [])
                    first = len(rows)
                    rows.append(line)
                    break
                if header[0].lower() == "step" and _is_number(tokens[0]):
                    return False
            else:
                break  # no block open at the end of the chunk
        if block is not None:
            segments.append((block, n_columns, first, len(rows)))
        tables: dict[int, np.ndarray] = {}
        for width, found in rows_by_width.items():
            if found:
                table = _parse_rows(found, width)
                if table is None:
                    return False
                tables[width] = table
        self.blocks.extend(new_blocks)
        for owner, width, start, end in segments:
            if end > start:
                owner.add_table(tables[width][start:end])
        self.block = block
        self.header_line = header_line
        return True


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


def _scan_chunks(path: str | Path) -> _Scan:
    """The scan, reading the file a chunk at a time: the same result as :func:`_scan_lines`
    (which it falls back to on a reading error, to fail the same way)."""
    file = Path(path)
    gz = file.suffix == ".gz"
    scan = _Scan(path)
    lineno = 0  # lines taken so far
    carry: list[str] = []  # the start of a line that goes on in the next chunk
    with _open_checked(file) as fh:
        while True:
            try:
                text = fh.read(_CHUNK_CHARS)
            except _READ_ERRORS:
                break
            if not text:
                if carry:  # the last line has no line end
                    scan.feed(lineno + 1, "".join(carry))
                return scan
            lines = text.split("\n")
            if len(lines) == 1:
                carry.append(text)
                continue
            if carry:
                carry.append(lines[0])
                lines[0] = "".join(carry)
            last = lines.pop()
            carry = [last] if last else []
            if not scan.fast(lines):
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
                    return scan
            lineno += len(lines)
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
        # consecutive blocks with the same columns are copied together, a few rows at a time
        columns = filled[i][1].columns
        rows: slice | list[int] = [names[name] for name in columns]
        if rows == list(range(rows[0], rows[0] + len(rows))):
            rows = slice(rows[0], rows[0] + len(rows))
        batch: list[np.ndarray] = []
        n_batch = 0
        while True:
            last = i == len(filled) or filled[i][1].columns != columns
            if batch and (last or n_batch >= 1 << 16):
                values = np.concatenate(batch) if len(batch) > 1 else batch[0]
                table[rows, start : start + n_batch] = values.T
                start += n_batch
                batch, n_batch = [], 0
            if last:
                break
            block = filled[i][1]
            batch.extend(block.take_parts())
            n_batch += block.n_rows
            i += 1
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
