"""What the report costs (issue 20 item 1), and that its shortcuts change none of its files.

- The figures drawn by worker processes, with every run parsed beforehand (``prefetch``, as
  ``cgscale run`` does while the campaign runs), are byte for byte the files drawn and parsed
  in the report's own process (``CGSCALE_FIGURE_WORKERS=0``), tables, pages and run files
  included; the same build twice gives the same bytes.
- ``cgscale status``, a kept report and a zero-change ``cgscale run`` import none of numpy,
  pandas, scipy, matplotlib and pint (the parsed units and counts come from the memo).
- The unit memo gives what pint gives, and a damaged memo file is ignored.
- The margins set from the labels' widths keep every label inside its figure.
"""

from __future__ import annotations

import filecmp
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.conftest import PYTHON, ROOT
from tests.parse.test_parse_dump import tiny_campaign  # noqa: F401  (fixture)

#: What a command that has nothing to compute must not import.
HEAVY = ("numpy", "pandas", "scipy", "matplotlib", "pint")


def _copy(src: Path, dst: Path) -> Path:
    out = dst / src.name
    shutil.copytree(src, out, symlinks=True)
    return out


def _files(root: Path) -> dict[str, Path]:
    return {
        p.relative_to(root).as_posix(): p
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.is_symlink() and "prepared" not in p.relative_to(root).parts
    }


