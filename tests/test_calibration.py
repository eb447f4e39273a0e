"""The fiber-scale calibration (netfem.study.calibration): the scaling identity it rests on, the
derived φ, the configuration's checks, and the calibrated value reaching the runs.

The identity: the RVE stress in kPa is σ̂ · A / L² with L² = ℓ_tot π r_f² / φ, so at a fixed fiber radius
every network stress is proportional to φ; every RVE and macroscopic tolerance is relative, so for a case
whose every element is a network the equilibrium path does not depend on φ at all and the composite stress
scales with φ exactly (to round-off), while strains, ν* and the solver's path stay identical.
"""

import copy
import json

import numpy as np
import pytest
import xarray as xr

from netfem.cli import main as cli_main
from netfem.network import generate_pool, write_pool
from netfem.study.calibration import (calibrate, calibrated_volume_fraction, load_step_of_strain,
                                      read_fiber_scale, tangent_modulus_at, write_fiber_scale)
from netfem.study.cases import CaseSpec, case_spec, reference_spec
from netfem.study.config import ConfigError, validate_config
from netfem.study.multiscale import run_network
from netfem.study.run import run_case, run_to_files

# A tiny all-network case: the gmsh cell mesh with n, m, k = 2, 1, 3 (56 elements), every element matrix
# network (cell none), small networks (seed density 7, ~120 fibers), 4 steps to 10 %.
BASE = dict(final_stretch=1.10, n_steps=4, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, threads=1)
TIMING = {"step_time_s", "run_time_s", "rve_time_s"}


@pytest.fixture(scope="module")
def pool():
    return generate_pool(5, 3, seed_density=7.0)


@pytest.fixture(scope="module")
def mesh():
    from netfem.mesh.sphere_in_box import build_cell_mesh

    return build_cell_mesh("t", 0.10, 2, 1, 3)


def spec(phi, name="acellular", cell="none", **kw):
    return CaseSpec(name=name, matrix="network", cell=cell, mesh="t", fiber_volume_fraction=phi, **{**BASE, **kw})


@pytest.fixture(scope="module")
def acellular_runs(mesh, pool):
    """The acellular case at φ = 0.04 and at 0.016 (≈ the calibrated value, README "Reproduction notes"), seed 2."""
    return {phi: run_network(spec(phi), 2, mesh, pool) for phi in (0.04, 0.016)}


# ----------------------------------------------------------------------------- the identity
def test_all_network_stress_is_proportional_to_volume_fraction(acellular_runs):
    a, b = acellular_runs[0.04], acellular_runs[0.016]
    ratio = 0.016 / 0.04
    # σ ∝ φ (L² ∝ 1/φ): every composite stress and every Gauss-point stress, to round-off
    np.testing.assert_allclose(b["composite_stress_11"].values, ratio * a["composite_stress_11"].values,
                               rtol=1e-9, atol=0)
    np.testing.assert_allclose(b["gauss_stress"].values, ratio * a["gauss_stress"].values, rtol=1e-8,
                               atol=1e-12 * np.abs(a["gauss_stress"].values).max())
    np.testing.assert_allclose(float(b["E_tangent_kPa"]), ratio * float(a["E_tangent_kPa"]), rtol=1e-9)
    # the same equilibrium path: kinematics, ν* and the solver's work do not depend on φ
    np.testing.assert_allclose(b["displacement"].values, a["displacement"].values, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b["composite_poisson_ratio"].values[1:], a["composite_poisson_ratio"].values[1:],
                               rtol=1e-10)
    np.testing.assert_array_equal(b["newton_iterations"].values, a["newton_iterations"].values)
    # (the RVE factorization counts are not compared: the macroscopic iterates differ at round-off, and an RVE
    # that creeps through a long damped tail turns that into a few more or fewer iterations — measured here:
    # up to 10 % per step — while reaching the same equilibrium to its tolerance)
    # L = sqrt(ℓ π r² / φ): the RVE edge grows as φ^(-1/2)
    np.testing.assert_allclose(float(b["rve_edge_mean_um"]), float(a["rve_edge_mean_um"]) / np.sqrt(ratio),
                               rtol=1e-12)


def test_calibrated_run_has_the_target_modulus(acellular_runs, mesh, pool):
    """φ from one reference run (φ_ref = 0.04), then the run at that φ: its tangent modulus at 10 % is the
    target (the identity above makes it exact up to the solver's round-off)."""
    target = 0.5 * float(acellular_runs[0.04]["E_tangent_kPa"])  # any target on the scale of the run
    record = calibrate([acellular_runs[0.04]], target, 0.10)
    assert record["fiber_volume_fraction"] == pytest.approx(0.02, rel=1e-12)  # φ_ref · target / E_ref = 0.04/2
    calibrated = run_network(spec(record["fiber_volume_fraction"]), 2, mesh, pool)
    e = tangent_modulus_at(calibrated["engineering_strain"].values, calibrated["composite_stress_11"].values, 0.10)
    assert e == pytest.approx(target, rel=1e-9)


