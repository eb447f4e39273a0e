"""Durable atomic writes, leftovers of killed writes, unusable checkpoints, the .nc/.xdmf pair, ParaView times.

What is asserted comes from the specification of the writers (``netfem.io``,
``netfem.study.checkpoint``, ``netfem.study.output`` module docstrings) and from
POSIX: ``rename`` is atomic and only an ``fsync`` of the file makes its data
durable, and of the directory its rename. The runs are tiny (a 2×2×2 box, 2-3
load steps, small networks): nothing asserted depends on their size.
"""

import json
import logging
import os
import stat
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr

from netfem import io
from netfem.mesh.box import box_mesh
from netfem.network import generate_pool
from netfem.rve import prepare_networks
from netfem.study import checkpoint as ckpt
from netfem.study import output
from netfem.study.cases import CaseSpec
from netfem.study.multiscale import run_network
from netfem.study.run import run_meshed

BASE = dict(G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5, fiber_radius_nm=100.0,
            fiber_volume_fraction=0.04, threads=1)


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def box():
    return box_mesh((2, 2, 2), name="box2")


@pytest.fixture(scope="module")
def pool():
    return generate_pool(11, 3, seed_density=7.0)


@pytest.fixture(scope="module")
def prepared(pool):
    return prepare_networks(pool)


def network_spec(n_steps=2):
    return CaseSpec(name="net_box", matrix="network", cell="none", mesh="box2", final_stretch=1.02,
                    n_steps=n_steps, **BASE)


@pytest.fixture(scope="module")
def network_ds(box, pool, prepared):
    return run_network(network_spec(), 2, box, pool, prepared=prepared)


@pytest.fixture(scope="module")
def continuum_ds(box):
    spec = CaseSpec(name="nh_box", matrix="neohookean", cell="none", mesh="box2", final_stretch=1.06, n_steps=3,
                    **BASE)
    return run_meshed(spec, 1, box)


def leftovers(directory):
    """Hidden files: every temporary of netfem.io starts with a dot."""
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def run_python(code, env_extra=None):
    """Run ``code`` in a fresh interpreter (a new process: what a rerun after a kill is)."""
    env = {k: v for k, v in os.environ.items() if k != io.FAULT_ENV}
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)


# ----------------------------------------------------------------------------- fsync and rename order
class Recorder:
    """Records os.fsync (file inode or directory inode) and os.replace/os.unlink calls, in order."""

    def __init__(self, monkeypatch):
        self.events = []
        real_fsync, real_replace, real_unlink = os.fsync, os.replace, os.unlink

        def fsync(fd):
            st = os.fstat(fd)
            self.events.append(("fsync-dir" if stat.S_ISDIR(st.st_mode) else "fsync-file", st.st_ino))
            return real_fsync(fd)

        def replace(src, dst, **kw):
            self.events.append(("replace", os.stat(src).st_ino, os.path.basename(dst)))
            return real_replace(src, dst, **kw)

        def unlink(path, **kw):
            self.events.append(("unlink", os.path.basename(path)))
            return real_unlink(path, **kw)

        monkeypatch.setattr(os, "fsync", fsync)
        monkeypatch.setattr(os, "replace", replace)
        monkeypatch.setattr(os, "unlink", unlink)

    def index(self, *event):
        return self.events.index(event)

    def check_durable_rename(self, target):
        """The file renamed onto ``target`` was fsynced before the rename, its directory after it."""
        i = next(i for i, e in enumerate(self.events) if e[0] == "replace" and e[2] == target.name)
        ino = self.events[i][1]
        assert ("fsync-file", ino) in self.events[:i], (target, self.events)
        dir_ino = os.stat(target.parent).st_ino
        assert ("fsync-dir", dir_ino) in self.events[i + 1:], (target, self.events)
        assert os.stat(target).st_ino == ino  # the fsynced file is the one now at the target
        return i


