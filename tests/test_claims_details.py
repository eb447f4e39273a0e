"""The claims added for the paper's finer statements (Fig. 4c significance pattern, Fig. 7 significance
pattern and ANOVAs, Fig. 8 traction range, Fig. 9 cell shape), on hand-built study datasets.

The tests the verdicts rest on are paired by seed (study_statistics' verdict rows), so the seeds of a case and
its comparison case are built as pairs whose differences vary from seed to seed (identical differences leave a
paired test undefined). With D = 0.01, E = D/10 and the 0 % / compressible case ``_base(x)`` = x + (0, D, 2D):

* ``_pair(x, s)`` = x + s + (E, D − E, 2D): differences from ``_base(x)`` s + E (1, −1, 0), mean s, s_d = E, so
  the paired t = √3 s/E on 2 df, p = 1 − t/√(2 + t²) (the closed form of the t_2 tail):
  s = D: t = 10√3 = 17.3, p = 1 − 10√3/√302 = 0.00332 (significant);
  s = 0.1 D: t = √3, p = 1 − √(3/5) = 0.225 (not).
  The paper's unpaired test of the same runs: s² = D² and ((D − E)² + E² + D²)/2 = 0.91 D², pooled s_p² =
  0.955 D², se = D √(0.955 · 2/3) = 0.798 D, t = s/(0.798 D) on 4 df: s = D gives t = 1.25, p = 0.278 (not
  significant: the pairing removes the seed-to-seed spread D that the unpaired test keeps).
* ``_reversed(x, s)`` = x + s + (2D, D, 0): differences s + (2D, 0, −2D), s_d = 2D, paired t = √3 s/(2D):
  s = 3D: t = 2.60, p = 1 − 2.598/√8.75 = 0.122 (not significant); unpaired: both s = D, t = s/(D √(2/3)) = 3.67
  on 4 df, p = 0.0213 (significant): the paper's test would decide otherwise.

``test_pair_statistics_quoted_in_the_module_docstring`` checks these numbers with scipy.
"""

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from netfem.analysis.claims import (NOT_REPRODUCED, NOT_RUN, REPRODUCED, _anova_compressible,
                                    _compressible_cell_shape, _network_nu_significance, _omega_pressure,
                                    _pressure_nu_significance, _pressure_shortens_cell,
                                    _pressure_traction_magnitudes, _stiff_cell_nu_incompressible)

D = 0.01   # seed-to-seed spread of a case (the blocks)
E = D / 10  # spread of the differences between the paired seeds of two cases
T975_2 = math.sqrt(2 * 0.95**2 / (1 - 0.95**2))   # t_{0.975, 2} = 4.3027 (closed-form quantile for ν = 2)


def _base(x):
    return [x, x + D, x + 2 * D]


def _pair(x, shift):
    return [x + shift + E, x + D + shift - E, x + 2 * D + shift]


def _reversed(x, shift):
    return [x + shift + 2 * D, x + shift + D, x + shift]


def p_nu2(t):
    return 1.0 - abs(t) / math.sqrt(2.0 + t * t)


def test_pair_statistics_quoted_in_the_module_docstring():
    b = _base(0.85)
    sig = stats.ttest_rel(_pair(0.85, D), b)
    assert sig.statistic == pytest.approx(10 * math.sqrt(3), rel=1e-6)
    assert sig.pvalue == pytest.approx(0.00332, abs=5e-6)
    assert p_nu2(10 * math.sqrt(3)) == pytest.approx(sig.pvalue, rel=1e-6)
    assert stats.ttest_rel(_pair(0.85, 0.1 * D), b).pvalue == pytest.approx(1 - math.sqrt(3 / 5), rel=1e-6)
    assert stats.ttest_ind(_pair(0.85, D), b).pvalue == pytest.approx(0.278, abs=5e-4)
    rev = stats.ttest_rel(_reversed(0.85, 3 * D), b)
    assert rev.statistic == pytest.approx(1.5 * math.sqrt(3), rel=1e-9) and rev.pvalue == pytest.approx(0.122, abs=5e-4)
    assert stats.ttest_ind(_reversed(0.85, 3 * D), b).pvalue == pytest.approx(0.0213, abs=5e-5)


