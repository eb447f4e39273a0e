"""The paper's findings, each checked against what this pipeline measured.

Every claim of the paper's Results and Discussion that can be measured is a
``Claim``: a statement, the paper's evidence, and a check that computes the
number from the study dataset and returns a verdict. Verdicts:

* ``reproduced`` / ``not reproduced`` — the measured number and the criterion;
* ``not run`` — the study holds none of the cases the claim needs, or a test the
  verdict rests on is not defined on its runs (the row says "not testable" and
  why, e.g. every seed differs by exactly the same amount).

Criteria are fixed here, stated with each claim, and never tuned to the
outcome: a finding that is not reproduced is reported as such.

A verdict that rests on a statistical test rests on the paper's own test (§2.3),
the "verdict" rows of :mod:`netfem.analysis.study_statistics`: two-tailed
unpaired t-tests, one-way ANOVA and Bonferroni on its pooled MSE, over the n = 3
runs of each case as independent samples, as the paper's design (a different
pool per run) made them. Every case of one seed here draws its elements'
networks from the same pool, so beside each stands the test paired by seed (a
paired t-test, a repeated-measures ANOVA with the seeds as blocks and
Bonferroni on paired t-tests); where the two decide differently the row says
so in words, and the verdict the paired tests would give. A tested comparison
reports its effect with the 95 % CI, the effect size (d, d_z, η², partial η²)
with its CI, p and the test. A finding of no difference also gives the 95 %
intervals of the differences against ``NU_EQUIVALENCE_MARGIN``.

A claim sees the paper's cases (``paper_cases``); one with ``full_study`` sees
the whole study, sweep cases included (the bulk-modulus sweep beyond the
paper). The measures on the cell surface's regions (Fig. 8) and the bulk-modulus
series are in :mod:`netfem.analysis.claims_cell`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import xarray as xr

from netfem.analysis.claims_cell import (bulk_modulus_series, common_seeds, final_mean, region_means,
                                        region_n1_squared, transverse_traction)
from netfem.analysis.dataset import network_cell_pairs, paper_cases, uniaxial_cases
from netfem.analysis.robustness import seed_verdicts, target_sensitivity
from netfem.analysis.statistics import (DegenerateSampleError, bonferroni_pairwise, one_way_anova,
                                        repeated_measures_anova)
from netfem.analysis.study_statistics import (LEVEL, ONE_WAY, PAIRED_BONFERRONI, PAIRED_T, POOLED_BONFERRONI,
                                              RM_ANOVA, ROLE_BLOCKS, ROLE_PAIRED, ROLE_VERDICT, SAME_MESH, SAME_POOL,
                                              UNPAIRED_T, fig4_rows, fig6b_rows, fig7_rows)

REPRODUCED, NOT_REPRODUCED, NOT_RUN = "reproduced", "not reproduced", "not run"


class NothingToMeasure(ValueError):
    """The cases a claim needs exist but hold nothing its measure applies to (the message says what):
    the claim is reported as not run. Any other error is a bug and propagates."""


@dataclass(frozen=True)
class Verdict:
    verdict: str
    measured: str
    test: str


@dataclass(frozen=True)
class Claim:
    key: str
    section: str
    statement: str
    paper: str            # the paper's evidence
    check: Callable[[xr.Dataset], Verdict]
    full_study: bool = False  # the check sees the whole study (sweep cases too), not only the paper's cases
    # the check reads cells with a finite bulk modulus (kPa), whose stresses do not scale exactly with the
    # calibration target: its sensitivity is bounded by the compressible and incompressible limits
    bulk_cells: bool = False


# ----------------------------------------------------------------------------- helpers

def _cases(ds, **coords) -> list[str]:
    out = []
    for c in ds["case"].values:
        if all(ds[k].sel(case=c).item() == v for k, v in coords.items()):
            out.append(str(c))
    return out


def _final(ds, case, var) -> np.ndarray:
    if var not in ds:
        return np.array([])
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=-1)
    vals = v.values[ds["has_run"].sel(case=case).values]
    return vals[np.isfinite(vals)]


def _mean_final(ds, case, var) -> float:
    v = _final(ds, case, var)
    return float(v.mean()) if v.size else float("nan")


def _by_fraction(ds, matrix, var) -> dict[float, float]:
    """{cell fraction: mean final value} over the rigid/no-cell cases of ``matrix``."""
    out = {}
    for c in _cases(ds, matrix=matrix):
        if ds["cell_model"].sel(case=c).item() in ("none", "rigid"):
            m = _mean_final(ds, c, var)
            if np.isfinite(m):
                out[float(ds["cell_fraction"].sel(case=c))] = m
    return dict(sorted(out.items()))


def _fmt_series(d: dict[float, float], unit: str = "") -> str:
    return ", ".join(f"{100 * k:.0f} %: {v:.4g}{unit}" for k, v in d.items())


def _not_run(what: str) -> Verdict:
    return Verdict(NOT_RUN, f"the study holds no {what}", "")


def _ok(flag: bool) -> str:
    return REPRODUCED if flag else NOT_REPRODUCED


def _verdict(parts: list[str], flags: list[bool], what: str, test: str, prefix: str = "") -> Verdict:
    """Reproduced when every flag holds (measured: ``prefix`` + the parts joined by '; ');
    not run (the study holds no ``what``) when there is no flag."""
    if not flags:
        return _not_run(what)
    return Verdict(_ok(all(flags)), prefix + "; ".join(parts), test)


def _strictly_monotone(v, increasing: bool = True) -> bool:
    return all((b > a) if increasing else (b < a) for a, b in zip(v, v[1:]))


# ----------------------------------------------------------------------------- tests (module docstring)

_ALPHA = 1.0 - LEVEL   # "significant at the 95 % level" (the paper's figures)

# Equivalence margin of ν* for the findings of the form "no (significant) difference": our choice, not the
# paper's (it states none). 0.05 is a tenth of the elastic limit 0.5 against which the paper reads ν*, about 6 %
# of the network composite's ν* (≈ 0.86), and about the pressure effect the paper does call significant (Fig. 7);
# a difference inside ±0.05 changes no qualitative statement of the paper.
NU_EQUIVALENCE_MARGIN = 0.05
_MARGIN_TEXT = (f"equivalence margin ±{NU_EQUIVALENCE_MARGIN:g} in ν* (our choice, the paper gives none: a tenth "
                "of the elastic limit 0.5, about the pressure effect the paper calls significant)")


def _significant(r: dict | None) -> bool | None:
    """p < 0.05 for a tested row; None for an untestable ('n/a') or missing one."""
    if r is None or r.get("test") == "n/a":
        return None
    return bool(r["p_value"] < _ALPHA)


def _is_anova(r: dict) -> bool:
    """An ANOVA row of a study_statistics table (tested, or n/a: its label has no ``group_b``)."""
    return r.get("test") in (RM_ANOVA, ONE_WAY) or (r.get("test") == "n/a" and "group_b" not in r)


def _comparison(r: dict) -> tuple:
    """What a row compares, the same for the paper's row and the design's row of one comparison."""
    anova = _is_anova(r)
    kind = "anova" if anova else ("pairwise" if r.get("test") in (PAIRED_BONFERRONI, POOLED_BONFERRONI) else "two")
    return (r.get("figure"), r.get("quantity"), r.get("matrix"), r.get("cell_pressure"), r.get("stiffness_ratio"),
            kind, None if anova else r.get("group_a"), None if anova else r.get("group_b"), r.get("unit"))


def _paper_and_design(rows: list[dict]) -> list[tuple[dict, dict | None]]:
    """[(the paper's row, which decides; the design's row of the same comparison, or None)] over the verdict
    rows of ``rows`` (a study_statistics table built with ``tests="all"``), in their order."""
    design = {_comparison(r): r for r in rows if r.get("role") in (ROLE_PAIRED, ROLE_BLOCKS)}
    return [(r, design.get(_comparison(r))) for r in rows if r.get("role") == ROLE_VERDICT]


def _g(x) -> str:
    return f"{x:.3g}"


def _pairing_text(r: dict) -> str:
    """'same mesh and pool' or 'same pool, different meshes' from a design row's ``pairing``."""
    return str(r.get("pairing", "")).split(":")[0]


def _n_seeds(r: dict) -> int:
    return len([s for s in str(r.get("seeds", "")).split(", ") if s])


def _effect(r: dict, name: str) -> str:
    return f"{name} = {_g(r['effect_size'])} [{_g(r['effect_ci_low'])}, {_g(r['effect_ci_high'])}]"


def _test_text(r: dict) -> str:
    """A row as the claims report it: effect [95 % CI], effect size [CI], p and the test; an untestable row as
    'not testable (why)', after the difference of the means where there is one."""
    test = r.get("test")
    if test == "n/a":
        diff = r.get("diff", float("nan"))
        reason = str(r["reason"]).removeprefix("a − b: ")      # the paired test names its samples a and b
        return (f"Δ = {_g(diff)}, " if np.isfinite(diff) else "") + f"not testable ({reason})"
    delta = f"Δ = {_g(r['diff'])} [{_g(r['ci_low'])}, {_g(r['ci_high'])}]" if "diff" in r else ""
    if test == UNPAIRED_T:
        return (f"{delta}, {_effect(r, 'd')}, p = {_g(r['p_value'])} (unpaired t-test, seeds as independent "
                f"samples, n = {r['n_a']} + {r['n_b']})")
    if test == POOLED_BONFERRONI:
        return (f"{delta}, {_effect(r, 'd')} (simultaneous 95 % intervals), p = {_g(r['p_value'])} "
                f"(Bonferroni × {r['n_comparisons']} on the one-way ANOVA's pooled MSE, n = {r['n_a']} per case)")
    if test == ONE_WAY:
        return (f"F = {_g(r['statistic'])} (df {r['df']}), p = {_g(r['p_value'])}, {_effect(r, 'η²')} "
                f"(one-way ANOVA, seeds as independent samples)")
    if test == PAIRED_T:
        return (f"{delta}, {_effect(r, 'd_z')}, p = {_g(r['p_value'])} "
                f"(paired by seed, {_pairing_text(r)}, n = {r['n_pairs']})")
    if test == PAIRED_BONFERRONI:
        return (f"{delta}, {_effect(r, 'd_z')} (simultaneous 95 % intervals), p = {_g(r['p_value'])} "
                f"(Bonferroni × {r['n_comparisons']} on paired t-tests by seed, n = {r['n_a']})")
    if test == RM_ANOVA:
        return (f"F = {_g(r['statistic'])} (df {r['df']}), Greenhouse–Geisser ε = {r['epsilon_gg']:.2f}, "
                f"p = {_g(r['p_value'])}, {_effect(r, 'partial η²')} (repeated measures, seeds as blocks, "
                f"{_pairing_text(r)}, n = {_n_seeds(r)})")
    raise ValueError(f"not a test row: {test!r}")


_WHY_DISAGREE = ("every case of a seed draws from one network pool, so pairing by seed removes the between-pool "
                 "variance the paper's independent-sample test keeps")


