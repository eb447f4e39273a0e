"""Composite (homogenised) quantities of the box under the paper's loading (Fig. 1b).

Definitions (per step; L_i are the box edge lengths, unit cube in the paper):

- engineering strain ε11 = λ1 - 1 (= u1 on the x1 face / L1);
- composite σ11 [kPa] = total reaction force in direction 1 on the x1 face
  divided by the face's *current* area (finite strain: Cauchy), or by its
  *undeformed* area for a small-strain law (linear theory has one stress);
- lateral engineering strains ε22 = ū2(y1)/L2 and ε33 = ū3(z1)/L3 with ū the
  *area-weighted* mean displacement of the free face over its reference area
  (∫ u dA / A; equal to the nodal mean on a uniform face mesh);
- ν12 = -ε22/ε11, ν13 = -ε33/ε11, composite ν* = (ν12 + ν13)/2 (undefined,
  NaN, at ε11 = 0).

Cell shape (paper Fig. 9): the cell's extent along the x1 and x3 axes over the composite's,

    r1 = (X1_a + u1_a) / X1_a  /  (1 + ε11),       ε11 = u1 of the x1 face / L1
    r3 = (X3_c + u3_c) / X3_c  /  (1 + ε33),       ε33 = area-mean u3 of the z1 face / L3

with a the cell-surface node on the x1 axis (X2 = X3 = 0) and c the one on the x3 axis
(X1 = X2 = 0): the cell's stretch along an axis over the composite's stretch along it. r > 1: the
cell stretches more (direction 1) or contracts less (direction 3) than the composite
(:func:`cell_axis_nodes`, :func:`cell_dimension_ratios`).
"""

from __future__ import annotations

import numpy as np

from netfem.fem.boundary import box_extent
from netfem.fem.faces import face_quads, node_weights, vector_areas
from netfem.mesh.model import HexMesh
from netfem.theory.loading_modes import MODES, mode_ratios


class CompositeProbe:
    """Evaluates the composite quantities of one mesh from nodal displacements and forces, for the box's
    loading ``mode`` (:data:`netfem.theory.loading_modes.MODES`; "uniaxial" is the paper's, Fig. 1b)."""

    def __init__(self, mesh: HexMesh, small_strain: bool, mode: str = "uniaxial"):
        self.mesh = mesh
        self.small_strain = bool(small_strain)
        self.L = box_extent(mesh)
        if mode not in MODES:
            raise ValueError(f"unknown loading mode {mode!r} (known: {', '.join(MODES)})")
        self.mode = mode
        if mode != "uniaxial":
            self._init_mode(mesh)
            return
        self.x1_nodes = np.asarray(mesh.face_nodes["x1"], dtype=np.int64)
        self.x1_quads = face_quads(mesh.hexes, self.x1_nodes)
        if self.x1_quads.size == 0:
            raise ValueError(f"mesh '{mesh.name}': no element face lies on the x1 face")
        self.area0 = float(vector_areas(mesh.nodes, self.x1_quads)[:, 0].sum())
        self.weights = {}
        for key in ("y1", "z1"):
            q = face_quads(mesh.hexes, mesh.face_nodes[key])
            if q.size == 0:
                raise ValueError(f"mesh '{mesh.name}': no element face lies on the {key} face")
            self.weights[key] = node_weights(mesh.nodes, q)

    def _init_mode(self, mesh: HexMesh) -> None:
        stretched, held, free = MODES[self.mode]
        self.faces = {}
        for axis in range(3):
            key = f"{'xyz'[axis]}1"
            nodes = np.asarray(mesh.face_nodes[key], dtype=np.int64)
            quads = face_quads(mesh.hexes, nodes)
            if quads.size == 0:
                raise ValueError(f"mesh '{mesh.name}': no element face lies on the {key} face")
            self.faces[axis] = (nodes, quads, float(vector_areas(mesh.nodes, quads)[:, axis].sum()),
                                node_weights(mesh.nodes, quads))

    def _measure_mode(self, u: np.ndarray, f_int: np.ndarray, applied_stretch: float) -> dict:
        """A non-uniaxial mode: the normal stress on every stretched or held face (its reaction force over its
        reference area for small strain, its current area otherwise: Cauchy) with that area, the normal strain of every face
        (engineering: λ - 1 on the stretched ones, 0 on the held, the mean normal displacement over L on the
        free), and the ratios the mode defines (``loading_modes.mode_ratios``)."""
        stretched, held, free = MODES[self.mode]
        f = f_int.reshape(-1, 3)
        strain, stress, out = np.zeros(3), np.full(3, np.nan), {}
        for axis in range(3):
            nodes, quads, area0, w = self.faces[axis]
            if axis in free:
                strain[axis] = float(w @ u[:, axis] / w.sum()) / self.L[axis]
                stress[axis] = 0.0
                continue
            strain[axis] = applied_stretch - 1.0 if axis in stretched else 0.0
            force = float(f[nodes, axis].sum())
            area = area0 if self.small_strain else float(vector_areas(self.mesh.nodes + u, quads)[:, axis].sum())
            stress[axis] = force / area
            out[f"composite_stress_{axis + 1}{axis + 1}"] = stress[axis]
            out[f"{'xyz'[axis]}1_face_area"] = area
        for axis in range(3):
            out[f"composite_strain_{axis + 1}{axis + 1}"] = strain[axis]
        out["engineering_strain"] = applied_stretch - 1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            out.update(mode_ratios(self.mode, strain, stress))
        return out

    def measure(self, u: np.ndarray, f_int: np.ndarray, applied_stretch: float) -> dict:
        """Composite quantities for displacements ``u`` (n_nodes, 3) and nodal forces ``f_int`` (3 n_nodes,)."""
        if self.mode != "uniaxial":
            return self._measure_mode(u, f_int, applied_stretch)
        force = float(f_int.reshape(-1, 3)[self.x1_nodes, 0].sum())
        area = float(vector_areas(self.mesh.nodes + u, self.x1_quads)[:, 0].sum())
        strain = applied_stretch - 1.0
        lat = {}
        for key, comp, L in (("y1", 1, self.L[1]), ("z1", 2, self.L[2])):
            w = self.weights[key]
            lat[key] = float(w @ u[:, comp] / w.sum()) / L
        with np.errstate(invalid="ignore", divide="ignore"):
            nu12 = -lat["y1"] / strain if strain != 0 else np.nan
            nu13 = -lat["z1"] / strain if strain != 0 else np.nan
        return {
            "reaction_force_1": force,
            "x1_face_area": area,
            "composite_stress_11": force / (self.area0 if self.small_strain else area),
            "engineering_strain": strain,
            "lateral_strain_22": lat["y1"],
            "lateral_strain_33": lat["z1"],
            "poisson_ratio_12": nu12,
            "poisson_ratio_13": nu13,
            "composite_poisson_ratio": 0.5 * (nu12 + nu13),
        }


