"""When each run of a campaign ran, from its run records, into a committed ``timeline.csv``.

    .venv/bin/python docs/results/paper/timeline.py runs/paper [--out docs/results/paper]

Reads ``RUNS/runs/*/DONE.json`` (every finished run: its start and finish, its wall time
and its ``prepared`` record: whether the run made its prepared state or reused one, and the
preparation's own steps and wall time) and each run's packing seed (``statepoint.json``),
and writes ``timeline.csv``, one row per run: ``run_id, h, seed, packing_seed, started,
finished, wall_s, steps, prepared_key, prepared_made, preparation_steps,
preparation_wall_s``. ``preparation_wall_s`` is the wall time of the
preparation the run itself made (0 when it reused a state). The study's wall time and where
it went (``quasistatic.py``) are computed from this file, so they are recomputable from
committed files; the run directories themselves are not committed.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent


def timeline(runs_dir: Path) -> pd.DataFrame:
    rows = []
    for done in sorted((runs_dir / "runs").glob("*/DONE.json")):
        record = json.loads(done.read_text(encoding="utf-8"))
        point = json.loads((done.parent / "statepoint.json").read_text(encoding="utf-8"))
        prepared = record.get("prepared") or {}
        made = bool(prepared) and not prepared.get("reused", False)
        rows.append(
            {
                "run_id": record["run_id"],
                "h": point["factor"],
                "seed": point["seed"],
                "packing_seed": point["packing_seed"],
                "started": record["started"],
                "finished": record["finished"],
                "wall_s": record["wall_s"],
                "steps": record["steps"],
                "prepared_key": prepared.get("key", ""),
                "prepared_made": made,
                "preparation_steps": prepared.get("steps", 0),
                "preparation_wall_s": prepared.get("wall_s", 0.0) if made else 0.0,
            }
        )
    if not rows:
        raise SystemExit(f"{runs_dir}/runs/*/DONE.json: no finished run")
    return pd.DataFrame(rows).sort_values(["h", "seed"]).reset_index(drop=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, help="the campaign's output directory (OUT/<campaign>)")
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args()
    table = timeline(args.runs)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "timeline.csv", index=False)
    print(f"{args.out / 'timeline.csv'}: {len(table)} runs")


if __name__ == "__main__":
    main()
