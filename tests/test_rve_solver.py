"""RVE solver: closed-form networks, stress identities, objectivity, tangent, reference, batch API.

Expected values come from closed forms (tests/rve_networks.py), from identities of
the model (Eq. 1 at equilibrium equals the fiber sum; objectivity), from central
finite differences of full solves, and from the independent dense reference
(tests/rve_reference.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from rve_networks import cubic_lattice, fiber_chain, kinked_pair, lattice_stress, single_fiber
from rve_reference import ReferenceRVE, force

from netfem.network.pool import generate_pool
from netfem.rve import (FAILED, RVEBatchState, RVEParams, RVESolveError, first_piola, prepare_networks,
                        solve_deformation_path, solve_rve_batch, stress_scale_kPa)
from netfem.rve.assembly import fiber_stress_sum

B = 2.5
F_GENERAL = np.array([[1.08, 0.03, 0.01], [0.02, 0.97, 0.0], [-0.01, 0.02, 1.01]])


def solve(prepared, k, F, state=None, params=None, **kw):
    ids = np.array([k])
    state = state if state is not None else RVEBatchState.create(prepared, ids)
    res = solve_rve_batch(prepared, ids, np.asarray(F, float)[None], state, params, **kw)
    return res, state


def to_reference(prepared, net, k, x):
    """Reference model of network ``net`` (index k in ``prepared``) and the kernel state in its numbering."""
    ref = ReferenceRVE(net, B)
    order = {nd: i for i, nd in enumerate(ref.interior)}
    xr = np.empty((ref.interior.size, 3))
    for p, nd in enumerate(prepared.int_node[prepared.int_off[k]:prepared.int_off[k + 1]]):
        xr[order[nd]] = x[p]
    return ref, xr


@pytest.fixture(scope="module")
def pool():
    return generate_pool(31, 4)


@pytest.fixture(scope="module")
def pool_prepared(pool):
    return prepare_networks(pool)


@pytest.fixture(scope="module")
def pool_path(pool_prepared):
    """Networks 0..3 loaded in 10 steps to F_GENERAL (tight tolerance), tangents at every step."""
    return solve_deformation_path(pool_prepared, np.arange(4), F_GENERAL, steps=10, params=RVEParams(rtol=1e-12))


# --- closed forms ---------------------------------------------------------------------------------

def test_single_fiber_closed_form():
    # Boundary fiber of rest length 1 along e1: d = F e1, λ = |d|, σ = F(λ) λ t⊗t / J (Eq. 1).
    prep = prepare_networks(single_fiber())
    res, _ = solve(prep, 0, F_GENERAL)
    d = F_GENERAL[:, 0]
    lam = np.linalg.norm(d)
    expected = lam * force(lam, B) * np.outer(d, d) / lam ** 2 / np.linalg.det(F_GENERAL)
    np.testing.assert_allclose(res.sigma[0], expected, rtol=1e-13, atol=1e-15)
    assert res.status[0] == 0 and res.iterations[0] == 0


def test_fiber_chain_returns_to_uniform_stretch():
    # Collinear fibers in series carry one force, so the stretch is uniform and σ is the
    # single-fiber value; start from a perturbed interior to make the solver work for it.
    net = fiber_chain(4)
    prep = prepare_networks(net)
    state = RVEBatchState.create(prep, [0])
    F = np.diag([1.07, 0.98, 1.01])
    state.F[0] = F
    state.x[:] = prep.X_int @ F.T + np.array([0.02, 0.015, -0.01])
    res, _ = solve(prep, 0, F, state)
    lam = 1.07
    np.testing.assert_allclose(res.sigma[0], np.diag([lam * force(lam, B) / np.linalg.det(F), 0, 0]),
                               rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(state.x, prep.X_int @ F.T, atol=1e-10)
    assert res.iterations[0] > 0 and res.n_negative_pivots[0] == 0


def test_kinked_pair_slack_and_taut():
    h = 0.1
    L0 = np.hypot(0.5, h)
    prep = prepare_networks(kinked_pair(h))
    # Slack (λ < 2 L0): the crosslink slides to y* = sqrt(L0² - λ²/4), both fibers at rest, σ = 0.
    lam = 1.01
    res, st = solve(prep, 0, np.diag([lam, 1.0, 1.0]))
    assert st.x[0, 1] == pytest.approx(np.sqrt(L0 ** 2 - lam ** 2 / 4), rel=1e-9)
    # Force-free state: fiber forces, hence σ, vanish down to the absolute force tolerance atol.
    assert np.abs(res.sigma[0]).max() < 10 * RVEParams().atol
    # Taut (λ > 2 L0): straight, σ11 = λ F(λ/(2 L0)) / J with J = λ, from the affine guess y = h.
    lam = 1.1
    res, st = solve(prep, 0, np.diag([lam, 1.0, 1.0]))
    assert abs(st.x[0, 1]) < 1e-10
    np.testing.assert_allclose(res.sigma[0], np.diag([force(lam / (2 * L0), B), 0, 0]), rtol=1e-10, atol=1e-13)
    assert res.n_negative_pivots[0] == 0


def test_kinked_pair_saddle_is_escaped():
    # Slack regime started exactly straight: zero residual by symmetry, but a saddle
    # (compressed fibers, negative stiffness across). The solver must leave it for the minimum.
    h, lam = 0.1, 1.01
    L0 = np.hypot(0.5, h)
    prep = prepare_networks(kinked_pair(h))
    state = RVEBatchState.create(prep, [0])
    F = np.diag([lam, 1.0, 1.0])
    state.F[0] = F
    state.x[:] = 0.0
    res, _ = solve(prep, 0, F, state)
    assert res.escapes[0] >= 1 and res.n_negative_pivots[0] == 0
    assert np.hypot(state.x[0, 1], state.x[0, 2]) == pytest.approx(np.sqrt(L0 ** 2 - lam ** 2 / 4), rel=1e-8)
    assert np.abs(res.sigma[0]).max() < 10 * RVEParams().atol


@pytest.mark.parametrize("F", [np.diag([1.1, 1.05, 1.02]),
                               np.array([[1.1, 0.05, 0.0], [0.02, 1.08, 0.03], [0.0, 0.01, 1.05]])])
def test_cubic_lattice_closed_form_from_perturbed_start(F):
    # Affine equilibrium of the lattice (every line straight, uniform stretch, all in tension).
    prep = prepare_networks(cubic_lattice(3))
    state = RVEBatchState.create(prep, [0])
    state.F[0] = F
    state.x[:] = prep.X_int @ F.T + 0.02 * np.random.default_rng(0).normal(size=state.x.shape)
    res, _ = solve(prep, 0, F, state)
    exact = lattice_stress(F)
    np.testing.assert_allclose(res.sigma[0], exact, rtol=0, atol=1e-10 * np.abs(exact).max())
    np.testing.assert_allclose(state.x, prep.X_int @ F.T, atol=1e-9)
    assert res.n_negative_pivots[0] == 0


def test_cubic_lattice_tangent_matches_closed_form_derivative():
    # dσ/dF of the kernel vs central differences of the closed form (an independent formula).
    F = np.array([[1.1, 0.05, 0.0], [0.02, 1.08, 0.03], [0.0, 0.01, 1.05]])
    prep = prepare_networks(cubic_lattice(3))
    res, _ = solve(prep, 0, F)
    h = 1e-6
    T = np.zeros((3, 3, 3, 3))
    for k in range(3):
        for l in range(3):
            dF = np.zeros((3, 3))
            dF[k, l] = h
            T[:, :, k, l] = (lattice_stress(F + dF) - lattice_stress(F - dF)) / (2 * h)
    np.testing.assert_allclose(res.dsigma_dF[0], T, rtol=0, atol=1e-7 * np.abs(T).max())


# --- identities on pool networks ------------------------------------------------------------------

def test_boundary_sum_equals_fiber_sum_and_is_symmetric(pool, pool_prepared, pool_path):
    # Σ_b x_b⊗r_b - Σ_f l⊗f = -Σ_interior x_i⊗g_i, so the two forms of Eq. (1) differ by at most
    # n_int · max|x| · max|g| / J ≤ n_int · 0.6 · rtol · max|F| / J, and σ is symmetric to that bound.
    prep = pool_prepared
    F = F_GENERAL
    st = pool_path.state
    for k in range(4):
        a, b = prep.int_off[k], prep.int_off[k + 1]
        c, d = prep.bnd_off[k], prep.bnd_off[k + 1]
        f0, f1 = prep.fib_off[k], prep.fib_off[k + 1]
        S = fiber_stress_sum(prep.fib_end[f0:f1], prep.fib_L0[f0:f1], st.positions(k), prep.X_bnd[c:d] @ F.T, B)
        sig = pool_path.sigma[-1, k]
        ref, xr = to_reference(prep, pool[k], k, st.positions(k))
        fmax = np.abs(force(np.linalg.norm(np.diff(ref.positions(xr, F)[pool[k].fiber_nodes], axis=1)[:, 0],
                                           axis=1) / ref.L0, B)).max()
        bound = (b - a) * 0.6 * 1e-12 * fmax / np.linalg.det(F)
        np.testing.assert_allclose(sig, S / np.linalg.det(F), rtol=0, atol=bound)
        np.testing.assert_allclose(sig, sig.T, rtol=0, atol=2 * bound)


def test_objectivity(pool_prepared, pool_path):
    # Loading along Q F_s instead of F_s gives Q σ Qᵀ (frame indifference of Eq. 1 and of the solver).
    ang = 0.6
    ax = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    Kx = np.array([[0, -ax[2], ax[1]], [ax[2], 0, -ax[0]], [-ax[1], ax[0], 0]])
    Q = np.eye(3) + np.sin(ang) * Kx + (1 - np.cos(ang)) * Kx @ Kx
    ids = np.arange(4)
    state = RVEBatchState.create(pool_prepared, ids)
    p = RVEParams(rtol=1e-12)
    for s in range(1, 11):
        F = Q @ (np.eye(3) + s / 10 * (F_GENERAL - np.eye(3)))
        res = solve_rve_batch(pool_prepared, ids, np.repeat(F[None], 4, 0), state, p)
    expected = np.einsum("ij,rjk,lk->ril", Q, pool_path.sigma[-1], Q)
    np.testing.assert_allclose(res.sigma, expected, rtol=0, atol=1e-8 * np.abs(expected).max())


def test_tangent_matches_central_differences_of_full_solves(pool_prepared, pool_path):
    # Central differences of re-solves warm-started from the converged state; h = 1e-6 gives
    # truncation ~h²|σ'''| and solve error ~rtol·max|F|/h, both far below the tolerance.
    p = RVEParams(rtol=1e-12)
    h = 1e-6
    ids = np.arange(4)
    T = pool_path.final.dsigma_dF
    Tfd = np.zeros_like(T)
    for k in range(3):
        for l in range(3):
            sig = []
            for sgn in (1, -1):
                st = pool_path.state.copy()
                F = np.repeat(F_GENERAL[None], 4, 0)
                F[:, k, l] += sgn * h
                sig.append(solve_rve_batch(pool_prepared, ids, F, st, p, tangent=False).sigma)
            Tfd[:, :, :, k, l] = (sig[0] - sig[1]) / (2 * h)
    for r in range(4):
        np.testing.assert_allclose(T[r], Tfd[r], rtol=0, atol=1e-6 * np.abs(T[r]).max())


def test_energy_derivative_is_first_piola_and_its_tangent(pool_prepared, pool_path):
    # Virial theorem / hyperelasticity of the network: at equilibrium ∂W/∂F = P = J σ F⁻ᵀ with σ
    # from Eq. (1); and ∂P/∂F from the condensed tangent matches central differences of P.
    p = RVEParams(rtol=1e-12)
    h = 1e-6
    ids = np.arange(4)
    base = pool_path.final
    P, dP = first_piola(base.F, base.sigma, base.dsigma_dF)
    rng = np.random.default_rng(8)
    for trial in range(2):
        E = rng.normal(size=(3, 3))
        W, Pd = [], []
        for sgn in (1, -1):
            st = pool_path.state.copy()
            r = solve_rve_batch(pool_prepared, ids, base.F + sgn * h * E, st, p)
            W.append(r.energy)
            Pd.append(first_piola(r.F, r.sigma)[0])
        dW = (W[0] - W[1]) / (2 * h)
        np.testing.assert_allclose(dW, np.einsum("rij,ij->r", P, E), rtol=1e-6)
        dPfd = (Pd[0] - Pd[1]) / (2 * h)
        np.testing.assert_allclose(np.einsum("rijkl,kl->rij", dP, E), dPfd, rtol=0, atol=1e-6 * np.abs(dPfd).max())


def test_sensitivities_are_the_derivative_of_the_equilibrium_positions(pool_prepared, pool_path):
    # The state's ∂x/∂F (written by the tangent, read by the next solve's predictor) is the implicit
    # derivative -K_ii⁻¹ K_ib ∂x_b/∂F of the equilibrium positions x(F): it must match central
    # differences of full solves, (x(F + hE) - x(F - hE)) / 2h = Σ_kl ∂x/∂F_kl E_kl + O(h²).
    p = RVEParams(rtol=1e-12)
    h = 1e-6
    ids = np.arange(4)
    base = pool_path.state.copy()
    solve_rve_batch(pool_prepared, ids, pool_path.final.F, base, p)  # sensitivities at this very state
    assert base.has_sens.all()
    E = np.random.default_rng(3).normal(size=(3, 3))
    xs = []
    for sgn in (1, -1):
        st = base.copy()
        solve_rve_batch(pool_prepared, ids, pool_path.final.F + sgn * h * E, st, p)
        xs.append(st.x)
    fd = (xs[0] - xs[1]) / (2 * h)
    predicted = np.einsum("icq,q->ic", base.sens, E.ravel())  # column q = 3k + l
    np.testing.assert_allclose(predicted, fd, rtol=0, atol=1e-6 * np.abs(fd).max())


def test_skipping_the_energy_changes_no_other_result(pool_prepared, pool_path):
    # energy=False (what the FE² material asks for) leaves out one loop over the fibers that nothing
    # else reads: every other output and the updated state are the same bits; W is NaN.
    ids = np.arange(4)
    F = pool_path.final.F * 1.001
    out = {}
    for energy in (True, False):
        st = pool_path.state.copy()
        out[energy] = (solve_rve_batch(pool_prepared, ids, F, st, energy=energy), st)
    (a, sa), (b, sb) = out[True], out[False]
    assert np.all(np.isfinite(a.energy)) and np.all(np.isnan(b.energy))
    for name in ("sigma", "dsigma_dF", "iterations", "factorizations", "residual", "status", "n_negative_pivots",
                 "min_pivot"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("x", "F", "sens", "has_sens"):
        np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name), err_msg=name)


def test_compiled_solver_agrees_with_reference(pool, pool_prepared, pool_path):
    # (i) every compiled equilibrium is an equilibrium of the independent dense model,
    # (ii) its stress and energy are the reference's, (iii) scipy's trust-exact minimiser started
    # from a perturbed copy returns to the same stress (a local minimum, not a saddle).
    st = pool_path.state
    F = F_GENERAL
    rng = np.random.default_rng(5)
    for k in range(4):
        ref, xr = to_reference(pool_prepared, pool[k], k, st.positions(k))
        lam = np.linalg.norm(np.diff(ref.positions(xr, F)[pool[k].fiber_nodes], axis=1)[:, 0], axis=1) / ref.L0
        fmax = np.abs(force(lam, B)).max()
        assert np.abs(ref.gradient(xr, F)).max() <= 1e-11 * fmax
        np.testing.assert_allclose(pool_path.sigma[-1, k], ref.stress(xr, F), rtol=0, atol=1e-13 * fmax)
        assert pool_path.final.energy[k] == pytest.approx(ref.energy(xr, F), rel=1e-10)
        x2, out = ref.solve(xr + 2e-5 * rng.normal(size=xr.shape), F, gtol=1e-10 * fmax)
        np.testing.assert_allclose(ref.stress(x2, F), pool_path.sigma[-1, k], rtol=0,
                                   atol=1e-7 * np.abs(pool_path.sigma[-1, k]).max())


def test_compiled_and_reference_from_the_same_start_on_unique_problems():
    # Lattice and taut kinked pair have unique equilibria: both solvers from one perturbed start.
    for net, F in ((cubic_lattice(3), np.diag([1.1, 1.05, 1.02])), (kinked_pair(0.1), np.diag([1.1, 1.0, 1.0]))):
        prep = prepare_networks(net)
        state = RVEBatchState.create(prep, [0])
        state.F[0] = F
        state.x[:] = prep.X_int @ F.T + 0.01 * np.random.default_rng(2).normal(size=state.x.shape)
        ref, x0 = to_reference(prep, net, 0, state.x)
        res, _ = solve(prep, 0, F, state)
        x2, _ = ref.solve(x0, F, gtol=1e-14)
        np.testing.assert_allclose(res.sigma[0], ref.stress(x2, F), rtol=0, atol=1e-10 * np.abs(res.sigma[0]).max())


# --- batch API ------------------------------------------------------------------------------------

def test_threads_and_batch_composition_do_not_change_results(pool_prepared):
    ids = np.array([2, 0, 2, 1, 3, 0])
    F = np.stack([np.eye(3) + 0.01 * (r + 1) * (F_GENERAL - np.eye(3)) for r in range(6)])
    out = []
    for threads in (1, 2):
        st = RVEBatchState.create(pool_prepared, ids)
        out.append(solve_rve_batch(pool_prepared, ids, F, st, threads=threads))
    np.testing.assert_array_equal(out[0].sigma, out[1].sigma)
    np.testing.assert_array_equal(out[0].dsigma_dF, out[1].dsigma_dF)
    np.testing.assert_array_equal(out[0].factorizations, out[1].factorizations)
    # Each RVE alone gives the same bits as in the batch.
    for r in (1, 4):
        res, _ = solve(pool_prepared, int(ids[r]), F[r])
        np.testing.assert_array_equal(res.sigma[0], out[0].sigma[r])


def test_accept_and_rollback(pool_prepared):
    ids = np.arange(4)
    F1 = np.repeat(np.diag([1.02, 0.99, 0.99])[None], 4, 0)
    F2 = np.repeat(np.diag([1.03, 0.985, 0.99])[None], 4, 0)
    accepted = RVEBatchState.create(pool_prepared, ids)
    trial = accepted.copy()
    solve_rve_batch(pool_prepared, ids, F1, trial)
    accepted.copy_from(trial)  # step converged
    a = solve_rve_batch(pool_prepared, ids, F2, trial)
    x_after = trial.x.copy()
    trial.copy_from(accepted)  # roll back
    np.testing.assert_array_equal(trial.x, accepted.x)
    b = solve_rve_batch(pool_prepared, ids, F2, trial)
    np.testing.assert_array_equal(a.sigma, b.sigma)
    np.testing.assert_array_equal(trial.x, x_after)
    # Partial copy: only RVE 2 rolled back.
    trial.copy_from(accepted, [2])
    np.testing.assert_array_equal(trial.positions(2), accepted.positions(2))
    np.testing.assert_array_equal(trial.positions(1), x_after[trial.offset[1]:trial.offset[2]])


def test_failure_is_reported_and_state_kept(pool_prepared):
    # Budget of one factorization and no rescue: the first increment cannot converge.
    p = RVEParams(max_factorizations=1, rescue_factorizations=1, substeps=(1, 1), loose_rtol=1e-10)
    ids = np.array([1])
    st = RVEBatchState.create(pool_prepared, ids)
    x0 = st.x.copy()
    F = np.diag([1.05, 0.97, 0.97])[None]
    res = solve_rve_batch(pool_prepared, ids, F, st, p)
    assert res.status[0] == FAILED and np.isnan(res.sigma).all()
    np.testing.assert_array_equal(st.x, x0)
    np.testing.assert_array_equal(st.F[0], np.eye(3))
    with pytest.raises(RVESolveError, match=r"network id 1\).*F = .*1\.05.*residual"):
        solve_rve_batch(pool_prepared, ids, F, st, p, raise_on_failure=True)


def test_at_an_unchanged_F_no_attempt_of_the_ladder_is_repeated(pool_prepared, pool_path):
    # A pushed state re-solved at the F it was pushed at (what the saddle escapes do): every sub-step
    # F0 + t (F1 - F0) of the kernel's ladder is F0 and starts from the same guess, so a sub-step
    # attempt with the first attempt's budget would repeat it operation for operation. (i) With a
    # last-resort budget no larger than the first, a failure costs that one attempt: exactly `budget`
    # factorizations, the start kept. (ii) With a larger last resort, the work is the first attempt
    # plus the last resort, whose first sub-step is the Newton solve of a direct solve with the larger
    # budget (same factorizations, same equilibrium; its 15 later sub-steps at the same F start
    # converged and only re-apply F F⁻¹ = I up to round-off).
    k = 2
    ids = np.array([k])
    F = pool_path.final.F[k][None]
    start = pool_path.state.subset([k])
    start.x += 3e-3 * np.random.default_rng(4).normal(size=start.x.shape)
    start.has_sens[:] = False
    budget = 3
    st = start.copy()
    res = solve_rve_batch(pool_prepared, ids, F, st, RVEParams(max_factorizations=budget,
                                                               rescue_factorizations=budget, loose_rtol=1e-10))
    assert res.status[0] == FAILED and res.factorizations[0] == budget and res.substeps[0] == 0
    np.testing.assert_array_equal(st.x, start.x)
    ladder, direct = start.copy(), start.copy()
    a = solve_rve_batch(pool_prepared, ids, F, ladder, RVEParams(max_factorizations=budget, rescue_factorizations=1000))
    b = solve_rve_batch(pool_prepared, ids, F, direct, RVEParams(max_factorizations=1000))
    assert a.status[0] != FAILED and b.status[0] != FAILED and b.substeps[0] == 0
    assert a.factorizations[0] == budget + b.factorizations[0]
    np.testing.assert_allclose(a.sigma, b.sigma, rtol=0, atol=1e-9 * np.abs(b.sigma).max())


def test_input_validation(pool_prepared):
    ids = np.array([0, 1])
    st = RVEBatchState.create(pool_prepared, ids)
    F = np.repeat(np.eye(3)[None], 2, 0)
    with pytest.raises(ValueError, match="shape"):
        solve_rve_batch(pool_prepared, ids, F[0], st)
    bad = F.copy()
    bad[1] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(ValueError, match=r"F\[1\] has det F"):
        solve_rve_batch(pool_prepared, ids, bad, st)
    with pytest.raises(ValueError, match="differ from state.network_ids"):
        solve_rve_batch(pool_prepared, np.array([1, 0]), F, st)
    with pytest.raises(ValueError, match="out of range"):
        RVEBatchState.create(pool_prepared, [0, 7])
    with pytest.raises(ValueError, match="threads"):
        solve_rve_batch(pool_prepared, ids, F, st, threads=0)


def test_node_positions_in_original_numbering(pool, pool_prepared, pool_path):
    # prepared.node_positions maps a state back to the network's own node numbering (for Ω, Eq. 11,
    # or fiber forces): boundary crosslinks at F X, interior ones where the reference puts them.
    k = 2
    x = pool_prepared.node_positions(k, pool_path.state.positions(k), F_GENERAL)
    ref, xr = to_reference(pool_prepared, pool[k], k, pool_path.state.positions(k))
    np.testing.assert_array_equal(x, ref.positions(xr, F_GENERAL))


def test_physical_scale():
    # σ_kPa = σ̂ A / L², L² = ℓ_tot π r_f² / φ (nm²), nN/nm² = 1e6 kPa (docs/science.md, "The physical stress scale").
    lt = 45.0
    L2 = lt * np.pi * 100.0 ** 2 / 0.04
    assert stress_scale_kPa(lt) == pytest.approx(340.0 / L2 * 1e6, rel=1e-14)
    assert stress_scale_kPa(lt, RVEParams(A_nN=3400.0)) == pytest.approx(3400.0 / L2 * 1e6, rel=1e-14)
    prep = prepare_networks(single_fiber())
    res, _ = solve(prep, 0, np.diag([1.1, 1, 1]))
    np.testing.assert_allclose(res.sigma_kPa[0], res.sigma[0] * stress_scale_kPa(1.0), rtol=1e-14)
