"""Every campaign shipped in campaigns/ loads, expands and passes its template's render checks.

A template change (a new key with a default, a new render check) must not leave a
committed study's campaign unrunnable; this renders nothing and runs nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cgscale.deck.render import check_numerics
from cgscale.expand import expand, template_of, unique_runs
from cgscale.spec.load import load_campaign
from tests.conftest import CAMPAIGNS

SHIPPED = sorted(CAMPAIGNS.glob("*.yaml"))


def test_there_are_campaigns() -> None:
    assert len(SHIPPED) >= 10


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_a_shipped_campaign_renders(path: Path) -> None:
    spec = load_campaign(path, max_runs=None)
    checked = set()
    for plan in unique_runs(expand(spec)):
        # the checks see the scaled parameters: one seed per (point, rule, h) is enough
        key = (json.dumps(plan.point, sort_keys=True), plan.rule, plan.factor)
        if key in checked:
            continue
        checked.add(key)
        point_spec = plan.spec or spec  # the campaign of the run's sweep point
        check_numerics(plan, template_of(point_spec), point_spec)
