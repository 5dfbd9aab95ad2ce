"""Parsing throughput (log and dump local) side by side with lammps-logfile, and peak RSS.

Usage::

    python bench/bench_parse.py [--run-dir RUN] [--block-rows 600000] [--block-columns 11]
        [--size-mb 20] [--dump-mb 250] [--repeat 5] [--baseline DIR] [--tmp DIR]
        [--results bench/results/parse.md] [--json]

Takes the ``log.liggghts`` and ``contacts.dump`` of a finished biaxial run (``--run-dir``;
by default the h = 1 run of ``tests/campaigns/tiny.yaml`` is rendered and run in a temporary
directory, a few seconds) and makes, in a temporary directory:

- **one big thermo block** (the comparison that matters): the run's log up to its first
  thermo header, then that header's first ``--block-columns`` columns over ``--block-rows``
  rows (the run's rows cycled, the step counting on), then ``Loop time of``. 600,000 rows of
  the first 11 columns of the biaxial deck's thermo make the 64 MB block of issue 20;
- **a log of many blocks**: the run's log (one block per LIGGGHTS ``run``: 39 here) written
  again and again up to ``--size-mb``, which guards the other case against a slow-down;
- **a dump**: the run's ``contacts.dump`` written again and again up to ``--dump-mb``.

and measures, in one run, each reading in a fresh subprocess (its wall and CPU time around the
call alone, and its peak RSS, ``VmHWM``; an import-only subprocess gives the baseline RSS),
the readers interleaved and the best of ``--repeat`` taken:

- the block: ``cgscale.parse.read_log`` and ``lammps_logfile.read_log`` (lammps-logfile's
  fast reader: the block found in an mmap, then ``pandas.read_csv(sep=r"\\s+", engine="c")``;
  its ``File`` class builds the block's text with ``+=`` line by line, which takes 133 s for
  60,000 rows under CPython 3.11, so it is not the one to beat); the time ratio
  cgscale / lammps-logfile is the target (at most 1.0);
- the many-block log: both again (lammps-logfile once: it reads such logs at about 1 MB/s);
- the dump: ``cgscale.parse.read_dump_local`` over every frame, against 100 MB/s and 150 MB
  of peak RSS (the whole process, its imports too).

``--baseline DIR`` also measures the cgscale package found in ``DIR`` (for instance
``git archive HEAD cgscale | tar -x -C DIR``) on the same files, interleaved with the others:
before and after in one run. On a machine that other work keeps busy the wall times vary
from one repeat to the next; the CPU times, printed next to them, vary less.

The results go to ``--results`` (Markdown, with the machine's load when the run started).
``lammps-logfile`` is needed only here (``pip install lammps-logfile``, the ``bench`` extra);
without it the log comparison is skipped. Exit status 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BLOCK_RATIO_TARGET = 1.0  # cgscale's time / lammps-logfile's on the big block, at most
DUMP_TARGET_MBPS = 100.0
RSS_TARGET_MB = 150.0

CHILD = r"""
import json, sys, time
kind, path = sys.argv[1], sys.argv[2]
if kind == "log":
    from cgscale.parse import read_log
    read = lambda: len(read_log(path))
elif kind == "lammps":
    import lammps_logfile
    read = lambda: len(lammps_logfile.read_log(path))
elif kind == "dump":
    from cgscale.parse import read_dump_local
    def read():
        frames = entries = 0
        for frame in read_dump_local(path):
            frames += 1
            entries += len(frame.data)
        return entries
else:  # the imports of the readers only
    import cgscale.parse  # noqa: F401
    read = lambda: 0
import cgscale
wall, cpu = time.perf_counter(), time.process_time()
count = read()
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
# VmHWM is the peak RSS of this process image; ru_maxrss would count the parent's pages
# inherited over fork until exec
with open("/proc/self/status") as status:
    rss_kb = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
out = {"seconds": wall, "cpu_seconds": cpu, "count": count, "rss_mb": rss_kb / 1024}
print(json.dumps({**out, "cgscale": cgscale.__file__}))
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


def block_log(src: Path, dst: Path, n_rows: int, n_columns: int) -> int:
    """One thermo block of ``n_rows`` rows and the first ``n_columns`` columns of the first
    header of the log ``src``, after the text before that header; bytes written."""
    lines = src.read_text(encoding="utf-8").splitlines()
    at = next(k for k, line in enumerate(lines) if line.split()[:1] == ["Step"])
    header = lines[at].split()
    rows = [line.split() for line in lines[at + 1 :]]
    rows = [r for r in rows if len(r) == len(header) and r[0].isdigit()]
    n_columns = min(n_columns, len(header))
    with dst.open("w", encoding="utf-8") as out:
        out.write("".join(line + "\n" for line in lines[:at]))
        out.write("    " + " ".join(f"{name:>14s}" for name in header[:n_columns]) + " \n")
        # LIGGGHTS' thermo: the step right-aligned, each value followed by a space
        for i in range(n_rows):
            fields = rows[i % len(rows)][1:n_columns]
            out.write(f"{4 * i:8d} " + " ".join(fields) + " \n")
        out.write(f"Loop time of 12.5 on 1 procs for {4 * n_rows} steps with 205 atoms\n\n")
    return dst.stat().st_size


