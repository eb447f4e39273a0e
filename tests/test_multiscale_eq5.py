"""The Eq. (5) correction (netfem.fem.eq5): Q from the RVE boundary crossings, and one run with it.

References: Q = 0 without deformation (H = 0); a fiber crossing two opposite faces contributes
two cancelling terms; a single oblique fiber from the x- face to the y+ face, evaluated by hand
from Q_j = (1/V) Σ_b (n · H n) F_b t_j sign(t · n) (the normal part of u_k,i n_k; the in-plane part
is singular for fibers in a face, netfem.fem.eq5 docstring); a fiber lying in a face; H = h I;
the physical scaling A/L² · ℓ/L.
"""

import numpy as np
import pytest

from netfem.fem.materials.network import NetworkMaterial
from netfem.network import NetworkPool
from netfem.network.model import Network
from netfem.rve import RVEParams, prepare_networks
from netfem.fem.eq5 import Eq5BodyForce
from netfem.rve.crossings import boundary_face_labels, crossing_q
from rve_networks import fiber_chain

F_TEST = np.array([[1.05, 0.02, -0.01], [0.01, 0.97, 0.015], [-0.02, 0.01, 0.99]])


def _rve_q(mat, pool):
    """Q per RVE of ``mat``'s trial states (netfem.rve.crossings)."""
    return crossing_q(mat.prepared, mat.point_networks, mat.trial, boundary_face_labels(mat.prepared, pool), mat.params.B)


def _q(net: Network, F):
    pool = NetworkPool.from_networks([net])
    prep = prepare_networks(pool)
    mat = NetworkMaterial(prep, [0], RVEParams(), rescue_substeps=())
    mat.evaluate(np.repeat(np.asarray(F, dtype=float)[None], 8, axis=0))
    return _rve_q(mat, pool), mat


def test_q_vanishes_without_deformation_and_for_opposite_crossings():
    q, _ = _q(fiber_chain(3), np.eye(3))
    assert np.all(q == 0.0)
    q, mat = _q(fiber_chain(3), F_TEST)  # the chain crosses x- and x+: two cancelling terms
    assert np.abs(q).max() <= 1e-12 * max(1.0, np.abs(mat.last.sigma).max())


def test_q_of_one_oblique_fiber_by_hand():
    a, b = np.array([-0.5, -0.1, 0.05]), np.array([0.2, 0.5, -0.1])  # x- face to y+ face
    net = Network(np.array([a, b]), np.array([[0, 1]]), np.array([0, 3], dtype=np.int8))
    q, _ = _q(net, F_TEST)
    F = F_TEST
    xa, xb = F @ a, F @ b
    d = xb - xa
    length = np.linalg.norm(d)
    lam = length / np.linalg.norm(b - a)
    force = np.expm1(2.5 * 0.5 * (lam ** 2 - 1)) / 2.5  # Eqs. (3)-(4), A = 1
    H = np.eye(3) - np.linalg.inv(F)
    expect = np.zeros(3)
    for t, N in ((d / length, np.array([0.0, 1.0, 0.0])), (-d / length, np.array([-1.0, 0.0, 0.0]))):
        n = np.linalg.inv(F).T @ N
        n /= np.linalg.norm(n)
        expect += force * t * np.sign(t @ n) * (n @ H @ n)  # normal part of u_k,i n_k (eq5 docstring)
    expect /= np.linalg.det(F)
    np.testing.assert_allclose(q, np.repeat(expect[None], 8, axis=0), rtol=1e-12, atol=1e-15)
    assert np.abs(expect).max() > 0


def test_a_fiber_lying_in_a_face_crosses_nothing():
    # A fiber with both ends on the x+ face lies in the face: t · n = 0 exactly, so the crossing patch
    # a/|t · n| of the module docstring does not exist. In floating point t · n is ~1e-17 (asserted
    # below, so a guard `t · n == 0` cannot catch it) and 1/|t · n| made Q ~ 1e15 (the reduced-mesh
    # failure that led to keeping the normal part only). Expected: the in-face fiber adds nothing; Q is the oblique fiber's alone.
    a, b = np.array([-0.5, -0.1, 0.05]), np.array([0.2, 0.5, -0.1])  # x- face to y+ face
    c, d = np.array([0.5, -0.3, 0.1]), np.array([0.5, 0.2, 0.3])     # both on the x+ face
    alone, _ = _q(Network(np.array([a, b]), np.array([[0, 1]]), np.array([0, 3], dtype=np.int8)), F_TEST)
    both = Network(np.array([a, b, c, d]), np.array([[0, 1], [2, 3]]), np.array([0, 3, 1, 1], dtype=np.int8))
    q, _ = _q(both, F_TEST)
    t = F_TEST @ (d - c)
    n = np.linalg.inv(F_TEST).T @ np.array([1.0, 0.0, 0.0])
    assert t @ n != 0.0 and abs(t @ n) < 1e-12 * np.linalg.norm(t) * np.linalg.norm(n)
    np.testing.assert_allclose(q, alone, rtol=1e-12, atol=1e-15)


