"""Convergence of the contracting cell to Lamé's closed forms (netfem.theory.lame): the verification table.

    .venv/bin/python benchmarks/lame_convergence.py            # n = 2, 4, 8 (about a minute on 2 cores)
    .venv/bin/python benchmarks/lame_convergence.py 2 4 8 12   # other refinements
    .venv/bin/python benchmarks/lame_convergence.py --far-field 6 8   # far-field log-slopes, L = 15 a

Hookean matrix G = 4.2 kPa, ν = 0.3; cell radius a = 0.2 in the concentric shell b = 1
(netfem.mesh.radial.shell_mesh, n divisions per 90° arc, m = n/2 radially in the cell, k = 2n
geometric layers in the matrix: h ∝ 1/n). Cases:

- rigid: the cell contracts by ε_c = 5 % (u = -ε_c X on its nodes), error over the matrix;
- active: a Hookean cell (G = 2 kPa, ν = 0.25) with the active stress T_a = 1 kPa (σ = C:ε + T_a I),
  error over cell and matrix;

each with the outer surface fixed and free. Prints, per case and mesh: n, the element count, h (the
largest element edge), the relative L2 error ‖u_h - u‖/‖u‖ and the observed rate
log(e_prev/e)/log(h_prev/h) (trilinear hexes: 2), and the time of the solve.

``--far-field``: the rigid cell contracting by 1 % in the shell b = L = 15 a and in the box [0, L]^3
(k = 2n layers), the secant log-slope d ln|u_r|/d ln r along the x1 axis and the diagonal at the
nodes with 1.5 a ≤ r ≤ L/3, against the closed form of the shell b = L (and, for the box, b = √3 L).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.errors import l2_error
from netfem.fem.loading import ActiveCellStress, CellContraction
from netfem.fem.materials import Hooke, Section
from netfem.fem.solver import solve_path
from netfem.mesh.model import CELL, MATRIX
from netfem.mesh.radial import shell_mesh
from netfem.theory.lame import active_cell, moduli, rigid_contraction

G_M, NU_M, G_C, NU_C = 4.2, 0.3, 2.0, 0.25
A, B, EPS, T_A = 0.2, 1.0, 0.05, 1.0


def solve(mesh, loading, cell_material=None):
    region = mesh.element_region
    sections = [Section(Hooke(G_M, NU_M), np.nonzero(region == MATRIX)[0], "matrix")]
    if cell_material is not None:
        sections.append(Section(cell_material, np.nonzero(region == CELL)[0], "cell"))
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, sections, loading.prescribed(mesh),
                                constraints=loading.constraints(mesh, small_strain=True))
    out = {}
    solve_path(problem, loading.loads(), on_step=lambda k, x, rec: out.update(u=problem.displacement(x, rec.load)))
    return out["u"]


def max_edge(mesh) -> float:
    x = mesh.nodes[mesh.hexes]
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
    return float(max(np.linalg.norm(x[:, i] - x[:, j], axis=1).max() for i, j in edges))


def main(ns):
    K_M, MU_M = moduli(G_M, NU_M)
    K_C, _ = moduli(G_C, NU_C)
    print(f"# Lamé convergence: a = {A}, b = {B}, G_m = {G_M} kPa, nu_m = {NU_M}; "
          f"eps_c = {EPS}; T_a = {T_A} kPa, G_c = {G_C} kPa, nu_c = {NU_C}")
    print(f"{'case':<14} {'n':>3} {'elements':>8} {'h':>8} {'L2 error':>10} {'rate':>6} {'time':>7}")
    for kind in ("rigid", "active"):
        for outer in ("fixed", "free"):
            prev = None
            for n in ns:
                mesh = shell_mesh(f"shell{n}", A, B, n, max(1, n // 2), 2 * n)
                t0 = time.perf_counter()
                if kind == "rigid":
                    field = rigid_contraction(A, B, EPS, K_M, MU_M, outer)
                    u = solve(mesh, CellContraction(EPS, 1, outer))
                    elements = np.nonzero(mesh.element_region == MATRIX)[0]
                else:
                    field = active_cell(A, B, T_A, K_C, K_M, MU_M, outer)
                    u = solve(mesh, ActiveCellStress(T_A, 1, outer), Hooke(G_C, NU_C))
                    elements = None
                dt = time.perf_counter() - t0

                def exact(X, el, field=field, mesh=mesh):
                    r = np.linalg.norm(X, axis=-1)
                    cell = (mesh.element_region[el] == CELL)[:, None]
                    ur = np.where(cell, field.alpha * r, field.A * r + field.B / r**2)
                    return X * (ur / r)[..., None]

                err, norm = l2_error(mesh.nodes, mesh.hexes, u, exact, elements)
                e, h = err / norm, max_edge(mesh)
                rate = math.log(prev[0] / e) / math.log(prev[1] / h) if prev else float("nan")
                print(f"{kind + '-' + outer:<14} {n:>3} {mesh.n_elements:>8} {h:>8.4f} {e:>10.3e} {rate:>6.2f} "
                      f"{dt:>6.2f}s", flush=True)
                prev = (e, h)


def far_field(ns):
    from netfem.mesh.radial import large_box_mesh

    K_M, MU_M = moduli(G_M, NU_M)
    L = 15.0 * A
    print(f"# far field: a = {A}, L = 15 a, rigid cell eps_c = 0.01; secant log-slopes at r/a (geometric means)")
    for n in ns:
        for label, mesh in (("shell b=L", shell_mesh("far", A, L, n, max(1, n // 2), 2 * n)),
                            ("box", large_box_mesh("far", A, L, n, max(1, n // 2), 2 * n))):
            for outer in ("fixed", "free"):
                u = solve(mesh, CellContraction(0.01, 1, outer))
                fields = {"b=L": rigid_contraction(A, L, 0.01, K_M, MU_M, outer),
                          "b=√3L": rigid_contraction(A, math.sqrt(3) * L, 0.01, K_M, MU_M, outer)}
                for name, d in (("axis", np.array([1.0, 0.0, 0.0])), ("diagonal", np.ones(3) / math.sqrt(3))):
                    X = mesh.nodes
                    on = np.nonzero(np.linalg.norm(X - np.outer(X @ d, d), axis=1) < 1e-9 * L)[0]
                    r = X[on] @ d
                    keep = (r >= 1.5 * A * (1 - 1e-12)) & (r <= L / 3 * (1 + 1e-12))
                    order = np.argsort(r[keep])
                    r, ur = r[keep][order], (u[on] @ d)[keep][order]

                    def slope(y):
                        return np.diff(np.log(np.abs(y))) / np.diff(np.log(r))

                    mid = np.sqrt(r[1:] * r[:-1]) / A
                    print(f"{label} n={n} {outer} {name}: r/a " + " ".join(f"{v:6.2f}" for v in mid))
                    print("    FE        " + " ".join(f"{v:6.3f}" for v in slope(ur)))
                    for key, f in fields.items():
                        if label == "box" or key == "b=L":
                            print(f"    {key:<9} " + " ".join(f"{v:6.3f}" for v in slope(f.u_r(r))))


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--far-field"]:
        far_field([int(a) for a in args[1:]] or [6, 8])
    else:
        main([int(a) for a in args] or [2, 4, 8])
