"""Named loadings: which nodes or elements are loaded, what is prescribed there, how it is ramped.

A loading turns a mesh into the Dirichlet conditions (:class:`~netfem.fem.boundary.Prescribed`, values
``load × unit value``) and the global constraints (a prescribed stress) of a
:class:`~netfem.fem.assembly.MechanicalProblem`, and gives the load parameter at steps 0..n_steps
(``loads()``, step 0 unloaded, equal increments). The load parameter is the loading's own magnitude:

``FaceStretch`` (the paper's loading, Fig. 1b, and the box's other modes)
    load = λ - 1. ``mode`` "uniaxial" (the paper's): u1 = load · L1 on the face x1, u_i = 0 on the symmetry
    planes x_i = 0, y1 and z1 traction free; with ``rigid_cell`` every node of a cell element fixed (paper
    §2.2.1). The other modes (:data:`netfem.theory.loading_modes.MODES`, which has their closed forms on the
    box without a cell) prescribe u_a = load · L_a on the faces a1 they stretch, hold u_a = 0 on the faces
    they hold (tangential motion free, as on the symmetry planes) and leave the rest traction free:
    ``equibiaxial`` (x1 and y1 stretched), ``plane_strain`` (x1 stretched, y1 held), ``confined_compression``
    (z1 compressed, x1 and y1 held).
``CellContraction`` (a rigid contracting cell)
    load = ε_c: u = -ε_c X on every node of a cell element (the cell elements carry no material), the
    symmetry planes as above, the outer faces x1, y1, z1 fixed (u = 0) or traction free.
``ActiveCellStress`` (an active deformable cell)
    load = T_a [kPa]: σ = σ_passive + T_a I in the cell elements (Eq. (10) with p = -T_a prescribed,
    :class:`~netfem.fem.constraints.PrescribedCellStress`), the symmetry planes and outer faces as for
    ``CellContraction``.

On a mesh of :mod:`netfem.mesh.radial` the face sets x1, y1, z1 of a spherical shell are the three
patches of its outer sphere, so "outer fixed" fixes the whole outer surface there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from netfem.fem.boundary import Prescribed, box_extent, paper_bcs
from netfem.fem.constraints import PrescribedCellStress
from netfem.mesh.model import CELL, HexMesh
from netfem.theory.loading_modes import MODES

OUTER = ("fixed", "free")


def linear_ramp(final: float, n_steps: int) -> np.ndarray:
    """Load parameter at steps 0..n_steps, equal increments from 0 to ``final``: (n_steps + 1,) float64."""
    return float(final) * np.arange(n_steps + 1) / n_steps


def _check_steps(n_steps) -> int:
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    return int(n_steps)


def _check_outer(outer) -> None:
    if outer not in OUTER:
        raise ValueError(f"outer must be one of {OUTER}, got {outer!r}")


def _face(mesh: HexMesh, key: str) -> np.ndarray:
    nodes = mesh.face_nodes.get(key)
    if nodes is None or len(nodes) == 0:
        raise ValueError(f"mesh '{mesh.name}' has no nodes in face set '{key}'")
    return np.asarray(nodes, dtype=np.int64)


def _symmetry_and_outer(mesh: HexMesh, outer: str) -> list:
    """u_i = 0 on the symmetry plane x_i = 0; with outer "fixed", u = 0 on x1, y1, z1."""
    parts = [(3 * _face(mesh, f"{label}0") + axis, 0.0) for axis, label in enumerate("xyz")]
    if outer == "fixed":
        for label in "xyz":
            nodes = _face(mesh, f"{label}1")
            parts.append(((3 * nodes[:, None] + np.arange(3)).ravel(), 0.0))
    return parts


def _cell_elements(mesh: HexMesh, what: str) -> np.ndarray:
    cell = np.nonzero(np.asarray(mesh.element_region) == CELL)[0]
    if cell.size == 0:
        raise ValueError(f"mesh '{mesh.name}' has no cell elements for {what}")
    return cell


@dataclass(frozen=True)
class FaceStretch:
    """The box's faces stretched to ``final_stretch`` λ in ``n_steps`` equal steps, by ``mode`` (module
    docstring): uniaxial, the default, is Fig. 1b's stretch of the x1 face."""

    final_stretch: float
    n_steps: int
    rigid_cell: bool = False
    mode: str = "uniaxial"
    kind: ClassVar[str] = "face_stretch"

    def __post_init__(self):
        _check_steps(self.n_steps)
        if not math.isfinite(self.final_stretch):
            raise ValueError(f"final_stretch must be finite, got {self.final_stretch!r}")
        if self.mode not in MODES:
            raise ValueError(f"unknown loading mode {self.mode!r} (known: {', '.join(MODES)})")
        if self.mode != "uniaxial" and not self.final_stretch > 0:
            raise ValueError(f"final_stretch must be > 0 (a stretch), got {self.final_stretch!r}")
        if self.mode == "confined_compression" and not self.final_stretch < 1:
            raise ValueError(f"confined_compression compresses: final_stretch must be < 1, got {self.final_stretch!r}")

    @property
    def axes(self) -> tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]:
        """(stretched, held, free) axes 0, 1, 2 of the faces x1, y1, z1."""
        return MODES[self.mode]

    def stretches(self) -> np.ndarray:
        """Applied stretch λ1 at steps 0..n_steps (n_steps + 1,): 1 + (λ_final - 1) k / n_steps."""
        return 1.0 + (self.final_stretch - 1.0) * np.arange(self.n_steps + 1) / self.n_steps

    def loads(self) -> np.ndarray:
        """load = λ1 - 1 at steps 0..n_steps (the unit value of the x1 face is L1)."""
        return self.stretches() - 1.0

    def prescribed(self, mesh: HexMesh) -> Prescribed:
        if self.mode == "uniaxial":
            return paper_bcs(mesh, rigid_cell=self.rigid_cell)
        stretched, held, _ = self.axes
        L = box_extent(mesh)
        parts = _symmetry_and_outer(mesh, "free")
        for axis in stretched:
            parts.append((3 * _face(mesh, f"{'xyz'[axis]}1") + axis, float(L[axis])))
        for axis in held:
            parts.append((3 * _face(mesh, f"{'xyz'[axis]}1") + axis, 0.0))
        if self.rigid_cell:
            nodes = np.unique(np.asarray(mesh.hexes)[_cell_elements(mesh, "a rigid cell")])
            parts.append(((3 * nodes[:, None] + np.arange(3)).ravel(), 0.0))
        return Prescribed.combine(parts, 3 * mesh.n_nodes)

    def constraints(self, mesh: HexMesh, small_strain: bool) -> list:
        return []


