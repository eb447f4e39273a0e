"""Small 3×3 tensor helpers shared by every kernel: determinant, cofactor, inverse, σ → P.

One home for formulas that were written next to each kernel that needed them. The helpers are
``numba.njit(inline="always")`` so a kernel that calls them compiles to the same arithmetic as the
hand-written expressions they replace (Numba inlines at its IR level; without ``fastmath`` LLVM
neither reorders nor fuses floating-point operations), and the study's numbers do not move.

Conventions: ``A`` and ``F`` are (3, 3) float64 arrays, ``out`` a preallocated (3, 3) array.

- :func:`cofactor3` — cof(A)_ij = ∂ det A / ∂A_ij (= det A · A⁻ᵀ), a polynomial in A, and det A by
  the first row's expansion ``A_00 cof_00 + A_01 cof_01 + A_02 cof_02``;
- :func:`det3` — the same determinant (first-row expansion, same operations);
- :func:`inv3` — A⁻¹ = cof(A)ᵀ / det A, each entry divided by det A;
- :func:`inv3_reciprocal` — A⁻¹ = cof(A)ᵀ · (1 / det A), one division (the RVE kernels' variant;
  the two differ in the last bit, so each call site keeps the one it was validated with);
- :func:`first_piola` — P = J σ F⁻ᵀ and A = ∂P/∂F from the Cauchy stress σ and ∂σ/∂F (below).

First Piola stress and its tangent: differentiating P_iJ = J σ_im F⁻¹_Jm with ∂J/∂F_kL = J F⁻¹_Lk and
∂F⁻¹_Jm/∂F_kL = -F⁻¹_Jk F⁻¹_Lm gives

    A_iJkL = J [ F⁻¹_Lk σ_im F⁻¹_Jm + (∂σ_im/∂F_kL) F⁻¹_Jm - σ_im F⁻¹_Jk F⁻¹_Lm ].
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def det3(A):
    """det A by expansion along the first row."""
    return (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
            - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
            + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))


@numba.njit(cache=True, inline="always")
def cofactor3(A, cof):
    """cof ← cof(A) = det A · A⁻ᵀ (polynomial in A); returns det A (the first row's expansion)."""
    cof[0, 0] = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    cof[0, 1] = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    cof[0, 2] = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    cof[1, 0] = A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]
    cof[1, 1] = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
    cof[1, 2] = A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
    cof[2, 0] = A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]
    cof[2, 1] = A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]
    cof[2, 2] = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return A[0, 0] * cof[0, 0] + A[0, 1] * cof[0, 1] + A[0, 2] * cof[0, 2]


@numba.njit(cache=True, inline="always")
def inv3(A, out):
    """out ← A⁻¹ (adjugate, each entry divided by det A); returns det A. det A = 0 gives inf/nan."""
    det = det3(A)
    out[0, 0] = (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]) / det
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) / det
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) / det
    out[1, 0] = (A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]) / det
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) / det
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) / det
    out[2, 0] = (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]) / det
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) / det
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) / det
    return det


@numba.njit(cache=True, inline="always")
def inv3_reciprocal(A, out):
    """out ← A⁻¹ (adjugate times 1/det A: one division); returns det A."""
    det = det3(A)
    idet = 1.0 / det
    out[0, 0] = (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]) * idet
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) * idet
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) * idet
    out[1, 0] = (A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]) * idet
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) * idet
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) * idet
    out[2, 0] = (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]) * idet
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) * idet
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) * idet
    return det


@numba.njit(cache=True)
def _first_piola_kernel(F, sigma, dsigma, with_tangent, P, A):
    """P (n, 3, 3) ← J σ F⁻ᵀ; with_tangent: A (n, 3, 3, 3, 3) ← ∂P/∂F (module docstring)."""
    Finv = np.empty((3, 3))
    for p in range(F.shape[0]):
        J = inv3(F[p], Finv)
        for i in range(3):
            for Jj in range(3):
                s = 0.0
                for m in range(3):
                    s += sigma[p, i, m] * Finv[Jj, m]
                P[p, i, Jj] = J * s
        if with_tangent:
            for i in range(3):
                for Jj in range(3):
                    for k in range(3):
                        for L in range(3):
                            s = 0.0
                            for m in range(3):
                                s += (Finv[L, k] * sigma[p, i, m] * Finv[Jj, m]
                                      + dsigma[p, i, m, k, L] * Finv[Jj, m]
                                      - sigma[p, i, m] * Finv[Jj, k] * Finv[L, m])
                            A[p, i, Jj, k, L] = J * s


def first_piola(F: np.ndarray, sigma: np.ndarray, dsigma_dF: np.ndarray | None = None):
    """P = J σ F⁻ᵀ and, if ``dsigma_dF`` is given, A = ∂P/∂F (units of σ).

    Parameters
    ----------
    F : (n, 3, 3) deformation gradients, det F > 0 (else ``ValueError`` naming the first bad one).
    sigma : (n, 3, 3) Cauchy stress.
    dsigma_dF : (n, 3, 3, 3, 3) or None, ∂σ_ij/∂F_kL.

    Returns
    -------
    P : (n, 3, 3)
    A : (n, 3, 3, 3, 3) or None
    """
    F, sigma = stress_and_deformation(F, sigma)
    bad = nonpositive_det(F)
    if bad.size:
        raise ValueError(f"det F <= 0 at {len(bad)} point(s) (first: {bad[0]})")
    return _first_piola_unchecked(F, sigma, dsigma_dF)


def stress_and_deformation(F, sigma) -> tuple[np.ndarray, np.ndarray]:
    """F and σ as contiguous float64 (n, 3, 3) arrays of one shape, else ``ValueError`` naming the bad one."""
    F = np.ascontiguousarray(F, dtype=np.float64)
    sigma = np.ascontiguousarray(sigma, dtype=np.float64)
    if F.ndim != 3 or F.shape[1:] != (3, 3):
        raise ValueError(f"F must have shape (n, 3, 3), got {F.shape}")
    if sigma.shape != F.shape:
        raise ValueError(f"sigma must have the shape of F {F.shape}, got {sigma.shape}")
    return F, sigma


def nonpositive_det(F: np.ndarray) -> np.ndarray:
    """Indices of the (n, 3, 3) F whose determinant is not > 0 (NaN included)."""
    J = np.linalg.det(F) if F.shape[0] else np.empty(0)
    return np.nonzero(~(J > 0.0))[0]


def _first_piola_unchecked(F, sigma, dsigma_dF):
    """:func:`first_piola` for contiguous float64 F, σ with det F > 0 already checked."""
    n = F.shape[0]
    with_tangent = dsigma_dF is not None
    if with_tangent:
        dsigma_dF = np.ascontiguousarray(dsigma_dF, dtype=np.float64)
        if dsigma_dF.shape != (n, 3, 3, 3, 3):
            raise ValueError(f"dsigma_dF must have shape {(n, 3, 3, 3, 3)}, got {dsigma_dF.shape}")
        A = np.empty((n, 3, 3, 3, 3))
    else:
        dsigma_dF = np.empty((0, 3, 3, 3, 3))
        A = np.empty((0, 3, 3, 3, 3))
    P = np.empty((n, 3, 3))
    _first_piola_kernel(F, sigma, dsigma_dF, with_tangent, P, A)
    return P, (A if with_tangent else None)
