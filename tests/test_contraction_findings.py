"""The contraction study's analysis (netfem.analysis.contraction_study, contraction_findings; `netfem claims`, `netfem
stats` and `netfem figures` on a contraction study).

Hand-built runs with known answers: nodes placed at the centres of the fit's geometric bins (so a bin's direction
average is the power law at its centre, and the fit is exact), elements whose 8 nodes coincide (so the centroid is
where the alignment is set), and the findings' verdicts on seeds' values whose tests are known in closed form. Then
a tiny real contraction study through the commands.
"""

import math

import numpy as np
import pytest
import xarray as xr
import yaml

from netfem.analysis.contraction_findings import FINDINGS, evaluate_findings, findings_markdown, lame_exponent
from netfem.analysis.contraction_study import FAR, NEAR, ContractionStudy, fit_edges, run_measures, small_linearity
from netfem.study.cases import CaseSpec

A, L = 1 / 15, 1.0      # the far-field box: cell radius and box edge (box edges)
G, NU = 4.2, 0.3        # the continuum's moduli (config default)
DIRECTIONS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1] / np.sqrt(3)])


def _run(n=2.0, eps=0.02, near=math.nan, far=math.nan, traction=1.0, volume=0.9, fit_bins=True) -> xr.Dataset:
    """A run file's variables (dataset.RUN_VARIABLES) at steps 0 and 1: u_r = −ε a (r/a)^−n at nodes on four
    directions at the fit bins' centres; Ω radial with Ω_rr = ``near`` at r = 1.2 a and ``far`` at r = 6 a."""
    surface = A * DIRECTIONS
    edges = fit_edges(A)
    radii = np.sqrt(edges[:-1] * edges[1:]) if fit_bins else np.array([1.2 * A, 8 * A])
    dirs = np.repeat(DIRECTIONS, radii.size, axis=0)
    r = np.tile(radii, len(DIRECTIONS))
    profile = dirs * r[:, None]
    omega_nodes = np.array([[1.2 * A, 0, 0], [0, 6 * A, 0]])     # in NEAR and FAR, outside the fit range
    X = np.vstack([surface, profile, omega_nodes, [[L, 0, 0]]])
    R = np.linalg.norm(X, axis=1)
    u = X / R[:, None] * (-eps * A * (R / A) ** -n)[:, None]      # the power law at every node (−ε a at r = a)
    first_omega = 4 + r.size
    conn = np.array([[0, 1, 2, 3] * 2, [0, 1, 2, 3] * 2, [first_omega] * 8, [first_omega + 1] * 8])
    region = np.array([1, 0, 0, 0], dtype=np.int8)

    def radial(value, e):     # Ω with Ω_rr = value along e, the rest shared equally by the two other directions
        return value * np.outer(e, e) + (1 - value) / 2 * (np.eye(3) - np.outer(e, e))

    omega = np.full((2, 4, 3, 3), np.nan)
    omega[:, 2], omega[:, 3] = radial(near, DIRECTIONS[0]), radial(far, DIRECTIONS[1])
    return xr.Dataset({
        "reference_coordinates": (("node", "i"), X), "displacement": (("step", "node", "i"), np.stack([0 * u, u])),
        "connectivity": (("element", "element_node"), conn), "element_region": ("element", region),
        "element_omega": (("step", "element", "i", "j"), omega),
        "cell_traction_kPa": ("step", np.array([0.0, traction])),
        "cell_volume_ratio": ("step", np.array([1.0, volume]))})


def _spec(name, matrix, eps=None, cell="rigid", loading="cell_contraction", T_a=None) -> CaseSpec:
    return CaseSpec(name=name, matrix=matrix, cell=cell, mesh="far", final_stretch=None, n_steps=1, G_m_kPa=G,
                    nu_m=NU, loading=loading, contraction=eps, active_stress_kPa=T_a)


