"""Figures drawn from a small hand-made study dataset: what each draws (points, lines, limits, labels),
not its pixels. The dataset has the coordinates and variables of ``results/study.nc`` that these figures
read (``netfem.analysis.dataset``), with made-up values."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from matplotlib.container import ErrorbarContainer

from netfem.analysis.figures import (fig3_stress_strain, fig4_moduli, fig7_poisson, fig9_cell_shape,
                                     fig_bulk_modulus_sweep, fig_sweeps)
from netfem.analysis.figures._data import cell_surface_regions, quad_normals
from netfem.analysis.figures.fig2_stress_maps import outline_segments, scale_limits
from netfem.analysis.figures.fig8_traction import region_borders, traction_norm
from netfem.analysis.statistics import mean_ci

SEEDS = [1, 2, 3]
N_STEPS = 4
SWEEP_K = [0.1, 10.0, 100.0, 1000.0]

# name: coordinates (defaults below); the K_c sweep of the equal-stiffness cell and cases that must stay out of it
CASES = {
    "rigid_linear_00": {"matrix": "linear", "cell_model": "none", "mesh": "", "cell_fraction": 0.0},
    "rigid_linear_10": {"matrix": "linear", "cell_model": "rigid"},
    "rigid_network_00": {"cell_model": "none", "mesh": "cell05", "cell_fraction": 0.0},
    "rigid_network_10": {"cell_model": "rigid"},
    "cell_equal_compressible": {"cell_model": "network", "pressure_model": "none"},
    "cell_equal_incompressible": {"cell_model": "network", "pressure_model": "incompressible"},
    "cell_equal_bulk": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 1.0},
    **{f"cell_bulk_modulus_{i:03d}": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": k,
                                      "sweep": "cell_bulk_modulus"} for i, k in enumerate(SWEEP_K)},
    # a sweep case repeating the paper's K_c = 1: the paper's case stays
    "cell_bulk_modulus_dup": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 1.0,
                              "sweep": "cell_bulk_modulus"},
    # not in the series: another mesh, another B, the Eq. (5) correction, another stiffness ratio
    "cell_equal_bulk_fine": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 3.0,
                             "mesh": "cell10_fine"},
    "cell_equal_bulk_B5": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 5.0, "B": 5.0,
                           "sweep": "B"},
    "cell_equal_bulk_eq5": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 7.0,
                            "eq5_correction": True},
    "cell_stiffer_cell_bulk": {"cell_model": "network", "pressure_model": "bulk", "K_cell_kPa": 1.0,
                               "A_cell_nN": 3400.0},
}
DEFAULTS = {"matrix": "network", "pressure_model": "none", "mesh": "cell10", "sweep": "", "eq5_correction": False,
            "cell_fraction": 0.1, "A_matrix_nN": 340.0, "A_cell_nN": 340.0, "B": 2.5,
            "fiber_volume_fraction": 0.04, "K_cell_kPa": np.nan}


def _coords() -> dict[str, list]:
    rows = [{**DEFAULTS, **spec} for spec in CASES.values()]
    out = {k: [r[k] for r in rows] for k in DEFAULTS}
    out["cell_model"] = [r["cell_model"] for r in rows]
    continuum = [r["matrix"] != "network" for r in rows]
    for k in ("A_matrix_nN", "A_cell_nN", "B", "fiber_volume_fraction"):
        out[k] = [np.nan if c else v for c, v in zip(continuum, out[k])]
    out["stiffness_ratio"] = [r["A_cell_nN"] / r["A_matrix_nN"] if r["cell_model"] == "network" else np.nan
                              for r in rows]
    return out


def study(seed: int = 0) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    names = list(CASES)
    coords = _coords()
    n_case, n_seed = len(names), len(SEEDS)
    strain = np.linspace(0.0, 0.1, N_STEPS + 1)
    has_run = np.ones((n_case, n_seed), dtype=bool)
    for i, name in enumerate(names):
        if CASES[name].get("matrix") == "linear":
            has_run[i, 1:] = False              # continuum: deterministic, first seed only
    has_run[names.index("cell_bulk_modulus_002"), 2] = False    # K_c = 100: two seeds only
    K = np.array(coords["K_cell_kPa"], dtype=float)
    pressure = np.array(coords["pressure_model"], dtype=object)
    # final-step values rising with K_c from the compressible to the incompressible level, + seed noise
    w = np.where(pressure == "incompressible", 1.0, np.where(pressure == "bulk", K / (K + 10.0), 0.0))
    w = np.nan_to_num(w)
    base = {"composite_poisson_ratio": (0.86, -0.05, 0.005), "composite_stress_11": (0.90, 0.12, 0.04),
            "cell_volume_ratio": (0.97, 0.03, 0.002), "cell_pressure": (0.0, 0.03, 0.002),
            "cell_dimension_ratio_1": (1.0, -0.002, 0.001), "cell_dimension_ratio_3": (1.0, 0.04, 0.002)}
    data = {}
    for var, (a, b, sd) in base.items():
        final = a + b * w[:, None] + sd * rng.standard_normal((n_case, n_seed))
        if var == "cell_pressure":
            final = np.where(pressure[:, None] == "none", 0.0, final)
        curve = 1.0 + (final[..., None] - 1.0) * (strain / strain[-1]) if var.startswith("cell_dim") or \
            var == "cell_volume_ratio" else final[..., None] * (strain / strain[-1])
        data[var] = (("case", "seed", "step"), np.where(has_run[..., None], curve, np.nan))
    nu = np.array(coords["matrix"], dtype=object)
    data["composite_poisson_ratio"][1][nu == "linear"] = np.where(
        has_run[nu == "linear"][..., None], 0.3 - 0.01 * np.array(coords["cell_fraction"])[nu == "linear", None, None]
        * strain / strain[-1], np.nan)
    data["engineering_strain"] = (("case", "seed", "step"), np.broadcast_to(strain, (n_case, n_seed, N_STEPS + 1)))
    data["E_secant_kPa"] = (("case", "seed"), np.where(has_run, 10.0 + rng.standard_normal((n_case, n_seed)), np.nan))
    data["has_run"] = (("case", "seed"), has_run)
    ds = xr.Dataset(data, coords={"case": names, "seed": SEEDS, "step": np.arange(N_STEPS + 1),
                                  **{k: ("case", np.array(v, dtype=object if isinstance(v[0], str) else None))
                                     for k, v in coords.items()}})
    return ds


# ----------------------------------------------------------------------------- fig_bulk_modulus_sweep

def test_bulk_series_found_by_coordinates():
    series, limits = fig_bulk_modulus_sweep.bulk_series(study())
    assert [k for k, _ in series] == [0.1, 1.0, 10.0, 100.0, 1000.0]
    assert dict(series)[1.0] == "cell_equal_bulk"          # the paper's case, not the sweep's repeat
    assert limits == {"none": "cell_equal_compressible", "incompressible": "cell_equal_incompressible"}


def test_bulk_modulus_sweep_draws_points_seeds_and_limits():
    ds = study()
    fig = fig_bulk_modulus_sweep.plot(ds)
    assert fig is not None
    axes = fig.axes
    assert len(axes) == 4
    series, limits = fig_bulk_modulus_sweep.bulk_series(ds)
    K = [k for k, _ in series]
    n_seeds = [int(ds["has_run"].sel(case=c).sum()) for _, c in series]
    assert n_seeds == [3, 3, 3, 2, 3]
    for ax, (var, _) in zip(axes, fig_bulk_modulus_sweep.PANELS):
        assert ax.get_xscale() == "log"
        (bars,) = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
        x, y = bars.lines[0].get_data()
        np.testing.assert_allclose(x, K)
        expected = [mean_ci(ds[var].sel(case=c).isel(step=-1).values[ds["has_run"].sel(case=c).values]).mean
                    for _, c in series]
        np.testing.assert_allclose(y, expected)
        # the seeds: one hollow dot per run, beside its K_c
        dots = [ln for ln in ax.lines if ln.get_linestyle() == "None" and ln.get_marker() == "o"
                and ln.get_markerfacecolor() == "none"]
        assert sorted(len(d.get_xdata()) for d in dots) == sorted(n_seeds)
        # the two limits: horizontal lines at their means, with a CI band where the seeds differ
        flat = [ln for ln in ax.lines if len(set(ln.get_ydata())) == 1 and ln.get_linestyle() in ("-", "--")
                and ln.get_xdata()[0] == 0 and ln.get_xdata()[-1] == 1]
        assert len(flat) == 2
        means = sorted(float(np.mean(ds[var].sel(case=c).isel(step=-1).values)) for c in limits.values())
        np.testing.assert_allclose(sorted(ln.get_ydata()[0] for ln in flat), means)
        bands = [p for p in ax.patches if p.get_alpha() is not None]
        assert len(bands) == (1 if var == "cell_pressure" else 2)   # the compressible cell's p is 0 in every seed


def test_bulk_modulus_sweep_needs_two_moduli():
    ds = study()
    sweep = [str(c) for c in ds["case"].values if ds["sweep"].sel(case=c).item() == "cell_bulk_modulus"]
    assert fig_bulk_modulus_sweep.plot(ds.drop_sel(case=sweep)) is None
    fig = fig_bulk_modulus_sweep.plot(ds.drop_sel(case=sweep[1:]))
    assert fig is not None


def test_bulk_modulus_sweep_without_limits_draws_the_points():
    ds = study().drop_sel(case=["cell_equal_incompressible"])
    fig = fig_bulk_modulus_sweep.plot(ds)
    flat = [ln for ln in fig.axes[0].lines if len(set(ln.get_ydata())) == 1 and ln.get_xdata()[0] == 0]
    assert len(flat) == 1


# ----------------------------------------------------------------------------- Figs. 4, 7, 9

def test_fig4c_every_curve_normalised_by_its_own_0_percent_case():
    fig = fig4_moduli.plot(study())
    ax_c = fig.axes[2]
    curves = [c for c in ax_c.containers if isinstance(c, ErrorbarContainer)]
    assert len(curves) == 2                       # linear and network matrices
    for c in curves:
        x, y = c.lines[0].get_data()
        assert y[np.argmin(x)] == pytest.approx(1.0)
    assert "0 %" in ax_c.get_ylabel()


def test_fig7_axis_spans_the_data_not_zero():
    ds = study()
    fig = fig7_poisson.plot(ds)
    lo, hi = fig.axes[0].get_ylim()
    values = ds["composite_poisson_ratio"].isel(step=-1).sel(
        case=["cell_equal_compressible", "cell_equal_incompressible", "cell_equal_bulk"]).values
    assert lo > 0.5 and lo < np.nanmin(values) and hi > np.nanmax(values)


# Seeds 1-3 of a comparison built as pairs (D = 0.01, E = D/10; hand computations as in test_claims_details):
# PAIRED − BASE = D + E (1, −1, 0): paired t = 10√3 on 2 df, p = 1 − 10√3/√302 = 0.0033; the unpaired t-test of the
# same runs p = 0.278 (pooled sd 0.977 D keeps the seed spread D). REVERSED − BASE = 3D + (2D, 0, −2D): paired
# t = √3·3D/(2D) = 2.60, p = 0.122; unpaired t = 3D/(D√(2/3)) = 3.67 on 4 df, p = 0.0213.
BASE = [0.85, 0.86, 0.87]
PAIRED = [0.861, 0.869, 0.88]
REVERSED = [0.90, 0.89, 0.88]


def _with_final(ds, values: dict, var="composite_poisson_ratio"):
    ds = ds.copy(deep=True)
    for case, v in values.items():
        ds[var].loc[dict(case=case, step=N_STEPS)] = v
    return ds


def _stars(ax, mark="*"):
    return [t for t in ax.texts if t.get_text().startswith(mark)]


def test_fig4_stars_follow_the_papers_unpaired_test():
    from scipy import stats

    assert stats.ttest_rel(PAIRED, BASE).pvalue == pytest.approx(0.0033, abs=5e-5)
    assert stats.ttest_ind(PAIRED, BASE).pvalue == pytest.approx(0.278, abs=5e-4)
    assert stats.ttest_rel(REVERSED, BASE).pvalue == pytest.approx(0.122, abs=5e-4)
    assert stats.ttest_ind(REVERSED, BASE).pvalue == pytest.approx(0.0213, abs=5e-5)
    # the network's 10 % ν* significantly above its 0 % case by the paper's unpaired test only: starred in (b), (c)
    fig = fig4_moduli.plot(_with_final(study(), {"rigid_network_00": BASE, "rigid_network_10": REVERSED}))
    assert len(_stars(fig.axes[1])) == 1 and len(_stars(fig.axes[2])) == 1
    (star,) = _stars(fig.axes[1])
    assert 9.5 < star.xy[0] < 10.5                     # at 10 % (shifted by the matrix's offset)
    # significant by the paired test only: no star (the figure shows the test that decides the findings)
    fig = fig4_moduli.plot(_with_final(study(), {"rigid_network_00": BASE, "rigid_network_10": PAIRED}))
    assert _stars(fig.axes[1]) == [] and _stars(fig.axes[2]) == []


def test_fig7_marks_follow_the_papers_tests():
    from netfem.analysis.dataset import paper_cases
    from netfem.analysis.study_statistics import fig7_rows

    # differences that the paper's unpaired tests find: BASE − (0.84, 0.83, 0.82) = (0.01, 0.03, 0.05), both samples
    # with sd D (the REVERSED − BASE numbers: unpaired p = 0.0213), and the bulk cells REVERSED against BASE (two
    # cases: one-way ANOVA, Bonferroni × 1 on the pooled MSE, the same t-test): a bracket "* p = 0.021" over the
    # pair and a bracket "# p = 0.021"
    reversed_ = {"cell_equal_compressible": BASE, "cell_equal_incompressible": [0.84, 0.83, 0.82],
                 "cell_equal_bulk": BASE, "cell_stiffer_cell_bulk": REVERSED}
    ds = _with_final(study(), reversed_)
    ax = fig7_poisson.plot(ds).axes[0]
    assert [t.get_text() for t in _stars(ax)] == ["* p = 0.021"]
    assert [t.get_text() for t in _stars(ax, "#")] == ["# p = 0.021"]
    # a note inside the axes names the tests the brackets show
    assert any("the paper's tests" in t.get_text() and "unpaired t-test" in t.get_text() for t in ax.texts)
    # differences that only the paired tests find (p = 0.0033 paired, 0.278 unpaired): no marks
    paired = {"cell_equal_compressible": BASE, "cell_equal_incompressible": [0.839, 0.851, 0.86],
              "cell_equal_bulk": BASE, "cell_stiffer_cell_bulk": PAIRED}
    ds = _with_final(study(), paired)
    ax = fig7_poisson.plot(ds).axes[0]
    assert _stars(ax) == [] and _stars(ax, "#") == []
    design = fig7_rows(paper_cases(ds), tests="design")      # the paired tests would have marked both
    assert [r["significant"] for r in design if r.get("stiffness_ratio") == 1.0] == [True]
    assert [r["significant"] for r in design if r["test"].startswith("paired Bonferroni")] == [True]


def test_fig9_letters_only_for_the_papers_panels():
    fig = fig9_cell_shape.plot(study())
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert titles[0].startswith("(a) compressible") and titles[1].startswith("(b) incompressible")
    assert not titles[2].startswith("(") and "beyond the paper" in titles[2]


# ----------------------------------------------------------------------------- geometry helpers (Figs. 2, 8)

def _quad(normal, centre):
    """A unit square quad with the given normal around ``centre`` (nodes ordered inward, on purpose)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    c = np.asarray(centre, float)
    return np.array([c - a - b, c - a + b, c + a + b, c + a - b]) * 0.1 + c * 0.9


