"""Closed forms of the homogeneous box under the loading modes of a box with three symmetry planes.

A mode prescribes the normal stretch of some outer faces and leaves the others traction free; on the box
without a cell every continuum's deformation is homogeneous, F = diag(λ1, λ2, λ3), and the solution is a
scalar equation in the free stretch. The modes (faces by their normal):

=======================  ======================  ===============  ================
mode                     prescribed              held (λ = 1)     free (σ = 0)
=======================  ======================  ===============  ================
``uniaxial``             λ1 = λ                  —                2, 3
``equibiaxial``          λ1 = λ2 = λ             —                3
``plane_strain``         λ1 = λ                  2                3
``confined_compression`` λ3 = λ                  1, 2             —
=======================  ======================  ===============  ================

Hooke (Eq. 8), small strain e = λ − 1, Lamé λ_L = 2Gν/(1 − 2ν):
σ = 2G ε + λ_L tr ε I, so with the free strain ε_f from σ_ff = 0:

* uniaxial: ε_f = −ν e, σ11 = 2G(1 + ν) e;
* equibiaxial: ε3 = −2ν/(1 − ν) e, σ11 = σ22 = 2G(1 + ν)/(1 − ν) e;
* plane strain: ε3 = −ν/(1 − ν) e, σ11 = 2G/(1 − ν) e, σ22 = ν σ11;
* confined compression: σ33 = (2G + λ_L) e, σ11 = σ22 = λ_L e, σ11/σ33 = ν/(1 − ν).

Neo-Hookean (Eq. 9), σ = (G/J)(b − I) + (λ_L ln J / J) I with b = diag(λ_i²), J = λ1 λ2 λ3: a free
direction has σ_ff = 0 ⇔ g(λ_f) = G(λ_f² − 1) + λ_L ln(P λ_f^k) = 0, P the product of the other stretches
and k the number of free directions (1 or 2, equal by symmetry). g is increasing in λ_f > 0
(g' = 2Gλ_f + kλ_L/λ_f), g(0+) = −∞ and g(+∞) = +∞, so the root is unique; a scalar Newton iteration finds it.
Then σ_ii = (G/J)(λ_i² − 1) + λ_L ln J / J on every face (0 on the free ones, to round-off).
"""

from __future__ import annotations

import math

import numpy as np

#: the modes: (prescribed axes, held axes, free axes), axes 0, 1, 2 for faces 1, 2, 3
MODES = {
    "uniaxial": ((0,), (), (1, 2)),
    "equibiaxial": ((0, 1), (), (2,)),
    "plane_strain": ((0,), (1,), (2,)),
    "confined_compression": ((2,), (0, 1), ()),
}


def _lame(G: float, nu: float) -> float:
    if not (G > 0 and -1.0 < nu < 0.5):
        raise ValueError(f"need G > 0 and -1 < nu < 0.5, got G = {G!r}, nu = {nu!r}")
    return 2.0 * G * nu / (1.0 - 2.0 * nu)


def _axes(mode: str):
    if mode not in MODES:
        raise ValueError(f"unknown loading mode '{mode}' (known: {', '.join(MODES)})")
    return MODES[mode]


def hooke_mode(mode: str, stretch: float, G: float, nu: float) -> dict:
    """Eq. (8) under ``mode`` at the prescribed stretch λ (engineering strain e = λ − 1) → ``strain`` (3,) and
    ``stress`` (3,) (normal components, the unit of G)."""
    prescribed, held, free = _axes(mode)
    lam = _lame(G, nu)
    e = float(stretch) - 1.0
    eps = np.zeros(3)
    eps[list(prescribed)] = e
    if free:
        # σ_ff = 2G ε_f + λ_L (Σ_prescribed e + k ε_f) = 0, the same ε_f on every free axis
        k = len(free)
        eps[list(free)] = -lam * len(prescribed) * e / (2.0 * G + k * lam)
    stress = 2.0 * G * eps + lam * eps.sum()
    stress[list(free)] = 0.0     # exact: the free faces carry nothing
    return {"strain": eps, "stress": stress}


def neohookean_mode(mode: str, stretch: float, G: float, nu: float, tol: float = 1e-15, max_iter: int = 60) -> dict:
    """Eq. (9) under ``mode`` at the prescribed stretch λ → ``stretches`` (3,), ``stress`` (3,) (Cauchy, normal
    components, the unit of G), ``J`` and ``iterations`` of the scalar Newton solve. ValueError for λ ≤ 0 or a
    solve that does not converge."""
    prescribed, held, free = _axes(mode)
    lam = _lame(G, nu)
    s = float(stretch)
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"stretch must be a finite number > 0, got {stretch!r}")
    stretches = np.ones(3)
    stretches[list(prescribed)] = s
    P = float(np.prod(stretches[list(prescribed) + list(held)]))
    k = len(free)
    it = 0
    if k:
        x = 1.0
        for it in range(max_iter + 1):
            g = G * (x * x - 1.0) + lam * math.log(P * x**k)
            if abs(g) <= tol * G:
                break
            x_new = x - g / (2.0 * G * x + k * lam / x)
            x_new = x_new if x_new > 0 else 0.5 * x      # keep λ_f > 0 (g is increasing: the root is above)
            small = abs(x_new - x) <= 4e-16 * x
            x = x_new
            if small:
                break
        else:
            raise ValueError(f"{mode} Neo-Hookean: no convergence at stretch {s}")
        stretches[list(free)] = x
    J = float(np.prod(stretches))
    stress = G / J * (stretches**2 - 1.0) + lam * math.log(J) / J
    return {"stretches": stretches, "stress": stress, "J": J, "iterations": it}


def mode_ratios(mode: str, strain: np.ndarray, stress: np.ndarray) -> dict:
    """The ratios a mode defines, from the normal strains (engineering, λ − 1) and stresses of the box:
    uniaxial ν* = −ε2/ε1; equibiaxial ε33/ε11; plane strain σ22/σ11 and ε33/ε11; confined compression
    σ11/σ33 (the lateral stress ratio)."""
    _axes(mode)
    e, s = np.asarray(strain, dtype=np.float64), np.asarray(stress, dtype=np.float64)
    if mode == "uniaxial":
        return {"poisson_ratio": -e[1] / e[0]}
    if mode == "equibiaxial":
        return {"strain_ratio_31": e[2] / e[0]}
    if mode == "plane_strain":
        return {"stress_ratio_21": s[1] / s[0], "strain_ratio_31": e[2] / e[0]}
    return {"lateral_stress_ratio": s[0] / s[2]}
