"""The ``cgscale`` command line: one module per command group, registered on one app.

:mod:`cgscale.cli.base` holds what they share (the app, consoles, error reporting, signal
handling, the campaign log); the command modules only parse arguments, call the core and
print. Errors become one red line on stderr and an exit code (2 for bad input).
"""

from cgscale.cli import (  # noqa: F401  (each registers its commands on the app)
    batch,
    campaign,
    report,
    scaling,
    single,
    templates,
    verify,
)
from cgscale.cli.base import app


def main() -> None:
    app(prog_name="cgscale")  # also under `python -m cgscale`: its help and completion


__all__ = ["app", "main"]
