"""Tests of the all-hex eighth-spheroid-in-a-box mesher (netfem.mesh.spheroid_in_box)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mesh_checks import interface_faces

from netfem.analysis.claims_cell import surface_regions
from netfem.analysis.dataset import cell_quad_geometry
from netfem.mesh import CELL, FACE_SETS, MATRIX
from netfem.mesh import spheroid_in_box as S
from netfem.mesh.io import read_mesh, write_mesh
from netfem.mesh.quality import gauss_jacobians, hex_volumes, scaled_jacobian
from netfem.mesh.sphere_in_box import PAPER_MESHES, _points, build_cell_mesh, expected_element_counts
from netfem.mesh.spheroid_in_box import (
    FIT_MARGIN, build_spheroid_mesh, cell_surface_normals, cell_surface_regions, semi_axes, spheroid_normals,
)

#: name -> (cell_fraction, aspect, axis, box, floor of the min scaled Jacobian at n = 4: the measured value
#: rounded down; at n = 6 it is the same or higher). The sphere's bounds (tests/test_mesh.py): 1/sqrt3 overall
#: (the matrix corner element), 0.75 in the cell.
CASES = {
    "sphere": (0.10, 1.0, 0, (1.0, 1.0, 1.0), 0.577),            # the sphere mesh itself
    "sphere_long_box": (0.05, 1.0, 0, (1.5, 1.0, 1.0), 0.48),     # re-aimed blocks, aspect 1
    "prolate2": (0.05, 2.0, 0, (1.0, 1.0, 1.0), 0.577),
    "prolate2_z": (0.05, 2.0, 2, (1.0, 1.0, 1.0), 0.577),
    "prolate4": (0.02, 4.0, 0, (1.0, 1.0, 1.0), 0.18),            # long semi-axis 0.85 < 0.9
    "prolate4_long_box": (0.05, 4.0, 0, (1.5, 1.0, 1.0), 0.20),   # 1.15 > 0.9: needs the longer box
    "oblate05": (0.10, 0.5, 0, (1.0, 1.0, 1.0), 0.577),
    "oblate025": (0.05, 0.25, 0, (1.0, 1.0, 1.0), 0.37),
    "oblate025_flat_box": (0.10, 0.25, 0, (0.5, 1.0, 1.0), 0.33),
}
N, M, K = 4, 1, 10


@pytest.fixture(scope="module")
def meshes():
    return {name: build_spheroid_mesh(name, c, s, ax, N, M, K, box) for name, (c, s, ax, box, _) in CASES.items()}


def _ref_face_flux(x4: np.ndarray) -> float:
    """(1/3) integral of x . n dA over a bilinear quad (right-hand normal), 2x2 Gauss (exact)."""
    g = 1.0 / math.sqrt(3.0)
    total = 0.0
    for s in (-g, g):
        for t in (-g, g):
            N4 = 0.25 * np.array([(1 - s) * (1 - t), (1 + s) * (1 - t), (1 + s) * (1 + t), (1 - s) * (1 + t)])
            dNs = 0.25 * np.array([-(1 - t), (1 - t), (1 + t), -(1 + t)])
            dNt = 0.25 * np.array([-(1 - s), -(1 + s), (1 + s), (1 - s)])
            total += (N4 @ x4) @ np.cross(dNs @ x4, dNt @ x4)
    return total / 3.0


# --------------------------------------------------------------------------- the sphere
@pytest.mark.parametrize("paper", ["cell05", "cell10_fine"])
def test_aspect_one_is_the_sphere_mesh(paper):
    c, n, m, k = PAPER_MESHES[paper]
    a = build_cell_mesh(paper, c, n, m, k)
    for axis in S.AXES:
        b = build_spheroid_mesh(paper, c, 1.0, axis, n, m, k)
        assert np.array_equal(a.nodes, b.nodes)  # bit for bit
        assert np.array_equal(a.hexes, b.hexes)
        assert np.array_equal(a.element_region, b.element_region)
        assert np.array_equal(a.cell_surface_quads, b.cell_surface_quads)
        assert np.array_equal(a.cell_surface_element, b.cell_surface_element)
        for label in FACE_SETS:
            assert np.array_equal(a.face_nodes[label], b.face_nodes[label])
        assert b.metadata["semi_axes"] == [a.metadata["radius"]] * 3


# --------------------------------------------------------------------------- volumes
@pytest.mark.parametrize("name", CASES)
def test_cell_volume_hits_requested_fraction(meshes, name):
    mesh = meshes[name]
    c, s, axis, box, _ = CASES[name]
    box_volume = float(np.prod(box))
    vol = hex_volumes(mesh.nodes, mesh.hexes)
    cell = vol[mesh.element_region == CELL].sum()
    assert abs(cell / (c * box_volume) - 1) < 1e-11  # the rescaling's stop (measured: <= 3.4e-12)
    # Independently, by the divergence theorem over the cell-surface quads (x . n = 0 on x_i = 0).
    flux = sum(_ref_face_flux(mesh.nodes[q]) for q in mesh.cell_surface_quads)
    assert flux == pytest.approx(c * box_volume, rel=1e-11)
    assert vol.sum() == pytest.approx(box_volume, rel=1e-13)  # the hexes tile the box
    # The meshed semi-axes: aspect times the transverse one, (pi/6) aspect a^3 slightly above c (faceting).
    semi = np.array(mesh.metadata["semi_axes"])
    assert semi[axis] == pytest.approx(s * semi[(axis + 1) % 3], rel=1e-15)
    assert 1 < (math.pi / 6) * np.prod(semi) / (c * box_volume) < 1.05


def test_faceting_error_converges_quadratically():
    # Before the rescaling the cell volume falls short by the chord error of the bilinear faces, and the
    # quad centres lie inside the spheroid, both O(h^2) with h ~ 1/n: ratio 4 from n to 2n.
    for aspect, box in ((2.0, (1.0, 1.0, 1.0)), (0.5, (1.0, 1.0, 1.0)), (4.0, (1.5, 1.0, 1.0))):
        deficit, depth = [], []
        for n in (4, 8, 16):
            mesh = build_spheroid_mesh("f", 0.05, aspect, 0, n, 1, 1, box)
            deficit.append(-mesh.metadata["cell_volume_error_nominal_radius"])
            centre = mesh.nodes[mesh.cell_surface_quads].mean(axis=1)
            q = ((centre / np.array(mesh.metadata["semi_axes"])) ** 2).sum(axis=1)
            depth.append(np.max(1 - np.sqrt(q)))  # relative radial depth below the spheroid
        for series in (deficit, depth):
            assert all(v > 0 for v in series)
            for coarse, fine in zip(series, series[1:]):
                assert coarse / fine == pytest.approx(4.0, rel=0.06), (aspect, series)


# --------------------------------------------------------------------------- quality
@pytest.mark.parametrize("name", CASES)
def test_no_inverted_or_bad_element(meshes, name):
    mesh = meshes[name]
    floor = CASES[name][4]
    assert gauss_jacobians(mesh.nodes, mesh.hexes).min() > 0  # all 8 Gauss points, all elements
    sj = scaled_jacobian(mesh.nodes, mesh.hexes)
    assert sj.min() >= floor - 1e-9
    assert mesh.metadata["min_scaled_jacobian"] == sj.min()
    # The matrix blocks (radial cones of the box faces) are never the worst part below the sphere's 1/sqrt3.
    assert sj[mesh.element_region == MATRIX].min() >= min(1 / math.sqrt(3), 0.33) - 1e-12
    n_cell, n_matrix = expected_element_counts(N, M, K)
    assert ((mesh.element_region == CELL).sum(), (mesh.element_region == MATRIX).sum()) == (n_cell, n_matrix)


def test_quality_improves_or_holds_with_refinement():
    for name in ("prolate4", "oblate025"):
        c, s, ax, box, floor = CASES[name]
        fine = build_spheroid_mesh(name, c, s, ax, 6, 1, 14, box)
        assert fine.metadata["min_scaled_jacobian"] >= floor


def test_unaimed_blocks_would_invert_and_are_refused(monkeypatch):
    # The sphere's blocks (aimed at a cube's corner) in the compressed box of a prolate cell invert some
    # matrix elements: the mesher refuses such a mesh, naming the arguments.
    monkeypatch.setattr(S, "_aimed_points", lambda r, box, scale=None: (_points(r, box), frozenset()))
    with pytest.raises(ValueError, match=r"aspect=2\.0.*fails the quality check"):
        build_spheroid_mesh("bad", 0.05, 2.0, 0, 4, 1, 10)


# --------------------------------------------------------------------------- boundaries
@pytest.mark.parametrize("name", CASES)
def test_face_sets_are_exact_planes(meshes, name):
    mesh = meshes[name]
    box = CASES[name][3]
    for label in FACE_SETS:
        axis = "xyz".index(label[0])
        value = 0.0 if label[1] == "0" else box[axis]
        on_plane = np.nonzero(mesh.nodes[:, axis] == value)[0]  # exactly
        np.testing.assert_array_equal(mesh.face_nodes[label], on_plane)
    for label in ("x1", "y1", "z1"):
        assert mesh.face_nodes[label].size == (N + 1) ** 2
    assert np.all(mesh.nodes >= 0) and np.all(mesh.nodes <= np.array(box))


@pytest.mark.parametrize("name", CASES)
def test_cell_surface_on_the_spheroid(meshes, name):
    mesh = meshes[name]
    semi = np.array(mesh.metadata["semi_axes"])
    quads, owner = mesh.cell_surface_quads, mesh.cell_surface_element
    assert quads.shape == (3 * N * N, 4)
    # Vertices on the meshed spheroid to round-off.
    q = ((mesh.nodes[np.unique(quads)] / semi) ** 2).sum(axis=1)
    np.testing.assert_allclose(q, 1.0, atol=5e-15)
    assert mesh.metadata["spheroid_max_residual"] < 5e-15
    # Exactly the cell/matrix interface, each quad a face of its cell owner, normal out of the cell.
    assert {tuple(sorted(x)) for x in quads} == interface_faces(mesh)
    assert np.all(mesh.element_region[owner] == CELL)
    facet, _ = cell_quad_geometry(mesh.nodes, quads)
    exact = cell_surface_normals(mesh)
    assert np.all(np.einsum("ki,ki->k", facet, exact) > math.cos(math.radians(2.0)))  # measured < 0.7 deg
    # Cell nodes inside the spheroid, matrix nodes outside.
    Q = ((mesh.nodes / semi) ** 2).sum(axis=1)
    assert Q[mesh.cell_nodes].max() <= 1 + 1e-13
    assert Q[np.unique(mesh.hexes[mesh.element_region == MATRIX])].min() >= 1 - 1e-13


def test_axis_x3_is_axis_x1_permuted():
    # The spheroid along x3 in the box (X3, X2, X1) is the spheroid along x1 in (X1, X2, X3) with the
    # coordinates x1 <-> x3 swapped: the same node set (to gmsh's arc round-off, measured 2e-9) and the same
    # elements.
    from scipy.spatial import cKDTree

    a = build_spheroid_mesh("a", 0.03, 3.0, 0, 4, 1, 6, (1.2, 1.0, 0.9))
    b = build_spheroid_mesh("b", 0.03, 3.0, 2, 4, 1, 6, (0.9, 1.0, 1.2))
    swapped = a.nodes[:, [2, 1, 0]]
    dist, index = cKDTree(b.nodes).query(swapped)
    assert dist.max() < 1e-8 and np.unique(index).size == a.n_nodes == b.n_nodes
    assert {frozenset(index[h]) for h in a.hexes} == {frozenset(h) for h in b.hexes}
    assert np.array_equal(a.element_region, b.element_region)
    assert b.metadata["semi_axes"] == pytest.approx(a.metadata["semi_axes"][::-1], rel=1e-10)  # rescaling jitter
    for la, lb in (("x0", "z0"), ("x1", "z1"), ("y0", "y0"), ("y1", "y1"), ("z0", "x0"), ("z1", "x1")):
        assert set(index[a.face_nodes[la]].tolist()) == set(b.face_nodes[lb].tolist())
    # Region A (facing x1) of the x1-spheroid is region C (facing x3) of the x3-spheroid.
    assert np.bincount(cell_surface_regions(a), minlength=3).tolist() == \
        np.bincount(cell_surface_regions(b), minlength=3)[::-1].tolist()


# --------------------------------------------------------------------------- regions A/B/C
def test_spheroid_normals_analytic():
    semi = np.array([2.0, 1.0, 0.5])
    t = np.linspace(0.05, 1.5, 7)
    p = np.stack([semi[0] * np.cos(t), semi[1] * np.sin(t), np.zeros_like(t)], axis=1)
    n = spheroid_normals(p, semi)
    ref = np.stack([np.cos(t) / semi[0], np.sin(t) / semi[1], np.zeros_like(t)], axis=1)
    np.testing.assert_allclose(n, ref / np.linalg.norm(ref, axis=1, keepdims=True), rtol=1e-14, atol=1e-15)
    # The normal of a point below the surface is the surface's at its radial projection.
    np.testing.assert_allclose(spheroid_normals(0.7 * p, semi), n, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(spheroid_normals(np.eye(3) * semi, semi), np.eye(3), atol=1e-15)


@pytest.mark.parametrize("name", CASES)
def test_regions_by_the_spheroid_normal(meshes, name):
    mesh = meshes[name]
    region = cell_surface_regions(mesh)
    exact = cell_surface_normals(mesh)
    np.testing.assert_allclose(np.linalg.norm(exact, axis=1), 1.0, rtol=1e-14)
    assert np.all(np.einsum("ki,ki->k", exact, mesh.nodes[mesh.cell_surface_quads].mean(axis=1)) > 0)  # outward
    # The analysis' rule (facet normals, netfem.analysis.claims_cell) gives the same regions, except for quads
    # whose exact normal is a near tie between two axes (oblate05: 2 of 48 quads, |n_i| - |n_j| < 0.01).
    facet, area = cell_quad_geometry(mesh.nodes, mesh.cell_surface_quads)
    differ = region != surface_regions(facet)
    top2 = np.sort(np.abs(exact), axis=1)[:, -2:]
    assert np.all(top2[differ, 1] - top2[differ, 0] < 0.02)
    assert differ.mean() <= 0.05
    if CASES[name][1] == 1.0:
        assert not differ.any()
    assert set(region.tolist()) == {0, 1, 2}
    c, s, axis, box, _ = CASES[name]
    by_position = np.argmax(np.abs(mesh.nodes[mesh.cell_surface_quads].mean(axis=1)), axis=1)
    if s == 1.0:
        np.testing.assert_array_equal(region, by_position)  # on a sphere the normal is the position
    else:
        # On a spheroid it is not: the position vector misclassifies part of the surface.
        assert (region != by_position).any()
        # A prolate cell's tip (region facing its axis) is a smaller share of the area than a sphere's third,
        # an oblate cell's flat face a larger one.
        share = area[region == axis].sum() / area.sum()
        assert (share < 1 / 3) if s > 1 else (share > 1 / 3)


# --------------------------------------------------------------------------- arguments
@pytest.mark.parametrize("kwargs, word", [
    ({"aspect": 0.0}, "aspect"),
    ({"aspect": -2.0}, "aspect"),
    ({"aspect": float("nan")}, "aspect"),
    ({"aspect": "long"}, "aspect"),
    ({"axis": 1}, "axis"),
    ({"axis": True}, "axis"),
    ({"box": (1.0, 1.0)}, "box"),
    ({"box": (1.0, 0.0, 1.0)}, "box"),
    ({"box": (1.0, float("inf"), 1.0)}, "box"),
    ({"box": "cube"}, "box"),
    ({"cell_fraction": 0.0}, "cell_fraction"),
    ({"cell_fraction": 0.5}, "cell_fraction"),
    ({"n": 0}, "n must"),
    ({"k": 1.5}, "k must"),
    ({"name": "a/b"}, "name"),
    # Fit: the semi-axis along x1 of aspect 2 at c = 0.1 is 0.914 > 0.9 (unit cube) ...
    ({"cell_fraction": 0.1, "aspect": 2.0}, r"does not fit.*cell_fraction=0\.1, aspect=2\.0.*x1"),
    # ... aspect 4 at c = 0.05: 1.15 (fits the box 1.5 x 1 x 1, CASES) ...
    ({"cell_fraction": 0.05, "aspect": 4.0}, "does not fit"),
    # ... an oblate cell's transverse semi-axes 0.914 at c = 0.1, aspect 0.25.
    ({"cell_fraction": 0.1, "aspect": 0.25}, r"does not fit.*x2"),
    ({"cell_fraction": 0.05, "aspect": 1.0, "box": (1.0, 0.3, 1.0)}, r"does not fit.*x2"),
])
def test_build_rejects_bad_arguments(kwargs, word):
    args = {"name": "s", "cell_fraction": 0.05, "aspect": 2.0, "axis": 0, "n": 4, "m": 1, "k": 2,
            "box": (1.0, 1.0, 1.0), **kwargs}
    with pytest.raises(ValueError, match=word):
        build_spheroid_mesh(**args)


def test_fit_margin():
    # Aspect 4 at 2 % in the unit cube: the long semi-axis 0.849 is within the margin (CASES["prolate4"]).
    semi = semi_axes(0.02, 4.0, 0)
    assert semi[0] == pytest.approx(0.8486, abs=1e-4) and semi[0] <= FIT_MARGIN
    assert semi_axes(0.05, 4.0, 0, (1.5, 1.0, 1.0))[0] <= FIT_MARGIN * 1.5
    # Just inside / just outside the margin.
    c_max = (math.pi / 6) * 4.0 * (FIT_MARGIN / 4.0) ** 3
    build_spheroid_mesh("edge", c_max * (1 - 1e-9), 4.0, 0, 2, 1, 2)
    with pytest.raises(ValueError, match="does not fit"):
        build_spheroid_mesh("edge", c_max * (1 + 1e-9), 4.0, 0, 2, 1, 2)


# --------------------------------------------------------------------------- files
def test_write_read_round_trip(meshes, tmp_path):
    mesh = meshes["prolate4_long_box"]
    write_mesh(mesh, tmp_path / "s.msh")
    back = read_mesh(tmp_path / "s.msh")
    assert np.array_equal(back.nodes, mesh.nodes) and np.array_equal(back.hexes, mesh.hexes)
    assert np.array_equal(back.cell_surface_quads, mesh.cell_surface_quads)
    for label in FACE_SETS:
        assert np.array_equal(back.face_nodes[label], mesh.face_nodes[label])
    assert back.metadata["semi_axes"] == mesh.metadata["semi_axes"]
    np.testing.assert_array_equal(cell_surface_regions(back), cell_surface_regions(mesh))
