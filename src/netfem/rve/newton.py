"""One RVE: damped Newton to a stable equilibrium, then stress (Eq. 1) and consistent tangent.

Floppy-mode strategy (docs/science.md, "The RVE problem and its boundary conditions"; measurements in
docs/facts.md, "RVE solver"): a connectivity-4 network has
zero and slightly negative stiffness directions near zero strain, and a Newton
method that only drives the residual to zero lands on saddle points. So:

* Every step solves (K_ii + ε diag|K_ii| + μ s I) Δx = -g with the damping μ
  (s: mean |diag K_ii|) raised ×8 from 0 (then 1e-8) until the block LDLᵀ
  factorization has only positive pivots — the damped matrix is positive
  definite, so Δx is a descent direction of the energy W. μ decays ×8 per
  iteration and is dropped to 0 near convergence (quadratic convergence).
* The step is capped (``max_step``) and a line search on the energy (Armijo,
  energy change integrated per fiber, with a round-off slack) backtracks or
  expands (×2 up to 16×) while W keeps decreasing — Newton undershoots along
  floppy modes that stiffen.
* Energy only ever decreases, so the iteration ends at a minimum, not a saddle;
  the factorization of the converged K_ii (needed for the tangent anyway)
  counts negative pivots, and a saddle is escaped along the negative-curvature
  direction L^{-T} e_j of its most negative pivot, then re-solved.
* With bending, the solve also ends when two undamped Newton steps in a row near convergence are at
  the round-off of the positions (≤ 4 ulps of max |x|): the springs' stiffness at the shortest segments
  can hold the residual of every float64 state near the equilibrium above rtol max|F| + atol.
* A factorization budget; then a residual ≤ loose_rtol · max|F| is accepted
  (status LOOSE); else sub-steps from the base state (4, then 16, then 16 with
  a large budget); else failure (state restored, NaN stress, status FAILED).
* Warm start: the first-order predictor x + (∂x/∂F) ΔF (sensitivities kept from
  the previous tangent) when its energy is below that of the affine guess
  (F F_old⁻¹) x, which is the fallback where the prediction is wild.

Consistent tangent (static condensation through the affine map): with
u_b = ∂x_b/∂F_kl = e_k X_b,l and u_i = -K_ii⁻¹ K_ib u_b (9 right-hand sides
through the converged factorization),

    ∂S_ij/∂F_kl = δ_ik Σ_b X_b,l r_b,j + Σ_b x_b,i ∂r_b,j/∂F_kl,   S = Σ_b x_b ⊗ r_b = J σ
    ∂σ_ij/∂F_kl = (∂S_ij/∂F_kl) / J - σ_ij F⁻¹_lk

where ∂r_b/∂F comes fiber by fiber from k (u_b - u_a).

Bending (``RVEParams.bending_scale`` > 0, ``netfem.rve.bending``): the angular springs add to the
residual, the boundary reactions r_b (so to the stress of Eq. (1)), K_ii, the energy of the line
search, the condensation's right-hand sides and ∂r_b/∂F. At bending_scale = 0 none of their code runs:
the truss arithmetic, bit for bit.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from netfem.geometry.tensor3 import inv3_reciprocal
from netfem.rve.assembly import assemble, line_energy
from netfem.rve.bending import (assemble_bending, bending_condense_rhs, bending_dS_dF, bending_energy,
                                bending_line_energy)
from netfem.rve.fiber import fiber_energy_change, fiber_force, fiber_force_dlam
from netfem.rve.ldl import ldl_backsolve_unit, ldl_factor, ldl_solve
from netfem.rve.params import (I_BUDGET, I_ESCAPES, I_PREDICT, I_RESCUE, I_SUB1, I_SUB2, P_ATOL, P_B, P_KB,
                               P_LOOSE, P_MAXSTEP, P_RTOL, P_SHIFT)

# Status codes (per RVE).
OK = 0
LOOSE = 1  # accepted at residual <= loose_rtol * max|F| after the budget
FAILED = -1

# Newton return codes.
_CONVERGED = 0
_NOT_CONVERGED = 1
_BAD_GEOMETRY = 2

_PIVOT_ROUNDOFF = 1e-12  # pivots above -this × mean|diag K| count as non-negative
_MU_MIN = 1e-8  # first nonzero damping, relative to the mean |diag K|
_MU_DROP = 1e-4  # μ = 0 once |g| <= _MU_DROP * max|F| (near convergence)
_MU_DECAY = 0.125  # μ ← μ/8 per iteration (tried first)
_MU_BACKTRACK = 4.0  # μ ← 4μ after a step cut below 1/4 ...
_MU_BT_MIN = 1e-8  # ... and at least this
_NO_SEARCH = 1e-6  # full Newton steps without line search once |g| <= _NO_SEARCH * max|F|, μ = 0 ...
_NO_SEARCH_STEP = 1e-6  # ... and the step moves no crosslink by more than this (fibers can be ~1e-3 short)
# With bending, a second undamped Newton step in a row in that regime that moves no crosslink by more
# than this times max |x| (4 ulps of the largest coordinate), the residual test still failing, ends the
# solve as converged: x is then the equilibrium to the resolution of float64 positions. (One such step
# is taken as usual, so a solve that meets the residual test after it is unchanged.) The springs at the
# shortest segments (stiffness k_p / l² up to ~5e5, against ≤ ~1e3 for the fibers) put the residual of
# every float64 state near such an equilibrium at |K| ulp(x) ~ 1e-12..1e-11, above rtol max|F| + atol
# at small strains, where the residual test alone cannot be met and the solve used to jitter between
# neighbouring float64 states until its budget was spent (LOOSE; docs/dev-notes/bending-cost.md). Not
# applied to the truss (bit for bit unchanged; its floor, ≤ ~1e3 × ulp(x) ~ 1e-13, is below atol).
_STEP_ROUNDOFF = 4.0 * 2.220446049250313e-16
_ARMIJO = 1e-4
_ROUNDOFF = 1e-13  # Armijo slack, relative to Σ_f |ΔW_f|
_MAX_EXPAND = 16.0

# Slots of the per-RVE int64 counters ``Workspace.cnt`` (and of the batch's ``icount`` columns).
C_ITER, C_FACT, C_SUB, C_ESC, N_COUNT = range(5)
# Slots of the float64 ``Workspace.out`` that every Newton solve fills at its last assembly.
O_RNORM, O_FMAX, O_MU, N_OUT = range(4)  # max|g|, max|fiber force|, damping μ of the last step
# Slots of the float64 ``info`` of ``solve_one`` (and of the batch's ``finfo`` columns).
INFO_RESIDUAL, INFO_NNEG, INFO_MINPIV, INFO_STATUS, INFO_ENERGY, N_INFO = range(6)
# Slots of the (N_MAT3, 3, 3) scratch ``Workspace.mat3``: the current (sub-)step's F, the previous one,
# M = Fnew Fold⁻¹ / R = Σ_b X_b ⊗ r_b (never live at the same time), Fold⁻¹ / F⁻¹, the base state's F.
W_FSTEP, W_FPREV, W_M, W_MINV, W_FBASE, N_MAT3 = range(6)
W_R = W_M
W_FINV = W_MINV

#: One network's kernel arrays (slices of ``PreparedNetworks`` for network k, elimination order):
#: X_bnd (nb, 3) reference boundary positions; fib_end (nf, 2) fiber ends (>= 0 interior, -1 - b
#: boundary b); L0 (nf,) reference lengths; fib_blk (nf,) block of each fiber in L's pattern;
#: colptr, rowidx, rowptr, rowk, rowq the symbolic block-LDLᵀ pattern (netfem.rve.ldl); pair_end (np, 3),
#: pair_c0 (np,), pair_kref (np,), pair_blk (np, 6) the angular springs (netfem.rve.bending; np = 0 for
#: a truss preparation).
Network = namedtuple("Network", ("X_bnd", "fib_end", "L0", "fib_blk", "colptr", "rowidx", "rowptr", "rowk",
                                 "rowq", "pair_end", "pair_c0", "pair_kref", "pair_blk"))

#: One thread's scratch, allocated once per batch call and reused for all its RVEs (rows beyond an
#: RVE's own n interior / nb boundary crosslinks are unused): g (max_int, 3) residual; rb (nb, 3)
#: boundary reactions; xb (nb, 3) boundary positions F X_b; Kx, Lx (nblk, 3, 3) stiffness and its
#: factor; D (max_int, 3) pivots; pos (max_int,) factorization scratch; dx (max_int, 3, 1) Newton step;
#: rhs (max_int, 3, 9) the condensation's right-hand sides, then ∂x/∂F; xt (max_int, 3) trial
#: positions; x0 (max_int, 3) the base state; mat3 (N_MAT3, 3, 3) (W_* slots); cnt (N_COUNT,) int64
#: counters (C_* slots); out (N_OUT,) float64 (O_* slots).
Workspace = namedtuple("Workspace", ("g", "rb", "xb", "Kx", "Lx", "D", "pos", "dx", "rhs", "xt", "x0", "mat3",
                                     "cnt", "out"))


@numba.njit(cache=True)
def _factor_shifted(n, net, ws, shift, damp, stop):
    """Copy K into L, add ε max(|K_cc|, 1e-3 s) + damp to the diagonal (s: mean |diag K|; the
    floor regularises dofs with an exactly zero diagonal, e.g. a crosslink whose fibers all lie
    in a plane and carry no force), factor. Returns (n_nonpositive, min_pivot)."""
    colptr = net.colptr
    Kx = ws.Kx
    Lx = ws.Lx
    nblk = colptr[n]
    floor = 1e-3 * _diag_scale(n, colptr, Kx)
    for q in range(nblk):
        for a in range(3):
            for b in range(3):
                Lx[q, a, b] = Kx[q, a, b]
    for j in range(n):
        c0 = colptr[j]
        for a in range(3):
            Lx[c0, a, a] += shift * max(abs(Kx[c0, a, a]), floor) + damp
    return ldl_factor(n, colptr, net.rowidx, net.rowptr, net.rowk, net.rowq, Lx, ws.D, ws.pos, stop)


@numba.njit(cache=True)
def _bending_on(net, fpar):
    """True when the angular springs take part (bending factor > 0 and springs listed)."""
    return fpar[P_KB] > 0.0 and net.pair_end.shape[0] > 0


@numba.njit(cache=True)
def _line_energy(net, x, dx, alpha, xb, fpar):
    """``line_energy`` of the fibers plus, with bending, that of the springs."""
    dW, sl, aW = line_energy(net.fib_end, net.L0, x, dx, alpha, xb, fpar[P_B])
    if _bending_on(net, fpar) and math.isfinite(dW):
        dW2, sl2, aW2 = bending_line_energy(net.pair_end, net.pair_c0, net.pair_kref, fpar[P_KB], x, dx, alpha,
                                            xb)
        return dW + dW2, sl + sl2, aW + aW2
    return dW, sl, aW


@numba.njit(cache=True)
def _diag_scale(n, colptr, Kx):
    s = 0.0
    for j in range(n):
        c0 = colptr[j]
        s += abs(Kx[c0, 0, 0]) + abs(Kx[c0, 1, 1]) + abs(Kx[c0, 2, 2])
    return s / max(3 * n, 1)


@numba.njit(cache=True)
def _max_abs(a, n):
    m = 0.0
    for i in range(n):
        for c in range(3):
            v = abs(a[i, c])
            if v > m:
                m = v
    return m


# The fiber vector x_b - x_a is written out in each fiber loop below (as in assembly.py): an
# njit(inline="always") helper returning (d0, d1, d2) gave the same bits, but tangents measured 2-4 %
# slower with it in two A/B runs (benchmarks/rve_kernel_ab.py; shared machine, so near the noise),
# so the explicit form stays.

@numba.njit(cache=True)
def _neg_geometric_bound(fib_end, L0, x, xb, B, work):
    """max over interior crosslinks of 2 Σ_f max(-F_f / l_f, 0): a Gershgorin bound on the
    norm of the negative (compressed-fiber) part of K_ii. ``work`` is (n, ≥1) scratch."""
    n = work.shape[0]
    for i in range(n):
        work[i, 0] = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        d0 = (x[eb, 0] if eb >= 0 else xb[-1 - eb, 0]) - (x[ea, 0] if ea >= 0 else xb[-1 - ea, 0])
        d1 = (x[eb, 1] if eb >= 0 else xb[-1 - eb, 1]) - (x[ea, 1] if ea >= 0 else xb[-1 - ea, 1])
        d2 = (x[eb, 2] if eb >= 0 else xb[-1 - eb, 2]) - (x[ea, 2] if ea >= 0 else xb[-1 - ea, 2])
        l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        k2 = fiber_force(l / L0[f], B) / l
        if k2 < 0.0:
            if ea >= 0:
                work[ea, 0] -= k2
            if eb >= 0:
                work[eb, 0] -= k2
    m = 0.0
    for i in range(n):
        if work[i, 0] > m:
            m = work[i, 0]
    return 2.0 * m


@numba.njit(cache=True)
def _newton(n, net, x, fpar, budget, ws):
    """Damped Newton with energy line search for the interior positions ``x`` (n, 3) (in place), the
    boundary at ``ws.xb``.

    ``ws.cnt`` accumulates iterations and factorizations (C_ITER, C_FACT); ``ws.out`` receives
    max|g| (O_RNORM), max|F| (O_FMAX) and the damping μ of the last step (O_MU; 0 means the undamped
    K was positive definite), all at the last assembly, which is at the returned ``x``.
    Converged: max|g| <= rtol max|F| + atol or, with bending, a second undamped Newton step in a row in
    the asymptotic regime that moves no crosslink by more than _STEP_ROUNDOFF max|x| (round-off of the
    positions).
    Returns _CONVERGED, _NOT_CONVERGED (``budget`` factorizations spent) or _BAD_GEOMETRY.
    """
    fib_end = net.fib_end
    L0 = net.L0
    colptr = net.colptr
    xb = ws.xb
    cnt = ws.cnt
    out = ws.out
    Kx = ws.Kx
    B = fpar[P_B]
    rtol = fpar[P_RTOL]
    atol = fpar[P_ATOL]
    shift = fpar[P_SHIFT]
    max_step = fpar[P_MAXSTEP]
    g_n = ws.g[:n]
    d_n = ws.dx[:n]
    mu = 0.0
    mu_ref = 0.0
    at_roundoff = False  # the last step was an undamped Newton step at round-off (_STEP_ROUNDOFF)
    nfact0 = cnt[C_FACT]
    while True:
        fmax = assemble(fib_end, L0, net.fib_blk, x, xb, B, g_n, ws.rb, Kx, True)
        if fmax < 0.0:
            return _BAD_GEOMETRY
        if _bending_on(net, fpar):
            if not assemble_bending(net.pair_end, net.pair_c0, net.pair_kref, net.pair_blk, fpar[P_KB], x, xb, g_n,
                                    ws.rb, Kx, True):
                return _BAD_GEOMETRY
        rnorm = _max_abs(g_n, n)
        out[O_RNORM] = rnorm
        out[O_FMAX] = fmax
        out[O_MU] = mu
        if not math.isfinite(rnorm):
            return _BAD_GEOMETRY
        if rnorm <= rtol * fmax + atol:
            return _CONVERGED
        if cnt[C_FACT] - nfact0 >= budget:
            return _NOT_CONVERGED
        s = _diag_scale(n, colptr, Kx)
        if rnorm <= _MU_DROP * fmax:
            mu_try = 0.0
        else:
            mu_try = mu * _MU_DECAY
            if mu_try < _MU_MIN:
                mu_try = 0.0
        while True:
            nbad, _ = _factor_shifted(n, net, ws, shift, mu_try * s, True)
            cnt[C_FACT] += 1
            if nbad == 0:
                break
            if cnt[C_FACT] - nfact0 >= budget:
                return _NOT_CONVERGED
            if mu_try == 0.0:
                # Restart the search near the last damping that worked, or, with no history,
                # 1/64 of a bound that is certain to work for the truss: K + μ_G I is positive definite
                # for μ_G ≥ ‖negative geometric part‖ (Gershgorin on Σ_f min(F/l, 0)(I - t⊗t)). The
                # springs' negative curvature (g' ∇²cos θ) is not in the bound; the ×8 search covers it.
                if mu_ref > 0.0:
                    mu_try = max(mu_ref * 0.125, _MU_MIN)
                else:
                    mu_try = max(_neg_geometric_bound(fib_end, L0, x, xb, B, ws.D) / s / 64.0, _MU_MIN)
            else:
                mu_try *= 8.0
        mu = mu_try
        if mu > 0.0:
            mu_ref = mu
        for i in range(n):
            for c in range(3):
                d_n[i, c, 0] = -g_n[i, c]
        ldl_solve(n, colptr, net.rowidx, ws.Lx, ws.D, d_n)
        m = 0.0
        slope = 0.0
        for i in range(n):
            for c in range(3):
                v = d_n[i, c, 0]
                if abs(v) > m:
                    m = abs(v)
        if not math.isfinite(m):
            # Overflow in the solve (pivots at round-off of a singular direction): damp and retry.
            cnt[C_ITER] += 1
            mu = max(mu * 8.0, _MU_MIN)
            at_roundoff = False
            continue
        if m > max_step:
            sc = max_step / m
            for i in range(n):
                for c in range(3):
                    d_n[i, c, 0] *= sc
        for i in range(n):
            for c in range(3):
                slope += g_n[i, c] * d_n[i, c, 0]
        cnt[C_ITER] += 1
        if not (slope < 0.0):
            # No descent left at this precision (g ~ round-off): raise the damping and retry.
            mu = max(mu * 8.0, _MU_MIN)
            at_roundoff = False
            continue
        dxv = d_n[:, :, 0]
        alpha = 1.0
        if mu == 0.0 and rnorm <= _NO_SEARCH * fmax and m <= _NO_SEARCH_STEP:
            # Asymptotic regime of Newton's method on a positive definite K: full (tiny) steps.
            if _bending_on(net, fpar) and m <= _STEP_ROUNDOFF * _max_abs(x, n):  # the truss skips the O(n) max
                if at_roundoff:
                    # A second Newton correction in a row at the round-off of the positions, and the
                    # residual test still fails: x is the equilibrium to float64 resolution and no
                    # float64 state near it does better; the last assembly is at x.
                    return _CONVERGED
                at_roundoff = True
            else:
                at_roundoff = False
            for i in range(n):
                for c in range(3):
                    x[i, c] += dxv[i, c]
            continue
        at_roundoff = False
        dW, sl, aW = _line_energy(net, x, dxv, alpha, xb, fpar)
        if math.isfinite(dW) and dW <= _ARMIJO * alpha * slope + _ROUNDOFF * aW:
            # Expand while the energy keeps falling steeply (floppy, stiffening modes).
            while alpha < _MAX_EXPAND and sl < 0.1 * slope:
                dW2, sl2, aW2 = _line_energy(net, x, dxv, 2.0 * alpha, xb, fpar)
                if dW2 < dW:  # (inf is never smaller)
                    alpha *= 2.0
                    dW = dW2
                    sl = sl2
                else:
                    break
        else:
            ok = False
            for _ in range(40):
                if math.isfinite(dW):
                    den = 2.0 * (dW - slope * alpha)
                    a_new = -slope * alpha * alpha / den if den > 0.0 else 0.5 * alpha
                    a_new = min(max(a_new, 0.1 * alpha), 0.5 * alpha)
                else:
                    a_new = 0.25 * alpha
                alpha = a_new
                dW, sl, aW = _line_energy(net, x, dxv, alpha, xb, fpar)
                if math.isfinite(dW) and dW <= _ARMIJO * alpha * slope + _ROUNDOFF * aW:
                    ok = True
                    break
            if not ok:
                mu = max(mu * 8.0, _MU_MIN)
                continue
            if alpha < 0.25:
                mu = max(mu * _MU_BACKTRACK, _MU_BT_MIN)
        for i in range(n):
            for c in range(3):
                x[i, c] += alpha * dxv[i, c]


@numba.njit(cache=True)
def _energy(fib_end, L0, x, xb, B):
    """Stored energy W = Σ_f L0 ∫_1^λ F dλ' (units of A × RVE length; per unit reference volume)."""
    W = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        d0 = (x[eb, 0] if eb >= 0 else xb[-1 - eb, 0]) - (x[ea, 0] if ea >= 0 else xb[-1 - ea, 0])
        d1 = (x[eb, 1] if eb >= 0 else xb[-1 - eb, 1]) - (x[ea, 1] if ea >= 0 else xb[-1 - ea, 1])
        d2 = (x[eb, 2] if eb >= 0 else xb[-1 - eb, 2]) - (x[ea, 2] if ea >= 0 else xb[-1 - ea, 2])
        lam = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) / L0[f]
        W += fiber_energy_change(L0[f], 1.0, lam - 1.0, B)
    return W