def child(kind: str, path: Path | str, package: Path) -> dict[str, float]:
    """One reading in a fresh interpreter with ``package`` (a directory holding ``cgscale``)
    first on the path; the child reports where its cgscale came from."""
    env = {"PYTHONPATH": str(package), "PATH": "/usr/bin:/bin"}
    # -P: the working directory is not put first on the path (it may hold another cgscale)
    out = subprocess.run(
        [sys.executable, "-P", "-c", CHILD, kind, str(path)],
        capture_output=True,
        text=True,
        check=False,
        env=env,
        cwd=Path(path).parent if kind != "none" else None,
    )
    if out.returncode != 0:
        raise SystemExit(f"{kind} reading of {path} failed:\n{out.stderr[-3000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    origin = Path(result.pop("cgscale")).resolve()
    if not origin.is_relative_to(package.resolve()):
        raise SystemExit(f"the child imported {origin}, not the cgscale of {package}")
    return result


def best(
    readers: dict[str, tuple[str, Path]], path: Path, repeat: int
) -> dict[str, dict[str, float]]:
    """Each reader ``name -> (kind, package)`` ``repeat`` times, interleaved: per reader the
    best wall and the best CPU time, and the largest peak RSS."""
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in readers}
    for _ in range(repeat):
        for name, (kind, package) in readers.items():
            runs[name].append(child(kind, path, package))
    return {
        name: {
            "seconds": min(r["seconds"] for r in rs),
            "cpu_seconds": min(r["cpu_seconds"] for r in rs),
            "rss_mb": max(r["rss_mb"] for r in rs),
            "count": rs[0]["count"],
        }
        for name, rs in runs.items()
    }


def other_liggghts() -> int:
    """How many LIGGGHTS processes are running now (someone else's: this runs none)."""
    count = 0
    for comm in Path("/proc").glob("[0-9]*/comm"):
        try:
            count += comm.read_text().strip() == "liggghts"
        except OSError:
            continue
    return count


def has_lammps_logfile() -> bool:
    try:
        import lammps_logfile  # noqa: F401
    except ImportError:
        return False
    return True


