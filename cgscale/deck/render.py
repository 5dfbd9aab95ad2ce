"""Render runs: packing, deck, walls and data file into ``DIR/<campaign>/runs/<run_id>/``.

Every ``*.j2`` file of the template folder not starting with ``_`` is rendered with
Jinja (StrictUndefined) to the run directory under its name without ``.j2``. A name in
``{% include %}`` or ``{% extends %}`` is looked up in the template's folder, then in the
folders it extends, nearest first; ``<ancestor>/<file>`` names an ancestor's file (a deck
that extends the ancestor's deck of its own name). The context is:

- ``p``: the run's scaled parameters, exactly the ones ``template.yaml`` declares;
- ``steps``: step counts from the scaled durations and time step;
- ``run``: run id, rule, mode, factor, seeds;
- ``particles``: the records of the template's packing (``packing.generate``), one per
  particle, with the fields its :meth:`~cgscale.packing.Packing.columns` name
  (``{% for q in particles %}{{ q.x }}``); empty without a packing;
- ``plate(origin, along, across, length, width)``: triangles of a rectangular wall.

A run directory holding a ``DONE.json`` is never written to again.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cgscale import __version__
from cgscale.deck.hooks import run_packing, summary_record
from cgscale.deck.parameters import base_values, failed_render_check, parameter_scope
from cgscale.deck.templates import Template
from cgscale.errors import TemplateError
from cgscale.expand import RunPlan, expand, template_of, unique_runs
from cgscale.fileio import batched_sync, write_text_atomic
from cgscale.layout import RUNS_DIR, RunDir, run_path, write_index, write_statepoint
from cgscale.scaling.engine import Mode
from cgscale.scaling.rules import get_rule
from cgscale.seeds import liggghts_seed
from cgscale.spec.models import CampaignSpec

if TYPE_CHECKING:
    import jinja2

    from cgscale.packing import Packing

#: Wall plates are split into segments no longer than this many times their depth,
#: keeping triangle angles far from LIGGGHTS's 0.5 degree warning.
PLATE_MAX_ASPECT = 5.0


def plate(
    origin: list[float], along: list[float], across: list[float], length: float, width: float
) -> list[tuple[list[float], list[list[float]]]]:
    """Triangles ``(normal, corners)`` of the rectangle origin + s along + w across."""
    n_seg = max(1, math.ceil(length / (PLATE_MAX_ASPECT * width)))
    normal = [
        along[1] * across[2] - along[2] * across[1],
        along[2] * across[0] - along[0] * across[2],
        along[0] * across[1] - along[1] * across[0],
    ]
    triangles = []
    for k in range(n_seg):
        s0, s1 = length * k / n_seg, length * (k + 1) / n_seg
        a = [origin[i] + s0 * along[i] for i in range(3)]
        b = [origin[i] + s1 * along[i] for i in range(3)]
        c = [b[i] + width * across[i] for i in range(3)]
        d = [a[i] + width * across[i] for i in range(3)]
        triangles += [(normal, [a, b, c]), (normal, [a, c, d])]
    return triangles


def environment(template: Template) -> jinja2.Environment:
    """The one Jinja environment of the template's folders: strict, no autoescape, globals
    registered here. One per folder chain and process, so that each ``.j2`` file is compiled
    once, not once per run (Jinja recompiles a file that changed on disk: it checks)."""
    return _environment(tuple(str(f) for f in (template.path, *template.chain)))


@functools.lru_cache(maxsize=16)
def _environment(folders: tuple[str, ...]) -> jinja2.Environment:
    import jinja2

    # a file by its name: the template's folder first, then what it extends, nearest first;
    # "<ancestor>/<file>": that ancestor's (the nearest of the name), which a file of the same
    # name in a nearer folder would otherwise hide
    ancestors: dict[str, jinja2.BaseLoader] = {}
    for folder in folders[1:]:
        ancestors.setdefault(Path(folder).name, jinja2.FileSystemLoader(folder))
    env = jinja2.Environment(
        loader=jinja2.ChoiceLoader(
            [jinja2.FileSystemLoader(list(folders)), jinja2.PrefixLoader(ancestors)]
        ),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.globals["plate"] = plate
    return env


def make_packing(spec: CampaignSpec, plan: RunPlan) -> Packing | None:
    """The run's packing, by the template's ``packing.generate`` hook (None for a template
    without one). In mode exact: the h = 1 packing with every length times lambda_L."""
    spec = plan.spec or spec  # the campaign of the run's sweep point
    template = template_of(spec)
    if not template.packing:
        return None
    if plan.mode == Mode.EXACT.value:
        one = run_packing(template, spec, base_values(spec, template), plan.packing_seed)
        return one.scaled(get_rule(plan.rule).factor("length", plan.factor))
    return run_packing(template, spec, dict(plan.parameters), plan.packing_seed)


def check_numerics(plan: RunPlan, template: Template, spec: CampaignSpec) -> None:
    """The template's ``render_checks`` on the run's scaled parameters."""
    problem = failed_render_check(template, spec, plan.parameters)
    if problem is not None:
        raise TemplateError(template.name, f"run {plan.run_id}: {problem}")


def render_context(
    plan: RunPlan, packing: Packing | None, template: Template, spec: CampaignSpec
) -> dict[str, Any]:
    return {
        "p": dict(plan.parameters),
        "steps": dict(plan.steps),
        "keys": parameter_scope(spec, template, {})["keys"],
        "run": {
            "run_id": plan.run_id,
            "rule": plan.rule,
            "mode": plan.mode,
            "factor": plan.factor,
            "seed": plan.seed,
            "liggghts_seed": plan.liggghts_seed,
            "packing_seed": plan.packing_seed,
            # one prime per purpose, for decks that need several distinct LIGGGHTS seeds
            # (insert/pack, its particle distribution and templates must differ)
            "prime_seed": functools.partial(liggghts_seed, spec.campaign_seed, plan.seed),
        },
        "particles": packing.records() if packing is not None else [],
    }


def render_files(template: Template, context: dict[str, Any]) -> dict[str, str]:
    """Every rendered file's name and text; an unset or undeclared variable is an error."""
    import jinja2

    env = environment(template)
    out: dict[str, str] = {}
    for source in sorted(template.path.glob("*.j2")):
        if source.name.startswith("_"):
            continue
        try:
            out[source.name.removesuffix(".j2")] = env.get_template(source.name).render(context)
        except jinja2.UndefinedError as exc:
            raise TemplateError(
                template.name,
                f"{source.name}: {exc} (every deck parameter must be declared in template.yaml)",
            ) from None
        except jinja2.TemplateError as exc:
            where = f"{source.name}:{getattr(exc, 'lineno', '?')}"
            raise TemplateError(template.name, f"{where}: {exc}") from None
    return out