def _build(campaign: Path, *, workers: str, prefetched: bool) -> None:
    """The report of ``campaign`` built in a fresh interpreter (its own figure workers)."""
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from cgscale.stats import build_report\n"
        "from cgscale.stats.campaign import prefetch\n"
        "campaign = Path(sys.argv[1])\n"
        "if sys.argv[2] == '1':\n"
        "    for run in sorted((campaign / 'runs').iterdir()):\n"
        "        prefetch(run)\n"
        "assert not build_report(campaign, force=True).cached\n"
    )
    env = {**os.environ, "CGSCALE_FIGURE_WORKERS": workers}
    proc = subprocess.run(
        [PYTHON, "-c", code, str(campaign), "1" if prefetched else "0"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def built(
    tiny_campaign: Path,  # noqa: F811
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, Path]:
    """The tiny campaign reported twice: in one process, unparsed (``here``); by figure
    workers after every run was prefetched (``workers``)."""
    here = _copy(tiny_campaign, tmp_path_factory.mktemp("here"))
    workers = _copy(tiny_campaign, tmp_path_factory.mktemp("workers"))
    _build(here, workers="0", prefetched=False)
    _build(workers, workers="2", prefetched=True)
    return here, workers


def test_workers_and_prefetch_write_the_same_files(built: tuple[Path, Path]) -> None:
    here, workers = built
    a, b = _files(here), _files(workers)
    assert a.keys() == b.keys()
    written = [k for k in a if k.startswith("results/") or k.endswith(("curve.csv", "state.json"))]
    assert any(k.endswith(".png") for k in written) and any(k.endswith(".svg") for k in written)
    differ = [k for k in written if not filecmp.cmp(a[k], b[k], shallow=False)]
    assert differ == []
    listed = set(json.loads((workers / "results" / "inputs.json").read_text())["files"])
    assert all((workers / "results" / name).stat().st_size > 0 for name in listed)
    results = {k.removeprefix("results/") for k in written if k.startswith("results/")}
    # what the report lists is there; what it does not list: itself, the SVG beside a PNG
    svgs = {n for n in results if n.endswith(".svg") and n.removesuffix(".svg") + ".png" in listed}
    assert listed <= results and results - listed <= {"inputs.json"} | svgs


def test_a_rebuild_gives_the_same_bytes(built: tuple[Path, Path], tmp_path: Path) -> None:
    _, workers = built
    again = _copy(workers, tmp_path)
    _build(again, workers="2", prefetched=False)
    a, b = _files(workers / "results"), _files(again / "results")
    assert a.keys() == b.keys()
    assert [k for k in a if not filecmp.cmp(a[k], b[k], shallow=False)] == []


def _imports(*argv: str, cache: Path) -> tuple[subprocess.CompletedProcess[str], list[str]]:
    """``cgscale ARGV`` in a fresh interpreter: its result and which of :data:`HEAVY` it
    imported."""
    code = (
        "import runpy, sys\n"
        f"sys.argv = ['cgscale', *{list(argv)!r}]\n"
        "code = 0\n"
        "try:\n"
        "    runpy.run_module('cgscale', run_name='__main__')\n"
        "except SystemExit as exc:\n"
        "    code = exc.code or 0\n"
        f"print('HEAVY', sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
        "sys.exit(code)\n"
    )
    env = {**os.environ, "CGSCALE_CACHE_DIR": str(cache)}
    proc = subprocess.run(
        [PYTHON, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    line = next(x for x in proc.stdout.splitlines() if x.startswith("HEAVY "))
    return proc, json.loads(line.removeprefix("HEAVY ").replace("'", '"'))


def test_status_a_kept_report_and_a_rerun_import_no_numerics(
    built: tuple[Path, Path],
    tiny_campaign: Path,  # noqa: F811
    tmp_path: Path,
) -> None:
    _, workers = built
    out = tmp_path / "out"
    out.mkdir()
    campaign = _copy(workers, out)
    spec = tiny_campaign.parent.parent / "tiny.yaml"  # the file the campaign was run from
    cache = tmp_path / "cache"  # an empty memo: the first run fills it
    proc, heavy = _imports("status", str(campaign), cache=cache)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert heavy == []
    proc, heavy = _imports("report", str(campaign), cache=cache)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "unchanged inputs" in proc.stdout and heavy == []
    for _ in range(2):  # the first run fills the empty memo, the second uses it
        proc, heavy = _imports("run", str(spec), "--out", str(out), "--quiet", cache=cache)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert "already done, 0 to run" in proc.stdout
        assert "unchanged inputs: kept" in proc.stdout
    assert heavy == []


MEMO_PROBE = """
import json, sys
from cgscale.errors import UnitError
from cgscale.deck.templates import template_module, templates_dir
from cgscale.packing import RadiusDistribution
from cgscale.units import Dimension, parse_quantity
expected_count = template_module(templates_dir() / "biaxial2d", "discs").expected_count
values = [
    parse_quantity("100 MPa", "Pa"),
    parse_quantity("2650 kg/m^3", "kg/m^3"),
    parse_quantity("0.01 1/s", "1/s"),
    str(Dimension.of_unit("N/m")),
    expected_count(1.2, 2.4, 0.2, RadiusDistribution("gaussian", 0.02, 0.04)),
]
loaded = {m: m in sys.modules for m in ("pint", "scipy")}  # before pint is asked (below)
try:
    parse_quantity("100 furlongs per fortnight per", "m/s")
except UnitError as exc:
    values.append(str(exc))
print(json.dumps({"values": values, **loaded}))
"""


def _probe(cache: Path) -> dict:
    env = {**os.environ, "CGSCALE_CACHE_DIR": str(cache)}
    proc = subprocess.run(
        [PYTHON, "-c", MEMO_PROBE], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def test_the_memo_gives_what_pint_and_scipy_give(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    first = _probe(cache)  # empty: pint and scipy compute, the memo keeps what they gave
    assert first["pint"] and first["scipy"]
    assert sorted(p.name.split("-")[0] for p in cache.glob("*.json")) == ["packing", "units"]
    second = _probe(cache)
    assert second["values"] == first["values"]  # the refused string: pint's message again
    assert not second["pint"] and not second["scipy"]
    for path in cache.glob("*.json"):  # damaged files: ignored, computed again
        path.write_text(json.dumps({k: "x" for k in json.loads(path.read_text())}))
    third = _probe(cache)
    assert third["values"] == first["values"] and third["pint"] and third["scipy"]
    for path in cache.glob("*.json"):
        path.write_text("not json")
    assert _probe(cache)["values"] == first["values"]
    env_off = _probe_off(tmp_path / "off")
    assert env_off == first["values"] and not (tmp_path / "off").exists()


def _probe_off(cache: Path) -> list:
    env = {**os.environ, "CGSCALE_CACHE_DIR": str(cache), "CGSCALE_MEMO": "0"}
    proc = subprocess.run(
        [PYTHON, "-c", MEMO_PROBE], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])["values"]


def test_the_margins_keep_every_label_inside_the_figure_and_off_its_neighbours() -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cgscale.stats import figures as fg

    with fg._style():
        fig = Figure(figsize=(9.6, 5.2))
        axes = fig.subplots(2, 3, height_ratios=[2, 1])
        for i, ax in enumerate(axes.flat):
            ax.plot([0.0, 1.0 + i], [-0.000123 * (i + 1), 123456.7 * (i + 1)])
            ax.set_title(f"a panel's title, {i}", fontsize=8)
            ax.set_xlabel("scale factor h [-]")
            ax.set_ylabel("mean relative error [-]")
        axes[1][2].plot([0.0, 1.0], [1e-7, 3e-7])  # an offset text above the axes
        fg._layout(fig)
        renderer = FigureCanvasAgg(fig).get_renderer()
        whole = fig.get_tightbbox(renderer)
        width, height = fig.get_size_inches()
        assert whole.x0 >= 0 and whole.y0 >= 0 and whole.x1 <= width and whole.y1 <= height
        for ax in axes.flat:
            own = ax.get_tightbbox(renderer)  # the axes with its labels, in pixels
            for other in axes.flat:
                if other is not ax:
                    assert not own.overlaps(other.bbox), (ax.get_title(), other.get_title())


DRAW_PROBE = """
import sys, threading
from pathlib import Path
import pandas as pd
from cgscale.stats.drawing import Drawing, _context
cost = pd.DataFrame({
    "rule": ["exact", "exact"], "h": [1.0, 2.0], "mean_wall_s": [20.0, 6.0],
    "sd_wall_s": [1.0, 0.5], "particles_exponent": ["-2", "-2"], "steps_exponent": ["-1", "-1"],
    "cost_law": ["h^-3", "h^-3"], "mode": ["coarse_grain", "coarse_grain"],
})
out = Path(sys.argv[1])
with Drawing(0) as here:
    here.draw("fig_cost_vs_scale", cost, out / "here.png")
stop = threading.Event()
other = threading.Thread(target=stop.wait)  # a thread: no fork, a fork server
other.start()
try:
    method = _context().get_start_method()
    with Drawing(2) as drawing:
        drawing.draw("fig_cost_vs_scale", cost, out / "served.png")
        drawing.wait()
finally:
    stop.set()
print(method)
"""


def test_a_fork_server_draws_the_figure_drawn_here(tmp_path: Path) -> None:
    proc = subprocess.run(
        [PYTHON, "-c", DRAW_PROBE, str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.split()[-1] == "forkserver"
    assert (tmp_path / "served.png").read_bytes() == (tmp_path / "here.png").read_bytes()


def test_the_cost_law_counts_the_dimensions_the_particles_fill() -> None:
    """A monolayer's particles go as h^-2 at a fixed domain, a volume's as h^-3: the cost
    law of exact coarse graining is h^-3 in 2D and h^-4 in 3D (steps h^-1 in both)."""
    from fractions import Fraction

    from cgscale.stats.build import particle_dimension
    from cgscale.stats.cost import cost_exponents

    assert cost_exponents("exact", "coarse_grain") == (Fraction(-2), Fraction(-1))
    assert cost_exponents("exact", "coarse_grain", 3) == (Fraction(-3), Fraction(-1))
    # the dimension: a 3D state cell, else 2 (a run's statepoint without a template to load)
    cell3 = {"xlo": "xlo", "xhi": "xhi", "ylo": "ylo", "yhi": "yhi", "zlo": "zlo", "zhi": "zhi"}
    assert particle_dimension({"state": {"cell": cell3}}) == 3
    assert particle_dimension({"state": {"cell": {"xlo": "a", "xhi": "b"}}}) == 2
    assert particle_dimension(None) == 2


def test_a_template_says_its_dimension_in_run(tmp_path: Path) -> None:
    """``run.dimension`` wins over the state cell: a 3D template saying 2 is costed as a
    monolayer (and one saying 4 is refused when it loads: tests/deck/test_templates.py)."""
    import yaml

    from cgscale.stats.build import particle_dimension
    from tests.conftest import ROOT

    folder = tmp_path / "mine"
    shutil.copytree(ROOT / "templates" / "hopper3d", folder)
    raw = yaml.safe_load((folder / "template.yaml").read_text())
    raw["run"]["dimension"] = 2  # its state cell is 3D; the declaration wins
    (folder / "template.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    record = {"template_path": str(folder), "state": raw["state"]}
    assert particle_dimension(record) == 2
    assert particle_dimension({"state": raw["state"]}) == 3  # no template: the cell's