@numba.njit(cache=True)
def _set_boundary(X_bnd, F, xb):
    """xb ← F X_b for every boundary crosslink b."""
    for b in range(X_bnd.shape[0]):
        for i in range(3):
            xb[b, i] = F[i, 0] * X_bnd[b, 0] + F[i, 1] * X_bnd[b, 1] + F[i, 2] * X_bnd[b, 2]


@numba.njit(cache=True)
def _affine_guess(x, n, Fold, Fnew, M, Minv):
    """x ← (Fnew Fold⁻¹) x in place (M, Minv are 3×3 scratch)."""
    inv3_reciprocal(Fold, Minv)
    for i in range(3):
        for j in range(3):
            M[i, j] = Fnew[i, 0] * Minv[0, j] + Fnew[i, 1] * Minv[1, j] + Fnew[i, 2] * Minv[2, j]
    for p in range(n):
        a0 = x[p, 0]
        a1 = x[p, 1]
        a2 = x[p, 2]
        for i in range(3):
            x[p, i] = M[i, 0] * a0 + M[i, 1] * a1 + M[i, 2] * a2


@numba.njit(cache=True)
def _attempt(n, net, x, F1, nsub, budget, use_pred, sens, fpar, ws):
    """Load from the base state (``ws.x0`` at ``ws.mat3[W_FBASE]``) to F1 in ``nsub`` equal sub-steps.
    Returns OK, LOOSE or FAILED; ``x`` holds the result."""
    x0 = ws.x0
    xb = ws.xb
    xt = ws.xt
    out = ws.out
    F0 = ws.mat3[W_FBASE]
    Fa = ws.mat3[W_FSTEP]
    Fp = ws.mat3[W_FPREV]
    M = ws.mat3[W_M]
    Minv = ws.mat3[W_MINV]
    worst = OK
    for i in range(n):
        for c in range(3):
            x[i, c] = x0[i, c]
    for a in range(3):
        for b in range(3):
            Fp[a, b] = F0[a, b]
    for s in range(1, nsub + 1):
        t = s / nsub
        for a in range(3):
            for b in range(3):
                Fa[a, b] = F0[a, b] + t * (F1[a, b] - F0[a, b])
        _set_boundary(net.X_bnd, Fa, xb)
        if s == 1 and use_pred:
            # Predictor x0 + (∂x/∂F) ΔF, kept only if its energy is below the affine guess's.
            for i in range(n):
                for c in range(3):
                    acc = 0.0
                    for k in range(3):
                        for l in range(3):
                            acc += sens[i, c, 3 * k + l] * (Fa[k, l] - F0[k, l])
                    xt[i, c] = x0[i, c] + acc
            _affine_guess(x, n, Fp, Fa, M, Minv)
            for i in range(n):
                for c in range(3):
                    xt[i, c] -= x[i, c]
            dW, _, _ = _line_energy(net, x[:n], xt[:n], 1.0, xb, fpar)
            if dW < 0.0:
                for i in range(n):
                    for c in range(3):
                        x[i, c] += xt[i, c]
        else:
            _affine_guess(x, n, Fp, Fa, M, Minv)
        code = _newton(n, net, x[:n], fpar, budget, ws)
        # Budget spent: accept a small residual only where the last step needed no damping (K
        # positive definite there), i.e. near a minimum; a creeping saddle region goes to sub-steps.
        if (code == _NOT_CONVERGED and out[O_RNORM] <= fpar[P_LOOSE] * out[O_FMAX] + fpar[P_ATOL]
                and out[O_MU] == 0.0):
            worst = LOOSE
        elif code != _CONVERGED:
            return FAILED
        for a in range(3):
            for b in range(3):
                Fp[a, b] = Fa[a, b]
    return worst


