"""Cytoplasmic pressure (Eq. 10): volume derivatives, bordered tangent, incompressible/bulk/none cells.

The cell here is a continuum (soft Neo-Hookean, Eq. 9) region of a box or gmsh
mesh inside a Neo-Hookean matrix, so the tests do not depend on the RVE.
"""

import dataclasses

import numpy as np
import pytest

from netfem.fem import hex8
from netfem.fem.assembly import Kinematics, MechanicalProblem
from netfem.fem.boundary import paper_bcs
from netfem.fem.composite import CompositeProbe
from netfem.fem.constraints import CellPressure
from netfem.fem.materials import NeoHookean, Section
from netfem.fem.solver import NewtonOptions, solve_path
from netfem.mesh.box import HEX_FACES, box_mesh

G, NU = 4.2, 0.3          # matrix, paper §2.2.1
G_CELL = 0.42             # a 10× softer, compressible (ν = 0.3) continuum cell
LOADS = np.linspace(0.0, 0.1, 11)  # 10 % stretch in 1 % steps


# ----------------------------------------------------------------------------- slow references
def reference_volume_derivatives(nodes, hexes, cell, u):
    """Obviously-correct dense V, ∂V/∂u, ∂²V/∂u² from J, F⁻¹ (np.linalg) and the index formula

    ∂(J F⁻¹_Ji)/∂F_kL = J (F⁻¹_Ji F⁻¹_Lk - F⁻¹_Jk F⁻¹_Li)."""
    n = 3 * len(nodes)
    V, dV, H = 0.0, np.zeros(n), np.zeros((n, n))
    dndx, wdet = hex8.reference_gradients(nodes, hexes)
    for e in cell:
        dofs = (3 * hexes[e][:, None] + np.arange(3)).ravel()
        for g in range(8):
            dN = dndx[e, g]                                   # (8 a, 3 J)
            F = np.eye(3) + u[hexes[e]].T @ dN
            J, Fi = np.linalg.det(F), np.linalg.inv(F)
            w = wdet[e, g]
            V += J * w
            dV[dofs] += w * (J * np.einsum("Ji,aJ->ai", Fi, dN)).ravel()
            dcof = J * (np.einsum("Ji,Lk->iJkL", Fi, Fi) - np.einsum("Jk,Li->iJkL", Fi, Fi))
            H[np.ix_(dofs, dofs)] += w * np.einsum("aJ,iJkL,bL->aibk", dN, dcof, dN).reshape(24, 24)
    return V, dV, H


def surface_volume(x, hexes, cell):
    """V = (1/3) ∮ x·n dA over the boundary faces of the cell-element set (divergence theorem).

    x·(x_s × x_t) of a bilinear quad is of degree ≤ 2 in s and t: the 2×2 Gauss rule is exact."""
    faces = hexes[cell][:, HEX_FACES].reshape(-1, 4)   # outward right-hand order
    keys, counts = np.unique(np.sort(faces, axis=1), axis=0, return_counts=True)
    once = {tuple(k) for k in keys[counts == 1]}
    boundary = np.array([f for f in faces if tuple(np.sort(f)) in once])
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    total = 0.0
    for s, t in corners / np.sqrt(3.0):
        N = (1 + s * corners[:, 0]) * (1 + t * corners[:, 1]) / 4
        Ns = corners[:, 0] * (1 + t * corners[:, 1]) / 4
        Nt = corners[:, 1] * (1 + s * corners[:, 0]) / 4
        p = x[boundary]                                       # (q, 4, 3)
        X, Xs, Xt = (np.einsum("a,qai->qi", M, p) for M in (N, Ns, Nt))
        total += np.einsum("qi,qi->", X, np.cross(Xs, Xt))
    return total / 3.0


# ----------------------------------------------------------------------------- set-ups
def cell_mesh():
    """4×4×4 distorted box, a 7-element voxel cell at the origin."""
    return box_mesh((4, 4, 4), distortion=0.15, seed=3, cell_radius=0.55)


