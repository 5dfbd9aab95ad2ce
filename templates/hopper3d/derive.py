"""The silo's own Python: its settled bed's porosity (cgscale calls it for state.porosity)."""

from __future__ import annotations

import math


def bed_porosity(particles, cell, bulk, walls):
    """1 - (volume of the spheres whose centres lie in the region) / (its volume), for the
    bed (``cell``: the silo up to the highest sphere's top) and its ``bulk`` (less one
    diameter along every wall and below the free surface). The slot's plates are the floor
    (z = 0): the spheres that sank into the closed slot are outside both."""

    def porosity(box):
        x0, x1, y0, y1, z0, z1 = box
        inside = particles[
            particles.x.between(x0, x1) & particles.y.between(y0, y1) & particles.z.between(z0, z1)
        ]
        solid = (4.0 / 3.0) * math.pi * (inside.radius**3).sum()
        return 1.0 - solid / ((x1 - x0) * (y1 - y0) * (z1 - z0))

    return {"porosity_global": porosity(cell), "porosity_bulk": porosity(bulk)}
