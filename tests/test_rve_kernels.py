"""Kernels of netfem.rve against closed forms and the dense reference (tests/rve_reference.py)."""

from __future__ import annotations

import numpy as np
import pytest
from rve_reference import ReferenceRVE, dforce_dlam, fiber_energy, force

from netfem.network.pool import generate_pool
from netfem.rve.assembly import assemble, line_energy
from netfem.rve.fiber import fiber_energy_change, fiber_force, fiber_force_dlam
from netfem.rve.ldl import ldl_backsolve_unit, ldl_factor, ldl_solve
from netfem.rve.ordering import minimum_degree_pattern
from netfem.rve.prepare import prepare_networks

B = 2.5


@pytest.fixture(scope="module")
def pool():
    return generate_pool(21, 3)


@pytest.fixture(scope="module")
def prepared(pool):
    return prepare_networks(pool)


def test_fiber_law_values_and_derivative():
    # Eq. (3) with A = 1 written out by hand at a few stretches; Eq. (4) E = (λ²-1)/2.
    for lam in (0.7, 0.95, 1.0, 1.001, 1.1, 1.4):
        E = 0.5 * (lam ** 2 - 1)
        assert fiber_force(lam, B) == pytest.approx((np.exp(B * E) - 1) / B, rel=1e-14, abs=1e-300)
        h = 1e-6
        fd = (fiber_force(lam + h, B) - fiber_force(lam - h, B)) / (2 * h)
        assert fiber_force_dlam(lam, B) == pytest.approx(fd, rel=1e-8)
    # Small-strain limit (paper, after Eq. 4): F ≈ A E_f, a linear elastic fibril.
    assert fiber_force(1 + 1e-8, B) == pytest.approx(1e-8, rel=1e-7)


def test_energy_change_matches_closed_form():
    # ∫ F dl against the erfi closed form of the reference (an independent formula).
    # 8-point Gauss-Legendre beyond Δλ = 0.01 (total energies), 4-point below (line searches).
    for lam0, dlam, rel in ((1.0, 0.1, 1e-13), (0.9, 0.25, 1e-12), (1.2, -0.3, 1e-12), (1.05, 0.01, 1e-13),
                            (1.05, 1e-7, 1e-8)):
        L0 = 0.13
        exact = fiber_energy(lam0 + dlam, L0, B) - fiber_energy(lam0, L0, B)
        got = fiber_energy_change(L0, lam0, dlam, B)
        # (the closed form itself loses ~1e-16/Δλ to cancellation at tiny Δλ, hence rel 1e-8 there)
        assert got == pytest.approx(exact, rel=rel)


def _dense_from_blocks(pat, Lx):
    n = pat.n
    K = np.zeros((3 * n, 3 * n))
    for j in range(n):
        for q in range(pat.colptr[j], pat.colptr[j + 1]):
            i = pat.rowidx[q]
            K[3 * i:3 * i + 3, 3 * j:3 * j + 3] = Lx[q]
            if i != j:
                K[3 * j:3 * j + 3, 3 * i:3 * i + 3] = Lx[q].T
    return K


