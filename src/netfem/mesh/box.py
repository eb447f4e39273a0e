"""Structured (optionally distorted) box meshes for tests and checks, as :class:`HexMesh`.

``box_mesh((nx, ny, nz))`` fills [0, L1]×[0, L2]×[0, L3] with nx·ny·nz hex8
elements in gmsh node order. ``distortion`` moves every node by a random
amount up to ``distortion × h`` along each axis, except along an axis on
whose bounding planes the node lies: faces stay planar and edges straight,
so the paper's boundary conditions still describe a homogeneous state, while
every element becomes a general (non-parallelepiped) hexahedron.
``cell_radius`` > 0 marks the elements whose centroid lies within that
distance of the origin as CELL (a voxel "eighth sphere" for rigid-cell tests
before the gmsh meshes exist).
"""

from __future__ import annotations

import numpy as np

from netfem.geometry.hex8 import HEX_FACES, reference_gradients
from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh



def box_mesh(divisions=(2, 2, 2), size=(1.0, 1.0, 1.0), distortion: float = 0.0, seed: int = 0,
             cell_radius: float = 0.0, name: str | None = None) -> HexMesh:
    """A structured hex8 mesh of a box with its six face node sets.

    Parameters
    ----------
    divisions : (nx, ny, nz) ints ≥ 1.
    size : (L1, L2, L3) floats > 0.
    distortion : float in [0, 0.3]: maximum random node shift per axis, in element sizes.
    seed : seed of the random shifts (same seed → same mesh).
    cell_radius : elements with centroid within this distance of the origin are CELL.
    name : mesh name (default ``box-{nx}x{ny}x{nz}``).
    """
    div = tuple(int(d) for d in np.broadcast_to(np.asarray(divisions), (3,)))
    if min(div) < 1:
        raise ValueError(f"divisions must be >= 1, got {divisions}")
    size = np.asarray(np.broadcast_to(np.asarray(size, dtype=np.float64), (3,)), dtype=np.float64)
    if not np.all(size > 0):
        raise ValueError(f"size must be > 0, got {size}")
    if not 0.0 <= distortion <= 0.3:
        raise ValueError(f"distortion must lie in [0, 0.3], got {distortion}")
    nx, ny, nz = div
    axes = [np.linspace(0.0, size[i], div[i] + 1) for i in range(3)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])

    def nid(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    hexes = np.column_stack([
        nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k),
        nid(i, j, k + 1), nid(i + 1, j, k + 1), nid(i + 1, j + 1, k + 1), nid(i, j + 1, k + 1),
    ]).astype(np.int64)

    on_min = np.isclose(nodes, 0.0, atol=1e-12 * size.max())
    on_max = np.isclose(nodes, size[None, :], atol=1e-12 * size.max())
    if distortion > 0:
        rng = np.random.default_rng(seed)
        h = size / np.asarray(div)
        shift = rng.uniform(-distortion, distortion, nodes.shape) * h[None, :]
        shift[on_min | on_max] = 0.0
        nodes = nodes + shift

    region = np.full(hexes.shape[0], MATRIX, dtype=np.int8)
    if cell_radius > 0:
        centroid = nodes[hexes].mean(axis=1)
        region[np.linalg.norm(centroid, axis=1) < cell_radius] = CELL
    face_nodes = {}
    for key in FACE_SETS:
        axis = "xyz".index(key[0])
        mask = on_min[:, axis] if key[1] == "0" else on_max[:, axis]
        face_nodes[key] = np.nonzero(mask)[0].astype(np.int64)
    quads, owner = _cell_surface(hexes, region)
    vol = _hex_volumes(nodes, hexes)
    return HexMesh(
        name=name or f"box-{nx}x{ny}x{nz}",
        nodes=nodes,
        hexes=hexes,
        element_region=region,
        face_nodes=face_nodes,
        cell_surface_quads=quads,
        cell_surface_element=owner,
        cell_fraction=float(vol[region == CELL].sum() / vol.sum()),
        metadata={"generator": "netfem.mesh.box", "divisions": list(div), "distortion": distortion,
                  "seed": seed, "cell_radius": cell_radius},
    )


def _cell_surface(hexes, region):
    """Faces between a CELL and a MATRIX element, oriented out of the cell."""
    faces = hexes[:, HEX_FACES]  # (n_el, 6, 4)
    keys = {}
    for e in range(hexes.shape[0]):
        for f in range(6):
            keys.setdefault(tuple(sorted(faces[e, f])), []).append((e, f))
    quads, owner = [], []
    for pair in keys.values():
        if len(pair) == 2:
            (e0, f0), (e1, f1) = pair
            if region[e0] == CELL and region[e1] == MATRIX:
                quads.append(faces[e0, f0]); owner.append(e0)
            elif region[e1] == CELL and region[e0] == MATRIX:
                quads.append(faces[e1, f1]); owner.append(e1)
    return (np.array(quads, dtype=np.int64).reshape(-1, 4), np.array(owner, dtype=np.int64))


def _hex_volumes(nodes, hexes):
    _, wdet = reference_gradients(nodes, hexes)
    return wdet.sum(axis=1)
