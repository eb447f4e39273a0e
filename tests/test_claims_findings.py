"""The rows for the paper's remaining findings (§3.1 leading edge and region above the rigid cell, §3.2 pressure
ahead of the cell, Fig. 8 surface regions, Fig. 9 σ22 sign, the Discussion's ν* across fractions, the K_c sweep
beyond the paper) and the study dataset's cell-surface geometry, on hand-built datasets.

Where the expected value comes from is said at each assertion: a number read off the arrays, a closed form (a
uniform stress on the real cell-surface mesh, the repeated-measures ANOVA of an additive fraction + seed model
with known residuals), or the symmetry of the eighth-sphere cell.
"""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from netfem.analysis import claims
from netfem.analysis.claims import (NOT_REPRODUCED, NOT_RUN, REPRODUCED, Claim, NothingToMeasure, Verdict,
                                    _above_cell_network_lowest, _bulk_modulus_sweep, _cell_sigma22_sign,
                                    _leading_edge_network_largest, _network_nu_similar_across_fractions,
                                    _pressure_lateral_compression, _pressure_raises_matrix_ahead,
                                    _traction_lateral_regions, _traction_regions, evaluate_claims)
from netfem.analysis.claims_cell import (bulk_modulus_series, region_means, region_n1_squared, surface_regions,
                                         transverse_traction)
from netfem.analysis.dataset import cell_quad_geometry

D = 0.01   # seed-to-seed spread (the seed blocks): seeds 1-3 at x + (0, D, 2 D)


def _coords(names, **per_case):
    """Case coordinates: per_case[name] is a list over ``names`` (defaults: a network matrix with a network cell
    on mesh 'm' at 10 %, compressible, no sweep, no Eq. (5) correction)."""
    defaults = dict(matrix="network", cell_model="network", pressure_model="none", mesh="m", sweep="",
                    cell_fraction=0.1, stiffness_ratio=np.nan, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
                    fiber_volume_fraction=0.04, K_cell_kPa=np.nan, eq5_correction=False)
    out = {"case": names}
    for k, d in defaults.items():
        v = per_case.get(k, [d] * len(names))
        out[k] = ("case", np.array(v, dtype=object if isinstance(d, str) else type(d)))
    return out


def _finals(values):
    """(case, seed, step) from the final values (case, seed): step 0 zero, step 1 the value."""
    f = np.asarray(values, dtype=float)
    return np.stack([np.zeros_like(f), f], axis=-1)


# ============================================================== §3.1, Fig. 2: ahead of and above the rigid cell

# elements: the (rigid) cell, two ahead of it (x1 > R, x2² + x3² < R²), one above it (x2 > R, x1² + x3² < R²) and
# a far corner in neither region; cell fraction 0.1: R = (0.6/π)^(1/3) = 0.576
CENTROIDS = np.array([[0.2, 0.2, 0.2], [0.9, 0.1, 0.1], [0.7, 0.2, 0.1], [0.1, 0.9, 0.1], [0.9, 0.9, 0.9]])


def _rigid(values: dict):
    """values: case -> (matrix, σ11 of the two ahead elements, σ11 above, σ11 of the corner) at the final step,
    the same for the three seeds; every case a rigid cell at 10 %."""
    names = list(values)
    n = len(names)
    s11 = np.zeros((n, 3, 2, 5))
    for k, (_, ahead, above, corner) in enumerate(values.values()):
        s11[k, :, 1, :] = [np.nan, *ahead, above, corner]
    coords = _coords(names, matrix=[v[0] for v in values.values()], cell_model=["rigid"] * n)
    coords.update(seed=[1, 2, 3], step=[0, 1])
    return xr.Dataset(
        {"composite_stress_11": (("case", "seed", "step"), _finals(np.ones((n, 3)))),
         "element_stress_11": (("case", "seed", "step", "element"), s11),
         "element_centroid": (("case", "element", "i"), np.broadcast_to(CENTROIDS, (n, 5, 3)).copy()),
         "element_region": (("case", "element"), np.tile([1, 0, 0, 0, 0], (n, 1)).astype(np.int8)),
         "has_run": (("case", "seed"), np.ones((n, 3), dtype=bool))},
        coords=coords)


def test_element_regions_of_the_rigid_dataset():
    R = (6 * 0.1 / np.pi) ** (1 / 3)
    c = CENTROIDS
    assert np.all((c[1:3, 0] > R) & (c[1:3, 1] ** 2 + c[1:3, 2] ** 2 < R ** 2))      # ahead
    assert c[3, 1] > R and c[3, 0] ** 2 + c[3, 2] ** 2 < R ** 2                       # above
    assert not (c[4, 1] ** 2 + c[4, 2] ** 2 < R ** 2 or c[4, 0] ** 2 + c[4, 2] ** 2 < R ** 2)   # neither


def test_leading_edge_stresses_largest_in_the_network():
    # network ahead (6, 2): mean 4, peak 6; linear (3, 2.5): mean 2.75, peak 3; Neo-Hookean (3.2, 2.4): 2.8, 3.2.
    # The corner (±99) must not count.
    ok = {"net": ("network", (6.0, 2.0), 1.0, -99.0), "lin": ("linear", (3.0, 2.5), 1.0, 99.0),
          "nh": ("neohookean", (3.2, 2.4), 1.0, 99.0)}
    v = _leading_edge_network_largest(_rigid(ok))
    assert v.verdict == REPRODUCED
    assert "10 %: network 4 (peak 6) vs linear 2.75 (peak 3) kPa" in v.measured
    assert "10 %: network 4 (peak 6) vs neohookean 2.8 (peak 3.2) kPa" in v.measured
    # the network's region mean higher (2.9 > 2.75) but its peak not (2.9 < 3): "the largest stresses" fail
    flat = {**ok, "net": ("network", (2.9, 2.9), 1.0, -99.0)}
    assert _leading_edge_network_largest(_rigid(flat)).verdict == NOT_REPRODUCED
    # its peak higher (3.5 > 3.2) but its mean lower (2.0 < 2.8) than the Neo-Hookean matrix's
    spike = {**ok, "net": ("network", (3.5, 0.5), 1.0, -99.0)}
    assert _leading_edge_network_largest(_rigid(spike)).verdict == NOT_REPRODUCED
    # no continuum case at the network's fraction: nothing to compare
    assert _leading_edge_network_largest(_rigid({"net": ok["net"]})).verdict == NOT_RUN


