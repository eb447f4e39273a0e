"""Every result traceable to its inputs (netfem.study.lineage, `netfem provenance`).

What is asserted is identity, not numbers: a content hash is a function of a file's content (variables and
non-provenance attributes), so rebuilding a file from the same inputs keeps it and any changed input value
changes it; a reader that recomputes the hash of the input the workflow names and compares it with the one the
file recorded finds every file made from another input. The tiny study (tests/tiny_study.py) holds real
continuum runs and network runs written by the run writer, with their mesh and pool files.
"""

import json
import logging
import re
import shutil

import netCDF4
import numpy as np
import pytest
import tiny_study
import yaml

from netfem.analysis.dataset import aggregate_runs, run_file
from netfem.cli import main as cli_main
from netfem.study.lineage import INPUTS_ATTR, file_sha256, mesh_sha256

CASES = tiny_study.CASES


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    root = tmp_path_factory.mktemp("lineage")
    return tiny_study.write_runs(root), root


@pytest.fixture
def study(pristine, tmp_path):
    config, root = pristine
    results = tmp_path / "results"
    shutil.copytree(root, results)
    return config, results


def _inputs(path) -> dict:
    with netCDF4.Dataset(path) as nc:
        return json.loads(nc.getncattr(INPUTS_ATTR))


def _cli(args, caplog) -> tuple[int, str]:
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="netfem"):
        rc = cli_main([str(a) for a in args])
    return rc, " ".join(r.getMessage() for r in caplog.records)


# ------------------------------------------------------------------------------ content hashes

def test_a_rebuilt_pool_keeps_its_hash_and_another_seed_has_another(tmp_path):
    """Generation is deterministic in the seed (SeedSequence([seed, k])): the same pool written twice differs
    only in its history, which is provenance; another seed's networks differ."""
    from netfem.network.pool import generate_pool, write_pool

    a = write_pool(generate_pool(1, 2), tmp_path / "a.nc")
    b = write_pool(generate_pool(1, 2), tmp_path / "b.nc")
    with netCDF4.Dataset(a, "a") as nc:
        nc.setncattr("history", "rebuilt on another day")
    c = write_pool(generate_pool(2, 2), tmp_path / "c.nc")
    assert file_sha256(a) == file_sha256(b) != file_sha256(c)


def test_a_mesh_file_hashes_as_the_mesh_it_holds_and_a_moved_node_changes_it(tmp_path):
    from netfem.mesh.io import read_mesh, write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    mesh = build_cell_mesh("t", 0.10, 2, 1, 3)
    write_mesh(mesh, tmp_path / "t.msh")
    assert file_sha256(tmp_path / "t.msh") == mesh_sha256(mesh) == mesh_sha256(read_mesh(tmp_path / "t.msh"))
    mesh.nodes[5, 0] += 1e-12
    assert mesh_sha256(mesh) != file_sha256(tmp_path / "t.msh")


def test_a_run_records_the_hashes_of_its_mesh_and_pool(study):
    config, results = study
    for case, seed in (("lin10", 1), ("net10", 1), ("net10", 2)):
        recorded = _inputs(run_file(results, case, seed))
        assert recorded["mesh"] == file_sha256(results / "meshes" / "t.msh")
        if case == "net10":
            assert recorded["pool"] == file_sha256(results / "networks" / f"pool-{seed}.nc")
    assert _inputs(run_file(results, "lin00", 1)) == {}   # the constitutive law reads no file


# ------------------------------------------------------------------------------ aggregate checks

def test_a_run_made_from_another_seeds_pool_is_refused_with_both_hashes(study):
    """The run of seed 1 made from pool 2 (`netfem run --seed 1 --pool pool-2.nc` before the seed check)."""
    config, results = study
    path = run_file(results, "net10", 1)
    other = file_sha256(results / "networks" / "pool-2.nc")
    with netCDF4.Dataset(path, "a") as nc:
        nc.setncattr(INPUTS_ATTR, json.dumps({**_inputs(path), "pool": other}))
    own = file_sha256(results / "networks" / "pool-1.nc")
    with pytest.raises(ValueError) as err:
        aggregate_runs(config, CASES, results)
    message = str(err.value)
    assert message.startswith(f"{path}: inputs.pool = {other[:16]}… recorded, but {results}/networks/pool-1.nc has "
                              f"content sha256 {own[:16]}…"), message
    assert f"snakemake --forcerun {path}" in message


def test_a_run_on_a_rebuilt_mesh_of_other_numbers_is_refused(study):
    """The mesh rebuilt with another resolution after the runs: the runs are of the old mesh."""
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    config, results = study
    write_mesh(build_cell_mesh("t", 0.10, 2, 1, 4), results / "meshes" / "t.msh")
    with pytest.raises(ValueError, match=r"lin10/seed-1\.nc: inputs\.mesh = .* it was made from another mesh"):
        aggregate_runs(config, CASES, results)


def test_a_rebuilt_pool_of_the_same_seed_is_accepted(study):
    from netfem.network.pool import generate_pool, write_pool

    config, results = study
    write_pool(generate_pool(2, 2), results / "networks" / "pool-2.nc")   # new history, same networks
    aggregate_runs(config, CASES, results)


