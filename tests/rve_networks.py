"""Hand-built networks with closed-form RVE solutions (for tests/test_rve_*.py)."""

from __future__ import annotations

import itertools

import numpy as np

from netfem.network.model import Network


def _face(p, tol=1e-12):
    for axis in range(3):
        if abs(p[axis] + 0.5) < tol:
            return 2 * axis
        if abs(p[axis] - 0.5) < tol:
            return 2 * axis + 1
    return -1


def make_network(nodes, fibers) -> Network:
    nodes = np.asarray(nodes, dtype=float)
    return Network(nodes, np.asarray(fibers, dtype=np.int64), np.array([_face(p) for p in nodes], dtype=np.int8))


def single_fiber(y=0.1, z=-0.2) -> Network:
    """One fiber from the x- face to the x+ face (no interior crosslink)."""
    return make_network([(-0.5, y, z), (0.5, y, z)], [(0, 1)])


def fiber_chain(k=3, y=0.1, z=-0.2) -> Network:
    """k collinear fibers along x, interior crosslinks unevenly spaced."""
    xs = np.concatenate(([-0.5], np.sort(np.random.default_rng(7).uniform(-0.45, 0.45, k - 1)), [0.5]))
    return make_network([(x, y, z) for x in xs], [(i, i + 1) for i in range(k)])


def kinked_pair(h=0.1) -> Network:
    """Two fibers (-0.5,0,0)-(0,h,0)-(0.5,0,0): rest length L0 = sqrt(0.25 + h²)."""
    return make_network([(-0.5, 0.0, 0.0), (0.0, h, 0.0), (0.5, 0.0, 0.0)], [(0, 1), (1, 2)])


def cubic_lattice(m=3) -> Network:
    """Grid lines of an m×m×m cubic lattice filling the cube: fibers of rest length 1/m."""
    g = -0.5 + np.arange(m + 1) / m
    idx = {}
    nodes = []
    for p in itertools.product(range(m + 1), repeat=3):
        idx[p] = len(nodes)
        nodes.append(g[list(p)])
    fibers = []
    for p in itertools.product(range(m + 1), repeat=3):
        for axis in range(3):
            q = list(p)
            q[axis] += 1
            if q[axis] <= m:
                fibers.append((idx[p], idx[tuple(q)]))
    return make_network(nodes, fibers)


def lattice_stress(F, m=3, B=2.5):
    """Closed-form Cauchy stress of ``cubic_lattice(m)`` at F (affine equilibrium, every grid
    line straight with uniform stretch λ_i = |F e_i|): σ = (1/J) Σ_i (m+1)² λ_i F(λ_i) t_i ⊗ t_i."""
    F = np.asarray(F, dtype=float)
    S = np.zeros((3, 3))
    for i in range(3):
        d = F[:, i]
        lam = np.linalg.norm(d)
        t = d / lam
        S += (m + 1) ** 2 * lam * np.expm1(B * 0.5 * (lam ** 2 - 1)) / B * np.outer(t, t)
    return S / np.linalg.det(F)
