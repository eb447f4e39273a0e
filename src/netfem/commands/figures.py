"""``netfem figures``: the paper's figures from the study dataset (PNG + PDF)."""

from __future__ import annotations

import importlib
import logging
from pathlib import Path

import xarray as xr

from netfem.analysis.figures.style import save_figure

log = logging.getLogger("netfem.figures")

#: figure name → module of netfem.analysis.figures
FIGURES = {
    "fig3_stress_strain": "fig3_stress_strain",
    "fig4_moduli": "fig4_moduli",
    "fig_sweeps": "fig_sweeps",
}


def register(sub) -> None:
    p = sub.add_parser("figures", help="the paper's figures from the study dataset")
    p.add_argument("--study", default="results/study.nc", help="study dataset from `netfem aggregate`")
    p.add_argument("--results", default="results", help="results directory (run files for field maps)")
    p.add_argument("--out-dir", default="results/figures", help="directory for PNG and PDF files")
    p.add_argument("--only", nargs="+", choices=sorted(FIGURES), default=None, help="figures to make")
    p.set_defaults(func=run)


def run(args) -> int:
    path = Path(args.study)
    if not path.is_file():
        raise FileNotFoundError(f"study dataset not found: {path}")
    names = args.only or list(FIGURES)
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    for name in names:
        module = importlib.import_module(f"netfem.analysis.figures.{FIGURES[name]}")
        fig = module.plot(ds)
        if fig is None:
            raise ValueError(f"figure {name}: the study holds none of the cases it needs")
        for p in save_figure(fig, Path(args.out_dir) / name):
            log.info("wrote %s", p)
    return 0