# The consistent tangent in three steps (_inertia, _condense, _dsigma_dF) after the stress
# (_stress). Each does its own loops in the order of the single kernel it was split from, so the
# arithmetic (and every bit of the result) is that kernel's.

@numba.njit(cache=True)
def _stress(net, F, ws, sigma):
    """σ (3, 3) ← (1/J) Σ_b x_b ⊗ r_b (Eq. 1, dimensionless) from ``ws.xb`` and ``ws.rb`` of the
    last Newton assembly; ``ws.mat3[W_FINV]`` ← F⁻¹. Returns J = det F."""
    X_bnd = net.X_bnd
    xb = ws.xb
    rb = ws.rb
    Finv = ws.mat3[W_FINV]
    J = inv3_reciprocal(F, Finv)
    nb = X_bnd.shape[0]
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for b in range(nb):
                acc += xb[b, i] * rb[b, j]
            sigma[i, j] = acc / J  # Eq. (1)
    return J


@numba.njit(cache=True)
def _inertia(n, net, x, fpar, ws):
    """Factor K_ii + ε diag|K_ii| (undamped, into ``ws.Lx``/``ws.D``) and count its negative pivots.
    Precondition (as :func:`_tangent`'s): the last assembly was at ``x``, ``ws.xb``, so
    ``ws.out[O_FMAX]`` is max |fiber force| there. Returns (n_negative, min_pivot, s) with
    s = mean |diag K_ii|."""
    fib_end = net.fib_end
    xb = ws.xb
    D = ws.D
    s = _diag_scale(n, net.colptr, ws.Kx)
    _factor_shifted(n, net, ws, fpar[P_SHIFT], 0.0, False)
    # Pivots below -thr are negative eigenvalues (a saddle). Above it they are zero modes of
    # force-free mechanisms, whose fibers carry forces at the level of the residual tolerance
    # τ = rtol max|F| + atol (either sign), i.e. geometric stiffness down to -4 τ / l_min at a
    # connectivity-4 crosslink, plus round-off. max|F| is the last assembly's (``assemble`` takes
    # the same lengths, stretches and forces in the same arithmetic, so the same bits), which saves
    # an ``expm1`` per fiber here.
    fmax = ws.out[O_FMAX]
    lmin = np.inf
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        d0 = (x[eb, 0] if eb >= 0 else xb[-1 - eb, 0]) - (x[ea, 0] if ea >= 0 else xb[-1 - ea, 0])
        d1 = (x[eb, 1] if eb >= 0 else xb[-1 - eb, 1]) - (x[ea, 1] if ea >= 0 else xb[-1 - ea, 1])
        d2 = (x[eb, 2] if eb >= 0 else xb[-1 - eb, 2]) - (x[ea, 2] if ea >= 0 else xb[-1 - ea, 2])
        l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        lmin = min(lmin, l)
    thr = _PIVOT_ROUNDOFF * s + 4.0 * (fpar[P_RTOL] * fmax + fpar[P_ATOL]) / lmin
    nneg = 0
    minpiv = np.inf
    for j in range(n):
        for a in range(3):
            d = D[j, a]
            if d < minpiv:
                minpiv = d
            if d < -thr:
                nneg += 1
    return nneg, minpiv, s


