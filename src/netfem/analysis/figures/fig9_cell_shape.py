"""Fig. 9: cell dimension over the composite's, direction 3 against direction 1, along the loading.

(a) compressible and (b) incompressible cells, the paper's Fig. 9(a) and 9(b);
a third panel, beyond the paper and without a letter (the paper's (c)-(h) are its
schematic drawings), for the finite-bulk-modulus cell if it ran. One curve per
stiffness ratio, each point one load step, the mean over runs (seeds). A ratio > 1
on the x axis: the cell stretches more than the composite in direction 1; on the
y axis: it contracts less than the composite in direction 3.
"""

from __future__ import annotations

import xarray as xr

from netfem.analysis.dataset import paper_cases
from netfem.analysis.figures._data import seed_mean
from netfem.analysis.figures.fig6_orientation import _pairs
from netfem.analysis.figures.style import PRESSURE_LABELS, figure

RATIO_COLOURS = {10.0: "#d62728", 1.0: "#2ca02c", 0.1: "#1f77b4"}
#: panel titles: the paper's letters for its two panels, none for the one beyond it
TITLES = {"none": "(a) compressible", "incompressible": "(b) incompressible",
          "bulk": f"{PRESSURE_LABELS['bulk']}\n(beyond the paper)"}


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    pairs = _pairs(ds)
    if not pairs or "cell_dimension_ratio_1" not in ds:
        return None
    pressures = [p for p in ("none", "incompressible", "bulk") if any(p in v for v in pairs.values())]
    fig, axes = figure(max(3.6, 2.5 * len(pressures)), 3.0, ncols=len(pressures), sharex=True, sharey=True)
    legend = {}
    for ax, pressure in zip(axes[0], pressures):
        for ratio in sorted(pairs, reverse=True):
            case = pairs[ratio].get(pressure)
            if case is None:
                continue
            r1 = seed_mean(ds, case, "cell_dimension_ratio_1")
            r3 = seed_mean(ds, case, "cell_dimension_ratio_3")
            (line,) = ax.plot(r1, r3, marker=".", ms=3, color=RATIO_COLOURS.get(ratio, "k"))
            legend.setdefault(ratio, line)
        ax.axhline(1, color="0.6", lw=0.8, ls=":")
        ax.axvline(1, color="0.6", lw=0.8, ls=":")
        ax.set_title(TITLES[pressure], loc="left", fontsize=9)
    # one x label and one legend for all panels (a label per panel collides with its neighbours')
    fig.supxlabel("cell / composite dimension, direction 1", fontsize=9)
    axes[0][0].set_ylabel("cell / composite dimension, direction 3")
    ratios = sorted(legend, reverse=True)
    fig.legend([legend[r] for r in ratios], [f"A$_c$/A$_m$ = {r:g}" for r in ratios],
               loc="outside upper center", ncols=len(ratios), frameon=False, fontsize=8)
    return fig
