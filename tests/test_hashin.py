"""Hashin's rigid-inclusion moduli (Eqs. 6-7) against limits and independent formulas."""

import numpy as np
import pytest

from netfem.theory import hashin_rigid
from netfem.theory.hashin import bulk_modulus

G, NU = 4.2, 0.3


def test_no_inclusions_give_the_matrix_moduli():
    h = hashin_rigid(0.0, G, NU)
    assert h.G == pytest.approx(G, rel=1e-15)
    assert h.K == pytest.approx(2 * G * (1 + NU) / (3 * (1 - 2 * NU)), rel=1e-15)
    assert h.E == pytest.approx(2 * G * (1 + NU), rel=1e-14)   # E = 2G(1+ν)
    assert h.nu == pytest.approx(NU, rel=1e-14)


def test_bulk_modulus_is_hashins_composite_sphere_result_for_stiff_spheres():
    # Hashin's composite-sphere assemblage (exact for K*):
    #   K* = K_m + c (K_p - K_m) / (1 + (1 - c)(K_p - K_m) / (K_m + 4 G_m / 3)),
    # which tends to Eq. (6) as K_p → ∞.
    c = np.array([0.05, 0.10, 0.15, 0.4])
    Km = bulk_modulus(G, NU)
    Kp = 1e12 * Km
    K_csa = Km + c * (Kp - Km) / (1 + (1 - c) * (Kp - Km) / (Km + 4 * G / 3))
    np.testing.assert_allclose(hashin_rigid(c, G, NU).K, K_csa, rtol=1e-10)


def test_dilute_shear_modulus_is_einsteins_for_an_incompressible_matrix():
    # Einstein (1906): rigid spheres in an incompressible matrix, G*/G = 1 + (5/2) c + O(c²).
    nu = 0.5 - 1e-9
    c = 1e-6
    slope = (hashin_rigid(c, G, nu).G / G - 1) / c
    assert slope == pytest.approx(2.5, rel=1e-5)


def test_rigid_inclusions_stiffen_and_lower_poissons_ratio():
    # known paper values at ν_m = 0.3: E* rises with c, ν* falls (rigid cells resist contraction)
    h = hashin_rigid(np.array([0.0, 0.05, 0.10, 0.15]), G, NU)
    assert np.all(np.diff(h.E) > 0) and np.all(np.diff(h.nu) < 0)
    # conversion consistency: E = 2G(1+ν) = 3K(1-2ν) for the isotropic composite
    np.testing.assert_allclose(h.E, 2 * h.G * (1 + h.nu), rtol=1e-14)
    np.testing.assert_allclose(h.E, 3 * h.K * (1 - 2 * h.nu), rtol=1e-13)


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match="c must lie"):
        hashin_rigid(1.0, G, NU)
    with pytest.raises(ValueError, match="nu_m"):
        hashin_rigid(0.1, G, 0.5)
    with pytest.raises(ValueError, match="G_m"):
        hashin_rigid(0.1, -1.0, NU)
