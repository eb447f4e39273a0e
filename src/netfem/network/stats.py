"""Statistics of networks and pools: fiber counts, lengths, connectivity, Ω (Eq. 11)."""

from __future__ import annotations

import numpy as np

from netfem.network.model import Network
from netfem.network.orientation import orientation_tensors
from netfem.network.pool import NetworkPool


def node_degree(network: Network) -> np.ndarray:
    """(n_nodes,) int64: number of fibers at each crosslink (its connectivity)."""
    return np.bincount(network.fiber_nodes.ravel(), minlength=network.n_nodes)


def interior_connectivity_histogram(networks) -> dict[int, int]:
    """{connectivity: number of interior crosslinks} over one network or an iterable of them."""
    if isinstance(networks, Network):
        networks = [networks]
    counts: dict[int, int] = {}
    for net in networks:
        deg = node_degree(net)[~net.is_boundary]
        for value, c in zip(*np.unique(deg, return_counts=True)):
            counts[int(value)] = counts.get(int(value), 0) + int(c)
    return dict(sorted(counts.items()))


def pool_orientation_tensors(pool: NetworkPool) -> np.ndarray:
    """(n_networks, 3, 3): reference-state Ω (Eq. 11) of every network of the pool."""
    return orientation_tensors(pool.node_xyz, pool.fiber_nodes, pool.node_offset, pool.fiber_offset)


def _describe(x) -> dict:
    x = np.asarray(x, dtype=np.float64)
    return {"mean": float(x.mean()), "sd": float(x.std(ddof=1)) if x.size > 1 else 0.0,
            "min": float(x.min()), "max": float(x.max())}


def pool_summary(pool: NetworkPool) -> dict:
    """JSON-ready summary of a pool: fiber counts, lengths, connectivity and Ω (what ``netfem pool-stats`` reports).

    ``sd`` is the sample standard deviation over networks (ddof = 1);
    ``omega_mean_se`` the standard error of the pool-mean Ω (sd / sqrt(n)).
    """
    nets = pool.networks
    n_bnd = np.array([int(net.is_boundary.sum()) for net in nets])
    n_int = pool.n_nodes - n_bnd
    lengths = np.concatenate([net.fiber_length0 for net in nets])
    omega = pool_orientation_tensors(pool)
    hist = interior_connectivity_histogram(nets)
    total_int = sum(hist.values())
    n = len(pool)
    return {
        "n_networks": n,
        "attrs": {k: v for k, v in pool.attrs.items() if isinstance(v, (str, int, float))},
        "fibers": _describe(pool.n_fibers),
        "nodes": _describe(pool.n_nodes),
        "interior_crosslinks": _describe(n_int),
        "boundary_crosslinks": _describe(n_bnd),
        "fiber_length": _describe(lengths),
        "total_length": _describe([net.total_length for net in nets]),
        "interior_connectivity_histogram": {str(k): v for k, v in hist.items()},
        "interior_connectivity_4_fraction": hist.get(4, 0) / total_int if total_int else float("nan"),
        "omega_mean": omega.mean(axis=0).tolist(),
        "omega_mean_diagonal": np.diagonal(omega.mean(axis=0)).tolist(),
        "omega_sd_diagonal": np.diagonal(omega.std(axis=0, ddof=1)).tolist() if n > 1 else [0.0] * 3,
        "omega_mean_se": (omega.std(axis=0, ddof=1) / np.sqrt(n)).tolist() if n > 1 else None,
    }
