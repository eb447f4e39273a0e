"""Tests of netfem.analysis.statistics against hand-computed answers.

Every expected number below is derived in the test from the textbook formula
(sample means and variances done by hand in the comments), and the t and F
tail probabilities come from routes independent of scipy.stats.t / .f:

* closed forms of the Student t CDF for ν = 2 and ν = 4 and of the F survival
  function for d1 = 2 (elementary integrals of the densities);
* the regularised incomplete beta function, P(|T_ν| > t) = I_{ν/(ν+t²)}(ν/2, 1/2)
  (scipy.special.betainc, a different code path from scipy.stats.t);
* scipy.special.stdtr (the cephes t CDF).

The effect-size intervals invert the noncentral t and F distributions; their tails are checked
against the definitions integrated here by quadrature (T = (Z + δ)/√(V/ν):
P(T > t) = ∫ Φ(δ − t√(v/ν)) f_{χ²_ν}(v) dv; F' = (X/d1)/(V/d2) with X noncentral χ²:
P(F' > f) = 1 − ∫ P(X < f d1 v/d2) f_{χ²_d2}(v) dv), against large-sample limits, and against
exact dualities with the tests.
"""

from __future__ import annotations

import math
import statistics as pystats

import numpy as np
import pytest
from scipy import integrate, special, stats

from netfem.analysis import statistics as st
from netfem.analysis.statistics import (
    DegenerateSampleError,
    bonferroni_paired,
    bonferroni_pairwise,
    mean_ci,
    mean_ci_band,
    one_way_anova,
    repeated_measures_anova,
    t_test_paired,
    t_test_unpaired,
)


def p_two_tailed_betainc(t: float, df: float) -> float:
    """P(|T_df| > |t|) = I_{df/(df+t²)}(df/2, 1/2)  (Abramowitz & Stegun 26.7.1 / 26.5)."""
    return float(special.betainc(df / 2.0, 0.5, df / (df + t * t)))


def p_two_tailed_nu4(t: float) -> float:
    """Closed form for ν = 4: P(|T| < t) = (3x − x³)/2, x = t/√(t² + 4).

    Derivation: d/dt[(3x − x³)/4] = 12 (t² + 4)^(−5/2) = (3/8)(1 + t²/4)^(−5/2),
    the t₄ density, and the bracket vanishes at t = 0.
    """
    x = abs(t) / math.sqrt(t * t + 4.0)
    return 1.0 - (3.0 * x - x**3) / 2.0


def t_quantile_nu2(p: float) -> float:
    """Closed form for ν = 2: F(t) = 1/2 + t/(2√(2 + t²)) ⇒ t_p = √(2c²/(1 − c²)), c = 2p − 1."""
    c = 2.0 * p - 1.0
    return math.sqrt(2.0 * c * c / (1.0 - c * c))


# ---------------------------------------------------------------- t-test


def test_pooled_t_test_hand_computed():
    # a = [1,2,3]: mean 2, s² = (1+0+1)/2 = 1;  b = [4,5,9]: mean 6, s² = (4+1+9)/2 = 7
    # s_p² = (2·1 + 2·7)/4 = 4, se = √(4·(1/3+1/3)) = √(8/3), t = −4/√(8/3) = −√6, df = 4
    r = t_test_unpaired([1, 2, 3], [4, 5, 9])
    assert r.mean_a == 2.0 and r.mean_b == 6.0 and r.diff == -4.0
    assert r.df == 4.0
    assert r.se == pytest.approx(math.sqrt(8.0 / 3.0), rel=1e-14)
    assert r.statistic == pytest.approx(-math.sqrt(6.0), rel=1e-14)
    # p = 1 − 0.6·√2.4 = 0.0704839969... by the ν = 4 closed form
    p_closed = p_two_tailed_nu4(math.sqrt(6.0))
    assert p_closed == pytest.approx(1.0 - 0.6 * math.sqrt(2.4), rel=1e-14)
    assert r.p_value == pytest.approx(p_closed, rel=1e-12)
    assert r.p_value == pytest.approx(p_two_tailed_betainc(math.sqrt(6.0), 4.0), rel=1e-12)
    assert r.p_value == pytest.approx(2.0 * special.stdtr(4, -math.sqrt(6.0)), rel=1e-12)
    assert not r.significant  # 0.070 > 0.05


def test_t_test_ci_of_difference_uses_t_quantile():
    # CI = diff ± t_{0.975,4}·se; check the quantile with the ν = 4 closed-form CDF:
    # P(|T_4| < q) must be 0.95 exactly where q = (ci_high − diff)/se.
    r = t_test_unpaired([1, 2, 3], [4, 5, 9])
    q_hi = (r.ci_high - r.diff) / r.se
    q_lo = (r.diff - r.ci_low) / r.se
    assert q_hi == pytest.approx(q_lo, rel=1e-13)  # symmetric
    assert 1.0 - p_two_tailed_nu4(q_hi) == pytest.approx(0.95, abs=1e-12)
    assert q_hi == pytest.approx(2.7764451, abs=1e-6)  # the tabulated t_{0.975,4}
    # the interval contains 0 exactly when p > 0.05 (duality of CI and test)
    assert (r.ci_low < 0.0 < r.ci_high) == (r.p_value > 0.05)


def test_welch_t_test_hand_computed():
    # same data: s_a²/n_a = 1/3, s_b²/n_b = 7/3, se = √(8/3) (equal n: same t = −√6)
    # df = (8/3)² / ((1/3)²/2 + (7/3)²/2) = (64/9)/(50/18) = 128/50 = 2.56
    r = t_test_unpaired([1, 2, 3], [4, 5, 9], equal_var=False)
    assert r.df == pytest.approx(2.56, rel=1e-14)
    assert r.statistic == pytest.approx(-math.sqrt(6.0), rel=1e-14)
    assert r.p_value == pytest.approx(p_two_tailed_betainc(math.sqrt(6.0), 2.56), rel=1e-12)
    assert r.p_value > t_test_unpaired([1, 2, 3], [4, 5, 9]).p_value  # fewer df → larger p


