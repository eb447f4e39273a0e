"""All-hexahedral mesh of an eighth spheroid (the cell) in a box: the sphere mesh, stretched.

Geometry: the cell is the eighth of a spheroid centred at the origin, with semi-axis
``aspect * a`` along its symmetry axis (x1 for ``axis=0``, x3 for ``axis=2``) and ``a`` along the
two others (prolate for aspect > 1, oblate for aspect < 1), inside the box
[0, X1] x [0, X2] x [0, X3] whose faces x_i = 0 are symmetry planes. Its volume fraction is
c = (pi/6) aspect a^3 / (X1 X2 X3) (the eighth spheroid over the eighth box).

Construction: a spheroid is an affinely stretched sphere, and a transfinite block mesh is
affine-covariant (its nodes are fixed linear combinations of its boundary's, and lines and
great-circle arcs map to lines and ellipse arcs). So the 7-block topology of
:mod:`netfem.mesh.sphere_in_box` is meshed by gmsh (built-in kernel, spherical patches by
``sphereCenterTag``) for the ball of radius a in the *compressed* box (X_axis / aspect along the
axis), and every node is then mapped by x_axis <- aspect * x_axis: the ball goes to the spheroid,
the compressed box to the box; the nodes of the faces x_i = X_i are then set to X_i exactly (undoing
the round-off of (X/aspect)*aspect). The map has a positive determinant, so no element changes the
sign of its Jacobian at any Gauss point.

The sphere mesh's blocks aim at the cube's corner (1,1,1); in the compressed box of a spheroid they
would invert (tested: aspect 2 at c = 0.05 gives a min scaled Jacobian of -0.87). So, unless the cell
is a sphere in a cube, the blocks are re-aimed (``_aimed_points``): the three patches of the sphere are
the radial projections of the three box faces, every matrix block is the radial cone of one box face
(valid for any box), and the inner block is shrunk towards an unstretched block. With aspect = 1 in a
cube the mesh *is* the sphere mesh, bit for bit (the map is the identity and the points are the same).

Cell volume: the cell nodes are a times a fixed point set, so the meshed cell volume is
aspect * a^3 * const, and the rescaling a <- a (V / V_mesh)^(1/3) of the sphere mesh hits the target
to round-off in two passes. Cell-surface nodes lie on the meshed spheroid exactly (to round-off);
the faceting error between them is O(h^2) (volume deficit before the rescaling at n = 2, 4, 8, 16:
-8.8, -2.3, -0.58, -0.15 % at aspect 2).

Fit: every semi-axis must leave a matrix layer, semi-axis_i <= ``FIT_MARGIN`` * X_i (0.9).
E.g. aspect 4 at c = 0.02 in the unit cube has the long semi-axis 0.849 (fits); at c = 0.05 it is
1.15 and needs X1 >= 1.45 (an elongated box; c is per box volume, so the cell grows with it).

Cell-surface regions (Fig. 8): :func:`cell_surface_normals` gives each cell-surface quad the
outward unit normal of the *spheroid* (the gradient (x_i / a_i^2) normalised, at the quad centre:
the gradient of the quadratic form is homogeneous, so this is the spheroid's normal at the centre's
radial projection), and :func:`cell_surface_regions` the region A/B/C of the axis its largest
component points along -- the rule of :mod:`netfem.analysis.claims_cell`, which takes the quad's
facet normal instead (the two normals differ by < 1 degree on the tested meshes, the regions only at
near ties between two axes; on a spheroid neither is the position vector).
"""

from __future__ import annotations

import logging
import math
import time

import gmsh
import numpy as np

from netfem.mesh.model import CELL, HexMesh
from netfem.mesh.quality import hex_volumes
from netfem.mesh.sphere_in_box import (
    ALPHA, BETA, GAMMA, _MAX_PASSES, _VOLUME_RTOL, _mesh_once, _validate, expected_element_counts,
)
from netfem.mesh.summary import mesh_metadata

log = logging.getLogger(__name__)

