"""Trilinear 8-node hexahedron for the finite elements: the element's geometry (nodes, faces, Gauss rule,
shape functions, reference gradients) lives in :mod:`netfem.geometry.hex8` and is re-exported here; this
module adds the deformation gradient F = I + Σ_a u_a ⊗ ∂N_a/∂X at the Gauss points.
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.geometry.hex8 import (  # noqa: F401  (the element's geometry, re-exported for the fem layer)
    DN_DXI_GAUSS,
    GAUSS_W,
    GAUSS_XI,
    HEX_FACES,
    N_GAUSS,
    N_GAUSS_VALUES,
    NODE_XI,
    gauss_point_coordinates,
    reference_gradients,
    shape_derivatives,
    shape_functions,
)


@numba.njit(cache=True)
def _deformation_gradients(u, hexes, dndx, out):
    n_el = hexes.shape[0]
    for e in range(n_el):
        for g in range(dndx.shape[1]):
            for i in range(3):
                for j in range(3):
                    s = 1.0 if i == j else 0.0
                    for a in range(8):
                        s += u[hexes[e, a], i] * dndx[e, g, a, j]
                    out[e, g, i, j] = s


def deformation_gradients(u: np.ndarray, hexes: np.ndarray, dndx: np.ndarray) -> np.ndarray:
    """F = I + Σ_a u_a ⊗ ∂N_a/∂X at every Gauss point.

    Parameters
    ----------
    u : (n_nodes, 3) float — nodal displacements.
    hexes : (n_elements, 8) int.
    dndx : (n_elements, 8, 8, 3) float — from :func:`reference_gradients`.

    Returns
    -------
    F : (n_elements, 8, 3, 3) float64, F[e, g, i, J] = ∂x_i/∂X_J.
    """
    u = np.ascontiguousarray(u, dtype=np.float64)
    hexes = np.ascontiguousarray(hexes, dtype=np.int64)
    if u.ndim != 2 or u.shape[1] != 3:
        raise ValueError(f"u must have shape (n_nodes, 3), got {u.shape}")
    if dndx.shape != (hexes.shape[0], N_GAUSS, 8, 3):
        raise ValueError(f"dndx must have shape {(hexes.shape[0], N_GAUSS, 8, 3)}, got {dndx.shape}")
    out = np.empty((hexes.shape[0], N_GAUSS, 3, 3))
    _deformation_gradients(u, hexes, np.ascontiguousarray(dndx), out)
    return out
