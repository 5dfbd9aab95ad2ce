"""The statistics stage on a real tiny campaign (h = 1, 2; 3 seeds), checked independently.

The expected values are recomputed here from the files the stage writes (curve.csv ->
samples.csv -> table3.csv / errors.csv) with plain numpy and pandas, not with the code under
test; the raw dump is re-read with a plain reader.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from cgscale.cli import app
from cgscale.stats import StatsError, build_report, read_curve
from cgscale.stats.precision import trend
from tests.parse.test_parse_dump import plain_frames, tiny_campaign  # noqa: F401  (fixture)

WINDOW = (0.0, 0.005)  # tiny.yaml's analysis.strain_window
COUNTS = (5, 10, 20)  # tiny.yaml's analysis.sample_counts
TOL = 1e-9  # strains within this of a window bound count as inside (documented)


def copy_campaign(src: Path, dst: Path) -> Path:
    out = dst / src.name
    shutil.copytree(src, out)
    return out


@pytest.fixture(scope="module")
def reported(tiny_campaign: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path_factory.mktemp("reported"))
    build_report(campaign)
    return campaign


def runs_by_id(campaign: Path) -> dict[str, dict]:
    index = json.loads((campaign / "campaign.json").read_text())
    return {r["run_id"]: r for r in index["runs"]}


def results(campaign: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(campaign / "results" / name)


def own_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Slope, its standard error and R^2 by numpy's lstsq."""
    design = np.column_stack([np.ones_like(x), x])
    coef, _, _, _ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    n = len(x)
    s2 = resid @ resid / (n - 2)
    cov = s2 * np.linalg.inv(design.T @ design)
    r2 = 1 - (resid @ resid) / ((y - y.mean()) @ (y - y.mean()))
    return float(coef[1]), float(math.sqrt(cov[1, 1])), float(r2)


# ---------------------------------------------------------------- curve.csv


def test_curve_exact_mean_matches_the_raw_dump(reported: Path) -> None:
    for run_dir in sorted((reported / "runs").iterdir()):
        curve = read_curve(run_dir)
        dumped = curve[curve["fn_mean_exact"].notna()].set_index("step")
        frames = plain_frames(run_dir / "contacts.dump", "NUMBER OF ENTRIES")
        assert len(dumped) == len(frames)
        t = json.loads((run_dir / "statepoint.json").read_text())["statepoint"]["parameters"][
            "thickness"
        ]
        for step, columns, rows in frames:
            a = np.array(rows)
            k = [columns.index(c) for c in ("c_pgl[4]", "c_pgl[5]", "c_pgl[6]")]
            mean = np.linalg.norm(a[:, k], axis=1).mean()
            assert dumped.loc[step, "fn_mean_exact"] == pytest.approx(mean, rel=1e-11)
            assert dumped.loc[step, "fn_2d_exact"] == pytest.approx(mean / t, rel=1e-11)
            assert dumped.loc[step, "n_contacts_exact"] == len(rows)
        # the deck's weighted thermo mean is another estimator: close to the exact one at
        # shared steps (0.1-1.1 % apart in these small runs, either sign), never identical
        both = curve.dropna(subset=["fn_mean", "fn_mean_exact"])
        assert len(both) >= 3
        ratio = both["fn_mean"] / both["fn_mean_exact"]
        assert ((ratio - 1).abs() < 0.02).all()
        assert ((ratio - 1).abs() > 1e-6).any()
        # the plate only moves down, but for its first steps, when its servo leaves the
        # consolidation's control: up to about 1 micrometre back (8e-7 of strain seen at
        # h = 2), then forward at the ramp's first speed
        assert (curve["strain"].diff().dropna() > -1e-6).all()
        assert curve["strain"].iloc[-1] > 0.9 * 0.01  # tiny.yaml loads to 1 %
        assert abs(curve["strain"].iloc[0]) < 1e-9  # first dump frame: loading start