def cell_problem(m, mode, K=None, cell_G=G_CELL):
    cell = np.nonzero(m.element_region == 1)[0]
    matrix = np.nonzero(m.element_region == 0)[0]
    cp = CellPressure(m, cell, mode=mode, K_cell_kPa=K)
    sections = [Section(NeoHookean(cell_G, NU), cell, "cell")]
    if matrix.size:
        sections.insert(0, Section(NeoHookean(G, NU), matrix, "matrix"))
    prob = MechanicalProblem(m.nodes, m.hexes, sections, paper_bcs(m, rigid_cell=False),
                             constraints=[cp], label=f"cell_{mode}")
    return prob, cp


def run(prob, cp, loads=LOADS, options=None):
    """Solve the path; per step: u, x, f_int, V/V0 - 1, element volumes, pressure, record."""
    out = []

    def on_step(k, x, rec):
        u = prob.displacement(x, rec.load)
        out.append(dict(x=x.copy(), u=u, f_int=prob.last_f_int.copy(), dv=cp.volume_ratio(u) - 1.0,
                        ve=cp.element_volumes(u), p=cp.pressure(), rec=rec))

    solve_path(prob, loads, options=options, on_step=on_step)
    return out


def random_displacement(m, seed, scale=0.08):
    return np.random.default_rng(seed).uniform(-scale, scale, (m.n_nodes, 3))


# ----------------------------------------------------------------------------- volume and derivatives
def test_kernel_matches_slow_reference_and_divergence_theorem():
    # Numba kernel (polynomial cofactor form) vs the dense reference (inverse form of the brief);
    # V also vs the surface integral (1/3)∮ x·n dA, exact for trilinear hexes under 2×2×2 Gauss.
    m = box_mesh((4, 4, 4), distortion=0.25, seed=5, cell_radius=0.8)
    cell = np.nonzero(m.element_region == 1)[0]
    assert 8 <= cell.size < m.n_elements
    cp = CellPressure(m, cell)
    u = random_displacement(m, 6)
    V, dV, H = cp.volume_derivatives(u)
    V_ref, dV_ref, H_ref = reference_volume_derivatives(m.nodes, m.hexes, cell, u)
    assert V == pytest.approx(V_ref, rel=1e-13)
    np.testing.assert_allclose(dV, dV_ref, rtol=1e-12, atol=1e-14 * np.abs(dV_ref).max())
    np.testing.assert_allclose(H.toarray(), H_ref, rtol=1e-12, atol=1e-13 * np.abs(H_ref).max())
    assert V == pytest.approx(surface_volume(m.nodes + u, m.hexes, cell), rel=1e-13)
    assert cp.V0 == pytest.approx(surface_volume(m.nodes, m.hexes, cell), rel=1e-13)
    # V depends on the cell surface only: ∂V/∂u vanishes at nodes inside the cell
    # (nodes of cell elements only, off the symmetry planes)
    matrix_nodes = np.unique(m.hexes[m.element_region == 0])
    inside = np.setdiff1d(cp.cell_nodes, matrix_nodes)
    inside = inside[np.all(m.nodes[inside] > 1e-9, axis=1)]
    assert inside.size > 0
    assert np.abs(dV.reshape(-1, 3)[inside]).max() <= 1e-13 * np.abs(dV).max()
    assert np.abs(dV.reshape(-1, 3)[cp.cell_nodes]).max() > 0


