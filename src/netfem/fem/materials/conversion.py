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
from netfem.geometry.tensor3 import _first_piola_unchecked, nonpositive_det, stress_and_deformation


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
    F, sigma = stress_and_deformation(F, sigma)
    bad = nonpositive_det(F)
    if bad.size:
        raise MaterialError(f"det F <= 0 at {len(bad)} point(s) (first: {bad[0]})", bad)
    return _first_piola_unchecked(F, sigma, dsigma_dF)
