"""Dispatch stage: run LIGGGHTS in a run directory and record DONE.json or FAILED.json.

Light to import (no numpy, pandas or the parsers: :mod:`cgscale.dispatch.run_one` imports its
assessment of a finished LIGGGHTS only once one has run), so that ``cgscale status`` and a
rerun with every run done do not pay for them.
"""

from cgscale.dispatch.errors import (
    DispatchError,
    ExecutableError,
    RecordError,
    RunBusyError,
    RunDirError,
)
from cgscale.dispatch.run_one import (
    DONE,
    FAILED,
    SCREEN,
    STATEPOINT,
    STDERR,
    Completion,
    RunOutcome,
    RunSpec,
    build_argv,
    load_spec,
    read_record,
    run_one,
)

__all__ = [
    "DONE",
    "FAILED",
    "SCREEN",
    "STATEPOINT",
    "STDERR",
    "Completion",
    "DispatchError",
    "ExecutableError",
    "RecordError",
    "RunBusyError",
    "RunDirError",
    "RunOutcome",
    "RunSpec",
    "build_argv",
    "load_spec",
    "read_record",
    "run_one",
]
