"""Named loadings (netfem.fem.loading) and the prescribed cell stress (Eq. 10 with p = -T_a)."""

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from scipy.optimize import brentq

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.boundary import paper_bcs
from netfem.fem.constraints import CellPressure, PrescribedCellStress
from netfem.fem.loading import ActiveCellStress, CellContraction, FaceStretch, linear_ramp
from netfem.fem.materials import Hooke, NeoHookean, Section
from netfem.mesh.box import box_mesh
from netfem.mesh.model import CELL, MATRIX
from netfem.mesh.radial import shell_mesh
from netfem.study.cases import CaseSpec
from netfem.theory.hashin import bulk_modulus

BASE = dict(final_stretch=1.10, n_steps=4, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, fiber_volume_fraction=0.04)


def test_face_stretch_is_the_paper_loading_bit_for_bit():
    # The runs take their loads and conditions from FaceStretch: the same bits as CaseSpec.stretches() - 1
    # and paper_bcs (the refactor must not move a number).
    spec = CaseSpec(name="c", matrix="linear", cell="rigid", mesh="m", **BASE)
    loading = FaceStretch(spec.final_stretch, spec.n_steps, rigid_cell=True)
    assert np.array_equal(loading.stretches(), spec.stretches())
    assert np.array_equal(loading.loads(), spec.stretches() - 1.0)
    mesh = box_mesh((3, 3, 3), distortion=0.1, seed=4, cell_radius=0.45)
    for rigid in (False, True):
        a, b = FaceStretch(1.1, 4, rigid_cell=rigid).prescribed(mesh), paper_bcs(mesh, rigid_cell=rigid)
        assert np.array_equal(a.dofs, b.dofs) and np.array_equal(a.unit_values, b.unit_values)
    assert FaceStretch(1.1, 4).constraints(mesh, small_strain=True) == []


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_cell_contraction_prescribes_minus_x_on_the_cell_and_the_outer_faces(outer):
    mesh = shell_mesh("s", 0.2, 1.0, 2, 1, 3)
    loading = CellContraction(0.1, 4, outer)
    np.testing.assert_allclose(loading.loads(), [0.0, 0.025, 0.05, 0.075, 0.1], rtol=1e-15, atol=0)  # equal steps
    bc = loading.prescribed(mesh)
    value = np.full(3 * mesh.n_nodes, np.nan)
    value[bc.dofs] = bc.unit_values
    value = value.reshape(-1, 3)
    cell = np.unique(mesh.hexes[mesh.element_region == CELL])
    np.testing.assert_array_equal(value[cell], -mesh.nodes[cell] + 0.0)    # u = -ε_c X (per unit ε_c)
    for axis, key in enumerate(("x0", "y0", "z0")):
        assert np.all(value[mesh.face_nodes[key], axis] == 0.0)              # symmetry planes
    outer_nodes = np.setdiff1d(np.concatenate([mesh.face_nodes[k] for k in ("x1", "y1", "z1")]), cell)
    if outer == "fixed":
        assert np.all(value[outer_nodes] == 0.0)
    else:  # traction free: only the symmetry component of an outer node on a symmetry plane is set
        sym = np.zeros((mesh.n_nodes, 3), dtype=bool)
        for axis, key in enumerate(("x0", "y0", "z0")):
            sym[mesh.face_nodes[key], axis] = True
        assert np.all(np.isnan(value[outer_nodes]) == ~sym[outer_nodes])
    assert loading.constraints(mesh, small_strain=True) == []


def homogeneous_problem(material, loading, mesh):
    sections = [Section(material, np.arange(mesh.n_elements), region="cell")]
    return MechanicalProblem(mesh.nodes, mesh.hexes, sections, loading.prescribed(mesh),
                             constraints=loading.constraints(mesh, small_strain=material.small_strain))


def test_active_stress_in_a_free_hookean_block_gives_the_homogeneous_contraction():
    # A whole (distorted) block is the cell, outer faces free: σ = 3K ε + T_a = 0, so u = ε X with
    # ε = -T_a/(3K) (a patch test: trilinear hexes represent it exactly). The linear system solved once
    # from u = 0 gives it to round-off. (Newton's relative residual has no scale at this state: every
    # nodal force, reactions included, vanishes, so the test solves the linear system itself.)
    mesh = box_mesh((2, 2, 2), distortion=0.15, seed=3, cell_radius=10.0)
    assert np.all(mesh.element_region == CELL)
    G, nu, T_a = 2.0, 0.25, 0.3
    loading = ActiveCellStress(T_a, 2, "free")
    problem = homogeneous_problem(Hooke(G, nu), loading, mesh)
    lin = problem.linearize(np.zeros(problem.n_unknowns), T_a, tangent=True)
    x = spla.spsolve(lin.matrix.tocsc(), -lin.residual)
    eps = -T_a / (3 * bulk_modulus(G, nu))
    np.testing.assert_allclose(problem.displacement(x, T_a), eps * mesh.nodes, atol=1e-14)


