"""Fig. 2 (rigid cell) and Fig. 5 (deformable cells): σ11 on the symmetry plane x3 = 0.

Each panel shows the element-mean Cauchy σ11 at the final step on the elements
of the 1-2 symmetry plane (deformed), averaged over the case's runs (the same
mesh for every seed). Rigid cells are removed for clarity, as in the paper; the
stretch direction 1 points right, the free lateral direction 2 up. A thin dashed
line on every map is the undeformed outline of the box and the cell.

Fig. 2 starts, as the paper's does, with the undeformed meshes: one per cell
fraction, the element edges of the x3 = 0 face, the cell's elements shaded.
"""

from __future__ import annotations

import matplotlib.cm
import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection, PolyCollection

from netfem.analysis.dataset import network_cell_pairs, paper_cases
from netfem.analysis.figures._data import cases_where, has_runs, open_run, seed_mean, symmetry_face_polygons
from netfem.analysis.figures.style import MATRIX_LABELS, PRESSURE_LABELS, figure


CELL_GREY = "0.78"


def _frame(ax):
    ax.set_xlim(0, 1.12)
    ax.set_ylim(0, 1.02)
    ax.set_aspect("equal")
    ax.set_xticks([0, 1])
    ax.set_yticks([0, 1])


def outline_segments(polys: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """Segments (k, 2, 2) of a face set's outline: the edges that only one face has (the box, or
    the box minus the cell) and the edges between a cell face (``cell`` true) and a matrix face."""
    owners: dict[tuple, list[int]] = {}
    points: dict[tuple, np.ndarray] = {}
    for f, poly in enumerate(polys):
        for a, b in zip(range(4), (1, 2, 3, 0)):
            key = tuple(sorted((tuple(np.round(poly[a], 9)), tuple(np.round(poly[b], 9)))))
            owners.setdefault(key, []).append(f)
            points[key] = np.array([poly[a], poly[b]])
    segs = [points[k] for k, fs in owners.items()
            if len(fs) == 1 or (len(fs) == 2 and cell[fs[0]] != cell[fs[1]])]
    return np.array(segs).reshape(-1, 2, 2)


def _undeformed_outline(run) -> np.ndarray:
    polys, elems = symmetry_face_polygons(run, axis=2, deformed_step=None)
    return outline_segments(polys, run["element_region"].values[elems] == 1)


def _panel(ax, ds, results, case, vmin, vmax, cmap="viridis"):
    run = open_run(ds, results, case)
    polys, elems = symmetry_face_polygons(run, axis=2)
    s11 = seed_mean(ds, case, "element_stress_11")[-1]     # (element,) at the final step
    values = s11[elems]
    shown = np.isfinite(values)
    pc = PolyCollection(polys[shown], array=values[shown], cmap=cmap, edgecolors="face", linewidths=0.2)
    pc.set_clim(vmin, vmax)
    ax.add_collection(pc)
    ax.add_collection(LineCollection(_undeformed_outline(run), colors="0.35", linewidths=0.6,
                                     linestyles=(0, (2, 1.5))))
    _frame(ax)
    return pc


def _mesh_panel(ax, run):
    """The undeformed x3 = 0 face: element edges, the cell's elements shaded."""
    polys, elems = symmetry_face_polygons(run, axis=2, deformed_step=None)
    cell = run["element_region"].values[elems] == 1
    ax.add_collection(PolyCollection(polys, facecolors=np.where(cell, CELL_GREY, "white"),
                                     edgecolors="k", linewidths=0.35))
    if cell.any():
        r = np.linalg.norm(polys[cell].reshape(-1, 2), axis=1).max()
        ax.text(0.5 * r, 0.5 * r, "cell", ha="center", va="center", fontsize=7,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
    _frame(ax)


def scale_limits(values: np.ndarray, clip: bool) -> tuple[float, float]:
    """(vmin, vmax) of a colour scale over the finite ``values``: their 1st-99th percentile with ``clip``, else
    their whole range; (0, 1) without a finite value."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return 0.0, 1.0
    lo, hi = np.percentile(v, [1, 99]) if clip else (v.min(), v.max())
    return float(lo), float(hi)


def _grid(ds, results, columns, rows, title, scale_groups=None, meshes=None, clip=True):
    """columns: the column labels; rows: list of (row label, {column label: case});
    scale_groups: one key per row, rows with the same key share a colour scale (default: one per row);
    meshes: {column label: case} whose undeformed mesh is drawn in a first row (none without);
    clip: a scale spans the 1st-99th percentile of its elements (the tails clipped, the colour bar's arrows
    say so), else their whole range (no value hidden).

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
        limits[g] = scale_limits(v, clip)
    top = 1 if meshes else 0
    n_rows = len(rows) + top
    fig, all_axes = figure(max(4.0, 1.9 * cols + 1.6), 1.9 * n_rows + 0.3, ncols=cols, nrows=n_rows)
    if meshes:
        for k, col_label in enumerate(columns):
            ax = all_axes[0][k]
            ax.set_title(col_label, fontsize=8)
            if col_label in meshes:
                _mesh_panel(ax, open_run(ds, results, meshes[col_label]))
            else:
                ax.axis("off")
            if k == 0:
                ax.set_ylabel("undeformed mesh\nx$_2$")
        # the mesh row has no colour bar: an invisible one keeps its panels as wide as the maps'
        sm = fig.colorbar(matplotlib.cm.ScalarMappable(), ax=list(all_axes[0]), shrink=0.9)
        sm.ax.set_visible(False)
    axes = all_axes[top:]
    for r, (row_label, cs) in enumerate(rows):
        vmin, vmax = limits[groups[r]]
        pc = None
        for k, col_label in enumerate(columns):
            ax = axes[r][k]
            if r == 0 and not meshes:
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
        # a clipped scale leaves out the 1 % tails: the arrows say so
        fig.colorbar(pc, ax=list(axes[r]), shrink=0.9, label="σ$_{11}$ (kPa)", extend="both" if clip else "neither")
    fig.suptitle(title, fontsize=9)
    return fig


def _fraction_label(fraction: float) -> str:
    return f"{100 * fraction:.0f} % cell"


def plot_rigid(ds: xr.Dataset, results="results", shared_scale: bool = False):
    """Fig. 2: one colour scale for the two continuum rows and one for the network's (the network carries
    a fraction of their stresses, so one shared scale would leave it in one colour); with ``shared_scale``,
    the version the paper's comparison asks for: every row on one scale spanning all values, unclipped."""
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
    if shared_scale:
        groups = ["all"] * len(rows)
    # the undeformed mesh of each fraction from any of its cases (every matrix meshes a fraction alike)
    meshes = {}
    for _, cs in rows:
        for col_label, c in cs.items():
            meshes.setdefault(col_label, c)
    title = "undeformed meshes, and σ$_{11}$ at the final step\non x$_3$ = 0 (rigid cell removed)"
    if shared_scale:
        title += ",\none colour scale for every matrix, unclipped"
    return _grid(ds, results, columns, rows, title, scale_groups=groups, meshes=meshes, clip=not shared_scale)


def plot_rigid_shared_scale(ds: xr.Dataset, results="results"):
    """Fig. 2 with the continuum and network matrices on one unclipped colour scale (:func:`plot_rigid`)."""
    return plot_rigid(ds, results, shared_scale=True)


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
