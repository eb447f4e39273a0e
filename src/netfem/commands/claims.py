"""``netfem claims``: each finding of the paper, reproduced or not, as Markdown."""

from __future__ import annotations

import logging
from pathlib import Path

from netfem.analysis.claims import claims_markdown, evaluate_claims
from netfem.commands._util import add_study_argument, load_study
from netfem.io import atomic_path

log = logging.getLogger("netfem.claims")


def register(sub) -> None:
    p = sub.add_parser("claims", help="check each finding of the paper against the study")
    add_study_argument(p)
    p.add_argument("--out", default="results/claims.md")
    p.set_defaults(func=run)


def run(args) -> int:
    rows = evaluate_claims(load_study(args.study))
    with atomic_path(args.out) as tmp:
        tmp.write_text(claims_markdown(rows), encoding="utf-8")
    for r in rows:
        log.info("%-20s %s", r["key"], r["verdict"])
    return 0
