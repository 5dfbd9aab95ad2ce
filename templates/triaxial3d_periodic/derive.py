"""Derivations of triaxial3d_periodic (beside those of biaxial2d, which it extends)."""

from __future__ import annotations

import math
from typing import Annotated, Any


def compression_time(
    sample: Any, material: Any, loading: Any, preparation: Any
) -> Annotated[float, "time"]:
    """The isotropic compression from the insertion's solid fraction of the cell (of the
    region inside it less a largest radius along every side) to the target's, every cell
    length at the servo's speed limit (2 v_prep: two boundaries of the cell, each at the
    preparation's sigma_c / sqrt(rho E) times servo_speed_factor), twice over: the servo
    slows as the stress nears sigma_c."""
    sides = (sample.width, sample.height, sample.depth or sample.width)
    inside = math.prod((s - 2.0 * sample.radius.max) / s for s in sides)
    solid = sample.insertion_fraction * inside
    shrink = 1.0 - (solid / (1.0 - sample.porosity)) ** (1.0 / 3.0)
    longest = max(sides)
    speed = (
        preparation.servo_speed_factor
        * loading.confining_stress
        / math.sqrt(material.density * material.youngs_modulus)
    )
    return 2.0 * max(shrink, 0.0) * longest / (2.0 * speed)


def class_radii(radius_min: float, radius_max: float, classes: float) -> Any:
    """The deck's radius classes: ``classes`` radii evenly spaced from min to max."""
    import numpy as np  # on first use: loading the template imports no numerics

    return np.linspace(radius_min, radius_max, int(classes))


def mean_class_volume(radius_min: float, radius_max: float, classes: float) -> float:
    """The mean sphere volume of the radius classes, in equal numbers."""
    return float(sphere_volume(class_radii(radius_min, radius_max, classes)).mean())


def sphere_volume(radius: Any) -> Any:
    import numpy as np  # on first use: loading the template imports no numerics

    return 4.0 / 3.0 * math.pi * np.asarray(radius, dtype=float) ** 3


def periodic_cell_porosity(particles: Any, cell: Any, bulk: Any, walls: Any) -> dict[str, float]:
    """1 - (volume of every sphere) / (the cell's volume), exactly: in a cell periodic along
    every axis each sphere is inside once (the part across a side is its image's), wherever
    its centre was written. No walls: the bulk is the whole cell."""
    x0, x1, y0, y1, z0, z1 = cell
    value = 1.0 - float(sphere_volume(particles.radius).sum()) / ((x1 - x0) * (y1 - y0) * (z1 - z0))
    return {"porosity_global": value, "porosity_bulk": value}
