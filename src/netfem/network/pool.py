"""Pools of Voronoi networks (paper §2.2.1: 100 networks per pool, one pool per run).

A pool stores ragged arrays (docs/architecture.md, "Files"): the node coordinates and fiber
connectivity of all networks concatenated, with per-network offsets::

    network k:  node_xyz[node_offset[k]:node_offset[k+1]]
                fiber_nodes[fiber_offset[k]:fiber_offset[k+1]]   (indices local to network k)
                boundary_face[node_offset[k]:node_offset[k+1]]

Network k of ``generate_pool(seed, size)`` is ``generate_voronoi_network((seed, k), ...)``,
i.e. seeded by ``numpy.random.SeedSequence([seed, k])``: any single network can be
regenerated on its own, and the first k networks of a pool do not depend on its size.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from netfem.network.model import FACE_NAMES, Network
from netfem.network.voronoi import (
    DEFAULT_BOX_HALF,
    DEFAULT_SEED_DENSITY,
    DEFAULT_SHORT_FIBER_TOL,
    generate_voronoi_network,
)
from netfem.provenance import cf_global_attributes

POOL_FORMAT = "netfem-network-pool"
POOL_FORMAT_VERSION = 1
SEED_DERIVATION = "network k uses numpy.random.default_rng(numpy.random.SeedSequence([seed, k]))"


@dataclass(frozen=True, eq=False)  # arrays: compare fields explicitly
class NetworkPool:
    """Networks stored as concatenated (ragged) arrays.

    Attributes
    ----------
    node_xyz : (N, 3) float64
        Reference crosslink coordinates of all networks, dimensionless.
    fiber_nodes : (M, 2) int64
        Fiber end nodes, indices local to each network.
    boundary_face : (N,) int8
        -1 interior, 0..5 the face of a boundary crosslink (``FACE_NAMES``).
    node_offset, fiber_offset : (n_networks + 1,) int64
        Network k owns rows ``offset[k]:offset[k+1]``.
    attrs : dict
        Provenance (generator, parameters, seed, netfem version); JSON-serialisable values.
    """

    node_xyz: np.ndarray
    fiber_nodes: np.ndarray
    boundary_face: np.ndarray
    node_offset: np.ndarray
    fiber_offset: np.ndarray
    attrs: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for name, dtype in (("node_xyz", np.float64), ("fiber_nodes", np.int64), ("boundary_face", np.int8),
                            ("node_offset", np.int64), ("fiber_offset", np.int64)):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name), dtype=dtype))
        _check_offsets(self.node_offset, self.node_xyz.shape[0] if self.node_xyz.ndim == 2 else -1,
                       "node_offset", "node_xyz")
        _check_offsets(self.fiber_offset, self.fiber_nodes.shape[0] if self.fiber_nodes.ndim == 2 else -1,
                       "fiber_offset", "fiber_nodes")
        if self.node_offset.shape != self.fiber_offset.shape:
            raise ValueError(f"node_offset {self.node_offset.shape} and fiber_offset {self.fiber_offset.shape} "
                             "must have the same length (n_networks + 1)")
        if self.boundary_face.shape != (self.node_xyz.shape[0],):
            raise ValueError(f"boundary_face must have shape ({self.node_xyz.shape[0]},), "
                             f"got {self.boundary_face.shape}")
        # Validate every network once (Network validates on construction).
        _ = self.networks

    @classmethod
    def from_networks(cls, networks: Sequence[Network], attrs: dict | None = None) -> "NetworkPool":
        if len(networks) == 0:
            raise ValueError("a pool needs at least one network")
        n_nodes = np.array([net.n_nodes for net in networks])
        n_fibers = np.array([net.n_fibers for net in networks])
        return cls(
            node_xyz=np.concatenate([net.node_xyz for net in networks]),
            fiber_nodes=np.concatenate([net.fiber_nodes for net in networks]),
            boundary_face=np.concatenate([net.boundary_face for net in networks]),
            node_offset=np.concatenate([[0], np.cumsum(n_nodes)]),
            fiber_offset=np.concatenate([[0], np.cumsum(n_fibers)]),
            attrs=dict(attrs or {}),
        )

    def __len__(self) -> int:
        return self.node_offset.size - 1

    def __getitem__(self, k: int) -> Network:
        return self.networks[k]

    def __iter__(self) -> Iterator[Network]:
        return iter(self.networks)

    @cached_property
    def networks(self) -> tuple[Network, ...]:
        """All networks (validated); views into the pool's arrays are copied by ``Network``."""
        out = []
        for k in range(len(self)):
            a, b = self.node_offset[k], self.node_offset[k + 1]
            c, d = self.fiber_offset[k], self.fiber_offset[k + 1]
            try:
                out.append(Network(self.node_xyz[a:b], self.fiber_nodes[c:d], self.boundary_face[a:b]))
            except ValueError as err:
                raise ValueError(f"network {k} of the pool is invalid: {err}") from None
        return tuple(out)

    @property
    def is_boundary(self) -> np.ndarray:
        """(N,) bool: boundary crosslinks of all networks."""
        return self.boundary_face >= 0

    @property
    def n_nodes(self) -> np.ndarray:
        """(n_networks,) int64: nodes per network."""
        return np.diff(self.node_offset)

    @property
    def n_fibers(self) -> np.ndarray:
        """(n_networks,) int64: fibers per network."""
        return np.diff(self.fiber_offset)

    @property
    def global_fiber_nodes(self) -> np.ndarray:
        """(M, 2) int64: fiber end nodes as indices into the concatenated ``node_xyz``."""
        return self.fiber_nodes + np.repeat(self.node_offset[:-1], self.n_fibers)[:, None]