def preparation_key_of_plan(spec: CampaignSpec, plan: RunPlan) -> str | None:
    """The preparation key a run would have once rendered (rendered in memory, nothing
    written); None for a template without a preparation."""
    from cgscale.dispatch.prepared import PrepareSpec, preparation_key_of_texts

    spec = plan.spec or spec
    template = template_of(spec)
    if template.prepare is None:
        return None
    prepare = PrepareSpec.from_json(template.prepare, template.path / "template.yaml")
    assert prepare is not None
    texts = render_files(template, render_context(plan, make_packing(spec, plan), template, spec))
    return preparation_key_of_texts(prepare, texts)


def write_atomic(path: Path, text: str) -> None:
    """Write through a temporary file in the same directory, then rename."""
    write_text_atomic(path, text)


def statepoint_record(
    spec: CampaignSpec,
    plan: RunPlan,
    template: Template,
    packing: Packing | None,
    inputs: list[str],
) -> dict[str, Any]:
    """What ``statepoint.json`` holds: the hashed identity and everything derived from it."""
    return {
        "run_id": plan.run_id,
        "campaign": spec.campaign,
        "cgscale_version": __version__,
        "deck": template.deck,
        "completion": dict(template.completion),
        "prepare": template.prepare,
        "inputs": sorted([*inputs, RunDir.STATEPOINT]),
        "outputs": list(template.outputs),
        "statepoint": plan.statepoint,
        **{k: v for k, v in plan.to_json().items() if k != "run_id"},
        "expected_particles": plan.n_particles,
        "n_particles": packing.n_particles if packing is not None else plan.n_particles,
        "quasi_static": plan.quasi_static,
        "packing": None if packing is None else summary_record(packing),
        "template_path": str(template.path),
        "template_source": template.source,
        # how the run is analysed, so that its directory needs no template to be reported
        **template.analysis_record(),
        "state": resolved_state(template, spec, plan.parameters),
        "force_measures": template.force_measures,
        # defaults for `cgscale run-one`; not part of the run's identity
        "execution": {
            "timeout_s": spec.execution.timeout,
            "mpi_ranks": spec.execution.mpi_ranks,
            **(
                {"prepared_cache": str(prepared_cache_dir(spec))}
                if spec.execution.prepared_cache
                else {}
            ),
        },
    }


