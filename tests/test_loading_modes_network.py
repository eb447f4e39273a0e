"""The box's loading modes with a network matrix (FE², netfem.fem.materials.network). (Under affine boundary
conditions with each mode's deformation: the patch test of tests/test_multiscale.py, parametrized by mode.)

* The mode's own conditions (FaceStretch ``mode``: stretched faces, held faces, free faces) on a uniform
  mesh of one network: a single network is anisotropic and frictionless symmetry planes cannot carry its
  shear stresses, so the FE field need not be homogeneous; what is backed is the energy bound. The
  homogeneous field F = diag(λ on the stretched faces, 1 on the held, the FE's own mean stretch on the free)
  is kinematically admissible, so the FE equilibrium (an energy minimum over a larger set) stores no more
  energy: W_FE = Σ_stretched ∫ σ_aa A_a L_a dλ ≤ V ∫ P : dF of that homogeneous field (up to the solver
  tolerances and the trapezoid rule on both paths, 1 %, as the uniaxial test allows).
"""

import numpy as np
import pytest

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.composite import CompositeProbe
from netfem.fem.loading import FaceStretch
from netfem.fem.materials import Section
from netfem.fem.materials.network import NetworkMaterial
from netfem.fem.solver import PathState, solve_path
from netfem.mesh.box import box_mesh
from netfem.network import generate_pool
from netfem.rve import RVEParams, prepare_networks, solve_deformation_path
from netfem.theory.loading_modes import MODES

FINAL = {"equibiaxial": 1.06, "plane_strain": 1.08, "confined_compression": 0.94, "uniaxial": 1.08}


@pytest.fixture(scope="module")
def prepared():
    return prepare_networks(generate_pool(21, 4, seed_density=7.0))


def _start(problem, unit):
    x0 = np.zeros(problem.n_unknowns)
    problem.linearize(x0, 0.0)
    problem.accept()
    return PathState(0, 0.0, x0), (lambda s: s * unit)


@pytest.mark.parametrize("mode", ["equibiaxial", "plane_strain", "confined_compression"])
def test_each_modes_own_conditions_store_no_more_energy_than_the_homogeneous_field(prepared, mode):
    mesh = box_mesh((2, 2, 2))
    n_steps = 8
    loading = FaceStretch(FINAL[mode], n_steps, mode=mode)
    mat = NetworkMaterial(prepared, np.full(mesh.n_elements, 2), RVEParams())
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, [Section(mat, np.arange(mesh.n_elements))],
                                loading.prescribed(mesh))
    probe = CompositeProbe(mesh, small_strain=False, mode=mode)
    stretched, held, free = MODES[mode]
    F_unit = np.zeros(3)
    F_unit[list(stretched)] = 1.0
    unit = (mesh.nodes * F_unit).ravel()[problem.free_dofs]      # the prescribed stretch, free faces unmoved
    state, guess = _start(problem, unit)
    lam = 1.0 + loading.loads()
    m = {0: probe.measure(np.zeros((mesh.n_nodes, 3)), np.zeros(3 * mesh.n_nodes), 1.0)}   # at rest: no force
    solve_path(problem, loading.loads(), state=state, predictor=True, first_guess=guess,
               on_step=lambda k, x, rec: m.__setitem__(k, probe.measure(problem.displacement(x, rec.load),
                                                                         problem.last_f_int, lam[k])))
    L = mesh.nodes.max(axis=0) - mesh.nodes.min(axis=0)
    V = float(np.prod(L))
    steps = range(n_steps + 1)
    # FE work: the stretched faces' reaction forces (σ_aa × current area) along their displacement L_a dλ
    work_fe = 0.0
    for a in stretched:
        force = [m[k][f"composite_stress_{a + 1}{a + 1}"] * m[k][f"{'xyz'[a]}1_face_area"] for k in steps]
        work_fe += np.trapezoid(force, lam * L[a])
    # the homogeneous field: F = diag(λ stretched, 1 held, the FE's mean free stretch), linear path in F
    F_final = np.ones(3)
    F_final[list(stretched)] = FINAL[mode]
    for a in free:
        F_final[a] = 1.0 + m[n_steps][f"composite_strain_{a + 1}{a + 1}"]
    ref = solve_deformation_path(prepared, [2], np.diag(F_final), steps=n_steps)
    scale = prepared.stress_scale_kPa()[2]
    Fd = np.array([np.diag(ref.F[s, 0]) for s in steps])                 # (steps, 3) diagonal of F along the path
    sig = np.array([np.diag(ref.sigma[s, 0]) * scale for s in steps])
    J = Fd.prod(axis=1)
    P = J[:, None] * sig / Fd                                              # first Piola, diagonal F
    work_hom = V * sum(np.trapezoid(P[:, i], Fd[:, i]) for i in range(3))
    print(f"\n{mode}: FE work {work_fe:.6g}, homogeneous {work_hom:.6g} (ratio {work_fe / work_hom:.4f})")
    assert work_fe > 0 and work_fe <= 1.01 * work_hom, (work_fe, work_hom)
