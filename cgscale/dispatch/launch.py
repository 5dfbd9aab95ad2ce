"""How LIGGGHTS is started on more than one MPI rank: ``execution.launcher``.

A launcher is ``mpirun`` (``-np N``), ``mpiexec`` (``-n N``), ``srun`` (``-n N``, inside a
Slurm allocation), or a template string whose words ``{command}`` (the LIGGGHTS command)
and ``{ranks}`` are filled in: ``"mpirun -np {ranks} --bind-to core {command}"``. Open MPI's
``--allow-run-as-root`` is added only to ``mpirun``/``mpiexec`` run as root when they are
Open MPI (their ``--version`` says so); a template string is used exactly as written.
"""

from __future__ import annotations

import functools
import os
import shlex
import shutil
import subprocess
from pathlib import Path

from cgscale.dispatch.errors import DispatchError, ExecutableError

#: The named launchers and their rank-count flag.
NAMED: dict[str, str] = {"mpirun": "-np", "mpiexec": "-n", "srun": "-n"}
OPEN_MPI_ROOT_FLAG = "--allow-run-as-root"
PLACEHOLDERS = ("{command}", "{ranks}")


def check_launcher(text: str) -> str:
    """``text`` if it is a named launcher or a usable template string; else ValueError."""
    if text in NAMED:
        return text
    try:
        words = shlex.split(text)
    except ValueError as exc:
        raise ValueError(f"launcher {text!r} cannot be split into words: {exc}") from None
    if "{command}" not in words:
        raise ValueError(
            f"launcher {text!r}: expected one of {', '.join(NAMED)} or a template string "
            "with the word {command} (and optionally {ranks}), e.g. "
            "'mpirun -np {ranks} {command}'"
        )
    if words[0] == "{command}":
        raise ValueError(f"launcher {text!r}: its first word must be the launching program")
    return text


def which(name: str, hint: str) -> str:
    found = shutil.which(name)
    if found is None:
        raise ExecutableError(name, hint)
    return str(Path(found).resolve()) if os.sep in name else found


@functools.cache
def is_open_mpi(executable: str) -> bool:
    """True if ``executable --version`` names Open MPI (or its runtime, OpenRTE / PRRTE)."""
    try:
        proc = subprocess.run(
            [executable, "--version"],
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            timeout=30,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    text = (proc.stdout + proc.stderr).lower()
    return any(word in text for word in ("open mpi", "open-mpi", "openrte", "prrte"))


def launch_argv(command: list[str], launcher: str, ranks: int) -> list[str]:
    """``command`` started on ``ranks`` MPI ranks by ``launcher``."""
    if ranks < 1:
        raise DispatchError(f"the number of MPI ranks must be at least 1, got {ranks}")
    try:
        check_launcher(launcher)
    except ValueError as exc:
        raise DispatchError(str(exc)) from None
    hint = (
        "install it (Open MPI: apt-get install openmpi-bin), choose another launcher, or run 1 rank"
    )
    if launcher in NAMED:
        exe = which(launcher, hint)
        prefix = [exe]
        if launcher != "srun" and os.geteuid() == 0 and is_open_mpi(exe):
            prefix.append(OPEN_MPI_ROOT_FLAG)
        return [*prefix, NAMED[launcher], str(ranks), *command]
    argv: list[str] = []
    for word in shlex.split(launcher):
        if word == "{command}":
            argv += command
        else:
            argv.append(word.replace("{ranks}", str(ranks)))
    argv[0] = which(argv[0], hint)
    return argv