def test_the_study_records_the_hash_of_every_run(study):
    config, results = study
    ds = aggregate_runs(config, CASES, results)
    record = json.loads(ds.attrs[INPUTS_ATTR])
    assert sorted(record) == ["run:lin00/seed-1", "run:lin10/seed-1", "run:net10/seed-1", "run:net10/seed-2"]
    assert record["run:net10/seed-2"] == file_sha256(run_file(results, "net10", 2))


def test_netfem_run_refuses_another_seeds_pool(tmp_path, caplog):
    from netfem.network.pool import generate_pool, write_pool

    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    pool = write_pool(generate_pool(3, 2), tmp_path / "pool-3.nc")
    write_mesh(build_cell_mesh("t", 0.10, 2, 1, 3), tmp_path / "t.msh")
    spec = ('{"A_matrix_nN": 340.0, "B": 2.5, "cell": "none", "eq5_correction": false, "fiber_radius_nm": 100.0, '
            '"fiber_volume_fraction": 0.04, "final_stretch": 1.1, "matrix": "network", "mesh": "t", '
            '"n_steps": 2, "name": "net", "sweep": ""}')
    rc, message = _cli(["run", "--spec", spec, "--seed", 1, "--pool", pool, "--mesh-file", tmp_path / "t.msh",
                        "--out", tmp_path / "run.nc"], caplog)
    assert rc == 2 and f"{pool} is the network pool of seed 3, not of seed 1" in message, message
    assert not (tmp_path / "run.nc").exists()


def test_netfem_run_config_refuses_a_stale_calibration(tmp_path, caplog):
    """The configuration's target changed after the calibration ran: the run is refused before it starts."""
    from netfem.study.calibration import write_fiber_scale

    config = tiny_study.config(calibrated=True)
    config["results_dir"] = str(tmp_path / "results")
    write_fiber_scale({**tiny_study.calibration_record(config, 0.05), "target_tangent_modulus_kPa": 8.0},
                      tmp_path / "results" / "calibration" / "fiber_scale.json")
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    rc, message = _cli(["run", "--config", tmp_path / "c.yaml", "--case", "net10", "--seed", 1], caplog)
    assert rc == 2 and "is a stale calibration: it was made for target_tangent_modulus_kPa = 8.0, the configuration " \
                       "has fiber.calibration.target_tangent_modulus_kPa = 10.0" in message, message


# ------------------------------------------------------------------------------ netfem provenance

def test_provenance_prints_the_lineage_and_passes_on_a_sound_study(study, capsys, caplog):
    config, results = study
    from netfem.analysis.dataset import write_study

    write_study(aggregate_runs(config, CASES, results), results / "study.nc")
    rc, _ = _cli(["provenance", results / "study.nc"], caplog)
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "content  as written" in out and "config  sha256" in out
    assert re.search(r"run net10/seed-2  \S+seed-2\.nc  ok", out), out
    assert re.search(r"pool  \S+pool-2\.nc  ok", out), out
    assert out.count("meshes/t.msh  ok") == 3 and "(its inputs shown above)" not in out.split("t.msh")[0]


def test_provenance_names_an_input_that_changed_and_fails(study, capsys, caplog):
    from netfem.analysis.dataset import write_study
    from netfem.network.pool import generate_pool, write_pool

    config, results = study
    write_study(aggregate_runs(config, CASES, results), results / "study.nc")
    write_pool(generate_pool(7, 2), results / "networks" / "pool-2.nc")  # replaced after the study was made
    rc, _ = _cli(["provenance", results / "study.nc"], caplog)
    out = capsys.readouterr().out
    assert rc == 1
    assert re.search(r"pool  \S+pool-2\.nc  DIFFERS: recorded [0-9a-f]{12}, the file has [0-9a-f]{12}", out), out
    (results / "meshes" / "t.msh").unlink()
    rc, _ = _cli(["provenance", run_file(results, "lin10", 1)], caplog)
    assert rc == 1 and "t.msh  MISSING" in capsys.readouterr().out


def _make_old(path):
    """A run file as written before runs recorded their inputs."""
    with netCDF4.Dataset(path, "a") as nc:
        nc.delncattr(INPUTS_ATTR)


def test_record_checks_an_old_run_and_records_what_aggregate_then_checks(study, capsys, caplog):
    config, results = study
    paths = [run_file(results, c, s) for c, s in (("lin10", 1), ("net10", 1), ("net10", 2))]
    before = [_inputs(p) for p in paths]
    for p in paths:
        _make_old(p)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        aggregate_runs(config, CASES, results)
    assert "record no content hashes of their inputs" in caplog.text
    rc, _ = _cli(["provenance", "--record", *paths], caplog)
    out = capsys.readouterr().out
    assert rc == 0 and out.count(": recorded") == 3
    assert "could not check: pool" in out and "checked by seed only" in out
    assert [_inputs(p) for p in paths] == before    # what the run writer had recorded
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        aggregate_runs(config, CASES, results)
    assert "record no content hashes" not in caplog.text


