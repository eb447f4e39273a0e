"""The claims added for the paper's finer statements (Fig. 4c significance pattern, Fig. 7 significance
pattern and ANOVAs, Fig. 8 traction range, Fig. 9 cell shape), on hand-built study datasets.

The verdicts rest on the paper's own tests (§2.3: unpaired t-tests, one-way ANOVA with Bonferroni on its
pooled MSE; study_statistics' verdict rows); the tests paired by seed stand beside them. Each finding is checked
on datasets where the two tests disagree, in both directions, so that the verdict must follow the paper's test and
the row must report both. The seeds of a case and its comparison case are built as pairs whose differences vary
from seed to seed (identical differences leave a paired test undefined). With D = 0.01, E = D/10 and the 0 % / compressible case ``_base(x)`` = x + (0, D, 2D):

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

* ``_pair(x, 5 D)``: paired t = 50√3, p ≈ 4e-4; unpaired t = 5/0.798 = 6.26 on 4 df, p = 0.0033: both significant.

``test_pair_statistics_quoted_in_the_module_docstring`` checks these numbers with scipy.
"""

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from netfem.analysis import claims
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
    assert stats.ttest_ind(_pair(0.85, 5 * D), b).pvalue == pytest.approx(0.0033, abs=5e-5)
    assert stats.ttest_rel(_pair(0.85, 5 * D), b).pvalue < 1e-3


def _unpaired(a, b):
    """scipy's two-tailed pooled t-test with its 95 % interval of mean(a) − mean(b): the independent reference."""
    r = stats.ttest_ind(a, b)
    ci = r.confidence_interval(0.95)
    return r.pvalue, ci.low, ci.high


