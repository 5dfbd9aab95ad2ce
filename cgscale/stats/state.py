"""The state a sample is tested in: porosities, coordination, overlaps, stresses, steps.

Computed for every done run from its own files, as the template's ``state:`` declaration
(copied into ``statepoint.json``) says, at the step of a marker (the start of the biaxial
tests' loading):

- **porosity** of the *cell* (the box the marker's fields give: for the biaxial test the
  wall-to-wall sample) and of its *bulk*, the cell less a margin of ``bulk_margin`` largest
  diameters along every side that is a wall (the whole cell where there are no walls), by
  the template's own function (``state.porosity``: discs in a rectangle for a monolayer,
  spheres in a periodic box, whatever the experiment is);
- **coordination**: Z = 2 C / N over the particle-particle contacts C of the contact dump at
  that step and all N particles; the *mechanical* coordination excludes the rattlers,
  Z_m = (2 C - N_1) / (N - N_0 - N_1), N_0 and N_1 the particles with no and with one
  contact (Thornton 2000); wall contacts are not in the dump and not counted;
- **overlap**: the mean and largest contact overlap over the mean radius of the two particles;
- every declared **stress** over its reference parameter, and other **values** (the kinetic
  energy criterion), from the thermo row at that step (the last non-boundary row);
- **steps** per phase, expressions over the markers' fields.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cgscale.deck.expressions import ExpressionError, evaluate
from cgscale.fileio import write_text_atomic
from cgscale.layout import RunDir
from cgscale.parse import read_log
from cgscale.parse.dump import read_dump, read_dump_local
from cgscale.parse.log import BOUNDARY_COLUMN, iter_markers
from cgscale.stats.curve import STATEPOINT_FILE, read_statepoint
from cgscale.stats.errors import StatsError
from cgscale.stats.markdown import table as markdown_table

STATE_FILE = RunDir.STATE
LOG_FILE = RunDir.LOG
SCREEN_FILE = RunDir.SCREEN
#: The sides of a cell, in the order of its box (x0, x1, y0, y1[, z0, z1]).
CELL_SIDES = ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi")
SIDES = CELL_SIDES[:4]
#: Columns of the sample state every template's state gives (``samples.csv``).
STATE_COLUMNS = (
    "porosity",
    "porosity_bulk",
    "porosity_global",
    "coordination",
    "coordination_mechanical",
    "overlap_mean",
    "overlap_max",
    "steps_preparation",
    "steps_loading",
)


# ---------------------------------------------------------------- contacts


def coordination(ids: np.ndarray, id1: np.ndarray, id2: np.ndarray) -> tuple[float, float]:
    """(Z, Z_m): all particles, and without the rattlers (fewer than 2 contacts)."""
    n = ids.size
    if n == 0:
        return math.nan, math.nan
    counts = pd.Series(np.concatenate([id1, id2])).value_counts()
    per_particle = counts.reindex(ids, fill_value=0).to_numpy()
    contacts = id1.size
    n0 = int((per_particle == 0).sum())
    n1 = int((per_particle == 1).sum())
    z = 2.0 * contacts / n
    rest = n - n0 - n1
    z_m = (2.0 * contacts - n1) / rest if rest > 0 else math.nan
    return z, z_m


# ---------------------------------------------------------------- one run


def _markers(run_dir: Path) -> dict[str, dict[str, str]]:
    """The last marker of every event, from the log (or the screen)."""
    found: dict[str, dict[str, str]] = {}
    for name in (LOG_FILE, SCREEN_FILE):
        path = run_dir / name
        if path.is_file():
            for marker in iter_markers(path):
                found[marker.event] = dict(marker.fields)
            if found:
                return found
    return found


def _number(fields: dict[str, str], key: str, where: Path) -> float:
    try:
        return float(fields[key])
    except (KeyError, ValueError):
        raise StatsError(where, f"the marker has no number {key!r}") from None


def _frame_at(frames: Any, step: int) -> pd.DataFrame | None:
    for timestep, frame in frames:
        if timestep == step:
            return frame
        if timestep > step:
            break
    return None


def _thermo_row(log: pd.DataFrame, step: int) -> pd.Series | None:
    rows = log[(log["Step"] <= step) & ~log[BOUNDARY_COLUMN].astype(bool)]
    if rows.empty:
        return None
    return rows.iloc[-1]


def _porosities(
    run_dir: Path,
    record: dict[str, Any],
    particles: pd.DataFrame,
    cell: tuple[float, ...],
    bulk: tuple[float, ...],
    walls: set[str],
) -> dict[str, float]:
    """``porosity_global`` (the cell) and ``porosity_bulk``: by the template's own function
    when its ``state.porosity`` names one (``derive.py``: ``f(particles, cell, bulk, walls)``
    with the dump's columns, the cell's and the bulk's bounds and the wall sides). A run
    rendered before its template named one is computed by the function its template names
    now (the disc areas the core computed then moved into a template as such a function)."""
    decl = record["state"]
    name = decl.get("porosity") or _current_porosity_hook(record)
    if name:
        function = _template_function(run_dir, record, str(name), "state.porosity")
        try:
            out = function(particles, list(cell), list(bulk), sorted(walls))
            values = {k: float(out[k]) for k in ("porosity_global", "porosity_bulk")}
        except Exception as exc:  # the template's code: any failure is its defect, one line
            raise StatsError(
                run_dir, f"state.porosity: {name}() failed: {type(exc).__name__}: {exc}"
            ) from None
        return values
    raise StatsError(
        run_dir / STATEPOINT_FILE,
        "state.porosity: the template names no porosity function (derive.py: "
        "f(particles, cell, bulk, walls))",
    )


def _current_porosity_hook(record: dict[str, Any]) -> str | None:
    """The ``state.porosity`` the run's template names now (None if it names none or the
    template cannot be loaded)."""
    from cgscale.deck.templates import load_template_dir
    from cgscale.errors import CgscaleError

    try:
        template = load_template_dir(
            Path(str(record.get("template_path"))), str(record.get("template_source", "path"))
        )
    except (CgscaleError, OSError):
        return None
    name = (template.state or {}).get("porosity")
    return str(name) if name else None


def _template_function(run_dir: Path, record: dict[str, Any], name: str, entry: str) -> Any:
    """The function ``name`` of the run's template (its folder, from ``statepoint.json``)."""
    from cgscale.deck.templates import load_template_dir
    from cgscale.errors import CgscaleError

    path = record.get("template_path")
    try:
        template = load_template_dir(Path(str(path)), str(record.get("template_source", "path")))
    except CgscaleError as exc:
        raise StatsError(
            run_dir / STATEPOINT_FILE, f"{entry} needs the template at {path}: {exc}"
        ) from None
    if name not in template.functions:
        raise StatsError(run_dir / STATEPOINT_FILE, f"{entry}: the template has no {name}()")
    return template.functions[name]


