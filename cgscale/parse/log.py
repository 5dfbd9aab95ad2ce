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
from dataclasses import dataclass, field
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


@dataclass
class _Block:
    columns: tuple[str, ...]
    data: array = field(default_factory=lambda: array("d"))
    n_rows: int = 0

    def add(self, values: list[float]) -> None:
        self.data.extend(values)
        self.n_rows += 1


def _open_text(path: Path) -> TextIO:
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace")
    return path.open("r", encoding="utf-8", errors="replace")


def _lines(path: str | Path) -> Iterator[tuple[int, str]]:
    """Yield ``(1-based line number, raw line)``; read and decompression errors become
    :class:`ParseError` naming the file."""
    path = Path(path)
    try:
        fh = _open_text(path)
    except FileNotFoundError:
        raise ParseError(path, None, "file not found") from None
    except OSError as exc:
        raise ParseError(path, None, f"cannot open: {exc.strerror or exc}") from exc
    with fh:
        lineno = 0
        while True:
            try:
                raw = fh.readline()
            except (OSError, EOFError, zlib.error) as exc:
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


def _is_number(token: str) -> bool:
    if "_" in token:
        return False
    try:
        float(token)
    except ValueError:
        return False
    return True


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


def _scan(path: str | Path) -> list[_Block]:
    blocks: list[_Block] = []
    block: _Block | None = None
    header: list[str] | None = None  # the last line outside a block, if it can be a header
    pending: tuple[int, str] | None = None  # a malformed row: fine only at the end of the file
    for lineno, raw in _lines(path):
        complete = raw.endswith("\n")
        line = raw.strip()
        if not line:
            continue
        if pending is not None:
            if line.startswith("ERROR"):
                break  # an abort right after a cut-off row: same as the end of the file
            raise ParseError(path, pending[0], pending[1])
        if line.startswith("ERROR"):
            break
        tokens = line.split()
        if block is None:
            values = _floats(tokens) if complete else None
            if header is not None and values is not None and len(values) == len(header):
                block = _Block(_unique_columns(header))
                blocks.append(block)
                block.add(values)
            elif header is not None and header[0].lower() == "step" and _is_number(tokens[0]):
                # the first row of a block is already malformed
                block = _Block(_unique_columns(header))
                blocks.append(block)
                pending = (lineno, _row_problem(tokens, len(header), complete))
            header = None if any(_is_number(t) for t in tokens) else tokens
            continue
        if line.startswith("Loop time of"):
            block = None
            header = None
            continue
        n_columns = len(block.columns)
        values = _floats(tokens) if complete else None
        if values is not None and len(values) == n_columns:
            block.add(values)
        elif _looks_like_row(tokens, n_columns):
            pending = (lineno, _row_problem(tokens, n_columns, complete))
        # else: a text line inside a run (a WARNING, for instance): skipped
    if pending is not None:
        warnings.warn(
            f"{path}:{pending[0]}: dropped a cut-off last line ({pending[1]})",
            TruncatedLineWarning,
            stacklevel=3,
        )
    return blocks


def _empty_frame() -> pd.DataFrame:
    return pd.DataFrame(
        {RUN_COLUMN: pd.Series(dtype="int64"), BOUNDARY_COLUMN: pd.Series(dtype="bool")}
    )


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
    blocks = _scan(path)
    frames: list[pd.DataFrame] = []
    for k, block in enumerate(blocks):
        if block.n_rows == 0:
            continue
        values = np.frombuffer(block.data, dtype=np.float64).reshape(
            block.n_rows, len(block.columns)
        )
        frame = pd.DataFrame(values.copy(), columns=list(block.columns))
        frame[RUN_COLUMN] = np.full(block.n_rows, k, dtype=np.int64)
        boundary = np.zeros(block.n_rows, dtype=bool)
        boundary[0] = k > 0
        frame[BOUNDARY_COLUMN] = boundary
        frames.append(frame)
    if not frames:
        return _empty_frame()
    df = pd.concat(frames, ignore_index=True, sort=False)
    ordered = [c for c in df.columns if c not in (RUN_COLUMN, BOUNDARY_COLUMN)]
    return df[[*ordered, RUN_COLUMN, BOUNDARY_COLUMN]]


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
