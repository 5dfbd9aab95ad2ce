"""Cost of the biaxial deck's diagnostics, measured side by side in one run.

    .venv/bin/python bench/bench_deck.py [--size tiny|smoke|WxH] [--repeats 3] [--run-end]

Renders one run (h = 1, seed 0) of ``tests/campaigns/tiny.yaml`` (about 200 particles; ``--size
smoke`` is the 1.2 x 2.4 m sample of ``campaigns/smoke.yaml``, ``--size 0.9x1.8`` any other one)
with ``cgscale render`` and times the real ``liggghts`` on two decks in one run:

- with: ``in.biaxial2d`` as rendered (all thermo columns, the contact dump, the particle dumps);
- without: the same physics and the same steps without diagnostics: no ``dump``,
  ``dump_modify`` or ``write_dump``, no compute that nothing left in the deck reads, and
  ``thermo_style custom step`` plus only the columns whose variables the deck evaluates
  between runs (``${conv}`` of the consolidation loop, ``${rmin}`` of a marker line, ...):
  LIGGGHTS refuses ("Compute used in variable between runs is not current") a compute that
  was not invoked on the last step of the run before, and thermo is what invokes them there.
  ``thermo ${n_thermo}`` stays, for the same reason. The columns kept follow from the deck's
  text, not from a list here; a probe run (``--no-probe`` skips it) shows that the bare
  ``thermo_style custom step`` does fail.
- ``--run-end`` adds a third deck: ``thermo_style custom step`` alone, the computes those
  variables name given LIGGGHTS' ``update_on_run_end yes`` instead of the thermo columns.

Each variant runs ``--repeats`` times, interleaved (with, without, with, ...), one LIGGGHTS at a
time; wall time by ``time.perf_counter`` around the subprocess. Per variant: the median wall
time, the particle-steps (particles x the last step), microseconds per particle-step, and the
ratio with / without. Both variants must print the same ``CGSCALE`` marker lines (the same
steps and the same numbers), or the comparison is void. The table goes to stdout, to
``bench/results/deck_diagnostics.md`` and as a bar figure to ``docs/img/bench_deck.png``.

The same runs are also shown by steadier clocks: the best wall time, the CPU time, LIGGGHTS'
own loop time and the share of it that LIGGGHTS books as output (``Outpt``: thermo with the
computes it invokes, and dumps). Loop time over its non-output part is each deck's slow-down by
its in-loop diagnostics, independent of how busy the machine is (the physics is the same).

Target: a guard against diagnostics that grow expensive, not a tight bound: with / without at
most ``--target`` (default 1.25) in the best wall time per particle-step of the repeats (best of,
as ``bench_packing.py`` and ``bench_parse.py``: other load only adds time; the medians of these
few seconds' runs move by 10-20 % on a shared 2-core machine). Exit status 1 if missed or if
the variants differ.
"""

from __future__ import annotations

import argparse
import datetime as dt
import difflib
import json
import os
import re
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DECK = "in.biaxial2d"
SIZES = {"tiny": (0.6, 1.2), "smoke": (1.2, 2.4)}
NOT_CURRENT = "not current"

REF = re.compile(r"\b([cvf])_([A-Za-z0-9_]+)")
IMMEDIATE = re.compile(r"\$\{(\w+)\}|\$([A-Za-z])\b")
EXPRESSION = re.compile(r"\$\(([^()]*(?:\([^()]*\)[^()]*)*)\)")
REMOVED = ("dump", "dump_modify", "write_dump", "undump")


# ---------------------------------------------------------------------------- the deck variants
@dataclass
class Line:
    """One logical deck line: its original text (with continuations) and its joined words."""

    text: str
    words: list[str]

    @property
    def command(self) -> str:
        return self.words[0] if self.words else ""


@dataclass
class Variant:
    text: str
    kept_columns: list[str] = field(default_factory=list)
    removed_columns: list[str] = field(default_factory=list)
    removed_computes: list[str] = field(default_factory=list)
    removed_lines: list[str] = field(default_factory=list)
    read_by: dict[str, list[str]] = field(default_factory=dict)
    run_end_computes: list[str] = field(default_factory=list)


