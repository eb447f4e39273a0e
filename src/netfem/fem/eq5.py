"""The volume-averaging correction of Eq. (5) as a body force (option ``eq5_correction``).

Derivation and choices: docs/science.md, "The Eq. (5) correction, as implemented".

Eq. (5) of the paper, σ_ij,i = (1/V) ∮ (σ^micro_ij - σ^macro_ij) u_k,i n_k dS, has a right-hand
side that vanishes for a statistically homogeneous RVE under affine boundary motion; the
maintained successor of the original code switches it off, and so does netfem by default.
With affine boundary motion u_k,i = H_ki (H = ∂u/∂x = I - F⁻¹, constant), the σ^macro part
integrates to zero over the closed RVE surface (∮ n dS = 0), and σ^micro is non-zero on the
surface only where fibers cross it: a fiber of force F_b and direction t carries the bar stress
(F_b/a) t⊗t over its cross-section a, which meets a face of normal n on a patch of area
a/|t·n| (Eq. (2): integrated over its patch, the fiber's micro stress gives its force). Hence the
crossings' part is

    Q_j = (1/V) Σ_b F_b t_j (t · Hᵀ n) / |t · n|          (b: boundary crossings)

In-plane part. Split Hᵀn = (n·Hn) n + P Hᵀn (P = I - n⊗n). The normal part gives
(n·Hn) F_b t_j sign(t·n): (n·Hn) times the force the fiber carries through the face, bounded.
The in-plane part is F_b t_j (t · P Hᵀn)/|t·n|, the in-plane micro stress integrated over the face,
which for bars is singular: a fiber lying in (or grazing) the face has an unbounded patch a/|t·n|.
It happens on real networks: fibers with both ends on one face (t·n ≈ 1e-17 in floating point
gave Q ≈ 1e15), and crosslinks that the RVE solve pulls onto a face plane (three fibers to one
face's crosslinks; Q ≈ 1e12 at 7.5 % on the reduced cell10 mesh). Its surface integral depends on
the fiber thickness, and its statistically homogeneous estimate, (face area) × ⟨σ⟩, is exactly what
the σ^macro term cancels. netfem therefore keeps the normal part only:

    Q_j = (1/V) Σ_b (n·H n) F_b t_j sign(t · n)          (b: crossings with |t·n| > TN_IN_FACE)

exact for H diagonal in the face axes (uniaxial loading of an unrotated RVE), and, like the full
form, zero for H = h I (Σ_b F_b t sign(t·n) is the sum of the boundary reactions, zero by the
RVE's equilibrium). With n = ±e_f (F diagonal), Q = (1/V) Σ_f H_ff R_f, R_f the reaction resultant
of face f: the imbalance R_a+ + R_a- of opposite faces of one finite RVE, a zero-mean fluctuation
(about 30-60 % of R_a+ for the ~60-crossing test networks), not a systematic term.

in RVE units (force unit A, RVE edge 1, V = det F, n the current unit normal F⁻ᵀN/|F⁻ᵀN| of the
crossing's face N). In physical units Q is a force per volume, Q̂ A / L³ (L the RVE edge), and
on the dimensionless macroscopic mesh (unit length ℓ) the equation σ_ij,i = Q_j reads
∂σ/∂x̂ = ℓ Q: a body force b = -ℓ Q̂ A / L³ [kPa per mesh length]. The result therefore
depends on ℓ/L, the size of the macroscopic unit cube in RVE edges, which the paper does not
give: ``macro_length_um`` (default 20 μm, so that the 10 % cell has a radius of 11.5 μm, a
fibroblast-sized cell; L ≈ 5.9 μm for ℓ_tot = 45, r_f = 100 nm, φ = 0.04, so ℓ/L ≈ 3.4).

The body force is held constant under virtual displacement (no tangent contribution): it enters
through the 0-unknown constraint hook of ``MechanicalProblem`` as nodal forces
f_a = ∫ N_a Q ℓ A/L³ dv (current volume, 2×2×2 Gauss). Each load (sub-)step is solved
*staggered*: a Newton solve with the force frozen (a dead load: Newton keeps its quadratic
convergence; evaluating the force at every iterate without its tangent made Newton converge
linearly and stall at 1e-10), then the force is re-evaluated from the converged state and the step
re-solved, until the force changes by ≤ ``NewtonOptions.lagged_rtol`` (``update_lagged``;
``netfem.fem.solver.solve_staggered``). A state is accepted only when it is in equilibrium with its own
body force. (Lagging the force by one step instead gave answers that depend on the step size:
rigid_network_10 on the reduced cell10 mesh, ℓ = 20 μm, σ11 3.98 / 3.91 / 3.65 kPa with
4 / 8 / 16 steps.)

Measured (reduced cell10 mesh, ~190-fiber networks, pool 1, rigid_network_10, σ11 / ν* at 10 %;
uncorrected 3.999 kPa / 0.825): ℓ = 5 μm (ℓ/L ≈ 0.85): 5-9 passes per step, 3.9746 / 3.9751 /
3.9759 kPa and ν* 0.8595 with 4 / 8 / 16 steps — independent of the step; ℓ = 10 μm: up to 29
passes, 3.904 kPa, ν* 0.928; ℓ = 20 μm (ℓ/L ≈ 3.4): the fixed point contracts at 1.25-2.5 %
(15 passes), stops contracting at 3.75 % and then diverges until an element inverts. The force
grows with the deformation it causes about ℓ/L times faster than the equilibrium resists it: at
ℓ = 20 μm (the study's default ``EQ5_MACRO_LENGTH_UM``; a study config must set ℓ) the correction has no stable
self-consistent state beyond a few percent: a run stops with a
:class:`~netfem.fem.solver.ConvergenceError` (the passes grow, or an element inverts).
"""

