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

from netfem.analysis.dataset import network_cell_pairs, paper_cases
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


def _grid(ds, results, columns, rows, title, scale_groups=None):
    """columns: the column labels; rows: list of (row label, {column label: case});
    scale_groups: one key per row, rows with the same key share a colour scale (default: one per row).

    A case sits in its own column (a row without it shows "not run" there), so a
    column is one model whatever ran. One colour scale per row (1st-99th
    percentile of the row's elements): the network rows carry several times the
    continuum's stresses (and the stiffer matrix several times the others'), so a
    shared scale saturates them and leaves the other rows in one colour.
    """
    cols = len(columns)
    groups = list(range(len(rows))) if scale_groups is None else list(scale_groups)
    limits = {}
    for g in dict.fromkeys(groups):
        v = np.concatenate([seed_mean(ds, c, "element_stress_11")[-1] for (_, cs), gr in zip(rows, groups)
                            if gr == g for c in cs.values()])
        v = v[np.isfinite(v)]
        limits[g] = tuple(np.percentile(v, [1, 99])) if v.size else (0.0, 1.0)
    fig, axes = figure(max(4.0, 1.9 * cols + 1.6), 1.9 * len(rows) + 0.3, ncols=cols, nrows=len(rows))
    for r, (row_label, cs) in enumerate(rows):
        vmin, vmax = limits[groups[r]]
        pc = None
        for k, col_label in enumerate(columns):
            ax = axes[r][k]
            if r == 0:
                ax.set_title(col_label, fontsize=8)
            if col_label not in cs:
                ax.set_xticks([])
                ax.set_yticks([])
                for side in ax.spines.values():
                    side.set_visible(False)
                ax.text(0.5, 0.5, "not run", ha="center", va="center", color="0.5", fontsize=8,
                        transform=ax.transAxes)
            else:
                pc = _panel(ax, ds, results, cs[col_label], vmin, vmax)
                if r == len(rows) - 1:
                    ax.set_xlabel("x$_1$")
            if k == 0:
                ax.set_ylabel(f"{row_label}\nx$_2$")
        # the scale clips the 1 % tails: the arrows say so
        fig.colorbar(pc, ax=list(axes[r]), shrink=0.9, label="σ$_{11}$ (kPa)", extend="both")
    fig.suptitle(title, fontsize=9)
    return fig


def _fraction_label(fraction: float) -> str:
    return f"{100 * fraction:.0f} % cell"


def plot_rigid(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    if "element_stress_11" not in ds:
        return None
    rows = []
    for matrix in ("linear", "neohookean", "network"):
        cs = [c for c in cases_where(ds, matrix=matrix, cell_model="rigid") if has_runs(ds, c)]
        if cs:
            rows.append((MATRIX_LABELS[matrix], {_fraction_label(float(ds["cell_fraction"].sel(case=c))): c for c in cs}))
    if not rows:
        return None
    fractions = sorted({float(ds["cell_fraction"].sel(case=c)) for _, cs in rows for c in cs.values()})
    columns = [_fraction_label(f) for f in fractions]
    # the two continuum rows share one scale (their fields nearly coincide); the network has its own
    groups = ["network" if label == MATRIX_LABELS["network"] else "continuum" for label, _ in rows]
    return _grid(ds, results, columns, rows, "σ$_{11}$ at the final step on x$_3$ = 0, rigid cell removed",
                 scale_groups=groups)


def plot_deformable(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    if "element_stress_11" not in ds:
        return None
    pairs = network_cell_pairs(ds)
    rows, present = [], set()
    for ratio in sorted(pairs, reverse=True):
        cs = {PRESSURE_LABELS[p]: pairs[ratio][p] for p in ("none", "incompressible", "bulk") if p in pairs[ratio]}
        present.update(pairs[ratio])
        rows.append((f"A$_c$/A$_m$ = {ratio:g}", cs))
    if not rows:
        return None
    columns = [PRESSURE_LABELS[p] for p in ("none", "incompressible", "bulk") if p in present]
    return _grid(ds, results, columns, rows, "σ$_{11}$ at the final step on x$_3$ = 0, network cell")
