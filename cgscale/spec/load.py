"""Read a campaign file into a :class:`CampaignSpec`, or fail with one clear line.

Every failure is a :class:`SpecError` naming the file, the dotted key path (with
the YAML line where known) and what would be valid.
"""

from __future__ import annotations

import math
import typing
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from cgscale.deck.expressions import ExpressionError, evaluate, format_message
from cgscale.deck.templates import Template, resolve_template, template_names
from cgscale.errors import CgscaleError, SpecError, TemplateError, UnknownNameError
from cgscale.spec.models import MAX_SEEDS, CampaignSpec, spec_model
from cgscale.spec.sweep import SweepError, apply, points_of
from cgscale.suggest import did_you_mean

Loc = tuple[str | int, ...]

#: The most runs (rules x scale factors x seeds) a campaign is expanded into unless the
#: caller raises the limit (``max_runs=None``; ``--yes`` on the command line).
MAX_RUNS = 10_000
#: The most scale factors one campaign may list.
MAX_SCALE_FACTORS = 1_000


class CampaignSizeError(SpecError):
    """The campaign would expand into more runs than the limit (or a count is too large)."""

    def __init__(self, path: str | Path, key: str, problem: str, *, confirmable: bool) -> None:
        super().__init__(path, key, problem)
        self.confirmable = confirmable
        """True when a caller may raise the limit (the run count), False for a hard bound."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that refuses duplicate keys instead of keeping the last one."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"duplicate key {key!r} (first on line {seen[key] + 1})",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def format_loc(loc: Loc) -> str:
    """``("sample", "radius", "min")`` -> ``sample.radius.min``; list indices in brackets."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def _line_map(text: str) -> dict[Loc, int]:
    """1-based line of every key path in the YAML document."""
    lines: dict[Loc, int] = {}
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return lines

    def walk(node: yaml.Node, loc: Loc) -> None:
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                child = (*loc, str(key_node.value))
                lines[child] = key_node.start_mark.line + 1
                walk(value_node, child)
        elif isinstance(node, yaml.SequenceNode):
            for index, item in enumerate(node.value):
                child = (*loc, index)
                lines[child] = item.start_mark.line + 1
                walk(item, child)

    if root is not None:
        walk(root, ())
    return lines


def _model_fields_at(loc: Loc, root: type[BaseModel] = CampaignSpec) -> list[str]:
    """The valid keys of the section at ``loc`` (for 'did you mean')."""
    model: type[BaseModel] = root
    for part in loc:
        if not isinstance(part, str) or part not in model.model_fields:
            return []
        annotation = model.model_fields[part].annotation
        candidates = [annotation, *typing.get_args(annotation)]
        nested = [c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)]
        if not nested:
            return []
        model = nested[0]
    return list(model.model_fields)


def _clean_message(error: dict[str, Any]) -> str:
    message = str(error.get("msg", "invalid value"))
    for prefix in ("Value error, ", "Assertion failed, "):
        if message.startswith(prefix):
            message = message[len(prefix) :]
    return message


def _describe(error: dict[str, Any], root: type[BaseModel] = CampaignSpec) -> tuple[Loc, str]:
    """Key path and one-sentence problem for one pydantic error."""
    loc: Loc = tuple(p for p in error["loc"] if not (isinstance(p, str) and "[" in p))
    kind = error["type"]
    if kind == "extra_forbidden":
        valid = _model_fields_at(loc[:-1], root)
        hint = did_you_mean(str(loc[-1]), valid)
        return loc, f"unknown key{hint}; valid keys here: {', '.join(valid)}"
    if kind == "missing":
        return loc, "required key is missing"
    if kind == "literal_error" or kind == "enum":
        expected = error.get("ctx", {}).get("expected", "")
        return loc, f"{error.get('input')!r} is not valid; expected {expected}"
    message = _clean_message(error)
    if "input" in error and kind not in ("value_error",) and not isinstance(error["input"], dict):
        message = f"{message} (got {error['input']!r})"
    return loc, message


