"""Fig. 8: normal traction n·σ·n on the cell surface at the final step.

Columns: compressible cell (network stress), incompressible cell (network
stress), incompressible cell (network stress − pressure, the total). Rows:
stiffness ratios. Each quad's traction is averaged over the runs (same mesh);
drawn on the reference cell surface seen from the first octant, mirrored so that
the stretch direction 1 points right (2 left, 3 up; each direction named at its pole).

Regions (paper §3.2), from each quad's reference outward normal n
(``_data.cell_surface_regions``): A where |n1| is its largest component (facing
the stretch direction 1), B where |n2| is (facing 2), C where |n3| is (facing 3);
their borders are drawn and each is lettered.

One colour scale for all panels, symmetric-logarithmic and centred at 0 with a
diverging map: linear within ±``linthresh`` (a power of ten, 1/10 to 1/100 of
the largest |traction|), logarithmic beyond, so that the small tractions of the
compressible cell show their sign beside the incompressible cell's large ones
while a traction a hundredth of the largest stays faint.
"""

from __future__ import annotations

import matplotlib.patheffects as pe
import numpy as np
import xarray as xr
from matplotlib.colors import SymLogNorm
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import REGION_NAMES, cell_surface_regions, open_run, quad_normals, seed_mean
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import figure

COLUMNS = (("none", "network", "compressible: network"),
           ("incompressible", "network", "incompressible: network"),
           ("incompressible", "total", "incompressible: network − p"))


def traction_norm(values) -> SymLogNorm:
    """The symmetric-log scale of the figure: ±max |value|, linear within ±linthresh."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    lim = float(v.max()) if v.size and v.max() > 0 else 1.0
    # linear within a tenth of the largest |traction| (rounded down to a power of ten): a traction a hundredth of
    # the largest stays faint, so −0.01 kPa does not look like −1 kPa, and its sign still shows
    linthresh = 10.0 ** np.floor(np.log10(lim / 10.0))
    return SymLogNorm(linthresh=linthresh, linscale=1.0, vmin=-lim, vmax=lim, base=10)


def _ticks(norm: SymLogNorm) -> list[float]:
    lim, lt = norm.vmax, norm.linthresh
    pos = [lt * 10.0 ** k for k in range(0, 8) if lt * 10.0 ** k <= lim * 1.0001]
    return [-p for p in reversed(pos)] + [0.0] + pos


def region_borders(corners: np.ndarray, regions: np.ndarray) -> np.ndarray:
    """Segments (k, 2, 3): the quad edges shared by two quads of different regions."""
    owners: dict[tuple, list[int]] = {}
    points: dict[tuple, np.ndarray] = {}
    for q, quad in enumerate(corners):
        for a, b in zip(range(4), (1, 2, 3, 0)):
            key = tuple(sorted((tuple(np.round(quad[a], 9)), tuple(np.round(quad[b], 9)))))
            owners.setdefault(key, []).append(q)
            points[key] = np.array([quad[a], quad[b]])
    segs = [points[k] for k, qs in owners.items() if len(qs) == 2 and regions[qs[0]] != regions[qs[1]]]
    return np.array(segs).reshape(-1, 2, 3)


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs or "cell_traction_network" not in ds:
        return None
    ratios = sorted(pairs, reverse=True)
    panels = []
    for ratio in ratios:
        row = []
        for pressure, part, title in COLUMNS:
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
    shown = [p[2] for row in panels for p in row if p is not None]
    if not shown:
        return None
    norm = traction_norm(np.concatenate(shown))
    fig, axes = figure(7.0, 2.3 * len(ratios) + 0.4, ncols=3, nrows=len(ratios), subplot_kw={"projection": "3d"})
    coll = None
    for r, (ratio, row) in enumerate(zip(ratios, panels)):
        for k, panel in enumerate(row):
            ax = axes[r][k]
            # column titles and row labels also where a case has not run (an empty panel says so)
            ax.set_title(COLUMNS[k][2] if r == 0 else "", fontsize=8)
            if k == 0:
                ax.text2D(-0.2, 0.5, f"A$_c$/A$_m$ = {ratio:g}", transform=ax.transAxes, rotation=90,
                          va="center", fontsize=8)
            if panel is None:
                ax.axis("off")
                ax.text2D(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", va="center", fontsize=8,
                          color="0.5")
                continue
            _, corners, t = panel
            # seen from the first octant with z up, a right-handed (x1, x2, x3) puts direction 1 on the left;
            # plotting (x2, x1, x3) mirrors the picture so that the stretch direction 1 points right
            swap = [1, 0, 2]
            coll = Poly3DCollection(corners[..., swap], array=t, cmap="RdBu_r", norm=norm, edgecolor="0.3",
                                    linewidths=0.1, zorder=1)
            # the whole surface faces the viewer: draw in the order added (borders and letters over the quads)
            ax.computed_zorder = False
            ax.add_collection3d(coll)
            regions = cell_surface_regions(corners)
            borders = region_borders(corners, regions)
            if borders.size:
                ax.add_collection3d(Line3DCollection(borders[..., swap], colors="k", linewidths=1.3, zorder=2))
            rmax = np.abs(corners).max()
            normals = quad_normals(corners)
            for g, name in enumerate(REGION_NAMES):
                if not np.any(regions == g):
                    continue
                d = normals[regions == g].mean(axis=0)
                d = 1.02 * rmax * d / np.linalg.norm(d)
                ax.text(*d[swap], name, fontsize=9, fontweight="bold", ha="center", va="center", zorder=10,
                        path_effects=[pe.withStroke(linewidth=2, foreground="white")])
            ax.set_xlim(0, rmax), ax.set_ylim(0, rmax), ax.set_zlim(0, rmax)
            ax.view_init(elev=25, azim=35)
            ax.set_box_aspect((1, 1, 1))
            ax.set_axis_off()
            # the directions named at the surface's own poles (axis-edge labels sit far from them)
            for (px, py, pz), name in (((0, 1.12, 0), "1"), ((1.12, 0, 0), "2"), ((0, 0, 1.08), "3")):
                ax.text(px * rmax, py * rmax, pz * rmax, name, fontsize=8, ha="center", va="center", color="0.3")
    cbar = fig.colorbar(coll, ax=axes, shrink=0.6, ticks=_ticks(norm), extend="neither")
    cbar.set_label("n·σ·n (kPa)")
    cbar.ax.set_yticklabels([f"{v:g}" for v in _ticks(norm)])
    fig.suptitle("normal traction on the cell surface at the final step (> 0: tension, < 0: compression)\n"
                 f"one symmetric-log colour scale, linear within ±{norm.linthresh:g} kPa", fontsize=9)
    return fig
