"""Deck templates: folders that describe themselves in a ``template.yaml``.

A template folder holds the Jinja deck (``<deck>.j2``), any other ``*.j2`` files it renders
(names starting with ``_`` are only included, not rendered), an optional ``derive.py`` whose
public functions its expressions may call, and ``template.yaml`` declaring (README,
"Writing a template"):

- ``extends``: a template it starts from (mappings merged, ``null`` removes an entry);
- ``phases``: the deck's phases by name, the value of its thermo phase column in each;
- ``keys``: the campaign sections and keys it accepts (unit or type, default, range, help);
- ``checks``: requirements across keys, each with the key path it is reported at;
- ``parameters``: every deck parameter with its quantity (or unit), level and ``from``, an
  expression over the campaign keys; ``when`` makes one conditional;
- ``render_checks``: requirements on the scaled parameters of one run;
- ``packing``: which parameters describe the particle packing cgscale generates;
- ``steps``: step counts from the scaled parameters, in order;
- ``run``: which parameter is the time step, and the inertial number;
- ``thermo``: every thermo column and the quantity that scales it (what ``verify`` compares);
- ``curve``: how a run's loading curve is built from its thermo output and dump;
- ``measures``: what the statistics are computed of, each with its quantity and level;
- ``verify``: the phase of the deterministic horizon and the measure checked;
- ``state``: how the state a sample is tested in is recorded (porosities, coordination,
  overlaps, stresses, steps per phase: :mod:`cgscale.stats.state`).

Templates are found by a path (relative to the campaign file), then by name on
``CGSCALE_TEMPLATE_PATH``, then among the built-ins (:func:`resolve_template`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import ModuleType
from typing import Any

import yaml

from cgscale.deck.expressions import ExpressionError, parse
from cgscale.errors import CgscaleError, TemplateError, UnknownNameError
from cgscale.scaling.engine import Level, ParameterDecl
from cgscale.scaling.quantities import catalogue

TEMPLATE_FILE = "template.yaml"
DERIVE_MODULE = "derive.py"
PATH_VARIABLE = "CGSCALE_TEMPLATE_PATH"
#: Sections of ``template.yaml``; anything else is a mistake worth a clear error.
SECTIONS = {
    "schema",
    "extends",
    "description",
    "deck",
    "completion",
    "outputs",
    "keys",
    "checks",
    "parameters",
    "render_checks",
    "packing",
    "steps",
    "run",
    "thermo",
    "curve",
    "measures",
    "verify",
    "phases",
    "state",
}
#: Campaign keys cgscale itself owns; a template cannot declare a section of these names.
CORE_KEYS = {
    "campaign",
    "template",
    "mode",
    "rule",
    "scale_factors",
    "seeds",
    "campaign_seed",
    "analysis",
    "execution",
    "sweep",
}
_DECL_KEYS = {"quantity", "unit", "level", "from", "when", "doc"}
_LEAF_KEYS = {"unit", "type", "choices", "default", "gt", "ge", "lt", "le", "help"}
_LEAF_TYPES = {"number", "integer", "string", "bool"}
_MEASURE_METHODS = ("gradient", "value", "mean")


def templates_dir() -> Path:
    """The built-ins: ``cgscale/templates`` inside an installed wheel, else the checkout's
    ``templates/``."""
    packaged = Path(str(resources.files("cgscale"))) / "templates"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / "templates"


def search_path() -> list[Path]:
    """The folders named by ``CGSCALE_TEMPLATE_PATH`` (``os.pathsep``-separated), in order."""
    raw = os.environ.get(PATH_VARIABLE, "")
    return [Path(p).expanduser() for p in raw.split(os.pathsep) if p.strip()]


# ---------------------------------------------------------------- declarations


@dataclass(frozen=True)
class KeyDecl:
    """One campaign key a template accepts (a leaf of ``keys``)."""

    path: tuple[str, ...]
    unit: str | None = None
    type: str = "number"
    choices: tuple[Any, ...] = ()
    required: bool = True
    default: Any = None
    bounds: dict[str, float] = field(default_factory=dict)
    help: str = ""

    @property
    def dotted(self) -> str:
        return ".".join(self.path)

    def describe(self) -> str:
        what = (
            f"one of {', '.join(map(str, self.choices))}"
            if self.choices
            else ("number" if self.unit == "1" else f"quantity [{self.unit}]")
            if self.unit
            else self.type
        )
        limits = ", ".join(f"{op} {v:g}" for op, v in self.bounds.items())
        default = "required" if self.required else f"default {self.default!r}"
        parts = [what, limits, default]
        return "; ".join(p for p in parts if p)


@dataclass(frozen=True)
class SectionDecl:
    """A mapping of keys (a section of the campaign file, or a nested one)."""

    path: tuple[str, ...]
    keys: dict[str, KeyDecl | SectionDecl]
    help: str = ""

    @property
    def required(self) -> bool:
        return any(k.required for k in self.keys.values())

    def leaves(self) -> list[KeyDecl]:
        out: list[KeyDecl] = []
        for entry in self.keys.values():
            out += entry.leaves() if isinstance(entry, SectionDecl) else [entry]
        return out


@dataclass(frozen=True)
class Check:
    """``require`` must hold, else the problem ``message`` is reported at ``key``."""

    require: str
    message: str
    key: str = ""


@dataclass(frozen=True)
class MeasureDecl:
    """A quantity the statistics are computed of, from each run's curve."""

    name: str
    quantity: str
    level: Level
    plane: bool
    method: str
    """``gradient`` (of y against x over the window), ``value`` (y at x = at), ``mean``."""
    x: str
    series: dict[str, str]
    """Series name -> curve column, in order of preference (the first is the estimator)."""
    window: tuple[float, float] | None = None
    at: float | None = None
    unit: str = ""
    doc: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "quantity": self.quantity,
            "level": self.level.value,
            "plane": self.plane,
            "method": self.method,
            "x": self.x,
            "series": dict(self.series),
            "window": list(self.window) if self.window else None,
            "at": self.at,
            "unit": self.unit,
            "doc": self.doc,
        }


