"""Fig. 4: E*, ν* and ν*/ν*(0 %) at the final step vs rigid-cell fraction, beside Hashin.

Hashin's rigid-inclusion moduli (Eqs. 6-7, converted to E*, ν*) are drawn for
the continuum matrix (G_m, ν_m of the study). Network matrices show mean and
95 % CI over runs; ``*`` marks a fraction whose ν* (panels b and c) or E* (a)
differs from the 0 % case of the same matrix, as the paper marks panel c, by the
paper's own test: the two-tailed unpaired t-test on the n = 3 runs of each case
(p < 0.05; the verdict rows of ``study_statistics.fig4_rows``).

Panel (c) is the paper's ν*/ν_m with one normalisation for every curve: each
matrix's ν* divided by the ν* of its own 0 % case at the same (final) step — the
mean over the runs of that case for the network (each run's ν* divided by it, so
the band is the 95 % CI of the numerator only), the one deterministic run for the
continuum matrices. Hashin's curve is divided by its own 0 % value, ν_m. Every
curve therefore starts at 1 at 0 %; a matrix without a 0 % case is left out of (c).
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from netfem.analysis.figures.style import MATRIX_COLOURS, MATRIX_LABELS, figure
from netfem.analysis.statistics import mean_ci
from netfem.analysis.study_statistics import fig4_rows
from netfem.theory.hashin import hashin_rigid
from netfem.analysis.dataset import paper_cases


def _final(ds, case, var):
    ok = ds["has_run"].sel(case=case).values
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=-1)
    vals = v.values[ok]
    return vals[np.isfinite(vals)]


def plot(ds: xr.Dataset, results="results"):
    ds = paper_cases(ds)
    cases = [str(c) for c in ds["case"].values if ds["cell_model"].sel(case=c).item() in ("none", "rigid")]
    if not cases or "E_secant_kPa" not in ds:
        return None
    config = json.loads(ds.attrs.get("config", "{}"))
    G_m = config.get("continuum", {}).get("G_m_kPa", 4.2)
    nu_m = config.get("continuum", {}).get("nu_m", 0.3)
    sig = {(r["group_a"], r["quantity"]) for r in fig4_rows(ds, tests="paper") if r.get("significant")}

    fig, axes = figure(7.0, 2.4, ncols=3)
    ax_e, ax_nu, ax_ratio = axes[0]
    matrices = list(dict.fromkeys(ds["matrix"].sel(case=c).item() for c in cases))
    offsets = {m: 0.3 * (i - (len(matrices) - 1) / 2) for i, m in enumerate(matrices)}
    for matrix in matrices:
        mc = sorted((c for c in cases if ds["matrix"].sel(case=c).item() == matrix),
                    key=lambda c: float(ds["cell_fraction"].sel(case=c)))
        base = [c for c in mc if ds["cell_model"].sel(case=c).item() == "none"]
        base_vals = _final(ds, base[0], "composite_poisson_ratio") if base else np.array([])
        base_nu = float(np.mean(base_vals)) if base_vals.size else np.nan
        colour = MATRIX_COLOURS.get(matrix, "k")
        for ax, var, q, scale in ((ax_e, "E_secant_kPa", "E* secant (kPa)", 1.0),
                                  (ax_nu, "composite_poisson_ratio", "nu*", 1.0),
                                  # the same test marks (c): dividing by a constant does not change it
                                  (ax_ratio, "composite_poisson_ratio", "nu*", 1.0 / base_nu)):
            if not np.isfinite(scale):
                continue
            xs, ys, es = [], [], []
            for c in mc:
                vals = _final(ds, c, var) * scale
                if vals.size == 0:
                    continue
                x = 100 * float(ds["cell_fraction"].sel(case=c)) + offsets[matrix]
                xs.append(x)
                if vals.size >= 2:
                    ci = mean_ci(vals)
                    ys.append(ci.mean), es.append(ci.half_width)
                else:
                    ys.append(vals[0]), es.append(0.0)
                if q is not None and (c, q) in sig:
                    ax.annotate("*", (x, ys[-1] + es[-1]), ha="center", va="bottom", color=colour, fontsize=11)
            if xs:
                ax.errorbar(xs, ys, yerr=es, color=colour, marker="o", ms=4, capsize=2,
                            label=MATRIX_LABELS.get(matrix, matrix))

    c = np.linspace(0.0, 0.16, 50)
    hashin = hashin_rigid(c, G_m, nu_m)
    E_h, nu_h = np.asarray(hashin.E), np.asarray(hashin.nu)
    ax_e.plot(100 * c, E_h, "k--", lw=1, label="Hashin (rigid)")
    ax_nu.plot(100 * c, nu_h, "k--", lw=1)
    ax_ratio.plot(100 * c, nu_h / nu_h[0], "k--", lw=1)   # nu_h[0] = ν_m

    ax_e.set_ylabel("E* (kPa)")
    ax_nu.set_ylabel("ν*")
    ax_ratio.set_ylabel("ν* / ν*(0 %), same matrix")
    ax_nu.axhline(0.5, color="0.6", lw=0.8, ls=":")
    for ax, letter in zip(axes[0], "abc"):
        ax.set_xlabel("cell volume fraction (%)")
        ax.set_title(f"({letter})", loc="left")
    # one legend above the panels: inside (a) it covers the network's points and bands
    handles, labels = ax_e.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper center", ncols=len(labels), frameon=False)
    return fig
