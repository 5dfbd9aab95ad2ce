"""Parse stage: thermo tables and marker lines from LIGGGHTS logs and screen files, and
frames of dump files."""

from cgscale.parse.dump import DumpFrame, TruncatedDumpWarning, read_dump, read_dump_local
from cgscale.parse.errors import ParseError, TruncatedLineWarning
from cgscale.parse.log import (
    BOUNDARY_COLUMN,
    RUN_COLUMN,
    Marker,
    iter_markers,
    parse_marker,
    read_log,
)

__all__ = [
    "BOUNDARY_COLUMN",
    "RUN_COLUMN",
    "DumpFrame",
    "Marker",
    "ParseError",
    "TruncatedDumpWarning",
    "TruncatedLineWarning",
    "iter_markers",
    "parse_marker",
    "read_dump",
    "read_dump_local",
    "read_log",
]
