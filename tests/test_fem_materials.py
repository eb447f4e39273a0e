"""Continuum materials (Eqs. 8-9) and the Cauchy → first-Piola conversion the RVE material will use."""

import numpy as np
import pytest

from netfem.fem.materials import (
    Hooke, Material, MaterialError, NeoHookean, Section, cauchy_to_first_piola,
)

G, NU = 4.2, 0.3
LAM = 2 * G * NU / (1 - 2 * NU)


def random_F(n, seed=0, scale=0.25):
    rng = np.random.default_rng(seed)
    F = np.eye(3) + rng.uniform(-scale, scale, (n, 3, 3))
    assert np.all(np.linalg.det(F) > 0.3)
    return F


def central_difference(fun, F, h=1e-6):
    """∂fun(F)_{..}/∂F_kL by central differences, shape fun(F).shape + (3, 3)."""
    out = np.empty(fun(F).shape + (3, 3))
    for k in range(3):
        for L in range(3):
            dF = np.zeros_like(F); dF[:, k, L] = h
            out[..., k, L] = (fun(F + dF) - fun(F - dF)) / (2 * h)
    return out


def test_neohookean_cauchy_is_eq9_and_P_is_the_closed_form_first_piola():
    F = random_F(30)
    r = NeoHookean(G, NU).evaluate(F)
    J = np.linalg.det(F)
    B = F @ F.transpose(0, 2, 1)
    eq9 = G / J[:, None, None] * (B - np.eye(3)) + (2 * G * NU / (J * (1 - 2 * NU)) * np.log(J))[:, None, None] * np.eye(3)
    np.testing.assert_allclose(r.sigma, eq9, rtol=1e-13, atol=1e-13)
    # independent derivation: P = J σ F^-T = G (F - F^-T) + λ ln J F^-T
    FinvT = np.linalg.inv(F).transpose(0, 2, 1)
    P = G * (F - FinvT) + LAM * np.log(J)[:, None, None] * FinvT
    np.testing.assert_allclose(r.P, P, rtol=1e-12, atol=1e-12)


def test_neohookean_consistent_tangent_matches_central_differences():
    F = random_F(12, seed=1)
    mat = NeoHookean(G, NU)
    A = mat.evaluate(F).dPdF
    fd = central_difference(lambda X: mat.evaluate(X, tangent=False).P, F)
    # central differences: O(h²) truncation ≈ 1e-12 relative, round-off ≈ 1e-16/h ≈ 1e-10
    np.testing.assert_allclose(A, fd, rtol=0, atol=1e-8 * np.abs(A).max())
    # hyperelastic: major symmetry A_iJkL = A_kLiJ
    np.testing.assert_allclose(A, A.transpose(0, 3, 4, 1, 2), atol=1e-12)


def test_neohookean_cauchy_derivative_matches_central_differences():
    F = random_F(8, seed=2)
    mat = NeoHookean(G, NU)
    _, ds = mat.cauchy(F)
    fd = central_difference(lambda X: mat.cauchy(X, tangent=False)[0], F)
    np.testing.assert_allclose(ds, fd, rtol=0, atol=1e-8 * np.abs(ds).max())


def test_conversion_is_exact_for_an_arbitrary_stress_function():
    # any σ(F) (here a non-physical one, so the test is independent of Eq. 9):
    # the converted tangent must be the derivative of P(F) = det F σ(F) F^-T.
    def sigma_of(F):
        return np.einsum("nij,njk->nik", F, F) + np.sin(F) * np.linalg.det(F)[:, None, None]

    def P_of(F):
        return np.linalg.det(F)[:, None, None] * sigma_of(F) @ np.linalg.inv(F).transpose(0, 2, 1)

    F = random_F(6, seed=3)
    dsig = central_difference(sigma_of, F)
    P, A = cauchy_to_first_piola(F, sigma_of(F), dsig)
    np.testing.assert_allclose(P, P_of(F), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(A, central_difference(P_of, F), atol=1e-7)
    P2, A2 = cauchy_to_first_piola(F, sigma_of(F))
    assert A2 is None
    np.testing.assert_array_equal(P, P2)


def test_neohookean_objectivity_and_stress_free_reference():
    # frame indifference: σ(QF) = Q σ(F) Qᵀ for a rotation Q; σ(I) = 0
    F = random_F(5, seed=4)
    th = 0.7
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    Q = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
    mat = NeoHookean(G, NU)
    s = mat.evaluate(F).sigma
    sq = mat.evaluate(Q @ F).sigma
    np.testing.assert_allclose(sq, Q @ s @ Q.T, atol=1e-13)
    np.testing.assert_allclose(mat.evaluate(np.eye(3)[None]).sigma, 0.0, atol=1e-15)


def test_neohookean_small_strain_limit_is_hooke():
    # linearising Eq. (9) about F = I gives Eq. (8) with the same G, ν: the difference
    # is O(|H|²), so shrinking H tenfold shrinks it a hundredfold.
    H = np.random.default_rng(5).uniform(-1, 1, (4, 3, 3))
    diffs = []
    for h in (1e-3, 1e-4):
        F = np.eye(3) + h * H
        diffs.append(np.abs(NeoHookean(G, NU).evaluate(F).sigma - Hooke(G, NU).evaluate(F).sigma).max())
    assert diffs[0] < 10 * G * 1e-6  # C |H|², C modest
    assert 80 < diffs[0] / diffs[1] < 120


def test_hooke_is_eq8_with_constant_tangent():
    F = random_F(7, seed=6)
    mat = Hooke(G, NU)
    r = mat.evaluate(F)
    eps = 0.5 * (F + F.transpose(0, 2, 1)) - np.eye(3)
    eq8 = 2 * G * eps + (2 * G * NU / (1 - 2 * NU)) * np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(3)
    np.testing.assert_allclose(r.P, eq8, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(r.sigma, eq8, rtol=1e-14, atol=1e-14)
    fd = central_difference(lambda X: mat.evaluate(X, tangent=False).P, F)
    np.testing.assert_allclose(r.dPdF, fd, atol=1e-8)


def test_material_errors_and_protocol():
    F = np.eye(3)[None].repeat(3, axis=0)
    F[1] = np.diag([1.0, 1.0, -0.5])
    with pytest.raises(MaterialError) as err:
        NeoHookean(G, NU).evaluate(F)
    assert list(err.value.points) == [1]
    with pytest.raises(ValueError, match="F must have shape"):
        NeoHookean(G, NU).evaluate(np.eye(3))
    with pytest.raises(ValueError, match="nu must lie"):
        NeoHookean(G, 0.5)
    assert isinstance(NeoHookean(G, NU), Material) and isinstance(Hooke(G, NU), Material)
    with pytest.raises(ValueError, match="does not follow the Material protocol"):
        Section(object(), np.arange(3))