def test_a_crosslink_on_a_face_plane_adds_nothing():
    # A crosslink whose three fibers all end on the y+ face is pulled onto that face's plane by the
    # RVE solve (seen at 7.5 % on the reduced cell10 mesh): its fibers lie in the face, t · n ~ 1e-16,
    # and the full in-plane form gave Q ~ 1e12. Placed exactly on the current plane F X (X_2 = 0.5),
    # the crosslink's fibers must add nothing (their forces also sum to zero by its equilibrium).
    nodes = np.array([[0.1, 0.3, 0.0], [0.3, 0.5, 0.2], [-0.2, 0.5, 0.1], [0.1, 0.5, -0.3]])
    net = Network(nodes, np.array([[0, 1], [0, 2], [0, 3]]), np.array([-1, 3, 3, 3], dtype=np.int8))
    pool = NetworkPool.from_networks([net])
    mat = NetworkMaterial(prepare_networks(pool), [0], RVEParams(), rescue_substeps=())
    mat.evaluate(np.repeat(F_TEST[None], 8, axis=0))
    st = mat.trial
    for r in range(8):
        st.x[st.offset[r]] = F_TEST @ np.array([0.1, 0.5, 0.0])
    assert np.all(_rve_q(mat, pool) == 0.0)


def test_q_vanishes_under_isotropic_stretch_of_an_equilibrated_network():
    # H = h I: Q_j = (h/V) Σ_b F_b t_j sign(t · n) = (h/V) × (sum of the boundary reactions)_j = 0, since
    # the interior crosslinks are in equilibrium and every fiber pulls its two ends equally and oppositely.
    # This checks the normal, the 1/|t · n| patch and the crossing bookkeeping on Voronoi networks.
    from netfem.network import generate_pool

    pool = generate_pool(5, 2, seed_density=7.0)
    prep = prepare_networks(pool)
    mat = NetworkMaterial(prep, [0, 1], RVEParams(), rescue_substeps=())
    mat.evaluate(np.repeat((1.03 * np.eye(3))[None], 16, axis=0))
    q = _rve_q(mat, pool)
    assert np.abs(q).max() <= 1e-9 * np.abs(mat.last.sigma).max()


def test_body_force_density_is_q_times_a_over_l2_times_macro_over_rve_length():
    # Units by hand: Q [A per L³ in RVE units] → Q A/L³ [nN/nm³]; on the mesh of unit length ℓ,
    # ∂σ/∂x̂ = ℓ Q A/L³ = Q (A/L²)(ℓ/L), with 1 nN/nm² = 1e6 kPa and L = sqrt(ℓ_tot π r_f² / φ).
    a, b = np.array([-0.5, -0.1, 0.05]), np.array([0.2, 0.5, -0.1])
    net = Network(np.array([a, b]), np.array([[0, 1]]), np.array([0, 3], dtype=np.int8))
    q, mat = _q(net, F_TEST)
    ell_um = 7.0
    body = Eq5BodyForce([mat], NetworkPool.from_networks([net]), ell_um).body_force_density(mat)
    L_nm = np.sqrt(np.linalg.norm(b - a) * np.pi * 100.0 ** 2 / 0.04)  # RVEParams defaults r_f, φ
    np.testing.assert_allclose(body, q * 340.0 / L_nm ** 2 * 1e6 * (ell_um * 1e3 / L_nm), rtol=1e-12)


@pytest.mark.parametrize("macro_length_um", [0.0, -1.0, np.nan])
def test_bad_macro_length_is_a_value_error(macro_length_um):
    _, mat = _q(fiber_chain(3), np.eye(3))
    with pytest.raises(ValueError, match="macro_length_um"):
        Eq5BodyForce([mat], NetworkPool.from_networks([fiber_chain(3)]), macro_length_um)


