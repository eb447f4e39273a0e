"""The hexahedral mesh data model shared by the mesher and the finite-element code.

Geometry (paper Fig. 1b): an eighth of a sphere (the cell) centred at the
origin inside the unit cube [0, 1]^3; symmetry planes x_i = 0. The meshes of
``netfem.mesh.radial`` keep the model with another outer boundary: the box
[0, L]^3, or a concentric sphere whose three patches are the sets x1, y1, z1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Region codes of ``HexMesh.element_region``.
MATRIX, CELL = 0, 1
#: Names of the six face node sets: "x0" is the plane x1 = 0, "x1" the plane x1 = 1, ...
FACE_SETS = ("x0", "x1", "y0", "y1", "z0", "z1")


@dataclass(frozen=True)
class HexMesh:
    """An all-hexahedral (8-node) mesh.

    Attributes
    ----------
    name : str
        Mesh name, e.g. ``"cell10"``.
    nodes : (n_nodes, 3) float64
        Reference coordinates (dimensionless: results depend on strains only).
    hexes : (n_elements, 8) int64
        Node indices, gmsh/VTK hexahedron order (nodes 0-3 one face
        counter-clockwise seen from outside... i.e. positive Jacobian, 4-7 the
        opposite face), every element with positive Jacobian.
    element_region : (n_elements,) int8
        ``MATRIX`` (0) or ``CELL`` (1).
    face_nodes : dict[str, (k,) int64]
        Node indices on each face, keys ``FACE_SETS``: the planes x_i = 0 and the
        outer faces (cube faces; on a spherical shell, its outer patches).
    cell_surface_quads : (n_quads, 4) int64
        Quadrilateral faces of the cell surface (sphere), ordered so that the
        right-hand normal points out of the cell into the matrix.
    cell_surface_element : (n_quads,) int64
        The cell element that owns each cell-surface quad.
    cell_fraction : float
        Requested cell volume fraction (0 for a mesh without cell).
    """

    name: str
    nodes: np.ndarray
    hexes: np.ndarray
    element_region: np.ndarray
    face_nodes: dict[str, np.ndarray]
    cell_surface_quads: np.ndarray
    cell_surface_element: np.ndarray
    cell_fraction: float = 0.0
    metadata: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return self.hexes.shape[0]

    @property
    def cell_nodes(self) -> np.ndarray:
        """Sorted indices of every node of a cell element (fixed for a rigid cell)."""
        return np.unique(self.hexes[self.element_region == CELL])
