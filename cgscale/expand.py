"""Expand a campaign into its run matrix: one run per sweep point x rule x scale factor x seed.

Each run's identity is its *statepoint*: the mode, the scale factor, the seed and
campaign seed, the template's name and content hash, and every scaled deck parameter.
The run id is a hash of the canonical JSON of that statepoint (sorted keys, floats
written by ``repr`` so they round-trip), so a change to the spec or the template that
changes a run gives it a new id.

The rule is not part of it: a rule acts on a run only through the parameters it scales,
so two rules that give a run the same parameters give the same simulation, and the run
matrix has one run for both (every rule's h = 1 run of a seed; and, for example, the
exact laws with gravity kept and ``liggghts_pfm``, whose factors differ only in what the
template does not use). :func:`expand` keeps a row per rule (each rule's study reads the
run); :func:`unique_runs` is what is rendered and dispatched, once per run id.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from typing import Any

from cgscale.deck.hooks import run_count
from cgscale.deck.parameters import base_values, run_value, step_plan
from cgscale.deck.templates import Template, resolve_template
from cgscale.scaling.engine import Mode, scale_parameters
from cgscale.scaling.rules import get_rule
from cgscale.seeds import derived_seed, liggghts_seed
from cgscale.spec.models import CampaignSpec

#: Above this inertial number the loading is not quasi-static (GDR MiDi 2004).
QUASI_STATIC_LIMIT = 1e-3

RUN_ID_LENGTH = 16


def canonical_json(data: Any) -> str:
    """Sorted keys, no whitespace, floats by repr: the same data, the same bytes."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id_of(statepoint: dict[str, Any]) -> str:
    return hashlib.sha256(canonical_json(statepoint).encode()).hexdigest()[:RUN_ID_LENGTH]


@dataclass(frozen=True)
class RunPlan:
    """One run of a campaign, fully determined before anything is rendered."""

    run_id: str
    rule: str
    mode: str
    factor: float
    seed: int
    liggghts_seed: int
    packing_seed: int
    n_particles: int
    timestep: float
    steps: dict[str, int]
    inertial_number: float
    parameters: dict[str, float]
    statepoint: dict[str, Any] = field(repr=False)
    planned_steps: int = 0
    """The most steps the run can take (the template's ``run.planned_steps``), for the ETA."""
    point: dict[str, Any] = field(default_factory=dict)
    """The sweep point of the run (``{}`` without a sweep)."""
    spec: CampaignSpec | None = field(default=None, repr=False, compare=False)
    """The campaign of the run's sweep point (the campaign itself without a sweep)."""
    rules: tuple[str, ...] = ()
    """Every rule of the campaign whose study this run is (its own first), the rules that
    give it the same parameters: set by :func:`expand`; ``(rule,)`` when unset."""

    @property
    def quasi_static(self) -> bool:
        return math.isnan(self.inertial_number) or self.inertial_number <= QUASI_STATIC_LIMIT

    def to_json(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "rule": self.rule,
            "mode": self.mode,
            "factor": self.factor,
            "seed": self.seed,
            "liggghts_seed": self.liggghts_seed,
            "packing_seed": self.packing_seed,
            "n_particles": self.n_particles,
            "timestep": self.timestep,
            "steps": dict(self.steps),
            "inertial_number": None if math.isnan(self.inertial_number) else self.inertial_number,
            "planned_steps": self.planned_steps,
            "point": dict(self.point),
            "rules": list(self.rules or (self.rule,)),
        }


def template_of(spec: CampaignSpec) -> Template:
    """The template a validated campaign names, found again (relative to the campaign
    file's folder), so that an edit of its files shows in the content hash at once."""
    return resolve_template(spec.template, getattr(spec, "_base_dir", None))


def _expected_particles(template: Template, spec: CampaignSpec, p: dict[str, float]) -> int:
    """The particles the template's packing will hold (its ``packing.count`` hook), else its
    ``run.particles`` estimate (for particles LIGGGHTS inserts), else 0 (unknown)."""
    if not template.packing:
        estimate = run_value(template, "particles", spec, p)
        return 0 if estimate is None or not math.isfinite(estimate) else max(0, round(estimate))
    return run_count(template, spec, p)


