"""Which Slurm the real-Slurm tests use, or why they are skipped.

``CGSCALE_TEST_SLURM`` chooses:

- unset or empty: ``scripts/slurm-up.sh`` (its configuration copied to the system's
  ``slurm.conf``, ``CGSCALE_SLURM_SYSTEM_CONF``, default ``/etc/slurm/slurm.conf``); where a
  Slurm configuration that script did not write is found, the tests are skipped instead;
- ``private``: ``scripts/slurm-up.sh --private``, a Slurm of its own beside any other, used
  through ``SLURM_CONF=$CGSCALE_SLURM_DIR/etc/slurm.conf``;
- ``existing``: the Slurm the machine already has (``SLURM_CONF`` as the caller set it), in the
  partition named by ``CGSCALE_TEST_SLURM_PARTITION`` (given to sbatch as ``SBATCH_PARTITION``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

MARKER = "# written by cgscale scripts/slurm-up.sh"
"""The line scripts/slurm-up.sh puts in every file it writes."""
SYSTEM_CONF = "/etc/slurm/slurm.conf"
OWN_DIR = "/tmp/cgscale-slurm"
MODES = ("", "private", "existing")


@dataclass(frozen=True)
class SlurmChoice:
    mode: str
    """``"up"``, ``"private"`` or ``"existing"``."""
    slurm_conf: str | None = None
    """SLURM_CONF for every Slurm command of the tests; ``None``: leave it as it is."""
    up_args: tuple[str, ...] = ()
    """Arguments of scripts/slurm-up.sh (``"existing"`` does not run it)."""
    partition: str | None = None


def system_conf(env: Mapping[str, str]) -> Path:
    return Path(env.get("CGSCALE_SLURM_SYSTEM_CONF") or SYSTEM_CONF)


def own_conf(env: Mapping[str, str]) -> Path:
    return Path(env.get("CGSCALE_SLURM_DIR") or OWN_DIR) / "etc" / "slurm.conf"


def written_by_slurm_up(path: Path) -> bool:
    try:
        return MARKER in path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return False


def foreign_config(env: Mapping[str, str]) -> Path | None:
    """The first Slurm configuration that scripts/slurm-up.sh did not write: the file
    ``SLURM_CONF`` names, the system's slurm.conf or the cgroup.conf beside it; else ``None``."""
    system = system_conf(env)
    candidates = [Path(env["SLURM_CONF"])] if env.get("SLURM_CONF") else []
    candidates += [system, system.parent / "cgroup.conf"]
    for path in candidates:
        if path.exists() and not written_by_slurm_up(path):
            return path
    return None


def skip_reason(foreign: Path) -> str:
    return (
        f"{foreign} is a Slurm configuration not written by scripts/slurm-up.sh, left alone; "
        "run the real-Slurm tests with CGSCALE_TEST_SLURM=private (scripts/slurm-up.sh "
        "--private: a Slurm of its own beside it, through SLURM_CONF), or against that Slurm "
        "with CGSCALE_TEST_SLURM=existing CGSCALE_TEST_SLURM_PARTITION=<partition>"
    )


def choose(env: Mapping[str, str]) -> SlurmChoice | str:
    """The Slurm to test with, or the one-line reason to skip. A value of CGSCALE_TEST_SLURM
    that cannot be used raises ValueError with a one-line message."""
    mode = env.get("CGSCALE_TEST_SLURM", "").strip().lower()
    if mode not in MODES:
        raise ValueError(f"CGSCALE_TEST_SLURM={mode!r} is not one of: unset, 'private', 'existing'")
    if mode == "private":
        return SlurmChoice("private", str(own_conf(env)), ("--private",))
    if mode == "existing":
        partition = env.get("CGSCALE_TEST_SLURM_PARTITION", "").strip()
        if not partition:
            raise ValueError(
                "CGSCALE_TEST_SLURM=existing needs CGSCALE_TEST_SLURM_PARTITION=<partition> "
                "(one with a free node; `sinfo` lists them)"
            )
        return SlurmChoice("existing", partition=partition)
    foreign = foreign_config(env)
    if foreign is not None:
        return skip_reason(foreign)
    return SlurmChoice("up", str(system_conf(env)))