@numba.njit(cache=True)
def _condense(n, net, x, fpar, ws, r):
    """Static condensation through the affine map: ``r`` (n, 3, 9) ← u_i = ∂x_i/∂F_kl =
    -K_ii⁻¹ K_ib u_b for the 9 unit perturbations u_b = e_k X_b,l (column 3k + l), through the
    factor of K_ii now in ``ws.Lx``/``ws.D``. ``r`` is ``ws.rhs[:n]`` or the state's ∂x/∂F rows
    themselves (solved in place instead of copied there). Returns ``r``."""
    X_bnd = net.X_bnd
    fib_end = net.fib_end
    L0 = net.L0
    xb = ws.xb
    B = fpar[P_B]
    # Right-hand sides -K_ib u_b for the 9 unit perturbations u_b = e_k X_b,l.
    r[:, :, :] = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        if (ea >= 0) == (eb >= 0):
            continue
        if ea >= 0:
            p = ea
            q = -1 - eb
        else:
            p = eb
            q = -1 - ea
        d0 = xb[q, 0] - x[p, 0]
        d1 = xb[q, 1] - x[p, 1]
        d2 = xb[q, 2] - x[p, 2]
        l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        t0 = d0 / l
        t1 = d1 / l
        t2 = d2 / l
        lam = l / L0[f]
        k2 = fiber_force(lam, B) / l
        c = fiber_force_dlam(lam, B) / L0[f] - k2
        # K_pq = -k: rhs_p += k u_q, u_q(kl) = e_k X_q,l
        for kk in range(3):
            kc0 = c * t0 * (t0 if kk == 0 else (t1 if kk == 1 else t2)) + (k2 if kk == 0 else 0.0)
            kc1 = c * t1 * (t0 if kk == 0 else (t1 if kk == 1 else t2)) + (k2 if kk == 1 else 0.0)
            kc2 = c * t2 * (t0 if kk == 0 else (t1 if kk == 1 else t2)) + (k2 if kk == 2 else 0.0)
            for ll in range(3):
                Xl = X_bnd[q, ll]
                col = 3 * kk + ll
                r[p, 0, col] += kc0 * Xl
                r[p, 1, col] += kc1 * Xl
                r[p, 2, col] += kc2 * Xl
    if _bending_on(net, fpar):
        bending_condense_rhs(net.pair_end, net.pair_c0, net.pair_kref, fpar[P_KB], X_bnd, x, xb, r)
    ldl_solve(n, net.colptr, net.rowidx, ws.Lx, ws.D, r)  # u_i = ∂x_i/∂F_kl
    return r


