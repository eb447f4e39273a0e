"""Slow, obviously-correct reference for the RVE problem (numpy/scipy, dense).

Written from the equations, independently of ``netfem.rve``'s kernels:
node numbering is the network's own, the energy uses the closed form of
∫ F dλ (scipy.special.erfi) instead of quadrature, the stiffness is dense, and
equilibrium is found by ``scipy.optimize.minimize(method="trust-exact")`` on
the energy (a second-order trust-region method that converges to local
minima, not saddles).

Fiber law (Eqs. 3-4), A = 1:  F(λ) = (exp(B (λ²-1)/2) - 1) / B.
Energy of a fiber:  w(λ) = L0 ∫_1^λ F dλ'
                        = (L0/B) [ e^{-B/2} sqrt(π/(2B)) (erfi(λ sqrt(B/2)) - erfi(sqrt(B/2))) - (λ - 1) ].
Stress (Eq. 1): σ = (1/V) Σ_boundary x ⊗ f, V = det F (unit reference cube).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.special import erfi


def force(lam, B):
    return np.expm1(B * 0.5 * (lam ** 2 - 1.0)) / B


def dforce_dlam(lam, B):
    return lam * np.exp(B * 0.5 * (lam ** 2 - 1.0))


def fiber_energy(lam, L0, B):
    c = np.exp(-B / 2) * np.sqrt(np.pi / (2 * B))
    s = np.sqrt(B / 2)
    return L0 / B * (c * (erfi(lam * s) - erfi(s)) - (lam - 1.0))


class ReferenceRVE:
    """One network under boundary deformation F (nodes in the network's numbering)."""

    def __init__(self, net, B=2.5):
        self.net = net
        self.B = B
        self.interior = np.flatnonzero(~net.is_boundary)
        self.boundary = np.flatnonzero(net.is_boundary)
        self.L0 = net.fiber_length0

    def positions(self, x_int, F):
        """All node positions: interior from ``x_int`` (n_int,3), boundary at F X."""
        X = self.net.node_xyz
        x = X @ np.asarray(F).T
        x[self.interior] = x_int
        return x

    def _fibers(self, x):
        a, b = self.net.fiber_nodes[:, 0], self.net.fiber_nodes[:, 1]
        d = x[b] - x[a]
        l = np.linalg.norm(d, axis=1)
        return a, b, d, l

    def energy(self, x_int, F):
        _, _, _, l = self._fibers(self.positions(x_int, F))
        return float(np.sum(fiber_energy(l / self.L0, self.L0, self.B)))

    def nodal_gradient(self, x_int, F):
        """(n_nodes, 3): ∂W/∂x of every node (boundary rows = reactions r_b)."""
        x = self.positions(x_int, F)
        a, b, d, l = self._fibers(x)
        f = force(l / self.L0, self.B)[:, None] * d / l[:, None]
        G = np.zeros_like(x)
        np.add.at(G, b, f)
        np.add.at(G, a, -f)
        return G

    def gradient(self, x_int, F):
        return self.nodal_gradient(x_int, F)[self.interior]

    def hessian_full(self, x_int, F):
        """Dense (3 n_nodes)² stiffness of all nodes."""
        x = self.positions(x_int, F)
        a, b, d, l = self._fibers(x)
        lam = l / self.L0
        n = x.shape[0]
        H = np.zeros((3 * n, 3 * n))
        for f in range(len(l)):
            t = d[f] / l[f]
            k1 = dforce_dlam(lam[f], self.B) / self.L0[f]
            k2 = force(lam[f], self.B) / l[f]
            k = k1 * np.outer(t, t) + k2 * (np.eye(3) - np.outer(t, t))
            ia, ib = 3 * a[f], 3 * b[f]
            H[ia:ia + 3, ia:ia + 3] += k
            H[ib:ib + 3, ib:ib + 3] += k
            H[ia:ia + 3, ib:ib + 3] -= k
            H[ib:ib + 3, ia:ia + 3] -= k
        return H

    def hessian(self, x_int, F):
        dofs = (3 * self.interior[:, None] + np.arange(3)).ravel()
        return self.hessian_full(x_int, F)[np.ix_(dofs, dofs)]

    def stress(self, x_int, F):
        """Eq. (1): (1/V) Σ_b x_b ⊗ r_b."""
        x = self.positions(x_int, F)
        G = self.nodal_gradient(x_int, F)
        S = x[self.boundary].T @ G[self.boundary]
        return S / np.linalg.det(F)

    def fiber_stress(self, x_int, F):
        """(1/V) Σ_fibers l ⊗ f (equal to Eq. 1 at equilibrium)."""
        x = self.positions(x_int, F)
        _, _, d, l = self._fibers(x)
        f = force(l / self.L0, self.B)
        return np.einsum("f,fi,fj->ij", f / l, d, d) / np.linalg.det(F)

    def solve(self, x_int0, F, gtol=1e-13):
        """Local energy minimum from ``x_int0`` (trust-exact on the dense Hessian)."""
        shape = x_int0.shape
        res = minimize(lambda z: self.energy(z.reshape(shape), F), x_int0.ravel(),
                       jac=lambda z: self.gradient(z.reshape(shape), F).ravel(),
                       hess=lambda z: self.hessian(z.reshape(shape), F),
                       method="trust-exact",
                       options={"gtol": gtol, "maxiter": 2000, "initial_trust_radius": 1e-2,
                                "max_trust_radius": 0.1})
        return res.x.reshape(shape), res