def logical_lines(text: str) -> list[Line]:
    lines: list[Line] = []
    pending: list[str] = []
    for raw in text.splitlines(keepends=True):
        pending.append(raw)
        body = raw.split("#", 1)[0].rstrip()
        if body.endswith("&"):
            continue
        joined = " ".join(p.split("#", 1)[0].rstrip().rstrip("&") for p in pending)
        lines.append(Line("".join(pending), joined.split()))
        pending = []
    if pending:
        lines.append(Line("".join(pending), " ".join(pending).split()))
    return lines


def _refs(text: str) -> set[tuple[str, str]]:
    """The variables (v), computes (c) and fixes (f) a piece of deck text names."""
    refs = {(kind, name) for kind, name in REF.findall(text)}
    refs |= {("v", a or b) for a, b in IMMEDIATE.findall(text)}
    return refs


def _immediate(text: str) -> set[tuple[str, str]]:
    """What a line evaluates when LIGGGHTS reads it: ``${name}``, ``$x`` and ``$(expr)``."""
    found = {("v", a or b) for a, b in IMMEDIATE.findall(text)}
    for expr in EXPRESSION.findall(text):
        found |= {(kind, name) for kind, name in REF.findall(expr)}
    return found


def _body(line: Line) -> str:
    return " ".join(line.words)


def strip_diagnostics(text: str, *, keep_needed: bool = True, run_end: bool = False) -> Variant:
    """The deck ``text`` without its diagnostics (see the module doc).

    ``keep_needed=False`` is the naive variant of the probe: ``thermo_style custom step`` and
    no dumps, every compute left in place. ``run_end=True``: ``thermo_style custom step`` only,
    and the computes the deck evaluates between runs get LIGGGHTS' ``update_on_run_end yes``
    (after the style) instead of thermo columns.
    """
    lines = logical_lines(text)
    deps: dict[tuple[str, str], set[tuple[str, str]]] = {}
    roots: set[tuple[str, str]] = set()
    immediate: dict[tuple[str, str], list[str]] = {}
    columns: list[str] = []
    for line in lines:
        cmd, body = line.command, _body(line)
        if cmd in ("variable", "compute") and len(line.words) > 2:
            key = ("v" if cmd == "variable" else "c", line.words[1])
            deps.setdefault(key, set()).update(_refs(" ".join(line.words[2:])))
        elif cmd == "thermo_style":
            columns = line.words[2:]
        elif cmd not in REMOVED:
            roots |= _refs(body)
        if cmd not in REMOVED and cmd != "thermo_style":
            for key in _immediate(body):
                immediate.setdefault(key, []).append(body)

    def closure(start: set[tuple[str, str]]) -> set[tuple[str, str]]:
        seen: set[tuple[str, str]] = set()
        todo = list(start)
        while todo:
            key = todo.pop()
            if key in seen:
                continue
            seen.add(key)
            todo.extend(deps.get(key, ()))
        return seen

    def uses_compute(key: tuple[str, str]) -> bool:
        return any(kind == "c" for kind, _ in closure({key}))

    # a column stays if the deck evaluates it (or its compute) at once, between runs
    kept = ["step"]
    read_by: dict[str, list[str]] = {}
    for col in columns[1:] if keep_needed else []:
        kind, _, name = col.partition("_")
        key = (kind, name)
        if kind in ("v", "c") and key in immediate and uses_compute(key):
            kept.append(col)
            read_by[col] = immediate[key]
    needed = closure(roots | {(c.split("_", 1)[0], c.split("_", 1)[1]) for c in kept[1:]})
    computes = [ln.words[1] for ln in lines if ln.command == "compute" and len(ln.words) > 1]
    removed_computes = [c for c in computes if ("c", c) not in needed] if keep_needed else []
    # the computes LIGGGHTS checks between runs: those the read variables name directly (a
    # reduce invokes its own inputs)
    run_end_computes: set[str] = set()
    if run_end:
        todo = [("v", col[2:]) for col in kept[1:] if col.startswith("v_")]
        run_end_computes = {col[2:] for col in kept[1:] if col.startswith("c_")}
        seen: set[tuple[str, str]] = set()
        while todo:
            key = todo.pop()
            if key in seen:
                continue
            seen.add(key)
            for kind, name in deps.get(key, ()):
                if kind == "c":
                    run_end_computes.add(name)
                elif kind == "v":
                    todo.append((kind, name))
        kept = ["step"]

    out: list[str] = []
    removed_lines: list[str] = []
    for line in lines:
        cmd = line.command
        if cmd in REMOVED or (cmd == "compute" and line.words[1] in removed_computes):
            removed_lines.append(_body(line))
            continue
        if cmd == "thermo_style":
            out.append(f"thermo_style    custom {' '.join(kept)}\n")
            continue
        if cmd == "compute" and line.words[1] in run_end_computes:
            words = line.words
            out.append(" ".join([*words[:4], "update_on_run_end yes", *words[4:]]) + "\n")
            continue
        out.append(line.text)
    return Variant(
        text="".join(out),
        kept_columns=kept,
        removed_columns=[c for c in columns if c not in kept],
        removed_computes=removed_computes,
        removed_lines=removed_lines,
        read_by=read_by,
        run_end_computes=sorted(run_end_computes),
    )