def _dataset(cases: dict, n_quads: int = 1):
    """cases: name -> dict(matrix, cell_model, pressure_model, stiffness_ratio, cell_fraction,
    nu (3 seeds), r1, r3 (final cell dimension ratios), t_net, t_p (final traction per quad))."""
    names = list(cases)
    get = lambda k, default=np.nan: [cases[c].get(k, default) for c in names]

    def final(values):  # (case, seed, step): step 0 zero, step 1 the final value
        f = np.array(values, dtype=float)
        return np.stack([np.zeros_like(f), f], axis=-1)

    nu = final([cases[c].get("nu", [np.nan] * 3) for c in names])
    r1 = final([[cases[c].get("r1", np.nan)] * 3 for c in names])
    r3 = final([[cases[c].get("r3", np.nan)] * 3 for c in names])
    tq = lambda k: np.array([[[np.full(n_quads, np.nan), np.asarray(cases[c].get(k, [np.nan] * n_quads), float)]] * 3
                             for c in names])  # (case, seed, step, quad)
    return xr.Dataset(
        {"composite_poisson_ratio": (("case", "seed", "step"), nu),
         "cell_dimension_ratio_1": (("case", "seed", "step"), r1),
         "cell_dimension_ratio_3": (("case", "seed", "step"), r3),
         "cell_traction_network": (("case", "seed", "step", "cell_quad"), tq("t_net")),
         "cell_traction_pressure": (("case", "seed", "step", "cell_quad"), tq("t_p")),
         "has_run": (("case", "seed"), np.array([[cases[c].get("run", True)] * 3 for c in names]))},
        coords={"case": names, "seed": [1, 2, 3], "step": [0, 1],
                "matrix": ("case", np.array(get("matrix", "network"), dtype=object)),
                "cell_model": ("case", np.array(get("cell_model", "network"), dtype=object)),
                "pressure_model": ("case", np.array(get("pressure_model", "none"), dtype=object)),
                "stiffness_ratio": ("case", np.array(get("stiffness_ratio"), dtype=float)),
                "mesh": ("case", np.array(get("mesh", "m"), dtype=object)),
                "cell_fraction": ("case", np.array(get("cell_fraction", 0.1), dtype=float))})


# ------------------------------------------------------------------ Fig. 4c: rigid network, ν* vs 0 %

def _rigid_network(nu: dict, base=None):
    """The network's 0 % case (``base``, default ``_base(0.85)``) and rigid cells at the fractions (%) of ``nu``
    (fraction -> ν* of seeds 1-3), all on one mesh (the "same mesh and pool" pairing)."""
    cases = {"net_00": dict(cell_model="none", cell_fraction=0.0, nu=base or _base(0.85))}
    for frac, values in nu.items():
        cases[f"net_{frac}"] = dict(cell_model="rigid", cell_fraction=frac / 100, nu=values)
    return _dataset(cases)


def test_network_nu_significant_only_at_15_percent_is_reproduced_by_the_paired_test():
    v = _network_nu_significance(_rigid_network({5: _pair(0.85, 0.1 * D), 10: _pair(0.85, 0.1 * D),
                                                 15: _pair(0.85, D)}))
    assert v.verdict == REPRODUCED
    # 15 %: means 0.87 and 0.86; Δ = D, CI D ± t_{0.975,2} E/√3, d_z = D/E = 10, p = 0.00332 (module docstring)
    hw = T975_2 * E / math.sqrt(3)
    assert (f"15 %: 0.870 vs 0.860, Δ = 0.01 [{D - hw:.3g}, {D + hw:.3g}], d_z = 10 [" in v.measured
            and "p = 0.00332 (paired by seed, same mesh and pool, n = 3) — unpaired as in the paper: p = 0.278, "
                "not significant" in v.measured)
    # 5 %: p = 0.225 by both tests (the unpaired t = 0.1/0.798 = 0.125): no note
    assert "5 %: 0.861 vs 0.860, Δ = 0.001 [" in v.measured and "p = 0.225 (paired by seed" in v.measured
    assert v.measured.count("unpaired as in the paper") == 1
    # the paper's unpaired tests find 15 % not significant: they would not reproduce the finding
    assert v.measured.endswith("The paper's tests (seeds as independent samples) would give: not reproduced")
    assert "paired t-test by seed" in v.test


def test_network_nu_significance_known_failures():
    small, large = _pair(0.85, 0.1 * D), _pair(0.85, D)
    # the paper: "only statistically significant for the 15 vol. % cell"
    assert _network_nu_significance(_rigid_network({5: large, 10: small, 15: large})).verdict == NOT_REPRODUCED
    # lower than the 0 % case at 5 % (not significantly): "higher at every fraction" fails
    assert _network_nu_significance(_rigid_network({5: _pair(0.85, -0.1 * D), 10: small, 15: large})).verdict \
        == NOT_REPRODUCED
    # not significant at 15 %
    assert _network_nu_significance(_rigid_network({5: small, 15: small})).verdict == NOT_REPRODUCED
    # 15 % significant by the paper's unpaired test only (p = 0.0213), not by the paired one (p = 0.122): the
    # paired test decides, the row names the other
    v = _network_nu_significance(_rigid_network({5: small, 10: small, 15: _reversed(0.85, 3 * D)}))
    assert v.verdict == NOT_REPRODUCED
    assert "p = 0.122 (paired by seed, same mesh and pool, n = 3) — unpaired as in the paper: p = 0.0213, " \
           "significant" in v.measured
    assert v.measured.endswith("would give: reproduced")


