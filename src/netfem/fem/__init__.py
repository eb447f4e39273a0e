"""Hex8 total-Lagrangian finite elements: kernels, materials, assembly, Newton with cut-back.

Public API
----------
- :mod:`netfem.fem.hex8`: ``reference_gradients(nodes, hexes)``, ``deformation_gradients(u, hexes, dndx)``
- :mod:`netfem.fem.materials`: ``Material`` protocol, ``MaterialResponse``, ``Section``,
  ``Hooke``, ``NeoHookean``, ``cauchy_to_first_piola``, ``MaterialError``
- :mod:`netfem.fem.boundary`: ``Prescribed``, ``paper_bcs(mesh, rigid_cell)``, ``affine_bcs(mesh, F)``
- :mod:`netfem.fem.constraints`: ``CellPressure`` (Eq. 10), ``PrescribedCellStress`` (Eq. 10 with p = -T_a)
- :mod:`netfem.fem.loading`: ``FaceStretch``, ``CellContraction``, ``ActiveCellStress`` (what is prescribed where,
  and its ramp over the load steps)
- :mod:`netfem.fem.errors`: ``l2_error`` (verification against closed forms)
- :mod:`netfem.fem.assembly`: ``MechanicalProblem`` (+ ``GlobalConstraint`` extension point)
- :mod:`netfem.fem.solver`: ``solve_path``, ``newton``, ``NewtonOptions``, ``ConvergenceError``
- :mod:`netfem.fem.composite`: ``CompositeProbe``, ``moduli``
"""
