"""Sweeps over any campaign key: ``sweep:`` in a campaign file.

Two forms::

    sweep:                                  # a mapping: the Cartesian product
      material.friction: [0.3, 0.5]
      sample.width: [3 m, 6 m]

    sweep:                                  # a list of mappings: explicit points
      - {sample.width: 3 m, sample.height: 6 m}
      - {sample.width: 6 m, sample.height: 12 m}

Each point is its own study: the campaign with the point's values put in, validated like
the campaign itself, with its own h = 1 reference. Keys are dotted campaign keys; the keys
that make the run matrix or name the campaign cannot be swept (:data:`NOT_SWEPT`).
"""

from __future__ import annotations

import copy
import itertools
from typing import Any

#: Keys that define the run matrix or the campaign itself, not its physics.
NOT_SWEPT = frozenset(
    {"campaign", "template", "mode", "rule", "scale_factors", "seeds", "campaign_seed", "sweep"}
)
#: The most points a sweep may have.
MAX_POINTS = 1_000


class SweepError(Exception):
    """A malformed sweep: the key path inside ``sweep`` and the problem."""

    def __init__(self, loc: tuple[str | int, ...], problem: str) -> None:
        super().__init__(loc, problem)
        self.loc = loc
        self.problem = problem


def _key(name: object, loc: tuple[str | int, ...]) -> str:
    if not isinstance(name, str) or not name or any(not p for p in name.split(".")):
        raise SweepError(loc, f"{name!r} is not a dotted campaign key (e.g. material.friction)")
    head = name.split(".")[0]
    if head in NOT_SWEPT or head == "execution":
        raise SweepError(
            loc,
            f"{name!r} cannot be swept: it makes the run matrix or names the campaign "
            "(sweep physics, sample or analysis keys)",
        )
    return name


def points_of(sweep: object) -> list[dict[str, Any]]:
    """The points of a sweep, in order; raises :class:`SweepError` for a malformed one."""
    if sweep is None:
        return []
    if isinstance(sweep, dict):
        if not sweep:
            raise SweepError((), "an empty mapping; give dotted keys with lists of values")
        keys, values = [], []
        for name, options in sweep.items():
            keys.append(_key(name, (str(name),)))
            if not isinstance(options, list) or not options:
                raise SweepError((str(name),), "expected a non-empty list of values")
            values.append(options)
        count = 1
        for options in values:
            count *= len(options)
        if count > MAX_POINTS:
            raise SweepError((), f"{count:,} points: at most {MAX_POINTS:,}")
        points = [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]
    elif isinstance(sweep, list):
        if not sweep:
            raise SweepError((), "an empty list; give mappings of dotted keys to values")
        if len(sweep) > MAX_POINTS:
            raise SweepError((), f"{len(sweep):,} points: at most {MAX_POINTS:,}")
        points = []
        for index, point in enumerate(sweep):
            if not isinstance(point, dict) or not point:
                raise SweepError((index,), "expected a mapping of dotted keys to values")
            points.append({_key(k, (index, str(k))): v for k, v in point.items()})
    else:
        raise SweepError((), "expected a mapping of keys to lists, or a list of mappings")
    seen: dict[str, int] = {}
    for index, point in enumerate(points):
        label = repr(sorted(point.items(), key=lambda kv: kv[0]))
        if label in seen:
            raise SweepError((index,), f"the same point twice (also point {seen[label]})")
        seen[label] = index
    return points


def apply(raw: dict[str, Any], point: dict[str, Any]) -> dict[str, Any]:
    """A copy of the raw campaign with the point's values set (sections made as needed)."""
    out = copy.deepcopy({k: v for k, v in raw.items() if k != "sweep"})
    for dotted, value in point.items():
        node = out
        *parents, last = dotted.split(".")
        for part in parents:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise SweepError((dotted,), f"{part!r} is not a section")
            node = child
        node[last] = copy.deepcopy(value)
    return out


def label(point: dict[str, Any]) -> str:
    """A folder name for a point: ``material.friction=0.3,sample.width=6 m`` made safe."""
    if not point:
        return "all"
    text = ",".join(f"{k}={v}" for k, v in point.items())
    return "".join(c if c.isalnum() or c in ".=,-_" else "_" for c in text)
