"""The claims added for the paper's finer statements (Fig. 4c significance pattern, Fig. 7 significance
pattern, Fig. 8 traction range, Fig. 9 cell shape), on hand-built study datasets.

Expected verdicts follow from the numbers in the datasets: a two-sample t-test of [a, a+d, a+2d] against
[b, b+d, b+2d] has t = (a − b)/(d·sqrt(2/3)) with 4 degrees of freedom (pooled sd = d), so shifts of 10 d
are significant (|t| = 12.2, p = 2.6e-4) and of 0.5 d are not (|t| = 0.61, p = 0.57).
"""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from netfem.analysis.claims import (NOT_REPRODUCED, NOT_RUN, REPRODUCED, _compressible_cell_shape,
                                    _network_nu_significance, _pressure_nu_significance, _pressure_shortens_cell,
                                    _pressure_traction_magnitudes)

D = 0.01   # within-group spread of the three seeds


def _three(x):
    return [x, x + D, x + 2 * D]


def test_t_statistics_quoted_in_the_module_docstring():
    sig = stats.ttest_ind(_three(10 * D), _three(0.0))
    not_sig = stats.ttest_ind(_three(0.5 * D), _three(0.0))
    assert sig.statistic == pytest.approx(10 / np.sqrt(2 / 3)) and sig.pvalue < 1e-3
    assert not_sig.statistic == pytest.approx(0.5 / np.sqrt(2 / 3)) and not_sig.pvalue > 0.5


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

def _rigid_network(shifts):
    cases = {"net_00": dict(cell_model="none", cell_fraction=0.0, nu=_three(0.85))}
    for frac, shift in shifts.items():
        cases[f"net_{frac}"] = dict(cell_model="rigid", cell_fraction=frac / 100, nu=_three(0.85 + shift))
    return _dataset(cases)


def test_network_nu_significant_only_at_15_percent_is_reproduced():
    v = _network_nu_significance(_rigid_network({5: 0.5 * D, 10: 0.5 * D, 15: 10 * D}))
    assert v.verdict == REPRODUCED
    assert "15 %: 0.960 vs 0.860" in v.measured   # means of [0.95, 0.96, 0.97] and [0.85, 0.86, 0.87]


def test_network_nu_significant_below_15_percent_is_not_reproduced():
    # the paper: "only statistically significant for the 15 vol. % cell"
    assert _network_nu_significance(_rigid_network({5: 10 * D, 10: 0.5 * D, 15: 10 * D})).verdict == NOT_REPRODUCED
    # lower than the 0 % case at 5 % (not significantly): "higher at every fraction" fails
    assert _network_nu_significance(_rigid_network({5: -0.5 * D, 10: 0.5 * D, 15: 10 * D})).verdict == NOT_REPRODUCED
    # not significant at 15 %
    assert _network_nu_significance(_rigid_network({5: 0.5 * D, 15: 0.5 * D})).verdict == NOT_REPRODUCED


def test_network_nu_significance_needs_the_15_percent_case():
    assert _network_nu_significance(_rigid_network({5: 0.5 * D, 10: 10 * D})).verdict == NOT_RUN


# ------------------------------------------------------------------ Fig. 7: pressure lowers ν*

def _cells(nu_drop: dict, per_case: dict | None = None):
    """Compressible and incompressible network cells at ratios 10, 1, 0.1; ν* of the incompressible one
    lower by nu_drop[ratio]."""
    per_case = per_case or {}
    cases = {}
    for ratio, drop in nu_drop.items():
        cases[f"comp_{ratio:g}"] = dict(pressure_model="none", stiffness_ratio=ratio, nu=_three(0.85),
                                        **per_case.get(("none", ratio), {}))
        cases[f"inc_{ratio:g}"] = dict(pressure_model="incompressible", stiffness_ratio=ratio,
                                       nu=_three(0.85 - drop), **per_case.get(("incompressible", ratio), {}))
    return cases


def test_pressure_nu_significance_pattern():
    ok = _dataset(_cells({10.0: 10 * D, 1.0: 0.5 * D, 0.1: 10 * D}))
    assert _pressure_nu_significance(ok).verdict == REPRODUCED
    # significant for equal stiffness too (the paper: "not significant at the 95 % level for the equal case")
    assert _pressure_nu_significance(_dataset(_cells({10.0: 10 * D, 1.0: 10 * D, 0.1: 10 * D}))).verdict \
        == NOT_REPRODUCED
    # significant, but ν* *higher* with pressure for the stiffer cell
    assert _pressure_nu_significance(_dataset(_cells({10.0: -10 * D, 1.0: 0.5 * D, 0.1: 10 * D}))).verdict \
        == NOT_REPRODUCED
    # a ratio missing: the pattern cannot be checked
    assert _pressure_nu_significance(_dataset(_cells({10.0: 10 * D, 1.0: 0.5 * D}))).verdict == NOT_RUN


def test_pressure_nu_pairs_cases_of_the_same_mesh():
    from netfem.analysis.claims import _pressure_lowers_nu

    # the fine-mesh compressible refinement case (equal stiffness), listed after the coarse one: ν* 0.75,
    # below the coarse incompressible cell's 0.845 by 9.5 d (significant, and higher *with* pressure).
    # Paired with it, both claims would fail; the coarse pair (0.86 vs 0.855, shift 0.5 d: p = 0.57) holds.
    cases = _cells({10.0: 10 * D, 1.0: 0.5 * D, 0.1: 10 * D})
    cases["comp_1_fine"] = dict(pressure_model="none", stiffness_ratio=1.0, nu=_three(0.75), mesh="fine")
    ds = _dataset(cases)
    v = _pressure_nu_significance(ds)
    assert v.verdict == REPRODUCED and "A_cell/A_matrix = 1: p = 0.573" in v.measured
    assert stats.ttest_ind(_three(0.85), _three(0.85 - 0.5 * D)).pvalue == pytest.approx(0.573, abs=5e-4)
    v = _pressure_lowers_nu(ds)
    assert v.verdict == REPRODUCED and "A_cell/A_matrix = 1: ν* 0.860 → 0.855" in v.measured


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
