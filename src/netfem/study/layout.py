"""Where every file of a study lives: the one place that spells the layout of a results directory.

Every function returns a path *relative to the results directory* (the config's ``results_dir``:
``results`` for the paper's study, ``results/ci`` for the reduced one) as a POSIX string, so that the
same value serves as a Snakemake pattern (``pool("{seed}")`` → ``networks/pool-{seed}.nc``) and, joined
to a directory with :func:`under`, as a file name for the commands. The arguments default to the
wildcard of the workflow's rules (``{case}``, ``{seed}``, ``{mesh}``).

::

    meshes/{mesh}.msh, .vtu                     netfem mesh            (rule mesh)
    networks/pool-{seed}.nc                     netfem pool            (rule network_pool)
    figures/network_pools.png, .json            netfem pool-stats      (rule pool_stats)
    logs/numba_cache.json                       netfem warmup          (rule numba_cache)
    calibration/runs/{case}/seed-{seed}.nc      netfem run             (rule calibration_run)
    calibration/fiber_scale.json                netfem calibrate       (rule calibrate)
    runs/{case}/seed-{seed}.nc, .xdmf           netfem run             (rules run_case, run_constitutive)
        beside a run: {run}.checkpoint.npz while it runs (netfem.study.checkpoint)
    study.nc                                    netfem aggregate       (rule aggregate)
    statistics/summary.csv, tests.csv, statistics.md   netfem stats   (rule statistics)
    figures/{figure}.png, .pdf                  netfem figures         (rule figures)
    claims.md                                   netfem claims          (rule claims)
    logs/{rule}[/{job}].log, benchmarks/{rule}[/{job}].tsv            (every rule)

Which figures a study makes (and so which ``figures/`` files it has) is the figures' business
(``netfem.analysis.figures.registry``); this module only says where a figure of a given name goes.

No I/O and no heavy imports: the Snakefile imports it before any job runs.
"""

from __future__ import annotations

import re
from pathlib import Path

#: The results directory when neither a config nor a command line names one (the config's default).
DEFAULT_RESULTS = "results"
# The directories of the results directory.
MESHES = "meshes"
NETWORKS = "networks"
CALIBRATION = "calibration"
RUNS = "runs"
STATISTICS = "statistics"
FIGURES = "figures"
LOGS = "logs"
BENCHMARKS = "benchmarks"


def under(results: str | Path, relative: str) -> str:
    """``relative`` (a path of this module) inside the results directory ``results``:
    ``{results}/{relative}``, the string the workflow's rules match files by."""
    return f"{results}/{relative}"


# -- inputs of the runs ------------------------------------------------------------------------------------


def mesh_file(name: str = "{mesh}", ext: str = "msh") -> str:
    """The file name of a mesh in the meshes directory (``netfem mesh --out-dir``)."""
    return f"{name}.{ext}"


def mesh(name: str = "{mesh}", ext: str = "msh") -> str:
    """A mesh of ``netfem mesh``: ``.msh`` (gmsh, what the runs read) or ``.vtu`` (ParaView)."""
    return f"{MESHES}/{mesh_file(name, ext)}"


def pool_name(seed: int | str = "{seed}") -> str:
    """The stem of a seed's network pool (also names its log and benchmark)."""
    return f"pool-{seed}"


def pool(seed: int | str = "{seed}") -> str:
    """The network pool of one seed (``netfem pool``), shared by every network case of that seed."""
    return f"{NETWORKS}/{pool_name(seed)}.nc"


def pool_stats(ext: str = "png") -> str:
    """The pools' statistics (``netfem pool-stats``): the figure (``png``) and its summary (``json``)."""
    return f"{FIGURES}/network_pools.{ext}"


def numba_cache() -> str:
    """The record of the Numba warm-up that every run waits for (``netfem warmup``)."""
    return f"{LOGS}/numba_cache.json"


# -- runs ----------------------------------------------------------------------------------------------------

def _seed_stem(seed: int | str) -> str:
    return f"seed-{seed}"