def test_region_above_the_cell_lower_in_the_network():
    # README's seed-1 numbers at 10 %: above the cell 0.89 (network) vs 1.05 kPa (linear); Neo-Hookean 1.04
    ok = {"net": ("network", (10.6, 10.6), 0.89, 99.0), "lin": ("linear", (2.4, 2.4), 1.05, -99.0),
          "nh": ("neohookean", (2.4, 2.4), 1.04, -99.0)}
    v = _above_cell_network_lowest(_rigid(ok))
    assert v.verdict == REPRODUCED
    assert v.measured == ("matrix σ11 above the rigid cell at the final step: 10 %: network 0.89 vs linear 1.05 kPa; "
                          "10 %: network 0.89 vs neohookean 1.04 kPa")
    # absolute stresses, not the gradient: a network above both continuum matrices fails although its
    # ahead/above ratio (10.6/1.2 = 8.8) is still far above theirs (2.4/1.05 = 2.3)
    high = {**ok, "net": ("network", (10.6, 10.6), 1.2, 99.0)}
    assert _above_cell_network_lowest(_rigid(high)).verdict == NOT_REPRODUCED
    assert claims._network_stress_gradient(_rigid(high)).verdict == REPRODUCED
    # below the linear matrix only (1.045 < 1.05) but not below the Neo-Hookean one (1.04): both are required
    between = {**ok, "net": ("network", (10.6, 10.6), 1.045, 99.0)}
    assert _above_cell_network_lowest(_rigid(between)).verdict == NOT_REPRODUCED


# ============================================================== Discussion: network ν* across rigid-cell fractions

E = D / 10   # spread of the residuals (fraction × seed) about the additive fraction + seed model
# residuals of fractions 5, 10, 15 % on seeds 1-3: rows and columns sum to 0, rank 1
RESIDUALS = {5: [E, -E, 0.0], 10: [-E, E, 0.0], 15: [0.0, 0.0, 0.0]}


def _rigid_nu(shifts: dict, values: dict | None = None, run: dict | None = None):
    """Network ν* of seeds 1-3 at each rigid-cell fraction f (%): 0.88 + shifts[f] + (0, D, 2D) + RESIDUALS[f]
    (or ``values[f]``), each fraction on its own mesh as in the study; and a 0 % case far below (0.5), which
    the ANOVA must leave out. ``run``: has_run per seed of a fraction (default all)."""
    values = values or {}
    fr = {0: None, **shifts}
    names = [f"net_{f:02d}" for f in fr]
    nu = [[0.5, 0.5 + D, 0.5 + 2 * D] if f == 0 else
          values.get(f, [0.88 + s + b + r for b, r in zip((0.0, D, 2 * D), RESIDUALS.get(f, [0.0] * 3))])
          for f, s in fr.items()]
    coords = _coords(names, cell_model=["none" if f == 0 else "rigid" for f in fr],
                     cell_fraction=[f / 100 for f in fr], mesh=[f"cell{max(f, 5):02d}" for f in fr])
    coords.update(seed=[1, 2, 3], step=[0, 1])
    has_run = np.array([(run or {}).get(f, [True] * 3) for f in fr])
    return xr.Dataset({"composite_poisson_ratio": (("case", "seed", "step"), _finals(nu)),
                       "has_run": (("case", "seed"), has_run)}, coords=coords)


def _one_way_reference(ds_values: dict) -> tuple:
    """scipy's one-way ANOVA of the fractions' runs: the independent reference of the paper's test."""
    return stats.f_oneway(*ds_values.values())


def _values(shifts: dict) -> dict:
    return {f: [0.88 + s + b + r for b, r in zip((0.0, D, 2 * D), RESIDUALS[f])] for f, s in shifts.items()}


def test_network_nu_similar_across_fractions_by_the_papers_one_way_anova():
    # The paper's one-way ANOVA (runs as independent samples) decides; the repeated-measures ANOVA (seeds as
    # blocks: every fraction of a seed draws from one pool) stands beside it.
    # With fraction shifts (0, δ, 0) and seed effects (0, D, 2D): the one-way ANOVA keeps the seed spread D in its
    # error, SSW = 6 D² + 4 E² (df 6), MSW = D² + 2E²/3, SSB = 2δ² (df 2), F = δ²/MSW, p = (1 + F/3)^(−3) (the
    # closed-form F_{2,d2} tail). The repeated-measures ANOVA: SS_error = Σ residual² = 4 E² (df 4), F = δ²/E²;
    # the residuals have rank 1, so Greenhouse–Geisser ε = 1/2 and p = P(F_{1,2} > F) = 1 − √F/√(2 + F).
    #
    # δ = D = 10 E: one-way F = 1/(1 + 2/300) = 0.993, p = 0.424 — similar, by the paper's test: reproduced; the
    # repeated-measures F = 100, p = 0.00985 finds them different: the row says the tests disagree, and the
    # verdict the paired tests would give
    shifts = {5: 0.0, 10: D, 15: 0.0}
    ref = _one_way_reference(_values(shifts))
    assert ref.statistic == pytest.approx(1 / (1 + 2 / 300), rel=1e-9)
    assert ref.pvalue == pytest.approx((1 + ref.statistic / 3) ** -3, rel=1e-9)
    assert stats.f.sf(100, 1, 2) == pytest.approx(1 - 10 / np.sqrt(102), rel=1e-9)
    v = _network_nu_similar_across_fractions(_rigid_nu(shifts))
    assert v.verdict == REPRODUCED
    assert f"F = 0.993 (df 2, 6), p = {ref.pvalue:.3g}, η² = " in v.measured and "one-way ANOVA" in v.measured
    assert "beside it, F = 100 (df 2, 4), Greenhouse–Geisser ε = 0.50, p = 0.00985" in v.measured
    assert "(repeated measures, seeds 1, 2, 3 as blocks, same pool, different meshes, n = 3)" in v.measured
    assert "the tests disagree: the repeated-measures ANOVA finds the differences significant" in v.measured
    assert "would give: not reproduced" in v.measured
    assert "the paper's one-way ANOVA" in v.test
    # group means 0.88 + D + shift (residuals sum to 0 over the seeds); no 0 % group
    assert "step: 5 %: 0.89, 10 %: 0.9, 15 %: 0.89;" in v.measured
    # δ = 5 D: one-way F = 25/(1 + 2/300) = 24.8, p = (1 + F/3)^(−3) = 0.00125: different by the paper's test too
    shifts = {5: 0.0, 10: 5 * D, 15: 0.0}
    ref = _one_way_reference(_values(shifts))
    v = _network_nu_similar_across_fractions(_rigid_nu(shifts))
    assert ref.pvalue < 0.05 and v.verdict == NOT_REPRODUCED and f"p = {ref.pvalue:.3g}" in v.measured
    assert "disagree" not in v.measured
    # one fraction only: nothing to compare
    assert _network_nu_similar_across_fractions(_rigid_nu({10: 0.0})).verdict == NOT_RUN


