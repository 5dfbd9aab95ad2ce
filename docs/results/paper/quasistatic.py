"""The quasi-static paper study's own checks, its cost, and its bias against the dynamic study
and against the same study prepared faster (twice).

    .venv/bin/python docs/results/paper/quasistatic.py

Reads, in this folder: ``samples.csv``, ``curves.csv.gz``, ``table3.csv``, ``summary.json``
(the report's, of the study run by ``campaigns/paper.yaml``), ``timeline.csv``
(``timeline.py``: when each run ran and whether it made its prepared state); the same files of
``prep_fast/`` (the study run again with its preparation at 0.3 of the Rayleigh time, on other
packings, with its campaign ``prep_fast/paper.yaml``), of ``prep_gain/`` (the same at 0.3 with
the walls' gain lowered to hold their correction per step, ``prep_gain/paper.yaml``) and of
``dynamic/`` (the study loaded at 0.025 1/s, with its campaign ``dynamic/paper.yaml``).
Writes:

- ``quasistatic.md`` / ``quasistatic.csv``, here and in ``prep_fast/`` and ``prep_gain/``: per
  h, the criteria of issue 21: the samples, the first axial stress of the loading over
  sigma_c (the plate's start without impact), the wave transits each strain window spans, the
  preparation's share of the steps, the loading's end against the window's; the packings'
  independence of every earlier paper-size campaign (their packing seeds, derived from the
  committed campaign files); and the wall time and where it went, from ``timeline.csv``;
- ``versus_dynamic.md`` / ``versus_dynamic.csv``: per h, the mean gradient of the dynamic study
  over this one's, and the signed bias of each (against its own h = 1 mean, theory lambda_F x
  that mean) and their difference with a bootstrap interval
  (:func:`cgscale.stats.bias_model.bias_difference`; the two studies' packings are distinct,
  so no sample is shared and the resampling is independent), with the smallest difference
  the data would detect; and the two slopes of e = a (h - 1) (``summary.json`` of each);
- ``versus_prep_fast.md`` / ``.csv`` and ``versus_prep_gain.md`` / ``.csv``: the same of each
  of those runs against this study, and per h the prepared samples of both (porosity,
  coordination, preparation steps): what the preparation's time step, the walls' gain and the
  packings change.
"""

from __future__ import annotations

import json
import math
from datetime import datetime
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from cgscale.seeds import derived_seed
from cgscale.spec.load import load_campaign
from cgscale.starter import campaigns_dir
from cgscale.stats.bias_model import (
    CONFIDENCE,
    bias_difference,
    ratio_of_means,
    smallest_detectable,
    t_quantile,
)
from cgscale.stats.columns import without_gradient_units
from cgscale.stats.markdown import number_or_dash

HERE = Path(__file__).resolve().parent
CAMPAIGN = campaigns_dir() / "paper.yaml"
DYNAMIC = HERE / "dynamic"
PREP_FAST = HERE / "prep_fast"
#: every campaign on the paper's sample (W 6 x H 12 m) committed with its results before this
#: study, and before ``prep_fast/`` and ``prep_gain/`` (which came after it, in that order)
EARLIER = (
    DYNAMIC / "paper.yaml",  # and its previous replicate: the same campaign_seed and seeds
    DYNAMIC / "rate_check" / "rate_check.yaml",
    DYNAMIC / "rate_check" / "slow.yaml",
    HERE / "rate" / "rate.yaml",
    HERE / "timestep" / "timestep.yaml",
)
EARLIER_THAN_PREP_FAST = (*EARLIER, HERE / "rate_fast" / "rate.yaml", CAMPAIGN)
PREP_GAIN = HERE / "prep_gain"
EARLIER_THAN_PREP_GAIN = (*EARLIER_THAN_PREP_FAST, PREP_FAST / "paper.yaml")
#: the criteria of issue 21
FIRST_STRESS_TOLERANCE = 0.02
MIN_TRANSITS = 10.0
MAX_PREPARATION_SHARE = 0.40
MAX_LOADING_OVER_WINDOW = 2.0
MIN_SAMPLES = 20
MEASURE = "average_contact_force"


