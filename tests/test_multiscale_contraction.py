"""A contracting cell in the FE² network matrix (netfem.study.multiscale with the loadings of
netfem.fem.loading): a rigid cell pulled in by ε_c, and a network cell carrying an active stress T_a.

What is asserted holds whatever the networks: a rigid cell's V/V0 = (1 − ε_c)³ (every cell node moves by the
same similarity); the matrix resists the contraction (the traction on the cell is outward, > 0, and grows with
ε_c); an active network cell shrinks as T_a ramps up (V/V0 < 1, decreasing) and its recorded pressure is −T_a
(Eq. (10) with p prescribed); a run killed after a step and resumed from its checkpoint equals the uninterrupted
run bit for bit; the first guess of a rigid contraction is the linear-elastic infinite-medium field, exact at
the cell surface.
"""

import numpy as np
import pytest

from netfem.mesh.radial import large_box_mesh
from netfem.network import generate_pool
from netfem.study.cases import CaseSpec
from netfem.study.multiscale import first_guess_field, run_network

BASE = dict(name="c", matrix="network", mesh="far", final_stretch=None, n_steps=2, A_matrix_nN=340.0, A_cell_nN=340.0,
            B=2.5, fiber_radius_nm=100.0, fiber_volume_fraction=0.04)


@pytest.fixture(scope="module")
def mesh():
    return large_box_mesh("far", 1 / 15, 1.0, 2, 1, 3)


@pytest.fixture(scope="module")
def pool():
    return generate_pool(5, 3, seed_density=7.0)


def _rigid(eps=0.02, **kw):
    return CaseSpec(**{**BASE, "cell": "rigid", "loading": "cell_contraction", "contraction": eps, **kw})


def test_the_first_guess_of_a_rigid_contraction_is_the_infinite_medium_field(mesh):
    u = first_guess_field(_rigid(), mesh)
    r = np.linalg.norm(mesh.nodes, axis=1)
    a = float(np.linalg.norm(mesh.nodes[np.unique(mesh.cell_surface_quads)], axis=1).mean())
    outside = r > a * (1 + 1e-9)
    ur = np.einsum("ij,ij->i", u[outside], mesh.nodes[outside]) / r[outside]
    np.testing.assert_allclose(ur, -a**3 / r[outside] ** 2, rtol=1e-12)       # u_r = −a³/r² per unit ε_c
    cell = np.unique(mesh.hexes[mesh.element_region == 1])
    np.testing.assert_allclose(u[cell], -mesh.nodes[cell], rtol=0, atol=1e-15)   # the prescribed u = −X


def test_a_rigid_cell_contracting_in_the_network(mesh, pool):
    ds = run_network(_rigid(eps=0.02), 1, mesh, pool)
    eps = ds["applied_contraction"].values
    np.testing.assert_allclose(eps, [0.0, 0.01, 0.02], atol=1e-15)
    np.testing.assert_allclose(ds["cell_volume_ratio"].values, (1 - eps) ** 3, rtol=1e-12)
    traction = ds["cell_traction_kPa"].values
    assert traction[0] == pytest.approx(0.0, abs=1e-12) and 0 < traction[1] < traction[2], traction
    assert "composite_stress_11" not in ds and "E_secant_kPa" not in ds
    assert np.isfinite(ds["element_omega"].values[-1][mesh.element_region == 0]).all()
    assert ds["rve_snapshot_step"].values.tolist() == [1, 2]


def test_an_active_network_cell_shrinks_under_its_active_stress(mesh, pool):
    # 1 kPa: at 0.05 kPa with free outer faces the macroscopic Newton stalls at a relative residual ~1e-6, the
    # composite near F = I being almost floppy (sub-isostatic networks) and the load tiny against the RVE noise
    spec = CaseSpec(**{**BASE, "cell": "network", "loading": "active_cell", "active_stress_kPa": 1.0,
                       "outer": "free"})
    ds = run_network(spec, 1, mesh, pool)
    ratio = ds["cell_volume_ratio"].values
    assert ratio[0] == pytest.approx(1.0, abs=1e-12) and ratio[2] < ratio[1] < 1.0, ratio
    np.testing.assert_allclose(ds["cell_pressure"].values, -ds["applied_active_stress_kPa"].values, rtol=0, atol=0)
    np.testing.assert_allclose(ds["cell_traction_pressure"].values[-1], 1.0)


def test_a_killed_contraction_run_resumes_bit_identical(mesh, pool, tmp_path):
    full = run_network(_rigid(), 1, mesh, pool)
    checkpoint = tmp_path / "run.nc.checkpoint.npz"

    class Killed(Exception):
        pass

    def kill(k):
        if k == 1:
            raise Killed

    with pytest.raises(Killed):
        run_network(_rigid(), 1, mesh, pool, checkpoint=checkpoint, after_step=kill)
    resumed = run_network(_rigid(), 1, mesh, pool, checkpoint=checkpoint)
    for name in ("displacement", "gauss_stress", "element_omega", "cell_traction_kPa", "cell_volume_ratio"):
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)
