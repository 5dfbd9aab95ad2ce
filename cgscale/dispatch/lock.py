"""The campaign lock: one ``cgscale run`` per campaign directory at a time.

The lock is an ``flock`` on ``<campaign>/.cgscale-run.lock``, which also holds the owner's
PID, host and start time for the message a second invocation gets. The kernel releases an
``flock`` when its process dies, however it dies (kill -9 included), so the lock of a dead
process is simply taken over; the previous owner is reported.
"""

from __future__ import annotations

import json
import os
import socket
import sys
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from cgscale.errors import CgscaleError
from cgscale.layout import is_locked, open_locked, unlock

LOCK_NAME = ".cgscale-run.lock"


class CampaignBusyError(CgscaleError, RuntimeError):
    """Another live ``cgscale run`` holds the campaign's lock."""

    exit_code = 1

    def __init__(self, path: Path, owner: dict[str, Any]) -> None:
        super().__init__(path, owner)
        self.path = path
        self.owner = owner

    def __str__(self) -> str:
        who = f"pid {self.owner.get('pid', '?')} on {self.owner.get('host', '?')}"
        since = self.owner.get("started", "?")
        return (
            f"{self.path.parent}: another cgscale run ({who}, since {since}) is running this "
            "campaign; wait for it to finish or stop it (Ctrl-C or kill its pid) first"
        )


@dataclass
class CampaignLock:
    """Held for the life of a ``cgscale run``; ``previous`` is the owner it took over from."""

    path: Path
    handle: TextIO
    previous: dict[str, Any] | None

    def release(self) -> None:
        if self.handle.closed:
            return
        self.handle.seek(0)
        self.handle.truncate()
        unlock(self.handle)

    def __enter__(self) -> CampaignLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _read_owner(handle: TextIO | None, path: Path | None = None) -> dict[str, Any] | None:
    if handle is None:
        try:
            text = Path(path).read_text(encoding="utf-8").strip() if path else ""
        except OSError:
            text = ""
    else:
        handle.seek(0)
        text = handle.read().strip()
    if not text:
        return None
    try:
        owner = json.loads(text)
    except json.JSONDecodeError:
        return {"pid": "?", "host": "?", "started": "?"}
    return owner if isinstance(owner, dict) else None


def acquire(campaign_dir: Path) -> CampaignLock:
    """Take the campaign's lock or raise :class:`CampaignBusyError`."""
    campaign_dir.mkdir(parents=True, exist_ok=True)
    path = campaign_dir / LOCK_NAME
    handle = open_locked(path, blocking=False)
    if handle is None:
        raise CampaignBusyError(path, _read_owner(None, path) or {})
    previous = _read_owner(handle)  # left by a process that died holding it
    handle.seek(0)
    handle.truncate()
    owner = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": datetime.now(UTC).isoformat(timespec="seconds"),
        "argv": sys.argv,
    }
    handle.write(json.dumps(owner) + "\n")
    handle.flush()
    os.fsync(handle.fileno())
    return CampaignLock(path=path, handle=handle, previous=previous)


__all__ = ["LOCK_NAME", "CampaignBusyError", "CampaignLock", "acquire", "is_locked"]
