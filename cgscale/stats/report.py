"""``build_report``: rebuild ``<campaign>/results/`` from the run directories alone.

Files (CSV: fixed float format ``%.12g``, NaN as an empty field, rows sorted; JSON: sorted
keys, NaN as ``null``; nothing time-dependent, so reruns on the same inputs give the same
bytes):

- ``samples.csv``: one row per usable done run (:data:`~cgscale.stats.campaign.SAMPLE_COLUMNS`);
- ``table3.csv`` / ``table3.md``: theory value and mean gradients per rule and h;
- ``errors.csv``: relative errors per rule, h and n (:data:`~cgscale.stats.campaign.ERROR_COLUMNS`);
- ``trend.csv``: error-vs-h trend per rule and n;
- ``rules.csv`` / ``rules.md``: error vs h of every rule in one table
  (:mod:`cgscale.stats.compare`);
- ``cost.csv`` / ``cost.md``: wall time, particles and steps per rule and h, measured and
  from the scaling engine (:mod:`cgscale.stats.cost`);
- ``curves.csv.gz``: every used run's loading curve, with its run id, rule, h and seed;
- ``summary.json``: all of the above plus provenance;
- ``fig4_force_strain.png``, ``fig5_error_vs_scale.png``, ``fig6_variance_vs_scale.png``,
  ``fig_rules_error_vs_scale.png``, ``fig_cost_vs_scale.png``.

Each run's ``curve.csv`` is (re)written into its run directory.

This module is light (no numpy, pandas or matplotlib): it decides from ``results/inputs.json``
whether ``results/`` is current and imports the builder (:mod:`cgscale.stats.build`) only
when it is not, so that a rerun with nothing changed costs a hash of its inputs.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import queue
import shutil
import threading
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from cgscale import __version__
from cgscale.fileio import batched_sync, replace_dir, staging_dir
from cgscale.fileio import write_text_atomic as write_text
from cgscale.layout import RUNS_DIR, STATEPOINT, RunDir
from cgscale.stats.entries import RunEntry, load_index

RESULTS_DIR = "results"
MEASURES_DIR = "measures"
STATEPOINT_FILE = STATEPOINT
#: Every used run's loading curve in one file, for reanalysis without the run directories.
CURVES_ARCHIVE = "curves.csv.gz"


@dataclass(frozen=True)
class ReportSummary:
    """What :func:`build_report` did."""

    campaign: str
    results_dir: Path
    measure: str
    used: tuple[str, ...]
    excluded: tuple[RunEntry, ...]
    files: tuple[Path, ...]
    notes: tuple[str, ...] = field(default_factory=tuple)
    cached: bool = False
    """True when ``results/`` was already built from the same inputs and was kept."""

    @property
    def n_used(self) -> int:
        return len(self.used)


#: ``results/inputs.json``: the hash of what the results were built from, and the summary
INPUTS_FILE = "inputs.json"
#: the files of a run directory the report itself writes (not inputs of the report)
REPORT_WRITES = frozenset({RunDir.CURVE, RunDir.STATE})


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    """sha256 of cgscale's own source (what the numbers are computed by), read once."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(__version__.encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def report_inputs_key(campaign_dir: Path, options: dict[str, Any]) -> str:
    """The hash of everything ``results/`` is computed from: cgscale's version and source,
    the report's options, the campaign's spec (analysis keys included) and run list, and of
    every run its ``statepoint.json`` (template declarations, parameters) and its record
    (``DONE.json``, ``FAILED.json``, ``INTERRUPTED.json``, or none)."""
    index = load_index(campaign_dir)
    digest = hashlib.sha256(_code_digest().encode())
    digest.update(json.dumps(options, sort_keys=True, default=str).encode())
    digest.update(json.dumps(index.get("spec"), sort_keys=True, default=str).encode())
    digest.update(json.dumps(index.get("runs"), sort_keys=True, default=str).encode())
    runs = campaign_dir / RUNS_DIR
    for run in index.get("runs") or []:
        run_dir = runs / str(run.get("run_id"))
        for name in (STATEPOINT_FILE, *RunDir.RECORDS):
            path = run_dir / name
            digest.update(f"{run.get('run_id')}/{name}:".encode())
            if path.is_file():
                digest.update(path.read_bytes())
        # the outputs LIGGGHTS wrote, by size and time (not the files the report writes)
        if run_dir.is_dir():
            for path in sorted(run_dir.iterdir()):
                if path.is_file() and path.name not in REPORT_WRITES and path.name[:1] != ".":
                    stat = path.stat()
                    digest.update(f"{path.name}:{stat.st_size}:{stat.st_mtime_ns};".encode())
    return digest.hexdigest()