@dataclass(frozen=True)
class Template:
    """A deck template: its files, declarations and content hash."""

    name: str
    path: Path
    source: str
    """Where it was found: ``path`` (relative to a campaign), ``env`` or ``builtin``."""
    description: str
    keys: dict[str, SectionDecl]
    checks: tuple[Check, ...]
    declarations: dict[str, ParameterDecl]
    sources: dict[str, Any]
    conditions: dict[str, str]
    render_checks: tuple[Check, ...]
    packing: dict[str, Any]
    steps: dict[str, str]
    run: dict[str, str]
    thermo: dict[str, dict[str, Any]]
    curve: dict[str, Any]
    measures: dict[str, MeasureDecl]
    verify: dict[str, Any]
    content_hash: str
    deck: str
    completion: dict[str, str]
    outputs: tuple[str, ...] = ()
    phases: dict[str, Any] = field(default_factory=dict)
    """Name -> value of the thermo phase column in that phase (``growth: 1`` ...)."""
    state: dict[str, Any] = field(default_factory=dict)
    """How the tested state of a run is recorded (:mod:`cgscale.stats.state`)."""
    functions: dict[str, Callable[..., Any]] = field(default_factory=dict, repr=False)

    def files(self) -> list[Path]:
        return _template_files(self.path)

    @property
    def primary_measure(self) -> str | None:
        return next(iter(self.measures), None)

    @property
    def force_measures(self) -> dict[str, dict[str, Any]]:
        """The measures as JSON (kept under this name for earlier callers)."""
        return {name: m.to_json() for name, m in self.measures.items()}

    def analysis_record(self) -> dict[str, Any]:
        """What a run directory needs to be analysed without the template (statepoint.json)."""
        return {
            "curve": self.curve,
            "state": self.state,
            "measures": self.force_measures,
            "thermo": self.thermo,
            "verify": self.verify,
        }


def _template_files(path: Path) -> list[Path]:
    return sorted(
        p
        for p in path.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and not p.name.endswith(".pyc")
    )


