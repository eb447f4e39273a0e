"""Beyond the paper: (1) cells with a finite bulk modulus between the compressible and
incompressible extremes; (2) the mesh-refinement check of the deformable-cell study.

(1) σ11-strain of the composite and mean σ11 of the cell elements for the three
pressure models, per stiffness ratio (the Discussion's hypothesis: a moderately
compressible cell lies between the extremes). (2) σ11-strain of the same case
on the coarse and the fine mesh, mean and 95 % CI over runs, with the mean
relative difference of the curves (paper: < 3 %).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import cases_where, has_runs, seed_mean
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.statistics import mean_ci_band

LINES = {"none": "-", "bulk": "-.", "incompressible": "--"}


def plot_bulk(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = {r: v for r, v in _pairs(ds).items() if "bulk" in v}
    if not pairs:
        return None
    ratios = sorted(pairs, reverse=True)
    fig, axes = figure(7.0, 4.4, ncols=len(ratios), nrows=2, sharex=True)
    for k, ratio in enumerate(ratios):
        for pressure in ("none", "bulk", "incompressible"):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            strain = 100 * seed_mean(ds, case, "engineering_strain")
            axes[0][k].plot(strain, seed_mean(ds, case, "composite_stress_11"), ls=LINES[pressure], color="k",
                            label=PRESSURE_LABELS[pressure])
            region = ds["element_region"].sel(case=case).values
            cell_s11 = np.nanmean(seed_mean(ds, case, "element_stress_11")[:, region == 1], axis=1)
            axes[1][k].plot(strain, cell_s11, ls=LINES[pressure], color="#d62728")
        axes[0][k].set_title(f"A$_c$/A$_m$ = {ratio:g}")
        axes[1][k].set_xlabel("engineering strain (%)")
    axes[0][0].set_ylabel("composite σ$_{11}$ (kPa)")
    axes[1][0].set_ylabel("cell-element mean σ$_{11}$ (kPa)")
    axes[0][0].legend(frameon=False, fontsize=7)
    return fig


def refinement_difference(ds: xr.Dataset, coarse: str, fine: str, seed: int | None = None) -> float:
    """Mean over steps 1.. of |σ11_fine − σ11_coarse| / σ11_coarse: of the run means, or with ``seed`` (an index
    along ``seed``) of that seed's two runs (the same pool on both meshes)."""
    if seed is None:
        a = seed_mean(ds, coarse, "composite_stress_11")[1:]
        b = seed_mean(ds, fine, "composite_stress_11")[1:]
    else:
        a = ds["composite_stress_11"].sel(case=coarse).isel(seed=seed).values[1:]
        b = ds["composite_stress_11"].sel(case=fine).isel(seed=seed).values[1:]
    return float(np.mean(np.abs(b - a) / np.abs(a)))


def refinement_pair(ds: xr.Dataset):
    """(coarse case, fine case): same model and parameters, different meshes, both run."""
    cases = [c for c in cases_where(ds, cell_model="network") if has_runs(ds, c)]
    keys = ("matrix", "cell_model", "pressure_model", "stiffness_ratio", "cell_fraction")
    for a in cases:
        for b in cases:
            if a != b and all(ds[k].sel(case=a).item() == ds[k].sel(case=b).item() for k in keys) \
                    and ds["n_elements"].sel(case=b) > ds["n_elements"].sel(case=a):
                return a, b
    return None


def plot_refinement(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pair = refinement_pair(ds)
    if pair is None:
        return None
    fig, axes = figure(3.4, 2.6)
    ax = axes[0][0]
    for case, colour in zip(pair, ("#1f77b4", "#d62728")):
        ok = ds["has_run"].sel(case=case).values
        stress = ds["composite_stress_11"].sel(case=case).values[ok]
        strain = 100 * ds["engineering_strain"].sel(case=case).values[ok][0]
        n_el = int(ds["n_elements"].sel(case=case))
        if stress.shape[0] >= 2:
            mean, hw = mean_ci_band(stress, axis=0)
            ax.fill_between(strain, mean - hw, mean + hw, color=colour, alpha=0.2, lw=0)
        else:
            mean = stress[0]
        ax.plot(strain, mean, color=colour, label=f"{case} ({n_el} elements)")
    ax.set_title(f"mean relative difference {100 * refinement_difference(ds, *pair):.1f} % (paper: < 3 %)",
                 fontsize=8)
    ax.set_xlabel("engineering strain (%)")
    ax.set_ylabel("composite σ$_{11}$ (kPa)")
    ax.legend(frameon=False, fontsize=7)
    return fig
