"""Closed forms: Hashin's composite moduli (Eqs. 6-7), the continuum matrices under uniaxial stress (Eqs. 8-9),
and Lamé's radial fields of a contracting cell in a spherical shell."""

from netfem.theory.hashin import HashinModuli, hashin_rigid
from netfem.theory.lame import RadialField, active_cell, rigid_contraction
from netfem.theory.uniaxial import uniaxial_hooke, uniaxial_neohookean

__all__ = ["HashinModuli", "RadialField", "active_cell", "hashin_rigid", "rigid_contraction", "uniaxial_hooke",
           "uniaxial_neohookean"]