def test_t_test_unequal_sizes_pooled_by_hand():
    # a = [2,4]: mean 3, s² = 2;  b = [0,1,5,6]: mean 3, s² = (9+4+4+9)/3 = 26/3
    # s_p² = (1·2 + 3·26/3)/4 = 28/4 = 7, se = √(7(1/2 + 1/4)) = √(21/4), diff = 0 → t = 0, p = 1
    r = t_test_unpaired([2, 4], [0, 1, 5, 6])
    assert r.df == 4.0
    assert r.se == pytest.approx(math.sqrt(21.0 / 4.0), rel=1e-14)
    assert r.statistic == 0.0
    assert r.p_value == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("equal_var", [True, False])
def test_t_test_agrees_with_scipy_ttest_ind(equal_var):
    rng = np.random.default_rng(20130601)
    a = rng.normal(0.55, 0.02, size=3)
    b = rng.normal(0.60, 0.05, size=5)
    r = t_test_unpaired(a, b, equal_var=equal_var)
    ref = stats.ttest_ind(a, b, equal_var=equal_var)
    assert r.statistic == pytest.approx(ref.statistic, rel=1e-12)
    assert r.p_value == pytest.approx(ref.pvalue, rel=1e-10)
    assert r.df == pytest.approx(ref.df, rel=1e-12)
    ci = ref.confidence_interval(0.95)
    assert (r.ci_low, r.ci_high) == pytest.approx((ci.low, ci.high), rel=1e-10)


def test_t_test_antisymmetric_in_its_arguments():
    a, b = [0.61, 0.58, 0.66], [0.52, 0.55, 0.50]
    ab, ba = t_test_unpaired(a, b), t_test_unpaired(b, a)
    assert ab.statistic == -ba.statistic
    assert ab.p_value == ba.p_value
    assert (ab.ci_low, ab.ci_high) == pytest.approx((-ba.ci_high, -ba.ci_low), rel=1e-14)


# ---------------------------------------------------------------- mean CI


def test_mean_ci_half_width_hand_computed_n3():
    # x = [1,2,4]: mean 7/3, s² = (16/9 + 1/9 + 25/9)/2 = 7/3
    # half width = t_{0.975,2}·s/√3, t_{0.975,2} = √(2·0.95²/(1 − 0.95²)) = 4.30265...
    m, hw, lo, hi, n = mean_ci([1, 2, 4])
    q = t_quantile_nu2(0.975)
    assert q == pytest.approx(4.302652730, rel=1e-9)  # tabulated t_{0.975,2}
    assert n == 3
    assert m == pytest.approx(7.0 / 3.0, rel=1e-15)
    assert hw == pytest.approx(q * math.sqrt(7.0 / 3.0) / math.sqrt(3.0), rel=1e-12)
    assert (lo, hi) == pytest.approx((m - hw, m + hw), rel=1e-15)
    r90 = mean_ci([1, 2, 4], level=0.90)
    assert r90.half_width == pytest.approx(t_quantile_nu2(0.95) * math.sqrt(7.0 / 9.0), rel=1e-12)
    assert r90.half_width < hw


def test_mean_ci_constant_sample_has_zero_width():
    # a deterministic case repeated n times: the mean is its value exactly and the CI has
    # zero width (naively, np.mean([0.7]*3) = 0.6999999999999998 and s ≈ 1e-16)
    r = mean_ci([0.7, 0.7, 0.7])
    assert r.mean == 0.7 and r.sd == 0.0
    assert r.half_width == 0.0 and r.lo == r.hi == 0.7
    m, hw = mean_ci_band(np.full((3, 4), 0.7), axis=0)
    assert np.all(m == 0.7) and np.all(hw == 0.0)
    t = t_test_unpaired([0.7, 0.7, 0.7], [0.52, 0.55, 0.50])
    assert t.mean_a == 0.7 and t.half_width_a == 0.0


def test_mean_ci_band_equals_columnwise_mean_ci():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(3, 11))
    m, hw = mean_ci_band(x, axis=0)
    for j in range(x.shape[1]):
        r = mean_ci(x[:, j])
        assert m[j] == pytest.approx(r.mean, rel=1e-14)
        assert hw[j] == pytest.approx(r.half_width, rel=1e-13)
    m1, hw1 = mean_ci_band(x.T, axis=1)
    np.testing.assert_allclose(m1, m, rtol=1e-14)
    np.testing.assert_allclose(hw1, hw, rtol=1e-13)


# ---------------------------------------------------------------- ANOVA


def test_anova_constructed_known_F():
    # groups m_i + [−1, 0, 1], m = (2, 5, 11): SSW = 3·2 = 6, grand mean 6,
    # SSB = 3·((2−6)² + (5−6)² + (11−6)²) = 3·42 = 126; df = (2, 6);
    # F = (126/2)/(6/6) = 63.  For d1 = 2, P(F > f) = (1 + 2f/d2)^(−d2/2) = 22^(−3).
    groups = {"stiff cell": [1, 2, 3], "equal": [4, 5, 6], "stiff matrix": [10, 11, 12]}
    r = one_way_anova(groups)
    assert (r.df_between, r.df_within, r.k, r.n_total) == (2, 6, 3, 9)
    assert r.ss_within == pytest.approx(6.0, rel=1e-14)
    assert r.ss_between == pytest.approx(126.0, rel=1e-14)
    assert r.ms_within == pytest.approx(1.0, rel=1e-14)
    assert r.F == pytest.approx(63.0, rel=1e-13)
    assert r.p_value == pytest.approx(22.0**-3, rel=1e-10)


def test_anova_of_two_groups_is_the_pooled_t_test():
    # identity: with k = 2, F = t² and the F(1, N−2) tail equals the two-tailed t tail
    a, b = [1, 2, 3], [4, 5, 9]
    r, t = one_way_anova({"a": a, "b": b}), t_test_unpaired(a, b)
    assert r.F == pytest.approx(t.statistic**2, rel=1e-13)
    assert r.df_within == t.df
    assert r.p_value == pytest.approx(t.p_value, rel=1e-10)


