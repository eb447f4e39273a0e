"""Total-Lagrangian internal force and tangent of a hex8 mesh, Dirichlet conditions by elimination.

Weak form (Eq. 5 without its right-hand side; docs/science.md, "The macroscopic balance, Eq. (5)"),
reference configuration:

    f_int[a, i] = Σ_e Σ_g  P_iJ(F_g) ∂N_a/∂X_J  w_g det J_g,
    K[a i, b k] = Σ_e Σ_g  ∂N_a/∂X_J A_iJkL ∂N_b/∂X_L  w_g det J_g,   A = ∂P/∂F.

Unknowns ``x`` are the free displacement dofs (dof = 3 node + component)
followed by the unknowns of the global constraints, if any. The prescribed
dofs are eliminated: their values enter through F, and the reduced tangent
K_ff is scattered straight into a CSR matrix whose pattern is computed once.

Extension point (cell pressure, Eq. 10): ``MechanicalProblem(constraints=[...])``
takes objects following :class:`GlobalConstraint`; each adds ``n_unknowns``
global unknowns q (the cell pressure p: one) and its residual rows; the
tangent is then the bordered (saddle-point) matrix

    [ K_ff + K^c_ff   K^c_fq ]
    [ K^c_qf          K^c_qq ]

built with ``scipy.sparse.bmat``. The Newton loop (:mod:`netfem.fem.solver`)
does not change: it only sees ``linearize``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numba
import numpy as np
import scipy.sparse as sp

from netfem.fem import hex8
from netfem.fem.boundary import Prescribed
from netfem.fem.materials.base import MaterialError, MaterialResponse, Section


# ----------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _scatter_section(elements, hexes, dndx, wdet, P, A, with_tangent, slot, f_int, data):
    """Add the section's element forces to ``f_int`` (n_dofs,) and tangents to ``data`` (CSR)."""
    ke = np.empty((24, 24))
    T = np.empty((8, 3, 3, 3))
    for k in range(elements.shape[0]):
        e = elements[k]
        if with_tangent:
            ke[:, :] = 0.0
        for g in range(8):
            p = 8 * k + g
            w = wdet[e, g]
            for a in range(8):
                base = 3 * hexes[e, a]
                for i in range(3):
                    s = 0.0
                    for J in range(3):
                        s += P[p, i, J] * dndx[e, g, a, J]
                    f_int[base + i] += w * s  # Eq. (5), left-hand side: the weak form of div σ
            if with_tangent:
                # T[a,i,k,L] = Σ_J ∂N_a/∂X_J A_iJkL
                for a in range(8):
                    for i in range(3):
                        for kk in range(3):
                            for L in range(3):
                                s = 0.0
                                for J in range(3):
                                    s += dndx[e, g, a, J] * A[p, i, J, kk, L]
                                T[a, i, kk, L] = s
                for a in range(8):
                    for i in range(3):
                        r = 3 * a + i
                        for b in range(8):
                            for kk in range(3):
                                s = 0.0
                                for L in range(3):
                                    s += T[a, i, kk, L] * dndx[e, g, b, L]
                                ke[r, 3 * b + kk] += w * s
        if with_tangent:
            for r in range(24):
                for c in range(24):
                    idx = slot[e, r, c]
                    if idx >= 0:
                        data[idx] += ke[r, c]


# ----------------------------------------------------------------------------- pattern
@dataclass(frozen=True)
class FreePattern:
    """CSR pattern of K_ff and, per element entry, its slot in the CSR data (-1: eliminated)."""

    n_free: int
    indptr: np.ndarray
    indices: np.ndarray
    slot: np.ndarray  # (n_elements, 24, 24) int64

    @property
    def nnz(self) -> int:
        return self.indices.shape[0]

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n_free, self.n_free))