def _beside(paper: dict | None, design: dict | None) -> str:
    """The design's test beside the paper's: '; paired by seed: <text>', and, where the two decide significance
    differently, the disagreement in words."""
    if design is None:
        return ""
    text = f"; beside it, {_test_text(design)}"
    sp, sd = _significant(paper), _significant(design)
    if sp is not None and sd is not None and sp != sd:
        if sd:
            text += f" — the tests disagree: the paired test finds it significant, the paper's does not ({_WHY_DISAGREE})"
        else:
            text += (" — the tests disagree: the paper's test finds it significant, the paired test does not (pairs "
                     "that vary together little gain nothing from pairing, which costs degrees of freedom)")
    return text


def _within_margin(lo: float, hi: float) -> bool:
    return bool(-NU_EQUIVALENCE_MARGIN <= lo and hi <= NU_EQUIVALENCE_MARGIN)


def _equivalence_text(intervals: list[tuple[str, float, float]]) -> str:
    """The 95 % intervals of ν* differences against the equivalence margin: '[lo, hi] within ±0.05' per interval."""
    if not intervals:
        return ""
    parts = [f"{name}[{_g(lo)}, {_g(hi)}] {'within' if _within_margin(lo, hi) else 'not within'}"
             for name, lo, hi in intervals]
    return f"; 95 % intervals of Δν* against the {_MARGIN_TEXT}: " + ", ".join(parts)


def _combined(flags: list[bool | None]) -> str:
    """Not reproduced when a flag fails; not run (not testable) when none fails but one is undecided (None)."""
    if any(f is False for f in flags):
        return NOT_REPRODUCED
    return NOT_RUN if any(f is None for f in flags) else REPRODUCED


def _tested_verdict(parts: list[str], flags: list[bool | None], design_flags: list[bool | None] | None, what: str,
                    test: str, prefix: str = "") -> Verdict:
    """The verdict of flags decided by the paper's tests (None: undecided, the test not defined); not run (the
    study holds no ``what``) without flags. ``design_flags``, the same flags decided by the tests paired by seed:
    where they give another verdict, the measured text says so."""
    if not flags:
        return _not_run(what)
    verdict = _combined(flags)
    measured = prefix + "; ".join(parts)
    if verdict == NOT_RUN and not measured.startswith("not testable"):
        measured = "not testable: " + measured
    if design_flags is not None and len(design_flags) == len(flags) and _combined(design_flags) != verdict:
        measured += (f". The tests paired by seed (this study's design) would give: {_combined(design_flags)}, "
                     f"since {_WHY_DISAGREE}")
    return Verdict(verdict, measured, test)


# ----------------------------------------------------------------------------- rigid cell

def _fraction_trend(ds, matrices, var, increasing: bool, unit: str = "") -> tuple[list[str], list[bool]]:
    """For every matrix of ``matrices`` whose rigid/no-cell cases span two or more cell fractions: the part
    '<matrix>: <fraction series of the mean final ``var``>' and the flag 'strictly monotone in fraction'."""
    parts, flags = [], []
    for matrix in matrices:
        d = _by_fraction(ds, matrix, var)
        if len(d) >= 2:
            flags.append(_strictly_monotone(list(d.values()), increasing))
            parts.append(f"{matrix}: {_fmt_series(d, unit)}")
    return parts, flags


def _stress_rises_with_fraction(ds):
    parts, flags = _fraction_trend(ds, ("linear", "neohookean", "network"), "composite_stress_11", True, " kPa")
    return _verdict(parts, flags, "rigid-cell cases at two or more fractions",
                    "σ11 at the final step strictly increasing with cell fraction, for every matrix run")


def _continuum_curves_coincide(ds):
    parts, worst = [], 0.0
    for frac_case_lin in _cases(ds, matrix="linear"):
        frac = float(ds["cell_fraction"].sel(case=frac_case_lin))
        nh = [c for c in _cases(ds, matrix="neohookean") if float(ds["cell_fraction"].sel(case=c)) == frac
              and ds["cell_model"].sel(case=c).item() == ds["cell_model"].sel(case=frac_case_lin).item()]
        if not nh:
            continue
        a = ds["composite_stress_11"].sel(case=frac_case_lin).isel(seed=0).values[1:]
        b = ds["composite_stress_11"].sel(case=nh[0]).isel(seed=0).values[1:]
        rel = float(np.max(np.abs(a - b) / np.abs(b)))
        worst = max(worst, rel)
        parts.append(f"{100 * frac:.0f} %: max |Δσ11|/σ11 = {100 * rel:.1f} %")
    if not parts:
        return _not_run("pair of linear and Neo-Hookean cases")
    return Verdict(_ok(worst < 0.10), "; ".join(parts),
                   "linear and Neo-Hookean σ11 curves within 10 % of each other at every step and fraction (10 % is our "
                   "reading of 'largely coincide', the paper gives no number)")


def _curvature(ds, case) -> float:
    """Final over initial tangent modulus of the mean σ11-strain curve (1 for a straight line)."""
    ok = ds["has_run"].sel(case=case).values
    s = ds["composite_stress_11"].sel(case=case).values[ok].mean(axis=0)
    e = ds["engineering_strain"].sel(case=case).values[ok].mean(axis=0)
    t0 = (s[1] - s[0]) / (e[1] - e[0])
    t1 = (s[-1] - s[-2]) / (e[-1] - e[-2])
    return float(t1 / t0)


def _continuum_linear_network_nonlinear(ds):
    parts, flags = [], []
    for matrix, want in (("linear", "linear"), ("neohookean", "linear"), ("network", "nonlinear")):
        for c in _cases(ds, matrix=matrix):
            if ds["cell_model"].sel(case=c).item() not in ("none", "rigid") or not ds["has_run"].sel(case=c).any():
                continue
            r = _curvature(ds, c)
            flags.append((0.8 < r < 1.25) if want == "linear" else r > 2.0)
            parts.append(f"{c}: {r:.2f}")
    if not any(p.startswith("rigid_network") or "network" in p for p in parts):
        return Verdict(NOT_RUN, "final/initial tangent modulus: " + "; ".join(parts) if parts else "", 
                       "needs the network cases")
    return Verdict(_ok(all(flags)), "final/initial tangent modulus: " + "; ".join(parts),
                   "continuum: ratio within (0.8, 1.25); network: ratio > 2 (our thresholds, the paper gives none: "
                   "'nearly linear' as within 25 % either way, 'strongly nonlinear' as at least doubling)")


def _hashin_agreement(ds):
    from netfem.theory.hashin import hashin_rigid
    import json

    cfg = json.loads(ds.attrs.get("config", "{}")).get("continuum", {})
    G, nu = cfg.get("G_m_kPa", 4.2), cfg.get("nu_m", 0.3)
    d = _by_fraction(ds, "linear", "E_secant_kPa")
    d = {c: e for c, e in d.items() if c > 0}
    if len(d) < 2:
        return _not_run("linear rigid-cell cases at two or more fractions")
    dev = {c: abs(e / hashin_rigid(c, G, nu).E - 1.0) for c, e in d.items()}
    v = list(dev.values())
    grows = _strictly_monotone(v)
    return Verdict(_ok(grows and v[0] < 0.05),
                   "|E*/E*_Hashin − 1|: " + _fmt_series({c: 100 * x for c, x in dev.items()}, " %"),
                   "deviation < 5 % at the lowest fraction and growing with fraction (5 % is our reading of 'close "
                   "agreement', the paper gives no number)")


_CONTINUUM = ("linear", "neohookean")


def _network_stiffening_with_fraction(ds):
    # the statement compares the network with both continuum matrices ("the linear elastic and Neo-Hookean
    # matrix cases"): every continuum matrix run at 0 % and at a fraction the network ran is compared
    net = _by_fraction(ds, "network", "E_secant_kPa")
    parts, flags = [], []
    for matrix in _CONTINUUM:
        cont = _by_fraction(ds, matrix, "E_secant_kPa")
        if 0.0 not in net or 0.0 not in cont:
            continue
        for f in [f for f in sorted(set(net) & set(cont)) if f > 0]:
            rn, rc = net[f] / net[0.0], cont[f] / cont[0.0]
            parts.append(f"{100 * f:.0f} %: network {rn:.3g}, {matrix} {rc:.3g}")
            flags.append(rn > rc)
    fractions = sorted(net)
    if flags and len(fractions) >= 3:
        # "nonlinear increase": the network's E* rises by more with each further fraction step (convex)
        steps = np.diff([net[f] for f in fractions])
        flags.append(_strictly_monotone(list(steps)))
        parts.append("network E* increments " + ", ".join(f"{d:.3g}" for d in steps) + " kPa")
    return _verdict(parts, flags, "network and continuum cases at 0 % and another cell fraction",
                    "E*(f)/E*(0 %) of the network above each continuum matrix's (linear, Neo-Hookean) at every "
                    "fraction, and (with ≥ 3 fractions) the network's E* increments growing with fraction",
                    prefix="E* secant relative to the 0 % case: ")


def _rigid_case(ds, matrix, f) -> str | None:
    """The first rigid-cell case of ``matrix`` at cell fraction ``f`` with a run (None: none)."""
    found = [c for c in _cases(ds, matrix=matrix, cell_model="rigid")
             if float(ds["cell_fraction"].sel(case=c)) == f and ds["has_run"].sel(case=c).any()]
    return found[0] if found else None


def _network_against_continuum(ds, measure: Callable[[str], object], fmt: Callable[..., str],
                               holds: Callable[..., bool]) -> tuple[list[str], list[bool]]:
    """For every cell fraction with a rigid-cell network case and each continuum matrix (linear,
    Neo-Hookean) run at that fraction: the part '<f> %: ' + fmt(matrix, measure(network case),
    measure(continuum case)) and the flag holds(measure(network case), measure(continuum case))."""
    parts, flags = [], []
    for f in sorted(_by_fraction(ds, "network", "composite_stress_11")):
        net = _rigid_case(ds, "network", f)
        if net is None:
            continue
        m_net = measure(net)
        for matrix in _CONTINUUM:     # "compared to the Hookean and Neo-Hookean models"
            c = _rigid_case(ds, matrix, f)
            if c is None:
                continue
            m_cont = measure(c)
            parts.append(f"{100 * f:.0f} %: " + fmt(matrix, m_net, m_cont))
            flags.append(holds(m_net, m_cont))
    return parts, flags


_NO_RIGID_PAIR = "network and continuum rigid-cell cases at the same fraction"