def test_network_nu_across_fractions_reports_equivalence_intervals():
    # beside the test, each pair's simultaneous 95 % interval of Δν* (Bonferroni on the pooled MSE, the paper's
    # multiple comparisons) against the ±0.05 margin. δ = E/2: |Δ| ≤ E/2 = 5e-4, the half-width t_{1−α/6, 6}
    # √(2 MSW/3) ≈ 3.29 × 0.0082 = 0.027 < 0.05: every interval within the margin.
    v = _network_nu_similar_across_fractions(_rigid_nu({5: 0.0, 10: 0.5 * E, 15: 0.0}))
    assert v.verdict == REPRODUCED
    assert "95 % intervals of Δν* against the equivalence margin ±0.05" in v.measured
    assert v.measured.count(" within") == 3 and "not within" not in v.measured
    msw = D ** 2 + 2 * E ** 2 / 3
    hw = stats.t.ppf(1 - 0.05 / 6, 6) * np.sqrt(2 * msw / 3)
    assert f"5 % − 10 % [{-0.5 * E - hw:.3g}, {-0.5 * E + hw:.3g}] within" in v.measured
    # a spread of 4 D per fraction widens the intervals past the margin: not shown to be equivalent, though the
    # ANOVA still finds no difference (absence of evidence is not evidence of absence)
    wide = {f: [0.88, 0.88 + 4 * D, 0.88 + 8 * D] for f in (5, 10, 15)}
    wide[10] = [x + E for x in wide[10]]
    v = _network_nu_similar_across_fractions(_rigid_nu({5: 0.0, 10: 0.0, 15: 0.0}, values=wide))
    assert v.verdict == REPRODUCED and "not within" in v.measured


def test_network_nu_across_fractions_blocks_are_the_seeds_every_fraction_ran():
    # seed 3 of the 15 % case not run: seeds 1 and 2 are the repeated-measures blocks (two blocks: ε = 1/(k − 1) =
    # 1/2 exactly); the paper's one-way ANOVA takes every run (3 + 3 + 2: df 2, 5)
    v = _network_nu_similar_across_fractions(_rigid_nu({5: 0.0, 10: 0.5 * E, 15: 0.0}, run={15: [True, True, False]}))
    assert "seeds 1, 2 as blocks" in v.measured and "(df 2, 2)" in v.measured and "ε = 0.50" in v.measured
    assert "(df 2, 5)" in v.measured
    # a single common seed: the blocks are not testable, the paper's test still is (and decides)
    v = _network_nu_similar_across_fractions(_rigid_nu({5: 0.0, 10: 0.0, 15: 0.0},
                                                       run={10: [True, True, False], 15: [False, True, True]}))
    assert v.verdict == REPRODUCED and "not testable (needs ≥ 2 seeds run at every fraction, have 1)" in v.measured


def test_network_nu_across_fractions_constant_offsets_untestable_by_blocks_only():
    # every fraction a constant (exact, binary-fraction) offset from the first on every seed: the blocks' SS_error
    # = 0, the repeated-measures F undefined, and the row says so; the paper's one-way ANOVA is defined (within-
    # fraction spread 0.125) and decides: F = SSB/2 / (SSW/6) with SSB = 3 Σ (m_i − 0.75)² = 0.09375, SSW = 6 ×
    # 0.125² = 0.09375: F = 3, p = (1 + 1)^(−3) = 0.125, not significant
    exact = {5: [0.5, 0.75, 0.625], 10: [0.75, 1.0, 0.875], 15: [0.625, 0.875, 0.75]}
    assert stats.f_oneway(*exact.values()).pvalue == pytest.approx(0.125, rel=1e-9)
    v = _network_nu_similar_across_fractions(_rigid_nu({5: 0.0, 10: 0.0, 15: 0.0}, values=exact))
    assert v.verdict == REPRODUCED
    assert v.measured.startswith("network ν* at the final step: 5 %: 0.625, 10 %: 0.875, 15 %: 0.75")
    assert "F = 3 (df 2, 6), p = 0.125" in v.measured
    assert "beside it, not testable (every treatment differs from the first by the same amount" in v.measured


# ============================================================== the study dataset's cell-surface geometry

