"""The study's tests (netfem.analysis.study_statistics) on hand-built study datasets.

Every expected number is computed by hand in the comments from the values put into the dataset;
the t tails use the closed forms of the Student t CDF for ν = 2,
P(|T_2| > t) = 1 − t/√(2 + t²), and ν = 4, P(|T_4| < t) = (3x − x³)/2 with x = t/√(t² + 4)
(elementary integrals of the densities), and for the F tail with d1 = 2,
P(F_{2,d2} > f) = (1 + 2f/d2)^(−d2/2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from netfem.analysis.study_statistics import (
    ONE_WAY, PAIRED_BONFERRONI, PAIRED_T, POOLED_BONFERRONI, RM_ANOVA, ROLE_BLOCKS, ROLE_ELEMENTS, ROLE_PAIRED,
    ROLE_VERDICT, SAME_MESH, SAME_POOL, UNPAIRED_T, fig4_rows, fig6b_rows, fig7_rows, study_tables,
)
from netfem.analysis.tables import markdown_table

NAN = np.nan
T975_2 = math.sqrt(2 * 0.95**2 / (1 - 0.95**2))   # t_{0.975, 2} = 4.3027 (ν = 2 closed-form quantile)


def p_nu2(t: float) -> float:
    return 1.0 - abs(t) / math.sqrt(2.0 + t * t)


def p_nu4(t: float) -> float:
    x = abs(t) / math.sqrt(t * t + 4.0)
    return 1.0 - (3.0 * x - x**3) / 2.0


def _study(cases: dict, seeds=(1, 2, 3, 4), regions=(0, 1, 1, 1, -1)) -> xr.Dataset:
    """cases: name -> dict(cell_model, pressure_model, stiffness_ratio, mesh, cell_fraction, matrix,
    run: has_run per seed, nu / E: final value per seed, omega11 / omega33: per seed a list of element values).
    Two steps: step 0 holds zeros, step 1 (the final step) the given values."""
    names = list(cases)
    ns, ne = len(seeds), len(regions)
    get = lambda k, default: [cases[c].get(k, default) for c in names]

    def final(key, shape):
        v = np.array([cases[c].get(key, np.full(shape, NAN)) for c in names], dtype=float)
        return np.stack([np.zeros_like(v), v], axis=2)     # step axis after (case, seed)

    return xr.Dataset(
        {"composite_poisson_ratio": (("case", "seed", "step"), final("nu", ns)),
         "E_secant_kPa": (("case", "seed"), np.array([cases[c].get("E", [NAN] * ns) for c in names], float)),
         "element_omega_11": (("case", "seed", "step", "element"), final("omega11", (ns, ne))),
         "element_omega_33": (("case", "seed", "step", "element"), final("omega33", (ns, ne))),
         "element_region": (("case", "element"), np.array([regions] * len(names), dtype=np.int8)),
         "has_run": (("case", "seed"), np.array(get("run", [True] * ns)))},
        coords={"case": names, "seed": list(seeds), "step": [0, 1], "element": list(range(ne)),
                "matrix": ("case", np.array(get("matrix", "network"), dtype=object)),
                "cell_model": ("case", np.array(get("cell_model", "network"), dtype=object)),
                "pressure_model": ("case", np.array(get("pressure_model", "none"), dtype=object)),
                "stiffness_ratio": ("case", np.array(get("stiffness_ratio", NAN), dtype=float)),
                "mesh": ("case", np.array(get("mesh", "m"), dtype=object)),
                "cell_fraction": ("case", np.array(get("cell_fraction", 0.1), dtype=float))})


def _elements(run_means, e=0.004, matrix=0.9):
    """Per seed: [matrix element, three cell elements whose mean is the run's mean, padding]."""
    return [[matrix, m - e, m, m + e, NAN] for m in run_means]


# ------------------------------------------------------------------ Fig. 6b: run-level Ω test

def _omega_study():
    # compressible and incompressible cell at ratio 1; per-run means over the three cell elements:
    #   Ω11 comp 0.40, 0.42, 0.41 (seeds 1-3), 0.41 (seed 4); inc 0.38, 0.39, 0.40, seed 4 not run
    #   Ω33 comp 0.30, 0.29, 0.31, 0.30;                       inc 0.31, 0.30, 0.33
    # the matrix element (0.9) and the padding (NaN) are not cell elements; the unrun seed 4 of inc holds
    # garbage (0.0) that must not enter anything
    return _study({
        "comp": dict(pressure_model="none", stiffness_ratio=1.0,
                     omega11=_elements([0.40, 0.42, 0.41, 0.41]), omega33=_elements([0.30, 0.29, 0.31, 0.30])),
        "inc": dict(pressure_model="incompressible", stiffness_ratio=1.0, run=[True, True, True, False],
                    omega11=_elements([0.38, 0.39, 0.40, 0.0]), omega33=_elements([0.31, 0.30, 0.33, 0.0])),
    })


def test_run_level_omega_test_with_a_known_answer():
    rows = fig6b_rows(_omega_study(), tests="design")
    assert [r["quantity"] for r in rows] == ["<Omega11>", "<Omega33>"]
    o11, o33 = rows
    assert o11["test"] == PAIRED_T and o11["role"] == ROLE_PAIRED and o11["pairing"] == SAME_MESH
    # seed 4 has no incompressible run: the pairs are seeds 1-3
    assert o11["seeds"] == "1, 2, 3" and o11["n_pairs"] == 3 and o11["df"] == 2
    # Ω11: differences comp − inc per seed 0.02, 0.03, 0.01: mean 0.02, deviations 0, +0.01, −0.01,
    # s_d² = (0 + 1e-4 + 1e-4)/2 = 1e-4, s_d = 0.01, se = 0.01/√3, t = 0.02/(0.01/√3) = 2√3 = 3.464 on df 2;
    # p = 1 − 2√3/√(2 + 12) = 1 − √(6/7) = 0.0742 (not significant, 3 pairs);
    # CI = 0.02 ± t_{0.975,2}·0.01/√3; d_z = 0.02/0.01 = 2
    assert o11["mean_a"] == pytest.approx(0.41, rel=1e-12) and o11["mean_b"] == pytest.approx(0.39, rel=1e-12)
    assert o11["diff"] == pytest.approx(0.02, rel=1e-9)
    assert o11["sd_diff"] == pytest.approx(0.01, rel=1e-9)
    assert o11["statistic"] == pytest.approx(2 * math.sqrt(3), rel=1e-9)
    assert o11["p_value"] == pytest.approx(1 - math.sqrt(6 / 7), rel=1e-8)
    assert not o11["significant"]
    hw = T975_2 * 0.01 / math.sqrt(3)
    assert (o11["ci_low"], o11["ci_high"]) == pytest.approx((0.02 - hw, 0.02 + hw), rel=1e-8)
    assert o11["effect_measure"] == "d_z" and o11["effect_size"] == pytest.approx(2.0, rel=1e-9)
    assert o11["effect_ci_low"] < 0 < o11["effect_ci_high"]      # not significant: the CI holds 0
    # correlation of the pairs, comp (0.40, 0.42, 0.41) and inc (0.38, 0.39, 0.40): deviations
    # dx = (−0.01, +0.01, 0), dy = (−0.01, 0, +0.01): r = Σ dx dy / √(Σdx² Σdy²) = 1e-4 / 2e-4 = 0.5
    assert o11["r_pairs"] == pytest.approx(0.5, rel=1e-9)
    # Ω33: differences −0.01, −0.01, −0.02: mean −0.04/3, deviations (1, 1, −2)·0.01/3,
    # s_d² = (1 + 1 + 4)·1e-4/9/2 = 1e-4/3, se = s_d/√3 = 0.01/3, t = (−0.04/3)/(0.01/3) = −4 on df 2;
    # p = 1 − 4/√18 = 1 − 2√2/3 = 0.0572
    assert o33["statistic"] == pytest.approx(-4.0, rel=1e-9)
    assert o33["p_value"] == pytest.approx(1 - 2 * math.sqrt(2) / 3, rel=1e-8)
    assert o33["effect_size"] == pytest.approx(-4.0 / math.sqrt(3), rel=1e-9)   # d_z = t/√n


def test_element_level_omega_test_is_kept_and_marked():
    rows = fig6b_rows(_omega_study(), tests="all")
    assert [(r["quantity"], r["role"]) for r in rows] == [
        ("<Omega11>", ROLE_VERDICT), ("<Omega11>", ROLE_ELEMENTS), ("<Omega11>", ROLE_PAIRED),
        ("<Omega33>", ROLE_VERDICT), ("<Omega33>", ROLE_ELEMENTS), ("<Omega33>", ROLE_PAIRED)]
    # the verdict: the unpaired t-test of the runs' cell-element means (comp seeds 1-4, inc seeds 1-3), the
    # paper's two-group test at the unit of replication; scipy's pooled t-test is the reference
    run = rows[0]
    ref = stats.ttest_ind([0.40, 0.42, 0.41, 0.41], [0.38, 0.39, 0.40])
    assert run["test"] == UNPAIRED_T and (run["n_a"], run["n_b"]) == (4, 3)
    assert run["statistic"] == pytest.approx(ref.statistic, rel=1e-9)
    assert run["p_value"] == pytest.approx(ref.pvalue, rel=1e-8)
    el = rows[1]
    assert "not the unit of replication" in el["role"] and el["test"] == UNPAIRED_T
    # each cell element averaged over the case's runs: comp over seeds 1-4, (0.40 + 0.42 + 0.41 + 0.41)/4 = 0.41,
    # plus its offset (−0.004, 0, +0.004); inc over seeds 1-3, 0.39 + offset. Both samples have s = 0.004,
    # so s_p = 0.004, se = 0.004·√(2/3), t = 0.02/se = 6.124 on df 4 (n = 3 elements per case):
    # "significant" (p = 0.0036) where the three runs are not (p = 0.074)
    t = 0.02 / (0.004 * math.sqrt(2 / 3))
    assert (el["n_a"], el["n_b"], el["df"]) == (3, 3, 4.0)
    assert el["statistic"] == pytest.approx(t, rel=1e-9)
    assert el["p_value"] == pytest.approx(p_nu4(t), rel=1e-8)
    assert el["significant"] and not rows[2]["significant"]
    # the paper's default: the run-level verdict and the element-level row beside it
    assert [r["role"] for r in fig6b_rows(_omega_study())] == [ROLE_VERDICT, ROLE_ELEMENTS] * 2


def test_run_level_omega_needs_two_common_seeds():
    ds = _omega_study()
    ds["has_run"].loc[{"case": "inc", "seed": [2, 3]}] = False
    row = fig6b_rows(ds, tests="design")[0]
    assert row["test"] == "n/a" and "≥ 2 seeds" in row["reason"] and row["seeds"] == "1"


# ------------------------------------------------------------------ Fig. 7

def _fig7_cases():
    # compressible ν* per seed (seeds 1-3) built as mean + seed effect (0, +1, −1)·u + residual, u = 0.01,
    # residuals (treatment × seed) [[1, −1, 0], [−1, 1, 0], [0, 0, 0]]·u (rows and columns sum to 0):
    #   comp_10  = 0.86 + [1, 0, −1]u  = 0.87, 0.86, 0.85
    #   comp_1   = 0.86 + [−1, 2, −1]u = 0.85, 0.88, 0.85
    #   comp_0.1 = 0.84 + [0, 1, −1]u  = 0.84, 0.85, 0.83
    # incompressible: inc_1 = comp_1 − (0.05, 0.04, 0.05)
    c = {
        "comp_10": dict(stiffness_ratio=10.0, nu=[0.87, 0.86, 0.85]),
        "comp_1": dict(stiffness_ratio=1.0, nu=[0.85, 0.88, 0.85]),
        "comp_0.1": dict(stiffness_ratio=0.1, nu=[0.84, 0.85, 0.83]),
        "inc_10": dict(stiffness_ratio=10.0, pressure_model="incompressible", nu=[0.85, 0.83, 0.84]),
        "inc_1": dict(stiffness_ratio=1.0, pressure_model="incompressible", nu=[0.80, 0.84, 0.80]),
        "inc_0.1": dict(stiffness_ratio=0.1, pressure_model="incompressible", nu=[0.80, 0.79, 0.78]),
        # the fine-mesh refinement case: in no comparison (another mesh than the study's)
        "comp_1_fine": dict(stiffness_ratio=1.0, mesh="fine", nu=[0.70, 0.75, 0.72]),
    }
    return c


def test_fig7_compressible_vs_incompressible_paired_by_seed():
    ds = _study(_fig7_cases(), seeds=(1, 2, 3))
    rows = [r for r in fig7_rows(ds, tests="all") if r.get("stiffness_ratio") == 1.0]
    assert [(r["test"], r["role"]) for r in rows] == [(UNPAIRED_T, ROLE_VERDICT), (PAIRED_T, ROLE_PAIRED)]
    unpaired, paired = rows
    assert (paired["group_a"], paired["group_b"]) == ("comp_1", "inc_1") and paired["pairing"] == SAME_MESH
    # differences 0.05, 0.04, 0.05: mean 0.14/3, deviations (1, −2, 1)·0.01/3, s_d² = 6e-4/9/2 = 1e-4/3,
    # se = 0.01/3, t = (0.14/3)/(0.01/3) = 14 on df 2, p = 1 − 14/√198
    assert paired["statistic"] == pytest.approx(14.0, rel=1e-9) and paired["df"] == 2.0
    assert paired["p_value"] == pytest.approx(1 - 14 / math.sqrt(198), rel=1e-7) and paired["significant"]
    # the paper's unpaired test of the same runs: comp_1 mean 0.86, s² = (1 + 4 + 1)u²/2 = 3u²;
    # inc_1 mean 0.8133, deviations (−1, +2, −1)·(4/3)u, s² = (16/9 + 64/9 + 16/9)u²/2 = 16/3 u²;
    # s_p² = (3 + 16/3)/2 u² = 25/6 u², se = √(25/6 · 2/3) u = (5/3) u, t = (0.14/3)/(0.05/3) = 2.8 on df 4
    assert unpaired["statistic"] == pytest.approx(2.8, rel=1e-9) and unpaired["df"] == 4.0
    assert unpaired["p_value"] == pytest.approx(p_nu4(2.8), rel=1e-8)
    assert unpaired["diff"] == pytest.approx(paired["diff"], rel=1e-9)     # same difference, other error


def test_fig7_repeated_measures_anova_with_a_known_answer():
    ds = _study(_fig7_cases(), seeds=(1, 2, 3))
    rows = [r for r in fig7_rows(ds, tests="design") if r.get("cell_pressure") == "none"]
    assert [r["test"] for r in rows] == [RM_ANOVA] + [PAIRED_BONFERRONI] * 3
    a = rows[0]
    assert a["group_a"] == "comp_10 / comp_1 / comp_0.1" and a["seeds"] == "1, 2, 3"
    # treatment means 0.86, 0.86, 0.84 (grand 0.85333): deviations (2, 2, −4)u/3,
    # SS_treatment = 3·(4 + 4 + 16)/9 u² = 8u²; SS_block = 3·(0 + 1 + 1)u² = 6u²; SS_error = Σ residual² = 4u²;
    # F = (8/2)/(4/4) = 4 on (2, 4) df: p (sphericity) = (1 + 2·4/4)^(−2) = 1/9
    assert a["statistic"] == pytest.approx(4.0, rel=1e-9) and a["df"] == "2, 4"
    assert a["p_sphericity"] == pytest.approx(1 / 9, rel=1e-9)
    # Greenhouse–Geisser: the double-centred covariance is the residuals' E^T E/(n − 1) =
    # [[1, −1, 0], [−1, 1, 0], [0, 0, 0]]u²: tr = 2, tr(S̃²) = 4, ε = 2²/(2·4) = 1/2 (the lower bound,
    # rank 1), so p = P(F_{1,2} > 4) = P(|T_2| > 2) = 1 − 2/√6
    assert a["epsilon_gg"] == pytest.approx(0.5, rel=1e-9)
    assert a["p_value"] == pytest.approx(1 - 2 / math.sqrt(6), rel=1e-8)
    # partial η² = 8/(8 + 4) = 2/3
    assert a["effect_measure"] == "partial eta^2" and a["effect_size"] == pytest.approx(2 / 3, rel=1e-9)
    # Bonferroni pairs, each a paired t-test, p × 3:
    #   comp_10 − comp_1 = (0.02, −0.02, 0): mean 0 → t = 0, p = 1
    #   comp_10 − comp_0.1 = (0.03, 0.01, 0.02), comp_1 − comp_0.1 = (0.01, 0.03, 0.02): mean 0.02, s_d 0.01,
    #   t = 2√3, unadjusted p = 1 − √(6/7), adjusted 3 (1 − √(6/7)) = 0.2225
    p10_1, p10_01, p1_01 = rows[1:]
    assert (p10_1["group_a"], p10_1["group_b"]) == ("comp_10", "comp_1")
    assert p10_1["statistic"] == pytest.approx(0.0, abs=1e-9) and p10_1["p_value"] == 1.0
    for r in (p10_01, p1_01):
        assert r["statistic"] == pytest.approx(2 * math.sqrt(3), rel=1e-9) and r["df"] == 2
        assert r["p_unadjusted"] == pytest.approx(1 - math.sqrt(6 / 7), rel=1e-8)
        assert r["p_value"] == pytest.approx(3 * (1 - math.sqrt(6 / 7)), rel=1e-8)
        assert r["role"] == ROLE_BLOCKS and r["paired"]


def test_fig7_default_rows_are_the_papers_tests_unchanged():
    # claims.py and the Fig. 7 figure filter fig7_rows(ds) by these test names and read these keys
    ds = _study(_fig7_cases(), seeds=(1, 2, 3))
    rows = fig7_rows(ds)
    assert [r["test"] for r in rows] == (["one-way ANOVA"] + ["Bonferroni (pooled MSE)"] * 3) * 2 \
        + ["t-test (two-tailed, pooled)"] * 3
    assert (ONE_WAY, POOLED_BONFERRONI, UNPAIRED_T) == ("one-way ANOVA", "Bonferroni (pooled MSE)",
                                                        "t-test (two-tailed, pooled)")
    assert all(r["role"] == ROLE_VERDICT for r in rows)
    anova = rows[0]
    assert anova["cell_pressure"] == "none" and {"statistic", "df", "p_value"} <= set(anova)
    for r in rows[1:4]:
        assert {"group_a", "group_b", "significant", "diff", "p_value"} <= set(r)
    t_rows = rows[-3:]
    assert [r["stiffness_ratio"] for r in t_rows] == [0.1, 1.0, 10.0]
    assert all({"mean_a", "mean_b", "p_value", "significant", "diff"} <= set(r) for r in t_rows)
    # the verdict rows never pass the paper's filters
    for r in fig7_rows(ds, tests="design"):
        assert not r["test"].startswith(("t-test", "Bonferroni")) and r["test"] != "one-way ANOVA"
    assert fig7_rows(ds, tests="all") != rows
    with pytest.raises(ValueError, match="tests must be one of"):
        fig7_rows(ds, tests="both")


def test_fig7_repeated_measures_uses_the_seeds_complete_in_every_case():
    cases = _fig7_cases()
    cases["comp_0.1"] = dict(cases["comp_0.1"], run=[True, True, False])
    ds = _study(cases, seeds=(1, 2, 3))
    rows = [r for r in fig7_rows(ds, tests="all") if r.get("cell_pressure") == "none"]
    one_way, rm = rows[0], rows[4]
    # seed 3 of comp_0.1 missing: the blocks are seeds 1 and 2; the one-way ANOVA still uses every run
    assert rm["seeds"] == "1, 2" and rm["df"] == "2, 2"
    assert one_way["test"] == "one-way ANOVA" and one_way["df"] == "2, 5"
    # with 2 blocks the double-centred covariance has rank 1: ε = 1/(k − 1) exactly
    assert rm["epsilon_gg"] == pytest.approx(0.5, rel=1e-9)


# ------------------------------------------------------------------ Fig. 4

def test_fig4_pairs_by_seed_and_names_the_pairing():
    # 0 % case on the 5 % mesh (as in the study), 5 % on the same mesh, 10 % on another mesh
    cases = {
        "net_00": dict(cell_model="none", cell_fraction=0.0, mesh="cell05", nu=[0.85, 0.87, 0.86], E=[9.0, 9.5, 8.5]),
        "net_05": dict(cell_model="rigid", cell_fraction=0.05, mesh="cell05", nu=[0.87, 0.88, 0.89],
                       E=[14.0, 15.0, 14.5]),
        "net_10": dict(cell_model="rigid", cell_fraction=0.10, mesh="cell10", nu=[0.88, 0.89, 0.88],
                       E=[24.0, 25.0, 23.0]),
        # continuum: one deterministic run
        "lin_00": dict(matrix="linear", cell_model="none", cell_fraction=0.0, run=[True, False, False],
                       nu=[0.3, NAN, NAN]),
        "lin_10": dict(matrix="linear", cell_model="rigid", cell_fraction=0.1, run=[True, False, False],
                       nu=[0.29, NAN, NAN]),
    }
    rows = fig4_rows(_study(cases, seeds=(1, 2, 3)), tests="all")
    net = [r for r in rows if r["matrix"] == "network"]
    assert [(r["group_a"], r["quantity"], r["role"]) for r in net] == [
        ("net_05", "nu*", ROLE_VERDICT), ("net_05", "nu*", ROLE_PAIRED),
        ("net_05", "E* secant (kPa)", ROLE_VERDICT), ("net_05", "E* secant (kPa)", ROLE_PAIRED),
        ("net_10", "nu*", ROLE_VERDICT), ("net_10", "nu*", ROLE_PAIRED),
        ("net_10", "E* secant (kPa)", ROLE_VERDICT), ("net_10", "E* secant (kPa)", ROLE_PAIRED)]
    assert net[1]["pairing"] == SAME_MESH and net[5]["pairing"] == SAME_POOL
    # net_05 − net_00 ν* per seed: 0.02, 0.01, 0.03 → mean 0.02, s_d = 0.01, t = 2√3 on df 2
    assert net[1]["statistic"] == pytest.approx(2 * math.sqrt(3), rel=1e-9)
    assert net[1]["p_value"] == pytest.approx(p_nu2(2 * math.sqrt(3)), rel=1e-8)
    # E*: 5.0, 5.5, 6.0 → mean 5.5, s_d = 0.5, t = 5.5/(0.5/√3) = 11√3 on df 2
    assert net[3]["statistic"] == pytest.approx(11 * math.sqrt(3), rel=1e-9)
    # the verdict row: scipy's pooled unpaired t-test of the same runs
    assert net[0]["p_value"] == pytest.approx(stats.ttest_ind([0.87, 0.88, 0.89], [0.85, 0.87, 0.86]).pvalue,
                                              rel=1e-8)
    # the continuum cases have one run: both tests n/a, with the exact difference of the two values
    lin = [r for r in rows if r["matrix"] == "linear"]
    assert all(r["test"] == "n/a" for r in lin) and len(lin) == 4
    assert lin[0]["diff"] == pytest.approx(0.29 - 0.3, rel=1e-12)
    # the default: the paper's rows only, unchanged test names
    assert [r["test"] for r in fig4_rows(_study(cases, seeds=(1, 2, 3)))] == \
        [UNPAIRED_T] * 4 + ["n/a"] * 2


def test_paired_rows_report_constant_differences_as_not_testable():
    # every seed of net_05 above net_00 by exactly 0.25 (exactly representable): no variance of the differences
    cases = {
        "net_00": dict(cell_model="none", cell_fraction=0.0, nu=[0.5, 0.75, 0.25]),
        "net_05": dict(cell_model="rigid", cell_fraction=0.05, nu=[0.75, 1.0, 0.5]),
    }
    unpaired, paired = fig4_rows(_study(cases, seeds=(1, 2, 3)), tests="all")[:2]
    assert paired["test"] == "n/a" and "same amount" in paired["reason"] and paired["diff"] == 0.25
    assert unpaired["test"] == UNPAIRED_T


# ------------------------------------------------------------------ the tables written

def test_study_tables_hold_both_tests_and_render():
    ds = _study({**_fig7_cases(),
                 "comp_1": dict(_fig7_cases()["comp_1"], omega11=_elements([0.40, 0.42, 0.41]),
                                omega33=_elements([0.30, 0.29, 0.31])),
                 "inc_1": dict(_fig7_cases()["inc_1"], omega11=_elements([0.38, 0.39, 0.40]),
                               omega33=_elements([0.31, 0.30, 0.33]))},
                seeds=(1, 2, 3))
    tables = study_tables(ds)
    assert set(tables) == {"summary", "fig7", "fig6b"}
    roles = {r["role"] for rows in (tables["fig7"], tables["fig6b"]) for r in rows}
    assert roles == {ROLE_VERDICT, ROLE_PAIRED, ROLE_BLOCKS, ROLE_ELEMENTS}
    # every test row carries the difference with its CI, or (ANOVA) an effect size with its CI
    # (η² is biased upwards, so its sample value may lie above its interval; d and d_z lie inside theirs);
    # the ratios without Ω values are listed as n/a
    tested = [r for r in tables["fig7"] + tables["fig6b"] if r["test"] != "n/a"]
    assert len(tested) == len(tables["fig7"]) + 6
    for r in tested:
        if "ANOVA" in r["test"]:
            assert 0.0 <= r["effect_ci_low"] <= r["effect_ci_high"] < 1.0
        else:
            assert r["ci_low"] <= r["diff"] <= r["ci_high"]
            assert r["effect_ci_low"] <= r["effect_size"] <= r["effect_ci_high"]
    md = markdown_table(tables["fig7"])
    header = md.split("\n")[0]
    assert "diff [95% CI]" in header and "effect [95% CI]" in header and "p (sphericity assumed)" in header
    assert "role" in header and "pairing" in header
    # an untestable row shows its values without an empty interval
    md6 = markdown_table(tables["fig6b"])
    assert "[, ]" not in md6 and "±  |" not in md6 and "needs ≥ 2 seeds run in both cases (have 0)" in md6


def test_stats_command_writes_both_tests(tmp_path):
    import argparse
    import csv

    from netfem.commands import stats as cmd

    cases = {**_fig7_cases(),
             "net_00": dict(cell_model="none", cell_fraction=0.0, mesh="cell05", nu=[0.85, 0.87, 0.86]),
             "net_05": dict(cell_model="rigid", cell_fraction=0.05, mesh="cell05", nu=[0.87, 0.88, 0.89])}
    ds = _study(cases, seeds=(1, 2, 3))
    ds = ds.assign_coords({k: ("case", ds[k].values.astype(str)) for k in ("matrix", "cell_model",
                                                                            "pressure_model", "mesh")})
    ds.to_netcdf(tmp_path / "study.nc")
    assert cmd.run(argparse.Namespace(study=str(tmp_path / "study.nc"), out_dir=str(tmp_path / "out"))) == 0
    with open(tmp_path / "out" / "tests.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    fig4 = [r for r in rows if r["figure"] == "4"]
    # ν* tested both ways; E* has no values in this dataset: both rows n/a
    assert [(r["quantity"], r["test"]) for r in fig4] == [("nu*", UNPAIRED_T), ("nu*", PAIRED_T),
                                                          ("E* secant (kPa)", "n/a"), ("E* secant (kPa)", "n/a")]
    assert fig4[1]["role"] == ROLE_PAIRED and float(fig4[1]["statistic"]) == pytest.approx(2 * math.sqrt(3))
    assert fig4[0]["role"] == ROLE_VERDICT
    # (Fig. 6b rows too: n/a, this dataset has no Ω)
    assert {r["role"] for r in rows} == {ROLE_VERDICT, ROLE_PAIRED, ROLE_BLOCKS, ROLE_ELEMENTS}
    text = (tmp_path / "out" / "statistics.md").read_text(encoding="utf-8")
    assert 'role begins "verdict" is the paper\'s own test' in text and "paired t-tests by seed" in text
