"""The findings C1–C7 of the contraction study and their pre-registered criteria (docs/contraction-study/README.md),
as data: one :class:`Finding` per row, each a measure of the study (:class:`~netfem.analysis.contraction_study.
ContractionStudy`) and a verdict rule on what it measured.

A measure returns a :class:`Measured` (the numbers its rule reads, the measured value(s) and the test in words, and
the rows of the tests it made) or raises :class:`NotEvaluable` with the reason (a case missing, one seed where a
t-test needs two, a fit with too few bins). The unit of replication is the seed: each network run gives one value;
each continuum case runs once (no seed) and gives the single reference value of a one-sample t-test. Tests are
two-sided at α = 0.05; a directional criterion holds when p < α and the mean difference has its sign. Intervals
are 95 % t-intervals over the seeds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from netfem.analysis.contraction import decay_exponent
from netfem.analysis.contraction_study import FIT_RANGE, SMALL_PAIR, ContractionStudy, fit_edges

ALPHA = 0.05
LEVEL = 0.95
SMALL, LARGE = 0.02, 0.20          # the study's two contractions ε_c
C1_MESH_TOLERANCE = 0.02
C3_LINEARITY = 0.05
ISOTROPIC = 1.0 / 3.0
C7_BAND = (0.88, 0.92)


class NotEvaluable(Exception):
    """A finding's measure cannot be made from this study; the message is the reason."""


@dataclass
class Measured:
    """What a finding measured: ``numbers`` for its verdict rule, ``value`` and ``test`` in words, ``tests`` the
    rows of the t-tests it made (``netfem stats``'s tests table)."""

    numbers: dict
    value: str
    test: str = "—"
    tests: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class Finding:
    id: str
    finding: str
    criterion: str
    measure: Callable[[ContractionStudy], Measured]
    rule: Callable[[dict], bool] | None     # None: measured, no criterion (C6)


# -- helpers -------------------------------------------------------------------------------------------------------

def _pct(eps: float) -> str:
    return f"{100 * eps:g} %"


def _case(study: ContractionStudy, matrix: str, eps: float | None = None, loading: str = "cell_contraction") -> str:
    case = study.case(matrix, eps, loading)
    if case is None:
        what = f"a rigid cell contracting by {_pct(eps)}" if loading == "cell_contraction" else "an active cell"
        raise NotEvaluable(f"no case of the {matrix} matrix with {what} in the study")
    if not study.seeds(case):
        raise NotEvaluable(f"case {case} has no run")
    return case


def _values(study: ContractionStudy, case: str, name: str, min_seeds: int = 1) -> tuple[list[int], np.ndarray]:
    """(seeds, finite values of RunMeasures.``name``), at least ``min_seeds`` of them."""
    measures = study.measures(case)
    seeds = [s for s, m in measures.items() if math.isfinite(getattr(m, name))]
    bad = [f"seed {s}: {m.note or 'not finite'}" for s, m in measures.items() if s not in seeds]
    if bad:
        raise NotEvaluable(f"case {case}, {name}: " + "; ".join(bad))
    if len(seeds) < min_seeds:
        raise NotEvaluable(f"case {case} has {len(seeds)} seed{'s' * (len(seeds) != 1)}: a t-test over seeds needs "
                           f"at least {min_seeds}")
    return seeds, np.array([getattr(measures[s], name) for s in seeds])


def _single(study: ContractionStudy, case: str, name: str) -> float:
    return float(_values(study, case, name)[1][0])


def _interval(x: np.ndarray) -> tuple[float, float, float]:
    """(mean, 95 % t-interval low, high) of the seeds' values x; the interval is the mean's for one seed."""
    m = float(np.mean(x))
    if x.size < 2:
        return m, m, m
    hw = float(stats.t.ppf(0.5 + LEVEL / 2, x.size - 1) * np.std(x, ddof=1) / math.sqrt(x.size))
    return m, m - hw, m + hw


def _one_sample(finding: str, what: str, x: np.ndarray, reference: float) -> dict:
    """Two-sided one-sample t-test of the seeds' values x against ``reference``: the tests-table row."""
    if np.ptp(x) == 0:
        raise NotEvaluable(f"{what}: the seeds' values are identical, no t statistic")
    t = stats.ttest_1samp(x, reference)
    m, lo, hi = _interval(x)
    return {"finding": finding, "comparison": what, "test": "one-sample t-test, two-sided", "n_seeds": int(x.size),
            "mean": m, "reference": float(reference), "diff": m - reference, "ci_low": lo - reference,
            "ci_high": hi - reference, "t": float(t.statistic), "df": int(x.size - 1), "p_value": float(t.pvalue)}


