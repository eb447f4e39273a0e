"""Fill-reducing ordering and symbolic block LDLᵀ structure of an RVE's interior stiffness.

The interior stiffness K_ii of a pin-jointed network is made of 3×3 blocks,
one per pair of interior crosslinks joined by a fiber. Its sparsity pattern
depends only on the network's connectivity, so the ordering and the pattern of
the factor L are computed once per network (here, in plain Python: it runs
once per pool network) and reused by every numeric factorization.

Ordering: exact minimum degree on the crosslink graph (eliminate the node of
smallest current degree, ties to the smallest index, then join its neighbours
into a clique). The elimination graph it builds *is* the block pattern of L.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BlockPattern:
    """Symbolic block structure of L for one network (``n`` interior crosslinks).

    Attributes
    ----------
    order : (n,) int64
        ``order[p]`` is the interior-crosslink index (0..n-1) eliminated at step p.
    position : (n,) int64
        Inverse of ``order``: elimination position of each interior crosslink.
    colptr : (n+1,) int64
        Block column j of L holds blocks ``colptr[j]:colptr[j+1]``; the first is
        the diagonal block, the others are sorted by block row.
    rowidx : (nblk,) int64
        Block row of each stored block.
    rowptr, rowk, rowq : (n+1,), (nrow,), (nrow,) int64
        Row structure of the strictly lower part: block row j has the nonzero
        blocks L[j, rowk[r]], stored at index ``rowq[r]``, for r in rowptr[j]:rowptr[j+1]
        (columns ascending). The left-looking factorization walks these.
    """

    order: np.ndarray
    position: np.ndarray
    colptr: np.ndarray
    rowidx: np.ndarray
    rowptr: np.ndarray
    rowk: np.ndarray
    rowq: np.ndarray

    @property
    def n(self) -> int:
        return self.order.shape[0]

    @property
    def nblocks(self) -> int:
        return self.rowidx.shape[0]

    def block_index(self, i: int, j: int) -> int:
        """Storage index of block L[i, j] (elimination positions, i ≥ j)."""
        if i < j:
            i, j = j, i
        lo, hi = self.colptr[j], self.colptr[j + 1]
        k = lo + int(np.searchsorted(self.rowidx[lo + 1:hi], i)) + 1 if i != j else lo
        if k >= hi or self.rowidx[k] != i:
            raise KeyError(f"block ({i}, {j}) is not in the pattern of L")
        return k


def minimum_degree_pattern(n: int, edges: np.ndarray) -> BlockPattern:
    """Order ``n`` graph nodes by exact minimum degree and build the block pattern of L.

    Parameters
    ----------
    n : int
        Number of nodes (interior crosslinks).
    edges : (m, 2) int
        Node pairs coupled in K (duplicates and either orientation allowed).
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    adj: list[set[int]] = [set() for _ in range(n)]
    for a, b in edges:
        if a != b:
            adj[a].add(int(b))
            adj[b].add(int(a))
    degree = np.array([len(s) for s in adj], dtype=np.int64)
    big = np.iinfo(np.int64).max
    alive = np.ones(n, dtype=bool)
    order = np.empty(n, dtype=np.int64)
    cliques: list[list[int]] = []
    for step in range(n):
        v = int(np.argmin(np.where(alive, degree, big)))  # ties: smallest index
        order[step] = v
        nbrs = adj[v]
        cliques.append(sorted(nbrs))
        alive[v] = False
        for u in nbrs:
            s = adj[u]
            s.discard(v)
            s.update(w for w in nbrs if w != u)
            degree[u] = len(s)
        adj[v] = set()
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n, dtype=np.int64)

    colptr = np.zeros(n + 1, dtype=np.int64)
    rows: list[np.ndarray] = []
    for j in range(n):
        r = np.sort(position[np.asarray(cliques[j], dtype=np.int64)]) if cliques[j] else np.empty(0, np.int64)
        rows.append(np.concatenate(([j], r)).astype(np.int64))
        colptr[j + 1] = colptr[j] + 1 + r.size
    rowidx = np.concatenate(rows) if rows else np.empty(0, np.int64)

    # Row structure of the strictly lower part (columns ascending within a row).
    counts = np.zeros(n, dtype=np.int64)
    for j in range(n):
        for q in range(colptr[j] + 1, colptr[j + 1]):
            counts[rowidx[q]] += 1
    rowptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=rowptr[1:])
    fill = rowptr[:-1].copy()
    rowk = np.empty(rowptr[-1], dtype=np.int64)
    rowq = np.empty(rowptr[-1], dtype=np.int64)
    for j in range(n):
        for q in range(colptr[j] + 1, colptr[j + 1]):
            i = rowidx[q]
            rowk[fill[i]] = j
            rowq[fill[i]] = q
            fill[i] += 1
    return BlockPattern(order, position, colptr, rowidx, rowptr, rowk, rowq)
