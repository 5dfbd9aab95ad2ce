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


def falling_spheres_deck(timestep: float, fix_integration: str = "nve/sphere") -> str:
    """The first part of a tiny real deck: 64 spheres on a simple cubic lattice in a 0.1 m box,
    falling under gravity onto a primitive floor (Hertz with history). Tests append their
    computes, thermo and runs."""
    return (
        """atom_style      sphere
atom_modify     map array
boundary        f f f
newton          off
communicate     single vel yes
units           si
region          box block 0 0.1 0 0.1 0 0.1 units box
create_box      1 box
neighbor        0.002 bin
neigh_modify    delay 0
fix m1 all property/global youngsModulus peratomtype 5.e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style      gran model hertz tangential history
pair_coeff      * *
"""
        + f"timestep        {timestep}\n"
        + """lattice         sc 0.02
region          fill block 0.01 0.09 0.01 0.09 0.01 0.09 units box
create_atoms    1 region fill
set             group all diameter 0.008 density 2500
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0
"""
        + f"fix integr all {fix_integration}\n"
    )