@pytest.mark.parametrize("shift", [1e-3, -0.5])
def test_block_ldl_against_dense(shift):
    # Random symmetric block matrices on a random graph: solve and inertia (Sylvester) vs numpy.
    rng = np.random.default_rng(3)
    n = 60
    edges = np.array([(i, j) for i in range(n) for j in rng.choice(n, 2, replace=False) if i != j])
    pat = minimum_degree_pattern(n, edges)
    Lx = np.zeros((pat.nblocks, 3, 3))
    for a, b in edges:
        p, q = sorted((pat.position[a], pat.position[b]))
        M = rng.normal(size=(3, 3))
        k = M @ M.T
        Lx[pat.colptr[p]] += k
        Lx[pat.colptr[q]] += k
        Lx[pat.block_index(q, p)] -= k
    for j in range(n):
        Lx[pat.colptr[j]] += shift * np.eye(3)
    K = _dense_from_blocks(pat, Lx)
    D = np.zeros((n, 3))
    nneg, minpiv = ldl_factor(n, pat.colptr, pat.rowidx, pat.rowptr, pat.rowk, pat.rowq, Lx, D,
                              np.zeros(n, np.int64), False)
    assert nneg == np.sum(np.linalg.eigvalsh(K) < 0)  # inertia from the pivots
    assert minpiv == D.min()
    b = rng.normal(size=(n, 3, 4))
    x = b.copy()
    ldl_solve(n, pat.colptr, pat.rowidx, Lx, D, x)
    assert np.abs(K @ x.reshape(3 * n, 4) - b.reshape(3 * n, 4)).max() < 1e-9 * np.abs(b).max() * np.linalg.cond(K)
    # One right-hand side takes its own code path (the Newton step); it performs the same operations
    # in the same order as the general solve, so each column must agree bit for bit, and solve K x = b.
    for c in range(b.shape[2]):
        x1 = b[:, :, c:c + 1].copy()
        ldl_solve(n, pat.colptr, pat.rowidx, Lx, D, x1)
        assert np.array_equal(x1[:, :, 0], x[:, :, c])
        assert np.abs(K @ x1.ravel() - b[:, :, c].ravel()).max() < 1e-9 * np.abs(b).max() * np.linalg.cond(K)
    # v = L^{-T} e_(j,a) has vᵀ K v = D[j, a].
    v = np.zeros((n, 3, 1))
    ldl_backsolve_unit(n, pat.colptr, pat.rowidx, Lx, 17, 2, v)
    assert v.ravel() @ K @ v.ravel() == pytest.approx(D[17, 2], rel=1e-9)


def test_minimum_degree_pattern_contains_matrix_and_is_closed():
    # The pattern of L must contain K's pattern and be closed under elimination
    # (column k below j ⊂ column j when L[j,k] ≠ 0), or the left-looking update would miss entries.
    rng = np.random.default_rng(0)
    n = 40
    edges = np.array([(i, (i + 1 + rng.integers(5)) % n) for i in range(n)])
    pat = minimum_degree_pattern(n, edges)
    cols = [set(pat.rowidx[pat.colptr[j]:pat.colptr[j + 1]]) for j in range(n)]
    for a, b in edges:
        p, q = sorted((pat.position[a], pat.position[b]))
        assert q in cols[p]
    for k in range(n):
        for j in cols[k] - {k}:
            assert {i for i in cols[k] if i >= j} <= cols[j]
    assert sorted(pat.order) == list(range(n))


def _ref_state(pool, prepared, k, x):
    """Map the kernel's interior positions (elimination order) to the reference numbering."""
    ref = ReferenceRVE(pool[k], B)
    order = {nd: i for i, nd in enumerate(ref.interior)}
    xr = np.empty((ref.interior.size, 3))
    for p, nd in enumerate(prepared.int_node[prepared.int_off[k]:prepared.int_off[k + 1]]):
        xr[order[nd]] = x[p]
    return ref, xr


def _slices(prepared, k):
    a, b = prepared.int_off[k], prepared.int_off[k + 1]
    c, d = prepared.bnd_off[k], prepared.bnd_off[k + 1]
    f0, f1 = prepared.fib_off[k], prepared.fib_off[k + 1]
    return a, b, c, d, f0, f1


