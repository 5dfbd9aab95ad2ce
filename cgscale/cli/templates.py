"""``cgscale templates``: the deck templates cgscale finds, and what one of them declares.

Registered on :data:`cgscale.cli.app` when this module is imported (``cgscale.cli`` imports
it). The work is :mod:`cgscale.deck.templates`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table
from rich.text import Text

from cgscale.cli.base import CONTEXT, JsonOption, app, command, print_json, reporting, stdout

templates_app = typer.Typer(
    name="templates",
    help="List the deck templates (CGSCALE_TEMPLATE_PATH, then the built-ins); show one.",
    invoke_without_command=True,
    no_args_is_help=False,
    context_settings=CONTEXT,
    epilog="Example: cgscale templates --json",
)
app.add_typer(templates_app, name="templates")


def _listing() -> list[dict[str, Any]]:
    from cgscale.deck.templates import available, load_template_dir

    rows = []
    for found in available():
        entry: dict[str, Any] = {
            "name": found.name,
            "source": found.source,
            "path": str(found.path),
            "shadows": [str(p) for p in found.shadowed],
        }
        try:
            template = load_template_dir(found.path, found.source)
            entry["description"] = template.description
            entry["content_hash"] = template.content_hash
            entry["measures"] = list(template.measures)
            entry["error"] = None
        except Exception as exc:  # one broken user template must not hide the others
            entry.update(description="", content_hash=None, measures=[], error=str(exc))
        rows.append(entry)
    return rows


@templates_app.callback()
def templates_list(
    ctx: typer.Context,
    as_json: JsonOption = False,
) -> None:
    """List every template found by name, with where it was found."""
    if ctx.invoked_subcommand is not None:
        return
    with reporting():
        rows = _listing()
    if as_json:
        print_json({"templates": rows})
        return
    table = Table(title="Deck templates (a campaign may also name a folder by path)")
    for column in ("name", "source", "path", "measures"):
        table.add_column(column, overflow="fold")
    for r in rows:
        where = r["path"] + "".join(f"\n(shadows {p})" for p in r["shadows"])
        measures = r["error"] or ", ".join(r["measures"])
        table.add_row(r["name"], r["source"], Text(where), Text(measures))
    stdout.print(table)


@command("show", example="cgscale templates show ./my_templates/drum --json", on=templates_app)
def templates_show(
    name: Annotated[str, typer.Argument(help="A template name, or a template folder's path.")],
    as_json: JsonOption = False,
) -> None:
    """Print a template's campaign keys, deck parameters, steps and measures.

    Example: cgscale templates show ./my_templates/drum --json
    """
    from cgscale.deck.templates import describe, resolve_template

    with reporting():
        info = describe(resolve_template(name, Path.cwd()))
    if as_json:
        print_json(info)
        return
    stdout.print(f"[bold]{info['name']}[/bold] ({info['source']}: {info['path']})")
    stdout.print(Text(info["description"]))
    keys = Table(title="campaign keys")
    for column in ("key", "accepts", "help"):
        keys.add_column(column, overflow="fold")
    for k in info["keys"]:
        keys.add_row(k["key"], Text(k["accepts"]), Text(k["help"]))
    stdout.print(keys)
    params = Table(title="deck parameters (p.<name> in the deck)")
    for column in ("name", "quantity / unit", "level", "from"):
        params.add_column(column, overflow="fold")
    for p in info["parameters"]:
        source = str(p["from"]) + (f"  (when {p['when']})" if p["when"] else "")
        params.add_row(p["name"], p["quantity"] or f"[{p['unit']}]", p["level"], Text(source))
    stdout.print(params)
    steps = Table(title="steps (steps.<name> in the deck)")
    steps.add_column("name")
    steps.add_column("from", overflow="fold")
    for k, v in info["steps"].items():
        steps.add_row(k, Text(v))
    stdout.print(steps)
    measures = Table(title="measures (the statistics)")
    for column in ("name", "quantity", "level", "how", "doc"):
        measures.add_column(column, overflow="fold")
    for m_name, m in info["measures"].items():
        series = ", ".join(f"{k}: {v}" for k, v in m["series"].items())
        how = f"{m['method']} of [{series}] vs {m['x']}"
        measures.add_row(m_name, m["quantity"], m["level"], Text(how), Text(m["doc"]))
    stdout.print(measures)
