"""Eshelby's tensor of a spheroid and the Mori–Tanaka estimate for aligned rigid spheroids
(netfem.theory.mori_tanaka) against independent formulas, identities and limits."""

import numpy as np
import pytest
from scipy.integrate import quad

from netfem.theory import hashin_rigid
from netfem.theory import mori_tanaka as mt

G, NU = 4.2, 0.3
ASPECTS = [0.01, 0.2, 0.7, 0.93, 0.97, 0.999, 1.0, 1.001, 1.03, 1.08, 1.5, 3.0, 20.0]
NUS = [-0.3, 0.0, 0.3, 0.45, 0.5]

_PAIRS = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
_W = [1.0, 1.0, 1.0, np.sqrt(2), np.sqrt(2), np.sqrt(2)]


def to_tensor(M):
    """Mandel 6×6 → 3×3×3×3 with the minor symmetries."""
    T = np.zeros((3, 3, 3, 3))
    for I, (i, j) in enumerate(_PAIRS):
        for J, (k, l) in enumerate(_PAIRS):
            v = M[I, J] / (_W[I] * _W[J])
            for a, b in {(i, j), (j, i)}:
                for c, d in {(k, l), (l, k)}:
                    T[a, b, c, d] = v
    return T


def to_mandel(T):
    return np.array([[T[i, j, k, l] * _W[I] * _W[J] for J, (k, l) in enumerate(_PAIRS)]
                     for I, (i, j) in enumerate(_PAIRS)])


def mura_quadrature(a1, a2, a3, nu):
    """Eshelby's tensor of an ellipsoid from Mura (1987) §11 (S in the I-integrals) with the I-integrals by quadrature,
    I_i = 2π a1a2a3 ∫ ds/((a_i²+s)Δ), I_ij = 2π a1a2a3 ∫ ds/((a_i²+s)(a_j²+s)Δ), Δ = √Π(a_k²+s).
    Independent of the closed forms and of the series; returns a 3×3×3×3 tensor."""
    ax = np.array([a1, a2, a3], dtype=float)
    pre = 2 * np.pi * ax.prod()
    delta = lambda s: np.sqrt(np.prod(ax**2 + s))  # noqa: E731
    Ii = [pre * quad(lambda s, i=i: 1 / ((ax[i]**2 + s) * delta(s)), 0, np.inf, epsabs=0, epsrel=1e-13,
                     limit=400)[0] for i in range(3)]
    Iij = np.array([[pre * quad(lambda s, i=i, j=j: 1 / ((ax[i]**2 + s) * (ax[j]**2 + s) * delta(s)), 0, np.inf,
                                epsabs=0, epsrel=1e-13, limit=400)[0] for j in range(3)] for i in range(3)])
    k8, k16 = 1 / (8 * np.pi * (1 - nu)), 1 / (16 * np.pi * (1 - nu))
    S = np.zeros((3, 3, 3, 3))
    for i in range(3):
        S[i, i, i, i] = k8 * (3 * ax[i]**2 * Iij[i, i] + (1 - 2 * nu) * Ii[i])
        for j in range(3):
            if j != i:
                S[i, i, j, j] = k8 * (ax[j]**2 * Iij[i, j] - (1 - 2 * nu) * Ii[i])
                v = k16 * ((ax[i]**2 + ax[j]**2) * Iij[i, j] + (1 - 2 * nu) * (Ii[i] + Ii[j]))
                S[i, j, i, j] = S[i, j, j, i] = S[j, i, i, j] = S[j, i, j, i] = v
    return S, Ii


def test_sphere_is_eshelbys_closed_form():
    # Eshelby (1957), Mura 1987 §11: S_ijkl = (5ν−1)/(15(1−ν)) δ_ij δ_kl + (4−5ν)/(15(1−ν)) (δ_ik δ_jl + δ_il δ_jk)
    d = np.eye(3)
    for nu in NUS:
        ref = ((5 * nu - 1) / (15 * (1 - nu)) * np.einsum("ij,kl->ijkl", d, d)
               + (4 - 5 * nu) / (15 * (1 - nu)) * (np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d)))
        np.testing.assert_allclose(to_tensor(mt.eshelby_spheroid(1.0, nu)), ref, rtol=0, atol=1e-15)
    assert mt.shape_function(1.0) == pytest.approx(2 / 3, abs=1e-16)


