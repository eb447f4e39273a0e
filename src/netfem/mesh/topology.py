"""Face topology of 8-node hexahedra (gmsh/VTK order).

``HEX_FACES[f]`` lists the local nodes of face f ordered so that the
right-hand normal points *out of* a positively oriented element.
"""

from __future__ import annotations

import numpy as np

from netfem.geometry.hex8 import HEX_FACES
from netfem.mesh.quality import gauss_jacobians

#: Mirror permutation: reverses the orientation of a hex, keeping its topology.
_MIRROR = np.array([0, 3, 2, 1, 4, 7, 6, 5], dtype=np.int64)


def orient_hexes(nodes: np.ndarray, hexes: np.ndarray) -> tuple[np.ndarray, int]:
    """Mirror every negatively oriented hex; return (hexes, number flipped).

    The orientation is read from the sum of the Gauss-point Jacobians (the
    signed volume). Elements whose Jacobians change sign inside are left for
    the caller's quality check to reject.
    """
    hexes = np.array(hexes, dtype=np.int64, copy=True)
    flip = gauss_jacobians(nodes, hexes).sum(axis=1) < 0.0
    hexes[flip] = hexes[flip][:, _MIRROR]
    return hexes, int(flip.sum())


def _face_key(quad: np.ndarray) -> tuple[int, ...]:
    return tuple(sorted(int(v) for v in quad))


def element_faces(hexes: np.ndarray) -> np.ndarray:
    """(n_elements, 6, 4) node indices of every element's faces, outward order."""
    return np.asarray(hexes, dtype=np.int64)[:, HEX_FACES]


def boundary_faces(hexes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces that belong to one element only.

    Returns (quads (q, 4) outward order, owner (q,)) sorted by (owner, local face).
    """
    faces = element_faces(hexes).reshape(-1, 4)
    keys = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    idx = np.nonzero(once)[0]
    return faces[idx], idx // 6


def match_element_faces(
    hexes: np.ndarray, quads: np.ndarray, candidates: np.ndarray, what: str
) -> tuple[np.ndarray, np.ndarray]:
    """Identify quads (any node order) with faces of candidate elements.

    Returns (quads rewritten in the owning element's outward order, owner),
    sorted by (owner, local face). ``what`` names the quads in errors. A quad
    that is no face of a candidate element, or of two of them, is an error.
    """
    hexes = np.asarray(hexes, dtype=np.int64)
    lookup: dict[tuple[int, ...], list[tuple[int, int]]] = {}
    for e in np.nonzero(candidates)[0]:
        for f in range(6):
            lookup.setdefault(_face_key(hexes[e, HEX_FACES[f]]), []).append((int(e), f))
    found = []
    for q in np.asarray(quads, dtype=np.int64):
        hits = lookup.get(_face_key(q), [])
        if len(hits) != 1:
            raise ValueError(
                f"{what}: quad {q.tolist()} is a face of {len(hits)} candidate elements (expected 1)"
            )
        found.append(hits[0])
    found.sort()
    if len(set(found)) != len(found):
        raise ValueError(f"{what}: duplicate quads")
    owner = np.array([e for e, _ in found], dtype=np.int64)
    local = np.array([f for _, f in found], dtype=np.int64)
    if owner.size == 0:
        return np.empty((0, 4), dtype=np.int64), owner
    return hexes[owner[:, None], HEX_FACES[local]], owner
