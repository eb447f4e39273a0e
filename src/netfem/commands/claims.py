"""``netfem claims``: each finding of the study, reproduced or not, as Markdown: the paper's claims for the paper's
study, the findings C1–C7 (docs/contraction-study) for a contraction study (netfem.study.config.study_kind)."""

from __future__ import annotations

import logging
from pathlib import Path

from netfem.commands._util import add_results_argument, add_study_argument, load_study, results_of
from netfem.study import layout

log = logging.getLogger("netfem.claims")


def register(sub) -> None:
    p = sub.add_parser("claims", help="check each finding of the paper (or of a contraction study) against the study")
    add_study_argument(p)
    add_results_argument(p)
    p.add_argument("--out", default=layout.under(layout.DEFAULT_RESULTS, layout.claims()))
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.analysis.claims import (claims_markdown, eq5_effect_rows, eq5_markdown, evaluate_claims,
                                        sensitivity_rows)
    from netfem.analysis.dataset import study_identity, study_kind_of
    from netfem.analysis.robustness import sensitivity_markdown
    from netfem.io import atomic_path

    ds = load_study(args.study)
    if study_kind_of(ds) == "contraction":
        return _contraction(ds, args)
    rows = evaluate_claims(ds)
    sensitivity = sensitivity_rows(ds)
    eq5 = eq5_effect_rows(ds)
    with atomic_path(args.out) as tmp:
        tmp.write_text(claims_markdown(rows) + sensitivity_markdown(sensitivity) + eq5_markdown(eq5)
                       + f"\n---\nMade by `netfem claims` from {study_identity(ds)}.\n", encoding="utf-8")
    for r in sensitivity:
        log.info("%-20s moves with the calibration target: %s", r["key"],
                 "; ".join(f"{v} {a:.3f}-{b:.3f} kPa" for a, b, v in r["segments"]))
    for r in eq5:
        log.info("Eq. (5) correction, %s vs %s: sigma11 %+.2f %%, nu* %+.2f %%", r["case"], r["reference"],
                 100 * r["sigma11_rel_change"], 100 * r["nu_rel_change"])
    for r in rows:
        log.info("%-20s %s", r["key"], r["verdict"])
    return 0


def _contraction(ds, args) -> int:
    """The findings C1–C7 of a contraction study (their measures read the run files beside the study)."""
    from netfem.analysis.contraction_findings import evaluate_findings, findings_markdown
    from netfem.analysis.contraction_study import ContractionStudy
    from netfem.analysis.dataset import study_identity
    from netfem.io import atomic_path

    rows = evaluate_findings(ContractionStudy.from_study(ds, results_of(args)))
    with atomic_path(args.out) as tmp:
        tmp.write_text(findings_markdown(rows) + f"\n---\nMade by `netfem claims` from {study_identity(ds)}.\n",
                       encoding="utf-8")
    for r in rows:
        log.info("%-4s %s", r["id"], r["verdict"])
    return 0