def packing_seeds(path: Path) -> set[int]:
    spec = load_campaign(path, max_runs=None)
    return {derived_seed(spec.campaign_seed, s, "packing") for s in spec.seeds}


def first_loading_stress(curves: pd.DataFrame, sigma_c: float) -> pd.DataFrame:
    """Per run: the top plate's stress at the first recorded row of the loading / sigma_c."""
    rows = curves[curves["s_top_Pa"].notna()].sort_values(["run_id", "strain"])
    first = rows.groupby("run_id", sort=False).first()
    return pd.DataFrame(
        {"first_stress_ratio": first["s_top_Pa"] / sigma_c, "first_strain": first["strain"]}
    )


def per_h(samples: pd.DataFrame, first: pd.DataFrame) -> pd.DataFrame:
    runs = samples.join(first, on="run_id")
    runs["preparation_share"] = runs["steps_preparation"] / (
        runs["steps_preparation"] + runs["steps_loading"]
    )
    runs["first_stress_off"] = (runs["first_stress_ratio"] - 1.0).abs()
    grouped = runs.groupby("h")
    return pd.DataFrame(
        {
            "samples": grouped.size(),
            "first_stress_ratio_min": grouped["first_stress_ratio"].min(),
            "first_stress_ratio_max": grouped["first_stress_ratio"].max(),
            "first_stress_outside": grouped["first_stress_off"].apply(
                lambda s: int((s > FIRST_STRESS_TOLERANCE).sum())
            ),
            "window_transits_min": grouped["window_transits"].min(),
            "window_transits_mean": grouped["window_transits"].mean(),
            "steps_preparation_mean": grouped["steps_preparation"].mean(),
            "steps_loading_mean": grouped["steps_loading"].mean(),
            "preparation_share_mean": grouped["preparation_share"].mean(),
            "wall_s_mean": grouped["wall_s"].mean(),
        }
    ).reset_index()


def busy_seconds(starts: np.ndarray, ends: np.ndarray) -> float:
    """The time at least one run was running (the union of the runs' intervals)."""
    total, until = 0.0, -math.inf
    for start, end in sorted(zip(starts, ends, strict=True)):
        if end <= until:
            continue
        total += end - max(start, until)
        until = end
    return total


def wall_lines(timeline: pd.DataFrame, workers: int) -> list[str]:
    def seconds(column: str) -> np.ndarray:
        return np.array([datetime.fromisoformat(t).timestamp() for t in timeline[column]])

    # a run's wall time counts the preparation it made, its ``started`` only the loading's
    # process: it began wall_s before it finished
    ends = seconds("finished")
    starts = ends - timeline["wall_s"].to_numpy(np.float64)
    span = ends.max() - starts.min()
    busy = busy_seconds(starts, ends)
    total = timeline["wall_s"].sum()
    preparation = timeline["preparation_wall_s"].sum()
    at_one = timeline["h"] == 1
    prep_one = timeline.loc[at_one, "preparation_wall_s"].sum()
    wall_one = timeline.loc[at_one, "wall_s"].sum()

    def minutes(s: float) -> str:
        return f"{s / 60:.1f} min"

    return [
        f"- runs: {len(timeline)}, {int(timeline['prepared_made'].sum())} of them made their "
        "prepared state (the others reused one)",
        f"- first start to last finish: {minutes(span)}; time with at least one run running: "
        f"{minutes(busy)} (they differ by the pauses between sessions, if any)",
        f"- the runs' wall times summed: {minutes(total)}, over {workers} workers "
        f"{minutes(total / workers)}: preparation {minutes(preparation)} "
        f"({preparation / total:.0%}), loading and the rest {minutes(total - preparation)}",
        f"- h = 1: {minutes(wall_one)} of it ({wall_one / total:.0%}; preparation "
        f"{minutes(prep_one)}), every h > 1 together {minutes(total - wall_one)}",
    ]


