"""``netfem stats``: the paper's t-tests and ANOVA on the study dataset; for a contraction study
(netfem.study.config.study_kind) its per-run measures and the tests of its findings C1–C7."""

from __future__ import annotations

import logging
from pathlib import Path

from netfem.commands._util import add_results_argument, add_study_argument, load_study, results_of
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
    add_results_argument(p)
    p.add_argument("--out-dir", default=layout.under(layout.DEFAULT_RESULTS, layout.STATISTICS), help="directory for CSV and Markdown tables")
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.analysis.dataset import study_identity, study_kind_of
    from netfem.analysis.study_statistics import study_tables
    from netfem.analysis.tables import markdown_table, write_table_csv
    from netfem.io import atomic_path

    from netfem.io import check_target

    ds = load_study(args.study)
    out = Path(args.out_dir)
    for name in layout.STATISTICS_FILES.values():     # every table refused before any is written
        check_target(out / name)
    if study_kind_of(ds) == "contraction":
        return _contraction(ds, args, out)
    tables = study_tables(ds)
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


#: the columns of a contraction study's summary in Markdown, with their headers (the CSV has every column)
CONTRACTION_COLUMNS = {"case": "case", "seed": "seed", "n": "n", "n_se": "SE of n", "n_bins": "bins",
                       "omega_rr_near": "Ω_rr (a–2a)", "omega_rr_far": "Ω_rr (4a–8a)",
                       "traction_kPa": "traction (kPa)", "volume_ratio": "V/V0", "note": "note"}


def _contraction(ds, args, out: Path) -> int:
    """A contraction study's table per case and seed (the measures of its findings at the last step) and the
    t-tests of its findings."""
    from netfem.analysis.contraction_findings import evaluate_findings
    from netfem.analysis.contraction_study import ContractionStudy, summary_rows
    from netfem.analysis.dataset import study_identity
    from netfem.analysis.tables import markdown_table, write_table_csv
    from netfem.io import atomic_path

    study = ContractionStudy.from_study(ds, results_of(args))
    summary = summary_rows(study)
    tests = [t for r in evaluate_findings(study) for t in r["tests"]]
    if not summary:
        raise ValueError(f"{args.study}: the contraction study has no run")
    write_table_csv(summary, out / layout.STATISTICS_FILES["summary"])
    write_table_csv(tests or [{"test": "none", "reason": "no finding's test could be made with these runs"}],
                    out / layout.STATISTICS_FILES["tests"])
    shown = [{CONTRACTION_COLUMNS[k]: r[k] for k in CONTRACTION_COLUMNS} for r in summary]
    parts = ["# Statistics of the contraction study\n",
             "Per case and seed, at the last step: the decay exponent n of the direction-averaged u_r (least squares "
             "of ln|u_r| on ln r over 1.5 a ≤ r ≤ 5 a, geometric bins) with its regression standard error, the "
             "element-mean radial fiber alignment Ω_rr over a ≤ r ≤ 2 a and 4 a ≤ r ≤ 8 a (1/3: isotropic; network "
             "matrices only), the matrix's mean radial traction on a rigid cell (kPa) and the cell's V/V0. n/a: the "
             "case has no such quantity.\n", markdown_table(shown, columns=list(CONTRACTION_COLUMNS.values()))]
    if tests:
        parts += ["\n## The tests of the findings (docs/contraction-study)\n",
                  "Two-sided; the unit of replication is the seed; mean difference with its 95 % t-interval.\n",
                  markdown_table(tests, columns=["finding", "comparison", "test", "n_seeds", "mean", "reference",
                                                 "diff", "ci_low", "ci_high", "t", "df", "p_value"])]
    parts.append(f"\n---\nMade by `netfem stats` from {study_identity(ds)}.\n")
    with atomic_path(out / layout.STATISTICS_FILES["markdown"]) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    log.info("wrote %s (%s): %d runs, %d tests", out, ", ".join(layout.STATISTICS_FILES.values()), len(summary),
             len(tests))
    return 0