def test_active_stress_in_a_free_neohookean_block_balances_the_passive_cauchy_stress():
    # Finite strain: F = λ I with the Neo-Hookean Cauchy stress (μ/J)(λ² - 1) + (λ_L/J) ln J (FACTS,
    # homogeneous deformations) plus T_a equal to zero, J = λ³ (T_a = 1 kPa: λ = 0.90). The homogeneous
    # state u = (λ - 1) X is an equilibrium of the discrete problem: its free-dof residual is round-off
    # against the active nodal forces it balances; at λ ± 1e-3 it is not.
    mesh = box_mesh((2, 2, 2), distortion=0.15, seed=5, cell_radius=10.0)
    G, nu, T_a = 2.0, 0.25, 1.0
    mat = NeoHookean(G, nu)
    loading = ActiveCellStress(T_a, 4, "free")
    problem = homogeneous_problem(mat, loading, mesh)
    lam = brentq(lambda s: (G * (s * s - 1) + mat.lam * 3 * math.log(s)) / s**3 + T_a, 0.5, 1.0, xtol=1e-15)
    assert 0.85 < lam < 0.95
    scale = np.abs(T_a * CellPressure(mesh, mode="none").volume_derivatives((lam - 1) * mesh.nodes, False)[1]).max()
    for dl, small in ((0.0, True), (1e-3, False), (-1e-3, False)):
        lin = problem.linearize(((lam + dl - 1) * mesh.nodes).ravel()[problem.free_dofs], T_a, tangent=False)
        assert (np.abs(lin.residual).max() < 1e-12 * scale) == small, dl


def test_prescribed_cell_stress_is_the_cell_pressure_force_with_p_minus_t_a_and_its_tangent():
    mesh = box_mesh((2, 2, 2), distortion=0.1, seed=7, cell_radius=0.8)
    cell = np.nonzero(mesh.element_region == CELL)[0]
    rng = np.random.default_rng(1)
    u = 0.05 * rng.standard_normal((mesh.n_nodes, 3))
    from netfem.fem.assembly import Kinematics
    from netfem.fem import hex8

    dndx, wdet = hex8.reference_gradients(mesh.nodes, mesh.hexes)
    kin = Kinematics(u=u, F=None, dndx=dndx, wdet=wdet, hexes=mesh.hexes, load=0.7)
    stress = PrescribedCellStress(mesh, cell, small_strain=False)
    lin = stress.linearize(kin, np.zeros(0), tangent=True)
    # Eq. (10): σ = σ_passive - p I with p = -T_a gives the force -p ∂V/∂u = T_a ∂V/∂u
    _, dV, d2V = CellPressure(mesh, cell, mode="none").volume_derivatives(u)
    np.testing.assert_allclose(lin.force, 0.7 * dV, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(lin.K_uu.toarray(), 0.7 * d2V.toarray(), rtol=1e-13, atol=1e-15)
    # the tangent is the derivative of the force (central differences, error O(h²))
    h = 1e-6
    d = rng.standard_normal(u.shape)
    fp = stress.linearize(Kinematics(u + h * d, None, dndx, wdet, mesh.hexes, 0.7), np.zeros(0), False).force
    fm = stress.linearize(Kinematics(u - h * d, None, dndx, wdet, mesh.hexes, 0.7), np.zeros(0), False).force
    np.testing.assert_allclose((fp - fm) / (2 * h), lin.K_uu @ d.ravel(), rtol=1e-6, atol=1e-9)
    # small strain: the constant force T_a ∂V/∂u at u = 0, no tangent (linear in u and T_a)
    small = PrescribedCellStress(mesh, cell, small_strain=True).linearize(kin, np.zeros(0), tangent=True)
    dV0 = CellPressure(mesh, cell, mode="none").volume_derivatives(np.zeros_like(u), second=False)[1]
    np.testing.assert_allclose(small.force, 0.7 * dV0, rtol=1e-14)
    assert small.K_uu is None


def test_linear_ramp():
    np.testing.assert_array_equal(linear_ramp(2.0, 4), [0.0, 0.5, 1.0, 1.5, 2.0])


@pytest.mark.parametrize("make, word", [
    (lambda: CellContraction(1.0, 4), "contraction"),
    (lambda: CellContraction(-0.01, 4), "contraction"),
    (lambda: CellContraction(float("nan"), 4), "contraction"),
    (lambda: CellContraction(0.1, 0), "n_steps"),
    (lambda: CellContraction(0.1, 4, outer="clamped"), "outer"),
    (lambda: ActiveCellStress(-1.0, 4), "T_a"),
    (lambda: ActiveCellStress(float("nan"), 4), "T_a"),
    (lambda: ActiveCellStress(1.0, 4, outer="loose"), "outer"),
    (lambda: FaceStretch(float("inf"), 4), "final_stretch"),
])
def test_bad_loadings_are_refused(make, word):
    with pytest.raises(ValueError, match=word):
        make()


def test_a_contraction_without_a_cell_is_refused():
    mesh = box_mesh((2, 2, 2))
    assert not np.any(mesh.element_region == CELL) and np.all(mesh.element_region == MATRIX)
    with pytest.raises(ValueError, match="no cell elements"):
        CellContraction(0.1, 2).prescribed(mesh)
    with pytest.raises(ValueError, match="no cell elements"):
        ActiveCellStress(1.0, 2).constraints(mesh, small_strain=True)