@numba.njit(cache=True)
def _dsigma_dF(net, x, fpar, J, u, ws, sigma, dsig):
    """dsig (3, 3, 3, 3) ← ∂σ_ij/∂F_kl = (δ_ik R_lj + Σ_fibers (c_b x_b - c_a x_a)_i (k du)_j) / J
    - σ_ij F⁻¹_lk, with R = Σ_b X_b ⊗ r_b (into ``ws.mat3[W_R]``), u = ∂x_i/∂F_kl from
    :func:`_condense` and F⁻¹ in ``ws.mat3[W_FINV]`` from :func:`_stress`."""
    X_bnd = net.X_bnd
    fib_end = net.fib_end
    L0 = net.L0
    xb = ws.xb
    rb = ws.rb
    B = fpar[P_B]
    Finv = ws.mat3[W_FINV]
    R = ws.mat3[W_R]
    nb = X_bnd.shape[0]
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for b in range(nb):
                acc += X_bnd[b, i] * rb[b, j]
            R[i, j] = acc
    # ∂S_ij/∂F_kl = δ_ik R_lj + Σ_fibers (c_b x_b - c_a x_a)_i (k du)_j
    dS = dsig  # reuse the output as accumulator, (3,3,3,3)
    dS[:, :, :, :] = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        if ea >= 0 and eb >= 0:
            continue  # interior-interior fibers exert no boundary reaction
        ax = x[ea, 0] if ea >= 0 else xb[-1 - ea, 0]
        ay = x[ea, 1] if ea >= 0 else xb[-1 - ea, 1]
        az = x[ea, 2] if ea >= 0 else xb[-1 - ea, 2]
        bx = x[eb, 0] if eb >= 0 else xb[-1 - eb, 0]
        by = x[eb, 1] if eb >= 0 else xb[-1 - eb, 1]
        bz = x[eb, 2] if eb >= 0 else xb[-1 - eb, 2]
        d0 = bx - ax
        d1 = by - ay
        d2 = bz - az
        l = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        t0 = d0 / l
        t1 = d1 / l
        t2 = d2 / l
        lam = l / L0[f]
        k2 = fiber_force(lam, B) / l
        c = fiber_force_dlam(lam, B) / L0[f] - k2
        # lever c_b x_b - c_a x_a over boundary ends
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        if eb < 0:
            v0 += bx
            v1 += by
            v2 += bz
        if ea < 0:
            v0 -= ax
            v1 -= ay
            v2 -= az
        for kk in range(3):
            for ll in range(3):
                col = 3 * kk + ll
                # du = u_b - u_a
                u0 = 0.0
                u1 = 0.0
                u2 = 0.0
                if eb >= 0:
                    u0 += u[eb, 0, col]
                    u1 += u[eb, 1, col]
                    u2 += u[eb, 2, col]
                else:
                    Xl = X_bnd[-1 - eb, ll]
                    if kk == 0:
                        u0 += Xl
                    elif kk == 1:
                        u1 += Xl
                    else:
                        u2 += Xl
                if ea >= 0:
                    u0 -= u[ea, 0, col]
                    u1 -= u[ea, 1, col]
                    u2 -= u[ea, 2, col]
                else:
                    Xl = X_bnd[-1 - ea, ll]
                    if kk == 0:
                        u0 -= Xl
                    elif kk == 1:
                        u1 -= Xl
                    else:
                        u2 -= Xl
                tu = c * (t0 * u0 + t1 * u1 + t2 * u2)
                w0 = tu * t0 + k2 * u0
                w1 = tu * t1 + k2 * u1
                w2 = tu * t2 + k2 * u2
                dS[0, 0, kk, ll] += v0 * w0
                dS[0, 1, kk, ll] += v0 * w1
                dS[0, 2, kk, ll] += v0 * w2
                dS[1, 0, kk, ll] += v1 * w0
                dS[1, 1, kk, ll] += v1 * w1
                dS[1, 2, kk, ll] += v1 * w2
                dS[2, 0, kk, ll] += v2 * w0
                dS[2, 1, kk, ll] += v2 * w1
                dS[2, 2, kk, ll] += v2 * w2
    if _bending_on(net, fpar):
        bending_dS_dF(net.pair_end, net.pair_c0, net.pair_kref, fpar[P_KB], X_bnd, x, xb, u, dS)
    for i in range(3):
        for j in range(3):
            for kk in range(3):
                for ll in range(3):
                    v = dS[i, j, kk, ll]
                    if i == kk:
                        v += R[ll, j]
                    dsig[i, j, kk, ll] = v / J - sigma[i, j] * Finv[ll, kk]


