"""Derivations of the biaxial2d template that are clearer as Python than as expressions.

cgscale calls these from the ``from:`` expressions of ``template.yaml``; every public
function defined here is available there by name. They receive h = 1 campaign values (SI)
and return numbers; the scaling engine scales the parameters they feed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from cgscale.physics import rayleigh_time, wave_speed

from .discs import DEFAULT_LOOSE_FRACTION, count_discs, default_growth_ratio

if TYPE_CHECKING:
    from cgscale.packing import Packing, RadiusDistribution


def transit_time(height: float, youngs_modulus: float, density: float) -> float:
    """Time for a bar wave in the particle material to cross the sample height."""
    return height / wave_speed(youngs_modulus, density)


def radius_mean(radius: Any) -> float:
    """Mean of the Gaussian before truncation; default (min + max) / 2."""
    return radius.mean if radius.mean is not None else 0.5 * (radius.min + radius.max)


def radius_std(radius: Any) -> float:
    """Standard deviation: (max - min) / sqrt(12) for a uniform distribution; for a
    Gaussian the given one, default (max - min) / 6."""
    if radius.distribution == "uniform":
        return (radius.max - radius.min) / 12**0.5
    return radius.std if radius.std is not None else (radius.max - radius.min) / 6.0


def growth_ratio(porosity: float) -> float:
    """Final over initial radius of the radius growth: 1 / g of the packing (PFC's radius
    expansion from the loose RSA packing at area fraction 0.42)."""
    return 1.0 / default_growth_ratio(porosity)


def settle_porosity_of(porosity: float) -> float:
    """The loose porosity the fast growth of a controlled preparation ends at: 0.05 above
    the target (halfway to the generated packing's porosity for loose targets)."""
    return min(porosity + 0.05, 0.5 * (porosity + (1.0 - DEFAULT_LOOSE_FRACTION)))


def settle_radius_ratio(porosity: float) -> float:
    """Radius at the end of the fast growth over the final radius."""
    return math.sqrt((1.0 - settle_porosity_of(porosity)) / (1.0 - porosity))


def settle_time(sample: Any, material: Any, loading: Any) -> float:
    """The slow growth from settle_porosity_of(porosity) to the target: the mean radius's
    change over half the servo speed limit sigma_c / sqrt(rho E) (two growing neighbours
    close at most at that speed, an impact stress rho c v of at most sigma_c)."""
    change = radius_mean(sample.radius) * (1.0 - settle_radius_ratio(sample.porosity))
    modulus = contact_modulus(material, sample)
    speed = loading.confining_stress / math.sqrt(material.density * modulus)
    return change / (0.5 * speed)


# ---------------------------------------------------------------- the packing
# (template.yaml, packing: cgscale calls disc_packing for a run's particles, disc_count for
# their expected number; the discs are in discs.py and disc_packing.py beside this file)


def disc_packing(
    values: Mapping[str, Any], distribution: RadiusDistribution | None, seed: int
) -> Packing:
    """A loose, non-overlapping disc packing in [0, width] x [0, height] at the target
    porosity (random sequential addition, radii shrunk by g; the deck grows them by 1 / g)."""
    from .disc_packing import generate_discs  # on first use: loading imports no numerics

    return generate_discs(values, distribution, seed)


def disc_count(values: Mapping[str, Any], distribution: RadiusDistribution | None) -> int:
    """The expected number of discs of disc_packing: (1 - porosity) W H / E[pi r^2]."""
    return count_discs(values, distribution)


# ---------------------------------------------------------------- contact laws


def sphere_mass(radius: float, density: float) -> float:
    return density * 4.0 / 3.0 * math.pi * radius**3


def contact_modulus(material: Any, sample: Any) -> float:
    """The modulus that sets wave speeds and the servo speed limit: Young's modulus for
    Hertz; for the linear law rho c^2 of a chain of spheres of the mean radius r joined by
    k_n springs, whose long-wave speed is c = 2 r sqrt(k_n / m): E = 3 k_n / (pi r)."""
    if material.contact == "hertz":
        return material.youngs_modulus
    return 3.0 * material.normal_stiffness / (math.pi * radius_mean(sample.radius))


def tangential_stiffness(material: Any) -> float:
    """k_t given, else k_n 2 (1 - nu) / (2 - nu): Mindlin's ratio of the tangential to the
    normal stiffness of two elastic spheres in contact (0.82 at nu = 0.3), the linear
    counterpart of the Hertz-Mindlin law that the hertz choice uses."""
    if material.tangential_stiffness is not None:
        return material.tangential_stiffness
    nu = material.poisson_ratio
    return material.normal_stiffness * 2.0 * (1.0 - nu) / (2.0 - nu)


def damping_ratio(restitution: float) -> float:
    """Damping ratio of a linear spring-dashpot whose restitution coefficient is e."""
    if restitution >= 1.0:
        return 0.0
    ln_e = math.log(restitution)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


def normal_damping(material: Any, sample: Any) -> float:
    """gamma_n = 2 zeta sqrt(m_eff k_n) (N s/m, absolute damping): restitution e exactly for
    two spheres of the mean radius (m_eff = m / 2); pairs of other sizes get a little more or
    less, as with any constant damping coefficient."""
    m_eff = 0.5 * sphere_mass(radius_mean(sample.radius), material.density)
    return 2.0 * damping_ratio(material.restitution) * math.sqrt(m_eff * material.normal_stiffness)


def tangential_damping(material: Any, sample: Any) -> float:
    """gamma_t with the same damping ratio in the tangential oscillation:
    gamma_n sqrt(k_t / k_n)."""
    ratio = tangential_stiffness(material) / material.normal_stiffness
    return normal_damping(material, sample) * math.sqrt(ratio)


def contact_time(material: Any, sample: Any) -> float:
    """The time-step scale of the contact law: the Rayleigh time of the smallest sphere
    (Hertz), or the undamped collision time pi sqrt(m_eff / k_n) of two smallest spheres
    (linear)."""
    r = sample.radius.min
    if material.contact == "hertz":
        return rayleigh_time(r, material.density, material.youngs_modulus, material.poisson_ratio)
    m_eff = 0.5 * sphere_mass(r, material.density)
    return math.pi * math.sqrt(m_eff / material.normal_stiffness)


# ---------------------------------------------------------------- the sample's porosity
# (state.porosity: cgscale calls disc_porosity with the particles of the state dump)


def _p(x: Any, r: Any) -> Any:
    """Antiderivative of sqrt(r^2 - x^2): (x sqrt(r^2 - x^2) + r^2 asin(x / r)) / 2."""
    import numpy as np  # on first use: loading the template imports no numerics

    ratio = np.clip(x / r, -1.0, 1.0)
    return 0.5 * (x * np.sqrt(np.maximum(r * r - x * x, 0.0)) + r * r * np.arcsin(ratio))


def _quadrant(a: Any, b: Any, r: Any) -> Any:
    """Area of the disc of radius r about the origin with x <= a and y <= b."""
    import numpy as np  # on first use: loading the template imports no numerics

    a = np.clip(a, -r, r)
    b = np.clip(b, -r, r)
    xb = np.sqrt(np.maximum(r * r - b * b, 0.0))
    u = np.clip(a, -xb, xb)
    band = _p(u, r) - _p(-xb, r)  # integral of sqrt(r^2 - x^2) over [-xb, u]
    width = u + xb
    left = 2.0 * (_p(a, r) - _p(-r, r))  # disc area with x <= a
    above = left - (band - b * width)  # b >= 0: everything left of a but the cap above b
    below = band + b * width  # b < 0: the part of the band below b
    return np.where(b >= 0.0, above, below)


def disc_rectangle_area(x: Any, y: Any, r: Any, rect: Any) -> Any:
    """Exact area of each disc (centre x, y, radius r) inside the rectangle x0..x1, y0..y1."""
    import numpy as np  # on first use: loading the template imports no numerics

    x0, x1, y0, y1 = rect
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    area = (
        _quadrant(x1 - x, y1 - y, r)
        - _quadrant(x0 - x, y1 - y, r)
        - _quadrant(x1 - x, y0 - y, r)
        + _quadrant(x0 - x, y0 - y, r)
    )
    return np.maximum(area, 0.0)


def disc_solid_area(x: Any, y: Any, r: Any, region: Any, cell: Any, periodic: Any) -> float:
    """Area of the discs inside ``region`` (within ``cell``), periodic images included
    along a periodic direction of the cell (``periodic``: x, y)."""
    lx, ly = cell[1] - cell[0], cell[3] - cell[2]
    shifts_x = (-lx, 0.0, lx) if periodic[0] else (0.0,)
    shifts_y = (-ly, 0.0, ly) if periodic[1] else (0.0,)
    total = 0.0
    for dx in shifts_x:
        for dy in shifts_y:
            total += float(disc_rectangle_area(x + dx, y + dy, r, region).sum())
    return total


def disc_rectangle_porosity(x: Any, y: Any, r: Any, region: Any, cell: Any, periodic: Any) -> float:
    """1 - (exact disc area in ``region``) / (area of ``region``)."""
    area = (region[1] - region[0]) * (region[3] - region[2])
    if not area > 0:
        return math.nan
    return 1.0 - disc_solid_area(x, y, r, region, cell, periodic) / area


def disc_porosity(particles: Any, cell: Any, bulk: Any, walls: Any) -> dict[str, float]:
    """The sample's porosities as discs (the monolayer's cross-section in z = 0): 1 - the
    exact area of every disc inside the region (disc-rectangle intersections in closed form;
    the periodic images of discs across a side that is not a wall included, so overlapping
    discs count twice, as DEM porosities usually do) over its area, for the cell (the
    rectangle the marker's fields give: the wall-to-wall sample) and its bulk (the cell less
    the state's bulk_margin largest diameters along every wall)."""
    import numpy as np  # on first use: loading the template imports no numerics

    x = np.asarray(particles["x"], dtype=np.float64)
    y = np.asarray(particles["y"], dtype=np.float64)
    r = np.asarray(particles["radius"], dtype=np.float64)
    walls = set(walls)
    periodic = (
        "xlo" not in walls and "xhi" not in walls,
        "ylo" not in walls and "yhi" not in walls,
    )
    rect, region = tuple(cell[:4]), tuple(bulk[:4])
    return {
        "porosity_global": disc_rectangle_porosity(x, y, r, rect, rect, periodic),
        "porosity_bulk": disc_rectangle_porosity(x, y, r, region, rect, periodic)
        if region[1] > region[0] and region[3] > region[2]
        else math.nan,
    }
