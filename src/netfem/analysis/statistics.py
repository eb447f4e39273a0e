"""The paper's statistics (§2.3) and the design-respecting tests beside them.

Lai et al. (2013) used ORIGIN (OriginLab) for

* two-group comparisons: a two-tailed unpaired t-test (Fig. 4: ν*, ν*/ν_m of
  each cell fraction against the 0 % case; Fig. 6b: ⟨Ω11⟩, ⟨Ω33⟩
  compressible vs incompressible; Fig. 7: compressible vs incompressible per
  stiffness case);
* multi-group comparisons: a one-way ANOVA F-test followed by Bonferroni
  multiple comparisons of the means (Fig. 7: ν* across the three stiffness
  cases, separately for compressible and incompressible cells);
* error bars / bands: 95 % confidence intervals of the mean from the
  t distribution (n = 3 runs; n = 112 cell elements in Fig. 6b).

This module reproduces ORIGIN's defaults:

* ``t_test_unpaired`` assumes equal variances by default (Student's pooled
  t-test, df = n_a + n_b − 2), as ORIGIN's "Two-Sample t-Test" does;
  ``equal_var=False`` gives Welch's test (Welch–Satterthwaite df).
* ``bonferroni_pairwise`` is ORIGIN's "Means Comparison → Bonferroni" of the
  one-way ANOVA: every pair (i, j) is tested with the ANOVA's pooled mean
  square error, t = (m_i − m_j) / sqrt(MSE (1/n_i + 1/n_j)) on df = N − k, and
  the two-tailed p is multiplied by the number of pairs m = k(k−1)/2 and capped
  at 1.  Its confidence interval of m_i − m_j is the simultaneous Bonferroni
  interval, critical value t_{1−α/(2m), N−k}.  This is *not* the same as
  running plain two-sample t-tests and multiplying their p-values: the pooled
  MSE uses all k groups (df = N − k = 6 instead of 4 for three groups of
  n = 3).  The paper's Fig. 7 p-values (0.0036, 0.0285) are presumably these
  adjusted p (its raw data are not published, so this cannot be checked).

The study's design pairs its samples, which the paper's unpaired tests ignore:
every case of one seed draws its elements' networks from the same pool (on
one mesh with the same assignment: common random numbers), so the runs of two
cases of one seed are a pair, and the cases of one seed a block
(``netfem.analysis.study_statistics`` says which comparisons pair how).  For
that design:

* ``t_test_paired``: the two-tailed paired t-test, t = mean(d) / (s_d/√n) on
  df = n − 1, d = a − b element-wise (the pairs); the CI of mean(d) is
  mean(d) ± t_{(1+level)/2, n−1} s_d/√n.
* ``repeated_measures_anova``: the one-way repeated-measures ANOVA, i.e. the
  randomized complete block design (treatments × blocks, additive, no
  interaction): F = MS_treatment / MS_error on ((k−1), (k−1)(n−1)) df.  Its
  ``p_value`` is Greenhouse–Geisser corrected (sphericity not assumed: with
  n = 3 blocks the assumption cannot be checked); ``p_sphericity`` is the
  uncorrected F-test.
* ``bonferroni_paired``: the pairwise comparisons after it, each pair by its
  own paired t-test (df = n − 1, the pair's own error: robust to
  non-sphericity, where the pooled error term is not), p multiplied by
  m = k(k−1)/2 and capped at 1, simultaneous CI t_{1−α/(2m), n−1}.

Effect sizes with confidence intervals (``effect_size``, ``effect_ci_low``,
``effect_ci_high``, named by ``effect_measure``) accompany every test:

* unpaired t-test: Cohen's d = (mean_a − mean_b)/s_p, s_p the pooled standard
  deviation (also under ``equal_var=False``; its interval assumes equal
  variances);
* paired t-test: d_z = mean(d)/s_d (the standardized mean difference of the
  pairs, the one the paired test's power depends on);
* Bonferroni pairs: d = diff/√MSE (pooled) or d_z (paired), with the
  simultaneous level 1 − α/m;
* ANOVA: η² = SS_between/SS_total (one-way) and partial η² =
  SS_treatment/(SS_treatment + SS_error) (repeated measures).

The intervals of d and d_z are exact under the normal model: the t statistic
is noncentral t with noncentrality δ = effect · (scale), the interval of δ is
found by inverting the noncentral t distribution (the δ at which the observed
t is the upper / lower (1−level)/2 quantile; Steiger & Fouladi 1997), then
scaled (d = δ √(1/n_a + 1/n_b), d_z = δ/√n).  Those of η² invert the
noncentral F the same way, η² = λ/(λ + N) with N the number of observations
(Steiger 2004; for the repeated-measures ANOVA under sphericity).  The
interval of d or d_z contains 0 exactly when its t-test is not significant
at ``level``; that of η² (a parameter ≥ 0 tested one-sidedly by F) has its
lower end at 0 exactly when the F-test's p ≥ (1 − level)/2.
At n = 3 the point estimates are biased away from 0 — E[effect] =
δ_pop · √(ν/2) Γ((ν−1)/2)/Γ(ν/2), ν the test's df: 1.77× for d_z of 3 pairs
(ν = 2), 1.25× for d of 3 against 3 runs (ν = 4) — the intervals are exact
regardless.

Inputs are 1-D arrays of finite numbers; each sample needs n ≥ 2 (so that its
own confidence interval exists); paired samples need equal lengths.  Degenerate
inputs raise, never return NaN:

* bad shape, non-finite values, n < 2, unequal lengths of paired samples, bad
  ``level``: ``ValueError`` naming the input;
* every sample of a test is constant (all values bit-identical, e.g. the
  deterministic linear-elastic matrix runs whose three "seeds" agree exactly),
  or, for the paired tests, every difference between pairs is the same:
  ``DegenerateSampleError`` (a ``ValueError``).  The test statistic would be
  ±inf or 0/0; a caller that builds a table catches this one exception and
  writes "n/a".  Constancy is judged exactly (max − min == 0), not from the
  floating-point variance: values that differ only by rounding have a tiny
  but real variance and are tested as they are.

Everything here works on a few to a few hundred numbers, so there is no numba
kernel: scipy.stats supplies the t, F, noncentral t and noncentral F
distributions, and the formulas are written out so that each result carries
the intermediate numbers (df, pooled variance, standard error) a reader needs
to check it.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from typing import Any, Iterator

import numpy as np
from scipy import optimize, special, stats

__all__ = [
    "DegenerateSampleError",
    "MeanCI",
    "TTestResult",
    "PairedTTestResult",
    "AnovaResult",
    "RepeatedMeasuresAnovaResult",
    "PairwiseResult",
    "mean_ci",
    "mean_ci_band",
    "t_test_unpaired",
    "t_test_paired",
    "one_way_anova",
    "repeated_measures_anova",
    "bonferroni_pairwise",
    "bonferroni_paired",
]


class DegenerateSampleError(ValueError):
    """Every sample of a test is constant: the test statistic is undefined."""


class _AsDict:
    """Flat ``{field: value}`` of a result, Python scalars only (for CSV/JSON)."""

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclasses.dataclass(frozen=True)
class MeanCI(_AsDict):
    """Mean and its t-distribution confidence interval.

    Iterates as ``(mean, half_width, lo, hi, n)`` so that
    ``m, hw, lo, hi, n = mean_ci(x)`` works.
    """

    mean: float
    half_width: float
    lo: float
    hi: float
    n: int
    sd: float      # sample standard deviation (ddof = 1)
    level: float

    def __iter__(self) -> Iterator[float | int]:
        return iter((self.mean, self.half_width, self.lo, self.hi, self.n))


@dataclasses.dataclass(frozen=True)
class TTestResult(_AsDict):
    """Two-tailed unpaired t-test of H0: mean_a = mean_b.

    ``diff = mean_a − mean_b``; ``ci_low``, ``ci_high`` bound ``diff`` at
    ``level``.  ``half_width_a``/``_b`` are each sample's own CI half-width
    (t_{n−1} s/√n), the error bars the paper draws.
    """

    statistic: float
    df: float
    p_value: float
    mean_a: float
    mean_b: float
    diff: float
    se: float
    ci_low: float
    ci_high: float
    n_a: int
    n_b: int
    half_width_a: float
    half_width_b: float
    significant: bool     # p_value < 1 − level ("significant at the 95 % level")
    equal_var: bool
    level: float
    effect_measure: str   # "Cohen's d"
    effect_size: float    # diff / s_p (pooled sd, whatever equal_var)
    effect_ci_low: float  # exact CI of d at level (noncentral t, df n_a + n_b − 2)
    effect_ci_high: float


@dataclasses.dataclass(frozen=True)
class PairedTTestResult(_AsDict):
    """Two-tailed paired t-test of H0: mean(a − b) = 0 over n pairs (a_i, b_i).

    ``diff`` is the mean of the differences d_i = a_i − b_i (equal to
    mean_a − mean_b up to rounding); ``ci_low``/``ci_high`` bound it at
    ``level``; ``sd_diff`` is s_d; ``half_width_a``/``_b`` are each sample's
    own CI half-width (its error bar).  ``effect_size`` is d_z = diff/s_d with
    its exact CI.
    """

    statistic: float
    df: float
    p_value: float
    mean_a: float
    mean_b: float
    diff: float
    se: float
    ci_low: float
    ci_high: float
    n_pairs: int
    n_a: int
    n_b: int
    sd_diff: float
    half_width_a: float
    half_width_b: float
    significant: bool
    level: float
    effect_measure: str   # "d_z"
    effect_size: float
    effect_ci_low: float
    effect_ci_high: float


@dataclasses.dataclass(frozen=True)
class AnovaResult(_AsDict):
    """One-way ANOVA F-test of H0: all group means equal."""

    F: float
    df_between: int
    df_within: int
    p_value: float
    ms_within: float      # pooled mean square error, the Bonferroni MSE
    ms_between: float
    ss_between: float
    ss_within: float
    k: int                # number of groups
    n_total: int          # N
    level: float
    effect_measure: str   # "eta^2"
    effect_size: float    # η² = SS_between / (SS_between + SS_within)
    effect_ci_low: float  # exact CI of η² at level (noncentral F)
    effect_ci_high: float


@dataclasses.dataclass(frozen=True)
class RepeatedMeasuresAnovaResult(_AsDict):
    """One-way repeated-measures (randomized complete block) ANOVA of H0: all treatment means equal.

    ``p_value`` is Greenhouse–Geisser corrected: F on (ε(k−1), ε(k−1)(n−1)) df,
    ε = ``epsilon_gg``; ``p_sphericity`` is the uncorrected F-test.
    """

    F: float
    df_treatment: int
    df_error: int
    p_value: float          # Greenhouse–Geisser
    p_sphericity: float     # uncorrected, sphericity assumed
    epsilon_gg: float       # in [1/(k−1), 1]
    ms_treatment: float
    ms_block: float
    ms_error: float
    ss_treatment: float
    ss_block: float
    ss_error: float
    k: int                  # treatments (groups)
    n_blocks: int           # n
    level: float
    effect_measure: str     # "partial eta^2"
    effect_size: float      # SS_treatment / (SS_treatment + SS_error)
    effect_ci_low: float    # CI of partial η² at level (noncentral F, sphericity assumed)
    effect_ci_high: float


@dataclasses.dataclass(frozen=True)
class PairwiseResult(_AsDict):
    """One Bonferroni comparison of k group means (after a one-way or repeated-measures ANOVA).

    ``p_value`` is the Bonferroni-adjusted p, min(1, m · p_unadjusted);
    ``significant`` is ``p_value < 1 − level``; ``ci_low``/``ci_high`` is the
    simultaneous interval of ``diff = mean_a − mean_b`` (paired: the mean of
    the pairs' differences), ``effect_ci_low``/``_high`` that of the effect.
    """

    group_a: str
    group_b: str
    mean_a: float
    mean_b: float
    diff: float
    se: float
    statistic: float
    df: int
    p_unadjusted: float
    p_value: float
    n_comparisons: int
    ci_low: float
    ci_high: float
    significant: bool
    n_a: int
    n_b: int
    half_width_a: float
    half_width_b: float
    level: float
    paired: bool            # True: the pair's own paired t-test (bonferroni_paired)
    effect_measure: str     # "Cohen's d (sqrt MSE)" or "d_z"
    effect_size: float
    effect_ci_low: float    # simultaneous, at level 1 − α/m like ci_low/ci_high
    effect_ci_high: float


# --------------------------------------------------------------------------
# input checks


def _check_level(level: float) -> float:
    level = float(level)
    if not (0.0 < level < 1.0):
        raise ValueError(f"level must lie in (0, 1), got {level!r}")
    return level


def _sample(x, name: str, min_n: int = 2) -> np.ndarray:
    """Validate one sample: 1-D, finite, n ≥ min_n; returns float64 copy."""
    arr = np.array(x, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {arr.shape}")
    if arr.size < min_n:
        raise ValueError(f"{name} needs at least {min_n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values (NaN/inf): a failed run must not be averaged in")
    return arr


def _paired_samples(a, b, name_a: str = "a", name_b: str = "b") -> tuple[np.ndarray, np.ndarray]:
    """Validate two samples that pair up element-wise: each as ``_sample``, and equal lengths."""
    a, b = _sample(a, name_a), _sample(b, name_b)
    if a.size != b.size:
        raise ValueError(f"{name_a} and {name_b} must pair up element-wise: {name_a} has {a.size} values, "
                         f"{name_b} has {b.size}")
    return a, b


def _constant(x: np.ndarray) -> bool:
    # exact: bit-identical values (deterministic runs), see module docstring
    return bool(np.max(x) == np.min(x))


def _mean_var(x: np.ndarray) -> tuple[float, float]:
    """Mean and sample variance (ddof = 1) computed on data shifted by x[0].

    The shift is the textbook remedy for cancellation, and it makes a constant
    sample (a deterministic run repeated) come out exactly: mean = x[0],
    variance = 0 — np.mean([0.7]*3) alone gives 0.6999999999999998.
    """
    d = x - x[0]
    md = float(np.mean(d))
    return float(x[0]) + md, float(np.sum((d - md) ** 2) / (x.size - 1))


def _half_width(sd: float, n: int, level: float) -> float:
    # t_{(1+level)/2, n-1} s / sqrt(n)
    return float(stats.t.ppf(0.5 + 0.5 * level, n - 1) * sd / math.sqrt(n))


def _two_tailed_p(t: float, df: float) -> float:
    return float(2.0 * stats.t.sf(abs(t), df))


# --------------------------------------------------------------------------
# confidence intervals of effect sizes: inverting the noncentral t and F

# scipy's noncentral t (boost) is accurate to ~1e-10 for |t| up to ~3e4 and breaks down beyond
# ~1e5; above this switch the tail is computed from its definition instead (see _nct_sf)
_NCT_SWITCH = 1.0e3
_GH_X, _GH_W = np.polynomial.hermite.hermgauss(64)
# scipy's noncentral F is accurate to ~1e-12 up to F ~ 1e8 (checked against the integral
# E_V[P(X ≤ f d1 V/d2)]) and breaks down by 1e10; above this switch the large-λ limit is used
_NCF_SWITCH = 1.0e6


def _nct_sf(t: float, df: float, nc: float) -> float:
    """P(T > t) for T noncentral t with ``df`` degrees of freedom and noncentrality ``nc``.

    T = (Z + nc)/U, Z standard normal, U = √(V/df), V ~ χ²_df.  For t > 0,
    P(T > t) = P(U < (Z + nc)/t) = E_Z[P(V < df ((Z + nc)/t)²)]: a smooth
    expectation over Z, computed by 64-point Gauss–Hermite quadrature once |t|
    is large (where (Z + nc)/t barely varies with Z); t < 0 by symmetry,
    P(T > t) = 1 − P(−T > −t) with −T noncentral t of noncentrality −nc.
    """
    if abs(t) <= _NCT_SWITCH:
        return float(stats.nct.sf(t, df, nc))
    if t < 0:
        return 1.0 - _nct_sf(-t, df, -nc)
    u = (nc + math.sqrt(2.0) * _GH_X) / t
    cdf_u = np.where(u > 0.0, special.chdtr(df, df * np.maximum(u, 0.0) ** 2), 0.0)
    return float(np.dot(_GH_W, cdf_u) / math.sqrt(math.pi))


def _nct_interval(t: float, df: float, level: float) -> tuple[float, float]:
    """Confidence interval (lo, hi) of the noncentrality δ of an observed noncentral t value ``t``.

    lo and hi solve P(T > t | δ) = α/2 and = 1 − α/2 (α = 1 − level); P(T > t | δ)
    increases with δ.  Bracket: with u_q the q-quantile of U = √(V/df), at
    δ = t·u_ε − 10 the tail is below ε + P(Z > 10), at δ = t·u_{1−ε} + 10 above
    1 − ε − P(Z < −10).
    """
    if t < 0:
        lo, hi = _nct_interval(-t, df, level)
        return -hi, -lo
    alpha = 1.0 - level
    eps = min(1e-12, 1e-3 * alpha)
    u_lo = math.sqrt(special.chdtri(df, 1.0 - eps) / df)
    u_hi = math.sqrt(special.chdtri(df, eps) / df)
    a, b = t * u_lo - 10.0, t * u_hi + 10.0
    out = []
    for target in (0.5 * alpha, 1.0 - 0.5 * alpha):
        out.append(optimize.brentq(lambda nc: _nct_sf(t, df, nc) - target, a, b,
                                   xtol=1e-12 * (1.0 + abs(t)), rtol=1e-12, maxiter=500))
    return out[0], out[1]


def _ncf_sf(F: float, d1: float, d2: float, lam: float) -> float:
    """P(F' > F) for F' noncentral F (d1, d2, λ); above _NCF_SWITCH the large-λ limit
    F' ≈ (λ + d1)/d1 / (V/d2): P ≈ P(V < d2 (λ + d1)/(d1 F)) (relative error O(λ^−1/2) in λ)."""
    if F <= _NCF_SWITCH:
        return float(stats.ncf.sf(F, d1, d2, lam)) if lam > 0.0 else float(stats.f.sf(F, d1, d2))
    return float(special.chdtr(d2, d2 * (lam + d1) / (d1 * F)))


def _eta2_interval(F: float, d1: float, d2: float, n_obs: int, level: float) -> tuple[float, float]:
    """CI of η² = λ/(λ + N) from an observed F on (d1, d2) df: λ solves P(F' > F | λ) = α/2 and
    = 1 − α/2, clipped at 0 where the central F already passes the target (Steiger 2004)."""
    alpha = 1.0 - level
    out = []
    for target in (0.5 * alpha, 1.0 - 0.5 * alpha):
        if _ncf_sf(F, d1, d2, 0.0) >= target:
            out.append(0.0)
            continue
        hi = max(1.0, F * d1)
        for _ in range(200):
            if _ncf_sf(F, d1, d2, hi) > target:
                break
            hi *= 4.0
        lam = optimize.brentq(lambda x: _ncf_sf(F, d1, d2, x) - target, 0.0, hi,
                              xtol=1e-12 * (1.0 + F * d1), rtol=1e-12, maxiter=500)
        out.append(lam / (lam + n_obs))
    return out[0], out[1]


# --------------------------------------------------------------------------
# public functions


def mean_ci(x, level: float = 0.95) -> MeanCI:
    """Mean of ``x`` (shape (n,), n ≥ 2) with its ``level`` CI from t_{n−1}.

    half_width = t_{(1+level)/2, n−1} · s / √n, s the sample standard deviation
    (ddof = 1); a constant sample has a zero-width interval (not an error).
    """
    level = _check_level(level)
    x = _sample(x, "x")
    n = x.size
    m, var = _mean_var(x)
    sd = math.sqrt(var)
    hw = _half_width(sd, n, level)
    return MeanCI(mean=m, half_width=hw, lo=m - hw, hi=m + hw, n=n, sd=sd, level=level)


def mean_ci_band(x, axis: int = 0, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Pointwise mean and CI half-width of ``x`` along ``axis`` (the runs).

    For the paper's 95 % bands, e.g. σ11 vs strain (Fig. 3): ``x`` of shape
    (n_runs, n_steps) with ``axis=0`` gives two arrays of shape (n_steps,).
    Same rule as ``mean_ci`` at every point; n = x.shape[axis] ≥ 2.
    """
    level = _check_level(level)
    arr = np.array(x, dtype=np.float64)
    if arr.ndim == 0:
        raise ValueError("x must have at least one dimension")
    n = arr.shape[axis]
    if n < 2:
        raise ValueError(f"x needs at least 2 values along axis {axis}, got {n}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("x contains non-finite values (NaN/inf)")
    shift = np.take(arr, [0], axis=axis)  # see _mean_var
    d = arr - shift
    m = np.squeeze(shift, axis=axis) + np.mean(d, axis=axis)
    sd = np.std(d, axis=axis, ddof=1)
    hw = stats.t.ppf(0.5 + 0.5 * level, n - 1) * sd / math.sqrt(n)
    return m, hw


def t_test_unpaired(a, b, equal_var: bool = True, level: float = 0.95) -> TTestResult:
    """Two-tailed unpaired t-test of samples ``a`` (n_a,) and ``b`` (n_b,).

    equal_var=True (ORIGIN's default, the paper's test): pooled variance
        s_p² = ((n_a−1)s_a² + (n_b−1)s_b²) / (n_a+n_b−2),
        se = s_p √(1/n_a + 1/n_b), df = n_a + n_b − 2.
    equal_var=False (Welch): se = √(s_a²/n_a + s_b²/n_b),
        df = se⁴ / ((s_a²/n_a)²/(n_a−1) + (s_b²/n_b)²/(n_b−1)).
    t = (mean_a − mean_b)/se, p = 2 P(T_df > |t|), CI = diff ± t_{(1+level)/2, df} se.

    Effect size: Cohen's d = diff/s_p (the pooled sd above, also for Welch); its
    CI inverts t_p = d/√(1/n_a + 1/n_b), noncentral t on n_a + n_b − 2 df
    (exact under equal variances).

    Raises DegenerateSampleError when both samples are constant.
    """
    level = _check_level(level)
    a = _sample(a, "a")
    b = _sample(b, "b")
    if _constant(a) and _constant(b):
        raise DegenerateSampleError(
            "a and b are both constant: the t statistic is undefined (no within-sample variance)"
        )
    na, nb = a.size, b.size
    ma, va = _mean_var(a)
    mb, vb = _mean_var(b)
    sp2 = ((na - 1) * va + (nb - 1) * vb) / (na + nb - 2)
    if equal_var:
        df: float = na + nb - 2
        se = math.sqrt(sp2 * (1.0 / na + 1.0 / nb))
    else:
        qa, qb = va / na, vb / nb
        se = math.sqrt(qa + qb)
        df = (qa + qb) ** 2 / (qa**2 / (na - 1) + qb**2 / (nb - 1))
    diff = ma - mb
    t = diff / se
    p = _two_tailed_p(t, df)
    crit = float(stats.t.ppf(0.5 + 0.5 * level, df))
    scale = math.sqrt(1.0 / na + 1.0 / nb)
    d = diff / math.sqrt(sp2)
    d_lo, d_hi = _nct_interval(d / scale, na + nb - 2, level)
    return TTestResult(
        statistic=t, df=float(df), p_value=p,
        mean_a=ma, mean_b=mb, diff=diff, se=se,
        ci_low=diff - crit * se, ci_high=diff + crit * se,
        n_a=na, n_b=nb,
        half_width_a=_half_width(math.sqrt(va), na, level),
        half_width_b=_half_width(math.sqrt(vb), nb, level),
        significant=bool(p < 1.0 - level), equal_var=bool(equal_var), level=level,
        effect_measure="Cohen's d", effect_size=d, effect_ci_low=d_lo * scale, effect_ci_high=d_hi * scale,
    )


def _paired_core(a: np.ndarray, b: np.ndarray, level: float, name: str) -> dict[str, Any]:
    """The paired t-test on validated, equal-length a, b at a (possibly Bonferroni-adjusted) ``level``."""
    d = a - b
    if _constant(d):
        raise DegenerateSampleError(
            f"{name}: every pair differs by the same amount: the paired t statistic is undefined "
            "(no variance of the differences)"
        )
    n = d.size
    md, vd = _mean_var(d)
    sd = math.sqrt(vd)
    se = sd / math.sqrt(n)
    t = md / se
    crit = float(stats.t.ppf(0.5 + 0.5 * level, n - 1))
    lo, hi = _nct_interval(t, n - 1, level)   # δ = d_z √n
    return {"statistic": t, "df": n - 1, "p_raw": _two_tailed_p(t, n - 1), "diff": md, "se": se,
            "sd_diff": sd, "crit": crit, "n": n, "effect_size": md / sd,
            "effect_ci_low": lo / math.sqrt(n), "effect_ci_high": hi / math.sqrt(n)}


def t_test_paired(a, b, level: float = 0.95) -> PairedTTestResult:
    """Two-tailed paired t-test of ``a`` and ``b`` (each (n,), n ≥ 2, a[i] paired with b[i]).

    d = a − b, s_d its sample sd (ddof = 1), se = s_d/√n, t = mean(d)/se on
    df = n − 1, p = 2 P(T_df > |t|), CI = mean(d) ± t_{(1+level)/2, n−1} se.
    Effect size d_z = mean(d)/s_d; its CI inverts t = d_z √n, noncentral t on
    n − 1 df (exact).  The same test as scipy.stats.ttest_rel.

    Raises ValueError for unequal lengths, n < 2 or non-finite values, and
    DegenerateSampleError when every difference is the same (s_d = 0).
    """
    level = _check_level(level)
    a, b = _paired_samples(a, b)
    r = _paired_core(a, b, level, "a − b")
    ma, va = _mean_var(a)
    mb, vb = _mean_var(b)
    n = r["n"]
    return PairedTTestResult(
        statistic=r["statistic"], df=float(r["df"]), p_value=r["p_raw"],
        mean_a=ma, mean_b=mb, diff=r["diff"], se=r["se"],
        ci_low=r["diff"] - r["crit"] * r["se"], ci_high=r["diff"] + r["crit"] * r["se"],
        n_pairs=n, n_a=n, n_b=n, sd_diff=r["sd_diff"],
        half_width_a=_half_width(math.sqrt(va), n, level),
        half_width_b=_half_width(math.sqrt(vb), n, level),
        significant=bool(r["p_raw"] < 1.0 - level), level=level,
        effect_measure="d_z", effect_size=r["effect_size"],
        effect_ci_low=r["effect_ci_low"], effect_ci_high=r["effect_ci_high"],
    )


def _groups(groups: Mapping[str, Any]) -> dict[str, np.ndarray]:
    if not isinstance(groups, Mapping):
        raise ValueError("groups must be a mapping {name: 1-D array}")
    if len(groups) < 2:
        raise ValueError(f"groups needs at least 2 groups, got {len(groups)}")
    out = {str(k): _sample(v, f"groups[{k!r}]") for k, v in groups.items()}
    if len(out) != len(groups):
        raise ValueError("group names must be distinct as strings")
    if all(_constant(v) for v in out.values()):
        raise DegenerateSampleError(
            "every group is constant: the within-group mean square is zero and F is undefined"
        )
    return out


def _anova(g: dict[str, np.ndarray], level: float = 0.95) -> AnovaResult:
    k = len(g)
    n = sum(v.size for v in g.values())
    shift = next(iter(g.values()))[0]  # F is shift-invariant; see _mean_var
    d = {name: v - shift for name, v in g.items()}
    means = {name: float(np.mean(v)) for name, v in d.items()}
    grand = float(np.mean(np.concatenate(list(d.values()))))
    ssb = float(sum(v.size * (means[name] - grand) ** 2 for name, v in d.items()))
    ssw = float(sum(np.sum((v - means[name]) ** 2) for name, v in d.items()))
    dfb, dfw = k - 1, n - k
    msb, msw = ssb / dfb, ssw / dfw
    F = msb / msw
    e_lo, e_hi = _eta2_interval(F, dfb, dfw, n, level)
    return AnovaResult(
        F=F, df_between=dfb, df_within=dfw, p_value=float(stats.f.sf(F, dfb, dfw)),
        ms_within=msw, ms_between=msb, ss_between=ssb, ss_within=ssw, k=k, n_total=n, level=level,
        effect_measure="eta^2", effect_size=ssb / (ssb + ssw), effect_ci_low=e_lo, effect_ci_high=e_hi,
    )


def one_way_anova(groups: Mapping[str, Any], level: float = 0.95) -> AnovaResult:
    """One-way ANOVA F-test over ``groups`` ({name: (n_i,) array}, k ≥ 2, n_i ≥ 2).

    SSB = Σ n_i (m_i − m)², SSW = Σ_i Σ_j (x_ij − m_i)², df = (k−1, N−k),
    F = (SSB/(k−1)) / (SSW/(N−k)), p = P(F_{k−1,N−k} > F).
    Effect size η² = SSB/(SSB + SSW), its ``level`` CI from the noncentral F
    (η² = λ/(λ + N)).
    Raises DegenerateSampleError when every group is constant.
    """
    level = _check_level(level)
    return _anova(_groups(groups), level)


def _blocks(groups: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Validate k ≥ 2 treatments measured on the same n ≥ 2 blocks ({name: (n,) array}, block j at index j)."""
    if not isinstance(groups, Mapping):
        raise ValueError("groups must be a mapping {name: 1-D array}, the blocks in the same order")
    if len(groups) < 2:
        raise ValueError(f"groups needs at least 2 groups, got {len(groups)}")
    out = {str(k): _sample(v, f"groups[{k!r}]") for k, v in groups.items()}
    if len(out) != len(groups):
        raise ValueError("group names must be distinct as strings")
    sizes = {name: v.size for name, v in out.items()}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"every group must hold one value per block (the same blocks, in the same order): "
                         f"sizes {sizes}")
    return out


def repeated_measures_anova(groups: Mapping[str, Any], level: float = 0.95) -> RepeatedMeasuresAnovaResult:
    """One-way repeated-measures ANOVA: k treatments ``groups`` ({name: (n,) array}) on the same n blocks.

    Value x_ij of treatment i on block j (index j of every array), treatment
    means m_i, block means b_j, grand mean g:
        SS_treatment = n Σ_i (m_i − g)², SS_block = k Σ_j (b_j − g)²,
        SS_error = Σ_ij (x_ij − m_i − b_j + g)²,
        F = (SS_treatment/(k−1)) / (SS_error/((k−1)(n−1))).
    p_sphericity = P(F_{k−1,(k−1)(n−1)} > F) (the randomized complete block
    F-test); p_value the Greenhouse–Geisser one, both df times
        ε = tr(S̃)² / ((k−1) tr(S̃²)),  S̃ = H S H,
    S the k×k sample covariance of the treatments over blocks, H = I − J/k
    (ε = 1 under sphericity; 1/(k−1) ≤ ε ≤ 1).  Effect size partial η² =
    SS_treatment/(SS_treatment + SS_error), its ``level`` CI from the
    noncentral F on the uncorrected df, η² = λ/(λ + n k).

    Raises ValueError for unequal lengths, n < 2 blocks, < 2 groups or
    non-finite values, and DegenerateSampleError when SS_error is exactly zero
    (every treatment differs from the first by the same amount on every block).
    """
    level = _check_level(level)
    g = _blocks(groups)
    names = list(g)
    x = np.column_stack([g[name] for name in names])          # (n blocks, k treatments)
    if all(_constant(x[:, i] - x[:, 0]) for i in range(1, x.shape[1])):
        raise DegenerateSampleError(
            "every treatment differs from the first by the same amount on every block: the error mean "
            "square is zero and F is undefined"
        )
    n, k = x.shape
    d = x - x[0, 0]                                            # F is shift-invariant; see _mean_var
    m_t, m_b, grand = d.mean(axis=0), d.mean(axis=1), float(d.mean())
    ss_t = float(n * np.sum((m_t - grand) ** 2))
    ss_b = float(k * np.sum((m_b - grand) ** 2))
    ss_e = float(np.sum((d - m_t[None, :] - m_b[:, None] + grand) ** 2))
    df_t, df_b, df_e = k - 1, n - 1, (k - 1) * (n - 1)
    ms_t, ms_b, ms_e = ss_t / df_t, ss_b / df_b, ss_e / df_e
    F = ms_t / ms_e
    h = np.eye(k) - 1.0 / k
    s_c = h @ np.cov(d, rowvar=False, ddof=1) @ h
    eps = float(np.trace(s_c) ** 2 / (df_t * np.sum(s_c * s_c)))
    eps = min(1.0, max(1.0 / df_t, eps))                       # rounding only: the bounds are exact
    e_lo, e_hi = _eta2_interval(F, df_t, df_e, n * k, level)
    return RepeatedMeasuresAnovaResult(
        F=F, df_treatment=df_t, df_error=df_e,
        p_value=float(stats.f.sf(F, eps * df_t, eps * df_e)),
        p_sphericity=float(stats.f.sf(F, df_t, df_e)), epsilon_gg=eps,
        ms_treatment=ms_t, ms_block=ms_b, ms_error=ms_e, ss_treatment=ss_t, ss_block=ss_b, ss_error=ss_e,
        k=k, n_blocks=n, level=level, effect_measure="partial eta^2", effect_size=ss_t / (ss_t + ss_e),
        effect_ci_low=e_lo, effect_ci_high=e_hi,
    )


def bonferroni_pairwise(groups: Mapping[str, Any], level: float = 0.95) -> list[PairwiseResult]:
    """ORIGIN-style Bonferroni means comparison after a one-way ANOVA.

    For every pair (a, b) of ``groups`` in insertion order
    (itertools.combinations), with MSE the ANOVA's pooled within-group mean
    square and df = N − k:
        se = √(MSE (1/n_a + 1/n_b)), t = (m_a − m_b)/se,
        p_unadjusted = 2 P(T_df > |t|), p_value = min(1, m · p_unadjusted),
        m = k(k−1)/2, CI = diff ± t_{1−α/(2m), df} se, α = 1 − level,
        significant = p_value < α.
    Effect size d = diff/√MSE; its simultaneous CI (level 1 − α/m) inverts
    t = d/√(1/n_a + 1/n_b), noncentral t on N − k df.
    """
    level = _check_level(level)
    g = _groups(groups)
    an = _anova(g, level)
    names = list(g)
    m = len(names) * (len(names) - 1) // 2
    alpha = 1.0 - level
    crit = float(stats.t.ppf(1.0 - alpha / (2 * m), an.df_within))
    out = []
    for a, b in itertools.combinations(names, 2):
        xa, xb = g[a], g[b]
        (ma, va), (mb, vb) = _mean_var(xa), _mean_var(xb)
        se = math.sqrt(an.ms_within * (1.0 / xa.size + 1.0 / xb.size))
        diff = ma - mb
        t = diff / se
        p_raw = _two_tailed_p(t, an.df_within)
        p_adj = min(1.0, m * p_raw)
        scale = math.sqrt(1.0 / xa.size + 1.0 / xb.size)
        e_lo, e_hi = _nct_interval(t, an.df_within, 1.0 - alpha / m)
        out.append(PairwiseResult(
            group_a=a, group_b=b, mean_a=ma, mean_b=mb, diff=diff, se=se,
            statistic=t, df=an.df_within, p_unadjusted=p_raw, p_value=p_adj,
            n_comparisons=m, ci_low=diff - crit * se, ci_high=diff + crit * se,
            significant=bool(p_adj < alpha), n_a=xa.size, n_b=xb.size,
            half_width_a=_half_width(math.sqrt(va), xa.size, level),
            half_width_b=_half_width(math.sqrt(vb), xb.size, level),
            level=level, paired=False, effect_measure="Cohen's d (sqrt MSE)",
            effect_size=diff / math.sqrt(an.ms_within),
            effect_ci_low=e_lo * scale, effect_ci_high=e_hi * scale,
        ))
    return out


def bonferroni_paired(groups: Mapping[str, Any], level: float = 0.95) -> list[PairwiseResult]:
    """Bonferroni pairwise comparisons of k treatments on the same n blocks (after a repeated-measures ANOVA).

    For every pair (a, b) of ``groups`` in insertion order, the paired t-test
    of a against b (``t_test_paired``: d = a − b, se = s_d/√n, df = n − 1,
    each pair with its own error term, so no sphericity is assumed):
        p_value = min(1, m · p_unadjusted), m = k(k−1)/2,
        CI = mean(d) ± t_{1−α/(2m), n−1} se, significant = p_value < α,
    effect size d_z = mean(d)/s_d with its simultaneous CI (level 1 − α/m).

    Raises as ``repeated_measures_anova`` for bad input, and
    DegenerateSampleError naming the pair whose differences are all equal.
    """
    level = _check_level(level)
    g = _blocks(groups)
    names = list(g)
    m = len(names) * (len(names) - 1) // 2
    alpha = 1.0 - level
    family = 1.0 - alpha / m
    cores = {(a, b): _paired_core(g[a], g[b], family, f"{a} − {b}") for a, b in itertools.combinations(names, 2)}
    out = []
    for (a, b), r in cores.items():
        (ma, va), (mb, vb) = _mean_var(g[a]), _mean_var(g[b])
        p_adj = min(1.0, m * r["p_raw"])
        n = r["n"]
        out.append(PairwiseResult(
            group_a=a, group_b=b, mean_a=ma, mean_b=mb, diff=r["diff"], se=r["se"],
            statistic=r["statistic"], df=r["df"], p_unadjusted=r["p_raw"], p_value=p_adj,
            n_comparisons=m, ci_low=r["diff"] - r["crit"] * r["se"], ci_high=r["diff"] + r["crit"] * r["se"],
            significant=bool(p_adj < alpha), n_a=n, n_b=n,
            half_width_a=_half_width(math.sqrt(va), n, level),
            half_width_b=_half_width(math.sqrt(vb), n, level),
            level=level, paired=True, effect_measure="d_z", effect_size=r["effect_size"],
            effect_ci_low=r["effect_ci_low"], effect_ci_high=r["effect_ci_high"],
        ))
    return out