# ----------------------------------------------------------------------------- the derived φ
def _fake_run(seed, stresses, strains=(0.0, 0.025, 0.05, 0.075, 0.10), phi=0.04, name="rigid_network_00"):
    s = CaseSpec(name=name, matrix="network", cell="none", mesh="m", fiber_volume_fraction=phi, **BASE)
    return xr.Dataset({"engineering_strain": ("step", np.array(strains)),
                       "composite_stress_11": ("step", np.array(stresses, dtype=float))},
                      attrs={"case_spec": s.to_json(), "seed": seed, "netfem_source_revision": "abc"})


def test_volume_fraction_from_the_mean_over_seeds():
    # tangents at 10 %: (1.0 - 0.5) / 0.025 = 20 and (1.25 - 0.5) / 0.025 = 30 kPa → mean 25; φ = 0.04 · 10 / 25
    runs = [_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0]), _fake_run(2, [0, 0.1, 0.2, 0.5, 1.25])]
    record = calibrate(runs, 10.0, 0.10, total_lengths={1: [100.0, 200.0], 2: [150.0]})
    assert record["reference_tangent_modulus_kPa"] == {"1": pytest.approx(20.0), "2": pytest.approx(30.0)}
    assert record["reference_tangent_modulus_mean_kPa"] == pytest.approx(25.0)
    assert record["fiber_volume_fraction"] == pytest.approx(0.016)
    # L = sqrt(ℓ π r² / φ) in µm, mean over the networks: (100 nm)² π ℓ / φ
    expect = np.mean(np.sqrt(np.array([100.0, 200.0, 150.0]) * np.pi * 100.0 ** 2 / 0.016)) / 1e3
    assert record["rve_edge_um"] == pytest.approx(expect, rel=1e-12)
    # tangent at an earlier step: (0.5 - 0.2) / 0.025 = 12
    assert tangent_modulus_at([0, 0.025, 0.05, 0.075, 0.10], [0, 0.1, 0.2, 0.5, 1.0], 0.075) == pytest.approx(12.0)


@pytest.mark.parametrize("runs, message", [
    ([], "at least one reference run"),
    ([_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0]), _fake_run(1, [0, 0.1, 0.2, 0.5, 1.0])], "repeat a seed"),
    ([_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0]), _fake_run(2, [0, 0.1, 0.2, 0.5, 1.0], phi=0.05)], "differ in"),
    ([_fake_run(1, [0, 0.1, 0.2, 0.5, 0.2])], "not positive"),
])
def test_calibration_rejects_inconsistent_runs(runs, message):
    with pytest.raises(ValueError, match=message):
        calibrate(runs, 10.0, 0.10)


@pytest.mark.parametrize("target, at, message", [
    (0.0, 0.10, "positive finite"), (float("nan"), 0.10, "positive finite"), (10.0, 0.06, "not the strain"),
    (10.0, 0.2, "not the strain"), (10.0, float("nan"), "positive finite"),
])
def test_calibration_rejects_bad_targets(target, at, message):
    with pytest.raises(ValueError, match=message):
        calibrate([_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0])], target, at)


def test_calibrated_fraction_must_stay_below_one():
    with pytest.raises(ValueError, match="outside"):
        calibrated_volume_fraction(0.5, [1.0, 1.0], 10.0)
    assert load_step_of_strain([0, 0.05, 0.1], 0.1) == 2


def test_fiber_scale_file_round_trip_and_corrupt_file(tmp_path):
    record = calibrate([_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0])], 10.0, 0.10)
    path = write_fiber_scale(record, tmp_path / "fiber_scale.json")
    assert read_fiber_scale(path) == json.loads(json.dumps(record))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        read_fiber_scale(bad)
    bad.write_text(json.dumps({**record, "fiber_volume_fraction": 1.5}))
    with pytest.raises(ValueError, match="fiber_volume_fraction"):
        read_fiber_scale(bad)
    with pytest.raises(FileNotFoundError, match="missing.json"):
        read_fiber_scale(tmp_path / "missing.json")


# ----------------------------------------------------------------------------- configuration
def _config(**calibration):
    return {
        "seeds": [1, 2],
        "fiber": {"calibration": {"target_tangent_modulus_kPa": 10.0, "at_strain": 0.10, **calibration}},
        "meshes": {"cell05": {"cell_fraction": 0.05, "resolution": "coarse"}},
        "cases": {"rigid_network_00": {"matrix": "network", "cell": "none", "mesh": "cell05"},
                  "rigid_network_05": {"matrix": "network", "cell": "rigid", "mesh": "cell05"},
                  "own_phi": {"matrix": "network", "cell": "rigid", "mesh": "cell05", "fiber_volume_fraction": 0.03},
                  "rigid_linear_00": {"matrix": "linear", "cell": "none"}},
    }