def test_curve_thermo_rows_are_the_loading_rows_without_boundary(reported: Path) -> None:
    from cgscale.parse import read_log

    run_dir = sorted((reported / "runs").iterdir())[0]
    curve = read_curve(run_dir)
    log = read_log(run_dir / "log.liggghts")
    loading = log[(log["phase"] == 3) & ~log["boundary"]]
    thermo = curve[curve["fn_mean"].notna()]
    assert thermo["step"].tolist() == loading["Step"].astype(int).tolist()
    np.testing.assert_allclose(thermo["s_top"], loading["s_top"], rtol=1e-11)
    np.testing.assert_allclose(thermo["n_contacts"], loading["nc"], rtol=0)
    # the boundary rows (doubled wall forces: the first row of every run, one per stage of
    # the plate's ramp and the loading's start) are not in the curve's stresses: at a step
    # shared with the run before, its last row is
    boundary = log[(log["phase"] == 3) & log["boundary"]]
    assert len(boundary) == 1 + 20  # the loading's start and the ramp's 20 stages
    shared = thermo.set_index("step")
    for row in boundary.itertuples():
        step = int(row.Step)
        if step in shared.index:
            assert shared.loc[step, "s_top"] == pytest.approx(row.s_top / 2, rel=0.05)
        else:
            assert step == int(boundary["Step"].iloc[0])  # the start: no run before in phase 3


# ---------------------------------------------------------------- samples, table 3, errors


def test_samples_recomputed_from_curves(reported: Path) -> None:
    samples = results(reported, "samples.csv")
    plans = runs_by_id(reported)
    assert len(samples) == len(plans) == 6
    assert samples["run_id"].tolist() == sorted(
        plans, key=lambda r: (plans[r]["factor"], plans[r]["seed"])
    )
    for row in samples.itertuples(index=False):
        plan = plans[row.run_id]
        assert (row.h, row.seed, row.rule) == (plan["factor"], plan["seed"], plan["rule"])
        curve = read_curve(reported / "runs" / row.run_id)
        inside = curve["strain"].between(WINDOW[0] - TOL, WINDOW[1] + TOL)
        pts = curve[inside & curve["fn_mean_exact"].notna()]
        slope, se, r2 = own_fit(pts["strain"].to_numpy(), pts["fn_mean_exact"].to_numpy())
        assert row.series == "dump" and row.n_points == len(pts) >= 3
        assert row.gradient_N == pytest.approx(slope, rel=1e-8)
        assert row.gradient_se_N == pytest.approx(se, rel=1e-6)
        assert row.r2 == pytest.approx(r2, rel=1e-8)
        th = curve[inside & curve["fn_mean"].notna()]
        thermo_slope, _, _ = own_fit(th["strain"].to_numpy(), th["fn_mean"].to_numpy())
        assert row.gradient_thermo_N == pytest.approx(thermo_slope, rel=1e-8)
        done = json.loads((reported / "runs" / row.run_id / "DONE.json").read_text())
        assert row.wall_s == pytest.approx(done["wall_s"])
        sp = json.loads((reported / "runs" / row.run_id / "statepoint.json").read_text())
        assert row.n_particles == sp["n_particles"]
        assert row.gradient_N > 0


def test_curves_archive_holds_every_used_curve(reported: Path) -> None:
    """results/curves.csv.gz: each sample's curve.csv, rows and values, with its identity."""
    samples = results(reported, "samples.csv")
    archive = pd.read_csv(reported / "results" / "curves.csv.gz")
    assert list(archive.columns[:4]) == ["run_id", "rule", "h", "seed"]
    assert list(dict.fromkeys(archive["run_id"])) == list(samples["run_id"])
    for row in samples.itertuples():
        part = archive[archive["run_id"] == row.run_id].drop(
            columns=["run_id", "rule", "h", "seed"]
        )
        curve = pd.read_csv(reported / "runs" / row.run_id / "curve.csv")
        assert list(part.columns) == list(curve.columns)
        np.testing.assert_allclose(
            part.to_numpy(dtype=float), curve.to_numpy(dtype=float), rtol=1e-11, equal_nan=True
        )
    assert set(archive.loc[archive["run_id"] == samples["run_id"].iloc[0], "h"]) == {
        samples["h"].iloc[0]
    }


