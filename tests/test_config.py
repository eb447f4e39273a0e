"""Configuration validation: every wrong config is rejected with a message naming the key.

The catalogue covers the kinds of mistakes a user makes: an unknown key, a wrong
type, a non-positive stretch, an unknown case, a missing mesh. Each must fail in
``validate_config`` (which the Snakefile calls before building the DAG), and one
is checked through Snakemake itself to prove no job runs.
"""

import copy
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from workflow_copy import SNAKEMAKE, copy_workflow

from netfem.study.cases import case_seeds, case_spec, requested_cases
from netfem.study.config import ConfigError, load_config, validate_config

REPO = Path(__file__).resolve().parents[1]


def paper_config() -> dict:
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


def test_paper_and_ci_configs_are_valid():
    from netfem.study.config import study_kind

    for name, kind in (("config.yaml", "paper"), ("ci.yaml", "paper"), ("contraction.yaml", "contraction"),
                       ("ci-contraction.yaml", "contraction")):
        cfg = load_config(REPO / "config" / name)
        assert cfg["loading"]["n_steps"] >= 1 and study_kind(cfg) == kind


def test_paper_config_describes_the_whole_study():
    # Paper §2.1-2.2: 3 pools, 20 steps of 0.5 % to 10 %, 4 rigid fractions x 3 matrices,
    # 3 stiffness cases x {compressible, incompressible}, the refinement check.
    cfg = load_config(REPO / "config" / "config.yaml")
    assert cfg["seeds"] == [1, 2, 3]
    assert cfg["loading"] == {"final_stretch": 1.10, "n_steps": 20}
    cases = cfg["cases"]
    for matrix in ("linear", "neohookean", "network"):
        for frac in ("00", "05", "10", "15"):
            assert f"rigid_{matrix}_{frac}" in cases
    for stiff in ("stiffer_matrix", "stiffer_cell", "equal"):
        for press in ("compressible", "incompressible", "bulk"):
            assert f"cell_{stiff}_{press}" in cases
    assert cases["rigid_network_00"]["mesh"] == "cell05"  # paper: 5 % mesh, all ECM
    # (a)-(c) of §2.2.2: A_cell / A_matrix
    assert cases["cell_stiffer_matrix_compressible"]["A_matrix_nN"] == 10 * cases["cell_stiffer_matrix_compressible"]["A_cell_nN"]
    assert cases["cell_stiffer_cell_compressible"]["A_cell_nN"] == 10 * cases["cell_stiffer_cell_compressible"]["A_matrix_nN"]


def test_defaults_are_filled_from_the_schema():
    cfg = paper_config()
    del cfg["continuum"], cfg["fiber"]
    validate_config(cfg)
    assert cfg["continuum"] == {"G_m_kPa": 4.2, "nu_m": 0.3}
    assert cfg["fiber"]["A_nN"] == 340.0 and cfg["fiber"]["B"] == 2.5


def _copy_workflow(tmp_path):
    """workflow/ (with its Snakefile) into ``tmp_path``, without config/ (each test writes its own)."""
    copy_workflow(tmp_path, config=False)


def test_network_generation_defaults_are_the_generators():
    # The config's network defaults must be the generator's own (a pool made by `netfem pool`
    # without options equals the study's).
    from netfem.network.voronoi import DEFAULT_SEED_DENSITY, DEFAULT_SHORT_FIBER_TOL

    cfg = paper_config()
    del cfg["network"]
    validate_config(cfg)
    assert cfg["network"]["short_fiber_tol"] == DEFAULT_SHORT_FIBER_TOL
    assert cfg["network"]["seed_density"] == DEFAULT_SEED_DENSITY


