"""The contracting-cell measures (netfem.analysis.contraction) on fields whose answers are known in closed
form: Lamé's radial fields (netfem.theory.lame: u_r = A r + B/r², σ_rr = 3K A − 4μ B/r³, σ_θθ = 3K A + 2μ B/r³),
exact power laws, isotropic and radial tensors."""

import math

import numpy as np
import pytest

from netfem.analysis.contraction import (MIN_FIT_RATIO, axis_profiles, decay_exponent, direction_average,
                                         radial_component, radial_displacement)
from netfem.mesh.radial import shell_mesh
from netfem.theory.lame import moduli, rigid_contraction

K, MU = moduli(4.2, 0.3)
A_CELL, B_OUT = 0.2, 3.0


def _field(outer="fixed", b=B_OUT):
    return rigid_contraction(A_CELL, b, 0.05, K, MU, outer)


def test_radial_displacement_of_a_radial_field_is_its_u_r():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.2, 2.0, size=(200, 3))
    field = _field()
    np.testing.assert_allclose(radial_displacement(X, field.displacement(X)), field.u_r(np.linalg.norm(X, axis=1)),
                               rtol=1e-13, atol=1e-16)
    assert math.isnan(radial_displacement(np.zeros((1, 3)), np.ones((1, 3)))[0])   # no direction at the origin


def test_axis_profiles_pick_the_axis_nodes_of_the_octant_mesh():
    mesh = shell_mesh("s", A_CELL, B_OUT, 2, 1, 6)
    field = _field()
    profiles = axis_profiles(mesh.nodes, field.displacement(mesh.nodes))
    for axis, (r, ur) in profiles.items():
        # on an axis: the inner block's node, the cell layer's, the cell surface and the k matrix layers
        assert r.size == 1 + 1 + 6 + 1 and np.all(np.diff(r) > 0)
        np.testing.assert_allclose(ur, field.u_r(r), rtol=1e-12)
        assert r[-1] == pytest.approx(B_OUT, rel=1e-12)


def test_direction_average_is_the_bin_mean():
    r = np.array([0.5, 0.6, 1.1, 1.9, 2.5, 9.0])
    v = np.array([1.0, 3.0, 5.0, 7.0, np.nan, 11.0])
    centre, mean, count = direction_average(r, v, edges=[0.4, 1.0, 2.0, 4.0])
    np.testing.assert_allclose(centre, np.sqrt([0.4 * 1.0, 1.0 * 2.0]))   # the 2-4 bin holds only a NaN
    np.testing.assert_array_equal(mean, [2.0, 6.0])
    np.testing.assert_array_equal(count, [2, 2])
    with pytest.raises(ValueError, match="increasing positive radii"):
        direction_average(r, v, edges=[1.0, 0.5])


@pytest.mark.parametrize("n", [1.0, 2.0, 2.7])
def test_decay_exponent_of_an_exact_power_law(n):
    r = np.geomspace(0.3, 3.0, 12)
    got, se, used = decay_exponent(r, -0.01 * r ** -n, 0.3, 3.0)
    assert got == pytest.approx(n, abs=1e-12) and se < 1e-12 and used == 12


def test_decay_exponent_of_the_infinite_medium_is_two():
    """b = ∞: u_r = B/r² exactly (A = 0): the far field of a point contraction in a linear-elastic solid."""
    field = _field(b=math.inf)
    r = np.geomspace(1.5 * A_CELL, 5.0, 20)
    assert decay_exponent(r, field.u_r(r), r[0], r[-1])[0] == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("outer", ["fixed", "free"])
def test_decay_exponent_of_a_finite_shell_lies_within_its_local_slopes(outer):
    """In a finite shell the local slope d ln u_r / d ln r varies with r (lame.RadialField.log_slope): the
    fitted exponent is a weighted mean of −slope over the range, so it lies between its extremes."""
    field = _field(outer, b=15 * A_CELL)
    r = np.geomspace(1.5 * A_CELL, 5 * A_CELL, 30)
    n, _, _ = decay_exponent(r, field.u_r(r), r[0], r[-1])
    slopes = -field.log_slope(r)
    assert slopes.min() - 1e-12 <= n <= slopes.max() + 1e-12
    assert n != pytest.approx(2.0, abs=1e-3)     # the finite box bends the slope


def test_decay_exponent_refuses_a_short_or_empty_range():
    r = np.geomspace(1.0, 10.0, 10)
    with pytest.raises(ValueError, match=f"factor of at least {MIN_FIT_RATIO:g}"):
        decay_exponent(r, r ** -2, 1.0, 2.0)
    with pytest.raises(ValueError, match="at least 3 are needed"):
        decay_exponent(r, r ** -2, 20.0, 80.0)


def test_radial_component_of_isotropic_radial_and_lame_tensors():
    rng = np.random.default_rng(2)
    c = rng.uniform(0.3, 2.0, size=(50, 3))
    e = c / np.linalg.norm(c, axis=1)[:, None]
    np.testing.assert_allclose(radial_component(c, np.broadcast_to(np.eye(3) / 3, (50, 3, 3))), 1 / 3, rtol=1e-14)
    np.testing.assert_allclose(radial_component(c, np.einsum("ni,nj->nij", e, e)), 1.0, rtol=1e-14)
    field = _field()
    r = np.linalg.norm(c, axis=1)
    sigma = (field.sigma_tt(r)[:, None, None] * np.eye(3)
             + (field.sigma_rr(r) - field.sigma_tt(r))[:, None, None] * np.einsum("ni,nj->nij", e, e))
    np.testing.assert_allclose(radial_component(c, sigma), field.sigma_rr(r), rtol=1e-12)