def _check_offsets(off: np.ndarray, total: int, name: str, what: str) -> None:
    if off.ndim != 1 or off.size < 2:
        raise ValueError(f"{name} must be 1-D with n_networks + 1 >= 2 entries, got shape {off.shape}")
    if off[0] != 0:
        raise ValueError(f"{name}[0] must be 0, got {off[0]}")
    if np.any(np.diff(off) < 0):
        k = int(np.flatnonzero(np.diff(off) < 0)[0])
        raise ValueError(f"{name} must be non-decreasing; {name}[{k + 1}] = {off[k + 1]} < {name}[{k}] = {off[k]}")
    if total < 0:
        raise ValueError(f"{what} has the wrong number of dimensions")
    if off[-1] != total:
        raise ValueError(f"{name}[-1] = {off[-1]} but {what} has {total} rows")


def generate_pool(seed: int, size: int, **generator_kwargs) -> NetworkPool:
    """``size`` networks from one integer ``seed``; network k is seeded by ``SeedSequence([seed, k])``.

    ``generator_kwargs`` go to ``generate_voronoi_network`` (seed_density, box_half,
    short_fiber_tol) and are recorded, with their defaults, in ``pool.attrs``.
    """
    from netfem.limits import MAX_POOL_SIZE, MAX_SEED

    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"seed must be an integer in [0, {MAX_SEED}] (int64), got {seed!r}")
    if (isinstance(size, (bool, np.bool_)) or not isinstance(size, (int, np.integer))
            or not 1 <= size <= MAX_POOL_SIZE):
        raise ValueError(f"size must be an integer in [1, {MAX_POOL_SIZE}], got {size!r}")
    params = {"seed_density": DEFAULT_SEED_DENSITY, "box_half": DEFAULT_BOX_HALF,
              "short_fiber_tol": DEFAULT_SHORT_FIBER_TOL}
    unknown = set(generator_kwargs) - set(params)
    if unknown:
        raise ValueError(f"unknown generator parameter(s) {sorted(unknown)}; expected {sorted(params)}")
    params.update({k: float(v) for k, v in generator_kwargs.items()})
    networks = [generate_voronoi_network((int(seed), k), **params) for k in range(int(size))]
    attrs = {
        "generator": "netfem.network.voronoi.generate_voronoi_network",
        "seed": int(seed),
        "pool_size": int(size),
        "seed_derivation": SEED_DERIVATION,
        "generator_parameters": json.dumps(params, sort_keys=True),
        **{f"generator_{k}": v for k, v in params.items()},
    }
    return NetworkPool.from_networks(networks, attrs)


# ----------------------------------------------------------------------------- netCDF

_VARIABLES = {
    # name: (dims, dtype, attrs)
    "node_xyz": (("node", "xyz"), np.float64,
                 {"units": "1", "long_name": "reference crosslink coordinates in the RVE cube [-0.5, 0.5]^3 "
                  "(dimensionless, RVE edge = 1)"}),
    "fiber_nodes": (("fiber", "end"), np.int64,
                    {"units": "1", "long_name": "node indices of the fiber ends, local to each network"}),
    "boundary_face": (("node",), np.int8,
                      {"units": "1", "long_name": "face of a boundary crosslink (-1 interior)",
                       "flag_values": np.arange(-1, 6, dtype=np.int8),
                       "flag_meanings": "interior " + " ".join(f.replace("-", "_minus").replace("+", "_plus")
                                                              for f in FACE_NAMES)}),
    "is_boundary": (("node",), np.int8,
                    {"units": "1", "long_name": "1 for a boundary crosslink (moves affinely), 0 for interior"}),
    "node_offset": (("network_offset",), np.int64,
                    {"units": "1", "long_name": "network k owns nodes node_offset[k]:node_offset[k+1]"}),
    "fiber_offset": (("network_offset",), np.int64,
                     {"units": "1", "long_name": "network k owns fibers fiber_offset[k]:fiber_offset[k+1]"}),
}


def _history_command(pool: NetworkPool) -> str:
    """What made the pool, for its ``history`` entry: the generator call recorded in ``pool.attrs``."""
    a = pool.attrs
    if "seed" in a and "generator_parameters" in a:
        try:
            params = json.loads(a["generator_parameters"])
        except (TypeError, ValueError):
            params = {}
        args = ", ".join([f"seed={a['seed']}", f"size={a.get('pool_size', len(pool))}"]
                         + [f"{k}={v!r}" for k, v in sorted(params.items())])
        return f"netfem.network.pool.generate_pool({args}) written by netfem.network.pool.write_pool"
    return f"netfem.network.pool.write_pool ({len(pool)} networks)"


