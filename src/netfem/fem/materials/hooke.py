"""Hooke's law, Eq. (8), small strain:

    σ = 2 G ε + (2 G ν / (1 - 2ν)) tr(ε) I,   ε = (H + Hᵀ)/2,  H = F - I.

In the total-Lagrangian weak form the stress is used as P (there is no
distinction between stress measures in linear theory), so the internal force
is linear in the displacements and the tangent C_iJkL = G(δ_ik δ_JL + δ_iL δ_Jk)
+ λ δ_iJ δ_kL is constant: Newton's method converges in one iteration, which
*is* the linear solve.
"""

from __future__ import annotations

import numpy as np

from netfem.fem.materials.base import MaterialResponse, StatelessMaterial, check_F, isotropic_constants


class Hooke(StatelessMaterial):
    """Eq. (8) with shear modulus ``G_kPa`` and Poisson's ratio ``nu``."""

    small_strain = True

    def __init__(self, G_kPa: float, nu: float):
        self.G, self.nu, self.lam = isotropic_constants(G_kPa, nu)
        self.name = f"hooke(G={self.G:g} kPa, nu={self.nu:g})"
        d = np.eye(3)
        self.C = (self.G * (np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d))
                  + self.lam * np.einsum("ij,kl->ijkl", d, d))

    def evaluate(self, F: np.ndarray, tangent: bool = True) -> MaterialResponse:
        F = check_F(F)
        eps = 0.5 * (F + F.transpose(0, 2, 1)) - np.eye(3)
        sigma = 2.0 * self.G * eps + self.lam * np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(3)  # Eq. (8)
        A = np.broadcast_to(self.C, (F.shape[0], 3, 3, 3, 3)).copy() if tangent else None
        return MaterialResponse(P=sigma, dPdF=A, sigma=sigma.copy())