def test_csv_column_names_carry_their_units(reported: Path) -> None:
    """Dimensional columns end in their SI unit (``gradient_N``, ``s_left_Pa``); strains,
    counts and errors are bare; measures.csv, whose rows mix measures, has a unit column."""
    from cgscale.scaling.quantities import quantity
    from cgscale.units import Dimension

    run_dir = sorted((reported / "runs").iterdir())[0]
    on_disk = pd.read_csv(run_dir / "curve.csv")
    assert list(on_disk.columns) == [
        "step", "strain", "fn_mean_N", "fn_2d_N_per_m", "s_left_Pa", "s_right_Pa", "s_top_Pa",
        "s_bot_Pa", "n_contacts", "fn_mean_exact_N", "fn_2d_exact_N_per_m", "n_contacts_exact",
        "deviator_stress_Pa", "volumetric_strain",
    ]  # fmt: skip
    # each unit has the dimension of the thermo quantity the column is taken from
    for column, q, plane in (("fn_2d", "contact_force", True), ("s_top", "stress", False)):
        unit = next(c for c in on_disk.columns if c.startswith(column + "_"))[len(column) + 1 :]
        expected = quantity(q).dimension_in(plane)
        assert Dimension.of_unit(unit.replace("_per_", "/")) == expected
    bare = read_curve(run_dir)
    assert "fn_mean" in bare.columns and "fn_mean_N" not in bare.columns
    np.testing.assert_array_equal(bare.to_numpy(float), on_disk.to_numpy(float))

    samples = results(reported, "samples.csv")
    assert {"gradient_N", "gradient_se_N", "gradient_thermo_N", "wall_s", "porosity"} <= set(
        samples.columns
    )
    assert "gradient" not in samples.columns
    for name in ("table3.csv", "errors.csv", "rules.csv", "bias.csv"):
        assert "theory_N" in results(reported, name).columns, name
    per_measure = reported / "results" / "measures"
    stress = pd.read_csv(per_measure / "deviator_stress" / "samples.csv")
    assert "gradient_Pa" in stress.columns
    dilatancy = pd.read_csv(per_measure / "volumetric_strain" / "samples.csv")
    assert "gradient" in dilatancy.columns  # a strain against a strain: dimensionless
    overview = results(reported, "measures.csv")
    assert dict(zip(overview["measure"], overview["unit"], strict=False)) == {
        "average_contact_force": "N",
        "average_contact_force_2d": "N/m",
        "deviator_stress": "Pa",
        "volumetric_strain": "1",
    }


def test_table3_recomputed_from_samples(reported: Path) -> None:
    samples = results(reported, "samples.csv")
    table = results(reported, "table3.csv")
    ref = samples[samples["h"] == 1]["gradient_N"].mean()
    assert len(table) == 2
    for row in table.to_dict("records"):
        group = samples[samples["h"] == row["h"]].sort_values("seed")
        assert row["measure"] == "average_contact_force"
        assert (row["quantity"], row["convention"], row["factor"]) == ("contact_force", "3D", "h^2")
        assert row["lambda_F"] == row["h"] ** 2
        assert row["theory_N"] == pytest.approx(row["h"] ** 2 * ref, rel=1e-10)
        assert row["n_samples"] == len(group) == 3
        for n in COUNTS:
            assert row[f"used_n{n}"] == min(n, len(group))
            assert row[f"mean_n{n}_N"] == pytest.approx(
                group.head(n)["gradient_N"].mean(), rel=1e-10
            )
    md = (reported / "results" / "table3.md").read_text()
    assert "average_contact_force, contact_force, 3D, h^2" in md
    assert "(3 of 5)" in md and "(3 of 20)" in md