def _paired(finding: str, what: str, a: np.ndarray, b: np.ndarray) -> dict:
    """Two-sided paired t-test of a − b by seed: the tests-table row (mean difference and its 95 % t-interval)."""
    d = a - b
    if np.ptp(d) == 0:
        raise NotEvaluable(f"{what}: every seed's difference is the same, no t statistic")
    t = stats.ttest_rel(a, b)
    m, lo, hi = _interval(d)
    return {"finding": finding, "comparison": what, "test": "paired t-test by seed, two-sided", "n_seeds": int(d.size),
            "mean": float(np.mean(a)), "reference": float(np.mean(b)), "diff": m, "ci_low": lo, "ci_high": hi,
            "t": float(t.statistic), "df": int(d.size - 1), "p_value": float(t.pvalue)}


def _diff_text(row: dict) -> str:
    return f"{row['diff']:+.3g} [{row['ci_low']:+.3g}, {row['ci_high']:+.3g}]"


def _mean_text(row: dict) -> str:
    """The seeds' mean with its 95 % t-interval, of a one-sample row (its difference's interval, shifted back)."""
    ref = row["reference"]
    return f"{row['mean']:.4f} [{row['ci_low'] + ref:.4f}, {row['ci_high'] + ref:.4f}] ({row['n_seeds']} seeds)"


def _test_text(rows: list[dict], labels: list[str]) -> str:
    return "; ".join(f"{label}t({r['df']}) = {r['t']:.3g}, p = {r['p_value']:.3g}" for label, r in zip(labels, rows))


# -- the measures --------------------------------------------------------------------------------------------------

def lame_exponent(a: float, b: float, G_kPa: float, nu: float, outer: str = "fixed") -> float:
    """n of the Lamé field of a rigid cell (radius a) contracting in the shell a ≤ r ≤ b, its outer surface
    ``outer`` ("fixed" or "free"), fitted as the runs are: at the centres of the fit bins over FIT_RANGE (the
    contraction's size does not enter)."""
    from netfem.theory.lame import moduli, rigid_contraction

    K, mu = moduli(G_kPa, nu)
    edges = fit_edges(a)
    r = np.sqrt(edges[:-1] * edges[1:])
    n, _, _ = decay_exponent(r, rigid_contraction(a, b, SMALL, K, mu, outer).u_r(r), FIT_RANGE[0] * a,
                             FIT_RANGE[1] * a)
    return n


def _c1(study):
    case = _case(study, "linear", SMALL)
    m = study.measures(case)[study.seeds(case)[0]]
    n = _single(study, case, "n")
    spec = study.specs[case]
    bounds = sorted(lame_exponent(m.cell_radius, b, spec.G_m_kPa, spec.nu_m, spec.outer)
                    for b in (m.box_edge, math.sqrt(3) * m.box_edge))
    return Measured({"n": n, "lo": bounds[0], "hi": bounds[1]},
                    f"n_Hookean = {n:.4f} ({case}); Lamé, outer {spec.outer}: n = {bounds[0]:.4f} (b = L) to "
                    f"{bounds[1]:.4f} (b = √3 L), so {bounds[0] - C1_MESH_TOLERANCE:.4f}–"
                    f"{bounds[1] + C1_MESH_TOLERANCE:.4f} with the mesh's 0.02",
                    "— (a deterministic run against a closed form)")


def _c2(study):
    rows, parts = [], []
    for eps in (SMALL, LARGE):
        network, hookean = _case(study, "network", eps), _case(study, "linear", eps)
        _, x = _values(study, network, "n", 2)
        rows.append(_one_sample("C2", f"n_network − n_Hookean at ε_c = {_pct(eps)}", x, _single(study, hookean, "n")))
        r = rows[-1]
        parts.append(f"{_pct(eps)}: n_network = {_mean_text(r)} vs n_Hookean {r['reference']:.4f}, difference "
                     f"{_diff_text(r)}")
    return Measured({"rows": rows}, "; ".join(parts), _test_text(rows, [f"{_pct(e)}: " for e in (SMALL, LARGE)]), rows)


