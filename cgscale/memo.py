"""Results of pure functions kept between commands: a JSON file in the user's cache directory.

Every command that reads a campaign parses the same unit strings with pint and computes the
same expected particle counts with scipy; importing the two (and building pint's registry)
was most of a rerun's start-up. A :class:`Memo` keeps such results, keyed by the versions of
the libraries that computed them: the file is read once per process and written back
(merged with what other processes wrote meanwhile, atomically) at exit when it grew. A value
that is not what its caller expects is ignored by that caller (it computes it again); a
file that cannot be read or written is no memo at all. It only saves time.

``CGSCALE_CACHE_DIR`` says where the files live (default ``$XDG_CACHE_HOME/cgscale`` or
``~/.cache/cgscale``); ``CGSCALE_MEMO=0`` turns every memo off.
"""

from __future__ import annotations

import atexit
import json
import os
from pathlib import Path
from typing import Any

CACHE_ENV = "CGSCALE_CACHE_DIR"
MEMO_ENV = "CGSCALE_MEMO"
#: bumped when what a memo keeps changes meaning
FORMAT = 1


def cache_dir() -> Path:
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "cgscale"


class Memo:
    """``key -> JSON value``, for results computed by the libraries named in ``versions``."""

    def __init__(self, name: str, versions: tuple[str, ...]) -> None:
        self.values: dict[str, Any] = {}
        self.path = self._path(name, versions)
        self._dirty = False
        if self.path is not None:
            self.values.update(self._read(self.path))

    @staticmethod
    def _path(name: str, versions: tuple[str, ...]) -> Path | None:
        if os.environ.get(MEMO_ENV, "").strip() == "0":
            return None
        from importlib.metadata import PackageNotFoundError, version

        try:
            tag = "-".join(f"{dist}-{version(dist)}" for dist in versions)
        except PackageNotFoundError:
            return None
        return cache_dir() / f"{name}-{FORMAT}-{tag}.json"

    @staticmethod
    def _read(path: Path) -> dict[str, Any]:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def get(self, key: str) -> Any:
        return self.values.get(key)

    def put(self, key: str, value: Any) -> None:
        self.values[key] = value
        if not self._dirty and self.path is not None:
            self._dirty = True
            atexit.register(self.save)

    def save(self) -> None:
        """Merge with the file as it is now and replace it atomically; silent on failure."""
        if self.path is None or not self._dirty:
            return
        try:
            merged = {**self._read(self.path), **self.values}
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps(merged, sort_keys=True), encoding="utf-8")
            os.replace(tmp, self.path)
            self._dirty = False
        except OSError:
            pass
