"""The run matrix: ids, seeds, particle counts, time steps and step counts."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from cgscale import physics
from cgscale.deck import templates as templates_module
from cgscale.expand import canonical_json, expand, run_id_of
from cgscale.seeds import is_prime, liggghts_seed, next_prime
from cgscale.spec.load import parse_campaign


@pytest.fixture
def smoke(smoke_text: str):
    return parse_campaign(smoke_text)


def test_matrix_shape_and_order(smoke) -> None:
    plans = expand(smoke)
    assert [(p.factor, p.seed) for p in plans] == [(h, s) for h in (1.0, 2.0) for s in (0, 1, 2)]
    assert len({p.run_id for p in plans}) == 6


def test_run_ids_are_stable_and_content_addressed(smoke, smoke_text: str) -> None:
    first = [p.run_id for p in expand(smoke)]
    assert first == [p.run_id for p in expand(parse_campaign(smoke_text))]
    for plan in expand(smoke):
        assert plan.run_id == run_id_of(plan.statepoint)
        assert json.loads(canonical_json(plan.statepoint)) == plan.statepoint
    # an analysis or execution change does not touch the runs ...
    same = parse_campaign(
        smoke_text.replace("workers: 2", "workers: 1").replace("0.005]", "0.004]\n  series: thermo")
    )
    assert [p.run_id for p in expand(same)] == first
    # ... a physical change does, for every run
    stiffer = parse_campaign(smoke_text.replace("100 MPa", "200 MPa"))
    assert not set(first) & {p.run_id for p in expand(stiffer)}
    # a new scale factor adds runs and keeps the old ones
    more = parse_campaign(smoke_text.replace("[1, 2]", "[1, 2, 4]"))
    more_ids = [p.run_id for p in expand(more)]
    assert more_ids[:6] == first and len(more_ids) == 9


def test_template_content_changes_run_ids(smoke, tmp_path: Path, monkeypatch) -> None:
    first = {p.run_id for p in expand(smoke)}
    copy = tmp_path / "templates"
    shutil.copytree(templates_module.templates_dir(), copy)
    monkeypatch.setattr(templates_module, "templates_dir", lambda: copy)
    assert {p.run_id for p in expand(smoke)} == first
    with (copy / "biaxial2d" / "template.yaml").open("a") as handle:
        handle.write("# an edit\n")
    assert not first & {p.run_id for p in expand(smoke)}


def test_liggghts_seeds_are_primes_above_10000(smoke) -> None:
    plans = expand(smoke)
    for plan in plans:
        assert plan.liggghts_seed > 10000 and plan.liggghts_seed < 2**31
        assert is_prime(plan.liggghts_seed)
    # one sample, the same seeds at every h (exact-scaled twins share their randomness)
    by_seed = {}
    for plan in plans:
        by_seed.setdefault(plan.seed, set()).add((plan.liggghts_seed, plan.packing_seed))
    assert all(len(v) == 1 for v in by_seed.values())
    assert len({p.liggghts_seed for p in plans}) == 3
    seeds = {liggghts_seed(c, s) for c in range(5) for s in range(200)}
    assert len(seeds) == 1000 and all(is_prime(s) for s in seeds)


def test_primes() -> None:
    assert [n for n in range(10000, 10100) if is_prime(n)] == [
        10007,
        10009,
        10037,
        10039,
        10061,
        10067,
        10069,
        10079,
        10091,
        10093,
        10099,
    ]
    assert next_prime(10000) == 10007
    assert not is_prime(2**31 - 3) and is_prime(2**31 - 1)
    assert not is_prime(3215031751)  # a strong pseudoprime to bases 2, 3, 5, 7


def test_timestep_and_steps_from_physics(smoke) -> None:
    plans = expand(smoke)
    t_r = physics.rayleigh_time(0.02, 2650.0, 100e6, 0.3)
    assert t_r == pytest.approx(5.6e-4, rel=0.02)  # the notes' figure
    h1 = plans[0]
    assert h1.timestep == pytest.approx(0.1 * t_r, rel=1e-12)
    steps = h1.steps
    # thermo every 1e-4 of strain, dumps every 5e-4, loading to 0.01 in whole dump intervals;
    # the plate's ramp of 30 grain-wave transits H / sqrt(E / rho) in 20 stages falls half
    # its duration behind a full-speed start, and the loading is longer by that
    assert steps["thermo"] == math.ceil(1e-4 / 0.01 / h1.timestep)
    assert steps["dump"] % steps["thermo"] == 0 and steps["loading"] % steps["dump"] == 0
    ramp = 30 * 2.4 / math.sqrt(100e6 / 2650.0)
    assert steps["ramp_stage"] == math.ceil(ramp / 20 / h1.timestep)
    ramp_steps = 20 * steps["ramp_stage"]
    assert steps["loading_rest"] == steps["loading"] - ramp_steps
    final_strain = (steps["loading"] - 0.5 * ramp_steps) * h1.timestep * 0.01
    assert 0.01 <= final_strain < 0.01 + (steps["dump"] + 10) * h1.timestep * 0.01
    assert steps["growth"] == 5 * steps["growth_chunk"] and steps["growth_chunk"] % 10 == 0
    assert steps["consolidation_max"] == steps["check"] * steps["check_max"]
    h2 = plans[3]
    assert h2.timestep == pytest.approx(2 * h1.timestep, rel=1e-12)
    # coarse graining: the same physical loading in about half the steps
    assert h2.steps["loading"] == pytest.approx(h1.steps["loading"] / 2, rel=0.02)


def test_exact_mode_same_steps_and_particles(smoke_text: str) -> None:
    plans = expand(parse_campaign(smoke_text.replace("mode: coarse_grain", "mode: exact")))
    one, two = plans[0], plans[3]
    assert one.n_particles == two.n_particles
    # "the exact scaling offers no computational cost savings"
    assert one.steps == two.steps
    assert two.parameters["width"] == 2 * one.parameters["width"]
    assert two.inertial_number == pytest.approx(one.inertial_number, rel=1e-12)


def test_particle_counts_follow_h_squared(smoke) -> None:
    plans = expand(smoke)
    n1, n2 = plans[0].n_particles, plans[3].n_particles
    # W H (1 - n) / E[pi r^2], the +-3 sigma Gaussian truncated to [0.02, 0.04] m:
    # E[r^2] = 0.03^2 + (0.9865 x 0.02 / 6)^2
    e_r2 = 0.03**2 + (0.9865 * 0.02 / 6) ** 2
    assert n1 == round(0.8 * 1.2 * 2.4 / (math.pi * e_r2))
    assert n2 == pytest.approx(n1 / 4, abs=1)


def test_inertial_number(smoke) -> None:
    plan = expand(smoke)[0]
    expected = 0.01 * 0.06 * math.sqrt(2650.0 / 1e5)
    assert plan.inertial_number == pytest.approx(expected, rel=1e-12)
    assert plan.quasi_static


def test_rules_with_the_same_parameters_share_a_run(smoke_text: str, tmp_path: Path) -> None:
    from cgscale.deck.render import render_campaign
    from cgscale.dispatch.plan import plan_campaign
    from cgscale.expand import unique_runs

    one = expand(parse_campaign(smoke_text))
    text = smoke_text.replace("rule: exact ", "rule: [exact, sakai_cgm, spa] ")
    assert text != smoke_text
    spec = parse_campaign(text)
    plans = expand(spec)
    assert len(plans) == 3 * 2 * 3
    by_id: dict[str, list[str]] = {}
    for p in plans:
        by_id.setdefault(p.run_id, []).append(p.rule)
    # at h = 1 every factor is 1: one run per seed serves the three rules ...
    at1 = {p.run_id for p in plans if p.factor == 1.0}
    assert len(at1) == 3 and all(sorted(by_id[r]) == ["exact", "sakai_cgm", "spa"] for r in at1)
    # ... at h = 2 the rules scale differently: a run each
    at2 = [p for p in plans if p.factor == 2.0]
    assert len({p.run_id for p in at2}) == 9
    assert {p.rules for p in at2} == {("exact",), ("sakai_cgm",), ("spa",)}
    for p in plans:
        assert p.rules[0] == p.rule and sorted(p.rules) == sorted(by_id[p.run_id])
    # the single-rule campaign's runs are among them: adding rules reruns nothing
    assert {p.run_id for p in one} <= set(by_id)
    assert [p.run_id for p in plans if p.rule == "exact"] == [p.run_id for p in one]
    # rendered and dispatched once per run id; campaign.json keeps a row per rule
    unique = unique_runs(plans)
    assert len(unique) == 12 and len({p.run_id for p in unique}) == 12
    rendered = render_campaign(spec, tmp_path)
    assert [r.plan.run_id for r in rendered] == [p.run_id for p in unique]
    assert len(list((tmp_path / "smoke" / "runs").iterdir())) == 12
    index = json.loads((tmp_path / "smoke" / "campaign.json").read_text())
    assert [(r["run_id"], r["rule"]) for r in index["runs"]] == [(p.run_id, p.rule) for p in plans]
    planned = plan_campaign(spec, tmp_path)
    assert [p.run_id for p in planned] == [p.run_id for p in unique]
    assert all(p.action == "run" for p in planned)
