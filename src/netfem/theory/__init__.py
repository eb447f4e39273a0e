"""Closed-form composite theory (Hashin, Eqs. 6-7)."""

from netfem.theory.hashin import HashinModuli, hashin_rigid

__all__ = ["HashinModuli", "hashin_rigid"]
