"""The stress wave of the plate's start, read from the committed curves of the walled studies.

    .venv/bin/python docs/results/paper/dynamic/wave.py

At the campaign's rate the top plate starts moving at rate x H at once. If the sample answers
as an elastic body, a compression front runs down from the top plate, reaches the fixed
bottom plate one transit later, reflects, and reaches the top again one round trip after
the start, and so on. This script tests that reading on every run of the paper study
(``curves.csv.gz``, W 6 x H 12 m) and of the small walled sample of the causes study
(``../../causes/size/``, W 3 x H 6 m), from the plates' stresses alone. Per run:

- the first recorded stress of each plate over sigma_c (the top's is the impact);
- the arrival at the bottom plate: the first strain from which its stress stays more than
  ``JUMP`` x sigma_c above sigma_c, or above its value at the start of loading where that is
  higher (``PERSIST`` points in a row);
- the top plate's second rise: after its stress has relaxed, the first strain at which it
  rises ``JUMP`` x sigma_c above the lowest value it reached after the arrival;
- the transit time, the arrival strain over the strain rate, and the wave speed H / transit;
- how many transits the strain window of the campaign, [0, 0.1 %], spans.

Writes ``wave.md`` and ``wave.csv`` beside this file: per study and h, the mean and standard
deviation over the runs. A front that arrives at the same strain at every h and in every run,
and a second rise at twice that strain, is the wave; stick-slip events would come at random
strains, differ between samples and with the particle count.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.spec.load import load_campaign
from cgscale.starter import campaigns_dir
from cgscale.stats.markdown import number_or_dash

HERE = Path(__file__).resolve().parent
CAMPAIGNS = campaigns_dir()  # the built-in campaigns these studies ran
#: (label, folder of the results, its campaign file)
STUDIES = (
    ("paper, W 6 x H 12 m", HERE, HERE / "paper.yaml"),
    (
        "causes/size, W 3 x H 6 m",
        HERE.parent.parent / "causes" / "size",
        CAMPAIGNS / "causes_size.yaml",
    ),
)
#: a plate's stress rising by this many sigma_c counts as an arrival
JUMP = 0.1
WINDOW_END = 0.001


#: ... and stays above it for this many recorded points (a single spike is not a front)
PERSIST = 3


def first_rise(strain: np.ndarray, stress: np.ndarray, base: float, after: float) -> float:
    """The first strain after ``after`` from which ``stress`` exceeds ``base`` + JUMP for
    :data:`PERSIST` recorded points in a row."""
    above = (strain > after) & (stress > base + JUMP)
    run = np.convolve(above.astype(int), np.ones(PERSIST, dtype=int), "full")[PERSIST - 1 :]
    hits = np.flatnonzero(run == PERSIST)
    return float(strain[hits[0]]) if hits.size else float("nan")


def run_row(curve: pd.DataFrame, sigma_c: float, rate: float, height: float) -> dict:
    rows = curve[curve["s_bot_Pa"].notna()].sort_values("strain")
    strain = rows["strain"].to_numpy(np.float64)
    bottom = rows["s_bot_Pa"].to_numpy(np.float64) / sigma_c
    top = rows["s_top_Pa"].to_numpy(np.float64) / sigma_c
    # the fixed plate starts at or below sigma_c (a few samples' well below it, recovering)
    arrival = first_rise(strain, bottom, max(bottom[0], 1.0), 0.0)
    second = float("nan")
    if np.isfinite(arrival):
        later = strain >= arrival
        lowest = int(np.argmin(np.where(later, top, np.inf)))
        # the top plate's stress keeps falling until the reflection reaches it
        second = first_rise(strain, top, top[lowest], strain[lowest])
    transit = arrival / rate
    return {
        "top_first": float(top[0]),
        "bottom_first": float(bottom[0]),
        "bottom_before_arrival_min": float(bottom[strain < arrival].min())
        if np.isfinite(arrival)
        else float("nan"),
        "arrival_strain": arrival,
        "top_second_rise_strain": second,
        "second_over_arrival": second / arrival,
        "transit_s": transit,
        "wave_speed_m_s": height / transit,
        "window_transits": WINDOW_END / arrival,
    }


def main() -> None:
    rows = []
    for label, folder, campaign_file in STUDIES:
        campaign = load_campaign(campaign_file)
        sigma_c = campaign.loading.confining_stress
        rate = campaign.loading.axial_strain_rate
        height = campaign.sample.height
        curves = pd.read_csv(folder / "curves.csv.gz")
        for (run_id, h), curve in curves.groupby(["run_id", "h"], sort=False):
            rows.append(
                {
                    "study": label,
                    "h": float(h),
                    "run_id": run_id,
                    **run_row(curve, sigma_c, rate, height),
                }
            )
    runs = pd.DataFrame(rows)
    columns = [c for c in runs.columns if c not in ("study", "h", "run_id")]
    table = runs.groupby(["study", "h"], sort=False)[columns].agg(["mean", "std"])
    table.columns = [f"{c}_{s}" for c, s in table.columns]
    table.insert(0, "runs", runs.groupby(["study", "h"], sort=False).size())
    table.insert(
        1,
        "runs_with_second_rise",
        runs.groupby(["study", "h"], sort=False)["top_second_rise_strain"].count(),
    )
    table = table.reset_index()
    table.to_csv(HERE / "wave.csv", index=False, float_format="%.6g")

    def f(row: pd.Series, name: str, spec: str, scale: float = 1.0) -> str:
        mean, sd = row[f"{name}_mean"] * scale, row[f"{name}_std"] * scale
        return f"{number_or_dash(mean, spec)} +- {number_or_dash(sd, spec)}"

    lines = [
        "# The stress wave of the plate's start",
        "",
        "Written by `wave.py` from the committed curves (every run; mean +- sd over the runs "
        f"of each h). Arrival: the bottom plate's stress {JUMP:g} sigma_c above sigma_c (or its "
        "start, if higher); "
        "second rise: the top plate's stress, after relaxing, "
        f"{JUMP:g} sigma_c above its lowest value. Strains in %.",
        "",
        "| study | h | runs | top plate, first stress / sigma_c | bottom plate, lowest before "
        "the arrival / sigma_c | arrival at the bottom [%] | top's second rise [%] (runs) | "
        "second rise / arrival | wave speed [m/s] | transits in [0, 0.1 %] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['study']} | {r['h']:g} | {r['runs']} | {f(r, 'top_first', '.3f')} | "
            f"{f(r, 'bottom_before_arrival_min', '.3f')} | "
            f"{f(r, 'arrival_strain', '.3f', 100)} | "
            f"{f(r, 'top_second_rise_strain', '.3f', 100)} ({r['runs_with_second_rise']}) | "
            f"{f(r, 'second_over_arrival', '.2f')} | {f(r, 'wave_speed_m_s', '.0f')} | "
            f"{f(r, 'window_transits', '.2f')} |"
        )
    (HERE / "wave.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
