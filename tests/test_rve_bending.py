"""Fiber bending at the crosslinks (netfem.rve.bending) against closed forms, finite differences and the
dense reference (tests/rve_reference.py), and the truss model unchanged bit for bit at bending_scale = 0."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from rve_digests import digests
from rve_networks import kinked_pair
from rve_reference import ReferenceRVE, angle_energy_dc, force
from rve_reference import angle_energy as ref_angle_energy

from netfem.network.model import Network
from netfem.network.pool import generate_pool
from netfem.rve import RVEBatchState, RVEParams, prepare_networks, solve_deformation_path, solve_rve_batch
from netfem.rve.assembly import assemble, fiber_stress_sum, line_energy
from netfem.rve.bending import (assemble_bending, angle_energy, bending_energy, bending_line_energy,
                                bending_stress_sum)
from netfem.rve.params import check_bending_scale

B = 2.5
DATA = Path(__file__).parent / "data"
F_GENERAL = np.array([[1.08, 0.03, 0.01], [0.02, 0.97, 0.0], [-0.01, 0.02, 1.01]])
F_SHEAR = np.array([[0.97, 0.06, 0.0], [0.0, 1.02, -0.03], [0.02, 0.0, 0.99]])


@pytest.fixture(scope="module")
def pool():
    nets = list(generate_pool(21, 3))
    d = np.load(DATA / "creeping_rve_pool1_network83.npz")
    nets.append(Network(d["node_xyz"], d["fiber_nodes"], d["boundary_face"]))
    return nets


@pytest.fixture(scope="module")
def bent(pool):
    return prepare_networks(pool, bending=True)


def _slices(prep, k):
    return (slice(prep.int_off[k], prep.int_off[k + 1]), slice(prep.bnd_off[k], prep.bnd_off[k + 1]),
            slice(prep.fib_off[k], prep.fib_off[k + 1]), slice(prep.pair_off[k], prep.pair_off[k + 1]))


def _perm(prep, ref, k):
    """perm[p] = reference interior index of the kernel's interior position p."""
    return np.searchsorted(ref.interior, prep.int_node[prep.int_off[k]:prep.int_off[k + 1]])


def _to_ref(prep, ref, k, x):
    xr = np.empty_like(x)
    xr[_perm(prep, ref, k)] = x
    return xr


def _dense(prep, k, Kx):
    col = prep.colptr[prep.ptr_off[k]:prep.ptr_off[k + 1]]
    row = prep.rowidx[prep.blk_off[k]:prep.blk_off[k + 1]]
    n = col.size - 1
    K = np.zeros((3 * n, 3 * n))
    for j in range(n):
        for q in range(col[j], col[j + 1]):
            i = row[q]
            K[3 * i:3 * i + 3, 3 * j:3 * j + 3] = Kx[q]
            if i != j:
                K[3 * j:3 * j + 3, 3 * i:3 * i + 3] = Kx[q].T
    return K


# --- the energy of one pair ---------------------------------------------------------------------

@pytest.mark.parametrize("theta0", [0.4, 1.2, 1.9106332362490186, 2.6, 3.1])
def test_pair_energy_small_angle_stiffness_is_k(theta0):
    # g(cos θ) = ½ (θ - θ0)² + O(δθ³) (docs/science.md): second difference in θ at θ0 is 1, and
    # g, g', g'' of the kernel are the reference's closed form and its derivatives.
    c0 = math.cos(theta0)
    # The quadratic regime of g is |δθ| ≪ min(θ0, π - θ0) ~ sin θ0: δ = 1e-4 sin θ0 keeps the truncation
    # O((δ / sin θ0)²) ~ 1e-8 and the round-off of c - c0 (≈ δ sin θ0) below 1e-9 relative.
    d = 1e-4 * math.sin(theta0)
    gp = angle_energy(math.cos(theta0 + d), c0)[0]
    gm = angle_energy(math.cos(theta0 - d), c0)[0]
    assert (gp + gm) / d ** 2 == pytest.approx(1.0, rel=1e-6)
    for c in (c0 - 0.3, c0 + 0.01, 0.0, -0.99):
        c = min(max(c, -1.0), 1.0)
        g, g1, g2 = angle_energy(c, c0)
        assert g == pytest.approx(ref_angle_energy(c, c0), rel=1e-14, abs=1e-300)
        assert g1 == pytest.approx(angle_energy_dc(c, c0), rel=1e-13, abs=1e-15)
        h = 1e-5 * (2 - abs(c + c0))  # g's scale in c: its pole distance; truncation O((h / (2 - |c + c0|))²)
        assert g2 == pytest.approx((angle_energy_dc(c + h, c0) - angle_energy_dc(c - h, c0)) / (2 * h), rel=1e-7)


