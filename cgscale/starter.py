"""The starter campaigns ``cgscale init`` copies: ``campaigns/`` of the checkout, shipped in
the wheel as ``cgscale/campaigns/``."""

from __future__ import annotations

from pathlib import Path

from cgscale import __version__
from cgscale.errors import PathProblem, UnknownNameError

DEFAULT = "smoke"

HEADER = """\
# A starter campaign, written by `cgscale init` (cgscale {version}) from the shipped
# campaign '{name}'. Quantities take units ("100 MPa", "30 min"); a bare number is SI.
# Every key of cgscale itself: README, "Campaign files"; the template's keys, with units,
# defaults and ranges: `cgscale templates show <template>`.
# Try it:  cgscale expand {file}
#          cgscale run {file} --out {out} --dry-run
#          cgscale run {file} --out {out}
"""


class InitError(PathProblem, ValueError):
    """The starter campaign cannot be written there."""

    exit_code = 2


def campaigns_dir() -> Path:
    """Where the shipped campaigns are: inside the installed package, else the checkout's."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "campaigns", here.parent / "campaigns"):
        if candidate.is_dir():
            return candidate
    raise InitError(here / "campaigns", "the shipped campaigns are missing from this install")


def starter_names() -> list[str]:
    return sorted(p.stem for p in campaigns_dir().glob("*.yaml"))


def write_starter(directory: Path, name: str = DEFAULT, *, force: bool = False) -> Path:
    """Write the shipped campaign ``name`` with a commented header to ``directory/NAME.yaml``."""
    names = starter_names()
    if name not in names:
        raise UnknownNameError("starter campaign", name, names)
    target = Path(directory) / f"{name}.yaml"
    if target.exists() and not force:
        raise InitError(target, "exists; nothing was written (overwriting it must be asked for)")
    if Path(directory).exists() and not Path(directory).is_dir():
        raise InitError(directory, "is not a directory")
    text = (campaigns_dir() / f"{name}.yaml").read_text(encoding="utf-8")
    header = HEADER.format(
        version=__version__, name=name, file=target, out=Path(directory) / "runs"
    )
    Path(directory).mkdir(parents=True, exist_ok=True)
    target.write_text(header + text, encoding="utf-8")
    return target
