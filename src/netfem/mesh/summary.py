"""Derived geometric figures of a HexMesh (element counts, volumes, quality)."""

from __future__ import annotations

import numpy as np

from netfem.mesh.model import CELL, HexMesh
from netfem.mesh.quality import gauss_jacobians, hex_volumes, scaled_jacobian


def mesh_metadata(mesh: HexMesh) -> dict:
    """Derived geometric metadata of a mesh (plain JSON types).

    Keys: n_nodes, n_elements, n_cell_elements, n_matrix_elements,
    total_volume, cell_volume, cell_volume_error (relative to cell_fraction),
    radius_mesh (mean distance of cell-surface vertices from the origin) and
    radius_mesh_max_deviation (their largest departure from it),
    min_scaled_jacobian, min_scaled_jacobian_cell, min_scaled_jacobian_matrix
    (Verdict definition, see ``quality.scaled_jacobian``), min_gauss_jacobian.
    """
    vol = hex_volumes(mesh.nodes, mesh.hexes)
    sj = scaled_jacobian(mesh.nodes, mesh.hexes)
    cell = mesh.element_region == CELL
    cell_volume = float(vol[cell].sum())
    surf = np.unique(mesh.cell_surface_quads)
    dist = np.linalg.norm(mesh.nodes[surf], axis=1) if surf.size else None
    out = {
        "n_nodes": int(mesh.n_nodes),
        "n_elements": int(mesh.n_elements),
        "n_cell_elements": int(cell.sum()),
        "n_matrix_elements": int((~cell).sum()),
        "total_volume": float(vol.sum()),
        "cell_volume": cell_volume,
        "cell_volume_error": (cell_volume / mesh.cell_fraction - 1.0) if mesh.cell_fraction else None,
        "radius_mesh": float(dist.mean()) if surf.size else None,
        "radius_mesh_max_deviation": float(np.abs(dist - dist.mean()).max()) if surf.size else None,
        "min_scaled_jacobian": float(sj.min()),
        "min_scaled_jacobian_cell": float(sj[cell].min()) if cell.any() else None,
        "min_scaled_jacobian_matrix": float(sj[~cell].min()) if (~cell).any() else None,
        "min_gauss_jacobian": float(gauss_jacobians(mesh.nodes, mesh.hexes).min()),
        "scaled_jacobian_definition": "verdict_hex_scaled_jacobian (min over 8 corners and centre)",
    }
    return out
