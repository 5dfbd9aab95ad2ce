"""Campaign execution overhead, measured side by side in one run.

    .venv/bin/python bench/bench_campaign.py [--json] [--keep DIR] [--only smoke]

1. Parallel efficiency: `cgscale run` of 8 tiny runs (tests/campaigns/tiny8.yaml) with 2
   workers, against the sum of the runs' own LIGGGHTS wall times (DONE.json wall_s) / 2.
   Target: at most 1.1 x (sum / 2) + 3 s.
2. Resume: a zero-change rerun of a finished 100-run campaign (tiny runs of 100 seeds, loading
   cut to 0.1 % strain, without the ramp, so the first pass is quick) must decide that all are
   done in <= 2 s.
3. The smoke campaign (campaigns/smoke.yaml, 6 runs, 2 workers: `make demo`) from nothing,
   report included, against its LIGGGHTS busy time (issue 20 item 1): the time at least one
   LIGGGHTS process of its runs was running (a biaxial2d run is two: the preparation, then
   the loading). Measured: the campaign's wall time; the time outside LIGGGHTS (before the
   first LIGGGHTS process starts plus after the last one ends); then a zero-change rerun of
   the finished campaign (best of 3) and `cgscale status` of it (best of 3), each with its
   CPU time (user + system: what a busy machine does not inflate). Every time is also given
   as a ratio to the busy time. Targets: the campaign at most 1.15 x busy + 3 s, outside
   LIGGGHTS at most 3 s, the rerun at most 1 s, status at most 0.5 s.

Every run is real: the real `liggghts`, through the `cgscale` command, as a user runs it.
The LIGGGHTS intervals come from the records: a loading's `started` / `finished` (DONE.json)
and a preparation's end (`created` of its PREPARED.json, written just after it; its start
that minus its `wall_s`).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "campaigns" / "smoke.yaml"
#: issue 20 item 1: the smoke campaign's targets
SMOKE_FACTOR, SMOKE_PLUS_S = 1.15, 3.0
OUTSIDE_TARGET_S, RERUN_TARGET_S, STATUS_TARGET_S = 3.0, 1.0, 0.5


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _command(*args: str) -> tuple[float, float, float, float, str]:
    """``cgscale ARGS`` as a user runs it: (wall s, CPU s, wall-clock start, end, stdout)."""
    cpu = _children_cpu()
    began = time.time()
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    took = time.perf_counter() - start
    ended = time.time()
    if proc.returncode != 0:
        raise SystemExit(f"cgscale {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}")
    return took, _children_cpu() - cpu, began, ended, proc.stdout


def _cgscale(*args: str) -> float:
    return _command(*args)[0]


def _stamp(text: str) -> float:
    return dt.datetime.fromisoformat(text).timestamp()


def liggghts_intervals(campaign_dir: Path) -> list[tuple[float, float]]:
    """Every LIGGGHTS process of the campaign's done runs as (start, end), wall-clock s."""
    spans = []
    for path in sorted(campaign_dir.glob("runs/*/DONE.json")):
        done = json.loads(path.read_text())
        spans.append((_stamp(done["started"]), _stamp(done["finished"])))
        prepared = done.get("prepared") or {}
        if prepared and not prepared.get("reused"):
            record = Path(str(prepared["directory"])) / "PREPARED.json"
            created = _stamp(json.loads(record.read_text())["created"])
            spans.append((created - float(prepared["wall_s"]), created))
    return spans


def union_length(spans: list[tuple[float, float]]) -> float:
    """The time covered by at least one of ``spans``."""
    total, end = 0.0, -float("inf")
    for a, b in sorted(spans):
        if b <= end:
            continue
        total += b - max(a, end)
        end = b
    return total


def other_liggghts() -> int:
    """LIGGGHTS processes running now (not the benchmark's: it starts none before)."""
    count = 0
    for comm in Path("/proc").glob("[0-9]*/comm"):
        try:
            count += comm.read_text().strip() == "liggghts"
        except OSError:
            continue
    return count


