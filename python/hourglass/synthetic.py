"""Synthetic sweep results shaped exactly like ``hourglass analyze`` output (analysis.json).

The fields follow the paper's qualitative picture with known parameters (a parabolic dome of
kinetic-pressure maxima, a self-similar acceleration profile with known gamma, Beverloo flow
rates), so figure scripts, the report and the readers can be developed and tested before real
runs exist. Nothing here is a result: the file says ``"synthetic": true``.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from .sweep_summary import summarize

# The known answers the fixture is built from (tests compare the analysis against them).
TRUTH = {
    3: {"gamma": 1.09, "dome_a": 0.92, "dome_b": 0.62, "C": 0.58, "k": 1.5, "solid_fraction": 0.60},
    2: {"gamma": 1.10, "dome_a": 0.70, "dome_b": 0.45, "C": 0.70, "k": 1.2, "solid_fraction": 0.80},
}


def _kinetic_pressure(r, z, R, a, b, scale):
    """Rises from the outlet as (z/z_c)^n, peaks smoothly at z_c(r) = R (a - b (r/R)^2), then
    decays exponentially (paper Fig. 3b); beyond the outlet edge only a monotonic decay is left."""
    n = 4.0
    zc = np.maximum(R * (a - b * (r / R) ** 2), 0.2 * R)
    u = np.maximum(z, 0.0) / zc
    profile = u**n * np.exp(n * (1.0 - u))
    outside = np.exp(-z / (0.6 * R)) * np.exp(-((r - R) / R) ** 2)
    return scale * np.where(r < 1.15 * R, profile, 0.4 * outside)


def make_analysis(dim: int = 3, radii_rp=(8, 12, 16, 20), seed: int = 1, maps_for_rp: float = 16.0) -> dict:
    """A complete analysis document (runs and sweep) for a synthetic sweep."""
    rng = np.random.default_rng(seed)
    truth = TRUTH[dim]
    rp = 1.0 / 64.0 if dim == 3 else 0.5e-3
    rho_p = 7520.0 if dim == 3 else 7800.0
    g = 9.81
    rho_b = truth["solid_fraction"] * rho_p
    gap = 2.2e-3 if dim == 2 else None
    silo = 32 * rp if dim == 3 else 200 * rp
    r_grid = np.arange(0.0, 32 * rp + 1e-12, rp / 2)
    z_top = max(96 * rp, 4.5 * max(radii_rp) * rp)
    z_grid = np.arange(0.0, z_top + 1e-12, rp / 2)
    rr, zz = np.meshgrid(r_grid, z_grid, indexing="ij")

    doc = {
        "format": "hourglass-analysis",
        "version": 1,
        "synthetic": True,
        "geometry": "cylinder" if dim == 3 else "slab",
        "dim": dim,
        "particle_radius": rp,
        "particle_density": rho_p,
        "gravity": g,
        "bulk_density": {"value": rho_b, "error": 0.005 * rho_b, "solid_fraction": truth["solid_fraction"]},
        "units": {
            "pressure": "N/m" if dim == 2 else "Pa",
            "cg_density": "kg/m^2" if dim == 2 else "kg/m^3",
            "solid_fraction": "area fraction" if dim == 2 else "volume fraction",
        },
        "settings": {
            "cg_kernel": "gaussian",
            "cg_width": rp,
            "cg_cutoff": 3.0,
            "kinetic_stress": "local",
            "pressure_convention": "-tr(sigma), positive under compression",
            "grid_spacing": rp / 2,
            "acceleration_dt": math.sqrt(2 * 2 * rp / g) / 8,
            "acceleration_bin_width": 2 * rp,
            "maxima_z_window_over_R": [0.1, 2.5],
            "dome_x_max": 1.0,
            "gamma_n_sigma": 1.0,
            "gamma_consecutive": 3,
            "flow_rate_blocks": 8,
            "contact_gradient_window": [0.5 * max(radii_rp) * rp, 2.5 * max(radii_rp) * rp],
        },
        "runs": [],
    }
    if dim == 3:
        doc["silo_radius"] = silo
    else:
        doc["silo_half_width"] = silo
        doc["slab_gap"] = gap

    from . import _core as core

    for R_rp in radii_rp:
        R = R_rp * rp
        gamma_run = truth["gamma"] * (1 + 0.01 * rng.standard_normal())
        v_c = math.sqrt(2 * gamma_run * g * R)
        spread = R + 0.8 * zz
        vz = -v_c * np.exp(-1.4 * (rr / spread) ** 2) * (R / (R + 0.9 * zz)) ** (1.0 if dim == 3 else 0.5)
        phi = truth["solid_fraction"] * (1 - 0.25 * np.exp(-(zz**2 + rr**2) / (1.2 * R) ** 2))
        contact = rho_b * g * (0.85 * zz + 0.5 * np.maximum(rr - R, 0.0) + 0.15 * R) * (1 + 0.01 * rng.standard_normal(zz.shape))
        kin_scale = 0.02 * rho_b * g * R
        kinetic = _kinetic_pressure(rr, zz, R, truth["dome_a"], truth["dome_b"], kin_scale)
        kinetic_err = 0.04 * kin_scale * np.ones_like(kinetic)
        kinetic = kinetic + kinetic_err * rng.standard_normal(kinetic.shape)

        w = doc["settings"]["maxima_z_window_over_R"]
        locus = core.maximum_locus(r_grid, z_grid, kinetic.ravel(), w[0] * R, w[1] * R, 1.2 * R, kinetic_err.ravel())
        zc0 = locus["z"][0] if locus["r"].size and locus["r"][0] == 0.0 else math.nan
        zc0_err = locus["error"][0] if locus["r"].size and locus["r"][0] == 0.0 else math.nan

        cw = doc["settings"]["contact_gradient_window"]
        sel = (z_grid >= cw[0]) & (z_grid <= cw[1])
        line = core.straight_line_fit(z_grid[sel], contact[0, sel])

        width = 2 * rp
        h_bins = np.arange(width / 2, 8 * R, width) / R
        f = np.exp(-h_bins / gamma_run) * (1 + 0.04 * np.exp(-((h_bins - 0.1) / 0.1) ** 2))
        f_err = 0.05 * np.ones_like(f) / math.sqrt(R_rp / 8)
        f = f + f_err * rng.standard_normal(f.shape)
        gam = core.integrate_gamma(h_bins, f, f_err, doc["settings"]["gamma_n_sigma"], doc["settings"]["gamma_consecutive"])

        v_meas = -vz[0, 0] * (1 + 0.01 * rng.standard_normal())
        v_pred, v_pred_err = core.predicted_outlet_velocity(gam["gamma"], gam["error"], g, R)
        depth = gap if dim == 2 else 1.0
        rate_true = core.beverloo_rate(
            np.asarray([2 * R]), truth["C"], truth["k"], rho_b, gravity=g, grain_diameter=2 * rp, dim=dim, slab_depth=depth
        )[0]
        rate_err = 0.015 * rate_true
        rate = rate_true + rate_err * rng.standard_normal()

        run = {
            "directory": f"R{R_rp:02d}",
            "outlet_radius": R,
            "outlet_radius_rp": R_rp,
            "config": f"# synthetic run, outlet radius {R_rp} r_p\n[outlet]\nradius = {R}\n",
            "n_snapshots": 96,
            "n_acceleration_pairs": 88,
            "steady_window": [1.0, 1.8],
            "flow_rate": {"value": rate, "error": rate_err, "regression_error": 0.3 * rate_err, "t_begin": 1.0, "t_end": 1.8},
            "axial": {
                "z": z_grid.tolist(),
                "contact_pressure": contact[0].tolist(),
                "contact_pressure_error": (0.01 * np.abs(contact[0]) + 1.0).tolist(),
                "kinetic_pressure": kinetic[0].tolist(),
                "kinetic_pressure_error": kinetic_err[0].tolist(),
                "velocity_z": vz[0].tolist(),
                "solid_fraction": phi[0].tolist(),
            },
            "contact_pressure_gradient": {"value": line["parameters"][1], "error": line["errors"][1], "z_window": cw},
            "kinetic_pressure_maximum": {"z": zc0, "error": zc0_err, "z_over_R": zc0 / R, "z_over_R_error": zc0_err / R},
            "z_c": {"r": locus["r"].tolist(), "z": locus["z"].tolist(), "error": locus["error"].tolist()},
            "acceleration": {
                "z": (h_bins * R).tolist(),
                "a_over_g": f.tolist(),
                "error": f_err.tolist(),
                "count": [88] * len(f),
                "pairs": 88,
                "rejected": 12,
            },
            "gamma": {"value": gam["gamma"], "error": gam["error"], "h_cut": gam["h_cut"], "bins_used": gam["bins_used"], "tail_beyond_cut": gam["tail_beyond_cut"]},
            "outlet_velocity": {
                "measured": v_meas,
                "error": 0.01 * v_meas,
                "predicted": v_pred,
                "predicted_error": v_pred_err,
                "ratio": v_meas / v_pred,
                "ratio_error": v_meas / v_pred * math.hypot(0.01, v_pred_err / v_pred),
            },
        }
        sel_dome = locus["r"] <= doc["settings"]["dome_x_max"] * R
        if np.count_nonzero(sel_dome) >= 3:
            run["dome"] = core.fit_dome(locus["r"] / R, locus["z"] / R, locus["error"] / R, doc["settings"]["dome_x_max"])
        if abs(R_rp - maps_for_rp) < 1e-9:
            run["maps"] = {
                "r": r_grid.tolist(),
                "z": z_grid.tolist(),
                "velocity_z": vz.tolist(),
                "solid_fraction": phi.tolist(),
                "contact_pressure": contact.tolist(),
                "kinetic_pressure": kinetic.tolist(),
            }
        doc["runs"].append(run)
    doc["sweep"] = summarize(doc)
    return doc


def write_synthetic_sweep(directory: str, dim: int = 3, **kwargs) -> str:
    """Writes ``directory/analysis.json`` and returns its path."""
    os.makedirs(directory, exist_ok=True)
    doc = make_analysis(dim=dim, **kwargs)
    path = os.path.join(directory, "analysis.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(_plain(doc), f, indent=1, allow_nan=True)
    return path


def _plain(node):
    if isinstance(node, dict):
        return {k: _plain(v) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [_plain(v) for v in node]
    if isinstance(node, np.ndarray):
        return _plain(node.tolist())
    if isinstance(node, (np.floating, float)):
        return None if not math.isfinite(float(node)) else float(node)
    if isinstance(node, np.integer):
        return int(node)
    return node