def test_atomic_writers_fsync_the_file_before_the_rename_and_the_directory_after(tmp_path, monkeypatch):
    # POSIX: the data of a renamed file survive a crash only if the file was fsynced before the
    # rename; the rename itself only once the directory is fsynced after it.
    rec = Recorder(monkeypatch)
    text = tmp_path / "a" / "x.txt"
    with io.atomic_path(text) as tmp:
        tmp.write_text("hello")
    i = rec.check_durable_rename(text)
    assert ("fsync-dir", os.stat(tmp_path).st_ino) in rec.events[:i]  # the new directory "a" made durable
    assert text.read_text() == "hello"
    nc = tmp_path / "d.nc"
    io.write_dataset_atomic(xr.Dataset({"v": ("k", np.arange(3.0))}), nc)
    rec.check_durable_rename(nc)
    path = tmp_path / "r.nc.checkpoint.npz"
    ckpt.write_checkpoint(path, {"seed": 1}, {"x": np.arange(4.0)})
    rec.check_durable_rename(path)
    assert leftovers(tmp_path) == [] and leftovers(tmp_path / "a") == []


def test_write_run_renames_the_xdmf_before_the_nc_and_removes_the_old_nc_first(continuum_ds, tmp_path,
                                                                               monkeypatch):
    # output module docstring: both temporaries fsynced, old .nc removed, .xdmf renamed, .nc renamed last
    out = tmp_path / "seed-1.nc"
    output.write_run(continuum_ds, out)  # an old pair to replace
    rec = Recorder(monkeypatch)
    faults = []
    record = lambda moment, target: faults.append((moment, Path(target).name))  # noqa: E731
    monkeypatch.setattr(io, "fault_point", record)
    monkeypatch.setattr(output, "fault_point", record)
    assert output.write_run(continuum_ds, out) == [out, out.with_suffix(".xdmf")]
    # each documented moment once, in order (what NETFEM_FAULT=<moment>:<suffix>[:<n>] counts)
    assert faults == [("after-temp-write", "seed-1.xdmf"), ("after-temp-write", "seed-1.nc"),
                      ("after-rename", "seed-1.xdmf"), ("after-rename", "seed-1.nc")]
    i_xdmf = rec.check_durable_rename(out.with_suffix(".xdmf"))
    i_nc = rec.check_durable_rename(out)
    i_unlink = rec.index("unlink", out.name)
    assert i_unlink < i_xdmf < i_nc
    # both temporaries were complete and fsynced before the old .nc went
    for i in (i_xdmf, i_nc):
        assert ("fsync-file", rec.events[i][1]) in rec.events[:i_unlink]
    assert leftovers(tmp_path) == []


# ----------------------------------------------------------------------------- failures and leftovers
def test_a_failed_write_leaves_the_old_target_and_no_temporary(tmp_path):
    target = tmp_path / "t.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"):
        with io.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old" and leftovers(tmp_path) == []


def test_temporaries_of_a_killed_write_are_removed_by_the_next_writer_of_that_target_only(tmp_path):
    target = tmp_path / "seed-1.nc"
    target.write_text("old")
    write = ("from pathlib import Path; from netfem.io import atomic_path\n"
             "with atomic_path(Path({t!r})) as tmp:\n"
             "    tmp.write_text({text!r})\n")
    killed = run_python(write.format(t=str(target), text="new"), {io.FAULT_ENV: "after-temp-write:seed-1.nc"})
    assert killed.returncode == io.FAULT_EXIT_CODE, killed.stderr
    temps = leftovers(tmp_path)
    assert len(temps) == 1 and temps[0].startswith(".seed-1.nc.") and temps[0].endswith(".nc")
    assert (tmp_path / temps[0]).read_text() == "new" and target.read_text() == "old"  # killed before rename
    # temporaries of other targets in the same directory (another seed, the checkpoint, the series)
    decoys = [".seed-10.nc.abcdefgh.nc", ".seed-1.nc.checkpoint.npz.abcdefgh.npz", ".seed-1.xdmf.abcdefgh.xdmf",
              ".seed-1.nc.abc.def.nc"]
    for name in decoys:
        (tmp_path / name).write_text("other")
    time.sleep(0.05)
    rerun = run_python(write.format(t=str(target), text="again"))
    assert rerun.returncode == 0, rerun.stderr
    assert target.read_text() == "again"
    assert leftovers(tmp_path) == sorted(decoys)
    assert f"removed {tmp_path / temps[0]}" in rerun.stderr  # the warning names the file


