"""One page per campaign: ``results/README.md`` and a self-contained ``results/index.html``.

The answer first (h_max with its lower bound per rule and measure, the signed bias per h with
its interval, the tested state), then every figure and where each file is. The HTML page holds
its tables and figures inline (SVG as it is, PNG as a data URI): it needs no network and no
other file. Both are written from the tables the report has just written, so they show the
same numbers.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import pandas as pd

from cgscale.stats.curve import write_text
from cgscale.stats.markdown import number_or_dash, table

README = "README.md"
INDEX = "index.html"

#: what each file of results/ holds (by name; a measure's folder holds the same per measure)
FILE_NOTES = {
    "samples.csv": "every run: its measure's value, fit, particles, wall time and tested state",
    "table3.csv": "theory and n-sample means per rule and h (the paper's Table 3)",
    "table3.md": "the same as a table",
    "errors.csv": "per-sample errors |G_i - G_th| / G_th and their means (Figs. 5, 6)",
    "trend.csv": "the trend of the errors against h",
    "rules.csv": "each rule's force claim against the measured gradients",
    "rules.md": "the same as a table",
    "bias.csv": "the signed bias per rule and h, with and without the h = 1 reference",
    "hmax.csv": "h_max(eps) per rule and measure, its intervals and the step model",
    "hmax.md": "the same as tables",
    "windows.csv": "the answer for every strain window the curves allow",
    "windows.md": "the same as a table",
    "state.csv": "the tested state per rule and h",
    "state.md": "the same as tables",
    "measures.csv": "every measure's error of the mean per rule and h",
    "measures.md": "the same as a table",
    "cost.csv": "particles, steps and wall time per h against the engine's cost law",
    "cost.md": "the same as a table",
    "curves.csv.gz": "every used run's loading curve",
    "summary.json": "all of it, with the runs used and excluded",
    "inputs.json": "the hash of the report's inputs (results/ is rebuilt when it changes)",
}


def _f(value: object, spec: str) -> str:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(value)
    if math.isinf(number):
        return "inf"
    return number_or_dash(number, spec)


def _headline_tables(results: Path) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of the answer: h_max, the bias per h, the tested state."""
    tables = []
    hmax_path = results / "hmax.csv"
    if hmax_path.is_file():
        hmax = pd.read_csv(hmax_path)
        keys = _point_keys(hmax)
        rows = []
        for r in hmax.to_dict("records"):
            rows.append(
                [
                    *(str(r.get(k)) for k in keys),
                    str(r.get("measure")),
                    str(r.get("rule")),
                    _f(r.get("tolerance"), "g"),
                    _f(r.get("h_max"), ".2f")
                    + (" (extrapolated)" if r.get("extrapolated") else ""),
                    _f(r.get("h_max_lower"), ".2f"),
                    f"{_f(r.get('slope'), '+.4f')} [{_f(r.get('slope_lo'), '+.4f')}, "
                    f"{_f(r.get('slope_hi'), '+.4f')}]",
                    r["favoured_model"] if isinstance(r.get("favoured_model"), str) else "-",
                ]
            )
        tables.append(
            (
                "How far particles can be enlarged: h_max(eps) = 1 + eps / |a|, e = a (h - 1)",
                [
                    *keys,
                    "measure",
                    "rule",
                    "eps",
                    "h_max",
                    "lower bound (95 %)",
                    "slope a [95 %]",
                    "model the data favour",
                ],
                rows,
            )
        )
    bias_path = results / "bias.csv"
    if bias_path.is_file():
        bias = pd.read_csv(bias_path)
        keys = _point_keys(bias)
        rows = []
        for r in bias.to_dict("records"):
            lo, hi = r.get("bias_total_lo"), r.get("bias_total_hi")
            interval = (
                f"[{_f(lo, '+.4f')}, {_f(hi, '+.4f')}]"
                if lo is not None and not pd.isna(lo)
                else f"[{_f(r.get('bias_lo'), '+.4f')}, {_f(r.get('bias_hi'), '+.4f')}]"
            )
            rows.append(
                [
                    *(str(r.get(k)) for k in keys),
                    str(r.get("rule")),
                    _f(r.get("h"), "g"),
                    str(r.get("n")),
                    _f(r.get("bias"), "+.4f"),
                    interval,
                ]
            )
        tables.append(
            (
                "The primary measure's signed bias per h (95 %, the h = 1 reference counted)",
                [*keys, "rule", "h", "samples", "signed bias", "interval"],
                rows,
            )
        )
    state_path = results / "state.csv"
    if state_path.is_file() and not _point_keys(pd.read_csv(state_path, nrows=1)):
        state = pd.read_csv(state_path)
        wanted = [
            "porosity_global",
            "porosity_bulk",
            "coordination",
            "overlap_mean",
            "preparation_share",
            "window_transits",
        ]
        present = [q for q in wanted if q in set(state["quantity"])]
        rows = []
        for (rule, h), group in state.groupby(["rule", "h"], sort=True):
            by = group.set_index("quantity")
            cells = [
                f"{_f(by.loc[q, 'mean'], '.4g')} +- {_f(by.loc[q, 'sd'], '.2g')}" for q in present
            ]
            rows.append([str(rule), _f(h, "g"), *cells])
        if present:
            tables.append(("The state the samples were tested in", ["rule", "h", *present], rows))
    return tables