def measure(args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    run_dir = args.run_dir or make_run(tmp)
    ours: dict[str, tuple[str, Path]] = {"cgscale": ("log", ROOT)}
    if args.baseline is not None:
        ours["baseline"] = ("log", args.baseline.resolve())
    lammps = has_lammps_logfile()
    report: dict[str, Any] = {}

    block = tmp / "block.log"
    mb = block_log(run_dir / "log.liggghts", block, args.block_rows, args.block_columns) / 1e6
    readers = {**ours, **({"lammps_logfile": ("lammps", ROOT)} if lammps else {})}
    times = best(readers, block, args.repeat)
    block.unlink()
    report["block"] = {"mb": mb, "rows": args.block_rows, "readers": times}

    many = tmp / "many.log"
    mb = replicate(run_dir / "log.liggghts", many, args.size_mb) / 1e6
    times = best(ours, many, args.repeat)
    if lammps:
        times.update(best({"lammps_logfile": ("lammps", ROOT)}, many, 1))
    many.unlink()
    report["many"] = {"mb": mb, "readers": times}

    dump = tmp / "big.dump"
    mb = replicate(run_dir / "contacts.dump", dump, args.dump_mb) / 1e6
    dump_readers = {name: ("dump", package) for name, (_, package) in ours.items()}
    times = best(dump_readers, dump, args.repeat)
    dump.unlink()
    report["dump"] = {"mb": mb, "readers": times, "import_only": child("none", "-", ROOT)}
    return report


def summary(report: dict[str, Any]) -> dict[str, Any]:
    """The numbers the targets are about (best wall times), and whether each target is met."""
    block, many, dump = report["block"], report["many"], report["dump"]
    out: dict[str, Any] = {}
    for name, r in block["readers"].items():
        out[f"block_{name}_mbps"] = block["mb"] / r["seconds"]
        out[f"block_{name}_cpu_mbps"] = block["mb"] / r["cpu_seconds"]
    for name, r in many["readers"].items():
        out[f"many_{name}_mbps"] = many["mb"] / r["seconds"]
        out[f"many_{name}_cpu_mbps"] = many["mb"] / r["cpu_seconds"]
    for name, r in dump["readers"].items():
        out[f"dump_{name}_mbps"] = dump["mb"] / r["seconds"]
        out[f"dump_{name}_cpu_mbps"] = dump["mb"] / r["cpu_seconds"]
        out[f"dump_{name}_peak_rss_mb"] = r["rss_mb"]
    readers = block["readers"]
    if "lammps_logfile" in readers:
        for name in ("cgscale", "baseline"):
            if name in readers:
                ratio = readers[name]["seconds"] / readers["lammps_logfile"]["seconds"]
                cpu = readers[name]["cpu_seconds"] / readers["lammps_logfile"]["cpu_seconds"]
                out[f"block_{name}_time_ratio"] = ratio
                out[f"block_{name}_cpu_time_ratio"] = cpu
        out["block_ok"] = out["block_cgscale_time_ratio"] <= BLOCK_RATIO_TARGET
    out["dump_speed_ok"] = out["dump_cgscale_mbps"] >= DUMP_TARGET_MBPS
    out["dump_rss_ok"] = out["dump_cgscale_peak_rss_mb"] <= RSS_TARGET_MB
    return out


def markdown(report: dict[str, Any], numbers: dict[str, Any], context: str) -> str:
    def rows(part: str) -> list[str]:
        section = report[part]
        lines = []
        for name, r in section["readers"].items():
            mb = section["mb"]
            lines.append(
                f"| {name} | {r['seconds']:.3f} | {mb / r['seconds']:.1f} | "
                f"{r['cpu_seconds']:.3f} | {mb / r['cpu_seconds']:.1f} | {r['rss_mb']:.0f} |"
            )
        return lines

    head = [
        "| reader | best wall (s) | MB/s | best CPU (s) | MB per CPU-s | peak RSS (MB) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    block, many, dump = report["block"], report["many"], report["dump"]
    out = ["# Parsing throughput: cgscale and lammps-logfile", "", context, ""]
    out += [
        f"## One thermo block: {block['mb']:.1f} MB, {block['rows']:,} rows",
        "",
        *head,
        *rows("block"),
        "",
    ]
    if "block_cgscale_time_ratio" in numbers:
        verdict = "ok" if numbers["block_ok"] else "MISSED"
        out.append(
            f"Time ratio cgscale / lammps-logfile: **{numbers['block_cgscale_time_ratio']:.2f}** "
            f"(best wall; CPU {numbers['block_cgscale_cpu_time_ratio']:.2f}); target at most "
            f"{BLOCK_RATIO_TARGET:g}: {verdict}."
        )
        if "block_baseline_time_ratio" in numbers:
            out.append(
                f"The baseline's: {numbers['block_baseline_time_ratio']:.2f} "
                f"(CPU {numbers['block_baseline_cpu_time_ratio']:.2f})."
            )
        out.append("")
    out += [
        f"## A log of many blocks: {many['mb']:.1f} MB",
        "",
        "The run's log (one thermo block per LIGGGHTS `run`) written again and again; "
        "lammps-logfile read it once.",
        "",
        *head,
        *rows("many"),
        "",
        f"## dump local: {dump['mb']:.1f} MB",
        "",
        *head,
        *rows("dump"),
        "",
        f"Import-only RSS {dump['import_only']['rss_mb']:.0f} MB. "
        f"Targets: at least {DUMP_TARGET_MBPS:g} MB/s (best wall): "
        f"{numbers['dump_cgscale_mbps']:.1f}, "
        f"{'ok' if numbers['dump_speed_ok'] else 'MISSED'}; peak RSS at most {RSS_TARGET_MB:g} MB: "
        f"{numbers['dump_cgscale_peak_rss_mb']:.0f}, "
        f"{'ok' if numbers['dump_rss_ok'] else 'MISSED'}.",
        "",
    ]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run-dir", type=Path, help="a finished biaxial run directory")
    parser.add_argument("--block-rows", type=int, default=600_000, help="rows of the block")
    parser.add_argument("--block-columns", type=int, default=11, help="columns of the block")
    parser.add_argument("--size-mb", type=float, default=20.0, help="size of the many-block log")
    parser.add_argument("--dump-mb", type=float, default=250.0, help="size of the dump")
    parser.add_argument("--repeat", type=int, default=5, help="timings: best of")
    parser.add_argument("--baseline", type=Path, help="a directory with another cgscale")
    parser.add_argument("--tmp", type=Path, default=None, help="where the big files go")
    parser.add_argument(
        "--results",
        type=Path,
        default=ROOT / "bench" / "results" / "parse.md",
        help="where the Markdown report goes",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.baseline is not None and not (args.baseline / "cgscale" / "parse").is_dir():
        parser.error(f"--baseline {args.baseline}: no cgscale/parse in it")

    load = os.getloadavg()[0]
    busy = other_liggghts()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    with tempfile.TemporaryDirectory(dir=args.tmp, prefix="bench_parse.") as tmpdir:
        report = measure(args, Path(tmpdir))
    numbers = summary(report)
    command = " ".join(["bench/bench_parse.py", *(argv if argv is not None else sys.argv[1:])])
    context = (
        f"Made by `{command}` on {started}: {os.cpu_count()} cores, load average {load:.2f} "
        f"and {busy} other LIGGGHTS processes running when it started. Each reading ran in a "
        f"fresh subprocess, the readers interleaved, best of {args.repeat}; wall and CPU time "
        "around the call alone (not the interpreter's start), peak RSS of the whole process."
    )
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(markdown(report, numbers, context), encoding="utf-8")
    if args.json:
        print(json.dumps({"report": report, "summary": numbers}))
    else:
        print(markdown(report, numbers, context))
        print(f"wrote {args.results}")
    ok = all(v for k, v in numbers.items() if k.endswith("_ok"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
