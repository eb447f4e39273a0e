"""Compiled truss kernels: residual, tangent stiffness, boundary reactions, line energy.

Notation (one RVE): interior positions ``x`` (n_int, 3) in elimination order,
boundary positions ``xb`` (n_bnd, 3) = F X_b, fibers with encoded ends
(``netfem.rve.prepare``). For a fiber from end a to end b, d = x_b - x_a,
l = |d|, t = d / l, λ = l / L0 and force F(λ) (Eqs. 3-4, units of A). The
stored energy is W = Σ_f L0 ∫_1^λ F dλ', so

    ∂W/∂x_b = F t = -∂W/∂x_a                                  (residual g)
    ∂²W/∂x_b² = k = (dF/dl) t⊗t + (F/l) (I - t⊗t)             (material + geometric)

with dF/dl = (dF/dλ)/L0. The interior residual g = ∂W/∂x_int vanishes at
equilibrium; the boundary reactions r_b = ∂W/∂x_b are the forces the
boundary exerts on the network, which give the stress (Eq. 1).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from netfem.rve.fiber import fiber_energy_change, fiber_force, fiber_force_dlam

#: A trial configuration is rejected (infinite energy) beyond this fiber stretch or below this length.
LAMBDA_MAX = 8.0
LENGTH_MIN = 1e-12


@numba.njit(cache=True)
def assemble(fib_end, L0, fib_blk, x, xb, B, g, rb, Kx, want_K):
    """Residual ``g`` (n_int,3), boundary reactions ``rb`` (n_bnd,3) and, if ``want_K``,
    the interior stiffness into ``Kx`` (nblk,3,3; block layout of L). All outputs are
    overwritten. Returns max |fiber force| (units of A); -1 if a fiber has (near) zero length.
    """
    g[:, :] = 0.0
    rb[:, :] = 0.0
    if want_K:
        Kx[:, :, :] = 0.0
    fmax = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        if ea >= 0:
            ax, ay, az = x[ea, 0], x[ea, 1], x[ea, 2]
        else:
            ax, ay, az = xb[-1 - ea, 0], xb[-1 - ea, 1], xb[-1 - ea, 2]
        if eb >= 0:
            bx, by, bz = x[eb, 0], x[eb, 1], x[eb, 2]
        else:
            bx, by, bz = xb[-1 - eb, 0], xb[-1 - eb, 1], xb[-1 - eb, 2]
        dx = bx - ax
        dy = by - ay
        dz = bz - az
        l = math.sqrt(dx * dx + dy * dy + dz * dz)
        if l < LENGTH_MIN:
            return -1.0
        il = 1.0 / l
        tx = dx * il
        ty = dy * il
        tz = dz * il
        lam = l / L0[f]
        Ff = fiber_force(lam, B)  # Eq. (3)
        if abs(Ff) > fmax:
            fmax = abs(Ff)
        fx = Ff * tx
        fy = Ff * ty
        fz = Ff * tz
        if eb >= 0:
            g[eb, 0] += fx
            g[eb, 1] += fy
            g[eb, 2] += fz
        else:
            # Eq. (2): the force a crossing fiber exerts on the boundary, what its micro stress integrates to
            rb[-1 - eb, 0] += fx
            rb[-1 - eb, 1] += fy
            rb[-1 - eb, 2] += fz
        if ea >= 0:
            g[ea, 0] -= fx
            g[ea, 1] -= fy
            g[ea, 2] -= fz
        else:
            rb[-1 - ea, 0] -= fx
            rb[-1 - ea, 1] -= fy
            rb[-1 - ea, 2] -= fz
        if want_K and (ea >= 0 or eb >= 0):
            k1 = fiber_force_dlam(lam, B) / L0[f]  # dF/dl
            k2 = Ff * il  # F / l
            c = k1 - k2
            k00 = c * tx * tx + k2
            k11 = c * ty * ty + k2
            k22 = c * tz * tz + k2
            k01 = c * tx * ty
            k02 = c * tx * tz
            k12 = c * ty * tz
            for s in range(2):
                q = fib_blk[f, s]
                if q >= 0:
                    Kx[q, 0, 0] += k00
                    Kx[q, 0, 1] += k01
                    Kx[q, 0, 2] += k02
                    Kx[q, 1, 0] += k01
                    Kx[q, 1, 1] += k11
                    Kx[q, 1, 2] += k12
                    Kx[q, 2, 0] += k02
                    Kx[q, 2, 1] += k12
                    Kx[q, 2, 2] += k22
            q = fib_blk[f, 2]
            if q >= 0:
                Kx[q, 0, 0] -= k00
                Kx[q, 0, 1] -= k01
                Kx[q, 0, 2] -= k02
                Kx[q, 1, 0] -= k01
                Kx[q, 1, 1] -= k11
                Kx[q, 1, 2] -= k12
                Kx[q, 2, 0] -= k02
                Kx[q, 2, 1] -= k12
                Kx[q, 2, 2] -= k22
    return fmax


@numba.njit(cache=True)
def line_energy(fib_end, L0, x, dx, alpha, xb, B):
    """Energy change and slope along x + α dx (boundary fixed).

    Returns (ΔW, dW/dα at α, Σ_f |ΔW_f|); (+inf, 0, 0) if a fiber collapses or
    exceeds ``LAMBDA_MAX``. Σ|ΔW_f| bounds the round-off of ΔW (Armijo slack).
    """
    dW = 0.0
    slope = 0.0
    absW = 0.0
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        d0x = 0.0
        d0y = 0.0
        d0z = 0.0
        ux = 0.0
        uy = 0.0
        uz = 0.0
        if eb >= 0:
            d0x += x[eb, 0]
            d0y += x[eb, 1]
            d0z += x[eb, 2]
            ux += dx[eb, 0]
            uy += dx[eb, 1]
            uz += dx[eb, 2]
        else:
            d0x += xb[-1 - eb, 0]
            d0y += xb[-1 - eb, 1]
            d0z += xb[-1 - eb, 2]
        if ea >= 0:
            d0x -= x[ea, 0]
            d0y -= x[ea, 1]
            d0z -= x[ea, 2]
            ux -= dx[ea, 0]
            uy -= dx[ea, 1]
            uz -= dx[ea, 2]
        else:
            d0x -= xb[-1 - ea, 0]
            d0y -= xb[-1 - ea, 1]
            d0z -= xb[-1 - ea, 2]
        if ux == 0.0 and uy == 0.0 and uz == 0.0:
            continue
        d1x = d0x + alpha * ux
        d1y = d0y + alpha * uy
        d1z = d0z + alpha * uz
        l0 = math.sqrt(d0x * d0x + d0y * d0y + d0z * d0z)
        l1 = math.sqrt(d1x * d1x + d1y * d1y + d1z * d1z)
        if l1 < LENGTH_MIN or l1 > LAMBDA_MAX * L0[f]:
            return np.inf, 0.0, 0.0
        # l1 - l0 without cancellation: (|d0 + αu|² - |d0|²) / (l1 + l0).
        dl = alpha * (2.0 * (d0x * ux + d0y * uy + d0z * uz) + alpha * (ux * ux + uy * uy + uz * uz)) / (l1 + l0)
        w = fiber_energy_change(L0[f], l0 / L0[f], dl / L0[f], B)
        dW += w
        absW += abs(w)
        slope += fiber_force(l1 / L0[f], B) * (d1x * ux + d1y * uy + d1z * uz) / l1
    return dW, slope, absW


@numba.njit(cache=True)
def fiber_stress_sum(fib_end, L0, x, xb, B):
    """Σ_f l ⊗ F t over all fibers (3,3), the fiber-sum form of V σ (equal to
    the boundary sum Σ_b x_b ⊗ r_b of Eq. (1) at equilibrium)."""
    S = np.zeros((3, 3))
    for f in range(fib_end.shape[0]):
        ea = fib_end[f, 0]
        eb = fib_end[f, 1]
        d = np.zeros(3)
        for c in range(3):
            pb = x[eb, c] if eb >= 0 else xb[-1 - eb, c]
            pa = x[ea, c] if ea >= 0 else xb[-1 - ea, c]
            d[c] = pb - pa
        l = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        Ff = fiber_force(l / L0[f], B)
        for i in range(3):
            for j in range(3):
                S[i, j] += d[i] * Ff * d[j] / l
    return S
