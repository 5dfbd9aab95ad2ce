"""What every command of the ``cgscale`` command line shares: the app, the consoles, the
one place where errors become a red line and an exit code, option checks, signal handling and
the campaign log. The command modules of this package register on :data:`app`; none of them
imports the package's ``__init__``.
"""

from __future__ import annotations

import contextvars
import functools
import json
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

from cgscale import __version__
from cgscale.errors import CgscaleError

#: -h beside --help, for every command
CONTEXT = {"help_option_names": ["-h", "--help"]}

app = typer.Typer(
    name="cgscale",
    help="Coarse-graining studies with the discrete element method (LIGGGHTS).",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    context_settings=CONTEXT,
)

stdout = Console(soft_wrap=True, width=None if sys.stdout.isatty() else 200)
stderr = Console(stderr=True, soft_wrap=True, width=None if sys.stderr.isatty() else 200)


class OptionError(CgscaleError, ValueError):
    """A command-line option out of its range: exit 2, the option named."""

    exit_code = 2

    def __init__(self, option: str, problem: str) -> None:
        super().__init__(option, problem)
        self.option = option
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.option}: {self.problem}"


def at_least(option: str, value: int | float | None, low: int | float) -> None:
    """Refuse ``value < low`` (None: not given) with an :class:`OptionError`."""
    if value is not None and not value >= low:
        raise OptionError(option, f"must be at least {low}, got {value}")


#: What the command line adds to a core error that a flag can lift.
CONFIRM_HINT = "pass --yes to go on"


@contextmanager
def reporting() -> Iterator[None]:
    """Turn a :class:`CgscaleError` into one red line on stderr and its exit code."""
    try:
        yield
    except CgscaleError as exc:
        message = " ".join(str(exc).split())
        if getattr(exc, "confirmable", False):
            message += f"; {CONFIRM_HINT}"
        state = _LOG_STATE.get()
        if state is not None:
            state["error"] = message
        stderr.print(f"[red]error:[/red] {escape(message)}", markup=True, highlight=False)
        raise typer.Exit(exc.exit_code) from None


_LOG_STATE: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar(
    "cgscale_log", default=None
)


def log_campaign(campaign_dir: Path) -> None:
    """Record this command in ``campaign_dir/cgscale.log`` when it ends (see :func:`command`)."""
    state = _LOG_STATE.get()
    if state is not None:
        state["dir"] = Path(campaign_dir)


def _logged(fn: Callable[..., Any], name: str) -> Callable[..., Any]:
    """Run a command; if it named its campaign (:func:`log_campaign`), log how it ended."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from cgscale.layout import append_log

        state: dict[str, Any] = {"dir": None, "error": None}
        token = _LOG_STATE.set(state)
        t0 = time.monotonic()
        code, why = 0, None
        try:
            return fn(*args, **kwargs)
        except typer.Exit as exc:
            code = exc.exit_code
            raise
        except KeyboardInterrupt:
            code, why = 130, "interrupted"
            raise
        except BaseException as exc:
            code, why = 1, f"{type(exc).__name__}: {exc}"
            raise
        finally:
            _LOG_STATE.reset(token)
            if state["dir"] is not None:
                why = state["error"] or why
                outcome = f"exit {code}" + (f": {why}" if why else "")
                outcome += f" ({time.monotonic() - t0:.1f} s)"
                append_log(state["dir"], name, kwargs, outcome)

    return wrapper


def command(
    name: str | None = None, *, example: str, on: typer.Typer | None = None
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register a command on the app, with one example in its help, logged on its campaign."""

    def register(fn: Callable[..., Any]) -> Callable[..., Any]:
        target = app if on is None else on
        words = ["cgscale", *([] if on is None else [str(on.info.name)]), name or fn.__name__]
        target.command(name, epilog=f"Example: {example}")(_logged(fn, " ".join(words)))
        return fn

    return register


def load_spec(campaign: Path, yes: bool = False) -> Any:
    """The validated campaign; ``yes`` lifts the limit on the number of runs."""
    from cgscale.spec.load import MAX_RUNS, load_campaign

    return load_campaign(campaign, max_runs=None if yes else MAX_RUNS)


def executable(option: str, name: str) -> str:
    """The absolute path of the executable ``name`` (on the PATH or a path), or exit 2."""
    import shutil

    found = shutil.which(name)
    if found is None:
        raise OptionError(option, f"{name!r} is not an executable (on the PATH or at that path)")
    return str(Path(found).absolute())


LiggghtsOption = Annotated[
    str,
    typer.Option(
        "--liggghts", help="The LIGGGHTS executable (a name on the PATH or a path).", metavar="PATH"
    ),
]

YesOption = Annotated[
    bool,
    typer.Option("--yes", "-y", help="Go on past the run-count limit (and other questions)."),
]

CampaignArgument = Annotated[Path, typer.Argument(help="Campaign YAML file.")]

OutOption = Annotated[Path, typer.Option("--out", help="Output directory.")]

WorkersOption = Annotated[
    int | None, typer.Option(help="Concurrent LIGGGHTS runs; default execution.workers.")
]

JsonOption = Annotated[bool, typer.Option("--json", help="Machine-readable output.")]


def print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, sort_keys=False) + "\n")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cgscale {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Coarse-graining studies with the discrete element method (LIGGGHTS)."""


@contextmanager
def stop_on_signals(
    stop: Callable[[], None], signals: tuple[int, ...] | None = None
) -> Iterator[list[int]]:
    """Call ``stop`` on SIGINT/SIGTERM (or ``signals``) while inside; yields the signals got.

    The one place where commands handle signals: the handlers are restored on the way out.
    """
    import signal

    received: list[int] = []

    def handler(signum: int, _frame: object) -> None:
        received.append(signum)
        stop()

    chosen = signals if signals is not None else (signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.signal(sig, handler) for sig in chosen}
    try:
        yield received
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def warn_not_quasi_static(plans: list[Any]) -> None:
    from cgscale.expand import QUASI_STATIC_LIMIT

    for plan in plans:
        if not plan.quasi_static:
            stderr.print(
                "[yellow]warning:[/yellow] "
                + escape(
                    f"run {plan.run_id} (h = {plan.factor:g}, seed "
                    f"{plan.seed}): inertial number {plan.inertial_number:.2e} > "
                    f"{QUASI_STATIC_LIMIT:g}, the loading is not quasi-static"
                ),
                highlight=False,
            )


def number_or_text(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text