def test_collinear_pair_energy_is_bounded_with_stiffness_half_k():
    # θ0 = π (c0 clipped to -1 + 1e-12 as in prepare): g ≈ 2 (1 + c) / (3 - c) away from the straight
    # line, d²g/dθ² at θ = π equal to 1/2 (closed form: -g'(-1) cos π = 1/2), and g ≤ 2 on [-1, 1].
    c0 = -(1 - 1e-12)
    d = 1e-3  # outside the 1e-6-rad well at θ0, inside the quadratic regime
    second = (angle_energy(math.cos(math.pi - d), c0)[0] - 2 * angle_energy(math.cos(math.pi - 2 * d), c0)[0]
              + angle_energy(math.cos(math.pi - 3 * d), c0)[0]) / d ** 2
    assert second == pytest.approx(0.5, rel=1e-2)  # one-sided difference: O(d) truncation
    c = np.linspace(-1, 1, 2001)
    for c0 in (-(1 - 1e-12), -0.5, 0.0, 0.7, 1 - 1e-12):
        assert max(angle_energy(v, c0)[0] for v in c) <= 2.0
    # The curvature in θ, d²g/dθ² = g'' sin²θ - g' cos θ (chain rule), stays within [-2, 2] at every angle,
    # however close to collinear the pair's reference (½ (c - c0)² / sin² θ0 grows like 1 / sin² θ0 there).
    for theta0 in (0.01, 1.0, 2.0, 3.1, math.pi - 1e-5):
        c0 = math.cos(theta0)
        for t in np.linspace(1e-4, math.pi - 1e-4, 400):
            _, g1, g2 = angle_energy(math.cos(t), c0)
            assert abs(g2 * math.sin(t) ** 2 - g1 * math.cos(t)) <= 2.0 + 1e-9


# --- the reference model ------------------------------------------------------------------------

@pytest.mark.parametrize("scale", [1.0, 50.0])
def test_reference_bending_gradient_and_hessian_are_derivatives(pool, scale):
    # Central differences of the reference's energy (fibers + springs) against its analytic gradient,
    # and of the gradient against its complex-step Hessian.
    net = pool[0]
    ref = ReferenceRVE(net, B, bending_scale=scale)
    assert ref.bending and len(ref.pairs) > 3 * ref.interior.size
    rng = np.random.default_rng(4)
    F = np.diag([1.04, 0.98, 0.99])
    x = net.node_xyz[ref.interior] @ F.T + 2e-4 * rng.normal(size=(ref.interior.size, 3))
    v = rng.normal(size=x.shape)
    h = 1e-7  # truncation O((h/L0)²) ~ 1e-8, round-off ~1e-16 W / h
    fd = (ref.energy(x + h * v, F) - ref.energy(x - h * v, F)) / (2 * h)
    g = ref.gradient(x, F).ravel()
    assert fd == pytest.approx(g @ v.ravel(), rel=1e-6)
    fdb = (ref.bending_energy(x + h * v, F) - ref.bending_energy(x - h * v, F)) / (2 * h)
    gb = ref._bending_nodal_gradient(ref.positions(x, F))[ref.interior].ravel()
    assert fdb == pytest.approx(gb @ v.ravel(), rel=1e-6)
    H = ref.hessian(x, F)
    fdg = (ref.gradient(x + h * v, F) - ref.gradient(x - h * v, F)).ravel() / (2 * h)
    np.testing.assert_allclose(fdg, H @ v.ravel(), rtol=0, atol=1e-6 * np.abs(H @ v.ravel()).max())
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12 * np.abs(H).max())


