"""Element geometry of 8-node hexahedra: volumes, Jacobians, scaled Jacobian.

Node order is gmsh/VTK's: 0-3 the face zeta = 0 counter-clockwise seen from
+zeta, 4-7 the face zeta = 1 above them. A hex is *positively oriented* when
its trilinear map x(xi, eta, zeta) has det(dx/dxi) > 0.

Public functions check and normalise their inputs, then call a private
``numba.njit`` kernel; tests/test_mesh.py holds slow shape-function references.
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.geometry.hex8 import GAUSS_COORDINATE, NODE_XI

#: Verdict's corner Jacobians: for corner i, the three edges (a, b, c) leaving it,
#: as (from, to) node pairs, so that det[a b c] > 0 for a positively oriented hex.
_CORNER_EDGES = np.array(
    [
        [[0, 1], [0, 3], [0, 4]],
        [[1, 2], [1, 0], [1, 5]],
        [[2, 3], [2, 1], [2, 6]],
        [[3, 0], [3, 2], [3, 7]],
        [[4, 7], [4, 5], [4, 0]],
        [[5, 4], [5, 6], [5, 1]],
        [[6, 5], [6, 7], [6, 2]],
        [[7, 6], [7, 4], [7, 3]],
    ],
    dtype=np.int64,
)



def _check(nodes, hexes) -> tuple[np.ndarray, np.ndarray]:
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise ValueError(f"nodes must have shape (n_nodes, 3), got {nodes.shape}")
    if not np.all(np.isfinite(nodes)):
        raise ValueError("nodes contain non-finite coordinates")
    hexes = np.asarray(hexes)
    if hexes.ndim != 2 or hexes.shape[1] != 8:
        raise ValueError(f"hexes must have shape (n_elements, 8), got {hexes.shape}")
    if not np.issubdtype(hexes.dtype, np.integer):
        raise ValueError(f"hexes must be integer node indices, got dtype {hexes.dtype}")
    hexes = np.ascontiguousarray(hexes, dtype=np.int64)
    if hexes.size and (hexes.min() < 0 or hexes.max() >= nodes.shape[0]):
        raise ValueError(f"hexes reference nodes outside 0..{nodes.shape[0] - 1}")
    return nodes, hexes


@numba.njit(cache=True)
def _det3(a0, a1, a2, b0, b1, b2, c0, c1, c2):
    # a . (b x c)
    return a0 * (b1 * c2 - b2 * c1) + a1 * (b2 * c0 - b0 * c2) + a2 * (b0 * c1 - b1 * c0)


@numba.njit(cache=True)
def _normalized_det(a, b, c):
    la = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    lb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2]
    lc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    tiny = 2.2250738585072014e-308  # Verdict: a zero-length edge gives quality 0
    if la <= tiny or lb <= tiny or lc <= tiny:
        return 0.0
    det = _det3(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2])
    return det / np.sqrt(la * lb * lc)


@numba.njit(cache=True)
def _scaled_jacobian_kernel(nodes, hexes, corner_edges):
    ne = hexes.shape[0]
    out = np.empty(ne)
    a = np.empty(3)
    b = np.empty(3)
    c = np.empty(3)
    for e in range(ne):
        x = nodes[hexes[e]]  # (8, 3)
        # Centre: Verdict's principal axes (calc_hex_efg 1, 2, 3), i.e. 4 dx/dxi at xi = 0.
        for d in range(3):
            a[d] = (x[1, d] - x[0, d]) + (x[2, d] - x[3, d]) + (x[5, d] - x[4, d]) + (x[6, d] - x[7, d])
            b[d] = (x[3, d] - x[0, d]) + (x[2, d] - x[1, d]) + (x[7, d] - x[4, d]) + (x[6, d] - x[5, d])
            c[d] = (x[4, d] - x[0, d]) + (x[5, d] - x[1, d]) + (x[6, d] - x[2, d]) + (x[7, d] - x[3, d])
        q = _normalized_det(a, b, c)
        for i in range(8):
            for d in range(3):
                a[d] = x[corner_edges[i, 0, 1], d] - x[corner_edges[i, 0, 0], d]
                b[d] = x[corner_edges[i, 1, 1], d] - x[corner_edges[i, 1, 0], d]
                c[d] = x[corner_edges[i, 2, 1], d] - x[corner_edges[i, 2, 0], d]
            qi = _normalized_det(a, b, c)
            if qi < q:
                q = qi
        out[e] = q
    return out


def scaled_jacobian(nodes, hexes) -> np.ndarray:
    """Verdict/VTK hexahedron scaled Jacobian of every element.

    Definition (Verdict ``v_hex_scaled_jacobian``, VTK ``vtkMeshQuality``
    ``HexScaledJacobian``): the minimum, over the 8 corners and the centre, of
    det[a/|a| b/|b| c/|c|], where at a corner a, b, c are the three edges
    leaving it (right-handed), and at the centre the three principal axes
    dx/dxi, dx/deta, dx/dzeta. 1 for a cube, <= 0 for an inverted element;
    0 if an edge has zero length. (gmsh's ``minSJ`` is a different measure.)

    Parameters
    ----------
    nodes : (n_nodes, 3) float
    hexes : (n_elements, 8) int, gmsh/VTK order

    Returns
    -------
    (n_elements,) float64, dimensionless, in [-1, 1].
    """
    nodes, hexes = _check(nodes, hexes)
    return _scaled_jacobian_kernel(nodes, hexes, _CORNER_EDGES)


@numba.njit(cache=True)
def _gauss_jacobians_kernel(nodes, hexes, signs, g):
    ne = hexes.shape[0]
    out = np.empty((ne, 8))
    J = np.empty((3, 3))
    for e in range(ne):
        x = nodes[hexes[e]]
        for q in range(8):
            # Gauss point q sits on the side of node q: (+-1/sqrt3, ...).
            xi = signs[q, 0] * g
            eta = signs[q, 1] * g
            zeta = signs[q, 2] * g
            J[:, :] = 0.0
            for n in range(8):
                sx, sy, sz = signs[n, 0], signs[n, 1], signs[n, 2]
                dxi = 0.125 * sx * (1.0 + sy * eta) * (1.0 + sz * zeta)
                deta = 0.125 * sy * (1.0 + sx * xi) * (1.0 + sz * zeta)
                dzeta = 0.125 * sz * (1.0 + sx * xi) * (1.0 + sy * eta)
                for d in range(3):
                    J[d, 0] += x[n, d] * dxi
                    J[d, 1] += x[n, d] * deta
                    J[d, 2] += x[n, d] * dzeta
            out[e, q] = _det3(J[0, 0], J[1, 0], J[2, 0], J[0, 1], J[1, 1], J[2, 1],
                              J[0, 2], J[1, 2], J[2, 2])
    return out


def gauss_jacobians(nodes, hexes) -> np.ndarray:
    """det(dx/dxi) at the 2x2x2 Gauss points (xi in [-1, 1]^3) of every element.

    Returns (n_elements, 8) float64; Gauss point q lies in the octant of node q.
    The element volume is the sum over its 8 values (weights 1).
    """
    nodes, hexes = _check(nodes, hexes)
    return _gauss_jacobians_kernel(nodes, hexes, NODE_XI, GAUSS_COORDINATE)


def hex_volumes(nodes, hexes) -> np.ndarray:
    """Volume of every trilinear hexahedron, (n_elements,) float64.

    det(dx/dxi) of a trilinear map is of degree 2 in each natural coordinate,
    so 2x2x2 Gauss quadrature integrates it exactly.
    """
    return gauss_jacobians(nodes, hexes).sum(axis=1)
