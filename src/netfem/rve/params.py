"""Parameters of the RVE problem and the physical stress scale (docs/science.md, "The physical stress scale
and its calibration").

Inside the kernels forces are in units of the fiber constant A and lengths in
RVE units (the reference cube [-0.5, 0.5]^3 has unit volume), so stresses are
"dimensionless" (force unit A per RVE edge²). The physical RVE edge is

    L = sqrt(ℓ_tot π r_f² / φ)

(ℓ_tot: the network's total dimensionless fiber length, r_f: fiber radius,
φ: fiber volume fraction; then the fibers occupy the fraction φ of the
physical cube L³), and σ_phys = σ_dimensionless · A / L².

Defaults: A = 340 nN, B = 2.5 (paper §2.2.1); r_f = 100 nm and φ = 0.04, the
Barocas-lab generator's reference values (docs/facts.md, "Recorded, not re-measured here"), which put an acellular
network near 1 kPa at 10% uniaxial stretch — below the linear-elastic matrix
(G_m = 4.2 kPa, E = 10.9 kPa → ~1.1 kPa at 10%) and of the same order, where
the paper's Fig. 3 puts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from netfem.limits import MAX_BENDING_SCALE

#: nN / nm² → kPa
_NN_PER_NM2_IN_KPA = 1.0e6

# Slots of the parameter vectors handed to the kernels (``RVEParams.kernel_arrays``): numba kernels
# take two flat arrays rather than the dataclass. Float64 ``fpar``: B, rtol, atol, loose_rtol,
# tangent_shift, max_step, the bending factor bending_scale · φ (P_NF entries); int64 ``ipar``:
# max_factorizations, rescue_factorizations, substeps[0], substeps[1], predictor, saddle_escapes (I_NI
# entries). The slots of the kernels' workspaces and outputs are in netfem.rve.newton (C_*, O_*, INFO_*, W_*).
P_B, P_RTOL, P_ATOL, P_LOOSE, P_SHIFT, P_MAXSTEP, P_KB, P_NF = range(8)
I_BUDGET, I_RESCUE, I_SUB1, I_SUB2, I_PREDICT, I_ESCAPES, I_NI = range(7)


@dataclass(frozen=True)
class RVEParams:
    """Fiber law, physical scaling and solver tolerances of the RVE problem.

    Attributes
    ----------
    A_nN : float
        Fiber constant A of Eq. (3), nN. Only scales forces and stresses.
    B : float
        Fiber nonlinearity B of Eq. (3), dimensionless. Changes the solution.
    fiber_radius_nm : float
        Fiber radius r_f, nm (physical scaling only).
    fiber_volume_fraction : float
        Fiber volume fraction φ (physical scaling only).
    rtol : float
        Convergence: max |interior residual| ≤ rtol · max |fiber force| + atol. Not looser: 1e-8
        saves 1.9 % of the factorizations on saved FE² batches (docs/dev-notes/fe2-performance.md)
        but leaves RVE stress errors of ~1e-8, above the macroscopic Newton's residual tolerance
        (1e-10), which then loses its quadratic convergence (median order 1.0 instead of ≥ 1.5 in
        tests/test_multiscale.py::test_macroscopic_newton_converges_quadratically). With bending, a
        solve also ends converged when two undamped Newton steps in a row near convergence move no
        crosslink by more than 4 ulps of max |x| (``netfem.rve.newton._STEP_ROUNDOFF``): the stiff
        springs of the shortest segments can put the residual of every float64 state near the
        equilibrium above this test (tests/test_rve_bending_roundoff.py).
    atol : float
        Absolute floor of the residual tolerance, units of A (for F ≈ I, where
        every force is ~0).
    loose_rtol : float
        After the factorization budget is spent, a state with residual ≤
        loose_rtol · max|force| is accepted and flagged (status ``LOOSE``).
    max_factorizations : int
        Factorization budget of one Newton solve (one increment or sub-step). Generous on
        purpose: after an ordinary 0.5 % increment a few networks creep for hundreds of damped
        iterations (compressed fibers, indefinite K_ii) and then converge; restarting them in
        sub-steps throws that progress away. Measured on FE² batches of the first macroscopic
        iteration of late steps (coarse cell10 case (c), pool 1): budget 60 → 43 350
        factorizations (worst RVE 3 553, via 16 sub-steps), 1 000 → 16 254 (worst 959, no
        sub-steps). 2 000 (it was 1 000) on later batches (first iterates of steps 4 and 6 of the
        same case): 3.8 % fewer, stresses within 7.5e-11 — the few RVEs that still exhaust 1 000
        converge instead of restarting in sub-steps.
    rescue_factorizations : int
        Budget of the last-resort attempt (``substeps[-1]`` sub-steps).
    substeps : tuple[int, int]
        Sub-step counts tried, from the base state, after a failed increment (inside the kernel;
        the batch-level rescue after that is ``netfem.rve.rescue.RescueOptions``).
    tangent_shift : float
        ε of the shifted factorization K_ii + ε diag|K_ii| used for the
        condensed tangent and for every Newton factorization: it regularises
        exactly-zero (force-free mechanism) modes without measurably changing
        the tangent (1e-10 keeps it within 1e-6 of central finite differences:
        tests/test_rve_solver.py; docs/facts.md, "RVE solver").
    max_step : float
        Largest crosslink displacement of one Newton step, RVE units.
    predictor : bool
        Warm-start from the first-order prediction x + (∂x/∂F) ΔF (stored by the
        previous tangent evaluation) when it has lower energy than the affine guess.
    saddle_escapes : int
        How many times a converged state with a negative pivot (saddle) is
        pushed along its negative-curvature direction and re-solved.
    bending_scale : float
        Scale s of the crosslink bending stiffness, dimensionless, in [0, ``netfem.limits.MAX_BENDING_SCALE``]:
        angular springs of small-angle stiffness k_p = s EI / ℓ_p between every pair of fibers at an
        interior crosslink (``netfem.rve.bending``; EI = A r_f² / 4, ℓ_p the mean rest length of the pair's
        fibers; in kernel units k_p / (A L) = s φ / (4 π ℓ_tot ℓ_p)). 0, the default, is the paper's
        pin-jointed truss, computed without the springs. s > 0 needs networks prepared with
        ``prepare_networks(..., bending=True)``. With bending the stress is no longer linear in φ at
        fixed geometry (k_p / (A L) ∝ φ).
    """

    A_nN: float = 340.0
    B: float = 2.5
    fiber_radius_nm: float = 100.0
    fiber_volume_fraction: float = 0.04
    rtol: float = 1e-10
    atol: float = 1e-12
    loose_rtol: float = 1e-6
    max_factorizations: int = 2000
    rescue_factorizations: int = 20000
    substeps: tuple[int, int] = (4, 16)
    tangent_shift: float = 1e-10
    max_step: float = 0.05
    predictor: bool = True
    saddle_escapes: int = 3
    bending_scale: float = 0.0

    def __post_init__(self) -> None:
        for name in ("A_nN", "B", "fiber_radius_nm", "rtol", "loose_rtol", "max_step"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"RVEParams.{name} must be a positive finite number, got {v!r}")
        if not (0 < self.fiber_volume_fraction < 1):
            raise ValueError(f"RVEParams.fiber_volume_fraction must be in (0, 1), got {self.fiber_volume_fraction!r}")
        if not (self.atol >= 0 and self.tangent_shift >= 0):
            raise ValueError("RVEParams.atol and tangent_shift must be >= 0")
        if self.loose_rtol < self.rtol:
            raise ValueError("RVEParams.loose_rtol must be >= rtol")
        for name in ("max_factorizations", "rescue_factorizations"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"RVEParams.{name} must be >= 1")
        if len(self.substeps) != 2 or min(self.substeps) < 1:
            raise ValueError(f"RVEParams.substeps must be two positive ints, got {self.substeps!r}")
        if int(self.saddle_escapes) < 0:
            raise ValueError("RVEParams.saddle_escapes must be >= 0")
        check_bending_scale(self.bending_scale, "RVEParams.bending_scale")

    def record(self) -> dict:
        """The fields as a dict for a run's record, ``bending_scale`` only where bending is on (so the record
        of a truss run reads as it did before the option existed)."""
        d = dict(self.__dict__)
        if d["bending_scale"] == 0:
            del d["bending_scale"]
        return d

    @property
    def bending_factor(self) -> float:
        """bending_scale · φ, the factor of ``PreparedNetworks.pair_kref`` in the spring stiffness (units of
        A × RVE edge per rad²)."""
        return float(self.bending_scale) * float(self.fiber_volume_fraction)

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(float64 vector, int64 vector) of the parameters the kernels read."""
        fpar = np.zeros(P_NF)
        fpar[P_B] = self.B
        fpar[P_RTOL] = self.rtol
        fpar[P_ATOL] = self.atol
        fpar[P_LOOSE] = self.loose_rtol
        fpar[P_SHIFT] = self.tangent_shift
        fpar[P_MAXSTEP] = self.max_step
        fpar[P_KB] = self.bending_factor
        ipar = np.zeros(I_NI, dtype=np.int64)
        ipar[I_BUDGET] = int(self.max_factorizations)
        ipar[I_RESCUE] = int(self.rescue_factorizations)
        ipar[I_SUB1] = int(self.substeps[0])
        ipar[I_SUB2] = int(self.substeps[1])
        ipar[I_PREDICT] = int(bool(self.predictor))
        ipar[I_ESCAPES] = int(self.saddle_escapes)
        return fpar, ipar