def test_volume_derivatives_match_central_differences():
    m = box_mesh((3, 3, 3), distortion=0.25, seed=7, cell_radius=0.75)
    cp = CellPressure(m)
    u = random_displacement(m, 8).reshape(-1)
    V, dV, H = cp.volume_derivatives(u)
    h = 1e-6
    dofs = cp.cell_dofs
    fd_dV = np.empty(dofs.size)
    fd_H = np.empty((3 * m.n_nodes, dofs.size))
    for j, d in enumerate(dofs):
        up, um = u.copy(), u.copy()
        up[d] += h
        um[d] -= h
        fd_dV[j] = (cp.cell_volume(up) - cp.cell_volume(um)) / (2 * h)
        fd_H[:, j] = (cp.volume_derivatives(up, second=False)[1] - cp.volume_derivatives(um, second=False)[1]) / (2 * h)
    # V is cubic in u: central differences are exact up to h² × third derivative and round-off
    np.testing.assert_allclose(dV[dofs], fd_dV, rtol=0, atol=1e-9 * np.abs(dV).max())
    np.testing.assert_allclose(H.toarray()[:, dofs], fd_H, rtol=0, atol=1e-8 * np.abs(fd_H).max())
    assert np.abs(H.toarray()).max() > 0.1 * np.abs(fd_H).max()  # not trivially zero
    assert np.abs(np.delete(dV, dofs)).max() == 0.0  # dofs off the cell do not change V


@pytest.mark.parametrize("mode,K", [("incompressible", None), ("bulk", 3.0)])
def test_bordered_tangent_matches_finite_differences_of_the_full_residual(mode, K):
    # The (u, p) Newton matrix vs central differences of the full residual [r_u; h] at a
    # random state with p ≠ 0 (the geometric block -p ∂²V/∂u² and both borders are exercised).
    m = box_mesh((3, 3, 3), distortion=0.2, seed=9, cell_radius=0.75)
    prob, cp = cell_problem(m, mode, K)
    load = 0.06
    bcs = prob.prescribed
    u = random_displacement(m, 10, scale=0.04)
    u.reshape(-1)[bcs.dofs] = load * bcs.unit_values
    x = np.concatenate([u.reshape(-1)[prob.free_dofs], [0.8]])
    assert prob.n_unknowns == prob.n_free + 1
    lin = prob.linearize(x, load)
    K_ = lin.matrix.toarray()
    h = 1e-6
    fd = np.empty_like(K_)
    for j in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fd[:, j] = (prob.linearize(xp, load, tangent=False).residual
                    - prob.linearize(xm, load, tangent=False).residual) / (2 * h)
    np.testing.assert_allclose(K_, fd, rtol=0, atol=2e-7 * np.abs(fd).max())
    # hyperelastic materials + the symmetric constraint row: the bordered matrix is symmetric
    np.testing.assert_allclose(K_, K_.T, rtol=0, atol=1e-12 * np.abs(K_).max())
    assert K_[-1, -1] == (0.0 if mode == "incompressible" else -cp.V0 / K)


# ----------------------------------------------------------------------------- incompressible cell
@pytest.mark.parametrize("mesh", ["box", "gmsh"])
def test_incompressible_cell_keeps_its_total_volume_while_elements_change_volume(mesh):
    if mesh == "gmsh":
        from netfem.mesh import build_cell_mesh
        m, loads = build_cell_mesh("t", 0.1, 2, 1, 3), np.linspace(0.0, 0.1, 6)
    else:
        m, loads = cell_mesh(), LOADS
    prob, cp = cell_problem(m, "incompressible")
    steps = run(prob, cp, loads)
    assert len(steps) == len(loads)
    for s in steps:  # the constraint, at every step (paper §2.2.2: constant total volume)
        assert abs(s["dv"]) <= 1e-8, s["dv"]
    # single cell elements do change volume (they need not keep it, paper §2.2.2) ...
    # (some grow, some shrink, by far more than the 1e-8 kept on the total)
    change = steps[-1]["ve"] / cp.element_volumes0 - 1.0
    assert change.max() > 1e-3 and change.min() < -1e-3, change
    # ... and the constraint is active: the same cell without pressure changes its volume
    prob_c, cp_c = cell_problem(m, "none")
    free = run(prob_c, cp_c, loads)
    assert abs(free[-1]["dv"]) > 1e-2
    assert abs(steps[-1]["p"]) > 1e-2 * G_CELL
    # the pressure reported is the solved unknown of the last step
    assert steps[-1]["p"] == cp.unknowns(prob, steps[-1]["x"])[0]


