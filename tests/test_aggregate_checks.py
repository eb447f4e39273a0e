"""``aggregate_runs`` uses a run file only when it is the run its path and the configuration describe, and
names any file it cannot use with what to do; ``netfem aggregate`` turns that into a one-line error, exit 2.

The specification (netfem.analysis.dataset.check_run): a run file's global attributes ``case`` and ``seed``
must be its path's, its ``case_spec`` the config's ``case_spec(config, case).to_json()``; the one allowed
difference is the φ of a calibrated case (None in the config, the calibrated number in the run), which must
be finite in (0, 1) and the same for every seed. Run files from tests/tiny_study.py.
"""

from __future__ import annotations

import copy
import json
import logging
import re
import shutil

import netCDF4
import pytest
import xarray as xr

import tiny_study
from netfem.analysis.dataset import REMEDY, aggregate_runs, run_file
from netfem.study.cases import case_spec
from netfem.study.config import validate_config

CASES = tiny_study.CASES


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return tiny_study.write_runs(root), root


@pytest.fixture(scope="module")
def pristine_calibrated(tmp_path_factory):
    root = tmp_path_factory.mktemp("calibrated-runs")
    return tiny_study.write_runs(root, calibrated_phi=0.05), root


def _copy(src, tmp_path):
    results = tmp_path / "results"
    shutil.copytree(src, results)
    return results


@pytest.fixture
def runs(pristine, tmp_path):
    """(config, a results directory of the tiny study's runs that the test may damage)."""
    config, root = pristine
    return copy.deepcopy(config), _copy(root, tmp_path)


@pytest.fixture
def calibrated_runs(pristine_calibrated, tmp_path):
    config, root = pristine_calibrated
    return copy.deepcopy(config), _copy(root, tmp_path)


def _set_spec(path, **changes):
    """Rewrite fields of the run file's case_spec attribute in place (what another run would hold)."""
    with netCDF4.Dataset(path, "r+") as nc:
        spec = json.loads(nc.getncattr("case_spec"))
        spec.update(changes)
        nc.setncattr("case_spec", json.dumps(spec, sort_keys=True))


def _cli(config, results, out, caplog, capfd) -> tuple[int, str]:
    """Exit code of ``netfem aggregate`` and its one error line; asserts that nothing else was printed
    (no Python traceback, no HDF5 diagnostics: capfd sees the C libraries' output too)."""
    from netfem.cli import main

    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="netfem"):
        rc = main(["aggregate", "--config-json", json.dumps(config), "--results", str(results), "--out", str(out)])
    err = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    printed = capfd.readouterr()
    assert "Traceback" not in printed.err + printed.out and "HDF5" not in printed.err + printed.out, printed
    assert len(err) <= 1, err
    return rc, err[0] if err else ""


def test_the_tiny_study_aggregates(runs):
    config, results = runs
    ds = aggregate_runs(config, CASES, results)
    assert ds["has_run"].sum().item() == 4


# ================================================================== copied or renamed files

def test_a_seed_copied_over_another_is_rejected(runs, tmp_path, caplog, capfd):
    config, results = runs
    target = run_file(results, "net10", 1)
    shutil.copy(run_file(results, "net10", 2), target)
    with pytest.raises(ValueError, match=re.escape(f"{target} holds seed 2, not 1")):
        aggregate_runs(config, CASES, results)
    out = tmp_path / "study.nc"
    rc, line = _cli(config, results, out, caplog, capfd)
    assert rc == 2 and f"{target} holds seed 2" in line and REMEDY in line and "\n" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]      # nothing written, no temporary left


def test_a_case_copied_over_another_is_rejected(runs):
    config, results = runs
    target = run_file(results, "lin10", 1)
    shutil.copy(run_file(results, "lin00", 1), target)
    with pytest.raises(ValueError, match=re.escape(f"{target} holds case 'lin00', not 'lin10'")):
        aggregate_runs(config, CASES, results)


def test_a_run_of_another_configuration_is_rejected(runs):
    config, results = runs
    changed = copy.deepcopy(config)
    changed["continuum"]["G_m_kPa"] = 2 * config["continuum"]["G_m_kPa"]
    changed = validate_config(changed)
    g_file, g_config = config["continuum"]["G_m_kPa"], changed["continuum"]["G_m_kPa"]
    path = run_file(results, "lin00", 1)                                    # the first run read
    with pytest.raises(ValueError, match=re.escape(f"{path} is not the run of case 'lin00' that the config "
                                                   f"describes: its case_spec has G_m_kPa = {json.dumps(g_file)} "
                                                   f"in the file, {json.dumps(g_config)} in the config")):
        aggregate_runs(changed, CASES, results)


