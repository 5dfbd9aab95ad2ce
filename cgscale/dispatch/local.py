"""Run a campaign on this machine: N LIGGGHTS processes at a time, resumable, stoppable.

- Only runs without a valid ``DONE.json`` are run; a finished run is never re-executed or
  overwritten (``DONE.json`` is written atomically, so a kill -9 at any moment loses none).
- A failed run is retried up to ``retries`` times; each attempt keeps its own outputs.
- :meth:`LocalCampaign.stop` (called from the SIGINT/SIGTERM handler of the CLI) stops every
  running LIGGGHTS, whose runs are recorded as interrupted, and starts nothing new.
- The campaign lock refuses a second concurrent run on the same directory.
- **Fail fast**: when the first :data:`FAIL_FAST_RUNS` runs to finish in a ``cgscale run`` all
  fail for the same deterministic reason (the same message once its numbers are set aside:
  a porosity the material cannot hold, a deck error; not a timeout, a signal or an
  interruption) and none has succeeded, no new run is started: the running ones finish,
  :attr:`CampaignResult.stopped` says why in one line. ``keep_going=True`` runs them all.

Progress is reported through a callback of :class:`Event` objects; the CLI draws it.
"""

from __future__ import annotations

import re
import statistics
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from cgscale.deck.render import Rendered, campaign_dir, render_campaign
from cgscale.dispatch.errors import DispatchError, RecordError
from cgscale.dispatch.lock import acquire
from cgscale.dispatch.run_one import RunOutcome, run_one
from cgscale.spec.models import CampaignSpec

#: the first this many finished runs failing alike stop the campaign (unless keep_going)
FAIL_FAST_RUNS = 2
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def failure_shape(outcome: RunOutcome | None, error: str | None = None) -> str | None:
    """The reason of a failure with its numbers set aside, or None if it need not repeat
    (a timeout, a signal, an interruption: the machine's, not the campaign's)."""
    if error is not None:
        return None  # a record cgscale could not trust: not the simulation's
    if outcome is None or outcome.status != "failed" or not outcome.reason:
        return None
    record = outcome.record or {}
    if record.get("timed_out") or record.get("signal"):
        return None
    return _NUMBER.sub("#", outcome.reason)


@dataclass(frozen=True)
class Event:
    """Something happened to a run: ``kind`` is started, done, failed, retry or interrupted."""

    kind: str
    run: Rendered
    outcome: RunOutcome | None
    progress: Progress


@dataclass
class Progress:
    total: int
    already_done: int = 0
    done: int = 0
    failed: int = 0
    running: int = 0
    interrupted: int = 0
    wall_times: list[float] = field(default_factory=list)
    started_at: float = field(default_factory=time.monotonic)
    workers: int = 1
    remaining_cost: float = 0.0
    """Expected cost (particles x planned steps) of the runs not finished yet."""
    finished_cost: float = 0.0
    """Expected cost of the runs measured so far (their wall times are in ``wall_times``)."""

    @property
    def finished(self) -> int:
        return self.already_done + self.done + self.failed

    def eta_s(self) -> float | None:
        """Remaining expected cost x measured seconds per unit cost / workers.

        Runs differ in cost by orders of magnitude across h (particles ~ h^-2, steps ~ h^-1
        in coarse graining), so the measured time per particle-step, not per run, is
        extrapolated. None before a run has finished.
        """
        if not self.wall_times:
            return None
        if self.finished_cost > 0:
            rate = sum(self.wall_times) / self.finished_cost
            return self.remaining_cost * rate / max(1, self.workers)
        remaining = self.total - self.finished
        return remaining * statistics.fmean(self.wall_times) / max(1, self.workers)


def expected_cost(run: Rendered) -> float:
    """Particles x planned steps (the template's ``run.planned_steps``) of a run."""
    return float(run.plan.n_particles) * max(1, run.plan.planned_steps)


@dataclass(frozen=True)
class RunResult:
    run: Rendered
    outcome: RunOutcome | None
    attempts: int
    error: str | None = None
    """A problem that kept cgscale from running it at all (e.g. an invalid DONE.json)."""

    @property
    def status(self) -> str:
        if self.outcome is None:
            return "failed"
        return self.outcome.status

    @property
    def reason(self) -> str | None:
        return self.error or (self.outcome.reason if self.outcome else None)


@dataclass(frozen=True)
class CampaignResult:
    campaign_dir: Path
    results: list[RunResult]
    total: int
    interrupted: bool
    took_over_from: dict | None
    wall_s: float
    stopped: str | None = None
    """Why no new run was started (fail fast), in one line; None when every run was tried."""

    @property
    def failures(self) -> list[RunResult]:
        return [r for r in self.results if r.status == "failed"]

    @property
    def all_done(self) -> bool:
        return (
            not self.interrupted
            and len(self.results) == self.total
            and all(r.status == "done" for r in self.results)
        )