def test_errors_recomputed_from_samples(reported: Path) -> None:
    samples = results(reported, "samples.csv")
    errors = results(reported, "errors.csv")
    ref = samples[samples["h"] == 1]["gradient_N"].mean()
    theory = samples["h"] ** 2 * ref
    per_sample = (theory - samples["gradient_N"]).abs() / theory
    np.testing.assert_allclose(samples["rel_error"], per_sample, rtol=1e-9)
    assert len(errors) == 2 * len(COUNTS)
    for row in errors.to_dict("records"):
        first = samples.assign(err=per_sample)[samples["h"] == row["h"]].sort_values("seed")
        first = first.head(int(row["n"]))
        assert row["n_used"] == len(first) == 3
        assert bool(row["reference"]) == (row["h"] == 1)
        assert row["mean_err"] == pytest.approx(first["err"].mean(), rel=1e-9)
        assert row["var_err"] == pytest.approx(first["err"].var(ddof=1), rel=1e-8)
        mean_g = first["gradient_N"].mean()
        assert row["err_of_mean"] == pytest.approx(
            abs(row["theory_N"] - mean_g) / row["theory_N"], rel=1e-8, abs=1e-12
        )
        assert row["err_of_mean"] <= row["mean_err"] + 1e-12
        eps = 1e-9 * first["err"].max()  # the CSV's 12 significant digits
        assert first["err"].min() - eps <= row["ci_lo"] <= row["mean_err"] <= row["ci_hi"]
        assert row["ci_hi"] <= first["err"].max() + eps
        # one scale factor beyond h = 1: no trend can be fitted
        assert math.isnan(row["trend_slope"])


def test_hmax_interval_counts_the_shared_reference(reported: Path) -> None:
    """On real runs: every measure's slope_se in hmax.csv is the delta-method value with the
    h = 1 mean's uncertainty (recomputed here from samples.csv), wider than the residual
    scatter alone, and h_max_lower is at most 1 + eps / (|a| + 1.96 se)."""
    hmax = results(reported, "hmax.csv").set_index("measure")
    assert set(hmax.index) >= {"average_contact_force", "deviator_stress"}
    for measure, row in hmax.iterrows():
        samples = pd.read_csv(reported / "results" / "measures" / measure / "samples.csv")
        value = next(
            c
            for c in samples.columns
            if c.startswith("gradient") and "_se" not in c and "thermo" not in c
        )
        table = pd.read_csv(reported / "results" / "measures" / measure / "table3.csv")
        lam = dict(zip(table["h"], table["lambda_F"], strict=True))
        ref = samples[samples["h"] == 1][value]
        above = samples[samples["h"] > 1]
        x = above["h"].to_numpy() - 1
        e = above[value].to_numpy() / (above["h"].map(lam).to_numpy() * ref.mean()) - 1
        a = (x * e).sum() / (x * x).sum()
        resid = ((e - a * x) ** 2).sum() / (len(x) - 1) / (x * x).sum()
        shared = ((x * (1 + e)).sum() / (x * x).sum()) ** 2 * ref.var(ddof=1) / len(ref)
        delta = math.sqrt(resid + shared / ref.mean() ** 2)
        assert row["slope"] == pytest.approx(a, rel=1e-9)
        assert row["slope_se"] == pytest.approx(delta, rel=1e-9), measure
        assert row["slope_se"] > row["slope_se_independent"]
        assert row["h_max_lower"] <= 1 + row["tolerance"] / (abs(a) + 1.96 * delta) + 1e-12
        assert "bootstrap" in row["interval_method"]
        assert math.isfinite(row["step_bias"]) and math.isfinite(row["slope_boot_lo"])
    summary = json.loads((reported / "results" / "summary.json").read_text())
    assert {h["interval_method"] for h in summary["h_max"]} == set(hmax["interval_method"])
    assert "Is a line the right model?" in (reported / "results" / "hmax.md").read_text()