def test_config_marks_the_calibrated_cases():
    config = validate_config(_config())
    assert case_spec(config, "rigid_network_05").calibrated
    assert case_spec(config, "rigid_network_05").fiber_volume_fraction is None
    assert not case_spec(config, "own_phi").calibrated           # a case's own φ is kept
    assert case_spec(config, "rigid_linear_00").fiber_volume_fraction == 0.04  # continuum: unused
    ref = reference_spec(config)
    assert (ref.name, ref.fiber_volume_fraction, ref.calibrated) == ("rigid_network_00", 0.04, False)


@pytest.mark.parametrize("change, key", [
    ({"target_tangent_modulus_kPa": 0.0}, "fiber.calibration.target_tangent_modulus_kPa"),
    ({"target_tangent_modulus_kPa": -3.0}, "fiber.calibration.target_tangent_modulus_kPa"),
    ({"target_tangent_modulus_kPa": float("nan")}, "fiber.calibration.target_tangent_modulus_kPa"),
    ({"target_tangent_modulus_kPa": float("inf")}, "fiber.calibration.target_tangent_modulus_kPa"),
    ({"at_strain": 0.12}, "fiber.calibration.at_strain"),       # beyond the final stretch 1.10
    ({"at_strain": 0.0}, "fiber.calibration.at_strain"),
    ({"at_strain": float("nan")}, "fiber.calibration.at_strain"),
    ({"at_strain": 0.0725}, "fiber.calibration.at_strain"),     # between two load steps (0.005 apart)
    ({"case": "nowhere"}, "fiber.calibration.case"),
    ({"case": "rigid_network_05"}, "fiber.calibration.case"),   # has a cell
    ({"case": "rigid_linear_00"}, "fiber.calibration.case"),    # not a network
    ({"color": "red"}, "fiber.calibration.color"),
])
def test_bad_calibration_is_rejected_naming_the_key(change, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate_config(_config(**change))


def test_the_calibration_case_must_scale_with_phi():
    """The Eq. (5) body force scales with l/L and L with φ^(-1/2): such a case's stresses are not ∝ φ."""
    config = _config()
    config["cases"]["rigid_network_00"].update(eq5_correction=True, eq5_macro_length_um=5.0)
    with pytest.raises(ConfigError, match=r"cases\.rigid_network_00\.eq5_correction"):
        validate_config(config)


def test_the_config_and_calibrate_agree_on_what_a_load_step_is():
    """One criterion: a strain the configuration accepts is one `netfem calibrate` finds (3 steps to 10 %)."""
    config = _config(at_strain=0.03333333)
    config["loading"] = {"final_stretch": 1.10, "n_steps": 3}
    with pytest.raises(ConfigError, match=r"fiber\.calibration\.at_strain"):
        validate_config(config)
    config = _config(at_strain=0.1 / 3)
    config["loading"] = {"final_stretch": 1.10, "n_steps": 3}
    validate_config(config)
    assert load_step_of_strain(np.arange(4) * (0.1 / 3), 0.1 / 3) == 1


def test_calibration_needs_both_keys():
    config = _config()
    del config["fiber"]["calibration"]["at_strain"]
    with pytest.raises(ConfigError, match=r"fiber\.calibration\.at_strain"):
        validate_config(config)


# ----------------------------------------------------------------------------- reaching the runs
def test_calibrated_spec_needs_the_file_and_records_it(tmp_path, mesh, pool, acellular_runs):
    s = spec(None)
    with pytest.raises(ValueError, match="fiber-scale"):
        run_case(s, 2, mesh=mesh, pool=pool)
    record = calibrate([acellular_runs[0.04]], 0.4 * float(acellular_runs[0.04]["E_tangent_kPa"]), 0.10)
    scale = write_fiber_scale(record, tmp_path / "fiber_scale.json")
    write_pool(pool, tmp_path / "pool.nc")
    out = tmp_path / "run.nc"
    with pytest.raises(ValueError, match="--fiber-scale"):
        run_to_files(s, 2, out, mesh=mesh, pool_file=tmp_path / "pool.nc")
    run_to_files(s, 2, out, mesh=mesh, pool_file=tmp_path / "pool.nc", fiber_scale=scale, paraview=False)
    ds = xr.load_dataset(out)
    used = json.loads(ds.attrs["case_spec"])["fiber_volume_fraction"]
    assert used == pytest.approx(0.016, rel=1e-12) and used == record["fiber_volume_fraction"]
    assert json.loads(ds.attrs["fiber_scale_calibration"])["fiber_volume_fraction"] == used
    # the run is the φ = 0.016 run of the identity test (same spec apart from the name of φ's source)
    np.testing.assert_allclose(ds["composite_stress_11"].values, acellular_runs[0.016]["composite_stress_11"].values,
                               rtol=1e-12)


def test_calibrate_command(tmp_path, acellular_runs):
    paths = []
    for seed in (1, 2):
        run = acellular_runs[0.04].copy()
        run.attrs = {**run.attrs, "seed": seed}
        paths.append(tmp_path / f"seed-{seed}.nc")
        run.to_netcdf(paths[-1])
    out = tmp_path / "fiber_scale.json"
    target = 0.25 * float(acellular_runs[0.04]["E_tangent_kPa"])
    assert cli_main(["calibrate", "--runs", *map(str, paths), "--target-kPa", str(target), "--at-strain", "0.1",
                     "--out", str(out)]) == 0
    assert read_fiber_scale(out)["fiber_volume_fraction"] == pytest.approx(0.01, rel=1e-12)
    # a reference run copied over another seed's file is refused, naming it
    copied = tmp_path / "seed-7.nc"
    copied.write_bytes(paths[0].read_bytes())
    assert cli_main(["calibrate", "--runs", str(copied), "--target-kPa", "10", "--at-strain", "0.1",
                     "--out", str(tmp_path / "y.json")]) == 2
    assert not (tmp_path / "y.json").exists()
    (tmp_path / "broken.nc").write_bytes(b"\x89HDF\r\n\x1a\n truncated")
    assert cli_main(["calibrate", "--runs", str(tmp_path / "broken.nc"), "--target-kPa", "10", "--at-strain",
                     "0.1", "--out", str(tmp_path / "x.json")]) == 2
    assert not (tmp_path / "x.json").exists()


def test_workflow_feeds_the_calibration_to_the_network_runs(tmp_path):
    """Through Snakemake (dry run of the paper's config): the reference runs are made at the reference φ
    without a calibration file, the calibrate rule reads them, and every calibrated network run (and no
    continuum run, and no case with its own φ) gets ``--fiber-scale`` with the calibration file as input."""
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    from test_config import REPO, _copy_workflow

    _copy_workflow(tmp_path)
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg["cases"]["own_phi"] = {"matrix": "network", "cell": "rigid", "mesh": "cell10", "fiber_volume_fraction": 0.03}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    targets = ["results/runs/rigid_network_10/seed-2.nc", "results/runs/rigid_linear_10/seed-1.nc",
               "results/runs/own_phi/seed-1.nc"]
    proc = subprocess.run([str(Path(sys.executable).with_name("snakemake")), *targets, "-n", "-p", "-j1",
                           "--configfile", "c.yaml"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout + proc.stderr
    commands = [line.split("Shell command: ", 1)[-1] for line in out.splitlines()]
    commands = [c for c in commands if c.lstrip().startswith("netfem ")]
    runs = {c.split("--out ")[1].split()[0]: c for c in commands if c.lstrip().startswith("netfem run")}
    assert "--fiber-scale results/calibration/fiber_scale.json" in runs["results/runs/rigid_network_10/seed-2.nc"]
    assert "--fiber-scale" not in runs["results/runs/rigid_linear_10/seed-1.nc"]
    assert "--fiber-scale" not in runs["results/runs/own_phi/seed-1.nc"]
    for seed in (1, 2, 3):  # one reference run per seed, at φ_ref = 0.04, without the file
        ref = runs[f"results/calibration/runs/rigid_network_00/seed-{seed}.nc"]
        assert "--fiber-scale" not in ref and '"fiber_volume_fraction": 0.04' in ref
    calibrate_cmd = [c for c in commands if c.lstrip().startswith("netfem calibrate")]
    assert len(calibrate_cmd) == 1 and "--target-kPa 10.0 --at-strain 0.1 " in calibrate_cmd[0]


def test_runnable_spec_resolves_the_calibration_outside_the_workflow(tmp_path):
    """Benchmarks and notebooks run a case of a calibrated study: its φ from the calibration file when the
    study has one, else the reference φ (the same equilibria and cost for an all-network case)."""
    from netfem.study.cases import runnable_spec

    config = validate_config(_config())
    config["results_dir"] = str(tmp_path)
    assert runnable_spec(config, "rigid_network_05").fiber_volume_fraction == 0.04
    assert runnable_spec(config, "own_phi").fiber_volume_fraction == 0.03
    record = calibrate([_fake_run(1, [0, 0.1, 0.2, 0.5, 1.0])], 10.0, 0.10)  # tangent 20 kPa → φ = 0.02
    write_fiber_scale(record, tmp_path / "calibration" / "fiber_scale.json")
    assert runnable_spec(config, "rigid_network_05").fiber_volume_fraction == pytest.approx(0.02)
