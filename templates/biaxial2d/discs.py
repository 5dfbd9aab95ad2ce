"""The biaxial templates' discs, what follows from their radius distribution without drawing.

Light (no numpy; scipy only for a truncation that is not in the memo): ``expand`` asks the
template's ``packing.count`` hook (:func:`expected_count`) for every run, and a rerun with
every run done should not pay for the generator (:mod:`.disc_packing`, numpy).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cgscale.memo import Memo
    from cgscale.packing import RadiusDistribution

#: Area fraction of the loose (shrunken) packing targeted by the default growth
#: ratio.  Random sequential addition (RSA) of disks jams near 0.547 in 2D
#: (slightly higher for polydisperse disks); 0.42 is comfortably below it, so
#: placement is fast and never close to jamming.
DEFAULT_LOOSE_FRACTION = 0.42

#: Loose area fractions above this are rejected immediately: RSA of disks with
#: a size ratio of a few cannot get anywhere near it, so trying would only burn
#: the attempt budget before failing.
MAX_LOOSE_FRACTION = 0.70


def mean_area(dist: RadiusDistribution) -> float:
    """Exact expected disk area ``E[pi r^2]`` of the truncated distribution ``dist``."""
    if dist.kind == "uniform" and not dist._degenerate():
        lo, hi = dist.rmin, dist.rmax
        return math.pi * (hi**3 - lo**3) / (3.0 * (hi - lo))
    if dist._degenerate():
        m = dist.truncated_mean()
        s = dist.truncated_std()
        return math.pi * (m * m + s * s)
    # scipy's ndtr for the truncation: kept between commands (every expansion of a
    # campaign asks for it, a rerun with every run done need not import scipy for it)
    memo = _memo()
    key = "mean_area:" + ":".join(
        repr(float(v)) for v in (dist.rmin, dist.rmax, dist.mean, dist.std)
    )
    known = memo.get(key)
    if type(known) is float:
        return known
    m = dist.truncated_mean()
    s = dist.truncated_std()
    area = math.pi * (m * m + s * s)
    memo.put(key, area)
    return area


@functools.lru_cache(maxsize=1)
def _memo() -> Memo:
    from cgscale.memo import Memo

    return Memo("packing", ("scipy", "numpy"))


def count_discs(values: Mapping[str, Any], distribution: RadiusDistribution | None) -> int:
    """``packing.count`` (derive.py's ``disc_count``): the expected number of discs of the
    packing of ``values`` ``width``, ``height`` and ``porosity`` (:func:`expected_count`)."""
    if distribution is None:
        raise ValueError("a disc packing needs packing.radius")
    return expected_count(
        float(values["width"]), float(values["height"]), float(values["porosity"]), distribution
    )


def expected_count(width: float, height: float, porosity: float, dist: RadiusDistribution) -> int:
    """Number of disks whose expected total area is ``(1 - porosity) W H``.

    Uses the exact ``E[pi r^2]`` of ``dist``.  (The paper's Table 2 counts equal
    ``floor((1 - n) W H / (pi rbar^2))`` with the mean radius ``rbar``, which
    ignores the radius variance; for the default Gaussian on ``[0.02, 0.04]``
    this function is 1.2 % lower.)
    """
    check_domain(width, height, porosity)
    return round((1.0 - porosity) * width * height / mean_area(dist))


def default_growth_ratio(porosity: float) -> float:
    """Default ratio ``g`` of initial (loose) to final radius.

    ``g = min(1, sqrt(DEFAULT_LOOSE_FRACTION / (1 - porosity)))`` so that the
    loose area fraction ``(1 - porosity) g^2`` is 0.42, well below the RSA
    jamming limit (~0.547).  For porosity 0.2 this is ``g = 0.7246``.
    """
    if not 0.0 <= porosity < 1.0:
        raise ValueError(f"porosity must be in [0, 1), got {porosity}")
    return min(1.0, math.sqrt(DEFAULT_LOOSE_FRACTION / (1.0 - porosity)))


def check_domain(width: float, height: float, porosity: float) -> None:
    if not (width > 0.0 and height > 0.0 and math.isfinite(width * height)):
        raise ValueError(f"width and height must be > 0, got {width} x {height}")
    if not 0.0 <= porosity < 1.0:
        raise ValueError(f"porosity must be in [0, 1), got {porosity}")
