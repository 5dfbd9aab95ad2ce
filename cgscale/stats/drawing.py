"""The report's figures, drawn in worker processes while the report writes its tables.

:meth:`Drawing.draw` queues one figure of :mod:`cgscale.stats.figures` with the data the
report has prepared (pandas tables, the settings: everything is pickled to the worker) and
returns its path at once; :meth:`Drawing.wait` waits for every queued figure (and raises the
first error of any). The workers are forked from the report's process (which has imported
matplotlib already, so a worker starts in milliseconds) when it runs no other thread, else
started by a fork server; each sets the figures' style once. One worker per core, at most
:data:`MAX_WORKERS`; ``CGSCALE_FIGURE_WORKERS=0`` (or a single core) draws every figure in
the calling process as it is queued, as the report did before.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import signal
import threading
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

#: Figure workers at most (each draws one figure at a time; the report's own process writes
#: the tables meanwhile).
MAX_WORKERS = 4
#: Figures whose PNG and SVG two workers draw at once: the last and largest of a report
#: (it needs every measure's fit), so that it does not finish alone.
SPLIT = frozenset({"fig_hmax", "fig_points_bias"})
WORKERS_ENV = "CGSCALE_FIGURE_WORKERS"


def default_workers() -> int:
    """``CGSCALE_FIGURE_WORKERS`` if set, else one per core (at most :data:`MAX_WORKERS`),
    0 (in this process) on a single core."""
    text = os.environ.get(WORKERS_ENV, "").strip()
    if text:
        try:
            return max(0, int(text))
        except ValueError:
            raise ValueError(f"{WORKERS_ENV} must be an integer, got {text!r}") from None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cores = cores or 1
    return 0 if cores < 2 else min(cores, MAX_WORKERS)


def _start_worker() -> None:
    """In each worker: Ctrl-C is the report's to handle (it stops the pool), the style set once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from cgscale.stats import figures

    figures.use_style()


def _context() -> Any:
    """fork where it is safe (one thread, as in ``cgscale run`` / ``report``), else a fork
    server with the figures module loaded (or spawn where neither exists)."""
    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    if "forkserver" in methods:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["cgscale.stats.figures"])
        return context
    return multiprocessing.get_context("spawn")


def draw_figure(
    name: str,
    args: tuple[Any, ...],
    kwargs: dict[str, Any],
    copy_to: Path | None = None,
    formats: tuple[str, ...] = ("png", "svg"),
) -> list[Path]:
    """``figures.<name>(*args, **kwargs)`` (its path the last of ``args``; of a figure with
    an SVG, only ``formats``), and a copy of what it wrote into ``copy_to``; the files
    written."""
    from cgscale.stats import figures

    with figures.only(*formats):
        path = Path(getattr(figures, name)(*args, **kwargs))
    suffixes = [f".{f}" for f in formats] if name in figures.PNG_AND_SVG else [".png"]
    written = [path.with_suffix(s) for s in suffixes if path.with_suffix(s).is_file()]
    if copy_to is not None:
        for source in list(written):
            target = copy_to / source.name
            shutil.copyfile(source, target)
            written.append(target)
    return written


class Drawing:
    """Figures queued by the report and drawn by ``workers`` processes (0: here, at once)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = default_workers() if workers is None else max(0, int(workers))
        self._pool: ProcessPoolExecutor | None = None
        self._futures: list[Future[list[Path]]] = []

    def _start(self) -> ProcessPoolExecutor:
        if self._pool is None:
            from cgscale.stats import figures  # noqa: F401  (imported once, before the fork)

            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=_context(), initializer=_start_worker
            )
        return self._pool

    def draw(self, name: str, *args: Any, copy_to: Path | None = None, **kwargs: Any) -> Path:
        """Queue ``figures.<name>(*args, **kwargs)``; its path (the last of ``args``) at once."""
        path = Path(args[-1])
        if self.workers == 0:
            draw_figure(name, args, kwargs, copy_to)
            return path
        pool = self._start()
        parts = [("png",), ("svg",)] if name in SPLIT else [("png", "svg")]
        for formats in parts:
            self._futures.append(pool.submit(draw_figure, name, args, kwargs, copy_to, formats))
        return path

    def wait(self) -> list[Path]:
        """Every queued figure drawn (the files written); the first error raised."""
        futures, self._futures = self._futures, []
        try:
            return [p for future in futures for p in future.result()]
        except BaseException:
            self.close(cancel=True)
            raise

    def close(self, *, cancel: bool = False) -> None:
        """Stop the workers (after the queued figures; ``cancel``: drop those not started)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=cancel)

    def __enter__(self) -> Drawing:
        return self

    def __exit__(self, kind: object, *_: object) -> None:
        self.close(cancel=kind is not None)