def test_network_nu_significance_not_testable_with_equal_differences():
    # every seed of the 15 % case exactly 0.25 above the 0 % case (binary fractions: exact differences): the
    # paired t statistic is 0/0, the row says so, and the claim has no verdict ("not run")
    base = [0.5, 0.75, 0.625]
    ds = _rigid_network({5: _pair(0.625, 0.1 * D), 15: [0.75, 1.0, 0.875]}, base=base)
    v = _network_nu_significance(ds)
    assert v.verdict == NOT_RUN
    assert v.measured.startswith("not testable: network ν* vs the 0 % case: ")
    assert "15 %: 0.875 vs 0.625, Δ = 0.25, not testable (every pair differs by the same amount" in v.measured
    # a decided failure is not hidden by the untestable fraction: 5 % below the 0 % case
    ds = _rigid_network({5: [0.49, 0.76, 0.6], 15: [0.75, 1.0, 0.875]}, base=base)
    assert _network_nu_significance(ds).verdict == NOT_REPRODUCED


def test_nu_trend_network_not_significantly_below_by_the_paired_test():
    from netfem.analysis.claims import _nu_trend

    def ds(net_10):
        # the linear matrix's ν* falls with fraction (0.30 → 0.29, one deterministic value per seed); the
        # network's 0 % case _base(0.85) and its 10 % case ``net_10``
        return _dataset({"lin_00": dict(matrix="linear", cell_model="none", cell_fraction=0.0, nu=[0.3] * 3),
                         "lin_10": dict(matrix="linear", cell_model="rigid", cell_fraction=0.1, nu=[0.29] * 3),
                         "net_00": dict(cell_model="none", cell_fraction=0.0, nu=_base(0.85)),
                         "net_10": dict(cell_model="rigid", cell_fraction=0.1, nu=net_10)})

    # below by 0.1 D: p = 0.225, not significantly below
    v = _nu_trend(ds(_pair(0.85, -0.1 * D)))
    assert v.verdict == REPRODUCED and "network 10 % − 0 %: Δ = -0.001 [" in v.measured
    # below by D: the paired test finds it (p = 0.00332), the paper's unpaired one not (p = 0.278)
    v = _nu_trend(ds(_pair(0.85, -D)))
    assert v.verdict == NOT_REPRODUCED
    assert "p = 0.00332 (paired by seed, same mesh and pool, n = 3) — unpaired as in the paper: p = 0.278, not " \
           "significant" in v.measured and v.measured.endswith("would give: reproduced")
    # above by D (significantly): not below, whatever the test
    assert _nu_trend(ds(_pair(0.85, D))).verdict == REPRODUCED
    # exactly 0.125 below on every seed (binary fractions): the test is undefined and the claim has no verdict;
    # exactly 0.125 above: not below, decided without the test
    base = [0.5, 0.75, 0.625]
    case = ds(base)
    case["composite_poisson_ratio"].loc[dict(case="net_00", step=1)] = base
    case["composite_poisson_ratio"].loc[dict(case="net_10", step=1)] = [0.375, 0.625, 0.5]
    v = _nu_trend(case)
    assert v.verdict == NOT_RUN and "network 10 % − 0 %: Δ = -0.125, not testable (" in v.measured
    case["composite_poisson_ratio"].loc[dict(case="net_10", step=1)] = [0.625, 0.875, 0.75]
    assert _nu_trend(case).verdict == REPRODUCED


def test_network_nu_significance_needs_the_15_percent_case():
    assert _network_nu_significance(_rigid_network({5: _pair(0.85, 0.1 * D), 10: _pair(0.85, D)})).verdict \
        == NOT_RUN


# ------------------------------------------------------------------ Fig. 7: pressure lowers ν*

def _cells(nu_drop: dict, per_case: dict | None = None, pattern=None):
    """Compressible (``_base(0.85)``) and incompressible network cells at the ratios of ``nu_drop``; ν* of the
    incompressible one ``pattern(0.85, −drop)`` (default ``_pair``): lower by nu_drop[ratio] on average."""
    per_case = per_case or {}
    pattern = pattern or _pair
    cases = {}
    for ratio, drop in nu_drop.items():
        cases[f"comp_{ratio:g}"] = dict(pressure_model="none", stiffness_ratio=ratio, nu=_base(0.85),
                                        **per_case.get(("none", ratio), {}))
        cases[f"inc_{ratio:g}"] = dict(pressure_model="incompressible", stiffness_ratio=ratio,
                                       nu=pattern(0.85, -drop), **per_case.get(("incompressible", ratio), {}))
    return cases


