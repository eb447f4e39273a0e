"""Every kind of netCDF file netfem writes passes the CF checker: a network pool, a run of a continuum
case (the constitutive law without a mesh, and a meshed one), a run of a network case on a tiny mesh, a
calibration run and the study file.

The checker is the IOOS compliance checker (PyPI ``compliance-checker``, a test dependency), its CF
suite at the version each file's ``Conventions`` attribute names. Its units come from ``cf-units``,
whose wheel bundles the UDUNITS-2 library and unit database, so nothing outside PyPI is needed. The CF
standard-name table it checks ``standard_name`` attributes against is the one bundled in the
compliance-checker package (``compliance_checker/data/cf-standard-name-table.xml``), version
:data:`STANDARD_NAME_TABLE_VERSION`; the test makes sure no download is attempted (no
``standard_name_vocabulary`` attribute naming another version, no ``CF_STANDARD_NAME_TABLE`` override).
No netfem variable has a ``standard_name``: the table names geophysical quantities, and none of them is
a stress, strain or fiber-network quantity of a gel (``long_name`` says what each is).

Zero failures at every priority (the checker's errors, warnings and suggestions). netfem declares CF-1.10
(``netfem.provenance.CONVENTIONS``): it writes its integer variables (indices, counts, connectivity) as
int64, which CF admits from version 1.9 on and CF-1.8 §2.2 did not. (``cfchecker``, the CF community's
checker, knows CF only up to 1.8 in its last release, 4.1.0: it is not used.)
"""

from __future__ import annotations

import json
from dataclasses import replace

import netCDF4
import numpy as np
import pytest

import tiny_study
from cf_check import cf_failures
from netfem.cli import main as cli_main
from netfem.study import layout

# loading the checker's suites imports its deprecated IOOS SOS suite too, which says so: not a netfem matter
pytestmark = pytest.mark.filterwarnings("ignore:The ioos_sos checker is deprecated:DeprecationWarning")

#: The version of the CF standard-name table bundled in the pinned compliance-checker (6.1.0).
STANDARD_NAME_TABLE_VERSION = "93"

@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """{kind: path} of one file of every kind, each written the way the workflow writes it."""
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh
    from netfem.network.pool import generate_pool, write_pool
    from netfem.study.cases import case_spec, reference_spec
    from netfem.study.run import run_to_files

    root = tmp_path_factory.mktemp("cf")
    out = {"pool": write_pool(generate_pool(3, 2, seed_density=7.0), root / layout.pool(3))}
    mesh = build_cell_mesh("t", 0.10, 2, 1, 3)
    mesh_file = root / "t.msh"
    write_mesh(mesh, mesh_file)
    config = tiny_study.config(calibrated=True)
    out["continuum run, constitutive law"] = root / layout.run("lin00", 1)
    run_to_files(case_spec(config, "lin00"), 1, out["continuum run, constitutive law"], paraview=False)
    out["continuum run, meshed"] = root / layout.run("lin10", 1)
    run_to_files(case_spec(config, "lin10"), 1, out["continuum run, meshed"], mesh=mesh, paraview=False)
    # the network cases through `netfem run`, as the workflow's rules run them; one short load step
    short = dict(n_steps=1, final_stretch=1.02, threads=1)
    network = replace(case_spec(config, "net10"), fiber_volume_fraction=0.04, **short)
    out["network run"] = root / layout.run("net10", 3)
    assert cli_main(["run", "--spec", network.to_json(), "--seed", "3", "--mesh-file", str(mesh_file),
                     "--pool", str(out["pool"]), "--out", str(out["network run"])]) == 0
    calibration = replace(reference_spec(config), **short)
    out["calibration run"] = root / layout.calibration_run(calibration.name, 3)
    assert cli_main(["run", "--spec", calibration.to_json(), "--seed", "3", "--mesh-file", str(mesh_file),
                     "--pool", str(out["pool"]), "--no-paraview", "--out", str(out["calibration run"])]) == 0
    study = tmp_path_factory.mktemp("tiny-study")
    study_config = tiny_study.write_runs(study)
    out["study"] = study / layout.study()
    assert cli_main(["aggregate", "--config-json", json.dumps(study_config), "--results", str(study),
                     "--out", str(out["study"])]) == 0
    return out