def _study(network_n=(1.6, 1.7, 1.65), hookean_n=None, near=(0.40, 0.42, 0.45), far=(0.34, 0.35, 0.35),
           volumes=(0.90, 0.91, 0.89), cases=None) -> ContractionStudy:
    """A study of every case of config/contraction.yaml: continua at one seed, the network at len(network_n)."""
    n_h = lame_exponent(A, L, G, NU) if hookean_n is None else hookean_n    # C1 holds by construction
    seeds = range(1, len(network_n) + 1)
    specs, runs = {}, {}
    for matrix in ("linear", "neohookean", "network"):
        for eps in (0.02, 0.20):
            name = f"contract_{matrix}_{round(100 * eps):02d}"
            specs[name] = _spec(name, matrix, eps)
            if matrix == "network":
                for s, n, nr, fr in zip(seeds, network_n, near, far):
                    runs[name, s] = _run(n, eps, nr, fr, traction=(1 + 30 * eps) * eps * s)
            else:
                runs[name, 1] = _run(n_h, eps, traction=eps)
    specs["active_network"] = _spec("active_network", "network", cell="network", loading="active_cell", T_a=0.5)
    for s, v in zip(seeds, volumes):
        runs["active_network", s] = _run(volume=v)
    keep = set(specs) if cases is None else set(cases)
    return ContractionStudy({k: v for k, v in specs.items() if k in keep},
                            {k: v for k, v in runs.items() if k[0] in keep})


def _verdicts(study) -> dict[str, str]:
    return {r["id"]: r["verdict"] for r in evaluate_findings(study)}


@pytest.mark.parametrize("n", [1.3, 2.0, 2.7])
def test_a_power_law_displacement_gives_its_exponent_back(n):
    # u_r = −ε a (r/a)^−n exactly at the bins' centres: the log-log line has slope −n, no residual
    m = run_measures(_run(n=n))
    assert m.n == pytest.approx(n, abs=1e-12) and m.n_se == pytest.approx(0.0, abs=1e-10)
    assert m.n_points == 8 and m.cell_radius == pytest.approx(A, rel=1e-14) and m.box_edge == L


def test_the_alignment_shells_read_the_radial_component_where_it_is_set():
    m = run_measures(_run(near=0.45, far=0.36))      # Ω_rr set to these at r = 1.2 a (NEAR) and 6 a (FAR)
    assert NEAR[0] < 1.2 < NEAR[1] and FAR[0] < 6 < FAR[1]
    assert m.omega_near == pytest.approx(0.45, abs=1e-14) and m.omega_far == pytest.approx(0.36, abs=1e-14)


def test_a_run_without_nodes_in_the_fit_range_has_no_exponent_and_says_why():
    m = run_measures(_run(fit_bins=False))
    assert math.isnan(m.n) and "no decay exponent" in m.note


def test_a_run_without_the_variables_the_measures_read_is_refused_naming_them():
    run = _run().drop_vars("displacement").assign_attrs(case="contract_linear_02", seed=1)
    with pytest.raises(ValueError, match=r"run contract_linear_02/seed-1: no variable displacement"):
        run_measures(run)


def test_lame_in_a_very_large_shell_decays_as_the_infinite_medium():
    # b → ∞: u_r = −ε a³/r², n = 2 (netfem.theory.lame); a fixed outer face at b = L pulls the field down: n > 2
    assert lame_exponent(A, 1e6, G, NU) == pytest.approx(2.0, abs=1e-9)
    assert lame_exponent(A, math.sqrt(3) * L, G, NU) < lame_exponent(A, L, G, NU) and lame_exponent(A, L, G, NU) > 2


def test_every_finding_of_the_hand_built_study_is_reproduced_or_measured():
    assert _verdicts(_study()) == {"C1": "reproduced", "C2": "reproduced", "C3": "reproduced", "C4": "reproduced",
                                   "C5": "reproduced", "C6": "measured", "C7": "reproduced"}


def test_c2_is_not_reproduced_where_the_network_decays_faster():
    # the network's n above the Hookean's (2.10-2.20 against Lamé's ~2.01): the difference has the wrong sign
    assert _verdicts(_study(network_n=(2.1, 2.2, 2.15)))["C2"] == "not reproduced"


def test_c1_is_not_reproduced_away_from_the_closed_form():
    assert _verdicts(_study(hookean_n=lame_exponent(A, L, G, NU) + 0.1))["C1"] == "not reproduced"


