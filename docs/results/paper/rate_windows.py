"""Is 0.001 1/s quasi-static over a shorter window too? The rate campaign re-fitted per window.

    .venv/bin/python docs/results/paper/rate_windows.py

Reads ``rate/points/<point>/samples.csv`` and ``curves.csv.gz`` (the rate campaign's report,
copied: every run's loading curve) and, for the windows [0, 0.1 %] and [0, 0.2 %] of axial
strain, fits every run's gradient of the average contact force (the study's series, the
deck's thermo mean) by least squares over the window, then compares the two rates on the
same prepared samples with ``paired.py``'s paired ratio (per h and pooled over every pair).
[0, 0.2 %] is the window the study and ``rate/paired.md`` use (it must reproduce that
table's changes); [0, 0.1 %] is the paper's and the dynamic study's window, which the
quasi-static study's README finds its answer differs over (exploratory). Writes
``rate/windows.md`` and ``rate/windows.csv``.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

from cgscale.stats.curve import least_squares

HERE = Path(__file__).resolve().parent
FOLDER = HERE / "rate"
WINDOW_ENDS = (0.001, 0.002)
SERIES = "fn_mean_N"


def _paired() -> object:
    spec = importlib.util.spec_from_file_location("paired", HERE / "paired.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def gradients(curves: pd.DataFrame, end: float) -> pd.Series:
    """Each run's least-squares gradient of the series against strain over [0, end]."""
    out = {}
    for run_id, curve in curves.dropna(subset=[SERIES]).groupby("run_id"):
        inside = curve[(curve.strain >= 0.0) & (curve.strain <= end * (1 + 1e-9))]
        slope, _, _, _ = least_squares(
            inside.strain.to_numpy(dtype=float), inside[SERIES].to_numpy(dtype=float)
        )
        out[run_id] = slope
    return pd.Series(out, name="gradient_N")


def main() -> None:
    paired = _paired()
    reference = paired.campaign_point(FOLDER)  # the campaign's own rate, 0.001 1/s
    rows = []
    for end in WINDOW_ENDS:
        frames = {}
        for point in sorted((FOLDER / "points").glob("*")):
            samples = pd.read_csv(point / "samples.csv").set_index("run_id")
            curves = pd.read_csv(point / "curves.csv.gz")
            samples["gradient_N"] = gradients(curves, end)
            frames[paired.point_value(point.name)] = samples.reset_index()
        table = paired.compare(frames, reference, "gradient_N")
        rows.append(table[table.point != table.reference].assign(window_end=end))
    table = pd.concat(rows, ignore_index=True)
    table.to_csv(FOLDER / "windows.csv", index=False, float_format="%.6g")
    lines = [
        f"# The rate check per window: half the rate against {reference}, paired",
        "",
        "Written by `docs/results/paper/rate_windows.py` from `points/*/samples.csv` and",
        "`points/*/curves.csv.gz`: each run's gradient of the average contact force (thermo)",
        "refitted over [0, end], then the paired change of `paired.py` (per h; pooled: every",
        "pair's own change over all h). Criterion of issue 21 item 4: the pooled interval",
        "includes 0 and the change is at most 3 %.",
        "",
        "| window | h | pairs | change [95 %] | criterion |",
        "|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        met = paired.rate_criterion_met(row.change, row.change_lo, row.change_hi)
        verdict = ("met" if met else "NOT met") if row.h == "all" else "-"
        lines.append(
            f"| [0, {row.window_end:.1%}] | {paired._h(row.h)} | {row.n_pairs} | "
            f"{row.change:+.2%} [{row.change_lo:+.2%}, {row.change_hi:+.2%}] | {verdict} |"
        )
    (FOLDER / "windows.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {FOLDER / 'windows.md'}, windows.csv")


if __name__ == "__main__":
    main()
