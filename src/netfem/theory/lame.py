"""Lamé's radial solutions of linear elasticity: a contracting cell in a concentric spherical shell.

Geometry: a sphere of radius a (the cell) centred at the origin inside a concentric shell a ≤ r ≤ b
of an isotropic Hookean matrix (bulk modulus K, shear modulus μ); b = ∞ is the infinite medium.
Every field is radial, u = u_r(r) X/r, and solves the equilibrium equation of linear elasticity

    d/dr (1/r² d(r² u_r)/dr) = 0,        i.e.  u_r'' + 2 u_r'/r - 2 u_r/r² = 0,

whose solutions are u_r = A r + B/r², with strains ε_rr = A - 2B/r³, ε_θθ = ε_φφ = A + B/r³ and
stresses (σ = 3K tr(ε)/3 I + 2μ dev ε)

    σ_rr = 3K A - 4μ B/r³,        σ_θθ = σ_φφ = 3K A + 2μ B/r³.

Cases (outer surface ``"fixed"``: u_r(b) = 0, or ``"free"``: σ_rr(b) = 0):

* **Rigid contracting cell**, u_r(a) = -ε a (u = -ε X on the cell):
  fixed: B = -ε a³ / (1 - a³/b³), A = -B/b³; free: B = -ε a³ / (1 + 4μ a³/(3K b³)), A = 4μ B/(3K b³);
  b → ∞: u_r = -ε a³/r², σ_rr(a) = 4μ ε (the force per area the cell must exert).
* **Active Hookean cell** (bulk modulus K_c) with a prescribed isotropic active stress,
  σ = C_c:ε + T_a I inside r < a (Eq. (10)'s cell pressure prescribed, p = -T_a). Inside, the
  regular solution is the uniform strain u_r = α r, σ_rr = σ_θθ = 3 K_c α + T_a (the cell's shear
  modulus does not enter). Continuity of u_r and σ_rr at r = a with the outer condition written
  as A = κ B/b³ (κ = -1 fixed, κ = 4μ/(3K) free) gives

      B = -T_a a³ / [3K_c + 4μ + 3κ (K_c - K) a³/b³],     A = κ B/b³,     α = A + B/a³,

  and b → ∞ gives α = -T_a/(3K_c + 4μ), outside u_r = α a³/r².

The local log-slope of the displacement, d ln|u_r| / d ln r = (A r³ - 2B)/(A r³ + B), is -2 in the
infinite medium; a finite shell bends it: at r = b/3 with ν = 0.3 it is -55/26 = -2.115 (fixed) and
-1.934 (free).

Units: lengths in any one unit (u_r in it), moduli and stresses in kPa; ε dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from netfem.theory.hashin import bulk_modulus

OUTER = ("fixed", "free")


@dataclass(frozen=True)
class RadialField:
    """A radial field u_r = A r + B/r² for a ≤ r ≤ b, and u_r = α r inside r < a.

    Attributes
    ----------
    a, b : cell radius and outer radius of the shell (b = inf: infinite medium), length units.
    A : dimensionless;  B : length³.
    K, mu : matrix bulk and shear moduli [kPa].
    alpha : uniform strain inside the cell (the active cell; for a rigid cell -ε), dimensionless.
    sigma_inside : σ_rr = σ_θθ inside the cell [kPa] (NaN for a rigid cell).
    """

    a: float
    b: float
    A: float
    B: float
    K: float
    mu: float
    alpha: float
    sigma_inside: float = float("nan")

    def _r(self, r) -> np.ndarray:
        r = np.asarray(r, dtype=np.float64)
        if np.any(~(r > 0)):
            raise ValueError("r must be > 0")
        return r

    def u_r(self, r) -> np.ndarray:
        """Radial displacement at radius r (array), length units; α r inside the cell."""
        r = self._r(r)
        return np.where(r < self.a, self.alpha * r, self.A * r + self.B / r**2)

    def du_dr(self, r) -> np.ndarray:
        """d u_r / dr, dimensionless."""
        r = self._r(r)
        return np.where(r < self.a, self.alpha, self.A - 2.0 * self.B / r**3)

    def sigma_rr(self, r) -> np.ndarray:
        """Radial stress [kPa]: 3K A - 4μ B/r³ in the matrix, the uniform inside value in the cell."""
        r = self._r(r)
        return np.where(r < self.a, self.sigma_inside, 3.0 * self.K * self.A - 4.0 * self.mu * self.B / r**3)

    def sigma_tt(self, r) -> np.ndarray:
        """Hoop stress σ_θθ = σ_φφ [kPa]: 3K A + 2μ B/r³ in the matrix."""
        r = self._r(r)
        return np.where(r < self.a, self.sigma_inside, 3.0 * self.K * self.A + 2.0 * self.mu * self.B / r**3)

    def log_slope(self, r) -> np.ndarray:
        """Local decay exponent d ln|u_r| / d ln r = (A r³ - 2B)/(A r³ + B) in the matrix (-2 for b = ∞)."""
        r = self._r(r)
        x = r**3
        return (self.A * x - 2.0 * self.B) / (self.A * x + self.B)

    def displacement(self, X) -> np.ndarray:
        """Displacement vectors u = u_r(|X|) X/|X| at points X (n, 3), length units; 0 at the origin."""
        X = np.asarray(X, dtype=np.float64)
        r = np.linalg.norm(X, axis=-1)
        safe = np.where(r > 0, r, 1.0)
        ratio = np.where(r > 0, self.u_r(safe) / safe, 0.0)
        return X * ratio[..., None]


def _check(a, b, K, mu, outer):
    if not (math.isfinite(a) and a > 0):
        raise ValueError(f"the cell radius a must be > 0 and finite, got {a}")
    if not b > a:
        raise ValueError(f"the outer radius b must be > a = {a} (inf for the infinite medium), got {b}")
    if not (math.isfinite(K) and K > 0 and math.isfinite(mu) and mu > 0):
        raise ValueError(f"the moduli must be > 0 and finite, got K = {K}, mu = {mu}")
    if outer not in OUTER:
        raise ValueError(f"outer must be one of {OUTER}, got {outer!r}")


def _kappa(K, mu, outer) -> float:
    """The outer condition as A = κ B/b³ (b < ∞)."""
    return -1.0 if outer == "fixed" else 4.0 * mu / (3.0 * K)


def rigid_contraction(a: float, b: float, contraction: float, K: float, mu: float,
                      outer: str = "fixed") -> RadialField:
    """Rigid cell of radius a contracting radially by ε = ``contraction`` (u_r(a) = -ε a) in the shell a ≤ r ≤ b.

    ``b = math.inf``: the infinite medium (``outer`` then plays no role). Module docstring for the formulas.
    """
    a, b, eps, K, mu = float(a), float(b), float(contraction), float(K), float(mu)
    _check(a, b, K, mu, outer)
    if not math.isfinite(eps):
        raise ValueError(f"contraction must be finite, got {contraction}")
    if math.isinf(b):
        return RadialField(a=a, b=b, A=0.0, B=-eps * a**3, K=K, mu=mu, alpha=-eps)
    c = (a / b) ** 3
    if outer == "fixed":
        B = -eps * a**3 / (1.0 - c)
        A = -B / b**3
    else:
        B = -eps * a**3 / (1.0 + 4.0 * mu * c / (3.0 * K))
        A = 4.0 * mu * B / (3.0 * K * b**3)
    return RadialField(a=a, b=b, A=A, B=B, K=K, mu=mu, alpha=-eps)


def active_cell(a: float, b: float, T_a: float, K_cell: float, K: float, mu: float,
                outer: str = "fixed") -> RadialField:
    """Hookean cell (bulk modulus K_cell [kPa]) with active stress σ = C_c:ε + T_a I [kPa] in the shell a ≤ r ≤ b.

    T_a > 0 is contractile (the cell shrinks: α < 0). ``b = math.inf``: the infinite medium,
    α = -T_a/(3K_c + 4μ). Module docstring for the derivation.
    """
    a, b, T_a, K_c, K, mu = float(a), float(b), float(T_a), float(K_cell), float(K), float(mu)
    _check(a, b, K, mu, outer)
    if not (math.isfinite(K_c) and K_c > 0):
        raise ValueError(f"K_cell must be > 0 and finite, got {K_cell}")
    if not math.isfinite(T_a):
        raise ValueError(f"T_a must be finite, got {T_a}")
    if math.isinf(b):
        A, B = 0.0, -T_a * a**3 / (3.0 * K_c + 4.0 * mu)
    else:
        kappa = _kappa(K, mu, outer)
        c = (a / b) ** 3
        B = -T_a * a**3 / (3.0 * K_c + 4.0 * mu + 3.0 * kappa * (K_c - K) * c)
        A = kappa * B / b**3
    alpha = A + B / a**3  # continuity of u_r at r = a
    return RadialField(a=a, b=b, A=A, B=B, K=K, mu=mu, alpha=alpha, sigma_inside=3.0 * K_c * alpha + T_a)


def moduli(G: float, nu: float) -> tuple[float, float]:
    """(K, μ) [kPa] of an isotropic material with shear modulus G [kPa] and Poisson's ratio ν."""
    return bulk_modulus(G, nu), float(G)