# ---------------------------------------------------------------------------- rendering, running
def parse_size(value: str) -> tuple[float, float]:
    if value in SIZES:
        return SIZES[value]
    match = re.fullmatch(r"\s*([0-9.]+)\s*[xX]\s*([0-9.]+)\s*", value)
    if not match:
        raise argparse.ArgumentTypeError(f"--size: tiny, smoke or WxH in metres, got {value!r}")
    return float(match.group(1)), float(match.group(2))


def render(work: Path, width: float, height: float) -> Path:
    """Render the h = 1, seed 0 run of the tiny campaign at ``width`` x ``height``; its dir."""
    text = (ROOT / "tests" / "campaigns" / "tiny.yaml").read_text()
    text = text.replace("campaign: tiny", "campaign: benchdeck")
    text = re.sub(r"(?m)^(\s*width:).*$", rf"\1 {width:g} m", text)
    text = re.sub(r"(?m)^(\s*height:).*$", rf"\1 {height:g} m", text)
    campaign = work / "benchdeck.yaml"
    campaign.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", "render", str(campaign), "--out", str(work / "out")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"cgscale render failed:\n{proc.stdout}\n{proc.stderr}")
    decks = sorted((work / "out" / "benchdeck" / "runs").glob(f"*/{DECK}"))
    if len(decks) != 1:
        raise SystemExit(f"expected one rendered run, found {len(decks)}")
    return decks[0].parent


@dataclass
class Outcome:
    ok: bool
    wall_s: float
    cpu_s: float
    loop_s: float
    output_s: float
    last_step: int | None
    markers: list[str]
    version: str
    error: str
    failed_at: str = ""


def run_liggghts(run_dir: Path, liggghts: str, timeout: float) -> Outcome:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with (run_dir / "screen.txt").open("w") as screen:
        start = time.perf_counter()
        proc = subprocess.run(
            [liggghts, "-in", DECK, "-log", "log.liggghts"],
            cwd=run_dir,
            stdout=screen,
            stderr=subprocess.STDOUT,
            env=env,
            timeout=timeout,
            check=False,
        )
        wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    text = (run_dir / "screen.txt").read_text(errors="replace")
    markers = [ln.strip() for ln in text.splitlines() if ln.startswith("CGSCALE ")]
    done = [m for m in markers if m.startswith("CGSCALE loading_done")]
    step = re.search(r"step=(\d+)", done[-1]) if done else None
    loop = sum(float(x) for x in re.findall(r"^Loop time of ([0-9.eE+-]+)", text, re.M))
    # LIGGGHTS' "Outpt" share of each run: thermo (with the computes it invokes) and dumps
    output = sum(float(x) for x in re.findall(r"^Outpt\s+time \(%\) = ([0-9.eE+-]+)", text, re.M))
    version = next((ln.strip() for ln in text.splitlines() if ln.startswith("LIGGGHTS (")), "?")
    errors = [ln.strip() for ln in text.splitlines() if ln.startswith("ERROR")]
    # the log echoes each command before running it: the line before the ERROR failed
    log = run_dir / "log.liggghts"
    echoed = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    failed_at = next(
        (echoed[i - 1] for i in range(len(echoed) - 1, 0, -1) if echoed[i].startswith("ERROR")),
        "",
    )
    return Outcome(
        ok=proc.returncode == 0 and step is not None,
        wall_s=wall,
        cpu_s=cpu,
        loop_s=loop,
        output_s=output,
        last_step=int(step.group(1)) if step else None,
        markers=markers,
        version=version,
        error=errors[0] if errors else ("" if proc.returncode == 0 else f"exit {proc.returncode}"),
        failed_at=failed_at,
    )


