"""The radius distribution of a packing and what follows from it without drawing one.

Light (numpy and scipy are imported only to draw radii or to compute a truncation that is
not in the memo): a campaign's expansion (:func:`cgscale.expand.expand`) needs the expected
particle counts, and a rerun with every run done should not pay for the generator.
:mod:`cgscale.packing.generate` draws the packings.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    import numpy as np

    from cgscale.memo import Memo

#: Area fraction of the loose (shrunken) packing targeted by the default growth
#: ratio.  Random sequential addition (RSA) of disks jams near 0.547 in 2D
#: (slightly higher for polydisperse disks); 0.42 is comfortably below it, so
#: placement is fast and never close to jamming.
DEFAULT_LOOSE_FRACTION = 0.42

#: Loose area fractions above this are rejected immediately: RSA of disks with
#: a size ratio of a few cannot get anywhere near it, so trying would only burn
#: the attempt budget before failing.
MAX_LOOSE_FRACTION = 0.70


# --------------------------------------------------------------------------- #
# Radius distribution
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class RadiusDistribution:
    """Distribution of disk radii on ``[rmin, rmax]``.

    Parameters
    ----------
    kind : {"gaussian", "uniform"}
        ``"gaussian"``: a normal distribution with parameters ``mean`` and
        ``std`` truncated exactly to ``[rmin, rmax]``.  ``"uniform"``: uniform
        on ``[rmin, rmax]`` (``mean`` and ``std`` are then ignored by
        sampling).
    rmin, rmax : float
        Smallest and largest radius.
    mean : float, optional
        Mean of the parent (untruncated) normal; default ``(rmin + rmax) / 2``.
    std : float, optional
        Standard deviation of the parent normal; default ``(rmax - rmin) / 6``,
        i.e. the +-3 sigma convention: ``[rmin, rmax]`` spans mean +- 3 std, so
        the truncation removes only 0.27 % of the parent mass.  Note that the
        truncated distribution has a slightly smaller standard deviation
        (``truncated_std()``, 0.9865 * std for the default).
    """

    kind: Literal["gaussian", "uniform"]
    rmin: float
    rmax: float
    mean: float | None = None
    std: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("gaussian", "uniform"):
            raise ValueError(f"kind must be 'gaussian' or 'uniform', got {self.kind!r}")
        if not (0.0 < self.rmin <= self.rmax and math.isfinite(self.rmax)):
            raise ValueError(f"need 0 < rmin <= rmax < inf, got rmin={self.rmin}, rmax={self.rmax}")
        if self.mean is None:
            object.__setattr__(self, "mean", 0.5 * (self.rmin + self.rmax))
        if self.std is None:
            object.__setattr__(self, "std", (self.rmax - self.rmin) / 6.0)
        if self.std < 0.0 or not math.isfinite(self.std):
            raise ValueError(f"std must be finite and >= 0, got {self.std}")

    # -- helpers ----------------------------------------------------------- #
    def _degenerate(self) -> bool:
        return self.rmin == self.rmax or (self.kind == "gaussian" and self.std == 0.0)

    def _bounds(self) -> tuple[float, float]:
        """Standardised truncation bounds ``(a, b)`` of the Gaussian."""
        return (self.rmin - self.mean) / self.std, (self.rmax - self.mean) / self.std

    # -- public API -------------------------------------------------------- #
    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Draw ``n`` radii (float64), all exactly within ``[rmin, rmax]``.

        The truncated Gaussian is sampled by inverse CDF: ``u ~ U(0, 1)`` is
        mapped to ``mean + std * Phi^-1(Phi(a) + u (Phi(b) - Phi(a)))``.
        Exactly one uniform variate is consumed per radius for both kinds.
        """
        import numpy as np

        u = rng.random(n)
        if self._degenerate():
            value = self.rmin if self.rmin == self.rmax else self.mean
            return np.clip(np.full(n, value, dtype=np.float64), self.rmin, self.rmax)
        if self.kind == "uniform":
            r = self.rmin + (self.rmax - self.rmin) * u
        else:
            a, b = self._bounds()
            pa, pb = ndtr(a), ndtr(b)
            r = self.mean + self.std * ndtri(pa + u * (pb - pa))
        return np.clip(r, self.rmin, self.rmax)

    def truncated_mean(self) -> float:
        """Exact mean radius of the (truncated) distribution."""
        if self._degenerate():
            return float(self.rmin if self.rmin == self.rmax else self.mean)
        if self.kind == "uniform":
            return 0.5 * (self.rmin + self.rmax)
        a, b = self._bounds()
        z = ndtr(b) - ndtr(a)
        return float(self.mean + self.std * (_phi(a) - _phi(b)) / z)

    def truncated_std(self) -> float:
        """Exact standard deviation of the radius of the (truncated) distribution."""
        if self._degenerate():
            return 0.0
        if self.kind == "uniform":
            return (self.rmax - self.rmin) / math.sqrt(12.0)
        a, b = self._bounds()
        z = ndtr(b) - ndtr(a)
        pa, pb = _phi(a), _phi(b)
        var = 1.0 + (a * pa - b * pb) / z - ((pa - pb) / z) ** 2
        return float(self.std * math.sqrt(max(var, 0.0)))

    def mean_area(self) -> float:
        """Exact expected disk area ``E[pi r^2]`` of the truncated distribution."""
        if self.kind == "uniform" and not self._degenerate():
            lo, hi = self.rmin, self.rmax
            return math.pi * (hi**3 - lo**3) / (3.0 * (hi - lo))
        if self._degenerate():
            m = self.truncated_mean()
            s = self.truncated_std()
            return math.pi * (m * m + s * s)
        # scipy's ndtr for the truncation: kept between commands (every expansion of a
        # campaign asks for it, a rerun with every run done need not import scipy for it)
        memo = _memo()
        key = "mean_area:" + ":".join(
            repr(float(v)) for v in (self.rmin, self.rmax, self.mean, self.std)
        )
        known = memo.get(key)
        if type(known) is float:
            return known
        m = self.truncated_mean()
        s = self.truncated_std()
        area = math.pi * (m * m + s * s)
        memo.put(key, area)
        return area

    def scaled(self, h: float) -> RadiusDistribution:
        """Return the distribution with every length multiplied by ``h``."""
        if not h > 0.0:
            raise ValueError(f"scale factor must be > 0, got {h}")
        return RadiusDistribution(
            kind=self.kind,
            rmin=self.rmin * h,
            rmax=self.rmax * h,
            mean=self.mean * h,
            std=self.std * h,
        )


