"""Closed forms of the continuum matrices under uniaxial stress: Eqs. (8)-(9) (the 0 %-cell cases, §2.2.1).

Uniaxial stress σ11 = σ(λ1), σ22 = σ33 = 0, F = diag(λ1, μ, μ):

- Hooke (Eq. 8): σ11 = E ε11 with E = 2G(1+ν), lateral strain -ν ε11.
- Neo-Hookean (Eq. 9): σ22 = 0 ⇔ g(μ) = G(μ² - 1) + λ ln(λ1 μ²) = 0 with
  λ = 2Gν/(1-2ν); g is increasing in μ > 0 (g' = 2Gμ + 2λ/μ), g(0+) = -∞,
  g(1) = λ ln λ1, so the root is unique; a scalar Newton iteration from the
  previous step's μ finds it. Then σ11 = (G/J)(λ1² - μ²), J = λ1 μ².

The study's 0 % continuum runs use these (:mod:`netfem.study.run`); the meshed runs are finite elements.
"""

from __future__ import annotations

import numpy as np


def uniaxial_hooke(stretches, G: float, nu: float) -> dict:
    """Eq. (8) under uniaxial stress at stretches λ1 → dict of arrays (stress in the unit of G)."""
    lam1 = np.asarray(stretches, dtype=np.float64)
    eps = lam1 - 1.0
    E = 2.0 * G * (1.0 + nu)
    return {
        "stress_11": E * eps,
        "lateral_stretch": 1.0 - nu * eps,
        "lateral_strain": -nu * eps,
        "iterations": np.zeros(lam1.shape, dtype=np.int64),
    }


def uniaxial_neohookean(stretches, G: float, nu: float, tol: float = 1e-15, max_iter: int = 50) -> dict:
    """Eq. (9) under uniaxial stress (σ22 = σ33 = 0) at stretches λ1 → dict of arrays.

    Returns ``stress_11`` (Cauchy, unit of G), ``lateral_stretch`` μ, ``iterations``
    (scalar Newton iterations per stretch). Raises ValueError if Newton fails.
    """
    lam1 = np.asarray(stretches, dtype=np.float64)
    if np.any(lam1 <= 0):
        raise ValueError("stretches must be > 0")
    lam = 2.0 * G * nu / (1.0 - 2.0 * nu)
    mu_out = np.empty(lam1.shape)
    its = np.zeros(lam1.shape, dtype=np.int64)
    mu = 1.0
    for n, l1 in enumerate(lam1.ravel()):
        for it in range(max_iter + 1):
            g = G * (mu * mu - 1.0) + lam * np.log(l1 * mu * mu)
            if abs(g) <= tol * G:
                break
            dg = 2.0 * G * mu + 2.0 * lam / mu
            mu_new = mu - g / dg
            if mu_new <= 0:
                mu_new = 0.5 * mu  # keep μ > 0
            small = abs(mu_new - mu) <= 4e-16 * mu  # at round-off
            mu = mu_new
            if small:
                break
        else:
            raise ValueError(f"uniaxial Neo-Hookean: no convergence at stretch {l1}")
        mu_out.flat[n] = mu
        its.flat[n] = it
    J = lam1 * mu_out ** 2
    sigma11 = G / J * (lam1 ** 2 - mu_out ** 2)  # Eq. (9) with σ22 = 0 subtracted
    return {"stress_11": sigma11, "lateral_stretch": mu_out, "lateral_strain": mu_out - 1.0, "iterations": its}


def uniaxial(matrix: str, stretches, G: float, nu: float) -> dict:
    """Dispatch on the matrix model name ("linear" | "neohookean")."""
    if matrix == "linear":
        return uniaxial_hooke(stretches, G, nu)
    if matrix == "neohookean":
        return uniaxial_neohookean(stretches, G, nu)
    raise ValueError(f"no constitutive-law (0 % cell) solution for matrix model '{matrix}'")
