"""Every statistical test of the paper (§2.3), run on the study dataset.

Groups are found from the case coordinates of ``results/study.nc`` (matrix,
cell model, cell fraction, stiffness ratio, cell pressure), not from case
names, so a sweep over more parameters is tested the same way. A comparison
whose cases are not in the dataset is left out; one that cannot be tested (a
deterministic continuum case has one run, or all samples are constant) is
listed with ``test = "n/a"`` and the reason.

Tables produced (each a list of row dicts, written as CSV and Markdown):

* ``summary``  — per case: σ11, ν*, E* (secant, tangent) at the final step, mean ± 95 % CI.
* ``fig4``     — ν* and E* of each rigid-cell fraction vs the 0 % case, per matrix
  (two-tailed unpaired t-test; ν*/ν_m with ν_m the 0 % mean is the same test).
* ``fig7``     — ν* across the stiffness ratios per cell pressure model (one-way
  ANOVA, then Bonferroni pairwise), and compressible vs incompressible per
  stiffness ratio (t-test).
* ``fig6b``    — ⟨Ω11⟩, ⟨Ω33⟩ of the cell elements, compressible vs incompressible
  (t-test over cell elements, each element's value averaged over seeds, as the
  paper's n = 112).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import deformable_cell_mesh, network_cell_pairs, paper_cases
from netfem.analysis.statistics import (
    DegenerateSampleError, bonferroni_pairwise, mean_ci, one_way_anova, t_test_unpaired,
)

LEVEL = 0.95


def _runs(ds: xr.Dataset, case: str, var: str, step: int = -1) -> np.ndarray:
    """Values of ``var`` at ``step`` over the seeds that have a run of ``case``."""
    if var not in ds:
        return np.array([])
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=step)
    ok = ds["has_run"].sel(case=case).values
    vals = v.values[ok]
    return vals[np.isfinite(vals)]


def _describe(x: np.ndarray) -> dict:
    if x.size >= 2:
        ci = mean_ci(x, LEVEL)
        return {"mean": ci.mean, "half_width": ci.half_width, "n": ci.n}
    if x.size == 1:
        return {"mean": float(x[0]), "half_width": float("nan"), "n": 1}
    return {"mean": float("nan"), "half_width": float("nan"), "n": 0}


def summary_rows(ds: xr.Dataset) -> list[dict]:
    rows = []
    for case in ds["case"].values:
        row = {"case": str(case)}
        for var, label in (("composite_stress_11", "sigma11_kPa"), ("composite_poisson_ratio", "nu"),
                           ("E_secant_kPa", "E_secant_kPa"), ("E_tangent_kPa", "E_tangent_kPa")):
            d = _describe(_runs(ds, case, var))
            row[f"{label}_mean"], row[f"{label}_ci95"], row["n"] = d["mean"], d["half_width"], d["n"]
        rows.append(row)
    return rows


def _t_row(label: dict, a: np.ndarray, b: np.ndarray) -> dict:
    row = dict(label)
    if a.size < 2 or b.size < 2:
        return {**row, "test": "n/a", "reason": f"needs ≥ 2 runs per group (have {a.size}, {b.size})",
                "mean_a": _describe(a)["mean"], "mean_b": _describe(b)["mean"]}
    try:
        r = t_test_unpaired(a, b, equal_var=True, level=LEVEL)
    except DegenerateSampleError as err:
        return {**row, "test": "n/a", "reason": str(err), "mean_a": float(a.mean()), "mean_b": float(b.mean())}
    return {**row, "test": "t-test (two-tailed, pooled)", **r.as_dict()}


def _coord(ds, name, case):
    return ds[name].sel(case=case).values.item()


def fig4_rows(ds: xr.Dataset) -> list[dict]:
    """Each rigid-cell fraction vs the no-cell case of the same matrix (Fig. 4)."""
    rows = []
    cases = [str(c) for c in ds["case"].values]
    for matrix in dict.fromkeys(str(m) for m in ds["matrix"].values):
        base = [c for c in cases if _coord(ds, "matrix", c) == matrix and _coord(ds, "cell_model", c) == "none"]
        if not base:
            continue
        others = sorted((c for c in cases if _coord(ds, "matrix", c) == matrix
                         and _coord(ds, "cell_model", c) == "rigid"),
                        key=lambda c: _coord(ds, "cell_fraction", c))
        for case in others:
            for var, q in (("composite_poisson_ratio", "nu*"), ("E_secant_kPa", "E* secant (kPa)")):
                label = {"figure": "4", "quantity": q, "matrix": matrix,
                         "group_a": case, "group_b": base[0]}
                rows.append(_t_row(label, _runs(ds, case, var), _runs(ds, base[0], var)))
    return rows


def _cell_cases(ds: xr.Dataset) -> list[str]:
    """The network-cell cases on the deformable-cell mesh: pairs by stiffness ratio and pressure model are
    unique there (the fine-mesh refinement case would otherwise replace its coarse twin)."""
    mesh = deformable_cell_mesh(ds)
    return [str(c) for c in ds["case"].values
            if _coord(ds, "cell_model", c) == "network" and str(_coord(ds, "mesh", c)) == mesh]


def fig7_rows(ds: xr.Dataset) -> list[dict]:
    """ν* across stiffness ratios (ANOVA + Bonferroni) and compressible vs incompressible (Fig. 7)."""
    rows = []
    cases = _cell_cases(ds)
    var = "composite_poisson_ratio"
    for pressure in ("none", "incompressible", "bulk"):
        group = {c: _runs(ds, c, var) for c in cases if _coord(ds, "pressure_model", c) == pressure}
        group = {c: v for c, v in group.items() if v.size >= 2}
        if len(group) < 2:
            continue
        try:
            a = one_way_anova(group)
        except DegenerateSampleError as err:
            rows.append({"figure": "7", "quantity": "nu*", "cell_pressure": pressure, "test": "n/a",
                         "reason": str(err)})
            continue
        rows.append({"figure": "7", "quantity": "nu*", "cell_pressure": pressure,
                     "test": "one-way ANOVA", "group_a": " / ".join(group), "statistic": a.F,
                     "df": f"{a.df_between}, {a.df_within}", "p_value": a.p_value, "level": LEVEL})
        for r in bonferroni_pairwise(group, LEVEL):
            rows.append({"figure": "7", "quantity": "nu*", "cell_pressure": pressure,
                         "test": "Bonferroni (pooled MSE)", **r.as_dict()})
    for ratio, d in sorted(network_cell_pairs(ds, runs_only=False).items()):
        if "none" in d and "incompressible" in d:
            label = {"figure": "7", "quantity": "nu*", "stiffness_ratio": ratio,
                     "group_a": d["none"], "group_b": d["incompressible"]}
            rows.append(_t_row(label, _runs(ds, d["none"], var), _runs(ds, d["incompressible"], var)))
    return rows


def _cell_element_means(ds: xr.Dataset, case: str, var: str, step: int = -1) -> np.ndarray:
    """Per cell element, ``var`` at ``step`` averaged over the case's runs (paper Fig. 6b, n = 112)."""
    if var not in ds:
        return np.array([])
    region = ds["element_region"].sel(case=case).values
    ok = ds["has_run"].sel(case=case).values
    v = ds[var].sel(case=case).isel(step=step).values[ok]    # (runs, element)
    if v.size == 0:
        return np.array([])
    return np.nanmean(v[:, region == 1], axis=0)


def fig6b_rows(ds: xr.Dataset) -> list[dict]:
    rows = []
    for ratio, d in sorted(network_cell_pairs(ds, runs_only=False).items()):
        if "none" not in d or "incompressible" not in d:
            continue
        for var, q in (("element_omega_11", "<Omega11>"), ("element_omega_33", "<Omega33>")):
            label = {"figure": "6b", "quantity": q, "stiffness_ratio": ratio,
                     "group_a": d["none"], "group_b": d["incompressible"]}
            rows.append(_t_row(label, _cell_element_means(ds, d["none"], var),
                               _cell_element_means(ds, d["incompressible"], var)))
    return rows


def study_tables(ds: xr.Dataset) -> dict[str, list[dict]]:
    """All tables; empty ones are omitted."""
    ds = paper_cases(ds)
    tables = {"summary": summary_rows(ds), "fig4": fig4_rows(ds), "fig7": fig7_rows(ds),
              "fig6b": fig6b_rows(ds)}
    return {k: v for k, v in tables.items() if v}