def test_the_checker_reads_its_bundled_standard_name_table(files, monkeypatch):
    from compliance_checker.cf.util import StandardNameTable

    monkeypatch.delenv("CF_STANDARD_NAME_TABLE", raising=False)
    table = StandardNameTable()
    assert table._version == STANDARD_NAME_TABLE_VERSION
    assert "air_temperature" in table._names and "composite_stress_11" not in table._names
    for kind, path in files.items():
        with netCDF4.Dataset(path) as nc:
            # a standard_name_vocabulary naming another table would make the checker download that one
            assert "standard_name_vocabulary" not in nc.ncattrs(), kind
            names = {v.getncattr("standard_name") for v in nc.variables.values() if "standard_name" in v.ncattrs()}
        assert names <= set(table._names), (kind, names)


@pytest.mark.parametrize("kind", ["pool", "continuum run, constitutive law", "continuum run, meshed", "network run",
                                  "calibration run", "study"])
def test_cf_checker_finds_nothing(files, kind, monkeypatch):
    monkeypatch.delenv("CF_STANDARD_NAME_TABLE", raising=False)
    assert cf_failures(files[kind]) == set(), kind


def test_int64_variables_are_why_the_files_declare_cf_1_10(files):
    """CF-1.8 §2.2 admits no int64 variable, CF-1.9 on do: netfem writes indices, counts and connectivity as
    int64, so its files declare a later version; checked at 1.8 the same file fails exactly on those."""
    path = files["network run"]
    with netCDF4.Dataset(path) as nc:
        int64 = {name for name, var in nc.variables.items() if var.dtype == np.int64}
    assert int64
    import shutil
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        old = shutil.copy(path, f"{tmp}/cf18.nc")
        with netCDF4.Dataset(old, "r+") as nc:
            nc.setncattr("Conventions", "CF-1.8")
        assert cf_failures(old) == {("high", "§2.2 Data Types", f"The variable {v} failed because the datatype is "
                                     "int64") for v in int64}


def test_the_checker_sees_what_the_writers_add(files, tmp_path):
    """The check above can fail: a run file without its title, or with a coordinate's long_name removed,
    is reported (both were so before run files carried them)."""
    import shutil

    bad = tmp_path / "bad.nc"
    shutil.copy(files["network run"], bad)
    with netCDF4.Dataset(bad, "r+") as nc:
        nc.delncattr("title")
        nc["gauss_point"].delncattr("long_name")
    found = cf_failures(bad)
    assert {p for p, _, _ in found} == {"high", "medium"}, found
    messages = " ".join(m for _, _, m in found)
    assert "title" in messages and "gauss_point" in messages, found


# ================================================================== the run files' provenance

RUN_KINDS = ["continuum run, constitutive law", "continuum run, meshed", "network run", "calibration run"]


@pytest.mark.parametrize("kind", RUN_KINDS)
def test_run_files_carry_the_global_attributes_of_the_pool_and_study_files(files, kind):
    import xarray as xr

    import netfem
    from netfem.provenance import REFERENCES, source_revision
    from netfem.study.output import spec_reference
    from netfem.study.cases import CaseSpec

    with xr.open_dataset(files[kind]) as ds:
        a = dict(ds.attrs)
        coords = {name: dict(ds[name].attrs) for name in ds.coords}
    spec = CaseSpec.from_json(a["case_spec"])
    assert a["Conventions"].startswith("CF-") and a["references"] == REFERENCES
    assert a["title"] == f"netfem run: case {spec.name}, seed {a['seed']}"
    assert netfem.__version__ in a["source"] and source_revision() in a["source"]
    assert a["history"].endswith(f" (netfem {netfem.__version__}, source revision {source_revision()})")
    # the history names the command (netfem run) or the call that made the run, with the spec's hash
    assert spec_reference(spec) in a["history"], a["history"]
    if kind in ("network run", "calibration run"):
        assert f": netfem run --spec '{spec_reference(spec)}' --seed 3 --mesh-file " in a["history"]
        assert f"--out {files[kind]}" in a["history"]
    else:
        assert f": netfem.study.run.run_case(spec={spec_reference(spec)}, seed=1) (" in a["history"]
    # every dimension coordinate has a long_name and units "1" (they are indices)
    assert set(coords) == ({"step"} if kind == "continuum run, constitutive law" else {"step", "i", "j", "gauss_point"})
    for name, attrs in coords.items():
        assert attrs["units"] == "1" and attrs["long_name"], name
