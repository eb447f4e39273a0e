"""Total-Lagrangian assembly: slow reference, finite differences, patch test, extension point."""

import numpy as np
import pytest
import scipy.sparse as sp

from netfem.fem import hex8
from netfem.fem.assembly import ConstraintLinearization, MechanicalProblem
from netfem.fem.boundary import Prescribed, affine_bcs, paper_bcs
from netfem.fem.materials import Hooke, NeoHookean, Section
from netfem.fem.solver import NewtonOptions, solve_path
from netfem.mesh.box import box_mesh

G, NU = 4.2, 0.3


def reference_assembly(nodes, hexes, elements, material, u):
    """Obviously-correct dense assembly over all dofs: f = Σ Bᵀ P w, K = Σ Bᵀ A B w."""
    n = 3 * len(nodes)
    f = np.zeros(n)
    K = np.zeros((n, n))
    dndx, wdet = hex8.reference_gradients(nodes, hexes)
    for e in elements:
        dofs = (3 * hexes[e][:, None] + np.arange(3)).ravel()
        for g in range(8):
            dN = dndx[e, g]                                    # (8, 3)
            F = np.eye(3) + u[hexes[e]].T @ dN
            r = material.evaluate(F[None])
            # B[iJ, a k] = δ_ik ∂N_a/∂X_J, the derivative of F_iJ w.r.t. u_ak
            B = np.einsum("ik,aJ->iJak", np.eye(3), dN).reshape(9, 24)
            f[dofs] += wdet[e, g] * B.T @ r.P[0].reshape(9)
            K[np.ix_(dofs, dofs)] += wdet[e, g] * B.T @ r.dPdF[0].reshape(9, 9) @ B
    return f, K


def random_state(mesh, seed, scale=0.05):
    return np.random.default_rng(seed).uniform(-scale, scale, (mesh.n_nodes, 3))