def test_pressure_nu_significance_pattern():
    # Δ = compressible − incompressible = drop − E (1, −1, 0): the paired t of the module docstring
    ok = _dataset(_cells({10.0: D, 1.0: 0.1 * D, 0.1: D}))
    v = _pressure_nu_significance(ok)
    assert v.verdict == REPRODUCED
    assert "A_cell/A_matrix = 1: Δ = 0.001 [" in v.measured and "p = 0.225 (paired by seed" in v.measured
    assert "A_cell/A_matrix = 10: Δ = 0.01 [" in v.measured
    assert "p = 0.00332 (paired by seed, same mesh and pool, n = 3) — unpaired as in the paper: p = 0.278" \
        in v.measured
    assert v.measured.endswith("would give: not reproduced")
    # significant for equal stiffness too (the paper: "not significant at the 95 % level for the equal case")
    assert _pressure_nu_significance(_dataset(_cells({10.0: D, 1.0: D, 0.1: D}))).verdict == NOT_REPRODUCED
    # significant, but ν* *higher* with pressure for the stiffer cell
    assert _pressure_nu_significance(_dataset(_cells({10.0: -D, 1.0: 0.1 * D, 0.1: D}))).verdict \
        == NOT_REPRODUCED
    # a ratio missing: the pattern cannot be checked
    assert _pressure_nu_significance(_dataset(_cells({10.0: D, 1.0: 0.1 * D}))).verdict == NOT_RUN
    # equal stiffness significant by the paper's unpaired test only (p = 0.0213; paired p = 0.122): reproduced
    cases = _cells({10.0: D, 0.1: D})
    cases.update(_cells({1.0: 3 * D}, pattern=_reversed))
    v = _pressure_nu_significance(_dataset(cases))
    assert v.verdict == REPRODUCED
    assert "A_cell/A_matrix = 1: Δ = 0.03 [" in v.measured and "unpaired as in the paper: p = 0.0213, significant" \
        in v.measured


def test_pressure_nu_not_testable_when_every_seed_drops_by_the_same_amount():
    # binary fractions: the incompressible cell exactly 0.125 below the compressible one in every seed
    cases = _cells({10.0: D, 1.0: 0.1 * D, 0.1: D})
    cases["comp_1"]["nu"], cases["inc_1"]["nu"] = [0.5, 0.75, 0.625], [0.375, 0.625, 0.5]
    v = _pressure_nu_significance(_dataset(cases))
    assert v.verdict == NOT_RUN
    assert "A_cell/A_matrix = 1: Δ = 0.125, not testable (every pair differs by the same amount" in v.measured


def test_pressure_nu_pairs_cases_of_the_same_mesh():
    from netfem.analysis.claims import _pressure_lowers_nu

    # the fine-mesh compressible refinement case (equal stiffness), listed after the coarse one: ν* 0.76 on
    # average, below the coarse incompressible cell's 0.859 (higher *with* pressure). Paired with it, both claims
    # would fail; the coarse pair (0.860 vs 0.859, Δ = 0.1 D: p = 0.225) holds.
    cases = _cells({10.0: D, 1.0: 0.1 * D, 0.1: D})
    cases["comp_1_fine"] = dict(pressure_model="none", stiffness_ratio=1.0, nu=_base(0.75), mesh="fine")
    ds = _dataset(cases)
    v = _pressure_nu_significance(ds)
    assert v.verdict == REPRODUCED and "A_cell/A_matrix = 1: Δ = 0.001 [" in v.measured
    assert "p = 0.225 (paired by seed" in v.measured
    v = _pressure_lowers_nu(ds)
    assert v.verdict == REPRODUCED and "A_cell/A_matrix = 1: ν* 0.860 → 0.859, Δ = 0.001 [" in v.measured
    assert "the means decide" in v.test


# ------------------------------------------------------------------ Fig. 7: ANOVAs across stiffness ratios

# Three cases × seeds 1-3: x_ij = m + μ_i + (0, D, 2D)_j + R_ij with residuals R = E [[1, −1, 0], [−1, 1, 0],
# [0, 0, 0]] (rows and columns sum to 0). Repeated-measures ANOVA with μ = (0, δ, 0): SS_treatment = 3 Σ (μ_i −
# δ/3)² = 2 δ² (df 2), SS_error = Σ R² = 4 E² (df 4), F = δ²/E²; R has rank 1, so Greenhouse–Geisser ε = 1/2
# (the lower bound) and p = P(F_{1,2} > F) = 1 − √F/√(2 + F); partial η² = 2δ²/(2δ² + 4E²).
# The paper's one-way ANOVA keeps the seeds' spread D in its error: SSW = 6 D² + 4 E², MSW = D² + 2E²/3, F =
# δ²/MSW on (2, 6) df, p = (1 + F/3)^(−3) (the closed-form F_{2,d2} tail).

R = [[E, -E, 0.0], [-E, E, 0.0], [0.0, 0.0, 0.0]]


def _blocks(pressure: str, shifts: list[float], m: float = 0.85) -> dict:
    """Network cells of one pressure model at ratios 10, 1, 0.1 with ν* m + shifts[i] + (0, D, 2D) + R[i]."""
    prefix = "comp" if pressure == "none" else "inc"
    return {f"{prefix}_{ratio:g}": dict(pressure_model=pressure, stiffness_ratio=ratio,
                                        nu=[m + mu + b + r for b, r in zip((0.0, D, 2 * D), res)])
            for ratio, mu, res in zip((10.0, 1.0, 0.1), shifts, R)}


