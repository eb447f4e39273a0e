"""``netfem figures``: the paper's figures from the study dataset (PNG + PDF)."""

from __future__ import annotations

import importlib
import logging
from pathlib import Path

from netfem.commands._util import add_study_argument, load_study

log = logging.getLogger("netfem.figures")
logging.getLogger("fontTools").setLevel(logging.WARNING)  # PDF font subsetting chatter

#: figure name → "module:function" of netfem.analysis.figures; each function takes (ds, results)
FIGURES = {
    "fig2_stress_maps_rigid": "fig2_stress_maps:plot_rigid",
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
}


def register(sub) -> None:
    p = sub.add_parser("figures", help="the paper's figures from the study dataset")
    add_study_argument(p)
    p.add_argument("--results", default="results", help="results directory (run files for field maps)")
    p.add_argument("--out-dir", default="results/figures", help="directory for PNG and PDF files")
    p.add_argument("--only", nargs="+", choices=sorted(FIGURES), default=None, help="figures to make")
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.analysis.figures.style import save_figure

    names = args.only or list(FIGURES)
    ds = load_study(args.study)
    for name in names:
        module_name, function = FIGURES[name].split(":")
        module = importlib.import_module(f"netfem.analysis.figures.{module_name}")
        fig = getattr(module, function)(ds, args.results)
        if fig is None:
            raise ValueError(f"figure {name}: the study holds none of the cases it needs")
        for p in save_figure(fig, Path(args.out_dir) / name):
            log.info("wrote %s", p)
    return 0