def test_mode_none_is_the_compressible_problem_bit_for_bit():
    # p ≡ 0: the problem with CellPressure(mode="none") and the one without constraint
    # share one code path and give identical arrays (not merely close).
    m = cell_mesh()
    prob, cp = cell_problem(m, "none")
    assert prob.n_unknowns == prob.n_free
    plain = MechanicalProblem(prob.nodes, prob.hexes, prob.sections, prob.prescribed)
    a = run(prob, cp)
    b = []
    solve_path(plain, LOADS, on_step=lambda k, x, rec: b.append((x.copy(), plain.last_f_int.copy(), rec)))
    for sa, (x, f, rec) in zip(a, b, strict=True):
        assert np.array_equal(sa["x"], x) and np.array_equal(sa["f_int"], f)
        assert sa["rec"].residuals == rec.residuals and sa["p"] == 0.0
    # the incompressible constraint at p = 0 adds exactly nothing to the u-equations
    inc, _ = cell_problem(m, "incompressible")
    x = a[-1]["x"]
    r_inc = inc.linearize(np.concatenate([x, [0.0]]), LOADS[-1]).residual
    r_none = prob.linearize(x, LOADS[-1]).residual
    assert np.array_equal(r_inc[:-1], r_none)


def test_newton_converges_quadratically_with_the_constraint():
    # Consistent bordered tangent: order p_k = log(r_{k+1}/r_k)/log(r_k/r_{k-1}) → 2 (as in
    # test_fem_solver). Control: dropping the geometric block -p ∂²V/∂u² degrades it to linear,
    # so the check can fail.
    class NoGeometricTangent(CellPressure):
        def linearize(self, kin, q, tangent):
            lin = super().linearize(kin, q, tangent)
            lin.K_uu = None
            return lin

    opts = NewtonOptions(rtol=1e-14, utol=1e-14, floor=1e-15, max_iter=60)
    m = cell_mesh()
    orders = {}
    for cls in (CellPressure, NoGeometricTangent):
        cell = np.nonzero(m.element_region == 1)[0]
        prob, _ = cell_problem(m, "incompressible")
        prob.constraints[0] = cp = cls(m, cell)
        rec = solve_path(prob, [0.0, 0.1], options=opts)[1]
        r = np.array(rec.residuals[-1])
        r = r[r > 1e-13]
        assert len(r) >= 4, r
        orders[cls.__name__] = np.log(r[2:] / r[1:-1]) / np.log(r[1:-1] / r[:-2])
        assert abs(cp.pressure()) > 0.1 * G_CELL  # the pressure is large enough for the control to bite
    assert orders["CellPressure"][-1] > 1.8, orders
    assert np.all(orders["NoGeometricTangent"][-2:] < 1.3), orders