@numba.njit(cache=True)
def _tangent(n, net, x, F, fpar, want_tangent, ws, sens_out, sigma, dsig):
    """Stress (Eq. 1) at the converged state and, if asked, the factorization of
    K_ii + ε diag|K_ii|, its inertia, dσ/dF and ∂x/∂F (into ``sens_out`` (n, 3, 9) if it is not
    empty). Precondition: ``ws.Kx``, ``ws.rb``, ``ws.xb`` and ``ws.out`` were assembled at ``x``, F
    by the last Newton call, which always ends with an assembly.

    Returns (n_negative_pivots, min_pivot / mean|diag K|, J); (-1, nan, J) without tangent."""
    J = _stress(net, F, ws, sigma)
    if not want_tangent:
        return -1, np.nan, J
    nneg, minpiv, s = _inertia(n, net, x, fpar, ws)
    # ∂x/∂F straight into the state's rows when it keeps them (its old values were read by the
    # predictor before the solve and are not needed again): the same solve, no copy of n × 27 values.
    if sens_out.shape[0] > 0:
        u = _condense(n, net, x, fpar, ws, sens_out[:n])
        _dsigma_dF(net, x, fpar, J, u, ws, sigma, dsig)
    else:
        u = _condense(n, net, x, fpar, ws, ws.rhs[:n])
        _dsigma_dF(net, x, fpar, J, u, ws, sigma, dsig)
    return nneg, minpiv / s if s > 0 else minpiv, J