def _dataset(cases: dict, n_quads: int = 1, normals=None):
    """cases: name -> dict(matrix, cell_model, pressure_model, stiffness_ratio, cell_fraction,
    nu (3 seeds), r1, r3 (final cell dimension ratios), t_net, t_p (final traction per quad)); ``normals``
    (n_quads, 3): the quads' outward normals, the same in every case, each of unit area (NaN: padding)."""
    names = list(cases)
    get = lambda k, default=np.nan: [cases[c].get(k, default) for c in names]

    def final(values):  # (case, seed, step): step 0 zero, step 1 the final value
        f = np.array(values, dtype=float)
        return np.stack([np.zeros_like(f), f], axis=-1)

    nu = final([cases[c].get("nu", [np.nan] * 3) for c in names])
    per_seed = lambda v: list(v) if isinstance(v, (list, tuple)) else [v] * 3
    r1 = final([per_seed(cases[c].get("r1", np.nan)) for c in names])
    r3 = final([per_seed(cases[c].get("r3", np.nan)) for c in names])
    tq = lambda k: np.array([[[np.full(n_quads, np.nan), np.asarray(cases[c].get(k, [np.nan] * n_quads), float)]] * 3
                             for c in names])  # (case, seed, step, quad)
    geometry = {}
    if normals is not None:
        n = np.asarray(normals, dtype=float)
        area = np.where(np.isfinite(n).all(axis=1), 1.0, np.nan)
        geometry = {"cell_quad_normal": (("case", "cell_quad", "i"), np.tile(n, (len(names), 1, 1))),
                    "cell_quad_area": (("case", "cell_quad"), np.tile(area, (len(names), 1)))}
    return xr.Dataset(
        {**geometry,
         "composite_poisson_ratio": (("case", "seed", "step"), nu),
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


def test_network_nu_significant_only_at_15_percent_is_judged_by_the_papers_test():
    # 15 % significant by the paper's unpaired test (p = 0.0213) and not by the paired one (p = 0.122); 5 and 10 %
    # significant by neither: the paper's test decides, so the finding is reproduced, and the row says the tests
    # disagree and what the paired tests would give
    small = _pair(0.85, 0.1 * D)
    v = _network_nu_significance(_rigid_network({5: small, 10: small, 15: _reversed(0.85, 3 * D)}))
    assert v.verdict == REPRODUCED
    p, lo, hi = _unpaired(_reversed(0.85, 3 * D), _base(0.85))
    # means 0.89 and 0.86: Δ = 3 D; Cohen's d = Δ / s_p = 3 D / D = 3
    assert (f"15 %: 0.890 vs 0.860, Δ = 0.03 [{lo:.3g}, {hi:.3g}], d = 3 [" in v.measured
            and f"p = {p:.3g} (unpaired t-test, seeds as independent samples, n = 3 + 3)" in v.measured)
    assert "p = 0.122 (paired by seed, same mesh and pool, n = 3) — the tests disagree: the paper's test finds it " \
           "significant, the paired test does not" in v.measured
    assert "would give: not reproduced" in v.measured
    # the not-significant fractions: their 95 % intervals of Δ against the equivalence margin
    _, lo5, hi5 = _unpaired(small, _base(0.85))
    assert f"5 % [{lo5:.3g}, {hi5:.3g}] within" in v.measured
    assert "the paper's two-tailed unpaired t-test" in v.test


def test_network_nu_significance_known_failures():
    small, both = _pair(0.85, 0.1 * D), _pair(0.85, 5 * D)
    # the paper: "only statistically significant for the 15 vol. % cell"
    assert _network_nu_significance(_rigid_network({5: both, 10: small, 15: both})).verdict == NOT_REPRODUCED
    # lower than the 0 % case at 5 % (not significantly): "higher at every fraction" fails
    assert _network_nu_significance(_rigid_network({5: _pair(0.85, -0.1 * D), 10: small, 15: both})).verdict \
        == NOT_REPRODUCED
    # not significant at 15 %
    assert _network_nu_significance(_rigid_network({5: small, 15: small})).verdict == NOT_REPRODUCED
    # 15 % significant by the paired test only (p = 0.00332; the paper's unpaired p = 0.278): the paper's test
    # decides, the row names the other and what it would give
    v = _network_nu_significance(_rigid_network({5: small, 10: small, 15: _pair(0.85, D)}))
    assert v.verdict == NOT_REPRODUCED
    assert "p = 0.278 (unpaired t-test" in v.measured
    assert "p = 0.00332 (paired by seed, same mesh and pool, n = 3) — the tests disagree: the paired test finds " \
           "it significant, the paper's does not" in v.measured
    assert "would give: reproduced" in v.measured


def test_network_nu_significance_with_equal_differences_is_decided_by_the_unpaired_test():
    # every seed of the 15 % case exactly 0.25 above the 0 % case (binary fractions: exact differences): the
    # paired t statistic is 0/0, but the paper's unpaired test is defined: s = 0.125 in both, t = 0.25 /
    # (0.125 √(2/3)) = 2.449 on 4 df, p = 0.0705 — not significant at 15 %: not reproduced
    base = [0.5, 0.75, 0.625]
    ds = _rigid_network({5: _pair(0.625, 0.1 * D), 15: [0.75, 1.0, 0.875]}, base=base)
    v = _network_nu_significance(ds)
    p, _, _ = _unpaired([0.75, 1.0, 0.875], base)
    assert p == pytest.approx(0.0705, abs=5e-5)
    assert v.verdict == NOT_REPRODUCED and f"p = {p:.3g} (unpaired" in v.measured
    assert "beside it, Δ = 0.25, not testable (every pair differs by the same amount" in v.measured
    # constant samples: neither test is defined, and the claim has no verdict ("not run")
    ds = _rigid_network({5: _pair(0.5, 0.1 * D), 15: [0.75] * 3}, base=[0.5] * 3)
    v = _network_nu_significance(ds)
    assert v.verdict == NOT_RUN and v.measured.startswith("not testable: network ν* vs the 0 % case: ")
    # a decided failure is not hidden by an untestable fraction: 5 % below the 0 % case
    ds = _rigid_network({5: [0.49, 0.76, 0.6], 15: [0.75, 1.0, 0.875]}, base=base)
    assert _network_nu_significance(ds).verdict == NOT_REPRODUCED


def test_nu_trend_network_not_significantly_below_by_the_papers_test():
    from netfem.analysis.claims import _nu_trend

    def ds(net_10, net_00=None):
        # the linear matrix's ν* falls with fraction (0.30 → 0.29, one deterministic value per seed); the
        # network's 0 % case (default _base(0.85)) and its 10 % case ``net_10``
        return _dataset({"lin_00": dict(matrix="linear", cell_model="none", cell_fraction=0.0, nu=[0.3] * 3),
                         "lin_10": dict(matrix="linear", cell_model="rigid", cell_fraction=0.1, nu=[0.29] * 3),
                         "net_00": dict(cell_model="none", cell_fraction=0.0, nu=net_00 or _base(0.85)),
                         "net_10": dict(cell_model="rigid", cell_fraction=0.1, nu=net_10)})

    # below by 0.1 D: not significantly below by either test
    v = _nu_trend(ds(_pair(0.85, -0.1 * D)))
    assert v.verdict == REPRODUCED and "network 10 % − 0 %: Δ = -0.001 [" in v.measured
    # below by D: the paired test finds it (p = 0.00332), the paper's unpaired one not (p = 0.278): reproduced
    v = _nu_trend(ds(_pair(0.85, -D)))
    assert v.verdict == REPRODUCED
    assert "p = 0.278 (unpaired t-test" in v.measured and "p = 0.00332 (paired by seed" in v.measured
    assert "would give: not reproduced" in v.measured
    # below by 3 D with the seeds reversed: the paper's test finds it (p = 0.0213), the paired one not (0.122)
    v = _nu_trend(ds(_reversed(0.85, -3 * D)))
    assert v.verdict == NOT_REPRODUCED and "p = 0.0213 (unpaired" in v.measured
    assert "would give: reproduced" in v.measured
    # above by D (significantly or not): not below, whatever the test
    assert _nu_trend(ds(_pair(0.85, D))).verdict == REPRODUCED
    # exactly 0.125 below on every seed (binary fractions): the paired test is undefined, the unpaired one gives
    # t = 0.125 / (0.125 √(2/3)) = 1.22, p = 0.288: not significantly below
    v = _nu_trend(ds([0.375, 0.625, 0.5], net_00=[0.5, 0.75, 0.625]))
    assert v.verdict == REPRODUCED and "beside it, Δ = -0.125, not testable (" in v.measured
    # constant samples below: neither test is defined, and the claim has no verdict
    v = _nu_trend(ds([0.375] * 3, net_00=[0.5] * 3))
    assert v.verdict == NOT_RUN and "network 10 % − 0 %: Δ = -0.125, not testable (" in v.measured
    # exactly 0.125 above: not below, decided without the test
    assert _nu_trend(ds([0.625] * 3, net_00=[0.5] * 3)).verdict == REPRODUCED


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
    # Δ = compressible − incompressible; the paper's unpaired test decides (module docstring for the numbers)
    # stiffer cell and matrix 5 D (both tests significant), equal 0.1 D (neither): reproduced, no disagreement
    v = _pressure_nu_significance(_dataset(_cells({10.0: 5 * D, 1.0: 0.1 * D, 0.1: 5 * D})))
    assert v.verdict == REPRODUCED and "disagree" not in v.measured and "would give" not in v.measured
    p, lo, hi = _unpaired(_base(0.85), _pair(0.85, -0.1 * D))
    assert f"A_cell/A_matrix = 1: Δ = 0.001 [{lo:.3g}, {hi:.3g}], d = " in v.measured
    assert f"p = {p:.3g} (unpaired t-test, seeds as independent samples, n = 3 + 3); beside it, " in v.measured
    assert "p = 0.225 (paired by seed" in v.measured
    # the equal case's interval against the equivalence margin
    assert f"[{lo:.3g}, {hi:.3g}] within" in v.measured
    # the stiffer cases significant by the paper's test only (p = 0.0213; paired p = 0.122): reproduced, and
    # the paired tests would not reproduce it
    cases = _cells({1.0: 0.1 * D})
    cases.update(_cells({10.0: 3 * D, 0.1: 3 * D}, pattern=_reversed))
    v = _pressure_nu_significance(_dataset(cases))
    assert v.verdict == REPRODUCED and "p = 0.0213 (unpaired" in v.measured
    assert "the paper's test finds it significant, the paired test does not" in v.measured
    assert "would give: not reproduced" in v.measured
    # equal stiffness significant by the paired test only (p = 0.00332; unpaired 0.278): still reproduced
    v = _pressure_nu_significance(_dataset(_cells({10.0: 5 * D, 1.0: D, 0.1: 5 * D})))
    assert v.verdict == REPRODUCED and "the paired test finds it significant, the paper's does not" in v.measured
    assert "would give: not reproduced" in v.measured
    # equal stiffness significant by the paper's test (the paper: "not significant at the 95 % level")
    cases = _cells({10.0: 5 * D, 0.1: 5 * D})
    cases.update(_cells({1.0: 3 * D}, pattern=_reversed))
    assert _pressure_nu_significance(_dataset(cases)).verdict == NOT_REPRODUCED
    # stiffer cells significant by the paired test only (the paper's finds nothing): not reproduced
    v = _pressure_nu_significance(_dataset(_cells({10.0: D, 1.0: 0.1 * D, 0.1: D})))
    assert v.verdict == NOT_REPRODUCED and "would give: reproduced" in v.measured
    # significant, but ν* *higher* with pressure for the stiffer cell
    assert _pressure_nu_significance(_dataset(_cells({10.0: -5 * D, 1.0: 0.1 * D, 0.1: 5 * D}))).verdict \
        == NOT_REPRODUCED
    # a ratio missing: the pattern cannot be checked
    assert _pressure_nu_significance(_dataset(_cells({10.0: 5 * D, 1.0: 0.1 * D}))).verdict == NOT_RUN


def test_pressure_nu_when_every_seed_drops_by_the_same_amount():
    # binary fractions: the incompressible cell exactly 0.125 below the compressible one in every seed: the
    # paired test is undefined (said beside), the paper's unpaired one gives p = 0.288 (not significant)
    cases = _cells({10.0: 5 * D, 1.0: 0.1 * D, 0.1: 5 * D})
    cases["comp_1"]["nu"], cases["inc_1"]["nu"] = [0.5, 0.75, 0.625], [0.375, 0.625, 0.5]
    v = _pressure_nu_significance(_dataset(cases))
    assert v.verdict == REPRODUCED
    assert "beside it, Δ = 0.125, not testable (every pair differs by the same amount" in v.measured
    # constant samples: neither test is defined: no verdict
    cases["comp_1"]["nu"], cases["inc_1"]["nu"] = [0.5] * 3, [0.375] * 3
    v = _pressure_nu_significance(_dataset(cases))
    assert v.verdict == NOT_RUN and "A_cell/A_matrix = 1: Δ = 0.125, not testable (" in v.measured


def test_pressure_nu_pairs_cases_of_the_same_mesh():
    from netfem.analysis.claims import _pressure_lowers_nu

    # the fine-mesh compressible refinement case (equal stiffness), listed after the coarse one: ν* 0.76 on
    # average, below the coarse incompressible cell's 0.859 (higher *with* pressure). Paired with it, both claims
    # would fail; the coarse pair (0.860 vs 0.859, Δ = 0.1 D: not significant) holds.
    cases = _cells({10.0: 5 * D, 1.0: 0.1 * D, 0.1: 5 * D})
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


def _one_way_p(shifts):
    """scipy's one-way ANOVA p of ``_blocks`` with these shifts (the independent reference of the paper's test)."""
    return stats.f_oneway(*(c["nu"] for c in _blocks("none", shifts).values())).pvalue


def test_anova_compressible_by_the_papers_one_way_anova():
    # δ = E/2: one-way F = (E/2)² / MSW = 0.00248, p = (1 + F/3)^(−3) = 0.998; the repeated-measures F = 1/4,
    # p = 2/3: similar by both
    v = _anova_compressible(_dataset(_blocks("none", [0.0, 0.5 * E, 0.0])))
    assert v.verdict == REPRODUCED
    p = _one_way_p([0.0, 0.5 * E, 0.0])
    assert p == pytest.approx((1 + 0.25 * E ** 2 / (D ** 2 + 2 * E ** 2 / 3) / 3) ** -3, rel=1e-9)
    assert v.measured.startswith("F = 0.00248 (df 2, 6), p = ") and f"p = {p:.3g}, η² = " in v.measured
    assert "beside it, F = 0.25 (df 2, 4), Greenhouse–Geisser ε = 0.50, p = 0.667, partial η² = 0.111 [" in v.measured
    assert "(repeated measures, seeds as blocks, same mesh and pool, n = 3)" in v.measured
    assert "the paper's one-way ANOVA" in v.test
    # δ = D = 10 E: one-way F = 1/(1 + 2/300) = 0.993, p = 0.424: no difference by the paper's test, reproduced;
    # the repeated-measures ANOVA finds one (F = 100, p = 1 − 10/√102 = 0.00985), and the row says so
    v = _anova_compressible(_dataset(_blocks("none", [0.0, D, 0.0])))
    assert _one_way_p([0.0, D, 0.0]) == pytest.approx(0.424, abs=5e-4)
    assert 1 - 10 / math.sqrt(102) == pytest.approx(0.00985, abs=5e-6)
    assert v.verdict == REPRODUCED
    assert "F = 0.993 (df 2, 6), p = 0.424" in v.measured and "F = 100 (df 2, 4)" in v.measured
    assert "p = 0.00985" in v.measured and "the paired test finds it significant, the paper's does not" in v.measured
    assert "would give: not reproduced" in v.measured
    # δ = 5 D: one-way F = 24.8, p = 0.00125: different by the paper's test too
    v = _anova_compressible(_dataset(_blocks("none", [0.0, 5 * D, 0.0])))
    assert _one_way_p([0.0, 5 * D, 0.0]) < 0.05 and v.verdict == NOT_REPRODUCED


def test_anova_compressible_equivalence_intervals():
    # the pooled-MSE Bonferroni intervals of every pair against ±0.05: δ = E/2, half-width t_{1−α/6, 6}
    # √(2 MSW/3) = 3.29 × 0.0082 = 0.027: within; δ = 5 D: |Δ| = 0.05 plus the half-width: not within
    v = _anova_compressible(_dataset(_blocks("none", [0.0, 0.5 * E, 0.0])))
    assert "95 % intervals of Δν* against the equivalence margin ±0.05" in v.measured
    assert v.measured.count("] within") == 3
    hw = stats.t.ppf(1 - 0.05 / 6, 6) * math.sqrt(2 * (D ** 2 + 2 * E ** 2 / 3) / 3)
    assert f"comp_10 − comp_1 [{-0.5 * E - hw:.3g}, {-0.5 * E + hw:.3g}] within" in v.measured
    v = _anova_compressible(_dataset(_blocks("none", [0.0, 5 * D, 0.0])))
    assert "comp_10 − comp_1 [" in v.measured and "] not within" in v.measured


def test_anova_compressible_constant_offsets_untestable_by_blocks_only():
    # every ratio a constant offset from the first on every seed (binary fractions, exact): the blocks' SS_error =
    # 0 (not testable, said beside); the paper's one-way ANOVA: F = 3, p = (1 + 1)^(−3) = 0.125, decides
    cases = {f"comp_{r:g}": dict(pressure_model="none", stiffness_ratio=r, nu=[0.5 + o, 0.75 + o, 0.625 + o])
             for r, o in ((10.0, 0.0), (1.0, 0.25), (0.1, 0.125))}
    v = _anova_compressible(_dataset(cases))
    assert v.verdict == REPRODUCED and v.measured.startswith("F = 3 (df 2, 6), p = 0.125")
    assert "beside it, not testable (every treatment differs from the first" in v.measured


def test_stiff_cell_nu_by_the_papers_bonferroni():
    # the paper's Bonferroni after its one-way ANOVA: pooled MSE = D² + 2E²/3 (df 6) for every pair, se =
    # √(2 MSW/3), t = Δμ/se, adjusted p = 3 × 2 P(t_6 > |t|)
    se = math.sqrt(2 * (D ** 2 + 2 * E ** 2 / 3) / 3)

    def p_adj(dmu):
        return min(1.0, 3 * 2 * stats.t.sf(abs(dmu) / se, 6))

    # μ = (0.05, 0, 0): t = 6.10, adjusted p = 0.0026: significant against both others
    v = _stiff_cell_nu_incompressible(_dataset(_blocks("incompressible", [0.05, 0.0, 0.0])))
    assert v.verdict == REPRODUCED
    assert v.measured.startswith("one-way ANOVA: F = ")
    assert "inc_10 − inc_1: Δ = 0.05 [" in v.measured
    assert f"p = {p_adj(0.05):.3g} (Bonferroni × 3 on the one-way ANOVA's pooled MSE, n = 3 per case)" in v.measured
    # beside it, the paired Bonferroni: inc_10 − inc_1 differences Δμ + 2E (1, −1, 0), t = √3 Δμ / (2E), × 3
    assert f"p = {3 * p_nu2(math.sqrt(3) * 0.05 / (2 * E)):.3g} (Bonferroni × 3 on paired t-tests" in v.measured
    # μ = (D, 0, 0): the paper's test finds nothing (t = 1.22, adjusted p = 0.80); the paired tests both
    # differences (p = 0.039, 0.0100): not reproduced, and the row says the paired tests would reproduce it
    v = _stiff_cell_nu_incompressible(_dataset(_blocks("incompressible", [D, 0.0, 0.0])))
    assert p_adj(D) > 0.05 and 3 * p_nu2(math.sqrt(3) * D / (2 * E)) < 0.05
    assert v.verdict == NOT_REPRODUCED and f"p = {p_adj(D):.3g} (Bonferroni" in v.measured
    assert "would give: reproduced" in v.measured
    # the stiffer cell *below* the others, significantly: not the finding
    assert _stiff_cell_nu_incompressible(_dataset(_blocks("incompressible", [-0.05, 0.0, 0.0]))).verdict \
        == NOT_REPRODUCED
    # constant offsets: the repeated-measures ANOVA and its pairs are not defined (said beside); the paper's
    # test is: inc_10 − inc_1 = 0.25 with MSW = 0.125², t = 2.449, adjusted p = 3 × 0.0498 = 0.149: not reproduced
    cases = {f"inc_{r:g}": dict(pressure_model="incompressible", stiffness_ratio=r, nu=[0.5 + o, 0.75 + o, 0.625 + o])
             for r, o in ((10.0, 0.25), (1.0, 0.0), (0.1, 0.125))}
    v = _stiff_cell_nu_incompressible(_dataset(cases))
    assert v.verdict == NOT_REPRODUCED and "beside it, not testable" in v.measured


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
    # and the unpaired t-test of the same run means (the paper's two-group test at the unit of replication):
    # s = 0.01 in both, t = 0.02 / (0.01 √(2/3)) = 2.449, Cohen's d = 2
    p, _, _ = _unpaired([0.40, 0.42, 0.41], [0.38, 0.39, 0.40])
    assert f"d = 2 [" in v.measured and f"p = {p:.3g} (unpaired t-test" in v.measured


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


def test_pressure_shortens_cell_reports_the_seeds_and_both_tests():
    # stiffer matrix: compressible 1.024 + (0, D, 2D) by seed, incompressible ``_reversed`` about 1.027: longer
    # with pressure on average (Δ = −0.003) and at 2 of 3 seeds (1.047 > 1.024, 1.037 > 1.034; 1.027 < 1.044); the
    # means decide (not reproduced); beside them the seeds and the paper's unpaired t-test with the paired one
    comp_r1, inc_r1 = _base(1.024), _reversed(1.024, 0.003)
    cases = {"comp_0.1": dict(pressure_model="none", stiffness_ratio=0.1, r1=comp_r1, r3=1.0),
             "inc_0.1": dict(pressure_model="incompressible", stiffness_ratio=0.1, r1=inc_r1, r3=1.02),
             "comp_10": dict(pressure_model="none", stiffness_ratio=10.0, r1=0.97, r3=1.03),
             "inc_10": dict(pressure_model="incompressible", stiffness_ratio=10.0, r1=0.957, r3=1.06)}
    v = _pressure_shortens_cell(_dataset(cases))
    assert v.verdict == NOT_REPRODUCED
    assert ("A_cell/A_matrix = 0.1: 1.0340 → 1.0370 (by seed 1: 1.0240, 2: 1.0340, 3: 1.0440 → 1: 1.0470, "
            "2: 1.0370, 3: 1.0270, smaller with pressure at 1 of 3 seeds") in v.measured
    p, lo, hi = _unpaired(comp_r1, inc_r1)
    assert f"Δ = -0.003 [{lo:.3g}, {hi:.3g}], d = " in v.measured and f"p = {p:.3g} (unpaired" in v.measured
    assert f"p = {stats.ttest_rel(comp_r1, inc_r1).pvalue:.3g} (paired by seed" in v.measured


# ------------------------------------------------------------------ Fig. 8: traction magnitudes

AXES = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]   # one quad of unit area per region: A, B, C


def test_pressure_traction_uses_network_minus_pressure():
    # one quad per region (A, B, C), so region means and single quads coincide; compressible: network
    # [1.0, -0.1, 0.2] (range [-0.1, 1.0]); incompressible: network [1.6, 0.5, 0.6] and pressure part -p = -0.4
    # on every quad -> network - p = [1.2, 0.1, 0.2]: tensile larger, but no more compression -> not reproduced
    per = {("none", 1.0): dict(t_net=[1.0, -0.1, 0.2], t_p=[0.0] * 3),
           ("incompressible", 1.0): dict(t_net=[1.6, 0.5, 0.6], t_p=[-0.4] * 3)}
    ds = _dataset(_cells({1.0: 0.0}, per), n_quads=3, normals=AXES)
    v = _pressure_traction_magnitudes(ds)
    assert v.verdict == NOT_REPRODUCED and "region means [-0.1, 1] → [0.1, 1.2] kPa" in v.measured
    assert v.measured.endswith("By the single-quad range too: not reproduced")
    # a larger p (1.0): network - p = [0.6, -0.5, -0.4]: more compression but less tension -> not reproduced
    per[("incompressible", 1.0)]["t_p"] = [-1.0] * 3
    assert _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=3, normals=AXES)).verdict \
        == NOT_REPRODUCED
    # network [2.0, -0.2, 0.3] with -p = -0.3: [1.7, -0.5, 0.0] -> both magnitudes larger -> reproduced
    per[("incompressible", 1.0)] = dict(t_net=[2.0, -0.2, 0.3], t_p=[-0.3] * 3)
    v = _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=3, normals=AXES))
    assert v.verdict == REPRODUCED and "[-0.5, 1.7]" in v.measured
    # without the quad geometry the regions are undefined
    assert _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=3)).verdict == NOT_RUN