# --- kernels against the reference ---------------------------------------------------------------

@pytest.mark.parametrize("k,F", [(0, F_GENERAL), (1, F_SHEAR), (2, np.diag([1.1, 0.93, 0.95])), (3, F_GENERAL)])
def test_bending_assembly_matches_reference_at_arbitrary_state(pool, bent, k, F):
    # Residual, boundary reactions, stiffness and line energy (fibers + springs, derived k_b × 20 so the
    # springs are not lost in the fibers' round-off) at a random non-equilibrium state.
    p = RVEParams(bending_scale=20.0)
    ref = ReferenceRVE(pool[k], B, bending_scale=p.bending_scale, fiber_volume_fraction=p.fiber_volume_fraction)
    si, sb, sf, sp = _slices(bent, k)
    assert len(ref.pairs) == sp.stop - sp.start
    rng = np.random.default_rng(10 + k)
    x = bent.X_int[si] @ F.T + 2e-4 * rng.normal(size=(si.stop - si.start, 3))
    xb = bent.X_bnd[sb] @ F.T
    n = x.shape[0]
    g, rb, Kx = np.zeros((n, 3)), np.zeros_like(xb), np.zeros((bent.n_blocks[k], 3, 3))
    fmax = assemble(bent.fib_end[sf], bent.fib_L0[sf], bent.fib_blk[sf], x, xb, B, g, rb, Kx, True)
    assert assemble_bending(bent.pair_end[sp], bent.pair_c0[sp], bent.pair_kref[sp], bent.pair_blk[sp],
                            p.bending_factor, x, xb, g, rb, Kx, True)
    xr = _to_ref(bent, ref, k, x)
    perm = _perm(bent, ref, k)
    G = ref.nodal_gradient(xr, F)
    Gb = ref._bending_nodal_gradient(ref.positions(xr, F))
    assert np.abs(Gb).max() > 1e-3 * fmax  # the springs matter at this state
    # Same sums in another order: agreement to round-off of the largest force, a fiber's or a spring's
    # (short fibers, ~1e-3, make the springs' nodal forces k g' / l large at this perturbed state).
    scale = max(fmax, np.abs(Gb).max())
    np.testing.assert_allclose(g, G[ref.interior][perm], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(rb, G[bent.bnd_node[sb]], rtol=0, atol=1e-13 * scale)
    dofs = (3 * perm[:, None] + np.arange(3)).ravel()
    Kr = ref.hessian(xr, F)[np.ix_(dofs, dofs)]
    np.testing.assert_allclose(_dense(bent, k, Kx), Kr, rtol=0, atol=1e-12 * np.abs(Kr).max())
    # Energy and the line energy along x + 0.7 dx.
    W = bending_energy(bent.pair_end[sp], bent.pair_c0[sp], bent.pair_kref[sp], p.bending_factor, x, xb)
    assert W == pytest.approx(ref.bending_energy(xr, F), rel=1e-12)
    dx = 1e-4 * rng.normal(size=x.shape)
    dW, slope, _ = line_energy(bent.fib_end[sf], bent.fib_L0[sf], x, dx, 0.7, xb, B)
    dW2, slope2, _ = bending_line_energy(bent.pair_end[sp], bent.pair_c0[sp], bent.pair_kref[sp], p.bending_factor,
                                         x, dx, 0.7, xb)
    dxr = _to_ref(bent, ref, k, dx)
    assert dW + dW2 == pytest.approx(ref.energy(xr + 0.7 * dxr, F) - ref.energy(xr, F), rel=1e-7)
    assert slope + slope2 == pytest.approx(np.sum(ref.gradient(xr + 0.7 * dxr, F) * dxr), rel=1e-9)


def test_bending_pattern_holds_every_spring_block_and_is_closed(pool, bent):
    # Each spring adds blocks (a,b), (a,c), (b,c): they must be in L's pattern, and the pattern closed under
    # elimination (column k below j ⊂ column j), or the left-looking factorization would drop entries.
    truss = prepare_networks(pool)
    for k in range(len(pool)):
        si, _, _, sp = _slices(bent, k)
        col = bent.colptr[bent.ptr_off[k]:bent.ptr_off[k + 1]]
        row = bent.rowidx[bent.blk_off[k]:bent.blk_off[k + 1]]
        cols = [set(row[col[j]:col[j + 1]]) for j in range(col.size - 1)]
        for a, c, b in bent.pair_end[sp]:
            for p_, q_ in ((a, b), (a, c), (b, c)):
                if p_ >= 0 and q_ >= 0:
                    assert max(p_, q_) in cols[min(p_, q_)]
        for j in range(len(cols)):
            for i in cols[j] - {j}:
                assert {r for r in cols[j] if r >= i} <= cols[i]
        assert bent.n_blocks[k] > truss.n_blocks[k]  # denser: the springs couple second neighbours
    assert truss.n_pairs.sum() == 0 and not truss.bending


@pytest.fixture(scope="module")
def bent_path(bent):
    """Networks 0..3 loaded with bending (derived k_b) in 10 steps to F_GENERAL, tight tolerance."""
    return solve_deformation_path(bent, np.arange(4), F_GENERAL, steps=10,
                                  params=RVEParams(rtol=1e-12, bending_scale=1.0))


def test_solver_with_bending_agrees_with_reference(pool, bent, bent_path):
    # (i) every compiled equilibrium is an equilibrium of the dense reference with springs, (ii) its stress
    # (Eq. 1, total reactions) and energy are the reference's, (iii) trust-exact from a perturbed copy
    # returns to the same stress (a local minimum).
    p = RVEParams(bending_scale=1.0)
    st = bent_path.state
    rng = np.random.default_rng(6)
    for k in range(4):
        ref = ReferenceRVE(pool[k], B, bending_scale=1.0, fiber_volume_fraction=p.fiber_volume_fraction)
        xr = _to_ref(bent, ref, k, st.positions(k))
        lam = np.linalg.norm(np.diff(ref.positions(xr, F_GENERAL)[pool[k].fiber_nodes], axis=1)[:, 0],
                             axis=1) / ref.L0
        fmax = np.abs(force(lam, B)).max()
        assert np.abs(ref.gradient(xr, F_GENERAL)).max() <= 1e-11 * fmax
        # Round-off: the reference's boundary positions X F^T (numpy) and the kernel's differ by an ulp
        # (~1e-16 · max|x|), which the stiffest element (short segments: a fiber's dF/dl, a spring's
        # k g'' / l²) turns into reaction differences up to ulp · max|K|; plus the sums' own 1e-13 · max|F|.
        Kmax = np.abs(ref.hessian(xr, F_GENERAL)).max()
        tol = 1e-13 * fmax + 2.2e-16 * 0.6 * Kmax
        np.testing.assert_allclose(bent_path.sigma[-1, k], ref.stress(xr, F_GENERAL), rtol=0, atol=tol)
        assert bent_path.final.energy[k] == pytest.approx(ref.energy(xr, F_GENERAL), rel=1e-10)
        x2, _ = ref.solve(xr + 2e-5 * rng.normal(size=xr.shape), F_GENERAL, gtol=1e-10 * fmax)
        np.testing.assert_allclose(ref.stress(x2, F_GENERAL), bent_path.sigma[-1, k], rtol=0,
                                   atol=1e-7 * np.abs(bent_path.sigma[-1, k]).max())


def test_stress_identity_with_bending(pool, bent, bent_path):
    # Eq. (1) from the total boundary reactions equals the element sum Σ_f l ⊗ F t + Σ_p (d_a ⊗ G_a + d_b ⊗ G_b)
    # at equilibrium (interior residual × lever: n_int · 0.6 · rtol · max|F| / J) and is symmetric (the
    # springs' energy is rotation invariant); without the springs' part the identity fails by far more.
    p = RVEParams(bending_scale=1.0)
    st = bent_path.state
    for k in range(4):
        si, sb, sf, sp = _slices(bent, k)
        xb = bent.X_bnd[sb] @ F_GENERAL.T
        x = st.positions(k)
        J = np.linalg.det(F_GENERAL)
        Sf = fiber_stress_sum(bent.fib_end[sf], bent.fib_L0[sf], x, xb, B)
        Sb = bending_stress_sum(bent.pair_end[sp], bent.pair_c0[sp], bent.pair_kref[sp], p.bending_factor, x, xb)
        sig = bent_path.sigma[-1, k]
        fmax = np.abs(Sf).max()
        bound = x.shape[0] * 0.6 * 1e-12 * fmax / J
        np.testing.assert_allclose(sig, (Sf + Sb) / J, rtol=0, atol=bound)
        np.testing.assert_allclose(sig, sig.T, rtol=0, atol=2 * bound)
        assert np.abs(Sb).max() / J > 1e3 * bound
        ref = ReferenceRVE(pool[k], B, bending_scale=1.0, fiber_volume_fraction=p.fiber_volume_fraction)
        xr = _to_ref(bent, ref, k, x)
        np.testing.assert_allclose(Sb, ref.bending_stress_sum(xr, F_GENERAL), rtol=0, atol=1e-13 * np.abs(Sb).max())


def test_bending_tangent_matches_central_differences_of_full_solves(bent, bent_path):
    # dσ/dF by static condensation (springs in K_ii, in K_ib and in ∂r_b/∂F) against central differences
    # of re-solves warm-started from the converged state; h = 1e-6 as for the truss (tests/test_rve_solver.py).
    p = RVEParams(rtol=1e-12, bending_scale=1.0)
    h = 1e-6
    ids = np.arange(4)
    T = bent_path.final.dsigma_dF
    Tfd = np.zeros_like(T)
    for k in range(3):
        for l in range(3):
            sig = []
            for sgn in (1, -1):
                st = bent_path.state.copy()
                F = np.repeat(F_GENERAL[None], 4, 0)
                F[:, k, l] += sgn * h
                sig.append(solve_rve_batch(bent, ids, F, st, p, tangent=False).sigma)
            Tfd[:, :, :, k, l] = (sig[0] - sig[1]) / (2 * h)
    for r in range(4):
        np.testing.assert_allclose(T[r], Tfd[r], rtol=0, atol=1e-6 * np.abs(T[r]).max())
    # The springs' part is not negligible: the truss tangent at the same positions differs.
    st = bent_path.state.copy()
    tr = solve_rve_batch(bent, ids, np.repeat(F_GENERAL[None], 4, 0), st, RVEParams(rtol=1e-12))
    assert np.abs(tr.dsigma_dF - T).max() > 1e-3 * np.abs(T).max()


def test_kinked_pair_with_bending_closed_form():
    # Two fibers (-0.5,0,0)-(0,h,0)-(0.5,0,0), boundary ends fixed at F = diag(λ, 1, 1): by symmetry the
    # crosslink stays on x = 0, z = 0, and its height y solves the scalar equation ∂W/∂y = 0 with
    # W(y) = 2 w_fiber(sqrt(λ²/4 + y²)) + k g(cos θ(y)), cos θ = (y² - λ²/4)/(y² + λ²/4) (scipy brentq).
    from scipy.optimize import brentq
    from rve_reference import fiber_energy

    hgt, lam1 = 0.1, 1.05
    net = kinked_pair(hgt)
    prep = prepare_networks(net, bending=True)
    p = RVEParams(bending_scale=50.0, rtol=1e-12)
    L0 = math.sqrt(0.25 + hgt ** 2)
    k = p.bending_factor / (4 * math.pi * net.total_length * L0)
    c0 = (hgt ** 2 - 0.25) / (hgt ** 2 + 0.25)

    def W(y):
        l = math.sqrt(lam1 ** 2 / 4 + y ** 2)
        c = (y ** 2 - lam1 ** 2 / 4) / (y ** 2 + lam1 ** 2 / 4)
        return 2 * fiber_energy(l / L0, L0, B) + k * ref_angle_energy(c, c0)

    def dW(y, h=1e-7):
        return (W(y + h) - W(y - h)) / (2 * h)

    y = brentq(dW, 0.5 * hgt, 2 * hgt, xtol=1e-14)
    F = np.diag([lam1, 1.0, 1.0])
    state = RVEBatchState.create(prep, [0])
    res = solve_rve_batch(prep, [0], F[None], state, p)
    assert res.status[0] == 0 and res.n_negative_pivots[0] == 0
    np.testing.assert_allclose(state.x[0], [0.0, y, 0.0], rtol=0, atol=1e-8)  # brentq on an FD derivative
    # Without bending the taut pair pulls straight (tests/test_rve_solver.py); here the stretch opens the angle
    # and the spring, resisting, lifts the crosslink above its reference height.
    assert y > hgt


# --- the truss model unchanged ---------------------------------------------------------------------

def test_truss_kernels_unchanged_bit_for_bit():
    # tests/data/rve_truss_digests.json was written by tests/rve_digests.py on the revision before the bending
    # option (the same script, public API only): stresses, tangents, energies, counters and positions of
    # every step of two loading paths must be the same bytes at bending_scale = 0 (the default).
    rec = json.loads((DATA / "rve_truss_digests.json").read_text())
    import numba
    import scipy
    plat = {"numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__}
    if rec["platform"] != plat:
        pytest.skip(f"digests recorded on {rec['platform']}, this is {plat}")
    assert digests() == rec["digests"]


# --- bad input ----------------------------------------------------------------------------------

@pytest.mark.parametrize("value", [-1e-6, float("nan"), float("inf"), 100.5, 1e4, "0.1", True])
def test_bad_bending_scale_is_refused_naming_the_parameter(value):
    with pytest.raises(ValueError, match="bending_scale"):
        RVEParams(bending_scale=value)
    with pytest.raises(ValueError, match="--bending-scale"):
        check_bending_scale(value, "--bending-scale")


def test_bending_needs_a_bending_preparation(pool):
    prep = prepare_networks(pool[:1])
    st = RVEBatchState.create(prep, [0])
    with pytest.raises(ValueError, match="bending=True"):
        solve_rve_batch(prep, [0], np.eye(3)[None], st, RVEParams(bending_scale=0.5))
    with pytest.raises(ValueError, match="bending"):
        prepare_networks(pool[:1], bending="yes")


def test_fe2_material_and_dense_saddle_modes_include_bending(pool, bent):
    # The FE² material (netfem.fem.materials.network) with bending params solves what the rescued batch solve
    # on the bending preparation solves, bit for bit; the rescue's dense K_ii (extreme_modes) includes the
    # springs: its λ_min and λ_max are those of the reference's Hessian with springs.
    from netfem.fem.materials.network import NetworkMaterial
    from netfem.rve.rescue import RescueOptions, extreme_modes, solve_rve_batch_rescued

    p = RVEParams(bending_scale=1.0)
    F = np.diag([1.04, 0.97, 0.98]) + 0.01 * np.array([[0, 1, 0], [0, 0, 0], [1, 0, 0]])
    mat = NetworkMaterial(bent, [1], p)
    mat.evaluate(np.repeat(F[None], 8, axis=0))
    st = RVEBatchState.create(bent, [1])
    solve_rve_batch_rescued(bent, [1], F[None], st, p, rescue=RescueOptions(substeps=(4, 16), saddle_tol=1e-6))
    assert np.array_equal(mat.trial.positions(0), st.positions(0))
    x = mat.trial.positions(0)
    v, lo, hi = extreme_modes(bent, 1, x, F, B, p.bending_factor)
    ref = ReferenceRVE(pool[1], B, bending_scale=1.0, fiber_volume_fraction=p.fiber_volume_fraction)
    ev = np.linalg.eigvalsh(ref.hessian(_to_ref(bent, ref, 1, x), F))
    assert lo == pytest.approx(ev[0], rel=1e-8, abs=1e-10 * ev[-1])
    assert hi == pytest.approx(ev[-1], rel=1e-10)
    truss_lo = extreme_modes(bent, 1, x, F, B)[1]
    assert abs(truss_lo - lo) > 1e-6 * ev[-1]  # the springs are in it
