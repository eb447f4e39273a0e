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
(``_escape_saddles``; a deep saddle gets a second push with a larger
factorization budget); one that stays put is accepted only if the saddle is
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

import dataclasses
import logging
import time

import numpy as np

from netfem.fem.materials.base import MaterialError, MaterialResponse, check_F
from netfem.fem.materials.conversion import cauchy_to_first_piola
from netfem.rve import FAILED, LOOSE, RVEBatchResult, RVEBatchState, RVEParams, solve_rve_batch
from netfem.rve.prepare import PreparedNetworks

log = logging.getLogger(__name__)

#: Factorization budgets of the saddle-escape re-solves (per attempt and for the last resort):
#: every saddle RVE gets the cheap one; a *deep* saddle that it does not escape (one that would make
#: the step be refused) gets the second. Measured (coarse cell10 mesh, cell_stiffer_cell_incompressible,
#: pool 1, step 1): deep saddles with 50-110 negative pivots escaped in 87-185 factorizations, so with
#: 60 alone every step-1 attempt was refused and the cut-backs never ended (the run failed).
_ESCAPE_BUDGET = 60
_DEEP_ESCAPE_BUDGET = 1000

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
        External sub-step counts tried, in order, for RVEs that fail or end at a saddle
        point in a batch solve (``_rescue``); () disables the rescue.
    saddle_tol : float
        A saddle point that the escape cannot leave is *shallow*, and accepted (counted in
        ``shallow_saddles``), when λ_min(K_ii) ≥ -saddle_tol · λ_max(K_ii) (dense eigenvalues
        of the interior stiffness); deeper ones are refused. 0 refuses every negative eigenvalue
        the pivots report.
    """

    small_strain = False

    def __init__(self, prepared: PreparedNetworks, element_networks, params: RVEParams | None = None,
                 threads: int = 1, elements=None, name: str = "fiber network (Eq. 1)",
                 rescue_substeps: tuple = (4, 16), saddle_tol: float = 1e-6):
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
        self.saddle_tol = float(saddle_tol)
        if not self.saddle_tol >= 0:
            raise ValueError(f"saddle_tol must be >= 0, got {saddle_tol!r}")
        self.shallow = np.zeros(self.point_networks.size, dtype=bool)
        self.rescue_substeps = tuple(int(m) for m in rescue_substeps)
        if any(m < 1 for m in self.rescue_substeps):
            raise ValueError(f"rescue_substeps must be positive integers, got {rescue_substeps!r}")
        # The escape re-solves at an unchanged F, where the kernel's sub-steps (from the pushed
        # state to the same F) cannot help: a push that does not descend into a minimum within
        # _ESCAPE_BUDGET factorizations is abandoned (measured on the coarse cell10 mesh: with the
        # 20 000-factorization last resort each abandoned escape cost ~6 s, 70 % of the first step);
        # only a deep saddle, which would make the step be refused, gets _DEEP_ESCAPE_BUDGET.
        self._escape_params = [dataclasses.replace(self.params, max_factorizations=b, rescue_factorizations=b)
                               for b in (_ESCAPE_BUDGET, _DEEP_ESCAPE_BUDGET)]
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
        res = solve_rve_batch(self.prepared, self.point_networks, F, self.trial, self.params,
                              tangent=tangent, threads=self.threads)
        c = self._counters
        c["rve_time_s"] += time.perf_counter() - t0
        c["evaluations"] += 1
        c["rve_solves"] += res.status.size
        c["factorizations"] += int(res.factorizations.sum())
        c["rve_iterations"] += int(res.iterations.sum())
        c["substeps"] += int(np.count_nonzero(res.substeps))
        c["loose"] += int(np.count_nonzero(res.status == LOOSE))
        c["saddle_escapes"] += int(res.escapes.sum())
        self.shallow[:] = False
        bad = np.flatnonzero((res.status == FAILED) | (tangent & (res.n_negative_pivots > 0)))
        if bad.size and self.rescue_substeps:
            res = self._rescue(res, bad, F, tangent)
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

    def _rescue(self, res: RVEBatchResult, bad: np.ndarray, F: np.ndarray, tangent: bool) -> RVEBatchResult:
        """Second chances for RVEs ``bad`` of a batch solve: failed ones along external sub-steps,
        saddle points by an escape along the most negative curvature direction (both deterministic:
        same inputs, same path, so runs stay reproducible and resumable)."""
        t0 = time.perf_counter()
        self._counters["rescues"] += int(bad.size)
        failed = bad[res.status[bad] == FAILED]
        if failed.size:
            res = self._resolve_in_substeps(res, failed, F)
        if tangent:
            saddle = bad[(res.status[bad] != FAILED) & (res.n_negative_pivots[bad] > 0)]
            if saddle.size:
                res = self._escape_saddles(res, saddle, F)
        self._counters["rve_time_s"] += time.perf_counter() - t0
        return res

    def _count(self, r: RVEBatchResult) -> None:
        self._counters["factorizations"] += int(r.factorizations.sum())
        self._counters["rve_iterations"] += int(r.iterations.sum())

    def _resolve_in_substeps(self, res, bad, F):
        """Re-solve failed RVEs from their warm start along ``rescue_substeps`` equal increments of F
        (as ``netfem.rve.solve_path``). A failed RVE keeps its trial state, so this starts where the
        batch started; the sub-steps become part of that RVE's loading path. The first sub-step
        count that succeeds for all of them wins; otherwise the batch result stands."""
        ids = self.point_networks[bad]
        start = self.trial.subset(bad)
        F1 = F[bad]
        for m in self.rescue_substeps:
            st = start.copy()
            F0 = st.F.copy()
            r = None
            for j in range(1, m + 1):
                r = solve_rve_batch(self.prepared, ids, F0 + (j / m) * (F1 - F0), st, self.params,
                                    tangent=True, threads=self.threads)
                self._count(r)
                if np.any(r.status == FAILED):
                    r = None
                    break
            if r is not None:
                log.debug("%s: %d failed RVE(s) solved in %d sub-steps", self.name, bad.size, m)
                return self._merge(res, bad, st, r)
        return res

    def _escape_saddles(self, res, bad, F, amplitude: float = 1e-2):
        """Push saddle-point RVEs along the eigenvector of the most negative eigenvalue of the
        interior stiffness K_ii (dense, numpy), largest crosslink move ``amplitude`` (RVE units),
        then re-solve at the same F (the damped Newton descends into a minimum); + then - direction,
        first with a budget of ``_ESCAPE_BUDGET`` factorizations, then, for the *deep* saddles left,
        λ_min(K_ii) < -saddle_tol λ_max(K_ii), with ``_DEEP_ESCAPE_BUDGET``. RVEs that stay at a
        shallow saddle are classified so (``self.shallow``; see ``converged_state_error``).

        Two kinds are met on the paper meshes. Shallow ones: compressed fibers around force-free
        mechanisms (measured: λ_min/λ_max = -7e-9; escaping lowered the energy by 4e-9 relative and
        changed that RVE's stress by 3e-4 relative), which the kernel's pivot-direction escape does
        not take and a re-solve rarely leaves (so they get the small budget only). Deep ones: 50-110
        negative pivots, smallest relative pivot ~ -3e-3, in matrix RVEs next to a 10x stiffer
        incompressible cell at 0.5 % (cell_stiffer_cell_incompressible, step 1): genuine unstable
        equilibria that the damped Newton leaves in 87-185 factorizations."""
        modes = {}
        for p in bad:
            modes[int(p)] = _extreme_modes(self.prepared, int(self.point_networks[p]), self.trial.positions(p),
                                           self.trial.F[p], self.params.B)

        def shallow(p):
            _, lam_min, lam_max = modes[int(p)]
            return lam_min >= -self.saddle_tol * lam_max

        todo = bad
        for round_, params in enumerate(self._escape_params):
            if round_ > 0:
                todo = np.array([p for p in todo if not shallow(p)], dtype=bad.dtype)
            for sign in (1.0, -1.0):
                if todo.size == 0:
                    break
                st = self.trial.subset(todo)
                for i, p in enumerate(todo):
                    st.positions(i)[...] += (sign * amplitude) * modes[int(p)][0]
                st.has_sens[:] = False  # at unchanged F the predictor has nothing to predict
                r = solve_rve_batch(self.prepared, self.point_networks[todo], F[todo], st, params,
                                    tangent=True, threads=self.threads)
                self._count(r)
                good = (r.status != FAILED) & (r.n_negative_pivots == 0)
                if good.any():
                    self._counters["saddle_escapes"] += int(good.sum())
                    res = self._merge(res, todo[good], st.subset(np.flatnonzero(good)), _take(r, good))
                todo = todo[~good]
        left = [p for p in bad if res.n_negative_pivots[p] > 0]
        for p in left:
            if shallow(p):
                self.shallow[p] = True
                self._counters["shallow_saddles"] += 1
        if left:
            log.debug("%s: %d RVE(s) stay at a saddle point after the escape (%d shallow)", self.name, len(left),
                      int(self.shallow[left].sum()))
        return res

    def _merge(self, res: RVEBatchResult, idx: np.ndarray, st, r: RVEBatchResult) -> RVEBatchResult:
        """Write sub-batch state ``st`` / result ``r`` (RVEs ``idx`` of the batch) into trial / ``res``."""
        tr = self.trial
        for i, p in enumerate(idx):
            a, b = tr.offset[p], tr.offset[p + 1]
            c, d = st.offset[i], st.offset[i + 1]
            tr.x[a:b] = st.x[c:d]
            if tr.stores_sensitivities:
                tr.sens[a:b] = st.sens[c:d]
        tr.F[idx] = st.F
        tr.has_sens[idx] = st.has_sens
        merged = {}
        for name in ("sigma", "dsigma_dF", "iterations", "factorizations", "substeps", "escapes", "residual",
                     "status", "n_negative_pivots", "min_pivot"):
            arr = getattr(res, name).copy()
            arr[idx] = getattr(r, name)
            merged[name] = arr
        return dataclasses.replace(res, **merged)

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


def _take(r: RVEBatchResult, mask: np.ndarray) -> RVEBatchResult:
    """The RVEs ``mask`` of a batch result."""
    out = {}
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        out[f.name] = v[mask] if isinstance(v, np.ndarray) and v.shape[:1] == mask.shape else v
    return dataclasses.replace(r, **out)


def _extreme_modes(prepared: PreparedNetworks, k: int, x_int: np.ndarray, F: np.ndarray,
                   B: float) -> tuple[np.ndarray, float, float]:
    """(v, λ_min, λ_max) of network k's interior stiffness K_ii at interior positions ``x_int``
    (elimination order) and boundary at F X_b: v (n_int, 3) the eigenvector of λ_min, max-norm 1.

    Dense assembly of the truss stiffness (Eqs. 3-4 in units of A): per fiber
    k1 t⊗t + k2 (I - t⊗t) with k1 = (dF/dλ)/L0 = λ exp(B E_f)/L0 and k2 = F/l.
    Only called for the few RVEs flagged as saddles (n_int ≲ 200: a few ms).
    """
    import scipy.linalg

    fo, fe = prepared.fib_off[k], prepared.fib_off[k + 1]
    ends = prepared.fib_end[fo:fe]
    L0 = prepared.fib_L0[fo:fe]
    xb = prepared.X_bnd[prepared.bnd_off[k]:prepared.bnd_off[k + 1]] @ np.asarray(F).T

    def pos(e):
        return np.where((e >= 0)[:, None], x_int[np.maximum(e, 0)], xb[np.maximum(-1 - e, 0)])

    a, b = ends[:, 0], ends[:, 1]
    d = pos(b) - pos(a)
    length = np.linalg.norm(d, axis=1)
    t = d / length[:, None]
    lam = length / L0
    E = 0.5 * (lam * lam - 1.0)  # Eq. (4)
    k1 = lam * np.exp(B * E) / L0
    k2 = np.expm1(B * E) / B / length  # Eq. (3) / l
    tt = t[:, :, None] * t[:, None, :]
    kf = k1[:, None, None] * tt + k2[:, None, None] * (np.eye(3) - tt)
    n = x_int.shape[0]
    H = np.zeros((n, 3, n, 3))
    for ea, eb, sgn in ((a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)):
        m = (ea >= 0) & (eb >= 0)
        np.add.at(H, (ea[m], slice(None), eb[m], slice(None)), sgn * kf[m])
    H = H.reshape(3 * n, 3 * n)
    w, v = scipy.linalg.eigh(H, subset_by_index=[0, 0])
    w_max = scipy.linalg.eigh(H, eigvals_only=True, subset_by_index=[3 * n - 1, 3 * n - 1])
    v = v[:, 0].reshape(n, 3)
    return v / np.abs(v).max(), float(w[0]), float(w_max[0])