@dataclass(frozen=True)
class CellContraction:
    """A rigid cell contracting radially by ``contraction`` ε_c ∈ [0, 1): u = -ε_c X on the cell's nodes."""

    contraction: float
    n_steps: int
    outer: str = "fixed"
    kind: ClassVar[str] = "cell_contraction"

    def __post_init__(self):
        _check_steps(self.n_steps)
        _check_outer(self.outer)
        if not (math.isfinite(self.contraction) and 0.0 <= self.contraction < 1.0):
            raise ValueError(f"contraction must lie in [0, 1), got {self.contraction!r}")

    def loads(self) -> np.ndarray:
        """load = ε_c at steps 0..n_steps."""
        return linear_ramp(self.contraction, self.n_steps)

    def prescribed(self, mesh: HexMesh) -> Prescribed:
        parts = _symmetry_and_outer(mesh, self.outer)
        nodes = np.unique(np.asarray(mesh.hexes)[_cell_elements(mesh, "a contracting cell")])
        # unit value -X (+ 0.0: a coordinate 0 on a symmetry plane gives +0, the plane's own value)
        unit = -mesh.nodes[nodes] + 0.0
        parts.append(((3 * nodes[:, None] + np.arange(3)).ravel(), unit.ravel()))
        return Prescribed.combine(parts, 3 * mesh.n_nodes)

    def constraints(self, mesh: HexMesh, small_strain: bool) -> list:
        return []


@dataclass(frozen=True)
class ActiveCellStress:
    """A prescribed isotropic active stress ``T_a_kPa`` ≥ 0 in the deformable cell (Eq. 10, p = -T_a)."""

    T_a_kPa: float
    n_steps: int
    outer: str = "fixed"
    kind: ClassVar[str] = "active_cell_stress"

    def __post_init__(self):
        _check_steps(self.n_steps)
        _check_outer(self.outer)
        if not (math.isfinite(self.T_a_kPa) and self.T_a_kPa >= 0.0):
            raise ValueError(f"T_a_kPa must be >= 0 and finite, got {self.T_a_kPa!r}")

    def loads(self) -> np.ndarray:
        """load = T_a [kPa] at steps 0..n_steps."""
        return linear_ramp(self.T_a_kPa, self.n_steps)

    def prescribed(self, mesh: HexMesh) -> Prescribed:
        _cell_elements(mesh, "an active cell")
        return Prescribed.combine(_symmetry_and_outer(mesh, self.outer), 3 * mesh.n_nodes)

    def constraints(self, mesh: HexMesh, small_strain: bool) -> list:
        """The active stress as a global constraint without unknown (linear theory for ``small_strain``)."""
        return [PrescribedCellStress(mesh, _cell_elements(mesh, "an active cell"), small_strain=small_strain)]


Loading = FaceStretch | CellContraction | ActiveCellStress