def test_record_refuses_an_old_run_whose_mesh_is_not_the_one_it_names(study, caplog):
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    config, results = study
    path = run_file(results, "lin10", 1)
    _make_old(path)
    write_mesh(build_cell_mesh("t", 0.10, 2, 1, 4), results / "meshes" / "t.msh")
    rc, message = _cli(["provenance", "--record", path], caplog)
    assert rc == 2 and "reference_coordinates differs from the mesh" in message and str(path) in message, message
    with netCDF4.Dataset(path) as nc:
        assert INPUTS_ATTR not in nc.ncattrs()      # nothing written


def test_record_checks_an_old_calibration_by_recomputing_its_moduli(tmp_path, capsys, caplog):
    """Reference runs written by the run writer (invented curves): calibrate, strip what old files lack,
    record, and refuse a file whose recorded modulus its runs do not give."""
    from dataclasses import replace

    import xarray as xr

    from netfem.mesh.sphere_in_box import build_cell_mesh
    from netfem.study.calibration import calibrate, write_fiber_scale
    from netfem.study.cases import reference_spec

    config = tiny_study.config(calibrated=True)
    spec = replace(reference_spec(config), cell="none")
    mesh = build_cell_mesh("t", 0.10, 2, 1, 3)
    runs = [tiny_study.write_network_run(tmp_path / f"ref-{s}.nc", spec, s, mesh) for s in (1, 2)]
    record = calibrate([xr.load_dataset(p) for p in runs], 10.0, 0.10)
    record["reference_runs"] = [str(p) for p in runs]
    del record["reference_case_spec"]
    path = write_fiber_scale(record, tmp_path / "fiber_scale.json")
    rc, _ = _cli(["provenance", "--record", path], caplog)
    assert rc == 0, caplog.text
    now = json.loads(path.read_text())
    from netfem.study.lineage import run_role

    assert now[INPUTS_ATTR] == {run_role(spec.name, s): file_sha256(p) for s, p in zip((1, 2), runs)}
    assert now["reference_case_spec"] == json.loads(spec.to_json())
    del now[INPUTS_ATTR]
    now["reference_tangent_modulus_kPa"]["2"] *= 1.01
    path.write_text(json.dumps(now))
    rc, message = _cli(["provenance", "--record", path], caplog)
    assert rc == 2 and "its reference modulus of seed 2 is not the one" in message, message
    assert np.isfinite(record["fiber_volume_fraction"])


# ------------------------------------------------------------------------------ analysis outputs name the study

def test_claims_statistics_and_figures_name_the_study_they_were_made_from(study, tmp_path, caplog):
    """Each analysis output carries the study's content hash and the revision that aggregated it; reduced data
    name the study they were reduced from, so outputs made from them name the same study."""
    from PIL import Image

    from netfem.analysis.dataset import study_identity, write_study
    from netfem.analysis.figures.style import figure, save_figure
    from netfem.analysis.reduced import reduce_study

    config, results = study
    path = results / "study.nc"
    write_study(aggregate_runs(config, CASES, results), path)
    with netCDF4.Dataset(path) as nc:
        digest, revision = nc.getncattr("content_sha256"), nc.getncattr("netfem_source_revision")
    line = f"the study with content sha256 {digest} (aggregated by netfem source revision {revision})"
    assert _cli(["claims", "--study", path, "--out", tmp_path / "claims.md"], caplog)[0] == 0
    assert (tmp_path / "claims.md").read_text().endswith(f"Made by `netfem claims` from {line}.\n")
    assert _cli(["stats", "--study", path, "--out-dir", tmp_path / "stats"], caplog)[0] == 0
    assert (tmp_path / "stats" / "statistics.md").read_text().endswith(f"Made by `netfem stats` from {line}.\n")
    import xarray as xr

    with xr.open_dataset(path) as ds:
        ds.load()
    assert study_identity(ds) == line
    assert study_identity(reduce_study(ds)) == line
    fig, _ = figure(2.0, 2.0)
    save_figure(fig, {"png": tmp_path / "f.png"}, source=line)
    assert Image.open(tmp_path / "f.png").info["Source"] == line


def test_the_figures_refuse_a_run_changed_after_the_study_was_made(study):
    """The figures open run files for geometry and snapshots: each must be the run the study recorded (a reduced
    run file stands for the run it was reduced from)."""
    import xarray as xr

    from netfem.analysis.figures._data import open_run
    from netfem.analysis.reduced import reduce_run

    config, results = study
    ds = aggregate_runs(config, CASES, results)
    path = run_file(results, "lin10", 1)
    reduced = reduce_run(xr.load_dataset(path))
    open_run(ds, results, "lin10")
    run = xr.load_dataset(path)
    run["displacement"][-1, 0, 0] += 1e-9
    path.unlink()
    run.to_netcdf(path)
    with pytest.raises(ValueError, match=re.escape(f"{path}: content sha256 ") + ".* the study recorded for run "
                                         "lin10/seed-1: the run changed after the study was made"):
        open_run(ds, results, "lin10")
    path.unlink()
    reduced.to_netcdf(path)
    open_run(ds, results, "lin10")
