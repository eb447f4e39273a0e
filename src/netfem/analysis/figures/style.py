"""Shared look of the figures: print-readable sizes, one colour per model."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from netfem.io import atomic_path, check_target  # noqa: E402

MATRIX_COLOURS = {"linear": "#1f77b4", "neohookean": "#2ca02c", "network": "#d62728"}
#: Neo-Hookean dashed: it lies on top of the linear curve in most plots.
MATRIX_LINES = {"linear": "-", "neohookean": "--", "network": "-"}
MATRIX_LABELS = {"linear": "linear elastic", "neohookean": "Neo-Hookean", "network": "fiber network"}
PRESSURE_LABELS = {"none": "compressible", "incompressible": "incompressible", "bulk": "finite bulk modulus"}

RC = {
    "font.size": 9, "axes.labelsize": 9, "axes.titlesize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "lines.linewidth": 1.4, "savefig.dpi": 200,
    "axes.spines.top": False, "axes.spines.right": False, "pdf.fonttype": 42,
}


def figure(width_in: float = 7.0, height_in: float = 2.6, ncols: int = 1, nrows: int = 1, **kw):
    with plt.rc_context(RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=(width_in, height_in), squeeze=False,
                                 layout="constrained", **kw)
    return fig, axes


def save_figure(fig, targets: dict[str, str | Path], source: str | None = None) -> list[Path]:
    """Write the figure in each format of ``targets`` (format → file: ``{"png": ..., "pdf": ...}``, the
    files of ``netfem.study.layout.figure``) atomically; close the figure. ``source``: what the figure was made
    from (netfem.analysis.dataset.study_identity), kept in the file's metadata (PNG ``Source``, PDF
    ``Subject``)."""
    paths = []
    for target in targets.values():      # every format refused before any is written
        check_target(target)
    with plt.rc_context(RC):
        for ext, target in targets.items():
            target = Path(target)
            with atomic_path(target) as tmp:
                # no creation date in the PDF: same inputs, byte-identical files
                meta = {"CreationDate": None} if ext == "pdf" else {}
                if source is not None:
                    meta["Subject" if ext == "pdf" else "Source"] = source
                fig.savefig(tmp, format=ext, metadata=meta)
            paths.append(target)
    plt.close(fig)
    return paths
