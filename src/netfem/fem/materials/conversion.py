"""From Cauchy stress and its F-derivative to the first Piola stress and its tangent.

The fiber-network RVE (Eq. 1) yields the Cauchy stress σ and, by static
condensation, dσ/dF; the total-Lagrangian weak form needs P = J σ F⁻ᵀ and
A = dP/dF. Differentiating P_iJ = J σ_im F⁻¹_Jm with ∂J/∂F_kL = J F⁻¹_Lk and
∂F⁻¹_Jm/∂F_kL = -F⁻¹_Jk F⁻¹_Lm gives

    A_iJkL = J [ F⁻¹_Lk σ_im F⁻¹_Jm + (∂σ_im/∂F_kL) F⁻¹_Jm - σ_im F⁻¹_Jk F⁻¹_Lm ].
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.fem.materials.base import MaterialError


@numba.njit(cache=True)
def _inv_det(F, Finv):
    det = (F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
           - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
           + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]))
    Finv[0, 0] = (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1]) / det
    Finv[0, 1] = (F[0, 2] * F[2, 1] - F[0, 1] * F[2, 2]) / det
    Finv[0, 2] = (F[0, 1] * F[1, 2] - F[0, 2] * F[1, 1]) / det
    Finv[1, 0] = (F[1, 2] * F[2, 0] - F[1, 0] * F[2, 2]) / det
    Finv[1, 1] = (F[0, 0] * F[2, 2] - F[0, 2] * F[2, 0]) / det
    Finv[1, 2] = (F[0, 2] * F[1, 0] - F[0, 0] * F[1, 2]) / det
    Finv[2, 0] = (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]) / det
    Finv[2, 1] = (F[0, 1] * F[2, 0] - F[0, 0] * F[2, 1]) / det
    Finv[2, 2] = (F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]) / det
    return det


@numba.njit(cache=True)
def _cauchy_to_piola(F, sigma, dsigma, with_tangent, P, A):
    Finv = np.empty((3, 3))
    for p in range(F.shape[0]):
        J = _inv_det(F[p], Finv)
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


def cauchy_to_first_piola(F: np.ndarray, sigma: np.ndarray, dsigma_dF: np.ndarray | None = None):
    """P = J σ F⁻ᵀ and, if ``dsigma_dF`` is given, A = ∂P/∂F.

    Parameters
    ----------
    F : (n, 3, 3) deformation gradients (det F > 0).
    sigma : (n, 3, 3) Cauchy stress [kPa].
    dsigma_dF : (n, 3, 3, 3, 3) or None, ∂σ_ij/∂F_kL [kPa].

    Returns
    -------
    P : (n, 3, 3) [kPa]
    A : (n, 3, 3, 3, 3) [kPa] or None
    """
    F = np.ascontiguousarray(F, dtype=np.float64)
    sigma = np.ascontiguousarray(sigma, dtype=np.float64)
    if F.ndim != 3 or F.shape[1:] != (3, 3):
        raise ValueError(f"F must have shape (n, 3, 3), got {F.shape}")
    if sigma.shape != F.shape:
        raise ValueError(f"sigma must have the shape of F {F.shape}, got {sigma.shape}")
    n = F.shape[0]
    J = np.linalg.det(F) if n else np.empty(0)
    if np.any(~(J > 0.0)):
        bad = np.nonzero(~(J > 0.0))[0]
        raise MaterialError(f"det F <= 0 at {len(bad)} point(s) (first: {bad[0]})", bad)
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
    _cauchy_to_piola(F, sigma, dsigma_dF, with_tangent, P, A)
    return P, (A if with_tangent else None)
