"""From Cauchy stress and its F-derivative to the first Piola stress and its tangent, for materials.

The arithmetic is :mod:`netfem.geometry.tensor3` (one home for the 3×3 formulas); this wrapper
checks F and σ and raises :class:`MaterialError` (which the Newton loop cuts back on) where det F ≤ 0.

The fiber-network RVE (Eq. 1) yields the Cauchy stress σ and, by static
condensation, dσ/dF; the total-Lagrangian weak form needs P = J σ F⁻ᵀ and
A = dP/dF. Differentiating P_iJ = J σ_im F⁻¹_Jm with ∂J/∂F_kL = J F⁻¹_Lk and
∂F⁻¹_Jm/∂F_kL = -F⁻¹_Jk F⁻¹_Lm gives

    A_iJkL = J [ F⁻¹_Lk σ_im F⁻¹_Jm + (∂σ_im/∂F_kL) F⁻¹_Jm - σ_im F⁻¹_Jk F⁻¹_Lm ].
"""

from __future__ import annotations

import numpy as np

from netfem.fem.materials.base import MaterialError
from netfem.geometry.tensor3 import _first_piola_unchecked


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
    return _first_piola_unchecked(F, sigma, dsigma_dF)
