"""Closed-form physics used to derive numerics from the spec (all SI).

Each function's return annotation names the quantity it computes (``Annotated[float,
"time"]``): a template's ``from`` expressions that call it are checked for their dimension
when the template loads (:mod:`cgscale.deck.dimensions`).
"""

from __future__ import annotations

import math
from typing import Annotated


def shear_modulus(youngs_modulus: float, poisson_ratio: float) -> Annotated[float, "shear_modulus"]:
    return youngs_modulus / (2.0 * (1.0 + poisson_ratio))


def rayleigh_time(
    radius: float, density: float, youngs_modulus: float, poisson_ratio: float
) -> Annotated[float, "time"]:
    """Rayleigh wave time of a sphere, T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    g = shear_modulus(youngs_modulus, poisson_ratio)
    return math.pi * radius * math.sqrt(density / g) / (0.1631 * poisson_ratio + 0.8766)


def wave_speed(youngs_modulus: float, density: float) -> Annotated[float, "velocity"]:
    """Bar wave speed sqrt(E / rho) of the particle material."""
    return math.sqrt(youngs_modulus / density)


def inertial_number(
    strain_rate: float, diameter: float, density: float, pressure: float
) -> Annotated[float, "1"]:
    """I = (strain rate) d sqrt(rho / p): below about 1e-3 the loading is quasi-static."""
    return strain_rate * diameter * math.sqrt(density / pressure)
