"""Loose, non-overlapping 2D disk packings: the biaxial templates' ``packing.generate``.

Moved from ``cgscale/packing/generate.py`` unchanged in what it draws (the same random
stream, the same arrays): the core knows no discs, :class:`DiscPacking` is a
:class:`cgscale.packing.Packing` whose positions are ``(n, 2)``.

The biaxial samples of the paper (Section 4, Table 2) are rectangles of
``width x height`` filled with disks whose radii follow a (truncated) Gaussian
distribution, at a given 2D porosity ``1 - sum(pi r^2) / (W H)``.  Coarse-grained
samples keep the domain and multiply all radii by the scale factor ``h``.

The generator returns the *final* (target) radii ``r`` together with positions
at which the *shrunken* disks of radius ``r * growth_ratio`` do not overlap each
other or the box edges.  The sample is later densified inside LIGGGHTS by
growing the radii from ``r * growth_ratio`` to ``r`` (the equivalent of PFC's
radius expansion).  A LIGGGHTS data file should therefore be written with
initial diameters ``2 * r * growth_ratio``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cgscale.packing import Packing, RadiusDistribution

from .discs import (
    DEFAULT_LOOSE_FRACTION,
    MAX_LOOSE_FRACTION,
    check_domain,
    default_growth_ratio,
    expected_count,
    mean_area,
)

__all__ = [
    "DEFAULT_LOOSE_FRACTION",
    "MAX_LOOSE_FRACTION",
    "DiscPacking",
    "RadiusDistribution",
    "default_growth_ratio",
    "expected_count",
    "generate_discs",
    "generate_packing",
    "packing_summary",
    "read_packing",
    "write_packing",
]

#: Number of candidate positions tested per vectorised placement round.
_CANDIDATE_BUDGET = 8192

_HEADER_TAG = "# cgscale packing v1"


@dataclass(frozen=True, eq=False, kw_only=True)
class DiscPacking(Packing):
    """A 2D disk packing in the box ``[0, width] x [0, height]``.

    Attributes
    ----------
    positions : numpy.ndarray
        ``(n, 2)`` centres ``x, y`` (float64, read-only); ``radius`` the *final* radii.
    box : mapping
        ``{"width": W, "height": H}``.
    growth_ratio : float
        Initial/final radius ratio ``g``: disks of radius ``r * g`` centred at
        ``(x, y)`` do not overlap each other nor the box edges.
    seed : int
        Seed passed to :func:`generate_packing`.
    """

    growth_ratio: float

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.dim != 2 or set(self.box) != {"width", "height"}:
            raise ValueError("a disc packing has (n, 2) positions and a box width x height")
        object.__setattr__(self, "growth_ratio", float(self.growth_ratio))

    @classmethod
    def of(
        cls,
        x: np.ndarray,
        y: np.ndarray,
        r: np.ndarray,
        width: float,
        height: float,
        growth_ratio: float,
        seed: int,
    ) -> DiscPacking:
        """The packing of centres ``x, y`` and final radii ``r`` (same length)."""
        x, y = np.asarray(x, dtype=np.float64).reshape(-1), np.asarray(y, np.float64).reshape(-1)
        if not (x.shape == y.shape == np.shape(np.asarray(r).reshape(-1))):
            raise ValueError("x, y and r must have the same length")
        return cls(
            positions=np.column_stack((x, y)),
            radius=r,
            box={"width": float(width), "height": float(height)},
            growth_ratio=growth_ratio,
            seed=seed,
        )

    @property
    def x(self) -> np.ndarray:
        return self.positions[:, 0]

    @property
    def y(self) -> np.ndarray:
        return self.positions[:, 1]

    @property
    def r(self) -> np.ndarray:
        """The final radii."""
        return self.radius

    @property
    def width(self) -> float:
        return self.box["width"]

    @property
    def height(self) -> float:
        return self.box["height"]

    @property
    def porosity(self) -> float:
        """2D porosity at the final radii, ``1 - sum(pi r^2) / (W H)``."""
        return float(1.0 - math.pi * np.sum(self.r * self.r) / (self.width * self.height))

    @property
    def loose_fraction(self) -> float:
        """Area fraction of the initial (shrunken, radius ``r * g``) disks."""
        return (1.0 - self.porosity) * self.growth_ratio**2

    @property
    def initial_radii(self) -> np.ndarray:
        """Initial radii ``r * growth_ratio`` at which the packing is overlap-free."""
        return self.r * self.growth_ratio

    # ---------------------------------------------------------------- for cgscale

    def columns(self) -> dict[str, np.ndarray]:
        """The deck's fields: ``x``, ``y``, ``radius`` (final) and ``diameter``, the initial
        diameter ``2 r g`` the data file holds (the deck grows it by 1 / g)."""
        return {**super().columns(), "diameter": 2.0 * self.r * self.growth_ratio}

    def summary(self) -> dict[str, float | int]:
        return {
            "n_particles": int(self.n_particles),
            "porosity": float(self.porosity),
            "rmin": float(self.rmin),
            "rmax": float(self.rmax),
            "mean_radius": float(self.mean_radius),
        }

    def extent(self) -> dict[str, float | int]:
        return {"growth_ratio": self.growth_ratio, "width": self.width, "height": self.height}

    def to_text(self) -> str:
        r"""The packing as plain text, byte-for-byte deterministic.

        Format::

            # cgscale packing v1
            # width <W>
            # height <H>
            # growth_ratio <g>
            # seed <seed>
            # n <n>
            # columns: x y r (final radius; initial radius = r * growth_ratio)
            <x> <y> <r>
            ...

        Floats are written with ``%.17g`` (exact round trip), lines end in ``\n``.
        """
        lines = [
            _HEADER_TAG,
            f"# width {self.width:.17g}",
            f"# height {self.height:.17g}",
            f"# growth_ratio {self.growth_ratio:.17g}",
            f"# seed {self.seed:d}",
            f"# n {self.n_particles:d}",
            "# columns: x y r (final radius; initial radius = r * growth_ratio)",
        ]
        lines.extend(
            f"{a:.17g} {b:.17g} {c:.17g}"
            for a, b, c in zip(self.x.tolist(), self.y.tolist(), self.r.tolist(), strict=True)
        )
        lines.append("")
        return "\n".join(lines)


# --------------------------------------------------------------------------- #
# Generation
# --------------------------------------------------------------------------- #
def _draw_radii(
    rng: np.random.Generator,
    dist: RadiusDistribution,
    target_area: float,
    chunk: int,
) -> np.ndarray:
    """Draw radii until the cumulative area reaches ``target_area``.

    The last particle (the one whose addition first reaches the target) is
    kept only if that leaves the total area closer to the target than
    dropping it (ties: dropped), so ``|realised - target|`` is at most half
    the area of that particle.
    """
    drawn: list[np.ndarray] = []
    total = 0.0
    while True:
        block = dist.sample(rng, chunk)
        cum = total + math.pi * np.cumsum(block * block)
        k = int(np.searchsorted(cum, target_area, side="left"))
        if k < block.size:
            above = cum[k] - target_area
            below = target_area - (cum[k - 1] if k > 0 else total)
            n_keep = k + 1 if above < below else k
            drawn.append(block[:n_keep])
            break
        drawn.append(block)
        total = float(cum[-1])
    return np.concatenate(drawn)


def generate_packing(
    width: float,
    height: float,
    porosity: float,
    dist: RadiusDistribution,
    seed: int,
    growth_ratio: float | None = None,
    *,
    max_attempts: int = 20000,
) -> DiscPacking:
    """Generate a loose, non-overlapping disk packing.

    Radii are drawn from ``dist`` with ``numpy.random.default_rng(seed)`` until
    their total area reaches ``(1 - porosity) * width * height`` (the last
    particle is kept only if that brings the area closer to the target, so
    the realised porosity is within half a particle area of the target).  The
    disks, shrunk to radius ``r * growth_ratio``, are then placed inside the
    box by random sequential addition (RSA) on a cell grid, largest first.

    Placement is vectorised: each round proposes uniform random positions
    (several per particle once acceptance drops) for a batch of the next
    unplaced particles, tests them against already placed disks via the
    grid, keeps the first valid position per particle, and discards a
    candidate that overlaps an *earlier* candidate of the same batch (it is
    retried in the next round).

    Parameters
    ----------
    width, height : float
        Box size; the box is ``[0, width] x [0, height]``.
    porosity : float
        Target 2D porosity at the final radii.
    dist : RadiusDistribution
        Final radius distribution.
    seed : int
        Seed of ``numpy.random.default_rng``; same arguments give identical
        arrays.
    growth_ratio : float, optional
        Initial/final radius ratio ``g`` in ``(0, 1]``; default
        :func:`default_growth_ratio` (loose area fraction 0.42).
    max_attempts : int, optional
        Maximum number of candidate positions tried for any single particle.

    Returns
    -------
    DiscPacking
        Final radii ``r`` and centres, in radius-draw order.

    Raises
    ------
    ValueError
        For invalid arguments, if the loose fraction ``(1 - porosity) g^2``
        exceeds ``MAX_LOOSE_FRACTION``, or if a particle cannot be placed within
        ``max_attempts`` tries (the porosity is too low for the growth ratio).
    """
    check_domain(width, height, porosity)
    g = default_growth_ratio(porosity) if growth_ratio is None else float(growth_ratio)
    if not 0.0 < g <= 1.0:
        raise ValueError(f"growth_ratio must be in (0, 1], got {g}")
    loose = (1.0 - porosity) * g * g
    if loose > MAX_LOOSE_FRACTION:
        raise ValueError(
            f"loose area fraction (1 - porosity) * growth_ratio^2 = {loose:.3f} exceeds "
            f"{MAX_LOOSE_FRACTION}: random sequential addition jams near 0.55; "
            "use a smaller growth_ratio or a higher porosity"
        )
    if 2.0 * dist.rmax * g > min(width, height):
        raise ValueError("box is smaller than the largest initial disk diameter")
    if max_attempts < 1:
        raise ValueError("max_attempts must be >= 1")

    rng = np.random.default_rng(seed)
    target = (1.0 - porosity) * width * height
    chunk = int(1.02 * target / mean_area(dist)) + 64
    r = _draw_radii(rng, dist, target, chunk)
    if r.size == 0:
        raise ValueError("target solid area is smaller than half a particle: no disks")

    order = np.argsort(-r, kind="stable")  # largest first, ties by draw order
    xs, ys = _place_rsa(r[order] * g, width, height, rng, max_attempts, loose)
    x = np.empty_like(r)
    y = np.empty_like(r)
    x[order] = xs
    y[order] = ys
    return DiscPacking.of(x, y, r, width, height, g, seed)


def _place_rsa(
    rad: np.ndarray,
    width: float,
    height: float,
    rng: np.random.Generator,
    max_attempts: int,
    loose: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Place disks of radii ``rad`` (in that priority order) without overlap."""
    n = rad.size
    rmax = float(rad.max())
    rmin = float(rad.min())
    # Cells at least one maximal diameter wide: overlapping disks lie in
    # adjacent cells.
    ncx = max(1, int(width // (2.0 * rmax)))
    ncy = max(1, int(height // (2.0 * rmax)))
    cw, ch = width / ncx, height / ncy
    # Upper bound on non-overlapping centres (spacing >= 2 rmin) in a cell:
    # disks of radius rmin around them are disjoint inside the cell grown by
    # rmin, at density <= pi / sqrt(12).
    side = max(cw, ch) / (2.0 * rmin)
    cap = int((2.0 / math.sqrt(3.0)) * (side + 1.0) ** 2) + 1
    # Padded grid: a ring of empty cells avoids bounds checks.  Empty slots hold
    # the sentinel index n whose coordinates are NaN (never "overlapping").
    grid = np.full((ncx + 2, ncy + 2, cap), n, dtype=np.int64)
    fill = np.zeros((ncx + 2) * (ncy + 2), dtype=np.int64)
    px = np.full(n + 1, np.nan)
    py = np.full(n + 1, np.nan)
    pr = np.zeros(n + 1)
    pr[:n] = rad
    offsets = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)]

    pending = np.arange(n)
    attempts = np.zeros(n, dtype=np.int64)
    # Start a little conservatively when the loose fraction is high.
    m = 1 if loose < 0.3 else 2
    while pending.size:
        m = max(1, min(m, max_attempts, _CANDIDATE_BUDGET))
        b = max(1, min(pending.size, _CANDIDATE_BUDGET // m))
        batch = pending[:b]
        rb = rad[batch]
        cx = rng.uniform(rb, width - rb, size=(m, b)).reshape(-1)
        cy = rng.uniform(rb, height - rb, size=(m, b)).reshape(-1)
        cr = np.tile(rb, m)
        ix = np.minimum((cx / cw).astype(np.int64), ncx - 1) + 1
        iy = np.minimum((cy / ch).astype(np.int64), ncy - 1) + 1

        ok = np.ones(cx.size, dtype=bool)
        used = grid[:, :, : max(1, int(fill.max()))]  # skip always-empty slots
        for dx, dy in offsets:
            nb = used[ix + dx, iy + dy]  # (K, slots)
            ex = px[nb] - cx[:, None]
            ey = py[nb] - cy[:, None]
            lim = pr[nb] + cr[:, None]
            ok &= ~np.any(ex * ex + ey * ey < lim * lim, axis=1)
        ok2 = ok.reshape(m, b)
        found = ok2.any(axis=0)
        pick = ok2.argmax(axis=0)
        acceptance = float(ok.mean())

        cols = np.flatnonzero(found)
        flat = pick[cols] * b + cols
        sx, sy, sr = cx[flat], cy[flat], cr[flat]
        keep = np.ones(cols.size, dtype=bool)
        if cols.size > 1:
            from scipy.spatial import cKDTree

            tree = cKDTree(np.column_stack((sx, sy)))
            pairs = tree.query_pairs(2.0 * rmax, output_type="ndarray")
            if pairs.size:
                i, j = pairs[:, 0], pairs[:, 1]
                ddx = sx[i] - sx[j]
                ddy = sy[i] - sy[j]
                lim = sr[i] + sr[j]
                hit = ddx * ddx + ddy * ddy < lim * lim
                # query_pairs gives i < j in batch (priority) order: the later
                # candidate of a conflicting pair is retried next round.
                keep[np.maximum(i[hit], j[hit])] = False
        acc = batch[cols[keep]]
        ax, ay = sx[keep], sy[keep]
        px[acc] = ax
        py[acc] = ay
        cell = ix[flat][keep] * (ncy + 2) + iy[flat][keep]
        if cell.size:
            srt = np.argsort(cell, kind="stable")
            cs = cell[srt]
            start = np.flatnonzero(np.r_[True, cs[1:] != cs[:-1]])
            run = np.diff(np.r_[start, cs.size])
            rank = np.arange(cs.size) - np.repeat(start, run)
            slot = fill[cs] + rank
            if slot.max() >= cap:  # pragma: no cover - excluded by the bound
                raise RuntimeError("cell capacity exceeded")
            grid.reshape(-1, cap)[cs, slot] = acc[srt]
            fill[cs[start]] += run

        placed = np.zeros(b, dtype=bool)
        placed[cols[keep]] = True
        attempts[batch] += m
        left = batch[~placed]
        if left.size and attempts[left].max() >= max_attempts:
            worst = int(left[np.argmax(attempts[left])])
            raise ValueError(
                f"could not place particle {worst} (initial radius {rad[worst]:.4g}) "
                f"after {max_attempts} attempts with {n - pending.size + placed.sum()} "
                f"of {n} placed: loose area fraction {loose:.3f} is too high for "
                "random sequential addition; use a smaller growth_ratio or a "
                "higher porosity"
            )
        pending = np.concatenate((left, pending[b:]))
        # Enough candidates per particle that most of the batch finds a spot.
        m = math.ceil(3.0 / max(acceptance, 1e-6))
    return px[:n], py[:n]


# --------------------------------------------------------------------------- #
# I/O and summary
# --------------------------------------------------------------------------- #
def write_packing(packing: DiscPacking, path: str | Path) -> None:
    """Write ``packing`` as plain text, byte for byte deterministic (``DiscPacking.to_text``)."""
    packing.write(path)


def read_packing(path: str | Path) -> DiscPacking:
    """Read a file written by :func:`write_packing` (exact round trip)."""
    text = Path(path).read_text(encoding="ascii")
    header: dict[str, str] = {}
    body: list[str] = []
    for line in text.splitlines():
        if line.startswith("#"):
            parts = line[1:].split()
            if len(parts) == 2:
                header[parts[0]] = parts[1]
        elif line.strip():
            body.append(line)
    missing = {"width", "height", "growth_ratio", "seed", "n"} - header.keys()
    if missing:
        raise ValueError(f"{path}: missing header fields {sorted(missing)}")
    n = int(header["n"])
    # Python's float() is correctly rounded, so %.17g text round-trips exactly.
    values = np.array([float(t) for t in " ".join(body).split()], dtype=np.float64)
    if values.size != 3 * n:
        raise ValueError(f"{path}: header says n={n} but found {values.size / 3:g} rows")
    data = values.reshape(n, 3)
    return DiscPacking.of(
        data[:, 0],
        data[:, 1],
        data[:, 2],
        float(header["width"]),
        float(header["height"]),
        float(header["growth_ratio"]),
        int(header["seed"]),
    )


def packing_summary(packing: DiscPacking, seconds: float) -> dict[str, float | int]:
    """JSON-ready summary of a packing and the time it took to generate."""
    return {**packing.summary(), "seconds": float(seconds)}


# --------------------------------------------------------------------------- #
# The hooks (template.yaml, packing:)
# --------------------------------------------------------------------------- #
def generate_discs(
    values: Mapping[str, Any], distribution: RadiusDistribution | None, seed: int
) -> DiscPacking:
    """``packing.generate`` (derive.py's ``disc_packing``): the loose disc packing of
    ``values`` ``width``, ``height``, ``porosity`` (and, when given, the deck's
    ``growth_ratio``, which must undo the packing's ``g``: the deck grows the discs by it)."""
    if distribution is None:
        raise ValueError("a disc packing needs packing.radius")
    packing = generate_packing(
        float(values["width"]),
        float(values["height"]),
        float(values["porosity"]),
        distribution,
        seed,
    )
    if "growth_ratio" in values:
        growth, g = float(values["growth_ratio"]), packing.growth_ratio
        if not math.isclose(growth * g, 1.0, rel_tol=1e-9):
            raise ValueError(
                f"growth ratio {growth} does not undo the packing's {g} (1/g expected)"
            )
    return packing
