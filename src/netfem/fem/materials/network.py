"""The fiber-network RVE as a finite-element material (FE², paper §2.1).

Every Gauss point of the section holds its own RVE: element ``elements[k]``
uses network ``element_networks[k]`` of the pool at all 8 of its Gauss points
(paper §2.2.1: "the same network for all 8 Gauss points within that element"),
and each of the 8 has its own state. ``evaluate(F)`` equilibrates the whole
batch (``netfem.rve.solve_rve_batch``, threads over RVEs) and returns the
volume-averaged Cauchy stress of Eq. (1) in kPa, converted to the first
Piola stress P = J σ F⁻ᵀ and its tangent dP/dF from the condensed dσ/dF.

States (docs/science.md, "FE² coupling"; docs/facts.md, "Recorded, not re-measured here"):

* *trial* — the state at the last macroscopic iterate. ``evaluate`` warm-starts
  every RVE from it (the "sticky" branch: nearby macroscopic iterates then
  follow one RVE equilibrium branch, so the macroscopic residual is a
  continuous function and Newton converges; warm-starting from the accepted
  state instead made Newton cycle between branches).
* *accepted* — the state of the last converged load (sub-)step. ``accept``
  copies trial → accepted, ``reject`` accepted → trial (a rejected step
  leaves no trace on the loading path).

A converged macroscopic state is refused (``converged_state_error``) while an
RVE sits at a saddle point (a negative pivot of the converged, shifted
interior stiffness) — the solver then cuts the step back. Before that, a
flagged RVE is pushed along its most negative curvature mode and re-solved
(the rescue policy of ``netfem.rve.rescue``, :class:`~netfem.rve.rescue.RescueOptions`; a deep
saddle gets a second push with a larger factorization budget); one that stays put is accepted only if the saddle is
*shallow*, λ_min ≥ -saddle_tol · λ_max of its interior stiffness (default
1e-6; most saddles met on the paper meshes have λ_min/λ_max ~ -1e-8 and
escaping them changes the RVE stress by ~3e-4 relative: compressed fibers
around force-free mechanisms), and counted. An RVE that fails to
reach equilibrium raises :class:`MaterialError` naming the point (the problem
adds element and Gauss point), which also makes the Newton loop cut back.

Units: stresses and tangents in kPa (σ_kPa = σ_dimensionless · A/L², with A
this section's fiber constant, ``params.A_nN``); F dimensionless.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from netfem.fem.materials.base import MaterialError, MaterialResponse, check_F
from netfem.fem.materials.conversion import cauchy_to_first_piola
from netfem.rve import FAILED, LOOSE, RVEBatchResult, RVEBatchState, RVEParams
from netfem.rve.prepare import PreparedNetworks
from netfem.rve.rescue import RescueOptions, solve_rve_batch_rescued

log = logging.getLogger(__name__)

#: Counter names of :meth:`NetworkMaterial.take_counters`.
COUNTERS = ("evaluations", "rve_solves", "factorizations", "rve_iterations", "substeps", "loose",
            "saddle_escapes", "shallow_saddles", "rescues", "rve_time_s")


class NetworkMaterial:
    """Fiber-network RVEs at the Gauss points of one section.

    Parameters
    ----------
    prepared : PreparedNetworks
        The run's pool, prepared once (``netfem.rve.prepare_networks``).
    element_networks : (k,) int
        Pool index of the network of each element of the section (in the
        section's element order).
    params : RVEParams
        Fiber law (A of this section, B), physical scale (r_f, φ), tolerances.
    threads : int
        Threads of the RVE batch (``numba.prange``).
    elements : (k,) int, optional
        Mesh element numbers of the section, only for messages.
    name : str
    rescue_substeps : tuple of int
        External sub-step counts tried, in order, for RVEs that fail in a batch solve
        (``RescueOptions.substeps``); () disables the whole rescue (sub-steps and saddle escapes).
    saddle_tol : float
        A saddle point that the escape cannot leave is *shallow*, and accepted (counted in
        ``shallow_saddles``), when λ_min(K_ii) ≥ -saddle_tol · λ_max(K_ii) (dense eigenvalues
        of the interior stiffness); deeper ones are refused. 0 refuses every negative eigenvalue
        the pivots report (``RescueOptions.saddle_tol``).
    rescue : RescueOptions, optional
        The whole batch-level rescue policy (``netfem.rve.rescue``); given, it replaces
        ``rescue_substeps`` and ``saddle_tol`` (default: ``RescueOptions(substeps=rescue_substeps,
        saddle_tol=saddle_tol)``, or none at all when ``rescue_substeps`` is ()).
    """

    small_strain = False

    def __init__(self, prepared: PreparedNetworks, element_networks, params: RVEParams | None = None,
                 threads: int = 1, elements=None, name: str = "fiber network (Eq. 1)",
                 rescue_substeps: tuple = (4, 16), saddle_tol: float = 1e-6,
                 rescue: RescueOptions | None = None):
        if not isinstance(prepared, PreparedNetworks):
            raise ValueError(f"prepared must be PreparedNetworks, got {type(prepared).__name__}")
        ids = np.asarray(element_networks)
        if ids.ndim != 1 or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
            raise ValueError(f"element_networks must be a 1-D integer array, got {ids.dtype} {ids.shape}")
        if ids.size and (ids.min() < 0 or ids.max() >= prepared.n_networks):
            raise ValueError(f"element_networks must lie in [0, {prepared.n_networks}) (pool size), "
                             f"got {int(ids.min())}..{int(ids.max())}")
        if not (isinstance(threads, (int, np.integer)) and threads >= 1):
            raise ValueError(f"threads must be a positive integer, got {threads!r}")
        self.prepared = prepared
        self.element_networks = ids.astype(np.int64)
        self.point_networks = np.repeat(self.element_networks, 8)  # point p = 8 k + g
        self.params = params or RVEParams()
        self.threads = int(threads)
        self.elements = (np.arange(ids.size) if elements is None
                         else np.asarray(elements, dtype=np.int64))
        if self.elements.shape != ids.shape:
            raise ValueError("elements and element_networks must have the same length")
        self.name = name
        self.shallow = np.zeros(self.point_networks.size, dtype=bool)
        if rescue is None:
            self.saddle_tol = float(saddle_tol)
            if not self.saddle_tol >= 0:
                raise ValueError(f"saddle_tol must be >= 0, got {saddle_tol!r}")
            self.rescue_substeps = tuple(int(m) for m in rescue_substeps)
            if any(m < 1 for m in self.rescue_substeps):
                raise ValueError(f"rescue_substeps must be positive integers, got {rescue_substeps!r}")
            # rescue_substeps=() has always switched the whole rescue off (escapes included).
            rescue = (RescueOptions(substeps=self.rescue_substeps, saddle_tol=self.saddle_tol)
                      if self.rescue_substeps else None)
        elif isinstance(rescue, RescueOptions):
            self.saddle_tol = rescue.saddle_tol
            self.rescue_substeps = rescue.substeps
        else:
            raise ValueError(f"rescue must be RescueOptions or None, got {type(rescue).__name__}")
        #: The batch-level rescue policy (netfem.rve.rescue); None: the kernel's own attempts only.
        self.rescue = rescue
        self.accepted = RVEBatchState.create(prepared, self.point_networks)
        self.trial = self.accepted.copy()
        self.last: RVEBatchResult | None = None
        self._counters = dict.fromkeys(COUNTERS, 0)
        self._counters["rve_time_s"] = 0.0

    @property
    def n_points(self) -> int:
        return self.point_networks.size

    def _where(self, p: int) -> str:
        return (f"element {int(self.elements[p // 8])}, Gauss point {p % 8}, "
                f"network {int(self.point_networks[p])}")

    # -- Material interface
    def evaluate(self, F: np.ndarray, tangent: bool = True) -> MaterialResponse:
        """Equilibrate every RVE at its F (warm start: the trial state) → P, dP/dF, σ [kPa]."""
        F = check_F(F)
        if F.shape[0] != self.n_points:
            raise ValueError(f"{self.name}: F has {F.shape[0]} points, the section has {self.n_points}")
        J = np.linalg.det(F)
        if np.any(~(J > 0)):
            bad = np.flatnonzero(~(J > 0))
            raise MaterialError(f"det F = {J[bad[0]]:.4g} <= 0 at {bad.size} point(s) (first: "
                                f"{self._where(int(bad[0]))})", bad)
        t0 = time.perf_counter()
        res, stats = solve_rve_batch_rescued(self.prepared, self.point_networks, F, self.trial, self.params,
                                             rescue=self.rescue, tangent=tangent, threads=self.threads,
                                             label=self.name, energy=False)  # nothing here reads W
        c = self._counters
        c["rve_time_s"] += time.perf_counter() - t0
        c["evaluations"] += 1
        c["rve_solves"] += stats.solves
        c["factorizations"] += stats.factorizations
        c["rve_iterations"] += stats.iterations
        c["substeps"] += stats.substepped
        c["loose"] += stats.loose
        c["saddle_escapes"] += stats.escapes
        c["shallow_saddles"] += stats.shallow_saddles
        c["rescues"] += stats.rescued
        self.shallow[:] = stats.shallow
        self.last = res
        log.debug("%s: %d RVEs, factorizations mean %.2f max %d, sub-stepped %d, %.2f s", self.name,
                  res.status.size, res.factorizations.mean() if res.status.size else 0.0,
                  int(res.factorizations.max()) if res.status.size else 0, int(np.count_nonzero(res.substeps)),
                  time.perf_counter() - t0)
        failed = np.flatnonzero(res.status == FAILED)
        if failed.size:
            p = int(failed[0])
            raise MaterialError(
                f"{failed.size} RVE(s) did not reach equilibrium (first: point {p}: {self._where(p)}; "
                f"relative residual {res.residual[p]:.3e} after {int(res.factorizations[p])} factorizations)",
                failed)
        if np.any(res.status == LOOSE):
            log.debug("%s: %d RVE(s) accepted at a loose residual", self.name,
                      int(np.count_nonzero(res.status == LOOSE)))
        sigma = res.sigma_kPa
        P, A = cauchy_to_first_piola(F, sigma, res.dsigma_dF_kPa if tangent else None)
        return MaterialResponse(P=P, dPdF=A, sigma=sigma)

    def accept(self) -> None:
        self.accepted.copy_from(self.trial)

    def reject(self) -> None:
        self.trial.copy_from(self.accepted)

    def converged_state_error(self) -> str | None:
        """A reason to refuse the last evaluated state (an RVE at a saddle point, or failed), else None."""
        res = self.last
        if res is None:
            return None
        failed = np.flatnonzero(res.status == FAILED)
        if failed.size:
            return f"{failed.size} RVE(s) failed (first: {self._where(int(failed[0]))})"
        saddle = np.flatnonzero((res.n_negative_pivots > 0) & ~self.shallow)
        if saddle.size:
            p = int(saddle[0])
            return (f"{saddle.size} RVE(s) at a saddle point (first: {self._where(p)}, "
                    f"{int(res.n_negative_pivots[p])} negative pivot(s), smallest relative pivot "
                    f"{res.min_pivot[p]:.3e})")
        return None

    # -- bookkeeping for outputs and benchmarks
    def take_counters(self) -> dict:
        """Solver counters since the last call (then reset): evaluations, RVE solves, factorizations, ..."""
        out = dict(self._counters)
        self._counters = dict.fromkeys(COUNTERS, 0)
        self._counters["rve_time_s"] = 0.0
        return out

    def node_positions(self, p: int, state: RVEBatchState | None = None) -> np.ndarray:
        """(n_nodes, 3) current crosslink positions of point p's RVE (RVE units, the network's
        own node numbering), from ``state`` (default: accepted)."""
        st = self.accepted if state is None else state
        return self.prepared.node_positions(int(self.point_networks[p]), st.positions(p), st.F[p])