def _leading_edge_network_largest(ds):
    # §3.1: "Stress concentrated in the matrix at the leading edge of tension in front of the cell [...]. The
    # largest stresses around this leading edge were observed for the network material cases." The largest
    # stresses read both as the region's level and as its peak (Fig. 2's colour maps): both must be the network's.
    if "element_centroid" not in ds or "element_stress_11" not in ds:
        return _not_run("rigid-cell cases with element centroids")

    def measure(case):
        ahead, _ = _ahead_above_elements(ds, case)
        return float(ahead.mean()), float(ahead.max())

    parts, flags = _network_against_continuum(
        ds, measure,
        lambda matrix, n, c: f"network {n[0]:.3g} (peak {n[1]:.3g}) vs {matrix} {c[0]:.3g} (peak {c[1]:.3g}) kPa",
        lambda n, c: n[0] > c[0] and n[1] > c[1])
    return _verdict(parts, flags, _NO_RIGID_PAIR,
                    "matrix σ11 ahead of the cell in direction 1 (x1 > R, x2² + x3² < R²), both its element mean "
                    "and its largest element value, higher for the network than for each continuum matrix "
                    "(linear, Neo-Hookean), every fraction",
                    prefix="matrix σ11 ahead of the rigid cell at the final step (mean, peak over its elements): ")


def _above_cell_network_lowest(ds):
    # §3.1: "in the matrix-only regions above the cell, the network material exhibited lower stresses than
    # the linear elastic and Neo-Hookean matrix cases" — absolute stresses, not the ahead/above ratio
    if "element_centroid" not in ds or "element_stress_11" not in ds:
        return _not_run("rigid-cell cases with element centroids")
    parts, flags = _network_against_continuum(
        ds, lambda case: _ahead_and_above(ds, case)[1],
        lambda matrix, n, c: f"network {n:.3g} vs {matrix} {c:.3g} kPa", lambda n, c: n < c)
    return _verdict(parts, flags, _NO_RIGID_PAIR,
                    "element-mean matrix σ11 above the cell (x2 > R, x1² + x3² < R²) lower for the network than "
                    "for each continuum matrix (linear, Neo-Hookean), every fraction",
                    prefix="matrix σ11 above the rigid cell at the final step: ")


def _network_stress_gradient(ds):
    if "element_centroid" not in ds or "element_stress_11" not in ds:
        return _not_run("rigid-cell cases with element centroids")
    parts, flags = _network_against_continuum(
        ds, lambda case: _ahead_over_above(ds, case),
        lambda matrix, n, c: f"network {n:.3g}, {matrix} {c:.3g}", lambda n, c: n > c)
    return _verdict(parts, flags, _NO_RIGID_PAIR,
                    "σ11 ahead of the cell over σ11 above it larger for the network than for each continuum matrix "
                    "(linear, Neo-Hookean), every fraction",
                    prefix="matrix σ11 ahead of / above the rigid cell at the final step: ")


def _network_nu_above_half(ds):
    vals = {c: _mean_final(ds, c, "composite_poisson_ratio") for c in _cases(ds, matrix="network")
            if ds["has_run"].sel(case=c).any()}
    if not vals:
        return _not_run("network-matrix cases")
    return Verdict(_ok(all(v > 0.5 for v in vals.values())),
                   ", ".join(f"{c}: {v:.3f}" for c, v in vals.items()), "mean ν* > 0.5 in every network case")


def _fig4_network_nu(ds) -> list[tuple[float, dict, dict | None]]:
    """[(cell fraction, the paper's row, the design's row)] of the network's ν* against its 0 % case (Fig. 4b, c),
    by fraction, over the rigid-cell cases that ran with their 0 % case (a finite difference of the means)."""
    out = []
    for p, d in _paper_and_design(fig4_rows(ds, "all")):
        if p.get("matrix") == "network" and p["quantity"] == "nu*" and np.isfinite(p.get("diff", np.nan)):
            out.append((float(ds["cell_fraction"].sel(case=p["group_a"])), p, d))
    return sorted(out, key=lambda t: t[0])


def _interval(r: dict | None) -> tuple[float, float] | None:
    """The 95 % interval of a tested two-group row's Δ, or None."""
    if r is None or r.get("test") == "n/a" or "ci_low" not in r:
        return None
    return float(r["ci_low"]), float(r["ci_high"])


def _nu_trend(ds):
    parts, flags = _fraction_trend(ds, ("linear", "neohookean"), "composite_poisson_ratio", increasing=False)
    if not flags:
        return _not_run("continuum rigid-cell cases")
    net = _by_fraction(ds, "network", "composite_poisson_ratio")
    rows = _fig4_network_nu(ds)
    criterion = ("continuum ν* strictly falling with fraction; network ν* not significantly below its 0 % case at "
                 "any fraction (the paper's two-tailed unpaired t-test, p < 0.05 with Δ < 0)")
    if len(net) < 2 or not rows:
        return Verdict(NOT_RUN, "; ".join(parts) + "; network not run", criterion)

    def not_below(r):
        # a difference ≥ 0 is not significantly below, testable or not
        if r is None:
            return None
        if not r["diff"] < 0:
            return True
        s = _significant(r)
        return None if s is None else not s

    parts.append(f"network: {_fmt_series(net)}")
    parts += [f"network {100 * f:.0f} % − 0 %: {_test_text(p)}{_beside(p, d)}" for f, p, d in rows]
    return _tested_verdict(parts, flags + [not_below(p) for _, p, _ in rows],
                           flags + [not_below(d) for _, _, d in rows], "", criterion)


def _network_nu_significance(ds):
    rows = _fig4_network_nu(ds)
    if not rows or rows[-1][0] < 0.15 - 1e-9:
        return _not_run("network rigid-cell case at 15 % (and its 0 % case) with runs")

    def holds(f, r):
        # higher than without cells at every fraction; significant exactly at 15 % (the paper's p = 0.047)
        if r is None:
            return None
        if not r["diff"] > 0:
            return False
        s = _significant(r)
        return None if s is None else s == (f >= 0.15 - 1e-9)

    parts = [f"{100 * f:.0f} %: {p['mean_a']:.3f} vs {p['mean_b']:.3f}, {_test_text(p)}{_beside(p, d)}"
             for f, p, d in rows]
    low = [(f"{100 * f:.0f} % ", *_interval(p)) for f, p, _ in rows if f < 0.15 - 1e-9 and _interval(p)]
    parts[-1] += _equivalence_text(low)
    return _tested_verdict(parts, [holds(f, p) for f, p, _ in rows], [holds(f, d) for f, _, d in rows], "",
                           "mean ν* above the 0 % case at every fraction; the paper's two-tailed unpaired t-test "
                           "(Δ = rigid − 0 %, n = 3 runs per case) significant (p < 0.05) at 15 % and not at the "
                           "lower fractions",
                           prefix="network ν* vs the 0 % case: ")


# ----------------------------------------------------------------------------- deformable cell

def _pressure_tests(ds) -> list[tuple[float, dict, dict | None]]:
    """[(stiffness ratio, the paper's row, the design's row)] of Fig. 7's compressible − incompressible ν*, by
    increasing ratio, over the pairs (deformable-cell mesh) whose two cases ran (a finite difference of means)."""
    out = [(p["stiffness_ratio"], p, d) for p, d in _paper_and_design(fig7_rows(ds, "all"))
           if p.get("stiffness_ratio") is not None and not _is_anova(p) and np.isfinite(p.get("diff", np.nan))]
    return sorted(out, key=lambda t: t[0])


def _pressure_lowers_nu(ds):
    rows = _pressure_tests(ds)
    if not rows:
        return _not_run("pair of compressible and incompressible network-cell cases")
    return Verdict(_ok(all(p["mean_b"] < p["mean_a"] for _, p, _ in rows)),
                   "; ".join(f"A_cell/A_matrix = {ratio:g}: ν* {p['mean_a']:.3f} → {p['mean_b']:.3f}, "
                             f"{_test_text(p)}{_beside(p, d)}" for ratio, p, d in rows),
                   "mean ν* incompressible < compressible for every stiffness ratio (the means decide; reported "
                   "beside them the tests of Δ = compressible − incompressible, whose significance is the next "
                   "row's)")


_PRESSURE_PAIR = ("none", "incompressible")   # compressible vs incompressible cell
_NO_PAIR = "pair of compressible and incompressible network-cell cases"


def _cell_pairs(ds) -> dict[float, dict[str, str]]:
    """{stiffness ratio: {pressure model: case}} of the network-cell cases that have runs (deformable-cell mesh)."""
    return network_cell_pairs(ds)


def _pressure_groups(ds, models, value: Callable[[str], object] | None = None) -> list[tuple[float, list]]:
    """[(stiffness ratio, [value(case) of the case of each pressure model in ``models``])], by increasing ratio,
    over the ratios whose network-cell cases (:func:`_cell_pairs`) include every one of ``models``;
    without ``value``, the cases themselves."""
    out = []
    for ratio, d in sorted(_cell_pairs(ds).items()):
        if all(m in d for m in models):
            out.append((ratio, [d[m] if value is None else value(d[m]) for m in models]))
    return out


def _ratio_parts(rows, fmt: Callable[..., str], holds: Callable[..., bool]) -> tuple[list[str], list[bool]]:
    """One part 'A_cell/A_matrix = <ratio>' + fmt(*values) and one flag holds(*values) per (ratio, values) row."""
    return [f"A_cell/A_matrix = {ratio:g}{fmt(*v)}" for ratio, v in rows], [holds(*v) for _, v in rows]


def _cell_mean(ds, case, var, runs_only: bool = True) -> float:
    """Mean of an element field over the cell elements at the final step, averaged over runs
    (over every seed, NaN skipped, with ``runs_only=False``)."""
    region = ds["element_region"].sel(case=case).values
    v = ds[var].sel(case=case).isel(step=-1).values
    if runs_only:
        v = v[ds["has_run"].sel(case=case).values]
    return float(np.nanmean(v[:, region == 1]))


def _omega_pressure(ds):
    if "element_omega_11" not in ds:
        return _not_run("network-cell cases with orientation tensors")
    # paired like the other pressure claims: same deformable-cell mesh (a fine-mesh case would
    # otherwise be compared with a coarse one), runs only
    rows = _pressure_groups(ds, _PRESSURE_PAIR, lambda c: _cell_mean(ds, c, "element_omega_11"))
    parts, flags = _ratio_parts(rows, lambda a, b: f": ⟨Ω11⟩ {a:.4f} → {b:.4f}", lambda a, b: b < a)
    # beside each, the tests of the difference on each run's cell-element mean (the unit of replication; not the
    # paper's elements-as-replicates test): reported, not judged — the paper claims no significance for Ω
    tests = {(p["group_a"], p["group_b"]): (p, d) for p, d in _paper_and_design(fig6b_rows(ds, "all"))
             if p["quantity"] == "<Omega11>"}
    pairs = _pressure_groups(ds, _PRESSURE_PAIR)
    parts = [f"{part} ({_test_text(tests[tuple(cases)][0])}{_beside(*tests[tuple(cases)])})"
             if tuple(cases) in tests else part for part, (_, cases) in zip(parts, pairs)]
    return _verdict(parts, flags, _NO_PAIR, "cell-element mean Ω11 at the final step lower with pressure (the "
                    "means decide; reported beside them the unpaired and the paired t-test of the runs' "
                    "cell-element means, Δ = compressible − incompressible)")