def test_c5_paired_test_on_hand_values():
    # d = near − far = 0.06, 0.07, 0.10: mean 0.07667, s_d = 0.020817, t = mean/(s_d/√3) = 6.379 on 2 df; the
    # two-sided p of Student's t with 2 df is 1 − |t|/√(t² + 2) (closed form of its CDF) = 0.0237
    row = next(r for r in evaluate_findings(_study()) if r["id"] == "C5")
    (test,) = row["tests"]
    d = np.array([0.06, 0.07, 0.10])
    t = d.mean() / (d.std(ddof=1) / math.sqrt(3))
    assert test["diff"] == pytest.approx(0.076667, abs=1e-6) and test["t"] == pytest.approx(t, rel=1e-10)
    assert test["p_value"] == pytest.approx(1 - t / math.sqrt(t**2 + 2), rel=1e-10)
    assert test["p_value"] == pytest.approx(0.0237, abs=1e-4) and row["verdict"] == "reproduced"
    # the interval: mean ± t_{0.975, 2} s_d/√3, t_{0.975, 2} = 4.303 (tables)
    assert test["ci_low"] == pytest.approx(d.mean() - 4.3027 * d.std(ddof=1) / math.sqrt(3), abs=1e-4)


def test_c2_reports_the_networks_mean_exponent_with_its_interval():
    # n = 1.6, 1.7, 1.65: mean 1.65, s = 0.05, half-width t_{0.975, 2} s/√3 = 4.3027 × 0.028868 = 0.1242
    row = next(r for r in evaluate_findings(_study()) if r["id"] == "C2")
    assert "n_network = 1.6500 [1.5258, 1.7742] (3 seeds)" in row["value"]


def test_c6_is_the_tractions_per_unit_contraction_ratio_by_seed():
    # traction (1 + 30 ε) ε s: per unit contraction (1 + 30 ε) s, so the ratio is 7/1.6 = 4.375 for every seed
    row = next(r for r in evaluate_findings(_study()) if r["id"] == "C6")
    assert row["verdict"] == "measured" and row["value"].startswith("network: 4.375 [4.375, 4.375] (3 seeds)")


@pytest.mark.parametrize("power, expected", [(1.0, 1.0), (2.0, 2.0), (1.5, math.sqrt(2.0))])
def test_the_small_contraction_linearity_is_the_secant_ratio_on_the_runs_path(power, expected):
    # T = c ε^p along a 20-step path to 2 %: T/ε ∝ ε^(p-1), so (T(1 %)/1 %) / (T(0.5 %)/0.5 %) = 2^(p-1)
    eps = np.linspace(0.0, 0.02, 21)
    run = xr.Dataset({"applied_contraction": ("step", eps), "cell_traction_kPa": ("step", 3.0 * eps**power)})
    assert small_linearity(run) == pytest.approx(expected, rel=1e-12)
    assert math.isnan(small_linearity(run.isel(step=[0, 20])))      # no step at 0.5 % or 1 %: not measured


@pytest.mark.parametrize("volumes, verdict", [((0.90, 0.91, 0.89), "reproduced"),
                                              ((0.90, 0.93, 0.89), "not reproduced"),
                                              ((0.88, 0.92, 0.90), "reproduced")])
def test_c7_holds_when_every_seed_is_in_the_band(volumes, verdict):
    assert _verdicts(_study(volumes=volumes))["C7"] == verdict       # the band 0.88-0.92, ends included


def test_missing_cases_and_one_seed_are_not_evaluable_with_the_reason():
    rows = evaluate_findings(_study(cases=["contract_linear_02"]))
    assert [r["id"] for r in rows] == [f.id for f in FINDINGS] == [f"C{i}" for i in range(1, 8)]
    assert rows[0]["verdict"] == "reproduced"
    assert all(r["verdict"] == "not evaluable" for r in rows[1:])
    assert "no case of the network matrix with a rigid cell contracting by 2 %" in rows[1]["value"]
    one = {r["id"]: r for r in evaluate_findings(_study(network_n=(1.6,), near=(0.4,), far=(0.34,), volumes=(0.9,)))}
    assert one["C2"]["verdict"] == "not evaluable" and "has 1 seed: a t-test over seeds needs at least 2" in \
        one["C2"]["value"]
    assert one["C6"]["verdict"] == "measured" and one["C7"]["verdict"] == "reproduced"
    table = findings_markdown(rows)
    assert table.count("\n| C") == 7 and "not evaluable" in table