@pytest.mark.parametrize("k", [0, 1])
def test_assembly_matches_reference_at_arbitrary_state(pool, prepared, k):
    # Residual, boundary reactions and stiffness at a random non-equilibrium state.
    rng = np.random.default_rng(k)
    F = np.array([[1.06, 0.03, -0.01], [0.02, 0.97, 0.04], [0.0, -0.02, 1.01]])
    a, b, c, d, f0, f1 = _slices(prepared, k)
    # Perturbation well below the shortest fiber (~1e-3) so that stretches stay moderate.
    x = prepared.X_int[a:b] @ F.T + 2e-4 * rng.normal(size=(b - a, 3))
    xb = prepared.X_bnd[c:d] @ F.T
    nblk = prepared.n_blocks[k]
    g, rb, Kx = np.zeros((b - a, 3)), np.zeros((d - c, 3)), np.zeros((nblk, 3, 3))
    fmax = assemble(prepared.fib_end[f0:f1], prepared.fib_L0[f0:f1], prepared.fib_blk[f0:f1], x, xb, B, g, rb,
                    Kx, True)
    ref, xr = _ref_state(pool, prepared, k, x)
    G = ref.nodal_gradient(xr, F)
    order = {nd: i for i, nd in enumerate(ref.interior)}
    perm = np.array([order[nd] for nd in prepared.int_node[a:b]])
    # Same sums in another order: agreement to round-off of the largest force.
    tol = 1e-13 * fmax
    np.testing.assert_allclose(g, G[ref.interior][perm], rtol=0, atol=tol)
    np.testing.assert_allclose(rb, G[prepared.bnd_node[c:d]], rtol=0, atol=tol)
    lam = np.linalg.norm(np.diff(ref.positions(xr, F)[pool[k].fiber_nodes], axis=1)[:, 0], axis=1) / ref.L0
    assert fmax == pytest.approx(np.abs(force(lam, B)).max(), rel=1e-13)
    # Stiffness: kernel blocks vs the dense reference Hessian (both in elimination order).
    col = prepared.colptr[prepared.ptr_off[k]:prepared.ptr_off[k + 1]]
    row = prepared.rowidx[prepared.blk_off[k]:prepared.blk_off[k + 1]]
    n = b - a
    Kk = np.zeros((3 * n, 3 * n))
    for j in range(n):
        for q in range(col[j], col[j + 1]):
            i = row[q]
            Kk[3 * i:3 * i + 3, 3 * j:3 * j + 3] = Kx[q]
            if i != j:
                Kk[3 * j:3 * j + 3, 3 * i:3 * i + 3] = Kx[q].T
    dofs = (3 * perm[:, None] + np.arange(3)).ravel()
    Kr = ref.hessian(xr, F)[np.ix_(dofs, dofs)]
    np.testing.assert_allclose(Kk, Kr, rtol=0, atol=1e-12 * np.abs(Kr).max())
    # Line energy: ΔW and slope vs the reference's closed-form energy and gradient.
    dx = 1e-4 * rng.normal(size=x.shape)
    dW, slope, _ = line_energy(prepared.fib_end[f0:f1], prepared.fib_L0[f0:f1], x, dx, 0.7, xb, B)
    dxr = np.empty_like(dx)
    dxr[perm] = dx
    assert dW == pytest.approx(ref.energy(xr + 0.7 * dxr, F) - ref.energy(xr, F), rel=1e-7)
    assert slope == pytest.approx(np.sum(ref.gradient(xr + 0.7 * dxr, F) * dxr), rel=1e-9)


def test_reference_gradient_and_hessian_are_derivatives(pool):
    # Self-check of the reference: central differences of its energy and gradient.
    ref = ReferenceRVE(pool[2], B)
    rng = np.random.default_rng(1)
    F = np.diag([1.04, 0.98, 0.99])
    x = pool[2].node_xyz[ref.interior] @ F.T + 2e-4 * rng.normal(size=(ref.interior.size, 3))
    g = ref.gradient(x, F).ravel()
    H = ref.hessian(x, F)
    v = rng.normal(size=x.shape)
    # h well below the shortest fiber (~1e-3): truncation O((h/L0)²) ~ 1e-8, round-off ~1e-16 W/h.
    h = 1e-7
    fd = (ref.energy(x + h * v, F) - ref.energy(x - h * v, F)) / (2 * h)
    assert fd == pytest.approx(g @ v.ravel(), rel=1e-6)
    fdg = (ref.gradient(x + h * v, F) - ref.gradient(x - h * v, F)).ravel() / (2 * h)
    np.testing.assert_allclose(fdg, H @ v.ravel(), rtol=0, atol=1e-6 * np.abs(H @ v.ravel()).max())