def _c3(study):
    n_nh = _single(study, _case(study, "neohookean", SMALL), "n")
    n_h = _single(study, _case(study, "linear", SMALL), "n")
    text = f"n_NH − n_Hookean = {n_nh - n_h:+.4f} at {_pct(SMALL)} (n_NH = {n_nh:.4f}, n_Hookean = {n_h:.4f})"
    try:
        large = (_single(study, _case(study, "neohookean", LARGE), "n")
                 - _single(study, _case(study, "linear", LARGE), "n"))
        text += f"; {large:+.4f} at {_pct(LARGE)}"
    except NotEvaluable as why:
        text += f"; at {_pct(LARGE)} not measured ({why})"
    return Measured({"diff": n_nh - n_h}, text, "— (deterministic runs)")


def _c4(study):
    case = _case(study, "network", LARGE)
    _, x = _values(study, case, "omega_near", 2)
    row = _one_sample("C4", f"Ω_rr over a ≤ r ≤ 2a − 1/3 at ε_c = {_pct(LARGE)}", x, ISOTROPIC)
    return Measured({"rows": [row]}, f"Ω_rr(a–2a) = {_mean_text(row)}, above 1/3 by {_diff_text(row)}",
                    _test_text([row], [""]), [row])


def _c5(study):
    case = _case(study, "network", LARGE)
    near_seeds, near = _values(study, case, "omega_near", 2)
    far_seeds, far = _values(study, case, "omega_far", 2)
    if near_seeds != far_seeds:
        raise NotEvaluable(f"case {case}: the seeds of the two shells differ ({near_seeds}, {far_seeds})")
    row = _paired("C5", f"Ω_rr(a–2a) − Ω_rr(4a–8a) at ε_c = {_pct(LARGE)}", near, far)
    return Measured({"rows": [row]}, f"Ω_rr(a–2a) = {row['mean']:.4f}, Ω_rr(4a–8a) = {row['reference']:.4f} "
                    f"({row['n_seeds']} seeds), difference {_diff_text(row)}", _test_text([row], [""]), [row])


def _stiffening(study, matrix: str) -> tuple[list[int], np.ndarray]:
    """(seeds, (T(20 %)/0.20) / (T(2 %)/0.02) per seed) of ``matrix``: traction per unit contraction, by seed."""
    small, large = _case(study, matrix, SMALL), _case(study, matrix, LARGE)
    s_small, t_small = _values(study, small, "traction_kPa")
    s_large, t_large = _values(study, large, "traction_kPa")
    seeds = sorted(set(s_small) & set(s_large))
    if not seeds:
        raise NotEvaluable(f"cases {small} and {large} share no seed")
    pick = lambda s, t: np.array([t[s.index(k)] for k in seeds])
    return seeds, (pick(s_large, t_large) / LARGE) / (pick(s_small, t_small) / SMALL)


def _c6(study):
    seeds, ratio = _stiffening(study, "network")
    m, lo, hi = _interval(ratio)
    text = (f"{m:.3f} [{lo:.3f}, {hi:.3f}] ({len(seeds)} seeds)" if len(seeds) > 1
            else f"{m:.3f} (1 seed: no interval)")
    for matrix in ("linear", "neohookean"):
        try:
            text += f"; {matrix}: {float(_stiffening(study, matrix)[1][0]):.3f}"
        except NotEvaluable:
            pass
    try:   # the linearity at small contractions, on the small case's own path
        seeds_small, small = _values(study, _case(study, "network", SMALL), "small_linearity", 1)
        lo_eps, hi_eps = (_pct(e) for e in SMALL_PAIR)
        ms, los, his = _interval(small)
        text += (f"; network between {lo_eps} and {hi_eps} (steps of the {_pct(SMALL)} run): {ms:.3f}"
                 + (f" [{los:.3f}, {his:.3f}]" if len(seeds_small) > 1 else " (1 seed)"))
    except NotEvaluable:
        pass
    return Measured({"mean": m}, "network: " + text, "— (no criterion: mean and 95 % t-interval over seeds)")