def smoke(work: Path) -> dict:
    """The smoke campaign from nothing, its zero-change rerun and its status (part 3)."""
    out = work / "s"
    total, cpu, began, ended, _ = _command("run", str(SMOKE), "--out", str(out), "--quiet")
    campaign = out / "smoke"
    spans = liggghts_intervals(campaign)
    busy = union_length(spans)
    first, last = min(a for a, _ in spans), max(b for _, b in spans)
    before, after = first - began, ended - last
    outside = before + after
    reruns = [_command("run", str(SMOKE), "--out", str(out), "--quiet") for _ in range(3)]
    rerun = min(reruns, key=lambda r: r[0])
    statuses = [_command("status", str(campaign)) for _ in range(3)]
    status = min(statuses, key=lambda r: r[0])
    bound = SMOKE_FACTOR * busy + SMOKE_PLUS_S
    return {
        "runs": len(list(campaign.glob("runs/*/DONE.json"))),
        "liggghts_processes": len(spans),
        "campaign_wall_s": round(total, 2),
        "campaign_cpu_s": round(cpu, 2),
        "liggghts_busy_s": round(busy, 2),
        "liggghts_span_s": round(last - first, 2),
        "liggghts_sum_s": round(sum(b - a for a, b in spans), 2),
        "before_first_s": round(before, 2),
        "after_last_s": round(after, 2),
        "outside_liggghts_s": round(outside, 2),
        "rerun_s": round(rerun[0], 3),
        "rerun_cpu_s": round(rerun[1], 3),
        "rerun_report_kept": all("unchanged inputs: kept" in r[4] for r in reruns),
        "status_s": round(status[0], 3),
        "status_cpu_s": round(status[1], 3),
        "ratio_campaign": round(total / busy, 3),
        "ratio_outside": round(outside / busy, 3),
        "ratio_rerun": round(rerun[0] / busy, 4),
        "ratio_status": round(status[0] / busy, 4),
        "bound_s": round(bound, 2),
        "ok_campaign": total <= bound,
        "ok_outside": outside <= OUTSIDE_TARGET_S,
        "ok_rerun": rerun[0] <= RERUN_TARGET_S,
        "ok_status": status[0] <= STATUS_TARGET_S,
    }


def _sum_wall(campaign_dir: Path) -> tuple[float, int]:
    walls = [json.loads(p.read_text())["wall_s"] for p in campaign_dir.glob("runs/*/DONE.json")]
    return sum(walls), len(walls)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--keep", type=Path, default=None, help="keep the campaigns here")
    parser.add_argument(
        "--only", choices=("smoke",), default=None, help="only part 3 (the smoke campaign)"
    )
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="cgscale-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    machine = {
        "cores": len(os.sched_getaffinity(0)),
        "load_average": round(os.getloadavg()[0], 2),
        "other_liggghts": other_liggghts(),
    }
    if args.only == "smoke":
        result = {"machine": machine, "smoke": smoke(work)}
        _print(result, args.json)
        if not all(v for k, v in result["smoke"].items() if k.startswith("ok_")):
            raise SystemExit(1)
        return

    tiny8 = ROOT / "tests" / "campaigns" / "tiny8.yaml"
    total = _cgscale("run", str(tiny8), "--out", str(work / "p"), "--workers", "2", "--quiet")
    liggghts_sum, n = _sum_wall(work / "p" / "tiny8")
    ideal = liggghts_sum / 2
    bound = 1.1 * ideal + 3.0

    hundred = work / "hundred.yaml"
    text = (ROOT / "tests" / "campaigns" / "tiny.yaml").read_text()
    text = text.replace("campaign: tiny", "campaign: hundred").replace("seeds: 1", "seeds: 100")
    # loading cut to 0.1 % strain: no ramp (its 30 transits would outlast the loading)
    text = text.replace("max_axial_strain: 0.01", "max_axial_strain: 0.001\n  ramp_transits: 0")
    text = text.replace("strain_window: [0.0, 0.005]", "strain_window: [0.0, 0.0005]")
    hundred.write_text(text)
    first = _cgscale("run", str(hundred), "--out", str(work / "h"), "--workers", "2", "--quiet")
    _, n_hundred = _sum_wall(work / "h" / "hundred")
    rerun = min(
        _cgscale("run", str(hundred), "--out", str(work / "h"), "--quiet") for _ in range(3)
    )
    result = {
        "machine": machine,
        "parallel": {
            "runs": n,
            "workers": 2,
            "campaign_wall_s": round(total, 2),
            "sum_liggghts_wall_s": round(liggghts_sum, 2),
            "ideal_s": round(ideal, 2),
            "bound_s": round(bound, 2),
            "ratio_to_ideal": round(total / ideal, 3),
            "ok": total <= bound,
        },
        "resume": {
            "runs": n_hundred,
            "first_pass_s": round(first, 2),
            "zero_change_rerun_s": round(rerun, 3),
            "target_s": 2.0,
            "ratio_to_target": round(rerun / 2.0, 3),
            "ok": rerun <= 2.0,
        },
    }
    result["smoke"] = smoke(work)
    _print(result, args.json)
    ok = result["parallel"]["ok"] and result["resume"]["ok"]
    if not (ok and all(v for k, v in result["smoke"].items() if k.startswith("ok_"))):
        raise SystemExit(1)


