"""Fig. 7: composite ν* at the final step by stiffness ratio and cell pressure model.

Bars: mean over runs; error bars: 95 % CI. ``*`` above a pair: compressible vs
incompressible differ (two-tailed t-test, p < 0.05); a bracket with ``#`` and its
Bonferroni-adjusted p: two stiffness ratios differ within one pressure model (after the ANOVA).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import final_mean_ci
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.study_statistics import fig7_rows

# light blue, dark blue, and green for the bulk-modulus cell (a third blue was hard to tell from the first)
COLOURS = {"none": "#9ecae1", "incompressible": "#3182bd", "bulk": "#a1d99b"}


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs:
        return None
    rows = fig7_rows(ds)
    ratios = sorted(pairs, reverse=True)
    pressures = [p for p in ("none", "bulk", "incompressible") if any(p in pairs[r] for r in ratios)]
    width = 0.8 / len(pressures)
    fig, axes = figure(4.2, 2.8)
    ax = axes[0][0]
    tops = {}    # (ratio, pressure) -> (bar centre, top of its error bar)
    at = {}      # case -> the same
    labelled = set()
    for j, pressure in enumerate(pressures):
        for i, ratio in enumerate(ratios):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            m, hw, n = final_mean_ci(ds, case, "composite_poisson_ratio")
            x = i + (j - (len(pressures) - 1) / 2) * width
            # label the first bar drawn of each model (not the first ratio's: it may not have run)
            ax.bar(x, m, width, yerr=hw, capsize=2, color=COLOURS[pressure],
                   label=None if pressure in labelled else PRESSURE_LABELS[pressure], edgecolor="k", lw=0.5)
            labelled.add(pressure)
            tops[ratio, pressure] = at[case] = (x, m + (hw if np.isfinite(hw) else 0))
    y_max = max((t for _, t in tops.values() if np.isfinite(t)), default=1.0)
    step = 0.08 * y_max
    level = y_max + 0.5 * step
    for r in rows:
        test = r.get("test", "")
        if test.startswith("t-test") and r.get("significant"):
            ratio = r["stiffness_ratio"]
            xs = [tops[ratio, p][0] for p in ("none", "incompressible") if (ratio, p) in tops]
            y = max(tops[ratio, p][1] for p in ("none", "incompressible") if (ratio, p) in tops)
            ax.annotate("*", (np.mean(xs), y), ha="center", va="bottom", fontsize=12)
    # Bonferroni-significant pairs within one pressure model: a bracket over the two bars, "#" and p;
    # narrow brackets below wide ones, so no bracket's leg crosses another's label
    brackets = sorted((sorted((at[r["group_a"]][0], at[r["group_b"]][0])), r["p_value"]) for r in rows
                      if r.get("test", "").startswith("Bonferroni") and r.get("significant")
                      and r["group_a"] in at and r["group_b"] in at)
    brackets.sort(key=lambda b: b[0][1] - b[0][0])
    for (xa, xb), p_value in brackets:
        level += step
        ax.plot([xa, xa, xb, xb], [level - 0.3 * step, level, level, level - 0.3 * step], color="k", lw=0.7)
        ax.text(0.5 * (xa + xb), level, f"# p = {p_value:.2g}", ha="center", va="bottom", fontsize=7)
    ax.set_ylim(0, level + 1.5 * step)
    ax.set_xticks(range(len(ratios)))
    ax.set_xticklabels([f"A$_c$/A$_m$ = {r:g}" for r in ratios])
    ax.set_ylabel("ν* at the final step")
    fig.legend(loc="outside upper center", ncols=len(pressures), frameon=False, fontsize=8)
    return fig