def run_name(case: str = "{case}", seed: int | str = "{seed}") -> str:
    """A run's name, ``{case}/seed-{seed}``: its file below ``runs/`` and its log and benchmark."""
    return f"{case}/{_seed_stem(seed)}"


def run(case: str = "{case}", seed: int | str = "{seed}", ext: str = "nc") -> str:
    """A run of the study (``netfem run``): ``.nc``, and for a meshed run its ParaView series ``.xdmf``."""
    return f"{RUNS}/{run_name(case, seed)}.{ext}"


def calibration_run(case: str = "{case}", seed: int | str = "{seed}") -> str:
    """A reference run of the calibration case at the reference fiber volume fraction."""
    return f"{CALIBRATION}/{RUNS}/{run_name(case, seed)}.nc"


def fiber_scale() -> str:
    """The fiber-scale calibration (``netfem calibrate``): the φ of every calibrated network run."""
    return f"{CALIBRATION}/fiber_scale.json"


_RUN_FILE = re.compile(_seed_stem(r"(?P<seed>\d+)") + r"\.nc")


def run_seed(path: str | Path) -> int | None:
    """The seed a run file's name gives (``seed-{seed}.nc``, as :func:`run` and :func:`calibration_run`
    name them), else None."""
    named = _RUN_FILE.fullmatch(Path(path).name)
    return None if named is None else int(named["seed"])


def parse_run(path: str | Path) -> tuple[str, int] | None:
    """``(case, seed)`` of a run file named as :func:`run` or :func:`calibration_run` name it
    (``…/{case}/seed-{seed}.nc``, in any directory), else None: the inverse of :func:`run_name`."""
    path = Path(path)
    seed = run_seed(path)
    return None if seed is None or not path.parent.name else (path.parent.name, seed)


def paraview_series(run_file: str | Path) -> Path:
    """The ParaView time series beside a run file: the same name with ``.xdmf``."""
    return Path(run_file).with_suffix(".xdmf")


def checkpoint(run_file: str | Path) -> Path:
    """The checkpoint beside a run file while it runs, ``{run}.checkpoint.npz``."""
    run_file = Path(run_file)
    return run_file.with_name(run_file.name + ".checkpoint.npz")


# -- analysis ------------------------------------------------------------------------------------------------

#: The files of ``netfem stats`` in the statistics directory, by role.
STATISTICS_FILES = {"summary": "summary.csv", "tests": "tests.csv", "markdown": "statistics.md"}
#: The formats ``netfem figures`` writes every figure in (PNG for the report, PDF for print).
FIGURE_FORMATS = ("png", "pdf")


def study() -> str:
    """The study dataset: every run in one file (``netfem aggregate``)."""
    return "study.nc"


def statistics(role: str) -> str:
    """A table of ``netfem stats``, by role: ``summary``, ``tests`` or ``markdown``."""
    return f"{STATISTICS}/{STATISTICS_FILES[role]}"


def figure_file(name: str, ext: str = "png") -> str:
    """The file name of a figure in the figures directory (``netfem figures --out-dir``)."""
    return f"{name}.{ext}"


def figure(name: str, ext: str = "png") -> str:
    """A figure of ``netfem figures`` (its name a key of ``netfem.analysis.figures.registry.FIGURES``)."""
    return f"{FIGURES}/{figure_file(name, ext)}"


def claims() -> str:
    """The paper's findings, reproduced or not (``netfem claims``)."""
    return "claims.md"


# -- bookkeeping of the workflow's jobs ----------------------------------------------------------------------

def log(rule: str, job: str | None = None) -> str:
    """The log of a job of ``rule``: ``logs/{rule}.log`` for a rule with one job, else
    ``logs/{rule}/{job}.log`` (``job``: the job's name, e.g. :func:`run_name` or :func:`pool_name`)."""
    return f"{LOGS}/{rule}.log" if job is None else f"{LOGS}/{rule}/{job}.log"


def benchmark(rule: str, job: str | None = None) -> str:
    """The Snakemake benchmark (wall time, memory) of a job of ``rule``, named as :func:`log` names logs."""
    return f"{BENCHMARKS}/{rule}.tsv" if job is None else f"{BENCHMARKS}/{rule}/{job}.tsv"