def sample_state(run_dir: str | Path) -> dict[str, Any]:
    """The state of one finished run at its template's state marker (module docstring)."""
    run_dir = Path(run_dir)
    record = read_statepoint(run_dir)
    decl = record.get("state")
    if not isinstance(decl, dict) or not decl:
        raise StatsError(run_dir / STATEPOINT_FILE, "no state declaration (the template's state:)")
    params = dict((record.get("statepoint") or {}).get("parameters") or {})
    markers = _markers(run_dir)
    event = str(decl.get("marker", ""))
    if event not in markers:
        raise StatsError(run_dir, f"no 'CGSCALE {event}' marker: that phase never started")
    fields = markers[event]
    step = int(_number(fields, "step", run_dir / LOG_FILE))
    cell_keys = dict(decl.get("cell") or {})
    sides = CELL_SIDES[: 6 if "zlo" in cell_keys or "zhi" in cell_keys else 4]
    missing = [side for side in sides if side not in cell_keys]
    if missing:
        raise StatsError(run_dir / STATEPOINT_FILE, f"state.cell: no {', '.join(missing)}")
    cell = tuple(_number(fields, str(cell_keys[s]), run_dir / LOG_FILE) for s in sides)
    walls = set(decl.get("walls") or ())

    particles = _frame_at(read_dump(run_dir / str(decl.get("particles", ""))), step)
    if particles is None:
        particles = next((f for _, f in read_dump(run_dir / str(decl["particles"]))), None)
    if particles is None or particles.empty:
        raise StatsError(run_dir / str(decl.get("particles")), "no particles in the dump")
    r = particles["radius"].to_numpy(np.float64)
    margin = float(decl.get("bulk_margin", 2.0)) * 2.0 * float(r.max())
    # the bulk: the cell less the margin along every side that is a wall
    bulk = tuple(
        value + (margin if side in walls else 0.0) * (1.0 if side.endswith("lo") else -1.0)
        for side, value in zip(sides, cell, strict=True)
    )
    state: dict[str, Any] = {
        "step": step,
        "n_particles": int(r.size),
        "cell": list(cell),
        "bulk_region": list(bulk),
        **_porosities(run_dir, record, particles, cell, bulk, walls),
    }
    basis = str(decl.get("basis", "bulk"))
    state["porosity_basis"] = basis
    state["porosity"] = state["porosity_global" if basis == "global" else "porosity_bulk"]

    contacts = dict(decl.get("contacts") or {})
    z = z_m = mean_overlap = max_overlap = math.nan
    if contacts:
        frame = _frame_at(read_dump_local(run_dir / str(contacts.get("file", ""))), step)
        if frame is not None:
            id1 = frame[str(contacts["id1"])].to_numpy(np.int64)
            id2 = frame[str(contacts["id2"])].to_numpy(np.int64)
            ids = particles["id"].to_numpy(np.int64)
            z, z_m = coordination(ids, id1, id2)
            if "overlap" in contacts and id1.size:
                radius = pd.Series(r, index=ids)
                mean_r = 0.5 * (radius.reindex(id1).to_numpy() + radius.reindex(id2).to_numpy())
                ratio = frame[str(contacts["overlap"])].to_numpy(np.float64) / mean_r
                mean_overlap, max_overlap = float(np.mean(ratio)), float(np.max(ratio))
    state.update(
        coordination=z,
        coordination_mechanical=z_m,
        overlap_mean=mean_overlap,
        overlap_max=max_overlap,
    )

    log = read_log(run_dir / LOG_FILE)
    row = _thermo_row(log, step)
    scope: dict[str, Any] = {**params}
    if row is not None:
        scope.update({str(k): float(v) for k, v in row.items() if isinstance(v, int | float)})
    ratios: dict[str, float] = {}
    for column, reference in dict(decl.get("stresses") or {}).items():
        value, ref = scope.get(str(column)), params.get(str(reference))
        ratios[str(column)] = float(value) / float(ref) if value is not None and ref else math.nan
    state["stress_ratios"] = ratios
    values: dict[str, float] = {}
    for name, text in dict(decl.get("values") or {}).items():
        try:
            values[str(name)] = float(evaluate(str(text), scope))
        except ExpressionError:
            values[str(name)] = math.nan
    state["values"] = values

    marker_scope = {
        name: {k: _maybe_number(v) for k, v in f.items()} for name, f in markers.items()
    }
    steps: dict[str, float] = {}
    for name, text in dict(decl.get("steps") or {}).items():
        try:
            steps[str(name)] = float(evaluate(str(text), marker_scope))
        except ExpressionError:
            steps[str(name)] = math.nan
    state["steps"] = steps
    for name, text in dict(decl.get("marker_values") or {}).items():
        try:
            values[str(name)] = float(evaluate(str(text), marker_scope))
        except ExpressionError:
            values[str(name)] = math.nan
    state["steps_preparation"] = steps.get("preparation", math.nan)
    state["steps_loading"] = steps.get("loading", math.nan)
    return state


