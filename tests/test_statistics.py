"""Tests of netfem.analysis.statistics against hand-computed answers.

Every expected number below is derived in the test from the textbook formula
(sample means and variances done by hand in the comments), and the t and F
tail probabilities come from routes independent of scipy.stats.t / .f:

* closed forms of the Student t CDF for ν = 2 and ν = 4 and of the F survival
  function for d1 = 2 (elementary integrals of the densities);
* the regularised incomplete beta function, P(|T_ν| > t) = I_{ν/(ν+t²)}(ν/2, 1/2)
  (scipy.special.betainc, a different code path from scipy.stats.t);
* scipy.special.stdtr (the cephes t CDF).
"""

from __future__ import annotations

import math
import statistics as pystats

import numpy as np
import pytest
from scipy import special, stats

from netfem.analysis.statistics import (
    DegenerateSampleError,
    bonferroni_pairwise,
    mean_ci,
    mean_ci_band,
    one_way_anova,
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