def test_anova_compressible_by_seed_blocks():
    # δ = E/2: F = 1/4, p = 1 − 0.5/1.5 = 2/3 (not significant: no difference across ratios)
    v = _anova_compressible(_dataset(_blocks("none", [0.0, 0.5 * E, 0.0])))
    assert v.verdict == REPRODUCED
    assert v.measured.startswith("F = 0.25 (df 2, 4), Greenhouse–Geisser ε = 0.50, p = 0.667, partial η² = 0.111 [")
    assert "(repeated measures, seeds as blocks, same mesh and pool, n = 3)" in v.measured
    assert "repeated-measures ANOVA" in v.test
    # δ = D = 10 E: F = 100, p = 1 − 10/√102 = 0.00985: ν* differs across ratios; the one-way ANOVA of the same
    # runs: F = 1/(1 + 2/300) = 0.993, p = (1 + 0.331)^(−3) = 0.424, which would call them similar
    v = _anova_compressible(_dataset(_blocks("none", [0.0, D, 0.0])))
    assert 1 - 10 / math.sqrt(102) == pytest.approx(0.00985, abs=5e-6)
    assert (1 + (1 / (1 + 2 / 300)) / 3) ** -3 == pytest.approx(0.424, abs=5e-4)
    assert v.verdict == NOT_REPRODUCED
    assert "F = 100 (df 2, 4)" in v.measured and "p = 0.00985" in v.measured
    assert "one-way ANOVA as in the paper: F = 0.993 (df 2, 6), p = 0.424, not significant" in v.measured
    assert v.measured.endswith("would give: reproduced")


def test_anova_compressible_not_testable_with_constant_offsets():
    # every ratio a constant offset from the first on every seed (binary fractions, exact): SS_error = 0
    cases = {f"comp_{r:g}": dict(pressure_model="none", stiffness_ratio=r, nu=[0.5 + o, 0.75 + o, 0.625 + o])
             for r, o in ((10.0, 0.0), (1.0, 0.25), (0.1, 0.125))}
    v = _anova_compressible(_dataset(cases))
    assert v.verdict == NOT_RUN and v.measured.startswith("not testable (every treatment differs from the first")


def test_stiff_cell_nu_by_paired_bonferroni():
    # pairs (differences over seeds): inc_10 − inc_1 = Δμ + 2E (1, −1, 0), s_d = 2E; inc_10 − inc_0.1 = Δμ + E (1,
    # −1, 0), s_d = E; t = √3 Δμ/s_d on 2 df, p × 3.
    # μ = (0.05, 0, 0): t = 43.3 and 86.6, adjusted p = 3 (1 − t/√(2 + t²)) = 1.6e-3, 4.0e-4: both significant
    ok = _dataset(_blocks("incompressible", [0.05, 0.0, 0.0]))
    v = _stiff_cell_nu_incompressible(ok)
    assert v.verdict == REPRODUCED
    t = math.sqrt(3) * 0.05 / (2 * E)
    assert f"inc_10 − inc_1: Δ = 0.05 [" in v.measured and f"p = {3 * p_nu2(t):.3g} (Bonferroni × 3 on paired " \
        "t-tests by seed, n = 3)" in v.measured
    assert v.measured.startswith("repeated-measures ANOVA: F = ")
    # μ = (0.005, 0, 0): inc_10 − inc_1 t = 4.33, adjusted p = 3 (1 − 4.33/√20.75) = 0.148: not significant
    v = _stiff_cell_nu_incompressible(_dataset(_blocks("incompressible", [0.005, 0.0, 0.0])))
    assert 3 * p_nu2(math.sqrt(3) * 0.005 / (2 * E)) == pytest.approx(0.148, abs=5e-4)
    assert v.verdict == NOT_REPRODUCED and "p = 0.148" in v.measured
    # the stiffer cell *below* the others, significantly: not the finding
    assert _stiff_cell_nu_incompressible(_dataset(_blocks("incompressible", [-0.05, 0.0, 0.0]))).verdict \
        == NOT_REPRODUCED
    # constant offsets: the repeated-measures ANOVA and its pairs are not defined
    cases = {f"inc_{r:g}": dict(pressure_model="incompressible", stiffness_ratio=r, nu=[0.5 + o, 0.75 + o, 0.625 + o])
             for r, o in ((10.0, 0.25), (1.0, 0.0), (0.1, 0.125))}
    v = _stiff_cell_nu_incompressible(_dataset(cases))
    assert v.verdict == NOT_RUN and "inc_10 vs inc_0.1: not testable" in v.measured


# ------------------------------------------------------------------ Fig. 6b: ⟨Ω11⟩ with pressure

def test_omega_pressure_reports_the_paired_test_of_run_means():
    # two cell elements (and a matrix one); run means of Ω11 over the cell elements: compressible 0.40, 0.42,
    # 0.41; incompressible 0.38, 0.39, 0.40 (seeds 1-3). Δ per seed 0.02, 0.03, 0.01: mean 0.02, s_d 0.01,
    # t = 2√3, p = 1 − √(6/7) = 0.0742, d_z = 2. The means decide (0.41 → 0.39: lower), the test is reported.
    ds = _dataset(_cells({1.0: 0.0}))
    runs = {"comp_1": [0.40, 0.42, 0.41], "inc_1": [0.38, 0.39, 0.40]}
    om = np.zeros((2, 3, 2, 3))
    for k, c in enumerate(ds["case"].values):
        om[k, :, 1, :] = [[0.9, m - 0.01, m + 0.01] for m in runs[str(c)]]
    ds = ds.assign(element_omega_11=(("case", "seed", "step", "element"), om),
                   element_omega_33=(("case", "seed", "step", "element"), om),
                   element_region=(("case", "element"), np.tile([0, 1, 1], (2, 1)).astype(np.int8)))
    v = _omega_pressure(ds)
    assert v.verdict == REPRODUCED
    assert "A_cell/A_matrix = 1: ⟨Ω11⟩ 0.4100 → 0.3900 (Δ = 0.02 [" in v.measured
    assert f"d_z = 2 [" in v.measured and f"p = {1 - math.sqrt(6 / 7):.3g} (paired by seed" in v.measured


