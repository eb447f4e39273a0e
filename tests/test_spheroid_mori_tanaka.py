"""A rigid spheroid in a Hookean matrix (finite elements on netfem.mesh.spheroid_in_box, uniaxial stretch of
Fig. 1b) against the Mori–Tanaka estimate for aligned rigid spheroids (netfem.theory.mori_tanaka, Eshelby's
tensor): the composite's stiffening (E*_FE − E_m)/(E*_MT − E_m) tends to 1 as the cell fraction falls, where
the cells are far apart and the mean-field estimate is exact to first order in c.

Tolerance 3 % at n, m, k = 8, 1, 20: the mesh's own error. At aspect 1 Mori–Tanaka is Hashin's Eqs. (6)–(7)
exactly, and the ratio there is 1.065 / 1.018 at c = 1 % on n = 4 / 8 (measured): first order in h, the
faceted sphere and the hex8's stiffness near the rigid surface. Every shape and orientation tested lies within
1–2.4 % of 1 at c = 1 % on n = 8 (aspect 2 along the stretch 1.024, across it 1.011, aspect 0.5 1.012). At c = 5 %
the prolate cell aligned with the stretch comes within 0.9 of the box edge, its images interact, and the ratio
is 1.15: the estimate's error, falling with c (1.153, 1.043, 1.024 at 5, 2, 1 %), which the test asserts."""

import pytest

from netfem.mesh.spheroid_in_box import build_spheroid_mesh
from netfem.study.cases import CaseSpec
from netfem.study.run import run_case
from netfem.theory.mori_tanaka import mori_tanaka_rigid, uniaxial_modulus

G, NU = 4.2, 0.3
E_M = 2 * G * (1 + NU)
STRAIN = 1e-3


def _stiffening_ratio(c, aspect, axis, n=8, k=20):
    mesh = build_spheroid_mesh("s", c, aspect, axis, n, 1, k)
    spec = CaseSpec(name="s", matrix="linear", cell="rigid", mesh="s", final_stretch=1 + STRAIN, n_steps=1,
                    G_m_kPa=G, nu_m=NU)
    e_fe = float(run_case(spec, 1, mesh=mesh)["composite_stress_11"].values[-1]) / STRAIN
    # Mori–Tanaka's spheroid axis is x1: a cell along x1 is stretched along its axis, one along x3 across it
    e_mt = uniaxial_modulus(mori_tanaka_rigid(c, aspect, G, NU), 0 if axis == 0 else 1)
    return (e_fe - E_M) / (e_mt - E_M)


@pytest.mark.slow
@pytest.mark.parametrize("aspect, axis", [(1.0, 0), (2.0, 0), (2.0, 2), (0.5, 0)],
                         ids=["sphere", "prolate along the stretch", "prolate across", "oblate"])
def test_a_rigid_spheroids_stiffening_tends_to_mori_tanaka_as_the_fraction_falls(aspect, axis):
    ratios = [_stiffening_ratio(c, aspect, axis) for c in (0.05, 0.02, 0.01)]
    assert abs(ratios[-1] - 1.0) < 0.03, ratios
    if (aspect, axis) == (2.0, 0):     # the interacting images' error falls with the fraction
        assert ratios[0] > ratios[1] > ratios[2], ratios


def test_the_mesh_error_of_the_stiffening_falls_with_refinement():
    # aspect 1, c = 1 %: Mori–Tanaka = Hashin exactly; the FE error falls from n = 4 to n = 8
    coarse, fine = (_stiffening_ratio(0.01, 1.0, 0, n, k) for n, k in ((4, 10), (8, 20)))
    assert abs(fine - 1) < abs(coarse - 1) / 2, (coarse, fine)