def test_anova_agrees_with_scipy_f_oneway_unequal_sizes():
    rng = np.random.default_rng(7)
    g = {"a": rng.normal(0, 1, 3), "b": rng.normal(0.5, 1, 4), "c": rng.normal(1, 2, 6)}
    r = one_way_anova(g)
    ref = stats.f_oneway(*g.values())
    assert r.F == pytest.approx(ref.statistic, rel=1e-12)
    assert r.p_value == pytest.approx(ref.pvalue, rel=1e-10)


# ---------------------------------------------------------------- Bonferroni


def test_bonferroni_pooled_mse_t_by_hand():
    # a = [1,2,3] (s² 1), b = [4,5,9] (s² 7), c = [0,3,6] (s² 9)
    # SSW = 2 + 14 + 18 = 34, df = N − k = 6, MSE = 34/6; every pair has se = √(MSE·2/3)
    # means 2, 6, 3;  m = 3 pairs;  p_adj = min(1, 3·p)
    groups = {"a": [1, 2, 3], "b": [4, 5, 9], "c": [0, 3, 6]}
    res = bonferroni_pairwise(groups)
    assert [(r.group_a, r.group_b) for r in res] == [("a", "b"), ("a", "c"), ("b", "c")]
    se = math.sqrt(34.0 / 6.0 * 2.0 / 3.0)
    for r, diff in zip(res, [2.0 - 6.0, 2.0 - 3.0, 6.0 - 3.0]):
        assert r.n_comparisons == 3 and r.df == 6
        assert r.diff == pytest.approx(diff, rel=1e-14)
        assert r.se == pytest.approx(se, rel=1e-14)
        assert r.statistic == pytest.approx(diff / se, rel=1e-13)
        p = p_two_tailed_betainc(diff / se, 6.0)
        assert r.p_unadjusted == pytest.approx(p, rel=1e-10)
        assert r.p_value == pytest.approx(min(1.0, 3.0 * p), rel=1e-10)
        assert r.significant == (r.p_value < 0.05)
    # the pooled MSE differs from the pair's own pooled variance: a vs b alone has
    # s_p² = 4 and df = 4, so a plain t-test gives a different t and df
    plain = t_test_unpaired(groups["a"], groups["b"])
    assert plain.df == 4.0 and res[0].df == 6
    assert plain.statistic != pytest.approx(res[0].statistic, rel=1e-3)


def test_bonferroni_cap_at_one_and_correction_changes_the_verdict():
    # every group is m + [−1, 0, 1] (shifted), so MSE = 1, se = √(2/3), df = 6, m = 3 pairs;
    # means a 2, b 4.9, c 2.1
    groups = {"a": [1.0, 2.0, 3.0], "b": [3.9, 4.9, 5.9], "c": [1.1, 2.1, 3.1]}
    res = {(r.group_a, r.group_b): r for r in bonferroni_pairwise(groups)}
    assert res["a", "c"].p_unadjusted > 1.0 / 3.0
    assert res["a", "c"].p_value == 1.0
    # a vs c: diff −0.1, t = −0.12, unadjusted p ≈ 0.91 > 1/3 → adjusted p capped at exactly 1 (above)
    # a vs b: diff −2.9 and b vs c: diff 2.8 → adjusted p = 3·p(t = diff/√(2/3), df 6)
    for key, diff in [(("a", "b"), -2.9), (("b", "c"), 2.8)]:
        p = p_two_tailed_betainc(diff / math.sqrt(2.0 / 3.0), 6.0)
        assert res[key].p_value == pytest.approx(3.0 * p, rel=1e-9)
    # a case where the correction flips the verdict: unadjusted p in (0.05/3, 0.05)
    g2 = {"a": [1, 2, 3], "b": [4, 5, 6], "c": [2, 3, 4]}
    bc = bonferroni_pairwise(g2)[2]
    assert (bc.group_a, bc.group_b) == ("b", "c")
    assert bc.p_unadjusted < 0.05 and not bc.significant
    assert bc.p_value == pytest.approx(3.0 * bc.p_unadjusted, rel=1e-14)


def test_bonferroni_ci_is_dual_to_the_adjusted_test():
    # the simultaneous CI half-width h = t_{1−α/(2m), df}·se is where the adjusted p equals α
    res = bonferroni_pairwise({"a": [1, 2, 3], "b": [4, 5, 9], "c": [0, 3, 6], "d": [2, 2.5, 7]})
    assert res[0].n_comparisons == 6
    for r in res:
        h = (r.ci_high - r.ci_low) / 2.0
        assert min(1.0, 6.0 * p_two_tailed_betainc(h / r.se, r.df)) == pytest.approx(0.05, rel=1e-9)
        assert (r.ci_low < 0.0 < r.ci_high) == (not r.significant)


def test_bonferroni_with_two_groups_is_the_pooled_t_test():
    # k = 2: MSE is the pooled variance, df = n_a + n_b − 2, one comparison (no correction)
    a, b = [0.61, 0.58, 0.66, 0.60], [0.52, 0.55, 0.50]
    (r,) = bonferroni_pairwise({"a": a, "b": b})
    t = t_test_unpaired(a, b)
    assert r.n_comparisons == 1
    assert r.statistic == pytest.approx(t.statistic, rel=1e-13)
    assert r.p_value == pytest.approx(t.p_value, rel=1e-12)
    assert (r.ci_low, r.ci_high) == pytest.approx((t.ci_low, t.ci_high), rel=1e-12)