# ------------------------------------------------------------------ Fig. 9: cell shape

def _shape(comp: dict, inc: dict | None = None):
    """comp/inc: ratio -> (r1, r3)."""
    per = {("none", r): dict(r1=a, r3=b) for r, (a, b) in comp.items()}
    per.update({("incompressible", r): dict(r1=a, r3=b) for r, (a, b) in (inc or {}).items()})
    cases = _cells({r: 0.0 for r in comp}, per)
    if inc is None:
        cases = {k: v for k, v in cases.items() if k.startswith("comp")}
    return _dataset(cases)


def test_compressible_cell_shape_criteria():
    paper = {10.0: (0.97, 1.03), 1.0: (1.001, 0.997), 0.1: (1.024, 0.9996)}
    assert _compressible_cell_shape(_shape(paper)).verdict == REPRODUCED
    # equal stiffness changing its proportion by 2 % in direction 3
    assert _compressible_cell_shape(_shape({**paper, 1.0: (1.001, 0.98)})).verdict == NOT_REPRODUCED
    # stiffer matrix contracting in 3 as much as it elongates in 1
    assert _compressible_cell_shape(_shape({**paper, 0.1: (1.02, 0.97)})).verdict == NOT_REPRODUCED
    # stiffer cell elongating more than the composite
    assert _compressible_cell_shape(_shape({**paper, 10.0: (1.01, 1.03)})).verdict == NOT_REPRODUCED


def test_pressure_shortens_cell_ignores_equal_stiffness():
    comp = {10.0: (0.97, 1.03), 1.0: (1.001, 0.997), 0.1: (1.024, 1.0)}
    inc = {10.0: (0.957, 1.06), 1.0: (1.01, 1.04), 0.1: (1.022, 1.02)}   # the equal cell elongates: not judged
    assert _pressure_shortens_cell(_shape(comp, inc)).verdict == REPRODUCED
    inc_longer = {**inc, 0.1: (1.026, 1.02)}
    v = _pressure_shortens_cell(_shape(comp, inc_longer))
    assert v.verdict == NOT_REPRODUCED and "A_cell/A_matrix = 0.1: 1.0240 → 1.0260" in v.measured


# ------------------------------------------------------------------ Fig. 8: traction magnitudes

def test_pressure_traction_uses_network_minus_pressure():
    # two quads; compressible: network range [-0.1, 1.0]; incompressible: network [0.5, 1.6], pressure part
    # -p = -0.4 on both -> network - p range [0.1, 1.2]: tensile larger, but no more compression -> not reproduced
    per = {("none", 1.0): dict(t_net=[-0.1, 1.0], t_p=[0.0, 0.0]),
           ("incompressible", 1.0): dict(t_net=[0.5, 1.6], t_p=[-0.4, -0.4])}
    ds = _dataset(_cells({1.0: 0.0}, per), n_quads=2)
    v = _pressure_traction_magnitudes(ds)
    assert v.verdict == NOT_REPRODUCED and "[-0.1, 1] → [0.1, 1.2] kPa" in v.measured
    # a larger p (1.0): network - p = [-0.5, 0.6]: more compression but less tension -> not reproduced
    per[("incompressible", 1.0)]["t_p"] = [-1.0, -1.0]
    assert _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=2)).verdict == NOT_REPRODUCED
    # network [-0.2, 2.0] with -p = -0.3: [-0.5, 1.7] -> both magnitudes larger -> reproduced
    per[("incompressible", 1.0)] = dict(t_net=[-0.2, 2.0], t_p=[-0.3, -0.3])
    assert _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=2)).verdict == REPRODUCED


def test_traction_quads_padded_for_a_larger_mesh_are_left_out():
    # a third quad that is NaN in every run (another case's mesh is larger): no warning, same range
    per = {("none", 1.0): dict(t_net=[-0.1, 1.0, np.nan], t_p=[0.0, 0.0, np.nan]),
           ("incompressible", 1.0): dict(t_net=[-0.2, 2.0, np.nan], t_p=[-0.3, -0.3, np.nan])}
    with np.errstate(all="raise"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            v = _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=3))
    assert v.verdict == REPRODUCED and "[-0.5, 1.7]" in v.measured


# ------------------------------------------------------------------ Fig. 5: matrix ahead of / above the cell

