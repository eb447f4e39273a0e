"""The contracting cell verified against Lamé's closed forms (netfem.theory.lame), Hookean materials.

* A rigid cell contracting by ε_c (u = -ε_c X on its nodes) in the concentric shell a ≤ r ≤ b, outer
  surface fixed or free, and a Hookean cell with a prescribed active stress T_a (σ = C:ε + T_a I) in
  the same shell: the L2 error of the displacement converges at the rate of trilinear hexes, 2 in the
  element size (FACTS: "Trilinear hexahedra converge in displacement at order 2 ... on a curved
  surface meshed by straight-edged hexes the geometric error is of the same order").
* The far field: the local log-slope of u_r over 1.5 a ≤ r ≤ L/3 in the shell b = L = 15 a against
  the closed form's, and in the box [0, L]^3 against the shells that bound it.
"""

import math

import numpy as np
import pytest

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.errors import l2_error
from netfem.fem.loading import ActiveCellStress, CellContraction
from netfem.fem.materials import Hooke, Section
from netfem.fem.solver import solve_path
from netfem.mesh.model import CELL, MATRIX
from netfem.mesh.radial import large_box_mesh, shell_mesh
from netfem.theory.lame import active_cell, moduli, rigid_contraction

G_M, NU_M = 4.2, 0.3          # matrix [kPa]
G_C, NU_C = 2.0, 0.25         # Hookean cell [kPa]
K_M, MU_M = moduli(G_M, NU_M)
K_C, _ = moduli(G_C, NU_C)
A, B = 0.2, 1.0               # cell radius, shell radius
EPS, T_A = 0.05, 1.0          # contraction; active stress [kPa]


def solve(mesh, loading, cell_material=None):
    """Nodal displacements (n_nodes, 3) at the loading's last step (linear: one Newton iteration)."""
    region = mesh.element_region
    sections = [Section(Hooke(G_M, NU_M), np.nonzero(region == MATRIX)[0], "matrix")]
    if cell_material is not None:
        sections.append(Section(cell_material, np.nonzero(region == CELL)[0], "cell"))
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, sections, loading.prescribed(mesh),
                                constraints=loading.constraints(mesh, small_strain=True))
    out = {}
    solve_path(problem, loading.loads(), on_step=lambda k, x, rec: out.update(u=problem.displacement(x, rec.load)))
    return out["u"]


def exact_field(field, mesh):
    """u = u_r(r) X/r with the cell's piece α r in cell elements and A r + B/r² in matrix elements."""
    def u(X, elements):
        r = np.linalg.norm(X, axis=-1)
        cell = (mesh.element_region[elements] == CELL)[:, None]
        ur = np.where(cell, field.alpha * r, field.A * r + field.B / r**2)
        return X * (ur / r)[..., None]
    return u


