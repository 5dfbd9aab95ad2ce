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
- ``packing``: the ``derive.py`` functions that make a run's particles, and their inputs
  (:class:`cgscale.deck.sections.TemplateHooks`);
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
import importlib
import importlib.machinery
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

from cgscale.deck.dimensions import check_dimensions
from cgscale.deck.schema import (
    CORE_KEYS,
    TEMPLATE_FILE,
    Check,
    Reader,
    SectionDecl,
    check_names,
)
from cgscale.deck.sections import (
    MODELS,
    check_hooks,
    check_phases,
    check_section,
    check_thermo,
)
from cgscale.errors import TemplateError, UnknownNameError
from cgscale.fileio import FAST_LOADER
from cgscale.measure import Measure
from cgscale.scaling.engine import ParameterDecl
from cgscale.scaling.quantities import catalogue

DERIVE_MODULE = "derive.py"
PATH_VARIABLE = "CGSCALE_TEMPLATE_PATH"
#: Sections of ``template.yaml``; anything else is a mistake worth a clear error.
SECTIONS = {
    "schema",
    "extends",
    "description",
    "deck",
    "completion",
    "prepare",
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
    measures: dict[str, Measure]
    verify: dict[str, Any]
    content_hash: str
    deck: str
    completion: dict[str, str]
    outputs: tuple[str, ...] = ()
    prepare: dict[str, Any] | None = None
    """The preparation deck whose end state every loading restarts from (``deck``, ``state``,
    ``marker``, ``inputs``); None: one deck does everything."""
    phases: dict[str, Any] = field(default_factory=dict)
    """Name -> value of the thermo phase column in that phase (``growth: 1`` ...)."""
    state: dict[str, Any] = field(default_factory=dict)
    """How the tested state of a run is recorded (:mod:`cgscale.stats.state`)."""
    functions: dict[str, Callable[..., Any]] = field(default_factory=dict, repr=False)
    chain: tuple[Path, ...] = ()
    """The folders it extends, nearest first (a deck may include their ``_*.j2`` files)."""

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


#: A template folder's documentation: read by people, never by a deck, so not hashed.
DOC_FILES = {"README.md"}


def _template_files(path: Path) -> list[Path]:
    return sorted(
        p
        for p in path.rglob("*")
        if p.is_file()
        and "__pycache__" not in p.parts
        and not p.name.endswith(".pyc")
        and p.relative_to(path).as_posix() not in DOC_FILES
    )


def content_hash(path: Path) -> str:
    """sha256 over every file of the template (relative path and bytes), sorted; its
    ``README.md`` left out (editing the documentation changes no run id)."""
    digest = hashlib.sha256()
    for file in _template_files(path):
        digest.update(file.relative_to(path).as_posix().encode())
        digest.update(b"\0")
        digest.update(file.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def _with_phase(
    section: dict[str, Any], phases: dict[str, Any], reader: Reader, entry: str
) -> dict[str, Any]:
    """``phase: loading`` (a name of ``phases``) as its value; a number is kept."""
    phase = section.get("phase")
    if isinstance(phase, str):
        if phase not in phases:
            raise reader.fail(f"{entry}.phase", f"{phase!r} is not one of phases: {list(phases)}")
        return {**section, "phase": phases[phase], "phase_name": phase}
    return section


def template_package(path: Path, digest: str | None = None) -> str:
    """The name of the package the template folder ``path`` is imported as (registered in
    ``sys.modules`` on first use): one per folder and content, so that its ``derive.py`` may
    import the modules beside it (``from . import discs``) and two templates' modules of the
    same name never meet."""
    digest = digest or content_hash(path)
    name = f"cgscale_template_{path.name}_{digest[:12]}"
    if name not in sys.modules:
        spec = importlib.machinery.ModuleSpec(name, None, is_package=True)
        spec.submodule_search_locations = [str(path)]
        package = importlib.util.module_from_spec(spec)
        package.__path__ = [str(path)]
        sys.modules[name] = package
    return name


def template_module(path: Path, module: str) -> ModuleType:
    """The module ``module`` (``discs``) of the template folder ``path``, imported as its
    package's (:func:`template_package`): how a test or a benchmark reaches a template's own
    Python without loading the template."""
    return importlib.import_module(f"{template_package(path.resolve())}.{module}")


def _load_module(path: Path, digest: str) -> dict[str, Callable[..., Any]]:
    file = path / DERIVE_MODULE
    if not file.is_file():
        return {}
    name = f"{template_package(path, digest)}.{DERIVE_MODULE.removesuffix('.py')}"
    module: ModuleType | None = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, file)
        if spec is None or spec.loader is None:
            raise TemplateError(str(file), "cannot be imported")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # a user's module: any failure is its defect, one line
            del sys.modules[name]
            raise TemplateError(str(file), f"import failed: {type(exc).__name__}: {exc}") from None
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
    reader = Reader(path)
    try:
        raw = yaml.load((path / TEMPLATE_FILE).read_text(encoding="utf-8"), Loader=FAST_LOADER)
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
    reader = Reader(path)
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
    check_phases(reader, phases)
    check_thermo(reader, thermo)
    for section in MODELS:
        check_section(reader, section, reader.mapping(raw.get(section), section))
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
        completion=_completion(raw, reader),
        outputs=tuple(str(v) for v in raw.get("outputs") or ()),
        prepare=_prepare_section(raw.get("prepare"), path, reader),
        functions=functions,
        chain=tuple(reversed(chain[:-1])),
    )
    check_names(template, reader)
    check_dimensions(template, reader)
    check_hooks(reader, {"state": template.state, "packing": template.packing}, functions)
    _check_dimension_count(template, reader)
    return template