def versus(
    ours: pd.DataFrame,
    other: pd.DataFrame,
    factors: dict[float, float],
    names: tuple[str, str],
) -> pd.DataFrame:
    """Per h: the other study's mean gradient over ours (minus 1, Welch interval), each
    study's signed bias and the other's minus ours. ``names``: (ours, the other's), the
    columns' words."""
    mine, theirs = names
    ours = ours.assign(cluster=f"{mine}:" + ours["seed"].astype(str))
    other = other.assign(cluster=f"{theirs}:" + other["seed"].astype(str))
    rows = []
    for h in sorted(ours["h"].unique()):
        gq = ours.loc[np.isclose(ours["h"], h), "gradient"]
        gd = other.loc[np.isclose(other["h"], h), "gradient"]
        ratio = ratio_of_means(
            (gd.mean(), gd.std(ddof=1), len(gd)), (gq.mean(), gq.std(ddof=1), len(gq))
        )
        row = {
            "h": h,
            f"n_{mine}": len(gq),
            f"n_{theirs}": len(gd),
            f"gradient_{mine}_N": gq.mean(),
            f"gradient_{theirs}_N": gd.mean(),
            f"{theirs}_over_{mine}": ratio.ratio - 1.0,
            "ratio_lo": ratio.lo - 1.0,
            "ratio_hi": ratio.hi - 1.0,
        }
        if h != 1:
            factor = factors[h]
            for name, frame in ((mine, ours), (theirs, other)):
                at_one = frame.loc[np.isclose(frame["h"], 1.0), "gradient"].mean()
                at_h = frame.loc[np.isclose(frame["h"], h), "gradient"].mean()
                row[f"bias_{name}"] = at_h / (factor * at_one) - 1.0
            diff = bias_difference(other, ours, h, factor, cluster="cluster")
            row.update(
                {
                    "bias_difference": diff["difference"],
                    "bias_difference_lo": diff["difference_lo"],
                    "bias_difference_hi": diff["difference_hi"],
                    "bias_difference_smallest_detectable": diff["smallest_detectable"],
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def slope_of(folder: Path) -> dict:
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    return next(e for e in summary["h_max"] if e["measure"] == MEASURE and not e.get("point"))


def pct(x: float) -> str:
    return number_or_dash(float(x), "+.1%")


def criteria(folder: Path, campaign: Path, earlier: tuple[Path, ...]) -> None:
    """``quasistatic.md`` / ``.csv`` of the study in ``folder``, run by ``campaign``."""
    spec = load_campaign(campaign, max_runs=None)
    sigma_c = spec.loading.confining_stress
    window = spec.analysis.strain_window
    samples = pd.read_csv(folder / "samples.csv")
    curves = pd.read_csv(folder / "curves.csv.gz")
    table = per_h(samples, first_loading_stress(curves, sigma_c))
    table.to_csv(folder / "quasistatic.csv", index=False, float_format="%.6g")

    ours = {derived_seed(spec.campaign_seed, s, "packing") for s in spec.seeds}
    shared = {
        (
            path.relative_to(HERE)
            if path.is_relative_to(HERE)
            else Path(path.parent.name, path.name)
        ).as_posix(): len(ours & packing_seeds(path))
        for path in earlier
    }
    loading_end = spec.loading.max_axial_strain
    at_one = table[table["h"] == 1].iloc[0]
    checks = [
        (
            f"at least {MIN_SAMPLES} samples per h",
            int(table["samples"].min()) >= MIN_SAMPLES,
            f"{int(table['samples'].min())}-{int(table['samples'].max())}",
        ),
        (
            "no sample on an earlier campaign's packing",
            not any(shared.values()),
            ", ".join(f"{k}: {v} shared" for k, v in shared.items()),
        ),
        (
            f"first axial stress within {FIRST_STRESS_TOLERANCE:.0%} of sigma_c in every run",
            int(table["first_stress_outside"].sum()) == 0,
            f"{table['first_stress_ratio_min'].min():.4f}-{table['first_stress_ratio_max'].max():.4f}"
            f" sigma_c, {int(table['first_stress_outside'].sum())} outside",
        ),
        (
            f"every window at least {MIN_TRANSITS:g} transits",
            float(table["window_transits_min"].min()) >= MIN_TRANSITS,
            f"fewest {table['window_transits_min'].min():.2f}",
        ),
        (
            f"preparation at most {MAX_PREPARATION_SHARE:.0%} of an h = 1 run's steps (mean)",
            float(at_one["preparation_share_mean"]) <= MAX_PREPARATION_SHARE,
            f"{at_one['preparation_share_mean']:.1%}",
        ),
        (
            f"the loading's end at most {MAX_LOADING_OVER_WINDOW:g} x the window's",
            loading_end <= MAX_LOADING_OVER_WINDOW * window[1],
            f"{loading_end:g} against {window[1]:g}",
        ),
    ]
    where = "docs/results/" + folder.relative_to(HERE.parent).as_posix()
    lines = [
        "# The quasi-static paper study: its criteria and its cost",
        "",
        f"Written by `docs/results/paper/quasistatic.py` from `{where}/` (`samples.csv`,",
        "`curves.csv.gz`, `timeline.csv`) and the committed campaign files (the study's",
        f"`{campaign.relative_to(campaign.parent.parent).as_posix()}` and the earlier ones):"
        " issue 21's criteria.",
        "",
        "| criterion | met | measured |",
        "|---|---|---|",
        *[f"| {name} | {'yes' if ok else 'NO'} | {value} |" for name, ok, value in checks],
        "",
        "| h | samples | first axial stress / sigma_c | transits per window (fewest, mean) "
        "| preparation steps | loading steps | preparation share | wall per run [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {number_or_dash(r['h'], 'g')} | {int(r['samples'])} "
            f"| {r['first_stress_ratio_min']:.4f}-{r['first_stress_ratio_max']:.4f} "
            f"| {r['window_transits_min']:.2f}, {r['window_transits_mean']:.2f} "
            f"| {r['steps_preparation_mean']:.0f} | {r['steps_loading_mean']:.0f} "
            f"| {r['preparation_share_mean']:.1%} | {r['wall_s_mean']:.1f} |"
        )
    timeline_path = folder / "timeline.csv"
    if timeline_path.is_file():
        lines += ["", "## Wall time and where it went", ""]
        lines += wall_lines(pd.read_csv(timeline_path), spec.execution.workers)
    (folder / "quasistatic.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def versus_lines(versus_table: pd.DataFrame, names: tuple[str, str], labels: tuple[str, str]):
    """The per-h table of :func:`versus`: ``labels`` name the studies in its header."""
    mine, theirs = names
    ours_label, their_label = labels
    lines = [
        f"| h | {their_label} / {ours_label} - 1 [95 %] | bias, {ours_label} "
        f"| bias, {their_label} | {their_label} - {ours_label} [95 %] | smallest detectable |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in versus_table.iterrows():
        get = {k: r.get(k, math.nan) for k in versus_table.columns}
        lines.append(
            f"| {number_or_dash(r['h'], 'g')} | {pct(get[f'{theirs}_over_{mine}'])} "
            f"[{pct(get['ratio_lo'])}, {pct(get['ratio_hi'])}] "
            f"| {pct(get.get(f'bias_{mine}', math.nan))} "
            f"| {pct(get.get(f'bias_{theirs}', math.nan))} "
            f"| {pct(get.get('bias_difference', math.nan))} "
            f"[{pct(get.get('bias_difference_lo', math.nan))}, "
            f"{pct(get.get('bias_difference_hi', math.nan))}] "
            f"| {number_or_dash(get.get('bias_difference_smallest_detectable'), '.1%')} |"
        )
    return lines


def slope_lines(ours: Path, other: Path, labels: tuple[str, str]) -> list[str]:
    """The two slopes of e = a (h - 1) and their difference (independent studies)."""
    ours_label, their_label = labels
    sq, sd = slope_of(ours), slope_of(other)
    lines = ["Slope of e = a (h - 1) (the h = 1 reference's uncertainty counted, `summary.json`):"]
    if any(x.get(k) is None for x in (sq, sd) for k in ("slope", "slope_se", "slope_dof")):
        return [*lines, "not computed: a study has no slope (no h > 1 samples)."]
    difference = sd["slope"] - sq["slope"]
    se = math.hypot(sd["slope_se"], sq["slope_se"])
    # Welch-Satterthwaite: the difference's degrees of freedom from each slope's own
    dof = se**4 / sum(x["slope_se"] ** 4 / x["slope_dof"] for x in (sd, sq))
    half = t_quantile(dof) * se
    lines.append(
        f"{ours_label} {sq['slope']:+.4f} [{sq['slope_lo']:+.4f}, {sq['slope_hi']:+.4f}], "
        f"{their_label} {sd['slope']:+.4f} [{sd['slope_lo']:+.4f}, {sd['slope_hi']:+.4f}]; "
        f"{their_label} - {ours_label} {difference:+.4f} "
        f"[{difference - half:+.4f}, {difference + half:+.4f}] (t, {dof:.0f} dof, "
        f"independent studies), smallest detectable {smallest_detectable(se):.4f}."
    )
    return lines


def welch(a: pd.Series, b: pd.Series) -> tuple[float, float, float]:
    """mean(a) - mean(b) and its 95 % Welch interval."""
    low, high = stats.ttest_ind(a, b, equal_var=False).confidence_interval(CONFIDENCE)
    return a.mean() - b.mean(), float(low), float(high)


def prepared_samples(ours: pd.DataFrame, other: pd.DataFrame, name: str) -> pd.DataFrame:
    """Per h, the prepared samples of both studies: porosity, coordination and preparation
    steps, each study's mean and the other's minus ours (95 % Welch interval)."""
    rows = []
    for h in sorted(ours["h"].unique()):
        a = other[np.isclose(other["h"], h)]
        b = ours[np.isclose(ours["h"], h)]
        row: dict[str, float] = {"h": h}
        for column in ("porosity", "coordination", "steps_preparation"):
            d, lo, hi = welch(a[column], b[column])
            row.update(
                {
                    f"{column}_study": b[column].mean(),
                    f"{column}_{name}": a[column].mean(),
                    f"{column}_difference": d,
                    f"{column}_difference_lo": lo,
                    f"{column}_difference_hi": hi,
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def factors_of(folder: Path) -> dict[float, float]:
    return {
        float(h): float(f)
        for h, f in pd.read_csv(folder / "table3.csv")
        .query("measure == @MEASURE")[["h", "lambda_F"]]
        .itertuples(index=False)
    }


def main() -> None:
    criteria(HERE, CAMPAIGN, EARLIER)
    criteria(PREP_FAST, PREP_FAST / "paper.yaml", EARLIER_THAN_PREP_FAST)
    criteria(PREP_GAIN, PREP_GAIN / "paper.yaml", EARLIER_THAN_PREP_GAIN)

    factors = factors_of(HERE)
    quasi = without_gradient_units(pd.read_csv(HERE / "samples.csv"), "N")
    dynamic = without_gradient_units(pd.read_csv(DYNAMIC / "samples.csv"), "N")
    names, labels = ("quasi_static", "dynamic"), ("quasi-static", "dynamic")
    table = versus(quasi, dynamic, factors, names)
    table.to_csv(HERE / "versus_dynamic.csv", index=False, float_format="%.6g")
    lines = [
        "# The dynamic study (0.025 1/s, window [0, 0.1 %]) against the quasi-static one",
        "",
        "Written by `docs/results/paper/quasistatic.py` from `samples.csv`, `table3.csv`,",
        "`summary.json` and `dynamic/`. Distinct packings: the two studies are independent.",
        "Ratio: mean gradient of the dynamic study over this one's, minus 1 (95 % Welch",
        "interval). Bias: the signed error of each study's mean at h against lambda_F x its own",
        "h = 1 mean; their difference with a bootstrap interval over both studies' samples, and",
        "the smallest difference the data detect (5 % test, power 80 %).",
        "",
        *versus_lines(table, names, labels),
        "",
        *slope_lines(HERE, DYNAMIC, labels),
    ]
    (HERE / "versus_dynamic.md").write_text("\n".join(lines) + "\n", encoding="utf-8")

    write_versus_earlier(
        PREP_FAST,
        "prep_fast",
        "# The study prepared at 0.3 of the Rayleigh time (`prep_fast/`) against this one (0.2)",
        [
            "`summary.json` and `prep_fast/`: the same campaign but for the preparation's time",
            "step (0.3 there, 0.2 here), the packings (campaign_seed 2028 there, 2026 here), the",
            "loading's neighbour skin and its end (0.21 % there, 0.22 % here; the window is "
            "[0, 0.2 %]",
        ],
    )
    write_versus_earlier(
        PREP_GAIN,
        "prep_gain",
        "# The study prepared at 0.3 with the walls' gain held per step (`prep_gain/`) against "
        "this one",
        [
            "`summary.json` and `prep_gain/`: the same campaign but for the preparation's time",
            "step (0.3 there, 0.2 here) and its walls' gain (3.33 there, 5 here: the same",
            "correction per step), the packings (campaign_seed 2029 there, 2026 here), the",
            "loading's neighbour skin and its end (0.21 % there, 0.22 % here; the window is "
            "[0, 0.2 %]",
        ],
    )


def write_versus_earlier(other_folder: Path, name: str, title: str, about: list[str]) -> None:
    """``versus_<name>.md`` / ``.csv``: the run in ``other_folder`` against this study,
    gradients, biases, slopes and prepared samples; ``about``: what differs (its first line
    follows "from ... `table3.csv`,")."""
    factors = factors_of(HERE)
    quasi = without_gradient_units(pd.read_csv(HERE / "samples.csv"), "N")
    other = without_gradient_units(pd.read_csv(other_folder / "samples.csv"), "N")
    names, labels = ("study", name), ("this study", name)
    table = versus(quasi, other, factors, names)
    state = prepared_samples(quasi, other, name)
    table.merge(state, on="h").to_csv(HERE / f"versus_{name}.csv", index=False, float_format="%.6g")
    lines = [
        title,
        "",
        "Written by `docs/results/paper/quasistatic.py` from `samples.csv`, `table3.csv`,",
        *about,
        "in both). Distinct packings: the two studies are independent. Columns as in",
        "`versus_dynamic.md`.",
        "",
        *versus_lines(table, names, labels),
        "",
        *slope_lines(HERE, other_folder, labels),
        "",
        f"The prepared samples: each study's mean, and {name}'s minus this study's",
        "(95 % Welch interval).",
        "",
        f"| h | porosity (this study, {name}) | difference [95 %] "
        f"| coordination (this study, {name}) | difference [95 %] "
        f"| preparation steps (this study, {name}) |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in state.iterrows():
        lines.append(
            f"| {number_or_dash(r['h'], 'g')} "
            f"| {r['porosity_study']:.4f}, {r[f'porosity_{name}']:.4f} "
            f"| {r['porosity_difference']:+.4f} [{r['porosity_difference_lo']:+.4f}, "
            f"{r['porosity_difference_hi']:+.4f}] "
            f"| {r['coordination_study']:.3f}, {r[f'coordination_{name}']:.3f} "
            f"| {r['coordination_difference']:+.3f} [{r['coordination_difference_lo']:+.3f}, "
            f"{r['coordination_difference_hi']:+.3f}] "
            f"| {r['steps_preparation_study']:.0f}, {r[f'steps_preparation_{name}']:.0f} |"
        )
    (HERE / f"versus_{name}.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
