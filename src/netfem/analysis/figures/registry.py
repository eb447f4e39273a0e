"""The figures by name (the paper's, and a contraction study's): which function draws each, and which figures a
study's cases support.

``FIGURES`` is what ``netfem figures`` can make; ``figures_for`` is which of them a study makes (the
workflow asks it which figure files to declare; each figure's function returns None without its cases,
and ``netfem figures`` refuses that). Both live here, beside the figure modules, because they must
change together with what those modules select from the study dataset. Where a figure's files go is
``netfem.study.layout.figure``.

Light to import (no plotting, no config validation at import): the Snakefile imports it to build the DAG
and ``netfem figures`` to build its command line.
"""

from __future__ import annotations

#: figure name → "module:function" of netfem.analysis.figures; each function takes (ds, results)
FIGURES = {
    "fig2_stress_maps_rigid": "fig2_stress_maps:plot_rigid",
    "fig2_stress_maps_rigid_shared_scale": "fig2_stress_maps:plot_rigid_shared_scale",
    "fig3_stress_strain": "fig3_stress_strain:plot",
    "fig4_moduli": "fig4_moduli:plot",
    "fig5_stress_maps_cell": "fig2_stress_maps:plot_deformable",
    "fig6a_rve_fibers": "fig6_orientation:plot_rve",
    "fig6b_orientation": "fig6_orientation:plot_omega",
    "fig7_poisson": "fig7_poisson:plot",
    "fig8_traction": "fig8_traction:plot",
    "fig9_cell_shape": "fig9_cell_shape:plot",
    "fig_bulk_cells": "fig_bulk_and_refinement:plot_bulk",
    "fig_bulk_modulus_sweep": "fig_bulk_modulus_sweep:plot",
    "fig_mesh_refinement": "fig_bulk_and_refinement:plot_refinement",
    "fig_sweeps": "fig_sweeps:plot",
    # a contraction study (docs/contraction-study)
    "fig_contraction_profiles": "fig_contraction:plot_profiles",
    "fig_contraction_alignment": "fig_contraction:plot_alignment",
    "fig_contraction_stress": "fig_contraction:plot_stress",
    "fig_contraction_traction": "fig_contraction:plot_traction",
}


def figures_for(config: dict, cases: list[str]) -> list[str]:
    """Names (keys of ``FIGURES``) of the figures that the ``cases`` of the validated ``config`` support,
    in the order the workflow lists them."""
    from netfem.study.cases import case_spec
    from netfem.study.config import study_kind

    specs = [case_spec(config, c) for c in cases]
    if study_kind(config) == "contraction":
        return _contraction_figures(specs)
    paper = [s for s in specs if not s.sweep and s.loading == "uniaxial"]
    names = []
    if any(s.cell in ("none", "rigid") for s in paper):
        names += ["fig3_stress_strain", "fig4_moduli"]
    if any(s.cell == "rigid" for s in paper):
        names += ["fig2_stress_maps_rigid", "fig2_stress_maps_rigid_shared_scale"]
    cells = [s for s in paper if s.cell == "network"]
    if cells:
        names += ["fig5_stress_maps_cell", "fig6a_rve_fibers", "fig6b_orientation", "fig7_poisson",
                  "fig8_traction", "fig9_cell_shape"]
    if any(s.cell_pressure == "bulk" for s in cells):
        names.append("fig_bulk_cells")
    same = lambda a, b: (a.A_cell_nN, a.A_matrix_nN, a.cell_pressure) == (b.A_cell_nN, b.A_matrix_nN, b.cell_pressure)
    if any(same(a, b) and a.mesh != b.mesh for a in cells for b in cells):
        names.append("fig_mesh_refinement")
    # the K_c sweep of the equal-stiffness cell (beyond the paper): sweep cases count, two moduli at least
    equal_bulk = {s.K_cell_kPa for s in specs if s.cell == "network" and s.cell_pressure == "bulk"
                  and s.A_cell_nN == s.A_matrix_nN and not s.eq5_correction}
    if len(equal_bulk) >= 2 and any(s.A_cell_nN == s.A_matrix_nN for s in cells):
        names.append("fig_bulk_modulus_sweep")
    if any(s.sweep for s in specs):
        names.append("fig_sweeps")
    return names


def _contraction_figures(specs) -> list[str]:
    """The figures of a contraction study's cases: the profiles and the tractions need a rigid contracting cell,
    the alignment one in the network matrix (the continua have no fibers)."""
    rigid = [s for s in specs if s.loading == "cell_contraction"]
    names = ["fig_contraction_profiles"] if rigid else []
    if any(s.matrix == "network" for s in rigid):
        names.append("fig_contraction_alignment")
    return names + (["fig_contraction_stress", "fig_contraction_traction"] if rigid else [])