# ----------------------------------------------------------------------------- bulk cell
def test_bulk_cell_lies_between_compressible_and_incompressible():
    # p = -K_c (V/V0 - 1) (mixed form). K_c → ∞: the incompressible solution, with volume
    # change -p_inc/K_c + O(1/K_c²); K_c → 0: the compressible one, with u - u_comp = O(K_c).
    # The law is hyperelastic and path independent: two steps suffice.
    m = cell_mesh()
    loads = [0.0, 0.05, 0.1]

    def last(mode, K=None):
        prob, cp = cell_problem(m, mode, K)
        steps = run(prob, cp, loads)
        if mode == "bulk":
            for s in steps:  # the constitutive relation holds at convergence, every step
                assert s["p"] == pytest.approx(-K * s["dv"], rel=1e-9, abs=1e-12)
                assert s["p"] == pytest.approx(cp.pressure(u=s["u"]), rel=1e-9, abs=1e-12)
        return steps[-1]

    inc, comp = last("incompressible"), last("none")
    p_inc = inc["p"]
    Ks = (1e3, 1e4)  # K_c / G_cell ≈ 2.4e3, 2.4e4
    hi = {K: last("bulk", K) for K in Ks}
    # ΔV/V0 = -p/K_c with p → p_inc: K_c ΔV/V0 + p_inc = O(1/K_c), and u - u_inc = O(1/K_c)
    e = [abs(K * hi[K]["dv"] + p_inc) for K in Ks]
    d_hi = [np.abs(hi[K]["u"] - inc["u"]).max() for K in Ks]
    assert e[0] / e[1] == pytest.approx(10.0, rel=0.05) and e[1] < 1e-3 * abs(p_inc)
    assert d_hi[0] / d_hi[1] == pytest.approx(10.0, rel=0.05)
    lo = {K: last("bulk", K) for K in (1e-3, 1e-2)}
    d_lo = [np.abs(lo[K]["u"] - comp["u"]).max() for K in (1e-3, 1e-2)]
    assert d_lo[1] / d_lo[0] == pytest.approx(10.0, rel=0.05)         # O(K_c)
    assert d_lo[0] < 1e-3 * np.abs(comp["u"]).max()
    # in between: the volume change and the pressure lie between the two extremes
    mid = last("bulk", 1.0)
    assert 0.0 < abs(mid["dv"]) < abs(comp["dv"]) and 0.0 < abs(mid["p"]) < abs(p_inc)