def convergence(kind, outer, ns):
    """[(n, relative L2 error)] on shell meshes n, m = n/2, k = 2n (h ∝ 1/n, uniform refinement)."""
    rows = []
    for n in ns:
        mesh = shell_mesh(f"shell{n}", A, B, n, max(1, n // 2), 2 * n)
        if kind == "rigid":
            field = rigid_contraction(A, B, EPS, K_M, MU_M, outer)
            u = solve(mesh, CellContraction(EPS, 1, outer))
            elements = np.nonzero(mesh.element_region == MATRIX)[0]   # the rigid cell carries no field
        else:
            field = active_cell(A, B, T_A, K_C, K_M, MU_M, outer)
            u = solve(mesh, ActiveCellStress(T_A, 1, outer), Hooke(G_C, NU_C))
            elements = None
        err, norm = l2_error(mesh.nodes, mesh.hexes, u, exact_field(field, mesh), elements)
        rows.append((n, err / norm))
    return rows


@pytest.mark.parametrize("kind", ["rigid", "active"])
@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_displacement_converges_to_lame_at_second_order(kind, outer):
    # Three refinements n = 2, 4, 6 (h ∝ 1/n). Expected: order 2 (trilinear hexes, FACTS). Tolerance 0.1 on
    # the observed rate for the pre-asymptotic O(h³) terms at n = 2 (measured: 1.93-2.00).
    rows = convergence(kind, outer, (2, 4, 6))
    (n0, e0), (n1, e1), (n2, e2) = rows
    rates = [math.log(e0 / e1) / math.log(n1 / n0), math.log(e1 / e2) / math.log(n2 / n1)]
    assert all(abs(p - 2.0) < 0.1 for p in rates), (rows, rates)
    assert e2 < 0.015  # n = 6: the displacement within 1.5 % in L2 (measured 0.55-1.0 %)


# ----------------------------------------------------------------------------- the far field
L_BOX = 15.0 * A  # L = 15 a


def ray(mesh, u, direction):
    """(r, u_r) at the nodes on the ray ``direction`` with 1.5 a ≤ r ≤ L/3, sorted by r."""
    d = np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction)
    X = mesh.nodes
    on = np.nonzero(np.linalg.norm(X - np.outer(X @ d, d), axis=1) < 1e-9 * L_BOX)[0]
    r = X[on] @ d
    keep = (r >= 1.5 * A * (1 - 1e-12)) & (r <= L_BOX / 3 * (1 + 1e-12))
    order = np.argsort(r[keep])
    return r[keep][order], (u[on] @ d)[keep][order]


def secant_slopes(r, ur):
    """d ln|u_r| / d ln r between successive nodes."""
    return np.diff(np.log(np.abs(ur))) / np.diff(np.log(r))


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_shell_far_field_log_slope_matches_the_closed_form(outer):
    # The concentric shell b = L = 15 a, graded like the box (k = 2n: growth 15^(1/12) per layer), n = 6.
    # Closed form: the secant slope of u_r over the same node pairs; it bends from -2 to the -2.11 (fixed)
    # / -1.93 (free) of r = L/3. Tolerance 0.003 on every secant slope: the O(h²) nodal error over one
    # element (measured 0.0006-0.0022 at n = 6, halving by n = 8), small against the 0.18 split between
    # fixed and free at L/3 and the bend |n + 2| ≥ 0.05 at the last node pair that it must resolve.
    mesh = shell_mesh("shell_far", A, L_BOX, 6, 3, 12)
    u = solve(mesh, CellContraction(0.01, 1, outer))
    field = rigid_contraction(A, L_BOX, 0.01, K_M, MU_M, outer)
    for direction in ([1, 0, 0], [0, 1, 1], [1, 1, 1]):
        r, ur = ray(mesh, u, direction)
        assert r.size >= 6 and r[0] < 2 * A and r[-1] > 0.8 * L_BOX / 3
        fe, exact = secant_slopes(r, ur), secant_slopes(r, field.u_r(r))
        assert np.abs(fe - exact).max() < 0.003, (direction, fe, exact)
        # the bend: steeper than r⁻² when the outer surface is fixed, shallower when free
        assert (fe[-1] < -2.05) if outer == "fixed" else (fe[-1] > -1.97)


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_box_far_field_log_slope_lies_within_the_bounding_shells(outer):
    # The box [0, L]^3, L = 15 a, n = 6: no closed form, but its outer boundary lies between the spheres
    # r = L (inscribed) and r = √3 L (circumscribed). Reference: the closed-form slope n_L(r) of the shell
    # b = L. Tolerance: the spread |n_L - n_√3L| of the two bounding shells' slopes over the range (0.094
    # fixed, 0.054 free, at L/3) -- the uncertainty of the box's effective outer radius; the discretization
    # error (< 0.003, the shell test) is an order below it (measured |n_FE - n_L| ≤ 0.023 fixed, 0.015 free).
    # The spread alone would let a pure r⁻² pass at the last node pair (r = 0.87 L/3), so the exponent
    # fitted over the range (what the study reports) must lie between the two bounding shells' fits over
    # the same nodes, with the shell test's 0.003 for the discretization (measured: inside, without it).
    mesh = large_box_mesh("box_far", A, L_BOX, 6, 3, 12)
    u = solve(mesh, CellContraction(0.01, 1, outer))
    inscribed = rigid_contraction(A, L_BOX, 0.01, K_M, MU_M, outer)
    circumscribed = rigid_contraction(A, math.sqrt(3) * L_BOX, 0.01, K_M, MU_M, outer)
    r_all = np.geomspace(1.5 * A, L_BOX / 3, 50)
    spread = np.abs(inscribed.log_slope(r_all) - circumscribed.log_slope(r_all)).max()
    for direction in ([1, 0, 0], [1, 1, 0], [1, 1, 1]):
        r, ur = ray(mesh, u, direction)
        assert r.size >= 4  # the diagonal grows by (√3 L/a)^(1/k) per layer: fewer nodes in range
        fe = secant_slopes(r, ur)
        assert np.abs(fe - secant_slopes(r, inscribed.u_r(r))).max() <= spread, (direction, fe)
        fit = [np.polyfit(np.log(r), np.log(np.abs(y)), 1)[0] for y in (ur, inscribed.u_r(r), circumscribed.u_r(r))]
        assert min(fit[1:]) - 0.003 <= fit[0] <= max(fit[1:]) + 0.003, (direction, fit)
        assert (fit[0] < -2.0) if outer == "fixed" else (fit[0] > -2.0)  # the bend's sign, as both shells'