def test_windows_scan_every_window_and_the_campaigns(reported: Path) -> None:
    """windows.csv: for every series of the primary measure, windows from the campaign's
    start to each point's strain; the campaign's own window gives hmax.csv's slope, and a
    window recomputed by hand from curve.csv gives its row's slope."""
    windows = results(reported, "windows.csv")
    hmax = results(reported, "hmax.csv").set_index("measure").loc["average_contact_force"]
    assert set(windows["series"]) == {"dump", "thermo"}
    own = windows[windows["campaign_window"]]
    assert len(own) == 2  # one per series
    series = results(reported, "samples.csv")["series"].iloc[0]
    mine = own[own["series"] == series].iloc[0]
    assert mine["slope"] == pytest.approx(hmax["slope"], rel=1e-9)
    assert mine["slope_se"] == pytest.approx(hmax["slope_se"], rel=1e-9)
    assert (windows["window_lo"] == WINDOW[0]).all()
    thermo = windows[windows["series"] == "thermo"].sort_values("window_hi")
    assert thermo["window_hi"].is_monotonic_increasing and len(thermo) > 5
    # one window by hand: every run's thermo gradient over [0, end], then e = a (h - 1)
    row = thermo.iloc[len(thermo) // 2]
    samples = results(reported, "samples.csv")
    grads = {}
    for run_id in samples["run_id"]:
        curve = read_curve(reported / "runs" / run_id)
        strain = curve["strain"]
        inside = curve[
            curve["fn_mean"].notna()
            & (strain >= WINDOW[0] - TOL)
            & (strain <= row["window_hi"] + TOL)
        ]
        grads[run_id] = own_fit(inside["strain"].to_numpy(), inside["fn_mean"].to_numpy())[0]
    g = samples["run_id"].map(grads)
    ref = g[samples["h"] == 1].mean()
    x = samples["h"] - 1
    e = g / (samples["h"] ** 2 * ref) - 1
    a = (x * e)[x > 0].sum() / (x * x)[x > 0].sum()
    assert row["slope"] == pytest.approx(a, rel=1e-6)
    md = (reported / "results" / "windows.md").read_text()
    assert md.count("\n| exact |") == len(windows)
    assert (reported / "results" / "fig_windows.png").is_file()


def test_one_page_per_campaign_holds_the_answer_and_every_table_and_figure(
    reported: Path,
) -> None:
    """results/README.md and a self-contained index.html: the h_max table first, every
    figure of results/ inline (no file or network it would need), every table linked."""
    from html.parser import HTMLParser

    results_dir = reported / "results"

    class Page(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.figures: list[str] = []
            self.links: list[str] = []
            self.sources: list[str] = []
            self.headline_rows = 0
            self._table = ""

        def handle_starttag(self, tag: str, attrs: list) -> None:
            attrs = dict(attrs)
            if tag == "figure":
                self.figures.append(attrs["id"])
            if tag == "a":
                self.links.append(attrs["href"])
            if tag == "img":
                self.sources.append(attrs["src"])
            if tag == "table":
                self._table = attrs.get("class", "")
            if tag == "tr" and self._table == "headline":
                self.headline_rows += 1

    page = Page()
    page.feed((results_dir / "index.html").read_text(encoding="utf-8"))
    drawn = {p.stem for p in results_dir.glob("*.png")} | {
        p.stem for p in results_dir.glob("*.svg")
    }
    assert {Path(f).stem for f in page.figures} == drawn and drawn
    assert all(src.startswith("data:image/png;base64,") for src in page.sources)
    tables = {p.name for p in results_dir.glob("*.csv")} | {
        p.name for p in results_dir.glob("*.md")
    }
    assert tables - {"README.md"} <= set(page.links)
    hmax = results(reported, "hmax.csv")
    bias = results(reported, "bias.csv")
    assert page.headline_rows >= (len(hmax) + 1) + (len(bias) + 1)
    readme = (results_dir / "README.md").read_text(encoding="utf-8")
    assert readme.index("h_max") < readme.index("## Figures") < readme.index("## Files")
    for r in hmax.itertuples():
        assert f"| {r.measure} | {r.rule} |" in readme
    assert "nan" not in readme


def test_trend_matches_numpy_and_a_t_interval() -> None:
    rng = np.random.default_rng(1)
    h = np.repeat([2.0, 2.5, 3.0, 3.5, 4.0], 4)
    err = 0.01 + 0.005 * h + rng.normal(0, 0.002, h.size)
    fit = trend(h, err)
    slope, intercept = np.polyfit(h, err, 1)
    assert fit["slope"] == pytest.approx(slope, rel=1e-10)
    assert fit["intercept"] == pytest.approx(intercept, rel=1e-10)
    _, se, r2 = own_fit(h, err)
    assert fit["slope_se"] == pytest.approx(se, rel=1e-8)
    assert fit["r2"] == pytest.approx(r2, rel=1e-8)
    t975_18 = 2.10092204024096  # Student t, 18 dof, 97.5 %
    assert fit["slope_lo"] == pytest.approx(slope - t975_18 * se, rel=1e-8)
    assert fit["slope_hi"] == pytest.approx(slope + t975_18 * se, rel=1e-8)
    assert fit["slope_lo"] < 0.005 < fit["slope_hi"]
    assert all(math.isnan(v) for v in trend(np.full(4, 2.0), np.arange(4.0)).values())


def test_summary_holds_the_same_numbers_and_provenance(reported: Path) -> None:
    summary = json.loads((reported / "results" / "summary.json").read_text())
    samples = results(reported, "samples.csv")
    assert summary["cgscale_version"] == __import__("cgscale").__version__
    assert summary["runs"]["used"] == sorted(samples["run_id"])
    assert summary["runs"]["excluded"] == []
    assert summary["measure"] == {
        "name": "average_contact_force",
        "quantity": "contact_force",
        "level": "particle",
        "convention": "3D",
        "factor": {"exact": "h^2"},
    }
    # every declared measure has its own tables; the primary's equal the top-level ones
    measures = summary["measures"]
    assert set(measures) == {
        "average_contact_force",
        "average_contact_force_2d",
        "deviator_stress",
        "volumetric_strain",
    }
    assert measures["average_contact_force"]["errors"] == summary["errors"]
    assert measures["deviator_stress"]["level"] == "system"
    assert {t["lambda_F"] for t in measures["deviator_stress"]["table3"]} == {1.0}
    primary = reported / "results" / "measures" / "average_contact_force"
    assert (primary / "errors.csv").read_bytes() == (
        reported / "results" / "errors.csv"
    ).read_bytes()
    by_id = {s["run_id"]: s for s in summary["samples"]}
    for row in samples.itertuples(index=False):
        assert by_id[row.run_id]["gradient"] == pytest.approx(row.gradient_N, rel=1e-11)
    errors = results(reported, "errors.csv")
    assert [e["mean_err"] for e in summary["errors"]] == pytest.approx(
        errors["mean_err"].tolist(), rel=1e-11
    )
    assert "Eq. 36" in summary["readings"]["eq36"]
    for name in ("fig4_force_strain.png", "fig5_error_vs_scale.png", "fig6_variance_vs_scale.png"):
        assert (reported / "results" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- rebuilds and edge cases


def snapshot(campaign: Path) -> dict[str, bytes]:
    files = sorted(p for p in (campaign / "results").rglob("*") if p.is_file())
    files += sorted(campaign.glob("runs/*/curve.csv"))
    return {str(p.relative_to(campaign)): p.read_bytes() for p in files}


def test_two_reports_are_byte_identical(tiny_campaign: Path, tmp_path: Path) -> None:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path)
    build_report(campaign)
    first = snapshot(campaign)
    shutil.rmtree(campaign / "results")
    build_report(campaign)
    second = snapshot(campaign)
    assert first.keys() == second.keys()
    assert {k for k in first if first[k] != second[k]} == set()
    assert any(k.endswith("summary.json") for k in first)


def test_results_are_rebuilt_only_when_their_inputs_change(
    tiny_campaign: Path,  # noqa: F811
    tmp_path: Path,
) -> None:
    """results/inputs.json records the hash of what the results were built from: the same
    inputs keep them as they are; another option, a changed run record or a missing file
    rebuilds them; force always does."""
    campaign = copy_campaign(tiny_campaign, tmp_path)
    first = build_report(campaign)
    assert not first.cached and (campaign / "results" / "inputs.json").is_file()
    stamp = (campaign / "results" / "summary.json").stat().st_mtime_ns
    again = build_report(campaign)
    assert again.cached and again.used == first.used and again.files == first.files
    assert again.excluded == first.excluded and again.measure == first.measure
    assert (campaign / "results" / "summary.json").stat().st_mtime_ns == stamp
    assert not build_report(campaign, figures=False).cached  # another option
    assert not build_report(campaign, figures=False, force=True).cached
    assert build_report(campaign, figures=False).cached
    (campaign / "results" / "table3.md").unlink()  # a file gone: rebuilt, not trusted
    rebuilt = build_report(campaign, figures=False)
    assert not rebuilt.cached and (campaign / "results" / "table3.md").is_file()
    done = next((campaign / "runs").glob("*/DONE.json"))
    record = json.loads(done.read_text())
    done.write_text(json.dumps({**record, "wall_s": record["wall_s"] + 1.0}))  # a record changed
    assert not build_report(campaign, figures=False).cached
    cli = CliRunner().invoke(app, ["report", str(campaign), "--no-figures"])
    assert cli.exit_code == 0 and "unchanged inputs" in cli.output


def test_missing_h1_gives_no_theory(tiny_campaign: Path, tmp_path: Path) -> None:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path)
    h1 = [r for r, p in runs_by_id(campaign).items() if p["factor"] == 1.0]
    for run_id in h1:
        (campaign / "runs" / run_id / "DONE.json").unlink()
    summary = build_report(campaign)
    assert {e.run_id for e in summary.excluded} == set(h1)
    assert {e.status for e in summary.excluded} == {"pending"}
    table = results(campaign, "table3.csv")
    assert table["theory_N"].isna().all() and len(table) == 2
    assert table.loc[table["h"] == 1, "n_samples"].item() == 0
    assert len(results(campaign, "errors.csv")) == 0
    assert results(campaign, "samples.csv")["rel_error"].isna().all()
    data = json.loads((campaign / "results" / "summary.json").read_text())
    assert any("no finished h = 1 run" in note for note in data["notes"])
    assert data["errors"] == []
    assert "no h = 1: no theory" in (campaign / "results" / "table3.md").read_text()


def test_failed_missing_and_unusable_runs_are_listed_and_excluded(
    tiny_campaign: Path,  # noqa: F811
    tmp_path: Path,
) -> None:
    campaign = copy_campaign(tiny_campaign, tmp_path)
    h2 = sorted(r for r, p in runs_by_id(campaign).items() if p["factor"] == 2.0)
    failed, missing, broken = h2
    (campaign / "runs" / failed / "DONE.json").unlink()
    (campaign / "runs" / failed / "FAILED.json").write_text(
        json.dumps({"status": "failed", "reason": "timeout after 300 s"})
    )
    shutil.rmtree(campaign / "runs" / missing)
    dump = campaign / "runs" / broken / "contacts.dump"
    lines = dump.read_text().splitlines(keepends=True)
    lines[12] = "1 2 x 4 5 6\n"
    dump.write_text("".join(lines))
    summary = build_report(campaign)
    status = {e.run_id: (e.status, e.reason) for e in summary.excluded}
    assert status[failed] == ("failed", "timeout after 300 s")
    assert status[missing] == ("missing", "no run directory")
    assert status[broken][0] == "unusable"
    assert "contacts.dump:13: field 'x' is not a number" in status[broken][1]
    samples = results(campaign, "samples.csv")
    assert set(samples["run_id"]).isdisjoint(h2) and len(samples) == 3
    table = results(campaign, "table3.csv")
    assert table.loc[table["h"] == 2, "n_samples"].item() == 0
    data = json.loads((campaign / "results" / "summary.json").read_text())
    assert sorted(e["run_id"] for e in data["runs"]["excluded"]) == sorted(h2)


def test_single_sample_has_empty_variance(tiny_campaign: Path, tmp_path: Path) -> None:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path)
    h2 = sorted((p["seed"], r) for r, p in runs_by_id(campaign).items() if p["factor"] == 2.0)
    for _, run_id in h2[1:]:
        (campaign / "runs" / run_id / "DONE.json").unlink()
    build_report(campaign)
    text = (campaign / "results" / "errors.csv").read_text().splitlines()
    header = text[0].split(",")
    rows = [dict(zip(header, line.split(","), strict=True)) for line in text[1:]]
    single = [r for r in rows if r["h"] == "2"]
    assert len(single) == len(COUNTS)
    for r in single:
        assert r["n_used"] == "1" and r["var_err"] == "" and r["ci_lo"] == r["ci_hi"] == ""
        assert r["mean_err"] == r["err_of_mean"] != ""
    data = json.loads((campaign / "results" / "summary.json").read_text())
    for e in data["errors"]:
        if e["h"] == 2.0:
            assert e["var_err"] is None and e["ci_lo"] is None


