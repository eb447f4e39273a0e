"""Batched RVE solves: many Gauss points, each with its own network, F and warm start.

``solve_rve_batch`` validates its inputs and calls one compiled kernel whose
outer loop over RVEs is a ``numba.prange`` over threads; every thread
allocates its workspace once per call and reuses it for all its RVEs (no
allocation inside Newton iterations). RVEs are dealt to threads round-robin
(r = t, t + T, ...), which spreads the slow tail of hard solves evenly.

Numba's on-disk cache (``cache=True``) is keyed on each function's own source
file only, so an edit of a kernel module that this one calls (fiber.py,
assembly.py, ldl.py, newton.py) would leave the batch kernel running the old
code; ``netfem._numba_cache`` gives every revision of the kernels' sources its
own cache directory, so it cannot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from netfem.rve.newton import (C_ESC, C_FACT, C_ITER, C_SUB, FAILED, INFO_ENERGY, INFO_MINPIV, INFO_NNEG,
                               INFO_RESIDUAL, INFO_STATUS, LOOSE, N_COUNT, N_INFO, N_MAT3, N_OUT, OK, Network,
                               Workspace, solve_one)
from netfem.rve.params import RVEParams
from netfem.rve.prepare import PreparedNetworks
from netfem.rve.state import RVEBatchState, _check_ids

STATUS_NAMES = {OK: "ok", LOOSE: "loose", FAILED: "failed"}


class RVESolveError(RuntimeError):
    """An RVE did not reach equilibrium (after budget, sub-steps and rescue)."""


@dataclass(frozen=True)
class RVEBatchResult:
    """Per-RVE results of ``solve_rve_batch`` (n RVEs).

    Attributes
    ----------
    sigma : (n, 3, 3) float64
        Cauchy stress, Eq. (1), dimensionless (force unit A, RVE units); NaN where failed.
    dsigma_dF : (n, 3, 3, 3, 3) float64
        Consistent tangent ∂σ_ij/∂F_kl, same units (NaN if failed or not requested).
    iterations, factorizations : (n,) int64
        Newton steps and LDLᵀ factorizations (including PD tests and the tangent's).
    substeps : (n,) int64
        0, or the number of sub-steps the increment was split into.
    escapes : (n,) int64
        Saddle escapes performed.
    residual : (n,) float64
        max |interior residual| / max(max |fiber force|, atol/rtol) at the returned state.
    status : (n,) int64
        0 ok, 1 loose (accepted at residual ≤ loose_rtol after the budget), -1 failed.
    n_negative_pivots : (n,) int64
        Pivots of the converged K_ii + ε diag|K_ii| below -(1e-12 mean|diag K_ii| + 4 τ / l_min)
        (τ = rtol max|F| + atol, the force tolerance; l_min the shortest fiber): 0 for a minimum,
        > 0 for a saddle that survived the escapes, -1 when not checked (tangent=False).
    min_pivot : (n,) float64
        Smallest pivot / mean |diag K_ii| (NaN if not checked).
    energy : (n,) float64
        Stored energy W = Σ_f L0 ∫_1^λ F dλ' of the returned state, dimensionless (units of
        A × RVE edge = per unit reference volume, so ∂W/∂F = P = J σ F⁻ᵀ at equilibrium);
        NaN unless tangent=True and energy=True.
    stress_scale_kPa : (n,) float64
        A / L² of each RVE's network: sigma * stress_scale_kPa[:, None, None] is in kPa.
    network_ids : (n,) int64
    F : (n, 3, 3) float64
        The deformation gradients solved for.
    """

    sigma: np.ndarray
    dsigma_dF: np.ndarray
    iterations: np.ndarray
    factorizations: np.ndarray
    substeps: np.ndarray
    escapes: np.ndarray
    residual: np.ndarray
    status: np.ndarray
    n_negative_pivots: np.ndarray
    min_pivot: np.ndarray
    energy: np.ndarray
    stress_scale_kPa: np.ndarray
    network_ids: np.ndarray
    F: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        return self.status != FAILED

    @property
    def saddle(self) -> np.ndarray:
        return self.n_negative_pivots > 0

    @property
    def sigma_kPa(self) -> np.ndarray:
        return self.sigma * self.stress_scale_kPa[:, None, None]

    @property
    def dsigma_dF_kPa(self) -> np.ndarray:
        return self.dsigma_dF * self.stress_scale_kPa[:, None, None, None, None]

    @property
    def tangent_9x9(self) -> np.ndarray:
        """(n, 9, 9) view: row ij = 3i + j, column kl = 3k + l."""
        return self.dsigma_dF.reshape(-1, 9, 9)

    def check(self) -> None:
        """Raise ``RVESolveError`` naming the first failed RVE (network id, F, residual)."""
        bad = np.flatnonzero(self.status == FAILED)
        if bad.size:
            r = int(bad[0])
            raise RVESolveError(
                f"{bad.size} RVE(s) failed to reach equilibrium; first: RVE {r} (network id "
                f"{int(self.network_ids[r])}), F = {[[float(f'{v:.6g}') for v in row] for row in self.F[r]]}, "
                f"relative residual {self.residual[r]:.3e} after {int(self.factorizations[r])} factorizations "
                f"and {int(self.substeps[r])} sub-steps")


@numba.njit(parallel=True, cache=True)
def _solve_batch_kernel(pool, net_ids, F, state, fpar, ipar, want_tangent, want_energy, nchunks, sizes, sigma,
                        dsig, icount, finfo):
    """Solve RVE r = t, t + nchunks, ... on thread t, for every r.

    pool : ``PreparedNetworks.kernel_args()`` (offsets per network, then the concatenated arrays)
    net_ids (n,), F (n, 3, 3) : network and deformation gradient of each RVE
    state : (offset (n+1,), x (Σ n_int, 3), F (n, 3, 3), sens (Σ n_int or 0, 3, 9), has_sens (n,) uint8),
        the warm start, updated in place
    fpar, ipar : ``RVEParams.kernel_arrays()``
    want_tangent, want_energy : dσ/dF (and the stability check), and the stored energy with it
    sizes : (max_int, max_bnd, max_blk) over the networks used, for the per-thread workspace
    sigma (n, 3, 3), dsig (n, 3, 3, 3, 3) : outputs; icount (n, N_COUNT) int64, C_* columns;
        finfo (n, N_INFO) float64, INFO_* columns
    """
    (int_off, bnd_off, fib_off, blk_off, row_off, ptr_off, X_bnd, fib_end, fib_L0, fib_blk,
     colptr, rowidx, rowptr, rowk, rowq, pair_off, pair_end, pair_c0, pair_kref, pair_blk) = pool
    st_off, st_x, st_F, st_sens, st_has = state
    max_int, max_bnd, max_blk = sizes
    n = net_ids.shape[0]
    store_sens = st_sens.shape[0] > 0
    for t in numba.prange(nchunks):
        # Per-thread workspace, allocated once per call.
        g = np.empty((max_int, 3))
        rb = np.empty((max_bnd, 3))
        xb = np.empty((max_bnd, 3))
        Kx = np.empty((max_blk, 3, 3))
        Lx = np.empty((max_blk, 3, 3))
        D = np.empty((max_int, 3))
        pos = np.empty(max_int, dtype=np.int64)
        dx = np.empty((max_int, 3, 1))
        rhs = np.empty((max_int, 3, 9))
        xt = np.empty((max_int, 3))
        x0 = np.empty((max_int, 3))
        mat3 = np.empty((N_MAT3, 3, 3))
        cnt = np.zeros(N_COUNT, dtype=np.int64)
        out = np.zeros(N_OUT)
        info = np.zeros(N_INFO)
        no_sens = np.empty((0, 3, 9))
        for r in range(t, n, nchunks):
            k = net_ids[r]
            ni = int_off[k + 1] - int_off[k]
            nb = bnd_off[k + 1] - bnd_off[k]
            nblk = blk_off[k + 1] - blk_off[k]
            net = Network(X_bnd[bnd_off[k]:bnd_off[k + 1]], fib_end[fib_off[k]:fib_off[k + 1]],
                          fib_L0[fib_off[k]:fib_off[k + 1]], fib_blk[fib_off[k]:fib_off[k + 1]],
                          colptr[ptr_off[k]:ptr_off[k + 1]], rowidx[blk_off[k]:blk_off[k + 1]],
                          rowptr[ptr_off[k]:ptr_off[k + 1]], rowk[row_off[k]:row_off[k + 1]],
                          rowq[row_off[k]:row_off[k + 1]], pair_end[pair_off[k]:pair_off[k + 1]],
                          pair_c0[pair_off[k]:pair_off[k + 1]], pair_kref[pair_off[k]:pair_off[k + 1]],
                          pair_blk[pair_off[k]:pair_off[k + 1]])
            ws = Workspace(g, rb[:nb], xb[:nb], Kx[:nblk], Lx[:nblk], D, pos, dx, rhs, xt, x0, mat3, cnt, out)
            x = st_x[st_off[r]:st_off[r + 1]]
            if store_sens:
                sens = st_sens[st_off[r]:st_off[r + 1]]
            else:
                sens = no_sens
            status = solve_one(ni, net, x, st_F[r], sens, st_has[r] != 0, F[r], fpar, ipar, want_tangent,
                               want_energy, ws, sigma[r], dsig[r], info)
            if status != FAILED:
                st_has[r] = 1 if (store_sens and want_tangent) else 0
            for q in range(N_COUNT):
                icount[r, q] = cnt[q]
            for q in range(N_INFO):
                finfo[r, q] = info[q]


def check_bending(prepared: PreparedNetworks, params: RVEParams) -> None:
    """ValueError if ``params.bending_scale > 0`` but ``prepared`` lists no angular springs."""
    if params.bending_scale > 0 and not prepared.bending:
        raise ValueError(f"bending_scale = {params.bending_scale:g} > 0 needs networks prepared with the angular "
                         f"springs in their ordering: prepare_networks(..., bending=True)")


def _check_F(F, n: int) -> np.ndarray:
    F = np.asarray(F, dtype=np.float64)
    if F.shape != (n, 3, 3):
        raise ValueError(f"F must have shape ({n}, 3, 3) (one deformation gradient per RVE), got {F.shape}")
    if not np.all(np.isfinite(F)):
        r = int(np.flatnonzero(~np.isfinite(F).all(axis=(1, 2)))[0])
        raise ValueError(f"F[{r}] is not finite: {F[r].tolist()}")
    J = np.linalg.det(F) if n else np.empty(0)
    if np.any(J <= 0):
        r = int(np.flatnonzero(J <= 0)[0])
        raise ValueError(f"F[{r}] has det F = {J[r]:.6g} <= 0 (inverted RVE): {F[r].tolist()}")
    return np.ascontiguousarray(F)


def solve_rve_batch(prepared: PreparedNetworks, network_ids, F, state: RVEBatchState,
                    params: RVEParams | None = None, tangent: bool = True, threads: int | None = None,
                    raise_on_failure: bool = False, energy: bool = True) -> RVEBatchResult:
    """Equilibrate n RVEs at their deformation gradients, warm-started from ``state``.

    Parameters
    ----------
    prepared : PreparedNetworks
        From ``prepare_networks`` (pool networks, prepared once).
    network_ids : (n,) int
        Network of each RVE; must equal ``state.network_ids``.
    F : (n, 3, 3) float
        Macroscopic deformation gradient of each RVE (boundary crosslinks at x = F X),
        det F > 0.
    state : RVEBatchState
        Warm start (in) and converged interior positions (out, in place). A failed
        RVE keeps its previous state.
    params : RVEParams, optional
        ``bending_scale > 0`` needs ``prepared`` from ``prepare_networks(..., bending=True)``.
    tangent : bool
        Compute dσ/dF (and check stability: pivots of the converged K_ii).
    threads : int, optional
        Numba threads (default: numba's current setting).
    raise_on_failure : bool
        Raise ``RVESolveError`` (network id, F, residual) if any RVE failed.
    energy : bool
        With ``tangent``, also the stored energy of each RVE (``RVEBatchResult.energy``: one more loop
        over the fibers, 4-8 ``expm1`` each). The FE² material does not read it.

    Returns
    -------
    RVEBatchResult
    """
    params = params or RVEParams()
    if not isinstance(prepared, PreparedNetworks):
        raise ValueError(f"prepared must be PreparedNetworks (from prepare_networks), got {type(prepared).__name__}")
    if not isinstance(state, RVEBatchState):
        raise ValueError(f"state must be an RVEBatchState, got {type(state).__name__}")
    check_bending(prepared, params)
    ids = _check_ids(prepared, network_ids)
    if not np.array_equal(ids, state.network_ids):
        raise ValueError("network_ids differ from state.network_ids (create the state for these RVEs)")
    n = ids.size
    F = _check_F(F, n)
    n_threads = numba.get_num_threads() if threads is None else int(threads)
    if not 1 <= n_threads <= numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads must be in [1, {numba.config.NUMBA_NUM_THREADS}], got {threads!r}")
    fpar, ipar = params.kernel_arrays()
    sigma = np.zeros((n, 3, 3))
    dsig = np.full((n, 3, 3, 3, 3), np.nan)
    icount = np.zeros((n, N_COUNT), dtype=np.int64)
    finfo = np.zeros((n, N_INFO))
    if n:
        max_int = int(prepared.n_interior.max())
        max_bnd = int(prepared.n_boundary.max())
        max_blk = int(prepared.n_blocks.max())
        has = state.has_sens.view(np.uint8)
        old = numba.get_num_threads()
        numba.set_num_threads(n_threads)
        try:
            _solve_batch_kernel(prepared.kernel_args(), ids, F, (state.offset, state.x, state.F, state.sens, has),
                                fpar, ipar, bool(tangent), bool(energy), min(n_threads, n), (max_int, max_bnd, max_blk),
                                sigma, dsig, icount, finfo)
        finally:
            numba.set_num_threads(old)
    result = RVEBatchResult(
        sigma=sigma, dsigma_dF=dsig, iterations=icount[:, C_ITER].copy(), factorizations=icount[:, C_FACT].copy(),
        substeps=icount[:, C_SUB].copy(), escapes=icount[:, C_ESC].copy(), residual=finfo[:, INFO_RESIDUAL].copy(),
        status=finfo[:, INFO_STATUS].astype(np.int64), n_negative_pivots=finfo[:, INFO_NNEG].astype(np.int64),
        min_pivot=finfo[:, INFO_MINPIV].copy(), energy=finfo[:, INFO_ENERGY].copy(),
        stress_scale_kPa=prepared.stress_scale_kPa(params)[ids],
        network_ids=ids, F=F.copy(),
    )
    if raise_on_failure:
        result.check()
    return result
