"""The contraction study's figures (docs/contraction-study): how far a contracting cell's pull reaches, how it
aligns the fibers, and how the matrix resists it.

* :func:`plot_profiles` -- |u_r| / (ε_c a) against r/a, log-log, one panel per matrix, both contractions; the
  line is the mean over seeds of the direction-averaged u_r (geometric bins), the band the seeds' range (a
  continuum has one run: no band); the infinite medium's (a/r)² and the decay exponent's fit range are marked.
* :func:`plot_alignment` -- Ω_rr against r/a at the study's largest contraction (20 %): binned element means per
  seed, their mean and range; the isotropic 1/3 and the shells of findings C4 and C5 are marked.
* :func:`plot_stress` -- the matrix's radial stress |σ_rr| against r/a, log-log, one panel per contraction, per
  matrix: binned element means (centroids), the seeds' mean and range; the infinite linear medium's (a/r)³ through
  the first bin of the linear matrix is marked.
* :func:`plot_traction` -- the matrix's mean radial traction on the rigid cell against the applied contraction,
  per matrix, and the same per unit contraction (1 if the matrix were linear: finding C6).
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from netfem.analysis.contraction_study import (FAR, FIT_RANGE, NEAR, ContractionStudy, element_omega_rr,
                                               element_stress_rr, radial_profile)
from netfem.analysis.figures.style import MATRIX_COLOURS, MATRIX_LABELS, figure

MATRICES = ("linear", "neohookean", "network")
#: geometric bins of the profiles from the cell surface to the box's far corner, per e-fold of r/a (13 bins in a box
#: of 15 cell radii): fine enough to show the slope, coarse enough that a far-field mesh's node layers fill them
BINS_PER_E = 4
#: line styles by contraction, smallest first
CONTRACTION_LINES = ("--", "-", ":", "-.")


def _rigid_cases(study: ContractionStudy, matrix: str) -> list[str]:
    """The rigid-cell contraction cases of ``matrix`` with runs, smallest ε_c first."""
    cases = [c for c, s in study.specs.items() if s.matrix == matrix and s.loading == "cell_contraction"
             and study.seeds(c)]
    return sorted(cases, key=lambda c: study.specs[c].contraction)


def _band(ax, x, per_seed: np.ndarray, colour, ls, label):
    """The seeds' mean as a line, their range as a band (none for one seed). ``per_seed``: (seeds, bins)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # a bin empty in every seed: NaN, not drawn
        mean, low, high = (f(per_seed, axis=0) for f in (np.nanmean, np.nanmin, np.nanmax))
    ok = np.isfinite(mean)
    ax.plot(x[ok], mean[ok], color=colour, ls=ls, marker=".", ms=3, label=label)
    if per_seed.shape[0] > 1:
        ax.fill_between(x[ok], low[ok], high[ok], color=colour, alpha=0.2, lw=0)


def _edges(study: ContractionStudy, case: str) -> tuple[float, np.ndarray]:
    """(a, geometric bin edges from a to the box's far corner) of a case's mesh."""
    m = next(iter(study.measures(case).values()))
    top = np.sqrt(3) * m.box_edge / m.cell_radius
    return m.cell_radius, m.cell_radius * np.geomspace(1.0, top, max(4, int(BINS_PER_E * np.log(top))) + 1)


