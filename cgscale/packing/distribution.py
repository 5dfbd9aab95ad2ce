"""The radius distribution a template's packing hook draws its particles' radii from.

Nothing here knows the particles' shape or the space they fill: a distribution of radii on
``[rmin, rmax]``, its exact truncated moments, and its draws. Light (numpy and scipy are
imported only to draw radii or to compute a truncation): a campaign's expansion asks a
template's ``packing.count`` hook for the expected particle counts, and a rerun with every
run done should not pay for the generator (:mod:`cgscale.packing`, the hooks' contract).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    import numpy as np


# --------------------------------------------------------------------------- #
# Radius distribution
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class RadiusDistribution:
    """Distribution of particle radii on ``[rmin, rmax]``.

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
