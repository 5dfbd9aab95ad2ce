"""The command examples of the README and the docs pages are the output of the commands
(scripts/readme_examples.py)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from tests.conftest import ROOT

SCRIPT = ROOT / "scripts" / "readme_examples.py"


def _module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("readme_examples", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["readme_examples"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # runs every example (python -m cgscale)
def test_readme_examples_are_current() -> None:
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--check"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "examples current in README.md, " in done.stdout


def test_the_pages_are_the_readme_the_docs_and_the_template_readmes(tmp_path: Path) -> None:
    module = _module()
    for name in ("README.md", "docs/a.md", "docs/notes/n.md", "templates/t/README.md", "x.md"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    assert list(module.pages(tmp_path)) == ["README.md", "docs/a.md", "templates/t/README.md"]
    checked = module.pages()
    assert "README.md" in checked and "docs/commands.md" in checked
    for name in checked:  # every page is linked from the README
        assert name == "README.md" or f"]({name})" in checked["README.md"].read_text()


@pytest.mark.slow  # runs every example (python -m cgscale)
def test_check_fails_on_a_stale_example_and_the_rewrite_fixes_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module = _module()
    # the check runs every example; the rewrite after it replays their outputs in the same
    # order (the same commands: test_readme_examples_are_current runs them as well)
    run = module._output
    outputs: list[tuple[object, str]] = []
    replay: list[tuple[object, str]] = []

    def output(example: object, cwd: Path) -> str:
        if replay:
            shown, printed = replay.pop(0)
            assert shown == example
            return printed
        outputs.append((example, run(example, cwd)))
        return outputs[-1][1]

    monkeypatch.setattr(module, "_output", output)
    texts = {name: path.read_text(encoding="utf-8") for name, path in module.pages().items()}
    stale = dict(texts)
    (page,) = [name for name, text in texts.items() if '"n_particles": 805,' in text]
    stale[page] = stale[page].replace('"n_particles": 805,', '"n_particles": 804,', 1)
    # an old run id, in the examples and in the illustrative blocks of every page, is
    # replaced everywhere
    first_id = module.RUN_ID.search(texts[page])[0]
    assert texts[page].count(first_id) >= 4
    assert sum(first_id in text for text in texts.values()) >= 2  # also quoted on another page
    stale = {name: text.replace(first_id, "0123456789abcdef") for name, text in stale.items()}
    assert stale != texts
    for name, text in stale.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text, encoding="utf-8")
    pages = module.pages
    monkeypatch.setattr(module, "pages", lambda: pages(tmp_path))
    assert module.main(["--check"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert f"{page} is stale: " in "\n".join(lines)
    assert all(" is stale: " in line for line in lines)
    replay[:] = outputs
    assert module.main([]) == 0
    assert not replay  # every example replayed
    for name, text in texts.items():
        assert (tmp_path / name).read_text(encoding="utf-8") == text, name


def test_abbreviation_and_stray_run_ids() -> None:
    module = _module()
    example = module.Example.parse("cgscale x --json | items=1 keys=2 drop=seconds")
    data = {"a": [1, 2, 3], "b": 0.123456789, "seconds": 3.2, "c": 1}
    shown = module._format(module._abbreviate(data, example))
    assert shown == ['{"a": [1, ...], "b": 0.12346, ...}']
    text = (
        "<!-- example: cgscale rules -->\n```console\n0123456789abcdef\n```\n"
        "<!-- /example -->\nold: fedcba9876543210\n"
    )
    assert module.stray_run_ids(text, ["0123456789abcdef"]) == ["fedcba9876543210"]
