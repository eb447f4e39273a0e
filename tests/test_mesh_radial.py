"""The radially graded meshes around a spherical cell (netfem.mesh.radial): the concentric shell and
the cell in a large box. All-hex, positive Jacobians, quality bounds, volumes against the exact
ones with their O(h²) convergence, geometric grading, face sets, cell surface, file round trip.
"""

import math

import numpy as np
import pytest

from netfem.geometry.hex8 import HEX_FACES
from netfem.mesh.io import read_mesh, write_mesh
from netfem.mesh.model import CELL, FACE_SETS, MATRIX
from netfem.mesh.quality import gauss_jacobians, hex_volumes, scaled_jacobian
from netfem.mesh.radial import MIN_BOX_RATIO, large_box_mesh, shell_mesh
from netfem.mesh.topology import boundary_faces

A, B, L = 0.2, 1.0, 3.0  # cell radius, shell radius, box edge (L = 15 a)


def shell(n, m=None, k=None):
    return shell_mesh(f"shell{n}", A, B, n, m or max(1, n // 2), k or 2 * n)


def box(n, m=None, k=None):
    return large_box_mesh(f"box{n}", A, L, n, m or max(1, n // 2), k or 3 * n)


def face_flux(x4):
    """(1/3) ∫ x·n dA over a bilinear quad (right-hand normal), 2×2 Gauss (exact: degree ≤ 2)."""
    g = 1 / math.sqrt(3)
    total = 0.0
    for s in (-g, g):
        for t in (-g, g):
            N = 0.25 * np.array([(1 - s) * (1 - t), (1 + s) * (1 - t), (1 + s) * (1 + t), (1 - s) * (1 + t)])
            dNs = 0.25 * np.array([-(1 - t), (1 - t), (1 + t), -(1 + t)])
            dNt = 0.25 * np.array([-(1 - s), -(1 + s), (1 + s), (1 - s)])
            total += (N @ x4) @ np.cross(dNs @ x4, dNt @ x4)
    return total / 3.0


@pytest.mark.parametrize("make", [shell, box])
@pytest.mark.parametrize("n, m, k", [(2, 1, 3), (3, 2, 5)])
def test_all_hex_counts_and_regions(make, n, m, k):
    mesh = make(n, m, k)
    assert mesh.hexes.shape[1] == 8 and mesh.hexes.dtype == np.int64
    # the 7-block topology's counts (netfem.mesh.sphere_in_box): n³ + 3n²m cell, 3n²k matrix, cell first
    assert (mesh.element_region == CELL).sum() == n**3 + 3 * n**2 * m
    assert (mesh.element_region == MATRIX).sum() == 3 * n**2 * k
    assert np.all(np.diff(mesh.element_region.astype(int)) <= 0)
    assert np.unique(mesh.hexes).size == mesh.n_nodes  # every node in an element, no duplicates left:
    assert np.unique(np.round(mesh.nodes, 12), axis=0).shape[0] == mesh.n_nodes


@pytest.mark.parametrize("make", [shell, box])
@pytest.mark.parametrize("n", [2, 4, 6])
def test_positive_jacobians_and_quality_bounds(make, n):
    mesh = make(n)
    assert gauss_jacobians(mesh.nodes, mesh.hexes).min() > 0
    sj = scaled_jacobian(mesh.nodes, mesh.hexes)
    cell = mesh.element_region == CELL
    # cell: the rounded inner block (q = 0.5) and its layers, measured 0.733 (n = 2) to 0.761 (n = 8)
    assert sj[cell].min() > 0.7
    if make is shell:
        # matrix: radial edges orthogonal to the spheres; the worst angle is the cubed sphere's
        # patch corner (measured 0.84-0.86)
        assert sj[~cell].min() > 0.8
    else:
        # the box corner element: two edges in cube faces and its radial edge along (1,1,1)/√3,
        # SJ = 1/√3 exactly (as in the gmsh cell-in-cube mesh)
        assert sj[~cell].min() >= 1 / math.sqrt(3) - 1e-12
    assert mesh.metadata["min_scaled_jacobian"] == sj.min()


def test_volumes_converge_to_the_exact_ones_at_second_order():
    # Straight-edged hexes facet the spheres: the chord error of the volume is O(h²), h ~ 1/n, below
    # the exact (π/6) r³. Observed rate between successive meshes (n = 2, 4, 8): 2 within 0.1.
    errs = {"cell": [], "shell": []}
    for n in (2, 4, 8):
        s = shell(n)
        vol = hex_volumes(s.nodes, s.hexes)
        errs["cell"].append(vol[s.element_region == CELL].sum() / (math.pi / 6 * A**3) - 1)
        errs["shell"].append(vol.sum() / (math.pi / 6 * B**3) - 1)
        assert s.metadata["cell_volume_error"] == pytest.approx(errs["cell"][-1], rel=1e-12)
    for key, e in errs.items():
        e = np.array(e)
        assert np.all(e < 0), key
        rates = np.log2(e[:-1] / e[1:])
        assert np.all(np.abs(rates - 2) < 0.1), (key, rates)
    assert errs["cell"][-1] > -5e-3  # n = 8: within 0.5 %


def test_box_volume_is_exact_and_cell_surface_closes_the_cell():
    mesh = box(4)
    vol = hex_volumes(mesh.nodes, mesh.hexes)
    assert np.all(vol > 0)
    assert vol.sum() == pytest.approx(L**3, rel=1e-13)  # the planar box faces are met exactly
    # divergence theorem: x·n vanishes on the symmetry planes, so the cell-surface quads alone give the
    # meshed cell volume -- they close the cell and point out of it
    flux = sum(face_flux(mesh.nodes[q]) for q in mesh.cell_surface_quads)
    assert flux == pytest.approx(vol[mesh.element_region == CELL].sum(), rel=1e-12)
    assert mesh.metadata["total_volume_error"] == pytest.approx(0.0, abs=1e-13)
    assert mesh.cell_fraction == pytest.approx(math.pi / 6 * A**3 / L**3, rel=1e-15)


@pytest.mark.parametrize("make", [shell, box])
def test_face_sets_and_cell_surface_lie_where_they_should(make):
    mesh = make(3)
    X = mesh.nodes
    r = np.linalg.norm(X, axis=1)
    for axis, label in enumerate("xyz"):
        assert np.all(X[mesh.face_nodes[f"{label}0"], axis] == 0.0)
        assert mesh.face_nodes[f"{label}0"].size == np.count_nonzero(X[:, axis] == 0.0)
        outer = mesh.face_nodes[f"{label}1"]
        if make is box:
            assert np.all(X[outer, axis] == L) and outer.size == np.count_nonzero(X[:, axis] == L)
        else:
            np.testing.assert_allclose(r[outer], B, rtol=1e-14)
            # the patch facing +x_i: x_i is the largest coordinate there
            assert np.all(X[outer, axis] >= X[outer].max(axis=1) - 1e-14)
    # every boundary face lies in one face set (symmetry planes and outer patches cover the boundary)
    quads, _ = boundary_faces(mesh.hexes)
    sets = [set(mesh.face_nodes[key].tolist()) for key in FACE_SETS]
    assert all(any(set(q.tolist()) <= s for s in sets) for q in quads)
    # the cell surface: vertices on the sphere r = a, each quad a face of a cell element, normal outward
    cs = mesh.cell_surface_quads
    np.testing.assert_allclose(r[np.unique(cs)], A, rtol=1e-14)
    assert np.all(mesh.element_region[mesh.cell_surface_element] == CELL)
    for q, e in zip(cs, mesh.cell_surface_element):
        assert any(sorted(mesh.hexes[e, f]) == sorted(q) for f in HEX_FACES)
        p = X[q]
        normal = np.cross(p[2] - p[0], p[3] - p[1])
        assert normal @ p.mean(axis=0) > 0


@pytest.mark.parametrize("make", [shell, box])
def test_matrix_elements_grow_geometrically_away_from_the_cell(make):
    n, k = 3, 7
    mesh = make(n, 2, k)
    X = mesh.nodes
    on_axis = np.nonzero((X[:, 1] == 0.0) & (X[:, 2] == 0.0) & (X[:, 0] >= A * (1 - 1e-14)))[0]
    radii = np.sort(X[on_axis, 0])
    R = B if make is shell else L
    assert radii.size == k + 1 and radii[0] == pytest.approx(A) and radii[-1] == pytest.approx(R)
    # geometric: consecutive radial sizes in the fixed ratio (R/a)^(1/k) on the x1 axis
    h = np.diff(radii)
    np.testing.assert_allclose(h[1:] / h[:-1], (R / A) ** (1 / k), rtol=1e-12)
    assert mesh.metadata["radial_growth"] == pytest.approx((R / A) ** (1 / k), rel=1e-14)
    # and the matrix element volumes grow outward along every ray: layer l+1 over layer l > 1
    vol = hex_volumes(X, mesh.hexes)[mesh.element_region == MATRIX].reshape(k, 3 * n * n)
    assert np.all(vol[1:] > vol[:-1])


def test_write_read_round_trip(tmp_path):
    # the same physical groups as the gmsh meshes (cell, matrix, x0..z1, cell_surface): read back equal
    for mesh in (shell(2), box(2)):
        path = tmp_path / f"{mesh.name}.msh"
        write_mesh(mesh, path)
        back = read_mesh(path)
        np.testing.assert_array_equal(back.nodes, mesh.nodes)
        np.testing.assert_array_equal(back.hexes, mesh.hexes)
        np.testing.assert_array_equal(back.element_region, mesh.element_region)
        for key in FACE_SETS:
            np.testing.assert_array_equal(back.face_nodes[key], mesh.face_nodes[key])
        np.testing.assert_array_equal(back.cell_surface_quads, mesh.cell_surface_quads)


@pytest.mark.parametrize("call, word", [
    (lambda: shell_mesh("s", 0.2, 0.3, 2, 1, 2), "b must be"),
    (lambda: shell_mesh("s", -1.0, 1.0, 2, 1, 2), "a must be"),
    (lambda: shell_mesh("s", 0.2, 1.0, 0, 1, 2), "n must be"),
    (lambda: large_box_mesh("b", 1.0, 0.99 * MIN_BOX_RATIO, 2, 1, 2), "L must be"),
    (lambda: large_box_mesh("b", 1.0, 20.0, 2, 1.5, 2), "m must be"),
])
def test_bad_arguments_are_refused(call, word):
    with pytest.raises(ValueError, match=word):
        call()