@functools.lru_cache(maxsize=1)
def _memo() -> Memo:
    from cgscale.memo import Memo

    return Memo("packing", ("scipy", "numpy"))


def ndtr(x: float | np.ndarray) -> float | np.ndarray:
    """The standard normal CDF (scipy's, imported on first use: the expansion of a campaign
    needs it, a rerun with every run done should not pay for scipy.spatial as well)."""
    from scipy.special import ndtr as scipy_ndtr

    return scipy_ndtr(x)


def ndtri(p: float | np.ndarray) -> float | np.ndarray:
    """The inverse of :func:`ndtr` (scipy's)."""
    from scipy.special import ndtri as scipy_ndtri

    return scipy_ndtri(p)


def _phi(x: float) -> float:
    """Standard normal density."""
    return math.exp(-0.5 * x * x) / math.sqrt(2.0 * math.pi)


def expected_count(width: float, height: float, porosity: float, dist: RadiusDistribution) -> int:
    """Number of disks whose expected total area is ``(1 - porosity) W H``.

    Uses the exact ``E[pi r^2]`` of ``dist``.  (The paper's Table 2 counts equal
    ``floor((1 - n) W H / (pi rbar^2))`` with the mean radius ``rbar``, which
    ignores the radius variance; for the default Gaussian on ``[0.02, 0.04]``
    this function is 1.2 % lower.)
    """
    _check_domain(width, height, porosity)
    return round((1.0 - porosity) * width * height / dist.mean_area())


def default_growth_ratio(porosity: float) -> float:
    """Default ratio ``g`` of initial (loose) to final radius.

    ``g = min(1, sqrt(DEFAULT_LOOSE_FRACTION / (1 - porosity)))`` so that the
    loose area fraction ``(1 - porosity) g^2`` is 0.42, well below the RSA
    jamming limit (~0.547).  For porosity 0.2 this is ``g = 0.7246``.
    """
    if not 0.0 <= porosity < 1.0:
        raise ValueError(f"porosity must be in [0, 1), got {porosity}")
    return min(1.0, math.sqrt(DEFAULT_LOOSE_FRACTION / (1.0 - porosity)))


def _check_domain(width: float, height: float, porosity: float) -> None:
    if not (width > 0.0 and height > 0.0 and math.isfinite(width * height)):
        raise ValueError(f"width and height must be > 0, got {width} x {height}")
    if not 0.0 <= porosity < 1.0:
        raise ValueError(f"porosity must be in [0, 1), got {porosity}")


# --------------------------------------------------------------------------- #
# Packing container
# --------------------------------------------------------------------------- #
