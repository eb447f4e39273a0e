"""The reduced contraction study runs end to end through Snakemake (config/ci-contraction.yaml).

The same DAG as config/contraction.yaml's (docs/contraction-study) in a temporary copy of the workflow: meshes, pools,
runs, the study dataset, and the study's own analysis: claims.md with the findings C1–C7, the statistics tables and
the contraction figures, none of the paper's. Measured: 104 s and 111 s on 2 cores loaded by other jobs (load 5-6),
~70 s of it the runs.
"""

import subprocess

import pytest
from workflow_copy import SNAKEMAKE, copy_workflow

from netfem.analysis.figures.registry import figures_for
from netfem.study.cases import case_seeds, requested_cases
from netfem.study.config import load_config


@pytest.mark.workflow
def test_the_reduced_contraction_study_runs_end_to_end(tmp_path, repo_root):
    work = copy_workflow(tmp_path / "ci-contraction")
    proc = subprocess.run([str(SNAKEMAKE), "-j2", "--configfile", "config/ci-contraction.yaml", "--show-failed-logs"],
                          cwd=work, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        pytest.fail(f"reduced contraction workflow failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    cfg = load_config(repo_root / "config" / "ci-contraction.yaml")
    results = work / cfg["results_dir"]
    for case in requested_cases(cfg):
        for seed in case_seeds(cfg, case):
            assert (results / "runs" / case / f"seed-{seed}.nc").stat().st_size > 0
    claims = (results / "claims.md").read_text(encoding="utf-8")
    rows = [line.split("|") for line in claims.splitlines() if line.startswith("| C")]
    assert [r[1].strip() for r in rows] == [f"C{i}" for i in range(1, 8)]
    assert all(r[-2].strip() in ("reproduced", "not reproduced", "measured", "not evaluable") for r in rows)
    for name in ("summary.csv", "tests.csv", "statistics.md"):
        assert (results / "statistics" / name).stat().st_size > 0
    figures = sorted(p.stem for p in (results / "figures").glob("fig*.png"))
    assert figures == sorted(figures_for(cfg, requested_cases(cfg))) == [
        "fig_contraction_alignment", "fig_contraction_profiles", "fig_contraction_stress", "fig_contraction_traction"]
    # a second run has nothing to do
    again = subprocess.run([str(SNAKEMAKE), "-n", "-j2", "--configfile", "config/ci-contraction.yaml"], cwd=work,
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr, again.stdout[-2000:]