def test_pressure_traction_regions_decide_and_a_flip_of_measures_is_said():
    # region A of two unit quads: compressible [1.0, 1.0] (mean 1.0), incompressible network − p [0.4, 1.6]
    # (mean 1.0, not larger); B, C: -0.1, 0.2 -> -0.5, 0.0 (more compression). By the region means the tension
    # is not larger: not reproduced; by the single quads (max 1.0 -> 1.6, min -0.1 -> -0.5) it would be
    per = {("none", 1.0): dict(t_net=[1.0, 1.0, -0.1, 0.2], t_p=[0.0] * 4),
           ("incompressible", 1.0): dict(t_net=[0.7, 1.9, -0.2, 0.3], t_p=[-0.3] * 4)}
    v = _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=4, normals=[AXES[0], *AXES]))
    assert v.verdict == NOT_REPRODUCED
    assert "region means [-0.1, 1] → [-0.5, 1] kPa (single quads: [-0.1, 1] → [-0.5, 1.6] kPa)" in v.measured
    assert "By the single-quad range instead: reproduced — the verdict flips between the measures" in v.measured


def test_negligible_compression_judged_by_regions_with_the_quads_beside():
    # compressible cell, quads A, A, B, C: tractions [2.0, 1.0, 0.05, -0.5]. Region means A 1.5, B 0.05, C -0.5:
    # C below -10 % of A (-0.15): not reproduced by either measure (single quads: -0.5 < -0.1 × 2.0)
    normals = [AXES[0], *AXES]
    per = {("none", 1.0): dict(t_net=[2.0, 1.0, 0.05, -0.5])}
    cases = {k: v for k, v in _cells({1.0: 0.0}, per).items() if k.startswith("comp")}
    v = claims._negligible_compression(_dataset(cases, n_quads=4, normals=normals))
    assert v.verdict == NOT_REPRODUCED and "By the single-quad extremes too: not reproduced" in v.measured
    # the paper's own words against each other are quoted in the row
    assert "its abstract says" in v.measured and "the matrix pushed in on the cell" in v.measured
    # region C of two quads [0.3, -0.25] (mean 0.025): no large compression by region; the single quad -0.25 is
    # below -10 % of the largest (2.0): the verdict flips between the measures, and the row says so
    normals = [AXES[0], AXES[0], AXES[1], AXES[2], AXES[2]]
    per = {("none", 1.0): dict(t_net=[2.0, 1.0, 0.05, 0.3, -0.25])}
    cases = {k: v for k, v in _cells({1.0: 0.0}, per).items() if k.startswith("comp")}
    v = claims._negligible_compression(_dataset(cases, n_quads=5, normals=normals))
    assert v.verdict == REPRODUCED
    assert "A 1.5, B 0.05, C 0.025 kPa (single quads: min -0.25, max 2 kPa)" in v.measured
    assert "By the single-quad extremes instead: not reproduced — the verdict flips between the measures" \
        in v.measured
    assert "our threshold, the paper gives none" in v.test


