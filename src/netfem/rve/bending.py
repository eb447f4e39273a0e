"""Angular springs at the interior crosslinks (fiber bending), an option beside the paper's pin-jointed truss.

Model (docs/science.md, "Fiber bending at the crosslinks"). Every pair of fibers meeting at an interior
crosslink c, with outer ends a and b, carries an angular spring. With d_a = x_a - x_c, d_b = x_b - x_c,
t = d / |d|, cos θ = t_a · t_b and cos θ0 its value in the reference network, its energy is

    W_p = k_p g(cos θ),   g(c) = 2 (c - c0)² / (4 - (c + c0)²)                       (units of A × RVE edge)

g has the same second-order expansion as the spring ½ (c - c0)² / sin² θ0: W_p = ½ k_p (θ - θ0)² + O(δθ³)
for every θ0 in (0, π), so k_p is the small-angle stiffness (energy per rad²). Unlike ½ (c - c0)² / sin² θ0,
g is bounded (g ≤ 2 (1 + |c0|) / (3 - |c0|) ≤ 2 on [-1, 1]) and its curvature in θ stays within ±2 (times
k_p) at every angle, also when θ0 → π or 0: a pair of (nearly) collinear fibers, θ0 = π, has
W_p = 2 k_p (1 + cos θ) / (3 - cos θ), a smooth energy of stiffness k_p / 2 about the straight line,
instead of a spring whose stiffness away from θ0 grows like 1 / sin² θ0. The denominator vanishes only at
c = c0 = ±1; c0 is kept within 1 - 1e-12 of ±1 (``C0_LIMIT``).

Stiffness: k_p = EI / ℓ_p per pair, ℓ_p = (L0_a + L0_b) / 2 the mean rest length of its two segments
(the Voronoi length of a discrete elastic rod: energy ½ EI κ² ℓ_p with curvature κ = δθ / ℓ_p), EI of a
solid circular fibril whose axial stiffness is the small-strain slope of Eq. (3): E π r_f² = A, so
EI = A r_f² / 4. In kernel units (force A, length the physical RVE edge L = sqrt(ℓ_tot π r_f² / φ),
``netfem.rve.params``):

    k_p / (A L) = (r_f / L)² / (4 ℓ_p) = φ / (4 π ℓ_tot ℓ_p)          (ℓ_p, ℓ_tot dimensionless)

independent of r_f at fixed φ, times ``RVEParams.bending_scale`` (0: the paper's truss). The kernels
read k_p as ``pair_kref`` (= 1 / (4 π ℓ_tot ℓ_p), prepared once per network) times the bending factor
bending_scale · φ (parameter slot P_KB).

Pairs with a boundary end: a fiber of an interior crosslink may end on the boundary, which moves with F
(x_b = F X_b). Its pairs are kept (the crosslink still resists the change of angle); their energy depends
on F through x_b, and the force on the boundary end is part of the boundary reaction r_b, so the stress of
Eq. (1), σ = (1/J) Σ_b x_b ⊗ r_b, includes bending. Boundary crosslinks themselves carry no spring (each
is the crossing of one fiber with the RVE surface). Two fibers joining the same two crosslinks form no pair.

Encoding of a pair (``pair_end`` (n_pairs, 3)): ends (a, c, b) as the fibers' (``netfem.rve.prepare``),
c >= 0 always. ``pair_blk`` (n_pairs, 6): storage index in L's block pattern of the blocks (a,a), (b,b),
(c,c), (a,b), (a,c), (b,c) (columns PB_*); -1 where an end is on the boundary; a block (p, q) (rows of p)
is added as is at index q >= 0, or transposed at index -2 - q when the pattern holds it as (q, p).
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: |cos θ0| is kept at most this far below 1 (exactly collinear reference pairs).
C0_LIMIT = 1.0 - 1e-12

# Columns of ``pair_blk``.
PB_AA, PB_BB, PB_CC, PB_AB, PB_AC, PB_BC, PB_N = range(7)


@numba.njit(cache=True, inline="always")
def angle_energy(c, c0):
    """(g, g', g'') of g(c) = 2 (c - c0)² / (4 - (c + c0)²), derivatives in c."""
    e = c - c0
    s = c + c0
    m = 4.0 - s * s
    im = 1.0 / m
    g = 2.0 * e * e * im
    g1 = 4.0 * e * im + 4.0 * e * e * s * im * im
    g2 = 4.0 * im + (16.0 * e * s + 4.0 * e * e) * im * im + 16.0 * e * e * s * s * im * im * im
    return g, g1, g2


@numba.njit(cache=True)
def _pos(e, x, xb, out):
    if e >= 0:
        out[0] = x[e, 0]
        out[1] = x[e, 1]
        out[2] = x[e, 2]
    else:
        out[0] = xb[-1 - e, 0]
        out[1] = xb[-1 - e, 1]
        out[2] = xb[-1 - e, 2]


@numba.njit(cache=True, inline="always")
def pair_energy_slope(pair_end, pair_c0, k, p, x, xb, dx):
    """(W_p, dW_p/dα) of pair p at stiffness ``k`` at positions ``x`` for the interior motion ``dx``
    (n, 3), or an empty motion (dx.shape[0] == 0: slope 0). W_p = -1.0 if a segment has zero length."""
    ea = pair_end[p, 0]
    ec = pair_end[p, 1]
    eb = pair_end[p, 2]
    if ea >= 0:
        da0, da1, da2 = x[ea, 0] - x[ec, 0], x[ea, 1] - x[ec, 1], x[ea, 2] - x[ec, 2]
    else:
        da0, da1, da2 = xb[-1 - ea, 0] - x[ec, 0], xb[-1 - ea, 1] - x[ec, 1], xb[-1 - ea, 2] - x[ec, 2]
    if eb >= 0:
        db0, db1, db2 = x[eb, 0] - x[ec, 0], x[eb, 1] - x[ec, 1], x[eb, 2] - x[ec, 2]
    else:
        db0, db1, db2 = xb[-1 - eb, 0] - x[ec, 0], xb[-1 - eb, 1] - x[ec, 1], xb[-1 - eb, 2] - x[ec, 2]
    la = math.sqrt(da0 * da0 + da1 * da1 + da2 * da2)
    lb = math.sqrt(db0 * db0 + db1 * db1 + db2 * db2)
    if la == 0.0 or lb == 0.0:
        return -1.0, 0.0
    iab = 1.0 / (la * lb)
    c = (da0 * db0 + da1 * db1 + da2 * db2) * iab
    g, g1, _ = angle_energy(c, pair_c0[p])
    if dx.shape[0] == 0:
        return k * g, 0.0
    # dc = (d_b·δa + d_a·δb) / (l_a l_b) - c (d_a·δa / l_a² + d_b·δb / l_b²), δ = motion relative to c
    va0 = (dx[ea, 0] if ea >= 0 else 0.0) - dx[ec, 0]
    va1 = (dx[ea, 1] if ea >= 0 else 0.0) - dx[ec, 1]
    va2 = (dx[ea, 2] if ea >= 0 else 0.0) - dx[ec, 2]
    vb0 = (dx[eb, 0] if eb >= 0 else 0.0) - dx[ec, 0]
    vb1 = (dx[eb, 1] if eb >= 0 else 0.0) - dx[ec, 1]
    vb2 = (dx[eb, 2] if eb >= 0 else 0.0) - dx[ec, 2]
    dc = ((db0 * va0 + db1 * va1 + db2 * va2) + (da0 * vb0 + da1 * vb1 + da2 * vb2)) * iab \
        - c * ((da0 * va0 + da1 * va1 + da2 * va2) / (la * la) + (db0 * vb0 + db1 * vb1 + db2 * vb2) / (lb * lb))
    return k * g, k * g1 * dc


@numba.njit(cache=True, inline="always")
def pair_terms(pair_end, pair_c0, k, p, x, xb, w, Ga, Gb, Haa, Hab, Hbb, want_H):
    """Pair p at stiffness ``k``: energy, gradients Ga = ∂W_p/∂d_a, Gb = ∂W_p/∂d_b (3,) and, if
    ``want_H``, the (d_a, d_b) Hessian blocks Haa, Hab (rows d_a), Hbb (3, 3). ``w`` (≥ 12,) scratch.
    Returns W_p, or -1.0 if a segment has zero length."""
    ea = pair_end[p, 0]
    ec = pair_end[p, 1]
    eb = pair_end[p, 2]
    if ea >= 0:
        da0, da1, da2 = x[ea, 0] - x[ec, 0], x[ea, 1] - x[ec, 1], x[ea, 2] - x[ec, 2]
    else:
        da0, da1, da2 = xb[-1 - ea, 0] - x[ec, 0], xb[-1 - ea, 1] - x[ec, 1], xb[-1 - ea, 2] - x[ec, 2]
    if eb >= 0:
        db0, db1, db2 = x[eb, 0] - x[ec, 0], x[eb, 1] - x[ec, 1], x[eb, 2] - x[ec, 2]
    else:
        db0, db1, db2 = xb[-1 - eb, 0] - x[ec, 0], xb[-1 - eb, 1] - x[ec, 1], xb[-1 - eb, 2] - x[ec, 2]
    la = math.sqrt(da0 * da0 + da1 * da1 + da2 * da2)
    lb = math.sqrt(db0 * db0 + db1 * db1 + db2 * db2)
    if la == 0.0 or lb == 0.0:
        return -1.0
    ila = 1.0 / la
    ilb = 1.0 / lb
    ta0, ta1, ta2 = da0 * ila, da1 * ila, da2 * ila
    tb0, tb1, tb2 = db0 * ilb, db1 * ilb, db2 * ilb
    c = ta0 * tb0 + ta1 * tb1 + ta2 * tb2
    g, g1, g2 = angle_energy(c, pair_c0[p])
    # ∂c/∂d_a = u_a / l_a, u_a = t_b - c t_a; ∂c/∂d_b = u_b / l_b, u_b = t_a - c t_b.
    w[0], w[1], w[2] = ta0, ta1, ta2
    w[3], w[4], w[5] = tb0, tb1, tb2
    w[6], w[7], w[8] = tb0 - c * ta0, tb1 - c * ta1, tb2 - c * ta2
    w[9], w[10], w[11] = ta0 - c * tb0, ta1 - c * tb1, ta2 - c * tb2
    fa = k * g1 * ila
    fb = k * g1 * ilb
    for i in range(3):
        Ga[i] = fa * w[6 + i]
        Gb[i] = fb * w[9 + i]
    if want_H:
        # ∂²c/∂d_a² = -(t_a u_aᵀ + u_a t_aᵀ + c (I - t_a t_aᵀ)) / l_a²
        # ∂²c/∂d_a∂d_b = (I - t_a t_aᵀ - t_b t_bᵀ + c t_a t_bᵀ) / (l_a l_b)
        # H = k (g'' ∇c ∇cᵀ + g' ∇²c)
        iaa = k * ila * ila
        ibb = k * ilb * ilb
        iab = k * ila * ilb
        for i in range(3):
            tai = w[i]
            tbi = w[3 + i]
            uai = w[6 + i]
            ubi = w[9 + i]
            for j in range(3):
                taj = w[j]
                tbj = w[3 + j]
                uaj = w[6 + j]
                ubj = w[9 + j]
                dij = 1.0 if i == j else 0.0
                Haa[i, j] = iaa * (g2 * uai * uaj - g1 * (tai * uaj + uai * taj + c * (dij - tai * taj)))
                Hbb[i, j] = ibb * (g2 * ubi * ubj - g1 * (tbi * ubj + ubi * tbj + c * (dij - tbi * tbj)))
                Hab[i, j] = iab * (g2 * uai * ubj + g1 * (dij - tai * taj - tbi * tbj + c * tai * tbj))
    return k * g


@numba.njit(cache=True)
def assemble_bending(pair_end, pair_c0, pair_kref, pair_blk, kb, x, xb, g, rb, Kx, want_K):
    """Add the angular springs (k_p = kb · pair_kref[p]) to the residual ``g`` (n_int, 3), the boundary
    reactions ``rb`` (n_bnd, 3) and, if ``want_K``, the interior stiffness ``Kx`` (nblk, 3, 3) assembled
    by ``netfem.rve.assembly.assemble``. Returns False if a segment has zero length."""
    w = np.empty(12)
    Ga = np.empty(3)
    Gb = np.empty(3)
    Haa = np.empty((3, 3))
    Hab = np.empty((3, 3))
    Hbb = np.empty((3, 3))
    for p in range(pair_end.shape[0]):
        W = pair_terms(pair_end, pair_c0, kb * pair_kref[p], p, x, xb, w, Ga, Gb, Haa, Hab, Hbb, want_K)
        if W < 0.0:
            return False
        ea = pair_end[p, 0]
        ec = pair_end[p, 1]
        eb = pair_end[p, 2]
        for i in range(3):
            if ea >= 0:
                g[ea, i] += Ga[i]
            else:
                rb[-1 - ea, i] += Ga[i]
            if eb >= 0:
                g[eb, i] += Gb[i]
            else:
                rb[-1 - eb, i] += Gb[i]
            g[ec, i] -= Ga[i] + Gb[i]
        if want_K:
            # Node blocks: K_aa = Haa, K_bb = Hbb, K_ab = Hab, K_ac = -(Haa + Hab), K_bc = -(Habᵀ + Hbb),
            # K_cc = Haa + Hab + Habᵀ + Hbb; a block held transposed in L's pattern (index -2 - q) gets Kᵀ.
            qaa = pair_blk[p, PB_AA]
            qbb = pair_blk[p, PB_BB]
            qcc = pair_blk[p, PB_CC]
            qab = pair_blk[p, PB_AB]
            qac = pair_blk[p, PB_AC]
            qbc = pair_blk[p, PB_BC]
            for i in range(3):
                for j in range(3):
                    haa = Haa[i, j]
                    hbb = Hbb[i, j]
                    hab = Hab[i, j]
                    hba = Hab[j, i]
                    if qaa >= 0:
                        Kx[qaa, i, j] += haa
                    if qbb >= 0:
                        Kx[qbb, i, j] += hbb
                    Kx[qcc, i, j] += haa + hab + hba + hbb
                    if qab >= 0:
                        Kx[qab, i, j] += hab
                    elif qab <= -2:
                        Kx[-2 - qab, j, i] += hab
                    if qac >= 0:
                        Kx[qac, i, j] -= haa + hab
                    elif qac <= -2:
                        Kx[-2 - qac, j, i] -= haa + hab
                    if qbc >= 0:
                        Kx[qbc, i, j] -= hba + hbb
                    elif qbc <= -2:
                        Kx[-2 - qbc, j, i] -= hba + hbb
    return True


@numba.njit(cache=True)
def bending_energy(pair_end, pair_c0, pair_kref, kb, x, xb):
    """Σ_p W_p (units of A × RVE edge)."""
    none = np.empty((0, 3))
    W = 0.0
    for p in range(pair_end.shape[0]):
        W += pair_energy_slope(pair_end, pair_c0, kb * pair_kref[p], p, x, xb, none)[0]
    return W


@numba.njit(cache=True)
def bending_line_energy(pair_end, pair_c0, pair_kref, kb, x, dx, alpha, xb):
    """The springs' part of ``netfem.rve.assembly.line_energy`` along x + α dx (boundary fixed):
    (ΔW, dW/dα at α, Σ_p (|W_p(α)| + |W_p(0)|)), the last a bound of ΔW's round-off."""
    n = x.shape[0]
    x1 = np.empty((n, 3))
    for i in range(n):
        for c in range(3):
            x1[i, c] = x[i, c] + alpha * dx[i, c]
    none = np.empty((0, 3))
    dW = 0.0
    slope = 0.0
    absW = 0.0
    for p in range(pair_end.shape[0]):
        ea = pair_end[p, 0]
        ec = pair_end[p, 1]
        eb = pair_end[p, 2]
        moved = False
        for c in range(3):
            if dx[ec, c] != 0.0 or (ea >= 0 and dx[ea, c] != 0.0) or (eb >= 0 and dx[eb, c] != 0.0):
                moved = True
        if not moved:
            continue
        k = kb * pair_kref[p]
        W0 = pair_energy_slope(pair_end, pair_c0, k, p, x, xb, none)[0]
        W1, s1 = pair_energy_slope(pair_end, pair_c0, k, p, x1, xb, dx)
        dW += W1 - W0
        absW += abs(W1) + abs(W0)
        slope += s1
    return dW, slope, absW


@numba.njit(cache=True)
def bending_condense_rhs(pair_end, pair_c0, pair_kref, kb, X_bnd, x, xb, r):
    """r (n, 3, 9) -= Σ_q K_pq u_q over the springs' boundary ends q, for the 9 unit perturbations
    u_q = e_k X_q,l (column 3k + l): the springs' part of the condensation's right-hand sides -K_ib u_b."""
    w = np.empty(12)
    Ga = np.empty(3)
    Gb = np.empty(3)
    Haa = np.empty((3, 3))
    Hab = np.empty((3, 3))
    Hbb = np.empty((3, 3))
    for p in range(pair_end.shape[0]):
        ea = pair_end[p, 0]
        ec = pair_end[p, 1]
        eb = pair_end[p, 2]
        if ea >= 0 and eb >= 0:
            continue
        pair_terms(pair_end, pair_c0, kb * pair_kref[p], p, x, xb, w, Ga, Gb, Haa, Hab, Hbb, True)
        for kk in range(3):
            for ll in range(3):
                col = 3 * kk + ll
                Xa = X_bnd[-1 - ea, ll] if ea < 0 else 0.0
                Xb = X_bnd[-1 - eb, ll] if eb < 0 else 0.0
                for i in range(3):
                    # δG_a = Haa du_a + Hab du_b, δG_b = Habᵀ du_a + Hbb du_b, du = e_kk X_l on boundary ends
                    dGa = Haa[i, kk] * Xa + Hab[i, kk] * Xb
                    dGb = Hab[kk, i] * Xa + Hbb[i, kk] * Xb
                    if ea >= 0:
                        r[ea, i, col] -= dGa
                    if eb >= 0:
                        r[eb, i, col] -= dGb
                    r[ec, i, col] += dGa + dGb


@numba.njit(cache=True)
def bending_dS_dF(pair_end, pair_c0, pair_kref, kb, X_bnd, x, xb, u, dS):
    """dS (3, 3, 3, 3) += Σ_(boundary ends n) x_n,i ∂G_n,j/∂F_kl, the springs' part of Σ_b x_b ⊗ ∂r_b/∂F,
    with u (n, 3, 9) = ∂x_i/∂F_kl of the interior crosslinks and ∂x_b/∂F_kl = e_k X_b,l."""
    w = np.empty(12)
    Ga = np.empty(3)
    Gb = np.empty(3)
    Haa = np.empty((3, 3))
    Hab = np.empty((3, 3))
    Hbb = np.empty((3, 3))
    va = np.empty(3)
    vb = np.empty(3)
    xa = np.empty(3)
    xbb = np.empty(3)
    for p in range(pair_end.shape[0]):
        ea = pair_end[p, 0]
        ec = pair_end[p, 1]
        eb = pair_end[p, 2]
        if ea >= 0 and eb >= 0:
            continue
        pair_terms(pair_end, pair_c0, kb * pair_kref[p], p, x, xb, w, Ga, Gb, Haa, Hab, Hbb, True)
        _pos(ea, x, xb, xa)
        _pos(eb, x, xb, xbb)
        for kk in range(3):
            for ll in range(3):
                col = 3 * kk + ll
                for i in range(3):
                    # du_a = u_a - u_c, du_b = u_b - u_c
                    uc = u[ec, i, col]
                    if ea >= 0:
                        va[i] = u[ea, i, col] - uc
                    else:
                        va[i] = (X_bnd[-1 - ea, ll] if i == kk else 0.0) - uc
                    if eb >= 0:
                        vb[i] = u[eb, i, col] - uc
                    else:
                        vb[i] = (X_bnd[-1 - eb, ll] if i == kk else 0.0) - uc
                for j in range(3):
                    dGa = 0.0
                    dGb = 0.0
                    for m in range(3):
                        dGa += Haa[j, m] * va[m] + Hab[j, m] * vb[m]
                        dGb += Hab[m, j] * va[m] + Hbb[j, m] * vb[m]
                    for i in range(3):
                        if ea < 0:
                            dS[i, j, kk, ll] += xa[i] * dGa
                        if eb < 0:
                            dS[i, j, kk, ll] += xbb[i] * dGb


@numba.njit(cache=True)
def bending_stress_sum(pair_end, pair_c0, pair_kref, kb, x, xb):
    """Σ_p (d_a ⊗ ∂W_p/∂d_a + d_b ⊗ ∂W_p/∂d_b) (3, 3): the springs' part of the element-sum form of
    J σ (``netfem.rve.assembly.fiber_stress_sum`` adds the fibers'); with it, equal to Σ_b x_b ⊗ r_b of
    Eq. (1) at equilibrium."""
    w = np.empty(12)
    Ga = np.empty(3)
    Gb = np.empty(3)
    H = np.empty((3, 3))
    xa = np.empty(3)
    xbb = np.empty(3)
    S = np.zeros((3, 3))
    for p in range(pair_end.shape[0]):
        pair_terms(pair_end, pair_c0, kb * pair_kref[p], p, x, xb, w, Ga, Gb, H, H, H, False)
        ec = pair_end[p, 1]
        _pos(pair_end[p, 0], x, xb, xa)
        _pos(pair_end[p, 2], x, xb, xbb)
        for i in range(3):
            for j in range(3):
                S[i, j] += (xa[i] - x[ec, i]) * Ga[j] + (xbb[i] - x[ec, i]) * Gb[j]
    return S
