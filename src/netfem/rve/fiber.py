"""The fiber constitutive law (paper Eqs. 3-4) and its derivatives, in kernel units.

Inside the kernels the force unit is the fiber constant A (A = 1): the
equilibrium positions do not depend on A, and every force, stress and
stiffness scales linearly with it (``netfem.rve.params.stress_scale_kPa``).

    E_f = (λ² - 1) / 2                      # Eq. (4), Green strain of the fiber
    F(λ) = (1 / B) (exp(B E_f) - 1)         # Eq. (3), tension positive, A = 1

The law is used in tension and compression alike (pin-jointed truss, no buckling).
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Gauss-Legendre nodes and weights on [-1, 1] (4 points, exact to degree 7; 8 points, degree 15),
#: for the energy change ∫ F dl between two fiber lengths: 4 points for the small steps of a
#: line search, 8 for intervals longer than _GL_SWITCH in stretch (total energies).
_GL4_X, _GL4_W = np.polynomial.legendre.leggauss(4)
_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)
_GL_SWITCH = 0.01


@numba.njit(cache=True)
def fiber_force(lam, B):
    """Fiber force (units of A) at stretch ``lam``: Eqs. (3)-(4)."""
    E = 0.5 * (lam * lam - 1.0)  # Eq. (4)
    # expm1 keeps the small-strain force accurate (F ≈ E for small E).
    return math.expm1(B * E) / B  # Eq. (3)


@numba.njit(cache=True)
def fiber_force_dlam(lam, B):
    """dF/dλ = λ exp(B E_f) (units of A)."""
    E = 0.5 * (lam * lam - 1.0)
    return lam * math.exp(B * E)


@numba.njit(cache=True)
def fiber_energy_change(L0, lam0, dlam, B):
    """∫ F dl from stretch ``lam0`` to ``lam0 + dlam`` for a fiber of rest length ``L0``.

    The energy difference is integrated directly (Gauss-Legendre on the
    interval, from the increment ``dlam`` computed without cancellation by the
    caller) rather than as a difference of two energies: for the tiny steps near
    convergence it stays accurate relative to itself, which a difference of
    absolute energies would not.
    """
    h = 0.5 * dlam
    m = lam0 + h
    s = 0.0
    if abs(dlam) <= _GL_SWITCH:
        for q in range(4):
            s += _GL4_W[q] * fiber_force(m + h * _GL4_X[q], B)
    else:
        for q in range(8):
            s += _GL8_W[q] * fiber_force(m + h * _GL8_X[q], B)
    return L0 * h * s