@numba.njit(cache=True)
def _escape(n, net, x, F, fpar, budget, ws):
    """From a saddle (negative pivot in the factor now in ``ws.Lx``/``ws.D``), move along the
    negative-curvature direction of the most negative pivot while the energy falls,
    then re-solve. Returns True if a new equilibrium was reached (``x`` updated)."""
    D = ws.D
    xt = ws.xt
    xb = ws.xb
    jm = 0
    am = 0
    dm = np.inf
    for j in range(n):
        for a in range(3):
            if D[j, a] < dm:
                dm = D[j, a]
                jm = j
                am = a
    v = ws.dx[:n]
    ldl_backsolve_unit(n, net.colptr, net.rowidx, ws.Lx, jm, am, v)
    vm = 0.0
    for i in range(n):
        for c in range(3):
            if abs(v[i, c, 0]) > vm:
                vm = abs(v[i, c, 0])
    if not (vm > 0.0 and math.isfinite(vm)):
        return False
    for i in range(n):
        for c in range(3):
            xt[i, c] = x[i, c]  # keep the saddle to fall back on
            v[i, c, 0] *= 1e-3 / vm  # first trial moves a crosslink by 1e-3
    _set_boundary(net.X_bnd, F, xb)
    vv = v[:, :, 0]
    best = 0.0
    best_a = 0.0
    for sign in (1.0, -1.0):
        a = sign
        for _ in range(12):
            dW, _, _ = _line_energy(net, x[:n], vv, a, xb, fpar)
            if dW < best:
                best = dW
                best_a = a
                a *= 2.0
            else:
                break
    if best_a == 0.0:
        return False
    for i in range(n):
        for c in range(3):
            x[i, c] += best_a * vv[i, c]
    code = _newton(n, net, x[:n], fpar, budget, ws)
    if code != _CONVERGED:
        for i in range(n):
            for c in range(3):
                x[i, c] = xt[i, c]
        return False
    return True