def other_liggghts() -> int:
    """How many LIGGGHTS processes are running now (someone else's: ours run one at a time)."""
    count = 0
    for comm in Path("/proc").glob("[0-9]*/comm"):
        try:
            count += comm.read_text().strip() == "liggghts"
        except OSError:
            continue
    return count


def copy_run(src: Path, dst: Path, deck_text: str) -> Path:
    shutil.copytree(src, dst)
    (dst / DECK).write_text(deck_text)
    return dst


# ---------------------------------------------------------------------------- reporting
def summarise(outcomes: list[Outcome], particles: int) -> dict[str, float]:
    steps = outcomes[0].last_step or 0
    ps = particles * steps

    def med(values: object) -> float:
        return statistics.median(values)  # type: ignore[arg-type]

    wall = med(o.wall_s for o in outcomes)
    best = min(o.wall_s for o in outcomes)
    worst = max(o.wall_s for o in outcomes)
    cpu = med(o.cpu_s for o in outcomes)
    loop = med(o.loop_s for o in outcomes)
    return {
        "median_wall_s": wall,
        "min_wall_s": best,
        "max_wall_s": worst,
        "median_cpu_s": cpu,
        "median_loop_s": loop,
        "median_output_s": med(o.output_s for o in outcomes),
        "output_share": med(o.output_s / o.loop_s for o in outcomes),
        # loop time over its non-output part: the physics is the same in every deck, so this
        # is each deck's slow-down by its own output, free of how busy the machine was
        "loop_per_physics": med(o.loop_s / (o.loop_s - o.output_s) for o in outcomes),
        "particles": particles,
        "steps": steps,
        "particle_steps": ps,
        "us_per_particle_step": 1e6 * wall / ps,
        "us_per_particle_step_min": 1e6 * best / ps,
        "us_per_particle_step_max": 1e6 * worst / ps,
        "cpu_us_per_particle_step": 1e6 * cpu / ps,
        "loop_us_per_particle_step": 1e6 * loop / ps,
    }


LABELS = {
    "with": "with diagnostics",
    "without": "without",
    "run_end": "without, update_on_run_end",
}


