"""The fiber-network data model shared by the generator, pools and the RVE solver.

Coordinates are dimensionless, in the RVE cube [-0.5, 0.5]^3 (docs/science.md, "Units and geometry").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Face indices of the RVE cube: face = 2*axis + (0 for the -0.5 side, 1 for +0.5).
FACE_NAMES = ("x-", "x+", "y-", "y+", "z-", "z+")
INTERIOR = -1
HALF = 0.5


@dataclass(frozen=True)
class Network:
    """A pin-jointed fiber network in the reference RVE cube.

    Attributes
    ----------
    node_xyz : (n_nodes, 3) float64
        Reference crosslink coordinates, dimensionless, inside [-0.5, 0.5]^3.
    fiber_nodes : (n_fibers, 2) int64
        Node indices of the two ends of each fiber.
    boundary_face : (n_nodes,) int8
        ``-1`` for an interior crosslink, otherwise the face (0..5, see
        ``FACE_NAMES``) the boundary crosslink lies on; a node on an edge or
        corner of the cube carries the first such face.
    """

    node_xyz: np.ndarray
    fiber_nodes: np.ndarray
    boundary_face: np.ndarray

    def __post_init__(self) -> None:
        xyz = np.ascontiguousarray(self.node_xyz, dtype=np.float64)
        fib = np.ascontiguousarray(self.fiber_nodes, dtype=np.int64)
        face = np.ascontiguousarray(self.boundary_face, dtype=np.int8)
        object.__setattr__(self, "node_xyz", xyz)
        object.__setattr__(self, "fiber_nodes", fib)
        object.__setattr__(self, "boundary_face", face)
        validate_network(xyz, fib, face)

    @property
    def n_nodes(self) -> int:
        return self.node_xyz.shape[0]

    @property
    def n_fibers(self) -> int:
        return self.fiber_nodes.shape[0]

    @property
    def is_boundary(self) -> np.ndarray:
        """(n_nodes,) bool: True for boundary crosslinks."""
        return self.boundary_face >= 0

    @property
    def fiber_length0(self) -> np.ndarray:
        """(n_fibers,) float64: initial (reference) fiber lengths, dimensionless."""
        d = self.node_xyz[self.fiber_nodes[:, 1]] - self.node_xyz[self.fiber_nodes[:, 0]]
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    @property
    def total_length(self) -> float:
        """Total dimensionless fiber length ℓ_tot (used in the physical scaling)."""
        return float(self.fiber_length0.sum())


def validate_network(node_xyz: np.ndarray, fiber_nodes: np.ndarray, boundary_face: np.ndarray,
                     tol: float = 1e-12, name: str = "network") -> None:
    """Raise ``ValueError`` naming the problem if the arrays do not form a valid network."""
    if node_xyz.ndim != 2 or node_xyz.shape[1] != 3:
        raise ValueError(f"{name}: node_xyz must have shape (n_nodes, 3), got {node_xyz.shape}")
    n = node_xyz.shape[0]
    if fiber_nodes.ndim != 2 or fiber_nodes.shape[1] != 2:
        raise ValueError(f"{name}: fiber_nodes must have shape (n_fibers, 2), got {fiber_nodes.shape}")
    if boundary_face.shape != (n,):
        raise ValueError(f"{name}: boundary_face must have shape ({n},), got {boundary_face.shape}")
    if not np.all(np.isfinite(node_xyz)):
        raise ValueError(f"{name}: node_xyz contains non-finite coordinates")
    if np.any(np.abs(node_xyz) > HALF + tol):
        i = int(np.argmax(np.abs(node_xyz).max(axis=1)))
        raise ValueError(f"{name}: node {i} at {node_xyz[i]} lies outside the RVE cube [-0.5, 0.5]^3")
    if fiber_nodes.size and (fiber_nodes.min() < 0 or fiber_nodes.max() >= n):
        raise ValueError(f"{name}: fiber_nodes index out of range [0, {n})")
    if np.any(fiber_nodes[:, 0] == fiber_nodes[:, 1]):
        i = int(np.flatnonzero(fiber_nodes[:, 0] == fiber_nodes[:, 1])[0])
        raise ValueError(f"{name}: fiber {i} connects node {fiber_nodes[i, 0]} to itself")
    d = node_xyz[fiber_nodes[:, 1]] - node_xyz[fiber_nodes[:, 0]]
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    if np.any(length <= 0.0):
        i = int(np.flatnonzero(length <= 0.0)[0])
        raise ValueError(f"{name}: fiber {i} has zero length")
    if np.any((boundary_face < INTERIOR) | (boundary_face > 5)):
        raise ValueError(f"{name}: boundary_face values must be -1 (interior) or 0..5")
    bnd = np.flatnonzero(boundary_face >= 0)
    axis = boundary_face[bnd] // 2
    side = np.where(boundary_face[bnd] % 2 == 0, -HALF, HALF)
    off = np.abs(node_xyz[bnd, axis] - side)
    if off.size and off.max() > tol:
        i = int(bnd[np.argmax(off)])
        raise ValueError(
            f"{name}: boundary node {i} at {node_xyz[i]} is {off.max():.3e} off its face "
            f"{FACE_NAMES[boundary_face[i]]}"
        )
