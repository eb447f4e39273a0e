"""Networks prepared once for the RVE kernels: packed arrays over a whole pool.

For each network: interior crosslinks renumbered in minimum-degree elimination
order (so the kernels' interior vectors need no permutation), boundary
crosslinks listed with their reference positions X_b (they move to x = F X_b),
fiber ends encoded for the kernels, and the symbolic block LDLᵀ structure of
the interior stiffness with, per fiber, the storage index of every block it
adds to. Every element / Gauss point that uses network k reuses these arrays.

Encoding of a fiber end e: ``e >= 0`` is the interior position e,
``e < 0`` is the boundary crosslink ``-1 - e``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from netfem.network.model import Network
from netfem.rve.ordering import minimum_degree_pattern
from netfem.rve.params import RVEParams, stress_scale_kPa


@dataclass(frozen=True)
class PreparedNetworks:
    """Packed per-network arrays; network k owns rows ``*_off[k]:*_off[k+1]``.

    Attributes (all C-contiguous)
    -----------------------------
    int_off, bnd_off, fib_off, blk_off, row_off : (n_networks+1,) int64
        Offsets of interior crosslinks, boundary crosslinks, fibers, L blocks,
        row-structure entries.
    ptr_off : (n_networks+1,) int64
        Offsets into ``colptr``/``rowptr`` (network k has n_int[k]+1 entries).
    X_int : (Σ n_int, 3) float64
        Reference interior positions, in elimination order.
    X_bnd : (Σ n_bnd, 3) float64
        Reference boundary positions.
    fib_end : (Σ n_fib, 2) int64
        Encoded fiber ends (see module docstring).
    fib_L0 : (Σ n_fib,) float64
        Rest lengths.
    fib_blk : (Σ n_fib, 3) int64
        Local L-block index of the (a,a), (b,b) and off-diagonal (a,b) blocks, -1 if absent.
    colptr, rowidx, rowptr, rowk, rowq : int64
        Block pattern of L (``netfem.rve.ordering.BlockPattern``), local indices.
    int_node, bnd_node : int64
        Original node index (within its network) of each interior / boundary entry.
    total_length : (n_networks,) float64
        ℓ_tot of each network (dimensionless), for the physical scale.
    """

    int_off: np.ndarray
    bnd_off: np.ndarray
    fib_off: np.ndarray
    blk_off: np.ndarray
    row_off: np.ndarray
    ptr_off: np.ndarray
    X_int: np.ndarray
    X_bnd: np.ndarray
    fib_end: np.ndarray
    fib_L0: np.ndarray
    fib_blk: np.ndarray
    colptr: np.ndarray
    rowidx: np.ndarray
    rowptr: np.ndarray
    rowk: np.ndarray
    rowq: np.ndarray
    int_node: np.ndarray
    bnd_node: np.ndarray
    total_length: np.ndarray

    @property
    def n_networks(self) -> int:
        return self.int_off.size - 1

    def __len__(self) -> int:
        return self.n_networks

    @property
    def n_interior(self) -> np.ndarray:
        return np.diff(self.int_off)

    @property
    def n_boundary(self) -> np.ndarray:
        return np.diff(self.bnd_off)

    @property
    def n_fibers(self) -> np.ndarray:
        return np.diff(self.fib_off)

    @property
    def n_blocks(self) -> np.ndarray:
        return np.diff(self.blk_off)

    def stress_scale_kPa(self, params: RVEParams | None = None) -> np.ndarray:
        """(n_networks,) kPa per dimensionless stress unit: A / L² (docs/science.md, "The physical stress scale")."""
        return stress_scale_kPa(self.total_length, params)

    def kernel_args(self) -> tuple:
        """The arrays in the order the kernels take them."""
        return (self.int_off, self.bnd_off, self.fib_off, self.blk_off, self.row_off, self.ptr_off,
                self.X_bnd, self.fib_end, self.fib_L0, self.fib_blk,
                self.colptr, self.rowidx, self.rowptr, self.rowk, self.rowq)

    def node_positions(self, k: int, x_int: np.ndarray, F: np.ndarray) -> np.ndarray:
        """(n_nodes, 3) current positions of all crosslinks of network k, in its original
        numbering, from its interior positions ``x_int`` (elimination order) and F."""
        a, b = self.int_off[k], self.int_off[k + 1]
        c, d = self.bnd_off[k], self.bnd_off[k + 1]
        n = (b - a) + (d - c)
        out = np.empty((n, 3))
        out[self.int_node[a:b]] = x_int
        out[self.bnd_node[c:d]] = self.X_bnd[c:d] @ np.asarray(F, dtype=np.float64).T
        return out


def _prepare_one(net: Network, k: int):
    is_b = net.is_boundary
    interior = np.flatnonzero(~is_b)
    boundary = np.flatnonzero(is_b)
    n_int = interior.size
    local = np.full(net.n_nodes, -1, dtype=np.int64)
    local[interior] = np.arange(n_int)
    fn = net.fiber_nodes
    la, lb = local[fn[:, 0]], local[fn[:, 1]]
    counts = np.bincount(fn.ravel(), minlength=net.n_nodes)
    if np.any(counts[interior] == 0):
        i = int(interior[np.flatnonzero(counts[interior] == 0)[0]])
        raise ValueError(f"network {k}: interior crosslink {i} has no fiber")
    both = (la >= 0) & (lb >= 0)
    pattern = minimum_degree_pattern(n_int, np.stack([la[both], lb[both]], axis=1))
    pos_of_node = np.full(net.n_nodes, -1, dtype=np.int64)
    pos_of_node[interior] = pattern.position
    bidx = np.full(net.n_nodes, -1, dtype=np.int64)
    bidx[boundary] = np.arange(boundary.size)

    def encode(nodes):
        p = pos_of_node[nodes]
        return np.where(p >= 0, p, -1 - bidx[nodes])

    fib_end = np.stack([encode(fn[:, 0]), encode(fn[:, 1])], axis=1)
    fib_blk = np.full((net.n_fibers, 3), -1, dtype=np.int64)
    for f in range(net.n_fibers):
        ea, eb = fib_end[f]
        if ea >= 0:
            fib_blk[f, 0] = pattern.colptr[ea]
        if eb >= 0:
            fib_blk[f, 1] = pattern.colptr[eb]
        if ea >= 0 and eb >= 0:
            fib_blk[f, 2] = pattern.block_index(int(ea), int(eb))
    X_int = net.node_xyz[interior[pattern.order]]
    return dict(
        n_int=n_int, n_bnd=boundary.size, n_fib=net.n_fibers, n_blk=pattern.nblocks, n_row=pattern.rowk.size,
        X_int=X_int, X_bnd=net.node_xyz[boundary], fib_end=fib_end, fib_L0=net.fiber_length0, fib_blk=fib_blk,
        colptr=pattern.colptr, rowidx=pattern.rowidx, rowptr=pattern.rowptr, rowk=pattern.rowk, rowq=pattern.rowq,
        int_node=interior[pattern.order], bnd_node=boundary, total_length=net.total_length,
    )


def prepare_networks(networks) -> PreparedNetworks:
    """Prepare networks for the RVE kernels (ordering, symbolic factorization, packing).

    Parameters
    ----------
    networks : NetworkPool, Network, or sequence of Network
        A pool (``netfem.network.pool.NetworkPool``, anything iterable over
        ``Network``) or a list of networks. Network ids in the solver are the
        positions in this sequence (the pool index).
    """
    if isinstance(networks, Network):
        networks = [networks]
    try:
        nets: Sequence[Network] = list(networks)
    except TypeError:
        raise ValueError(f"networks must be a Network, a NetworkPool or a sequence of Network, "
                         f"got {type(networks).__name__}") from None
    if not nets:
        raise ValueError("networks is empty")
    for k, net in enumerate(nets):
        if not isinstance(net, Network):
            raise ValueError(f"networks[{k}] is a {type(net).__name__}, not a Network")
    parts = [_prepare_one(net, k) for k, net in enumerate(nets)]

    def off(key):
        return np.concatenate([[0], np.cumsum([p[key] for p in parts])]).astype(np.int64)

    def cat(key, dtype, shape=None):
        arrs = [np.asarray(p[key], dtype=dtype) for p in parts]
        out = np.concatenate(arrs) if arrs else np.empty(0, dtype)
        if shape is not None:
            out = out.reshape(shape)
        return np.ascontiguousarray(out)

    int_off = off("n_int")
    return PreparedNetworks(
        int_off=int_off, bnd_off=off("n_bnd"), fib_off=off("n_fib"), blk_off=off("n_blk"), row_off=off("n_row"),
        ptr_off=(int_off + np.arange(len(nets) + 1)).astype(np.int64),
        X_int=cat("X_int", np.float64, (-1, 3)), X_bnd=cat("X_bnd", np.float64, (-1, 3)),
        fib_end=cat("fib_end", np.int64, (-1, 2)), fib_L0=cat("fib_L0", np.float64),
        fib_blk=cat("fib_blk", np.int64, (-1, 3)),
        colptr=cat("colptr", np.int64), rowidx=cat("rowidx", np.int64), rowptr=cat("rowptr", np.int64),
        rowk=cat("rowk", np.int64), rowq=cat("rowq", np.int64),
        int_node=cat("int_node", np.int64), bnd_node=cat("bnd_node", np.int64),
        total_length=np.array([p["total_length"] for p in parts], dtype=np.float64),
    )
