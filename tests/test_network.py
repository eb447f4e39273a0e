"""The Voronoi generator (netfem.network.voronoi): geometry, topology, determinism.

Expected values come from the construction itself: a Voronoi tessellation of
seeds in general position has exactly four edges at every vertex (each vertex is
the circumcentre of a Delaunay tetrahedron, shared by its four triangular faces'
dual edges), clipping puts every crossing on a face, and the load-bearing part
is, by definition, connected to the boundary with no dangling end.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

import netfem.network.voronoi as voronoi
from netfem.network import Network, generate_pool, generate_voronoi_network
from netfem.network.model import HALF

POOL_SEED = 11
POOL_SIZE = 15


@pytest.fixture(scope="module")
def pool():
    return generate_pool(POOL_SEED, POOL_SIZE)


@pytest.fixture(scope="module")
def pool_no_collapse():
    """The same tessellations with nothing collapsed (short_fiber_tol = 0)."""
    return generate_pool(POOL_SEED, POOL_SIZE, short_fiber_tol=0.0)


def degree(net: Network) -> np.ndarray:
    return np.bincount(net.fiber_nodes.ravel(), minlength=net.n_nodes)


def test_interior_connectivity_is_four_without_collapse(pool_no_collapse):
    # Voronoi vertices of seeds in general position have exactly 4 edges, and clipping
    # only cuts edges (the new end is a boundary node), so with no short fiber collapsed
    # every interior crosslink must have connectivity 4 — no exception allowed.
    for net in pool_no_collapse:
        assert np.all(degree(net)[~net.is_boundary] == 4)


def test_connectivity_exceptions_come_from_collapsed_fibers(pool, pool_no_collapse):
    # Documented exceptions (module docstring of voronoi.py): a crosslink whose degree
    # is not 4 after collapsing fibers shorter than short_fiber_tol was itself produced
    # by a merge (it is not a node of the uncollapsed network), or kept its position
    # but lost a fiber to a merged/removed neighbour (a collapsed triangle).
    n_exceptions = 0
    for net, raw in zip(pool, pool_no_collapse):
        raw_pos = {tuple(p): i for i, p in enumerate(raw.node_xyz)}
        pos = {tuple(p) for p in net.node_xyz}
        raw_nbrs = [[] for _ in range(raw.n_nodes)]
        for a, b in raw.fiber_nodes:
            raw_nbrs[a].append(b)
            raw_nbrs[b].append(a)
        deg = degree(net)
        for i in np.flatnonzero((deg != 4) & ~net.is_boundary):
            n_exceptions += 1
            key = tuple(net.node_xyz[i])
            if key not in raw_pos:
                continue  # a merged node
            j = raw_pos[key]
            assert any(tuple(raw.node_xyz[k]) not in pos for k in raw_nbrs[j]), (
                f"interior node {i} has connectivity {deg[i]} without a collapsed neighbour")
    assert n_exceptions > 0  # the pool does exercise the exception path


def test_boundary_nodes_on_faces_and_inside_cube(pool):
    for net in pool:
        xyz = net.node_xyz
        assert np.all(np.abs(xyz) <= HALF)  # no node outside the cube
        b = np.flatnonzero(net.is_boundary)
        face = net.boundary_face[b]
        on = xyz[b, face // 2]
        np.testing.assert_allclose(on, np.where(face % 2, HALF, -HALF), rtol=0, atol=1e-12)
        # interior crosslinks are strictly inside (lying on a face has probability zero)
        assert np.all(np.abs(xyz[~net.is_boundary]) < HALF)
        # a node on a face carries the lowest index of the faces it lies on (model.py)
        on_face = np.abs(np.abs(xyz) - HALF) <= 1e-12
        first = np.argmax(on_face, axis=1)
        side = xyz[b, first[b]] > 0
        np.testing.assert_array_equal(face, 2 * first[b] + side)


def test_no_dangling_end_and_connected_to_boundary(pool):
    for net in pool:
        deg = degree(net)
        assert np.all(deg >= 1)  # no isolated node
        assert np.all(deg[~net.is_boundary] >= 2)  # no dangling interior end
        # every node reaches the boundary: add a ground node joined to all boundary nodes
        n = net.n_nodes
        g_edges = np.stack([np.full(net.is_boundary.sum(), n), np.flatnonzero(net.is_boundary)], axis=1)
        e = np.concatenate([net.fiber_nodes, g_edges])
        adj = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n + 1, n + 1))
        n_comp, _ = connected_components(adj, directed=False)
        assert n_comp == 1


def test_no_zero_length_or_short_or_duplicate_fiber(pool):
    for net in pool:
        assert net.fiber_length0.min() >= voronoi.DEFAULT_SHORT_FIBER_TOL
        assert np.all(net.fiber_nodes[:, 0] < net.fiber_nodes[:, 1])
        assert np.unique(net.fiber_nodes, axis=0).shape[0] == net.n_fibers


def test_node_numbering_interior_first(pool):
    for net in pool:
        b = net.is_boundary
        assert not np.any(b[: (~b).sum()]) and np.all(b[(~b).sum():])


def test_determinism(pool):
    a = generate_voronoi_network(7)
    b = generate_voronoi_network(7)
    for name in ("node_xyz", "fiber_nodes", "boundary_face"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = generate_voronoi_network(8)
    assert a.n_nodes != c.n_nodes or not np.array_equal(a.node_xyz, c.node_xyz)
    # network k of a pool is the network seeded by (pool seed, k), whatever the pool size
    k = 3
    single = generate_voronoi_network((POOL_SEED, k))
    np.testing.assert_array_equal(pool[k].node_xyz, single.node_xyz)
    np.testing.assert_array_equal(pool[k].fiber_nodes, single.fiber_nodes)
    small = generate_pool(POOL_SEED, k + 1)
    np.testing.assert_array_equal(small[k].node_xyz, pool[k].node_xyz)


def test_guard_points_do_not_change_the_network(monkeypatch):
    # The far guard points only bound the outer cells (module docstring, step 2):
    # moving them twice as far must leave the clipped network unchanged.
    a = generate_voronoi_network(5)
    monkeypatch.setattr(voronoi, "_GUARD_FACTOR", 2 * voronoi._GUARD_FACTOR)
    b = generate_voronoi_network(5)
    # Qhull numbers the vertices differently: compare in a canonical node order
    # (lexicographic in coordinates rounded far above round-off).
    assert (a.n_nodes, a.n_fibers) == (b.n_nodes, b.n_fibers)
    ca, cb = _canonical(a), _canonical(b)
    np.testing.assert_allclose(ca[0], cb[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ca[1], cb[1])
    np.testing.assert_array_equal(ca[2], cb[2])


def _canonical(net):
    order = np.lexsort(np.round(net.node_xyz, 9).T[::-1])
    new = np.empty_like(order)
    new[order] = np.arange(order.size)
    fib = np.sort(new[net.fiber_nodes], axis=1)
    fib = fib[np.lexsort((fib[:, 1], fib[:, 0]))]
    return net.node_xyz[order], fib, net.boundary_face[order]


def _clipped_length_by_sampling(p0, p1, n=4001):
    """Reference: the length of a segment inside the cube by dense sampling (error <= |d|/n)."""
    t = (np.arange(n) + 0.5) / n
    pts = p0 + t[:, None] * (p1 - p0)
    inside = np.all(np.abs(pts) <= HALF, axis=1)
    return inside.mean() * np.linalg.norm(p1 - p0)


def test_clip_against_sampling_reference():
    # Random segments, many of them with both ends outside the cube (cutting a corner or
    # passing straight through), compared with an independent sampling reference.
    rng = np.random.default_rng(0)
    vertices = rng.uniform(-1.2, 1.2, size=(400, 3))
    edges = np.stack([np.arange(0, 400, 2), np.arange(1, 400, 2)], axis=1)
    xyz, fib, face, _ = voronoi._clip_edges(vertices, edges, HALF)
    got = np.linalg.norm(xyz[fib[:, 1]] - xyz[fib[:, 0]], axis=1).sum()
    ref = sum(_clipped_length_by_sampling(vertices[a], vertices[b]) for a, b in edges)
    seg_len = np.linalg.norm(vertices[edges[:, 1]] - vertices[edges[:, 0]], axis=1)
    assert abs(got - ref) <= seg_len.sum() / 4001
    both_out = (np.abs(vertices[edges]).max(axis=2) > HALF).all(axis=1)
    assert both_out.sum() > 50 and fib.shape[0] > 0
    # every crossing node lies exactly on its face
    b = face >= 0
    assert np.all(xyz[b, face[b] // 2] == np.where(face[b] % 2, HALF, -HALF))
    assert np.all(np.abs(xyz) <= HALF)


@pytest.mark.parametrize("kwargs, match", [
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"seed": 1, "seed_density": 0.0}, "seed_density"),
    ({"seed": 1, "box_half": 0.4}, "box_half"),
    ({"seed": 1, "short_fiber_tol": -1e-3}, "short_fiber_tol"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        generate_voronoi_network(**kwargs)