def test_bonferroni_against_stdlib_reference():
    # slow reference: Python's statistics module for means/variances, betainc for the tail
    rng = np.random.default_rng(11)
    g = {f"g{i}": rng.normal(i * 0.3, 1.0, size=n) for i, n in enumerate([3, 5, 4, 3])}
    vals = {k: [float(v) for v in x] for k, x in g.items()}
    N, k = sum(len(v) for v in vals.values()), len(vals)
    mse = sum((len(v) - 1) * pystats.variance(v) for v in vals.values()) / (N - k)
    m = k * (k - 1) // 2
    res = bonferroni_pairwise(g)
    i = 0
    names = list(vals)
    for x in range(k):
        for y in range(x + 1, k):
            va, vb = vals[names[x]], vals[names[y]]
            t = (pystats.mean(va) - pystats.mean(vb)) / math.sqrt(mse * (1 / len(va) + 1 / len(vb)))
            r = res[i]
            assert (r.group_a, r.group_b) == (names[x], names[y])
            assert r.statistic == pytest.approx(t, rel=1e-12)
            assert r.p_value == pytest.approx(min(1.0, m * p_two_tailed_betainc(t, N - k)), rel=1e-9)
            i += 1
    assert i == len(res) == 6


# ---------------------------------------------------------------- degenerate inputs


def test_fewer_than_two_values_is_a_value_error():
    with pytest.raises(ValueError, match="x needs at least 2"):
        mean_ci([0.5])
    with pytest.raises(ValueError, match="b needs at least 2"):
        t_test_unpaired([1, 2, 3], [4])
    with pytest.raises(ValueError, match=r"groups\['c'\] needs at least 2"):
        one_way_anova({"a": [1, 2], "b": [3, 4], "c": [5]})
    with pytest.raises(ValueError, match="x must have at least one|needs at least 2"):
        mean_ci_band(np.ones((1, 4)), axis=0)


def test_bad_inputs_are_value_errors_naming_the_input():
    with pytest.raises(ValueError, match="a contains non-finite"):
        t_test_unpaired([1, np.nan, 3], [4, 5, 6])
    with pytest.raises(ValueError, match="x must be a 1-D"):
        mean_ci(np.ones((3, 2)))
    with pytest.raises(ValueError, match="level"):
        mean_ci([1, 2, 3], level=95)
    with pytest.raises(ValueError, match="at least 2 groups"):
        one_way_anova({"only": [1, 2, 3]})
    with pytest.raises(ValueError, match="mapping"):
        bonferroni_pairwise([[1, 2], [3, 4]])


def test_all_constant_samples_raise_degenerate_error():
    # deterministic runs (e.g. linear elastic matrix, identical for every seed): t = ±inf or 0/0
    with pytest.raises(DegenerateSampleError):
        t_test_unpaired([0.3, 0.3, 0.3], [0.25, 0.25, 0.25])
    with pytest.raises(DegenerateSampleError):
        t_test_unpaired([0.3, 0.3, 0.3], [0.3, 0.3, 0.3], equal_var=False)
    with pytest.raises(DegenerateSampleError):
        one_way_anova({"a": [1, 1], "b": [2, 2], "c": [3, 3]})
    with pytest.raises(DegenerateSampleError):
        bonferroni_pairwise({"a": [1, 1], "b": [2, 2]})
    assert issubclass(DegenerateSampleError, ValueError)  # the CLI turns it into a clean error


@pytest.mark.filterwarnings("ignore:Precision loss occurred:RuntimeWarning")  # scipy's, on the constant sample
def test_one_constant_sample_is_a_valid_test():
    # only one group constant: the pooled variance is still positive; scipy agrees
    a, b = [0.5, 0.5, 0.5], [0.52, 0.55, 0.50]
    for ev in (True, False):
        r = t_test_unpaired(a, b, equal_var=ev)
        ref = stats.ttest_ind(a, b, equal_var=ev)
        assert r.statistic == pytest.approx(ref.statistic, rel=1e-12)
        assert r.p_value == pytest.approx(ref.pvalue, rel=1e-10)
    # values equal only up to rounding are not "constant" (exact criterion)
    r = t_test_unpaired([0.1 + 0.2, 0.3, 0.3], [0.3, 0.3, 0.3])
    assert np.isfinite(r.statistic) and 0.0 <= r.p_value <= 1.0


def test_inputs_are_not_modified_and_results_are_deterministic():
    a = np.array([0.61, 0.58, 0.66])
    b = np.array([0.52, 0.55, 0.50])
    a0, b0 = a.copy(), b.copy()
    r1, r2 = t_test_unpaired(a, b), t_test_unpaired(a, b)
    assert r1 == r2 and r1.as_dict() == r2.as_dict()
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)


# ---------------------------------------------------------------- paired t-test


def p_two_tailed_nu2(t: float) -> float:
    """Closed form for ν = 2: F(t) = 1/2 + t/(2√(2 + t²)) ⇒ P(|T| > t) = 1 − |t|/√(2 + t²)."""
    return 1.0 - abs(t) / math.sqrt(2.0 + t * t)