def plot_profiles(ds: xr.Dataset, results="results"):
    study = ContractionStudy.from_study(ds, results)
    matrices = [m for m in MATRICES if _rigid_cases(study, m)]
    if not matrices:
        return None
    fig, axes = figure(2.5 * len(matrices), 2.8, ncols=len(matrices), sharex=True, sharey=True)
    for ax, matrix in zip(axes[0], matrices):
        for ls, case in zip(CONTRACTION_LINES, _rigid_cases(study, matrix)):
            eps = study.specs[case].contraction
            a, edges = _edges(study, case)
            centre = np.sqrt(edges[:-1] * edges[1:])
            per_seed = np.full((len(study.seeds(case)), centre.size), np.nan)
            for i, seed in enumerate(study.seeds(case)):
                r, ur, _ = radial_profile(study.run(case, seed), edges)
                per_seed[i, np.searchsorted(centre, r * (1 - 1e-12))] = np.abs(ur) / (eps * a)
            _band(ax, centre / a, per_seed, MATRIX_COLOURS.get(matrix, "k"), ls, f"ε$_c$ = {100 * eps:g} %")
        x = np.geomspace(1.0, ax.dataLim.x1 if np.isfinite(ax.dataLim.x1) else 30.0, 20)
        ax.plot(x, x**-2.0, color="0.5", lw=0.8, ls=":", label="(a/r)$^2$")
        ax.axvspan(*FIT_RANGE, color="0.9", lw=0, zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(MATRIX_LABELS.get(matrix, matrix), loc="left")
        ax.legend(frameon=False, fontsize=7, loc="lower left")
    fig.supxlabel("distance from the cell centre / cell radius, r/a", fontsize=9)
    axes[0][0].set_ylabel("radial displacement / (ε$_c$ a)")
    return fig


def _binned(edges: np.ndarray, r: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(len(edges) - 1,) means of ``values`` whose r falls in each bin [edges[k], edges[k+1]), NaN where empty."""
    k = np.searchsorted(edges, r, side="right") - 1
    out = np.full(edges.size - 1, np.nan)
    for j in np.unique(k[(k >= 0) & (k < out.size)]):
        out[j] = values[k == j].mean()
    return out


def plot_alignment(ds: xr.Dataset, results="results"):
    study = ContractionStudy.from_study(ds, results)
    cases = [c for c in _rigid_cases(study, "network")]
    if not cases:
        return None
    largest = max(study.specs[c].contraction for c in cases)
    cases = [c for c in cases if study.specs[c].contraction == largest]
    fig, axes = figure(3.6, 2.8)
    ax = axes[0][0]
    for ls, case in zip(("-", "--", ":"), cases):
        a, edges = _edges(study, case)
        centre = np.sqrt(edges[:-1] * edges[1:])
        per_seed = np.array([_binned(edges, *element_omega_rr(study.run(case, seed))) for seed in study.seeds(case)])
        _band(ax, centre / a, per_seed, MATRIX_COLOURS["network"], ls,
              f"{case}, ε$_c$ = {100 * largest:g} % ({per_seed.shape[0]} seeds)")
    ax.axhline(1 / 3, color="0.5", lw=0.8, ls=":", label="isotropic, 1/3")
    for lo, hi in (NEAR, FAR):
        ax.axvspan(lo, hi, color="0.92", lw=0, zorder=0)
    ax.set_xscale("log")
    ax.set_xlabel("element centroid distance / cell radius, r/a")
    ax.set_ylabel("radial fiber alignment Ω$_{rr}$")
    ax.legend(frameon=False, fontsize=7)
    return fig


def plot_stress(ds: xr.Dataset, results="results"):
    study = ContractionStudy.from_study(ds, results)
    by_eps: dict[float, list[str]] = {}
    for matrix in MATRICES:
        for case in _rigid_cases(study, matrix):
            by_eps.setdefault(study.specs[case].contraction, []).append(case)
    if not by_eps:
        return None
    fig, axes = figure(3.0 * len(by_eps), 2.8, ncols=len(by_eps), sharex=True)
    for ax, eps in zip(axes[0], sorted(by_eps)):
        for case in by_eps[eps]:
            matrix = study.specs[case].matrix
            a, edges = _edges(study, case)
            centre = np.sqrt(edges[:-1] * edges[1:])
            per_seed = np.array([_binned(edges, *element_stress_rr(study.run(case, seed)))
                                 for seed in study.seeds(case)])
            _band(ax, centre / a, np.abs(per_seed), MATRIX_COLOURS.get(matrix, "k"), "-",
                  MATRIX_LABELS.get(matrix, matrix))
            if matrix == "linear":
                first = np.flatnonzero(np.isfinite(per_seed[0]))
                if first.size:
                    x0, y0 = centre[first[0]] / a, abs(per_seed[0, first[0]])
                    x = np.geomspace(x0, centre[-1] / a, 20)
                    ax.plot(x, y0 * (x / x0) ** -3.0, color="0.5", lw=0.8, ls=":", label="(a/r)$^3$")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"ε$_c$ = {100 * eps:g} %", loc="left")
        ax.legend(frameon=False, fontsize=7, loc="lower left")
    fig.supxlabel("element centroid distance / cell radius, r/a", fontsize=9)
    axes[0][0].set_ylabel("radial stress |σ$_{rr}$| (kPa)")
    return fig


def plot_traction(ds: xr.Dataset, results="results"):
    study = ContractionStudy.from_study(ds, results)
    matrices = [m for m in MATRICES if _rigid_cases(study, m)]
    if not matrices or "cell_traction_kPa" not in ds:
        return None
    fig, axes = figure(6.0, 2.6, ncols=2)
    for matrix in matrices:
        colour = MATRIX_COLOURS.get(matrix, "k")
        for ls, case in zip(CONTRACTION_LINES, _rigid_cases(study, matrix)):
            ok = ds["has_run"].sel(case=case).values
            eps = ds["applied_contraction"].sel(case=case).values[ok]
            traction = ds["cell_traction_kPa"].sel(case=case).values[ok]
            x = 100 * eps[0]
            with np.errstate(invalid="ignore", divide="ignore"):
                per_unit = np.where(eps > 0, traction / eps, np.nan)
            label = f"{MATRIX_LABELS.get(matrix, matrix)}, to {100 * study.specs[case].contraction:g} %"
            _band(axes[0][0], x, traction, colour, ls, label)
            _band(axes[0][1], x[1:], per_unit[:, 1:], colour, ls, label)
    axes[0][0].set_ylabel("radial traction on the cell (kPa)")
    axes[0][1].set_ylabel("traction per unit contraction (kPa)")
    for ax in axes[0]:
        ax.set_xlabel("applied cell contraction ε$_c$ (%)")
        ax.set_xlim(0, None)
    axes[0][1].set_yscale("log")
    axes[0][1].legend(frameon=False, fontsize=6.5, loc="center right")   # between the continua (top) and the network
    return fig
