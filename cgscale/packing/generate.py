"""Loose, non-overlapping 2D disk packings for the coarse-graining experiments.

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cgscale.packing.distribution import (
    DEFAULT_LOOSE_FRACTION,
    MAX_LOOSE_FRACTION,
    RadiusDistribution,
    _check_domain,
    default_growth_ratio,
    expected_count,
)

__all__ = [
    "DEFAULT_LOOSE_FRACTION",
    "MAX_LOOSE_FRACTION",
    "Packing",
    "RadiusDistribution",
    "default_growth_ratio",
    "expected_count",
    "generate_packing",
    "packing_summary",
    "read_packing",
    "write_packing",
]

#: Number of candidate positions tested per vectorised placement round.
_CANDIDATE_BUDGET = 8192

_HEADER_TAG = "# cgscale packing v1"


def _readonly(a: np.ndarray | list[float]) -> np.ndarray:
    arr = np.array(a, dtype=np.float64, copy=True).reshape(-1)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Packing:
    """A 2D disk packing in the box ``[0, width] x [0, height]``.

    Attributes
    ----------
    x, y, r : numpy.ndarray
        Centres and *final* radii (float64, read-only, same length).
    width, height : float
        Box size.
    growth_ratio : float
        Initial/final radius ratio ``g``: disks of radius ``r * g`` centred at
        ``(x, y)`` do not overlap each other nor the box edges.
    seed : int
        Seed passed to :func:`generate_packing`.
    """

    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    width: float
    height: float
    growth_ratio: float
    seed: int

    def __post_init__(self) -> None:
        x, y, r = _readonly(self.x), _readonly(self.y), _readonly(self.r)
        if not (x.shape == y.shape == r.shape):
            raise ValueError("x, y and r must have the same length")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "r", r)
        object.__setattr__(self, "width", float(self.width))
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "growth_ratio", float(self.growth_ratio))
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def n_particles(self) -> int:
        """Number of disks."""
        return int(self.r.size)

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

    @property
    def rmin(self) -> float:
        """Smallest final radius."""
        return float(self.r.min())

    @property
    def rmax(self) -> float:
        """Largest final radius."""
        return float(self.r.max())

    @property
    def mean_radius(self) -> float:
        """Mean final radius."""
        return float(self.r.mean())

    def scaled(self, h: float) -> Packing:
        """Return the packing with every length (x, y, r, width, height) times ``h``.

        Order and count are preserved; ``growth_ratio`` and ``seed`` are kept.
        This is the *exact-scaling* geometry: for ``h`` a power of two the
        result is bit-exactly ``h`` times the original.
        """
        if not h > 0.0:
            raise ValueError(f"scale factor must be > 0, got {h}")
        return Packing(
            x=self.x * h,
            y=self.y * h,
            r=self.r * h,
            width=self.width * h,
            height=self.height * h,
            growth_ratio=self.growth_ratio,
            seed=self.seed,
        )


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
) -> Packing:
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
    Packing
        Final radii ``r`` and centres, in radius-draw order.

    Raises
    ------
    ValueError
        For invalid arguments, if the loose fraction ``(1 - porosity) g^2``
        exceeds ``MAX_LOOSE_FRACTION``, or if a particle cannot be placed within
        ``max_attempts`` tries (the porosity is too low for the growth ratio).
    """
    _check_domain(width, height, porosity)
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
    chunk = int(1.02 * target / dist.mean_area()) + 64
    r = _draw_radii(rng, dist, target, chunk)
    if r.size == 0:
        raise ValueError("target solid area is smaller than half a particle: no disks")

    order = np.argsort(-r, kind="stable")  # largest first, ties by draw order
    xs, ys = _place_rsa(r[order] * g, width, height, rng, max_attempts, loose)
    x = np.empty_like(r)
    y = np.empty_like(r)
    x[order] = xs
    y[order] = ys
    return Packing(x=x, y=y, r=r, width=width, height=height, growth_ratio=g, seed=seed)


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
def write_packing(packing: Packing, path: str | Path) -> None:
    r"""Write ``packing`` as plain text, byte-for-byte deterministic.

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
        f"# width {packing.width:.17g}",
        f"# height {packing.height:.17g}",
        f"# growth_ratio {packing.growth_ratio:.17g}",
        f"# seed {packing.seed:d}",
        f"# n {packing.n_particles:d}",
        "# columns: x y r (final radius; initial radius = r * growth_ratio)",
    ]
    lines.extend(
        f"{a:.17g} {b:.17g} {c:.17g}"
        for a, b, c in zip(packing.x.tolist(), packing.y.tolist(), packing.r.tolist(), strict=True)
    )
    lines.append("")
    Path(path).write_bytes("\n".join(lines).encode("ascii"))


def read_packing(path: str | Path) -> Packing:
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
    return Packing(
        x=data[:, 0],
        y=data[:, 1],
        r=data[:, 2],
        width=float(header["width"]),
        height=float(header["height"]),
        growth_ratio=float(header["growth_ratio"]),
        seed=int(header["seed"]),
    )


def packing_summary(packing: Packing, seconds: float) -> dict[str, float | int]:
    """JSON-ready summary of a packing and the time it took to generate."""
    return {
        "n_particles": int(packing.n_particles),
        "porosity": float(packing.porosity),
        "rmin": float(packing.rmin),
        "rmax": float(packing.rmax),
        "mean_radius": float(packing.mean_radius),
        "seconds": float(seconds),
    }