from __future__ import annotations

import numpy as np

from netfem.fem import hex8
from netfem.fem.assembly import ConstraintLinearization, Kinematics
from netfem.rve.crossings import boundary_face_labels, crossing_q
from netfem.rve.params import rve_edge_nm


class Eq5BodyForce:
    """Eq. (5)'s right-hand side as a dead body force on the network sections (0 unknowns).

    Parameters
    ----------
    materials : list of NetworkMaterial (the problem's network sections, in any order)
    pool : NetworkPool the materials' networks come from (face labels of boundary crosslinks)
    macro_length_um : physical edge ℓ of the macroscopic unit length, μm (module docstring)
    """

    n_unknowns = 0

    def __init__(self, materials, pool, macro_length_um: float):
        if not (np.isfinite(macro_length_um) and macro_length_um > 0):
            raise ValueError(f"macro_length_um must be a positive number, got {macro_length_um!r}")
        self.materials = list(materials)
        self.macro_length_nm = 1e3 * float(macro_length_um)
        self._faces = boundary_face_labels(self.materials[0].prepared, pool)
        self.last_Q = [None] * len(self.materials)  # (n_points, 3) per material, mesh units [kPa / length]
        self._frozen = None     # the force of the current solve (3 n_nodes,)
        self._frozen_at = None  # the Kinematics update_lagged evaluated it at
        self._accepted = None   # the force of the last accepted state
        self._kin = None

    def rve_q(self, mat) -> np.ndarray:
        """(n_points, 3) Q of the module docstring in RVE units (force unit A, RVE edge 1), trial state."""
        return crossing_q(mat.prepared, mat.point_networks, mat.trial, self._faces, mat.params.B)

    def body_force_density(self, mat) -> np.ndarray:
        """(n_points, 3) ℓ Q A / L³ at the material's Gauss points [kPa per mesh length], trial state."""
        prep = mat.prepared
        Q = self.rve_q(mat)
        ids = mat.point_networks
        L = rve_edge_nm(prep.total_length[ids], mat.params.fiber_radius_nm, mat.params.fiber_volume_fraction)
        scale = prep.stress_scale_kPa(mat.params)[ids] * (self.macro_length_nm / L)
        return Q * scale[:, None]

    def nodal_force(self, F: np.ndarray, wdet: np.ndarray, hexes: np.ndarray) -> np.ndarray:
        """(3 n_nodes,) f_a = Σ_g N_a(g) Q_g dv_g from the materials' trial states (F, wdet: the mesh's)."""
        force = np.zeros(3 * (int(hexes.max()) + 1 if hexes.size else 0))
        for i, mat in enumerate(self.materials):
            Q = self.body_force_density(mat)
            self.last_Q[i] = Q
            el = mat.elements
            J = np.linalg.det(F[el]).reshape(-1)                      # (n_points,)
            w = (wdet[el].reshape(-1) * J)[:, None] * Q                # Q dv per point
            # (+: Eq. 5 reads σ_ij,i - Q_j = 0, i.e. a body force -Q)
            contrib = np.einsum("ga,egj->eaj", hex8.N_GAUSS_VALUES, w.reshape(-1, 8, 3))
            np.add.at(force.reshape(-1, 3), hexes[el], contrib)
        return force

    def refresh(self, problem, x: np.ndarray, load: float) -> None:
        """Set the frozen force from the materials' current (accepted) states at unknowns ``x``
        (a resumed run: the same numbers as at the ``accept`` of that state)."""
        u = problem.displacement(x, load)
        F = hex8.deformation_gradients(u, problem.hexes, problem.dndx)
        self._frozen = self.nodal_force(F, problem.wdet, problem.hexes)
        self._accepted = self._frozen.copy()

    def linearize(self, kin: Kinematics, q, tangent: bool) -> ConstraintLinearization:
        # The frozen force: constant during a Newton solve (a dead load: quadratic convergence is kept).
        self._kin = kin
        force = self._frozen if self._frozen is not None else np.zeros(3 * kin.u.shape[0])
        return ConstraintLinearization(force=force.copy(), residual=np.zeros(0), residual_scale=1.0)

    def update_lagged(self) -> float:
        """After a converged solve: freeze the force of the converged state (the materials' trial
        states, the last linearization's kinematics) and return its change, max |Δf| / max |f|
        (0 when both vanish). The staggered loop re-solves while this exceeds its tolerance."""
        kin = self._kin
        if kin is None:
            return 0.0
        new = self.nodal_force(kin.F, kin.wdet, kin.hexes)
        if not np.all(np.isfinite(new)):
            return float("inf")  # never "settled"; the step fails and is cut back
        old = self._frozen if self._frozen is not None else np.zeros_like(new)
        scale = float(np.abs(new).max())
        change = float(np.abs(new - old).max()) / scale if scale > 0 else 0.0
        self._frozen, self._frozen_at = new, kin
        return change

    def accept(self) -> None:
        # materials accept before constraints: their trial states are the converged ones, and the
        # last linearize was at the converged unknowns. The staggered loop has normally frozen the
        # force of this very state (update_lagged at the same kinematics); only a caller without it
        # needs the force evaluated here.
        kin = self._kin
        if kin is not None and kin is not self._frozen_at:
            self._frozen = self.nodal_force(kin.F, kin.wdet, kin.hexes)
        self._accepted = None if self._frozen is None else self._frozen.copy()

    def reject(self) -> None:
        # a failed solve leaves the force of the last accepted state
        self._frozen = None if self._accepted is None else self._accepted.copy()