def _check_consistency(spec: CampaignSpec) -> tuple[Loc, str] | None:
    """Checks across keys, after each key is valid on its own."""
    from cgscale.scaling.rules import rule_names

    for index, h in enumerate(spec.scale_factors):
        if not math.isfinite(h) or h <= 0:
            return ("scale_factors", index), f"a scale factor must be finite and > 0, got {h}"
    seen: dict[float, int] = {}
    for index, h in enumerate(spec.scale_factors):
        if h in seen:
            return ("scale_factors", index), f"duplicate scale factor {h:g} (also at [{seen[h]}])"
        seen[h] = index
    seen_seeds: dict[int, int] = {}
    for index, seed in enumerate(spec.seeds):
        if seed in seen_seeds:
            return ("seeds", index), f"duplicate seed {seed} (also at [{seen_seeds[seed]}])"
        seen_seeds[seed] = index
    rules = rule_names()
    seen_rules: set[str] = set()
    for index, rule in enumerate(spec.rule):
        loc: Loc = ("rule", index) if len(spec.rule) > 1 else ("rule",)
        if rule not in rules:
            return (
                loc,
                f"unknown rule {rule!r}{did_you_mean(rule, rules)}; valid: {', '.join(rules)}",
            )
        if rule in seen_rules:
            return loc, f"duplicate rule {rule!r}"
        seen_rules.add(rule)
    low, high = spec.analysis.strain_window
    if not 0 <= low < high:
        return ("analysis", "strain_window"), (f"[{low:g}, {high:g}] must satisfy 0 <= start < end")
    counts = spec.analysis.sample_counts
    if len(set(counts)) != len(counts):
        return ("analysis", "sample_counts"), f"duplicate sample counts in {counts}"
    return None


def _length(value: object) -> int | None:
    if isinstance(value, list):
        return len(value)
    if isinstance(value, str):
        return 1
    return None


def _check_size(
    raw: dict[str, Any],
    path: str | Path,
    lines: dict[Loc, int],
    max_runs: int | None,
    n_points: int = 1,
) -> None:
    """Bound every count the campaign multiplies, from the raw YAML, before anything is made.

    A seed count above :data:`MAX_SEEDS` or more than :data:`MAX_SCALE_FACTORS` factors is
    refused outright; more than ``max_runs`` runs is refused unless the caller lifts it.
    Values of the wrong type are left to the validation that follows.
    """
    seeds = raw.get("seeds")
    n_seeds = seeds if isinstance(seeds, int) and not isinstance(seeds, bool) else None
    n_seeds = _length(seeds) if n_seeds is None else n_seeds
    n_factors = _length(raw.get("scale_factors"))
    for key, count, most, what in (
        ("seeds", n_seeds, MAX_SEEDS, "seeds"),
        ("scale_factors", n_factors, MAX_SCALE_FACTORS, "scale factors"),
    ):
        if count is not None and count > most:
            raise _error(
                path,
                (key,),
                f"{count:,} {what}: at most {most:,} per campaign",
                lines,
                confirmable=False,
            )
    n_rules = _length(raw.get("rule"))
    if max_runs is None or not (n_seeds and n_factors and n_rules):
        return
    total = n_rules * n_factors * n_seeds * n_points
    if total > max_runs:
        points = f" x {n_points:,} sweep point(s)" if n_points > 1 else ""
        raise _error(
            path,
            ("seeds",),
            f"{n_rules} rule(s) x {n_factors} scale factor(s) x {n_seeds:,} seed(s){points} = "
            f"{total:,} runs, more than the limit of {max_runs:,} runs; nothing was expanded "
            "(confirm the size to go on)",
            lines,
            confirmable=True,
        )


