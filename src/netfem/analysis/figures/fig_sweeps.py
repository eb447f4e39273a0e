"""Sweeps beyond the paper: composite σ11 and ν* at the final step against each swept parameter.

One row of panels per sweep; the x axis is the parameter the sweep varies (the
first, if it varies several; the others distinguish the curves). Runs with
several seeds show mean and 95 % CI.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from netfem.analysis.figures.style import figure
from netfem.analysis.statistics import mean_ci

#: swept parameter → dataset coordinate holding its value per case
PARAMETER_COORD = {"A_matrix_nN": "A_matrix_nN", "A_cell_nN": "A_cell_nN", "B": "B",
                   "fiber_volume_fraction": "fiber_volume_fraction", "K_cell_kPa": "K_cell_kPa",
                   "cell_fraction": "cell_fraction"}

#: swept parameter → its axis label, in words with units
PARAMETER_LABEL = {"A_matrix_nN": "matrix fiber stiffness A$_m$ (nN)", "A_cell_nN": "cell fiber stiffness A$_c$ (nN)",
                   "B": "fiber nonlinearity B (dimensionless)",
                   "fiber_volume_fraction": "fiber volume fraction φ (dimensionless)",
                   "K_cell_kPa": "cell bulk modulus K$_c$ (kPa)", "cell_fraction": "cell volume fraction (dimensionless)"}


def _final(ds, case, var):
    ok = ds["has_run"].sel(case=case).values
    vals = ds[var].sel(case=case).isel(step=-1).values[ok]
    vals = vals[np.isfinite(vals)]
    if vals.size >= 2:
        ci = mean_ci(vals)
        return ci.mean, ci.half_width
    return (float(vals[0]), 0.0) if vals.size else (np.nan, np.nan)


def plot(ds: xr.Dataset, results="results"):
    if "sweep" not in ds.coords:
        return None
    config = json.loads(ds.attrs.get("config", "{}"))
    sweeps = {k: v for k, v in config.get("sweeps", {}).items()
              if any(ds["sweep"].sel(case=c).item() == k for c in ds["case"].values)}
    if not sweeps:
        return None
    fig, axes = figure(7.0, 2.4 * len(sweeps), ncols=2, nrows=len(sweeps))
    for row, (name, sweep) in enumerate(sweeps.items()):
        keys = list(sweep["vary"])
        xkey, others = keys[0], keys[1:]
        cases = [str(c) for c in ds["case"].values if ds["sweep"].sel(case=c).item() == name]
        groups: dict[tuple, list[str]] = {}
        for c in cases:
            label = tuple(float(ds[PARAMETER_COORD[k]].sel(case=c)) for k in others)
            groups.setdefault(label, []).append(c)
        for label, members in groups.items():
            members.sort(key=lambda c: float(ds[PARAMETER_COORD[xkey]].sel(case=c)))
            x = np.array([float(ds[PARAMETER_COORD[xkey]].sel(case=c)) for c in members])
            text = ", ".join(f"{PARAMETER_LABEL.get(k, k)} = {v:g}" for k, v in zip(others, label)) or None
            for ax, var, ylabel in ((axes[row][0], "composite_stress_11", "composite stress σ$_{11}$ at the final "
                                     "step (kPa)"),
                                    (axes[row][1], "composite_poisson_ratio", "composite Poisson's ratio ν* at the "
                                     "final step")):
                stats = np.array([_final(ds, c, var) for c in members])
                ax.errorbar(x, stats[:, 0], yerr=stats[:, 1], marker="o", ms=4, capsize=2, label=text)
                ax.set_xlabel(PARAMETER_LABEL.get(xkey, xkey))
                ax.set_ylabel(ylabel)
                # values spanning decades (e.g. the cell bulk modulus): a log axis
                if x.size and np.all(x > 0) and x.max() / x.min() >= 100:
                    ax.set_xscale("log")
        axes[row][0].set_title(f"sweep '{name}' (base {sweep['base']})", loc="left")
        if others:
            axes[row][1].legend(frameon=False)
    return fig
