"""A copy of the workflow to run Snakemake in, so that no test run writes into the repository.

Used by the tests that run or dry-run the workflow (tests/test_workflow.py, test_layout.py,
test_resources.py, test_config.py, test_slurm.py).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


def copy_workflow(work: Path, config: bool = True) -> Path:
    """workflow/ (with its Snakefile) and, with ``config``, config/ into ``work`` → ``work``.

    The config schema is a symlink into src/, so src is linked beside them to keep its relative target valid.
    """
    work.mkdir(parents=True, exist_ok=True)
    shutil.copytree(REPO / "workflow", work / "workflow", symlinks=True)
    if config:
        shutil.copytree(REPO / "config", work / "config")
    (work / "src").symlink_to(REPO / "src")
    return work


def dry_run(work: Path, configfile: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``snakemake -n -j1 --configfile <configfile> [args]`` in ``work`` (its output captured as text)."""
    return subprocess.run([str(SNAKEMAKE), "-n", "-j1", "--configfile", configfile, *args], cwd=work,
                          capture_output=True, text=True, timeout=timeout)
