"""Fig. 7: composite ν* at the final step by stiffness ratio and cell pressure model.

Bars: mean over runs; error bars: 95 % CI. ``*`` above a pair: compressible vs
incompressible differ (two-tailed t-test, p < 0.05); ``#``: a Bonferroni-adjusted
difference between stiffness ratios within one pressure model (after the ANOVA).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import final_mean_ci
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.study_statistics import fig7_rows

COLOURS = {"none": "#9ecae1", "incompressible": "#3182bd", "bulk": "#c6dbef"}


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs:
        return None
    rows = fig7_rows(ds)
    ratios = sorted(pairs, reverse=True)
    pressures = [p for p in ("none", "bulk", "incompressible") if any(p in pairs[r] for r in ratios)]
    width = 0.8 / len(pressures)
    fig, axes = figure(4.2, 2.6)
    ax = axes[0][0]
    tops = {}
    for j, pressure in enumerate(pressures):
        for i, ratio in enumerate(ratios):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            m, hw, n = final_mean_ci(ds, case, "composite_poisson_ratio")
            x = i + (j - (len(pressures) - 1) / 2) * width
            ax.bar(x, m, width, yerr=hw, capsize=2, color=COLOURS[pressure],
                   label=PRESSURE_LABELS[pressure] if i == 0 else None, edgecolor="k", lw=0.5)
            tops[ratio, pressure] = (x, m + (hw if np.isfinite(hw) else 0))
    notes = []
    for r in rows:
        if r.get("test", "").startswith("Bonferroni") and r.get("significant"):
            notes.append(f"# {r['group_a']} vs {r['group_b']}: p = {r['p_value']:.3g}")
        if r.get("test", "").startswith("t-test") and r.get("significant"):
            ratio = r["stiffness_ratio"]
            xs = [tops[ratio, p][0] for p in ("none", "incompressible") if (ratio, p) in tops]
            y = max(tops[ratio, p][1] for p in ("none", "incompressible") if (ratio, p) in tops)
            ax.annotate("*", (np.mean(xs), y), ha="center", va="bottom", fontsize=12)
    if notes:
        ax.set_title("\n".join(notes), fontsize=6, loc="left")
    ax.set_xticks(range(len(ratios)))
    ax.set_xticklabels([f"A$_c$/A$_m$ = {r:g}" for r in ratios])
    ax.set_ylabel("ν* at the final step")
    ax.legend(frameon=False, fontsize=7)
    return fig
