"""Every statistical test of the paper (§2.3), and beside each the test that respects the study's design.

Groups are found from the case coordinates of ``results/study.nc`` (matrix,
cell model, cell fraction, stiffness ratio, cell pressure, mesh), not from case
names, so a sweep over more parameters is tested the same way. A comparison
whose cases are not in the dataset is left out; one that cannot be tested (a
deterministic continuum case has one run, or all samples are constant) is
listed with ``test = "n/a"`` and the reason.

The design, and why the paper's tests do not fit it
---------------------------------------------------
The unit of replication is the run (one seed). Every case of one seed draws its
elements' networks from the same pool (``pool-{seed}.nc``), element e taking
network ``assign_networks(n_elements, pool_size, seed)[e]``, drawn with
``SeedSequence([seed, constant])`` independently of the case. So:

* two cases of one seed on the *same mesh* hold the same network in every
  element (common random numbers): compressible vs incompressible cell, the
  three stiffness ratios, and ``rigid_network_00`` vs ``_05`` (both on the 5 %
  mesh). Their runs of one seed are a pair; the cases of a seed a block;
* two cases of one seed on *different meshes* (the 0 % case against the 10 %
  and 15 % rigid cells) share the pool but not the element→network map: the
  draws follow the element index, and element e is elsewhere on the other
  mesh. Each element's network is still a draw from the same 100 networks,
  and a composite property averages over hundreds of such draws, so what
  varies from seed to seed — which 100 networks the pool holds — is shared by
  the two runs. They are paired too ("same pool"), more weakly.

Pairing by seed is decided by the design, before any result is seen, so the
paired test is valid whatever the within-pair correlation is: it needs only
that seeds are independent (different pools, different draws), which they
are. When the correlation is weak it costs degrees of freedom (n − 1 = 2
instead of 2n − 2 = 4). The unpaired test instead assumes the two samples
independent, which the shared pool contradicts: its standard error keeps
the between-seed variance the two runs of a seed share (Var(ā − b̄) =
Var(ā) + Var(b̄) − 2 Cov(ā, b̄), the covariance ignored), so with positively
correlated pairs its p is too large (conservative), with negatively correlated
ones too small. Every paired row reports ``r_pairs``, the Pearson correlation
of the pairs over seeds (n ≥ 3 and both vary; else n/a), which shows how much
the pairing removes. With strongly correlated pairs the paired test finds any
consistent difference significant, however small (d_z in the hundreds at
n = 3), which is why a finding of the form "no significant difference" is
judged by the paper's test and read beside an equivalence interval.

The paper's design was different: "a different pool of 100 Voronoi networks
used for each run", so its runs of two cases were independent samples and its
tests (§2.3: two-tailed unpaired t-tests; one-way ANOVA with Bonferroni) were
the right ones there. A finding of the paper is judged by the paper's own test
(``role = ROLE_VERDICT``); the test that respects this study's pairing is
reported beside it (``ROLE_PAIRED``, ``ROLE_BLOCKS``), with its effect size and
interval:

==========================  ======================================  =======================================
comparison                  verdict: the paper's test               beside it: the design's test
==========================  ======================================  =======================================
Fig. 4: each rigid-cell     unpaired pooled t-test (seeds as        paired t-test by seed ("same mesh
fraction vs 0 % (ν*, E*)    independent samples)                    and pool" at 5 %, "same pool" at
                                                                    10 %, 15 %)
Fig. 7: compressible vs     unpaired pooled t-test                  paired t-test by seed (same mesh and
incompressible ν*                                                   pool: common random numbers)
Fig. 7: ν* across the       one-way ANOVA + Bonferroni on the       repeated-measures ANOVA, seeds as
stiffness ratios            pooled MSE (df N − k = 6)               blocks (Greenhouse–Geisser p) +
                                                                    Bonferroni on paired t-tests (df 2)
Fig. 6b: ⟨Ω11⟩, ⟨Ω33⟩ of    unpaired t-test on the per-run means    paired t-test by seed on the same
the cell, compressible vs   over the cell elements (n = 3 runs      per-run means (n = 3 pairs)
incompressible              per case)
==========================  ======================================  =======================================

Fig. 6b also keeps, as ``ROLE_ELEMENTS`` and never as a verdict, the unpaired
t-test over the 112 cell elements, each averaged over seeds: elements as
replicates, not the unit of replication (p ~ 1e-23).

The cell elements of one run are not independent replicates: they share the
run's pool, they are coupled mechanically through the mesh, and the same
network fills many of them; their n = 112 measures the spread within one
microstructure, not between microstructures, so its p is far too small.

Across the stiffness ratios the three cases of one seed share the networks,
so the seed is a block: a one-way repeated-measures (randomized complete
block) ANOVA removes the seed-to-seed variance from the error term. Its p is
Greenhouse–Geisser corrected because three blocks cannot check sphericity,
and its pairwise comparisons use each pair's own paired t-test for the same
reason (a pooled error term is not robust to non-sphericity).

A case pair enters a paired test over the seeds where both cases have a
finite value (a seed missing from one case drops out of the pair; ``seeds``
lists those used), the repeated-measures ANOVA over the seeds complete in
every case of its group.

Tables produced (each a list of row dicts, written as CSV and Markdown):

* ``summary``  — per case: σ11, ν*, E* (secant, tangent) at the final step, mean ± 95 % CI.
* ``fig4``     — ν* and E* of each rigid-cell fraction vs the 0 % case, per matrix
  (ν*/ν_m with ν_m the 0 % mean is the same test).
* ``fig7``     — ν* across the stiffness ratios per cell pressure model (ANOVA, then
  Bonferroni pairwise), and compressible vs incompressible per stiffness ratio.
* ``fig6b``    — ⟨Ω11⟩, ⟨Ω33⟩ of the cell elements at the final step, compressible vs
  incompressible.

Row keys: the labels (``figure``, ``quantity``, ``matrix``/``cell_pressure``/
``stiffness_ratio``, ``group_a``, ``group_b``), ``test``, ``role``, the test's
result (``statistics`` result fields: ``mean_a``, ``mean_b``, ``diff`` with
``ci_low``/``ci_high``, ``statistic``, ``df``, ``p_value``, ``significant``,
``effect_measure``/``effect_size`` with ``effect_ci_low``/``effect_ci_high``,
…), and on paired rows ``pairing``, ``seeds`` and ``r_pairs``.

``fig4_rows``, ``fig7_rows`` and ``fig6b_rows`` take ``tests``: "paper" (the
default: the paper's tests, whose rows decide), "design" (the rows paired by
seed only) or "all" (both, each comparison's paper rows first). The design
rows' ``test`` names ("paired t-test …", "repeated-measures ANOVA …", "paired
Bonferroni …") do not begin like the paper's ("t-test …", "one-way ANOVA",
"Bonferroni …").
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from netfem.analysis.dataset import deformable_cell_mesh, network_cell_pairs, paper_cases
from netfem.analysis.statistics import (
    DegenerateSampleError, bonferroni_paired, bonferroni_pairwise, mean_ci, one_way_anova,
    repeated_measures_anova, t_test_paired, t_test_unpaired,
)

LEVEL = 0.95

ROLE_VERDICT = "verdict: the paper's test, seeds as independent samples (§2.3)"
ROLE_PAIRED = "beside the verdict: paired by seed (every case of a seed draws from one pool)"
ROLE_BLOCKS = "beside the verdict: seeds as blocks (every case of a seed draws from one pool)"
ROLE_ELEMENTS = "not a verdict: elements as replicates — not the unit of replication"

PAIRED_T = "paired t-test (two-tailed, by seed)"
UNPAIRED_T = "t-test (two-tailed, pooled)"
RM_ANOVA = "repeated-measures ANOVA (seeds as blocks, Greenhouse–Geisser)"
ONE_WAY = "one-way ANOVA"
PAIRED_BONFERRONI = "paired Bonferroni (paired t-tests by seed)"
POOLED_BONFERRONI = "Bonferroni (pooled MSE)"

SAME_MESH = "same mesh and pool: the same network in every element (common random numbers)"
SAME_POOL = "same pool, different meshes: different element→network draws from the same networks"

TESTS = ("paper", "design", "all")


# ----------------------------------------------------------------------------- values per run

def _runs(ds: xr.Dataset, case: str, var: str, step: int = -1) -> np.ndarray:
    """Values of ``var`` at ``step`` over the seeds that have a run of ``case``."""
    return np.array(list(_by_seed(ds, case, var, step).values()))


def _by_seed(ds: xr.Dataset, case: str, var: str, step: int = -1) -> dict[int, float]:
    """{seed: value of ``var`` at ``step``} over the seeds with a run of ``case`` and a finite value."""
    if var not in ds:
        return {}
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=step)
    ok = ds["has_run"].sel(case=case).values
    return {int(s): float(x) for s, x, run in zip(ds["seed"].values, v.values, ok) if run and np.isfinite(x)}


def _cell_run_means(ds: xr.Dataset, case: str, var: str, step: int = -1) -> dict[int, float]:
    """{seed: mean of ``var`` at ``step`` over the case's cell elements} over its runs (the run-level Ω)."""
    if var not in ds:
        return {}
    cell = ds["element_region"].sel(case=case).values == 1
    v = ds[var].sel(case=case).isel(step=step).values[:, cell]       # (seed, cell element)
    ok = ds["has_run"].sel(case=case).values
    out = {}
    for s, row, run in zip(ds["seed"].values, v, ok):
        if run and np.isfinite(row).any():
            out[int(s)] = float(np.mean(row[np.isfinite(row)]))
    return out


def _cell_element_means(ds: xr.Dataset, case: str, var: str, step: int = -1) -> np.ndarray:
    """Per cell element, ``var`` at ``step`` averaged over the case's runs (paper Fig. 6b, n = 112);
    NaN values are skipped and elements without any finite value left out."""
    if var not in ds:
        return np.array([])
    region = ds["element_region"].sel(case=case).values
    ok = ds["has_run"].sel(case=case).values
    v = ds[var].sel(case=case).isel(step=step).values[ok][:, region == 1]    # (runs, cell element)
    finite = np.isfinite(v)
    count = finite.sum(axis=0)
    return np.where(finite, v, 0.0).sum(axis=0)[count > 0] / count[count > 0]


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


# ----------------------------------------------------------------------------- rows of one comparison

def _na(row: dict, reason: str, a: np.ndarray, b: np.ndarray) -> dict:
    """An untestable comparison: the reason, the means, and their difference (no CI)."""
    ma, mb = _describe(a)["mean"], _describe(b)["mean"]
    return {**row, "test": "n/a", "reason": reason, "mean_a": ma, "mean_b": mb, "diff": ma - mb}


def _t_row(label: dict, a: np.ndarray, b: np.ndarray, role: str = ROLE_VERDICT) -> dict:
    """The paper's two-tailed pooled t-test of samples ``a`` and ``b``."""
    row = {**label, "role": role}
    if a.size < 2 or b.size < 2:
        return _na(row, f"needs ≥ 2 runs per group (have {a.size}, {b.size})", a, b)
    try:
        r = t_test_unpaired(a, b, equal_var=True, level=LEVEL)
    except DegenerateSampleError as err:
        return _na(row, str(err), a, b)
    return {**row, "test": UNPAIRED_T, **r.as_dict()}


def _pair_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson r of the pairs (NaN with < 3 pairs, where r = ±1 trivially, or a constant sample)."""
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _paired_row(label: dict, a: dict[int, float], b: dict[int, float], pairing: str) -> dict:
    """The paired t-test over the seeds both ``a`` and ``b`` ({seed: value}) have."""
    seeds = sorted(set(a) & set(b))
    va, vb = np.array([a[s] for s in seeds]), np.array([b[s] for s in seeds])
    row = {**label, "role": ROLE_PAIRED, "pairing": pairing, "seeds": ", ".join(map(str, seeds))}
    if len(seeds) < 2:
        return _na(row, f"needs ≥ 2 seeds run in both cases (have {len(seeds)})",
                   np.array(list(a.values())), np.array(list(b.values())))
    try:
        r = t_test_paired(va, vb, level=LEVEL)
    except DegenerateSampleError as err:
        return _na(row, str(err), va, vb)
    return {**row, "test": PAIRED_T, **r.as_dict(), "r_pairs": _pair_correlation(va, vb)}


def _select(units: list[tuple[list[dict], list[dict]]], tests: str) -> list[dict]:
    """Rows of (design rows, paper rows) units: the paper's, the design's, or both (the paper's, which decide,
    first)."""
    if tests not in TESTS:
        raise ValueError(f"tests must be one of {TESTS}, got {tests!r}")
    out: list[dict] = []
    for design, paper in units:
        out += (paper if tests != "design" else []) + (design if tests != "paper" else [])
    return out


def _coord(ds, name, case):
    return ds[name].sel(case=case).values.item()


def _pairing(ds, case_a: str, case_b: str) -> str:
    return SAME_MESH if str(_coord(ds, "mesh", case_a)) == str(_coord(ds, "mesh", case_b)) else SAME_POOL


# ----------------------------------------------------------------------------- Fig. 4

def fig4_rows(ds: xr.Dataset, tests: str = "paper") -> list[dict]:
    """Each rigid-cell fraction vs the no-cell case of the same matrix (Fig. 4): ν* and E* secant.

    Verdict: the paper's unpaired pooled t-test; beside it the paired t-test by seed (module docstring: "same
    mesh and pool" when the two cases share a mesh, "same pool" otherwise)."""
    units = []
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
                label = {"figure": "4", "quantity": q, "matrix": matrix, "group_a": case, "group_b": base[0]}
                units.append((
                    [_paired_row(label, _by_seed(ds, case, var), _by_seed(ds, base[0], var),
                                 _pairing(ds, case, base[0]))],
                    [_t_row(label, _runs(ds, case, var), _runs(ds, base[0], var))],
                ))
    return _select(units, tests)


# ----------------------------------------------------------------------------- Fig. 7

def _cell_cases(ds: xr.Dataset) -> list[str]:
    """The network-cell cases on the deformable-cell mesh: pairs by stiffness ratio and pressure model are
    unique there (the fine-mesh refinement case would otherwise replace its coarse twin)."""
    mesh = deformable_cell_mesh(ds)
    return [str(c) for c in ds["case"].values
            if _coord(ds, "cell_model", c) == "network" and str(_coord(ds, "mesh", c)) == mesh]


def _one_way_rows(label: dict, group: dict[str, np.ndarray]) -> list[dict]:
    """The paper's one-way ANOVA row and its pooled-MSE Bonferroni rows."""
    row = {**label, "role": ROLE_VERDICT}
    try:
        a = one_way_anova(group, LEVEL)
    except DegenerateSampleError as err:
        return [{**row, "test": "n/a", "reason": str(err)}]
    rows = [{**row, "test": ONE_WAY, "group_a": " / ".join(group), "statistic": a.F,
             "df": f"{a.df_between}, {a.df_within}", "p_value": a.p_value, "level": LEVEL,
             "effect_measure": a.effect_measure, "effect_size": a.effect_size,
             "effect_ci_low": a.effect_ci_low, "effect_ci_high": a.effect_ci_high}]
    rows += [{**row, "test": POOLED_BONFERRONI, **r.as_dict()} for r in bonferroni_pairwise(group, LEVEL)]
    return rows


def _repeated_rows(label: dict, by_seed: dict[str, dict[int, float]]) -> list[dict]:
    """The repeated-measures ANOVA (seeds as blocks) row and its paired Bonferroni rows."""
    seeds = sorted(set.intersection(*(set(v) for v in by_seed.values())))
    row = {**label, "role": ROLE_BLOCKS, "pairing": SAME_MESH + "; seeds as blocks",
           "seeds": ", ".join(map(str, seeds))}
    if len(seeds) < 2:
        return [{**row, "test": "n/a", "reason": f"needs ≥ 2 seeds run in every case (have {len(seeds)})"}]
    group = {c: np.array([v[s] for s in seeds]) for c, v in by_seed.items()}
    try:
        a = repeated_measures_anova(group, LEVEL)
        pairs = bonferroni_paired(group, LEVEL)
    except DegenerateSampleError as err:
        return [{**row, "test": "n/a", "reason": str(err)}]
    rows = [{**row, "test": RM_ANOVA, "group_a": " / ".join(group), "statistic": a.F,
             "df": f"{a.df_treatment}, {a.df_error}", "epsilon_gg": a.epsilon_gg, "p_value": a.p_value,
             "p_sphericity": a.p_sphericity, "level": LEVEL, "effect_measure": a.effect_measure,
             "effect_size": a.effect_size, "effect_ci_low": a.effect_ci_low, "effect_ci_high": a.effect_ci_high}]
    rows += [{**row, "test": PAIRED_BONFERRONI, **r.as_dict(),
              "r_pairs": _pair_correlation(group[r.group_a], group[r.group_b])} for r in pairs]
    return rows


def fig7_rows(ds: xr.Dataset, tests: str = "paper") -> list[dict]:
    """ν* across stiffness ratios (ANOVA + Bonferroni) and compressible vs incompressible (Fig. 7).

    Verdict: the paper's one-way ANOVA + pooled-MSE Bonferroni; unpaired pooled t-test. Beside them:
    repeated-measures ANOVA over seed blocks + paired Bonferroni; paired t-test by seed."""
    units = []
    cases = _cell_cases(ds)
    var = "composite_poisson_ratio"
    for pressure in ("none", "incompressible", "bulk"):
        by_seed = {c: _by_seed(ds, c, var) for c in cases if _coord(ds, "pressure_model", c) == pressure}
        by_seed = {c: v for c, v in by_seed.items() if len(v) >= 2}
        if len(by_seed) < 2:
            continue
        label = {"figure": "7", "quantity": "nu*", "cell_pressure": pressure}
        group = {c: np.array(list(v.values())) for c, v in by_seed.items()}
        units.append((_repeated_rows(label, by_seed), _one_way_rows(label, group)))
    for ratio, d in sorted(network_cell_pairs(ds, runs_only=False).items()):
        if "none" in d and "incompressible" in d:
            label = {"figure": "7", "quantity": "nu*", "stiffness_ratio": ratio,
                     "group_a": d["none"], "group_b": d["incompressible"]}
            units.append((
                [_paired_row(label, _by_seed(ds, d["none"], var), _by_seed(ds, d["incompressible"], var),
                             _pairing(ds, d["none"], d["incompressible"]))],
                [_t_row(label, _runs(ds, d["none"], var), _runs(ds, d["incompressible"], var))],
            ))
    return _select(units, tests)


# ----------------------------------------------------------------------------- Fig. 6b

def fig6b_rows(ds: xr.Dataset, tests: str = "paper") -> list[dict]:
    """⟨Ω11⟩, ⟨Ω33⟩ of the cell elements at the final step, compressible vs incompressible (Fig. 6b).

    Verdict: unpaired t-test on each run's mean over its cell elements (n = 3 runs per case, the paper's
    two-group test at the unit of replication). Beside it: the paired t-test by seed on the same means. Kept
    as ``ROLE_ELEMENTS``, never a verdict: the unpaired t-test over the cell elements, each averaged over
    seeds (n = 112 per case), elements as replicates, not the unit of replication."""
    units = []
    for ratio, d in sorted(network_cell_pairs(ds, runs_only=False).items()):
        if "none" not in d or "incompressible" not in d:
            continue
        comp, inc = d["none"], d["incompressible"]
        for var, q in (("element_omega_11", "<Omega11>"), ("element_omega_33", "<Omega33>")):
            label = {"figure": "6b", "quantity": q, "stiffness_ratio": ratio, "group_a": comp, "group_b": inc}
            runs_a, runs_b = _cell_run_means(ds, comp, var), _cell_run_means(ds, inc, var)
            run_unit = {**label, "unit": "run (mean over its cell elements)"}
            units.append((
                [_paired_row(run_unit, runs_a, runs_b, _pairing(ds, comp, inc))],
                [_t_row(run_unit, np.array(list(runs_a.values())), np.array(list(runs_b.values()))),
                 _t_row({**label, "unit": "cell element (mean over runs)"}, _cell_element_means(ds, comp, var),
                        _cell_element_means(ds, inc, var), role=ROLE_ELEMENTS)],
            ))
    return _select(units, tests)


def study_tables(ds: xr.Dataset) -> dict[str, list[dict]]:
    """All tables, every comparison with the paper's test (its verdict) and the design's beside it; empty ones are
    omitted."""
    ds = paper_cases(ds)
    tables = {"summary": summary_rows(ds), "fig4": fig4_rows(ds, "all"), "fig7": fig7_rows(ds, "all"),
              "fig6b": fig6b_rows(ds, "all")}
    return {k: v for k, v in tables.items() if v}
