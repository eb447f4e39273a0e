"""The material interface of the finite-element code.

A *material* turns deformation gradients at a fixed set of Gauss points into
stresses and consistent tangents. The finite-element problem
(:class:`netfem.fem.assembly.MechanicalProblem`) owns a list of
:class:`Section` s (a material and the elements it fills); at every Newton
iterate it calls, for each section,

``response = section.material.evaluate(F, tangent=True)``

with ``F`` of shape ``(n_points, 3, 3)`` for the section's Gauss points, always
the same points in the same order: element-major in the order of
``section.elements``, Gauss point-minor (``netfem.fem.hex8`` order), i.e.
point ``p = 8 * k + g`` is Gauss point ``g`` of element ``section.elements[k]``.

The Newton loop then calls ``accept()`` on every material when a load step
(or cut-back sub-step) has converged, and ``reject()`` when it abandons one.
A stateless continuum law ignores both. A stateful material (the fiber-network
RVE, netfem.fem.materials.network) keeps, per point, an *accepted* state (the last converged
step) and a *trial* state (the last ``evaluate``): ``evaluate`` warm-starts
from the trial state ("sticky" branch, docs/science.md, "FE² coupling"), ``accept`` copies trial →
accepted, ``reject`` copies accepted → trial.

Optional: a material may define ``converged_state_error() -> str | None``;
after a Newton solve has converged the problem asks it, and a returned reason
(e.g. "RVE 12 at a saddle point") makes the solve count as failed (reject,
cut back), so such a state is never accepted.

Units: stresses and tangents in kPa; F dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


class MaterialError(ArithmeticError):
    """A material cannot evaluate the given F (e.g. J ≤ 0, an RVE that fails).

    The Newton loop treats it as a failed iteration and cuts the load step
    back. ``points`` holds the offending point indices of the section (the
    problem translates them to element and Gauss point for the message).
    """

    def __init__(self, message: str, points: np.ndarray | None = None):
        super().__init__(message)
        self.points = None if points is None else np.asarray(points, dtype=np.int64)


@dataclass(frozen=True)
class MaterialResponse:
    """What a material returns for ``n`` Gauss points.

    Attributes
    ----------
    P : (n, 3, 3) float64
        First Piola–Kirchhoff stress P_iJ [kPa] (P = J σ F⁻ᵀ), the stress of
        the total-Lagrangian weak form.
    dPdF : (n, 3, 3, 3, 3) float64 or None
        Consistent tangent A_iJkL = ∂P_iJ/∂F_kL [kPa]; None when
        ``evaluate(..., tangent=False)`` was asked.
    sigma : (n, 3, 3) float64
        Cauchy stress [kPa] for output (for a small-strain law, the
        small-strain stress itself).
    """

    P: np.ndarray
    dPdF: np.ndarray | None
    sigma: np.ndarray


@runtime_checkable
class Material(Protocol):
    """Protocol every material follows (see the module docstring for the call order).

    Attributes
    ----------
    name : str
    small_strain : bool
        True for a small-strain law (Hooke, Eq. 8): the problem is linear,
        composite stresses are reported over undeformed areas.
    """

    name: str
    small_strain: bool

    def evaluate(self, F: np.ndarray, tangent: bool = True) -> MaterialResponse:
        """Stress (and tangent) at the section's points for F of shape (n_points, 3, 3)."""
        ...

    def accept(self) -> None:
        """The last evaluated state belongs to a converged step: make it the base state."""
        ...

    def reject(self) -> None:
        """Abandon every evaluation since the last ``accept`` (roll back to it)."""
        ...


class StatelessMaterial:
    """Base class of continuum laws: no internal state, ``accept``/``reject`` are no-ops."""

    name = "stateless"
    small_strain = False

    def accept(self) -> None:  # nothing to commit
        pass

    def reject(self) -> None:  # nothing to roll back
        pass


@dataclass(frozen=True)
class Section:
    """A material and the elements it fills.

    Attributes
    ----------
    material : Material
    elements : (k,) int64
        Element indices of the mesh; Gauss points of these elements are the
        material's points, element-major (see module docstring).
    region : str
        A label for messages and outputs ("matrix", "cell").
    """

    material: Material
    elements: np.ndarray
    region: str = "matrix"

    def __post_init__(self):
        el = np.ascontiguousarray(self.elements, dtype=np.int64)
        if el.ndim != 1:
            raise ValueError(f"Section.elements must be 1-D, got shape {el.shape}")
        if len(np.unique(el)) != len(el):
            raise ValueError(f"Section '{self.region}': elements listed twice")
        object.__setattr__(self, "elements", el)
        if not isinstance(self.material, Material):
            raise ValueError(
                f"Section '{self.region}': {type(self.material).__name__} does not follow the "
                "Material protocol (name, small_strain, evaluate, accept, reject)"
            )


def check_F(F: np.ndarray) -> np.ndarray:
    """Validate and normalise deformation gradients to a C-contiguous (n, 3, 3) float64 array."""
    F = np.ascontiguousarray(F, dtype=np.float64)
    if F.ndim != 3 or F.shape[1:] != (3, 3):
        raise ValueError(f"F must have shape (n, 3, 3), got {F.shape}")
    if not np.all(np.isfinite(F)):
        raise MaterialError("F contains non-finite values", np.nonzero(~np.isfinite(F).all(axis=(1, 2)))[0])
    return F


def isotropic_constants(G_kPa: float, nu: float) -> tuple[float, float, float]:
    """(G, ν, λ) of an isotropic law given its shear modulus G [kPa] and Poisson's ratio ν, with
    λ = 2Gν/(1 - 2ν) [kPa]; ``ValueError`` unless G > 0 and -1 < ν < 1/2."""
    if not G_kPa > 0:
        raise ValueError(f"G_kPa must be > 0, got {G_kPa}")
    if not -1.0 < nu < 0.5:
        raise ValueError(f"nu must lie in (-1, 0.5), got {nu}")
    G, nu = float(G_kPa), float(nu)
    return G, nu, 2.0 * G * nu / (1.0 - 2.0 * nu)
