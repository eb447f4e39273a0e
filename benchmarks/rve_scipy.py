"""A plain scipy.sparse implementation of the RVE problem, for benchmarks/rve_throughput.py only.

Same problem and same algorithm as ``netfem.rve`` (damped Newton whose damping
is raised until the factorization has only positive pivots, energy line search
that may expand, first-order predictor, tangent by static condensation), but
written the ordinary way: vectorised numpy assembly into ``scipy.sparse``
matrices and SuperLU factorizations (``splu`` with a symmetric minimum-degree
ordering and no pivoting, so the signs of U's diagonal are the LDLᵀ pivots).
It is the baseline the compiled solver's speed is compared with; it is not
used by the package.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

GL_X, GL_W = np.polynomial.legendre.leggauss(4)


def force(lam, B):
    return np.expm1(B * 0.5 * (lam * lam - 1.0)) / B


def dforce(lam, B):
    return lam * np.exp(B * 0.5 * (lam * lam - 1.0))


class ScipyRVE:
    """One network; interior unknowns ``x`` (n_int, 3) in the network's own interior order."""

    def __init__(self, net, B=2.5, rtol=1e-10, atol=1e-14, shift=1e-10, max_step=0.05, budget=200):
        self.B, self.rtol, self.atol, self.shift, self.max_step, self.budget = B, rtol, atol, shift, max_step, budget
        self.X = net.node_xyz
        self.interior = np.flatnonzero(~net.is_boundary)
        self.boundary = np.flatnonzero(net.is_boundary)
        self.n = self.interior.size
        dof = np.full(net.n_nodes, -1)
        dof[self.interior] = np.arange(self.n)
        self.a, self.b = net.fiber_nodes[:, 0], net.fiber_nodes[:, 1]
        self.da, self.db = dof[self.a], dof[self.b]
        self.L0 = net.fiber_length0
        # COO pattern of K_ii: (fiber, block) → rows/cols of its 9 entries.
        r, c, sgn, fib = [], [], [], []
        e3 = np.arange(3)
        for f in range(len(self.L0)):
            for p, q, s in ((self.da[f], self.da[f], 1), (self.db[f], self.db[f], 1),
                            (self.da[f], self.db[f], -1), (self.db[f], self.da[f], -1)):
                if p >= 0 and q >= 0:
                    r.append(3 * p + np.repeat(e3, 3))
                    c.append(3 * q + np.tile(e3, 3))
                    sgn.append(np.full(9, s))
                    fib.append(np.full(9, f))
        self.rows, self.cols = np.concatenate(r), np.concatenate(c)
        self.sgn, self.fib = np.concatenate(sgn), np.concatenate(fib)

    def positions(self, x, F):
        xa = self.X @ F.T
        xa[self.interior] = x
        return xa

    def fibers(self, xall):
        d = xall[self.b] - xall[self.a]
        l = np.linalg.norm(d, axis=1)
        return d, l, l / self.L0

    def residual(self, x, F):
        xall = self.positions(x, F)
        d, l, lam = self.fibers(xall)
        fv = force(lam, self.B)[:, None] * d / l[:, None]
        G = np.zeros_like(xall)
        for k in range(3):
            G[:, k] = np.bincount(self.b, fv[:, k], len(xall)) - np.bincount(self.a, fv[:, k], len(xall))
        return G, np.abs(force(lam, self.B)).max(), xall, d, l, lam

    def blocks(self, d, l, lam):
        t = d / l[:, None]
        k1 = dforce(lam, self.B) / self.L0
        k2 = force(lam, self.B) / l
        return (k1 - k2)[:, None, None] * t[:, :, None] * t[:, None, :] + k2[:, None, None] * np.eye(3)

    def stiffness(self, k):
        data = k.reshape(-1, 9)[self.fib, np.arange(self.fib.size) % 9] * self.sgn
        return sp.csc_matrix((data, (self.rows, self.cols)), shape=(3 * self.n, 3 * self.n))

    def factor(self, K, damp):
        dg = K.diagonal()
        floor = 1e-3 * np.abs(dg).mean()
        A = K + sp.diags(self.shift * np.maximum(np.abs(dg), floor) + damp, format="csc")
        lu = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        return lu, np.all(lu.U.diagonal() > 0)

    def line_energy(self, xall, dxall, alpha):
        d0 = xall[self.b] - xall[self.a]
        u = dxall[self.b] - dxall[self.a]
        d1 = d0 + alpha * u
        l0 = np.linalg.norm(d0, axis=1)
        l1 = np.linalg.norm(d1, axis=1)
        if np.any(l1 < 1e-12) or np.any(l1 > 8 * self.L0):
            return np.inf, 0.0, np.inf
        dl = alpha * (2 * np.einsum("ij,ij->i", d0, u) + alpha * np.einsum("ij,ij->i", u, u)) / (l1 + l0)
        lam0, dlam = l0 / self.L0, dl / self.L0
        h = 0.5 * dlam
        w = self.L0 * h * sum(GL_W[q] * force(lam0 + h + h * GL_X[q], self.B) for q in range(4))
        slope = np.sum(force(l1 / self.L0, self.B) * np.einsum("ij,ij->i", d1, u) / l1)
        return w.sum(), slope, np.abs(w).sum()

    def newton(self, x, F):
        """Damped Newton from ``x`` (in place). Returns (converged, iterations, factorizations)."""
        mu, mu_ref, nf, it = 0.0, 0.0, 0, 0
        while True:
            G, fmax, xall, d, l, lam = self.residual(x, F)
            g = G[self.interior].ravel()
            rn = np.abs(g).max() if g.size else 0.0
            if rn <= self.rtol * fmax + self.atol:
                return True, it, nf
            if nf >= self.budget:
                return False, it, nf
            K = self.stiffness(self.blocks(d, l, lam))
            s = np.abs(K.diagonal()).mean()
            mu_try = 0.0 if rn <= 1e-4 * fmax else (mu / 8 if mu / 8 >= 1e-8 else 0.0)
            while True:
                lu, pd = self.factor(K, mu_try * s)
                nf += 1
                if pd:
                    break
                if mu_try == 0.0:
                    if mu_ref > 0:
                        mu_try = max(mu_ref / 8, 1e-8)
                    else:
                        k2 = np.minimum(force(lam, self.B) / l, 0.0)
                        w = np.bincount(self.a, -k2, len(xall)) + np.bincount(self.b, -k2, len(xall))
                        mu_try = max(2 * w[self.interior].max() / s / 64, 1e-8)
                else:
                    mu_try *= 8
            mu = mu_try
            if mu > 0:
                mu_ref = mu
            dx = -lu.solve(g)
            m = np.abs(dx).max()
            if m > self.max_step:
                dx *= self.max_step / m
            slope = g @ dx
            it += 1
            if not slope < 0:
                mu = max(8 * mu, 1e-8)
                continue
            if mu == 0.0 and rn <= 1e-6 * fmax:
                x += dx.reshape(-1, 3)
                continue
            dxall = np.zeros_like(xall)
            dxall[self.interior] = dx.reshape(-1, 3)
            alpha = 1.0
            dW, sl, aW = self.line_energy(xall, dxall, alpha)
            if dW <= 1e-4 * alpha * slope + 1e-13 * aW:
                while alpha < 16 and sl < 0.1 * slope:
                    dW2, sl2, _ = self.line_energy(xall, dxall, 2 * alpha)
                    if dW2 < dW:
                        alpha, dW, sl = 2 * alpha, dW2, sl2
                    else:
                        break
            else:
                ok = False
                for _ in range(40):
                    if np.isfinite(dW):
                        den = 2 * (dW - slope * alpha)
                        a_new = -slope * alpha ** 2 / den if den > 0 else 0.5 * alpha
                        alpha = min(max(a_new, 0.1 * alpha), 0.5 * alpha)
                    else:
                        alpha *= 0.25
                    dW, sl, aW = self.line_energy(xall, dxall, alpha)
                    if dW <= 1e-4 * alpha * slope + 1e-13 * aW:
                        ok = True
                        break
                if not ok:
                    mu = max(8 * mu, 1e-8)
                    continue
                if alpha < 0.25:
                    mu = max(4 * mu, 1e-8)
            x += alpha * dx.reshape(-1, 3)

    def tangent(self, x, F):
        """σ (Eq. 1), dσ/dF (3,3,3,3) and ∂x/∂F (n, 3, 9) by static condensation."""
        G, _, xall, d, l, lam = self.residual(x, F)
        k = self.blocks(d, l, lam)
        lu, _ = self.factor(self.stiffness(k), 0.0)
        J = np.linalg.det(F)
        xb = xall[self.boundary]
        S = xb.T @ G[self.boundary]
        sigma = S / J
        R = self.X[self.boundary].T @ G[self.boundary]
        # u_b(kl) = e_k X_b,l ; rhs = -K_ib u_b, fiber by fiber.
        U = np.zeros((len(xall), 3, 9))
        bnd = self.boundary
        for kk in range(3):
            for ll in range(3):
                U[bnd, kk, 3 * kk + ll] = self.X[bnd, ll]
        rhs = np.zeros((len(xall), 3, 9))
        mixed_a = (self.da >= 0) & (self.db < 0)
        mixed_b = (self.db >= 0) & (self.da < 0)
        np.add.at(rhs, self.a[mixed_a], np.einsum("fij,fjc->fic", k[mixed_a], U[self.b[mixed_a]]))
        np.add.at(rhs, self.b[mixed_b], np.einsum("fij,fjc->fic", k[mixed_b], U[self.a[mixed_b]]))
        sens = lu.solve(rhs[self.interior].reshape(-1, 9)).reshape(-1, 3, 9)
        U[self.interior] = sens
        du = U[self.b] - U[self.a]
        kdu = np.einsum("fij,fjc->fic", k, du)
        isb = np.zeros(len(xall), bool)
        isb[bnd] = True
        lever = xall[self.b] * isb[self.b][:, None] - xall[self.a] * isb[self.a][:, None]
        dS = np.einsum("fi,fjc->ijc", lever, kdu).reshape(3, 3, 3, 3)
        dS += np.einsum("ik,lj->ijkl", np.eye(3), R)
        dsig = dS / J - np.einsum("ij,lk->ijkl", sigma, np.linalg.inv(F))
        return sigma, dsig, sens

    def increment(self, x, F0, F1, sens=None):
        """Warm-started solve from x (equilibrium at F0) to F1, predictor if ``sens`` is given."""
        A = F1 @ np.linalg.inv(F0)
        x_aff = x @ A.T
        if sens is not None:
            x_pred = x + np.einsum("ick,k->ic", sens, (F1 - F0).ravel())
            xall = self.positions(x_aff, F1)
            dxall = np.zeros_like(xall)
            dxall[self.interior] = x_pred - x_aff
            dW, _, _ = self.line_energy(xall, dxall, 1.0)
            x_new = x_pred if dW < 0 else x_aff
        else:
            x_new = x_aff
        ok, it, nf = self.newton(x_new, F1)
        return x_new, ok, it, nf
