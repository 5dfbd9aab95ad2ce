"""Regenerate the command examples of the README and the docs pages by running the commands.

The pages are ``README.md``, ``docs/*.md`` and ``templates/*/README.md`` (``PAGES``). Each
example the script owns sits between two HTML comments::

    <!-- example: cgscale expand campaigns/smoke.yaml --json | items=1 -->
    ```console
    $ cgscale expand campaigns/smoke.yaml --json
    ... (written by this script)
    ```
    <!-- /example -->

The command runs (in page order, each page in a temporary directory of its own holding a copy
of ``campaigns/``) through ``python -m cgscale``; its stdout is abbreviated and written
between the markers. Options after ``|``: ``items=N`` (list entries kept, default 1),
``keys=N`` (mapping entries kept, default all), ``lines=N`` (lines of text output kept),
``drop=K1,K2`` (keys left out, default ``seconds``: no timings). Floats are shown to five
significant digits, the temporary directory as ``runs`` is already relative, the checkout's
path as ``.``. Only commands that need no LIGGGHTS belong here.

``python scripts/readme_examples.py`` rewrites every page; ``--check`` exits 1 with a
one-line summary per stale page. Run ids quoted elsewhere in the pages (illustrative
examples of commands that need LIGGGHTS) must be ids the generated examples (of any page)
show; when an example's run id changes, the rewrite changes its quotes on every page.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
#: the pages whose examples the script owns, relative to the checkout, in this order
PAGES = ("README.md", "docs/*.md", "templates/*/README.md")
WIDTH = 92
BLOCK = re.compile(
    r"^(?P<open><!-- example: (?P<spec>[^\n]+?) -->\n)(?P<body>.*?)(?P<close>^<!-- /example -->$)",
    re.DOTALL | re.MULTILINE,
)
RUN_ID = re.compile(r"\b[0-9a-f]{16}\b")


class _Ellipsis:
    """Stands for the entries left out; printed as ``...``."""


ELLIPSIS = _Ellipsis()


@dataclass(frozen=True)
class Example:
    command: str
    items: int = 1
    keys: int | None = None
    lines: int | None = None
    drop: tuple[str, ...] = ("seconds",)

    @classmethod
    def parse(cls, spec: str) -> Example:
        command, _, options = spec.partition(" | ")
        values: dict[str, Any] = {}
        for option in options.split():
            name, _, value = option.partition("=")
            if name == "drop":
                values[name] = tuple(value.split(","))
            elif name in ("items", "keys", "lines"):
                values[name] = int(value)
            else:
                raise SystemExit(f"unknown example option {option!r} in {spec!r}")
        return cls(command=command.strip(), **values)


def _abbreviate(value: Any, example: Example) -> Any:
    if isinstance(value, dict):
        kept = [(k, v) for k, v in value.items() if k not in example.drop]
        out: dict[Any, Any] = {
            k: _abbreviate(v, example) for k, v in kept[: example.keys or len(kept)]
        }
        if example.keys is not None and len(kept) > example.keys:
            out[ELLIPSIS] = ELLIPSIS
        return out
    if isinstance(value, list):
        items = [_abbreviate(v, example) for v in value[: example.items]]
        return [*items, ELLIPSIS] if len(value) > example.items else items
    if isinstance(value, float):
        return float(f"{value:.5g}")
    return value


def _compact(value: Any) -> str:
    if value is ELLIPSIS:
        return "..."
    if isinstance(value, dict):
        return (
            "{"
            + ", ".join(
                "..." if k is ELLIPSIS else f"{json.dumps(k)}: {_compact(v)}"
                for k, v in value.items()
            )
            + "}"
        )
    if isinstance(value, list):
        return "[" + ", ".join(_compact(v) for v in value) + "]"
    return json.dumps(value)


def _format(value: Any, indent: int = 0, prefix: str = "") -> list[str]:
    """Lines of ``prefix + value``: compact when it fits, else one entry a line."""
    pad = " " * indent
    line = pad + prefix + _compact(value)
    if len(line) <= WIDTH or not isinstance(value, dict | list) or not value:
        return [line]
    opening, closing = ("{", "}") if isinstance(value, dict) else ("[", "]")
    entries: list[tuple[str, Any]] = (
        [("" if k is ELLIPSIS else f"{json.dumps(k)}: ", v) for k, v in value.items()]
        if isinstance(value, dict)
        else [("", v) for v in value]
    )
    lines = [pad + prefix + opening]
    for i, (key, item) in enumerate(entries):
        sub = _format(item, indent + 2, key)
        if i < len(entries) - 1:
            sub[-1] += ","
        lines.extend(sub)
    lines.append(pad + closing)
    return lines


def _output(example: Example, cwd: Path) -> str:
    argv = shlex.split(example.command)
    if argv[0] != "cgscale":
        raise SystemExit(f"example {example.command!r} does not start with cgscale")
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1", TERM="dumb")
    done = subprocess.run(
        [sys.executable, "-m", "cgscale", *argv[1:]],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(
            f"`{example.command}` exited {done.returncode}: {done.stderr.strip().splitlines()[-1:]}"
        )
    text = done.stdout.replace(str(cwd), "runs").replace(str(ROOT), ".")
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        lines = text.rstrip("\n").splitlines()
        if example.lines is not None and len(lines) > example.lines:
            lines = [*lines[: example.lines], "  ..."]
        return "\n".join(lines)
    return "\n".join(_format(_abbreviate(data, example)))


def _block(example: Example, cwd: Path) -> str:
    output = _output(example, cwd)
    shown = f"$ {example.command}" + (f"\n{output}" if output else "")
    return f"```console\n{shown}\n```\n"


def pages(root: Path = ROOT) -> dict[str, Path]:
    """The pages of ``PAGES`` under root, by their path relative to it."""
    found: dict[str, Path] = {}
    for pattern in PAGES:
        for path in sorted(root.glob(pattern)):
            found.setdefault(path.relative_to(root).as_posix(), path)
    return found


def generate(texts: dict[str, str]) -> tuple[dict[str, str], list[str]]:
    """Every page (name: text) with its owned examples regenerated, and the run ids they show.

    A run id quoted outside the examples (an illustrative one, on any page) that an example
    showed before is replaced by the id that example shows now.
    """
    pieces: dict[str, tuple[list[str], list[str]]] = {}
    renamed: dict[str, str] = {}
    for name, text in texts.items():
        prose: list[str] = []
        blocks: list[str] = []
        with tempfile.TemporaryDirectory(prefix="cgscale-readme-") as tmp:
            cwd = Path(tmp)
            shutil.copytree(ROOT / "campaigns", cwd / "campaigns")
            end = 0
            for match in BLOCK.finditer(text):
                try:
                    block = _block(Example.parse(match["spec"]), cwd)
                except SystemExit as error:
                    raise SystemExit(f"{name}: {error}") from None
                before, after = RUN_ID.findall(match["body"]), RUN_ID.findall(block)
                if len(before) == len(after):
                    renamed.update(zip(before, after, strict=True))
                prose.append(text[end : match.start("body")])
                blocks.append(block)
                end = match.start("close")
        prose.append(text[end:])
        pieces[name] = (prose, blocks)
    shown = [i for _, blocks in pieces.values() for block in blocks for i in RUN_ID.findall(block)]
    out: dict[str, str] = {}
    for name, (prose, blocks) in pieces.items():
        prose = [RUN_ID.sub(lambda m: renamed.get(m[0], m[0]), piece) for piece in prose]
        out[name] = "".join(p + b for p, b in zip(prose, [*blocks, ""], strict=True))
    return out, shown


def stray_run_ids(text: str, shown: list[str]) -> list[str]:
    """Run ids in a page outside its generated examples that no example shows."""
    outside = BLOCK.sub("", text)
    return sorted({i for i in RUN_ID.findall(outside) if i not in set(shown)})


def _stray(texts: dict[str, str], shown: list[str]) -> list[str]:
    """One line per page that quotes run ids no generated example shows."""
    return [
        f"{name} quotes run ids no generated example shows: {', '.join(stray)}"
        for name, text in texts.items()
        if (stray := stray_run_ids(text, shown))
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a page is stale")
    args = parser.parse_args(argv)
    paths = pages()
    texts = {name: path.read_text(encoding="utf-8") for name, path in paths.items()}
    new, shown = generate(texts)
    stray = _stray(new, shown)
    owning = [name for name, text in new.items() if BLOCK.search(text)]
    count = sum(len(BLOCK.findall(new[name])) for name in owning)
    if args.check:
        stale = []
        for name, text in texts.items():
            if new[name] != text:
                diff = difflib.unified_diff(text.splitlines(), new[name].splitlines(), lineterm="")
                lines = [d for d in diff if d[:3] not in ("---", "+++")]
                removed = sum(1 for d in lines if d.startswith("-"))
                added = sum(1 for d in lines if d.startswith("+"))
                stale.append(
                    f"{name} is stale: {removed} lines would change, {added} be written "
                    "(run python scripts/readme_examples.py)"
                )
        if stale or stray:
            print("\n".join(stale + stray))
            return 1
        print(f"{count} examples current in {', '.join(owning)}")
        return 0
    for name, path in paths.items():
        if new[name] != texts[name]:
            path.write_text(new[name], encoding="utf-8")
    if stray:
        print("\n".join(stray))
        return 1
    print(f"{count} examples written in {', '.join(owning)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
