"""hex8 kernels against their definitions and a slow reference."""

import numpy as np
import pytest

from netfem.fem import hex8
from netfem.mesh.box import box_mesh


def test_shape_functions_interpolate_nodes_and_sum_to_one():
    # Lagrange property N_a(ξ_b) = δ_ab and partition of unity: the definition of the element.
    np.testing.assert_allclose(hex8.shape_functions(hex8.NODE_XI), np.eye(8), atol=1e-15)
    xi = np.random.default_rng(0).uniform(-1, 1, (20, 3))
    np.testing.assert_allclose(hex8.shape_functions(xi).sum(axis=1), 1.0, rtol=1e-14)
    # the derivatives of a partition of unity sum to zero
    np.testing.assert_allclose(hex8.shape_derivatives(xi).sum(axis=1), 0.0, atol=1e-15)


def test_shape_derivatives_match_central_differences():
    xi = np.random.default_rng(1).uniform(-1, 1, (10, 3))
    h = 1e-6
    d = hex8.shape_derivatives(xi)
    for j in range(3):
        e = np.zeros(3); e[j] = h
        fd = (hex8.shape_functions(xi + e) - hex8.shape_functions(xi - e)) / (2 * h)
        np.testing.assert_allclose(d[:, :, j], fd, atol=1e-9)


def _reference_gradients_slow(nodes, hexes):
    """Obviously-correct numpy version: J = X^T dN/dξ, dN/dX = dN/dξ J^{-1}."""
    n_el = len(hexes)
    dndx = np.empty((n_el, 8, 8, 3)); wdet = np.empty((n_el, 8))
    for e in range(n_el):
        X = nodes[hexes[e]]
        for g in range(8):
            dn = hex8.DN_DXI_GAUSS[g]
            J = X.T @ dn
            dndx[e, g] = dn @ np.linalg.inv(J)
            wdet[e, g] = hex8.GAUSS_W[g] * np.linalg.det(J)
    return dndx, wdet


def test_reference_gradients_match_slow_reference_and_box_volume():
    m = box_mesh((3, 2, 2), size=(1.0, 0.7, 1.3), distortion=0.25, seed=3)
    dndx, wdet = hex8.reference_gradients(m.nodes, m.hexes)
    ref_dndx, ref_wdet = _reference_gradients_slow(m.nodes, m.hexes)
    np.testing.assert_allclose(dndx, ref_dndx, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wdet, ref_wdet, rtol=1e-13)
    # 2×2×2 Gauss integrates det J (degree ≤ 2 per variable) exactly; the distorted
    # elements still tile the box exactly (its faces stay planar).
    assert wdet.sum() == pytest.approx(1.0 * 0.7 * 1.3, rel=1e-13)


def test_affine_displacement_gives_exact_F_at_every_gauss_point():
    # trilinear elements reproduce linear fields exactly, on any (distorted) element
    m = box_mesh((2, 3, 2), distortion=0.25, seed=4)
    dndx, _ = hex8.reference_gradients(m.nodes, m.hexes)
    Fbar = np.array([[1.1, 0.2, -0.05], [0.03, 0.9, 0.1], [0.0, -0.2, 1.05]])
    u = m.nodes @ (Fbar - np.eye(3)).T + np.array([0.3, -0.1, 0.2])  # plus a translation
    F = hex8.deformation_gradients(u, m.hexes, dndx)
    np.testing.assert_allclose(F, np.broadcast_to(Fbar, F.shape), atol=1e-13)


def test_inverted_element_and_bad_shapes_are_rejected():
    m = box_mesh((1, 1, 1))
    bad = m.hexes[:, [1, 0, 3, 2, 5, 4, 7, 6]]  # mirrored: negative Jacobian
    with pytest.raises(ValueError, match="element 0 has a non-positive Jacobian"):
        hex8.reference_gradients(m.nodes, bad)
    with pytest.raises(ValueError, match="hexes must have shape"):
        hex8.reference_gradients(m.nodes, m.hexes[:, :4])
    with pytest.raises(ValueError, match="out of range"):
        hex8.reference_gradients(m.nodes, m.hexes + 100)
