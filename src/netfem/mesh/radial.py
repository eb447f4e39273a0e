"""Structured all-hex meshes around a spherical cell, graded radially: a spherical shell and a large box.

Both meshes fill an octant (symmetry planes x_i = 0) around the eighth of a ball of radius a (the
cell) centred at the origin, with the data model of :class:`HexMesh` (cell elements first, the six
face node sets, the cell-surface quads):

* :func:`shell_mesh` -- the cell inside the concentric shell a ≤ r ≤ b (the verification geometry
  of Lamé's solutions, :mod:`netfem.theory.lame`). Its outer boundary is the sphere r = b; the face
  sets ``x1``, ``y1``, ``z1`` are its three patches (the radial images of the cube faces x_i = 1,
  see below), so that "outer fixed" means every node of ``x1 ∪ y1 ∪ z1``.
* :func:`large_box_mesh` -- the cell in the box [0, L]^3 with L ≥ 15 a (the far field of a
  contracting cell); ``x1``, ``y1``, ``z1`` are the planes x_i = L.

Topology (a cubed sphere): the directions of the octant are the rays through the points v of the
three faces v_d = 1 of the unit cube, parametrised equiangularly, v_j = tan(θ_j) with
θ_j = (π/4) j/n (j = 0..n): 3 n² rays cells. Along every ray the nodes lie at radii
ρ_0(v) < ... < ρ_m = a < ... < ρ_{m+k}(v):

* ρ_0(v) = β a |v|^q: the outer surface of an inner block (β = ``INNER_BETA``, q = ``INNER_ROUNDING``,
  a cube for q = 1, a sphere for q = 0); the inner block maps the grid (tan θ_i, tan θ_j, tan θ_k)
  by X(p) = β a p (|p|/|p|_∞)^(q-1), n³ hexes;
* ρ_1..ρ_m: uniform between ρ_0 and a (the cell's outer layers, 3 n² m hexes);
* ρ_{m+1}..ρ_{m+k}: geometric from a to R(v) (R = b for the shell, L |v| for the box, whose outer
  layer is X = L v exactly): the radial element size grows in proportion to r, by the factor
  (R/a)^(1/k) per layer, so every matrix element has the same shape at every distance (3 n² k hexes).

The cell is therefore n³ + 3 n² m hexes and the matrix 3 n² k, as in the 7-block gmsh mesh
(:mod:`netfem.mesh.sphere_in_box`). Trilinear hexes facet the sphere: the meshed cell volume is below
(π/6) a³ by O(h²); the metadata hold the meshed and exact volumes.
"""

from __future__ import annotations

import math

import numpy as np

from netfem.limits import MAX_MESH_DIVISIONS, MIN_BOX_RATIO  # the far-field box: edge ≥ 15 cell radii
from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh
from netfem.mesh.quality import hex_volumes
from netfem.mesh.summary import mesh_metadata
from netfem.mesh.topology import match_element_faces, orient_hexes

#: Inner-block size over the cell radius on the axes, and its rounding exponent (module docstring):
#: axis points at 0.5 a, the block's corner at 0.5·3^0.25 a = 0.66 a (q = 0.5: min scaled Jacobian 0.73-0.76
#: at n = 2..8, against 0.39-0.61 at q = 0.2-0.35).
INNER_BETA = 0.5
INNER_ROUNDING = 0.5


