"""Stress measures for the macroscopic (total-Lagrangian) problem from the RVE results.

The RVE returns the Cauchy stress σ (Eq. 1) and ∂σ/∂F. A total-Lagrangian
weak form (Eq. 5 with P = J σ F⁻ᵀ; docs/science.md, "The macroscopic balance, Eq. (5)") needs the first Piola-Kirchhoff
stress and its derivative:

    P_iJ = J σ_ij F⁻¹_Jj
    ∂P_iJ/∂F_kL = J [ F⁻¹_Lk σ_ij F⁻¹_Jj + ∂σ_ij/∂F_kL F⁻¹_Jj - σ_ij F⁻¹_Jk F⁻¹_Lj ]

(∂J/∂F_kL = J F⁻¹_Lk, ∂F⁻¹_Jj/∂F_kL = -F⁻¹_Jk F⁻¹_Lj). At equilibrium P = ∂W/∂F
for the stored energy W per unit reference volume (``RVEBatchResult.energy``).
"""

from __future__ import annotations

import numpy as np


def first_piola(F, sigma, dsigma_dF=None):
    """P (n,3,3) and, if ``dsigma_dF`` is given, ∂P/∂F (n,3,3,3,3), same units as σ."""
    F = np.asarray(F, dtype=np.float64)
    sigma = np.asarray(sigma, dtype=np.float64)
    if F.shape != sigma.shape or F.shape[-2:] != (3, 3):
        raise ValueError(f"F and sigma must both have shape (n, 3, 3), got {F.shape} and {sigma.shape}")
    Finv = np.linalg.inv(F)
    J = np.linalg.det(F)
    P = J[..., None, None] * np.einsum("...ij,...Jj->...iJ", sigma, Finv)
    if dsigma_dF is None:
        return P, None
    T = np.asarray(dsigma_dF, dtype=np.float64)
    dP = (np.einsum("...Lk,...ij,...Jj->...iJkL", Finv, sigma, Finv)
          + np.einsum("...ijkL,...Jj->...iJkL", T, Finv)
          - np.einsum("...ij,...Jk,...Lj->...iJkL", sigma, Finv, Finv))
    return P, J[..., None, None, None, None] * dP
