"""Deck templates: a folder per template under ``templates/`` with a ``template.yaml``.

``template.yaml`` declares every parameter the deck uses: the quantity it is (or
its unit), its level (particle or system) and where its h = 1 value comes from
(``from: sample.width`` for a campaign key, ``from: derived.timestep`` for a
value derived by :mod:`cgscale.deck.parameters`). A parameter without a
declaration is an error at render time.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import yaml

from cgscale.errors import CgscaleError, TemplateError, UnknownNameError
from cgscale.scaling.engine import Level, ParameterDecl

_DECL_KEYS = {"quantity", "unit", "level", "from", "doc"}


def templates_dir() -> Path:
    """``cgscale/templates`` inside an installed wheel, else the checkout's ``templates/``."""
    packaged = Path(str(resources.files("cgscale"))) / "templates"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / "templates"


def template_names() -> list[str]:
    root = templates_dir()
    if not root.is_dir():
        return []
    return sorted(p.parent.name for p in root.glob("*/template.yaml"))


@dataclass(frozen=True)
class Template:
    """A deck template: its files, declared parameters and content hash."""

    name: str
    path: Path
    description: str
    declarations: dict[str, ParameterDecl]
    sources: dict[str, str]
    force_measures: dict[str, dict[str, object]]
    content_hash: str
    deck: str
    completion: dict[str, str]
    outputs: tuple[str, ...] = ()

    def files(self) -> list[Path]:
        return _template_files(self.path)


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


def _parse_declaration(name: str, entry: object, where: str) -> tuple[ParameterDecl, str]:
    if not isinstance(entry, dict):
        raise TemplateError(where, f"parameter {name}: expected a mapping")
    unknown = set(entry) - _DECL_KEYS
    if unknown:
        raise TemplateError(where, f"parameter {name}: unknown keys {sorted(unknown)}")
    if "level" not in entry or entry["level"] not in {lv.value for lv in Level}:
        raise TemplateError(where, f"parameter {name}: level must be 'particle' or 'system'")
    if "from" not in entry:
        raise TemplateError(where, f"parameter {name}: 'from' (its source) is missing")
    try:
        decl = ParameterDecl(
            name=name,
            level=Level(entry["level"]),
            quantity=entry.get("quantity"),
            unit=None if entry.get("unit") is None else str(entry["unit"]),
            doc=str(entry.get("doc", "")),
        )
        decl.dimension  # noqa: B018 (validates a unit early)
    except CgscaleError as exc:
        raise TemplateError(where, f"parameter {name}: {exc}") from None
    return decl, str(entry["from"])


@lru_cache(maxsize=16)
def _load(path: Path, digest: str) -> Template:
    where = str(path / "template.yaml")
    try:
        raw = yaml.safe_load((path / "template.yaml").read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise TemplateError(where, f"cannot read ({exc})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("parameters"), dict):
        raise TemplateError(where, "expected a mapping with a 'parameters' mapping")
    if not raw.get("deck") or not (path / f"{raw['deck']}.j2").is_file():
        raise TemplateError(where, "'deck' must name the deck, rendered from <deck>.j2")
    declarations: dict[str, ParameterDecl] = {}
    sources: dict[str, str] = {}
    for name, entry in raw["parameters"].items():
        declarations[name], sources[name] = _parse_declaration(str(name), entry, where)
    return Template(
        name=path.name,
        path=path,
        description=" ".join(str(raw.get("description", "")).split()),
        declarations=declarations,
        sources=sources,
        force_measures=dict(raw.get("force_measures") or {}),
        content_hash=digest,
        deck=str(raw.get("deck") or ""),
        completion={str(k): str(v) for k, v in dict(raw.get("completion") or {}).items()},
        outputs=tuple(str(v) for v in raw.get("outputs") or ()),
    )


def load_template(name: str) -> Template:
    names = template_names()
    if name not in names:
        raise UnknownNameError("template", name, names)
    path = templates_dir() / name
    return _load(path, content_hash(path))