def content_hash(path: Path) -> str:
    """sha256 over every file of the template (relative path and bytes), sorted."""
    digest = hashlib.sha256()
    for file in _template_files(path):
        digest.update(file.relative_to(path).as_posix().encode())
        digest.update(b"\0")
        digest.update(file.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


class _Reader:
    """Parses one template.yaml; every problem is one line naming the file and the entry."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.where = str(path / TEMPLATE_FILE)

    def fail(self, entry: str, problem: str) -> TemplateError:
        return TemplateError(self.where, f"{entry}: {problem}" if entry else problem)

    def mapping(self, value: object, entry: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(entry, f"expected a mapping, got {type(value).__name__}")
        return {str(k): v for k, v in value.items()}

    def expression(self, text: object, entry: str) -> Any:
        if isinstance(text, bool) or text is None:
            raise self.fail(entry, "expected an expression or a number")
        if isinstance(text, int | float):
            return text
        try:
            parse(str(text))
        except ExpressionError as exc:
            raise self.fail(entry, f"{text!r}: {exc}") from None
        return str(text)

    # ---- keys
    def section(self, raw: object, path: tuple[str, ...]) -> SectionDecl:
        entry = "keys." + ".".join(path)
        data = self.mapping(raw, entry)
        unknown = set(data) - {"keys", "help"}
        if unknown:
            raise self.fail(entry, f"unknown entries {sorted(unknown)}; a section has keys, help")
        keys: dict[str, KeyDecl | SectionDecl] = {}
        for name, value in self.mapping(data.get("keys"), entry + ".keys").items():
            if not name.isidentifier():
                raise self.fail(entry, f"key {name!r} is not a valid name")
            value_map = self.mapping(value, f"{entry}.{name}")
            child = (*path, name)
            keys[name] = (
                self.section(value_map, child)
                if "keys" in value_map
                else self.leaf(value_map, child)
            )
        if not keys:
            raise self.fail(entry, "a section needs at least one key under 'keys'")
        return SectionDecl(path=path, keys=keys, help=str(data.get("help", "")))

    def leaf(self, data: dict[str, Any], path: tuple[str, ...]) -> KeyDecl:
        entry = "keys." + ".".join(path)
        unknown = set(data) - _LEAF_KEYS
        if unknown:
            raise self.fail(
                entry, f"unknown entries {sorted(unknown)}; valid: {', '.join(sorted(_LEAF_KEYS))}"
            )
        kind = str(data.get("type", "number"))
        if kind not in _LEAF_TYPES:
            raise self.fail(entry, f"type {kind!r}; valid: {', '.join(sorted(_LEAF_TYPES))}")
        unit = None if data.get("unit") is None else str(data["unit"])
        choices = tuple(data.get("choices") or ())
        if unit is not None and (kind != "number" or choices):
            raise self.fail(entry, "a unit goes with a number, not with a type or choices")
        if unit is None and kind == "number" and not choices:
            raise self.fail(entry, "give a unit ('1' for a pure number), a type or choices")
        bounds = {op: float(data[op]) for op in ("gt", "ge", "lt", "le") if op in data}
        default = data.get("default")
        required = "default" not in data
        if unit is not None and default is not None:
            from cgscale.units import parse_quantity

            try:
                default = parse_quantity(default, unit)
            except CgscaleError as exc:
                raise self.fail(entry, f"default: {exc}") from None
        if choices and default is not None and default not in choices:
            raise self.fail(entry, f"default {default!r} is not one of {list(choices)}")
        return KeyDecl(
            path=path,
            unit=unit,
            type=kind,
            choices=choices,
            required=required,
            default=default,
            bounds=bounds,
            help=" ".join(str(data.get("help", "")).split()),
        )

    def checks(self, raw: object, entry: str) -> tuple[Check, ...]:
        if raw is None:
            return ()
        if not isinstance(raw, list):
            raise self.fail(entry, "expected a list of {require, message, key}")
        out = []
        for index, item in enumerate(raw):
            where = f"{entry}[{index}]"
            data = self.mapping(item, where)
            if set(data) - {"require", "message", "key"} or "require" not in data:
                raise self.fail(where, "expected require (an expression), message and key")
            out.append(
                Check(
                    require=str(self.expression(data["require"], where + ".require")),
                    message=str(data.get("message") or f"requires {data['require']}"),
                    key=str(data.get("key", "")),
                )
            )
        return tuple(out)

    # ---- parameters
    def parameter(self, name: str, raw: object) -> tuple[ParameterDecl, Any, str | None]:
        entry = f"parameters.{name}"
        data = self.mapping(raw, entry)
        unknown = set(data) - _DECL_KEYS
        if unknown:
            raise self.fail(entry, f"unknown keys {sorted(unknown)}")
        if data.get("level") not in {lv.value for lv in Level}:
            raise self.fail(entry, "level must be 'particle' or 'system'")
        if "from" not in data:
            raise self.fail(entry, "'from' (an expression over the campaign keys) is missing")
        try:
            decl = ParameterDecl(
                name=name,
                level=Level(data["level"]),
                quantity=data.get("quantity"),
                unit=None if data.get("unit") is None else str(data["unit"]),
                doc=" ".join(str(data.get("doc", "")).split()),
            )
            decl.dimension  # noqa: B018 (validates a unit early)
        except CgscaleError as exc:
            raise self.fail(entry, str(exc)) from None
        source = self.expression(data["from"], entry + ".from")
        when = data.get("when")
        return decl, source, None if when is None else str(self.expression(when, entry + ".when"))

    def measure(self, name: str, raw: object) -> MeasureDecl:
        entry = f"measures.{name}"
        data = self.mapping(raw, entry)
        known = {"quantity", "level", "plane", "doc", "unit", "window", "at", *_MEASURE_METHODS}
        unknown = set(data) - known
        if unknown:
            raise self.fail(
                entry, f"unknown keys {sorted(unknown)}; valid: {', '.join(sorted(known))}"
            )
        if data.get("quantity") not in catalogue():
            raise UnknownNameError("quantity", str(data.get("quantity")), list(catalogue()))
        if data.get("level") not in {lv.value for lv in Level}:
            raise self.fail(entry, "level must be 'particle' or 'system'")
        methods = [m for m in _MEASURE_METHODS if m in data]
        if len(methods) != 1:
            raise self.fail(entry, f"give exactly one of {', '.join(_MEASURE_METHODS)}")
        method = methods[0]
        spec = self.mapping(data[method], f"{entry}.{method}")
        series = spec.get("series")
        if isinstance(series, str):
            series = {"curve": series}
        series = self.mapping(series, f"{entry}.{method}.series")
        if not series:
            raise self.fail(f"{entry}.{method}", "series: name -> curve column, at least one")
        window = spec.get("window", data.get("window"))
        at = spec.get("at", data.get("at"))
        if method == "value" and at is None:
            raise self.fail(f"{entry}.value", "'at' (the x value) is missing")
        if window is not None and (
            not isinstance(window, list) or len(window) != 2 or not window[0] < window[1]
        ):
            raise self.fail(f"{entry}.window", "expected [start, end] with start < end")
        return MeasureDecl(
            name=name,
            quantity=str(data["quantity"]),
            level=Level(data["level"]),
            plane=bool(data.get("plane", False)),
            method=method,
            x=str(spec.get("x", "strain")),
            series={str(k): str(v) for k, v in series.items()},
            window=(float(window[0]), float(window[1])) if window else None,
            at=None if at is None else float(at),
            unit=str(data.get("unit", "")),
            doc=" ".join(str(data.get("doc", "")).split()),
        )


def _with_phase(
    section: dict[str, Any], phases: dict[str, Any], reader: _Reader, entry: str
) -> dict[str, Any]:
    """``phase: loading`` (a name of ``phases``) as its value; a number is kept."""
    phase = section.get("phase")
    if isinstance(phase, str):
        if phase not in phases:
            raise reader.fail(f"{entry}.phase", f"{phase!r} is not one of phases: {list(phases)}")
        return {**section, "phase": phases[phase], "phase_name": phase}
    return section


def _load_module(path: Path, digest: str) -> dict[str, Callable[..., Any]]:
    file = path / DERIVE_MODULE
    if not file.is_file():
        return {}
    name = f"cgscale_template_{path.name}_{digest[:12]}"
    module: ModuleType | None = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, file)
        if spec is None or spec.loader is None:
            raise TemplateError(str(file), "cannot be imported")
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # a user's module: any failure is its defect, one line
            raise TemplateError(str(file), f"import failed: {type(exc).__name__}: {exc}") from None
        sys.modules[name] = module
    return {
        key: value
        for key, value in vars(module).items()
        if callable(value) and not key.startswith("_") and getattr(value, "__module__", "") == name
    }


def _merge(base: Any, own: Any) -> Any:
    """``own`` over ``base``: mappings merged key by key (``null`` removes a key), anything
    else replaced."""
    if not isinstance(base, dict) or not isinstance(own, dict):
        return own
    out = dict(base)
    for key, value in own.items():
        if value is None:
            out.pop(key, None)
        else:
            out[key] = _merge(base.get(key), value)
    return out


def _read_raw(path: Path) -> dict[str, Any]:
    reader = _Reader(path)
    try:
        raw = yaml.safe_load((path / TEMPLATE_FILE).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise reader.fail("", f"cannot read ({' '.join(str(exc).split())})") from None
    return reader.mapping(raw, "")


def _chain(path: Path, seen: tuple[Path, ...] = ()) -> list[Path]:
    """The template folders ``path`` extends, base first, ``path`` last."""
    if path in seen:
        cycle = " -> ".join(p.name for p in (*seen, path))
        raise TemplateError(str(path / TEMPLATE_FILE), f"extends: a cycle ({cycle})")
    base = _read_raw(path).get("extends")
    if base is None:
        return [path]
    if not isinstance(base, str) or not base.strip():
        raise TemplateError(str(path / TEMPLATE_FILE), "extends: a template name or folder path")
    if looks_like_path(base):
        base_path = Path(base).expanduser()
        base_path = (base_path if base_path.is_absolute() else path / base_path).resolve()
    else:
        found = [f for f in available() if f.name == base and f.path.resolve() != path]
        if not found:
            raise TemplateError(
                str(path / TEMPLATE_FILE), f"extends: no template {base!r} ({template_names()})"
            )
        base_path = found[0].path.resolve()
    if not (base_path / TEMPLATE_FILE).is_file():
        raise TemplateError(str(path / TEMPLATE_FILE), f"extends: {base_path} is no template")
    return [*_chain(base_path, (*seen, path)), path]


@lru_cache(maxsize=32)
def _load(path: Path, digest: str, source: str) -> Template:
    reader = _Reader(path)
    chain = _chain(path)
    raw: dict[str, Any] = {}
    functions: dict[str, Callable[..., Any]] = {}
    for folder in chain:
        raw = _merge(raw, _read_raw(folder))
        functions.update(_load_module(folder, content_hash(folder)))
    raw.pop("extends", None)
    unknown = set(raw) - SECTIONS
    if unknown:
        raise reader.fail(
            "", f"unknown sections {sorted(unknown)}; valid: {', '.join(sorted(SECTIONS))}"
        )
    deck = str(raw.get("deck") or "")
    if not deck or not (path / f"{deck}.j2").is_file():
        raise reader.fail("deck", "must name the deck, rendered from <deck>.j2 in the folder")
    keys: dict[str, SectionDecl] = {}
    for name, value in reader.mapping(raw.get("keys"), "keys").items():
        if name in CORE_KEYS:
            raise reader.fail(f"keys.{name}", "is a key cgscale owns; choose another section name")
        keys[name] = reader.section(value, (name,))
    declarations: dict[str, ParameterDecl] = {}
    sources: dict[str, Any] = {}
    conditions: dict[str, str] = {}
    parameters = reader.mapping(raw.get("parameters"), "parameters")
    if not parameters:
        raise reader.fail("parameters", "declare at least one deck parameter")
    for name, entry in parameters.items():
        decl, src, when = reader.parameter(name, entry)
        declarations[name], sources[name] = decl, src
        if when is not None:
            conditions[name] = when
    steps = {
        str(k): str(reader.expression(v, f"steps.{k}"))
        for k, v in reader.mapping(raw.get("steps"), "steps").items()
    }
    run = {
        str(k): str(reader.expression(v, f"run.{k}"))
        for k, v in reader.mapping(raw.get("run"), "run").items()
    }
    if "timestep" not in run:
        raise reader.fail(
            "run", "'timestep' (the parameter or expression of the time step) is missing"
        )
    thermo = {
        str(k): reader.mapping(v, f"thermo.{k}")
        for k, v in reader.mapping(raw.get("thermo"), "thermo").items()
    }
    for column, decl in thermo.items():
        q = decl.get("quantity")
        if q is not None and q not in catalogue():
            raise reader.fail(f"thermo.{column}", f"unknown quantity {q!r}")
    measures = {
        name: reader.measure(name, value)
        for name, value in reader.mapping(raw.get("measures"), "measures").items()
    }
    phases = reader.mapping(raw.get("phases"), "phases")
    for name, value in phases.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise reader.fail(f"phases.{name}", "the value of the phase column in this phase")
    template = Template(
        name=path.name,
        path=path,
        source=source,
        description=" ".join(str(raw.get("description", "")).split()),
        keys=keys,
        checks=reader.checks(raw.get("checks"), "checks"),
        declarations=declarations,
        sources=sources,
        conditions=conditions,
        render_checks=reader.checks(raw.get("render_checks"), "render_checks"),
        packing=reader.mapping(raw.get("packing"), "packing"),
        steps=steps,
        run=run,
        thermo=thermo,
        phases=phases,
        state=reader.mapping(raw.get("state"), "state"),
        curve=_with_phase(reader.mapping(raw.get("curve"), "curve"), phases, reader, "curve"),
        measures=measures,
        verify=_with_phase(reader.mapping(raw.get("verify"), "verify"), phases, reader, "verify"),
        content_hash=digest,
        deck=deck,
        completion={
            str(k): str(v) for k, v in reader.mapping(raw.get("completion"), "completion").items()
        },
        outputs=tuple(str(v) for v in raw.get("outputs") or ()),
        functions=functions,
    )
    _check_names(template, reader)
    return template


def _key_paths(keys: dict[str, SectionDecl]) -> set[str]:
    paths: set[str] = set()

    def walk(entry: KeyDecl | SectionDecl) -> None:
        paths.add(".".join(entry.path))
        if isinstance(entry, SectionDecl):
            for child in entry.keys.values():
                walk(child)

    for section in keys.values():
        walk(section)
    return paths


def _check_names(template: Template, reader: _Reader) -> None:
    """Every name an expression reads exists: a key, a parameter, a step or a function.

    Caught when the template is loaded, so that a misspelt key is one line naming the entry
    rather than a failure in the middle of a campaign.
    """
    from cgscale.deck.expressions import CONSTANTS, FUNCTIONS, names_in

    keys = _key_paths(template.keys) | set(CORE_KEYS)
    callables = set(FUNCTIONS) | set(template.functions) | set(CONSTANTS)

    def known_key(name: str) -> bool:
        parts = name.split(".")
        if parts[0] in CORE_KEYS:
            return True  # cgscale's own sections: validated by its model
        return name in keys  # a declared section or key, exactly

    def check(text: Any, entry: str, params: set[str] | None) -> None:
        if not isinstance(text, str):
            return
        for name in sorted(names_in(text)):
            head = name.split(".")[0]
            if head in callables:
                continue
            if params is None:
                ok = known_key(name)
                valid = "a campaign key of keys: (or a section of cgscale's)"
            else:
                ok = head in params or (head == "keys" and known_key(name[5:]))
                valid = "a parameter, an earlier step or keys.<campaign key>"
            if not ok:
                from cgscale.suggest import did_you_mean

                pool = sorted(keys) if params is None else sorted(params)
                raise reader.fail(
                    entry,
                    f"{text!r} reads {name!r}{did_you_mean(name, pool)}, which is not {valid}",
                )

    for name, source in template.sources.items():
        check(source, f"parameters.{name}.from", None)
        check(template.conditions.get(name), f"parameters.{name}.when", None)
    for index, c in enumerate(template.checks):
        check(c.require, f"checks[{index}].require", None)
    params = set(template.declarations)
    for index, c in enumerate(template.render_checks):
        check(c.require, f"render_checks[{index}].require", params)
    known = set(params)
    for name, text in template.steps.items():
        check(text, f"steps.{name}", known)
        known.add(name)
    for name, text in template.run.items():
        check(text, f"run.{name}", known)
    for name, text in template.packing.items():
        if isinstance(text, dict):
            for sub, value in text.items():
                check(value, f"packing.{name}.{sub}", params)
        else:
            check(text, f"packing.{name}", params)


def load_template_dir(path: Path, source: str = "path") -> Template:
    """Load the template in folder ``path``."""
    path = path.resolve()
    if not (path / TEMPLATE_FILE).is_file():
        raise TemplateError(str(path), f"not a template folder (no {TEMPLATE_FILE})")
    chain = _chain(path)
    digest = content_hash(path)
    if len(chain) > 1:  # what a template extends is part of it
        combined = hashlib.sha256()
        for folder in chain:
            combined.update(content_hash(folder).encode())
        digest = combined.hexdigest()
    return _load(path, digest, source)


# ---------------------------------------------------------------- discovery


def looks_like_path(name: str) -> bool:
    return name.startswith((".", "~")) or "/" in name or os.sep in name


@dataclass(frozen=True)
class Found:
    """A template folder found by name, and where."""

    name: str
    path: Path
    source: str
    shadowed: tuple[Path, ...] = ()


def available() -> list[Found]:
    """Every template found by name: ``CGSCALE_TEMPLATE_PATH`` first, then the built-ins."""
    found: dict[str, Found] = {}
    roots = [(p, "env") for p in search_path()] + [(templates_dir(), "builtin")]
    for root, source in roots:
        if not root.is_dir():
            continue
        for file in sorted(root.glob(f"*/{TEMPLATE_FILE}")):
            name = file.parent.name
            if name in found:
                first = found[name]
                found[name] = Found(
                    first.name, first.path, first.source, (*first.shadowed, file.parent)
                )
            else:
                found[name] = Found(name, file.parent, source)
    return sorted(found.values(), key=lambda f: f.name)


def template_names() -> list[str]:
    return [f.name for f in available()]


def resolve_template(name: str, base: Path | None = None) -> Template:
    """The template ``name``: a folder path (relative to ``base``, the campaign file's
    folder), else a name on ``CGSCALE_TEMPLATE_PATH``, else a built-in."""
    if looks_like_path(name):
        path = Path(name).expanduser()
        if not path.is_absolute():
            path = (base or Path.cwd()) / path
        return load_template_dir(path, "path")
    for entry in available():
        if entry.name == name:
            return load_template_dir(entry.path, entry.source)
    raise UnknownNameError("template", name, template_names())


def load_template(name: str) -> Template:
    """A template by name or path (relative to the working directory)."""
    return resolve_template(name, None)


def describe(template: Template) -> dict[str, Any]:
    """What ``cgscale templates show`` prints: keys, parameters, measures."""

    def keys_of(section: SectionDecl) -> list[dict[str, Any]]:
        return [
            {"key": k.dotted, "accepts": k.describe(), "help": k.help} for k in section.leaves()
        ]

    return {
        "name": template.name,
        "path": str(template.path),
        "source": template.source,
        "description": template.description,
        "content_hash": template.content_hash,
        "deck": template.deck,
        "keys": [k for s in template.keys.values() for k in keys_of(s)],
        "parameters": [
            {
                "name": name,
                "quantity": d.quantity,
                "unit": d.unit,
                "level": d.level.value,
                "from": template.sources[name],
                "when": template.conditions.get(name),
                "doc": d.doc,
            }
            for name, d in template.declarations.items()
        ],
        "phases": dict(template.phases),
        "steps": dict(template.steps),
        "measures": {name: m.to_json() for name, m in template.measures.items()},
        "outputs": list(template.outputs),
    }