def test_cell_quad_geometry_of_a_planar_quad():
    # a 2 × 3 rectangle in the plane x3 = 0.5, counter-clockwise seen from +x3: normal +e3, area 6
    X = np.array([[0, 0, 0.5], [2, 0, 0.5], [2, 3, 0.5], [0, 3, 0.5]], dtype=float)
    n, a = cell_quad_geometry(X, np.array([[0, 1, 2, 3]]))
    np.testing.assert_allclose(n, [[0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(a, [6.0], rtol=1e-15)
    n, _ = cell_quad_geometry(X, np.array([[0, 3, 2, 1]]))   # the other node order: the other side
    np.testing.assert_allclose(n, [[0, 0, -1]], atol=1e-15)


@pytest.fixture(scope="module")
def cell_mesh():
    from netfem.mesh.sphere_in_box import build_cell_mesh

    return build_cell_mesh("cell10_test", 0.10, 2, 1, 3)


def test_cell_surface_regions_on_the_mesh(cell_mesh):
    n, area = cell_quad_geometry(cell_mesh.nodes, cell_mesh.cell_surface_quads)
    centres = cell_mesh.nodes[cell_mesh.cell_surface_quads].mean(axis=1)
    assert np.all(np.einsum("qi,qi->q", n, centres) > 0)           # out of the cell (centred at the origin)
    R = (6 * 0.10 / np.pi) ** (1 / 3)
    assert area.sum() == pytest.approx(np.pi * R ** 2 / 2, rel=0.02)  # an eighth of 4πR² (faceted)
    region = surface_regions(n)
    # the eighth sphere is symmetric under permutations of the axes: three regions of equal area, each facing
    # its axis (the mesh's three surface patches)
    assert np.bincount(region).tolist() == [len(area) // 3] * 3
    for k in range(3):
        assert area[region == k].sum() == pytest.approx(area.sum() / 3, rel=1e-9)
        assert np.all(np.abs(n[region == k, k]) >= np.abs(n[region == k]).max(axis=1))
    assert surface_regions(np.array([[np.nan] * 3]))[0] == -1       # padding


def _write_run(path, spec, seed, X, conn, region, gauss, quads=None):
    from netfem.study.output import run_dataset

    n = gauss.shape[0]
    per_step = {"applied_stretch": np.linspace(1.0, 1.1, n), "engineering_strain": np.linspace(0.0, 0.1, n),
                "composite_stress_11": np.linspace(0.0, 1.0, n), "composite_poisson_ratio": np.full(n, 0.8)}
    fields = {"displacement": np.zeros((n, len(X), 3)), "gauss_stress": gauss, "reference_coordinates": X,
              "connectivity": conn, "element_region": region}
    # every variable a network run of its kind holds (netfem.analysis.dataset.RUN_VARIABLES), invented
    extra = {"element_omega": np.full((n, len(conn), 3, 3), 1 / 3)}
    if quads is not None:
        extra.update({"cell_surface_quads": quads, "cell_traction_network": np.ones((n, len(quads))),
                      "cell_traction_pressure": np.zeros((n, len(quads))), "cell_volume_ratio": np.ones(n),
                      "cell_dimension_ratio_1": np.ones(n), "cell_dimension_ratio_3": np.ones(n),
                      "cell_pressure": np.zeros(n), "rve_fiber_stretch": np.ones((1, 2)),
                      "rve_node_position": np.zeros((1, 3, 3)), "rve_fiber_nodes": np.array([[0, 1], [1, 2]]),
                      "rve_snapshot_strain": np.array([0.1]), "rve_snapshot_step": np.array([n - 1])})
    path.parent.mkdir(parents=True, exist_ok=True)
    run_dataset(spec, seed, per_step, {"E_secant_kPa": 10.0, "E_tangent_kPa": 20.0}, fields, {}, extra).to_netcdf(path)


def test_aggregate_adds_sigma22_and_the_quad_geometry(tmp_path):
    from netfem.analysis.dataset import aggregate_runs, run_file
    from netfem.study.cases import case_spec
    from netfem.study.config import validate_config

    config = validate_config({
        "seeds": [1], "loading": {"n_steps": 1}, "resolutions": {"coarse": {"n": 2, "m": 1, "k": 3}},
        "meshes": {"m": {"cell_fraction": 0.1, "resolution": "coarse"}},
        "cases": {"two_quads": {"matrix": "network", "cell": "network", "mesh": "m"},
                  "one_quad": {"matrix": "network", "cell": "network", "mesh": "m"},
                  "rigid": {"matrix": "network", "cell": "rigid", "mesh": "m"}}})
    # one hexahedron: the unit cube; its faces x3 = 1 (normal +e3, area 1) and x1 = 1 (normal +e1) as quads
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    conn = np.array([[0, 1, 2, 3, 4, 5, 6, 7]])
    rng = np.random.default_rng(0)
    gauss = rng.normal(size=(2, 1, 8, 3, 3))
    quads = {"two_quads": np.array([[4, 5, 6, 7], [1, 2, 6, 5]]), "one_quad": np.array([[1, 2, 6, 5]]),
             "rigid": None}
    for case, q in quads.items():
        _write_run(run_file(tmp_path, case, 1), case_spec(config, case), 1, X, conn, np.array([1]), gauss, q)
    ds = aggregate_runs(config, list(quads), tmp_path)
    # element means of the Gauss points' σ22 (and σ11, as before)
    np.testing.assert_array_equal(ds["element_stress_22"].sel(case="one_quad").values[0, :, 0],
                                  gauss[:, 0, :, 1, 1].mean(axis=1))
    np.testing.assert_array_equal(ds["element_stress_11"].sel(case="one_quad").values[0, :, 0],
                                  gauss[:, 0, :, 0, 0].mean(axis=1))
    # normals and areas per case, NaN-padded to the largest cell surface (2 quads); none for the rigid cell
    np.testing.assert_allclose(ds["cell_quad_normal"].sel(case="two_quads").values, [[0, 0, 1], [1, 0, 0]],
                               atol=1e-15)
    np.testing.assert_allclose(ds["cell_quad_area"].sel(case="two_quads").values, [1.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(ds["cell_quad_normal"].sel(case="one_quad").values[0], [1, 0, 0], atol=1e-15)
    assert np.isnan(ds["cell_quad_normal"].sel(case="one_quad").values[1]).all()
    assert np.isnan(ds["cell_quad_area"].sel(case="rigid").values).all()
    assert ds["cell_quad_normal"].dims == ("case", "cell_quad", "i")


# ============================================================== Fig. 8: cell-surface regions

def _surface(cell_mesh, stresses: dict, pressure: dict | None = None, pad: int = 0):
    """Network cells whose surface tractions come from a uniform cell stress: stresses[(pressure model, ratio)]
    is the diagonal (σ11, σ22, σ33), t = n·σ·n on every quad of the real mesh (reference normals), the same for
    the three seeds; pressure[(model, ratio)] = p (traction −p). ``pad`` NaN quads of a larger mesh."""
    n, area = cell_quad_geometry(cell_mesh.nodes, cell_mesh.cell_surface_quads)
    n = np.vstack([n, np.full((pad, 3), np.nan)])
    area = np.concatenate([area, np.full(pad, np.nan)])
    keys = list(stresses)
    names = [f"{m}_{r:g}" for m, r in keys]
    t = np.array([np.einsum("qi,i,qi->q", n, np.asarray(stresses[k], float), n) for k in keys])
    tp = np.array([np.where(np.isfinite(area), -(pressure or {}).get(k, 0.0), np.nan) for k in keys])
    step = lambda a: np.stack([np.zeros_like(a), a], axis=1)[:, None].repeat(3, axis=1)   # (case, seed, step, q)
    coords = _coords(names, pressure_model=[m for m, _ in keys], stiffness_ratio=[r for _, r in keys])
    coords.update(seed=[1, 2, 3], step=[0, 1])
    nc = len(names)
    return xr.Dataset(
        {"cell_traction_network": (("case", "seed", "step", "cell_quad"), step(t)),
         "cell_traction_pressure": (("case", "seed", "step", "cell_quad"), step(tp)),
         "cell_quad_normal": (("case", "cell_quad", "i"), np.broadcast_to(n, (nc,) + n.shape).copy()),
         "cell_quad_area": (("case", "cell_quad"), np.broadcast_to(area, (nc,) + area.shape).copy()),
         "has_run": (("case", "seed"), np.ones((nc, 3), dtype=bool))},
        coords=coords)


def _n1sq(cell_mesh):
    """a = ⟨n1²⟩ over region A; by the axis-permutation symmetry ⟨n2²⟩_B = a and ⟨n1²⟩_B = ⟨n3²⟩_B = (1 − a)/2."""
    n, area = cell_quad_geometry(cell_mesh.nodes, cell_mesh.cell_surface_quads)
    A = surface_regions(n) == 0
    return float(np.sum(area[A] * n[A, 0] ** 2) / np.sum(area[A]))


def test_region_means_of_a_uniaxial_stress(cell_mesh):
    # σ = s e1⊗e1 (the stress-free transverse surfaces of §3.2): A = s a, B = C = s (1 − a)/2
    a = _n1sq(cell_mesh)
    ds = _surface(cell_mesh, {("none", 1.0): (2.0, 0.0, 0.0)}, pad=5)
    m = region_means(ds, "none_1")
    # (the mesh's three patches agree to ~1e-10: gmsh's node coordinates)
    assert m == pytest.approx({"A": 2 * a, "B": 1 - a, "C": 1 - a}, rel=1e-9)
    assert region_n1_squared(ds, "none_1") == pytest.approx({"A": a, "B": (1 - a) / 2, "C": (1 - a) / 2}, rel=1e-9)
    # the raw lateral/A ratio of this stress-free state is (1 − a)/(2a) ≈ 0.19: a raw "|B| < 10 % of A" would
    # call it loaded. Its transverse traction is zero.
    assert 0.15 < (1 - a) / (2 * a) < 0.25
    assert transverse_traction(m, region_n1_squared(ds, "none_1")) == pytest.approx({"B": 0, "C": 0}, abs=1e-9)


def test_region_means_are_area_weighted():
    # two region-A quads (normal e1) of areas 1 and 3 with tractions 1 and 2: (1 + 6)/4 = 1.75 (unweighted 1.5);
    # one quad each for B (e2) and C (e3)
    n = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    t = np.array([1.0, 2.0, 0.5, -0.5])
    ds = xr.Dataset({"cell_traction_network": (("case", "seed", "step", "cell_quad"), t[None, None, None]),
                     "cell_quad_normal": (("case", "cell_quad", "i"), n[None]),
                     "cell_quad_area": (("case", "cell_quad"), np.array([[1.0, 3.0, 1.0, 1.0]])),
                     "has_run": (("case", "seed"), np.array([[True]]))}, coords={"case": ["c"]})
    assert region_means(ds, "c") == {"A": 1.75, "B": 0.5, "C": -0.5}


def test_traction_regions_large_on_a_small_on_b_and_c(cell_mesh):
    a = _n1sq(cell_mesh)
    # uniaxial 1 kPa: A = a, B = C = (1 − a)/2 < A for every ratio
    ds = _surface(cell_mesh, {("none", r): (1.0, 0.0, 0.0) for r in (10.0, 1.0, 0.1)})
    v = _traction_regions(ds)
    assert v.verdict == REPRODUCED
    assert f"A_cell/A_matrix = 1: A {a:.3g}, B {(1 - a) / 2:.3g}, C {(1 - a) / 2:.3g} kPa" in v.measured
    # a cell pulled harder in 2 than in 1 (σ = diag(0.2, 1, 0)): B = 0.2 (1 − a)/2 + a > A = 0.2 a + (1 − a)/2
    bad = _surface(cell_mesh, {("none", 10.0): (0.2, 1.0, 0.0), ("none", 1.0): (1.0, 0.0, 0.0)})
    assert _traction_regions(bad).verdict == NOT_REPRODUCED
    # without the quad geometry in the dataset
    assert _traction_regions(ds.drop_vars("cell_quad_normal")).verdict == NOT_RUN


def test_traction_lateral_regions_stress_free_or_net_tensile(cell_mesh):
    # σ = diag(s, τ, τ): region means A = s a + τ (1 − a), B = C = s b + τ (1 − b) with b = (1 − a)/2, so the
    # transverse traction B − A b/a = τ [(1 − b) − (1 − a) b/a]: zero for τ = 0, ≈ 0.81 τ on this mesh. The region
    # means decide (every Fig. 8 finding is judged by them); the transverse traction stands beside.
    a = _n1sq(cell_mesh)
    b = (1 - a) / 2
    transverse = lambda tau: tau * ((1 - b) - (1 - a) * b / a)
    A = lambda s, tau: s * a + tau * (1 - a)
    B = lambda s, tau: s * b + tau * (1 - b)
    assert transverse(1.0) == pytest.approx(0.81, abs=0.01)
    # equal stiffness pushed in just enough that its lateral region means vanish: τ = −b/(1 − b)
    tau0 = -b / (1 - b)
    paper = {("none", 10.0): (2.0, 0.5, 0.5),   # stiffer cell: τ = 0.5
             ("none", 1.0): (1.0, tau0, tau0),  # equal: B = C = 0 by region means
             ("none", 0.1): (1.0, 0.3, 0.3)}    # stiffer matrix: τ = 0.3
    assert B(2.0, 0.5) > 0.1 * A(2.0, 0.5) and B(1.0, 0.3) > 0.1 * A(1.0, 0.3)
    v = _traction_lateral_regions(_surface(cell_mesh, paper))
    assert v.verdict == REPRODUCED
    assert f"A_cell/A_matrix = 0.1: A {A(1.0, 0.3):.3g}, B {B(1.0, 0.3):.3g} (transverse " \
           f"{transverse(0.3):.3g})" in v.measured
    # by the transverse traction the equal cell is pushed in (0.81 τ0 ≈ −0.13 beyond −10 % of A): the verdict
    # flips between the measures, and the row says so and where
    assert abs(transverse(tau0)) > 0.1 * A(1.0, tau0)
    assert "By the transverse traction instead: not reproduced — the verdict flips between the measures (the " \
           "stiffness ratios judged differently by the two measures: 1)" in v.measured
    # equal stiffness under a uniaxial stress: the raw B/A ≈ 0.19 is beyond the band by region means (not
    # reproduced), while its transverse traction is 0 (stress-free by that measure): the other flip
    uni = {**paper, ("none", 1.0): (1.0, 0.0, 0.0)}
    v = _traction_lateral_regions(_surface(cell_mesh, uni))
    assert v.verdict == NOT_REPRODUCED and f"A_cell/A_matrix = 1: A {a:.3g}, B {b:.3g} (transverse " in v.measured
    assert "By the transverse traction instead: reproduced" in v.measured
    # the stiffer cell pushed in (τ = −0.3): B = 2b − 0.3 (1 − b) < 10 % of A, not net tensile by either measure
    v = _traction_lateral_regions(_surface(cell_mesh, {**paper, ("none", 10.0): (2.0, -0.3, -0.3)}))
    assert v.verdict == NOT_REPRODUCED
    assert "our threshold, the paper gives none" in v.test


def test_pressure_puts_lateral_regions_under_compression(cell_mesh):
    a = _n1sq(cell_mesh)
    b = (1 - a) / 2
    # compressible: uniaxial 1 kPa (B = C = b ≈ 0.14); incompressible: network diag(2, 0.2, 0.2) and p, so the
    # lateral regions carry 2 b + 0.2 (1 − b) − p: negative for p ≥ 0.5, most negative for the largest p
    comp = {("none", r): (1.0, 0.0, 0.0) for r in (10.0, 1.0, 0.1)}
    inc = {("incompressible", r): (2.0, 0.2, 0.2) for r in (10.0, 1.0, 0.1)}
    p = {("incompressible", 10.0): 0.6, ("incompressible", 1.0): 0.7, ("incompressible", 0.1): 1.0}
    v = _pressure_lateral_compression(_surface(cell_mesh, {**comp, **inc}, p))
    lat = 2 * b + 0.2 * (1 - b) - 1.0
    assert v.verdict == REPRODUCED
    assert f"A_cell/A_matrix = 0.1: B {b:.3g} → {lat:.3g}" in v.measured
    assert "most compressive (B + C)/2 with pressure: A_cell/A_matrix = 0.1" in v.measured
    # the stiffer cell with the largest pressure: not "especially in the 10× stiffer matrix case"
    p2 = {**p, ("incompressible", 10.0): 1.2}
    assert _pressure_lateral_compression(_surface(cell_mesh, {**comp, **inc}, p2)).verdict == NOT_REPRODUCED
    # a pressure too small to put B and C under compression (0.3 < 2 b + 0.2 (1 − b) ≈ 0.45)
    p3 = {**p, ("incompressible", 1.0): 0.3}
    assert 2 * b + 0.2 * (1 - b) - 0.3 > 0
    assert _pressure_lateral_compression(_surface(cell_mesh, {**comp, **inc}, p3)).verdict == NOT_REPRODUCED


# ============================================================== Fig. 9: σ22 of the compressible cell

def _sigma22(values: dict):
    """values: stiffness ratio -> final σ22 of the two cell elements (a third element is matrix, at 99)."""
    names = [f"comp_{r:g}" for r in values]
    s22 = np.zeros((len(names), 3, 2, 3))
    for k, cell in enumerate(values.values()):
        s22[k, :, 1, :] = [*cell, 99.0]
    coords = _coords(names, stiffness_ratio=list(values))
    coords.update(seed=[1, 2, 3], step=[0, 1])
    return xr.Dataset({"element_stress_22": (("case", "seed", "step", "element"), s22),
                       "element_region": (("case", "element"), np.tile([1, 1, 0], (len(names), 1)).astype(np.int8)),
                       "has_run": (("case", "seed"), np.ones((len(names), 3), dtype=bool))}, coords=coords)


def test_cell_sigma22_sign_follows_section_3_2():
    # stiffer cell pushed in: mean of (−0.3, −0.1) = −0.2; stiffer matrix pulled out: (0.1, 0.3) -> 0.2;
    # equal stiffness (−5, −5: strongly compressed) is not judged: §3.2 gives no sign for it
    v = _cell_sigma22_sign(_sigma22({10.0: (-0.3, -0.1), 1.0: (-5.0, -5.0), 0.1: (0.1, 0.3)}))
    assert v.verdict == REPRODUCED
    assert v.measured == ("compressible cell, cell-element mean σ22 at the final step: A_cell/A_matrix = 0.1: 0.2 kPa; "
                          "A_cell/A_matrix = 10: -0.2 kPa")
    assert "not the abstract" in v.test
    # the stiffer cell pulled out as well (the abstract's "negligible compression" would allow it; §3.2 does not)
    assert _cell_sigma22_sign(_sigma22({10.0: (0.1, 0.1), 0.1: (0.1, 0.3)})).verdict == NOT_REPRODUCED
    assert _cell_sigma22_sign(_sigma22({10.0: (-0.3, -0.1), 0.1: (-0.1, 0.0)})).verdict == NOT_REPRODUCED
    assert _cell_sigma22_sign(_sigma22({1.0: (0.0, 0.0)})).verdict == NOT_RUN


# ============================================================== §3.2: pressure and the matrix ahead of the cell

def _ahead(values: dict):
    """values: (pressure model, ratio) -> final matrix σ11 ahead of the cell (elements: cell, ahead, above)."""
    keys = list(values)
    names = [f"{m}_{r:g}" for m, r in keys]
    s11 = np.zeros((len(names), 3, 2, 3))
    for k, ahead in enumerate(values.values()):
        s11[k, :, 1, :] = [5.0, ahead, 1.0]
    coords = _coords(names, pressure_model=[m for m, _ in keys], stiffness_ratio=[r for _, r in keys])
    coords.update(seed=[1, 2, 3], step=[0, 1])
    n = len(names)
    return xr.Dataset({"element_stress_11": (("case", "seed", "step", "element"), s11),
                       "element_centroid": (("case", "element", "i"),
                                            np.broadcast_to(CENTROIDS[[0, 1, 3]], (n, 3, 3)).copy()),
                       "element_region": (("case", "element"), np.tile([1, 0, 0], (n, 1)).astype(np.int8)),
                       "has_run": (("case", "seed"), np.ones((n, 3), dtype=bool))}, coords=coords)


def test_pressure_raises_matrix_ahead_for_all_three_ratios():
    # the full study's compressible → incompressible numbers for the unequal ratios (2.29 → 3.3, 4.34 → 5.03 kPa)
    ok = {("none", 10.0): 2.29, ("incompressible", 10.0): 3.3, ("none", 1.0): 1.0, ("incompressible", 1.0): 1.2,
          ("none", 0.1): 4.34, ("incompressible", 0.1): 5.03}
    v = _pressure_raises_matrix_ahead(_ahead(ok))
    assert v.verdict == REPRODUCED
    assert v.measured == ("matrix σ11 ahead of the cell at the final step, compressible → incompressible: "
                          "A_cell/A_matrix = 0.1: 4.34 → 5.03 kPa; A_cell/A_matrix = 1: 1 → 1.2 kPa; "
                          "A_cell/A_matrix = 10: 2.29 → 3.3 kPa")
    # equal stiffness, which the ahead-vs-above row leaves out, with a lower stress under pressure
    assert _pressure_raises_matrix_ahead(_ahead({**ok, ("incompressible", 1.0): 0.9})).verdict == NOT_REPRODUCED
    # "in all cases": without the equal pair there is no verdict
    two = {k: v for k, v in ok.items() if k[1] != 1.0}
    assert _pressure_raises_matrix_ahead(_ahead(two)).verdict == NOT_RUN


# ============================================================== beyond the paper: the K_c sweep

K0, DV, P_INC = 10.0, 0.04, 0.4   # cell volumetric stiffness scale (kPa), compressible volume loss, k0 δ

def _bulk_state(K):
    """A bulk-modulus cell as a volumetric spring k0 in series with K_c: V/V0 = 1 − δ/(1 + K/k0),
    p = −K (V/V0 − 1) = K δ/(1 + K/k0) (rising to k0 δ); ν* and σ11 move by the fraction w = (K/k0)/(1 + K/k0)
    from the compressible (w = 0) to the incompressible (w = 1) values."""
    w = 1.0 if K == np.inf else (K / K0) / (1 + K / K0)
    return {"composite_poisson_ratio": 0.86 - 0.045 * w, "composite_stress_11": 0.90 + 0.12 * w,
            "cell_volume_ratio": 1 - DV * (1 - w), "cell_pressure": P_INC * w}


def _sweep(extra: dict | None = None, override: dict | None = None, seeds_run: dict | None = None):
    """The equal-stiffness limits, the paper's K_c = 1 case, a sweep 'cell_bulk_modulus' at 0.1, 10, 100, 1000 kPa
    (one of them repeating K_c = 1 with other numbers, which must lose to the paper's), and distractors: a
    stiffer cell's bulk case and an Eq. (5)-corrected bulk case (coordinates differ)."""
    cases = {"cell_equal_compressible": dict(pressure_model="none", K=0.0),
             "cell_equal_incompressible": dict(pressure_model="incompressible", K=np.inf),
             "cell_equal_bulk": dict(pressure_model="bulk", K=1.0),
             "cell_stiffer_cell_bulk": dict(pressure_model="bulk", K=5.0, A_cell_nN=3400.0, stiffness_ratio=10.0),
             "cell_equal_bulk_eq5": dict(pressure_model="bulk", K=50.0, eq5_correction=True)}
    for i, K in enumerate((0.1, 10.0, 100.0, 1000.0, 1.0)):
        cases[f"cell_bulk_modulus_{i:03d}"] = dict(pressure_model="bulk", K=K, sweep="cell_bulk_modulus")
    cases.update(extra or {})
    names = list(cases)
    finals = {v: [] for v in _bulk_state(0.0)}
    for c in names:
        state = _bulk_state(cases[c]["K"])
        if c == "cell_bulk_modulus_004":          # the sweep's repeat of K_c = 1: numbers that break monotonicity
            state = {k: 99.0 for k in state}
        state.update((override or {}).get(c, {}))
        for v in finals:
            finals[v].append([state[v]] * 3)
    run = np.array([(seeds_run or {}).get(c, [True, True, True]) for c in names])
    coords = _coords(names, pressure_model=[cases[c]["pressure_model"] for c in names],
                     stiffness_ratio=[cases[c].get("stiffness_ratio", 1.0) for c in names],
                     A_cell_nN=[cases[c].get("A_cell_nN", 340.0) for c in names],
                     K_cell_kPa=[cases[c]["K"] if cases[c]["pressure_model"] == "bulk" else np.nan for c in names],
                     sweep=[cases[c].get("sweep", "") for c in names],
                     eq5_correction=[cases[c].get("eq5_correction", False) for c in names])
    coords.update(seed=[1, 2, 3], step=[0, 1])
    data = {v: (("case", "seed", "step"), _finals(x)) for v, x in finals.items()}
    data["has_run"] = (("case", "seed"), run)
    return xr.Dataset(data, coords=coords)


def test_bulk_series_is_found_by_coordinates_on_the_full_study():
    s = bulk_modulus_series(_sweep())
    assert s.compressible == "cell_equal_compressible" and s.incompressible == "cell_equal_incompressible"
    # the stiffer cell's and the Eq. (5) case are left out; K_c = 1 is the paper's case, not the sweep's repeat
    assert s.bulk == ((0.1, "cell_bulk_modulus_000"), (1.0, "cell_equal_bulk"), (10.0, "cell_bulk_modulus_001"),
                      (100.0, "cell_bulk_modulus_002"), (1000.0, "cell_bulk_modulus_003"))


def test_bulk_modulus_sweep_monotone_between_the_limits():
    v = _bulk_modulus_sweep(_sweep())
    assert v.verdict == REPRODUCED
    assert v.measured.startswith("K_c = 0.1, 1, 10, 100, 1000 kPa (seeds 1, 2, 3), compressible | K_c ascending | "
                                 "incompressible at the final step: ")
    # p = K δ/(1 + K/k0): 0.1 · 0.04/1.01 = 0.00396 at 0.1 kPa, 0.4 · 100/101 = 0.396 at 1000 kPa
    assert "p: 0 | 0.00396, 0.03636, 0.2, 0.3636, 0.396 | 0.4 kPa (monotone)" in v.measured
    assert v.measured.endswith("monotone: ν*, σ11, V/V0, p")
    # σ11 of the K_c = 100 kPa cell beyond the incompressible limit (1.03 > 1.02): not between the limits
    bad = _sweep(override={"cell_bulk_modulus_002": {"composite_stress_11": 1.03}})
    v = _bulk_modulus_sweep(bad)
    assert v.verdict == NOT_REPRODUCED and "kPa (not monotone)" in v.measured
    assert v.measured.endswith("monotone: ν*, V/V0, p")
    # V/V0 falling between 1 and 10 kPa (0.9 below the compressible 0.96): not monotone
    assert _bulk_modulus_sweep(_sweep(override={"cell_bulk_modulus_001": {"cell_volume_ratio": 0.9}})).verdict \
        == NOT_REPRODUCED


def test_bulk_modulus_sweep_uses_seeds_every_case_ran():
    # seed 3 of the 10 kPa cell not run: seeds 1, 2 only (its value there would not enter anyway)
    v = _bulk_modulus_sweep(_sweep(seeds_run={"cell_bulk_modulus_001": [True, True, False]}))
    assert v.verdict == REPRODUCED and "(seeds 1, 2)" in v.measured
    with pytest.raises(NothingToMeasure):
        _bulk_modulus_sweep(_sweep(seeds_run={"cell_bulk_modulus_001": [False, False, True],
                                              "cell_equal_bulk": [True, True, False]}))


def test_bulk_modulus_sweep_needs_the_sweep_cases():
    from netfem.analysis.dataset import paper_cases

    # paper_cases drops the sweep: one K_c (the paper's 1 kPa) is no sweep
    assert _bulk_modulus_sweep(paper_cases(_sweep())).verdict == NOT_RUN


def test_evaluate_claims_gives_the_full_study_only_to_full_study_claims(monkeypatch):
    seen = {}

    def recorder(key):
        def check(ds):
            seen[key] = sorted(str(c) for c in ds["case"].values)
            return Verdict(REPRODUCED, "", "")
        return check

    monkeypatch.setattr(claims, "CLAIMS", [Claim("paper", "3.2", "s", "p", recorder("paper")),
                                           Claim("full", "4", "s", "p", recorder("full"), full_study=True)])
    ds = _sweep()
    rows = evaluate_claims(ds)
    assert [r["key"] for r in rows] == ["paper", "full"]
    assert "cell_bulk_modulus_000" in seen["full"] and "cell_equal_bulk_eq5" in seen["full"]
    assert not any(c.startswith("cell_bulk_modulus") or c.endswith("_eq5") for c in seen["paper"])


def test_the_new_rows_are_claims_in_the_papers_order():
    keys = [c.key for c in claims.CLAIMS]
    for key in ("leading_edge_network", "above_cell_network", "network_nu_fraction", "traction_regions",
                "traction_lateral", "cell_sigma22", "pressure_matrix_ahead", "bulk_modulus_sweep",
                "pressure_lateral_compression"):
        assert keys.count(key) == 1, key
    # §3.1's Fig. 2 paragraph: leading edge, then the region above, then the gradient
    assert keys.index("leading_edge_network") < keys.index("above_cell_network") < keys.index("network_stress_gradient")
    assert keys.index("pressure_cell_stress") < keys.index("pressure_matrix_ahead") < keys.index("traction_regions")
    assert keys.index("bulk_between") < keys.index("bulk_modulus_sweep") == len(keys) - 1
    assert [c.key for c in claims.CLAIMS if c.full_study] == ["bulk_modulus_sweep"]
    # every statement once (the workflow test finds each row by its statement)
    statements = [c.statement for c in claims.CLAIMS]
    assert not any(a != b and a in b for a in statements for b in statements)
