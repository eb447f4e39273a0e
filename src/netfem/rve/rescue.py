"""The rescue policy of RVE batch solves: what is tried, in which order, for an RVE that fails or
ends at a saddle point (docs/science.md, "FE² coupling"; docs/dev-notes/fe2-performance.md).

One ladder, shared by the FE² material (``netfem.fem.materials.network.NetworkMaterial``) and the
RVE probe (``netfem rve``: :func:`netfem.rve.solve_deformation_path`, :func:`netfem.rve.solve_uniaxial`):

1. *In the kernel* (``solve_rve_batch``, one RVE per thread; budgets are :class:`RVEParams` fields
   because the compiled kernel reads them from its parameter vectors): the increment in one step
   (``max_factorizations``), then ``RVEParams.substeps[0]`` and ``[1]`` sub-steps from the base
   state, then ``substeps[1]`` with ``rescue_factorizations``; a converged saddle is pushed along its
   most negative pivot's direction and re-solved up to ``saddle_escapes`` times.
2. *Around the batch* (this module, :class:`RescueOptions`, only where ``rescue`` is given): RVEs
   that still failed are re-solved from their warm start along ``RescueOptions.substeps`` external
   sub-steps (one batch solve per sub-step, each warm-started from the last, tangent and predictor
   included: not the kernel's sub-steps, which restart from the base state every time); RVEs that
   still sit at a saddle are pushed along the eigenvector of the most negative eigenvalue of their
   dense interior stiffness and re-solved at the same F, one round per ``escape_budgets`` entry.

Every attempt is deterministic (same inputs, same path), so runs stay reproducible and resumable.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from netfem.rve.batch import RVEBatchResult, solve_rve_batch
from netfem.rve.newton import FAILED, LOOSE
from netfem.rve.params import RVEParams
from netfem.rve.prepare import PreparedNetworks
from netfem.rve.state import RVEBatchState

log = logging.getLogger(__name__)

#: Factorization budgets of the saddle-escape re-solves (per attempt and for the last resort):
#: every saddle RVE gets the cheap one; a *deep* saddle that it does not escape (one that would make
#: the step be refused) gets the second. Measured (coarse cell10 mesh, cell_stiffer_cell_incompressible,
#: pool 1, step 1): deep saddles with 50-110 negative pivots escaped in 87-185 factorizations, so with
#: 60 alone every step-1 attempt was refused and the cut-backs never ended (the run failed).
ESCAPE_BUDGET = 60
DEEP_ESCAPE_BUDGET = 1000


@dataclasses.dataclass(frozen=True)
class RescueOptions:
    """The batch-level rescue of :func:`solve_rve_batch_rescued` (module docstring, step 2).

    Attributes
    ----------
    substeps : tuple of int
        External sub-step counts tried, in order, for RVEs that failed in the batch solve; the
        first count that solves all of them wins. () skips this stage.
    escape_budgets : tuple of int
        Factorization budget (per Newton solve and for the kernel's last resort) of each round of
        dense saddle escapes. Round 0 pushes every saddle RVE; later rounds only the *deep* ones
        left (below). The escape re-solves at an unchanged F, where the kernel's sub-steps (from the
        pushed state to the same F) cannot help: a push that does not descend into a minimum within
        the first budget is abandoned (measured on the coarse cell10 mesh: with the 20 000-factorization
        last resort each abandoned escape cost ~6 s, 70 % of the first step); only a deep saddle,
        which would make the FE² step be refused, gets the larger ``DEEP_ESCAPE_BUDGET``.
        () skips this stage.
    saddle_tol : float
        A saddle point that the escape cannot leave is *shallow* when λ_min(K_ii) ≥ -saddle_tol ·
        λ_max(K_ii) (dense eigenvalues of the interior stiffness, dimensionless); deeper ones are
        *deep*. 0 makes every negative eigenvalue deep.
    escape_amplitude : float
        Largest crosslink move of the push along the λ_min eigenvector, RVE units.
    """

    substeps: tuple = (4, 16)
    escape_budgets: tuple = (ESCAPE_BUDGET, DEEP_ESCAPE_BUDGET)
    saddle_tol: float = 1e-6
    escape_amplitude: float = 1e-2

    def __post_init__(self) -> None:
        object.__setattr__(self, "substeps", tuple(int(m) for m in self.substeps))
        object.__setattr__(self, "escape_budgets", tuple(int(b) for b in self.escape_budgets))
        if any(m < 1 for m in self.substeps):
            raise ValueError(f"RescueOptions.substeps must be positive integers, got {self.substeps!r}")
        if any(b < 1 for b in self.escape_budgets):
            raise ValueError(f"RescueOptions.escape_budgets must be positive integers, got {self.escape_budgets!r}")
        if not float(self.saddle_tol) >= 0:
            raise ValueError(f"RescueOptions.saddle_tol must be >= 0, got {self.saddle_tol!r}")
        if not float(self.escape_amplitude) > 0:
            raise ValueError(f"RescueOptions.escape_amplitude must be > 0, got {self.escape_amplitude!r}")
        object.__setattr__(self, "saddle_tol", float(self.saddle_tol))
        object.__setattr__(self, "escape_amplitude", float(self.escape_amplitude))


@dataclasses.dataclass
class RescueStats:
    """Counts of one :func:`solve_rve_batch_rescued` call (n RVEs).

    Attributes
    ----------
    solves : int                  RVEs of the batch (n)
    factorizations, iterations : int
        Summed over the batch solve and every rescue re-solve.
    substepped : int              RVEs the kernel sub-stepped in the batch solve
    loose : int                   RVEs of the batch solve accepted at a loose residual
    escapes : int                 saddle escapes: the kernel's (batch solve) and the dense ones
    rescued : int                 RVEs handed to the rescue (failed, or at a saddle with tangent)
    shallow : (n,) bool           RVEs left at a shallow saddle (accepted by the FE² material)
    """

    solves: int = 0
    factorizations: int = 0
    iterations: int = 0
    substepped: int = 0
    loose: int = 0
    escapes: int = 0
    rescued: int = 0
    shallow: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def shallow_saddles(self) -> int:
        return int(np.count_nonzero(self.shallow))

    def count(self, r: RVEBatchResult) -> None:
        self.factorizations += int(r.factorizations.sum())
        self.iterations += int(r.iterations.sum())


def solve_rve_batch_rescued(prepared: PreparedNetworks, network_ids, F, state: RVEBatchState,
                            params: RVEParams | None = None, rescue: RescueOptions | None = None,
                            tangent: bool = True, threads: int | None = None,
                            label: str = "RVE batch", energy: bool = True) -> tuple[RVEBatchResult, RescueStats]:
    """``solve_rve_batch`` followed, for the RVEs that failed or (with ``tangent``) ended at a saddle,
    by the rescue ``rescue`` (module docstring); ``rescue=None`` is the batch solve alone.

    Parameters
    ----------
    prepared, network_ids, F, state, params, tangent, threads
        As :func:`netfem.rve.solve_rve_batch` (F: (n, 3, 3), det F > 0; ``state`` is the warm start
        and receives the result in place; a failed RVE keeps its warm start).
    rescue : RescueOptions or None
    label : str
        Names the batch in log messages.
    energy : bool
        ``RVEBatchResult.energy`` of the batch solve (as :func:`netfem.rve.solve_rve_batch`). A rescued
        RVE keeps the batch solve's entry (the rescue re-solves compute none).

    Returns
    -------
    (RVEBatchResult, RescueStats)
        The result with the rescued RVEs' entries replaced; the counts of every solve made.
    """
    params = params or RVEParams()
    if rescue is not None and not isinstance(rescue, RescueOptions):
        raise ValueError(f"rescue must be RescueOptions or None, got {type(rescue).__name__}")
    res = solve_rve_batch(prepared, network_ids, F, state, params, tangent=tangent, threads=threads, energy=energy)
    n = res.status.size
    stats = RescueStats(solves=n, substepped=int(np.count_nonzero(res.substeps)),
                        loose=int(np.count_nonzero(res.status == LOOSE)), escapes=int(res.escapes.sum()),
                        shallow=np.zeros(n, dtype=bool))
    stats.count(res)
    bad = np.flatnonzero((res.status == FAILED) | (tangent & (res.n_negative_pivots > 0)))
    if bad.size and rescue is not None:
        stats.rescued += int(bad.size)
        F = np.asarray(F, dtype=np.float64)
        ids = res.network_ids
        failed = bad[res.status[bad] == FAILED]
        if failed.size:
            res = _resolve_in_substeps(prepared, ids, F, state, params, rescue, threads, res, failed, stats, label)
        if tangent:
            saddle = bad[(res.status[bad] != FAILED) & (res.n_negative_pivots[bad] > 0)]
            if saddle.size:
                res = _escape_saddles(prepared, ids, F, state, params, rescue, threads, res, saddle, stats, label)
    return res, stats


def _resolve_in_substeps(prepared, ids, F, state, params, rescue, threads, res, bad, stats, label):
    """Re-solve failed RVEs ``bad`` from their warm start along ``rescue.substeps`` equal increments
    of F (as ``solve_deformation_path``). A failed RVE keeps its warm start, so this starts where the
    batch started; the sub-steps become part of that RVE's loading path. The first sub-step count
    that succeeds for all of them wins; otherwise the batch result stands."""
    sub_ids = ids[bad]
    start = state.subset(bad)
    F1 = F[bad]
    for m in rescue.substeps:
        st = start.copy()
        F0 = st.F.copy()
        r = None
        for j in range(1, m + 1):
            r = solve_rve_batch(prepared, sub_ids, F0 + (j / m) * (F1 - F0), st, params, tangent=True,
                                threads=threads, energy=False)  # _merge does not take the energy
            stats.count(r)
            if np.any(r.status == FAILED):
                r = None
                break
        if r is not None:
            log.debug("%s: %d failed RVE(s) solved in %d sub-steps", label, bad.size, m)
            return _merge(state, res, bad, st, r)
    return res


def _escape_saddles(prepared, ids, F, state, params, rescue, threads, res, bad, stats, label):
    """Push saddle-point RVEs ``bad`` along the eigenvector of the most negative eigenvalue of the
    interior stiffness K_ii (dense, numpy), largest crosslink move ``rescue.escape_amplitude`` (RVE
    units), then re-solve at the same F (the damped Newton descends into a minimum); + then -
    direction, one round per ``rescue.escape_budgets`` entry, rounds after the first only for the
    *deep* saddles left, λ_min(K_ii) < -saddle_tol λ_max(K_ii). RVEs that stay at a shallow saddle are
    marked in ``stats.shallow``.

    Two kinds are met on the paper meshes. Shallow ones: compressed fibers around force-free
    mechanisms (measured: λ_min/λ_max = -7e-9; escaping lowered the energy by 4e-9 relative and
    changed that RVE's stress by 3e-4 relative), which the kernel's pivot-direction escape does
    not take and a re-solve rarely leaves (so they get the small budget only). Deep ones: 50-110
    negative pivots, smallest relative pivot ~ -3e-3, in matrix RVEs next to a 10x stiffer
    incompressible cell at 0.5 % (cell_stiffer_cell_incompressible, step 1): genuine unstable
    equilibria that the damped Newton leaves in 87-185 factorizations."""
    modes = {}
    for p in bad:
        modes[int(p)] = extreme_modes(prepared, int(ids[p]), state.positions(p), state.F[p], params.B,
                                       params.bending_factor)

    def shallow(p):
        _, lam_min, lam_max = modes[int(p)]
        return lam_min >= -rescue.saddle_tol * lam_max

    # The escape re-solves get their round's budget both per Newton solve and for the last resort.
    round_params = [dataclasses.replace(params, max_factorizations=b, rescue_factorizations=b)
                    for b in rescue.escape_budgets]
    amplitude = rescue.escape_amplitude
    todo = bad
    for round_, rparams in enumerate(round_params):
        if round_ > 0:
            todo = np.array([p for p in todo if not shallow(p)], dtype=bad.dtype)
        for sign in (1.0, -1.0):
            if todo.size == 0:
                break
            st = state.subset(todo)
            for i, p in enumerate(todo):
                st.positions(i)[...] += (sign * amplitude) * modes[int(p)][0]
            st.has_sens[:] = False  # at unchanged F the predictor has nothing to predict
            r = solve_rve_batch(prepared, ids[todo], F[todo], st, rparams, tangent=True, threads=threads,
                                energy=False)
            stats.count(r)
            good = (r.status != FAILED) & (r.n_negative_pivots == 0)
            if good.any():
                stats.escapes += int(good.sum())
                res = _merge(state, res, todo[good], st.subset(np.flatnonzero(good)), _take(r, good))
            todo = todo[~good]
    left = [p for p in bad if res.n_negative_pivots[p] > 0]
    for p in left:
        if shallow(p):
            stats.shallow[p] = True
    if left:
        log.debug("%s: %d RVE(s) stay at a saddle point after the escape (%d shallow)", label, len(left),
                  int(stats.shallow[left].sum()))
    return res


def _merge(state: RVEBatchState, res: RVEBatchResult, idx: np.ndarray, st: RVEBatchState,
           r: RVEBatchResult) -> RVEBatchResult:
    """Write sub-batch state ``st`` / result ``r`` (RVEs ``idx`` of the batch) into ``state`` / ``res``."""
    for i, p in enumerate(idx):
        a, b = state.offset[p], state.offset[p + 1]
        c, d = st.offset[i], st.offset[i + 1]
        state.x[a:b] = st.x[c:d]
        if state.stores_sensitivities:
            state.sens[a:b] = st.sens[c:d]
    state.F[idx] = st.F
    state.has_sens[idx] = st.has_sens
    merged = {}
    for name in ("sigma", "dsigma_dF", "iterations", "factorizations", "substeps", "escapes", "residual",
                 "status", "n_negative_pivots", "min_pivot"):
        arr = getattr(res, name).copy()
        arr[idx] = getattr(r, name)
        merged[name] = arr
    return dataclasses.replace(res, **merged)


def _take(r: RVEBatchResult, mask: np.ndarray) -> RVEBatchResult:
    """The RVEs ``mask`` of a batch result."""
    out = {}
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        out[f.name] = v[mask] if isinstance(v, np.ndarray) and v.shape[:1] == mask.shape else v
    return dataclasses.replace(r, **out)


def extreme_modes(prepared: PreparedNetworks, k: int, x_int: np.ndarray, F: np.ndarray,
                  B: float, bending_factor: float = 0.0) -> tuple[np.ndarray, float, float]:
    """(v, λ_min, λ_max) of network k's interior stiffness K_ii at interior positions ``x_int``
    (elimination order, (n_int, 3), RVE units) and boundary at F X_b: v (n_int, 3) the eigenvector
    of λ_min, max-norm 1; λ in units of A per RVE length.

    Dense assembly of the truss stiffness (Eqs. 3-4 in units of A): per fiber
    k1 t⊗t + k2 (I - t⊗t) with k1 = (dF/dλ)/L0 = λ exp(B E_f)/L0 and k2 = F/l.
    Only called for the few RVEs flagged as saddles (n_int ≲ 200: a few ms). With
    ``bending_factor`` > 0 (``RVEParams.bending_factor``) and springs in ``prepared``, their stiffness
    blocks (``netfem.rve.bending.assemble_bending``) are added.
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
    if bending_factor > 0 and prepared.n_pairs[k] > 0:
        from netfem.rve.bending import assemble_bending

        p0, p1 = prepared.pair_off[k], prepared.pair_off[k + 1]
        col = prepared.colptr[prepared.ptr_off[k]:prepared.ptr_off[k + 1]]
        row = prepared.rowidx[prepared.blk_off[k]:prepared.blk_off[k + 1]]
        Kx = np.zeros((row.size, 3, 3))
        assemble_bending(prepared.pair_end[p0:p1], prepared.pair_c0[p0:p1], prepared.pair_kref[p0:p1],
                         prepared.pair_blk[p0:p1], float(bending_factor), np.ascontiguousarray(x_int), xb,
                         np.zeros((n, 3)), np.zeros_like(xb), Kx, True)
        for j in range(n):
            for q in range(col[j], col[j + 1]):
                i = row[q]
                H[i, :, j, :] += Kx[q]
                if i != j:
                    H[j, :, i, :] += Kx[q].T
    H = H.reshape(3 * n, 3 * n)
    w, v = scipy.linalg.eigh(H, subset_by_index=[0, 0])
    w_max = scipy.linalg.eigh(H, eigvals_only=True, subset_by_index=[3 * n - 1, 3 * n - 1])
    v = v[:, 0].reshape(n, 3)
    return v / np.abs(v).max(), float(w[0]), float(w_max[0])