def _print(result: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(result, indent=2))
        return
    m = result["machine"]
    print(
        f"machine: {m['cores']} cores, load average {m['load_average']}, "
        f"{m['other_liggghts']} other LIGGGHTS processes running at the start"
    )
    if "parallel" in result:
        p, r = result["parallel"], result["resume"]
        print(
            f"parallel: {p['runs']} runs, 2 workers: {p['campaign_wall_s']} s; sum of LIGGGHTS "
            f"wall times / 2 = {p['ideal_s']} s; ratio {p['ratio_to_ideal']}; "
            f"bound 1.1 x ideal + 3 s = {p['bound_s']} s: {'ok' if p['ok'] else 'MISSED'}"
        )
        print(
            f"resume: zero-change rerun of {r['runs']} finished runs: {r['zero_change_rerun_s']} s"
            f" (target 2 s, ratio {r['ratio_to_target']}): {'ok' if r['ok'] else 'MISSED'}"
        )
    s = result["smoke"]

    def verdict(key: str) -> str:
        return "ok" if s[key] else "MISSED"

    print(
        f"smoke: {s['runs']} runs ({s['liggghts_processes']} LIGGGHTS processes), 2 workers: "
        f"{s['campaign_wall_s']} s ({s['campaign_cpu_s']} s CPU, LIGGGHTS included); LIGGGHTS "
        f"busy {s['liggghts_busy_s']} s (span {s['liggghts_span_s']} s, sum "
        f"{s['liggghts_sum_s']} s); ratio {s['ratio_campaign']}; bound 1.15 x busy + 3 s = "
        f"{s['bound_s']} s: {verdict('ok_campaign')}"
    )
    print(
        f"smoke: outside LIGGGHTS {s['outside_liggghts_s']} s (before the first "
        f"{s['before_first_s']} s + after the last {s['after_last_s']} s), ratio "
        f"{s['ratio_outside']} (target 3 s): {verdict('ok_outside')}"
    )
    print(
        f"smoke: zero-change rerun {s['rerun_s']} s ({s['rerun_cpu_s']} s CPU; report kept: "
        f"{s['rerun_report_kept']}), ratio {s['ratio_rerun']} (target 1 s): "
        f"{verdict('ok_rerun')}"
    )
    print(
        f"smoke: status of {s['runs']} runs {s['status_s']} s ({s['status_cpu_s']} s CPU), "
        f"ratio {s['ratio_status']} (target 0.5 s): {verdict('ok_status')}"
    )


if __name__ == "__main__":
    main()