def test_a_fixed_volume_fraction_must_be_the_configs(runs):
    """φ is exempt only for a calibrated case: here the config gives it (fiber.volume_fraction)."""
    config, results = runs
    path = run_file(results, "net10", 2)
    _set_spec(path, fiber_volume_fraction=0.05)
    phi = json.dumps(config["fiber"]["volume_fraction"])
    with pytest.raises(ValueError, match=re.escape(f"{path} is not the run of case 'net10'") + ".*"
                       + re.escape(f"fiber_volume_fraction = 0.05 in the file, {phi} in the config")):
        aggregate_runs(config, CASES, results)


def test_a_spec_with_an_extra_field_is_rejected(runs):
    config, results = runs
    path = run_file(results, "lin10", 1)
    _set_spec(path, threads=2)                                              # not part of a run's identity
    with pytest.raises(ValueError, match=re.escape(f"{path}") + ".*threads = 2 in the file, \\(absent\\) in the config"):
        aggregate_runs(config, CASES, results)


def test_a_netcdf_file_that_is_no_run_is_rejected(runs):
    config, results = runs
    path = run_file(results, "lin00", 1)
    xr.Dataset({"x": ("step", [0.0, 1.0, 2.0])}).to_netcdf(path)
    with pytest.raises(ValueError, match=re.escape(f"{path}: no global attribute 'case', so not a netfem run file")):
        aggregate_runs(config, CASES, results)


# ================================================================== calibrated φ

def test_the_calibrated_volume_fraction_is_the_runs(calibrated_runs):
    config, results = calibrated_runs
    assert json.loads(case_spec(config, "net10").to_json())["fiber_volume_fraction"] is None  # left to the runs
    ds = aggregate_runs(config, CASES, results)
    assert ds["fiber_volume_fraction"].sel(case="net10").item() == 0.05


def test_calibrated_seeds_must_agree(calibrated_runs):
    config, results = calibrated_runs
    (results / "calibration" / "fiber_scale.json").unlink()   # the seeds against each other, not the file
    path = run_file(results, "net10", 2)
    _set_spec(path, fiber_volume_fraction=0.06)
    with pytest.raises(ValueError, match=re.escape(f"{path}: calibrated fiber volume fraction 0.06 differs from the "
                                                   f"0.05 of {run_file(results, 'net10', 1)}")):
        aggregate_runs(config, CASES, results)


@pytest.mark.parametrize("phi", [1.5, 0.0, float("nan"), "0.05", None])   # None: a run made without calibration
def test_a_calibrated_volume_fraction_must_be_in_0_1(calibrated_runs, phi):
    config, results = calibrated_runs
    path = run_file(results, "net10", 1)
    _set_spec(path, fiber_volume_fraction=phi)
    with pytest.raises(ValueError, match=re.escape(f"{path}: the calibrated fiber_volume_fraction of its case_spec "
                                                   f"is {phi!r}, not a finite number in (0, 1)")):
        aggregate_runs(config, CASES, results)


# ================================================================== damaged and missing files

def test_a_truncated_file_is_named_with_what_to_do(runs, tmp_path, caplog, capfd):
    config, results = runs
    path = run_file(results, "lin10", 1)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])                                # an interrupted copy
    with pytest.raises(ValueError, match=re.escape(f"{path}: not a readable netCDF run file, damaged or "
                                                   "incomplete") + ".*" + re.escape(
                                                       "delete it and rerun, or snakemake --rerun-incomplete")):
        aggregate_runs(config, CASES, results)
    rc, line = _cli(config, results, tmp_path / "study.nc", caplog, capfd)
    assert rc == 2 and str(path) in line and "--rerun-incomplete" in line and "\n" not in line


def test_a_file_that_is_not_netcdf_is_named(runs):
    config, results = runs
    path = run_file(results, "net10", 2)
    path.write_text("not a netCDF file\n")
    with pytest.raises(ValueError, match=re.escape(f"{path}: not a readable netCDF run file")):
        aggregate_runs(config, CASES, results)


def test_a_missing_file_is_named(runs, tmp_path, caplog, capfd):
    config, results = runs
    path = run_file(results, "net10", 2)
    path.unlink()
    with pytest.raises(FileNotFoundError, match=re.escape(f"case 'net10', seed 2: {path}")):
        aggregate_runs(config, CASES, results)
    rc, line = _cli(config, results, tmp_path / "study.nc", caplog, capfd)
    assert rc == 2 and str(path) in line