def test_traction_quads_padded_for_a_larger_mesh_are_left_out():
    # a fourth quad that is NaN in every run and has no geometry (another case's mesh is larger): no warning,
    # same ranges
    per = {("none", 1.0): dict(t_net=[1.0, -0.1, 0.2, np.nan], t_p=[0.0, 0.0, 0.0, np.nan]),
           ("incompressible", 1.0): dict(t_net=[2.0, -0.2, 0.3, np.nan], t_p=[-0.3, -0.3, -0.3, np.nan])}
    with np.errstate(all="raise"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            v = _pressure_traction_magnitudes(_dataset(_cells({1.0: 0.0}, per), n_quads=4,
                                                       normals=[*AXES, [np.nan] * 3]))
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


# ------------------------------------------------------------------ §2.2.2: mesh refinement, seed by seed

def test_refinement_gives_each_seeds_difference_beside_the_mean_curves():
    # σ11 at steps 0, 1, 2; coarse (608 elements) 1 and 2 kPa on every seed; fine (1812) (1 + e_s) × coarse with
    # e = (0.01, 0.02, 0.05) by seed: seed differences 1, 2, 5 %; the mean curves differ by mean(e) = 2.67 %, below
    # the paper's 3 % although one seed is not
    from netfem.analysis.claims import _refinement

    coarse = np.array([[0.0, 1.0, 2.0]] * 3)
    fine = coarse * (1 + np.array([0.01, 0.02, 0.05]))[:, None]
    ds = xr.Dataset({"composite_stress_11": (("case", "seed", "step"), np.stack([coarse, fine])),
                     "has_run": (("case", "seed"), np.ones((2, 3), bool)),
                     "n_elements": ("case", [608, 1812])},
                    coords={"case": ["c", "c_fine"], "seed": [1, 2, 3], "step": [0, 1, 2],
                            **{k: ("case", np.array([v, v], dtype=object)) for k, v in
                               (("matrix", "network"), ("cell_model", "network"), ("pressure_model", "none"))},
                            "stiffness_ratio": ("case", [1.0, 1.0]), "cell_fraction": ("case", [0.1, 0.1])})
    v = _refinement(ds)
    assert "mean |Δσ11|/σ11 = 2.67 % between the seed-mean curves" in v.measured
    assert "seed by seed, coarse against fine of the same pool: 1: 1.00 %, 2: 2.00 %, 3: 5.00 % (2 of 3 below 3 %)" \
        in v.measured
    assert v.verdict == REPRODUCED
