"""The verification as a whole: the exact-scaled campaign, run, compared, recorded."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path

# check_numerics: the render-time check, run per factor so that one bad h fails alone
from cgscale.deck.render import campaign_dir, check_numerics, write_atomic
from cgscale.dispatch.local import CampaignResult, Event, LocalCampaign
from cgscale.errors import CgscaleError, SpecError
from cgscale.expand import expand, template_of
from cgscale.scaling.engine import Mode
from cgscale.spec.models import CampaignSpec
from cgscale.verify.analysis import VerifyRun, analyse
from cgscale.verify.errors import (
    DEFAULT_TOLERANCE,
    HORIZON_STEPS,
    RESULT_FILE,
    SUFFIX,
    THERMO_TOLERANCE,
    VerifyError,
    VerifyInputError,
    is_reference,
)
from cgscale.verify.results import VerifyResult


def parse_factors(text: str) -> list[float]:
    """``"2,3.5"`` -> ``[2.0, 3.5]``; one line naming ``--factors`` for anything else."""
    values: list[float] = []
    for item in text.split(","):
        try:
            value = float(item.strip())
        except ValueError:
            raise VerifyInputError(
                "scale factors", f"{item.strip()!r} is not a number (e.g. 2,3)"
            ) from None
        values.append(value)
    return check_factors(values)


def check_factors(values: Sequence[float]) -> list[float]:
    if not values:
        raise VerifyInputError("scale factors", "give at least one scale factor")
    for h in values:
        if not math.isfinite(h) or h <= 0:
            raise VerifyInputError("scale factors", f"must be finite and > 0, got {h:g}")
    return [float(h) for h in values]


def check_tolerance(tolerance: float) -> float:
    if not math.isfinite(tolerance) or tolerance <= 0:
        raise VerifyInputError("tolerance", f"must be finite and > 0, got {tolerance}")
    return float(tolerance)


def verification_spec(
    spec: CampaignSpec, factors: Sequence[float] | None = None
) -> tuple[CampaignSpec, list[str]]:
    """The campaign in mode exact at ``[1, *factors]`` under ``<campaign>-verify``; notes."""
    notes: list[str] = []
    template = template_of(spec)
    if not template.thermo:
        raise VerifyError(
            str(template.path / "template.yaml"),
            "declares no thermo columns (thermo:), so nothing can be compared",
        )
    if not template.verify.get("measure") or template.verify["measure"] not in template.measures:
        raise VerifyError(
            str(template.path / "template.yaml"),
            f"verify.measure must name one of its measures: {', '.join(template.measures)}",
        )
    chosen = check_factors(list(factors)) if factors is not None else list(spec.scale_factors)
    others = sorted({h for h in chosen if not is_reference(h)})
    if spec.mode is not Mode.EXACT:
        notes.append(
            f"campaign mode {spec.mode.value} replaced by exact: verify scales the whole "
            "system by h (domain, particles, loading), the exact-scaled twin"
        )
    if not others:
        problem = "verify needs a scale factor other than 1 (the reference)"
        if factors is not None:
            raise VerifyInputError("scale factors", problem)
        raise SpecError(f"campaign {spec.campaign}", "scale_factors", problem)
    updated = spec.model_copy(
        update={
            "campaign": spec.campaign + SUFFIX,
            "mode": Mode.EXACT,
            "scale_factors": [1.0, *others],
        }
    )
    return updated, notes


def unrenderable(spec: CampaignSpec) -> dict[tuple[str, float], str]:
    """(rule, h) whose decks cannot be rendered (a numerics check), with the reason."""
    template = template_of(spec)
    bad: dict[tuple[str, float], str] = {}
    for plan in expand(spec):
        key = (plan.rule, plan.factor)
        if key in bad:
            continue
        try:
            check_numerics(plan, template, spec)
        except CgscaleError as exc:
            bad[key] = " ".join(str(exc).split())
    return bad


class Verification:
    """One ``cgscale verify``: run the exact-scaled campaign, compare, record ``verify.json``."""

    def __init__(
        self,
        spec: CampaignSpec,
        out: Path,
        *,
        factors: Sequence[float] | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
        thermo_tolerance: float = THERMO_TOLERANCE,
        horizon_steps: int = HORIZON_STEPS,
        workers: int | None = None,
        liggghts: str = "liggghts",
        on_event: Callable[[Event], None] | None = None,
    ) -> None:
        self.tolerance = check_tolerance(tolerance)
        if horizon_steps < 1:
            raise VerifyInputError("horizon", f"must be >= 1 step, got {horizon_steps}")
        self.horizon_steps = horizon_steps
        if workers is not None and workers < 1:
            raise VerifyInputError("workers", f"must be >= 1, got {workers}")
        self.thermo_tolerance = thermo_tolerance
        self.spec, self.notes = verification_spec(spec, factors)
        self.root = campaign_dir(out, self.spec)
        """The verify campaign's directory, ``OUT/<campaign>-verify``."""
        self.out = out
        self.workers = workers
        self.liggghts = liggghts
        self.on_event = on_event
        self._runner: LocalCampaign | None = None
        self._stopped = False

    def stop(self) -> None:
        self._stopped = True
        if self._runner is not None:
            self._runner.stop()

    def run(self) -> tuple[VerifyResult, CampaignResult | None]:
        rules = list(self.spec.rule)
        skipped = unrenderable(self.spec)
        notes = list(self.notes)
        for (rule, h), why in sorted(skipped.items()):
            notes.append(f"rule {rule} at h = {h:g} cannot be rendered: {why}")
        # one campaign for every rule: a factor some rule cannot render is run for none
        dropped: dict[tuple[str, float], str] = {}
        for h in self.spec.scale_factors:
            culprits = [r for r in rules if (r, h) in skipped]
            for rule in rules if culprits else ():
                dropped[(rule, h)] = skipped.get(
                    (rule, h), f"h = {h:g} dropped: rule {culprits[0]} cannot be rendered at it"
                )
        runnable = [h for h in self.spec.scale_factors if (rules[0], h) not in dropped]
        root = campaign_dir(self.out, self.spec)
        result: CampaignResult | None = None
        runs: dict[tuple[str, float, int], VerifyRun] = {}
        if any(is_reference(h) for h in runnable) and len(runnable) > 1 and not self._stopped:
            spec = self.spec.model_copy(update={"scale_factors": runnable})
            self._runner = LocalCampaign(
                spec,
                self.out,
                workers=self.workers,
                liggghts=self.liggghts,
                on_event=self.on_event,
            )
            result = self._runner.run()
            for r in result.results:
                plan = r.run.plan
                runs[(plan.rule, plan.factor, plan.seed)] = VerifyRun(
                    plan.run_id, r.status, " ".join((r.reason or "").split()), r.run.run_dir
                )
        verdict = analyse(
            self.spec,
            root,
            runs,
            tolerance=self.tolerance,
            thermo_tolerance=self.thermo_tolerance,
            horizon_steps=self.horizon_steps,
            skipped=dropped,
            notes=notes,
            interrupted=bool(result and result.interrupted) or self._stopped,
            wall_s=result.wall_s if result else 0.0,
        )
        root.mkdir(parents=True, exist_ok=True)
        write_atomic(root / RESULT_FILE, json.dumps(verdict.to_json(), indent=2) + "\n")
        return verdict, result
