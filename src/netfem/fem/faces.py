"""Element faces on the box faces: areas and area-weighted means (composite quantities).

A box face (node set ``x1`` ...) is covered by the quadrilateral element
faces whose four nodes all lie in the set. Vector area of a bilinear quad
with corners x0..x3 is exactly ½ (x2 - x0) × (x3 - x1), planar or not.
"""

from __future__ import annotations

import numpy as np

from netfem.geometry.hex8 import HEX_FACES

# 2×2 Gauss rule on [-1, 1]^2 and the bilinear shape functions of a quad (corner order 0..3).
_QXI = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64)
_QG = _QXI / np.sqrt(3.0)
_QN = np.prod(1.0 + _QG[:, None, :] * _QXI[None, :, :], axis=2) / 4.0            # (4 g, 4 a)
_QDN = np.stack([_QXI[None, :, 0] * (1.0 + _QG[:, None, 1] * _QXI[None, :, 1]),
                 _QXI[None, :, 1] * (1.0 + _QG[:, None, 0] * _QXI[None, :, 0])], axis=2) / 4.0  # (g, a, 2)


def face_quads(hexes: np.ndarray, face_node_set: np.ndarray) -> np.ndarray:
    """Element faces (n_quads, 4) whose nodes all lie in ``face_node_set``, outward-oriented."""
    hexes = np.asarray(hexes, dtype=np.int64)
    mask = np.zeros(int(hexes.max()) + 1 if hexes.size else 0, dtype=bool)
    s = np.asarray(face_node_set, dtype=np.int64)
    mask[s[s < mask.size]] = True
    faces = hexes[:, HEX_FACES].reshape(-1, 4)
    return faces[mask[faces].all(axis=1)]


def vector_areas(x: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Vector area (n_quads, 3) of each quad at node positions ``x`` (n_nodes, 3)."""
    p = x[quads]
    return 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])


def node_weights(x: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """w_a = ∫ N_a dA over the quads (n_nodes,): area-weighted means are Σ w_a f_a / Σ w_a."""
    p = x[quads]                                          # (q, 4, 3)
    ts = np.einsum("ga,qai->qgi", _QDN[:, :, 0], p)
    tt = np.einsum("ga,qai->qgi", _QDN[:, :, 1], p)
    dA = np.linalg.norm(np.cross(ts, tt), axis=2)         # (q, g), weights 1
    w_local = np.einsum("qg,ga->qa", dA, _QN)
    w = np.zeros(x.shape[0])
    np.add.at(w, quads.ravel(), w_local.ravel())
    return w