def test_only_temporaries_older_than_this_process_are_removed(tmp_path):
    target = tmp_path / "out.json"
    fresh = tmp_path / ".out.json.fresh001.json"   # made now: perhaps a live write of this process's time
    old = tmp_path / ".out.json.old00001.json"     # made before this process started
    for p in (fresh, old):
        p.write_text("{}")
    past = time.time() - 3600
    os.utime(old, (past, past))
    assert io.remove_stale_temporaries(target) == [old]
    assert fresh.exists() and not old.exists()
    with io.atomic_path(target) as tmp:
        assert io.remove_stale_temporaries(target) == []  # never this process's own temporary
        tmp.write_text("[]")
    assert target.read_text() == "[]"


def test_fault_injection_counts_writes_and_rejects_a_malformed_value(tmp_path, monkeypatch):
    target = tmp_path / "c.npz"
    code = ("from pathlib import Path; from netfem.io import atomic_path\n"
            f"for i in range(3):\n"
            f"    with atomic_path(Path({str(target)!r})) as tmp:\n"
            f"        tmp.write_text(str(i))\n")
    r = run_python(code, {io.FAULT_ENV: "after-rename:.npz:2"})
    assert r.returncode == io.FAULT_EXIT_CODE, r.stderr
    assert target.read_text() == "1" and leftovers(tmp_path) == []  # stopped right after the second write
    r = run_python(code, {io.FAULT_ENV: "after-temp-write:.other"})  # another target: no effect
    assert r.returncode == 0 and target.read_text() == "2"
    for bad in ("during-write:.npz", "after-rename", "after-rename:.npz:0", "after-rename:.npz:x"):
        monkeypatch.setenv(io.FAULT_ENV, bad)
        with pytest.raises(ValueError, match=io.FAULT_ENV):
            with io.atomic_path(target) as tmp:
                tmp.write_text("x")
    assert target.read_text() == "2" and leftovers(tmp_path) == []


# ----------------------------------------------------------------------------- unusable checkpoints
def _real_checkpoint(path):
    ckpt.write_checkpoint(path, {"seed": 1, "spec": "a"}, {"x": np.arange(2000.0), "y": np.ones((30, 3))})
    return path.read_bytes()


def _corrupt(kind, path):
    good = _real_checkpoint(path)
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif kind == "truncated-tail":  # the zip directory cut: only its end is missing
        path.write_bytes(good[:-10])
    elif kind == "not-npz":
        path.write_bytes(b"not a zip file at all")
    elif kind == "no-meta":
        with zipfile.ZipFile(path, "w") as zf:
            zf.writestr("readme.txt", "a zip, but no checkpoint")
    elif kind == "meta-not-object":
        np.savez(path, meta=np.array("[1, 2]"))
    return path.read_bytes()


@pytest.mark.parametrize("kind", ["empty", "truncated", "truncated-tail", "not-npz", "no-meta", "meta-not-object"])
def test_an_unreadable_checkpoint_is_set_aside_with_a_warning(kind, tmp_path, caplog):
    path = tmp_path / "seed-1.nc.checkpoint.npz"
    content = _corrupt(kind, path)
    with caplog.at_level(logging.WARNING):
        assert ckpt.read_checkpoint(path, {"seed": 1}) is None  # no exception (an empty file: EOFError before)
    aside = [p for p in tmp_path.iterdir() if p.name.startswith(path.name + ".unreadable-")]
    assert len(aside) == 1 and aside[0].read_bytes() == content and not path.exists()
    assert str(path) in caplog.text and aside[0].name in caplog.text and "starting the run over" in caplog.text
    caplog.clear()
    assert ckpt.read_checkpoint(path, {"seed": 1}) is None and caplog.text == ""  # next attempt: nothing left