def _pressure_raises_cell_stress(ds):
    if "element_stress_11" not in ds:
        return _not_run("network-cell cases")
    rows = _pressure_groups(ds, _PRESSURE_PAIR, lambda c: _cell_mean(ds, c, "element_stress_11"))
    parts, flags = _ratio_parts(rows, lambda a, b: f": {a:.3g} → {b:.3g} kPa", lambda a, b: b > a)
    return _verdict(parts, flags, _NO_PAIR, "higher with pressure for every stiffness ratio",
                    prefix="cell-element mean network σ11 at the final step: ")


def _traction_range(ds, case, with_pressure: bool = False) -> list[float]:
    """[min, max] over the cell-surface quads of the run-averaged network n·σ·n at the final step (kPa);
    ``with_pressure``: of the cell's whole surface stress, network n·σ·n − p (paper Fig. 8, 'network − pressure')."""
    runs = ds["has_run"].sel(case=case).values
    t = ds["cell_traction_network"].sel(case=case).isel(step=-1).values[runs]
    if with_pressure:
        t = t + ds["cell_traction_pressure"].sel(case=case).isel(step=-1).values[runs]
    # quads beyond this mesh's (the dataset pads to the largest mesh) are NaN in every run: left out
    quads = np.isfinite(t).any(axis=0)
    t = np.nanmean(t[:, quads], axis=0)
    return [float(t.min()), float(t.max())]


_ABSTRACT_VS_FIG9 = ("the paper contradicts itself here: its abstract says \"the ECM network exerted negligible "
                     "compression on the cell, even when the stiffness of fibers in the network was increased "
                     "relative to the cell\", its §3.2 on Fig. 9(c) says \"for the stiff cell, the matrix pushed in "
                     "on the cell\"")


def _negligible_compression(ds):
    # The Fig. 8 caption judges regions: "The cell surface region under the Poisson effect (regions B and C) did
    # not exhibit large compressive stresses." So the region means decide; the single-quad extremes stand beside.
    if "cell_quad_normal" not in ds or "cell_traction_network" not in ds:
        return _not_run("network-cell cases with cell-surface tractions and quad geometry")
    parts, flags, quad_flags = [], [], []
    for ratio, case, m in _compressible_regions(ds):
        tmin, tmax = _traction_range(ds, case)
        flags.append(min(m["B"], m["C"]) >= -_SMALL_TRACTION * m["A"])
        quad_flags.append(tmin >= -_SMALL_TRACTION * tmax)
        parts.append(f"A_cell/A_matrix = {ratio:g}: A {m['A']:.3g}, B {m['B']:.3g}, C {m['C']:.3g} kPa "
                     f"(single quads: min {tmin:.3g}, max {tmax:.3g} kPa)")
    verdict = _verdict(parts, flags, "compressible network-cell cases",
                       f"region means of B and C ≥ −{100 * _SMALL_TRACTION:.0f} % of region A's, every stiffness "
                       f"ratio ({_SMALL_TEXT}; {_REGIONS_TEXT}); the single-quad extremes beside: most compressive "
                       f"quad ≥ −{100 * _SMALL_TRACTION:.0f} % of the most tensile",
                       prefix="compressible cell, network n·σ·n on the cell surface at the final step, region means: ")
    quad = _ok(all(quad_flags))
    note = (f". By the single-quad extremes instead: {quad} — the verdict flips between the measures"
            if quad != verdict.verdict else f". By the single-quad extremes too: {quad}")
    return Verdict(verdict.verdict, verdict.measured + note + f"; {_ABSTRACT_VS_FIG9}", verdict.test)


def _pressure_widens_cell(ds):
    if "cell_dimension_ratio_3" not in ds:
        return _not_run("network-cell cases with cell dimensions")
    rows = _pressure_groups(ds, _PRESSURE_PAIR, lambda c: _mean_final(ds, c, "cell_dimension_ratio_3"))
    parts, flags = _ratio_parts(rows, lambda a, b: f": {a:.4f} → {b:.4f}", lambda a, b: b > a)
    return _verdict(parts, flags, _NO_PAIR, "larger with pressure for every stiffness ratio",
                    prefix="cell/composite dimension in direction 3 at the final step: ")


def _fig7_anova(ds, pressure: str) -> list[tuple[dict, dict | None]]:
    """[(the paper's row, the design's row)] of Fig. 7's ANOVA of ν* across the stiffness ratios for one cell
    pressure model (at most one pair: the one-way ANOVA, or its n/a row, and the repeated-measures ANOVA)."""
    return [(p, d) for p, d in _paper_and_design(fig7_rows(ds, "all"))
            if p.get("cell_pressure") == pressure and _is_anova(p)]


def _fig7_pairwise(ds, pressure: str, test: str) -> list[dict]:
    """Fig. 7's Bonferroni rows of ``test`` (pooled-MSE or paired) across the stiffness ratios of one pressure."""
    return [r for r in fig7_rows(ds, "all") if r.get("test") == test and r.get("cell_pressure") == pressure]


def _anova_compressible(ds):
    rows = _fig7_anova(ds, "none")
    if not rows:
        return _not_run("three compressible network-cell cases with ≥ 2 runs")
    p, d = rows[0]

    def similar(r):
        return None if r is None or r.get("test") == "n/a" else bool(r["p_value"] >= _ALPHA)

    pairs = [(f"{r['group_a']} − {r['group_b']} ", r["ci_low"], r["ci_high"])
             for r in _fig7_pairwise(ds, "none", POOLED_BONFERRONI)]
    return _tested_verdict([f"{_test_text(p)}{_beside(p, d)}{_equivalence_text(pairs)} (simultaneous, pooled MSE)"],
                           [similar(p)], [similar(d)], "",
                           "the paper's one-way ANOVA of ν* across the stiffness ratios (n = 3 runs per case) not "
                           "significant (p ≥ 0.05)")


def _stiff_cell_nu_incompressible(ds):
    rows = _fig7_anova(ds, "incompressible")
    cases = {ratio: d["incompressible"] for ratio, d in _cell_pairs(ds).items() if "incompressible" in d}
    stiff = [c for ratio, c in cases.items() if ratio > 1 + 1e-9]
    others = [c for ratio, c in sorted(cases.items()) if ratio <= 1 + 1e-9]
    if not rows or not stiff or len(others) < 2:
        return _not_run("three incompressible network-cell cases with ≥ 2 runs")
    stiff = stiff[0]
    anova, anova_design = rows[0]
    all_rows = fig7_rows(ds, "all")

    def pair_row(test, other):
        found = [r for r in all_rows if r.get("test") == test and r.get("cell_pressure") == "incompressible"
                 and {r["group_a"], r["group_b"]} == {stiff, other}]
        return found[0] if found else None

    def above(r):
        if r is None:
            return None
        if not (r["diff"] > 0 if r["group_a"] == stiff else r["diff"] < 0):
            return False
        return _significant(r)

    parts, flags, design_flags = [f"one-way ANOVA: {_test_text(anova)}{_beside(anova, anova_design)}"], [], []
    for other in others:
        p, d = pair_row(POOLED_BONFERRONI, other), pair_row(PAIRED_BONFERRONI, other)
        if p is None:
            parts.append(f"{stiff} vs {other}: not testable (no pairwise comparison: "
                         f"{anova.get('reason', 'the case is not in the one-way ANOVA')})")
        else:
            parts.append(f"{p['group_a']} − {p['group_b']}: {_test_text(p)}{_beside(p, d)}")
        flags.append(above(p))
        design_flags.append(above(d))
    return _tested_verdict(parts, flags, design_flags, "",
                           "the paper's Bonferroni comparisons after its one-way ANOVA (pooled MSE, n = 3 runs per "
                           "case): the stiffer cell's ν* significantly (adjusted p < 0.05) above both other "
                           "incompressible cases")


def _refinement(ds):
    from netfem.analysis.figures.fig_bulk_and_refinement import refinement_difference, refinement_pair

    pair = refinement_pair(ds)
    if pair is None:
        return _not_run("case run on both the coarse and the fine mesh")
    d = refinement_difference(ds, *pair)
    seeds = ds["has_run"].sel(case=pair[0]).values & ds["has_run"].sel(case=pair[1]).values
    per_seed = {int(ds["seed"].values[k]): refinement_difference(ds, *pair, seed=k) for k in np.flatnonzero(seeds)}
    by_seed = ", ".join(f"{s}: {100 * v:.2f} %" for s, v in per_seed.items())
    below = sum(v < 0.03 for v in per_seed.values())
    return Verdict(_ok(d < 0.03), f"{pair[0]} vs {pair[1]}: mean |Δσ11|/σ11 = {100 * d:.2f} % between the seed-mean "
                   f"curves (the paper's statement, a difference of the mean responses of its three runs); seed by "
                   f"seed, coarse against fine of the same pool: {by_seed} ({below} of {len(per_seed)} below 3 %)",
                   "mean relative difference of the σ11-strain curves < 3 % (the paper's number, §2.2.2)")


def _bulk_between(ds):
    rows = [(ratio, [label] + [_mean_final(ds, c, var) for c in cases])
            for ratio, cases in _pressure_groups(ds, ("none", "bulk", "incompressible"))
            for var, label in (("composite_stress_11", "σ11"), ("composite_poisson_ratio", "ν*"))]
    parts, flags = _ratio_parts(rows, lambda label, a, m, b: f" {label}: {a:.4g} / {m:.4g} / {b:.4g}",
                                lambda label, a, m, b: min(a, b) <= m <= max(a, b))
    return _verdict(parts, flags, "compressible, bulk and incompressible versions of a network-cell case",
                    "the bulk-modulus cell's σ11 and ν* lie between the two extremes",
                    prefix="compressible / bulk / incompressible at the final step: ")


def _ratio_class(ratio: float) -> str:
    return "stiffer cell" if ratio > 1 + 1e-9 else ("stiffer matrix" if ratio < 1 - 1e-9 else "equal")


def _pressure_nu_significance(ds):
    rows = _pressure_tests(ds)
    if {_ratio_class(ratio) for ratio, _, _ in rows} != {"stiffer cell", "equal", "stiffer matrix"}:
        return _not_run("compressible and incompressible network-cell cases at all three stiffness ratios "
                        "with runs")

    def holds(ratio, r):
        if r is None:
            return None
        if _ratio_class(ratio) == "equal":
            s = _significant(r)
            return None if s is None else not s
        if not r["diff"] > 0:
            return False
        return _significant(r)

    rows = sorted(rows, key=lambda t: -t[0])
    parts = [f"A_cell/A_matrix = {ratio:g}: {_test_text(p)}{_beside(p, d)}"
             + (_equivalence_text([("", *_interval(p))]) if _ratio_class(ratio) == "equal" and _interval(p) else "")
             for ratio, p, d in rows]
    return _tested_verdict(parts, [holds(ratio, p) for ratio, p, _ in rows], [holds(ratio, d) for ratio, _, d in rows],
                           "", "Δ = compressible − incompressible ν*, the paper's two-tailed unpaired t-test (n = 3 "
                           "runs per case): p < 0.05 with Δ > 0 for the stiffer cell and the stiffer matrix, "
                           "p ≥ 0.05 for equal stiffness",
                           prefix="ν* compressible vs incompressible: ")