def test_paired_t_test_hand_computed():
    # pairs (0.40, 0.38), (0.42, 0.39), (0.41, 0.40): d = 0.02, 0.03, 0.01, mean 0.02,
    # s_d² = (0 + 0.01² + 0.01²)/2 = 1e-4, se = 0.01/√3, t = 0.02·√3/0.01 = 2√3 on df 2,
    # p = 1 − 2√3/√14 = 1 − √(6/7) = 0.07418; CI = 0.02 ± t_{0.975,2}·0.01/√3; d_z = 0.02/0.01 = 2
    r = t_test_paired([0.40, 0.42, 0.41], [0.38, 0.39, 0.40])
    assert r.n_pairs == r.n_a == r.n_b == 3 and r.df == 2.0
    assert r.mean_a == pytest.approx(0.41, rel=1e-14) and r.mean_b == pytest.approx(0.39, rel=1e-14)
    assert r.diff == pytest.approx(0.02, rel=1e-12)
    assert r.sd_diff == pytest.approx(0.01, rel=1e-12)
    assert r.se == pytest.approx(0.01 / math.sqrt(3.0), rel=1e-12)
    assert r.statistic == pytest.approx(2.0 * math.sqrt(3.0), rel=1e-12)
    assert r.p_value == pytest.approx(1.0 - math.sqrt(6.0 / 7.0), rel=1e-12)
    assert r.p_value == pytest.approx(p_two_tailed_nu2(r.statistic), rel=1e-12)
    hw = t_quantile_nu2(0.975) * 0.01 / math.sqrt(3.0)
    assert (r.ci_low, r.ci_high) == pytest.approx((0.02 - hw, 0.02 + hw), rel=1e-11)
    assert r.effect_measure == "d_z" and r.effect_size == pytest.approx(2.0, rel=1e-12)
    assert not r.significant
    # five pairs, d = 1..5: mean 3, s_d² = 10/4 = 2.5, se = √(2.5/5) = √0.5, t = 3/√0.5 = 3√2 on df 4
    r5 = t_test_paired([11, 12, 13, 14, 15], [10, 10, 10, 10, 10])
    assert r5.statistic == pytest.approx(3.0 * math.sqrt(2.0), rel=1e-13) and r5.df == 4.0
    assert r5.p_value == pytest.approx(p_two_tailed_nu4(3.0 * math.sqrt(2.0)), rel=1e-12)
    assert r5.significant


@pytest.mark.parametrize("n", [2, 3, 5, 40])
def test_paired_t_test_agrees_with_scipy_ttest_rel(n):
    rng = np.random.default_rng(1000 + n)
    shared = rng.normal(0.85, 0.02, size=n)          # e.g. the pool of one seed, common to both cases
    a = shared + rng.normal(0.0, 0.004, size=n)
    b = shared - 0.01 + rng.normal(0.0, 0.004, size=n)
    r = t_test_paired(a, b)
    ref = stats.ttest_rel(a, b)
    assert r.statistic == pytest.approx(ref.statistic, rel=1e-12)
    assert r.p_value == pytest.approx(ref.pvalue, rel=1e-10)
    assert r.df == ref.df == n - 1
    ci = ref.confidence_interval(0.95)
    assert (r.ci_low, r.ci_high) == pytest.approx((ci.low, ci.high), rel=1e-10, abs=1e-15)
    # the same test as the one-sample t-test of the differences
    one = stats.ttest_1samp(a - b, 0.0)
    assert r.statistic == pytest.approx(one.statistic, rel=1e-12)


def test_pairing_removes_the_shared_variance_the_unpaired_test_keeps():
    # a shared seed effect (sd 0.02) ten times the within-pair noise: the paired test sees the shift of
    # 0.01 clearly, the unpaired one drowns it in the between-seed spread (its se holds both seeds' spread)
    a = [0.87, 0.83, 0.90]
    b = [0.861, 0.819, 0.889]                     # a − b = 0.009, 0.011, 0.011
    paired, unpaired = t_test_paired(a, b), t_test_unpaired(a, b)
    assert paired.diff == pytest.approx(unpaired.diff, rel=1e-12)
    assert paired.significant and not unpaired.significant
    assert paired.se < unpaired.se / 10


