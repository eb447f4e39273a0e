"""Brute-force mesh facts the mesh tests compare the builders' own records with."""

from netfem.mesh.model import CELL, MATRIX
from netfem.mesh.topology import HEX_FACES


def interface_faces(mesh) -> set[tuple[int, ...]]:
    """The faces (sorted node tuples) shared by a cell element and a matrix element."""
    owner: dict[tuple[int, ...], list[int]] = {}
    for e, h in enumerate(mesh.hexes):
        for f in HEX_FACES:
            owner.setdefault(tuple(sorted(h[f])), []).append(e)
    return {key for key, els in owner.items()
            if len(els) == 2 and {mesh.element_region[e] for e in els} == {CELL, MATRIX}}