def free_pattern(hexes: np.ndarray, active: np.ndarray, free_index: np.ndarray) -> FreePattern:
    """Pattern of the reduced tangent over the ``active`` elements.

    ``free_index`` (n_dofs,) gives each dof's row in the reduced system, -1 for a prescribed dof.
    """
    n_el = hexes.shape[0]
    n_free = int(free_index.max()) + 1 if free_index.size and free_index.max() >= 0 else 0
    ldofs = (3 * hexes[:, :, None] + np.arange(3)).reshape(n_el, 24)
    red = free_index[ldofs]  # (n_el, 24)
    slot = np.full((n_el, 24, 24), -1, dtype=np.int64)
    if active.size == 0 or n_free == 0:
        return FreePattern(n_free, np.zeros(n_free + 1, dtype=np.int32), np.zeros(0, dtype=np.int32), slot)
    ra = red[active]
    rows = np.broadcast_to(ra[:, :, None], (len(active), 24, 24))
    cols = np.broadcast_to(ra[:, None, :], (len(active), 24, 24))
    keep = (rows >= 0) & (cols >= 0)
    keys = rows.astype(np.int64) * n_free + cols
    uniq, inverse = np.unique(keys[keep], return_inverse=True)
    local = np.full(keys.shape, -1, dtype=np.int64)
    local[keep] = inverse
    slot[active] = local
    r = uniq // n_free
    indptr = np.zeros(n_free + 1, dtype=np.int64)
    np.add.at(indptr, r + 1, 1)
    indptr = np.cumsum(indptr)
    index_dtype = np.int32 if uniq.size < 2**31 else np.int64
    return FreePattern(n_free, indptr.astype(index_dtype), (uniq % n_free).astype(index_dtype), slot)


# ----------------------------------------------------------------------------- extension point
@dataclass
class Kinematics:
    """What a global constraint may read at the current iterate."""

    u: np.ndarray        # (n_nodes, 3) displacements
    F: np.ndarray        # (n_elements, 8, 3, 3) deformation gradients
    dndx: np.ndarray     # (n_elements, 8, 8, 3)
    wdet: np.ndarray     # (n_elements, 8)
    hexes: np.ndarray    # (n_elements, 8)
    load: float = 0.0    # the load parameter of the iterate (a prescribed stress ramps with it)


@dataclass
class ConstraintLinearization:
    """A global constraint's contribution at one iterate (full-dof numbering, n = 3 n_nodes).

    force : (n,) added to the internal force (e.g. the pressure's nodal forces).
    residual : (m,) the constraint equations g(u, q) (e.g. V/V0 - 1).
    residual_scale : float, so that |residual| / residual_scale is the relative error.
    K_uu : (n, n) sparse or None, ∂force/∂u.   K_uq : (n, m), ∂force/∂q.
    K_qu : (m, n), ∂g/∂u.   K_qq : (m, m), ∂g/∂q.   (tangents None when not asked.)
    """

    force: np.ndarray
    residual: np.ndarray
    residual_scale: float
    K_uu: object = None
    K_uq: object = None
    K_qu: object = None
    K_qq: object = None


class GlobalConstraint(Protocol):
    """Adds ``n_unknowns`` global unknowns and as many equations (e.g. the cell pressure, Eq. 10)."""

    n_unknowns: int

    def linearize(self, kin: Kinematics, q: np.ndarray, tangent: bool) -> ConstraintLinearization: ...

    def accept(self) -> None: ...

    def reject(self) -> None: ...


# ----------------------------------------------------------------------------- the problem
@dataclass
class Linearization:
    """Result of :meth:`MechanicalProblem.linearize` at one iterate."""

    residual: np.ndarray            # (n_unknowns,)
    matrix: sp.spmatrix | None      # (n_unknowns, n_unknowns) CSR, None when not asked
    f_int: np.ndarray               # (n_dofs,) internal (+ constraint) nodal forces
    force_scale: float              # max |f_int| over all dofs (reactions included)
    constraint_residuals: list = None  # [(g (m,), scale)] of each global constraint