class LocalCampaign:
    """One ``cgscale run`` of a campaign on this machine."""

    def __init__(
        self,
        spec: CampaignSpec,
        out: Path,
        *,
        workers: int | None = None,
        retries: int = 0,
        liggghts: str = "liggghts",
        on_event: Callable[[Event], None] | None = None,
        keep_going: bool = False,
    ) -> None:
        self.spec = spec
        self.keep_going = keep_going
        self._stopped: str | None = None
        self.out = out
        self.workers = spec.execution.workers if workers is None else workers
        if self.workers < 1:
            raise DispatchError(f"the number of workers must be at least 1, got {self.workers}")
        if retries < 0:
            raise DispatchError(f"the number of retries must be >= 0, got {retries}")
        self.retries = retries
        self.liggghts = liggghts
        self.on_event = on_event or (lambda event: None)
        self._cancel = threading.Event()
        self._lock = threading.Lock()

    def stop(self) -> None:
        """Stop: kill running LIGGGHTS processes (their runs become interrupted), start none."""
        self._cancel.set()

    @property
    def stopping(self) -> bool:
        return self._cancel.is_set()

    def _emit(self, kind: str, run: Rendered, outcome: RunOutcome | None, p: Progress) -> None:
        with self._lock:
            self.on_event(Event(kind, run, outcome, p))

    def _attempt(self, run: Rendered, progress: Progress) -> RunOutcome:
        with self._lock:
            progress.running += 1
        self._emit("started", run, None, progress)
        try:
            return run_one(
                run.run_dir,
                liggghts=self.liggghts,
                mpi_ranks=self.spec.execution.mpi_ranks,
                timeout=self.spec.execution.timeout,
                launcher=self.spec.execution.launcher,
                cancel=self._cancel,
            )
        finally:
            with self._lock:
                progress.running -= 1

    def run(self) -> CampaignResult:
        t0 = time.monotonic()
        root = campaign_dir(self.out, self.spec)
        with acquire(root) as lock:
            rendered = render_campaign(self.spec, self.out)
            todo = [r for r in rendered if r.written]
            progress = Progress(total=len(rendered), workers=self.workers)
            results: dict[str, RunResult] = {}
            for r in rendered:
                if not r.written:  # DONE.json present: check it without running anything
                    try:
                        outcome = run_one(r.run_dir, liggghts=self.liggghts, cancel=self._cancel)
                    except RecordError as exc:
                        results[r.plan.run_id] = RunResult(r, None, 0, error=str(exc))
                        progress.failed += 1
                        continue
                    results[r.plan.run_id] = RunResult(r, outcome, 0)
                    progress.already_done += 1
            progress.remaining_cost = sum(expected_cost(r) for r in todo)
            if rendered:
                self._emit("resumed", rendered[0], None, progress)
            self._execute(todo, progress, results)
            ordered = [results[r.plan.run_id] for r in rendered if r.plan.run_id in results]
            return CampaignResult(
                campaign_dir=root,
                results=ordered,
                total=len(rendered),
                interrupted=self.stopping,
                took_over_from=lock.previous,
                wall_s=time.monotonic() - t0,
                stopped=self._stopped,
            )

    def _execute(
        self, todo: list[Rendered], progress: Progress, results: dict[str, RunResult]
    ) -> None:
        attempts: dict[str, int] = {}
        queue = list(todo)
        first: list[str | None] = []  # the shapes of the first runs to finish, None if done

        def judge(shape: str | None, reason: str | None) -> None:
            """Fail fast: the first FAIL_FAST_RUNS to finish failed alike, none succeeded."""
            if self.keep_going or len(first) >= FAIL_FAST_RUNS:
                return
            first.append(shape)
            if (
                len(first) == FAIL_FAST_RUNS
                and first[0] is not None
                and all(f == first[0] for f in first)
                and queue
            ):
                self._stopped = (
                    f"stopped after the first {FAIL_FAST_RUNS} runs failed alike ({reason}); "
                    f"{len(queue)} runs not started; --keep-going runs them anyway"
                )

        with ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="cgscale-run") as pool:
            active: dict[Future[RunOutcome], Rendered] = {}
            while queue or active:
                while (
                    queue
                    and len(active) < self.workers
                    and not self.stopping
                    and self._stopped is None
                ):
                    run = queue.pop(0)
                    attempts[run.plan.run_id] = attempts.get(run.plan.run_id, 0) + 1
                    active[pool.submit(self._attempt, run, progress)] = run
                if not active:
                    break
                finished, _ = wait(active, timeout=0.2, return_when=FIRST_COMPLETED)
                for future in finished:
                    run = active.pop(future)
                    rid = run.plan.run_id
                    try:
                        outcome = future.result()
                    except RecordError as exc:
                        results[rid] = RunResult(run, None, attempts[rid], error=str(exc))
                        progress.failed += 1
                        self._emit("failed", run, None, progress)
                        judge(None, None)
                        continue
                    cost = expected_cost(run)
                    if outcome.status != "interrupted" and attempts[rid] == 1:
                        judge(failure_shape(outcome), outcome.reason)
                    if outcome.status == "done":
                        progress.done += 1
                        progress.wall_times.append(float(outcome.record.get("wall_s") or 0.0))
                        progress.finished_cost += cost
                        progress.remaining_cost -= cost
                        results[rid] = RunResult(run, outcome, attempts[rid])
                        self._emit("done", run, outcome, progress)
                    elif outcome.status == "interrupted":
                        progress.interrupted += 1
                        results[rid] = RunResult(run, outcome, attempts[rid])
                        self._emit("interrupted", run, outcome, progress)
                    elif attempts[rid] <= self.retries and not self.stopping:
                        queue.append(run)
                        self._emit("retry", run, outcome, progress)
                    else:
                        progress.failed += 1
                        progress.remaining_cost -= cost
                        results[rid] = RunResult(run, outcome, attempts[rid])
                        self._emit("failed", run, outcome, progress)