def test_paired_t_test_input_errors():
    with pytest.raises(ValueError, match="a and b must pair up element-wise: a has 3 values, b has 2"):
        t_test_paired([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="a needs at least 2"):
        t_test_paired([1], [2])
    with pytest.raises(ValueError, match="b contains non-finite"):
        t_test_paired([1, 2, 3], [1, np.inf, 3])
    with pytest.raises(ValueError, match="a contains non-finite"):
        t_test_paired([np.nan, 2, 3], [1, 2, 3])
    with pytest.raises(ValueError, match="a must be a 1-D"):
        t_test_paired(np.ones((3, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match="level"):
        t_test_paired([1, 2, 3], [1, 2, 4], level=1.0)


def test_paired_t_test_degenerate_and_valid_constant_inputs():
    # every pair differs by the same (exactly representable) amount: s_d = 0, t undefined
    with pytest.raises(DegenerateSampleError, match="same amount"):
        t_test_paired([0.5, 0.75, 1.0], [0.25, 0.5, 0.75])
    with pytest.raises(DegenerateSampleError):
        t_test_paired([0.3, 0.3, 0.3], [0.25, 0.25, 0.25])   # both constant
    # one constant sample is a valid paired test (the differences vary)
    r = t_test_paired([0.5, 0.5, 0.5], [0.52, 0.55, 0.50])
    ref = stats.ttest_rel([0.5, 0.5, 0.5], [0.52, 0.55, 0.50])
    assert r.statistic == pytest.approx(ref.statistic, rel=1e-12)
    # differences equal only up to rounding are tested as they are (exact criterion), with a finite
    # effect-size interval even at |t| ~ 1e13
    a = np.array([0.3, 0.7, 1.1])
    assert np.ptp(a - (a - 0.1)) > 0                      # 0.1 subtracted and added back: rounding differs
    r = t_test_paired(a, a - 0.1)
    assert np.isfinite(r.statistic) and abs(r.statistic) > 1e6
    assert np.isfinite(r.effect_ci_low) and r.effect_ci_low < r.effect_size < r.effect_ci_high


def test_paired_t_test_is_antisymmetric_and_leaves_inputs_alone():
    a, b = np.array([0.61, 0.58, 0.66, 0.60]), np.array([0.52, 0.55, 0.50, 0.57])
    a0, b0 = a.copy(), b.copy()
    ab, ba = t_test_paired(a, b), t_test_paired(b, a)
    assert ab.statistic == -ba.statistic and ab.p_value == ba.p_value
    assert (ab.effect_ci_low, ab.effect_ci_high) == pytest.approx((-ba.effect_ci_high, -ba.effect_ci_low),
                                                                  rel=1e-9)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)


# ---------------------------------------------------------------- effect sizes and their intervals


def nct_sf_reference(t: float, df: float, nc: float) -> float:
    """P(T > t) = ∫ Φ(nc − t√(v/df)) f_{χ²_df}(v) dv by adaptive quadrature (module docstring)."""
    f = lambda v: special.ndtr(nc - t * math.sqrt(v / df)) * stats.chi2.pdf(v, df)
    # the Φ factor steps from 1 to 0 where t√(v/df) passes nc (over a width ∝ 1/t): split where its
    # argument is 0, ±1, ±5, ±10, and at the χ² quantiles
    top = stats.chi2.ppf(1 - 1e-15, df)
    pts = {stats.chi2.ppf(q, df) for q in (1e-6, 0.5, 1 - 1e-6)}
    if t != 0:
        pts |= {df * ((nc - z) / t) ** 2 for z in (0, -1, 1, -5, 5, -10, 10) if (nc - z) / t > 0}
    edges = [0.0, *sorted(p for p in pts if 0 < p < top), top]
    return sum(integrate.quad(f, lo, hi, epsabs=1e-15, epsrel=1e-12, limit=400)[0]
               for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo)


def test_cohens_d_hand_computed_and_scaled_from_t():
    # a = [1,2,3], b = [4,5,9]: s_p = 2 (test_pooled_t_test_hand_computed), d = −4/2 = −2 = t·√(1/3 + 1/3)
    r = t_test_unpaired([1, 2, 3], [4, 5, 9])
    assert r.effect_measure == "Cohen's d" and r.effect_size == pytest.approx(-2.0, rel=1e-14)
    assert r.effect_size == pytest.approx(r.statistic * math.sqrt(2.0 / 3.0), rel=1e-13)
    # Welch keeps the pooled-sd d (the standardizer does not depend on the df choice)
    assert t_test_unpaired([1, 2, 3], [4, 5, 9], equal_var=False).effect_size == r.effect_size
    # a paired d_z is the paired t over √n
    p = t_test_paired([11, 12, 13, 14, 15], [10, 10, 10, 10, 10])
    assert p.effect_size == pytest.approx(p.statistic / math.sqrt(5.0), rel=1e-13)


@pytest.mark.parametrize("t, df", [(2.0 * math.sqrt(3.0), 2), (-math.sqrt(6.0), 4), (14.0, 2), (11.26, 222),
                                   (0.3, 3), (0.0, 4)])
def test_noncentrality_interval_solves_its_defining_equations(t, df):
    # lo, hi: P(T > t | δ = lo) = 0.025 and P(T > t | δ = hi) = 0.975, by the quadrature of the definition
    lo, hi = st._nct_interval(t, df, 0.95)
    assert lo < t < hi
    assert nct_sf_reference(t, df, lo) == pytest.approx(0.025, rel=1e-7)
    assert nct_sf_reference(t, df, hi) == pytest.approx(0.975, rel=1e-8)


def test_effect_interval_excludes_zero_exactly_when_the_test_is_significant():
    # at δ = 0 the noncentral t is the central one, so the δ-interval ends at 0 where p = 1 − level
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(60):
        n = int(rng.integers(2, 7))
        a = rng.normal(0.0, 1.0, n)
        b = a + rng.normal(rng.normal(0.0, 1.5), 1.0, n)
        for r in (t_test_paired(a, b), t_test_unpaired(a, b)):
            assert (r.effect_ci_low > 0 or r.effect_ci_high < 0) == r.significant
            assert (r.ci_low > 0 or r.ci_high < 0) == r.significant
            seen.add(r.significant)
    assert seen == {True, False}


def test_effect_interval_limits():
    # large samples: d ± z_{0.975} √(1/n_a + 1/n_b + d²/(2(n_a + n_b))) (Hedges & Olkin's large-sample
    # variance of d)
    rng = np.random.default_rng(8)
    a, b = rng.normal(0.5, 1.0, 3000), rng.normal(0.0, 1.0, 3000)
    r = t_test_unpaired(a, b)
    half = 1.959963984540054 * math.sqrt(2 / 3000 + r.effect_size**2 / (2 * 6000))
    assert (r.effect_ci_high - r.effect_ci_low) / 2 == pytest.approx(half, rel=2e-3)
    # |t| → ∞: T ≈ δ/√(V/ν), so δ's interval → t·√(χ²_{ν,q}/ν) for q = 0.025, 0.975
    for df in (1, 2, 4):
        for t in (1e6, -1e9):
            lo, hi = st._nct_interval(t, df, 0.95)
            q = np.sqrt(stats.chi2.ppf([0.025, 0.975], df) / df) * abs(t)
            expect = (q[0], q[1]) if t > 0 else (-q[1], -q[0])
            assert (lo, hi) == pytest.approx(expect, rel=1e-5)


def test_noncentral_t_tail_routes_agree_at_the_switch():
    # scipy's noncentral t up to |t| = 1e3, the Gauss–Hermite form of the definition above it
    for df in (1, 2, 4, 222):
        for frac in (0.2, 0.8, 1.0, 1.5, 3.0):
            for t in (1e3, -1e3):
                below = st._nct_sf(t, df, frac * t)
                above = st._nct_sf(t * (1 + 1e-12), df, frac * t)
                assert above == pytest.approx(below, abs=1e-8)
    # the Gauss–Hermite route against the quadrature of the definition, well above the switch
    for df in (2, 4):
        for frac in (0.5, 1.0, 2.0):
            assert st._nct_sf(3e3, df, 3e3 * frac) == pytest.approx(nct_sf_reference(3e3, df, 3e3 * frac), abs=1e-8)


def test_eta_squared_hand_computed_with_its_interval():
    # the F = 63 example (test_anova_constructed_known_F): SSB = 126, SSW = 6, η² = 126/132
    groups = {"stiff cell": [1, 2, 3], "equal": [4, 5, 6], "stiff matrix": [10, 11, 12]}
    r = one_way_anova(groups)
    assert r.effect_measure == "eta^2" and r.effect_size == pytest.approx(126.0 / 132.0, rel=1e-13)
    # the interval: η² = λ/(λ + 9) with P(F' > 63 | λ) = 0.025 and 0.975 for F' noncentral F(2, 6, λ),
    # the tail integrated over the denominator's χ²_6 with the noncentral χ² CDF (scipy.special.chndtr)
    def ncf_sf(F, d1, d2, lam):
        g = lambda v: special.chndtr(F * d1 * v / d2, d1, lam) * stats.chi2.pdf(v, d2)
        return 1.0 - integrate.quad(g, 0, np.inf, epsabs=1e-15, epsrel=1e-12, limit=400)[0]
    for eta2, target in ((r.effect_ci_low, 0.025), (r.effect_ci_high, 0.975)):
        lam = 9 * eta2 / (1 - eta2)
        assert ncf_sf(63.0, 2, 6, lam) == pytest.approx(target, rel=1e-7)
    assert 0 < r.effect_ci_low < r.effect_ci_high < 1


def test_eta_squared_interval_starts_at_zero_exactly_when_p_is_at_least_half_alpha():
    rng = np.random.default_rng(9)
    seen = set()
    for _ in range(60):
        g = {k: rng.normal(rng.normal(0, 0.8), 1.0, 3) for k in "abc"}
        r = one_way_anova(g)
        assert (r.effect_ci_low == 0.0) == (r.p_value >= 0.025)
        assert r.effect_ci_high >= r.effect_ci_low
        seen.add(r.p_value < 0.025)
    assert seen == {True, False}
    # a huge F (above the switch to the large-λ limit) gives an interval near 1, finite and ordered
    lo, hi = st._eta2_interval(1e9, 2, 4, 9, 0.95)
    assert 1 - 1e-6 < lo < hi < 1
    # the two routes of the noncentral F tail agree at the switch
    for lam in (6e5, 2e6, 6e6):
        assert st._ncf_sf(1e6 * (1 + 1e-12), 2, 4, lam) == pytest.approx(st._ncf_sf(1e6, 2, 4, lam), abs=1e-5)


def test_bonferroni_effect_sizes():
    # pooled: d = diff/√MSE; MSE = 34/6 in test_bonferroni_pooled_mse_t_by_hand
    res = bonferroni_pairwise({"a": [1, 2, 3], "b": [4, 5, 9], "c": [0, 3, 6]})
    for r, diff in zip(res, [-4.0, -1.0, 3.0]):
        assert r.effect_size == pytest.approx(diff / math.sqrt(34.0 / 6.0), rel=1e-13) and not r.paired
        # simultaneous: the effect interval excludes 0 exactly when the adjusted p < 0.05
        assert (r.effect_ci_low > 0 or r.effect_ci_high < 0) == r.significant


# ---------------------------------------------------------------- repeated-measures ANOVA


def test_repeated_measures_anova_hand_computed():
    # treatments a, b, c on blocks 1-3: x = mean_i + block_j + residual_ij, block effects (0, 1, −1),
    # residuals [[1, −1, 0], [−1, 1, 0], [0, 0, 0]] (rows and columns sum to 0):
    #   a = 86 + [1, 0, −1] = 87, 86, 85;  b = 86 + [−1, 2, −1] = 85, 88, 85;  c = 84 + [0, 1, −1] = 84, 85, 83
    # means 86, 86, 84, grand 256/3: SS_treatment = 3·((2/3)² + (2/3)² + (4/3)²) = 8, SS_block = 3·(0 + 1 + 1)
    # = 6, SS_error = 4; F = (8/2)/(4/4) = 4 on (2, 4): p (sphericity) = (1 + 2·4/4)^(−2) = 1/9
    # ε: the double-centred covariance is the residuals' EᵀE/2 = [[1, −1, 0], [−1, 1, 0], [0, 0, 0]]:
    # tr = 2, tr(S̃²) = 4, ε = 2²/(2·4) = 1/2 → p = P(F_{1,2} > 4) = P(|T_2| > 2) = 1 − 2/√6
    r = repeated_measures_anova({"a": [87, 86, 85], "b": [85, 88, 85], "c": [84, 85, 83]})
    assert (r.k, r.n_blocks, r.df_treatment, r.df_error) == (3, 3, 2, 4)
    assert r.ss_treatment == pytest.approx(8.0, rel=1e-12)
    assert r.ss_block == pytest.approx(6.0, rel=1e-12)
    assert r.ss_error == pytest.approx(4.0, rel=1e-12)
    assert r.F == pytest.approx(4.0, rel=1e-12)
    assert r.p_sphericity == pytest.approx(1.0 / 9.0, rel=1e-12)
    assert r.epsilon_gg == pytest.approx(0.5, rel=1e-12)
    assert r.p_value == pytest.approx(p_two_tailed_nu2(2.0), rel=1e-10)
    assert r.effect_measure == "partial eta^2" and r.effect_size == pytest.approx(8.0 / 12.0, rel=1e-12)
    # the one-way ANOVA of the same numbers counts the block spread as error: SSW = 6 + 4 = 10, F = 4/(10/6)
    assert one_way_anova({"a": [87, 86, 85], "b": [85, 88, 85], "c": [84, 85, 83]}).F == pytest.approx(2.4)


def _helmert(k: int) -> np.ndarray:
    """(k−1, k) orthonormal contrasts, orthogonal to the ones vector."""
    c = np.zeros((k - 1, k))
    for i in range(1, k):
        c[i - 1, :i] = 1.0
        c[i - 1, i] = -float(i)
        c[i - 1] /= np.linalg.norm(c[i - 1])
    return c


def test_repeated_measures_anova_against_least_squares_and_contrasts():
    rng = np.random.default_rng(21)
    n, k = 6, 4
    x = rng.normal(0, 1, (n, k)) + rng.normal(0, 3, (n, 1)) + np.array([0.0, 0.5, 1.0, 0.2])
    groups = {f"t{i}": x[:, i] for i in range(k)}
    r = repeated_measures_anova(groups)
    # the additive two-way model by least squares: intercept, k−1 treatment and n−1 block dummies
    design = np.column_stack([np.ones(n * k)]
                             + [(np.tile(np.arange(k), n) == i).astype(float) for i in range(1, k)]
                             + [(np.repeat(np.arange(n), k) == j).astype(float) for j in range(1, n)])
    y = x.reshape(-1)
    resid = y - design @ np.linalg.lstsq(design, y, rcond=None)[0]
    ss_e = float(resid @ resid)
    assert r.ss_error == pytest.approx(ss_e, rel=1e-10)
    ss_total = float(np.sum((y - y.mean()) ** 2))
    assert r.ss_treatment + r.ss_block + r.ss_error == pytest.approx(ss_total, rel=1e-12)
    # Greenhouse–Geisser ε from the covariance of orthonormal contrasts C S Cᵀ (eigenvalue form)
    lam = np.linalg.eigvalsh(_helmert(k) @ np.cov(x, rowvar=False) @ _helmert(k).T)
    assert r.epsilon_gg == pytest.approx(lam.sum() ** 2 / ((k - 1) * np.sum(lam**2)), rel=1e-10)
    assert 1 / (k - 1) <= r.epsilon_gg <= 1
    # block effects leave it unchanged; the one-way ANOVA is not
    shifted = {name: v + np.arange(n) * 10.0 for name, v in groups.items()}
    assert repeated_measures_anova(shifted).F == pytest.approx(r.F, rel=1e-9)
    assert one_way_anova(shifted).F != pytest.approx(one_way_anova(groups).F, rel=1e-3)


def test_repeated_measures_anova_special_cases():
    # k = 2: F = paired t², ε = 1, same p
    a, b = [0.61, 0.58, 0.66, 0.60], [0.52, 0.55, 0.50, 0.57]
    r, t = repeated_measures_anova({"a": a, "b": b}), t_test_paired(a, b)
    assert r.F == pytest.approx(t.statistic**2, rel=1e-12)
    assert r.epsilon_gg == 1.0
    assert r.p_value == pytest.approx(t.p_value, rel=1e-10) == pytest.approx(r.p_sphericity, rel=1e-14)
    # n = 2 blocks: the double-centred covariance has rank 1, ε = 1/(k − 1)
    assert repeated_measures_anova({"a": [1.0, 2.0], "b": [3.0, 3.5], "c": [0.0, 2.5]}).epsilon_gg \
        == pytest.approx(0.5, rel=1e-12)


def test_repeated_measures_anova_input_errors():
    with pytest.raises(ValueError, match="one value per block"):
        repeated_measures_anova({"a": [1, 2, 3], "b": [1, 2]})
    with pytest.raises(ValueError, match=r"groups\['a'\] needs at least 2"):
        repeated_measures_anova({"a": [1], "b": [2]})
    with pytest.raises(ValueError, match="at least 2 groups"):
        repeated_measures_anova({"a": [1, 2]})
    with pytest.raises(ValueError, match=r"groups\['b'\] contains non-finite"):
        repeated_measures_anova({"a": [1, 2], "b": [np.nan, 2]})
    with pytest.raises(ValueError, match="mapping"):
        repeated_measures_anova([[1, 2], [3, 4]])
    # exactly additive (every treatment a constant shift of the first on every block): SS_error = 0
    with pytest.raises(DegenerateSampleError, match="same amount"):
        repeated_measures_anova({"a": [0.5, 0.75, 1.0], "b": [0.75, 1.0, 1.25], "c": [0.0, 0.25, 0.5]})


# ---------------------------------------------------------------- paired Bonferroni


def test_bonferroni_paired_is_the_paired_t_test_times_m():
    groups = {"a": [87, 86, 85, 88], "b": [85, 88, 85, 86], "c": [84, 85, 83, 84.5]}
    res = bonferroni_paired(groups)
    assert [(r.group_a, r.group_b) for r in res] == [("a", "b"), ("a", "c"), ("b", "c")]
    for r in res:
        t = t_test_paired(groups[r.group_a], groups[r.group_b])
        assert r.paired and r.n_comparisons == 3 and r.df == 3
        assert r.statistic == pytest.approx(t.statistic, rel=1e-13)
        assert r.diff == pytest.approx(t.diff, rel=1e-13) and r.se == pytest.approx(t.se, rel=1e-13)
        assert r.p_unadjusted == pytest.approx(t.p_value, rel=1e-13)
        assert r.p_value == pytest.approx(min(1.0, 3.0 * t.p_value), rel=1e-13)
        assert r.effect_size == pytest.approx(t.effect_size, rel=1e-13)
        # simultaneous interval: where the adjusted p would equal 0.05, for the difference and the effect
        h = (r.ci_high - r.ci_low) / 2.0
        assert min(1.0, 3.0 * p_two_tailed_betainc(h / r.se, 3.0)) == pytest.approx(0.05, rel=1e-9)
        assert (r.ci_low > 0 or r.ci_high < 0) == r.significant
        assert (r.effect_ci_low > 0 or r.effect_ci_high < 0) == r.significant
        assert r.effect_ci_high - r.effect_ci_low > t.effect_ci_high - t.effect_ci_low   # wider than 95 %
    # two groups: no correction, the paired t-test itself
    (r,) = bonferroni_paired({"a": groups["a"], "b": groups["b"]})
    t = t_test_paired(groups["a"], groups["b"])
    assert r.p_value == pytest.approx(t.p_value, rel=1e-13)
    assert (r.ci_low, r.ci_high, r.effect_ci_low, r.effect_ci_high) == pytest.approx(
        (t.ci_low, t.ci_high, t.effect_ci_low, t.effect_ci_high), rel=1e-12)


def test_bonferroni_paired_degenerate_pair_is_named():
    with pytest.raises(DegenerateSampleError, match="b − c"):
        bonferroni_paired({"a": [1.0, 2.0, 4.0], "b": [0.5, 0.75, 1.0], "c": [0.25, 0.5, 0.75]})
    with pytest.raises(ValueError, match="one value per block"):
        bonferroni_paired({"a": [1, 2, 3], "b": [1, 2]})