def check_bending_scale(value, name: str = "bending_scale") -> float:
    """``value`` as a float in [0, MAX_BENDING_SCALE], else a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number in [0, {MAX_BENDING_SCALE:g}], got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a finite number >= 0 (0: the paper's truss), got {value!r}")
    if v > MAX_BENDING_SCALE:
        raise ValueError(f"{name} = {v:g} exceeds {MAX_BENDING_SCALE:g}: the bending of fibers "
                         f"{math.sqrt(v):.3g}x thicker than r_f, no longer slender beams (netfem.limits)")
    return v


def rve_edge_nm(total_length, fiber_radius_nm: float = 100.0, fiber_volume_fraction: float = 0.04):
    """Physical RVE edge L = sqrt(ℓ_tot π r_f² / φ), nm (``total_length`` dimensionless)."""
    total_length = np.asarray(total_length, dtype=np.float64)
    return np.sqrt(total_length * math.pi * fiber_radius_nm ** 2 / fiber_volume_fraction)


def stress_scale_kPa(total_length, params: RVEParams | None = None):
    """Factor A / L² (kPa per dimensionless stress unit) for networks of total length ``total_length``."""
    p = params or RVEParams()
    L = rve_edge_nm(total_length, p.fiber_radius_nm, p.fiber_volume_fraction)
    return p.A_nN / L ** 2 * _NN_PER_NM2_IN_KPA