def _c7(study):
    case = _case(study, "network", loading="active_cell")
    seeds, x = _values(study, case, "volume_ratio")
    spec = study.specs[case]
    return Measured({"values": x}, f"V/V0 = {', '.join(f'{v:.4f}' for v in x)} (seeds {', '.join(map(str, seeds))}; "
                    f"T_a = {spec.active_stress_kPa:g} kPa)", "— (a band for every seed)")


def _all_hold(rows: list[dict], sign: float) -> bool:
    return all(r["p_value"] < ALPHA and sign * r["diff"] > 0 for r in rows)


FINDINGS = (
    Finding("C1", "The Hookean matrix's far field decays as the linear-elastic solution of its box.",
            "n of the Hookean run at ε_c = 2 % lies between the closed-form fits of the shells inscribed in and "
            "circumscribing the box (b = L and b = √3 L), within 0.02 (mesh).",
            _c1, lambda v: v["lo"] - C1_MESH_TOLERANCE <= v["n"] <= v["hi"] + C1_MESH_TOLERANCE),
    Finding("C2", "The network's displacements decay more slowly than the Hookean matrix's.",
            "n_network < n_Hookean at ε_c = 2 % and at 20 %: one-sample t-test over seeds, p < 0.05.",
            _c2, lambda v: _all_hold(v["rows"], -1.0)),
    Finding("C3", "The Neo-Hookean matrix is linear at the small contraction.",
            "|n_NH − n_Hookean| < 0.05 at ε_c = 2 %; the difference at 20 % reported.",
            _c3, lambda v: abs(v["diff"]) < C3_LINEARITY),
    Finding("C4", "Fibers near a strongly contracting cell align radially.",
            "At ε_c = 20 %, the element-mean Ω_rr over a ≤ r ≤ 2 a exceeds the isotropic 1/3: one-sample t-test "
            "over seeds, p < 0.05.", _c4, lambda v: _all_hold(v["rows"], 1.0)),
    Finding("C5", "The alignment decays away from the cell.",
            "At ε_c = 20 %, Ω_rr over a ≤ r ≤ 2 a exceeds Ω_rr over 4 a ≤ r ≤ 8 a: paired t-test by seed, p < 0.05.",
            _c5, lambda v: _all_hold(v["rows"], 1.0)),
    Finding("C6", "(measured, no criterion) How non-linear the network is in ε_c.",
            "The traction per unit contraction at 20 % over that at 2 %, mean and 95 % t-interval over seeds; 1 is "
            "linear.", _c6, None),
    Finding("C7", "The active network cell at the chosen T_a contracts by about 10 % in volume.",
            "V/V0 at the last step in 0.88–0.92 for every seed.",
            _c7, lambda v: bool(np.all((v["values"] >= C7_BAND[0]) & (v["values"] <= C7_BAND[1])))),
)


def evaluate_findings(study: ContractionStudy) -> list[dict]:
    """One row per finding of :data:`FINDINGS`: id, finding, criterion, value, test, verdict ("reproduced", "not
    reproduced", "measured" or "not evaluable"; its reason in value) and the rows of its tests."""
    rows = []
    for f in FINDINGS:
        try:
            m = f.measure(study)
        except NotEvaluable as why:
            rows.append({"id": f.id, "finding": f.finding, "criterion": f.criterion, "value": str(why), "test": "—",
                         "verdict": "not evaluable", "tests": []})
            continue
        verdict = "measured" if f.rule is None else ("reproduced" if f.rule(m.numbers) else "not reproduced")
        rows.append({"id": f.id, "finding": f.finding, "criterion": f.criterion, "value": m.value, "test": m.test,
                     "verdict": verdict, "tests": m.tests})
    return rows


def findings_markdown(rows: list[dict]) -> str:
    """The findings table in Markdown (docs/contraction-study's columns, with what was measured)."""
    cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")
    lines = ["# The contraction study: findings C1–C7\n",
             "Each finding with its criterion as stated before the runs (docs/contraction-study/README.md), the value "
             "measured here (network: mean over seeds with its 95 % t-interval; continua: their one run) and the "
             "verdict. Tests are two-sided, α = 0.05; the unit of replication is the seed.\n",
             "| # | finding | criterion | measured | test | verdict |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['id']} | {cell(r['finding'])} | {cell(r['criterion'])} | {cell(r['value'])} | {cell(r['test'])} "
              f"| {r['verdict']} |" for r in rows]
    return "\n".join(lines) + "\n"