def test_identical_seeds_are_not_evaluable_rather_than_an_error():
    assert _verdicts(_study(network_n=(1.6, 1.6, 1.6)))["C2"] == "not evaluable"


# ------------------------------------------------------------------------------------ the commands on real runs

@pytest.mark.slow
def test_claims_stats_and_figures_of_a_tiny_real_contraction_study(tmp_path, repo_root):
    """config/ci-contraction.yaml's cases (2 network seeds, the continua once, n_steps 2) run, aggregated, and
    analysed by the commands the workflow's rules call."""
    from netfem.cli import main
    from netfem.study.config import load_config

    config = load_config(repo_root / "config" / "ci-contraction.yaml")
    results = tmp_path / "res"
    raw = yaml.safe_load((repo_root / "config" / "ci-contraction.yaml").read_text())
    raw["results_dir"] = str(results)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(raw))
    res = config["resolutions"]["far"]
    assert main(["mesh", "--name", "far", "--geometry", "large_box", "--box-ratio", "15", "--n", str(res["n"]),
                 "--m", str(res["m"]), "--k", str(res["k"]), "--out-dir", str(results / "meshes")]) == 0
    for seed in config["seeds"]:
        network = config["network"]
        assert main(["pool", "--seed", str(seed), "--size", str(network["pool_size"]), "--seed-density",
                     str(network["seed_density"]), "--out", str(results / "networks" / f"pool-{seed}.nc")]) == 0
    from netfem.study.cases import case_seeds

    for case in config["cases"]:
        for seed in case_seeds(config, case):
            assert main(["run", "--config", str(tmp_path / "c.yaml"), "--case", case, "--seed", str(seed),
                         "--no-paraview"]) == 0
    assert main(["aggregate", "--config", str(tmp_path / "c.yaml")]) == 0
    study = str(results / "study.nc")
    assert main(["claims", "--study", study, "--out", str(results / "claims.md")]) == 0
    assert main(["stats", "--study", study, "--out-dir", str(results / "statistics")]) == 0
    assert main(["figures", "--study", study, "--results", str(results), "--out-dir", str(results / "figures"),
                 "--only", "fig_contraction_profiles", "fig_contraction_alignment", "fig_contraction_stress",
                 "fig_contraction_traction"]) == 0
    claims = (results / "claims.md").read_text()
    assert [line.split("|")[1].strip() for line in claims.splitlines() if line.startswith("| C")] == \
        [f"C{i}" for i in range(1, 8)]
    for name in ("summary.csv", "tests.csv", "statistics.md"):
        assert (results / "statistics" / name).stat().st_size > 0
    summary = (results / "statistics" / "summary.csv").read_text().splitlines()
    assert len(summary) == 1 + 4 + 3 * 2            # header, the continua once, the network cases at 2 seeds
    for name in ("fig_contraction_profiles", "fig_contraction_alignment", "fig_contraction_stress",
                 "fig_contraction_traction"):
        for ext in ("png", "pdf"):
            assert (results / "figures" / f"{name}.{ext}").stat().st_size > 0


def test_the_papers_analysis_never_reads_a_contraction_case():
    """paper_cases and uniaxial_cases drop every case the study's config loads otherwise than uniaxially (config
    validation refuses such a mix; a study file made otherwise is still read safely), and a study's kind is its
    config's."""
    import json

    from netfem.analysis.dataset import paper_cases, study_kind_of, uniaxial_cases

    config = {"cases": {"stretch": {"matrix": "linear", "cell": "rigid"},
                        "pull": {"matrix": "linear", "cell": "rigid", "loading": "cell_contraction"}}}
    ds = xr.Dataset(coords={"case": ["stretch", "pull"], "sweep": ("case", ["", ""]),
                            "eq5_correction": ("case", [False, False])}, attrs={"config": json.dumps(config)})
    assert list(paper_cases(ds)["case"].values) == list(uniaxial_cases(ds)["case"].values) == ["stretch"]
    del config["cases"]["stretch"]
    assert study_kind_of(ds.assign_attrs(config=json.dumps(config))) == "contraction"
    assert study_kind_of(xr.Dataset()) == "paper"      # no recorded config: a hand-built paper study
