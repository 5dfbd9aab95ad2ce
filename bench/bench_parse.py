"""Parsing throughput (log and dump local) side by side with lammps-logfile, and peak RSS.

Usage::

    python bench/bench_parse.py [--run-dir RUN] [--size-mb 100] [--dump-mb 1024] [--json]

Takes the ``log.liggghts`` and ``contacts.dump`` of a finished biaxial run (``--run-dir``;
by default the h = 1 run of ``tests/campaigns/tiny.yaml`` is rendered and run in a temporary
directory, about 3 s), replicates them in a temporary directory to ``--size-mb`` (the log)
and ``--dump-mb`` (the dump), and measures in one run:

- the log: ``cgscale.parse.read_log`` and ``lammps_logfile.File`` on the same file, MB/s each
  and their ratio (> 1: cgscale is faster);
- the dump: ``cgscale.parse.read_dump_local`` over every frame, in a fresh subprocess whose
  peak RSS (``VmHWM`` of ``/proc/self/status``) is compared with the 300 MB target and whose
  MB/s with the 50 MB/s target; an import-only subprocess gives the baseline RSS.

``lammps-logfile`` is needed only here (``pip install lammps-logfile``); without it the log
comparison is skipped. Exit status 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
try:
    import cgscale  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from cgscale.parse import read_log  # noqa: E402

RSS_TARGET_MB = 300.0
DUMP_TARGET_MBPS = 50.0

CHILD = """
import json, sys, time
from cgscale.parse import read_dump_local
path = sys.argv[1]
start = time.perf_counter()
frames = entries = 0
if path != "-":
    for frame in read_dump_local(path):
        frames += 1
        entries += len(frame.data)
seconds = time.perf_counter() - start
# VmHWM is the peak RSS of this process image; ru_maxrss would count the parent's pages
# inherited over fork until exec
with open("/proc/self/status") as status:
    rss_kb = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
out = {"seconds": seconds, "frames": frames, "entries": entries, "rss_mb": rss_kb / 1024}
print(json.dumps(out))
"""


def make_run(tmp: Path) -> Path:
    """Render and run the h = 1, seed 0 run of the tiny campaign; its run directory."""
    from cgscale.deck.render import render_run
    from cgscale.dispatch.run_one import run_one
    from cgscale.expand import expand
    from cgscale.spec.load import load_campaign

    spec = load_campaign(ROOT / "tests" / "campaigns" / "tiny.yaml")
    plan = expand(spec)[0]
    rendered = render_run(spec, plan, tmp / "run")
    outcome = run_one(rendered.run_dir, timeout=300)
    if not outcome.ok:
        raise SystemExit(f"the tiny run failed: {outcome.reason}")
    return rendered.run_dir


def replicate(src: Path, dst: Path, size_mb: float) -> int:
    """Write ``src`` to ``dst`` repeatedly until it holds at least ``size_mb``; bytes written."""
    data = src.read_bytes()
    if not data.endswith(b"\n"):
        data += b"\n"
    target = int(size_mb * 1e6)
    written = 0
    with dst.open("wb") as out:
        while written < target:
            out.write(data)
            written += len(data)
    return written


def best_of(repeat: int, func: object) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def child(path: str) -> dict[str, float]:
    env_path = str(ROOT)
    out = subprocess.run(
        [sys.executable, "-c", CHILD, path],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"},
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run-dir", type=Path, help="a finished biaxial run directory")
    parser.add_argument("--size-mb", type=float, default=100.0, help="size of the log")
    parser.add_argument("--dump-mb", type=float, default=1024.0, help="size of the dump")
    parser.add_argument("--repeat", type=int, default=1, help="log timings: best of")
    parser.add_argument("--tmp", type=Path, default=None, help="where the big files go")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(dir=args.tmp, prefix="bench_parse.") as tmpdir:
        tmp = Path(tmpdir)
        run_dir = args.run_dir or make_run(tmp)
        log = tmp / "big.log"
        log_bytes = replicate(run_dir / "log.liggghts", log, args.size_mb)
        mb = log_bytes / 1e6

        rows: dict[str, float] = {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours_s = best_of(args.repeat, lambda: read_log(log))
        rows["log_cgscale_mbps"] = mb / ours_s
        try:
            import lammps_logfile
        except ImportError:
            lammps_logfile = None
        if lammps_logfile is not None:
            theirs_s = best_of(args.repeat, lambda: lammps_logfile.File(str(log)))
            rows["log_lammps_logfile_mbps"] = mb / theirs_s
            rows["log_speed_ratio"] = theirs_s / ours_s
        log.unlink()

        dump = tmp / "big.dump"
        dump_bytes = replicate(run_dir / "contacts.dump", dump, args.dump_mb)
        base = child("-")
        measured = child(str(dump))
        dump.unlink()
        dmb = dump_bytes / 1e6
        rows.update(
            {
                "dump_mbps": dmb / measured["seconds"],
                "dump_speed_target_ratio": (dmb / measured["seconds"]) / DUMP_TARGET_MBPS,
                "dump_peak_rss_mb": measured["rss_mb"],
                "import_only_rss_mb": base["rss_mb"],
                "dump_rss_target_ratio": measured["rss_mb"] / RSS_TARGET_MB,
                "dump_frames": measured["frames"],
                "dump_entries": measured["entries"],
            }
        )
    report = {
        "log_mb": round(mb, 1),
        "dump_mb": round(dmb, 1),
        "rss_target_mb": RSS_TARGET_MB,
        "dump_target_mbps": DUMP_TARGET_MBPS,
        **{k: round(v, 3) if isinstance(v, float) else v for k, v in rows.items()},
    }
    ok = report["dump_rss_target_ratio"] <= 1.0 and report["dump_speed_target_ratio"] >= 1.0
    if args.json:
        print(json.dumps(report))
    else:
        print(f"log  {mb:8.1f} MB: cgscale {rows['log_cgscale_mbps']:7.1f} MB/s", end="")
        if "log_lammps_logfile_mbps" in rows:
            print(
                f", lammps-logfile {rows['log_lammps_logfile_mbps']:7.1f} MB/s, "
                f"ratio {rows['log_speed_ratio']:.2f} (> 1: cgscale faster)"
            )
        else:
            print(" (lammps-logfile not installed: no comparison)")
        print(
            f"dump {dmb:8.1f} MB: {rows['dump_mbps']:7.1f} MB/s "
            f"(target {DUMP_TARGET_MBPS:g}, ratio {rows['dump_speed_target_ratio']:.2f}); "
            f"peak RSS {rows['dump_peak_rss_mb']:.0f} MB (import only "
            f"{rows['import_only_rss_mb']:.0f} MB; target {RSS_TARGET_MB:g} MB, ratio "
            f"{rows['dump_rss_target_ratio']:.2f})"
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