def _maybe_number(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_state(run_dir: str | Path, state: dict[str, Any]) -> Path:
    """``state.json`` in the run directory (NaN as null)."""
    path = Path(run_dir) / STATE_FILE
    text = json.dumps(_jsonable(state), indent=2, sort_keys=True, allow_nan=False) + "\n"
    write_text_atomic(path, text)
    return path


# ---------------------------------------------------------------- the campaign's table


def _quantities(state: dict[str, Any]) -> dict[str, float]:
    """What state.csv summarises: the state columns, every stress over its reference, the
    declared values (the kinetic-energy criterion) and the preparation's share of the steps."""
    out = {c: state.get(c, math.nan) for c in STATE_COLUMNS}
    for name, value in (state.get("stress_ratios") or {}).items():
        out[f"{name}_ratio"] = value
    for name, value in (state.get("values") or {}).items():
        out[name] = value
    prep, load = state.get("steps_preparation"), state.get("steps_loading")
    if isinstance(prep, int | float) and isinstance(load, int | float) and prep + load > 0:
        out["preparation_share"] = prep / (prep + load)
    return {k: (math.nan if v is None else float(v)) for k, v in out.items()}


STATE_TABLE_COLUMNS = ("rule", "h", "quantity", "n", "mean", "sd", "min", "max")


def state_table(samples: pd.DataFrame, states: dict[str, dict[str, Any]]) -> pd.DataFrame:
    """Per rule, h and state quantity: samples, mean, standard deviation, min and max."""
    rows: list[dict[str, Any]] = []
    for (rule, h), group in samples.groupby(["rule", "h"], sort=True):
        values: dict[str, list[float]] = {}
        for run_id in group["run_id"]:
            for name, value in _quantities(states.get(run_id) or {}).items():
                values.setdefault(name, []).append(value)
        for name, series in values.items():
            data = np.array([v for v in series if math.isfinite(v)], dtype=np.float64)
            rows.append(
                {
                    "rule": rule,
                    "h": float(h),
                    "quantity": name,
                    "n": int(data.size),
                    "mean": float(data.mean()) if data.size else math.nan,
                    "sd": float(data.std(ddof=1)) if data.size > 1 else math.nan,
                    "min": float(data.min()) if data.size else math.nan,
                    "max": float(data.max()) if data.size else math.nan,
                }
            )
    return pd.DataFrame(rows, columns=list(STATE_TABLE_COLUMNS))


def _cell(frame: pd.DataFrame, quantity: str, digits: str) -> str:
    row = frame[frame["quantity"] == quantity]
    if row.empty or not math.isfinite(row["mean"].iloc[0]):
        return "-"
    mean, sd = row["mean"].iloc[0], row["sd"].iloc[0]
    spread = f" +- {sd:{digits}}" if math.isfinite(sd) else ""
    return f"{mean:{digits}}{spread}"


def state_markdown(table: pd.DataFrame, basis: str, porosity_by: str | None = None) -> str:
    """``state.md``: the tested state per rule and h, mean +- standard deviation;
    ``porosity_by``: the template's function that computed the porosities, if it has one."""
    how = (
        f"the template's `{porosity_by}` (derive.py)"
        if porosity_by
        else "more than 2 largest diameters from every wall (the whole cell without walls); "
        "exact disc areas"
    )
    lines = [
        "# The state the samples are tested in (start of loading)",
        "",
        f"Porosity basis of the `porosity` column: {basis}. Bulk: {how}. "
        "Coordination over particle-particle contacts; mechanical: without rattlers "
        "(Thornton 2000). Overlap over the mean radius of the pair. Mean +- standard "
        "deviation over the samples.",
        "",
    ]
    head = ["rule", "h", "n", "porosity bulk", "porosity global", "Z", "Z mech."]
    head += ["overlap mean", "overlap max", "preparation share of steps"]
    rows = []
    for (rule, h), group in table.groupby(["rule", "h"], sort=True):
        n = int(group["n"].max()) if len(group) else 0
        cells = [
            rule,
            f"{h:g}",
            n,
            _cell(group, "porosity_bulk", ".4f"),
            _cell(group, "porosity_global", ".4f"),
            _cell(group, "coordination", ".3f"),
            _cell(group, "coordination_mechanical", ".3f"),
            _cell(group, "overlap_mean", ".4f"),
            _cell(group, "overlap_max", ".4f"),
            _cell(group, "preparation_share", ".3f"),
        ]
        rows.append(cells)
    lines += markdown_table(head, rows)
    others = sorted(set(table["quantity"]) - {*STATE_COLUMNS, "preparation_share"})
    if others:
        rows = [
            [rule, f"{h:g}", *(_cell(group, q, ".4g") for q in others)]
            for (rule, h), group in table.groupby(["rule", "h"], sort=True)
        ]
        lines += ["", *markdown_table(["rule", "h", *others], rows)]
    return "\n".join(lines) + "\n"