def test_a_foreign_checkpoint_is_removed_with_a_warning(tmp_path, caplog):
    path = tmp_path / "seed-1.nc.checkpoint.npz"
    _real_checkpoint(path)
    assert ckpt.read_checkpoint(path, {"seed": 1, "spec": "a"})[0]["seed"] == 1  # control: it is readable
    with caplog.at_level(logging.WARNING):
        assert ckpt.read_checkpoint(path, {"seed": 1, "spec": "b"}) is None
    assert "belongs to another run (spec differs)" in caplog.text and str(path) in caplog.text
    assert list(tmp_path.iterdir()) == []


class Stop(Exception):
    pass


def _run_until_first_step(box, pool, prepared, path, caplog):
    """Run the box case with checkpoint ``path`` until its first after_step call → (that step, log text)."""
    seen = []

    def stop(k):
        seen.append(k)
        raise Stop

    caplog.clear()
    with caplog.at_level(logging.INFO), pytest.raises(Stop):
        run_network(network_spec(), 2, box, pool, checkpoint=path, after_step=stop, prepared=prepared)
    return seen[0], caplog.text


@pytest.mark.parametrize("kind", ["empty", "truncated", "does-not-fit"])
def test_a_run_sets_an_unusable_checkpoint_aside_and_starts_over(kind, box, pool, prepared, tmp_path, caplog):
    path = tmp_path / "seed-2.nc.checkpoint.npz"
    # a real checkpoint of this run at step 0; control: a run resumes from it (its first step is 1)
    assert _run_until_first_step(box, pool, prepared, path, caplog)[0] == 0
    first, text = _run_until_first_step(box, pool, prepared, path, caplog)
    assert first == 1 and "resuming from checkpoint" in text
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:  # readable, meta of this run, but an RVE state of another shape
        with np.load(path) as npz:
            arrays = {k: npz[k] for k in npz.files}
        meta = json.loads(str(arrays.pop("meta")))
        arrays["state0_x"] = arrays["state0_x"][:-1]
        ckpt.write_checkpoint(path, meta, arrays)
    first, text = _run_until_first_step(box, pool, prepared, path, caplog)
    assert first == 0 and "resuming" not in text  # started over from the undeformed state
    assert f"checkpoint {path} is unusable" in text
    if kind == "does-not-fit":
        assert "state0_x has shape" in text
    aside = [p for p in tmp_path.iterdir() if ".unreadable-" in p.name]
    assert len(aside) == 1
    assert ckpt.read_checkpoint(path, {})[0]["step"] == 0  # the new run's own checkpoint
    assert leftovers(tmp_path) == []


# ----------------------------------------------------------------------------- the .nc / .xdmf pair
def test_a_failed_nc_write_leaves_the_old_pair_or_nothing(continuum_ds, tmp_path, monkeypatch):
    out = tmp_path / "seed-1.nc"
    xdmf = out.with_suffix(".xdmf")

    def boom(self, *a, **kw):
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(OSError, match="disk full"):
        output.write_run(continuum_ds, out)
    assert list(tmp_path.iterdir()) == []  # neither file, no temporary
    monkeypatch.undo()
    output.write_run(continuum_ds, out)
    old = out.read_bytes(), xdmf.read_bytes()
    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(OSError, match="disk full"):
        output.write_run(continuum_ds.assign_attrs(seed=7), out)
    assert (out.read_bytes(), xdmf.read_bytes()) == old and leftovers(tmp_path) == []


def test_an_xdmf_never_stays_without_or_beside_a_foreign_nc(continuum_ds, tmp_path, caplog):
    out = tmp_path / "seed-1.nc"
    xdmf = out.with_suffix(".xdmf")
    xdmf.write_text("<Xdmf/>")  # left by a write killed between the two renames
    with caplog.at_level(logging.WARNING):
        assert output.write_run(continuum_ds, out, paraview=False) == [out]
    assert not xdmf.exists() and str(xdmf) in caplog.text
    output.write_run(continuum_ds, out)
    assert xdmf.exists()
    output.write_run(continuum_ds, out, paraview=False)  # the old series would describe the old .nc
    assert out.exists() and not xdmf.exists()