@pytest.mark.parametrize("aspect", ASPECTS)
def test_components_match_muras_integrals_by_quadrature(aspect):
    # the closed forms (|α−1| ≥ 0.05) and the series (|α−1| < 0.05) against Mura's general-ellipsoid
    # formulas with numerically integrated I-integrals (axis x1 is the spheroid's axis)
    for nu in (0.0, 0.3, 0.5):
        ref, _ = mura_quadrature(aspect, 1.0, 1.0, nu)
        np.testing.assert_allclose(to_tensor(mt.eshelby_spheroid(aspect, nu)), ref, rtol=0, atol=1e-12)


def test_series_matches_closed_form_on_the_overlap():
    # the hard-coded Taylor coefficients against Tandon & Weng's closed form where both are accurate:
    # 0.05 ≤ |α − 1| ≤ 0.1 (closed-form round-off ~1e-16/D² ≲ 1e-13, series truncation ≲ 1e-15; measured max
    # difference 5e-14; at |α − 1| = 0.15 the 18-term truncation reaches 1e-12, at 0.01 the closed form's 3e-12)
    for a in np.r_[np.linspace(0.9, 0.95, 6), np.linspace(1.05, 1.1, 6)]:
        for nu in NUS:
            np.testing.assert_allclose(mt._series(a, nu), mt._closed_form(a, nu), rtol=0, atol=2e-13)
        np.testing.assert_allclose(a * np.polynomial.polynomial.polyval(a * a - 1, mt._G_SERIES),
                                   mt._g_closed(a), rtol=0, atol=1e-14)


def test_removable_singularity_at_aspect_one_is_continuous_with_linear_slope():
    # S(1 ± δ) = S(1) ± δ S'(1) + O(δ²), S'(1) = 2 (p1 + ν q1)/(1 − ν) (dD/dα = 2 at α = 1), e.g.
    # S1111'(1) = 2(−16/105 + 2ν/15)/(1 − ν); the switch to the closed form at |α−1| = 0.05 is continuous too
    for nu in NUS:
        S1 = np.array(mt.eshelby_components(1.0, nu))
        slope = np.array([2 * (mt._SERIES[n][0][1] + nu * mt._SERIES[n][1][1]) / (1 - nu) for n in mt._NAMES])
        assert slope[0] == pytest.approx(2 * (-16 / 105 + 2 * nu / 15) / (1 - nu), rel=1e-14)
        for delta in (1e-6, 1e-5, 1e-4, 1e-3):
            for sgn in (1, -1):
                Sd = np.array(mt.eshelby_components(1.0 + sgn * delta, nu))
                np.testing.assert_allclose(Sd - S1, sgn * delta * slope, rtol=0, atol=2 * delta**2)
        assert np.max(np.abs(np.array(mt.eshelby_components(1 + 1e-12, nu)) - S1)) < 1e-11
        for edge in (0.95, 1.05):
            lo = np.array(mt.eshelby_components(edge - 1e-13, nu))
            hi = np.array(mt.eshelby_components(edge + 1e-13, nu))
            assert np.max(np.abs(hi - lo)) < 1e-12


@pytest.mark.parametrize("aspect", ASPECTS)
def test_shape_independent_identities(aspect):
    # from Mura (1987) §11 (I1+I2+I3 = 4π, 3a_i²I_ii + Σ_j a_j² I_ij = 3I_i, 3I_ii + Σ_j I_ij = 4π/a_i²):
    #   S_iijj = (1+ν)/(1−ν);  row sums S_iikk = (1+ν) I_i / (4π(1−ν));
    #   column sums S_kkii = ν/(1−ν) + (1−2ν)/(1+ν) S_iikk, = 1 at ν = ½ (S_kkij = δ_ij: an incompressible
    #   matrix transmits the eigenstrain's dilatation unchanged);  transverse isotropy: 2 S2323 = S2222 − S2233
    _, I = mura_quadrature(aspect, 1.0, 1.0, 0.3)
    for nu in NUS:
        N = mt.eshelby_spheroid(aspect, nu)[:3, :3]
        assert N.sum() == pytest.approx((1 + nu) / (1 - nu), abs=1e-13)
        rows, cols = N.sum(axis=1), N.sum(axis=0)
        np.testing.assert_allclose(rows, (1 + nu) * np.array(I) / (4 * np.pi * (1 - nu)), rtol=0, atol=1e-11)
        np.testing.assert_allclose(cols, nu / (1 - nu) + (1 - 2 * nu) / (1 + nu) * rows, rtol=0, atol=1e-13)
        if nu == 0.5:
            np.testing.assert_allclose(cols, 1.0, rtol=0, atol=1e-13)
        s = mt.eshelby_components(aspect, nu)
        assert 2 * s.S2323 == pytest.approx(s.S2222 - s.S2233, abs=1e-13)