def test_a_bad_config_json_is_named(runs, tmp_path, caplog, capfd):
    from netfem.cli import main

    _, results = runs
    with caplog.at_level(logging.ERROR, logger="netfem"):
        rc = main(["aggregate", "--config-json", "{not json", "--results", str(results),
                   "--out", str(tmp_path / "study.nc")])
    assert rc == 2 and any("--config-json is not valid JSON" in r.getMessage() for r in caplog.records)


def test_figures_check_the_run_files_they_read(runs):
    """The field maps read run files beside the study dataset: a file copied over another after the
    aggregation is rejected there too, naming it."""
    from netfem.analysis.figures._data import open_run as figure_run

    config, results = runs
    study = aggregate_runs(config, CASES, results)
    assert figure_run(study, results, "net10").attrs["seed"] == 1
    target = run_file(results, "net10", 1)
    shutil.copy(run_file(results, "net10", 2), target)
    with pytest.raises(ValueError, match=re.escape(f"{target} holds seed 2, not 1")):
        figure_run(study, results, "net10")


def test_the_study_has_one_calibrated_phi(calibrated_runs, tmp_path):
    """Every calibrated run must hold the calibration file's φ: runs left from another calibration (made under
    another fiber_scale.json) are named, not aggregated beside the new ones."""
    from netfem.study.calibration import write_fiber_scale

    config, results = calibrated_runs
    path = results / "calibration" / "fiber_scale.json"
    good = tiny_study.calibration_record(config, 0.05)
    aggregate_runs(config, CASES, results)
    write_fiber_scale({**good, "fiber_volume_fraction": 0.02}, path)
    with pytest.raises(ValueError, match=re.escape(f"it was made from another fiber_scale than the workflow says "
                                                   f"it comes from")):
        aggregate_runs(config, CASES, results)
    for run in (results / "runs" / "net10").glob("*.nc"):   # files written before runs recorded their inputs
        _edit(run, lambda ds: ds.attrs.pop("inputs"))
    with pytest.raises(ValueError, match="not of one calibration"):
        aggregate_runs(config, CASES, results)


@pytest.mark.parametrize("field, key, value", [
    ("target_tangent_modulus_kPa", "fiber.calibration.target_tangent_modulus_kPa", 12.0),
    ("at_strain", "fiber.calibration.at_strain", 0.05),
    ("fiber_radius_nm", "fiber.radius_nm", 50.0),
])
def test_a_stale_calibration_is_refused_naming_the_field(calibrated_runs, field, key, value):
    """A calibration made for another target, strain or fiber radius than the configuration's is never used:
    the configuration changed after the calibration ran (the workflow reruns it; a hand-run command refuses)."""
    from netfem.study.calibration import write_fiber_scale

    config, results = calibrated_runs
    path = results / "calibration" / "fiber_scale.json"
    write_fiber_scale({**tiny_study.calibration_record(config, 0.05), field: value}, path)
    with pytest.raises(ValueError, match=re.escape(f"{path} is a stale calibration: it was made for {field} = "
                                                   f"{value!r}, the configuration has {key} = ")):
        aggregate_runs(config, CASES, results)


def test_a_calibration_of_another_reference_spec_is_refused(calibrated_runs):
    """The reference runs' spec (A, B, mesh, steps) is part of what the calibration was made for."""
    from netfem.study.calibration import write_fiber_scale

    config, results = calibrated_runs
    record = tiny_study.calibration_record(config, 0.05)
    record["reference_case_spec"]["A_matrix_nN"] = 3400.0
    write_fiber_scale(record, results / "calibration" / "fiber_scale.json")
    with pytest.raises(ValueError, match=r"stale calibration: its reference runs had A_matrix_nN = 3400\.0 "
                                         r"\(the configuration: 340\.0\)"):
        aggregate_runs(config, CASES, results)



# ------------------------------------------------------------------ what a run file holds (RUN_VARIABLES)

def _edit(path, edit):
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    edit(ds)
    path.unlink()
    ds.to_netcdf(path)


def test_a_run_without_a_variable_of_its_kind_is_refused(runs):
    # the network cell's run without its composite stress: aggregating it would report the case with n = 1
    config, results = runs
    path = run_file(results, "net10", 2)
    _edit(path, lambda ds: ds.__delitem__("composite_stress_11"))
    with pytest.raises(ValueError, match=re.escape(f"{path}: no variable composite_stress_11 (a run of case 'net10' "
                                                   "holds it)")):
        aggregate_runs(config, CASES, results)


