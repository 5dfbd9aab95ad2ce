"""Parse stage: thermo tables and marker lines from LIGGGHTS logs and screen files."""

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
    "Marker",
    "ParseError",
    "TruncatedLineWarning",
    "iter_markers",
    "parse_marker",
    "read_log",
]