def test_cylinder_and_penny_limits():
    # Mura (1987) §11, the elliptic cylinder with a2 = a3 and the penny-shaped crack:
    # α → ∞ (cylinder along x1): S1111 → 0, S2222 → (5−4ν)/(8(1−ν)),
    # S2233 → (4ν−1)/(8(1−ν)), S2211 → ν/(2(1−ν)), S1122 → 0, S1212 → 1/4, S2323 → (3−4ν)/(8(1−ν)); approach
    # O(ln α/α²).  α → 0 (penny normal to x1): S1111 → 1, S1122 → ν/(1−ν), S1212 → 1/2, the rest → 0; O(α).
    for nu in NUS:
        s = mt.eshelby_components(1e4, nu)
        cyl = (0.0, (5 - 4 * nu) / (8 * (1 - nu)), (4 * nu - 1) / (8 * (1 - nu)), nu / (2 * (1 - nu)), 0.0,
               (3 - 4 * nu) / (8 * (1 - nu)), 0.25)
        np.testing.assert_allclose(s, cyl, rtol=0, atol=1e-6)
        s = mt.eshelby_components(1e-7, nu)
        penny = (1.0, 0.0, 0.0, 0.0, nu / (1 - nu), 0.0, 0.5)
        np.testing.assert_allclose(s, penny, rtol=0, atol=1e-6)


@pytest.mark.parametrize("nu", [-0.2, 0.0, 0.3, 0.45, 0.499])
def test_rigid_spheres_equal_hashins_eqs_6_7_bulk_and_shear(nu):
    # for the sphere S = α_s J + β_s K, so the rigid MT limit gives K* = K_m(1 + c/((1−c)α_s)),
    # G* = G_m(1 + c/((1−c)β_s)) with α_s = (1+ν)/(3(1−ν)), β_s = 2(4−5ν)/(15(1−ν)): identically Eqs. (6)-(7)
    c = np.array([0.0, 0.05, 0.1, 0.15, 0.3, 0.6])
    C = mt.mori_tanaka_rigid(c, 1.0, G, nu)
    h = hashin_rigid(c, G, nu)
    K = (C[:, 0, 0] + 2 * C[:, 0, 1]) / 3
    np.testing.assert_allclose(K, h.K, rtol=1e-12)
    for Gi in (C[:, 3, 3] / 2, C[:, 5, 5] / 2, (C[:, 0, 0] - C[:, 0, 1]) / 2):   # isotropic: all shear moduli equal
        np.testing.assert_allclose(Gi, h.G, rtol=1e-12)
    for k in range(len(c)):
        t = mt.transverse_constants(C[k])
        np.testing.assert_allclose([t.E1, t.E3], h.E[k], rtol=1e-12)
        np.testing.assert_allclose([t.nu12, t.nu31, t.nu32], h.nu[k], rtol=1e-11)


@pytest.mark.parametrize("aspect", [0.1, 0.5, 1.0, 1.02, 2.0, 5.0])
def test_rigid_limit_equals_a_very_stiff_inclusion(aspect):
    # general MT (Benveniste 1987) with C_i = 1e8 C_m, and with an isotropic C_i = 1e8 G_m of another ν, against
    # C_m + c/(1−c) C_m S⁻¹: the relative difference is O(1e-8)
    S = mt.eshelby_spheroid(aspect, NU)
    C_m = mt.isotropic_stiffness(G, NU)
    c = np.array([0.02, 0.15, 0.4])
    rigid = mt.mori_tanaka_rigid(c, aspect, G, NU)
    for C_i in (1e8 * C_m, mt.isotropic_stiffness(1e8 * G, 0.1)):
        stiff = mt.mori_tanaka(c, C_m, C_i, S)
        assert np.max(np.abs(stiff - rigid)) / np.max(np.abs(rigid)) < 1e-6


def test_general_mori_tanaka_reduces_to_matrix_and_inclusion():
    # C_i = C_m gives C_m for every c; c → 1 gives C_i (Benveniste's MT interpolates the phases)
    S = mt.eshelby_spheroid(2.0, NU)
    C_m = mt.isotropic_stiffness(G, NU)
    C_i = mt.isotropic_stiffness(3 * G, 0.2)
    np.testing.assert_allclose(mt.mori_tanaka(0.3, C_m, C_m, S), C_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mt.mori_tanaka(1 - 1e-12, C_m, C_i, S), C_i, rtol=0, atol=1e-9)