def load_campaign(path: str | Path, *, max_runs: int | None = MAX_RUNS) -> CampaignSpec:
    """Read, parse and validate a campaign file.

    ``max_runs``: the most runs the campaign may expand into (:class:`CampaignSizeError`
    beyond it, before anything is allocated); ``None`` lifts that limit (the counts stay
    bounded by :data:`MAX_SEEDS` and :data:`MAX_SCALE_FACTORS`).
    """
    path = Path(path)
    if not path.exists():
        raise SpecError(path, "", "no such file")
    if path.is_dir():
        raise SpecError(path, "", "is a directory, expected a campaign YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(path, "", f"cannot be read as UTF-8 text ({exc})") from None
    return parse_campaign(text, path, max_runs=max_runs)


def parse_campaign(
    text: str, path: str | Path = "<string>", *, max_runs: int | None = MAX_RUNS
) -> CampaignSpec:
    """Validate a campaign given as YAML text; ``path`` is used in messages only."""
    try:
        raw = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(path, "", f"not valid YAML: {where}{problem}") from None
    if raw is None:
        raise SpecError(path, "", "the file is empty; expected a campaign mapping (see README)")
    if not isinstance(raw, dict):
        raise SpecError(
            path, "", f"expected a mapping of campaign keys, got a YAML {type(raw).__name__}"
        )
    lines = _line_map(text)
    try:
        points = points_of(raw.get("sweep"))
    except SweepError as exc:
        raise _error(path, ("sweep", *exc.loc), exc.problem, lines) from None
    _check_size(raw, path, lines, max_runs, n_points=max(1, len(points)))
    template = _template_of(raw, path, lines)
    model = spec_model(template)
    if not points:
        return _validated(model, raw, template, path, lines)
    specs = []
    form_is_list = isinstance(raw.get("sweep"), list)
    for index, point in enumerate(points):
        try:
            point_raw = apply(raw, point)
        except SweepError as exc:
            raise _error(path, ("sweep", *exc.loc), exc.problem, lines) from None
        try:
            specs.append((point, _validated(model, point_raw, template, path, lines)))
        except SpecError as exc:
            swept = next((k for k in point if exc.key == k or exc.key.startswith(k + ".")), None)
            where: Loc = ("sweep", index) if form_is_list else ("sweep",)
            if swept is not None:
                where = (*where, swept) if form_is_list else ("sweep", swept)
            values = ", ".join(f"{k} = {v}" for k, v in point.items())
            problem = f"point {index} ({values}): {exc.key or 'campaign'}: {exc.problem}"
            raise _error(path, where, problem, lines) from None
    first = specs[0][1]
    spec = first.model_copy(update={"sweep": raw["sweep"]})
    spec._points = specs
    return spec


def _validated(
    model: type[CampaignSpec],
    raw: dict[str, Any],
    template: Template,
    path: str | Path,
    lines: dict[Loc, int],
) -> CampaignSpec:
    """One campaign (or one sweep point) validated: the model, then the checks."""
    try:
        spec = model.model_validate({k: v for k, v in raw.items() if k != "sweep"})
    except ValidationError as exc:
        errors = exc.errors()
        # A misspelt key also makes the right one "missing": report the misspelling.
        errors.sort(key=lambda e: e["type"] != "extra_forbidden")
        loc, problem = _describe(errors[0], model)
        raise _error(path, loc, problem, lines) from None
    problem_at = _check_consistency(spec) or _template_checks(spec, template)
    if problem_at is not None:
        loc, problem = problem_at
        raise _error(path, loc, problem, lines)
    spec._template = template
    spec._base_dir = _base_dir(path)
    return spec


def _template_of(raw: dict[str, Any], path: str | Path, lines: dict[Loc, int]) -> Template:
    """The template the campaign names, found relative to the campaign file's folder."""
    name = raw.get("template")
    if "template" not in raw:
        valid = ", ".join(template_names())
        raise _error(
            path, ("template",), f"required key is missing; valid: {valid} or a path", lines
        )
    if not isinstance(name, str) or not name.strip():
        raise _error(path, ("template",), f"expected a template name or path, got {name!r}", lines)
    try:
        return resolve_template(name, _base_dir(path))
    except UnknownNameError as exc:
        valid = list(exc.valid)
        hint = did_you_mean(name, valid)
        problem = f"unknown template {name!r}{hint}; valid: {', '.join(valid)}, or a folder path"
        raise _error(path, ("template",), problem, lines) from None
    except CgscaleError as exc:
        raise _error(path, ("template",), " ".join(str(exc).split()), lines) from None


def _base_dir(path: str | Path) -> Path:
    """Where a relative template path starts: the campaign file's folder."""
    return Path(path).resolve().parent if str(path) != "<string>" else Path.cwd()


def expression_scope(spec: CampaignSpec) -> dict[str, Any]:
    """Every top-level key of the campaign by name: what template expressions read."""
    return {name: getattr(spec, name) for name in type(spec).model_fields}


def _template_checks(spec: CampaignSpec, template: Template) -> tuple[Loc, str] | None:
    series = spec.analysis.series
    primary = next(iter(template.measures.values()), None)
    if series is not None and primary is not None and series not in primary.series:
        return ("analysis", "series"), (
            f"{series!r} is not a series of the primary measure {primary.name}; "
            f"valid: {', '.join(primary.series)}"
        )
    scope = expression_scope(spec)
    for check in template.checks:
        try:
            ok = evaluate(check.require, scope)
        except ExpressionError as exc:
            raise TemplateError(
                str(template.path / "template.yaml"), f"checks: {check.require!r}: {exc}"
            ) from None
        if not ok:
            loc: Loc = tuple(check.key.split(".")) if check.key else ()
            return loc, format_message(check.message, scope)
    return None


def _error(
    path: str | Path,
    loc: Loc,
    problem: str,
    lines: dict[Loc, int],
    *,
    confirmable: bool | None = None,
) -> SpecError:
    line = next((lines[loc[:n]] for n in range(len(loc), 0, -1) if loc[:n] in lines), None)
    where = f"{path}:{line}" if line is not None else str(path)
    if confirmable is not None:
        return CampaignSizeError(where, format_loc(loc), problem, confirmable=confirmable)
    return SpecError(where, format_loc(loc), problem)