# ----------------------------------------------------------------------------- ParaView
def _xdmf_fields(ds):
    """name → (n_steps+1, ...) of what the .xdmf must hold (output module docstring)."""
    s = ds["gauss_stress"].values.mean(axis=2)  # element mean of the Gauss points, (step, el, 3, 3)
    n = ds.sizes["step"]
    fields = {"displacement": ds["displacement"].values, "cauchy_stress": s.reshape(n, -1, 9),
              "cauchy_stress_11": s[:, :, 0, 0],
              "region": np.repeat(ds["element_region"].values[None].astype(np.int32), n, axis=0)}
    if "element_omega" in ds:
        om = ds["element_omega"].values
        fields.update(omega=om.reshape(n, -1, 9), omega_11=om[:, :, 0, 0], omega_33=om[:, :, 2, 2])
    return fields


@pytest.mark.parametrize("which", ["network", "continuum"])
def test_the_paraview_series_holds_every_field_at_every_step_with_the_strain_as_time(which, network_ds,
                                                                                    continuum_ds, tmp_path):
    ds = network_ds if which == "network" else continuum_ds
    out = tmp_path / "seed-1.nc"
    output.write_run(ds, out)
    expect = _xdmf_fields(ds)
    assert ("omega" in expect) == (which == "network")
    strain = ds["engineering_strain"].values
    assert strain[0] == 0.0 and np.all(np.diff(strain) > 0)
    with meshio.xdmf.TimeSeriesReader(str(out.with_suffix(".xdmf"))) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == ds.sizes["step"]
        np.testing.assert_array_equal(points, ds["reference_coordinates"].values)
        np.testing.assert_array_equal(cells[0].data, ds["connectivity"].values)
        for k in range(reader.num_steps):
            t, point_data, cell_data = reader.read_data(k)
            # the time is the engineering strain, exactly (repr of a float64 round-trips)
            assert t == strain[k], (k, t, strain[k])
            assert set(point_data) | set(cell_data) == set(expect)
            for name, values in expect.items():
                got = point_data[name] if name in point_data else cell_data[name][0]
                # XML data of 17 significant digits (%.16e): float64 round-trips exactly
                np.testing.assert_array_equal(got, values[k], err_msg=f"{name} at step {k}")


def test_the_paraview_series_reads_in_vtk(network_ds, tmp_path):
    vtk = pytest.importorskip("vtk", reason="the vtk wheel is not installed in this environment (not a "
                                            "dependency of netfem): VTK's XDMF reader not tried")
    from vtk.util.numpy_support import vtk_to_numpy

    out = tmp_path / "seed-1.nc"
    output.write_run(network_ds, out)
    reader = vtk.vtkXdmf3Reader()
    reader.SetFileName(str(out.with_suffix(".xdmf")))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    np.testing.assert_array_equal(np.asarray(times), network_ds["engineering_strain"].values)
    expect = _xdmf_fields(network_ds)
    for k, t in enumerate(times):
        reader.UpdateTimeStep(t)
        grid = reader.GetOutputDataObject(0)
        if grid.IsA("vtkMultiBlockDataSet"):
            grid = grid.GetBlock(0)
        assert grid.GetNumberOfCells() == network_ds.sizes["element"]
        for name, values in expect.items():
            arr = grid.GetPointData().GetArray(name) or grid.GetCellData().GetArray(name)
            assert arr is not None, (name, k)
            np.testing.assert_allclose(vtk_to_numpy(arr).reshape(values[k].shape), values[k], rtol=1e-12,
                                       atol=0, err_msg=f"{name} at step {k}")


def test_paraview_times_must_be_finite_and_distinct(continuum_ds, tmp_path):
    bad = continuum_ds.copy()
    bad["engineering_strain"] = bad["engineering_strain"] * 0.0
    with pytest.raises(ValueError, match="ParaView times") as err:
        output.write_run(bad, tmp_path / "seed-1.nc")
    assert str(tmp_path / "seed-1.xdmf") in str(err.value)  # the error names the file
    assert list(tmp_path.iterdir()) == []