def moduli(strain: np.ndarray, stress: np.ndarray) -> tuple[float, float]:
    """(E_tangent, E_secant) [kPa] at the last step: backward difference of the last two steps, σ/ε."""
    strain = np.asarray(strain, dtype=np.float64)
    stress = np.asarray(stress, dtype=np.float64)
    if strain.size < 2 or strain[-1] == strain[-2]:
        raise ValueError("need two distinct strains for a tangent modulus")
    tangent = (stress[-1] - stress[-2]) / (strain[-1] - strain[-2])
    secant = stress[-1] / strain[-1] if strain[-1] != 0 else np.nan
    return float(tangent), float(secant)


def cell_axis_nodes(mesh, tol: float = 1e-9) -> tuple[int, int]:
    """(a, c): the cell-surface nodes on the x1 axis and on the x3 axis (-1 where there is none)."""
    quads = np.asarray(mesh.cell_surface_quads)
    if quads.size == 0:
        return -1, -1
    nodes = np.unique(quads)
    X = mesh.nodes[nodes]
    scale = tol * max(1.0, float(np.abs(mesh.nodes).max()))
    out = []
    for axis in (0, 2):
        others = [i for i in range(3) if i != axis]
        on = np.all(np.abs(X[:, others]) <= scale, axis=1) & (X[:, axis] > scale)
        out.append(int(nodes[on][np.argmax(X[on, axis])]) if on.any() else -1)
    return out[0], out[1]


def cell_dimension_ratios(mesh, u: np.ndarray, axis_nodes: tuple[int, int], strain_11: float,
                          strain_33: float) -> tuple[float, float]:
    """(r1, r3) of the module docstring for displacements ``u`` (n_nodes, 3)."""
    a, c = axis_nodes
    r1 = ((mesh.nodes[a, 0] + u[a, 0]) / mesh.nodes[a, 0]) / (1.0 + strain_11) if a >= 0 else np.nan
    r3 = ((mesh.nodes[c, 2] + u[c, 2]) / mesh.nodes[c, 2]) / (1.0 + strain_33) if c >= 0 else np.nan
    return float(r1), float(r3)
