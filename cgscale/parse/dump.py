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

Frames are read one at a time (memory does not grow with the number of frames); the block
of numbers of a frame is handed in one piece to pandas' C parser, which keeps the reader
above 100 MB/s. ``.gz`` files are decompressed on the fly.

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
        except (OSError, EOFError, zlib.error) as exc:
            raise self._error(exc) from exc
        if raw:
            self.lineno += 1
        return raw

    def many(self, n: int) -> list[bytes]:
        """Up to ``n`` lines (fewer only at the end of the file)."""
        try:
            lines = list(islice(self.handle, n))
        except (OSError, EOFError, zlib.error) as exc:
            raise self._error(exc) from exc
        self.lineno += len(lines)
        return lines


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


def _need(lines: _Lines, what: str) -> str:
    """The next line, which must exist and be complete (else the frame is truncated)."""
    raw = lines.one()
    if not raw:
        raise _Truncated(lines.lineno, f"the file ends where {what} was expected")
    if not raw.endswith(b"\n"):
        raise _Truncated(lines.lineno, f"cut-off {what} line")
    return _text(raw)


def _int_line(lines: _Lines, what: str) -> int:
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


def _parse_block(
    path: Path, first_line: int, block: list[bytes], columns: list[str]
) -> pd.DataFrame:
    """The numbers of one frame as a float64 DataFrame with ``columns``."""
    n_columns = len(columns)
    if not block:
        return pd.DataFrame(np.empty((0, n_columns), dtype=np.float64), columns=columns)
    try:
        table = pd.read_csv(
            io.BytesIO(b"".join(block)),
            sep=r"\s+",
            header=None,
            dtype=np.float64,
            engine="c",
            skip_blank_lines=False,
        )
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


def _frames(path: str | Path, count_item: str, table_item: str) -> Iterator[DumpFrame]:
    path = Path(path)
    handle = _open(path)
    with handle:
        lines = _Lines(path, handle)
        try:
            yield from _frames_of(lines, count_item, table_item)
        except _Truncated as cut:
            warnings.warn(
                f"{path}:{cut.line}: dropped a truncated last frame ({cut.problem})",
                TruncatedDumpWarning,
                stacklevel=3,
            )


def _frames_of(lines: _Lines, count_item: str, table_item: str) -> Iterator[DumpFrame]:
    path = lines.path
    while True:
        raw = lines.one()
        if not raw:
            return
        head = _text(raw)
        if not head:
            continue  # blank lines between frames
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
        first = lines.lineno + 1
        block = lines.many(count)
        if len(block) < count:
            raise _Truncated(lines.lineno, f"{len(block)} of {count} {table_item.lower()} lines")
        at_eof = bool(block) and not block[-1].endswith(b"\n")
        if at_eof:
            # a last line without its line end: the number in it may be cut
            raise _Truncated(lines.lineno, "last line has no line end (cut off)")
        frame = _parse_block(path, first, block, _unique(columns))
        if table_item == "ATOMS":
            for name in frame.columns:
                if name in INTEGER_ATOM_COLUMNS:
                    frame[name] = frame[name].to_numpy().astype(np.int64)
        frame.attrs["box"] = tuple(box)
        yield DumpFrame(timestep, frame)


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
