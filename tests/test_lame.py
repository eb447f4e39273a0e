"""Lamé's radial closed forms (netfem.theory.lame): equilibrium, boundary conditions, limits, log-slopes.

Every expected value is a fact of linear elasticity stated in the test (the module docstring derives
the formulas; FACTS-level statements: u_r = -ε a³/r² and σ_rr(a) = 4μ ε in the infinite medium,
α = -T_a/(3K_c + 4μ_m) for the active sphere in an infinite matrix).
"""

import math

import numpy as np
import pytest

from netfem.theory.lame import active_cell, moduli, rigid_contraction

G, NU = 4.2, 0.3
K, MU = moduli(G, NU)
A_CELL, B_OUT = 0.3, 2.0


def fields():
    for outer in ("fixed", "free"):
        yield f"rigid-{outer}", rigid_contraction(A_CELL, B_OUT, 0.02, K, MU, outer)
        yield f"active-{outer}", active_cell(A_CELL, B_OUT, 1.5, 3.0, K, MU, outer)


@pytest.mark.parametrize("label, f", list(fields()))
def test_fields_satisfy_radial_equilibrium(label, f):
    # Navier's equation for a radial field: u'' + 2u'/r - 2u/r² = 0, and the stress form
    # dσ_rr/dr + 2(σ_rr - σ_θθ)/r = 0; both by central differences (step h, error O(h²) ~ 1e-10 relative).
    r = np.linspace(1.05 * A_CELL, 0.95 * B_OUT, 40)
    h = 1e-5
    u = f.u_r
    upp = (u(r + h) - 2 * u(r) + u(r - h)) / h**2
    up = (u(r + h) - u(r - h)) / (2 * h)
    scale = np.abs(u(r)).max() / A_CELL**2
    np.testing.assert_allclose(upp + 2 * up / r - 2 * u(r) / r**2, 0.0, atol=1e-6 * scale)
    np.testing.assert_allclose(up, f.du_dr(r), rtol=1e-8)
    dsig = (f.sigma_rr(r + h) - f.sigma_rr(r - h)) / (2 * h)
    sscale = np.abs(f.sigma_rr(r)).max() / A_CELL
    np.testing.assert_allclose(dsig + 2 * (f.sigma_rr(r) - f.sigma_tt(r)) / r, 0.0, atol=1e-6 * sscale)
    # Hooke's law in spherical coordinates: σ_rr = λ tr ε + 2μ ε_rr with ε_rr = u', ε_θθ = u/r
    lam = K - 2 * MU / 3
    tr = up + 2 * u(r) / r
    np.testing.assert_allclose(f.sigma_rr(r), lam * tr + 2 * MU * up, rtol=1e-7)
    np.testing.assert_allclose(f.sigma_tt(r), lam * tr + 2 * MU * u(r) / r, rtol=1e-7)


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_rigid_contraction_boundary_conditions(outer):
    eps = 0.02
    f = rigid_contraction(A_CELL, B_OUT, eps, K, MU, outer)
    assert f.u_r(A_CELL) == pytest.approx(-eps * A_CELL, rel=1e-14)  # u = -ε X on the cell surface
    if outer == "fixed":
        assert abs(f.u_r(B_OUT)) <= 1e-15 * eps * A_CELL
    else:
        assert abs(f.sigma_rr(B_OUT)) <= 1e-13 * MU * eps
    # the vector field is radial and equals -ε X on the cell surface
    X = np.array([[A_CELL, 0, 0], [0, A_CELL / math.sqrt(2), A_CELL / math.sqrt(2)]])
    np.testing.assert_allclose(f.displacement(X), -eps * X, rtol=1e-13)


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_active_cell_continuity_and_outer_condition(outer):
    T_a, K_c = 1.5, 3.0
    f = active_cell(A_CELL, B_OUT, T_a, K_c, K, MU, outer)
    below, at = A_CELL * (1 - 1e-12), A_CELL
    assert f.u_r(below) == pytest.approx(f.u_r(at), rel=1e-10)                 # u_r continuous
    assert f.sigma_rr(below) == pytest.approx(f.sigma_rr(at), rel=1e-10)       # traction continuous
    assert f.sigma_inside == pytest.approx(3 * K_c * f.alpha + T_a, rel=1e-14)  # σ = C_c:ε + T_a I, ε = α I
    assert f.alpha < 0  # T_a > 0 contracts the cell
    if outer == "fixed":
        assert abs(f.u_r(B_OUT)) <= 1e-15 * abs(f.alpha) * A_CELL
    else:
        assert abs(f.sigma_rr(B_OUT)) <= 1e-13 * T_a
    # the matrix field outside an active cell is the rigid contraction by ε = -α
    g = rigid_contraction(A_CELL, B_OUT, -f.alpha, K, MU, outer)
    assert (g.A, g.B) == pytest.approx((f.A, f.B), rel=1e-12)