def test_the_variables_of_each_kind_of_case(pristine):
    from netfem.analysis.dataset import RUN_VARIABLES, required_run_variables

    config, _ = pristine
    law, rigid, cell = (required_run_variables(case_spec(config, c)) for c in ("lin00", "lin10", "net10"))
    assert set(law) == set(RUN_VARIABLES["uniaxial"])
    assert set(rigid) == set(RUN_VARIABLES["uniaxial"]) | set(RUN_VARIABLES["meshed"])
    assert set(cell) == set(rigid) | set(RUN_VARIABLES["network"]) | set(RUN_VARIABLES["network cell"]) | set(RUN_VARIABLES["stretched network cell"])


def test_a_curve_with_a_hole_names_the_step(runs):
    # NaN at step 1 and finite at step 2: not a run that stopped (whose steps are NaN from some step on)
    config, results = runs
    path = run_file(results, "net10", 1)

    def hole(ds):
        v = ds["composite_stress_11"].values.copy()
        v[1] = float("nan")
        ds["composite_stress_11"].values = v

    _edit(path, hole)
    with pytest.raises(ValueError, match=re.escape(f"{path}: variable composite_stress_11 is not finite at step 1 "
                                                   "but is again at step 2")):
        aggregate_runs(config, CASES, results)


def test_a_nan_stress_in_a_matrix_element_names_step_and_element(runs):
    config, results = runs
    path = run_file(results, "net10", 1)
    with xr.open_dataset(path) as ds:
        matrix = [int(e) for e in (ds["element_region"].values == 0).nonzero()[0]]

    def nan(ds):
        v = ds["gauss_stress"].values.copy()
        v[2, matrix[3], 0, 1, 1] = float("nan")
        ds["gauss_stress"].values = v

    _edit(path, nan)
    with pytest.raises(ValueError, match=re.escape(f"{path}: variable gauss_stress is not finite at step 2, matrix "
                                                   f"element {matrix[3]}")):
        aggregate_runs(config, CASES, results)


# ------------------------------------------------------------------ the study file vouches for its own data

def test_an_edited_or_truncated_study_is_named_never_analysed(runs, tmp_path, caplog):
    import numpy as np

    from netfem.analysis.dataset import CONTENT_ATTR, write_study
    from netfem.commands._util import load_study
    from netfem.provenance import content_sha256

    config, results = runs
    study = tmp_path / "study.nc"
    write_study(aggregate_runs(config, CASES, results), study)
    ds = load_study(study)                                   # as written: accepted
    assert ds.attrs[CONTENT_ATTR] == content_sha256(ds)
    # one value edited in place (the attributes untouched)
    with netCDF4.Dataset(study, "a") as nc:
        v = nc["composite_stress_11"]
        v[1, 0, 2] = np.asarray(v[1, 0, 2]) + 1.0
    with pytest.raises(ValueError, match=re.escape(f"{study}: its data are not what was written (content_sha256")):
        load_study(study)
    # truncated (an interrupted copy)
    write_study(aggregate_runs(config, CASES, results), study)
    data = study.read_bytes()
    study.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=re.escape(f"{study}: not a readable study dataset, damaged or incomplete")):
        load_study(study)
    # a study written before the hash: read, with a warning that names it
    ds = aggregate_runs(config, CASES, results)
    ds.to_netcdf(tmp_path / "old.nc")
    with caplog.at_level(logging.WARNING):
        load_study(tmp_path / "old.nc")
    assert f"{tmp_path / 'old.nc'}: written before studies carried a content hash" in caplog.text


def test_the_content_hash_ignores_wall_clock_and_history(runs, tmp_path):
    from netfem.provenance import content_sha256

    config, results = runs
    a = aggregate_runs(config, CASES, results)
    b = a.copy(deep=True)
    b.attrs["history"] = "another day"
    b["netfem_source_revision"].values = b["netfem_source_revision"].values.astype(object) + "+modified"
    assert "measurement" in b["step_time_s"].attrs           # a wall-clock measurement of every run
    b["step_time_s"].values = b["step_time_s"].values * 2.0
    assert content_sha256(a) == content_sha256(b)
    b["composite_stress_11"] = b["composite_stress_11"] * (1 + 1e-15)
    assert content_sha256(a) != content_sha256(b)


def test_aggregate_config_finds_runs_where_its_results_dir_puts_them(runs, tmp_path, monkeypatch):
    import yaml

    from netfem.cli import main

    config, results = runs
    text = {k: v for k, v in config.items() if k != "results_dir"}
    (tmp_path / "study.yaml").write_text(yaml.safe_dump({**text, "results_dir": str(results)}))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)                       # no results/ here: only the config says where the runs are
    assert main(["aggregate", "--config", str(tmp_path / "study.yaml")]) == 0
    assert (results / "study.nc").is_file() and not (elsewhere / "results").exists()
