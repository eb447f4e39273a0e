"""Discretization errors of a hex8 displacement field against a known field (verification).

The L2 norm of the error e = u_h - u over the elements, by a 3×3×3 Gauss rule on each trilinear
element (u_h trilinear, u smooth: the rule integrates |e|² to well below the O(h⁴) it measures):

    ‖e‖² = Σ_e Σ_g |u_h(ξ_g) - u(X(ξ_g))|² w_g det J(ξ_g).

The exact field is evaluated at the mapped points X(ξ_g) of the meshed domain (which, around a
curved surface, differs from the exact domain by O(h²) -- the same order as the error itself).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from netfem.geometry.hex8 import NODE_XI

_G3 = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_W3 = np.array([5.0, 8.0, 5.0]) / 9.0


def _rule():
    xi = np.array([[a, b, c] for a in _G3 for b in _G3 for c in _G3])                  # (27, 3)
    w = np.array([wa * wb * wc for wa in _W3 for wb in _W3 for wc in _W3])           # (27,)
    N = np.prod(1.0 + xi[:, None, :] * NODE_XI[None, :, :], axis=2) / 8.0              # (27, 8)
    dN = np.empty((xi.shape[0], 8, 3))
    for d in range(3):
        f = 1.0 + xi[:, None, :] * NODE_XI[None, :, :]
        f[:, :, d] = NODE_XI[None, :, d]
        dN[:, :, d] = np.prod(f, axis=2) / 8.0
    return N, dN, w


def l2_error(nodes: np.ndarray, hexes: np.ndarray, u_h: np.ndarray,
             exact: Callable[[np.ndarray, np.ndarray], np.ndarray],
             elements: np.ndarray | None = None) -> tuple[float, float]:
    """(‖u_h - u‖_L2, ‖u‖_L2) over ``elements`` (default all).

    Parameters
    ----------
    nodes : (n_nodes, 3) reference coordinates; hexes : (n_elements, 8) gmsh order.
    u_h : (n_nodes, 3) nodal displacements.
    exact : ``exact(X, elements)`` → (n_el, 27, 3), the exact displacement at points X (n_el, 27, 3)
        of the given elements (n_el,) (the element lets a piecewise field pick its piece).
    elements : (n_el,) element indices.

    Units: length^(5/2) (a displacement times the square root of a volume).
    """
    nodes = np.asarray(nodes, dtype=np.float64)
    hexes = np.asarray(hexes, dtype=np.int64)
    elements = np.arange(hexes.shape[0]) if elements is None else np.asarray(elements, dtype=np.int64)
    N, dN, w = _rule()
    x = nodes[hexes[elements]]                               # (e, 8, 3)
    uh = np.asarray(u_h, dtype=np.float64)[hexes[elements]]  # (e, 8, 3)
    X = np.einsum("ga,ead->egd", N, x)
    J = np.einsum("gak,ead->egdk", dN, x)
    detJ = np.linalg.det(J)
    if np.any(detJ <= 0):
        raise ValueError("an element has a non-positive Jacobian at a quadrature point")
    u = np.asarray(exact(X, elements), dtype=np.float64)
    e = np.einsum("ga,ead->egd", N, uh) - u
    dv = detJ * w[None, :]
    return float(np.sqrt(np.sum(np.sum(e * e, axis=2) * dv))), float(np.sqrt(np.sum(np.sum(u * u, axis=2) * dv)))
