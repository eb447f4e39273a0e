"""All-hexahedral mesh of an eighth sphere (the cell) in the unit cube (paper Fig. 1b).

Geometry: the cell is the eighth of a ball of radius r centred at the origin,
inside the cube [0, 1]^3, whose faces x_i = 0 are symmetry planes. Its volume
fraction is c = (pi/6) r^3, so r = (6 c / pi)^(1/3).

Topology (docs/facts.md, "Meshes"): gmsh's built-in kernel with 7 transfinite
blocks --

* an inner block inside the cell with corners O, (ar,0,0), (br,br,0), (gr,gr,gr)
  and their permutations, a = ALPHA, b = BETA, g = GAMMA = ab/(2a - b): the
  choice of g makes the block's three inner faces planar;
* three blocks between the inner block and the sphere, whose octant is split
  into three four-sided patches meeting at (r,r,r)/sqrt(3) (spherical
  surfaces by ``addSurfaceFilling(..., sphereCenterTag=O)``);
* three blocks between the sphere and the cube faces x_i = 1.

With n divisions along block edges, m radially inside the cell and k radially
in the matrix: n^3 + 3 n^2 m cell hexes and 3 n^2 k matrix hexes.

Trilinear hexes facet the sphere, so the meshed cell volume is below the ball's
(-1.7 % at n = 4). Every cell node is a fixed multiple of r (the cell blocks'
transfinite node positions depend on their own boundary only), so the meshed
cell volume scales exactly as r^3: one rescaling r <- r (c / V)^(1/3) hits c to
round-off; a second pass removes what round-off is left.
"""

from __future__ import annotations

import logging
import math
import re
import time

import gmsh
import numpy as np

from netfem.limits import MAX_CELL_FRACTION, MAX_MESH_DIVISIONS

from netfem.mesh._gmsh import gmsh_session
from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh
from netfem.mesh.quality import hex_volumes
from netfem.mesh.summary import mesh_metadata
from netfem.mesh.topology import match_element_faces, orient_hexes

log = logging.getLogger(__name__)

ALPHA = 0.5
BETA = 0.4
GAMMA = ALPHA * BETA / (2.0 * ALPHA - BETA)

#: The paper's meshes (§2.1, §2.2.2): name -> (cell_fraction, n, m, k).
#: Coarse: 112 cell + 480 matrix = 592 hexes (paper: 608, ~112 in the cell);
#: fine: 324 + 1512 = 1836 (paper: 1812).
PAPER_MESHES = {
    "cell05": (0.05, 4, 1, 10),
    "cell10": (0.10, 4, 1, 10),
    "cell15": (0.15, 4, 1, 10),
    "cell10_fine": (0.10, 6, 1, 14),
}

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Relative cell-volume error at which the radius correction stops. gmsh's node
#: positions carry a relative noise of ~1e-13 (the meshed volume jitters by up to
#: ~1e-12 under radius changes of 1e-16), so ask for 1e-11: reached in 2 passes.
_VOLUME_RTOL = 1e-11
_MAX_PASSES = 4


def cell_radius(cell_fraction: float) -> float:
    """Radius of the eighth ball with volume ``cell_fraction`` in the unit cube."""
    return (6.0 * cell_fraction / math.pi) ** (1.0 / 3.0)


def expected_element_counts(n: int, m: int, k: int) -> tuple[int, int]:
    """(cell, matrix) hexahedron counts of the 7-block topology."""
    return n**3 + 3 * n**2 * m, 3 * n**2 * k


