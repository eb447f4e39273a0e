"""``netfem claims``: each finding of the paper, reproduced or not, as Markdown."""

from __future__ import annotations

import logging
from pathlib import Path

import xarray as xr

from netfem.analysis.claims import claims_markdown, evaluate_claims
from netfem.io import atomic_path

log = logging.getLogger("netfem.claims")


def register(sub) -> None:
    p = sub.add_parser("claims", help="check each finding of the paper against the study")
    p.add_argument("--study", default="results/study.nc")
    p.add_argument("--out", default="results/claims.md")
    p.set_defaults(func=run)


def run(args) -> int:
    path = Path(args.study)
    if not path.is_file():
        raise FileNotFoundError(f"study dataset not found: {path}")
    with xr.open_dataset(path) as ds:
        rows = evaluate_claims(ds.load())
    with atomic_path(args.out) as tmp:
        tmp.write_text(claims_markdown(rows), encoding="utf-8")
    for r in rows:
        log.info("%-20s %s", r["key"], r["verdict"])
    return 0