def _compressible_cell_shape(ds):
    if "cell_dimension_ratio_1" not in ds:
        return _not_run("network-cell cases with cell dimensions")

    def shape(case):
        return _mean_final(ds, case, "cell_dimension_ratio_1"), _mean_final(ds, case, "cell_dimension_ratio_3")

    def holds(ratio, r1, r3):
        kind = _ratio_class(ratio)
        if kind == "equal":              # "little change in cell proportion in both directions" (1 %)
            return abs(r1 - 1) < 0.01 and abs(r3 - 1) < 0.01
        if kind == "stiffer matrix":     # elongates in 1, without a similar contraction in 3
            return r1 > 1 and abs(r3 - 1) < abs(r1 - 1)
        return r1 < 1 and r3 > 1         # stiffer cell: resists deformation in both directions

    rows = [(ratio, shape(case)) for ratio, (case,) in _pressure_groups(ds, ("none",))]
    parts = [f"A_cell/A_matrix = {ratio:g}: {r1:.4f}, {r3:.4f}" for ratio, (r1, r3) in rows]
    flags = [holds(ratio, r1, r3) for ratio, (r1, r3) in rows]
    return _verdict(parts, flags, "compressible network-cell cases",
                    "equal: both ratios within 1 % of 1 (our reading of 'little change in cell proportion', the "
                    "paper gives no number); stiffer matrix: ratio 1 > 1 and |ratio 3 − 1| < |ratio 1 − 1|; "
                    "stiffer cell: ratio 1 < 1 and ratio 3 > 1",
                    prefix="compressible cell / composite dimension in directions 1, 3 at the final step: ")


def _rve_stretch_at_final_snapshot(ds, case) -> float:
    """Run mean of the representative cell RVE's mean fiber stretch at its last snapshot (10 % strain)."""
    runs = ds["has_run"].sel(case=case).values
    lam = ds["rve_mean_fiber_stretch"].sel(case=case).values[runs]       # (run, snapshot)
    last = [row[np.isfinite(row)][-1] for row in lam if np.isfinite(row).any()]
    return float(np.mean(last)) if last else float("nan")


def _pressure_stretches_fibers(ds):
    if "rve_mean_fiber_stretch" not in ds:
        return _not_run("network-cell cases with a representative RVE")
    rows = _pressure_groups(ds, _PRESSURE_PAIR, lambda c: _rve_stretch_at_final_snapshot(ds, c))
    parts, flags = _ratio_parts(rows, lambda a, b: f": {a:.4f} → {b:.4f}", lambda a, b: b > a)
    return _verdict(parts, flags, _NO_PAIR, "larger with pressure for every stiffness ratio (the same element "
                    "and network per seed in both cases)",
                    prefix="representative cell RVE, mean fiber stretch at the last snapshot: ")


def _two_tests(label: dict, a: dict[int, float], b: dict[int, float], pairing: str) -> str:
    """'<the paper's unpaired t-test>; beside it, <the paired t-test by seed>' of the runs {seed: value} of two
    cases (reported beside a verdict the means decide)."""
    from netfem.analysis.study_statistics import _paired_row, _t_row

    paper = _t_row(label, np.array(list(a.values())), np.array(list(b.values())))
    return f"{_test_text(paper)}{_beside(paper, _paired_row(label, a, b, pairing))}"


def _per_seed(values: dict[int, float], fmt: str = ".4f") -> str:
    return ", ".join(f"{s}: {format(v, fmt)}" for s, v in sorted(values.items()))


def _pressure_shortens_cell(ds):
    if "cell_dimension_ratio_1" not in ds:
        return _not_run("network-cell cases with cell dimensions")
    var = "cell_dimension_ratio_1"
    parts, flags = [], []
    for ratio, (comp, inc) in _pressure_groups(ds, _PRESSURE_PAIR):
        if _ratio_class(ratio) == "equal":
            continue
        a, b = _mean_final(ds, comp, var), _mean_final(ds, inc, var)
        runs_a, runs_b = _by_seed(ds, comp, var), _by_seed(ds, inc, var)
        flags.append(b < a)
        seeds = sorted(set(runs_a) & set(runs_b))
        lower = [s for s in seeds if runs_b[s] < runs_a[s]]
        by_seed = (f"by seed {_per_seed(runs_a)} → {_per_seed(runs_b)}, smaller with pressure at "
                   f"{len(lower)} of {len(seeds)} seeds")
        label = {"quantity": var, "group_a": comp, "group_b": inc}
        parts.append(f"A_cell/A_matrix = {ratio:g}: {a:.4f} → {b:.4f} ({by_seed}; Δ = compressible − "
                     f"incompressible: {_two_tests(label, runs_a, runs_b, SAME_MESH)})")
    return _verdict(parts, flags, "pair of compressible and incompressible cells with unequal stiffness",
                    "mean smaller with pressure for the stiffer cell and the stiffer matrix (the means decide, as "
                    "the paper reads Fig. 9; beside them the values by seed and the paper's unpaired t-test with "
                    "the paired one)",
                    prefix="cell/composite dimension in direction 1 at the final step: ")


def _pressure_traction_magnitudes(ds):
    # §3.2: "addition of pressure had the effect of increasing the magnitudes of both the tensile and compressive
    # stresses on the cell": judged, as the Fig. 8 caption does, by regions — the most tensile and the most
    # compressive region mean; the single-quad range stands beside
    if "cell_quad_normal" not in ds or "cell_traction_pressure" not in ds:
        return _not_run("network-cell cases with cell-surface tractions and quad geometry")
    parts, flags, quad_flags = [], [], []
    for ratio, (comp, inc) in _pressure_groups(ds, _PRESSURE_PAIR):
        c, i = region_means(ds, comp), region_means(ds, inc, with_pressure=True)
        if not all(np.isfinite(v) for v in (*c.values(), *i.values())):
            raise NothingToMeasure(f"{comp}, {inc}: a cell-surface region without tractions")
        cmin, cmax, imin, imax = min(c.values()), max(c.values()), min(i.values()), max(i.values())
        qcmin, qcmax = _traction_range(ds, comp)
        qimin, qimax = _traction_range(ds, inc, with_pressure=True)
        flags.append(imax > cmax and imin < cmin)
        quad_flags.append(qimax > qcmax and qimin < qcmin)
        parts.append(f"A_cell/A_matrix = {ratio:g}: region means [{cmin:.3g}, {cmax:.3g}] → [{imin:.3g}, {imax:.3g}] "
                     f"kPa (single quads: [{qcmin:.3g}, {qcmax:.3g}] → [{qimin:.3g}, {qimax:.3g}] kPa)")
    verdict = _verdict(parts, flags, _NO_PAIR, "the incompressible cell's most tensile region mean larger and its "
                       "most compressive region mean lower than the compressible cell's, every stiffness ratio "
                       f"({_REGIONS_TEXT}); the single-quad range beside",
                       prefix="n·σ·n on the cell surface at the final step, lowest and highest region mean, "
                       "compressible (network) → incompressible (network − p): ")
    if verdict.verdict == NOT_RUN:
        return verdict
    quad = _ok(all(quad_flags))
    note = (f". By the single-quad range instead: {quad} — the verdict flips between the measures"
            if quad != verdict.verdict else f". By the single-quad range too: {quad}")
    return Verdict(verdict.verdict, verdict.measured + note, verdict.test)


def _ahead_above_elements(ds, case) -> tuple[np.ndarray, np.ndarray]:
    """Run-mean element σ11 at the final step (kPa) of the matrix elements *ahead of* the cell in the
    stretch direction (centroid x1 > R, x2² + x3² < R²) and of the cell-free matrix *above* it (x2 > R,
    x1² + x3² < R²), R the cell radius of the eighth sphere in the unit box, π R³ / 6 = cell fraction."""
    c = ds["element_centroid"].sel(case=case).values
    region = ds["element_region"].sel(case=case).values
    R = (6.0 * float(ds["cell_fraction"].sel(case=case)) / np.pi) ** (1.0 / 3.0)
    matrix = region == 0
    ahead = matrix & (c[:, 0] > R) & (c[:, 1] ** 2 + c[:, 2] ** 2 < R ** 2)
    above = matrix & (c[:, 1] > R) & (c[:, 0] ** 2 + c[:, 2] ** 2 < R ** 2)
    s11 = ds["element_stress_11"].sel(case=case).isel(step=-1).values[ds["has_run"].sel(case=case).values]
    s11 = s11.mean(axis=0)
    if not (ahead.any() and above.any()) or not (np.isfinite(s11[ahead]).all() and np.isfinite(s11[above]).all()):
        raise NothingToMeasure(f"{case}: no (finite) matrix elements ahead of or above the cell")
    return s11[ahead], s11[above]


def _ahead_and_above(ds, case) -> tuple[float, float]:
    """Element means of :func:`_ahead_above_elements`: matrix σ11 ahead of and above the cell, kPa."""
    ahead, above = _ahead_above_elements(ds, case)
    return float(ahead.mean()), float(above.mean())


def _ahead_over_above(ds, case) -> float:
    """σ11 ahead of the cell over σ11 above it (:func:`_ahead_and_above`): a stress gradient only while the
    matrix above the cell is in tension."""
    ahead, above = _ahead_and_above(ds, case)
    if not above > 0:
        raise NothingToMeasure(f"{case}: σ11 above the cell {above:.3g} kPa ≤ 0, no ratio of stresses")
    return ahead / above


def _matrix_ahead_of_cell(ds):
    if "element_centroid" not in ds or "element_stress_11" not in ds:
        return _not_run("network-cell cases with element centroids")
    rows = []
    for ratio, d in sorted(_cell_pairs(ds).items(), reverse=True):
        if _ratio_class(ratio) == "equal":
            continue
        for pressure in ("none", "incompressible"):
            if pressure in d:
                rows.append((ratio, pressure, *_ahead_and_above(ds, d[pressure])))
    parts = [f"A_cell/A_matrix = {ratio:g}, {'compressible' if p == 'none' else p}: {a:.3g} vs {b:.3g} kPa"
             for ratio, p, a, b in rows]
    flags = [(a > b) if _ratio_class(ratio) == "stiffer cell" else (a < b) for ratio, _, a, b in rows]
    return _verdict(parts, flags, "network-cell case with unequal stiffness",
                    "stiffer cell: matrix ahead above the cell-free matrix above the cell; stiffer matrix: below it "
                    "(every pressure model run)",
                    prefix="matrix σ11 at the final step, ahead of the cell (stretch direction) vs above it: ")