def test_missing_campaign_json_is_a_stats_error(tmp_path: Path) -> None:
    with pytest.raises(StatsError, match=r"no campaign\.json"):
        build_report(tmp_path)


# ---------------------------------------------------------------- the command


def test_cli_report_and_2d_measure(tiny_campaign: Path, tmp_path: Path) -> None:  # noqa: F811
    campaign = copy_campaign(tiny_campaign, tmp_path)
    runner = CliRunner()
    result = runner.invoke(app, ["report", str(campaign), "--no-figures"])
    assert result.exit_code == 0, result.output
    assert "6 runs used, 0 excluded, measure average_contact_force" in result.output
    errors_3d = results(campaign, "errors.csv")
    assert not (campaign / "results" / "fig4_force_strain.png").exists()

    result = runner.invoke(app, ["report", str(campaign), "--measure", "average_contact_force_2d"])
    assert result.exit_code == 0, result.output
    table = results(campaign, "table3.csv")
    samples = results(campaign, "samples.csv")
    assert set(table["factor"]) == {"h"} and set(table["convention"]) == {"2D"}
    ref = samples[samples["h"] == 1]["gradient_N_per_m"].mean()
    np.testing.assert_allclose(table["theory_N_per_m"], table["h"] * ref, rtol=1e-10)
    # F_2d = F / t with t = 2 r_max ~ h: the relative errors are those of the 3D measure
    np.testing.assert_allclose(
        results(campaign, "errors.csv")["mean_err"], errors_3d["mean_err"], rtol=1e-6
    )
    assert (campaign / "results" / "fig4_force_strain.png").exists()