def _cached(final: Path, key: str) -> ReportSummary | None:
    """The summary of ``results/`` if it was built from ``key`` and is whole, else None."""
    try:
        record = json.loads((final / INPUTS_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("key") != key:
        return None
    files = [final / str(name) for name in record.get("files") or ()]
    runs = final.parent / RUNS_DIR
    written = [runs / str(r) / RunDir.CURVE for r in record.get("used") or ()]
    if not files or not all(p.is_file() for p in (*files, *written)):
        return None
    return ReportSummary(
        campaign=str(record.get("campaign", "")),
        results_dir=final,
        measure=str(record.get("measure", "")),
        used=tuple(str(r) for r in record.get("used") or ()),
        excluded=tuple(RunEntry(**e) for e in record.get("excluded") or ()),
        files=tuple(files),
        notes=tuple(str(n) for n in record.get("notes") or ()),
        cached=True,
    )


def build_report(
    campaign_dir: str | Path,
    *,
    measure: str | None = None,
    window: tuple[float, float] | None = None,
    sample_counts: tuple[int, ...] | None = None,
    series: str | None = None,
    figures: bool = True,
    force: bool = False,
) -> ReportSummary:
    """Rebuild ``campaign_dir/results/`` (and every run's ``curve.csv``); idempotent.

    The new results are built beside the old ones and replace them only when complete: a
    bad option, an error, or nothing to report (:class:`NothingToReport`, no usable run)
    leaves ``results/`` as it was. The options are those of :func:`_build_report`.
    ``results/inputs.json`` records the hash of the inputs (:func:`report_inputs_key`):
    when they have not changed and every file is there, nothing is rebuilt
    (``cached=True``) unless ``force``.
    """
    final = Path(campaign_dir) / RESULTS_DIR
    options = {
        "measure": measure,
        "window": window,
        "sample_counts": sample_counts,
        "series": series,
        "figures": figures,
    }
    key = report_inputs_key(Path(campaign_dir), options)
    if not force:
        cached = _cached(final, key)
        if cached is not None:
            return cached
    staging = staging_dir(final)
    try:
        from cgscale.stats.build import _build_report
        from cgscale.stats.sweep import build_swept, sweep_points

        points = sweep_points(load_index(Path(campaign_dir)))
        # every file fsynced at once (the figures too), before results/ is replaced
        with batched_sync() as pending:
            if points:
                summary = build_swept(Path(campaign_dir), staging, points, _build_report, options)
            else:
                summary = _build_report(Path(campaign_dir), staging, **options)
            relative = [path.relative_to(staging).as_posix() for path in summary.files]
            record = {
                "key": key,
                "cgscale_version": __version__,
                "campaign": summary.campaign,
                "measure": summary.measure,
                "used": list(summary.used),
                "excluded": [e.to_json() for e in summary.excluded],
                "notes": list(summary.notes),
                "files": relative,
            }
            write_text(staging / INPUTS_FILE, json.dumps(record, indent=1, sort_keys=True) + "\n")
            pending.extend(summary.files)
        replace_dir(staging, final)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    moved = tuple(final / name for name in relative)
    return replace(summary, results_dir=final, files=moved)


class Preparation:
    """The report's work done while the campaign runs (``cgscale run``), in a thread of its
    own: first the import of the builder and the figures (pandas, scipy, matplotlib: the code
    of the campaign's start, and loaded by the time the last run ends), then the parse of
    each run as it finishes (:func:`cgscale.stats.campaign.prefetch`), so that the report
    after the last run starts at once and has one run to read. :meth:`finish` waits for it
    (before :func:`build_report`: the figure workers are forked from a single thread)."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[Path | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._work, name="cgscale-report", daemon=True)
        self._thread.start()

    def run_done(self, run_dir: Path) -> None:
        """Parse this finished run next."""
        self._queue.put(Path(run_dir))

    def finish(self) -> None:
        """Wait for what was asked so far (an error is the report's to raise, not this)."""
        self._queue.put(None)
        self._thread.join()

    def _work(self) -> None:
        try:
            import cgscale.stats.build
            import cgscale.stats.figures  # noqa: F401
            from cgscale.stats.campaign import prefetch
        except Exception:  # the report raises it again, where it is reported
            prefetch = None
        while (run_dir := self._queue.get()) is not None:
            if prefetch is None:
                continue
            # on an error the report parses that run itself (and says what is wrong)
            with contextlib.suppress(Exception):
                prefetch(run_dir)


#: Names that moved to :mod:`cgscale.stats.build` with the code that computes the tables,
#: still importable from here.
_MOVED = frozenset(
    {
        "EQ36_READING",
        "MEASURES_COLUMNS",
        "SERIES_READING",
        "THEORY_READING",
        "curves_archive",
        "measures_markdown",
        "measures_table",
        "table3_markdown",
        "_build_report",
        "_number",
        "_records",
    }
)


def __getattr__(name: str) -> Any:  # PEP 562: the builder imported on first use
    if name in _MOVED:
        from cgscale.stats import build

        return getattr(build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
