"""Compressible Neo-Hookean matrix, Eq. (9) of the paper, exactly as written there:

    σ = (G/J)(B - I) + (2 G ν / (J (1 - 2ν))) ln J  I,     B = F Fᵀ, J = det F.

The Cauchy stress and its derivative are computed in closed form,

    ∂σ_ij/∂F_kL = -F⁻¹_Lk σ_ij + (G/J)(δ_ik F_jL + F_iL δ_jk) + (λ/J) F⁻¹_Lk δ_ij,
    λ = 2Gν/(1-2ν),

and turned into (P, dP/dF) by the same generic conversion the fiber-network
RVE uses (:func:`netfem.fem.materials.conversion.cauchy_to_first_piola`), so
every Neo-Hookean run exercises that path. (Equivalently P = G(F - F⁻ᵀ) +
λ ln J F⁻ᵀ; the tests check the two agree.)
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.fem.materials.base import MaterialError, MaterialResponse, StatelessMaterial, check_F, isotropic_constants
from netfem.geometry.tensor3 import _first_piola_kernel, inv3


@numba.njit(cache=True)
def _neohookean_cauchy(F, G, lam, with_tangent, sigma, dsigma, bad):
    Finv = np.empty((3, 3))
    for p in range(F.shape[0]):
        J = inv3(F[p], Finv)
        if not (J > 0.0):
            bad[p] = True
            J = 1.0  # placeholder; the caller raises before using the result
        lnJ = np.log(J)
        for i in range(3):
            for j in range(3):
                b = 0.0
                for m in range(3):
                    b += F[p, i, m] * F[p, j, m]
                d = 1.0 if i == j else 0.0
                sigma[p, i, j] = G / J * (b - d) + lam / J * lnJ * d  # Eq. (9)
        if with_tangent:
            for i in range(3):
                for j in range(3):
                    dij = 1.0 if i == j else 0.0
                    for k in range(3):
                        dik = 1.0 if i == k else 0.0
                        djk = 1.0 if j == k else 0.0
                        for L in range(3):
                            dsigma[p, i, j, k, L] = (
                                -Finv[L, k] * sigma[p, i, j]
                                + G / J * (dik * F[p, j, L] + F[p, i, L] * djk)
                                + lam / J * Finv[L, k] * dij
                            )


class NeoHookean(StatelessMaterial):
    """Eq. (9) with shear modulus ``G_kPa`` and Poisson's ratio ``nu``.

    ``evaluate(F)`` raises :class:`MaterialError` where det F ≤ 0 (ln J undefined).
    """

    small_strain = False

    def __init__(self, G_kPa: float, nu: float):
        self.G, self.nu, self.lam = isotropic_constants(G_kPa, nu)
        self.name = f"neohookean(G={self.G:g} kPa, nu={self.nu:g})"

    def cauchy(self, F: np.ndarray, tangent: bool = True):
        """σ (n,3,3) and ∂σ/∂F (n,3,3,3,3) or None, Eq. (9)."""
        F = check_F(F)
        n = F.shape[0]
        sigma = np.empty((n, 3, 3))
        dsigma = np.empty((n, 3, 3, 3, 3)) if tangent else np.empty((0, 3, 3, 3, 3))
        bad = np.zeros(n, dtype=np.bool_)
        _neohookean_cauchy(F, self.G, self.lam, tangent, sigma, dsigma, bad)
        if bad.any():
            idx = np.nonzero(bad)[0]
            raise MaterialError(f"Neo-Hookean: det F <= 0 at {len(idx)} point(s) (first: {idx[0]})", idx)
        return sigma, (dsigma if tangent else None)

    def evaluate(self, F: np.ndarray, tangent: bool = True) -> MaterialResponse:
        F = check_F(F)
        sigma, dsigma = self.cauchy(F, tangent)
        n = F.shape[0]
        P = np.empty((n, 3, 3))
        A = np.empty((n, 3, 3, 3, 3)) if tangent else np.empty((0, 3, 3, 3, 3))
        _first_piola_kernel(F, sigma, dsigma if tangent else A, tangent, P, A)
        return MaterialResponse(P=P, dPdF=A if tangent else None, sigma=sigma)
