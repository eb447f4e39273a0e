"""All-hexahedral meshes of the cell-in-box geometry (gmsh + meshio), and radially graded ones around a cell."""

from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh

__all__ = [
    "CELL", "FACE_SETS", "MATRIX", "HexMesh",
    "build_cell_mesh", "read_mesh", "write_mesh", "scaled_jacobian", "shell_mesh", "large_box_mesh",
]


def __getattr__(name):
    # Lazy: importing netfem.mesh for the HexMesh model must not load gmsh.
    if name == "build_cell_mesh":
        from netfem.mesh.sphere_in_box import build_cell_mesh
        return build_cell_mesh
    if name in ("shell_mesh", "large_box_mesh"):
        from netfem.mesh import radial
        return getattr(radial, name)
    if name in ("read_mesh", "write_mesh"):
        from netfem.mesh import io
        return getattr(io, name)
    if name == "scaled_jacobian":
        from netfem.mesh.quality import scaled_jacobian
        return scaled_jacobian
    raise AttributeError(f"module 'netfem.mesh' has no attribute {name!r}")
