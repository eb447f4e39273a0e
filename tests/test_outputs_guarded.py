"""No command overwrites what it reads or a netfem file of another kind, and an operating-system error is one
line naming the path (netfem.io, "What a command may not overwrite"); each case through the ``netfem``
command line, checking that the file refused is left as it was."""

import errno
import logging
import os

import numpy as np
import pytest
import xarray as xr

from netfem.cli import main as cli_main
from netfem.io import file_kind


def run_cli(args, caplog) -> tuple[int, str]:
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="netfem"):
        rc = cli_main([str(a) for a in args])
    return rc, " ".join(r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR)


def _study(path):
    """A two-case study file (linear rigid cell at 0 and 10 %, one run each): enough for claims and stats."""
    s11 = np.array([[[0.0, 1.0]], [[0.0, 1.2]]])
    xr.Dataset({"composite_stress_11": (("case", "seed", "step"), s11, {"units": "kPa"}),
                "composite_poisson_ratio": (("case", "seed", "step"), np.full((2, 1, 2), 0.3)),
                "engineering_strain": (("case", "seed", "step"), np.tile([0.0, 0.1], (2, 1, 1))),
                "has_run": (("case", "seed"), np.ones((2, 1), bool))},
               coords={"case": ["lin_00", "lin_10"], "seed": [1], "step": [0, 1],
                       "matrix": ("case", ["linear", "linear"]), "cell_model": ("case", ["none", "rigid"]),
                       "pressure_model": ("case", ["none", "none"]), "mesh": ("case", ["", "m"]),
                       "stiffness_ratio": ("case", [np.nan, np.nan]), "cell_fraction": ("case", [0.0, 0.1])},
               attrs={"format": "netfem-study"}).to_netcdf(path)
    return path


@pytest.fixture(scope="module")
def pool(tmp_path_factory):
    path = tmp_path_factory.mktemp("pool") / "pool-1.nc"
    assert cli_main(["pool", "--seed", "1", "--size", "2", "--out", str(path)]) == 0
    return path


def _unchanged(path, before: bytes):
    assert path.read_bytes() == before
    assert not [p for p in path.parent.iterdir() if p.name.startswith(f".{path.name}.")]   # no temporary left


def test_claims_refuses_to_overwrite_its_study_by_any_name(tmp_path, caplog):
    study = _study(tmp_path / "study.nc")
    before = study.read_bytes()
    (tmp_path / "sub").mkdir()
    (tmp_path / "link.nc").symlink_to(study)
    for out in (study, tmp_path / "sub" / ".." / "study.nc", tmp_path / "link.nc"):
        rc, msg = run_cli(["claims", "--study", study, "--out", out], caplog)
        assert rc == 2 and f"refusing to write {out}: it is an input of this command (the study dataset" in msg
        _unchanged(study, before)
    # relative paths resolve the same way
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        rc, msg = run_cli(["claims", "--study", "study.nc", "--out", "./sub/../study.nc"], caplog)
    finally:
        os.chdir(cwd)
    assert rc == 2 and "it is an input of this command" in msg
    _unchanged(study, before)


def test_a_network_run_refuses_its_pool_as_output_before_it_starts(tmp_path, pool, caplog):
    before = pool.read_bytes()
    assert cli_main(["mesh", "--name", "m", "--cell-fraction", "0.1", "--n", "2", "--m", "1", "--k", "2",
                     "--out-dir", str(tmp_path)]) == 0
    spec = ('{"name": "net", "matrix": "network", "cell": "rigid", "mesh": "m", "final_stretch": 1.1, "n_steps": 2, '
            '"A_matrix_nN": 340.0, "B": 2.5, "fiber_radius_nm": 100.0, "fiber_volume_fraction": 0.04}')
    rc, msg = run_cli(["run", "--spec", spec, "--seed", "1", "--pool", pool, "--mesh-file", tmp_path / "m.msh",
                       "--out", pool], caplog)
    assert rc == 2 and f"refusing to write {pool}: it is an input of this command (the network pool {pool})" in msg
    _unchanged(pool, before)


def test_a_writer_replaces_its_own_kind_only(tmp_path, pool, caplog):
    assert file_kind(pool) == "network pool"
    study = _study(tmp_path / "study.nc")
    assert file_kind(study) == "study"
    # a pool may replace a pool
    other = tmp_path / "pool-2.nc"
    other.write_bytes(pool.read_bytes())
    assert run_cli(["pool", "--seed", "2", "--size", "2", "--out", other], caplog)[0] == 0
    # but not a study; and claims (a table) may replace neither
    before = study.read_bytes()
    rc, msg = run_cli(["pool", "--seed", "2", "--size", "2", "--out", study], caplog)
    assert rc == 2 and f"refusing to replace {study}: it is a study, and this command writes a network pool" in msg
    _unchanged(study, before)
    before = pool.read_bytes()
    rc, msg = run_cli(["claims", "--study", study, "--out", pool], caplog)
    assert rc == 2 and f"refusing to replace {pool}: it is a network pool, not a file this command writes" in msg
    _unchanged(pool, before)


def test_a_study_written_before_the_format_attribute_is_still_known(tmp_path):
    study = _study(tmp_path / "study.nc")
    with xr.open_dataset(study) as ds:
        old = ds.load()
    old.attrs = {}
    old.to_netcdf(tmp_path / "old.nc")
    assert file_kind(tmp_path / "old.nc") == "study"          # told by its has_run variable
    (tmp_path / "notes.nc").write_text("not netCDF")
    assert file_kind(tmp_path / "notes.nc") is None


def test_stats_refuses_every_table_before_writing_any(tmp_path, caplog):
    study = _study(tmp_path / "study.nc")
    out = tmp_path / "stats"
    out.mkdir()
    (out / "tests.csv").symlink_to(study)          # the second table it would write is the study itself
    rc, msg = run_cli(["stats", "--study", study, "--out-dir", out], caplog)
    assert rc == 2 and "it is an input of this command" in msg
    assert sorted(p.name for p in out.iterdir()) == ["tests.csv"]   # summary.csv not written either


def test_an_output_directory_that_is_a_file_is_one_line(tmp_path, caplog):
    study = _study(tmp_path / "study.nc")
    blocker = tmp_path / "results"
    blocker.write_text("a file where the results directory should be")
    rc, msg = run_cli(["claims", "--study", study, "--out", blocker / "claims.md"], caplog)
    assert rc == 2 and f"cannot write {blocker / 'claims.md'}" in msg and "\n" not in msg
    assert blocker.read_text() == "a file where the results directory should be"


def test_a_full_disk_keeps_the_previous_file(tmp_path, caplog, monkeypatch):
    study = _study(tmp_path / "study.nc")
    out = tmp_path / "claims.md"
    out.write_text("the previous claims\n")

    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("netfem.io.os.replace", full)
    rc, msg = run_cli(["claims", "--study", study, "--out", out], caplog)
    assert rc == 2 and f"cannot write {out}: {os.strerror(errno.ENOSPC)}" in msg
    _unchanged(out, b"the previous claims\n")


def test_outside_a_command_a_library_caller_may_write_anywhere(tmp_path):
    # the input guard is the command line's: library use (no command scope) is not restricted by it
    from netfem.io import atomic_path, note_input

    target = tmp_path / "x.txt"
    note_input(target, "something")               # outside command_inputs: no-op
    with atomic_path(target) as tmp:
        tmp.write_text("ok")
    assert target.read_text() == "ok"
