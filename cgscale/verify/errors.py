"""What cannot be verified, and the numbers every part of verify shares."""

from __future__ import annotations

import math

from cgscale.errors import CgscaleError, PathProblem
from cgscale.layout import RunDir

DEFAULT_TOLERANCE = 0.1
#: Criterion (a): largest relative thermo deviation of an exact twin in the growth phase.
THERMO_TOLERANCE = 1e-6
#: A value's deviation is relative to at least this fraction of the column's largest |x_1|.
RELATIVE_FLOOR = 1e-3
#: The deterministic horizon: the thermo rows of this phase, up to this step of the h = 1 run.
GROWTH_PHASE = 1
HORIZON_STEPS = 2500
SUFFIX = "-verify"
RESULT_FILE = "verify.json"
LOG_FILE = RunDir.LOG


class VerifyError(PathProblem, ValueError):
    """This campaign cannot be verified (not a failed verification: that is a result)."""

    exit_code = 2


class VerifyInputError(CgscaleError, ValueError):
    """A verification setting out of range (the scale factors, the tolerance, the horizon)."""

    exit_code = 2

    def __init__(self, what: str, problem: str) -> None:
        super().__init__(what, problem)
        self.what = what
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.what}: {self.problem}"


def is_reference(h: float) -> bool:
    """h = 1: the original system every twin is compared with."""
    return math.isclose(h, 1.0, rel_tol=0.0, abs_tol=1e-12)
