"""Closed-form physics used to derive numerics from the spec (all SI)."""

from __future__ import annotations

import math


def shear_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    return youngs_modulus / (2.0 * (1.0 + poisson_ratio))


def rayleigh_time(
    radius: float, density: float, youngs_modulus: float, poisson_ratio: float
) -> float:
    """Rayleigh wave time of a sphere, T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766)."""
    g = shear_modulus(youngs_modulus, poisson_ratio)
    return math.pi * radius * math.sqrt(density / g) / (0.1631 * poisson_ratio + 0.8766)


def wave_speed(youngs_modulus: float, density: float) -> float:
    """Bar wave speed sqrt(E / rho) of the particle material."""
    return math.sqrt(youngs_modulus / density)


def inertial_number(strain_rate: float, diameter: float, density: float, pressure: float) -> float:
    """I = (strain rate) d sqrt(rho / p): below about 1e-3 the loading is quasi-static."""
    return strain_rate * diameter * math.sqrt(density / pressure)