def _pressure_raises_matrix_ahead(ds):
    # §3.2: "In all cases, incorporation of hydrostatic pressure [...] increased the stresses borne by the
    # filament networks in the cell, countered by similar qualitative increases in matrix stresses directly
    # ahead of the cell in the stretch direction": all three stiffness ratios, or no verdict
    if "element_centroid" not in ds or "element_stress_11" not in ds:
        return _not_run("network-cell cases with element centroids")
    rows = _pressure_groups(ds, _PRESSURE_PAIR, lambda c: _ahead_and_above(ds, c)[0])
    if {_ratio_class(ratio) for ratio, _ in rows} != {"stiffer cell", "equal", "stiffer matrix"}:
        return _not_run("compressible and incompressible network-cell cases at all three stiffness ratios")
    parts, flags = _ratio_parts(rows, lambda a, b: f": {a:.3g} → {b:.3g} kPa", lambda a, b: b > a)
    return _verdict(parts, flags, _NO_PAIR, "element-mean matrix σ11 ahead of the cell (x1 > R, x2² + x3² < R²) "
                    "higher with pressure, for each of the three stiffness ratios",
                    prefix="matrix σ11 ahead of the cell at the final step, compressible → incompressible: ")


# ----------------------------------------------------------------------------- cell surface (Fig. 8)
# Regions A (facing direction 1), B, C (facing 2, 3) from each quad's reference outward normal and
# area-weighted region means: netfem.analysis.claims_cell.

_REGIONS_TEXT = ("regions by the reference outward normal n of each cell-surface quad: A where |n1|, B where "
                 "|n2|, C where |n3| is the largest component; area-weighted means")


def _compressible_regions(ds) -> list[tuple[float, str, dict[str, float]]]:
    """[(stiffness ratio, case, {region: mean})]: region means of the compressible cells' network n·σ·n (kPa)."""
    rows = []
    for ratio, (case,) in _pressure_groups(ds, ("none",)):
        m = region_means(ds, case)
        if not all(np.isfinite(v) for v in m.values()):
            raise NothingToMeasure(f"{case}: a cell-surface region without tractions")
        rows.append((ratio, case, m))
    return rows


def _traction_regions(ds):
    # §3.2: "the cell networks developed large tensile stresses in region facing the 1-direction [...] (region
    # A), contrasted with smaller stresses in the regions facing the transverse directions (regions B and C)"
    if "cell_quad_normal" not in ds or "cell_traction_network" not in ds:
        return _not_run("network-cell cases with cell-surface tractions and quad geometry")
    rows = [(ratio, (m["A"], m["B"], m["C"])) for ratio, _, m in _compressible_regions(ds)]
    parts, flags = _ratio_parts(rows, lambda a, b, c: f": A {a:.3g}, B {b:.3g}, C {c:.3g} kPa",
                                lambda a, b, c: a > 0 and abs(b) < a and abs(c) < a)
    return _verdict(parts, flags, "compressible network-cell cases",
                    f"region A tensile (> 0) and larger than |B| and |C|, every stiffness ratio ({_REGIONS_TEXT})",
                    prefix="compressible cell, network n·σ·n on the cell surface at the final step, region means: ")


# Our choice, not the paper's (it gives no number): a region traction within a tenth of region A's, the largest
# on the surface, is "about stress-free" / "no large compression"; beyond it, "net tensile".
_SMALL_TRACTION = 0.10
_SMALL_TEXT = (f"{100 * _SMALL_TRACTION:.0f} % of region A is our threshold, the paper gives none: a tenth of the "
               "largest traction on the surface")


def _traction_lateral_regions(ds):
    # §3.2: "Since the transverse surfaces were stress free, the cell regions B and C were expected to be stress
    # free regardless of the relative stiffness [...]. In the 10× stiffer cell and 10× stiffer matrix cases,
    # however, these regions exhibited nonzero tensile stresses [...] a net positive traction even in these
    # transverse regions" — so with equal stiffness they are (about) stress free. The region means decide, as for
    # every Fig. 8 finding; beside them the transverse traction, the region mean beyond the share a uniaxial
    # stress puts on the oblique quads of B and C (claims_cell module docstring: 0.19-0.21 of A on these meshes).
    if "cell_quad_normal" not in ds or "cell_traction_network" not in ds:
        return _not_run("network-cell cases with cell-surface tractions and quad geometry")

    def holds(ratio, a, b, c):
        band = _SMALL_TRACTION * a
        if _ratio_class(ratio) == "equal":
            return a > 0 and abs(b) < band and abs(c) < band
        return a > 0 and b > band and c > band     # net tensile: beyond the stress-free band

    parts, flags, share_flags = [], [], []
    for ratio, case, m in _compressible_regions(ds):
        tr = transverse_traction(m, region_n1_squared(ds, case))
        flags.append(holds(ratio, m["A"], m["B"], m["C"]))
        share_flags.append(holds(ratio, m["A"], tr["B"], tr["C"]))
        parts.append(f"A_cell/A_matrix = {ratio:g}: A {m['A']:.3g}, B {m['B']:.3g} (transverse {tr['B']:.3g}), "
                     f"C {m['C']:.3g} (transverse {tr['C']:.3g}) kPa")
    verdict = _verdict(parts, flags, "compressible network-cell cases",
                       f"region means of B and C: equal stiffness within ±{100 * _SMALL_TRACTION:.0f} % of A's "
                       f"(about stress-free); stiffer cell and stiffer matrix above +{100 * _SMALL_TRACTION:.0f} % "
                       f"of A's (net tensile); A > 0 ({_SMALL_TEXT}; {_REGIONS_TEXT}). Beside them the transverse "
                       "traction (region mean − A ⟨n1²⟩_region / ⟨n1²⟩_A: beyond the share of a uniaxial stress, "
                       "whose transverse surfaces are stress free)",
                       prefix="compressible cell, network n·σ·n on the cell surface at the final step, region means: ")
    share = _ok(all(share_flags))
    flips = [f"{ratio:g}" for (ratio, _, _), f, g in zip(_compressible_regions(ds), flags, share_flags) if f != g]
    note = (f". By the transverse traction instead: {share} — the verdict flips between the measures"
            if share != verdict.verdict else f". By the transverse traction too: {share}")
    if flips:
        note += f" (the stiffness ratios judged differently by the two measures: {', '.join(flips)})"
    return Verdict(verdict.verdict, verdict.measured + note, verdict.test)


def _pressure_lateral_compression(ds):
    # §3.2: "addition of pressure had the effect of increasing the magnitudes of both the tensile and compressive
    # stresses on the cell, with regions B and C now more evidently under compression, especially in the 10×
    # stiffer matrix case"
    if "cell_quad_normal" not in ds or "cell_traction_pressure" not in ds:
        return _not_run("network-cell cases with cell-surface tractions and quad geometry")
    rows = []
    for ratio, (comp, inc) in _pressure_groups(ds, _PRESSURE_PAIR):
        c, i = region_means(ds, comp), region_means(ds, inc, with_pressure=True)
        if not all(np.isfinite(v) for v in (*c.values(), *i.values())):
            raise NothingToMeasure(f"{comp}, {inc}: a cell-surface region without tractions")
        rows.append((ratio, (c["B"], c["C"], i["B"], i["C"])))
    parts, flags = _ratio_parts(rows, lambda cb, cc, ib, ic: f": B {cb:.3g} → {ib:.3g}, C {cc:.3g} → {ic:.3g} kPa",
                                lambda cb, cc, ib, ic: ib < min(cb, 0.0) and ic < min(cc, 0.0))
    lateral = {ratio: (ib + ic) / 2 for ratio, (_, _, ib, ic) in rows}
    soft = [r for r in lateral if _ratio_class(r) == "stiffer matrix"]
    if soft and len(lateral) >= 2:     # "especially in the 10× stiffer matrix case"
        flags.append(lateral[soft[0]] == min(lateral.values()))
        parts.append(f"most compressive (B + C)/2 with pressure: A_cell/A_matrix = {min(lateral, key=lateral.get):g}")
    return _verdict(parts, flags, _NO_PAIR,
                    "incompressible cell (network − p): B and C means negative and below the compressible cell's "
                    "(network), every stiffness ratio; the stiffer matrix's (B + C)/2 the most negative "
                    f"({_REGIONS_TEXT})",
                    prefix="region means of n·σ·n at the final step, compressible (network) → incompressible "
                    "(network − p): ")


# ----------------------------------------------------------------------------- cell shape (Fig. 9)

def _cell_sigma22_sign(ds):
    # §3.2 on Fig. 9(c), (g): "For the stiff cell (Fig. 9(c)), the matrix pushed in on the cell, whereas for the
    # stiff matrix, σ22 was positive for the cell, indicating that the cell was being pulled out by the matrix."
    # The abstract says instead that "the ECM network exerted negligible compression on the cell, even when the
    # stiffness of fibers in the network was increased relative to the cell" (the negligible-compression row);
    # this row follows §3.2: the sign of σ22, not its size.
    if "element_stress_22" not in ds or "element_region" not in ds:
        return _not_run("network-cell cases with element σ22")
    rows = [(ratio, [_cell_mean(ds, case, "element_stress_22")]) for ratio, (case,) in _pressure_groups(ds, ("none",))
            if _ratio_class(ratio) != "equal"]
    parts = [f"A_cell/A_matrix = {ratio:g}: {s22:.3g} kPa" for ratio, (s22,) in rows]
    flags = [(s22 < 0) if _ratio_class(ratio) == "stiffer cell" else (s22 > 0) for ratio, (s22,) in rows]
    return _verdict(parts, flags, "compressible network-cell case with unequal stiffness",
                    "cell-element mean σ22 < 0 for the stiffer cell ('the matrix pushed in on the cell') and > 0 "
                    "for the stiffer matrix ('the cell was being pulled out'); follows §3.2, not the abstract's "
                    "'negligible compression on the cell'",
                    prefix="compressible cell, cell-element mean σ22 at the final step: ")


# ----------------------------------------------------------------------------- Discussion

def _by_seed(ds, case, var) -> dict[int, float]:
    """{seed: ``var`` at the final step} over the seeds with a run of ``case`` and a finite value."""
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=-1)
    run = ds["has_run"].sel(case=case).values
    return {int(s): float(x) for s, x, ok in zip(ds["seed"].values, v.values, run) if ok and np.isfinite(x)}


