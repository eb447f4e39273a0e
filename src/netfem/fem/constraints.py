"""Cytoplasmic pressure of a deformable cell (paper §2.2.2, Eq. 10) as a global constraint.

Eq. (10) adds one uniform pressure p to the Cauchy stress of every cell element,
σ_cell = σ_network - p I, with p chosen so that the *total* cell volume stays
constant (single elements may change volume). In the total-Lagrangian weak
form (reference X, current x = X + u) the pressure part of the first Piola
stress is P_p = -p J F⁻ᵀ, and since δJ = J F⁻ᵀ : δF,

    ∫_cell P_p : ∇_X δu dV = -p δV,      V(u) = Σ_cell e Σ_g J_g w_g det J_g,

so the pressure's nodal force is ``-p ∂V/∂u`` and its tangent ``-p ∂²V/∂u²``.
With the cofactor cof F = J F⁻ᵀ, ∂V/∂u_ai = Σ_g cof_iJ ∂N_a/∂X_J w_g and, from
∂cof_iJ/∂F_kL = J (F⁻¹_Ji F⁻¹_Lk - F⁻¹_Jk F⁻¹_Li) = ε_ikm ε_JLN F_mN,

    ∂²V/∂u_ai ∂u_bk = Σ_g w_g ε_ikm [F (∇_X N_a × ∇_X N_b)]_m,

which the kernel evaluates in this polynomial form (no inverse of F). The 2×2×2
Gauss rule integrates J of a trilinear hexahedron exactly, so V is the exact
volume enclosed by the deformed (bilinear) cell surface.

Modes (one code path for every network cell)
--------------------------------------------
``incompressible``
    p is a Lagrange multiplier (one extra unknown q = [p]); the constraint row is
    h(u) = -(V - V0) = 0. Stationarity of W(u) - p (V - V0) gives the symmetric
    saddle-point Newton system
    ``[[K - p ∂²V/∂u², -∂V/∂u], [-∂V/∂uᵀ, 0]]``.
``bulk``
    a finite cell bulk modulus K_c: p = -K_c (V/V0 - 1). Eliminating p would add
    the rank-one block (K_c/V0) ∂V/∂u ⊗ ∂V/∂u to K: dense over all cell dofs
    (~500 on the coarse mesh: ~2.5·10⁵ entries, as many as the rest of K, and it
    fills the factorization). Instead p stays an unknown (mixed form, energy
    W - p (V - V0) - V0 p²/(2 K_c)): h(u, p) = -(V - V0) - (V0/K_c) p = 0,
    K_pp = -V0/K_c. The matrix keeps one bordered row/column and is the
    incompressible one plus a diagonal entry (K_c → ∞ is the incompressible
    system itself). At convergence p = -K_c (V/V0 - 1) to solver tolerance.
``none``
    (compressible cell, or a rigid cell whose nodes are all prescribed: there an
    incompressibility row would be empty and the system singular)
    p ≡ 0, no unknown, no force, no tangent: the problem is bit for bit the one
    without the constraint (compressible cell), while ``cell_volume`` etc. still
    serve the outputs.

The constraint row is scaled by the reference volume: ``residual_scale = V0``,
so the Newton loop's relative check on it reads |V/V0 - 1 (+ p/K_c)| ≤ rtol.

Sign: p > 0 is a compressive (outward-pushing) cytoplasmic pressure; the
pressure part of the cell-surface normal traction is n·(-p I)·n = -p.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from netfem.fem import hex8
from netfem.fem.assembly import ConstraintLinearization, Kinematics
from netfem.geometry.tensor3 import cofactor3
from netfem.mesh.model import CELL

MODES = ("incompressible", "bulk", "none")


# ----------------------------------------------------------------------------- kernel
@numba.njit(cache=True)
def _volume_kernel(u, hexes, dndx, wdet, order, slot, vol_e, dV, hdata, p_scale):
    """Cell volume and its derivatives over the cell elements.

    u (n_nodes, 3); hexes (n_c, 8); dndx (n_c, 8, 8, 3); wdet (n_c, 8).
    order 0: per-element volumes ``vol_e`` (n_c,) only; ≥ 1: also ``dV`` (3 n_nodes,)
    += ∂V/∂u; 2: also ``hdata`` (CSR data, via ``slot`` (n_c, 24, 24)) += p_scale ∂²V/∂u².
    """
    F = np.empty((3, 3))
    cof = np.empty((3, 3))
    c = np.empty(3)
    v = np.empty(3)
    ke = np.empty((24, 24))
    for e in range(hexes.shape[0]):
        ve = 0.0
        if order >= 2:
            ke[:, :] = 0.0
        for g in range(8):
            for i in range(3):
                for J in range(3):
                    s = 1.0 if i == J else 0.0
                    for a in range(8):
                        s += u[hexes[e, a], i] * dndx[e, g, a, J]
                    F[i, J] = s
            # cofactor cof = J F⁻ᵀ (polynomial in F), J by the first row
            J = cofactor3(F, cof)
            w = wdet[e, g]
            ve += J * w
            if order >= 1:
                for a in range(8):
                    base = 3 * hexes[e, a]
                    for i in range(3):
                        s = 0.0
                        for L in range(3):
                            s += cof[i, L] * dndx[e, g, a, L]
                        dV[base + i] += w * s
            if order >= 2:
                for a in range(8):
                    for b in range(8):
                        # c = ∇N_a × ∇N_b, v = F c; block (a, b) is w ε_ikm v_m
                        c[0] = dndx[e, g, a, 1] * dndx[e, g, b, 2] - dndx[e, g, a, 2] * dndx[e, g, b, 1]
                        c[1] = dndx[e, g, a, 2] * dndx[e, g, b, 0] - dndx[e, g, a, 0] * dndx[e, g, b, 2]
                        c[2] = dndx[e, g, a, 0] * dndx[e, g, b, 1] - dndx[e, g, a, 1] * dndx[e, g, b, 0]
                        for m in range(3):
                            v[m] = w * (F[m, 0] * c[0] + F[m, 1] * c[1] + F[m, 2] * c[2])
                        r = 3 * a
                        q = 3 * b
                        ke[r + 0, q + 1] += v[2]
                        ke[r + 1, q + 0] -= v[2]
                        ke[r + 1, q + 2] += v[0]
                        ke[r + 2, q + 1] -= v[0]
                        ke[r + 2, q + 0] += v[1]
                        ke[r + 0, q + 2] -= v[1]
        vol_e[e] = ve
        if order >= 2:
            for r in range(24):
                for q in range(24):
                    hdata[slot[e, r, q]] += p_scale * ke[r, q]


# ----------------------------------------------------------------------------- the constraint
class CellPressure:
    """One cytoplasmic pressure p for the whole cell (Eq. 10), a :class:`GlobalConstraint`.

    Parameters
    ----------
    mesh_or_arrays : HexMesh, or any object with ``nodes`` and ``hexes`` (a
        MechanicalProblem), or a tuple ``(nodes (n_nodes, 3), hexes (n_elements, 8))``.
        Must be the mesh of the problem the constraint is added to.
    cell_elements : (k,) int element indices of the cell; None takes the
        ``element_region == CELL`` elements of a HexMesh.
    mode : "incompressible" | "bulk" | "none" (module docstring).
    K_cell_kPa : cell bulk modulus K_c [kPa], > 0 and finite; required for (and
        only accepted with) mode "bulk".

    Attributes
    ----------
    n_unknowns : 1 (incompressible, bulk) or 0 (none); the unknown is p [kPa].
    V0 : reference cell volume (mesh length units cubed).
    cell_elements : (k,) int64.
    """

    def __init__(self, mesh_or_arrays, cell_elements=None, mode: str = "incompressible",
                 K_cell_kPa: float | None = None):
        if isinstance(mesh_or_arrays, tuple) and len(mesh_or_arrays) == 2:
            nodes, hexes = mesh_or_arrays
            mesh = None
        elif hasattr(mesh_or_arrays, "nodes") and hasattr(mesh_or_arrays, "hexes"):
            mesh = mesh_or_arrays
            nodes, hexes = mesh.nodes, mesh.hexes
        else:
            raise ValueError("mesh_or_arrays must be a HexMesh (or an object with nodes and hexes) "
                             "or a tuple (nodes, hexes)")
        nodes = np.ascontiguousarray(nodes, dtype=np.float64)
        hexes = np.ascontiguousarray(hexes, dtype=np.int64)
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise ValueError(f"nodes must have shape (n_nodes, 3), got {nodes.shape}")
        if hexes.ndim != 2 or hexes.shape[1] != 8:
            raise ValueError(f"hexes must have shape (n_elements, 8), got {hexes.shape}")
        if cell_elements is None:
            region = getattr(mesh, "element_region", None)
            if region is None:
                raise ValueError("cell_elements is required unless mesh_or_arrays is a HexMesh")
            cell_elements = np.nonzero(np.asarray(region) == CELL)[0]
        cell = np.asarray(cell_elements)
        if cell.ndim != 1 or cell.size == 0:
            raise ValueError(f"cell_elements must be a non-empty 1-D array, got shape {cell.shape}")
        if not np.issubdtype(cell.dtype, np.integer):
            raise ValueError(f"cell_elements must be integer element indices, got dtype {cell.dtype}")
        cell = cell.astype(np.int64)
        if cell.min() < 0 or cell.max() >= hexes.shape[0]:
            raise ValueError(f"cell_elements out of range [0, {hexes.shape[0]})")
        if np.unique(cell).size != cell.size:
            raise ValueError("cell_elements lists an element twice")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if mode == "bulk":
            if K_cell_kPa is None or not (np.isfinite(K_cell_kPa) and K_cell_kPa > 0):
                raise ValueError(f"mode 'bulk' needs K_cell_kPa > 0 and finite, got {K_cell_kPa}")
            self.K_cell = float(K_cell_kPa)
        else:
            if K_cell_kPa is not None:
                raise ValueError(f"K_cell_kPa is only used with mode 'bulk' (mode is {mode!r})")
            self.K_cell = None
        self.mode = mode
        self.n_unknowns = 0 if mode == "none" else 1
        self.mesh = mesh
        self.n_nodes = nodes.shape[0]
        self.n_dofs = 3 * self.n_nodes
        self.n_elements = hexes.shape[0]
        self.cell_elements = cell
        self._hexes = np.ascontiguousarray(hexes[cell])
        self._dndx, self._wdet = hex8.reference_gradients(nodes, self._hexes)
        self.element_volumes0 = self._wdet.sum(axis=1)
        self.V0 = float(self.element_volumes0.sum())
        self.cell_nodes = np.unique(self._hexes)
        self.cell_dofs = (3 * self.cell_nodes[:, None] + np.arange(3)).ravel()
        self._nodes = nodes
        self._build_pattern()
        self._trial_p = 0.0
        self._accepted_p = 0.0

    def _build_pattern(self):
        """CSR pattern (full dofs) of ∂²V/∂u² and each element entry's slot in its data."""
        ldofs = (3 * self._hexes[:, :, None] + np.arange(3)).reshape(-1, 24)
        rows = np.broadcast_to(ldofs[:, :, None], (ldofs.shape[0], 24, 24))
        cols = np.broadcast_to(ldofs[:, None, :], (ldofs.shape[0], 24, 24))
        keys = rows.astype(np.int64) * self.n_dofs + cols
        uniq, inverse = np.unique(keys.ravel(), return_inverse=True)
        self._slot = np.ascontiguousarray(inverse.reshape(keys.shape).astype(np.int64))
        r = uniq // self.n_dofs
        indptr = np.zeros(self.n_dofs + 1, dtype=np.int64)
        np.add.at(indptr, r + 1, 1)
        self._indptr = np.cumsum(indptr)
        self._indices = (uniq % self.n_dofs).astype(np.int64)
        self._nnz = uniq.size
        self._col_rows = self.cell_dofs  # pattern of the bordered column ∂V/∂u

    # -- volume and derivatives
    def _u(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=np.float64)
        if u.shape == (self.n_dofs,):
            u = u.reshape(self.n_nodes, 3)
        if u.shape != (self.n_nodes, 3):
            raise ValueError(f"u must have shape ({self.n_nodes}, 3) or ({self.n_dofs},), got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError("u contains non-finite values")
        return np.ascontiguousarray(u)

    def _evaluate(self, u, order, p_scale=1.0):
        vol_e = np.empty(self._hexes.shape[0])
        dV = np.zeros(self.n_dofs if order >= 1 else 0)
        hdata = np.zeros(self._nnz if order >= 2 else 0)
        _volume_kernel(u, self._hexes, self._dndx, self._wdet, order, self._slot, vol_e, dV, hdata,
                       float(p_scale))
        return vol_e, dV, hdata

    def _matrix(self, hdata) -> sp.csr_matrix:
        return sp.csr_matrix((hdata, self._indices, self._indptr), shape=(self.n_dofs, self.n_dofs))

    def element_volumes(self, u) -> np.ndarray:
        """Current volume of each cell element (k,), in the order of ``cell_elements``."""
        return self._evaluate(self._u(u), 0)[0]

    def cell_volume(self, u) -> float:
        """Current total cell volume V(u) = Σ_e Σ_g J w for displacements u (n_nodes, 3) or (3 n_nodes,)."""
        return float(self.element_volumes(u).sum())

    def volume_derivatives(self, u, second: bool = True):
        """(V, ∂V/∂u (3 n_nodes,), ∂²V/∂u² (3 n_nodes, 3 n_nodes) CSR or None), dof = 3 node + component."""
        vol_e, dV, hdata = self._evaluate(self._u(u), 2 if second else 1)
        return float(vol_e.sum()), dV, (self._matrix(hdata) if second else None)

    # -- the GlobalConstraint interface
    def linearize(self, kin: Kinematics, q: np.ndarray, tangent: bool) -> ConstraintLinearization:
        """Pressure force -p ∂V/∂u, constraint row h = -(V - V0) [- (V0/K_c) p] and their tangents."""
        if kin.u.shape != (self.n_nodes, 3) or kin.hexes.shape[0] != self.n_elements:
            raise ValueError(
                f"CellPressure was built for a mesh of {self.n_nodes} nodes / {self.n_elements} elements, "
                f"the problem has {kin.u.shape[0]} / {kin.hexes.shape[0]}")
        q = np.asarray(q, dtype=np.float64).reshape(-1)
        if q.shape != (self.n_unknowns,):
            raise ValueError(f"q must have shape ({self.n_unknowns},), got {q.shape}")
        if self.mode == "none":
            self._trial_p = 0.0
            return ConstraintLinearization(force=np.zeros(self.n_dofs), residual=np.zeros(0),
                                           residual_scale=1.0)
        p = float(q[0])
        self._trial_p = p
        u = np.ascontiguousarray(kin.u, dtype=np.float64)
        # the tangent's geometric block is -p ∂²V/∂u²: the kernel scales it on the fly
        vol_e, dV, hdata = self._evaluate(u, 2 if tangent else 1, p_scale=-p)
        V = float(vol_e.sum())
        K_pp = 0.0 if self.mode == "incompressible" else -self.V0 / self.K_cell
        h = -(V - self.V0) + K_pp * p
        # Eq. (10): the -p δ_ij of the cell stress as nodal forces, -p ∂V/∂u; h: total volume (or bulk law)
        lin = ConstraintLinearization(force=-p * dV, residual=np.array([h]), residual_scale=self.V0)
        if tangent:
            col = sp.csr_matrix((-dV[self._col_rows], (self._col_rows, np.zeros(self._col_rows.size, np.int64))),
                                shape=(self.n_dofs, 1))
            lin.K_uu = self._matrix(hdata)
            lin.K_uq = col
            lin.K_qu = col.T.tocsr()
            lin.K_qq = sp.csr_matrix(np.array([[K_pp]]))
        return lin

    def accept(self) -> None:
        self._accepted_p = self._trial_p

    def reject(self) -> None:
        self._trial_p = self._accepted_p

    def restore(self, p: float) -> None:
        """Set the accepted (and trial) pressure, e.g. when resuming from a checkpoint whose
        unknown vector holds p (``pressure(q=...)`` of that vector)."""
        p = float(p)
        if not np.isfinite(p) or (self.mode == "none" and p != 0.0):
            raise ValueError(f"cannot restore pressure {p} in mode {self.mode!r}")
        self._trial_p = self._accepted_p = p

    # -- outputs
    def unknowns(self, problem, x: np.ndarray) -> np.ndarray:
        """This constraint's unknowns (n_unknowns,) inside the unknown vector ``x`` of ``problem``."""
        off = problem.n_free
        for c in problem.constraints:
            if c is self:
                return np.asarray(x)[off:off + self.n_unknowns]
            off += int(c.n_unknowns)
        raise ValueError("this CellPressure is not one of the problem's constraints")

    def pressure(self, q: np.ndarray | None = None, u: np.ndarray | None = None) -> float:
        """Cytoplasmic pressure p [kPa] (> 0 compressive).

        ``q`` (the constraint's unknowns, see :meth:`unknowns`): p = q[0]. Else, in
        mode "bulk" with ``u``: the constitutive value -K_c (V(u)/V0 - 1). Else the
        pressure of the last accepted (converged) state. Mode "none": 0.
        """
        if self.mode == "none":
            return 0.0
        if q is not None:
            q = np.asarray(q, dtype=np.float64).reshape(-1)
            if q.shape != (1,):
                raise ValueError(f"q must have shape (1,), got {q.shape}")
            return float(q[0])
        if u is not None:
            if self.mode != "bulk":
                raise ValueError("pressure(u=...) is defined in mode 'bulk' only (p is an unknown otherwise)")
            return -self.K_cell * (self.cell_volume(u) / self.V0 - 1.0)
        return self._accepted_p

    def volume_ratio(self, u) -> float:
        """V(u)/V0."""
        return self.cell_volume(u) / self.V0

    def _surface_quads(self) -> np.ndarray:
        quads = getattr(self.mesh, "cell_surface_quads", None)
        if quads is None:
            raise ValueError("cell-surface outputs need a HexMesh with cell_surface_quads")
        return np.asarray(quads, dtype=np.int64)

    def pressure_traction(self, p: float | None = None) -> np.ndarray:
        """Pressure part n·(-p I)·n = -p [kPa] of the normal traction on each cell-surface quad (n_quads,).

        ``p`` defaults to the last accepted pressure."""
        p = self.pressure() if p is None else float(p)
        return np.full(self._surface_quads().shape[0], -p)

    def surface_normals(self, u) -> np.ndarray:
        """Current unit normals (n_quads, 3) of the cell-surface quads (out of the cell), at their centres.

        For the network part of the traction n·σ·n of the owning cell element."""
        quads = self._surface_quads()
        x = self._nodes + self._u(u)
        p = x[quads]
        a = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])  # ∝ the normal at the quad centre
        return a / np.linalg.norm(a, axis=1, keepdims=True)