def _rotation_about_x1(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("aspect", [0.3, 1.0, 4.0])
def test_rigid_estimate_is_symmetric_and_transversely_isotropic(aspect):
    c = 0.2
    C = mt.mori_tanaka_rigid(c, aspect, G, NU)
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-13 * np.abs(C).max())
    assert np.all(np.linalg.eigvalsh(C) > 0)
    # TI about x1 (Mandel): C22 = C33, C12 = C13, C55 = C66, C44 = C22 − C23, no normal–shear coupling
    assert C[1, 1] == pytest.approx(C[2, 2], rel=1e-13)
    assert C[0, 1] == pytest.approx(C[0, 2], rel=1e-13)
    assert C[4, 4] == pytest.approx(C[5, 5], rel=1e-13)
    assert C[3, 3] == pytest.approx(C[1, 1] - C[1, 2], rel=1e-12)
    np.testing.assert_allclose(C[:3, 3:], 0.0, atol=1e-14 * np.abs(C).max())
    # invariance under any rotation about x1
    T = to_tensor(C)
    R = _rotation_about_x1(0.7)
    TR = np.einsum("ai,bj,ck,dl,ijkl->abcd", R, R, R, R, T)
    np.testing.assert_allclose(to_mandel(TR), C, rtol=0, atol=1e-12 * np.abs(C).max())


@pytest.mark.parametrize("aspect", [0.3, 1.0, 4.0])
def test_dilute_slope_at_zero_fraction(aspect):
    # C*(c) = C_m + c C_m S⁻¹ + O(c²): the dilute (non-interacting) rigid-inclusion estimate
    C_m = mt.isotropic_stiffness(G, NU)
    np.testing.assert_allclose(mt.mori_tanaka_rigid(0.0, aspect, G, NU), C_m, rtol=0, atol=1e-14)
    dilute = C_m @ np.linalg.inv(mt.eshelby_spheroid(aspect, NU))
    c = 1e-7
    np.testing.assert_allclose((mt.mori_tanaka_rigid(c, aspect, G, NU) - C_m) / c, dilute, rtol=0,
                               atol=1e-6 * np.abs(dilute).max())


def test_engineering_constants_and_uniaxial_modulus():
    C_m = mt.isotropic_stiffness(G, NU)
    for axis in range(3):                       # the matrix: E = 2G(1+ν) along every axis, in Mandel and Voigt
        assert mt.uniaxial_modulus(C_m, axis) == pytest.approx(2 * G * (1 + NU), rel=1e-14)
        assert mt.uniaxial_modulus(mt.mandel_to_voigt(C_m), axis) == pytest.approx(2 * G * (1 + NU), rel=1e-14)
    V = mt.mandel_to_voigt(C_m)
    assert V[3, 3] == pytest.approx(G, rel=1e-15) and V[0, 1] == pytest.approx(2 * G * NU / (1 - 2 * NU))
    C = mt.mori_tanaka_rigid(0.15, 3.0, G, NU)
    t = mt.transverse_constants(C)
    assert t.E1 == pytest.approx(mt.uniaxial_modulus(C, 0), rel=1e-14)
    assert t.E3 == pytest.approx(mt.uniaxial_modulus(C, 2), rel=1e-14)
    assert t.E3 == pytest.approx(mt.uniaxial_modulus(C, 1), rel=1e-13)
    assert t.nu12 == pytest.approx(mt.poisson_ratio(C, 0, 1), rel=1e-14)
    assert t.nu32 == pytest.approx(mt.poisson_ratio(C, 2, 1), rel=1e-14)
    assert t.nu31 == pytest.approx(mt.poisson_ratio(C, 2, 0), rel=1e-14)
    assert t.nu31 / t.E3 == pytest.approx(t.nu12 / t.E1, rel=1e-12)            # reciprocity s13 = s31
    assert t.G23 == pytest.approx(t.E3 / (2 * (1 + t.nu32)), rel=1e-12)        # isotropic plane
    # rigid needles stiffen more along their axis than across, both above the matrix and Hashin's spheres
    Eh = hashin_rigid(0.15, G, NU).E
    assert t.E1 > Eh > 2 * G * (1 + NU) and t.E3 > 2 * G * (1 + NU)


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match="aspect"):
        mt.eshelby_spheroid(0.0, NU)
    with pytest.raises(ValueError, match="aspect"):
        mt.eshelby_spheroid(np.inf, NU)
    with pytest.raises(ValueError, match="nu"):
        mt.eshelby_spheroid(2.0, 0.51)
    with pytest.raises(ValueError, match="c must lie"):
        mt.mori_tanaka_rigid(1.0, 2.0, G, NU)
    with pytest.raises(ValueError, match="nu"):
        mt.mori_tanaka_rigid(0.1, 2.0, G, 0.5)
    with pytest.raises(ValueError, match="G"):
        mt.mori_tanaka_rigid(0.1, 2.0, -G, NU)