def _network_nu_similar_across_fractions(ds):
    # Discussion: "The multiscale model predicted similar composite Poisson's ratios regardless of the volume
    # fraction of rigid cell." The paper's own test for "similar" is a non-significant difference (§3.2:
    # "Similar to the rigid cell cases, no significant differences in ν* were observed"): its one-way ANOVA over
    # the fractions that hold a rigid cell (the cell-free 0 % case is no "volume fraction of rigid cell", and §3.1
    # reports 15 % significantly above it, p = 0.047, without calling the ratios dissimilar) decides. The runs of
    # one seed at every fraction draw their networks from the same pool (on different meshes: the "same pool"
    # pairing of Fig. 4), so beside it stands a repeated-measures ANOVA with the seeds as blocks.
    runs: dict[float, dict[int, float]] = {}
    meshes = set()
    for c in _cases(ds, matrix="network", cell_model="rigid"):
        v = _by_seed(ds, c, "composite_poisson_ratio")
        f = float(ds["cell_fraction"].sel(case=c))
        if len(v) >= 2 and f not in runs:
            runs[f] = v
            meshes.add(str(ds["mesh"].sel(case=c).item()) if "mesh" in ds.coords else "")
    if len(runs) < 2:
        return _not_run("network rigid-cell cases at two or more fractions with ≥ 2 runs each")
    runs = dict(sorted(runs.items()))
    names = {f: f"{100 * f:.0f} %" for f in runs}
    seeds = sorted(set.intersection(*(set(v) for v in runs.values())))
    pairing = (SAME_MESH if len(meshes) == 1 else SAME_POOL).split(":")[0]
    means = _fmt_series({f: float(np.mean(list(v.values()))) for f, v in runs.items()})
    groups = {names[f]: np.array(list(v.values())) for f, v in runs.items()}
    try:
        b = one_way_anova(groups, LEVEL)
        pairs = bonferroni_pairwise(groups, LEVEL)
    except DegenerateSampleError as err:
        paper, similar, pairs = f"not testable ({err})", None, []
    else:
        paper = (f"F = {_g(b.F)} (df {b.df_between}, {b.df_within}), p = {_g(b.p_value)}, η² = "
                 f"{_g(b.effect_size)} [{_g(b.effect_ci_low)}, {_g(b.effect_ci_high)}] (one-way ANOVA, seeds as "
                 f"independent samples)")
        similar = bool(b.p_value >= _ALPHA)
    if len(seeds) < 2:
        design, design_similar = f"not testable (needs ≥ 2 seeds run at every fraction, have {len(seeds)})", None
    else:
        try:
            a = repeated_measures_anova({names[f]: [v[s] for s in seeds] for f, v in runs.items()}, LEVEL)
        except DegenerateSampleError as err:
            design, design_similar = f"not testable ({err})", None
        else:
            design = (f"F = {_g(a.F)} (df {a.df_treatment}, {a.df_error}), Greenhouse–Geisser ε = "
                      f"{a.epsilon_gg:.2f}, p = {_g(a.p_value)}, partial η² = {_g(a.effect_size)} "
                      f"[{_g(a.effect_ci_low)}, {_g(a.effect_ci_high)}] (repeated measures, seeds "
                      f"{', '.join(map(str, seeds))} as blocks, {pairing}, n = {len(seeds)})")
            design_similar = bool(a.p_value >= _ALPHA)
    beside = f"; beside it, {design}"
    if similar is not None and design_similar is not None and similar != design_similar:
        beside += (" — the tests disagree: the repeated-measures ANOVA finds the differences significant, the "
                   f"paper's does not ({_WHY_DISAGREE})" if similar else
                   " — the tests disagree: the paper's ANOVA finds the differences significant, the repeated-"
                   "measures ANOVA does not")
    equivalence = _equivalence_text([(f"{r.group_a} − {r.group_b} ", r.ci_low, r.ci_high) for r in pairs])
    return _tested_verdict([f"network ν* at the final step: {means}",
                            paper + beside + equivalence + (" (simultaneous, pooled MSE)" if pairs else "")],
                           [similar], [design_similar], "",
                           "the paper's one-way ANOVA of the network's ν* across the rigid-cell fractions (0 % "
                           "excluded; n = 3 runs per fraction) not significant (p ≥ 0.05)")


def _monotone_between(values: list[float]) -> bool:
    """No step of ``values`` against the direction from its first to its last value (ties allowed), so every
    value lies between the two ends; False with a NaN."""
    v = np.asarray(values, dtype=float)
    if not np.isfinite(v).all():
        return False
    d = np.diff(v)
    direction = np.sign(v[-1] - v[0])
    return bool(np.all(d == 0)) if direction == 0 else bool(np.all(direction * d >= 0))


_BULK_QUANTITIES = (("ν*", "composite_poisson_ratio", "", ".4g"), ("σ11", "composite_stress_11", " kPa", ".4g"),
                    ("V/V0", "cell_volume_ratio", "", ".5g"), ("p", "cell_pressure", " kPa", ".4g"))


def _bulk_modulus_sweep(ds):
    # Beyond the paper, the Discussion's hypothesis answered along K_c: "a cell is likely to be 'moderately'
    # compressible [...] we hypothesize that our results would lie between our extreme cases of the
    # compressible and incompressible cells" (p = −K_c (V/V0 − 1), Eq. 10's bulk-modulus form). Needs the
    # full study: the K_c cases are generated by a sweep, which paper_cases drops.
    series = bulk_modulus_series(ds)
    if series is None or len(series.bulk) < 2 or any(v not in ds for _, v, _, _ in _BULK_QUANTITIES):
        return _not_run("equal-stiffness compressible and incompressible network cells with bulk-modulus cells "
                        "at two or more K_c")
    seeds = common_seeds(ds, series.cases)
    if not seeds.any():
        raise NothingToMeasure("no seed ran every case of the bulk-modulus series " + ", ".join(series.cases))
    parts, flags, monotone = [], [], []
    for label, var, unit, fmt in _BULK_QUANTITIES:
        v = [final_mean(ds, c, var, seeds) for c in series.cases]
        if var == "cell_pressure" and not np.isfinite(v[0]):
            v[0] = 0.0     # the compressible cell has no pressure (Eq. 10 not applied)
        ok = _monotone_between(v)
        flags.append(ok)
        if ok:
            monotone.append(label)
        inner = ", ".join(format(x, fmt) for x in v[1:-1])
        parts.append(f"{label}: {format(v[0], fmt)} | {inner} | {format(v[-1], fmt)}{unit}"
                     f" ({'monotone' if ok else 'not monotone'})")
    ks = ", ".join(f"{k:g}" for k, _ in series.bulk)
    prefix = (f"K_c = {ks} kPa (seeds {', '.join(str(s) for s in ds['seed'].values[seeds])}), compressible | "
              "K_c ascending | incompressible at the final step: ")
    parts.append("monotone: " + (", ".join(monotone) or "none"))
    return Verdict(_ok(all(flags)), prefix + "; ".join(parts),
                   "each of ν*, σ11, V/V0 and p, means over the seeds every case ran, never steps against the "
                   "direction from the compressible to the incompressible value as K_c grows (so every K_c lies "
                   "between the limits); all four monotone")


def _network_below_continuum(ds):
    net = _by_fraction(ds, "network", "composite_stress_11")
    lin = _by_fraction(ds, "linear", "composite_stress_11")
    common = sorted(set(net) & set(lin))
    if not common:
        return _not_run("network and linear rigid-cell cases at the same fractions")
    below = [net[c] < lin[c] for c in common if c < 0.15]
    above15 = [net[c] > lin[c] for c in common if c >= 0.15]
    text = ", ".join(f"{100 * c:.0f} %: {net[c]:.3g} vs {lin[c]:.3g} kPa" for c in common)
    return Verdict(_ok(all(below) and all(above15)), "network vs linear σ11 at the final step: " + text,
                   "network below the linear matrix at 0-10 %, above it at 15 %")