# ----------------------------------------------------------------------------- a prescribed cell stress
class PrescribedCellStress:
    """A prescribed isotropic active stress T_a in the cell, σ_cell = σ_passive + T_a I: Eq. (10) with its
    pressure prescribed, p = -T_a, instead of solved for. A :class:`GlobalConstraint` with no unknown.

    T_a [kPa] is the problem's load parameter times ``scale`` (``Kinematics.load``; a ramp over the load
    steps is a ramp of the load). T_a > 0 is contractile: it pulls the cell surface inward.

    Finite strain (the default): the Cauchy stress gains T_a I, so P gains T_a J F⁻ᵀ, the nodal force is
    T_a ∂V/∂u and its tangent T_a ∂²V/∂u² (the cell-pressure kernel with p = -T_a, module docstring).
    ``small_strain=True`` (every material a small-strain law, e.g. Hooke, Eq. 8, whose stress is used as P):
    linear theory's T_a I as P, i.e. the constant force T_a ∂V/∂u at u = 0 and no tangent, so the problem
    stays linear in u and in T_a.

    Parameters
    ----------
    mesh_or_arrays, cell_elements : as :class:`CellPressure`.
    small_strain : bool.
    scale : float, T_a per unit load [kPa] (1: the load parameter is T_a in kPa).
    """

    n_unknowns = 0

    def __init__(self, mesh_or_arrays, cell_elements=None, small_strain: bool = False, scale: float = 1.0):
        if not np.isfinite(scale):
            raise ValueError(f"scale must be finite, got {scale}")
        self._volume = CellPressure(mesh_or_arrays, cell_elements, mode="none")
        self.cell_elements = self._volume.cell_elements
        self.small_strain = bool(small_strain)
        self.scale = float(scale)
        self.n_dofs = self._volume.n_dofs
        self._dV0 = self._volume.volume_derivatives(np.zeros(self.n_dofs), second=False)[1]
        self._trial = self._accepted = 0.0

    def active_stress(self, load: float) -> float:
        """T_a [kPa] at load parameter ``load``."""
        return self.scale * float(load)

    def linearize(self, kin: Kinematics, q: np.ndarray, tangent: bool) -> ConstraintLinearization:
        """Force T_a ∂V/∂u (Eq. 10 with p = -T_a) and, at finite strain, its tangent T_a ∂²V/∂u²."""
        if kin.u.shape != (self._volume.n_nodes, 3):
            raise ValueError(f"PrescribedCellStress was built for {self._volume.n_nodes} nodes, the problem has "
                             f"{kin.u.shape[0]}")
        T_a = self.active_stress(kin.load)
        self._trial = T_a
        if self.small_strain:
            return ConstraintLinearization(force=T_a * self._dV0, residual=np.zeros(0), residual_scale=1.0)
        u = np.ascontiguousarray(kin.u, dtype=np.float64)
        _, dV, hdata = self._volume._evaluate(u, 2 if tangent else 1, p_scale=T_a)
        lin = ConstraintLinearization(force=T_a * dV, residual=np.zeros(0), residual_scale=1.0)
        if tangent:
            lin.K_uu = self._volume._matrix(hdata)
        return lin

    def accept(self) -> None:
        self._accepted = self._trial

    def reject(self) -> None:
        self._trial = self._accepted

    def volume_ratio(self, u) -> float:
        """Cell volume V(u)/V0."""
        return self._volume.volume_ratio(u)
