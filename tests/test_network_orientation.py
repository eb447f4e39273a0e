"""Orientation tensor Ω (Eq. 11): hand-built networks, identities, a slow reference, isotropy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from netfem.network import generate_pool
from netfem.network.orientation import orientation_tensor, orientation_tensors
from netfem.network.stats import pool_orientation_tensors


def omega_reference(xyz, fibers):
    """Eq. (11) literally: direction cosines cos α, cos β, cos γ of each fiber, length weights."""
    total = 0.0
    out = np.zeros((3, 3))
    for a, b in fibers:
        d = xyz[b] - xyz[a]
        length = float(np.sqrt(d @ d))
        cos = d / length  # (cos α_i, cos β_i, cos γ_i)
        for p in range(3):
            for q in range(3):
                out[p, q] += length * cos[p] * cos[q]
        total += length
    return out / total


@pytest.fixture(scope="module")
def pool():
    return generate_pool(21, 20)


@pytest.mark.parametrize("axis", range(3))
def test_single_fiber_along_an_axis(axis):
    # a fiber along e_i: cos = e_i, so Ω = e_i ⊗ e_i
    xyz = np.zeros((2, 3))
    xyz[1, axis] = 0.7
    expected = np.zeros((3, 3))
    expected[axis, axis] = 1.0
    np.testing.assert_allclose(orientation_tensor(xyz, [[0, 1]]), expected, rtol=0, atol=1e-15)


def test_fiber_along_111():
    # cos α = cos β = cos γ = 1/sqrt(3): every entry 1/3
    xyz = np.array([[-0.2, -0.2, -0.2], [0.3, 0.3, 0.3]])
    np.testing.assert_allclose(orientation_tensor(xyz, [[0, 1]]), np.full((3, 3), 1 / 3), rtol=1e-15)


def test_length_weighting():
    # fibers of length 1 along x and 3 along y: Ω = diag(1/4, 3/4, 0) (weights l_i / l_total)
    xyz = np.array([[0, 0, 0], [1, 0, 0], [0, 3, 0.0]])
    np.testing.assert_allclose(orientation_tensor(xyz, [[0, 1], [0, 2]]), np.diag([0.25, 0.75, 0.0]),
                               rtol=0, atol=1e-15)


def test_cube_edges_are_isotropic():
    # the 12 edges of a cube: 4 along each axis -> exactly I/3
    c = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.abs(c[a] - c[b]).sum() == 1]
    np.testing.assert_allclose(orientation_tensor(c, edges), np.eye(3) / 3, rtol=0, atol=1e-15)


def test_matches_reference_and_rotates_as_a_tensor(pool):
    rng = np.random.default_rng(1)
    net = pool[0]
    F = np.eye(3) + 0.1 * rng.standard_normal((3, 3))  # any deformed state x = F X
    x = net.node_xyz @ F.T
    om = orientation_tensor(x, net.fiber_nodes)
    np.testing.assert_allclose(om, omega_reference(x, net.fiber_nodes), rtol=0, atol=1e-14)
    np.testing.assert_allclose(om, om.T, rtol=0, atol=0)
    assert abs(np.trace(om) - 1.0) < 1e-14  # Σ cos² = 1
    assert np.linalg.eigvalsh(om).min() > 0
    # frame indifference: rotating the network by Q gives Q Ω Qᵀ
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    np.testing.assert_allclose(orientation_tensor(x @ q.T, net.fiber_nodes), q @ om @ q.T, rtol=0, atol=1e-14)


def test_batched_matches_single(pool):
    # deform every network by its own F, as the multiscale run does per element and step
    rng = np.random.default_rng(2)
    Fs = np.eye(3) + 0.05 * rng.standard_normal((len(pool), 3, 3))
    x = np.concatenate([net.node_xyz @ F.T for net, F in zip(pool, Fs)])
    batched = orientation_tensors(x, pool.fiber_nodes, pool.node_offset, pool.fiber_offset)
    assert batched.shape == (len(pool), 3, 3)
    for k, net in enumerate(pool):
        xk = x[pool.node_offset[k]:pool.node_offset[k + 1]]
        np.testing.assert_allclose(batched[k], omega_reference(xk, net.fiber_nodes), rtol=0, atol=1e-14)


def test_pool_mean_is_isotropic(pool):
    # The generator is symmetric under the cube's rotations and reflections (uniform seeds
    # in a cube, cubic guard points, clipping to a cube, orientation-free merging), so
    # E[Ω] is invariant under axis permutations (equal diagonal) and sign flips (zero
    # off-diagonal); with trace 1, E[Ω] = I/3 exactly. Each component of the pool mean is
    # then within t·SE of it, SE = sd/sqrt(n) from the pool's own spread and t the
    # Student-t quantile (n-1 dof) for a two-sided 1e-4 error per component (6e-4 over
    # the six independent components).
    om = pool_orientation_tensors(pool)
    n = om.shape[0]
    mean = om.mean(axis=0)
    se = om.std(axis=0, ddof=1) / np.sqrt(n)
    t = stats.t.ppf(1 - 1e-4 / 2, df=n - 1)
    dev = np.abs(mean - np.eye(3) / 3)
    assert np.all(dev <= t * se), f"|mean Ω - I/3| = {dev} exceeds {t:.2f} SE = {t * se}"
    # the spread is real (single networks are anisotropic), so the bound is not vacuous
    assert np.all(se[np.diag_indices(3)] > 1e-4)


def test_errors():
    with pytest.raises(ValueError, match="zero total fiber length"):
        orientation_tensor(np.zeros((2, 3)), [[0, 1]])
    with pytest.raises(ValueError, match="out of range"):
        orientation_tensor(np.zeros((2, 3)), [[0, 2]])
    with pytest.raises(ValueError, match="node_xyz"):
        orientation_tensor(np.zeros((2, 2)), [[0, 1]])
    xyz = np.array([[0, 0, 0], [1, 0, 0.0]])
    with pytest.raises(ValueError, match=r"fiber 1 \(network 1\)"):
        orientation_tensors(np.concatenate([xyz, xyz]), [[0, 1], [0, 2]], [0, 2, 4], [0, 1, 2])
    with pytest.raises(ValueError, match="fiber_offset"):
        orientation_tensors(xyz, [[0, 1]], [0, 2], [0, 2])
