"""The trilinear 8-node hexahedron (gmsh/VTK node order) and its 2×2×2 Gauss rule: the one home of the
element's geometry, read by the mesher (``netfem.mesh``) and the finite elements (``netfem.fem``).

Reference element [-1, 1]^3. Node ``a`` sits at the corner ``NODE_XI[a]``:
nodes 0-3 the face ζ = -1 counter-clockwise seen from ζ > 0, nodes 4-7 the
face ζ = +1 above them (gmsh "Hexahedron 8", same as VTK_HEXAHEDRON).
``HEX_FACES[f]`` lists the local nodes of face f (ζ = -1, ζ = +1, η = -1, η = +1, ξ = -1, ξ = +1) in
the order whose right-hand normal points out of the element.

Gauss points are numbered like the nodes: point ``g`` sits at
``NODE_XI[g] / sqrt(3)`` (the point nearest node ``g``), weight 1. This order
is the ``gauss_point`` dimension of every output file.

Kernels (``@numba.njit(cache=True)``) are private; the public functions check
shapes and raise ``ValueError`` naming the bad input.
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.geometry.tensor3 import inv3

#: Reference coordinates (ξ, η, ζ) of the 8 nodes, gmsh order.
NODE_XI = np.array(
    [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
     [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=np.float64,
)
#: Local faces: ζ = -1, ζ = +1, η = -1, η = +1, ξ = -1, ξ = +1, each in outward right-hand order.
HEX_FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [0, 4, 7, 3], [1, 2, 6, 5]],
    dtype=np.int64,
)
#: |ξ| of every Gauss point coordinate of the 2×2×2 rule, 1/√3.
GAUSS_COORDINATE = 1.0 / np.sqrt(3.0)
#: Gauss points of the 2×2×2 rule (point g near node g) and their weights.
GAUSS_XI = NODE_XI / np.sqrt(3.0)
GAUSS_W = np.ones(8, dtype=np.float64)
N_GAUSS = 8


def shape_functions(xi: np.ndarray) -> np.ndarray:
    """N_a(ξ) for points ``xi`` (n, 3) → (n, 8)."""
    xi = np.atleast_2d(np.asarray(xi, dtype=np.float64))
    if xi.ndim != 2 or xi.shape[1] != 3:
        raise ValueError(f"xi must have shape (n, 3), got {xi.shape}")
    return np.prod(1.0 + xi[:, None, :] * NODE_XI[None, :, :], axis=2) / 8.0


def shape_derivatives(xi: np.ndarray) -> np.ndarray:
    """∂N_a/∂ξ_j for points ``xi`` (n, 3) → (n, 8, 3)."""
    xi = np.atleast_2d(np.asarray(xi, dtype=np.float64))
    if xi.ndim != 2 or xi.shape[1] != 3:
        raise ValueError(f"xi must have shape (n, 3), got {xi.shape}")
    f = 1.0 + xi[:, None, :] * NODE_XI[None, :, :]  # (n, 8, 3) factors
    d = np.empty(f.shape)
    for j in range(3):
        others = [k for k in range(3) if k != j]
        d[:, :, j] = NODE_XI[None, :, j] * f[:, :, others[0]] * f[:, :, others[1]] / 8.0
    return d


#: ∂N_a/∂ξ at the Gauss points, (8 gauss, 8 nodes, 3).
DN_DXI_GAUSS = shape_derivatives(GAUSS_XI)
#: N_a at the Gauss points, (8 gauss, 8 nodes).
N_GAUSS_VALUES = shape_functions(GAUSS_XI)


@numba.njit(cache=True)
def _reference_gradients(nodes, hexes, dndxi, weights, dndx, wdet, bad):
    n_el = hexes.shape[0]
    jac = np.empty((3, 3))
    inv = np.empty((3, 3))
    for e in range(n_el):
        for g in range(dndxi.shape[0]):
            # J_ij = ∂X_i/∂ξ_j = Σ_a X_ai ∂N_a/∂ξ_j
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for a in range(8):
                        s += nodes[hexes[e, a], i] * dndxi[g, a, j]
                    jac[i, j] = s
            # inverse through the adjugate: Jinv_ji = ∂ξ_j/∂X_i
            det = inv3(jac, inv)
            if det <= 0.0 and bad[0] < 0:
                bad[0] = e
            # ∂N_a/∂X_i = Σ_j ∂N_a/∂ξ_j ∂ξ_j/∂X_i
            for a in range(8):
                for i in range(3):
                    s = 0.0
                    for j in range(3):
                        s += dndxi[g, a, j] * inv[j, i]
                    dndx[e, g, a, i] = s
            wdet[e, g] = weights[g] * det


def reference_gradients(nodes: np.ndarray, hexes: np.ndarray):
    """Shape-function gradients in the reference configuration at the Gauss points.

    Parameters
    ----------
    nodes : (n_nodes, 3) float
        Reference coordinates X.
    hexes : (n_elements, 8) int
        Connectivity, gmsh order.

    Returns
    -------
    dndx : (n_elements, 8 gauss, 8 nodes, 3) float64
        ∂N_a/∂X_i.
    wdet : (n_elements, 8) float64
        Gauss weight × det(∂X/∂ξ): the reference volume of each Gauss point.

    Raises
    ------
    ValueError
        for bad shapes, node indices out of range, or an element whose
        Jacobian is not positive at a Gauss point (inverted or wrongly ordered).
    """
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    hexes = np.ascontiguousarray(hexes, dtype=np.int64)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise ValueError(f"nodes must have shape (n_nodes, 3), got {nodes.shape}")
    if hexes.ndim != 2 or hexes.shape[1] != 8:
        raise ValueError(f"hexes must have shape (n_elements, 8), got {hexes.shape}")
    if hexes.size and (hexes.min() < 0 or hexes.max() >= nodes.shape[0]):
        raise ValueError("hexes refer to nodes out of range")
    n_el = hexes.shape[0]
    dndx = np.empty((n_el, N_GAUSS, 8, 3))
    wdet = np.empty((n_el, N_GAUSS))
    bad = np.array([-1], dtype=np.int64)
    _reference_gradients(nodes, hexes, DN_DXI_GAUSS, GAUSS_W, dndx, wdet, bad)
    if bad[0] >= 0:
        raise ValueError(
            f"element {bad[0]} has a non-positive Jacobian at a Gauss point "
            "(inverted element or node order that is not gmsh's)"
        )
    return dndx, wdet


def gauss_point_coordinates(nodes: np.ndarray, hexes: np.ndarray) -> np.ndarray:
    """Coordinates of the Gauss points, (n_elements, 8, 3)."""
    nodes = np.asarray(nodes, dtype=np.float64)
    return np.einsum("ga,eai->egi", N_GAUSS_VALUES, nodes[np.asarray(hexes)])