def test_infinite_medium_limits():
    eps, T_a, K_c = 0.02, 1.5, 3.0
    inf = rigid_contraction(A_CELL, math.inf, eps, K, MU)
    r = np.geomspace(A_CELL, 50 * A_CELL, 9)
    np.testing.assert_allclose(inf.u_r(r), -eps * A_CELL**3 / r**2, rtol=1e-15)  # the r⁻² decay
    assert inf.sigma_rr(A_CELL) == pytest.approx(4 * MU * eps, rel=1e-14)      # σ_rr(a) = 4μ ε
    np.testing.assert_allclose(inf.log_slope(r), -2.0, rtol=1e-15)
    act = active_cell(A_CELL, math.inf, T_a, K_c, K, MU)
    assert act.alpha == pytest.approx(-T_a / (3 * K_c + 4 * MU), rel=1e-15)
    np.testing.assert_allclose(act.u_r(r[1:]), act.alpha * A_CELL**3 / r[1:]**2, rtol=1e-14)
    # b → ∞: the shell solutions approach the infinite medium; the relative deviation is
    # A r³/B = κ (r/b)³ plus O((a/b)³), |κ| ≤ 1: below 2 (r/b)³ (b = 10⁴ a)
    big = 1e4 * A_CELL
    for outer in ("fixed", "free"):
        u = rigid_contraction(A_CELL, big, eps, K, MU, outer).u_r(r)
        assert np.all(np.abs(u / inf.u_r(r) - 1) <= 2 * (r / big) ** 3)
        assert active_cell(A_CELL, big, T_a, K_c, K, MU, outer).alpha == pytest.approx(act.alpha, rel=1e-11)


def test_log_slope_at_a_third_of_the_outer_radius():
    # The finite shell bends the r⁻² decay: at r = b/3, ν = 0.3 (the geometry of the contraction study's
    # far-field check, b = L), -55/26 = -2.115 with the outer surface fixed and -1.934 with it free
    # (slope (κ t - 2)/(κ t + 1), t = (r/b)³ = 1/27, κ = -1 or 4μ/(3K) = 8/13). Independent of a and ε.
    for a in (0.05, 0.3):
        fixed = rigid_contraction(a, 1.0, 0.01, K, MU, "fixed").log_slope(1 / 3)
        free = rigid_contraction(a, 1.0, 0.05, K, MU, "free").log_slope(1 / 3)
        assert fixed == pytest.approx(-55 / 26, rel=1e-13) and abs(fixed + 2.11) < 0.01  # quoted as -2.11
        assert free == pytest.approx((8 / 13 / 27 - 2) / (8 / 13 / 27 + 1), rel=1e-13)
        assert abs(free + 1.93) < 0.01  # quoted as -1.93


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="outer radius"):
        rigid_contraction(1.0, 0.5, 0.01, K, MU)
    with pytest.raises(ValueError, match="outer"):
        rigid_contraction(0.1, 1.0, 0.01, K, MU, outer="clamped")
    with pytest.raises(ValueError, match="K_cell"):
        active_cell(0.1, 1.0, 1.0, -1.0, K, MU)
    with pytest.raises(ValueError, match="r must be"):
        rigid_contraction(0.1, 1.0, 0.01, K, MU).u_r(0.0)
