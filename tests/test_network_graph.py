"""Graph kernels of the generator (netfem.network._graph) against slow references.

The reference of ``load_bearing_fibers`` uses the characterisation of blocks by
cut vertices (not the DFS low-point algorithm): with a ground vertex g joined to
every boundary node, a fiber (u, v) lies in a block with g iff no single vertex
w != g separates g from an endpoint of the fiber other than w itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from netfem.network._graph import load_bearing_fibers, union_find_labels


def _components(n, edges, removed=None):
    keep = np.ones(len(edges), dtype=bool)
    if removed is not None:
        keep = (edges[:, 0] != removed) & (edges[:, 1] != removed)
    e = edges[keep]
    adj = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return connected_components(adj, directed=False)[1]


def load_bearing_reference(n_nodes, fibers, is_boundary):
    g = n_nodes
    bnd = np.flatnonzero(is_boundary)
    edges = np.concatenate([fibers, np.stack([np.full(bnd.size, g), bnd], axis=1)]).astype(np.int64)
    keep = np.ones(len(fibers), dtype=bool)
    if bnd.size == 0:
        return ~keep
    lab = _components(n_nodes + 1, edges)
    keep &= (lab[fibers[:, 0]] == lab[g]) & (lab[fibers[:, 1]] == lab[g])
    for w in range(n_nodes):
        lab = _components(n_nodes + 1, edges, removed=w)
        for i, (u, v) in enumerate(fibers):
            for x in (u, v):
                if x != w and lab[x] != lab[g]:
                    keep[i] = False
    return keep


def random_graph(rng, n):
    m = int(rng.integers(n // 2, 2 * n))
    e = rng.integers(0, n, size=(m, 2))
    e = e[e[:, 0] != e[:, 1]]
    e.sort(axis=1)
    e = np.unique(e, axis=0)
    is_b = rng.random(n) < 0.2
    return e, is_b


@pytest.mark.parametrize("trial", range(40))
def test_load_bearing_matches_reference_on_random_graphs(trial):
    rng = np.random.default_rng(trial)
    n = int(rng.integers(3, 25))
    fibers, is_b = random_graph(rng, n)
    got = load_bearing_fibers(n, fibers, is_b)
    ref = load_bearing_reference(n, fibers, is_b)
    np.testing.assert_array_equal(got, ref)


def test_load_bearing_hand_built():
    # nodes 0, 1 boundary; 2, 3, 4 interior.
    is_b = np.array([1, 1, 0, 0, 0, 0, 0, 0, 1, 0], dtype=bool)
    fibers = np.array([
        [0, 2], [2, 1],          # chain between two boundary nodes: load-bearing
        [2, 3], [3, 4], [4, 2],  # triangle hanging from interior node 2: carries nothing
        [5, 6], [6, 7], [7, 5],  # cluster not connected to the boundary
        [8, 9],                  # dangling end attached to a single boundary node
        [0, 1],                  # fiber between two boundary nodes: load-bearing
    ])
    got = load_bearing_fibers(10, fibers, is_b)
    np.testing.assert_array_equal(got, [1, 1, 0, 0, 0, 0, 0, 0, 0, 1])


def test_load_bearing_parallel_fibers():
    # Two parallel fibers between a boundary and an interior node, nothing else: the
    # interior node is pinned at one point, so neither carries load.
    got = load_bearing_fibers(2, np.array([[0, 1], [0, 1]]), np.array([True, False]))
    np.testing.assert_array_equal(got, [False, False])


def test_union_find_matches_connected_components():
    rng = np.random.default_rng(3)
    n = 200
    pairs = rng.integers(0, n, size=(120, 2))
    lab = union_find_labels(n, pairs)
    ref = _components(n, pairs)
    # same partition
    assert len(set(zip(lab, ref))) == lab.max() + 1 == ref.max() + 1
    # labels numbered in order of each component's smallest member
    first = [int(np.flatnonzero(lab == k)[0]) for k in range(lab.max() + 1)]
    assert first == sorted(first)
