"""All-hexahedral meshes of the cell-in-box geometry (gmsh + meshio)."""

from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh

__all__ = ["CELL", "FACE_SETS", "MATRIX", "HexMesh"]