# in the paper's order: Results 3.1 (rigid cell), 3.2 (network cell), then the mesh check (§2.2.2) and the
# Discussion; within a section, in the order of the paper's text
CLAIMS: list[Claim] = [
    # ---- §3.1, Fig. 2
    Claim("stress_rises", "3.1", "Higher composite stresses with increasing rigid-cell volume, for every matrix.",
          "Fig. 2-3", _stress_rises_with_fraction),
    Claim("leading_edge_network", "3.1", "The largest stresses around the leading edge of the rigid cell (ahead of "
          "it in direction 1) are the network matrix's.", "Fig. 2, §3.1", _leading_edge_network_largest),
    Claim("above_cell_network", "3.1", "In the matrix-only region above the rigid cell the network matrix carries "
          "lower stresses than the linear-elastic and Neo-Hookean matrices.", "Fig. 2, §3.1",
          _above_cell_network_lowest),
    Claim("network_stress_gradient", "3.1", "The network matrix concentrates stress in the leading front of the "
          "rigid cell, with much smaller stresses in the cell-free region above it, more than the continuum.",
          "Fig. 2, §3.1", _network_stress_gradient),
    # ---- §3.1, Fig. 3
    Claim("nonlinearity", "3.1", "Continuum composites respond nearly linearly; the network composite is "
          "strongly nonlinear (stiffening).", "Fig. 3", _continuum_linear_network_nonlinear),
    Claim("continuum_coincide", "3.1", "Linear-elastic and Neo-Hookean stress-strain curves largely coincide.",
          "Fig. 3", _continuum_curves_coincide),
    Claim("network_vs_continuum", "3.1", "The network composite's stress is below the continuum matrices' at 0, 5 "
          "and 10 % cell and overtakes them at 15 %.", "Fig. 3", _network_below_continuum),
    # ---- §3.1, Fig. 4
    Claim("hashin", "3.1", "E* of the linear matrix agrees with Hashin at low cell fraction and deviates more "
          "as it grows.", "Fig. 4a", _hashin_agreement),
    Claim("network_stiffening", "3.1", "The network's E* rises nonlinearly with cell volume, the continuum "
          "matrices' more gradually.", "Fig. 4a", _network_stiffening_with_fraction),
    Claim("network_nu", "3.1", "The network composite's ν* exceeds the elastic limit 0.5.", "Fig. 4b",
          _network_nu_above_half),
    Claim("nu_trend", "3.1", "ν* of the linear and Neo-Hookean matrices falls with cell fraction; the network's "
          "does not.", "Fig. 4c", _nu_trend),
    Claim("network_nu_significance", "3.1", "The network's ν* is higher at every cell fraction than without "
          "cells, significantly only at 15 % (p = 0.047).", "Fig. 4c", _network_nu_significance),
    # ---- §3.2, Fig. 5-7
    Claim("matrix_ahead_of_cell", "3.2", "A stiffer cell raises the matrix stress ahead of it in the stretch "
          "direction above that of the cell-free region above it; a stiffer matrix (compliant cell) relieves it.",
          "Fig. 5", _matrix_ahead_of_cell),
    Claim("pressure_cell_stress", "3.2", "Pressure raises the stresses borne by the cell filament network.",
          "Fig. 5, 8", _pressure_raises_cell_stress),
    Claim("pressure_matrix_ahead", "3.2", "In all cases pressure also raises the matrix stresses directly ahead of "
          "the cell in the stretch direction.", "Fig. 5, §3.2", _pressure_raises_matrix_ahead),
    Claim("pressure_stretches_fibers", "3.2", "Larger filament stretches in the incompressible cell's "
          "networks.", "Fig. 6a", _pressure_stretches_fibers),
    Claim("omega_pressure", "3.2", "Pressure lowers ⟨Ω11⟩ of the cell networks (less rotation into the stretch).",
          "Fig. 6b", _omega_pressure),
    Claim("pressure_nu", "3.2", "Pressure (incompressible cell) lowers the composite ν*.", "Fig. 7",
          _pressure_lowers_nu),
    Claim("pressure_nu_significance", "3.2", "Pressure lowers ν* significantly for the stiffer cell and the "
          "stiffer matrix, not for equal stiffness.", "Fig. 7", _pressure_nu_significance),
    Claim("nu_anova_compressible", "3.2", "No significant ν* differences across stiffness ratios for the "
          "compressible cell.", "Fig. 7", _anova_compressible),
    Claim("nu_stiff_cell", "3.2", "Incompressible cell: the 10× stiffer cell's ν* is significantly higher than "
          "the stiffer matrix's (p = 0.0036) and the equal case's (p = 0.0285).", "Fig. 7", _stiff_cell_nu_incompressible),
    # ---- §3.2, Fig. 8
    Claim("traction_regions", "3.2", "Compressible cell: large tensile traction on the surface region facing the "
          "stretch direction (A), smaller on the regions facing the transverse directions (B, C).", "Fig. 8",
          _traction_regions),
    Claim("traction_lateral", "3.2", "Compressible cell: regions B and C about stress-free for equal stiffness, "
          "net tensile for the 10× stiffer cell and the 10× stiffer matrix.", "Fig. 8, §3.2",
          _traction_lateral_regions),
    Claim("negligible_compression", "3.2", "The ECM exerts negligible compression on the (compressible) cell.",
          "Fig. 8", _negligible_compression),
    Claim("pressure_traction", "3.2", "Pressure increases the magnitudes of both the tensile and the compressive "
          "stresses on the cell surface (network − pressure).", "Fig. 8", _pressure_traction_magnitudes),
    Claim("pressure_lateral_compression", "3.2", "With pressure, regions B and C are more evidently under "
          "compression (network − pressure), especially for the 10× stiffer matrix.", "Fig. 8, §3.2",
          _pressure_lateral_compression),
    # ---- §3.2, Fig. 9
    Claim("compressible_cell_shape", "3.2", "Compressible cell: equal stiffness keeps the cell's proportions; "
          "the 10× stiffer matrix's cell elongates in 1 without a similar contraction in 3; the 10× stiffer cell "
          "resists deformation in both directions.", "Fig. 9a", _compressible_cell_shape),
    Claim("cell_sigma22", "3.2", "Compressible cell: the matrix pushes in on the 10× stiffer cell (σ22 of the cell "
          "negative) and pulls out the cell of the 10× stiffer matrix (σ22 positive).", "Fig. 9c, 9g, §3.2",
          _cell_sigma22_sign),
    Claim("pressure_widens_cell", "3.2", "Pressure increases the cell's dimension in the 3-direction in all cases.",
          "Fig. 9", _pressure_widens_cell),
    Claim("pressure_shortens_cell", "3.2", "Pressure does not elongate the cell in the 1-direction: its "
          "dimension falls for the 10× stiffer cell and (slightly) the 10× stiffer matrix.", "Fig. 9",
          _pressure_shortens_cell),
    # ---- §2.2.2
    Claim("refinement", "2.2.2", "Refining the deformable-cell mesh (608 → 1812 elements) changes the "
          "stress-strain response by < 3 %.", "§2.2.2", _refinement),
    # ---- Discussion
    Claim("network_nu_fraction", "4", "The network composite's ν* is similar whatever the rigid-cell fraction "
          "(\"similar composite Poisson's ratios regardless of the volume fraction of rigid cell\").",
          "Discussion, Fig. 4b", _network_nu_similar_across_fractions),
    Claim("bulk_between", "4", "A moderately compressible cell (finite bulk modulus) lies between the "
          "compressible and incompressible extremes (Discussion's hypothesis).", "Discussion", _bulk_between,
          bulk_cells=True),
    Claim("bulk_modulus_sweep", "4", "Beyond the paper: as the equal-stiffness cell's bulk modulus K_c grows, ν*, "
          "σ11, V/V0 and p at the final step move monotonically from the compressible to the incompressible "
          "limit.", "Discussion (K_c sweep)", _bulk_modulus_sweep, full_study=True, bulk_cells=True),
]
_SECTION_ORDER = {"3.1": 0, "3.2": 1, "2.2.2": 2, "4": 3}
CLAIMS.sort(key=lambda c: _SECTION_ORDER.get(c.section, len(_SECTION_ORDER)))


def _evaluate(ds: xr.Dataset, keys: list[str] | None = None) -> list[dict]:
    """The rows of the claims ``keys`` (None: every claim) on the study ``ds``: a claim sees the paper's cases
    (:func:`paper_cases`), one with ``full_study`` the whole study (the K_c sweep's cases), its uniaxial cases."""
    paper = paper_cases(ds)
    ds = uniaxial_cases(ds)
    rows = []
    for claim in CLAIMS:
        if keys is not None and claim.key not in keys:
            continue
        try:
            v = claim.check(ds if claim.full_study else paper)
        except KeyError as err:  # a variable the claim needs is not in this study
            v = Verdict(NOT_RUN, f"missing variable {err}", "")
        except NothingToMeasure as err:
            v = Verdict(NOT_RUN, str(err), "")
        rows.append({"key": claim.key, "section": claim.section, "claim": claim.statement,
                     "paper": claim.paper, "measured": v.measured, "criterion": v.test, "verdict": v.verdict})
    return rows


def evaluate_claims(ds: xr.Dataset, by_seed: bool = True) -> list[dict]:
    """Every claim's row on the study ``ds`` (:func:`_evaluate`); with ``by_seed``, a row whose verdict differs
    between the seeds evaluated alone says so (:func:`netfem.analysis.robustness.seed_verdicts`)."""
    rows = _evaluate(ds)
    if by_seed and ds.sizes.get("seed", 0) > 1:
        flips = seed_verdicts(ds, _evaluate, undecided=NOT_RUN)
        for r in rows:
            if r["key"] in flips:
                by = ", ".join(f"{s}: {v}" for s, v in sorted(flips[r["key"]].items()))
                r["measured"] += f". The verdict differs between the seeds, each evaluated alone: {by}"
    return rows


def sensitivity_rows(ds: xr.Dataset) -> list[dict]:
    """The claims whose verdict moves with the calibration target (:func:`netfem.analysis.robustness.
    target_sensitivity`), each with its section."""
    claims = {c.key: c for c in CLAIMS}
    return [{**r, "section": claims[r["key"]].section, "bulk": claims[r["key"]].bulk_cells}
            for r in target_sensitivity(ds, _evaluate)]


def eq5_effect_rows(ds: xr.Dataset) -> list[dict]:
    """The effect of the Eq. (5) correction (beyond the paper; docs/science.md, "The Eq. (5) correction, as
    implemented"): for every case run with
    ``eq5_correction`` and its twin without it (same coordinates otherwise, both run), the final-step
    σ11 and ν* (means over the seeds both ran) and their relative change."""
    if "eq5_correction" not in ds.coords:
        return []
    keys = [k for k in ("matrix", "cell_model", "pressure_model", "A_matrix_nN", "A_cell_nN", "cell_fraction",
                        "mesh", "K_cell_kPa", "B", "fiber_volume_fraction", "sweep") if k in ds.coords]

    rows = []
    flags = ds["eq5_correction"].values.astype(bool)
    cases = [str(c) for c in ds["case"].values]
    for i in np.flatnonzero(flags):
        on = cases[i]
        for j in np.flatnonzero(~flags):
            off = cases[j]
            if not all(_coord_equal(ds[k].values[i], ds[k].values[j]) for k in keys):
                continue
            both = ds["has_run"].sel(case=on).values & ds["has_run"].sel(case=off).values
            if not both.any():
                continue
            row = {"case": on, "reference": off, "seeds": int(both.sum()),
                   "macro_length_um": (float(ds["eq5_macro_length_um"].values[i])
                                       if "eq5_macro_length_um" in ds.coords else float("nan"))}
            for var, label in (("composite_stress_11", "sigma11"), ("composite_poisson_ratio", "nu")):
                a = ds[var].sel(case=on).isel(step=-1).values[both]
                b = ds[var].sel(case=off).isel(step=-1).values[both]
                row[label], row[label + "_ref"] = float(a.mean()), float(b.mean())
                row[label + "_rel_change"] = float(np.mean((a - b) / np.abs(b)))
            rows.append(row)
            break
    return rows


def _coord_equal(a, b) -> bool:
    """Equal coordinate values, NaN equal to NaN (e.g. K_cell_kPa of a case without a bulk cell)."""
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        return bool(a == b or (np.isnan(a) and np.isnan(b)))
    return bool(a == b)


def eq5_markdown(rows: list[dict]) -> str:
    """Markdown section of :func:`eq5_effect_rows` ('' when no corrected case ran)."""
    if not rows:
        return ""
    lines = ["", "## Beyond the paper: the Eq. (5) volume-averaging correction", "",
             "The paper drops the right-hand side of Eq. (5); these cases apply it as a body force "
             "(`eq5_correction: true`, `netfem.fem.eq5`). Final-step values, mean over the seeds both cases ran; "
             "the relative change is the mean over those seeds of (with − without) / |without|.", "",
             "| case | ℓ (μm) | without (reference) | seeds | σ11 with / without (kPa) | Δσ11 | ν* with / without | Δν* |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ell = r.get("macro_length_um", float("nan"))
        lines.append(f"| {r['case']} | {ell:g} | {r['reference']} | {r['seeds']} | {r['sigma11']:.4g} / {r['sigma11_ref']:.4g} "
                     f"| {100 * r['sigma11_rel_change']:+.2f} % | {r['nu']:.4g} / {r['nu_ref']:.4g} "
                     f"| {100 * r['nu_rel_change']:+.2f} % |")
    return "\n".join(lines) + "\n"


def claims_markdown(rows: list[dict]) -> str:
    n = {k: sum(r["verdict"] == k for r in rows) for k in (REPRODUCED, NOT_REPRODUCED, NOT_RUN)}
    lines = ["# The paper's findings, checked", "",
             f"{n[REPRODUCED]} reproduced, {n[NOT_REPRODUCED]} not reproduced, {n[NOT_RUN]} not run "
             "(the study holds none of the cases they need, or the test they rest on is not defined on its runs: "
             "\"not testable\").", "",
             "A finding about significance is judged by the paper's own test (§2.3: two-tailed unpaired t-tests; "
             "one-way ANOVA with Bonferroni) on the n = 3 runs of each case. The paper ran each case on a "
             "different pool of networks per run, so its runs were independent samples. Here every case of one "
             "seed draws its networks from the same pool, so beside the paper's test stands the test paired by "
             "seed (paired t-test, repeated-measures ANOVA with seeds as blocks, Bonferroni on paired t-tests): "
             "pairing removes the between-pool variance, so it finds even a small consistent difference "
             "significant, and an unpaired test on such positively correlated pairs is conservative. Where the "
             "two disagree the row says so; a finding of no difference also gives the 95 % interval of the "
             "difference against a stated equivalence margin.", "",
             "| § | finding | paper | measured here | criterion | verdict |", "|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r["section"], r["claim"], r["paper"], r["measured"], r["criterion"], f"**{r['verdict']}**"]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"
