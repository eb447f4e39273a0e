"""A network run killed at chosen moments of its writes, then rerun with the same arguments.

The kill is injected, not timed: ``NETFEM_FAULT`` (``netfem.io`` module docstring)
makes the writer ``os._exit`` at the named moment — no exception handler, no
``finally`` block runs, as with ``SIGKILL``. Each scenario runs ``netfem run`` in a
subprocess with the fault, checks what the kill left on disk, reruns the same
command without it and checks that

* the rerun resumed from the checkpoint the kill left (the step is in its log:
  the test would not notice a rerun that silently started over otherwise),
* the output equals an uninterrupted run's bit for bit — every variable, its
  attributes and the global attributes — apart from the wall-clock variables
  (``output.WALL_CLOCK``) and the ``resumed`` attribute, and the ``.xdmf`` is
  byte for byte the uninterrupted run's (a resumed run is the same computation:
  ``netfem.study.checkpoint``),
* nothing else is left: no temporary, no checkpoint, no ``.xdmf`` without ``.nc``.

Sizes (the tiny gmsh cell mesh 2, 1, 3 with a rigid cell: 36 matrix elements, 288 RVEs; a pool of
3 networks of seed density 7; 3 load steps of 0.5 %, the paper's increment) keep the file at
about 40 s of CPU (9 processes); nothing asserted depends on them. An unusable checkpoint at the
start of a run (empty, truncated, not fitting) is tested in-process in tests/test_checkpoint_io.py.
"""

import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from netfem import io
from netfem.network import generate_pool, write_pool
from netfem.study import checkpoint as ckpt
from netfem.study.cases import CaseSpec
from netfem.study.output import WALL_CLOCK

SEED = 5
N_STEPS = 3
OUT = f"seed-{SEED}.nc"
XDMF = f"seed-{SEED}.xdmf"
CKPT = OUT + ".checkpoint.npz"
#: Attributes that say how the file came about, not what it holds (the history: when, and the command
#: line, whose --out is another directory here).
HISTORY_ATTRS = {"resumed", "history"}

#: name → (NETFEM_FAULT, checkpoint step left by the kill = step the rerun resumes from,
#:         files the kill leaves: visible names, and temporaries as (prefix, suffix))
SCENARIOS = {
    # killed right after step 2's checkpoint was renamed into place (writes: steps 0, 1, 2)
    "after step 2's checkpoint": (f"after-rename:{CKPT}:3", 2, {CKPT}, []),
    # killed during step 2's checkpoint write: its temporary complete, not renamed
    "during step 2's checkpoint write": (f"after-temp-write:{CKPT}:3", 1, {CKPT}, [(f".{CKPT}.", ".npz")]),
    # killed during the output write: both temporaries complete, nothing renamed
    "during the output write": (f"after-temp-write:{OUT}", N_STEPS, {CKPT},
                                [(f".{OUT}.", ".nc"), (f".{XDMF}.", ".xdmf")]),
    # killed between the two renames of the output: the .xdmf in place, the .nc not
    "between the .xdmf and .nc renames": (f"after-rename:{XDMF}", N_STEPS, {CKPT, XDMF}, [(f".{OUT}.", ".nc")]),
}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """(mesh file, pool file, spec JSON) of the run."""
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    d = tmp_path_factory.mktemp("inputs")
    write_mesh(build_cell_mesh("t", 0.10, 2, 1, 3), d / "t.msh")
    write_pool(generate_pool(SEED, 3, seed_density=7.0), d / f"pool-{SEED}.nc")
    spec = CaseSpec(name="rigid_network_kill", matrix="network", cell="rigid", mesh="t", final_stretch=1.015,
                    n_steps=N_STEPS, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
                    fiber_radius_nm=100.0, fiber_volume_fraction=0.04, threads=1)
    return d / "t.msh", d / f"pool-{SEED}.nc", spec.to_json()


def netfem_run(inputs, out_dir, fault=None) -> subprocess.CompletedProcess:
    """``netfem run`` of the case into ``out_dir`` in a new process, the same arguments every time."""
    mesh, pool, spec = inputs
    env = {k: v for k, v in os.environ.items() if k != io.FAULT_ENV}
    if fault:
        env[io.FAULT_ENV] = fault
    cmd = [sys.executable, "-m", "netfem", "run", "--spec", spec, "--seed", str(SEED), "--mesh-file", str(mesh),
           "--pool", str(pool), "--out", str(out_dir / OUT)]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def reference(inputs, tmp_path_factory):
    d = tmp_path_factory.mktemp("uninterrupted")
    r = netfem_run(inputs, d)
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(d)) == [OUT, XDMF]
    return d


def assert_same_run(path, ref_path):
    with xr.open_dataset(path, decode_times=False) as a, xr.open_dataset(ref_path, decode_times=False) as b:
        assert set(a.variables) == set(b.variables) and dict(a.sizes) == dict(b.sizes)
        for name in b.variables:
            assert a[name].dims == b[name].dims and a[name].dtype == b[name].dtype, name
            assert a[name].attrs == b[name].attrs, name
            if name not in WALL_CLOCK:
                np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        differ = {k for k in set(a.attrs) | set(b.attrs) if a.attrs.get(k) != b.attrs.get(k)}
        assert differ <= HISTORY_ATTRS, differ
        assert a.attrs["resumed"] == "true" and b.attrs["resumed"] == "false"


@pytest.mark.parametrize("moment", list(SCENARIOS))
def test_a_run_killed_at_a_write_resumes_to_the_uninterrupted_result(moment, inputs, reference, tmp_path):
    fault, resume_step, left, temporaries = SCENARIOS[moment]
    killed = netfem_run(inputs, tmp_path, fault)
    assert killed.returncode == io.FAULT_EXIT_CODE, killed.stderr  # stopped by the fault, not by an error
    names = set(os.listdir(tmp_path))
    visible = {n for n in names if not n.startswith(".")}
    hidden = sorted(n for n in names if n.startswith("."))
    assert visible == left, (moment, names)
    assert len(hidden) == len(temporaries) and all(
        any(h.startswith(p) and h.endswith(s) for h in hidden) for p, s in temporaries), (moment, hidden)
    meta, _ = ckpt.read_checkpoint(tmp_path / CKPT, {})
    assert meta["step"] == resume_step

    rerun = netfem_run(inputs, tmp_path)
    assert rerun.returncode == 0, rerun.stderr
    assert f"resuming from checkpoint {tmp_path / CKPT} at step {resume_step}" in rerun.stderr
    for h in hidden:  # every leftover of the killed write was removed, each with a warning naming it
        assert f"removed {tmp_path / h}" in rerun.stderr, (h, rerun.stderr)
    if XDMF in left:
        assert f"removed {tmp_path / XDMF}: a ParaView series without its {OUT}" in rerun.stderr
    assert sorted(os.listdir(tmp_path)) == [OUT, XDMF]  # no temporary, no checkpoint, the pair
    assert_same_run(tmp_path / OUT, reference / OUT)
    assert (tmp_path / XDMF).read_bytes() == (reference / XDMF).read_bytes()
