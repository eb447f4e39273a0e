"""The closed forms of the homogeneous box under each loading mode (netfem.theory.loading_modes), checked
against the project's material laws, which they do not use: at the returned deformation F = diag(λ1, λ2, λ3)
the Neo-Hookean material (Eq. 9, netfem.fem.materials.neohookean) and the Hooke material (Eq. 8) give the
returned stresses and zero traction on the free faces, to round-off; the uniaxial mode is the existing
uniaxial closed form (netfem.theory.uniaxial); at small strain the Neo-Hookean ratios tend to Hooke's, which
are the textbook ones (ν for plane strain's σ22/σ11, ν/(1 − ν) for confined compression's lateral stress
ratio, −2ν/(1 − ν) for the equibiaxial ε33/ε11)."""

import numpy as np
import pytest

from netfem.fem.materials.hooke import Hooke
from netfem.fem.materials.neohookean import NeoHookean
from netfem.theory.loading_modes import MODES, hooke_mode, mode_ratios, neohookean_mode
from netfem.theory.uniaxial import uniaxial_neohookean

G, NU = 4.2, 0.3      # kPa, the study's continuum


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("stretch", [0.8, 0.95, 1.05, 1.3])
def test_the_neohookean_mode_solution_is_an_equilibrium_of_the_material(mode, stretch):
    sol = neohookean_mode(mode, stretch, G, NU)
    sigma, _ = NeoHookean(G, NU).cauchy(np.diag(sol["stretches"])[None], tangent=False)
    np.testing.assert_allclose(np.diag(sigma[0]), sol["stress"], rtol=1e-13, atol=1e-14 * G)
    prescribed, held, free = MODES[mode]
    assert np.all(np.abs(sol["stress"][list(free)]) <= 1e-14 * G)
    assert np.all(sol["stretches"][list(held)] == 1.0) and np.all(sol["stretches"][list(prescribed)] == stretch)
    np.testing.assert_allclose(sigma[0] - np.diag(np.diag(sigma[0])), 0.0, atol=0)    # no shear: a homogeneous box


@pytest.mark.parametrize("mode", sorted(MODES))
def test_the_hooke_mode_solution_is_an_equilibrium_of_the_material(mode):
    e = 1e-3
    sol = hooke_mode(mode, 1.0 + e, G, NU)
    resp = Hooke(G, NU).evaluate((np.eye(3) + np.diag(sol["strain"]))[None], tangent=False)
    np.testing.assert_allclose(np.diag(resp.sigma[0]), sol["stress"], rtol=1e-12, atol=1e-15 * G)


def test_the_uniaxial_mode_is_the_uniaxial_closed_form():
    for stretch in (0.9, 1.1):
        ref = uniaxial_neohookean([stretch], G, NU)
        sol = neohookean_mode("uniaxial", stretch, G, NU)
        assert sol["stress"][0] == pytest.approx(float(ref["stress_11"][0]), rel=1e-13)
        assert sol["stretches"][1] == pytest.approx(float(ref["lateral_stretch"][0]), rel=1e-14)


@pytest.mark.parametrize("mode, key, expected", [
    ("uniaxial", "poisson_ratio", NU),
    ("equibiaxial", "strain_ratio_31", -2 * NU / (1 - NU)),
    ("plane_strain", "stress_ratio_21", NU),
    ("plane_strain", "strain_ratio_31", -NU / (1 - NU)),
    ("confined_compression", "lateral_stress_ratio", NU / (1 - NU)),
])
def test_the_ratios_are_the_linear_elastic_ones_and_the_neohookean_tends_to_them(mode, key, expected):
    e = 1e-6
    h = hooke_mode(mode, 1.0 + e, G, NU)
    assert mode_ratios(mode, h["strain"], h["stress"])[key] == pytest.approx(expected, rel=1e-12)
    nh = neohookean_mode(mode, 1.0 + e, G, NU)
    got = mode_ratios(mode, nh["stretches"] - 1.0, nh["stress"])[key]
    assert got == pytest.approx(expected, rel=1e-5)       # O(e) from the finite-strain terms


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="unknown loading mode 'biaxial'"):
        neohookean_mode("biaxial", 1.1, G, NU)
    with pytest.raises(ValueError, match="stretch must be"):
        neohookean_mode("uniaxial", 0.0, G, NU)
    with pytest.raises(ValueError, match="nu"):
        hooke_mode("uniaxial", 1.1, G, 0.5)
