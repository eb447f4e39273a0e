"""The box's loading modes (netfem.fem.loading.FaceStretch ``mode``) on the box without a cell against the
homogeneous closed forms (netfem.theory.loading_modes): a homogeneous deformation is an affine field, which
trilinear hexes represent exactly even on a distorted mesh (the patch test), so the finite-element solution
equals the closed form to the solver's tolerance — the composite stresses on the stretched and held faces
(CompositeProbe), the free faces' strains and the mode's ratios. The uniaxial mode is the paper's loading bit
for bit (tests/test_fem_loading.py)."""

import numpy as np
import pytest

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.composite import CompositeProbe
from netfem.fem.loading import FaceStretch
from netfem.fem.materials import Hooke, NeoHookean, Section
from netfem.fem.solver import solve_path
from netfem.mesh.box import box_mesh
from netfem.theory.loading_modes import MODES, hooke_mode, neohookean_mode

G, NU = 4.2, 0.3


def _solve(material, loading, mesh):
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, [Section(material, np.arange(mesh.n_elements), region="m")],
                                loading.prescribed(mesh))
    probe = CompositeProbe(mesh, small_strain=material.small_strain, mode=loading.mode)
    stretches = 1.0 + loading.loads()
    out = {}

    def on_step(k, x, rec):
        out[k] = probe.measure(problem.displacement(x, rec.load), problem.last_f_int, stretches[k])

    solve_path(problem, loading.loads(), label=loading.mode, on_step=on_step)
    return out[len(stretches) - 1]


@pytest.mark.parametrize("mode, stretch", [("equibiaxial", 1.15), ("plane_strain", 1.15), ("plane_strain", 0.9),
                                           ("confined_compression", 0.85), ("uniaxial", 0.9)])
def test_each_mode_on_the_box_is_the_neohookean_closed_form(mode, stretch):
    mesh = box_mesh((2, 2, 2), distortion=0.12, seed=7, cell_radius=10.0)
    got = _solve(NeoHookean(G, NU), FaceStretch(stretch, 3, mode=mode), mesh)
    exact = neohookean_mode(mode, stretch, G, NU)
    stretched, held, free = MODES[mode]
    if mode == "uniaxial":
        assert got["composite_stress_11"] == pytest.approx(exact["stress"][0], rel=1e-9)
        assert got["lateral_strain_22"] == pytest.approx(exact["stretches"][1] - 1.0, rel=1e-9)
        return
    for axis in (*stretched, *held):
        assert got[f"composite_stress_{axis + 1}{axis + 1}"] == pytest.approx(exact["stress"][axis], rel=1e-9)
    for axis in free:
        assert got[f"composite_strain_{axis + 1}{axis + 1}"] == pytest.approx(exact["stretches"][axis] - 1.0,
                                                                              rel=1e-9)
    if mode == "equibiaxial":     # σ11 = σ22, a check the mode defines
        assert got["composite_stress_11"] == pytest.approx(got["composite_stress_22"], rel=1e-9)


@pytest.mark.parametrize("mode, key, expected", [
    ("equibiaxial", "strain_ratio_31", -2 * NU / (1 - NU)),
    ("plane_strain", "stress_ratio_21", NU),
    ("plane_strain", "strain_ratio_31", -NU / (1 - NU)),
    ("confined_compression", "lateral_stress_ratio", NU / (1 - NU)),
])
def test_the_hooke_box_gives_each_modes_linear_elastic_ratio(mode, key, expected):
    mesh = box_mesh((2, 2, 2), distortion=0.12, seed=8, cell_radius=10.0)
    stretch = 0.98 if mode == "confined_compression" else 1.02
    got = _solve(Hooke(G, NU), FaceStretch(stretch, 1, mode=mode), mesh)
    assert got[key] == pytest.approx(expected, rel=1e-9)
    exact = hooke_mode(mode, stretch, G, NU)
    for axis in (*MODES[mode][0], *MODES[mode][1]):
        assert got[f"composite_stress_{axis + 1}{axis + 1}"] == pytest.approx(exact["stress"][axis], rel=1e-9)


def test_bad_modes_and_stretches_are_refused_naming_them():
    with pytest.raises(ValueError, match="unknown loading mode 'biaxial'"):
        FaceStretch(1.1, 2, mode="biaxial")
    with pytest.raises(ValueError, match="confined_compression compresses"):
        FaceStretch(1.1, 2, mode="confined_compression")
    with pytest.raises(ValueError, match="must be > 0"):
        FaceStretch(-0.1, 2, mode="plane_strain")
