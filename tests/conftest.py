"""Shared fixtures and helpers for the test suite."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "campaigns"
BAD_CAMPAIGNS = Path(__file__).resolve().parent / "bad_campaigns"


@pytest.fixture
def smoke_path() -> Path:
    return CAMPAIGNS / "smoke.yaml"


@pytest.fixture
def smoke_text(smoke_path: Path) -> str:
    return smoke_path.read_text(encoding="utf-8")


def need_liggghts() -> None:
    if shutil.which("liggghts") is None:
        pytest.skip("liggghts is not installed (make setup installs it)")
