"""Materials of the finite-element code: the interface and the continuum laws (Eqs. 8-9)."""

from netfem.fem.materials.base import (
    Material, MaterialError, MaterialResponse, Section, StatelessMaterial,
)
from netfem.fem.materials.conversion import cauchy_to_first_piola
from netfem.fem.materials.hooke import Hooke
from netfem.fem.materials.neohookean import NeoHookean

__all__ = [
    "Hooke", "Material", "MaterialError", "MaterialResponse", "NeoHookean", "Section",
    "StatelessMaterial", "cauchy_to_first_piola",
]
