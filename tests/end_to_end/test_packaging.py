"""The wheel ships the templates, rules and quantity catalogue, and works installed."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.conftest import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run(
        [
            *(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation"),
            *("-q", "-w", str(out), str(ROOT)),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if proc.returncode != 0 and "No module named 'hatchling'" in proc.stderr:
        pytest.skip("hatchling is not installed in this environment")
    assert proc.returncode == 0, proc.stderr
    (path,) = out.glob("cgscale-*.whl")
    return path


def test_wheel_contents(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    template_files = [
        p.relative_to(ROOT / "templates").as_posix()
        for p in (ROOT / "templates").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    ]
    assert template_files
    for rel in template_files:
        assert f"cgscale/templates/{rel}" in names, rel
    for rule in (ROOT / "cgscale" / "scaling" / "rules").glob("*.yaml"):
        assert f"cgscale/scaling/rules/{rule.name}" in names
    assert "cgscale/scaling/quantities.yaml" in names
    for campaign in (ROOT / "campaigns").glob("*.yaml"):  # what `cgscale init` copies
        assert f"cgscale/campaigns/{campaign.name}" in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "cgscale = cgscale.cli:main" in text


def test_installed_wheel_finds_its_templates(wheel: Path, tmp_path: Path) -> None:
    """Unpacked away from the checkout, the package uses its own copy of the templates."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import cgscale.deck.templates as t, json;"
        "print(json.dumps([str(t.templates_dir()), t.template_names()]))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert str(site / "cgscale" / "templates") in proc.stdout
    assert "biaxial2d" in proc.stdout


def test_installed_wheel_writes_a_starter_campaign(wheel: Path, tmp_path: Path) -> None:
    """`cgscale init` of a pip user: the campaign comes from inside the installed package."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    proc = subprocess.run(
        [sys.executable, "-m", "cgscale", "init", str(tmp_path / "study")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "study" / "smoke.yaml").read_text()
    assert text.startswith("# A starter campaign") and "campaign: smoke" in text
    proc = subprocess.run(
        [sys.executable, "-c", "import cgscale.starter as s; print(s.campaigns_dir())"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        timeout=60,
    )
    assert proc.stdout.strip() == str(site / "cgscale" / "campaigns")