def test_pool_rule_passes_the_short_fiber_tolerance(tmp_path):
    """Through Snakemake (dry run): the configured tolerance reaches `netfem pool`."""
    _copy_workflow(tmp_path)
    cfg = paper_config()
    cfg["network"]["short_fiber_tol"] = 0.01
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    proc = subprocess.run(
        # (the target first: Snakemake 9's --configfile takes every word after it)
        [str(SNAKEMAKE), "results/networks/pool-1.nc", "-n", "-p", "-j1", "--configfile", "c.yaml"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "--short-fiber-tol 0.01 " in proc.stdout + proc.stderr


def test_case_spec_and_seeds():
    cfg = load_config(REPO / "config" / "config.yaml")
    spec = case_spec(cfg, "cell_stiffer_cell_incompressible")
    assert (spec.A_cell_nN, spec.A_matrix_nN, spec.cell_pressure) == (3400.0, 340.0, "incompressible")
    assert spec.stretches()[0] == 1.0 and spec.stretches()[-1] == pytest.approx(1.10)
    assert len(spec.stretches()) == 21
    assert case_seeds(cfg, "rigid_linear_05") == [1]        # continuum: deterministic
    assert case_seeds(cfg, "rigid_network_05") == [1, 2, 3]
    assert type(spec).from_json(spec.to_json()) == spec.canonical()  # what the case reads, the rest defaults
    assert all(case_spec(cfg, c).runnable for c in requested_cases(cfg))


def _mutations():
    """(description, mutate(cfg), key the message must name)."""

    def bending(value, case="rigid_network_10"):
        def mutate(c):
            c["cases"][case]["bending_scale"] = value
        return mutate

    def bending_eq5(c):
        c["cases"]["rigid_network_10"].update(bending_scale=0.5, eq5_correction=True, eq5_macro_length_um=5.0)

    def unknown_top(c):
        c["sedes"] = [1]

    def unknown_case_key(c):
        c["cases"]["rigid_linear_05"]["matrx"] = "linear"

    def wrong_type(c):
        c["loading"]["n_steps"] = "twenty"

    def stretch_zero(c):
        c["loading"]["final_stretch"] = 0.0

    def stretch_negative(c):
        c["loading"]["final_stretch"] = -1.1

    def unknown_matrix(c):
        c["cases"]["rigid_linear_05"]["matrix"] = "steel"

    def unknown_request(c):
        c["request"] = ["rigid_linear_05", "rigid_glass_05"]

    def missing_mesh(c):
        c["cases"]["rigid_linear_05"]["mesh"] = "cell07"

    def no_mesh(c):
        del c["cases"]["rigid_network_05"]["mesh"]

    def bad_resolution(c):
        c["meshes"]["cell05"]["resolution"] = "ultra"

    def bulk_without_k(c):
        del c["cases"]["cell_equal_bulk"]["K_cell_kPa"]

    def negative_modulus(c):
        c["continuum"]["G_m_kPa"] = -4.2

    def poisson_too_big(c):
        c["continuum"]["nu_m"] = 0.5

    def missing_seeds(c):
        del c["seeds"]

    def macro_length_without_eq5(c):
        c["cases"]["rigid_network_10"]["eq5_macro_length_um"] = 5.0

    def macro_length_zero(c):
        c["cases"]["rigid_network_10"].update(eq5_correction=True, eq5_macro_length_um=0.0)

    def eq5_without_macro_length(c):
        c["cases"]["rigid_network_10"]["eq5_correction"] = True

    def short_fiber_tol_too_big(c):
        c["network"]["short_fiber_tol"] = 0.2

    return [
        ("unknown top-level key", unknown_top, "sedes"),
        ("unknown case key", unknown_case_key, "cases.rigid_linear_05.matrx"),
        ("wrong type", wrong_type, "loading.n_steps"),
        ("stretch = 0", stretch_zero, "loading.final_stretch"),
        ("stretch < 0", stretch_negative, "loading.final_stretch"),
        ("unknown matrix model", unknown_matrix, "cases.rigid_linear_05.matrix"),
        ("unknown requested case", unknown_request, "rigid_glass_05"),
        ("case names a missing mesh", missing_mesh, "cases.rigid_linear_05.mesh"),
        ("network case without mesh", no_mesh, "cases.rigid_network_05.mesh"),
        ("unknown resolution", bad_resolution, "meshes.cell05.resolution"),
        ("bulk cell without K", bulk_without_k, "cases.cell_equal_bulk.K_cell_kPa"),
        ("negative modulus", negative_modulus, "continuum.G_m_kPa"),
        ("nu = 0.5", poisson_too_big, "continuum.nu_m"),
        ("missing seeds", missing_seeds, "seeds"),
        ("eq5 length without eq5", macro_length_without_eq5, "cases.rigid_network_10.eq5_macro_length_um"),
        ("eq5 length = 0", macro_length_zero, "cases.rigid_network_10.eq5_macro_length_um"),
        ("eq5 without its length", eq5_without_macro_length, "rigid_network_10.eq5_macro_length_um"),
        ("short-fiber tolerance >= 0.1", short_fiber_tol_too_big, "network.short_fiber_tol"),
        ("negative bending scale", bending(-0.1), "cases.rigid_network_10.bending_scale"),
        ("bending scale beyond the slender-fiber bound", bending(1e3), "cases.rigid_network_10.bending_scale"),
        ("bending scale as text", bending("0.1"), "cases.rigid_network_10.bending_scale"),
        ("bending of a continuum", bending(0.5, "rigid_linear_10"), "cases.rigid_linear_10.bending_scale"),
        ("bending of the calibration case", bending(0.5, "rigid_network_00"), "cases.rigid_network_00.bending_scale"),
        ("bending with the Eq. (5) correction", bending_eq5, "cases.rigid_network_10.bending_scale"),
    ]


@pytest.mark.parametrize("what,mutate,key", _mutations(), ids=[m[0] for m in _mutations()])
def test_bad_config_is_rejected_naming_the_key(what, mutate, key):
    cfg = copy.deepcopy(paper_config())
    mutate(cfg)
    with pytest.raises(ConfigError) as err:
        validate_config(cfg)
    assert key in str(err.value), f"{what}: message does not name {key!r}: {err.value}"


def test_unknown_case_is_rejected_by_name():
    cfg = load_config(REPO / "config" / "config.yaml")
    with pytest.raises(ConfigError, match="rigid_rubber_05"):
        case_spec(cfg, "rigid_rubber_05")


def test_snakemake_rejects_bad_config_before_any_job(tmp_path):
    """Through Snakemake: the dry run fails, names the key, and creates no output."""
    _copy_workflow(tmp_path)
    cfg = paper_config()
    cfg["loading"]["final_stretch"] = -0.5
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(cfg))
    proc = subprocess.run(
        [str(SNAKEMAKE), "-j1", "--configfile", "bad.yaml"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode != 0
    assert "loading.final_stretch" in proc.stdout + proc.stderr
    assert not (tmp_path / "results").exists()


def test_sweep_expands_into_cases_and_meshes():
    """A grid sweep gives the Cartesian product of its lists; zip gives them element-wise."""
    cfg = paper_config()
    cfg["sweeps"] = {
        "stiff": {"base": "cell_equal_compressible", "vary": {"A_cell_nN": [100.0, 1000.0], "B": [1.0, 2.0, 4.0]}},
        "frac": {"base": "rigid_linear_10", "mode": "zip", "vary": {"cell_fraction": [0.02, 0.2]}},
    }
    validate_config(cfg)
    stiff = sorted(c for c in cfg["cases"] if c.startswith("stiff_"))
    assert len(stiff) == 2 * 3
    specs = [case_spec(cfg, c) for c in stiff]
    assert {(s.A_cell_nN, s.B) for s in specs} == {(a, b) for a in (100.0, 1000.0) for b in (1.0, 2.0, 4.0)}
    assert all(s.A_matrix_nN == 340.0 and s.sweep == "stiff" for s in specs)
    frac = [case_spec(cfg, f"frac_{i:03d}") for i in range(2)]
    assert [cfg["meshes"][s.mesh]["cell_fraction"] for s in frac] == [0.02, 0.2]
    assert all(cfg["meshes"][s.mesh]["resolution"] == cfg["meshes"]["cell10"]["resolution"] for s in frac)
    # idempotent: validating the expanded config (as the rules do with its JSON) changes nothing
    again = copy.deepcopy(cfg)
    validate_config(again)
    assert again == cfg
    assert "stiff_000" in requested_cases(cfg, runnable_only=False)


@pytest.mark.parametrize("sweep,key", [
    ({"base": "rigid_glass_10", "vary": {"B": [1.0]}}, "sweeps.s.base"),
    ({"base": "rigid_linear_10", "vary": {"G": [1.0]}}, "sweeps.s.vary.G"),
    ({"base": "rigid_linear_10", "mode": "zip", "vary": {"B": [1.0], "A_cell_nN": [1.0, 2.0]}}, "sweeps.s.vary"),
    ({"base": "rigid_linear_10", "vary": {"B": [-1.0]}}, "sweeps.s.vary.B"),
])
def test_bad_sweep_is_rejected_naming_the_key(sweep, key):
    cfg = paper_config()
    cfg["sweeps"] = {"s": sweep}
    with pytest.raises(ConfigError) as err:
        validate_config(cfg)
    assert key in str(err.value)


def test_a_case_spec_is_what_the_case_reads():
    """The spec (Snakemake's params, so the rerun trigger) of a network case holds no continuum constant and
    no thread count; a continuum case's no fiber constant; a number the case reads is in it."""
    import json

    cfg = load_config(REPO / "config" / "config.yaml")
    base = {c: json.loads(case_spec(cfg, c).to_json()) for c in ("rigid_network_10", "cell_equal_bulk",
                                                                    "cell_equal_compressible", "rigid_linear_10")}
    other = copy.deepcopy(paper_config())
    other["continuum"]["G_m_kPa"] = 5.0
    other["run"] = {"threads": 2}
    other["fiber"]["B"] = 3.0
    other = validate_config(other)
    for case in ("rigid_network_10", "cell_equal_compressible"):
        spec = json.loads(case_spec(other, case).to_json())
        assert "G_m_kPa" not in spec and "threads" not in spec and "K_cell_kPa" not in spec
        assert spec["B"] == 3.0 and base[case]["B"] == 2.5  # B is read: the spec changes
    assert "A_cell_nN" not in base["rigid_network_10"] and "cell_pressure" not in base["rigid_network_10"]
    assert base["cell_equal_bulk"]["K_cell_kPa"] == 1.0
    assert json.loads(case_spec(other, "rigid_linear_10").to_json())["G_m_kPa"] == 5.0  # and B is not read
    assert "A_matrix_nN" not in base["rigid_linear_10"] and "B" not in base["rigid_linear_10"]
    assert json.loads(case_spec(other, "rigid_linear_10").to_json()) != base["rigid_linear_10"]


def test_every_schema_problem_is_listed_at_once():
    cfg = paper_config()
    cfg["loading"]["n_steps"] = 0
    cfg["continuum"]["nu_m"] = 0.7
    cfg["cases"]["rigid_linear_05"]["matrix"] = "steel"
    cfg["colour"] = "red"
    with pytest.raises(ConfigError) as err:
        validate_config(cfg)
    text = str(err.value)
    assert text.startswith("4 problems in the configuration")
    for key in ("loading.n_steps", "continuum.nu_m", "cases.rigid_linear_05.matrix", "unknown config key 'colour'"):
        assert key in text, key


def test_command_line_strings_become_numbers_only_where_the_schema_wants_numbers():
    from netfem.study.config import coerce_command_line_strings

    cfg = paper_config()
    cfg["seeds"] = ["1", "2"]                      # Snakemake --config 'seeds=[1,2]'
    cfg["loading"] = {"n_steps": "10", "final_stretch": "1.05"}
    cfg["results_dir"] = "123"                      # a string where the schema wants a string: kept
    cfg["cases"]["rigid_linear_05"]["matrix"] = "7"  # not a number field: still an error
    coerce_command_line_strings(cfg)
    assert cfg["seeds"] == [1, 2] and cfg["loading"] == {"n_steps": 10, "final_stretch": 1.05}
    assert cfg["results_dir"] == "123"
    with pytest.raises(ConfigError, match=r"cases\.rigid_linear_05\.matrix"):
        validate_config(cfg)
    cfg["loading"]["n_steps"] = "ten"                # not a number: reported as a type error
    cfg["cases"]["rigid_linear_05"]["matrix"] = "linear"
    with pytest.raises(ConfigError, match=r"loading\.n_steps"):
        validate_config(coerce_command_line_strings(cfg))


def test_config_overrides_apply_to_the_default_config(tmp_path):
    """`snakemake --config key=value` without --configfile: the paper's config with the override on top."""
    _copy_workflow(tmp_path)
    (tmp_path / "config").mkdir()
    shutil.copy(REPO / "config" / "config.yaml", tmp_path / "config" / "config.yaml")
    proc = subprocess.run([str(SNAKEMAKE), "results/runs/rigid_linear_10/seed-1.nc", "-n", "-p", "-j1",
                           "--config", "loading={n_steps: 10}"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert '"n_steps": 10' in proc.stdout + proc.stderr
    bad = subprocess.run([str(SNAKEMAKE), "-n", "-j1", "--config", "loading={n_steps: 0}"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "loading.n_steps" in bad.stdout + bad.stderr


def test_config_readme_documents_every_key_of_the_schema():
    """config/README.md is the schema's reference, regenerated by `python -m netfem.study.config_doc`."""
    from netfem.study.config_doc import config_reference

    text = (REPO / "config" / "README.md").read_text()
    assert text == config_reference(), "config/README.md is stale: python -m netfem.study.config_doc > config/README.md"
    for key in ("fiber.calibration.target_tangent_modulus_kPa", "cases.*.K_cell_kPa", "sweeps.*.vary.cell_fraction",
                "network.short_fiber_tol", "run.threads"):
        assert f"| `{key}` |" in text, key


def test_snakemake_rejects_a_configfile_with_a_duplicate_key(tmp_path):
    """Snakemake parses --configfile itself (last value wins); the Snakefile re-reads it and stops."""
    _copy_workflow(tmp_path)
    text = (REPO / "config" / "ci.yaml").read_text() + "\nseeds: [7]\n"
    (tmp_path / "dup.yaml").write_text(text)
    proc = subprocess.run([str(SNAKEMAKE), "-n", "-j1", "--configfile", "dup.yaml"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "duplicate key 'seeds'" in out and "dup.yaml" in out, out[-2000:]


def test_bending_scale_is_part_of_a_network_case_only_where_it_is_on():
    """bending_scale (netfem.rve.bending) reaches the RVE parameters of the case; at 0, the default, the spec
    (the rerun trigger and the run files' record) is the truss case's, key for key."""
    import json

    from netfem.study.multiscale import rve_params

    cfg = load_config(REPO / "config" / "config.yaml")
    base = case_spec(cfg, "rigid_network_10")
    assert base.bending_scale == 0.0 and "bending_scale" not in json.loads(base.to_json())
    other = copy.deepcopy(paper_config())
    other["cases"]["rigid_network_10"]["bending_scale"] = 0.25
    spec = case_spec(validate_config(other), "rigid_network_10")
    assert json.loads(spec.to_json())["bending_scale"] == 0.25
    assert type(spec).from_json(spec.to_json()).bending_scale == 0.25  # what `netfem run --spec` reads
    p = rve_params(spec.with_fiber_scale({"fiber_volume_fraction": 0.02, "fiber_radius_nm": 100.0}), 340.0)
    assert p.bending_scale == 0.25 and "bending_scale" in p.record()
    assert "bending_scale" not in rve_params(base.with_fiber_scale({"fiber_volume_fraction": 0.02,
                                                                    "fiber_radius_nm": 100.0}), 340.0).record()