def _ahead_dataset(stress: dict):
    """Four elements per case: the cell (at the origin), matrix ahead (x1 beyond R on the 1 axis), matrix
    above (x2 beyond R), and a far corner that belongs to neither region. stress: case -> (cell, ahead,
    above, corner) final σ11, the same for the three seeds. cell fraction 0.1: R = (0.6/π)^(1/3) = 0.576."""
    cases = {name: dict(pressure_model=p, stiffness_ratio=r) for name, (p, r, _) in stress.items()}
    ds = _dataset(cases)
    centroid = np.array([[0.2, 0.2, 0.2], [0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.9, 0.9, 0.9]])
    n = len(stress)
    s11 = np.zeros((n, 3, 2, 4))
    s11[:, :, 1, :] = np.array([v for _, _, v in stress.values()])[:, None, :]
    return ds.assign(element_centroid=(("case", "element", "i"), np.broadcast_to(centroid, (n, 4, 3)).copy()),
                     element_region=(("case", "element"), np.tile([1, 0, 0, 0], (n, 1)).astype(np.int8)),
                     element_stress_11=(("case", "seed", "step", "element"), s11))


def test_matrix_ahead_of_cell_compares_the_two_regions():
    from netfem.analysis.claims import _matrix_ahead_of_cell

    assert (6 * 0.1 / np.pi) ** (1 / 3) == pytest.approx(0.5759, abs=1e-4)   # 0.9 > R > 0.1·√2
    paper = {"stiff_cell": ("none", 10.0, (5.0, 3.0, 1.0, 99.0)),      # ahead 3 > above 1
             "equal": ("none", 1.0, (1.0, 1.0, 2.0, 99.0)),            # not judged
             "stiff_matrix": ("none", 0.1, (1.0, 4.0, 11.0, -99.0))}   # ahead 4 < above 11
    v = _matrix_ahead_of_cell(_ahead_dataset(paper))
    assert v.verdict == REPRODUCED
    assert "A_cell/A_matrix = 10, compressible: 3 vs 1 kPa" in v.measured and "= 1," not in v.measured
    # the corner element (±99) would flip both comparisons if it were counted in either region
    flipped = {**paper, "stiff_matrix": ("none", 0.1, (1.0, 12.0, 11.0, -99.0))}
    assert _matrix_ahead_of_cell(_ahead_dataset(flipped)).verdict == NOT_REPRODUCED
    only_equal = {"equal": paper["equal"]}
    assert _matrix_ahead_of_cell(_ahead_dataset(only_equal)).verdict == NOT_RUN


# ------------------------------------------------------------------ Fig. 6a: fiber stretches

def test_pressure_stretches_fibers_uses_each_runs_last_snapshot():
    from netfem.analysis.claims import _pressure_stretches_fibers

    ds = _dataset(_cells({10.0: 0.0, 0.1: 0.0}))
    names = list(ds["case"].values)
    # (case, seed, snapshot) at 1, 5, 10 %; seed 3 of inc_10 has only two snapshots (NaN-padded): its last
    # finite one counts. Run means at the last snapshot: comp_10 1.002, inc_10 (1.006 + 1.006 + 1.004)/3,
    # comp_0.1 1.011, inc_0.1 1.010 (lower: not reproduced there)
    lam = {"comp_10": [[1.0, 1.001, 1.002]] * 3,
           "inc_10": [[1.0, 1.003, 1.006], [1.0, 1.003, 1.006], [1.0, 1.004, np.nan]],
           "comp_0.1": [[1.0, 1.005, 1.011]] * 3,
           "inc_0.1": [[1.0, 1.005, 1.010]] * 3}
    arr = np.array([lam[c] for c in names])
    ds = ds.assign(rve_mean_fiber_stretch=(("case", "seed", "snapshot"), arr))
    v = _pressure_stretches_fibers(ds)
    assert v.verdict == NOT_REPRODUCED
    assert f"A_cell/A_matrix = 10: 1.0020 → {(1.006 + 1.006 + 1.004) / 3:.4f}" in v.measured
    assert "A_cell/A_matrix = 0.1: 1.0110 → 1.0100" in v.measured
    ds2 = ds.copy(deep=True)
    ds2["rve_mean_fiber_stretch"].loc[dict(case="inc_0.1")] = np.array([[1.0, 1.01, 1.02]] * 3)
    assert _pressure_stretches_fibers(ds2).verdict == REPRODUCED


# ------------------------------------------------------------------ Fig. 4a, Fig. 2: network vs linear, rigid cell