def test_cell_surface_regions_by_the_largest_normal_component():
    normals = [(1, 0, 0), (0.65, 0.537, 0.537), (0.5, 0.7, 0.5), (0.3, 0.5, 0.81), (0, 0.6, 0.6)]
    corners = np.array([_quad(n, np.asarray(n) / np.linalg.norm(n)) for n in normals])
    n = quad_normals(corners)
    np.testing.assert_allclose(n, np.array(normals) / np.linalg.norm(normals, axis=1)[:, None], atol=1e-12)
    # A: |n1| largest (also below cos 45°, as at the patches' triple point); B: |n2|; C: |n3|; a tie: the earlier
    assert cell_surface_regions(corners).tolist() == [0, 0, 1, 2, 1]


def test_region_borders_are_the_edges_between_regions():
    # two quads sharing the edge x1 = 0, 0 <= x2 <= 1, in different regions; a third sharing another edge, same region
    X = np.array([[[0, 0, 0], [0, 1, 0], [-1, 1, 0], [-1, 0, 0]],
                  [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
                  [[0, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]]], dtype=float)
    segs = region_borders(X, np.array([0, 1, 1]))
    assert segs.shape == (1, 2, 3)
    assert sorted(map(tuple, segs[0])) == [(0, 0, 0), (0, 1, 0)]


def test_traction_norm_symmetric_about_zero():
    norm = traction_norm([-0.035, 0.2, 6.5])
    assert norm.vmin == -norm.vmax == -6.5
    assert norm(0.0) == pytest.approx(0.5)
    assert norm(-0.035) < 0.5 < norm(0.035)            # small tractions keep their sign
    assert norm.linthresh == pytest.approx(0.1)         # 10^floor(log10(6.5 / 10))


def test_traction_norm_keeps_a_hundredth_of_the_largest_faint():
    # the compressible stiffer cell's range, −0.145 to 1.15 kPa: linear within ±0.1 kPa. matplotlib's symmetric
    # log maps |x| ≤ t to (x / t) c with c = linscale / (1 − 1/base) = 1/0.9 "decades", beyond to c + log10(|x|/t);
    # so −0.01 kPa sits at 0.5 − 0.5 (0.1 c / (c + log10 11.5)) = 0.474 of the map (faint), −1 kPa at
    # 0.5 − 0.5 (c + 1) / (c + log10 11.5) = 0.014 (strong)
    c = 1 / 0.9
    norm = traction_norm([-0.145, 1.15])
    assert norm.linthresh == pytest.approx(0.1)
    assert abs(norm(-0.01) - 0.5) < 0.05 < 0.4 < abs(norm(-1.0) - 0.5)
    assert norm(-0.01) == pytest.approx(0.5 - 0.5 * 0.1 * c / (c + np.log10(11.5)), rel=1e-9)
    assert norm(-1.0) == pytest.approx(0.5 - 0.5 * (c + 1) / (c + np.log10(11.5)), rel=1e-9)


def test_outline_segments_box_and_cell_border():
    # a 2 x 2 grid of unit squares, the lower-left one the cell
    sq = lambda x, y: np.array([[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1]], dtype=float)
    polys = np.array([sq(0, 0), sq(1, 0), sq(0, 1), sq(1, 1)])
    segs = outline_segments(polys, np.array([True, False, False, False]))
    assert len(segs) == 8 + 2          # the box's 8 unit edges and the cell's 2 inner edges


# ----------------------------------------------------------------------------- axes, legends, scales

def test_fig2_shared_scale_spans_every_value_and_the_default_clips_the_tails():
    v = np.concatenate([np.linspace(0.0, 1.0, 101), [25.0, np.nan]])     # one network peak far above the rest
    assert scale_limits(v, clip=False) == (0.0, 25.0)                      # the peak is not hidden
    lo, hi = scale_limits(v, clip=True)
    assert (lo, hi) == pytest.approx(tuple(np.percentile(v[np.isfinite(v)], [1, 99])))
    assert hi < 25.0
    assert scale_limits(np.array([np.nan]), clip=True) == (0.0, 1.0)


def test_fig3_legend_lies_inside_its_axes():
    fig = fig3_stress_strain.plot(study())
    fig.canvas.draw()
    ax = fig.axes[0]
    box, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def test_bulk_modulus_sweep_labels_every_modulus():
    fig = fig_bulk_modulus_sweep.plot(study())
    ticks = sorted(k for k, _ in fig_bulk_modulus_sweep.bulk_series(study())[0])
    assert ticks == [0.1, 1.0, 10.0, 100.0, 1000.0]        # the sweep's four and the paper's K_c = 1
    fig.canvas.draw()
    for ax in fig.axes:
        assert list(ax.get_xticks()) == pytest.approx(ticks)
    for ax in fig.axes[2:]:            # the bottom row carries the shared axis's labels
        assert [t.get_text() for t in ax.get_xticklabels()] == [f"{k:g}" for k in ticks]


def test_sweep_axes_are_labelled_in_words_with_units():
    import json

    ds = study()
    ds.attrs["config"] = json.dumps({"sweeps": {"cell_bulk_modulus": {"base": "cell_equal_bulk",
                                                                      "vary": {"K_cell_kPa": SWEEP_K}}}})
    fig = fig_sweeps.plot(ds)
    assert [ax.get_xlabel() for ax in fig.axes] == ["cell bulk modulus K$_c$ (kPa)"] * 2
    assert fig.axes[0].get_ylabel() == "composite stress σ$_{11}$ at the final step (kPa)"
    assert fig.axes[1].get_ylabel() == "composite Poisson's ratio ν* at the final step"