@pytest.mark.parametrize("material", [NeoHookean(G, NU), Hooke(G, NU)], ids=["neohookean", "hooke"])
def test_assembly_matches_dense_reference(material):
    m = box_mesh((2, 2, 2), distortion=0.25, seed=1, cell_radius=0.5)
    matrix = np.nonzero(m.element_region == 0)[0]
    bcs = paper_bcs(m, rigid_cell=True)
    prob = MechanicalProblem(m.nodes, m.hexes, [Section(material, matrix)], bcs)
    u = random_state(m, 2)
    load = 0.07
    u.reshape(-1)[bcs.dofs] = load * bcs.unit_values
    x = u.reshape(-1)[prob.free_dofs]
    lin = prob.linearize(x, load)
    f_ref, K_ref = reference_assembly(m.nodes, m.hexes, matrix, material, u)
    np.testing.assert_allclose(lin.f_int, f_ref, rtol=1e-12, atol=1e-13)
    fd = prob.free_dofs
    np.testing.assert_allclose(lin.matrix.toarray(), K_ref[np.ix_(fd, fd)], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(lin.residual, lin.f_int[fd])  # no external loads: r = f_int on free dofs


def test_assembled_tangent_is_the_derivative_of_the_internal_force():
    # central differences of the reduced residual r(x) = f_int,free(x) on a distorted mesh
    m = box_mesh((2, 2, 2), distortion=0.25, seed=3)
    prob = MechanicalProblem(m.nodes, m.hexes, [Section(NeoHookean(G, NU), np.arange(m.n_elements))],
                             paper_bcs(m, rigid_cell=False))
    rng = np.random.default_rng(4)
    x = rng.uniform(-0.05, 0.05, prob.n_unknowns)
    load = 0.08
    K = prob.linearize(x, load).matrix.toarray()
    h = 1e-6
    fd = np.empty_like(K)
    for j in range(prob.n_unknowns):
        e = np.zeros_like(x); e[j] = h
        fd[:, j] = (prob.linearize(x + e, load, tangent=False).residual
                    - prob.linearize(x - e, load, tangent=False).residual) / (2 * h)
    np.testing.assert_allclose(K, fd, atol=1e-7 * np.abs(K).max())
    np.testing.assert_allclose(K, K.T, atol=1e-12 * np.abs(K).max())  # hyperelastic: symmetric


F_PATCH = np.array([[1.08, 0.12, -0.04], [0.05, 0.93, 0.09], [-0.03, 0.06, 1.04]])


@pytest.mark.parametrize("material", [NeoHookean(G, NU), Hooke(G, NU)], ids=["neohookean", "hooke"])
def test_patch_test_homogeneous_deformation_is_reproduced_exactly(material):
    # Patch test: u = (F̄ - I) X imposed on every boundary node of a distorted mesh;
    # the exact solution is the homogeneous one, which trilinear elements contain,
    # so every Gauss point's F must equal F̄ and the stress must be uniform.
    m = box_mesh((3, 3, 3), distortion=0.25, seed=5)
    prob = MechanicalProblem(m.nodes, m.hexes, [Section(material, np.arange(m.n_elements))],
                             affine_bcs(m, F_PATCH))
    assert prob.n_free == 3 * 8  # the 2×2×2 interior nodes are free
    solve_path(prob, np.linspace(0.0, 1.0, 3), options=NewtonOptions(rtol=1e-12))
    F = prob.last_F
    np.testing.assert_allclose(F, np.broadcast_to(F_PATCH, F.shape), atol=1e-12)
    s = prob.gauss_cauchy().reshape(-1, 3, 3)
    expected = material.evaluate(F_PATCH[None]).sigma[0]
    np.testing.assert_allclose(s, np.broadcast_to(expected, s.shape), atol=1e-11 * np.abs(expected).max())


def test_superposed_rigid_rotation_rotates_the_stress():
    # objectivity at the structural level: boundary motion Q·U instead of U gives σ → Q σ Qᵀ
    th = 0.6
    Q = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1.0]])
    U = np.array([[1.06, 0.02, 0.0], [0.02, 0.97, 0.01], [0.0, 0.01, 0.98]])
    m = box_mesh((2, 2, 2), distortion=0.2, seed=6)
    out = []
    for Fb in (U, Q @ U):
        prob = MechanicalProblem(m.nodes, m.hexes, [Section(NeoHookean(G, NU), np.arange(m.n_elements))],
                                 affine_bcs(m, Fb))
        solve_path(prob, np.linspace(0.0, 1.0, 5))
        out.append(prob.gauss_cauchy())
    np.testing.assert_allclose(out[1], Q @ out[0] @ Q.T, atol=1e-11)


def test_rigid_cell_elements_carry_no_material_and_loose_nodes_are_refused():
    m = box_mesh((4, 4, 4), cell_radius=0.45)
    assert (m.element_region == 1).sum() == 4  # the corner element and its three face neighbours
    matrix = np.nonzero(m.element_region == 0)[0]
    prob = MechanicalProblem(m.nodes, m.hexes, [Section(Hooke(G, NU), matrix)], paper_bcs(m, rigid_cell=True))
    assert np.isnan(prob.gauss_cauchy()[m.element_region == 1]).all()
    cell_dofs = (3 * m.cell_nodes[:, None] + np.arange(3)).ravel()
    assert np.all(prob.free_index[cell_dofs] == -1)
    with pytest.raises(ValueError, match="belongs to no element with a material"):
        MechanicalProblem(m.nodes, m.hexes, [Section(Hooke(G, NU), matrix)], paper_bcs(m, rigid_cell=False))


def test_conflicting_dirichlet_values_are_refused():
    with pytest.raises(ValueError, match="prescribed twice"):
        Prescribed.combine([(np.array([3]), 0.0), (np.array([3]), 1.0)], 12)