def _rigid(values: dict):
    """values: case -> (matrix, cell fraction, E_secant, σ11 ahead, σ11 above); geometry as _ahead_dataset."""
    names = list(values)
    n = len(names)
    centroid = np.array([[0.2, 0.2, 0.2], [0.9, 0.1, 0.1], [0.1, 0.9, 0.1]])   # cell, ahead, above
    s11 = np.zeros((n, 3, 2, 3))
    s11[:, :, 1, :] = np.array([[np.nan, v[3], v[4]] for v in values.values()])[:, None, :]
    e = np.array([[v[2]] * 3 for v in values.values()])
    return xr.Dataset(
        {"E_secant_kPa": (("case", "seed"), e),
         "composite_stress_11": (("case", "seed", "step"), np.stack([0 * e, e / 10], axis=-1)),
         "element_stress_11": (("case", "seed", "step", "element"), s11),
         "element_centroid": (("case", "element", "i"), np.broadcast_to(centroid, (n, 3, 3)).copy()),
         "element_region": (("case", "element"), np.tile([1, 0, 0], (n, 1)).astype(np.int8)),
         "has_run": (("case", "seed"), np.ones((n, 3), dtype=bool))},
        coords={"case": names, "seed": [1, 2, 3], "step": [0, 1],
                "matrix": ("case", np.array([v[0] for v in values.values()], dtype=object)),
                "cell_model": ("case", np.array(["none" if v[1] == 0 else "rigid" for v in values.values()],
                                                dtype=object)),
                "cell_fraction": ("case", [v[1] for v in values.values()])})


def test_network_stiffening_relative_to_the_0_percent_case():
    from netfem.analysis.claims import _network_stiffening_with_fraction

    base = {"lin_00": ("linear", 0.0, 10.0, 1, 1), "lin_10": ("linear", 0.1, 12.5, 1, 1),
            "net_00": ("network", 0.0, 8.0, 1, 1), "net_10": ("network", 0.1, 20.0, 1, 1)}
    v = _network_stiffening_with_fraction(_rigid(base))
    # 20/8 = 2.5 against 12.5/10 = 1.25
    assert v.verdict == REPRODUCED and "10 %: network 2.5, linear 1.25" in v.measured
    # the network gaining 12/10 = 1.2 with the cell, less than the linear matrix's 1.25
    weak = {**base, "net_00": ("network", 0.0, 10.0, 1, 1), "net_10": ("network", 0.1, 12.0, 1, 1)}
    assert _network_stiffening_with_fraction(_rigid(weak)).verdict == NOT_REPRODUCED
    assert _network_stiffening_with_fraction(_rigid({k: base[k] for k in ("lin_00", "net_10")})).verdict == NOT_RUN
    # the statement names both continuum matrices: a Neo-Hookean matrix gaining 30/10 = 3 > 2.5 fails it
    nh = {**base, "nh_00": ("neohookean", 0.0, 10.0, 1, 1), "nh_10": ("neohookean", 0.1, 30.0, 1, 1)}
    v = _network_stiffening_with_fraction(_rigid(nh))
    assert v.verdict == NOT_REPRODUCED and "10 %: network 2.5, neohookean 3" in v.measured
    # "nonlinear increase": with three fractions the network's E* increments must grow. 8 → 14 → 20 kPa
    # (increments 6, 6: linear in the fraction) fails although it out-gains the linear matrix (2.5 > 1.25)
    lin5 = {"lin_05": ("linear", 0.05, 11.0, 1, 1)}
    straight = {**base, **lin5, "net_05": ("network", 0.05, 14.0, 1, 1)}
    v = _network_stiffening_with_fraction(_rigid(straight))
    assert v.verdict == NOT_REPRODUCED and "network E* increments 6, 6 kPa" in v.measured
    convex = {**base, **lin5, "net_05": ("network", 0.05, 12.0, 1, 1)}        # increments 4, 8
    assert _network_stiffening_with_fraction(_rigid(convex)).verdict == REPRODUCED


def test_network_stress_gradient_compares_ahead_over_above_ratios():
    from netfem.analysis.claims import _network_stress_gradient

    # ahead/above: network 6/1.5 = 4, linear 3/1.5 = 2
    ok = {"lin_10": ("linear", 0.1, 1.0, 3.0, 1.5), "net_10": ("network", 0.1, 1.0, 6.0, 1.5)}
    v = _network_stress_gradient(_rigid(ok))
    assert v.verdict == REPRODUCED and "10 %: network 4, linear 2" in v.measured
    # larger stresses everywhere, but the same gradient (6/3 = 2): not the claim
    same = {**ok, "net_10": ("network", 0.1, 1.0, 6.0, 3.0)}
    assert _network_stress_gradient(_rigid(same)).verdict == NOT_REPRODUCED
    # a Neo-Hookean matrix with the steeper gradient (9/1.5 = 6 > 4) fails it too
    nh = {**ok, "nh_10": ("neohookean", 0.1, 1.0, 9.0, 1.5)}
    v = _network_stress_gradient(_rigid(nh))
    assert v.verdict == NOT_REPRODUCED and "10 %: network 4, neohookean 6" in v.measured


def test_stress_gradient_without_tension_above_the_cell_is_nothing_to_measure():
    # σ11 above the cell −0.5 kPa: a ratio of stresses is no gradient; the claim says so (evaluate_claims
    # reports it as not run) instead of a verdict
    from netfem.analysis.claims import NothingToMeasure, _network_stress_gradient

    ds = _rigid({"lin_10": ("linear", 0.1, 1.0, 3.0, 1.5), "net_10": ("network", 0.1, 1.0, 6.0, -0.5)})
    with pytest.raises(NothingToMeasure, match="net_10"):
        _network_stress_gradient(ds)
