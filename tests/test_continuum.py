"""Continuum verification: uniaxial Neo-Hookean (Eq. 9), linear 0 % (Eq. 8), rigid cell."""

import numpy as np
import pytest
from scipy.optimize import brentq

from netfem.mesh.box import box_mesh
from netfem.theory import uniaxial as continuum
from netfem.study.cases import CaseSpec
from netfem.study.run import run_case

G, NU = 4.2, 0.3
BASE = dict(final_stretch=1.10, n_steps=20, G_m_kPa=G, nu_m=NU, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, fiber_volume_fraction=0.04)


def spec(name, matrix, cell="none", mesh=None, **kw):
    return CaseSpec(name=name, matrix=matrix, cell=cell, mesh=mesh, **{**BASE, **kw})


def neohookean_uniaxial_reference(lam1):
    """Eq. (9) with F = diag(λ1, μ, μ) and σ22 = 0, derived here independently:
    σ22 J = G(μ² - 1) + λ ln(λ1 μ²) = 0 (λ = 2Gν/(1-2ν)); the left side increases
    with μ, is negative as μ → 0 and equals λ ln λ1 ≥ 0 at μ = 1, so bracket (0, 1]."""
    lam = 2 * G * NU / (1 - 2 * NU)
    mus, sig = [], []
    for l1 in lam1:
        if l1 == 1.0:
            mu = 1.0
        else:
            mu = brentq(lambda m: G * (m * m - 1) + lam * np.log(l1 * m * m), 1e-3, 1.0, xtol=1e-16, rtol=1e-15)
        J = l1 * mu * mu
        sig.append(G / J * (l1 ** 2 - 1) + lam / J * np.log(J))  # σ11 of Eq. (9) as written
        mus.append(mu)
    return np.array(sig), np.array(mus)


def test_neohookean_uniaxial_fe_curve_equals_the_closed_form():
    # The paper's BCs on a box with planar faces admit the homogeneous uniaxial-stress state,
    # which hex8 elements contain exactly, so the FE curve must equal the 1-D solution
    # on a distorted mesh too.
    mesh = box_mesh((3, 3, 3), distortion=0.2, seed=21, name="box3")
    ds = run_case(spec("nh_box", "neohookean", mesh="box3"), seed=1, mesh=mesh)
    sig, mu = neohookean_uniaxial_reference(ds.applied_stretch.values)
    np.testing.assert_allclose(ds.composite_stress_11.values, sig, rtol=1e-9, atol=1e-12)
    strain = ds.engineering_strain.values[1:]
    for var in ("poisson_ratio_12", "poisson_ratio_13", "composite_poisson_ratio"):
        np.testing.assert_allclose(ds[var].values[1:], -(mu[1:] - 1) / strain, rtol=1e-8)
    # and the constitutive-law 0 % case (scalar Newton in netfem.theory.uniaxial) too
    d0 = run_case(spec("nh_00", "neohookean"), seed=1)
    np.testing.assert_allclose(d0.composite_stress_11.values, sig, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(continuum.uniaxial_neohookean(d0.applied_stretch.values, G, NU)["lateral_stretch"],
                               mu, rtol=1e-14)
    assert "displacement" not in d0 and "element" not in d0.dims  # documented: no mesh, no fields


def test_linear_zero_percent_gives_the_matrix_moduli():
    # Hooke (Eq. 8) under uniaxial stress: E* = 2G(1+ν), ν* = ν, exactly linear.
    mesh = box_mesh((2, 3, 2), distortion=0.2, seed=22, name="box2")
    ds = run_case(spec("lin_box", "linear", mesh="box2"), seed=1, mesh=mesh)
    E = 2 * G * (1 + NU)
    assert float(ds.E_secant_kPa) == pytest.approx(E, rel=1e-10)
    assert float(ds.E_tangent_kPa) == pytest.approx(E, rel=1e-9)
    np.testing.assert_allclose(ds.composite_poisson_ratio.values[1:], NU, rtol=1e-10)
    np.testing.assert_allclose(ds.composite_stress_11.values, E * ds.engineering_strain.values, rtol=1e-10, atol=1e-14)
    assert set(ds.newton_iterations.values[1:]) == {1}  # one linear solve per step
    d0 = run_case(spec("lin_00", "linear"), seed=1)
    assert float(d0.E_secant_kPa) == pytest.approx(E, rel=1e-14)
    np.testing.assert_allclose(d0.composite_poisson_ratio.values[1:], NU, rtol=1e-14)


def test_rigid_cell_stiffens_holds_cell_still_and_lowers_poissons_ratio():
    # A rigid inclusion must raise the composite modulus above E_m and lower ν* below ν_m
    # (elasticity; Hashin's trend), its nodes never move, its elements have no stress.
    mesh = box_mesh((4, 4, 4), distortion=0.1, seed=23, cell_radius=0.5, name="boxcell")
    for matrix in ("linear", "neohookean"):
        ds = run_case(spec(f"rigid_{matrix}", matrix, cell="rigid", mesh="boxcell", n_steps=4), seed=1, mesh=mesh)
        assert float(ds.E_secant_kPa) > 2 * G * (1 + NU) * 1.02
        assert ds.composite_poisson_ratio.values[-1] < NU - 0.005
        assert np.all(ds.displacement.values[:, mesh.cell_nodes, :] == 0.0)
        cell = mesh.element_region == 1
        assert np.isnan(ds.gauss_stress.values[:, cell]).all()
        assert np.isfinite(ds.gauss_stress.values[:, ~cell]).all()
        assert 0.0 < float(ds.cell_volume_fraction) < 0.2


def test_meshed_cases_without_a_mesh_are_refused_clearly():
    with pytest.raises(ValueError, match="needs mesh 'cell05'"):
        run_case(spec("rigid_network_05", "network", cell="rigid", mesh="cell05"), seed=1)
    with pytest.raises(ValueError, match="needs mesh"):
        run_case(spec("rigid_linear_05", "linear", cell="rigid", mesh="cell05"), seed=1)
