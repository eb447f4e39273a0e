"""``netfem figures``: the study's figures (the paper's, or a contraction study's) from the study dataset and its
run files (PNG + PDF)."""

from __future__ import annotations

import importlib
import logging
from pathlib import Path

from netfem.analysis.figures.registry import FIGURES
from netfem.commands._util import add_study_argument, load_study
from netfem.study import layout

log = logging.getLogger("netfem.figures")
logging.getLogger("fontTools").setLevel(logging.WARNING)  # PDF font subsetting chatter

def register(sub) -> None:
    p = sub.add_parser("figures", help="the figures of the study (the paper's or a contraction study's)")
    add_study_argument(p)
    p.add_argument("--results", default=layout.DEFAULT_RESULTS, help="results directory (run files for field maps)")
    p.add_argument("--out-dir", default=layout.under(layout.DEFAULT_RESULTS, layout.FIGURES),
                   help="directory for PNG and PDF files")
    p.add_argument("--only", nargs="+", choices=sorted(FIGURES), default=None, help="figures to make")
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.analysis.dataset import study_identity
    from netfem.analysis.figures.style import save_figure

    names = args.only or list(FIGURES)
    ds = load_study(args.study)
    for name in names:
        module_name, function = FIGURES[name].split(":")
        module = importlib.import_module(f"netfem.analysis.figures.{module_name}")
        fig = getattr(module, function)(ds, args.results)
        if fig is None:
            raise ValueError(f"figure {name}: the study holds none of the cases it needs")
        for p in save_figure(fig, {ext: Path(args.out_dir) / layout.figure_file(name, ext)
                                   for ext in layout.FIGURE_FORMATS}, source=f"netfem figures: {study_identity(ds)}"):
            log.info("wrote %s", p)
    return 0
