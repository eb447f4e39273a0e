"""NetworkPool, its netCDF file (exact round trip, clear errors) and the pool CLI commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import netfem
from netfem.cli import main
from netfem.network import NetworkPool, generate_pool, read_pool, write_pool
from netfem.network.pool import pool_to_dataset

ARRAYS = ("node_xyz", "fiber_nodes", "boundary_face", "node_offset", "fiber_offset")


@pytest.fixture(scope="module")
def pool():
    return generate_pool(4, 10, seed_density=18.0)


@pytest.fixture()
def pool_file(pool, tmp_path):
    return write_pool(pool, tmp_path / "pool-4.nc")


def test_pool_layout(pool):
    assert len(pool) == 10 and len(pool.networks) == 10
    assert pool.node_offset[0] == 0 and pool.node_offset[-1] == pool.node_xyz.shape[0]
    for k, net in enumerate(pool):
        a, b = pool.node_offset[k], pool.node_offset[k + 1]
        np.testing.assert_array_equal(net.node_xyz, pool.node_xyz[a:b])
        assert net.fiber_nodes.max() < net.n_nodes  # indices local to the network
    g = pool.global_fiber_nodes
    np.testing.assert_array_equal(pool.node_xyz[g[pool.fiber_offset[3]]],
                                  pool[3].node_xyz[pool[3].fiber_nodes[0]])
    again = NetworkPool.from_networks(pool.networks)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(again, name), getattr(pool, name))


def test_round_trip_is_exact(pool, pool_file):
    back = read_pool(pool_file)
    for name in ARRAYS:
        a, b = getattr(pool, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    assert back.attrs["seed"] == 4 and back.attrs["pool_size"] == 10
    assert back.attrs["generator_seed_density"] == 18.0
    assert back.attrs["netfem_version"] == netfem.__version__
    assert "SeedSequence([seed, k])" in back.attrs["seed_derivation"]
    # no temporary file left beside the target (atomic write)
    assert [p.name for p in pool_file.parent.iterdir()] == [pool_file.name]


def test_file_has_units_and_long_names(pool_file):
    with xr.open_dataset(pool_file) as ds:
        for name in ARRAYS + ("is_boundary",):
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
        np.testing.assert_array_equal(ds["is_boundary"].values, ds["boundary_face"].values >= 0)


def test_truncated_file(pool_file):
    data = pool_file.read_bytes()
    pool_file.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=rf"{pool_file.name}.*not a readable netCDF"):
        read_pool(pool_file)


def test_corrupt_file(tmp_path):
    bad = tmp_path / "garbage.nc"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)) * 8)
    with pytest.raises(ValueError, match="garbage.nc"):
        read_pool(bad)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        read_pool(tmp_path / "absent.nc")


def _rewrite(pool, path, **changes):
    ds = pool_to_dataset(pool)
    for name, value in changes.items():
        ds[name] = (ds[name].dims, value, ds[name].attrs)
    ds.to_netcdf(path)
    return path


def test_inconsistent_offsets(pool, tmp_path):
    off = pool.node_offset.copy()
    off[-1] += 1
    with pytest.raises(ValueError, match=r"bad.nc.*node_offset\[-1\]"):
        read_pool(_rewrite(pool, tmp_path / "bad.nc", node_offset=off))
    off = pool.fiber_offset.copy()
    off[3], off[4] = off[4], off[3]
    with pytest.raises(ValueError, match=r"fiber_offset must be non-decreasing"):
        read_pool(_rewrite(pool, tmp_path / "bad2.nc", fiber_offset=off))


def test_invalid_network_is_named(pool, tmp_path):
    xyz = pool.node_xyz.copy()
    k = 2
    i = pool.node_offset[k] + int(np.flatnonzero(pool[k].is_boundary)[0])
    face = pool.boundary_face[i]
    xyz[i, face // 2] *= 0.99  # a boundary node moved off its face
    with pytest.raises(ValueError, match=rf"moved.nc.*network {k} .*off its face"):
        read_pool(_rewrite(pool, tmp_path / "moved.nc", node_xyz=xyz))
    fib = pool.fiber_nodes.copy()
    fib[pool.fiber_offset[5], 1] = pool[5].n_nodes  # index outside network 5
    with pytest.raises(ValueError, match="network 5 .*out of range"):
        read_pool(_rewrite(pool, tmp_path / "index.nc", fiber_nodes=fib))


def test_missing_variable_and_wrong_format(pool, tmp_path):
    ds = pool_to_dataset(pool).drop_vars("fiber_offset")
    ds.to_netcdf(tmp_path / "novar.nc")
    with pytest.raises(ValueError, match="'fiber_offset' is missing"):
        read_pool(tmp_path / "novar.nc")
    xr.Dataset({"x": ("a", np.arange(3))}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(ValueError, match="other.nc: attribute format"):
        read_pool(tmp_path / "other.nc")


def test_generate_pool_arguments():
    with pytest.raises(ValueError, match="size"):
        generate_pool(1, 0)
    with pytest.raises(ValueError, match="unknown generator parameter"):
        generate_pool(1, 2, density=3.0)


def test_cli_pool_and_pool_stats(tmp_path, capsys):
    out = tmp_path / "networks" / "pool-3.nc"
    assert main(["pool", "--seed", "3", "--size", "4", "--out", str(out)]) == 0
    pool = read_pool(out)
    np.testing.assert_array_equal(pool.node_xyz, generate_pool(3, 4).node_xyz)
    capsys.readouterr()
    fig = tmp_path / "figures" / "network_pools.png"
    assert main(["pool-stats", str(out), "--out", str(fig)]) == 0
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads(fig.with_suffix(".json").read_text())[str(out)]
    assert summary == json.loads(capsys.readouterr().out)[str(out)]
    assert summary["n_networks"] == 4
    assert summary["fibers"]["mean"] == pytest.approx(pool.n_fibers.mean())
    hist = {int(k): v for k, v in summary["interior_connectivity_histogram"].items()}
    assert sum(hist.values()) == int((~pool.is_boundary).sum())
    assert sum(summary["omega_mean_diagonal"]) == pytest.approx(1.0, abs=1e-14)  # trace Ω = 1
    # a bad file is a clean error (exit 2), not a traceback
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"not netcdf")
    assert main(["pool-stats", str(bad), "--out", str(fig)]) == 2
