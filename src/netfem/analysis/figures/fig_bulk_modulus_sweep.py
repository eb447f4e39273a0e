"""Beyond the paper: the equal-stiffness network cell across cell bulk moduli K_c.

The Discussion hypothesises that a "moderately" compressible cell lies between
the compressible and incompressible extremes. With p = −K_c (V/V0 − 1) the cell
goes from the compressible cell (K_c → 0) to the incompressible one (K_c → ∞);
four panels show, at the final step against K_c (log axis), the composite ν*
and σ11, the cell's V/V0 and its pressure p: mean and 95 % CI over the runs
(seeds) of each K_c, the runs themselves as dots, and the two limits as
horizontal lines with their CI bands.

The cases are found by coordinates, not names: the paper's equal-stiffness
(A_cell = A_matrix) compressible and incompressible network cells on the
deformable-cell mesh are the limits; the points every run ``cell_pressure: bulk``
case (the paper's and the sweeps', not the Eq. (5)-corrected ones) that shares
the limits' matrix, cell model, A_matrix, A_cell, B, fiber volume fraction,
cell fraction and mesh, one per K_c (a case of the paper before a sweep's).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import deformable_cell_mesh, network_cell_pairs, paper_cases
from netfem.analysis.figures._data import final_values
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.statistics import mean_ci

#: coordinates a bulk-modulus case shares with its limits
SAME = ("matrix", "cell_model", "A_matrix_nN", "A_cell_nN", "B", "fiber_volume_fraction", "cell_fraction", "mesh")

PANELS = (("composite_poisson_ratio", "ν* (composite)"),
          ("composite_stress_11", "σ$_{11}$ (composite, kPa)"),
          ("cell_volume_ratio", "V/V$_0$ (cell)"),
          ("cell_pressure", "p (cell, kPa)"))

LIMIT_COLOURS = {"none": "#6baed6", "incompressible": "#08519c"}
POINT_COLOUR = "#31a354"


def _same(a, b) -> bool:
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        return bool(a == b or (np.isnan(a) and np.isnan(b)))
    return bool(a == b)


def _reference(ds: xr.Dataset) -> tuple[str | None, dict[str, str]]:
    """(reference case whose coordinates the series shares, {pressure: limit case}) of the paper's
    equal-stiffness network cells on the deformable-cell mesh."""
    paper = paper_cases(ds)
    equal = [d for ratio, d in network_cell_pairs(paper).items() if abs(ratio - 1.0) < 1e-9]
    d = equal[0] if equal else {}
    limits = {p: d[p] for p in ("none", "incompressible") if p in d}
    ref = d.get("none") or d.get("incompressible") or d.get("bulk")
    return ref, limits


def bulk_series(ds: xr.Dataset) -> tuple[list[tuple[float, str]], dict[str, str]]:
    """([(K_c in kPa, case), ...] by increasing K_c, {"none"|"incompressible": limit case}) of the figure."""
    ref, limits = _reference(ds)
    if ref is None:
        return [], limits
    mesh = deformable_cell_mesh(paper_cases(ds))
    keys = [k for k in SAME if k in ds.coords]
    n = ds.sizes["case"]
    eq5 = ds["eq5_correction"].values.astype(bool) if "eq5_correction" in ds.coords else np.zeros(n, bool)
    sweep = ds["sweep"].values if "sweep" in ds.coords else np.full(n, "", dtype=object)
    found: dict[float, str] = {}
    # paper cases first, so that a sweep case repeating one of their K_c does not replace it
    for i in sorted(range(n), key=lambda i: sweep[i] != ""):
        c = str(ds["case"].values[i])
        if (eq5[i] or ds["cell_model"].values[i] != "network" or ds["pressure_model"].values[i] != "bulk"
                or str(ds["mesh"].values[i]) != mesh or not ds["has_run"].isel(case=i).any()
                or not all(_same(ds[k].values[i], ds[k].sel(case=ref).item()) for k in keys)):
            continue
        K = float(ds["K_cell_kPa"].values[i])
        if np.isfinite(K) and K > 0:
            found.setdefault(K, c)
    return sorted(found.items()), limits


def _stats(vals: np.ndarray) -> tuple[float, float]:
    if vals.size >= 2:
        ci = mean_ci(vals)
        return ci.mean, ci.half_width
    return (float(vals[0]), 0.0) if vals.size else (np.nan, np.nan)


def plot(ds: xr.Dataset, results="results"):
    series, limits = bulk_series(ds)
    if len(series) < 2 or not all(v in ds for v, _ in PANELS):
        return None
    K = np.array([k for k, _ in series])
    fig, axes = figure(7.0, 4.6, ncols=2, nrows=2, sharex=True)
    for ax, (var, label) in zip(axes.ravel(), PANELS):
        for pressure, case in limits.items():
            m, hw = _stats(final_values(ds, case, var))
            if not np.isfinite(m):
                continue
            colour = LIMIT_COLOURS[pressure]
            ls = "--" if pressure == "incompressible" else "-"
            if hw > 0:
                ax.axhspan(m - hw, m + hw, color=colour, alpha=0.18, lw=0, zorder=1)
            ax.axhline(m, color=colour, ls=ls, lw=1.2, zorder=2,
                       label=f"{PRESSURE_LABELS[pressure]} cell (K$_c$ → {'0' if pressure == 'none' else '∞'})")
        stats = np.array([_stats(final_values(ds, c, var)) for _, c in series])
        ax.errorbar(K, stats[:, 0], yerr=stats[:, 1], color=POINT_COLOUR, marker="o", ms=4.5, capsize=3,
                    lw=1.2, zorder=4, label="finite bulk modulus: mean ± 95 % CI over seeds")
        for k, (_, c) in zip(K, series):
            runs = final_values(ds, c, var)
            # the seeds just right of their mean (a factor on the log axis), hollow
            ax.plot(np.full(runs.size, k * 1.25), runs, ls="none", marker="o", ms=3, mfc="none",
                    mec=POINT_COLOUR, mew=0.7, zorder=3, label="individual seeds" if k == K[0] else None)
        ax.set_xscale("log")
        # every K_c of the series on the axis, as run (the log axis's decades alone would hide them)
        ax.set_xticks(K, [f"{k:g}" for k in K])
        ax.minorticks_off()
        ax.set_ylabel(label)
        ax.grid(color="0.92", lw=0.6)
        ax.set_axisbelow(True)
    for ax in axes[1]:
        ax.set_xlabel("cell bulk modulus K$_c$ (kPa)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper center", ncols=2, frameon=False, fontsize=7.5)
    return fig
