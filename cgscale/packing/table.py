"""The particle table a template's ``packing.generate`` hook returns (numpy, on first use).

:class:`Packing` knows no shape and no dimension: ``positions`` is an ``(n, dim)`` array whose
columns are named by ``axes``, ``radius`` the particles' radii, ``box`` the lengths of the
domain by name. cgscale scales it (mode ``exact``: every length times lambda_L), hands the
deck its :meth:`Packing.records`, records its :meth:`Packing.summary` and
:meth:`Packing.extent` in ``statepoint.json`` and writes it with :meth:`Packing.to_text`. A
template subclasses it for what its particles are (its volumes, a porosity, an initial
size, its own file format), as the built-in biaxial templates' ``DiscPacking`` does.
"""

from __future__ import annotations

import dataclasses
import math
from collections import namedtuple
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Self

import numpy as np

#: the default names of a packing's position columns, by its dimension
AXES = ("x", "y", "z")


def readonly(a: Any, ndim: int = 1) -> np.ndarray:
    """A float64 copy of ``a`` that cannot be written to (``ndim`` 1: flattened)."""
    arr = np.array(a, dtype=np.float64, copy=True)
    if ndim == 1:
        arr = arr.reshape(-1)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False, kw_only=True)
class Packing:
    """The particles of one run, in any dimension.

    Attributes
    ----------
    positions : numpy.ndarray
        ``(n, dim)`` centres (float64, read-only), ``dim`` 1 to 3.
    radius : numpy.ndarray
        ``(n,)`` radii (the particles' size in the tested state).
    seed : int
        The seed the hook drew the packing with.
    box : mapping of str to float
        The domain's lengths by name (``width``, ``height``, ...), scaled with the packing.
    axes : tuple of str
        Names of the position columns; default ``x``, ``y``, ``z`` up to ``dim``.
    """

    positions: np.ndarray
    radius: np.ndarray
    seed: int
    box: Mapping[str, float] = field(default_factory=dict)
    axes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        positions = readonly(self.positions, ndim=2)
        radius = readonly(self.radius)
        if positions.ndim != 2 or not 1 <= positions.shape[1] <= 3:
            raise ValueError(
                f"positions must be an (n, dim) array, dim 1 to 3, not {positions.shape}"
            )
        if positions.shape[0] != radius.size:
            raise ValueError(
                f"{positions.shape[0]} positions but {radius.size} radii: one of each per particle"
            )
        axes = tuple(self.axes) or AXES[: positions.shape[1]]
        if len(axes) != positions.shape[1] or len(set(axes)) != len(axes):
            raise ValueError(f"axes {axes} must name each of the {positions.shape[1]} columns once")
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "box", {str(k): float(v) for k, v in dict(self.box).items()})

    @property
    def n_particles(self) -> int:
        return int(self.radius.size)

    @property
    def dim(self) -> int:
        return int(self.positions.shape[1])

    @property
    def rmin(self) -> float:
        return float(self.radius.min())

    @property
    def rmax(self) -> float:
        return float(self.radius.max())

    @property
    def mean_radius(self) -> float:
        return float(self.radius.mean())

    def axis(self, name: str) -> np.ndarray:
        """The position column ``name`` (``x``)."""
        return self.positions[:, self.axes.index(name)]

    def scaled(self, h: float) -> Self:
        """The packing with every length (positions, radii, box) times ``h``; order, count
        and every other field kept (a subclass's too). For ``h`` a power of two the result
        is bit-exactly ``h`` times the original."""
        if not h > 0.0:
            raise ValueError(f"scale factor must be > 0, got {h}")
        return dataclasses.replace(
            self,
            positions=self.positions * h,
            radius=self.radius * h,
            box={k: v * h for k, v in self.box.items()},
        )

    # ---------------------------------------------------------------- what cgscale uses

    def columns(self) -> dict[str, np.ndarray]:
        """The per-particle fields the deck's ``particles`` records hold, by name: the axes
        and ``radius``; a subclass adds its own (an initial diameter, a type)."""
        return {**{a: self.positions[:, i] for i, a in enumerate(self.axes)}, "radius": self.radius}

    def records(self) -> list[Any]:
        """The deck's ``particles``: one record per particle, in order, its fields
        :meth:`columns` (``{% for q in particles %}{{ q.x }} {{ q.radius }}``)."""
        columns = self.columns()
        record = namedtuple("Particle", list(columns))  # type: ignore[misc]
        values = [np.asarray(v).reshape(-1).tolist() for v in columns.values()]
        return [record._make(row) for row in zip(*values, strict=True)]

    def summary(self) -> dict[str, float | int]:
        """What ``cgscale pack`` prints and ``statepoint.json``'s ``packing`` begins with."""
        return {
            "n_particles": self.n_particles,
            "rmin": self.rmin,
            "rmax": self.rmax,
            "mean_radius": self.mean_radius,
        }

    def extent(self) -> dict[str, float | int]:
        """What ``statepoint.json``'s ``packing`` adds after the summary: the box."""
        return dict(self.box)

    def to_text(self) -> str:
        r"""The packing as plain text, byte-for-byte deterministic (``cgscale pack``): a
        ``# cgscale packing v1`` header with the box, seed, n and column names, then one
        line per particle, floats as ``%.17g`` (an exact round trip), lines ending in ``\n``."""
        lines = [
            "# cgscale packing v1",
            *(f"# {k} {v:.17g}" for k, v in self.box.items()),
            f"# seed {self.seed:d}",
            f"# n {self.n_particles:d}",
            f"# columns: {' '.join(self.axes)} r",
        ]
        rows = np.column_stack((self.positions, self.radius)).tolist()
        lines.extend(" ".join(f"{v:.17g}" for v in row) for row in rows)
        lines.append("")
        return "\n".join(lines)

    def write(self, path: str | Path) -> None:
        Path(path).write_bytes(self.to_text().encode("ascii"))


def check_packing(packing: Any) -> str | None:
    """What is wrong with what a ``packing.generate`` hook returned, else None."""
    if not isinstance(packing, Packing):
        return f"returned {type(packing).__name__}, not a cgscale.packing.Packing"
    if packing.n_particles == 0:
        return "returned no particles"
    if not np.isfinite(packing.positions).all():
        return "returned positions that are not all finite"
    if not (np.isfinite(packing.radius).all() and (packing.radius > 0).all()):
        return "returned radii that are not all finite and > 0"
    try:
        columns = packing.columns()
        summary = {**packing.summary(), **packing.extent()}
    except Exception as exc:  # a template's subclass: any failure is its defect
        return f"returned a packing whose records fail ({type(exc).__name__}: {exc})"
    for name, values in columns.items():
        if not name.isidentifier():
            return f"returned a particle field {name!r} that is not a name"
        if np.asarray(values).reshape(-1).size != packing.n_particles:
            return f"returned a particle field {name!r} not of one value per particle"
    for name, value in summary.items():
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            return f"returned a summary {name}={value!r} that is not a number"
        if not math.isfinite(value):
            return f"returned a summary {name}={value!r} that is not finite"
    return None