class MechanicalProblem:
    """Static equilibrium of a hex8 mesh: sections of materials, Dirichlet conditions, constraints.

    Parameters
    ----------
    nodes : (n_nodes, 3) reference coordinates.
    hexes : (n_elements, 8) connectivity, gmsh order.
    sections : list of :class:`~netfem.fem.materials.base.Section`; elements in no
        section carry no material (a rigid cell: its nodes must all be prescribed).
    prescribed : :class:`~netfem.fem.boundary.Prescribed`.
    constraints : global constraints (extension point, see module docstring).
    label : used in error messages (the case name).
    """

    def __init__(self, nodes, hexes, sections: Sequence[Section], prescribed: Prescribed,
                 constraints: Sequence[GlobalConstraint] = (), label: str = ""):
        self.nodes = np.ascontiguousarray(nodes, dtype=np.float64)
        self.hexes = np.ascontiguousarray(hexes, dtype=np.int64)
        self.sections = list(sections)
        self.prescribed = prescribed
        self.constraints = list(constraints)
        self.label = label
        self.n_nodes = self.nodes.shape[0]
        self.n_elements = self.hexes.shape[0]
        self.n_dofs = 3 * self.n_nodes
        self.dndx, self.wdet = hex8.reference_gradients(self.nodes, self.hexes)

        owner = np.full(self.n_elements, -1, dtype=np.int64)
        for s_i, sec in enumerate(self.sections):
            if sec.elements.size and (sec.elements.min() < 0 or sec.elements.max() >= self.n_elements):
                raise ValueError(f"section '{sec.region}' refers to elements out of range")
            if np.any(owner[sec.elements] >= 0):
                raise ValueError(f"section '{sec.region}' overlaps another section")
            owner[sec.elements] = s_i
        self.element_section = owner
        self.active = np.nonzero(owner >= 0)[0]

        is_prescribed = np.zeros(self.n_dofs, dtype=bool)
        is_prescribed[prescribed.dofs] = True
        # A dof that no active element touches has no stiffness: it must be prescribed.
        touched = np.zeros(self.n_dofs, dtype=bool)
        touched[(3 * self.hexes[self.active][:, :, None] + np.arange(3)).ravel()] = True
        loose = ~touched & ~is_prescribed
        if loose.any():
            d = int(np.nonzero(loose)[0][0])
            raise ValueError(
                f"{label or 'problem'}: node {d // 3} belongs to no element with a material and is not "
                f"fixed ({int(loose.sum())} such dofs)"
            )
        self.free_dofs = np.nonzero(~is_prescribed)[0]
        self.free_index = np.full(self.n_dofs, -1, dtype=np.int64)
        self.free_index[self.free_dofs] = np.arange(self.free_dofs.size)
        self.n_free = self.free_dofs.size
        self.n_extra = sum(int(c.n_unknowns) for c in self.constraints)
        self.n_unknowns = self.n_free + self.n_extra
        self.pattern = free_pattern(self.hexes, self.active, self.free_index)
        self.last_responses: list[MaterialResponse | None] = [None] * len(self.sections)
        self.last_F: np.ndarray | None = None      # (n_elements, 8, 3, 3) of the last linearize
        self.last_f_int: np.ndarray | None = None  # (n_dofs,) nodal forces of the last linearize

    # -- unknowns ↔ displacements
    def displacement(self, x: np.ndarray, load: float) -> np.ndarray:
        """Full nodal displacements (n_nodes, 3) from unknowns ``x`` and the load parameter."""
        u = np.empty(self.n_dofs)
        u[self.prescribed.dofs] = load * self.prescribed.unit_values
        u[self.free_dofs] = x[: self.n_free]
        return u.reshape(self.n_nodes, 3)

    def initial_unknowns(self) -> np.ndarray:
        return np.zeros(self.n_unknowns)

    # -- the linearization the Newton loop needs
    def update_lagged(self) -> float | None:
        """Staggered constraints (a force frozen during a solve, e.g. the Eq. (5) body force):
        re-freeze each at the last converged linearization and return the largest relative change;
        None when the problem has none (the solve needs no second pass)."""
        changes = [c.update_lagged() for c in self.constraints if hasattr(c, "update_lagged")]
        return max(changes) if changes else None

    def linearize(self, x: np.ndarray, load: float, tangent: bool = True) -> Linearization:
        """Residual (and tangent) at unknowns ``x`` and load parameter ``load``.

        Raises :class:`MaterialError` (with element and Gauss point in the message)
        when a material cannot evaluate its F.
        """
        u = self.displacement(x, load)
        F = hex8.deformation_gradients(u, self.hexes, self.dndx)
        self.last_F = F
        f_int = np.zeros(self.n_dofs)
        data = np.zeros(self.pattern.nnz)
        for s_i, sec in enumerate(self.sections):
            Fs = F[sec.elements].reshape(-1, 3, 3)
            try:
                resp = sec.material.evaluate(Fs, tangent=tangent)
            except MaterialError as err:
                where = ""
                if err.points is not None and err.points.size:
                    p = int(err.points[0])
                    where = f" (element {int(sec.elements[p // 8])}, Gauss point {p % 8})"
                raise MaterialError(f"{sec.region}: {err}{where}", None if err.points is None
                                    else sec.elements[err.points // 8]) from err
            self.last_responses[s_i] = resp
            A = resp.dPdF if tangent else np.empty((0, 3, 3, 3, 3))
            _scatter_section(sec.elements, self.hexes, self.dndx, self.wdet,
                             np.ascontiguousarray(resp.P), np.ascontiguousarray(A), tangent,
                             self.pattern.slot, f_int, data)
        K = self.pattern.matrix(data) if tangent else None
        res_scale = []
        if self.constraints:
            kin = Kinematics(u=u, F=F, dndx=self.dndx, wdet=self.wdet, hexes=self.hexes, load=float(load))
            q_all = x[self.n_free:]
            rows_q = []
            off = 0
            K_add = None
            K_fq_cols, K_qf_rows, K_qq_blocks = [], [], []
            for c in self.constraints:
                m = int(c.n_unknowns)
                cl = c.linearize(kin, q_all[off:off + m], tangent)
                off += m
                f_int += cl.force
                rows_q.append(np.asarray(cl.residual, dtype=np.float64).reshape(m))
                if m > 0:
                    res_scale.append((np.asarray(cl.residual), float(cl.residual_scale)))
                if tangent:
                    fd = self.free_dofs
                    if cl.K_uu is not None:
                        kuu = sp.csr_matrix(cl.K_uu)[fd][:, fd]
                        K_add = kuu if K_add is None else K_add + kuu
                    if m > 0:
                        K_fq_cols.append(sp.csr_matrix(cl.K_uq)[fd])
                        K_qf_rows.append(sp.csr_matrix(cl.K_qu)[:, fd])
                        K_qq_blocks.append(sp.csr_matrix(cl.K_qq))
            r = np.concatenate([f_int[self.free_dofs]] + rows_q)
            if tangent:
                if K_add is not None:
                    K = (K + K_add).tocsr()
                if self.n_extra > 0:  # constraints with 0 unknowns (a body force) only add to K_ff
                    K = sp.bmat([[K, sp.hstack(K_fq_cols)],
                                 [sp.vstack(K_qf_rows), sp.block_diag(K_qq_blocks)]], format="csr")
        else:
            r = f_int[self.free_dofs].copy()
        force_scale = float(np.max(np.abs(f_int))) if f_int.size else 0.0
        self.last_f_int = f_int
        return Linearization(residual=r, matrix=K, f_int=f_int, force_scale=force_scale,
                             constraint_residuals=res_scale)

    def residual_norm(self, lin: Linearization) -> float:
        """Relative residual: max |r_u| / max |f_int| (reactions included), and each constraint's own."""
        ru = lin.residual[: self.n_free]
        scale = lin.force_scale if lin.force_scale > 0 else 1.0
        out = float(np.max(np.abs(ru))) / scale if ru.size else 0.0
        for res, s in lin.constraint_residuals or []:
            out = max(out, float(np.max(np.abs(res))) / (s if s > 0 else 1.0))
        return out

    def increment_norm(self, dx: np.ndarray, x: np.ndarray, load: float) -> float:
        """Relative increment: max |δu| / max |u| (prescribed values included)."""
        du = dx[: self.n_free]
        u = self.displacement(x, load)
        scale = float(np.max(np.abs(u))) if u.size else 0.0
        return float(np.max(np.abs(du))) / (scale if scale > 0 else 1.0) if du.size else 0.0

    def converged_state_error(self) -> str | None:
        """Ask every material with a ``converged_state_error()`` method whether the
        converged state is acceptable (e.g. no RVE at a saddle point: netfem.fem.materials.network); a reason
        or None."""
        for sec in self.sections:
            check = getattr(sec.material, "converged_state_error", None)
            reason = check() if check is not None else None
            if reason:
                return f"{sec.region}: {reason}"
        return None

    def accept(self) -> None:
        for sec in self.sections:
            sec.material.accept()
        for c in self.constraints:
            c.accept()

    def reject(self) -> None:
        for sec in self.sections:
            sec.material.reject()
        for c in self.constraints:
            c.reject()

    # -- output helpers
    def gauss_cauchy(self) -> np.ndarray:
        """Cauchy stress (n_elements, 8, 3, 3) [kPa] of the last linearization; NaN where no material."""
        out = np.full((self.n_elements, 8, 3, 3), np.nan)
        for sec, resp in zip(self.sections, self.last_responses):
            if resp is not None:
                out[sec.elements] = resp.sigma.reshape(-1, 8, 3, 3)
        return out

    @property
    def small_strain(self) -> bool:
        """True when every section's material is a small-strain law."""
        return bool(self.sections) and all(s.material.small_strain for s in self.sections)