class FaceMultipliers:
    """Test-only global constraint: u1 = load·L1 on the x1 face enforced by Lagrange multipliers
    (one per face node) instead of elimination — a saddle-point system through the extension point."""

    def __init__(self, mesh, nodes):
        self.dofs = 3 * np.asarray(nodes) + 0
        self.n_unknowns = len(self.dofs)
        self.n = 3 * mesh.n_nodes
        self.load = 0.0

    def linearize(self, kin, q, tangent):
        m = self.n_unknowns
        C = sp.csr_matrix((np.ones(m), (np.arange(m), self.dofs)), shape=(m, self.n))
        u = kin.u.reshape(-1)
        force = C.T @ q
        g = u[self.dofs] - self.load
        return ConstraintLinearization(force=force, residual=g, residual_scale=1.0,
                                       K_uu=None, K_uq=C.T, K_qu=C, K_qq=sp.csr_matrix((m, m)))

    def accept(self):
        pass

    def reject(self):
        pass


def test_extension_point_multipliers_reproduce_elimination():
    # The same problem with the x1 condition eliminated and with Lagrange multipliers
    # (bordered saddle-point Newton system) must give the same displacements, and the
    # multipliers must equal minus the reaction forces.
    m = box_mesh((2, 2, 2), distortion=0.2, seed=7)
    mat = NeoHookean(G, NU)
    full = MechanicalProblem(m.nodes, m.hexes, [Section(mat, np.arange(m.n_elements))], paper_bcs(m, False))
    fn = m.face_nodes
    sym = Prescribed.combine([(3 * fn["x0"], 0.0), (3 * fn["y0"] + 1, 0.0), (3 * fn["z0"] + 2, 0.0)], 3 * m.n_nodes)
    con = FaceMultipliers(m, fn["x1"])
    mult = MechanicalProblem(m.nodes, m.hexes, [Section(mat, np.arange(m.n_elements))], sym, constraints=[con])
    assert mult.n_unknowns == mult.n_free + len(fn["x1"])
    xs = {}

    def grab(prob):
        return lambda k, x, rec: xs.setdefault(id(prob), []).append(x.copy())

    for load in (0.05, 0.1):  # the multiplier problem carries its load in the constraint
        con.load = load
        solve_path(mult, [load], x0=xs[id(mult)][-1] if id(mult) in xs else None, on_step=grab(mult))
    x_mult = xs[id(mult)][-1]
    u_mult = mult.displacement(x_mult, 0.0)
    solve_path(full, [0.0, 0.05, 0.1], on_step=grab(full))
    u_full = full.displacement(xs[id(full)][-1], 0.1)
    np.testing.assert_allclose(u_mult, u_full, atol=1e-11)
    reaction = full.last_f_int[3 * fn["x1"]]
    np.testing.assert_allclose(x_mult[mult.n_free:], -reaction, atol=1e-10 * np.abs(reaction).max())


class DeadLoad:
    """Test-only 0-unknown constraint: a constant nodal force (as the Eq. 5 correction body force would be)."""

    n_unknowns = 0

    def __init__(self, force):
        self.force = force

    def linearize(self, kin, q, tangent):
        return ConstraintLinearization(force=-self.force, residual=np.zeros(0), residual_scale=1.0)

    def accept(self):
        pass

    def reject(self):
        pass


def test_zero_unknown_constraint_adds_a_dead_load():
    # Hooke, everything fixed except node forces: K_ff u_f = f_ext on the free dofs (linear theory)
    m = box_mesh((2, 2, 2), distortion=0.1, seed=8)
    bcs = paper_bcs(m, False)
    f_ext = np.zeros(3 * m.n_nodes)
    f_ext[3 * m.face_nodes["y1"] + 1] = 0.01  # pull the y1 face
    plain = MechanicalProblem(m.nodes, m.hexes, [Section(Hooke(G, NU), np.arange(m.n_elements))], bcs)
    loaded = MechanicalProblem(m.nodes, m.hexes, [Section(Hooke(G, NU), np.arange(m.n_elements))], bcs,
                               constraints=[DeadLoad(f_ext)])
    assert loaded.n_unknowns == plain.n_unknowns
    xs = []
    solve_path(loaded, [0.0], on_step=lambda k, x, rec: xs.append(x))
    K = plain.linearize(np.zeros(plain.n_unknowns), 0.0).matrix.toarray()
    np.testing.assert_allclose(xs[0], np.linalg.solve(K, f_ext[plain.free_dofs]), rtol=1e-10, atol=1e-14)
