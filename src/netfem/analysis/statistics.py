"""The paper's statistics (§2.3): confidence intervals, t-tests, ANOVA, Bonferroni.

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
  adjusted p (its raw data are not published, so this cannot be checked).  No
  plain-t-test variant is offered: the paper's §2.3 names only this procedure.

Inputs are 1-D arrays of finite numbers; each sample needs n ≥ 2 (so that its
own confidence interval exists).  Degenerate inputs raise, never return NaN:

* bad shape, non-finite values, n < 2, bad ``level``: ``ValueError`` naming the
  input;
* every sample of a test is constant (all values bit-identical, e.g. the
  deterministic linear-elastic matrix runs whose three "seeds" agree exactly):
  ``DegenerateSampleError`` (a ``ValueError``).  The test statistic would be
  ±inf or 0/0; a caller that builds a table catches this one exception and
  writes "n/a".  Constancy is judged exactly (max − min == 0), not from the
  floating-point variance: values that differ only by rounding have a tiny
  but real variance and are tested as they are.

Everything here works on a few to a few hundred numbers, so there is no numba
kernel: scipy.stats supplies the t and F distributions, and the formulas are
written out so that each result carries the intermediate numbers (df, pooled
variance, standard error) a reader needs to check it.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from typing import Any, Iterator

import numpy as np
from scipy import stats

__all__ = [
    "DegenerateSampleError",
    "MeanCI",
    "TTestResult",
    "AnovaResult",
    "PairwiseResult",
    "mean_ci",
    "mean_ci_band",
    "t_test_unpaired",
    "one_way_anova",
    "bonferroni_pairwise",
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


@dataclasses.dataclass(frozen=True)
class PairwiseResult(_AsDict):
    """One Bonferroni comparison of a one-way ANOVA's group means.

    ``p_value`` is the Bonferroni-adjusted p, min(1, m · p_unadjusted);
    ``significant`` is ``p_value < 1 − level``; ``ci_low``/``ci_high`` is the
    simultaneous interval of ``diff = mean_a − mean_b``.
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
    if equal_var:
        df: float = na + nb - 2
        sp2 = ((na - 1) * va + (nb - 1) * vb) / df
        se = math.sqrt(sp2 * (1.0 / na + 1.0 / nb))
    else:
        qa, qb = va / na, vb / nb
        se = math.sqrt(qa + qb)
        df = (qa + qb) ** 2 / (qa**2 / (na - 1) + qb**2 / (nb - 1))
    diff = ma - mb
    t = diff / se
    p = _two_tailed_p(t, df)
    crit = float(stats.t.ppf(0.5 + 0.5 * level, df))
    return TTestResult(
        statistic=t, df=float(df), p_value=p,
        mean_a=ma, mean_b=mb, diff=diff, se=se,
        ci_low=diff - crit * se, ci_high=diff + crit * se,
        n_a=na, n_b=nb,
        half_width_a=_half_width(math.sqrt(va), na, level),
        half_width_b=_half_width(math.sqrt(vb), nb, level),
        significant=bool(p < 1.0 - level), equal_var=bool(equal_var), level=level,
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


def _anova(g: dict[str, np.ndarray]) -> AnovaResult:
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
    return AnovaResult(
        F=F, df_between=dfb, df_within=dfw, p_value=float(stats.f.sf(F, dfb, dfw)),
        ms_within=msw, ms_between=msb, ss_between=ssb, ss_within=ssw, k=k, n_total=n,
    )


def one_way_anova(groups: Mapping[str, Any]) -> AnovaResult:
    """One-way ANOVA F-test over ``groups`` ({name: (n_i,) array}, k ≥ 2, n_i ≥ 2).

    SSB = Σ n_i (m_i − m)², SSW = Σ_i Σ_j (x_ij − m_i)², df = (k−1, N−k),
    F = (SSB/(k−1)) / (SSW/(N−k)), p = P(F_{k−1,N−k} > F).
    Raises DegenerateSampleError when every group is constant.
    """
    return _anova(_groups(groups))


def bonferroni_pairwise(groups: Mapping[str, Any], level: float = 0.95) -> list[PairwiseResult]:
    """ORIGIN-style Bonferroni means comparison after a one-way ANOVA.

    For every pair (a, b) of ``groups`` in insertion order
    (itertools.combinations), with MSE the ANOVA's pooled within-group mean
    square and df = N − k:
        se = √(MSE (1/n_a + 1/n_b)), t = (m_a − m_b)/se,
        p_unadjusted = 2 P(T_df > |t|), p_value = min(1, m · p_unadjusted),
        m = k(k−1)/2, CI = diff ± t_{1−α/(2m), df} se, α = 1 − level,
        significant = p_value < α.
    """
    level = _check_level(level)
    g = _groups(groups)
    an = _anova(g)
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
        out.append(PairwiseResult(
            group_a=a, group_b=b, mean_a=ma, mean_b=mb, diff=diff, se=se,
            statistic=t, df=an.df_within, p_unadjusted=p_raw, p_value=p_adj,
            n_comparisons=m, ci_low=diff - crit * se, ci_high=diff + crit * se,
            significant=bool(p_adj < alpha), n_a=xa.size, n_b=xb.size,
            half_width_a=_half_width(math.sqrt(va), xa.size, level),
            half_width_b=_half_width(math.sqrt(vb), xb.size, level),
            level=level,
        ))
    return out