def _point_keys(frame: pd.DataFrame) -> list[str]:
    """The swept keys a combined table of a swept campaign has in front of ``rule``."""
    columns = list(frame.columns)
    return columns[: columns.index("rule")] if "rule" in columns else []


def _figures(results: Path) -> list[Path]:
    """Every figure at the top of results/, one per name (the SVG where there is one)."""
    out = []
    for png in sorted(results.glob("*.png")):
        svg = png.with_suffix(".svg")
        out.append(svg if svg.is_file() else png)
    return out


def _files(results: Path) -> list[Path]:
    return sorted(
        p
        for p in results.iterdir()
        if p.is_file() and p.suffix not in (".png", ".svg") and p.name not in (README, INDEX)
    )


def _markdown(campaign: str, results: Path) -> str:
    lines = [f"# {campaign}: what this campaign found", ""]
    for title, header, rows in _headline_tables(results):
        lines += [f"## {title}", "", *table(header, rows), ""]
    figures = _figures(results)
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{p.stem}]({p.name})" for p in figures]
        lines.append("")
    lines += ["## Files", ""]
    for path in _files(results):
        lines.append(f"- `{path.name}`: {FILE_NOTES.get(path.name, '')}".rstrip(": "))
    for folder in sorted(p for p in results.iterdir() if p.is_dir()):
        lines.append(
            f"- `{folder.name}/`: the same tables and figures per "
            + ("measure" if folder.name == "measures" else "sweep point")
        )
    lines += ["", "`index.html` is this page with every table and figure inline."]
    return "\n".join(lines) + "\n"


def _html(campaign: str, results: Path) -> str:
    esc = html.escape
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{esc(campaign)}: cgscale results</title>",
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;"
        "padding:0.2em 0.5em;text-align:right}th{background:#eee}"
        "figure{margin:1em 0}figure svg,figure img{max-width:100%;height:auto}</style>",
        "</head><body>",
        f"<h1>{esc(campaign)}: what this campaign found</h1>",
    ]
    for title, header, rows in _headline_tables(results):
        parts.append(f"<h2>{esc(title)}</h2>")
        parts.append(
            '<table class="headline"><tr>' + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>"
        )
        for row in rows:
            parts.append("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>")
        parts.append("</table>")
    figures = _figures(results)
    if figures:
        parts.append("<h2>Figures</h2>")
    for path in figures:
        parts.append(f'<figure id="{esc(path.name)}">')
        if path.suffix == ".svg":
            text = path.read_text(encoding="utf-8")
            start = text.find("<svg")
            parts.append(text[start:] if start >= 0 else text)
        else:
            data = base64.b64encode(path.read_bytes()).decode("ascii")
            parts.append(f'<img alt="{esc(path.stem)}" src="data:image/png;base64,{data}">')
        parts.append(f"<figcaption>{esc(path.name)}</figcaption></figure>")
    parts.append("<h2>Files</h2><ul>")
    for path in _files(results):
        note = FILE_NOTES.get(path.name, "")
        parts.append(
            f'<li><a href="{esc(path.name)}">{esc(path.name)}</a>'
            + (f": {esc(note)}" if note else "")
            + "</li>"
        )
    for folder in sorted(p for p in results.iterdir() if p.is_dir()):
        parts.append(f'<li><a href="{esc(folder.name)}/">{esc(folder.name)}/</a></li>')
    parts.append("</ul>")
    for path in sorted(results.glob("*.md")):
        if path.name == README:
            continue
        parts.append(f'<h2 id="{esc(path.name)}">{esc(path.name)}</h2>')
        parts.append("<pre>" + esc(path.read_text(encoding="utf-8")) + "</pre>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_pages(campaign: str, results: Path) -> list[Path]:
    """``README.md`` and ``index.html`` of ``results/`` from the files already in it."""
    write_text(results / README, _markdown(campaign, results))
    write_text(results / INDEX, _html(campaign, results))
    return [results / README, results / INDEX]