def _check_dimension_count(template: Template, reader: Reader) -> None:
    """``run.dimension``, when given, is a constant 2 or 3 (the cost law's exponent)."""
    from cgscale.deck.expressions import ExpressionError, evaluate

    text = template.run.get("dimension")
    if text is None:
        return
    try:
        value = evaluate(str(text), {})
    except ExpressionError:
        value = None
    if isinstance(value, bool) or value not in (2, 3):
        raise reader.fail("run.dimension", f"{text!r}: 2 (a monolayer) or 3 (a volume), a number")


def _completion(raw: dict[str, Any], reader: Reader) -> dict[str, str]:
    """``completion:`` as written; its start marker and length key, when it gives none, are
    those of ``curve.start`` (the measured phase's start marker and its length field)."""
    completion = {
        str(k): (str(v).lower() if isinstance(v, bool) else str(v))
        for k, v in reader.mapping(raw.get("completion"), "completion").items()
    }
    if completion:
        start = reader.mapping(reader.mapping(raw.get("curve"), "curve").get("start"), "curve")
        if "start_marker" not in completion and start.get("marker"):
            completion["start_marker"] = str(start["marker"])
        if "length_key" not in completion and start.get("steps"):
            completion["length_key"] = str(start["steps"])
    return completion


PREPARE_KEYS = {"deck", "state", "marker", "inputs"}


def _prepare_section(raw: Any, path: Path, reader: Any) -> dict[str, Any] | None:
    """``prepare:`` checked: a deck rendered from ``<deck>.j2``, the state file it writes, its
    end marker and the rendered files it reads."""
    if raw is None:
        return None
    section = reader.mapping(raw, "prepare")
    unknown = set(section) - PREPARE_KEYS
    if unknown:
        valid = ", ".join(sorted(PREPARE_KEYS))
        raise reader.fail(f"prepare.{sorted(unknown)[0]}", f"unknown key; valid: {valid}")
    for key in ("deck", "state", "marker"):
        if not isinstance(section.get(key), str) or not section[key]:
            raise reader.fail(f"prepare.{key}", "required: a file or marker name")
    if not (path / f"{section['deck']}.j2").is_file():
        raise reader.fail("prepare.deck", f"no {section['deck']}.j2 in the template folder")
    inputs = section.get("inputs") or []
    if not isinstance(inputs, list) or not all(isinstance(v, str) for v in inputs):
        raise reader.fail("prepare.inputs", "a list of the rendered files the deck reads")
    return {
        "deck": section["deck"],
        "state": section["state"],
        "marker": section["marker"],
        "inputs": list(inputs),
    }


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
        "prepare": template.prepare,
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