def pool_to_dataset(pool: NetworkPool):
    """The pool as an ``xarray.Dataset`` with units, long names and the global attributes of
    ``netfem.provenance.cf_global_attributes`` (``Conventions`` CF-1.10, ``history``, ``source``,
    ``references``, netfem version and source revision) beside the generator's (``pool.attrs``)."""
    import xarray as xr

    data = {
        "node_xyz": pool.node_xyz, "fiber_nodes": pool.fiber_nodes, "boundary_face": pool.boundary_face,
        "is_boundary": pool.is_boundary.astype(np.int8), "node_offset": pool.node_offset,
        "fiber_offset": pool.fiber_offset,
    }
    ds = xr.Dataset({name: (dims, data[name], dict(attrs)) for name, (dims, _, attrs) in _VARIABLES.items()},
                    coords={"xyz": ("xyz", np.array(["x", "y", "z"]),
                                    {"long_name": "Cartesian component of node_xyz (RVE axes 1, 2, 3)"})})
    # CF global attributes and provenance (netfem.provenance): these describe this writing of the file and
    # win over a read pool's own; its history is kept below the new entry
    attrs = cf_global_attributes("Voronoi fiber-network pool (netfem)", _history_command(pool),
                                 previous_history=pool.attrs.get("history"))
    attrs.update({"format": POOL_FORMAT, "format_version": POOL_FORMAT_VERSION, "n_networks": len(pool)})
    for k, v in pool.attrs.items():
        attrs.setdefault(k, v)
    ds.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list, tuple, bool)) or v is None else v)
                     for k, v in attrs.items()})
    return ds


def write_pool(pool: NetworkPool, path: str | os.PathLike) -> Path:
    """Write ``pool`` to netCDF-4 at ``path`` atomically; exact (lossless) round trip."""
    from netfem.io import write_dataset_atomic

    ds = pool_to_dataset(pool)
    for name in _VARIABLES:
        ds[name].encoding.update({"_FillValue": None, "zlib": True, "complevel": 4})
    # the component labels as a char array, not a netCDF-4 string: readable by classic-model tools and the
    # CF checker (the decoded values are the same strings)
    ds.variables["xyz"].encoding["dtype"] = "S1"
    write_dataset_atomic(ds, path, kind="network pool")
    return Path(path)


def read_pool(path: str | os.PathLike) -> NetworkPool:
    """Read a pool written by ``write_pool``; validates the file and every network.

    Raises ``ValueError`` naming the file and the problem for a missing, unreadable
    (corrupt, truncated) or inconsistent file.
    """
    import xarray as xr

    from netfem.io import note_input

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"network pool {path}: no such file")
    note_input(path, "network pool")
    try:
        with xr.open_dataset(path, engine="netcdf4", mask_and_scale=False, decode_times=False) as ds:
            ds = ds.load()
    except Exception as err:  # netCDF4/HDF5 raise OSError, RuntimeError, KeyError, ... on damage
        raise ValueError(f"network pool {path}: not a readable netCDF file ({type(err).__name__}: {err})") from None
    if ds.attrs.get("format") != POOL_FORMAT:
        raise ValueError(f"network pool {path}: attribute format={ds.attrs.get('format')!r}, "
                         f"expected {POOL_FORMAT!r}")
    arrays = {}
    for name, (dims, dtype, _) in _VARIABLES.items():
        if name not in ds:
            raise ValueError(f"network pool {path}: variable {name!r} is missing")
        var = ds[name]
        if var.dims != dims:
            raise ValueError(f"network pool {path}: variable {name!r} has dims {var.dims}, expected {dims}")
        if var.dtype != dtype:
            raise ValueError(f"network pool {path}: variable {name!r} has dtype {var.dtype}, "
                             f"expected {np.dtype(dtype)}")
        arrays[name] = var.values
    if ds.sizes.get("xyz") != 3 or ds.sizes.get("end") != 2:
        raise ValueError(f"network pool {path}: dimensions xyz and end must have sizes 3 and 2")
    if not np.array_equal(arrays["is_boundary"], (arrays["boundary_face"] >= 0).astype(np.int8)):
        raise ValueError(f"network pool {path}: is_boundary disagrees with boundary_face")
    attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in ds.attrs.items()}
    n_attr = attrs.get("n_networks")
    if n_attr is not None and int(n_attr) != arrays["node_offset"].size - 1:
        raise ValueError(f"network pool {path}: n_networks = {n_attr} but the offsets describe "
                         f"{arrays['node_offset'].size - 1} networks")
    try:
        return NetworkPool(arrays["node_xyz"], arrays["fiber_nodes"], arrays["boundary_face"],
                           arrays["node_offset"], arrays["fiber_offset"], attrs=attrs)
    except ValueError as err:
        raise ValueError(f"network pool {path}: {err}") from None
