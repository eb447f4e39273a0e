"""Fig. 3: composite Cauchy σ11 vs engineering strain, per rigid-cell fraction.

One panel per cell fraction; one curve per matrix model. Network matrices have
several runs: the line is their mean, the band the 95 % confidence interval
(t distribution, n = runs), as in the paper.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.figures.style import MATRIX_COLOURS, MATRIX_LABELS, MATRIX_LINES, figure
from netfem.analysis.statistics import mean_ci_band
from netfem.analysis.dataset import paper_cases


def _curves(ds: xr.Dataset, case: str):
    ok = ds["has_run"].sel(case=case).values
    strain = ds["engineering_strain"].sel(case=case).values[ok]
    stress = ds["composite_stress_11"].sel(case=case).values[ok]
    return strain, stress


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    cases = [str(c) for c in ds["case"].values
             if ds["cell_model"].sel(case=c).item() in ("none", "rigid")]
    if not cases or "composite_stress_11" not in ds:
        return None
    fractions = sorted({float(ds["cell_fraction"].sel(case=c)) for c in cases})
    fig, axes = figure(7.0, 2.4, ncols=len(fractions), sharey=True)
    for ax, frac in zip(axes[0], fractions):
        for c in cases:
            if float(ds["cell_fraction"].sel(case=c)) != frac:
                continue
            matrix = ds["matrix"].sel(case=c).item()
            strain, stress = _curves(ds, c)
            if strain.size == 0:
                continue
            colour = MATRIX_COLOURS.get(matrix, "k")
            x = 100 * strain[0]
            if stress.shape[0] >= 2:
                mean, hw = mean_ci_band(stress, axis=0)
                ax.fill_between(x, mean - hw, mean + hw, color=colour, alpha=0.25, lw=0)
                ax.plot(x, mean, color=colour, label=f"{MATRIX_LABELS.get(matrix, matrix)} (n={stress.shape[0]})")
            else:
                ax.plot(x, stress[0], color=colour, ls=MATRIX_LINES.get(matrix, "-"), label=MATRIX_LABELS.get(matrix, matrix))
        ax.set_title(f"{100 * frac:.0f} % cell")
        ax.set_xlabel("engineering strain (%)")
        ax.set_xlim(0, None)
    # shared y axis: fit the largest curve of any panel
    top = max(ax.dataLim.y1 for ax in axes[0])
    axes[0][0].set_ylim(0, 1.05 * top)
    axes[0][0].set_ylabel("Cauchy σ$_{11}$ (kPa)")
    # inside the first panel, above its curves (they start at 0 and stay below the top-left corner)
    axes[0][0].legend(loc="upper left", frameon=False, fontsize=6.5, handlelength=1.6, borderaxespad=0.3)
    return fig
