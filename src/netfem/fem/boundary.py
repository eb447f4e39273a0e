"""Dirichlet conditions: prescribed displacement components, proportional to a load parameter.

Degree of freedom ``3 * node + component``. A prescribed dof has the value
``load * unit_value``: symmetry planes and a rigid cell have ``unit_value = 0``,
the loaded face has ``unit_value = L1`` with ``load = λ1 - 1`` (Fig. 1b).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from netfem.mesh.model import HexMesh


@dataclass(frozen=True)
class Prescribed:
    """Prescribed dofs ``dofs`` (k,) int64 (sorted, unique) with values ``load * unit_values`` (k,)."""

    dofs: np.ndarray
    unit_values: np.ndarray

    @classmethod
    def combine(cls, parts: list[tuple[np.ndarray, float | np.ndarray]], n_dofs: int) -> "Prescribed":
        """Merge (dofs, unit_value) parts; a dof prescribed twice must get the same value."""
        value = np.full(n_dofs, np.nan)
        for dofs, unit in parts:
            dofs = np.asarray(dofs, dtype=np.int64).ravel()
            if dofs.size and (dofs.min() < 0 or dofs.max() >= n_dofs):
                raise ValueError("prescribed dof out of range")
            unit = np.broadcast_to(np.asarray(unit, dtype=np.float64), dofs.shape)
            old = value[dofs]
            clash = ~np.isnan(old) & (old != unit)
            if clash.any():
                d = dofs[clash][0]
                raise ValueError(
                    f"node {d // 3} component {d % 3 + 1} is prescribed twice with different values "
                    f"({old[clash][0]} and {unit[clash][0]})"
                )
            value[dofs] = unit
        dofs = np.nonzero(~np.isnan(value))[0]
        return cls(dofs=dofs.astype(np.int64), unit_values=value[dofs])


def box_extent(mesh: HexMesh) -> np.ndarray:
    """Edge lengths (L1, L2, L3) of the box spanned by the mesh nodes."""
    return mesh.nodes.max(axis=0) - mesh.nodes.min(axis=0)


def paper_bcs(mesh: HexMesh, rigid_cell: bool) -> Prescribed:
    """Boundary conditions of Fig. 1b.

    u1 = 0 on x0, u2 = 0 on y0, u3 = 0 on z0 (symmetry planes); u1 = load · L1
    on x1 (load = λ1 - 1); y1 and z1 traction free. ``rigid_cell``: every
    node of a cell element fixed (u = 0), paper §2.2.1.
    """
    fn = mesh.face_nodes
    for key in ("x0", "x1", "y0", "z0"):
        if key not in fn or len(fn[key]) == 0:
            raise ValueError(f"mesh '{mesh.name}' has no nodes in face set '{key}'")
    L1 = box_extent(mesh)[0]
    parts = [
        (3 * np.asarray(fn["x0"]) + 0, 0.0),
        (3 * np.asarray(fn["y0"]) + 1, 0.0),
        (3 * np.asarray(fn["z0"]) + 2, 0.0),
        (3 * np.asarray(fn["x1"]) + 0, L1),
    ]
    if rigid_cell:
        cn = mesh.cell_nodes
        if cn.size == 0:
            raise ValueError(f"mesh '{mesh.name}' has no cell elements, cannot fix a rigid cell")
        parts.append(((3 * cn[:, None] + np.arange(3)).ravel(), 0.0))
    return Prescribed.combine(parts, 3 * mesh.n_nodes)


def affine_bcs(mesh: HexMesh, F: np.ndarray, nodes: np.ndarray | None = None) -> Prescribed:
    """u = load · (F - I) X on ``nodes`` (default: every node of a box face): the patch test."""
    F = np.asarray(F, dtype=np.float64)
    if F.shape != (3, 3):
        raise ValueError(f"F must be 3×3, got {F.shape}")
    if nodes is None:
        nodes = np.unique(np.concatenate([np.asarray(v) for v in mesh.face_nodes.values()]))
    nodes = np.asarray(nodes, dtype=np.int64)
    unit = mesh.nodes[nodes] @ (F - np.eye(3)).T
    dofs = 3 * nodes[:, None] + np.arange(3)
    return Prescribed.combine([(dofs.ravel(), unit.ravel())], 3 * mesh.n_nodes)