def plan_run(
    spec: CampaignSpec,
    template: Template,
    rule_name: str,
    h: float,
    seed: int,
    point: dict[str, Any] | None = None,
) -> RunPlan:
    """Scale the template's parameters for one (rule, h, seed) and derive the run's numbers."""
    rule = get_rule(rule_name)
    mode = Mode(spec.mode)
    base = base_values(spec, template)
    params = scale_parameters(
        {name: template.declarations[name] for name in base},
        base,
        rule,
        h,
        mode,
        template=template.name,
    )
    statepoint = {  # no rule: a rule reaches the run only through ``params``
        "template": template.name,
        "template_hash": template.content_hash,
        "mode": mode.value,
        "factor": float(h),
        "seed": int(seed),
        "campaign_seed": int(spec.campaign_seed),
        "parameters": params,
    }
    if point:  # only a swept campaign's runs carry it: unswept run ids stay as they were
        statepoint["point"] = dict(point)
    dt = run_value(template, "timestep", spec, params)
    assert dt is not None  # the template loader requires run.timestep
    steps = step_plan(template, params, spec)
    inertial = run_value(template, "inertial_number", spec, params)
    planned = run_value(template, "planned_steps", spec, {**params, **steps})
    return RunPlan(
        run_id=run_id_of(statepoint),
        rule=rule.name,
        mode=mode.value,
        factor=float(h),
        seed=int(seed),
        liggghts_seed=liggghts_seed(spec.campaign_seed, seed),
        packing_seed=derived_seed(spec.campaign_seed, seed, "packing"),
        n_particles=_expected_particles(template, spec, params),
        timestep=dt,
        steps=steps,
        inertial_number=math.nan if inertial is None else inertial,
        planned_steps=int(planned) if planned is not None else max(steps.values(), default=0),
        point=dict(point or {}),
        spec=spec,
        parameters=params,
        statepoint=statepoint,
    )


def expand(spec: CampaignSpec) -> list[RunPlan]:
    """Every (sweep point, rule, scale factor, seed) of the campaign, in that order as in
    the spec; rows of different rules with the same parameters share their run id (and
    list each other's rules in :attr:`RunPlan.rules`)."""
    template = template_of(spec)
    counts = getattr(spec, "_seed_counts", None) or {}
    plans = [
        plan_run(point_spec, template, rule, h, seed, point)
        for point, point_spec in spec.points()
        for rule in spec.rule
        for h in spec.scale_factors
        for seed in seeds_of(spec, counts.get(seed_key(rule, point, h)))
    ]
    rules: dict[str, list[str]] = {}
    for plan in plans:
        rules.setdefault(plan.run_id, []).append(plan.rule)
    return [
        replace(plan, rules=(plan.rule, *(r for r in rules[plan.run_id] if r != plan.rule)))
        for plan in plans
    ]


def unique_runs(plans: list[RunPlan]) -> list[RunPlan]:
    """One plan per run id, the first of the matrix: what is rendered and run."""
    seen: set[str] = set()
    out = []
    for plan in plans:
        if plan.run_id not in seen:
            seen.add(plan.run_id)
            out.append(plan)
    return out


def seed_key(rule: str, point: dict[str, Any], h: float) -> str:
    """The key of one (rule, sweep point, h) in an adaptive seed plan."""
    return f"{rule}|{json.dumps(point, sort_keys=True)}|{float(h)!r}"


def seeds_of(spec: CampaignSpec, count: int | None) -> list[int]:
    """The first ``count`` seeds of the campaign's sequence: its own seeds, then the next
    integers after the largest; every h takes a prefix, so seeds stay shared across h."""
    own = list(spec.seeds)
    if count is None or count <= len(own):
        return own if count is None else own[:count]
    extra = range(max(own) + 1, max(own) + 1 + count - len(own))
    return own + list(extra)
