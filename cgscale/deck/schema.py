"""The schema of ``template.yaml``: its declarations and the reader that checks them.

:mod:`cgscale.deck.templates` finds and loads templates; this module says what each
section may hold (keys, checks, parameters, measures) and turns the YAML into frozen
declarations, one clear line naming the file and the entry for anything malformed. When a
template is loaded, :func:`check_names` makes sure every name its expressions read exists.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cgscale.deck.expressions import ExpressionError, parse
from cgscale.errors import CgscaleError, TemplateError, TemplateFileError, UnknownNameError
from cgscale.measure import METHODS, Measure
from cgscale.scaling.engine import Level, ParameterDecl
from cgscale.scaling.quantities import catalogue

if TYPE_CHECKING:
    from cgscale.deck.templates import Template

TEMPLATE_FILE = "template.yaml"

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


class Reader:
    """Parses one template.yaml; every problem is one line naming the file and the entry."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.where = str(path / TEMPLATE_FILE)

    def fail(self, entry: str, problem: str) -> TemplateError:
        return TemplateFileError(self.where, f"{entry}: {problem}" if entry else problem)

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

    def measure(self, name: str, raw: object) -> Measure:
        entry = f"measures.{name}"
        data = self.mapping(raw, entry)
        known = {"quantity", "level", "plane", "doc", "unit", "window", "at", *METHODS}
        unknown = set(data) - known
        if unknown:
            raise self.fail(
                entry, f"unknown keys {sorted(unknown)}; valid: {', '.join(sorted(known))}"
            )
        if data.get("quantity") not in catalogue():
            raise UnknownNameError("quantity", str(data.get("quantity")), list(catalogue()))
        if data.get("level") not in {lv.value for lv in Level}:
            raise self.fail(entry, "level must be 'particle' or 'system'")
        methods = [m for m in METHODS if m in data]
        if len(methods) != 1:
            raise self.fail(entry, f"give exactly one of {', '.join(METHODS)}")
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
        fraction = spec.get("fraction")
        if method == "secant":
            fraction = 0.5 if fraction is None else fraction
            if (
                isinstance(fraction, bool)
                or not isinstance(fraction, int | float)
                or not (0.0 < fraction <= 1.0)
            ):
                raise self.fail(
                    f"{entry}.secant.fraction", "the fraction of the peak, in (0, 1] (E50: 0.5)"
                )
        elif fraction is not None:
            raise self.fail(f"{entry}.{method}.fraction", "only a secant measure takes it")
        if window is not None and (
            not isinstance(window, list) or len(window) != 2 or not window[0] < window[1]
        ):
            raise self.fail(f"{entry}.window", "expected [start, end] with start < end")
        return Measure(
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
            fraction=None if fraction is None else float(fraction),
        )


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


def check_names(template: Template, reader: Reader) -> None:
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
        if name in ("generate", "count"):  # derive.py functions (check_hooks), no expressions
            continue
        if isinstance(text, dict):
            for sub, value in text.items():
                check(value, f"packing.{name}.{sub}", params)
        else:
            check(text, f"packing.{name}", params)
