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

Bending (optional, ``bending_scale`` s > 0): at every interior crosslink c, for every pair of its fibers
with other ends a ≠ b, cos θ = (x_a - x_c)·(x_b - x_c) / (|x_a - x_c| |x_b - x_c|), cos θ0 its reference
value, and the energy  k_p · 2 (cos θ - cos θ0)² / (4 - (cos θ + cos θ0)²)  with
k_p = s φ / (4 π ℓ_tot ℓ_p), ℓ_p the mean rest length of the two fibers (docs/science.md, "Fiber bending at
the crosslinks"). Its gradient is written out (chain rule through cos θ); its Hessian is the complex-step
derivative of that gradient (exact to round-off, and independent of the kernels' hand-written blocks).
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


def angle_energy(c, c0):
    """g(c) = 2 (c - c0)² / (4 - (c + c0)²)."""
    return 2.0 * (c - c0) ** 2 / (4.0 - (c + c0) ** 2)


def angle_energy_dc(c, c0):
    """dg/dc (quotient rule)."""
    m = 4.0 - (c + c0) ** 2
    return (4.0 * (c - c0) * m + 2.0 * (c - c0) ** 2 * 2.0 * (c + c0)) / m ** 2


class ReferenceRVE:
    """One network under boundary deformation F (nodes in the network's numbering)."""

    def __init__(self, net, B=2.5, bending_scale=0.0, fiber_volume_fraction=0.04):
        self.net = net
        self.B = B
        self.interior = np.flatnonzero(~net.is_boundary)
        self.boundary = np.flatnonzero(net.is_boundary)
        self.L0 = net.fiber_length0
        # Angular springs: (a, c, b) node triples, cos θ0, k_p.
        fn = net.fiber_nodes
        triples, lp = [], []
        for c in self.interior:
            fs = np.flatnonzero((fn[:, 0] == c) | (fn[:, 1] == c))
            for u in range(fs.size):
                for v in range(u + 1, fs.size):
                    i, j = fs[u], fs[v]
                    a = fn[i, 0] + fn[i, 1] - c
                    b = fn[j, 0] + fn[j, 1] - c
                    if a != b:
                        triples.append((a, c, b))
                        lp.append(0.5 * (self.L0[i] + self.L0[j]))
        self.pairs = np.array(triples, dtype=np.int64).reshape(-1, 3)
        self.k_pair = bending_scale * fiber_volume_fraction / (4 * np.pi * net.total_length * np.array(lp))
        self.c0 = np.clip(self._cos(net.node_xyz), -(1 - 1e-12), 1 - 1e-12) if len(lp) else np.zeros(0)
        self.bending = bending_scale > 0 and len(lp) > 0

    def _cos(self, x):
        a, c, b = self.pairs.T
        da, db = x[a] - x[c], x[b] - x[c]
        return np.sum(da * db, axis=1) / np.sqrt(np.sum(da * da, axis=1) * np.sum(db * db, axis=1))

    def bending_energy(self, x_int, F):
        if not self.bending:
            return 0.0
        return float(np.sum(self.k_pair * angle_energy(self._cos(self.positions(x_int, F)), self.c0)))

    def _bending_pair_gradients(self, x):
        """(Ga, Gb) (n_pairs, 3): ∂W_p/∂x_a and ∂W_p/∂x_b at node positions ``x`` (real or complex)."""
        a, c, b = self.pairs.T
        da, db = x[a] - x[c], x[b] - x[c]
        la = np.sqrt(np.sum(da * da, axis=1))[:, None]
        lb = np.sqrt(np.sum(db * db, axis=1))[:, None]
        ta, tb = da / la, db / lb
        cs = np.sum(ta * tb, axis=1)[:, None]
        w = (self.k_pair * angle_energy_dc(cs[:, 0], self.c0))[:, None]
        return w * (tb - cs * ta) / la, w * (ta - cs * tb) / lb  # ∂cos θ/∂x_a = (t_b - cos θ t_a) / l_a

    def _bending_nodal_gradient(self, x):
        """(n_nodes, 3) ∂W_bend/∂x (∂W_p/∂x_c = -∂W_p/∂x_a - ∂W_p/∂x_b)."""
        a, c, b = self.pairs.T
        Ga, Gb = self._bending_pair_gradients(x)
        G = np.zeros_like(x)
        np.add.at(G, a, Ga)
        np.add.at(G, b, Gb)
        np.add.at(G, c, -Ga - Gb)
        return G

    def bending_hessian(self, x_int, F, h=1e-30):
        """(3 n_int)² interior Hessian of the bending energy: complex step of its gradient."""
        x = self.positions(x_int, F).astype(complex)
        n = self.interior.size
        H = np.zeros((3 * n, 3 * n))
        for p, node in enumerate(self.interior):
            for i in range(3):
                x[node, i] += 1j * h
                H[:, 3 * p + i] = (self._bending_nodal_gradient(x)[self.interior].imag / h).ravel()
                x[node, i] -= 1j * h
        return H

    def bending_stress_sum(self, x_int, F):
        """Σ_pairs (d_a ⊗ ∂W_p/∂x_a + d_b ⊗ ∂W_p/∂x_b), d = x_end - x_c (zero without bending)."""
        if not self.bending:
            return np.zeros((3, 3))
        x = self.positions(x_int, F)
        a, c, b = self.pairs.T
        Ga, Gb = self._bending_pair_gradients(x)
        return np.einsum("pi,pj->ij", x[a] - x[c], Ga) + np.einsum("pi,pj->ij", x[b] - x[c], Gb)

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
        return float(np.sum(fiber_energy(l / self.L0, self.L0, self.B))) + self.bending_energy(x_int, F)

    def nodal_gradient(self, x_int, F):
        """(n_nodes, 3): ∂W/∂x of every node (boundary rows = reactions r_b)."""
        x = self.positions(x_int, F)
        a, b, d, l = self._fibers(x)
        f = force(l / self.L0, self.B)[:, None] * d / l[:, None]
        G = np.zeros_like(x)
        np.add.at(G, b, f)
        np.add.at(G, a, -f)
        if self.bending:
            G += self._bending_nodal_gradient(x)
        return G

    def gradient(self, x_int, F):
        return self.nodal_gradient(x_int, F)[self.interior]

    def hessian_full(self, x_int, F):
        """Dense (3 n_nodes)² stiffness of all nodes (the fibers' only)."""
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
        """Interior Hessian: the fibers' (dense, analytic) plus, with bending, the springs'."""
        dofs = (3 * self.interior[:, None] + np.arange(3)).ravel()
        H = self.hessian_full(x_int, F)[np.ix_(dofs, dofs)]
        if self.bending:
            H += self.bending_hessian(x_int, F)
        return H

    def stress(self, x_int, F):
        """Eq. (1): (1/V) Σ_b x_b ⊗ r_b."""
        x = self.positions(x_int, F)
        G = self.nodal_gradient(x_int, F)
        S = x[self.boundary].T @ G[self.boundary]
        return S / np.linalg.det(F)

    def fiber_stress(self, x_int, F):
        """(1/V) Σ_fibers l ⊗ f (equal to Eq. 1 at equilibrium of the truss; with bending add
        ``bending_stress_sum`` / V)."""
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