def test_a_run_with_the_correction_converges_and_reports_its_effect(capsys):
    # Effect on one tiny case (rigid_network_00-like: every element a network, the 2×2×2 box, 4 steps
    # to 5 %) at the default l = 20 um, staggered; only convergence is asserted (the size is reported).
    import dataclasses

    from netfem.study.multiscale import run_network

    sp, mesh, pool = _box_case()
    off = run_network(dataclasses.replace(sp, eq5_correction=False), 3, mesh, pool)
    on = run_network(sp, 3, mesh, pool)
    s_off, s_on = off["composite_stress_11"].values, on["composite_stress_11"].values
    nu_off, nu_on = off["composite_poisson_ratio"].values, on["composite_poisson_ratio"].values
    with capsys.disabled():
        print(f"\nEq. 5 correction (l = 20 um): sigma11 at 5 % {s_off[-1]:.5f} -> {s_on[-1]:.5f} kPa "
              f"({s_on[-1] / s_off[-1] - 1:+.2e}), nu* {nu_off[-1]:.4f} -> {nu_on[-1]:.4f}; Newton iterations "
              f"{off['newton_iterations'].values.sum()} -> {on['newton_iterations'].values.sum()}")
    assert np.all(np.isfinite(s_on)) and on.sizes["step"] == 5


@pytest.mark.slow
def test_resume_with_the_correction_is_bit_identical(tmp_path):
    # the frozen body force is rebuilt from the restored RVE states (Eq5BodyForce.refresh)
    from netfem.study.multiscale import run_network

    sp, mesh, pool = _box_case()
    full = run_network(sp, 5, mesh, pool)

    class Killed(Exception):
        pass

    def kill(k):
        if k == 2:
            raise Killed

    path = tmp_path / "c.npz"
    with pytest.raises(Killed):
        run_network(sp, 5, mesh, pool, checkpoint=path, after_step=kill)
    resumed = run_network(sp, 5, mesh, pool, checkpoint=path)
    for name in ("displacement", "gauss_stress", "composite_stress_11", "newton_residuals"):
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)


def _box_case(**kw):
    from netfem.mesh.box import box_mesh
    from netfem.network import generate_pool
    from netfem.study.cases import CaseSpec

    mesh = box_mesh((2, 2, 2))
    base = dict(name="eq5", matrix="network", cell="none", mesh=mesh.name, final_stretch=1.05, n_steps=4,
                G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5, fiber_radius_nm=100.0,
                fiber_volume_fraction=0.04, eq5_correction=True)
    return CaseSpec(**{**base, **kw}), mesh, generate_pool(21, 4, seed_density=7.0)


@pytest.mark.slow
def test_the_staggered_correction_converges_in_the_step_size():
    # Each step is in equilibrium with its own body force, so refining the increments converges to
    # one answer, as without the correction (measured on this case: uncorrected 0.41421 / 0.41385 /
    # 0.41373 / 0.41373 kPa with 2 / 4 / 8 / 16 steps; the networks' own path dependence). The lagged
    # force it replaces drifted instead (3.98 / 3.91 / 3.65 kPa with 4 / 8 / 16 steps on the reduced
    # cell10 mesh: netfem.fem.eq5). The correction itself must move sigma11 by far more than that.
    import dataclasses

    from netfem.study.multiscale import run_network

    sp, mesh, pool = _box_case(eq5_macro_length_um=5.0)
    s = {n: float(run_network(dataclasses.replace(sp, n_steps=n), 3, mesh, pool)["composite_stress_11"][-1])
         for n in (4, 8, 16)}
    off = float(run_network(dataclasses.replace(sp, eq5_correction=False, n_steps=16), 3, mesh, pool)
                ["composite_stress_11"][-1])
    assert abs(s[8] - s[16]) <= 1e-4 * s[16], s
    assert abs(s[4] - s[16]) <= 3e-3 * s[16], s
    assert abs(s[16] / off - 1) >= 1e-2, (s, off)


def test_an_unsettled_staggered_force_fails_the_run_naming_it():
    from netfem.fem.solver import ConvergenceError, NewtonOptions
    from netfem.study.multiscale import run_network

    sp, mesh, pool = _box_case(n_steps=2)
    with pytest.raises(ConvergenceError, match="staggered force did not settle after 1 passes"):
        run_network(sp, 3, mesh, pool, options=NewtonOptions(max_lagged_passes=1, max_cutbacks=1))


def test_the_macro_length_is_part_of_the_spec_only_with_the_correction():
    sp, _, _ = _box_case(eq5_macro_length_um=5.0)
    assert '"eq5_macro_length_um": 5.0' in sp.to_json()
    import dataclasses

    assert "eq5_macro_length_um" not in dataclasses.replace(sp, eq5_correction=False).to_json()
    from netfem.study.cases import CaseSpec

    assert CaseSpec.from_json(sp.to_json()) == sp.canonical()
