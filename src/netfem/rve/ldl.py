"""Numeric sparse block LDLᵀ factorization and solves, compiled (3×3 blocks).

The interior stiffness is stored as the lower block triangle of L's pattern
(``netfem.rve.ordering.BlockPattern``): ``Lx[q]`` is the 3×3 block at block row
``rowidx[q]`` of block column j, ``colptr[j] <= q < colptr[j+1]``, the diagonal
block first. The factorization runs in place (left-looking, one block column
at a time): on return the diagonal blocks hold the unit lower triangular 3×3
factors, the other blocks the blocks of L, and ``D`` the scalar pivots, so that
K = L D Lᵀ with L unit lower triangular (no pivoting).

Pivots tell the inertia (Sylvester): the number of negative pivots is the
number of negative eigenvalues. The Newton solver uses an early exit at the
first non-positive pivot to test positive definiteness cheaply.

3×3 blocks give 27 multiply-adds per index lookup, which is what makes this
faster than a scalar sparse LDLᵀ (indexing-bound; docs/facts.md, "Recorded, not re-measured here").
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def ldl_factor(n, colptr, rowidx, rowptr, rowk, rowq, Lx, D, pos, stop_at_nonpositive):
    """Factor the matrix held in ``Lx`` in place.

    Parameters
    ----------
    n : int
        Number of block columns (interior crosslinks).
    colptr, rowidx, rowptr, rowk, rowq : int64 arrays
        Block pattern of L (see ``BlockPattern``).
    Lx : (nblk, 3, 3) float64
        In: lower block triangle of the symmetric matrix (diagonal blocks full
        or lower). Out: the factor.
    D : (n, 3) float64
        Out: pivots.
    pos : (n,) int64
        Workspace.
    stop_at_nonpositive : bool
        Return at the first pivot ≤ 0 (then ``Lx`` and ``D`` are incomplete).

    Returns
    -------
    n_nonpositive : int
        Number of pivots ≤ 0 (1 if stopped early at one).
    min_pivot : float
        Smallest pivot met.
    """
    n_bad = 0
    min_piv = np.inf
    for j in range(n):
        c0 = colptr[j]
        c1 = colptr[j + 1]
        for q in range(c0, c1):
            pos[rowidx[q]] = q
        # Left-looking update: column j -= sum_k L[:, k] D_k L[j, k]^T.
        for r in range(rowptr[j], rowptr[j + 1]):
            k = rowk[r]
            qjk = rowq[r]
            d0 = D[k, 0]
            d1 = D[k, 1]
            d2 = D[k, 2]
            # M = D_k L_jk^T
            m00 = d0 * Lx[qjk, 0, 0]
            m01 = d0 * Lx[qjk, 1, 0]
            m02 = d0 * Lx[qjk, 2, 0]
            m10 = d1 * Lx[qjk, 0, 1]
            m11 = d1 * Lx[qjk, 1, 1]
            m12 = d1 * Lx[qjk, 2, 1]
            m20 = d2 * Lx[qjk, 0, 2]
            m21 = d2 * Lx[qjk, 1, 2]
            m22 = d2 * Lx[qjk, 2, 2]
            for q in range(qjk, colptr[k + 1]):
                t = pos[rowidx[q]]
                for a in range(3):
                    la0 = Lx[q, a, 0]
                    la1 = Lx[q, a, 1]
                    la2 = Lx[q, a, 2]
                    Lx[t, a, 0] -= la0 * m00 + la1 * m10 + la2 * m20
                    Lx[t, a, 1] -= la0 * m01 + la1 * m11 + la2 * m21
                    Lx[t, a, 2] -= la0 * m02 + la1 * m12 + la2 * m22
        # Diagonal block: scalar LDL^T of the 3x3 (lower part used).
        w00 = Lx[c0, 0, 0]
        w10 = Lx[c0, 1, 0]
        w20 = Lx[c0, 2, 0]
        w11 = Lx[c0, 1, 1]
        w21 = Lx[c0, 2, 1]
        w22 = Lx[c0, 2, 2]
        p0 = w00
        if p0 < min_piv:
            min_piv = p0
        if p0 <= 0.0:
            n_bad += 1
            if stop_at_nonpositive:
                return n_bad, min_piv
            if p0 == 0.0:
                p0 = -1e-300
        l10 = w10 / p0
        l20 = w20 / p0
        p1 = w11 - l10 * l10 * p0
        if p1 < min_piv:
            min_piv = p1
        if p1 <= 0.0:
            n_bad += 1
            if stop_at_nonpositive:
                return n_bad, min_piv
            if p1 == 0.0:
                p1 = -1e-300
        l21 = (w21 - l20 * l10 * p0) / p1
        p2 = w22 - l20 * l20 * p0 - l21 * l21 * p1
        if p2 < min_piv:
            min_piv = p2
        if p2 <= 0.0:
            n_bad += 1
            if stop_at_nonpositive:
                return n_bad, min_piv
            if p2 == 0.0:
                p2 = -1e-300
        D[j, 0] = p0
        D[j, 1] = p1
        D[j, 2] = p2
        Lx[c0, 0, 0] = 1.0
        Lx[c0, 0, 1] = 0.0
        Lx[c0, 0, 2] = 0.0
        Lx[c0, 1, 0] = l10
        Lx[c0, 1, 1] = 1.0
        Lx[c0, 1, 2] = 0.0
        Lx[c0, 2, 0] = l20
        Lx[c0, 2, 1] = l21
        Lx[c0, 2, 2] = 1.0
        # Off-diagonal blocks: L_ij = W_ij L_jj^{-T} D_j^{-1}.
        i0 = 1.0 / p0
        i1 = 1.0 / p1
        i2 = 1.0 / p2
        for q in range(c0 + 1, c1):
            for a in range(3):
                x0 = Lx[q, a, 0]
                x1 = Lx[q, a, 1] - l10 * x0
                x2 = Lx[q, a, 2] - l20 * x0 - l21 * x1
                Lx[q, a, 0] = x0 * i0
                Lx[q, a, 1] = x1 * i1
                Lx[q, a, 2] = x2 * i2
    return n_bad, min_piv


@numba.njit(cache=True)
def ldl_solve(n, colptr, rowidx, Lx, D, b):
    """Solve L D Lᵀ x = b in place; ``b`` is (n, 3, nrhs) (or more rows; first n used)."""
    nr = b.shape[2]
    if nr == 1:
        _ldl_solve_one(n, colptr, rowidx, Lx, D, b)
        return
    # Forward: L y = b.
    for j in range(n):
        c0 = colptr[j]
        l10 = Lx[c0, 1, 0]
        l20 = Lx[c0, 2, 0]
        l21 = Lx[c0, 2, 1]
        for c in range(nr):
            b[j, 1, c] -= l10 * b[j, 0, c]
            b[j, 2, c] -= l20 * b[j, 0, c] + l21 * b[j, 1, c]
        for q in range(c0 + 1, colptr[j + 1]):
            i = rowidx[q]
            for a in range(3):
                la0 = Lx[q, a, 0]
                la1 = Lx[q, a, 1]
                la2 = Lx[q, a, 2]
                for c in range(nr):
                    b[i, a, c] -= la0 * b[j, 0, c] + la1 * b[j, 1, c] + la2 * b[j, 2, c]
    # Diagonal.
    for j in range(n):
        for a in range(3):
            inv = 1.0 / D[j, a]
            for c in range(nr):
                b[j, a, c] *= inv
    # Backward: L^T x = y.
    for j in range(n - 1, -1, -1):
        c0 = colptr[j]
        for q in range(c0 + 1, colptr[j + 1]):
            i = rowidx[q]
            for c in range(nr):
                x0 = b[i, 0, c]
                x1 = b[i, 1, c]
                x2 = b[i, 2, c]
                for a in range(3):
                    b[j, a, c] -= Lx[q, 0, a] * x0 + Lx[q, 1, a] * x1 + Lx[q, 2, a] * x2
        l10 = Lx[c0, 1, 0]
        l20 = Lx[c0, 2, 0]
        l21 = Lx[c0, 2, 1]
        for c in range(nr):
            b[j, 1, c] -= l21 * b[j, 2, c]
            b[j, 0, c] -= l10 * b[j, 1, c] + l20 * b[j, 2, c]


@numba.njit(cache=True)
def _ldl_solve_one(n, colptr, rowidx, Lx, D, b):
    """``ldl_solve`` for one right-hand side (the Newton step, every RVE iteration): the same
    operations in the same order — so bit for bit the same result — without the inner loop over
    right-hand sides and with the column's three values kept in registers (~2x faster)."""
    for j in range(n):
        c0 = colptr[j]
        y0 = b[j, 0, 0]
        y1 = b[j, 1, 0] - Lx[c0, 1, 0] * y0
        y2 = b[j, 2, 0] - (Lx[c0, 2, 0] * y0 + Lx[c0, 2, 1] * y1)
        b[j, 1, 0] = y1
        b[j, 2, 0] = y2
        for q in range(c0 + 1, colptr[j + 1]):
            i = rowidx[q]
            b[i, 0, 0] -= Lx[q, 0, 0] * y0 + Lx[q, 0, 1] * y1 + Lx[q, 0, 2] * y2
            b[i, 1, 0] -= Lx[q, 1, 0] * y0 + Lx[q, 1, 1] * y1 + Lx[q, 1, 2] * y2
            b[i, 2, 0] -= Lx[q, 2, 0] * y0 + Lx[q, 2, 1] * y1 + Lx[q, 2, 2] * y2
    for j in range(n):
        for a in range(3):
            b[j, a, 0] *= 1.0 / D[j, a]
    for j in range(n - 1, -1, -1):
        c0 = colptr[j]
        z0 = b[j, 0, 0]
        z1 = b[j, 1, 0]
        z2 = b[j, 2, 0]
        for q in range(c0 + 1, colptr[j + 1]):
            i = rowidx[q]
            x0 = b[i, 0, 0]
            x1 = b[i, 1, 0]
            x2 = b[i, 2, 0]
            z0 -= Lx[q, 0, 0] * x0 + Lx[q, 1, 0] * x1 + Lx[q, 2, 0] * x2
            z1 -= Lx[q, 0, 1] * x0 + Lx[q, 1, 1] * x1 + Lx[q, 2, 1] * x2
            z2 -= Lx[q, 0, 2] * x0 + Lx[q, 1, 2] * x1 + Lx[q, 2, 2] * x2
        z1 -= Lx[c0, 2, 1] * z2
        z0 -= Lx[c0, 1, 0] * z1 + Lx[c0, 2, 0] * z2
        b[j, 0, 0] = z0
        b[j, 1, 0] = z1
        b[j, 2, 0] = z2


@numba.njit(cache=True)
def ldl_backsolve_unit(n, colptr, rowidx, Lx, j, a, v):
    """v = L^{-T} e_(j,a): vᵀ K v equals the pivot D[j, a] (a negative-curvature
    direction when that pivot is negative). ``v`` is (n, 3, 1)."""
    for i in range(n):
        for c in range(3):
            v[i, c, 0] = 0.0
    v[j, a, 0] = 1.0
    for jj in range(j, -1, -1):
        c0 = colptr[jj]
        for q in range(c0 + 1, colptr[jj + 1]):
            i = rowidx[q]
            x0 = v[i, 0, 0]
            x1 = v[i, 1, 0]
            x2 = v[i, 2, 0]
            for c in range(3):
                v[jj, c, 0] -= Lx[q, 0, c] * x0 + Lx[q, 1, c] * x1 + Lx[q, 2, c] * x2
        l10 = Lx[c0, 1, 0]
        l20 = Lx[c0, 2, 0]
        l21 = Lx[c0, 2, 1]
        v[jj, 1, 0] -= l21 * v[jj, 2, 0]
        v[jj, 0, 0] -= l10 * v[jj, 1, 0] + l20 * v[jj, 2, 0]
