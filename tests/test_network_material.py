"""NetworkMaterial: the RVE batch behind the finite-element material interface.

Reference values come from the RVE package itself (``netfem.rve.solve_rve_batch``
on fresh states) and from central finite differences of re-solved RVEs.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.boundary import affine_bcs
from netfem.fem.materials import MaterialError, Section, cauchy_to_first_piola
from netfem.fem.materials.network import NetworkMaterial
from netfem.mesh.box import box_mesh
from netfem.network import generate_pool
from netfem.rve import RVEBatchState, RVEParams, prepare_networks, solve_rve_batch


@pytest.fixture(scope="module")
def prepared():
    # ~110-130 fibers per network (seed density 7 instead of 21): small and fast
    return prepare_networks(generate_pool(11, 3, seed_density=7.0))


def _F(n, scale=0.02, seed=0):
    rng = np.random.default_rng(seed)
    return np.eye(3) + scale * rng.uniform(-1, 1, (n, 3, 3)) + np.diag([0.02, 0, 0])


def test_evaluate_equals_the_rve_batch_in_piola_form(prepared):
    # σ from solve_rve_batch on a fresh state, P = J σ F⁻ᵀ: the material adds nothing else
    mat = NetworkMaterial(prepared, [0, 2], RVEParams(A_nN=340.0), threads=1)
    F = _F(16)
    resp = mat.evaluate(F)
    ref_state = RVEBatchState.create(prepared, np.repeat([0, 2], 8))
    ref = solve_rve_batch(prepared, np.repeat([0, 2], 8), F, ref_state, RVEParams(A_nN=340.0))
    P, A = cauchy_to_first_piola(F, ref.sigma_kPa, ref.dsigma_dF_kPa)
    np.testing.assert_array_equal(resp.sigma, ref.sigma_kPa)
    np.testing.assert_array_equal(resp.P, P)
    np.testing.assert_array_equal(resp.dPdF, A)
    # A only scales the stress (Eq. 3): A = 3400 nN gives 10x the stress at the same F
    mat10 = NetworkMaterial(prepared, [0, 2], RVEParams(A_nN=3400.0))
    np.testing.assert_allclose(mat10.evaluate(F).sigma, 10.0 * resp.sigma, rtol=1e-12, atol=1e-14)


def test_tangent_matches_central_differences_of_P(prepared):
    # dP/dF from the condensed RVE tangent vs (P(F + h E_kl) - P(F - h E_kl)) / 2h, each
    # evaluation warm-started from the same converged state (reject() between them)
    mat = NetworkMaterial(prepared, [1], RVEParams())
    F = _F(8, 0.01, seed=3)
    mat.evaluate(F)
    mat.accept()
    base = mat.evaluate(F)
    mat.reject()
    h = 1e-6
    fd = np.empty((8, 3, 3, 3, 3))
    for k in range(3):
        for L in range(3):
            E = np.zeros((3, 3))
            E[k, L] = h
            Pp = mat.evaluate(F + E, tangent=False).P
            mat.reject()
            Pm = mat.evaluate(F - E, tangent=False).P
            mat.reject()
            fd[..., k, L] = (Pp - Pm) / (2 * h)
    scale = np.abs(base.dPdF).max()
    assert np.abs(fd - base.dPdF).max() <= 1e-5 * scale


def test_reject_rolls_back_and_accept_commits(prepared):
    mat = NetworkMaterial(prepared, [0], RVEParams())
    F1 = _F(8, 0.01, seed=1)
    F2 = F1 + np.diag([0.01, 0.0, 0.0])
    mat.evaluate(F1)
    mat.accept()
    x_acc = mat.accepted.x.copy()
    s1 = mat.evaluate(F2).sigma
    assert not np.array_equal(mat.trial.x, x_acc)     # the trial state followed the iterate
    np.testing.assert_array_equal(mat.accepted.x, x_acc)
    mat.reject()
    np.testing.assert_array_equal(mat.trial.x, x_acc)  # back to the accepted state
    np.testing.assert_array_equal(mat.evaluate(F2).sigma, s1)  # same start, same answer, bit for bit
    mat.accept()
    np.testing.assert_array_equal(mat.accepted.x, mat.trial.x)


def test_saddle_points_are_refused_naming_element_and_gauss_point(prepared):
    mat = NetworkMaterial(prepared, [0, 1], RVEParams(), elements=[7, 9])
    mat.evaluate(_F(16, 0.01))
    assert mat.converged_state_error() is None
    piv = mat.last.n_negative_pivots.copy()
    piv[11] = 2
    mat.last = dataclasses.replace(mat.last, n_negative_pivots=piv)
    reason = mat.converged_state_error()
    assert "saddle" in reason and "element 9, Gauss point 3" in reason


def test_failed_rve_raises_material_error_with_element_and_gauss_point(prepared):
    # A budget of one factorization everywhere and no rescue: a 10 % jump cannot converge
    hopeless = RVEParams(max_factorizations=1, rescue_factorizations=1, loose_rtol=1e-10, substeps=(1, 1),
                         saddle_escapes=0)
    mesh = box_mesh((1, 1, 1))
    mat = NetworkMaterial(prepared, [2], hopeless, elements=[0], rescue_substeps=())
    F = np.diag([1.1, 0.9, 0.95])
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, [Section(mat, [0])], affine_bcs(mesh, F))
    with pytest.raises(MaterialError, match=r"did not reach equilibrium.*element 0, Gauss point \d"):
        problem.linearize(np.zeros(problem.n_unknowns), 1.0)
    # the failed RVEs kept their (undeformed) warm start
    np.testing.assert_array_equal(mat.trial.x, mat.accepted.x)


def test_inverted_F_is_a_material_error(prepared):
    mat = NetworkMaterial(prepared, [0], RVEParams())
    F = np.repeat(np.eye(3)[None], 8, axis=0)
    F[5] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(MaterialError, match="det F") as err:
        mat.evaluate(F)
    assert list(err.value.points) == [5]


def test_bad_inputs_are_value_errors(prepared):
    with pytest.raises(ValueError, match="element_networks"):
        NetworkMaterial(prepared, [0, 3])  # pool of 3
    with pytest.raises(ValueError, match="threads"):
        NetworkMaterial(prepared, [0], threads=0)
    mat = NetworkMaterial(prepared, [0])
    with pytest.raises(ValueError, match="points"):
        mat.evaluate(np.repeat(np.eye(3)[None], 4, axis=0))


def test_extreme_modes_match_the_dense_reference_stiffness(prepared):
    # λ_min, λ_max and the λ_min eigenvector of K_ii used by the saddle escape, against the slow
    # reference (tests/rve_reference.py) at a deformed equilibrium with compressed fibers
    from netfem.rve.rescue import extreme_modes
    from netfem.network import generate_pool
    from rve_reference import ReferenceRVE

    pool = generate_pool(11, 3, seed_density=7.0)
    F = np.diag([1.04, 0.97, 0.98]) + 0.01 * np.array([[0, 1, 0], [0, 0, 0], [1, 0, 0]])
    mat = NetworkMaterial(prepared, [1], RVEParams())
    mat.evaluate(np.repeat(F[None], 8, axis=0))
    x = mat.trial.positions(0)
    v, lo, hi = extreme_modes(prepared, 1, x, F, 2.5)
    ref = ReferenceRVE(pool[1])
    nodes = prepared.int_node[prepared.int_off[1]:prepared.int_off[2]]  # elimination order → node
    xyz = mat.node_positions(0, mat.trial)
    H = ref.hessian(xyz[ref.interior], F)
    ev = np.linalg.eigvalsh(H)
    assert lo == pytest.approx(ev[0], rel=1e-8, abs=1e-10 * ev[-1])
    assert hi == pytest.approx(ev[-1], rel=1e-10)
    vo = np.zeros_like(xyz)
    vo[nodes] = v
    vi = vo[ref.interior].ravel()
    assert vi @ H @ vi / (vi @ vi) == pytest.approx(ev[0], rel=1e-6, abs=1e-10 * ev[-1])


def test_results_do_not_depend_on_the_thread_count(prepared):
    # each RVE is solved start to end by one thread: 1 or 2 threads give the same bits
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only")
    F = _F(24, 0.02, seed=5)
    out = []
    for threads in (1, 2):
        mat = NetworkMaterial(prepared, [0, 1, 2], RVEParams(), threads=threads)
        r = mat.evaluate(F)
        out.append((r.P, r.dPdF, mat.trial.x.copy()))
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


def test_a_deep_saddle_is_escaped_with_the_larger_budget():
    # A real refused state (met in the paper's study): network 3 of the paper's pool 1 (seed density 21, generated here
    # by its SeedSequence([1, 3])) in a matrix RVE next to the 10x stiffer incompressible cell at step 1
    # of cell_stiffer_cell_incompressible (coarse cell10 mesh): an equilibrium with 68 negative pivots,
    # λ_min/λ_max = -2e-6 (deep: beyond saddle_tol 1e-6). With the 60-factorization escape alone
    # every step-1 attempt was refused and the run failed; the second round must reach a minimum.
    from netfem.network import generate_pool
    from netfem.rve.rescue import ESCAPE_BUDGET, RescueOptions, extreme_modes

    data = np.load(Path(__file__).parent / "data" / "deep_saddle_pool1_network3.npz")
    prepared = prepare_networks(generate_pool(1, 4))

    def at_saddle(rescue=None):
        mat = NetworkMaterial(prepared, [3], RVEParams(), elements=[434], rescue=rescue)
        mat.trial.positions(0)[...] = data["x"]
        mat.trial.F[0] = data["F"]
        mat.trial.has_sens[0] = False
        F = np.repeat(np.eye(3)[None], 8, axis=0)
        F[0] = data["F"]
        return mat, F

    mat, F = at_saddle()
    _, lam_min, lam_max = extreme_modes(prepared, 3, data["x"], data["F"], mat.params.B)
    assert lam_min < -mat.saddle_tol * lam_max  # the stored state is the deep saddle (precondition)

    # the old behaviour, the small budget in both rounds: refused
    old, F = at_saddle(RescueOptions(escape_budgets=(ESCAPE_BUDGET, ESCAPE_BUDGET)))
    old.evaluate(F)
    assert old.last.n_negative_pivots[0] > 0 and "saddle" in old.converged_state_error()

    mat.evaluate(F)
    assert mat.last.n_negative_pivots[0] == 0  # a minimum: positive-definite interior stiffness
    assert mat.converged_state_error() is None
    assert mat.take_counters()["saddle_escapes"] >= 1
    # and converged at the same F (not a LOOSE acceptance)
    from netfem.rve import OK

    assert mat.last.status[0] == OK
