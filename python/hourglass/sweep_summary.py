"""Sweep-level numbers from per-run results (the same combination ``hourglass analyze`` writes).

Used by the synthetic fixture and by notebooks that re-combine runs; needs the compiled module.
"""

from __future__ import annotations

import math
from typing import List

import numpy as np


def _core():
    from . import _core

    return _core


def weighted_mean(values, errors):
    """Inverse-variance mean, its error and chi2/dof (how compatible the values are)."""
    v = np.asarray(values, dtype=float)
    e = np.asarray(errors, dtype=float)
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    v, e = v[ok], e[ok]
    if v.size == 0:
        return {"mean": math.nan, "error": math.nan, "reduced_chi2": math.nan, "n": 0,
                "failure": "no run has this number with a positive, finite error (see the runs' failures)"}
    w = 1.0 / e**2
    mean = float(np.sum(w * v) / np.sum(w))
    error = float(math.sqrt(1.0 / np.sum(w)))
    chi2 = float(np.sum(w * (v - mean) ** 2) / (v.size - 1)) if v.size > 1 else 0.0
    return {"mean": mean, "error": error, "reduced_chi2": chi2, "n": int(v.size)}


def summarize(doc: dict) -> dict:
    """The ``sweep`` block of analysis.json from ``doc["runs"]``."""
    core = _core()
    runs: List[dict] = doc["runs"]
    rp = doc["particle_radius"]
    g = doc["gravity"]
    dim = doc["dim"]
    out: dict = {}

    xs, ys, ss = [], [], []
    for run in runs:
        R = run["outlet_radius"]
        zc = run["z_c"]
        for r, z, e in zip(zc["r"], zc["z"], zc["error"]):
            xs.append(r / R)
            ys.append(z / R)
            ss.append(e / R)
    sig = np.asarray(ss)
    out["dome"] = core.fit_dome(
        np.asarray(xs), np.asarray(ys), sig if np.all(sig > 0) else None, doc["settings"]["dome_x_max"]
    )

    zc0 = [run["kinetic_pressure_maximum"]["z_over_R"] for run in runs]
    zc0e = [run["kinetic_pressure_maximum"]["z_over_R_error"] for run in runs]
    out["z_c0_over_R"] = weighted_mean(zc0, zc0e)
    out["z_c0_over_R"]["values"] = zc0

    grads = [run["contact_pressure_gradient"]["value"] for run in runs]
    grad_err = [run["contact_pressure_gradient"]["error"] for run in runs]
    gm = weighted_mean(grads, grad_err)
    gm["relative_spread"] = float((max(grads) - min(grads)) / abs(np.mean(grads)))
    gm["rho_b_g"] = doc["bulk_density"]["value"] * g
    out["contact_pressure_gradient"] = gm

    out["gamma"] = weighted_mean([r["gamma"]["value"] for r in runs], [r["gamma"]["error"] for r in runs])

    radii = np.asarray([r["outlet_radius"] for r in runs])
    vc = np.asarray([r["outlet_velocity"]["measured"] for r in runs])
    vce = np.asarray([r["outlet_velocity"]["error"] for r in runs])
    out["gamma_from_outlet_velocity"] = core.gamma_from_outlet_velocities(
        radii, vc, vce if np.all(vce > 0) else None, g
    )

    widths = 2.0 * radii
    rates = np.asarray([r["flow_rate"]["value"] for r in runs])
    rate_err = np.asarray([r["flow_rate"]["error"] for r in runs])
    depth = doc.get("slab_gap", 1.0) if dim == 2 else 1.0
    bev = core.fit_beverloo(
        widths,
        rates,
        rate_err if np.all(rate_err > 0) else None,
        bulk_density=doc["bulk_density"]["value"],
        gravity=g,
        grain_diameter=2 * rp,
        dim=dim,
        slab_depth=depth,
    )
    bev["exponent"] = 1.5 if dim == 2 else 2.5
    bev["orifice_width"] = "D = 2R"
    bev["slab_depth"] = depth if dim == 2 else None
    out["beverloo"] = bev
    return out
