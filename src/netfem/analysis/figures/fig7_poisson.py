"""Fig. 7: composite ν* at the final step by stiffness ratio and cell pressure model.

Markers: mean over runs (seeds); error bars: 95 % CI; small open dots: the
individual runs. The paper draws bars, but its values (and these) lie within
0.80-0.90: bars must start at 0 and then hide the differences the figure is
about, so the y axis spans the data instead. The marks follow the paper's own tests (the
verdict rows of ``study_statistics.fig7_rows``), the tests that decide the findings: a bracket
with ``*`` and its p joins a compressible and an incompressible cell that differ (two-tailed
unpaired t-test on the n = 3 runs of each, p < 0.05); a bracket with ``#`` and its
Bonferroni-adjusted p joins two stiffness ratios of one pressure model that differ (Bonferroni
on the pooled MSE, after the one-way ANOVA). A note inside the axes says so.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import final_mean_ci, final_values
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import PRESSURE_LABELS, figure
from netfem.analysis.study_statistics import POOLED_BONFERRONI, UNPAIRED_T, fig7_rows

# light blue, dark blue, and green for the bulk-modulus cell (a third blue was hard to tell from the first)
COLOURS = {"none": "#6baed6", "incompressible": "#08519c", "bulk": "#31a354"}
MARKERS = {"none": "o", "incompressible": "s", "bulk": "D"}


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs:
        return None
    rows = fig7_rows(ds, tests="paper")
    ratios = sorted(pairs, reverse=True)
    pressures = [p for p in ("none", "bulk", "incompressible") if any(p in pairs[r] for r in ratios)]
    width = 0.8 / len(pressures)
    fig, axes = figure(4.2, 2.8)
    ax = axes[0][0]
    tops = {}    # (ratio, pressure) -> (marker x, top of its error bar or highest run)
    at = {}      # case -> the same
    labelled = set()
    lows = []
    for j, pressure in enumerate(pressures):
        for i, ratio in enumerate(ratios):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            m, hw, n = final_mean_ci(ds, case, "composite_poisson_ratio")
            runs = final_values(ds, case, "composite_poisson_ratio")
            x = i + (j - (len(pressures) - 1) / 2) * width
            # label the first marker drawn of each model (not the first ratio's: it may not have run)
            ax.errorbar(x, m, yerr=hw, capsize=3, color=COLOURS[pressure], marker=MARKERS[pressure], ms=5,
                        lw=1.2, label=None if pressure in labelled else PRESSURE_LABELS[pressure], zorder=3)
            # the runs beside the mean, so that marker and dots do not hide each other
            ax.plot(np.full(runs.size, x + 0.3 * width), runs, ls="none", marker="o", ms=3, mfc="none",
                    mec=COLOURS[pressure], mew=0.7, zorder=2)
            labelled.add(pressure)
            top = max([m + (hw if np.isfinite(hw) else 0.0), *runs])
            lows.append(min([m - (hw if np.isfinite(hw) else 0.0), *runs]))
            tops[ratio, pressure] = at[case] = (x, top)
    if not tops:
        return None
    y_max = max((t for _, t in tops.values() if np.isfinite(t)), default=1.0)
    y_min = min((v for v in lows if np.isfinite(v)), default=0.0)
    # the axis spans the data (not from 0): annotation steps scale with that span
    step = 0.08 * max(y_max - y_min, 0.02)
    level = y_max + 0.5 * step
    star_top = level
    for r in rows:
        test = r.get("test", "")
        if test == UNPAIRED_T and r.get("significant"):
            ratio = r["stiffness_ratio"]
            xs = [tops[ratio, p][0] for p in ("none", "incompressible") if (ratio, p) in tops]
            if len(xs) < 2:
                continue
            # a bracket from the compressible to the incompressible cell, over any marker between them
            y = max(t for (q, _), (_, t) in tops.items() if q == ratio) + 0.4 * step
            ax.plot([xs[0], xs[0], xs[1], xs[1]], [y - 0.3 * step, y, y, y - 0.3 * step], color="k", lw=0.7)
            ax.text(np.mean(xs), y, f"* p = {r['p_value']:.2g}", ha="center", va="bottom", fontsize=7)
            star_top = max(star_top, y + step)
    # Bonferroni-significant pairs within one pressure model: a bracket over the two bars, "#" and p;
    # narrow brackets below wide ones, so no bracket's leg crosses another's label
    brackets = sorted((sorted((at[r["group_a"]][0], at[r["group_b"]][0])), r["p_value"]) for r in rows
                      if r.get("test") == POOLED_BONFERRONI and r.get("significant")
                      and r["group_a"] in at and r["group_b"] in at)
    brackets.sort(key=lambda b: b[0][1] - b[0][0])
    level = max(level, star_top)
    for (xa, xb), p_value in brackets:
        level += step
        ax.plot([xa, xa, xb, xb], [level - 0.3 * step, level, level, level - 0.3 * step], color="k", lw=0.7)
        ax.text(0.5 * (xa + xb), level, f"# p = {p_value:.2g}", ha="center", va="bottom", fontsize=7)
    ax.set_ylim(y_min - 1.5 * step, max(level, star_top) + 1.5 * step)
    ax.set_xlim(-0.5, len(ratios) - 0.5)
    ax.grid(axis="y", color="0.9", lw=0.6)
    ax.set_axisbelow(True)
    ax.set_xticks(range(len(ratios)))
    ax.set_xticklabels([f"A$_c$/A$_m$ = {r:g}" for r in ratios])
    ax.set_ylabel("ν* at the final step")
    ax.text(0.01, 0.01, "brackets: the paper's tests, the runs of a case as independent samples\n"
            "* unpaired t-test, compressible vs incompressible cell\n"
            "# Bonferroni after one-way ANOVA, two stiffness ratios, one pressure model",
            transform=ax.transAxes, ha="left", va="bottom", fontsize=5.5, color="0.3")
    fig.legend(loc="outside upper center", ncols=len(pressures), frameon=False, fontsize=8)
    return fig
