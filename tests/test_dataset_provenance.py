"""``results/study.nc`` and the network pools are CF-1.10 files that say what made them.

The study dataset is built by ``netfem aggregate`` from the tiny study of tests/tiny_study.py (real
continuum runs and network-run files written by the run writer), which gives it every dimension a study can
have. What is expected comes from the CF conventions 1.10 (§2.6.2 global attributes ``Conventions``,
``title``, ``history``, ``source``, ``references``; §3.1 ``units`` a UDUNITS-2 string; §5 coordinate
variables), from UDUNITS-2 (the unit grammar, checked with cf-units), from the CF checker (compliance-checker,
tests/cf_check.py), and from the run files themselves (every copied number).
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil

import netCDF4
import numpy as np
import pytest
import xarray as xr

import netfem
import tiny_study
from netfem.analysis.dataset import run_file
from netfem.provenance import CONVENTIONS, config_sha256, source_revision

ISO_TIME = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ"


def _aggregate_cli(config: dict, results, out) -> int:
    from netfem.cli import main

    return main(["aggregate", "--config-json", json.dumps(config), "--results", str(results), "--out", str(out)])


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """(config, results directory, the study file written by ``netfem aggregate``)."""
    root = tmp_path_factory.mktemp("tiny-study")
    config = tiny_study.write_runs(root)
    out = root / "study.nc"
    assert _aggregate_cli(config, root, out) == 0
    return config, root, out


@pytest.fixture(scope="module")
def pool_file(tmp_path_factory):
    from netfem.network.pool import generate_pool, write_pool

    return write_pool(generate_pool(3, 2, seed_density=8.0), tmp_path_factory.mktemp("pool") / "pool-3.nc")


# ================================================================== global attributes (CF §2.6)

def test_study_global_attributes(study):
    config, root, out = study
    with xr.open_dataset(out) as ds:
        a = ds.attrs
    assert a["Conventions"] == CONVENTIONS == "CF-1.10"
    assert "reference" not in a                                           # CF's name is `references`
    assert "J. Biomech. Eng. 135 (2013) 071007" in a["references"] and "Lai" in a["references"]
    assert netfem.__version__ in a["source"] and source_revision() in a["source"]
    assert a["netfem_version"] == netfem.__version__
    assert a["netfem_source_revision"] == source_revision()
    # history: when, the command with its arguments (the config JSON replaced by its hash), which code
    expected_cmd = (f"netfem aggregate --config-json '<configuration, sha256 {config_sha256(config)}>' "
                    f"--results {root} --out {out}")
    assert re.fullmatch(rf"{ISO_TIME}: {re.escape(expected_cmd)} \(netfem {re.escape(netfem.__version__)}, "
                        rf"source revision {re.escape(source_revision())}\)", a["history"]), a["history"]
    assert json.loads(a["config"]) == config


def test_config_sha256_is_the_hash_of_the_canonical_json(study):
    config, _, out = study
    with xr.open_dataset(out) as ds:
        a = ds.attrs
    # the definition: SHA-256 of the JSON text with sorted keys, no whitespace, ASCII escapes
    canonical = json.dumps(json.loads(a["config"]), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    assert a["config_sha256"] == hashlib.sha256(canonical.encode()).hexdigest() == config_sha256(config)
    # the same config in another key order hashes the same; another value does not
    reordered = json.loads(json.dumps(config), object_pairs_hook=lambda pairs: dict(reversed(pairs)))
    assert list(reordered) == list(reversed(list(config)))
    assert config_sha256(reordered) == a["config_sha256"]
    changed = json.loads(a["config"])
    changed["continuum"]["G_m_kPa"] *= 2
    assert config_sha256(changed) != a["config_sha256"]
    with pytest.raises(ValueError, match="configuration is not representable as canonical JSON"):
        config_sha256({"x": float("nan")})


def test_history_time_honours_source_date_epoch(monkeypatch):
    from netfem.provenance import history_line, timestamp

    monkeypatch.setenv("SOURCE_DATE_EPOCH", "86400")                     # one day after the epoch
    assert timestamp() == "1970-01-02T00:00:00Z"
    assert history_line("netfem x").startswith("1970-01-02T00:00:00Z: netfem x (netfem ")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    with pytest.raises(ValueError, match="SOURCE_DATE_EPOCH='yesterday'"):
        timestamp()
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    assert re.fullmatch(ISO_TIME, timestamp())


# ================================================================== coordinates (CF §5)

def test_every_dimension_has_a_coordinate(study):
    _, _, out = study
    from netfem.mesh.sphere_in_box import build_cell_mesh

    mesh = build_cell_mesh("t", 0.10, 2, 1, 3)
    with xr.open_dataset(out) as ds:
        # the tiny study has every dimension a study can have
        assert set(ds.dims) == {"case", "seed", "step", "element", "cell_quad", "i", "snapshot"}
        for dim in ds.dims:
            assert dim in ds.coords and ds[dim].dims == (dim,), dim
            assert "long_name" in ds[dim].attrs, dim
        assert ds["case"].values.tolist() == tiny_study.CASES
        assert ds["seed"].values.tolist() == tiny_study.SEEDS
        assert ds["step"].values.tolist() == list(range(tiny_study.N_STEPS + 1))
        assert ds["i"].values.tolist() == [1, 2, 3]                      # components 1, 2, 3 as in the run files
        assert ds["element"].values.tolist() == list(range(mesh.n_elements))
        assert ds["cell_quad"].values.tolist() == list(range(len(mesh.cell_surface_quads)))
        assert ds["snapshot"].values.tolist() == [0, 1]                   # the runs' two snapshots


# ================================================================== units (CF §3.1: UDUNITS-2)

def _udunits_validator():
    """(is_valid(units) -> bool, what checked): cf-units (its wheel bundles UDUNITS-2, the library CF names for
    units), which rejects "1 (box edge = 1)"."""
    from cf_units import Unit

    def valid(u: str) -> bool:
        try:
            Unit(u)
        except ValueError:
            return False
        return True

    return valid, "cf-units (UDUNITS-2)"


def _units(path) -> dict:
    with xr.open_dataset(path) as ds:
        return {name: var.attrs["units"] for name, var in ds.variables.items() if "units" in var.attrs}


def test_every_unit_is_a_udunits_string(study, pool_file):
    valid, how = _udunits_validator()
    assert not valid("1 (box edge = 1)"), how                          # the old form: prose inside the units
    for path in (study[2], pool_file):
        units = _units(path)
        assert units, path
        bad = {name: u for name, u in units.items() if not valid(u)}
        assert not bad, f"{path}: not UDUNITS-2 ({how}): {bad}"
    units = _units(study[2])
    assert units["element_centroid"] == units["cell_quad_area"] == "1"
    with xr.open_dataset(study[2]) as ds:
        assert "box edge" in ds["element_centroid"].attrs["comment"]
        assert "box edge" in ds["cell_quad_area"].attrs["comment"]
        assert ds["composite_stress_11"].attrs["units"] == "kPa"


# ================================================================== values and per-run provenance

def test_values_are_the_run_files(study):
    _, root, out = study
    with xr.open_dataset(out) as ds, xr.open_dataset(run_file(root, "lin10", 1)) as run:
        np.testing.assert_array_equal(ds["composite_stress_11"].sel(case="lin10", seed=1).values,
                                      run["composite_stress_11"].values)
        ne = run.sizes["element"]
        np.testing.assert_array_equal(ds["element_stress_11"].sel(case="lin10", seed=1).values[:, :ne],
                                      run["gauss_stress"].isel(i=0, j=0).mean("gauss_point").values)
        assert ds["has_run"].values.tolist() == [[True, False], [True, False], [True, True]]  # continuum: 1st seed


def test_source_revision_of_every_run_is_recorded_not_compared(study, tmp_path):
    config, root, _ = study
    from netfem.analysis.dataset import aggregate_runs

    results = tmp_path / "results"
    shutil.copytree(root / "runs", results / "runs")
    other = "0123456789abcdef0123456789abcdef01234567+modified"             # a run made by other code
    with netCDF4.Dataset(run_file(results, "net10", 2), "r+") as nc:
        nc.setncattr("netfem_source_revision", other)
    ds = aggregate_runs(config, tiny_study.CASES, results)                  # different revisions: accepted
    rev = ds["netfem_source_revision"]
    assert rev.dims == ("case", "seed")
    with xr.open_dataset(run_file(results, "lin10", 1)) as run:
        assert rev.sel(case="lin10", seed=1).item() == run.attrs["netfem_source_revision"]
    assert rev.sel(case="net10", seed=2).item() == other
    assert rev.sel(case="lin10", seed=2).item() == ""                       # no run
    out = tmp_path / "study.nc"
    ds.to_netcdf(out)
    with xr.open_dataset(out) as back:
        assert back["netfem_source_revision"].sel(case="net10", seed=2).item() == other


# ================================================================== network pools

def test_pool_file_provenance(pool_file, tmp_path):
    from netfem.network.pool import read_pool, write_pool

    with xr.open_dataset(pool_file) as ds:
        a = ds.attrs
    assert a["Conventions"] == CONVENTIONS == "CF-1.10"
    assert a["netfem_source_revision"] == source_revision() and a["netfem_version"] == netfem.__version__
    assert "J. Biomech. Eng. 135 (2013) 071007" in a["references"] and netfem.__version__ in a["source"]
    assert re.fullmatch(rf"{ISO_TIME}: netfem\.network\.pool\.generate_pool\(seed=3, size=2, .*seed_density=8\.0.*\) "
                        rf"written by netfem\.network\.pool\.write_pool \(netfem .*, source revision .+\)",
                        a["history"]), a["history"]
    # a pool read and written again keeps its history under the new entry (CF: newest first)
    again = write_pool(read_pool(pool_file), tmp_path / "again.nc")
    lines = read_pool(again).attrs["history"].split("\n")
    assert len(lines) == 2 and lines[1] == a["history"]


# ================================================================== the CF checker (every file kind: tests/test_cf_conventions.py)

def test_cf_checker_sees_a_bad_unit(study, tmp_path):
    """The CF check of tests/test_cf_conventions.py can fail: the old units of element_centroid are an error to
    the checker (UDUNITS-2 cannot parse them)."""
    from cf_check import cf_failures

    bad = tmp_path / "bad.nc"
    shutil.copy(study[2], bad)
    assert cf_failures(bad) == set()
    with netCDF4.Dataset(bad, "r+") as nc:
        nc["element_centroid"].setncattr("units", "1 (box edge = 1)")
    found = cf_failures(bad)
    assert found and all(p == "high" for p, _, _ in found), found
    assert any("element_centroid" in m and "units" in m for _, _, m in found), found
