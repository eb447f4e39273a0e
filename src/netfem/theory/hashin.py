"""Hashin's moduli of a composite of rigid spherical inclusions, Eqs. (6)-(7) of the paper.

    K*/K_m = 1 + 3(1 - ν_m) c / ((1 + ν_m)(1 - c))              Eq. (6)
    G*/G_m = 1 + 15(1 - ν_m) c / (2 (4 - 5ν_m)(1 - c))          Eq. (7)

with K_m = 2 G_m (1 + ν_m) / (3 (1 - 2 ν_m)), converted to the isotropic
Young's modulus and Poisson's ratio E* = 9K*G*/(3K* + G*),
ν* = (3K* - 2G*) / (2(3K* + G*)).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class HashinModuli(NamedTuple):
    """Composite moduli; arrays of the shape of ``c``. Moduli in the unit of ``G_m``."""

    K: np.ndarray
    G: np.ndarray
    E: np.ndarray
    nu: np.ndarray


def bulk_modulus(G: float, nu: float) -> float:
    """K = 2G(1+ν)/(3(1-2ν))."""
    return 2.0 * G * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


def hashin_rigid(c, G_m: float, nu_m: float) -> HashinModuli:
    """Rigid-inclusion composite moduli at inclusion volume fraction ``c`` ∈ [0, 1).

    Parameters
    ----------
    c : float or array — inclusion (cell) volume fraction.
    G_m : float > 0 — matrix shear modulus (e.g. kPa).
    nu_m : float in (-1, 0.5) — matrix Poisson's ratio.
    """
    c = np.asarray(c, dtype=np.float64)
    if np.any(~((c >= 0.0) & (c < 1.0))):
        raise ValueError(f"c must lie in [0, 1), got {c}")
    if not G_m > 0:
        raise ValueError(f"G_m must be > 0, got {G_m}")
    if not -1.0 < nu_m < 0.5:
        raise ValueError(f"nu_m must lie in (-1, 0.5), got {nu_m}")
    K_m = bulk_modulus(G_m, nu_m)
    K = K_m * (1.0 + 3.0 * (1.0 - nu_m) * c / ((1.0 + nu_m) * (1.0 - c)))          # Eq. (6)
    G = G_m * (1.0 + 15.0 * (1.0 - nu_m) * c / (2.0 * (4.0 - 5.0 * nu_m) * (1.0 - c)))  # Eq. (7)
    E = 9.0 * K * G / (3.0 * K + G)
    nu = (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G))
    return HashinModuli(K=K, G=G, E=E, nu=nu)
