"""Tests of the cell-in-box hexahedral mesher, its quality measures and its files.

Reference implementations here are slow and written differently from the
package's kernels (shape-function derivatives and the divergence theorem
instead of Verdict's edge vectors and Gauss sums).
"""

from __future__ import annotations

import itertools
import json
import math

import gmsh
import meshio
import numpy as np
import pytest
from mesh_checks import interface_faces

from netfem.cli import main as cli_main
from netfem.mesh import CELL, FACE_SETS, MATRIX
from netfem.mesh.io import MeshFileNotFoundError, read_mesh, write_mesh
from netfem.mesh.quality import gauss_jacobians, hex_volumes, scaled_jacobian
from netfem.mesh.sphere_in_box import (
    PAPER_MESHES,
    build_cell_mesh,
    cell_radius,
    expected_element_counts,
)
from netfem.mesh.topology import HEX_FACES

# --------------------------------------------------------------------------- references
#: Natural coordinates of the 8 nodes (gmsh/VTK order), xi in [-1, 1]^3.
SIGNS = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                  [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)


def ref_jacobian(x8: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """dx/dxi (3x3, columns d/dxi, d/deta, d/dzeta) of the trilinear map at xi."""
    J = np.zeros((3, 3))
    for a in range(8):
        s = SIGNS[a]
        f = 1.0 + s * xi  # the three 1D factors of N_a (times 2)
        grad = 0.125 * np.array([s[0] * f[1] * f[2], f[0] * s[1] * f[2], f[0] * f[1] * s[2]])
        J += np.outer(x8[a], grad)
    return J


def ref_scaled_jacobian(x8: np.ndarray) -> float:
    """Verdict's hex scaled Jacobian as the min over the 8 nodes and the centre of
    det(J with normalised columns), J from shape-function derivatives."""
    vals = []
    for xi in [np.zeros(3), *SIGNS]:
        J = ref_jacobian(x8, xi)
        norms = np.linalg.norm(J, axis=0)
        vals.append(0.0 if np.any(norms == 0) else np.linalg.det(J / norms))
    return min(vals)


def ref_face_flux(x4: np.ndarray) -> float:
    """(1/3) * integral of x . n dA over a bilinear quad (right-hand normal).

    x . (x_s x x_t) is of degree <= 2 in s and t: 2x2 Gauss is exact.
    """
    total = 0.0
    g = 1.0 / math.sqrt(3.0)
    for s, t in itertools.product((-g, g), repeat=2):
        N = 0.25 * np.array([(1 - s) * (1 - t), (1 + s) * (1 - t), (1 + s) * (1 + t), (1 - s) * (1 + t)])
        dNs = 0.25 * np.array([-(1 - t), (1 - t), (1 + t), -(1 + t)])
        dNt = 0.25 * np.array([-(1 - s), -(1 + s), (1 + s), (1 - s)])
        x, xs, xt = N @ x4, dNs @ x4, dNt @ x4
        total += x @ np.cross(xs, xt)
    return total / 3.0


def ref_hex_volume(x8: np.ndarray) -> float:
    """Volume by the divergence theorem over the 6 faces (outward order)."""
    return sum(ref_face_flux(x8[f]) for f in HEX_FACES)


def random_hexes(rng, count: int, distortion: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit cubes under a random affine map plus random nodal perturbations."""
    nodes, hexes = [], []
    for e in range(count):
        A = np.eye(3) + 0.3 * rng.standard_normal((3, 3))
        x = (SIGNS + 1) / 2 @ A.T + distortion * rng.standard_normal((8, 3))
        nodes.append(x)
        hexes.append(np.arange(8) + 8 * e)
    return np.concatenate(nodes), np.array(hexes)


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def meshes():
    return {name: build_cell_mesh(name, *spec) for name, spec in PAPER_MESHES.items()}


ALL = list(PAPER_MESHES)
COARSE = ["cell05", "cell10", "cell15"]


# --------------------------------------------------------------------------- quality kernels
def test_scaled_jacobian_analytic_values():
    # Unit cube: 1. Sheared parallelepiped with edges (1,0,0), (s,1,0), (0,0,1): every
    # corner sees the same normalised triple product 1/sqrt(1+s^2). Mirror image: -1.
    cube = (SIGNS + 1) / 2
    hexes = np.arange(8)[None, :]
    assert scaled_jacobian(cube, hexes)[0] == pytest.approx(1.0, abs=1e-15)
    s = 0.7
    sheared = cube @ np.array([[1, s, 0], [0, 1, 0], [0, 0, 1]], dtype=float).T
    assert scaled_jacobian(sheared, hexes)[0] == pytest.approx(1 / math.sqrt(1 + s * s), abs=1e-14)
    mirrored = cube * np.array([-1.0, 1.0, 1.0])
    assert scaled_jacobian(mirrored, hexes)[0] == pytest.approx(-1.0, abs=1e-15)
    collapsed = cube.copy()
    collapsed[1] = collapsed[0]  # a zero-length edge: Verdict returns 0
    assert scaled_jacobian(collapsed, hexes)[0] == 0.0


def test_quality_kernels_match_references():
    rng = np.random.default_rng(20130201)
    nodes, hexes = random_hexes(rng, 40, distortion=0.15)  # includes some badly shaped ones
    sj = scaled_jacobian(nodes, hexes)
    vol = hex_volumes(nodes, hexes)
    ref_sj = np.array([ref_scaled_jacobian(nodes[h]) for h in hexes])
    ref_vol = np.array([ref_hex_volume(nodes[h]) for h in hexes])
    np.testing.assert_allclose(sj, ref_sj, atol=1e-12)
    np.testing.assert_allclose(vol, ref_vol, rtol=1e-12, atol=1e-14)
    assert np.any(sj < 0.5)  # the sample is not trivially good
    # Gauss-point Jacobians against the reference dx/dxi at (+-1/sqrt3)^3.
    gj = gauss_jacobians(nodes, hexes)
    g = 1 / math.sqrt(3)
    ref_gj = np.array([[np.linalg.det(ref_jacobian(nodes[h], g * SIGNS[q])) for q in range(8)]
                       for h in hexes])
    np.testing.assert_allclose(gj, ref_gj, rtol=1e-12, atol=1e-14)


def test_quality_rejects_bad_input():
    with pytest.raises(ValueError, match="nodes"):
        scaled_jacobian(np.zeros((8, 2)), np.arange(8)[None])
    with pytest.raises(ValueError, match="hexes"):
        scaled_jacobian(np.zeros((8, 3)), np.arange(7)[None])
    with pytest.raises(ValueError, match="outside"):
        scaled_jacobian(np.zeros((8, 3)), np.arange(1, 9)[None])


# --------------------------------------------------------------------------- volumes
@pytest.mark.parametrize("name", ALL)
def test_cell_volume_hits_requested_fraction(meshes, name):
    mesh = meshes[name]
    c = PAPER_MESHES[name][0]
    vol = hex_volumes(mesh.nodes, mesh.hexes)
    # After the r^3 rescaling the error is gmsh's round-off (~1e-13); the target was 1 %.
    assert abs(vol[mesh.element_region == CELL].sum() / c - 1) < 1e-10
    # Independent: divergence theorem over the cell boundary. On the symmetry planes
    # x_i = 0 the integrand x . n vanishes, so only the cell-surface quads contribute --
    # which also checks that they close the cell and point out of it.
    flux = sum(ref_face_flux(mesh.nodes[q]) for q in mesh.cell_surface_quads)
    assert flux == pytest.approx(c, rel=1e-10)
    # The hexes tile the unit cube.
    assert vol.sum() == pytest.approx(1.0, abs=1e-13)
    assert np.all(vol > 0)


def test_faceting_error_converges_quadratically(meshes):
    # At the nominal radius the cell volume falls short by the chord error of the
    # bilinear faces, O(h^2) with h ~ 1/n: coarse (n=4) over fine (n=6) -> (6/4)^2.
    coarse = meshes["cell10"].metadata["cell_volume_error_nominal_radius"]
    fine = meshes["cell10_fine"].metadata["cell_volume_error_nominal_radius"]
    assert coarse < fine < 0
    assert coarse / fine == pytest.approx((6 / 4) ** 2, rel=0.02)


# --------------------------------------------------------------------------- quality of the meshes
@pytest.mark.parametrize("name", ALL)
def test_no_inverted_or_bad_element(meshes, name):
    mesh = meshes[name]
    assert gauss_jacobians(mesh.nodes, mesh.hexes).min() > 0  # all 8 Gauss points, all elements
    sj = scaled_jacobian(mesh.nodes, mesh.hexes)
    # The worst element is the cube-corner one at (1,1,1): two edges in a cube face
    # and its radial edge along the diagonal (1,1,1)/sqrt3, so SJ = 1/sqrt3 exactly.
    assert sj.min() >= 1 / math.sqrt(3) - 1e-12
    assert sj[mesh.element_region == CELL].min() > 0.75
    assert mesh.metadata["min_scaled_jacobian"] == sj.min()


def test_cell_mesh_scales_with_radius(meshes):
    # Every cell node is r times a fixed point set (transfinite blocks depend on their
    # own boundary only): the cell part of cell05 and cell15 coincide after scaling.
    a, b = meshes["cell05"], meshes["cell15"]
    assert np.array_equal(a.hexes, b.hexes)
    cells = a.cell_nodes
    np.testing.assert_allclose(a.nodes[cells] / a.metadata["radius"],
                               b.nodes[cells] / b.metadata["radius"], atol=1e-12)


@pytest.mark.parametrize("name", ALL)
def test_element_counts(meshes, name):
    mesh = meshes[name]
    _, n, m, k = PAPER_MESHES[name]
    n_cell, n_matrix = expected_element_counts(n, m, k)
    assert (mesh.element_region == CELL).sum() == n_cell
    assert (mesh.element_region == MATRIX).sum() == n_matrix
    # Paper (§2.2.2): coarse 608 hexes with ~112 in the cell (Fig. 6: n = 112), fine 1812.
    paper_total = 1812 if name.endswith("fine") else 608
    assert abs(mesh.n_elements / paper_total - 1) < 0.05
    if not name.endswith("fine"):
        assert n_cell == 112


# --------------------------------------------------------------------------- physical groups
@pytest.mark.parametrize("name", ALL)
def test_face_sets_are_exact_planes(meshes, name):
    mesh = meshes[name]
    n = PAPER_MESHES[name][1]
    for label in FACE_SETS:
        axis, value = "xyz".index(label[0]), float(label[1])
        on_plane = np.nonzero(mesh.nodes[:, axis] == value)[0]  # exactly, not approximately
        np.testing.assert_array_equal(mesh.face_nodes[label], on_plane)
    for label in ("x1", "y1", "z1"):
        assert mesh.face_nodes[label].size == (n + 1) ** 2  # one transfinite n x n patch


@pytest.mark.parametrize("name", ALL)
def test_cell_surface(meshes, name):
    mesh = meshes[name]
    r = mesh.metadata["radius"]
    n = PAPER_MESHES[name][1]
    quads, owner = mesh.cell_surface_quads, mesh.cell_surface_element
    assert quads.shape == (3 * n * n, 4)  # three n x n patches
    # Vertices on the sphere of the meshed radius (to round-off).
    dist = np.linalg.norm(mesh.nodes[np.unique(quads)], axis=1)
    np.testing.assert_allclose(dist, r, rtol=1e-13)
    # Exactly the cell/matrix interface, each quad a face of its (cell) owner.
    assert {tuple(sorted(q)) for q in quads} == interface_faces(mesh)
    assert np.all(mesh.element_region[owner] == CELL)
    for q, e in zip(quads, owner):
        assert set(q) <= set(mesh.hexes[e])
        x = mesh.nodes[q]
        normal = np.cross(x[2] - x[0], x[3] - x[1])
        centre = x.mean(axis=0)
        assert normal @ (centre - mesh.nodes[mesh.hexes[e]].mean(axis=0)) > 0  # out of the owner
        assert normal @ centre > 0  # radially outward
    # Cell elements inside the ball, matrix elements outside.
    rad = np.linalg.norm(mesh.nodes, axis=1)
    assert rad[mesh.cell_nodes].max() <= r * (1 + 1e-13)
    matrix_nodes = np.unique(mesh.hexes[mesh.element_region == MATRIX])
    assert rad[matrix_nodes].min() >= r * (1 - 1e-13)


def test_radius_correction(meshes):
    for name in COARSE:
        md = meshes[name].metadata
        assert md["radius_nominal"] == pytest.approx(cell_radius(PAPER_MESHES[name][0]), rel=1e-15)
        # V ~ r^3 -> r = r0 (1 + err0)^(-1/3).
        assert md["radius"] == pytest.approx(
            md["radius_nominal"] * (1 + md["cell_volume_error_nominal_radius"]) ** (-1 / 3), rel=1e-12)


def test_build_is_deterministic(meshes):
    again = build_cell_mesh("cell10", *PAPER_MESHES["cell10"])
    ref = meshes["cell10"]
    for attr in ("nodes", "hexes", "element_region", "cell_surface_quads", "cell_surface_element"):
        assert np.array_equal(getattr(ref, attr), getattr(again, attr)), attr
    assert again.metadata == ref.metadata


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(name="a/b"), "name"),
        (dict(cell_fraction=0.0), "cell_fraction"),
        (dict(cell_fraction=0.6), "cell_fraction"),
        (dict(cell_fraction="x"), "cell_fraction"),
        (dict(n=0), "n must"),
        (dict(m=1.5), "m must"),
        (dict(k=True), "k must"),
    ],
)
def test_build_rejects_bad_arguments(kwargs, word):
    args = dict(name="t", cell_fraction=0.1, n=2, m=1, k=2) | kwargs
    with pytest.raises(ValueError, match=word):
        build_cell_mesh(**args)


# --------------------------------------------------------------------------- files
def _assert_same_mesh(a, b):
    assert a.name == b.name and a.cell_fraction == b.cell_fraction
    for attr in ("nodes", "hexes", "element_region", "cell_surface_quads", "cell_surface_element"):
        x, y = getattr(a, attr), getattr(b, attr)
        assert x.dtype == y.dtype and np.array_equal(x, y), attr
    assert a.face_nodes.keys() == b.face_nodes.keys()
    for label in a.face_nodes:
        assert np.array_equal(a.face_nodes[label], b.face_nodes[label]), label
    assert a.metadata == b.metadata


def test_write_read_round_trip(meshes, tmp_path):
    mesh = meshes["cell15"]
    msh, vtu = tmp_path / "cell15.msh", tmp_path / "cell15.vtu"
    write_mesh(mesh, msh, vtu)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cell15.msh", "cell15.vtu"]  # no temp files
    _assert_same_mesh(mesh, read_mesh(msh))
    assert read_mesh(msh, name="other").name == "other"
    # gmsh itself (an independent reader) sees the nine named groups and all elements.
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(msh))
        names = {gmsh.model.getPhysicalName(d, t): d for d, t in gmsh.model.getPhysicalGroups()}
        assert names == {"cell": 3, "matrix": 3, "cell_surface": 2, **{f: 2 for f in FACE_SETS}}
        types, tags, _ = gmsh.model.mesh.getElements(3)
        assert list(types) == [5] and sum(len(t) for t in tags) == mesh.n_elements
    finally:
        gmsh.finalize()
    v = meshio.read(vtu)
    np.testing.assert_array_equal(v.points, mesh.nodes)
    np.testing.assert_array_equal(v.cells_dict["hexahedron"], mesh.hexes)
    np.testing.assert_array_equal(v.cell_data["region"][0], mesh.element_region)
    np.testing.assert_allclose(v.cell_data["scaled_jacobian"][0], scaled_jacobian(mesh.nodes, mesh.hexes))


def test_read_without_metadata_section(meshes, tmp_path):
    mesh = meshes["cell05"]
    msh = tmp_path / "cell05.msh"
    write_mesh(mesh, msh)
    data = msh.read_bytes()
    msh.write_bytes(data[: data.rindex(b"$NetfemMetadata")])  # a plain MSH file
    back = read_mesh(msh)
    assert back.name == "cell05"
    assert back.cell_fraction == pytest.approx(0.05, rel=1e-10)  # from the meshed volumes
    assert back.metadata["n_elements"] == mesh.n_elements
    assert np.array_equal(back.cell_surface_quads, mesh.cell_surface_quads)


def test_read_errors(meshes, tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        read_mesh(tmp_path / "nope.msh")
    assert issubclass(MeshFileNotFoundError, ValueError)
    garbage = tmp_path / "garbage.msh"
    garbage.write_text("this is not a mesh\n")
    with pytest.raises(ValueError, match="garbage.msh"):
        read_mesh(garbage)
    msh = tmp_path / "cell10.msh"
    write_mesh(meshes["cell10"], msh)
    data = msh.read_bytes()
    truncated = tmp_path / "truncated.msh"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated.msh"):
        read_mesh(truncated)
    renamed = tmp_path / "renamed.msh"
    renamed.write_bytes(data.replace(b'"cell_surface"', b'"cell_surfacX"'))
    with pytest.raises(ValueError, match="missing physical group.*cell_surface"):
        read_mesh(renamed)


def test_cli_mesh(tmp_path, capsys):
    rc = cli_main(["mesh", "--name", "cell10", "--cell-fraction", "0.10", "--n", "2", "--m", "1",
                   "--k", "3", "--out-dir", str(tmp_path), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_elements"] == sum(expected_element_counts(2, 1, 3))
    assert abs(summary["cell_volume_error"]) < 1e-10
    back = read_mesh(tmp_path / "cell10.msh")
    assert back.metadata["n"] == 2 and (tmp_path / "cell10.vtu").is_file()
    rc = cli_main(["mesh", "--name", "bad", "--cell-fraction", "0.9", "--n", "2", "--m", "1",
                   "--k", "3", "--out-dir", str(tmp_path)])
    assert rc == 2 and not (tmp_path / "bad.msh").exists()
