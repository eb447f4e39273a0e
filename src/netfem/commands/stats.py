"""``netfem stats``: the paper's t-tests and ANOVA on the study dataset."""

from __future__ import annotations

import logging
from pathlib import Path

from netfem.commands._util import add_study_argument, load_study
from netfem.study import layout

log = logging.getLogger("netfem.stats")

TITLES = {
    "fig4": "Fig. 4 — rigid cell: ν* and E* of each cell fraction vs the 0 % case",
    "fig7": "Fig. 7 — network cell: ν* across stiffness ratios; compressible vs incompressible",
    "fig6b": "Fig. 6b — cell elements: ⟨Ω11⟩, ⟨Ω33⟩ compressible vs incompressible",
}


def register(sub) -> None:
    p = sub.add_parser("stats", help="statistics of the study (t-tests, ANOVA, Bonferroni, 95 %% CIs)")
    add_study_argument(p)
    p.add_argument("--out-dir", default=layout.under(layout.DEFAULT_RESULTS, layout.STATISTICS), help="directory for CSV and Markdown tables")
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.analysis.dataset import study_identity
    from netfem.analysis.study_statistics import study_tables
    from netfem.analysis.tables import markdown_table, write_table_csv
    from netfem.io import atomic_path

    from netfem.io import check_target

    ds = load_study(args.study)
    tables = study_tables(ds)
    out = Path(args.out_dir)
    for name in layout.STATISTICS_FILES.values():     # every table refused before any is written
        check_target(out / name)
    summary = tables.pop("summary")
    write_table_csv(summary, out / layout.STATISTICS_FILES["summary"])
    tests = [row for rows in tables.values() for row in rows]
    write_table_csv(tests or [{"test": "none", "reason": "no comparison possible with these cases"}],
                    out / layout.STATISTICS_FILES["tests"])
    parts = ["# Statistics of the study\n",
             "Means ± 95 % confidence intervals (t distribution); tests two-tailed. Each comparison is "
             "tested twice. The row whose role begins \"verdict\" is the paper's own test (§2.3: unpaired "
             "t-test, one-way ANOVA with Bonferroni on the pooled MSE, the runs of a case as independent "
             "samples, as in the paper's design of a different pool per run); it decides the findings. Beside "
             "it stands the test that respects this study's design: the cases of one seed draw their networks "
             "from the same pool, so their runs are paired and form a block (paired t-test, repeated-measures "
             "ANOVA). Pairing removes the between-pool variance, so the paired test finds small consistent "
             "differences significant; an unpaired test of positively correlated pairs is conservative. Effect "
             "sizes (Cohen's d, d_z, η², partial η²) with 95 % CIs.\n",
             "## Summary at the final step\n", markdown_table(summary)]
    for name, rows in tables.items():
        parts += [f"\n## {TITLES[name]}\n", markdown_table(rows)]
    parts.append("\n\\* p < 0.05; pairwise p after an ANOVA are Bonferroni-adjusted (the paper's: pooled MSE; "
                 "the design's: paired t-tests by seed).\n")
    parts.append(f"\n---\nMade by `netfem stats` from {study_identity(ds)}.\n")
    with atomic_path(out / layout.STATISTICS_FILES["markdown"]) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    log.info("wrote %s (%s): %d tests", out, ", ".join(layout.STATISTICS_FILES.values()), len(tests))
    return 0