def test_cli_report_errors_are_one_red_line(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["report", str(tmp_path / "nowhere")])
    assert result.exit_code == 2  # bad input
    assert result.output.strip().startswith("error:")
    assert "no campaign.json" in result.output and "Traceback" not in result.output
    result = CliRunner().invoke(app, ["report", str(tmp_path), "--measure", "force"])
    assert result.exit_code == 2


def test_the_campaigns_series_is_used_alone(tiny_campaign: Path, tmp_path: Path) -> None:  # noqa: F811
    """``analysis.series: thermo``: every gradient is the thermo series' (its own fit)."""
    campaign = copy_campaign(tiny_campaign, tmp_path)
    index = json.loads((campaign / "campaign.json").read_text())
    index["spec"]["analysis"]["series"] = "thermo"
    (campaign / "campaign.json").write_text(json.dumps(index))
    build_report(campaign)
    samples = results(campaign, "samples.csv")
    assert set(samples["series"]) == {"thermo"}
    for row in samples.itertuples(index=False):
        curve = read_curve(campaign / "runs" / row.run_id)
        inside = curve["strain"].between(WINDOW[0] - TOL, WINDOW[1] + TOL)
        th = curve[inside & curve["fn_mean"].notna()]
        slope, _, _ = own_fit(th["strain"].to_numpy(), th["fn_mean"].to_numpy())
        assert row.gradient_N == pytest.approx(slope, rel=1e-8)
        assert row.n_points == len(th)
    summary = json.loads((campaign / "results" / "summary.json").read_text())
    assert summary["force_series"] == "thermo"
