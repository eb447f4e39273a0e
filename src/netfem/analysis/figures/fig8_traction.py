"""Fig. 8: normal traction n·σ·n on the cell surface at the final step.

Columns: compressible cell (network stress), incompressible cell (network
stress), incompressible cell (network stress − pressure, the total). Rows:
stiffness ratios. Averaged over the runs (same mesh); drawn on the reference
cell surface seen from the first octant, mirrored so that the stretch direction 1
points right (2 left, 3 up; each direction named at its pole).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import open_run, seed_mean
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import figure


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs or "cell_traction_network" not in ds:
        return None
    ratios = sorted(pairs, reverse=True)
    columns = [("none", "network", "compressible: network"),
               ("incompressible", "network", "incompressible: network"),
               ("incompressible", "total", "incompressible: network − p")]
    panels = []
    for ratio in ratios:
        row = []
        for pressure, part, title in columns:
            case = pairs[ratio].get(pressure)
            if case is None:
                row.append(None)
                continue
            t = seed_mean(ds, case, "cell_traction_network")[-1]
            if part == "total":
                t = t + seed_mean(ds, case, "cell_traction_pressure")[-1]
            run = open_run(ds, results, case)
            quads = run["cell_surface_quads"].values
            X = run["reference_coordinates"].values
            row.append((title, X[quads], t[:quads.shape[0]]))
        panels.append(row)
    fig, axes = figure(7.0, 2.3 * len(ratios), ncols=3, nrows=len(ratios), subplot_kw={"projection": "3d"})
    for r, (ratio, row) in enumerate(zip(ratios, panels)):
        # one symmetric colour scale per row (stiffness ratio): the stiffer cell's tractions are several times
        # the others', a shared scale leaves the equal-stiffness row nearly white
        vals = np.concatenate([p[2] for p in row if p is not None] or [np.array([1.0])])
        lim = float(np.nanpercentile(np.abs(vals), 98)) or 1.0
        coll = None
        for k, panel in enumerate(row):
            ax = axes[r][k]
            # column titles and row labels also where a case has not run (an empty panel says so)
            ax.set_title(columns[k][2] if r == 0 else "", fontsize=8)
            if k == 0:
                ax.text2D(-0.2, 0.5, f"A$_c$/A$_m$ = {ratio:g}", transform=ax.transAxes, rotation=90,
                          va="center", fontsize=8)
            if panel is None:
                ax.axis("off")
                ax.text2D(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", va="center", fontsize=8,
                          color="0.5")
                continue
            _, polys, t = panel
            # seen from the first octant with z up, a right-handed (x1, x2, x3) puts direction 1 on the left;
            # plotting (x2, x1, x3) mirrors the picture so that the stretch direction 1 points right
            coll = Poly3DCollection(polys[..., [1, 0, 2]], array=t, cmap="RdBu_r", edgecolor="k", linewidths=0.1)
            coll.set_clim(-lim, lim)
            ax.add_collection3d(coll)
            rmax = np.abs(polys).max()
            ax.set_xlim(0, rmax), ax.set_ylim(0, rmax), ax.set_zlim(0, rmax)
            ax.view_init(elev=25, azim=35)
            ax.set_box_aspect((1, 1, 1))
            ax.set_axis_off()
            # the directions named at the surface's own poles (axis-edge labels sit far from them)
            for (px, py, pz), name in (((0, 1.12, 0), "1"), ((1.12, 0, 0), "2"), ((0, 0, 1.08), "3")):
                ax.text(px * rmax, py * rmax, pz * rmax, name, fontsize=8, ha="center", va="center")
        if coll is not None:
            fig.colorbar(coll, ax=list(axes[r]), shrink=0.8, label="n·σ·n (kPa)")
    fig.suptitle("normal traction on the cell surface at the final step (> 0: tension)", fontsize=9)
    return fig
