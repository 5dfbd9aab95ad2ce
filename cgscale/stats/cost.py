"""What coarse graining saves: ``cost.csv`` per rule and h, measured and in theory.

**Measured**, over every run with a ``DONE.json`` (the cost of a run does not depend on
whether its outputs can be analysed): the mean wall time of a run (``DONE.json`` ``wall_s``),
the mean particle count (``statepoint.json`` ``n_particles``, the packing's), the mean number
of steps LIGGGHTS ran (``DONE.json`` ``steps``: growth, the consolidation it needed and the
loading) and the mean particle-steps (particles x steps of each run). Each is divided by the
same mean of the rule's h = 1 runs: ``particles_ratio``, ``steps_ratio``,
``particle_steps_ratio`` and ``wall_ratio``; ``speedup`` = wall(h = 1) / wall(h).

**Theory**, from the scaling engine, not a hard-coded power of h. The cost of a time-driven
DEM run is (particles) x (steps):

- particles ~ (domain length / particle length)^D, D the dimensions the particles fill (2
  for a monolayer; 3 for a volume: the template's ``run.dimension``, else a 3D state cell),
  with the factor of a ``system`` length for the domain and of a ``particle`` length for
  the particles under the campaign's mode (``coarse_grain`` keeps the domain: h^-D when
  lengths scale by h; ``exact`` scales it too: h^0);
- steps ~ duration / time step, a ``system`` time over the ``particle`` quantity
  ``time_step`` (``coarse_grain``: h^-1 under ``exact``, h^(-3/2) under ``sakai_cgm``, h^0
  under ``spa``).

So ``cost_ratio_theory`` = h^(particles exponent + steps exponent) (h^-3 for ``exact`` in
mode ``coarse_grain`` in 2D, h^-4 in 3D), ``speedup_theory`` its inverse; the exponents are
exact fractions (``cost_law`` writes them as text). Wall time also pays for start-up, I/O
and neighbour lists, so the measured speedup of small runs falls short of the theory.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import pandas as pd

from cgscale.scaling.engine import Level, Mode, ParameterDecl
from cgscale.scaling.rules import get_rule
from cgscale.stats.campaign import RunEntry, is_reference
from cgscale.stats.markdown import number_or_dash, table

COST_COLUMNS = (
    "rule",
    "h",
    "mode",
    "n_runs",
    "mean_wall_s",
    "sd_wall_s",
    "mean_particles",
    "mean_steps",
    "mean_particle_steps",
    "particles_exponent",
    "steps_exponent",
    "cost_law",
    "particles_ratio_theory",
    "steps_ratio_theory",
    "cost_ratio_theory",
    "speedup_theory",
    "particles_ratio",
    "steps_ratio",
    "particle_steps_ratio",
    "wall_ratio",
    "speedup",
)
COST_READING = (
    "Measured: means over the runs with a DONE.json (wall_s and steps from DONE.json, "
    "n_particles from statepoint.json), divided by the same means at h = 1 of the rule; "
    "speedup = wall(h = 1) / wall(h). Theory from the scaling engine: particles ~ (system "
    "length / particle length)^D (D the template's run.dimension, 2 unless it says 3), steps ~ "
    "system time / particle time_step, each factor under "
    "the campaign's mode; cost_ratio_theory = particles x steps relative to h = 1."
)

#: The four factors the cost depends on, as the engine sees them (quantity and level).
_DOMAIN = ParameterDecl("domain_length", Level.SYSTEM, quantity="length")
_PARTICLE = ParameterDecl("particle_length", Level.PARTICLE, quantity="length")
_DURATION = ParameterDecl("duration", Level.SYSTEM, quantity="time")
_TIME_STEP = ParameterDecl("time_step", Level.PARTICLE, quantity="time_step")


def _power(h: float, exponent: Fraction) -> float:
    if exponent.denominator == 1:
        return float(h) ** int(exponent)
    return math.pow(float(h), float(exponent))


def cost_exponents(rule: str, mode: str, dimension: int = 2) -> tuple[Fraction, Fraction]:
    """Exponents of h of the particle count (particles filling ``dimension`` dimensions) and
    of the step count, from the engine."""
    r, m = get_rule(rule), Mode(mode)
    particles = dimension * (_DOMAIN.exponent(r, m) - _PARTICLE.exponent(r, m))
    steps = _DURATION.exponent(r, m) - _TIME_STEP.exponent(r, m)
    return particles, steps


def cost_ratio(rule: str, mode: str, h: float, dimension: int = 2) -> float:
    """Theoretical (particles x steps)(h) / (particles x steps)(1)."""
    particles, steps = cost_exponents(rule, mode, dimension)
    return _power(h, particles + steps)


def power_text(exponent: Fraction) -> str:
    return "1" if exponent == 0 else ("h" if exponent == 1 else f"h^{exponent}")


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def _ratio(value: float, reference: float) -> float:
    if not (math.isfinite(value) and math.isfinite(reference)) or reference == 0:
        return math.nan
    return value / reference


def cost_table(
    entries: list[RunEntry],
    *,
    mode: str,
    rules: tuple[str, ...],
    scale_factors: tuple[float, ...],
    dimension: int = 2,
) -> pd.DataFrame:
    """Per rule and h: measured means and ratios to h = 1, and the engine's theory.

    ``entries`` are the runs as :func:`~cgscale.stats.campaign.discover_runs` found them
    (status ``done`` = a ``DONE.json``); every (rule, h) of the campaign gets a row, with
    ``n_runs`` 0 and empty means where no run finished.
    """
    done = [e for e in entries if e.status == "done"]
    pairs = {(r, float(h)) for r in rules for h in scale_factors}
    pairs |= {(e.rule, e.h) for e in entries}
    measured: dict[tuple[str, float], dict[str, float]] = {}
    for rule, h in sorted(pairs):
        runs = [e for e in done if e.rule == rule and e.h == h]
        walls = [e.wall_s for e in runs if e.wall_s is not None]
        parts = [float(e.n_particles) for e in runs if e.n_particles is not None]
        steps = [float(e.steps) for e in runs if e.steps is not None]
        work = [
            float(e.n_particles) * float(e.steps)
            for e in runs
            if e.n_particles is not None and e.steps is not None
        ]
        measured[(rule, h)] = {
            "n_runs": len(runs),
            "mean_wall_s": _mean(walls),
            "sd_wall_s": float(np.std(walls, ddof=1)) if len(walls) > 1 else math.nan,
            "mean_particles": _mean(parts),
            "mean_steps": _mean(steps),
            "mean_particle_steps": _mean(work),
        }
    rows: list[dict[str, Any]] = []
    for rule, h in sorted(pairs):
        m = measured[(rule, h)]
        ref_h = [k for k in measured if k[0] == rule and is_reference(k[1])]
        ref = measured[ref_h[0]] if ref_h else dict.fromkeys(m, math.nan)
        p_exp, s_exp = cost_exponents(rule, mode, dimension)
        cost = _power(h, p_exp + s_exp)
        rows.append(
            {
                "rule": rule,
                "h": h,
                "mode": mode,
                **m,
                "particles_exponent": str(p_exp),
                "steps_exponent": str(s_exp),
                "cost_law": power_text(p_exp + s_exp),
                "particles_ratio_theory": _power(h, p_exp),
                "steps_ratio_theory": _power(h, s_exp),
                "cost_ratio_theory": cost,
                "speedup_theory": 1.0 / cost,
                "particles_ratio": _ratio(m["mean_particles"], ref["mean_particles"]),
                "steps_ratio": _ratio(m["mean_steps"], ref["mean_steps"]),
                "particle_steps_ratio": _ratio(
                    m["mean_particle_steps"], ref["mean_particle_steps"]
                ),
                "wall_ratio": _ratio(m["mean_wall_s"], ref["mean_wall_s"]),
                "speedup": _ratio(ref["mean_wall_s"], m["mean_wall_s"]),
            }
        )
    frame = pd.DataFrame(rows, columns=list(COST_COLUMNS))
    frame["n_runs"] = frame["n_runs"].astype("int64")
    return frame


_fmt = number_or_dash


def cost_markdown(
    cost: pd.DataFrame, planned: dict[tuple[str, float], int], dimension: int = 2
) -> str:
    """``cost.md``: one row per rule and h, measured beside the engine's theory."""
    mode = str(cost["mode"].iloc[0]) if len(cost) else "-"
    lines = [
        "# Cost of coarse graining per rule and scale factor",
        "",
        f"Mode {mode}. Measured: means over the finished runs (wall time and steps from "
        "DONE.json, particles from statepoint.json), ratios to h = 1 of the same rule. "
        f"Theory from the scaling engine: particles ~ (domain / particle length)^{dimension}, "
        "steps ~ duration / time step.",
        "",
    ]
    head = [
        "rule",
        "h",
        "runs",
        "wall per run (s)",
        "particles",
        "steps",
        "cost law",
        "cost ratio (theory)",
        "particle-steps ratio",
        "wall ratio",
        "speedup (theory)",
        "speedup (measured)",
    ]
    rows = []
    for r in cost.to_dict("records"):
        runs = f"{r['n_runs']} of {planned.get((r['rule'], r['h']), r['n_runs'])}"
        cells = [
            r["rule"],
            f"{r['h']:g}",
            runs,
            _fmt(r["mean_wall_s"], ".3g"),
            _fmt(r["mean_particles"], ".1f"),
            _fmt(r["mean_steps"], ".0f"),
            r["cost_law"],
            _fmt(r["cost_ratio_theory"], ".4g"),
            _fmt(r["particle_steps_ratio"], ".4g"),
            _fmt(r["wall_ratio"], ".4g"),
            _fmt(r["speedup_theory"], ".4g"),
            _fmt(r["speedup"], ".4g"),
        ]
        rows.append(cells)
    lines += table(head, rows)
    lines += [
        "",
        "Wall time also pays for start-up, file output and neighbour lists, which do not "
        "shrink with the particle-steps: small runs speed up less than the theory says.",
    ]
    return "\n".join(lines) + "\n"
