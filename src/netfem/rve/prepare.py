"""Networks prepared once for the RVE kernels: packed arrays over a whole pool.

For each network: interior crosslinks renumbered in minimum-degree elimination
order (so the kernels' interior vectors need no permutation), boundary
crosslinks listed with their reference positions X_b (they move to x = F X_b),
fiber ends encoded for the kernels, and the symbolic block LDLᵀ structure of
the interior stiffness with, per fiber, the storage index of every block it
adds to. Every element / Gauss point that uses network k reuses these arrays.

Encoding of a fiber end e: ``e >= 0`` is the interior position e,
``e < 0`` is the boundary crosslink ``-1 - e``.

With ``bending=True`` the angular springs of every pair of fibers at an interior crosslink
(``netfem.rve.bending``) are listed too, and since a spring couples the pair's two outer crosslinks,
the ordering and the block pattern are those of the fiber graph plus an edge between the outer ends of
every pair. Without it (the paper's truss) no pair is listed and the ordering, the pattern and every
array are what they are without the option.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import math

import numpy as np

from netfem.network.model import Network
from netfem.rve.bending import C0_LIMIT, PB_AA, PB_AB, PB_AC, PB_BB, PB_BC, PB_CC, PB_N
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
    pair_off : (n_networks+1,) int64
        Offsets of the angular springs (all zero without bending).
    pair_end : (Σ n_pairs, 3) int64
        Encoded ends (a, c, b) of each spring, c the interior crosslink (``netfem.rve.bending``).
    pair_c0 : (Σ n_pairs,) float64
        cos θ0 of the reference network, clipped to ±``C0_LIMIT``.
    pair_kref : (Σ n_pairs,) float64
        1 / (4 π ℓ_tot ℓ_p), ℓ_p the mean rest length of the pair's two fibers: the spring stiffness
        k_p / (A L) per unit bending factor bending_scale · φ.
    pair_blk : (Σ n_pairs, 6) int64
        L-block index of the spring's blocks (columns ``netfem.rve.bending.PB_*``).
    bending : bool
        Whether the springs are listed and in the pattern (``prepare_networks(..., bending=True)``).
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
    pair_off: np.ndarray
    pair_end: np.ndarray
    pair_c0: np.ndarray
    pair_kref: np.ndarray
    pair_blk: np.ndarray
    bending: bool = False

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
                self.colptr, self.rowidx, self.rowptr, self.rowk, self.rowq,
                self.pair_off, self.pair_end, self.pair_c0, self.pair_kref, self.pair_blk)

    @property
    def n_pairs(self) -> np.ndarray:
        return np.diff(self.pair_off)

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


def _pairs(net: Network):
    """(fiber i, fiber j, crosslink c) of every pair of fibers meeting at an interior crosslink c
    (i < j), leaving out pairs whose two fibers join the same two crosslinks."""
    fn = net.fiber_nodes
    inc: list[list[int]] = [[] for _ in range(net.n_nodes)]
    for f, (a, b) in enumerate(fn):
        inc[a].append(f)
        inc[b].append(f)
    out = []
    for c in np.flatnonzero(~net.is_boundary):
        fs = inc[c]
        for u in range(len(fs)):
            for v in range(u + 1, len(fs)):
                i, j = fs[u], fs[v]
                oi = fn[i, 1] if fn[i, 0] == c else fn[i, 0]
                oj = fn[j, 1] if fn[j, 0] == c else fn[j, 0]
                if oi != oj:
                    out.append((i, j, int(c), int(oi), int(oj)))
    return out


def _prepare_one(net: Network, k: int, bending: bool):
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
    edges = np.stack([la[both], lb[both]], axis=1)
    pairs = _pairs(net) if bending else []
    if pairs:
        po = np.array([(local[oi], local[oj]) for _, _, _, oi, oj in pairs], dtype=np.int64)
        po = po[(po[:, 0] >= 0) & (po[:, 1] >= 0)]
        edges = np.concatenate([edges, po])  # a spring couples its two outer crosslinks
    pattern = minimum_degree_pattern(n_int, edges)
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
    n_pair = len(pairs)
    pair_end = np.zeros((n_pair, 3), dtype=np.int64)
    pair_c0 = np.zeros(n_pair)
    pair_kref = np.zeros(n_pair)
    pair_blk = np.full((n_pair, PB_N), -1, dtype=np.int64)
    L0 = net.fiber_length0
    X = net.node_xyz

    def off_block(p, q):
        # block (p, q), rows of p: as is where the pattern holds (p, q) (p later), else transposed
        if p < 0 or q < 0:
            return -1
        qi = pattern.block_index(int(p), int(q))
        return qi if p > q else -2 - qi

    for r, (i, j, c, oi, oj) in enumerate(pairs):
        ea, ec, eb = encode(np.array([oi, c, oj]))
        pair_end[r] = (ea, ec, eb)
        da, db = X[oi] - X[c], X[oj] - X[c]
        c0 = float(da @ db / (np.linalg.norm(da) * np.linalg.norm(db)))
        pair_c0[r] = min(max(c0, -C0_LIMIT), C0_LIMIT)
        pair_kref[r] = 1.0 / (4.0 * math.pi * net.total_length * 0.5 * (L0[i] + L0[j]))
        pair_blk[r, PB_AA] = pattern.colptr[ea] if ea >= 0 else -1
        pair_blk[r, PB_BB] = pattern.colptr[eb] if eb >= 0 else -1
        pair_blk[r, PB_CC] = pattern.colptr[ec]
        pair_blk[r, PB_AB] = off_block(ea, eb)
        pair_blk[r, PB_AC] = off_block(ea, ec)
        pair_blk[r, PB_BC] = off_block(eb, ec)
    return dict(
        n_int=n_int, n_bnd=boundary.size, n_fib=net.n_fibers, n_blk=pattern.nblocks, n_row=pattern.rowk.size,
        X_int=X_int, X_bnd=net.node_xyz[boundary], fib_end=fib_end, fib_L0=net.fiber_length0, fib_blk=fib_blk,
        colptr=pattern.colptr, rowidx=pattern.rowidx, rowptr=pattern.rowptr, rowk=pattern.rowk, rowq=pattern.rowq,
        int_node=interior[pattern.order], bnd_node=boundary, total_length=net.total_length,
        n_pair=n_pair, pair_end=pair_end, pair_c0=pair_c0, pair_kref=pair_kref, pair_blk=pair_blk,
    )


def prepare_networks(networks, bending: bool = False) -> PreparedNetworks:
    """Prepare networks for the RVE kernels (ordering, symbolic factorization, packing).

    Parameters
    ----------
    networks : NetworkPool, Network, or sequence of Network
        A pool (``netfem.network.pool.NetworkPool``, anything iterable over
        ``Network``) or a list of networks. Network ids in the solver are the
        positions in this sequence (the pool index).
    bending : bool
        List the angular springs at the interior crosslinks and order for them (needed by
        ``RVEParams.bending_scale > 0``). False (the paper's truss): the arrays are exactly those
        of a preparation without the option.
    """
    if not isinstance(bending, (bool, np.bool_)):
        raise ValueError(f"bending must be True or False, got {bending!r}")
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
    parts = [_prepare_one(net, k, bool(bending)) for k, net in enumerate(nets)]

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
        pair_off=off("n_pair"), pair_end=cat("pair_end", np.int64, (-1, 3)), pair_c0=cat("pair_c0", np.float64),
        pair_kref=cat("pair_kref", np.float64), pair_blk=cat("pair_blk", np.int64, (-1, PB_N)),
        bending=bool(bending),
    )
