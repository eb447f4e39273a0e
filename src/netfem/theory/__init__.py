"""Closed forms: Hashin's composite moduli (Eqs. 6-7) and the continuum matrices under uniaxial stress (Eqs. 8-9)."""

from netfem.theory.hashin import HashinModuli, hashin_rigid
from netfem.theory.uniaxial import uniaxial_hooke, uniaxial_neohookean

__all__ = ["HashinModuli", "hashin_rigid", "uniaxial_hooke", "uniaxial_neohookean"]
