"""Fig. 6: (a) a representative cell RVE's fibers coloured by stretch at the snapshot strains
(compressible vs incompressible cell), (b) ⟨Ω11⟩ and ⟨Ω33⟩ of the cell elements vs strain.

(a) draws the run's representative cell RVE (the cell element nearest the cell
centre, Gauss point 0; see ``netfem.study.output``) of the first seed. (b)
averages each cell element's Ω over the runs, then shows mean and 95 % CI over
the cell elements (the paper's n = 112 on the coarse mesh).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.colors import TwoSlopeNorm
from matplotlib.lines import Line2D

from netfem.analysis.dataset import network_cell_pairs, paper_cases
from netfem.analysis.figures._data import open_run, seed_mean
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.statistics import mean_ci_band


def _pairs(ds):
    """{stiffness ratio: {pressure: case}} of the network-cell cases with runs on the deformable-cell mesh."""
    return network_cell_pairs(ds)


def plot_rve(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    ratio = 1.0 if 1.0 in pairs else (next(iter(pairs)) if pairs else None)
    if ratio is None:
        return None
    rows = [(p, pairs[ratio][p]) for p in ("none", "incompressible") if p in pairs[ratio]]
    runs = [(p, open_run(ds, results, c)) for p, c in rows]
    runs = [(p, r) for p, r in runs if "rve_fiber_stretch" in r]
    if not runs:
        return None
    n_snap = max(r.sizes["snapshot"] for _, r in runs)
    fig, axes = figure(2.0 * n_snap + 1.2, 2.0 * len(runs) + 0.5, ncols=n_snap, nrows=len(runs))
    lam = np.concatenate([r["rve_fiber_stretch"].values.ravel() for _, r in runs])
    vmin, vmax = np.nanpercentile(lam, [1, 99])
    # diverging about λ = 1: compressed fibers blue, unloaded grey, stretched red (as the paper's Fig. 6a reads)
    norm = TwoSlopeNorm(vcenter=1.0, vmin=min(vmin, 1.0 - 1e-6), vmax=max(vmax, 1.0 + 1e-6))
    lc = None
    for row, (pressure, run) in enumerate(runs):
        fib = run["rve_fiber_nodes"].values
        for k in range(n_snap):
            ax = axes[row][k]
            if k >= run.sizes["snapshot"]:
                ax.axis("off")
                continue
            x = run["rve_node_position"].isel(snapshot=k).values
            lam_k = run["rve_fiber_stretch"].isel(snapshot=k).values
            # the most stretched or compressed fibers drawn last, over the ~unloaded ones they cross
            order = np.argsort(np.abs(np.nan_to_num(lam_k - 1.0)))
            # projection on the 1-3 plane: stretch direction right, compressed direction up
            segs = np.stack([x[fib[order, 0]][:, [0, 2]], x[fib[order, 1]][:, [0, 2]]], axis=1)
            lc = LineCollection(segs, array=lam_k[order], cmap="coolwarm", norm=norm, linewidths=0.9,
                                capstyle="round")
            ax.add_collection(lc)
            # the deformed RVE's outline (its boundary crosslinks lie on the faces)
            (x0, z0), (x1, z1) = x[:, [0, 2]].min(axis=0), x[:, [0, 2]].max(axis=0)
            ax.plot([x0, x1, x1, x0, x0], [z0, z0, z1, z1, z0], color="0.55", lw=0.6, ls=(0, (3, 2)))
            ax.set_xlim(-0.62, 0.62)
            ax.set_ylim(-0.62, 0.62)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            for side in ax.spines.values():
                side.set_visible(False)
            strain = float(run["rve_snapshot_strain"].isel(snapshot=k))
            ax.set_title(f"{100 * strain:.3g} % strain", fontsize=8)
            if row == len(runs) - 1:
                ax.set_xlabel("x$_1$ (stretch) →", fontsize=8)
            if k == 0:
                ax.set_ylabel(f"{PRESSURE_LABELS[pressure]} cell\n\nx$_3$ →", fontsize=8)
    cbar = fig.colorbar(lc, ax=axes, shrink=0.7, label="fiber stretch λ$_f$ (current / rest length)",
                        extend="both")
    cbar.ax.axhline(1.0, color="k", lw=0.6)
    fig.suptitle(f"representative cell RVE (A$_c$/A$_m$ = {ratio:g}), fibers projected on the 1-3 plane",
                 fontsize=9)
    return fig


def plot_omega(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs or "element_omega_11" not in ds:
        return None
    ratios = sorted(pairs, reverse=True)
    fig, axes = figure(7.0, 2.4, ncols=len(ratios), sharey=True)
    for ax, ratio in zip(axes[0], ratios):
        for pressure, ls in (("none", "-"), ("incompressible", "--"), ("bulk", ":")):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            region = ds["element_region"].sel(case=case).values
            strain = 100 * seed_mean(ds, case, "engineering_strain")
            for comp, colour in (("element_omega_11", "#d62728"), ("element_omega_33", "#1f77b4")):
                per_elem = seed_mean(ds, case, comp)[:, region == 1]      # (step, cell element)
                mean, hw = mean_ci_band(per_elem.T, axis=0)
                ax.fill_between(strain, mean - hw, mean + hw, color=colour, alpha=0.15, lw=0)
                ax.plot(strain, mean, color=colour, ls=ls)
        ax.axhline(1 / 3, color="0.6", lw=0.8, ls=":")
        ax.set_title(f"A$_c$/A$_m$ = {ratio:g}")
        ax.set_xlabel("engineering strain (%)")
    axes[0][0].set_ylabel("cell-element mean Ω")
    # one legend for all panels: colour = component, line style = pressure model (those drawn anywhere)
    shown = [p for p in ("none", "incompressible", "bulk") if any(p in pairs[r] for r in ratios)]
    styles = {"none": "-", "incompressible": "--", "bulk": ":"}
    handles = [Line2D([], [], color="#d62728", label="Ω11"), Line2D([], [], color="#1f77b4", label="Ω33")]
    handles += [Line2D([], [], color="k", ls=styles[p], label=PRESSURE_LABELS[p]) for p in shown]
    fig.legend(handles=handles, loc="outside upper center", ncols=len(handles), frameon=False, fontsize=8)
    return fig
