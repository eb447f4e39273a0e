"""Graph kernels for the network generator: union-find merging and load-bearing blocks.

Pure functions on integer arrays; the block decomposition is a Numba kernel
(an iterative Hopcroft–Tarjan biconnected-components DFS), the reference it is
tested against lives in ``tests/test_network_generator.py``.
"""

from __future__ import annotations

import numba
import numpy as np


def union_find_labels(n: int, pairs: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``n`` items joined by ``pairs`` (k, 2).

    Labels are 0..n_labels-1, numbered in order of each component's smallest item,
    so the result is deterministic.
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    return _union_find(n, pairs)


@numba.njit(cache=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@numba.njit(cache=True)
def _union_find(n, pairs):
    parent = np.arange(n)
    for k in range(pairs.shape[0]):
        a = _find(parent, pairs[k, 0])
        b = _find(parent, pairs[k, 1])
        if a != b:
            # the smaller index becomes the root: labels follow the smallest member
            if a < b:
                parent[b] = a
            else:
                parent[a] = b
    label = -np.ones(n, dtype=np.int64)
    out = np.empty(n, dtype=np.int64)
    n_labels = 0
    for i in range(n):
        r = _find(parent, i)
        if label[r] < 0:
            label[r] = n_labels
            n_labels += 1
        out[i] = label[r]
    return out


def load_bearing_fibers(n_nodes: int, fiber_nodes: np.ndarray, is_boundary: np.ndarray) -> np.ndarray:
    """(n_fibers,) bool: the fibers that can carry load under affine boundary motion.

    All boundary crosslinks move with the one affine map x = F X, so mechanically
    they act as a single rigid "ground". Add a virtual ground vertex g joined to
    every boundary node and split the graph into biconnected blocks: a block that
    does not contain g hangs from the rest through one cut vertex (a pin), so at
    equilibrium its fibers sit at rest length and carry no force (a free body
    pinned at one point), and its nodes are pure mechanisms. This covers dangling
    interior ends (bridges, pruned "iteratively" in one pass), clusters not
    connected to the boundary, clusters attached to the boundary through a single
    boundary crosslink, and loops hanging off a single interior crosslink. A fiber
    is load-bearing iff it lies in a block that also contains a ground edge.

    Fibers must be simple (no self-loops; parallel fibers are allowed).
    """
    fiber_nodes = np.asarray(fiber_nodes, dtype=np.int64).reshape(-1, 2)
    is_boundary = np.asarray(is_boundary, dtype=np.bool_)
    if is_boundary.shape != (n_nodes,):
        raise ValueError(f"is_boundary must have shape ({n_nodes},), got {is_boundary.shape}")
    bnd = np.flatnonzero(is_boundary)
    g = n_nodes
    edges = np.concatenate([fiber_nodes, np.stack([np.full(bnd.size, g), bnd], axis=1)]).astype(np.int64)
    n_real = fiber_nodes.shape[0]
    if bnd.size == 0 or n_real == 0:
        return np.zeros(n_real, dtype=np.bool_)
    block = _edge_blocks(n_nodes + 1, edges, g)
    n_blocks = int(block.max()) + 1 if block.size else 0
    grounded = np.zeros(max(n_blocks, 1), dtype=np.bool_)
    virt_block = block[n_real:]
    grounded[virt_block[virt_block >= 0]] = True
    real_block = block[:n_real]
    return (real_block >= 0) & grounded[np.maximum(real_block, 0)]


@numba.njit(cache=True)
def _edge_blocks(n, edges, root):
    """Block (biconnected component) id of every edge reachable from ``root``; -1 otherwise.

    Iterative Hopcroft–Tarjan DFS with an edge stack; parallel edges are handled by
    skipping only the tree edge itself (by edge id), not the parent vertex.
    """
    m = edges.shape[0]
    # CSR adjacency
    deg = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        deg[edges[e, 0] + 1] += 1
        deg[edges[e, 1] + 1] += 1
    start = np.cumsum(deg)
    fill = start[:-1].copy()
    adj_node = np.empty(2 * m, dtype=np.int64)
    adj_edge = np.empty(2 * m, dtype=np.int64)
    for e in range(m):
        a = edges[e, 0]
        b = edges[e, 1]
        adj_node[fill[a]] = b
        adj_edge[fill[a]] = e
        fill[a] += 1
        adj_node[fill[b]] = a
        adj_edge[fill[b]] = e
        fill[b] += 1

    disc = -np.ones(n, dtype=np.int64)
    low = np.zeros(n, dtype=np.int64)
    ptr = start[:-1].copy()
    parent_edge = -np.ones(n, dtype=np.int64)
    block = -np.ones(m, dtype=np.int64)
    vstack = np.empty(n, dtype=np.int64)
    estack = np.empty(m, dtype=np.int64)
    seen_edge = np.zeros(m, dtype=np.bool_)
    vtop = 0
    etop = 0
    n_blocks = 0
    t = 0
    disc[root] = t
    low[root] = t
    t += 1
    vstack[vtop] = root
    vtop += 1
    while vtop > 0:
        v = vstack[vtop - 1]
        if ptr[v] < start[v + 1]:
            k = ptr[v]
            ptr[v] += 1
            e = adj_edge[k]
            w = adj_node[k]
            if e == parent_edge[v] or seen_edge[e]:
                continue
            seen_edge[e] = True
            estack[etop] = e
            etop += 1
            if disc[w] < 0:  # tree edge
                parent_edge[w] = e
                disc[w] = t
                low[w] = t
                t += 1
                vstack[vtop] = w
                vtop += 1
            else:  # back edge to an ancestor
                if disc[w] < low[v]:
                    low[v] = disc[w]
        else:
            vtop -= 1
            if vtop > 0:
                u = vstack[vtop - 1]
                if low[v] < low[u]:
                    low[u] = low[v]
                if low[v] >= disc[u]:
                    # u separates v's subtree: pop its block down to the tree edge (u, v)
                    pe = parent_edge[v]
                    while True:
                        etop -= 1
                        f = estack[etop]
                        block[f] = n_blocks
                        if f == pe:
                            break
                    n_blocks += 1
    return block