def _validate(name, cell_fraction, n, m, k):
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ValueError(f"name must be a plain file name (letters, digits, _ . -), got {name!r}")
    try:
        c = float(cell_fraction)
    except (TypeError, ValueError):
        raise ValueError(f"cell_fraction must be a number, got {cell_fraction!r}") from None
    # r < 1 keeps the ball inside the cube; beyond ~0.4 the matrix blocks get thin (netfem.limits).
    if not (0.0 < c <= MAX_CELL_FRACTION):
        raise ValueError(f"cell_fraction must be in (0, {MAX_CELL_FRACTION}], got {cell_fraction!r}")
    out = []
    for label, v, lo in (("n", n, 1), ("m", m, 1), ("k", k, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{label} must be an integer >= {lo}, got {v!r}")
        if v > MAX_MESH_DIVISIONS:
            raise ValueError(f"{label} must be <= {MAX_MESH_DIVISIONS} (that is already millions of hexes), got {v!r}")
        out.append(int(v))
    return name, c, *out


# --------------------------------------------------------------------------- geometry
def _points(r: float, box=(1.0, 1.0, 1.0)) -> dict[str, tuple[float, float, float]]:
    """Corner points of the 7 blocks: the ball of radius r in the box [0, box_x]x[0, box_y]x[0, box_z]."""
    X, Y, Z = (float(v) for v in box)
    a, b, g = ALPHA * r, BETA * r, GAMMA * r
    s2, s3 = r / math.sqrt(2.0), r / math.sqrt(3.0)
    return {
        "O": (0.0, 0.0, 0.0),
        # inner block
        "A": (a, 0.0, 0.0), "B": (0.0, a, 0.0), "C": (0.0, 0.0, a),
        "AB": (b, b, 0.0), "BC": (0.0, b, b), "AC": (b, 0.0, b),
        "ABC": (g, g, g),
        # sphere
        "Sx": (r, 0.0, 0.0), "Sy": (0.0, r, 0.0), "Sz": (0.0, 0.0, r),
        "Sxy": (s2, s2, 0.0), "Syz": (0.0, s2, s2), "Sxz": (s2, 0.0, s2),
        "Sxyz": (s3, s3, s3),
        # cube (box)
        "Px": (X, 0.0, 0.0), "Py": (0.0, Y, 0.0), "Pz": (0.0, 0.0, Z),
        "Pxy": (X, Y, 0.0), "Pyz": (0.0, Y, Z), "Pxz": (X, 0.0, Z),
        "Pxyz": (X, Y, Z),
    }


# Each block: its 6 faces, each a cycle of 4 corner names.
_BLOCKS = {
    "inner": [("O", "A", "AB", "B"), ("O", "B", "BC", "C"), ("O", "C", "AC", "A"),
              ("A", "AB", "ABC", "AC"), ("B", "AB", "ABC", "BC"), ("C", "AC", "ABC", "BC")],
    "shell_x": [("A", "AB", "ABC", "AC"), ("Sx", "Sxy", "Sxyz", "Sxz"), ("A", "AB", "Sxy", "Sx"),
                ("A", "AC", "Sxz", "Sx"), ("AB", "ABC", "Sxyz", "Sxy"), ("AC", "ABC", "Sxyz", "Sxz")],
    "shell_y": [("B", "AB", "ABC", "BC"), ("Sy", "Sxy", "Sxyz", "Syz"), ("B", "AB", "Sxy", "Sy"),
                ("B", "BC", "Syz", "Sy"), ("AB", "ABC", "Sxyz", "Sxy"), ("BC", "ABC", "Sxyz", "Syz")],
    "shell_z": [("C", "AC", "ABC", "BC"), ("Sz", "Sxz", "Sxyz", "Syz"), ("C", "AC", "Sxz", "Sz"),
                ("C", "BC", "Syz", "Sz"), ("AC", "ABC", "Sxyz", "Sxz"), ("BC", "ABC", "Sxyz", "Syz")],
    "outer_x": [("Sx", "Sxy", "Sxyz", "Sxz"), ("Px", "Pxy", "Pxyz", "Pxz"), ("Sx", "Sxy", "Pxy", "Px"),
                ("Sx", "Sxz", "Pxz", "Px"), ("Sxy", "Sxyz", "Pxyz", "Pxy"), ("Sxz", "Sxyz", "Pxyz", "Pxz")],
    "outer_y": [("Sy", "Sxy", "Sxyz", "Syz"), ("Py", "Pxy", "Pxyz", "Pyz"), ("Sy", "Sxy", "Pxy", "Py"),
                ("Sy", "Syz", "Pyz", "Py"), ("Sxy", "Sxyz", "Pxyz", "Pxy"), ("Syz", "Sxyz", "Pxyz", "Pyz")],
    "outer_z": [("Sz", "Sxz", "Sxyz", "Syz"), ("Pz", "Pxz", "Pxyz", "Pyz"), ("Sz", "Sxz", "Pxz", "Pz"),
                ("Sz", "Syz", "Pyz", "Pz"), ("Sxz", "Sxyz", "Pxyz", "Pxz"), ("Syz", "Sxyz", "Pxyz", "Pyz")],
}
_CELL_BLOCKS = ("inner", "shell_x", "shell_y", "shell_z")
_MATRIX_BLOCKS = ("outer_x", "outer_y", "outer_z")


def _kind(name: str) -> str:
    return "S" if name.startswith("S") else ("P" if name.startswith("P") else "I")


def _divisions(p: str, q: str, n: int, m: int, k: int) -> int:
    kinds = {_kind(p), _kind(q)}
    if kinds == {"I", "S"}:
        return m  # radial, inside the cell
    if kinds == {"S", "P"}:
        return k  # radial, in the matrix
    return n  # along a block edge


def _build_geometry(r: float, n: int, m: int, k: int, box=(1.0, 1.0, 1.0), points=None):
    """Create the 7-block geo model (the unit cube, or ``box``); return (cell volumes, matrix volumes,
    face surfaces). ``points(r, box)`` -> (corner points, faces to fill as Coons patches) replaces
    ``_points`` (netfem.mesh.spheroid_in_box: blocks aimed at the corners of a non-cubic box)."""
    geo = gmsh.model.geo
    xyz, filled = (_points(r, box), frozenset()) if points is None else points(r, box)
    pt = {name: geo.addPoint(*p) for name, p in xyz.items()}
    curves: dict[frozenset, tuple[int, str, str]] = {}

    def curve(p: str, q: str) -> int:
        key = frozenset((p, q))
        if key not in curves:
            if _kind(p) == "S" and _kind(q) == "S":
                tag = geo.addCircleArc(pt[p], pt["O"], pt[q])  # great-circle arc
            else:
                tag = geo.addLine(pt[p], pt[q])
            curves[key] = (tag, p, q)
        tag, start, _ = curves[key]
        return tag if start == p else -tag

    surfaces: dict[frozenset, int] = {}

    def surface(corners: tuple[str, ...]) -> int:
        key = frozenset(corners)
        if key not in surfaces:
            loop = geo.addCurveLoop([curve(corners[i], corners[(i + 1) % 4]) for i in range(4)])
            if all(_kind(c) == "S" for c in corners):
                surfaces[key] = geo.addSurfaceFilling([loop], sphereCenterTag=pt["O"])
            elif key in filled:
                surfaces[key] = geo.addSurfaceFilling([loop])  # a bilinear patch of 4 lines
            else:
                surfaces[key] = geo.addPlaneSurface([loop])  # every other face is planar
        return surfaces[key]

    volumes = {}
    for block, faces in _BLOCKS.items():
        shell = geo.addSurfaceLoop([surface(f) for f in faces])
        volumes[block] = geo.addVolume([shell])
    geo.synchronize()

    mesh = gmsh.model.mesh
    for tag, p, q in curves.values():
        mesh.setTransfiniteCurve(tag, _divisions(p, q, n, m, k) + 1)
    for tag in surfaces.values():
        mesh.setTransfiniteSurface(tag)
        mesh.setRecombine(2, tag)
    for tag in volumes.values():
        mesh.setTransfiniteVolume(tag)
        mesh.setRecombine(3, tag)

    # Boundary surfaces, classified by their corner coordinates.
    face_surfaces: dict[str, list[int]] = {f: [] for f in (*FACE_SETS, "cell_surface")}
    for key, tag in surfaces.items():
        c = np.array([xyz[name] for name in key])
        if all(_kind(name) == "S" for name in key):
            face_surfaces["cell_surface"].append(tag)
            continue
        for axis, label in enumerate("xyz"):
            if np.all(c[:, axis] == 0.0):
                face_surfaces[f"{label}0"].append(tag)
            elif np.all(c[:, axis] == float(box[axis])):
                face_surfaces[f"{label}1"].append(tag)
    cell_vols = [volumes[b] for b in _CELL_BLOCKS]
    matrix_vols = [volumes[b] for b in _MATRIX_BLOCKS]
    gmsh.model.addPhysicalGroup(3, cell_vols, tag=1, name="cell")
    gmsh.model.addPhysicalGroup(3, matrix_vols, tag=2, name="matrix")
    for i, label in enumerate((*FACE_SETS, "cell_surface")):
        gmsh.model.addPhysicalGroup(2, sorted(face_surfaces[label]), tag=10 + i, name=label)
    return cell_vols, matrix_vols, face_surfaces


def _elements(dim: int, entities: list[int], gmsh_type: int, nnode: int) -> np.ndarray:
    blocks = []
    for ent in entities:
        types, _, node_tags = gmsh.model.mesh.getElements(dim, ent)
        for t, nt in zip(types, node_tags):
            if t != gmsh_type:
                raise RuntimeError(f"gmsh produced element type {t} on entity ({dim}, {ent})")
            blocks.append(np.asarray(nt, dtype=np.int64).reshape(-1, nnode))
    return np.concatenate(blocks) if blocks else np.empty((0, nnode), dtype=np.int64)


def _mesh_once(name, c, r, n, m, k, box=(1.0, 1.0, 1.0), points=None) -> tuple[HexMesh, float]:
    """Mesh with radius r (in the unit cube, or ``box``); return the HexMesh and gmsh's min 'minSJ'
    (for reference)."""
    with gmsh_session(name):
        cell_vols, matrix_vols, face_surfaces = _build_geometry(r, n, m, k, box, points)
        gmsh.model.mesh.generate(3)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        tags = np.asarray(tags, dtype=np.int64)
        order = np.argsort(tags, kind="stable")
        tags = tags[order]
        nodes = np.asarray(coords, dtype=np.float64).reshape(-1, 3)[order]
        index = np.full(tags.max() + 1, -1, dtype=np.int64)
        index[tags] = np.arange(tags.size)

        hex_cell = index[_elements(3, cell_vols, 5, 8)]
        hex_matrix = index[_elements(3, matrix_vols, 5, 8)]
        face_nodes = {
            label: np.unique(index[_elements(2, face_surfaces[label], 3, 4)]) for label in FACE_SETS
        }
        cs_quads = index[_elements(2, face_surfaces["cell_surface"], 3, 4)]
        _, el_tags, _ = gmsh.model.mesh.getElements(3)
        qualities = gmsh.model.mesh.getElementQualities(
            np.concatenate([np.asarray(t) for t in el_tags]), "minSJ"
        )
        gmsh_min_sj = float(np.min(qualities))

    if hex_cell.min() < 0 or hex_matrix.min() < 0:
        raise RuntimeError("gmsh returned elements referencing unknown nodes")
    # Cell elements first, then the matrix (a convention read_mesh preserves).
    hexes = np.concatenate([hex_cell, hex_matrix])
    region = np.concatenate(
        [np.full(len(hex_cell), CELL, np.int8), np.full(len(hex_matrix), MATRIX, np.int8)]
    )
    hexes, _ = orient_hexes(nodes, hexes)
    quads, owner = match_element_faces(hexes, cs_quads, region == CELL, "cell_surface")
    mesh = HexMesh(
        name=name, nodes=nodes, hexes=hexes, element_region=region, face_nodes=face_nodes,
        cell_surface_quads=quads, cell_surface_element=owner, cell_fraction=c,
    )
    return mesh, gmsh_min_sj


def build_cell_mesh(name: str, cell_fraction: float, n: int, m: int, k: int) -> HexMesh:
    """All-hex mesh of the eighth-sphere cell in the unit cube, at the exact volume fraction.

    Parameters
    ----------
    name : str
        Mesh name (a plain file name), e.g. ``"cell10"``.
    cell_fraction : float
        Requested cell volume fraction c in (0, 0.4] (cube volume 1).
    n, m, k : int >= 1
        Divisions along block edges, radially in the cell, radially in the matrix.

    Returns
    -------
    HexMesh
        Cell elements first. ``metadata`` holds n, m, k, the nominal radius
        (6c/pi)^(1/3), the meshed radius ``radius`` (after the faceting
        correction), the meshed cell volume and its relative error (and the
        error at the nominal radius, ``cell_volume_error_nominal_radius``), the
        minimum scaled Jacobian (Verdict) overall/cell/matrix, gmsh's own
        min ``minSJ`` and element counts (no timing: the files must be reproducible).

    Raises
    ------
    ValueError
        On a bad argument, or if the mesh would contain an inverted element.
    """
    name, c, n, m, k = _validate(name, cell_fraction, n, m, k)
    t0 = time.perf_counter()
    r0 = cell_radius(c)
    r = r0
    for passes in range(1, _MAX_PASSES + 1):
        mesh, gmsh_min_sj = _mesh_once(name, c, r, n, m, k)
        cell_volume = hex_volumes(mesh.nodes, mesh.hexes)[mesh.element_region == CELL].sum()
        err = cell_volume / c - 1.0
        if passes == 1:
            faceting_error = err  # at the nominal radius: the faceting of the sphere
        if abs(err) <= _VOLUME_RTOL:
            break
        if passes == _MAX_PASSES:  # pragma: no cover - V ~ r^3 converges in 2 passes
            raise RuntimeError(f"cell volume correction did not converge (error {err:.3g})")
        # The cell mesh is r times a fixed mesh: V ~ r^3.
        r = r * (c / cell_volume) ** (1.0 / 3.0)
    if r >= 1.0:  # pragma: no cover - excluded by the cell_fraction bound
        raise ValueError(f"cell_fraction {c} needs a radius {r:.3f} >= 1")
    meta = mesh_metadata(mesh)
    if meta["min_gauss_jacobian"] <= 0.0 or meta["min_scaled_jacobian"] <= 0.0:
        raise ValueError(
            f"mesh {name!r} (cell_fraction={c}, n={n}, m={m}, k={k}) has an inverted element "
            f"(min scaled Jacobian {meta['min_scaled_jacobian']:.3g})"
        )
    n_cell, n_matrix = expected_element_counts(n, m, k)
    if (meta["n_cell_elements"], meta["n_matrix_elements"]) != (n_cell, n_matrix):
        raise RuntimeError(
            f"gmsh produced {meta['n_cell_elements']}+{meta['n_matrix_elements']} hexes, "
            f"expected {n_cell}+{n_matrix}"
        )
    meta.update(
        n=n, m=m, k=k, alpha=ALPHA, beta=BETA, gamma=GAMMA,
        radius_nominal=r0, radius=r, radius_passes=passes,
        cell_volume_error_nominal_radius=faceting_error,
        gmsh_min_sj=gmsh_min_sj, gmsh_version=gmsh.__version__,
    )
    # The time is logged, not stored: metadata go into the file, which must be reproducible.
    log.debug("mesh %s built in %.3f s: %s", name, time.perf_counter() - t0, meta)
    return HexMesh(
        name=mesh.name, nodes=mesh.nodes, hexes=mesh.hexes, element_region=mesh.element_region,
        face_nodes=mesh.face_nodes, cell_surface_quads=mesh.cell_surface_quads,
        cell_surface_element=mesh.cell_surface_element, cell_fraction=c, metadata=meta,
    )