# ----------------------------------------------------------------------------- hydrostatic check
def test_homogeneous_incompressible_cell_under_uniaxial_stretch():
    # Whole box is cell, Neo-Hookean (Eq. 9, ν = 0.3 alone would change volume), paper BCs
    # (lateral faces traction free), incompressible: the exact solution is homogeneous,
    # F = diag(λ, λ^-1/2, λ^-1/2), J = 1, so Eq. 9 + (-p I) gives
    #   σ = G (B - I) - p I,  B = diag(λ², 1/λ, 1/λ)
    #   σ22 = G (1/λ - 1) - p = 0   ⇒   p = G (1/λ - 1),    σ11 = G (λ² - 1/λ).
    m = box_mesh((2, 2, 2), distortion=0.2, seed=12)
    m = dataclasses.replace(m, element_region=np.ones(m.n_elements, dtype=np.int8))
    prob, cp = cell_problem(m, "incompressible", cell_G=G)
    probe = CompositeProbe(m, small_strain=False)
    loads = np.linspace(0.0, 0.1, 5)
    steps = run(prob, cp, loads)
    for s, load in zip(steps, loads):
        lam = 1.0 + load
        F = hex8.deformation_gradients(s["u"], m.hexes, prob.dndx)
        np.testing.assert_allclose(F, np.broadcast_to(np.diag([lam, lam**-0.5, lam**-0.5]), F.shape),
                                   rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.linalg.det(F), 1.0, rtol=0, atol=1e-10)
        assert s["p"] == pytest.approx(G * (1.0 / lam - 1.0), rel=1e-9, abs=1e-12)
        c = probe.measure(s["u"], s["f_int"], lam)
        assert c["composite_stress_11"] == pytest.approx(G * (lam**2 - 1.0 / lam), rel=1e-9, abs=1e-12)
        assert c["lateral_strain_22"] == pytest.approx(lam**-0.5 - 1.0, rel=1e-9, abs=1e-12)
        # the material's own (network-part) Cauchy stress plus -p I is the total stress
        prob.linearize(s["x"], load, tangent=False)
        total = prob.gauss_cauchy() - s["p"] * np.eye(3)
        np.testing.assert_allclose(total[..., 1, 1], 0.0, atol=1e-9 * G)
        np.testing.assert_allclose(total[..., 0, 0], G * (lam**2 - 1.0 / lam), rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------- outputs and state
def test_surface_outputs_and_accept_reject():
    m = cell_mesh()
    prob, cp = cell_problem(m, "incompressible")
    # pressure part of the traction: n·(-p I)·n = -p on every cell-surface quad
    assert np.array_equal(cp.pressure_traction(0.7), np.full(len(m.cell_surface_quads), -0.7))
    # current normals: the voxel cell's surface faces are axis-aligned ... (undistorted mesh)
    mu = box_mesh((4, 4, 4), cell_radius=0.55)
    cu = CellPressure(mu)
    n0 = cu.surface_normals(np.zeros((mu.n_nodes, 3)))
    assert np.allclose(np.abs(n0).max(axis=1), 1.0)
    # ... pointing out of the cell (towards the owning element's neighbour: away from its centroid)
    cen = mu.nodes[mu.hexes[mu.cell_surface_element]].mean(axis=1)
    fc = mu.nodes[mu.cell_surface_quads].mean(axis=1)
    assert np.all(np.einsum("qi,qi->q", n0, fc - cen) > 0)
    # ... and rotate with a rigid rotation
    th = 0.3
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    u = mu.nodes @ R.T - mu.nodes
    np.testing.assert_allclose(cu.surface_normals(u), n0 @ R.T, atol=1e-14)
    assert cu.cell_volume(u) == pytest.approx(cu.V0, rel=1e-13)  # a rigid motion keeps V
    # accept/reject: pressure() is the last accepted p
    kin = Kinematics(u=np.zeros((m.n_nodes, 3)), F=None, dndx=prob.dndx, wdet=prob.wdet, hexes=m.hexes)
    cp.linearize(kin, np.array([0.3]), tangent=False)
    cp.accept()
    cp.linearize(kin, np.array([0.9]), tangent=False)
    assert cp.pressure() == 0.3
    cp.reject()
    cp.accept()
    assert cp.pressure() == 0.3
    cp.restore(0.5)  # resume from a checkpoint
    assert cp.pressure() == 0.5
    with pytest.raises(ValueError, match="cannot restore"):
        CellPressure(m, mode="none").restore(0.5)


def test_bad_inputs_are_refused_with_a_clear_message():
    m = cell_mesh()
    cell = np.nonzero(m.element_region == 1)[0]
    with pytest.raises(ValueError, match="mode must be one of"):
        CellPressure(m, cell, mode="rigid")
    with pytest.raises(ValueError, match="needs K_cell_kPa"):
        CellPressure(m, cell, mode="bulk")
    with pytest.raises(ValueError, match="needs K_cell_kPa"):
        CellPressure(m, cell, mode="bulk", K_cell_kPa=np.inf)
    with pytest.raises(ValueError, match="only used with mode 'bulk'"):
        CellPressure(m, cell, mode="incompressible", K_cell_kPa=10.0)
    with pytest.raises(ValueError, match="out of range"):
        CellPressure(m, [0, m.n_elements])
    with pytest.raises(ValueError, match="twice"):
        CellPressure(m, [1, 1])
    with pytest.raises(ValueError, match="non-empty"):
        CellPressure(m, [])
    with pytest.raises(ValueError, match="cell_elements is required"):
        CellPressure((m.nodes, m.hexes))
    with pytest.raises(ValueError, match="u must have shape"):
        CellPressure(m, cell).cell_volume(np.zeros((3, 3)))
    other = box_mesh((2, 2, 2), cell_radius=0.6)
    bad = CellPressure(other)
    prob = MechanicalProblem(m.nodes, m.hexes, [Section(NeoHookean(G, NU), np.arange(m.n_elements))],
                             paper_bcs(m, False), constraints=[bad])
    with pytest.raises(ValueError, match="built for a mesh"):
        prob.linearize(prob.initial_unknowns(), 0.01)