#: Largest semi-axis over the box edge along it: the cell must leave a matrix layer of >= 10 %.
FIT_MARGIN = 0.9
#: Supported symmetry axes of the spheroid: x1 (0) or x3 (2).
AXES = (0, 2)
#: Exponent of the inner block's shrinking towards an unstretched block (``_aimed_points``).
INNER_SHRINK = 0.5

_FACE_OF_AXIS = ("x1", "y1", "z1")


def semi_axes(cell_fraction: float, aspect: float, axis: int, box=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Semi-axes (a_1, a_2, a_3) of the eighth spheroid with volume fraction ``cell_fraction`` in ``box``."""
    a = (6.0 * cell_fraction * float(np.prod(box)) / (math.pi * aspect)) ** (1.0 / 3.0)
    out = np.full(3, a)
    out[axis] = aspect * a
    return out


def _validate_shape(aspect, axis, box):
    try:
        s = float(aspect)
    except (TypeError, ValueError):
        raise ValueError(f"aspect must be a number, got {aspect!r}") from None
    if not (math.isfinite(s) and s > 0.0):
        raise ValueError(f"aspect must be > 0 and finite, got {aspect!r}")
    if isinstance(axis, bool) or axis not in AXES:
        raise ValueError(f"axis must be 0 (x1) or 2 (x3), got {axis!r}")
    try:
        b = tuple(float(v) for v in box)
    except (TypeError, ValueError):
        raise ValueError(f"box must be three positive numbers, got {box!r}") from None
    if len(b) != 3 or not all(math.isfinite(v) and v > 0.0 for v in b):
        raise ValueError(f"box must be three positive numbers, got {box!r}")
    return s, int(axis), b


def spheroid_normals(points, semi) -> np.ndarray:
    """Outward unit normals (k, 3) of the spheroid x.diag(1/semi^2).x = const through (or radially
    above/below) ``points`` (k, 3): (x_i / a_i^2) normalised."""
    g = np.asarray(points, dtype=np.float64) / np.asarray(semi, dtype=np.float64) ** 2
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def cell_surface_normals(mesh: HexMesh) -> np.ndarray:
    """Outward unit normal of the spheroid (``mesh.metadata['semi_axes']``) at each cell-surface quad's
    centre, (n_quads, 3)."""
    centre = mesh.nodes[np.asarray(mesh.cell_surface_quads)].mean(axis=1)
    return spheroid_normals(centre, mesh.metadata["semi_axes"])


def cell_surface_regions(mesh: HexMesh) -> np.ndarray:
    """Region index per cell-surface quad (0 = A, 1 = B, 2 = C): the axis along which the spheroid's
    outward normal at the quad centre has its largest component (ties: the earlier region)."""
    return np.argmax(np.abs(cell_surface_normals(mesh)), axis=1)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _aimed_points(r: float, box, scale=(1.0, 1.0, 1.0)):
    """Corner points of the 7 blocks for the ball of radius r in the (compressed) ``box``, for the
    stretch ``scale`` that maps them to the spheroid. Returns (points, faces to fill).

    * The patches of the sphere are the radial projections of the box faces (the split points lie
      on the rays to the box corner and the box edges' ends): every matrix block is the radial cone
      of one box face, valid for any box, and every block face containing rays from O is planar.
    * The inner block's corners lie on the same rays, at t times the sphere point, with
      t = t0 (min(scale) / |scale * u|)^INNER_SHRINK (u the ray's unit vector, t0 = ALPHA on the
      axes, sqrt(2) BETA and sqrt(3) GAMMA on the diagonals: the sphere mesh's). INNER_SHRINK = 0 is
      the plain affine image of the sphere's inner block, 1 the sphere's inner block unstretched
      (a block as long along the axis as across it); 0.5 sits between, the inner block stretched by
      sqrt(aspect). Measured at n = 4, c = 0.01-0.02: the cell's min scaled Jacobian at aspect 4 rises
      from 0.125 (affine) to 0.19, at 0.25 from 0.29 to 0.37 (0.5-1 give the same within 0.01). For a
      sphere (scale 1) these are the sphere mesh's points. The three inner faces of the inner
      block are not planar: bilinear (Coons) patches of their four lines.
    """
    X, Y, Z = (float(v) for v in box)
    d = np.asarray(scale, dtype=np.float64)
    shortest = float(d.min())
    xyz = {"O": (0.0, 0.0, 0.0)}
    axes = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}
    corner = {"x": X, "y": Y, "z": Z}
    t0 = {1: ALPHA, 2: math.sqrt(2.0) * BETA, 3: math.sqrt(3.0) * GAMMA}
    inner = {"x": "A", "y": "B", "z": "C", "xy": "AB", "yz": "BC", "xz": "AC", "xyz": "ABC"}
    for keys, label in inner.items():
        u = _unit(sum(corner[c] * axes[c] for c in keys))
        t = t0[len(keys)] * (shortest / float(np.linalg.norm(d * u))) ** INNER_SHRINK
        xyz[label] = tuple(t * r * u)
        xyz["S" + keys] = tuple(r * u)
        xyz["P" + keys] = tuple(corner[c] if c in keys else 0.0 for c in "xyz")
    filled = frozenset({frozenset(("A", "AB", "ABC", "AC")), frozenset(("B", "AB", "ABC", "BC")),
                        frozenset(("C", "AC", "ABC", "BC"))})
    return xyz, filled


def _stretch(mesh: HexMesh, scale: np.ndarray, box) -> np.ndarray:
    nodes = mesh.nodes * scale[None, :]
    for i, label in enumerate(_FACE_OF_AXIS):
        nodes[mesh.face_nodes[label], i] = box[i]  # exact planes x_i = X_i
    return nodes


def build_spheroid_mesh(name: str, cell_fraction: float, aspect: float, axis: int, n: int, m: int, k: int,
                        box=(1.0, 1.0, 1.0)) -> HexMesh:
    """All-hex mesh of the eighth-spheroid cell in ``box``, at the exact volume fraction.

    Parameters
    ----------
    name : str
        Mesh name (a plain file name).
    cell_fraction : float
        Cell volume over box volume, in (0, 0.4].
    aspect : float > 0
        Semi-axis along ``axis`` over the two others (1: the sphere; > 1 prolate; < 1 oblate).
    axis : 0 or 2
        The spheroid's symmetry axis: x1 or x3.
    n, m, k : int >= 1
        Divisions as in :func:`netfem.mesh.sphere_in_box.build_cell_mesh`.
    box : three floats > 0
        Box edges (X1, X2, X3); every semi-axis must be <= ``FIT_MARGIN`` times the box edge along it.

    Returns
    -------
    HexMesh
        Cell elements first; ``metadata`` as the sphere mesh's plus ``aspect``, ``axis``, ``box``,
        ``semi_axes`` (meshed), ``semi_axes_nominal``, ``radius`` (the meshed transverse semi-axis),
        ``spheroid_max_residual`` (max |sum x_i^2/a_i^2 - 1| over the cell-surface nodes).

    Raises
    ------
    ValueError
        On a bad argument (naming it), a cell that does not fit, or a mesh with a non-positive
        Jacobian at a Gauss point or a non-positive scaled Jacobian.
    """
    name, c, n, m, k = _validate(name, cell_fraction, n, m, k)
    s, axis, box = _validate_shape(aspect, axis, box)
    nominal = semi_axes(c, s, axis, box)
    for i in range(3):
        if nominal[i] > FIT_MARGIN * box[i]:
            raise ValueError(
                f"cell does not fit: cell_fraction={c}, aspect={s} give the semi-axis {nominal[i]:.4g} along "
                f"x{i + 1}, more than {FIT_MARGIN} x the box edge {box[i]:.4g} (box={box}); "
                f"lower cell_fraction or enlarge the box"
            )
    t0 = time.perf_counter()
    scale = np.ones(3)
    scale[axis] = s
    compressed = tuple(box[i] / scale[i] for i in range(3))
    if s == 1.0:
        compressed = box  # the sphere: no map at all (bit for bit the sphere mesh)
    # A sphere in a cube keeps the sphere mesh's blocks; anything else gets blocks aimed at its box.
    if s == 1.0 and box[0] == box[1] == box[2]:
        points = None
    else:
        def points(r_, box_):
            return _aimed_points(r_, box_, scale)
    target = c * float(np.prod(box))
    r0 = float(nominal[(axis + 1) % 3])
    r = r0
    for passes in range(1, _MAX_PASSES + 1):
        mesh, gmsh_min_sj = _mesh_once(name, c, r, n, m, k, compressed, points)
        nodes = _stretch(mesh, scale, box) if s != 1.0 else mesh.nodes
        cell_volume = hex_volumes(nodes, mesh.hexes)[mesh.element_region == CELL].sum()
        err = cell_volume / target - 1.0
        if passes == 1:
            faceting_error = err
        if abs(err) <= _VOLUME_RTOL:
            break
        if passes == _MAX_PASSES:  # pragma: no cover - V ~ r^3 converges in 2 passes
            raise RuntimeError(f"cell volume correction did not converge (error {err:.3g})")
        r = r * (target / cell_volume) ** (1.0 / 3.0)
    semi = r * scale
    if np.any(semi >= np.asarray(box)):  # pragma: no cover - excluded by FIT_MARGIN for n >= 1
        raise ValueError(f"cell does not fit: meshed semi-axes {semi} reach the box {box} (cell_fraction={c})")
    out = HexMesh(
        name=mesh.name, nodes=nodes, hexes=mesh.hexes, element_region=mesh.element_region,
        face_nodes=mesh.face_nodes, cell_surface_quads=mesh.cell_surface_quads,
        cell_surface_element=mesh.cell_surface_element, cell_fraction=c,
    )
    meta = mesh_metadata(out)
    if meta["min_gauss_jacobian"] <= 0.0 or meta["min_scaled_jacobian"] <= 0.0:
        raise ValueError(
            f"mesh {name!r} (cell_fraction={c}, aspect={s}, axis={axis}, box={box}, n={n}, m={m}, k={k}) "
            f"fails the quality check: min Gauss-point Jacobian {meta['min_gauss_jacobian']:.3g}, "
            f"min scaled Jacobian {meta['min_scaled_jacobian']:.3g} (both must be > 0)"
        )
    n_cell, n_matrix = expected_element_counts(n, m, k)
    if (meta["n_cell_elements"], meta["n_matrix_elements"]) != (n_cell, n_matrix):  # pragma: no cover
        raise RuntimeError(f"gmsh produced {meta['n_cell_elements']}+{meta['n_matrix_elements']} hexes, "
                           f"expected {n_cell}+{n_matrix}")
    surf = np.unique(out.cell_surface_quads)
    residual = np.abs(((nodes[surf] / semi) ** 2).sum(axis=1) - 1.0).max()
    meta.update(
        n=n, m=m, k=k, alpha=ALPHA, beta=BETA, gamma=GAMMA,
        aspect=s, axis=axis, box=list(box),
        semi_axes=[float(v) for v in semi], semi_axes_nominal=[float(v) for v in nominal],
        radius_nominal=r0, radius=float(r), radius_passes=passes,
        cell_volume=float(cell_volume), cell_volume_error=float(err),
        cell_volume_error_nominal_radius=float(faceting_error),
        spheroid_max_residual=float(residual),
        gmsh_min_sj=gmsh_min_sj, gmsh_version=gmsh.__version__,
    )
    if s != 1.0:  # the radial figures of mesh_metadata describe a sphere
        meta["radius_mesh"] = meta["radius_mesh_max_deviation"] = None
    log.debug("spheroid mesh %s built in %.3f s: %s", name, time.perf_counter() - t0, meta)
    return HexMesh(
        name=out.name, nodes=nodes, hexes=out.hexes, element_region=out.element_region,
        face_nodes=out.face_nodes, cell_surface_quads=out.cell_surface_quads,
        cell_surface_element=out.cell_surface_element, cell_fraction=c, metadata=meta,
    )
