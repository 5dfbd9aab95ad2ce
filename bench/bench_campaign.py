"""Campaign execution overhead, measured side by side in one run.

    .venv/bin/python bench/bench_campaign.py [--json] [--keep DIR]

1. Parallel efficiency: `cgscale run` of 8 tiny runs (tests/campaigns/tiny8.yaml) with 2
   workers, against the sum of the runs' own LIGGGHTS wall times (DONE.json wall_s) / 2.
   Target: at most 1.1 x (sum / 2) + 3 s.
2. Resume: a zero-change rerun of a finished 100-run campaign (tiny runs of 100 seeds, loading
   cut to 0.1 % strain so the first pass is quick) must decide that all are done in <= 2 s.

Both runs are real: the real `liggghts`, through the `cgscale` command, as a user runs it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cgscale(*args: str) -> float:
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    took = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"cgscale {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}")
    return took


def _sum_wall(campaign_dir: Path) -> tuple[float, int]:
    walls = [json.loads(p.read_text())["wall_s"] for p in campaign_dir.glob("runs/*/DONE.json")]
    return sum(walls), len(walls)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--keep", type=Path, default=None, help="keep the campaigns here")
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="cgscale-bench-"))
    work.mkdir(parents=True, exist_ok=True)

    tiny8 = ROOT / "tests" / "campaigns" / "tiny8.yaml"
    total = _cgscale("run", str(tiny8), "--out", str(work / "p"), "--workers", "2", "--quiet")
    liggghts_sum, n = _sum_wall(work / "p" / "tiny8")
    ideal = liggghts_sum / 2
    bound = 1.1 * ideal + 3.0

    hundred = work / "hundred.yaml"
    text = (ROOT / "tests" / "campaigns" / "tiny.yaml").read_text()
    text = text.replace("campaign: tiny", "campaign: hundred").replace("seeds: 1", "seeds: 100")
    text = text.replace("max_axial_strain: 0.01", "max_axial_strain: 0.001")
    text = text.replace("strain_window: [0.0, 0.005]", "strain_window: [0.0, 0.0005]")
    hundred.write_text(text)
    first = _cgscale("run", str(hundred), "--out", str(work / "h"), "--workers", "2", "--quiet")
    _, n_hundred = _sum_wall(work / "h" / "hundred")
    rerun = min(
        _cgscale("run", str(hundred), "--out", str(work / "h"), "--quiet") for _ in range(3)
    )
    result = {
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
    if args.json:
        print(json.dumps(result, indent=2))
    else:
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
    if not (result["parallel"]["ok"] and result["resume"]["ok"]):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