def _check_divisions(n, m, k):
    out = []
    for label, v in (("n", n), ("m", m), ("k", k)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{label} must be an integer >= 1, got {v!r}")
        if v > MAX_MESH_DIVISIONS:
            raise ValueError(f"{label} must be <= {MAX_MESH_DIVISIONS}, got {v!r}")
        out.append(int(v))
    return out


def _positive(label, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{label} must be a number, got {value!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"{label} must be > 0 and finite, got {value!r}")
    return x


def _grid(n: int) -> np.ndarray:
    """Equiangular cube coordinates tan(θ_j), θ_j = (π/4) j/n, with the end points exactly 0 and 1."""
    q = np.tan(0.25 * math.pi * np.arange(n + 1) / n)
    q[0], q[-1] = 0.0, 1.0
    return q


def _build(name, a, n, m, k, outer_radius, box_edge, cell_fraction) -> HexMesh:
    """The cubed-sphere mesh; ``outer_radius(v)`` (rays (r, 3) → (r,)) gives R(v); ``box_edge``: the
    outer layer is X = box_edge v exactly (a box), else ρ = R(v) (a sphere)."""
    q = _grid(n)
    N = n + 1
    # -- the inner block: grid (i, j, k), node id i N² + j N + k
    I, J, K = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
    p = np.stack([q[I], q[J], q[K]], axis=-1).reshape(-1, 3)
    norm = np.linalg.norm(p, axis=1)
    pmax = p.max(axis=1)
    scale = np.ones_like(norm)
    nz = pmax > 0
    scale[nz] = (norm[nz] / pmax[nz]) ** (INNER_ROUNDING - 1.0)
    inner_nodes = INNER_BETA * a * p * scale[:, None]

    def inner_id(i, j, kk):
        return (i * N + j) * N + kk

    # -- rays: the grid points of the cube faces v_d = 1 (max index n), numbered in grid order
    on_surface = (np.maximum(np.maximum(I, J), K) == n).ravel()
    ray_grid = np.nonzero(on_surface)[0]                      # inner-block ids of the ray roots
    ray_of = np.full(N**3, -1, dtype=np.int64)
    ray_of[ray_grid] = np.arange(ray_grid.size)
    v = p[ray_grid]                                           # (n_rays, 3), one component exactly 1
    vn = np.linalg.norm(v, axis=1)
    rho0 = INNER_BETA * a * vn**INNER_ROUNDING
    R = outer_radius(v, vn)
    layers = m + k
    rho = np.empty((ray_grid.size, layers + 1))
    t_cell = np.arange(m + 1) / m
    rho[:, : m + 1] = rho0[:, None] + (a - rho0)[:, None] * t_cell[None, :]
    rho[:, m] = a
    t_mat = np.arange(1, k + 1) / k
    rho[:, m + 1:] = a * (R[:, None] / a) ** t_mat[None, :]
    ray_nodes = rho[:, 1:, None] * (v / vn[:, None])[:, None, :]   # (n_rays, layers, 3), layers 1..m+k
    if box_edge is not None:
        ray_nodes[:, -1] = box_edge * v
    n_inner = N**3
    nodes = np.concatenate([inner_nodes, ray_nodes.reshape(-1, 3)])

    def ray_node_id(grid_id, layer):
        """Node id of layer ``layer`` (0..m+k) on the ray rooted at inner-block node ``grid_id``."""
        r = ray_of[grid_id]
        return np.where(layer == 0, grid_id, n_inner + r * layers + (layer - 1))

    # -- hexes: inner block (cell), then the three patches layer by layer
    i, j, kk = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij"))
    inner_hexes = np.column_stack([
        inner_id(i, j, kk), inner_id(i + 1, j, kk), inner_id(i + 1, j + 1, kk), inner_id(i, j + 1, kk),
        inner_id(i, j, kk + 1), inner_id(i + 1, j, kk + 1), inner_id(i + 1, j + 1, kk + 1),
        inner_id(i, j + 1, kk + 1)])
    s, t = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    quads = []
    for d in range(3):  # patch v_d = 1: the other two grid indices run over (s, t)
        idx = [None, None, None]
        others = [e for e in range(3) if e != d]

        def gid(ds, dt):
            idx[d] = np.full(s.size, n)
            idx[others[0]] = s + ds
            idx[others[1]] = t + dt
            return inner_id(*idx)

        quads.append(np.column_stack([gid(0, 0), gid(1, 0), gid(1, 1), gid(0, 1)]))
    quads = np.concatenate(quads)                             # (3 n², 4) ray roots
    cell_layers, matrix_layers = [], []
    for layer in range(layers):
        lo = ray_node_id(quads, np.int64(layer))
        hi = ray_node_id(quads, np.int64(layer + 1))
        (cell_layers if layer < m else matrix_layers).append(np.concatenate([lo, hi], axis=1))
    hex_cell = np.concatenate([inner_hexes] + cell_layers).astype(np.int64)
    hex_matrix = np.concatenate(matrix_layers).astype(np.int64)
    hexes = np.concatenate([hex_cell, hex_matrix])
    region = np.concatenate([np.full(len(hex_cell), CELL, np.int8), np.full(len(hex_matrix), MATRIX, np.int8)])
    hexes, _ = orient_hexes(nodes, hexes)

    face_nodes = {}
    outer_ids = n_inner + np.arange(ray_grid.size) * layers + (layers - 1)
    for axis, label in enumerate("xyz"):
        face_nodes[f"{label}0"] = np.nonzero(nodes[:, axis] == 0.0)[0].astype(np.int64)
        # the outer patch facing +x_i: rays with v_i = 1 (on a box: the plane x_i = L)
        face_nodes[f"{label}1"] = np.sort(outer_ids[v[:, axis] == 1.0]).astype(np.int64)
    cell_surface = ray_node_id(quads, np.int64(m))
    cs_quads, cs_owner = match_element_faces(hexes, cell_surface, region == CELL, "cell_surface")
    mesh = HexMesh(name=name, nodes=nodes, hexes=hexes, element_region=region,
                   face_nodes={key: face_nodes[key] for key in FACE_SETS}, cell_surface_quads=cs_quads,
                   cell_surface_element=cs_owner, cell_fraction=cell_fraction)
    return mesh


def _finish(mesh: HexMesh, kind: str, exact_cell: float, exact_total: float, extra: dict) -> HexMesh:
    """Quality checks and metadata (plain JSON types); ValueError on an inverted element."""
    meta = mesh_metadata(mesh)
    if meta["min_gauss_jacobian"] <= 0.0 or meta["min_scaled_jacobian"] <= 0.0:
        raise ValueError(f"mesh {mesh.name!r} ({kind}, {extra}) has an inverted element "
                         f"(min scaled Jacobian {meta['min_scaled_jacobian']:.3g})")
    vol = hex_volumes(mesh.nodes, mesh.hexes)
    cell = mesh.element_region == CELL
    meta.update(extra)
    meta.update(
        generator=f"netfem.mesh.radial.{kind}", inner_beta=INNER_BETA, inner_rounding=INNER_ROUNDING,
        cell_volume_exact=exact_cell, total_volume_exact=exact_total,
        # relative to the exact ball (meshed minus exact over exact; the faceting error, O(h²))
        cell_volume_error=float(vol[cell].sum() / exact_cell - 1.0),
        total_volume_error=float(vol.sum() / exact_total - 1.0),
    )
    return HexMesh(name=mesh.name, nodes=mesh.nodes, hexes=mesh.hexes, element_region=mesh.element_region,
                   face_nodes=mesh.face_nodes, cell_surface_quads=mesh.cell_surface_quads,
                   cell_surface_element=mesh.cell_surface_element, cell_fraction=mesh.cell_fraction,
                   metadata=meta)


def shell_mesh(name: str, a: float, b: float, n: int, m: int, k: int) -> HexMesh:
    """The eighth of a ball of radius a (cell) in the concentric shell a ≤ r ≤ b (matrix), all hex.

    Parameters
    ----------
    name : mesh name.
    a, b : cell radius and outer radius, 0 < a < b (length units of the mesh).
    n, m, k : ints ≥ 1: divisions along the 90° arcs, radially in the cell's outer layer, radially in
        the matrix (geometric, growth (b/a)^(1/k) per layer).

    Returns
    -------
    HexMesh
        ``face_nodes["x1"|"y1"|"z1"]``: the nodes of the outer sphere's three patches (module
        docstring); ``cell_fraction`` = a³/b³ (the ball's share of the shell octant);
        ``metadata``: the quality figures of :func:`netfem.mesh.summary.mesh_metadata`, the exact
        volumes (π/6) a³ and (π/6) b³ and the meshed volumes' relative errors, a, b, n, m, k and
        the radial growth factor.
    """
    a, b = _positive("a", a), _positive("b", b)
    if not b > a / INNER_BETA:
        raise ValueError(f"b must be > {1 / INNER_BETA:g} a = {a / INNER_BETA:g}, got {b}")
    n, m, k = _check_divisions(n, m, k)
    mesh = _build(name, a, n, m, k, lambda v, vn: np.full(v.shape[0], b), None, (a / b) ** 3)
    return _finish(mesh, "shell_mesh", math.pi / 6 * a**3, math.pi / 6 * b**3,
                   dict(a=a, b=b, n=n, m=m, k=k, radial_growth=(b / a) ** (1.0 / k)))


def large_box_mesh(name: str, a: float, L: float, n: int, m: int, k: int) -> HexMesh:
    """The eighth of a ball of radius a (cell) in the box [0, L]^3 (matrix), L ≥ 15 a, all hex.

    Along each ray the matrix elements grow geometrically from the cell surface to the box face,
    by the factor (L |v| / a)^(1/k) per layer (between (L/a)^(1/k) on the axes and (√3 L/a)^(1/k)
    on the diagonal).

    Returns
    -------
    HexMesh
        ``face_nodes``: the planes x_i = 0 and x_i = L; ``cell_fraction`` = (π/6) a³/L³;
        ``metadata`` as :func:`shell_mesh`'s, with L and the axial growth factor.
    """
    a, L = _positive("a", a), _positive("L", L)
    if not L >= MIN_BOX_RATIO * a:
        raise ValueError(f"L must be >= {MIN_BOX_RATIO:g} a = {MIN_BOX_RATIO * a:g} (the far field), got {L}")
    n, m, k = _check_divisions(n, m, k)
    mesh = _build(name, a, n, m, k, lambda v, vn: L * vn, L, math.pi / 6 * a**3 / L**3)
    return _finish(mesh, "large_box_mesh", math.pi / 6 * a**3, L**3,
                   dict(a=a, L=L, n=n, m=m, k=k, radial_growth=(L / a) ** (1.0 / k)))
