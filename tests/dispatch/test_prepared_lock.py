"""The prepared state's key lock (cgscale.dispatch.prepared.key_lock) without LIGGGHTS: a
second preparation of the same key waits for the first, and a cancelled wait gives up
without the lock (a run stopped by Ctrl-C or scancel while another task prepares its key)."""

from __future__ import annotations

import threading
import time
from pathlib import Path

from cgscale.dispatch.prepared import WAIT_POLL_S, key_lock
from cgscale.layout import open_locked, unlock

KEY = "0123456789abcdef01234567"


def _wait_in_thread(cache: Path, cancel: threading.Event) -> tuple[threading.Thread, list]:
    """key_lock entered in a thread: what it yielded and when, appended to the list."""
    got: list = []

    def wait() -> None:
        with key_lock(cache, KEY, cancel) as held:
            got.append((held, time.monotonic()))

    thread = threading.Thread(target=wait, daemon=True)
    thread.start()
    return thread, got


def test_a_second_preparation_of_a_key_waits_for_the_first(tmp_path: Path) -> None:
    cache = tmp_path / "prepared"
    cache.mkdir()
    holder = open_locked(cache / f"{KEY}.lock", blocking=True)  # another worker's preparation
    assert holder is not None
    thread, got = _wait_in_thread(cache, threading.Event())
    time.sleep(4 * WAIT_POLL_S)
    assert got == []  # still waiting
    released = time.monotonic()
    unlock(holder)
    thread.join(timeout=10 * WAIT_POLL_S)
    assert not thread.is_alive()
    ((held, when),) = got
    assert held is True and when - released < 5 * WAIT_POLL_S


def test_a_cancelled_wait_gives_up_without_the_lock(tmp_path: Path) -> None:
    cache = tmp_path / "prepared"
    cache.mkdir()
    holder = open_locked(cache / f"{KEY}.lock", blocking=True)
    assert holder is not None
    cancel = threading.Event()
    thread, got = _wait_in_thread(cache, cancel)
    time.sleep(2 * WAIT_POLL_S)
    cancelled = time.monotonic()
    cancel.set()
    thread.join(timeout=10 * WAIT_POLL_S)
    assert not thread.is_alive()
    ((held, when),) = got
    assert held is False and when - cancelled < 5 * WAIT_POLL_S
    # the holder still has it: a new non-blocking attempt fails until it lets go
    assert open_locked(cache / f"{KEY}.lock", blocking=False) is None
    unlock(holder)
    again = open_locked(cache / f"{KEY}.lock", blocking=False)
    assert again is not None
    unlock(again)
