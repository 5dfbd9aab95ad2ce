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
        if min(x1 - x0, y1 - y0, z1 - z0) <= 0.0:
            return math.nan  # no bulk: the silo is less than three diameters thick
        inside = particles[
            particles.x.between(x0, x1) & particles.y.between(y0, y1) & particles.z.between(z0, z1)
        ]
        solid = (4.0 / 3.0) * math.pi * (inside.radius**3).sum()
        return 1.0 - solid / ((x1 - x0) * (y1 - y0) * (z1 - z0))

    return {"porosity_global": porosity(cell), "porosity_bulk": porosity(bulk)}


def beverloo_fit(orifice, rate, bulk_density, gravity, thickness, diameter):
    """Beverloo's law for a slot, W = C rho_b sqrt(g) T (D - k d)^(3/2), fitted to runs.

    ``orifice`` D, ``rate`` W (kg/s) and ``bulk_density`` rho_b per run (arrays); ``gravity``
    g, ``thickness`` T (the slot's length) and ``diameter`` d of the spheres. Nonlinear
    least squares on W (scipy's ``curve_fit``); the 95 % intervals of C and k from its
    covariance with a t quantile on n - 2 degrees of freedom. Returns C, k, their standard
    errors, intervals and covariance, n, the residuals' standard deviation, and per run its
    residual and the 95 % half-widths at its D of the fitted law (``band``: the delta
    method through the covariance of C and k) and of a new run's rate (``prediction``: the
    band and the residual scatter together).
    (Not called by any expression: the hopper studies' scripts import it.)"""
    import numpy as np
    from scipy import optimize, stats

    d_arr = np.asarray(orifice, dtype=float)
    w_arr = np.asarray(rate, dtype=float)
    scale = np.asarray(bulk_density, dtype=float) * math.sqrt(gravity) * thickness

    def law(x, c, k):
        open_width = np.clip(x[0] - k * diameter, 1e-12, None)
        return c * x[1] * open_width**1.5

    x = np.vstack([d_arr, scale])
    (c, k), cov = optimize.curve_fit(law, x, w_arr, p0=(0.6, 1.5))
    n = int(w_arr.size)
    se_c, se_k = (math.sqrt(v) for v in np.diag(cov))
    t = float(stats.t.ppf(0.975, n - 2)) if n > 2 else math.nan
    residuals = w_arr - law(x, c, k)
    residual_sd = float(residuals.std(ddof=2)) if n > 2 else math.nan
    # the law's gradient in (C, k) at every run: dW/dC = W / C, dW/dk = -1.5 d W / (D - k d)
    fitted = law(x, c, k)
    open_width = np.clip(d_arr - k * diameter, 1e-12, None)
    jacobian = np.column_stack([fitted / c, -1.5 * diameter * fitted / open_width])
    fit_se = np.sqrt(np.einsum("ij,jk,ik->i", jacobian, cov, jacobian))
    return {
        "C": float(c),
        "C_se": se_c,
        "C_lo": float(c - t * se_c),
        "C_hi": float(c + t * se_c),
        "k": float(k),
        "k_se": se_k,
        "k_lo": float(k - t * se_k),
        "k_hi": float(k + t * se_k),
        "n": n,
        "cov": cov.tolist(),
        "residual_sd": residual_sd,
        "residuals": residuals.tolist(),
        "band": (t * fit_se).tolist(),
        "prediction": (t * np.sqrt(fit_se**2 + residual_sd**2)).tolist(),
    }