def table(rows: dict[str, dict[str, float]]) -> list[str]:
    """The Markdown table: one row a variant, then the ratio of "with" to each other one."""
    lines = [
        "| deck | median wall (s) | particles | steps | particle-steps | µs / particle-step |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in rows.items():
        lines.append(
            f"| {LABELS[name]} | {r['median_wall_s']:.3f} | {r['particles']} | {r['steps']} | "
            f"{r['particle_steps']:.4g} | {r['us_per_particle_step']:.4f} |"
        )
    for name, r in rows.items():
        if name != "with":
            q = rows["with"]["us_per_particle_step"] / r["us_per_particle_step"]
            lines.append(f"| **ratio with / {LABELS[name]}** | | | | | **{q:.3f}** |")
    return lines


def noise_table(rows: dict[str, dict[str, float]]) -> list[str]:
    """The same runs by other clocks: best wall, CPU, LIGGGHTS' loop and its output share."""
    keys = [
        ("us_per_particle_step_min", "µs / particle-step, best wall", "{:.4f}"),
        ("cpu_us_per_particle_step", "CPU µs / particle-step", "{:.4f}"),
        ("loop_us_per_particle_step", "loop µs / particle-step", "{:.4f}"),
        ("output_share", "output share of the loop", "{:.2%}"),
        ("loop_per_physics", "loop / non-output loop", "{:.4f}"),
    ]
    lines = [
        "| deck | " + " | ".join(title for _, title, _ in keys) + " |",
        "|---|" + "---:|" * len(keys),
    ]
    for name, r in rows.items():
        cells = [fmt.format(r[key]) for key, _, fmt in keys]
        lines.append(f"| {LABELS[name]} | " + " | ".join(cells) + " |")
    for name, r in rows.items():
        if name == "with":
            continue
        cells = [
            "" if key == "output_share" else f"{rows['with'][key] / r[key]:.3f}"
            for key, _, _ in keys
        ]
        lines.append(f"| ratio with / {LABELS[name]} | " + " | ".join(cells) + " |")
    return lines


def figure(path: Path, rows: dict[str, dict[str, float]], ratio: float, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(rows)
    values = [rows[n]["us_per_particle_step"] for n in names]
    low = [v - rows[n]["us_per_particle_step_min"] for n, v in zip(names, values, strict=True)]
    high = [rows[n]["us_per_particle_step_max"] - v for n, v in zip(names, values, strict=True)]
    colours = ["#c0504d", "#4f81bd", "#9bbb59"][: len(names)]
    fig, ax = plt.subplots(figsize=(4.2 + 0.8 * (len(names) - 2), 3.4), dpi=120)
    ticks = [LABELS[n].replace(", ", ",\n") for n in names]
    bars = ax.bar(ticks, values, yerr=[low, high], capsize=4, color=colours)
    for bar, value in zip(bars, values, strict=True):
        ax.annotate(
            f"{value:.3f}",
            (bar.get_x() + bar.get_width() / 2, value),
            xytext=(4, 3),
            textcoords="offset points",
            ha="left",
            va="bottom",
            fontsize=8,
        )
    ax.set_ylabel("wall µs per particle-step")
    ax.set_title(f"biaxial deck: with / without diagnostics = {ratio:.3f}\n{label}", fontsize=9)
    ax.set_ylim(0, max(values) * 1.25)
    ax.set_xlabel("bars: median, whiskers: min and max of the repeats", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def markdown(
    *,
    command: str,
    started: dt.datetime,
    load: float,
    busy: int,
    version: str,
    size_label: str,
    repeats: int,
    rows: dict[str, dict[str, float]],
    verdict: list[str],
    deck: str,
    variant: Variant,
    probe: Outcome | None,
) -> str:
    wall_per_cpu = statistics.median(r["median_wall_s"] / r["median_cpu_s"] for r in rows.values())
    md = [
        "# Cost of the biaxial deck's diagnostics",
        "",
        f"Made by `{command}` on {started:%Y-%m-%d %H:%M %Z}: {os.cpu_count()} cores, load "
        f"average {load:.2f} and {busy} other LIGGGHTS processes running when it started "
        f"(median wall / CPU time of the runs: {wall_per_cpu:.2f}, 1 on an idle core); "
        f"{version}.",
        "",
        f"One run (h = 1, seed 0) of `tests/campaigns/tiny.yaml` at {size_label} "
        "(`preparation: {porosity_control: false}`). Each deck ran "
        f"{repeats} times, interleaved (with, without, with, ...), one LIGGGHTS at a time; wall "
        "time by `time.perf_counter` around the subprocess, the median of the repeats; "
        "particle-steps = particles x the last step.",
        "",
        *table(rows),
        "",
        "The same runs by other clocks (medians unless said): the best wall time of the "
        "repeats, the CPU time (user + system of the LIGGGHTS process), LIGGGHTS' loop time "
        "(the sum of its `Loop time` lines), the share of the loop LIGGGHTS books as "
        "`Outpt` (thermo with the computes it invokes, dumps), and the loop time over its "
        "non-output part: the physics is the same in every deck, so the ratio of the last "
        "column is the slow-down by the in-loop diagnostics alone, free of how busy the "
        "machine was (it misses start-up and the `write_dump` lines between runs).",
        "",
        *noise_table(rows),
        "",
        *(f"{line[0].upper()}{line[1:]}." for line in verdict),
        "",
        "## The deck without diagnostics",
        "",
        f"`thermo_style custom {' '.join(variant.kept_columns)}` instead of the deck's "
        f"{len(variant.kept_columns) + len(variant.removed_columns)} columns, "
        "`thermo ${n_thermo}` unchanged; removed: "
        + "; ".join(f"`{ln}`" for ln in variant.removed_lines)
        + " (the computes nothing left in the deck reads).",
        "",
        "The columns kept are the variables that the deck evaluates between runs and that "
        "depend on a compute: LIGGGHTS evaluates a compute between runs only if it was invoked "
        "on the last step of the run before, which thermo does for its columns. These "
        "columns (per-atom variables of the porosity and of the skeleton's velocity) still cost "
        "output time every "
        "`n_thermo` steps; `--run-end` measures a third deck without them.",
        "",
        *(
            f"- `{col}`: `{lines[0]}`"
            + (f" and {len(lines) - 1} more line{'s' * (len(lines) > 2)}" if len(lines) > 1 else "")
            for col, lines in variant.read_by.items()
        ),
        "",
    ]
    if probe is not None:
        if probe.ok:
            md.append(
                "Probe: `thermo_style custom step` alone ran through; the columns were not needed."
            )
        else:
            where = f" at `{probe.failed_at}`" if probe.failed_at else ""
            md.append(
                "Probe: the same deck with `thermo_style custom step` alone (every compute left "
                f"in) stops{where} with `{probe.error}`"
            )
        md.append("")
    if "run_end" in rows:
        md += [
            "`without, update_on_run_end`: `thermo_style custom step` alone, and the computes "
            "the read variables name ("
            + ", ".join(f"`{c}`" for c in variant.run_end_computes)
            + ") get `update_on_run_end yes` after their style, so LIGGGHTS updates them on the "
            "last step of every run without a thermo column.",
            "",
        ]
    diff = difflib.unified_diff(
        deck.splitlines(),
        variant.text.splitlines(),
        "with/in.biaxial2d",
        "without/in.biaxial2d",
        n=0,
        lineterm="",
    )
    md += ["```diff", *diff, "```", ""]
    return "\n".join(md)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--size", type=parse_size, default="tiny", help="tiny (0.6 x 1.2 m), smoke or WxH [m]"
    )
    parser.add_argument("--repeats", type=int, default=3, help="runs of each variant")
    parser.add_argument("--target", type=float, default=1.25, help="bound on the ratio")
    parser.add_argument("--no-probe", action="store_true", help="skip the bare-thermo probe")
    parser.add_argument(
        "--run-end",
        action="store_true",
        help="also a third deck: no thermo column, update_on_run_end on the computes read",
    )
    parser.add_argument("--liggghts", default=shutil.which("liggghts") or "liggghts")
    parser.add_argument("--timeout", type=float, default=900.0, help="per LIGGGHTS run [s]")
    parser.add_argument("--keep", type=Path, default=None, help="keep the runs here")
    parser.add_argument(
        "--results", type=Path, default=ROOT / "bench" / "results" / "deck_diagnostics.md"
    )
    parser.add_argument("--figure", type=Path, default=ROOT / "docs" / "img" / "bench_deck.png")
    parser.add_argument("--no-write", action="store_true", help="neither Markdown nor figure")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    width, height = args.size
    raw_argv = sys.argv[1:] if argv is None else argv
    command = " ".join([".venv/bin/python", "bench/bench_deck.py", *map(shlex.quote, raw_argv)])
    started = dt.datetime.now().astimezone()
    load = os.getloadavg()[0]
    busy = other_liggghts()

    work = args.keep or Path(tempfile.mkdtemp(prefix="cgscale-bench-deck-"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        rendered = render(work, width, height)
        particles = json.loads((rendered / "statepoint.json").read_text())["n_particles"]
        deck = (rendered / DECK).read_text()
        variant = strip_diagnostics(deck)
        texts = {"with": deck, "without": variant.text}
        if args.run_end:
            texts["run_end"] = strip_diagnostics(deck, run_end=True).text
        dirs = {name: copy_run(rendered, work / name, text) for name, text in texts.items()}

        probe: Outcome | None = None
        if not args.no_probe:
            naive = strip_diagnostics(deck, keep_needed=False).text
            probe = run_liggghts(copy_run(rendered, work / "probe", naive), args.liggghts, 300)

        outcomes: dict[str, list[Outcome]] = {name: [] for name in dirs}
        for i in range(args.repeats):
            for name, run_dir in dirs.items():
                outcome = run_liggghts(run_dir, args.liggghts, args.timeout)
                if not outcome.ok:
                    raise SystemExit(
                        f"the {LABELS[name]!r} deck failed (repeat {i + 1}): {outcome.error}; "
                        f"see {run_dir / 'screen.txt'}"
                    )
                outcomes[name].append(outcome)
                print(
                    f"  {LABELS[name]:28s} repeat {i + 1}: {outcome.wall_s:7.3f} s wall, "
                    f"{outcome.cpu_s:7.3f} s CPU, last step {outcome.last_step}",
                    file=sys.stderr,
                    flush=True,
                )
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)

    reference = outcomes["with"][0].markers
    same = all(o.markers == reference for runs in outcomes.values() for o in runs)
    rows = {name: summarise(runs, particles) for name, runs in outcomes.items()}
    base = rows["with"]
    ratio = rows["with"]["us_per_particle_step"] / rows["without"]["us_per_particle_step"]
    cpu_ratio = rows["with"]["median_cpu_s"] / rows["without"]["median_cpu_s"]
    min_ratio = rows["with"]["min_wall_s"] / rows["without"]["min_wall_s"]
    ok = same and min_ratio <= args.target
    version = outcomes["with"][0].version
    size_label = f"{width:g} x {height:g} m, {particles} particles, {rows['with']['steps']} steps"
    verdict = [
        "all decks print the same CGSCALE marker lines (the same steps, the same numbers)"
        if same
        else "the CGSCALE marker lines DIFFER between the decks: the comparison is void",
        f"target: with / without <= {args.target:g} in the best wall time per particle-step of "
        f"the repeats (best of, as bench_packing and bench_parse): {min_ratio:.3f}: "
        f"{'ok' if min_ratio <= args.target else 'MISSED'} (the medians {ratio:.3f}, the CPU "
        f"times {cpu_ratio:.3f})",
    ]

    if args.json:
        report = {
            "size_m": [width, height],
            "repeats": args.repeats,
            "variants": rows,
            "ratio_wall": ratio,
            "ratio_cpu": cpu_ratio,
            "ratio_min_wall": min_ratio,
            "target": args.target,
            "same_markers": same,
            "kept_columns": variant.kept_columns,
            "removed_computes": variant.removed_computes,
            "probe_error": probe.error if probe else None,
            "probe_failed_at": probe.failed_at if probe else None,
            "liggghts": version,
            "ok": ok,
        }
        print(json.dumps(report, indent=2))
    else:
        print(f"biaxial deck, {size_label}, {args.repeats} interleaved repeats (medians):")
        print(
            f"  {'deck':28s} {'wall s':>8s} {'particle-steps':>14s} {'µs/p-step':>10s} "
            f"{'CPU µs/p-step':>13s} {'loop µs/p-step':>14s}"
        )
        for name, r in rows.items():
            print(
                f"  {LABELS[name]:28s} {r['median_wall_s']:8.3f} {r['particle_steps']:14.4g} "
                f"{r['us_per_particle_step']:10.4f} {r['cpu_us_per_particle_step']:13.4f} "
                f"{r['loop_us_per_particle_step']:14.4f}"
            )
        for name, r in rows.items():
            if name == "with":
                continue
            q = {key: base[key] / r[key] for key in base if isinstance(base[key], float)}
            print(
                f"  with / {LABELS[name]}: wall {q['us_per_particle_step']:.3f} (best "
                f"{q['min_wall_s']:.3f}), CPU {q['median_cpu_s']:.3f}, loop / non-output loop "
                f"{q['loop_per_physics']:.3f}; output share of the loop "
                f"{base['output_share']:.2%} / {r['output_share']:.2%}"
            )
        print(
            f"without: thermo_style custom {' '.join(variant.kept_columns)}; no dumps; computes "
            f"removed: {', '.join(variant.removed_computes) or 'none'}"
        )
        if probe is not None:
            print(
                "probe, thermo_style custom step alone: "
                + ("ran through" if probe.ok else f"{probe.error} at: {probe.failed_at}")
            )
        for line in verdict:
            print(line)

    if not args.no_write:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        args.results.write_text(
            markdown(
                command=command,
                started=started,
                load=load,
                busy=busy,
                version=version,
                size_label=size_label,
                repeats=args.repeats,
                rows=rows,
                verdict=verdict,
                deck=deck,
                variant=variant,
                probe=probe,
            )
        )
        figure(args.figure, rows, ratio, size_label)
        print(f"wrote {args.results} and {args.figure}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
