"""Fig. 2 (rigid cell) and Fig. 5 (deformable cells): σ11 on the symmetry plane x3 = 0.

Each panel shows the element-mean Cauchy σ11 at the final step on the elements
of the 1-2 symmetry plane (deformed), averaged over the case's runs (the same
mesh for every seed). Rigid cells are removed for clarity, as in the paper; the
stretch direction 1 points right, the free lateral direction 2 up.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.collections import PolyCollection

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import cases_where, has_runs, open_run, seed_mean, symmetry_face_polygons
from netfem.analysis.figures.style import MATRIX_LABELS, PRESSURE_LABELS, figure


def _panel(ax, ds, results, case, vmin, vmax, cmap="viridis"):
    run = open_run(ds, results, case)
    polys, elems = symmetry_face_polygons(run, axis=2)
    s11 = seed_mean(ds, case, "element_stress_11")[-1]     # (element,) at the final step
    values = s11[elems]
    shown = np.isfinite(values)
    pc = PolyCollection(polys[shown], array=values[shown], cmap=cmap, edgecolors="face", linewidths=0.2)
    pc.set_clim(vmin, vmax)
    ax.add_collection(pc)
    ax.set_xlim(0, 1.12)
    ax.set_ylim(0, 1.02)
    ax.set_aspect("equal")
    ax.set_xticks([0, 1])
    ax.set_yticks([0, 1])
    return pc


def _grid(ds, results, rows, title):
    """rows: list of (row label, [(column label, case)])"""
    cols = max(len(r[1]) for r in rows)
    fig, axes = figure(max(4.0, 1.9 * cols + 1.2), 1.9 * len(rows) + 0.3, ncols=cols, nrows=len(rows))
    allv = np.concatenate([seed_mean(ds, c, "element_stress_11")[-1] for _, cs in rows for _, c in cs])
    allv = allv[np.isfinite(allv)]
    vmin, vmax = np.percentile(allv, [1, 99]) if allv.size else (0, 1)
    pc = None
    for r, (row_label, cs) in enumerate(rows):
        for k in range(cols):
            ax = axes[r][k]
            if k >= len(cs):
                ax.axis("off")
                continue
            col_label, case = cs[k]
            pc = _panel(ax, ds, results, case, vmin, vmax)
            ax.set_title(col_label if r == 0 else "", fontsize=8)
            if k == 0:
                ax.set_ylabel(f"{row_label}\nx$_2$")
            if r == len(rows) - 1:
                ax.set_xlabel("x$_1$")
    fig.colorbar(pc, ax=axes, shrink=0.8, label="σ$_{11}$ (kPa)")
    fig.suptitle(title, fontsize=9)
    return fig


def plot_rigid(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    if "element_stress_11" not in ds:
        return None
    rows = []
    for matrix in ("linear", "neohookean", "network"):
        cs = sorted((c for c in cases_where(ds, matrix=matrix, cell_model="rigid") if has_runs(ds, c)),
                    key=lambda c: float(ds["cell_fraction"].sel(case=c)))
        if cs:
            rows.append((MATRIX_LABELS[matrix], [(f"{100 * float(ds['cell_fraction'].sel(case=c)):.0f} % cell", c)
                                                 for c in cs]))
    if not rows:
        return None
    return _grid(ds, results, rows, "σ$_{11}$ at the final step on x$_3$ = 0, rigid cell removed")


def plot_deformable(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    if "element_stress_11" not in ds:
        return None
    rows = []
    ratios = sorted({float(ds["stiffness_ratio"].sel(case=c)) for c in cases_where(ds, cell_model="network")},
                    reverse=True)
    for ratio in ratios:
        cs = []
        for pressure in ("none", "incompressible", "bulk"):
            found = [c for c in cases_where(ds, cell_model="network", pressure_model=pressure)
                     if float(ds["stiffness_ratio"].sel(case=c)) == ratio and has_runs(ds, c)
                     and ds["mesh"].sel(case=c).item() == ds["mesh"].sel(case=cases_where(ds, cell_model="network")[0]).item()]
            if found:
                cs.append((PRESSURE_LABELS[pressure], found[0]))
        if cs:
            rows.append((f"A$_c$/A$_m$ = {ratio:g}", cs))
    if not rows:
        return None
    return _grid(ds, results, rows, "σ$_{11}$ at the final step on x$_3$ = 0, network cell")