@numba.njit(cache=True)
def solve_one(n, net, x, Fstate, sens, has_sens, F1, fpar, ipar, want_tangent, want_energy, ws, sigma, dsig,
              info):
    """Solve one RVE from its state (x (n, 3) at Fstate (3, 3)) to F1; update the state on success.

    ``net`` a :data:`Network`, ``ws`` a :data:`Workspace` (``ws.cnt`` ← this solve's counters, C_*
    slots); ``sens`` (n, 3, 9) ∂x/∂F of the state (read if ``has_sens``, written with the tangent)
    or (0, 3, 9); ``sigma`` (3, 3) and ``dsig`` (3, 3, 3, 3) dimensionless; ``info`` (N_INFO,)
    float64 ← relative residual, n_negative_pivots, min_pivot (relative), status, stored energy W
    (INFO_* slots; W only with ``want_tangent`` and ``want_energy``, else NaN: a fiber loop with 4-8
    ``expm1`` per fiber that the FE² material never reads). Returns the status.
    """
    cnt = ws.cnt
    out = ws.out
    x0 = ws.x0
    for k in range(cnt.shape[0]):
        cnt[k] = 0
    for i in range(n):
        for c in range(3):
            x0[i, c] = x[i, c]
    F0 = ws.mat3[W_FBASE]
    for a in range(3):
        for b in range(3):
            F0[a, b] = Fstate[a, b]
    budget = ipar[I_BUDGET]
    use_pred = ipar[I_PREDICT] != 0 and has_sens
    status = _attempt(n, net, x, F1, 1, budget, use_pred, sens, fpar, ws)
    # At an unchanged F (F1 == Fstate bit for bit: the rescue's saddle-escape re-solves) every
    # sub-step F0 + t (F1 - F0) is F0 itself, so a sub-step attempt starts from the same x0, affine
    # guess and predictor as the first attempt, and with the same budget repeats it operation for
    # operation to the same failure at its first sub-step; only a larger last-resort budget can
    # change the outcome. Skipping those repeats changes no result, only the work counters.
    same_F = True
    for a in range(3):
        for b in range(3):
            if F1[a, b] != F0[a, b]:
                same_F = False
    if status == FAILED and not same_F:
        for nsub in (ipar[I_SUB1], ipar[I_SUB2]):
            cnt[C_SUB] = nsub
            status = _attempt(n, net, x, F1, nsub, budget, use_pred, sens, fpar, ws)
            if status != FAILED:
                break
    if status == FAILED and (not same_F or ipar[I_RESCUE] > budget):
        cnt[C_SUB] = ipar[I_SUB2]
        status = _attempt(n, net, x, F1, ipar[I_SUB2], ipar[I_RESCUE], use_pred, sens, fpar, ws)
    # Residual relative to the largest fiber force (floored at atol/rtol for force-free states).
    fm = max(out[O_FMAX], fpar[P_ATOL] / fpar[P_RTOL])
    info[INFO_RESIDUAL] = out[O_RNORM] / fm
    if status == FAILED:
        for i in range(n):
            for c in range(3):
                x[i, c] = x0[i, c]
        sigma[:, :] = np.nan
        dsig[:, :, :, :] = np.nan
        info[INFO_NNEG] = -1.0
        info[INFO_MINPIV] = np.nan
        info[INFO_STATUS] = FAILED
        info[INFO_ENERGY] = np.nan
        return FAILED
    nneg, minpiv, J = _tangent(n, net, x, F1, fpar, want_tangent, ws, sens, sigma, dsig)
    if want_tangent:
        cnt[C_FACT] += 1
    for _ in range(ipar[I_ESCAPES]):
        if nneg == 0:
            break
        if not _escape(n, net, x, F1, fpar, budget, ws):
            break
        cnt[C_ESC] += 1
        info[INFO_RESIDUAL] = out[O_RNORM] / max(out[O_FMAX], fpar[P_ATOL] / fpar[P_RTOL])
        nneg, minpiv, J = _tangent(n, net, x, F1, fpar, want_tangent, ws, sens, sigma, dsig)
        cnt[C_FACT] += 1
    for a in range(3):
        for b in range(3):
            Fstate[a, b] = F1[a, b]
    info[INFO_NNEG] = nneg
    info[INFO_MINPIV] = minpiv
    info[INFO_STATUS] = status
    if want_tangent and want_energy:
        W = _energy(net.fib_end, net.L0, x, ws.xb, fpar[P_B])
        if _bending_on(net, fpar):
            W += bending_energy(net.pair_end, net.pair_c0, net.pair_kref, fpar[P_KB], x, ws.xb)
        info[INFO_ENERGY] = W
    else:
        info[INFO_ENERGY] = np.nan
    return status