def prepared_cache_dir(spec: CampaignSpec) -> Path | None:
    """``execution.prepared_cache`` as an absolute path (relative to the campaign file)."""
    if not spec.execution.prepared_cache:
        return None
    path = Path(spec.execution.prepared_cache).expanduser()
    if not path.is_absolute():
        path = Path(spec._base_dir or ".") / path
    return path.resolve()


def resolved_state(
    template: Template, spec: CampaignSpec, params: dict[str, float]
) -> dict[str, Any]:
    """The template's ``state:`` with its ``basis`` expression evaluated for this run."""
    from cgscale.deck.expressions import ExpressionError, evaluate

    state = dict(template.state)
    if "basis" in state:
        try:
            state["basis"] = str(evaluate(state["basis"], parameter_scope(spec, template, params)))
        except ExpressionError as exc:
            raise TemplateError(template.name, f"state.basis: {state['basis']!r}: {exc}") from None
    return state


@dataclass(frozen=True)
class Rendered:
    plan: RunPlan
    run_dir: Path
    written: bool
    """False when the run directory already held a DONE.json and was left alone."""


def render_run(spec: CampaignSpec, plan: RunPlan, run_dir: Path) -> Rendered:
    """Render one run into ``run_dir`` (created); a finished run is left untouched."""
    if (run_dir / RunDir.DONE).exists():
        return Rendered(plan, run_dir, written=False)
    spec = plan.spec or spec  # the campaign of the run's sweep point
    template = template_of(spec)
    check_numerics(plan, template, spec)
    packing = make_packing(spec, plan)
    files = render_files(template, render_context(plan, packing, template, spec))
    run_dir.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        write_atomic(run_dir / name, text)
    record = statepoint_record(spec, plan, template, packing, list(files))
    write_statepoint(run_dir, record)
    return Rendered(plan, run_dir, written=True)


def campaign_dir(out: Path, spec: CampaignSpec) -> Path:
    return out / spec.campaign


def render_campaign(spec: CampaignSpec, out: Path) -> list[Rendered]:
    """Render every run of the campaign under ``out/<campaign>/runs/``, once per run id
    (rules that give a run the same parameters share it); ``campaign.json`` keeps a row
    per rule."""
    root = campaign_dir(out, spec)
    (root / RUNS_DIR).mkdir(parents=True, exist_ok=True)
    plans = expand(spec)
    with batched_sync():  # every file written here fsynced at once, before any run starts
        rendered = [
            render_run(spec, plan, run_path(root, plan.run_id)) for plan in unique_runs(plans)
        ]
        index = {
            "campaign": spec.campaign,
            "cgscale_version": __version__,
            "spec": spec.model_dump(mode="json"),
            "runs": [plan.to_json() for plan in plans],
        }
        write_index(root, index)
    return rendered
