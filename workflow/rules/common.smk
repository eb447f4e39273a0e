# Shared helpers of the rules: the study plan, where its files go (netfem.study.layout), resource estimates.

import json
import os
import re
import shlex
import sys
from pathlib import Path

from netfem.analysis.figures.registry import figures_for
from netfem.study import layout, resources
from netfem.study.cases import (calibration_case, case_seeds, case_spec, mesh_spec, meshes_needed,
                                reference_spec, requested_cases)
from netfem.study.config import study_kind
from netfem.study.lineage import run_input_paths

# Rules call the `netfem` of the interpreter that runs Snakemake (the venv's).
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")

RESULTS = config["results_dir"]


# Every path of the study is a netfem.study.layout path inside RESULTS; rules spell none themselves.
def result(relative):
    """A path of netfem.study.layout (a Snakemake pattern if it holds wildcards) inside this study's RESULTS."""
    return layout.under(RESULTS, relative)


def log_of(rule, job=None):
    """The log of a job of ``rule`` (``job``: its name, e.g. layout.run_name(); None for a rule with one job)."""
    return result(layout.log(rule, job))


def benchmark_of(rule, job=None):
    """The Snakemake benchmark file of a job of ``rule``, named as log_of names its log."""
    return result(layout.benchmark(rule, job))


def caption(relative):
    """The report caption of the output ``relative`` (a layout path): workflow/report/{its stem}.rst."""
    return f"../report/{Path(relative).stem}.rst"


CASES = requested_cases(config)
# The validated configuration as one shell word, for rules that need all of it — without `run` (how runs
# are computed, e.g. the thread count, changes no number, so it must not rerun the analysis).
CONFIG_JSON = shlex.quote(json.dumps({k: v for k, v in config.items() if k != "run"}, sort_keys=True))
RUNS = [result(layout.run(case, seed)) for case in CASES for seed in case_seeds(config, case)]
POOLS = [result(layout.pool(seed)) for seed in config["seeds"]]
POOL_SIZE = config["network"]["pool_size"]
STUDY = result(layout.study())
# The paper's study or a contraction study (netfem.study.config.study_kind): a contraction study's claims and
# statistics measure the run files (displacements, orientation tensors), so those rules read them too.
STUDY_KIND = study_kind(config)
ANALYSIS_RUNS = RUNS if STUDY_KIND == "contraction" else []
# Cases with a mesh write a ParaView series beside the .nc (rule run_case); the constitutive-law cases
# do not (rule run_constitutive). Regexes of the case names ("$^" matches none).
_alternatives = lambda names: "|".join(re.escape(n) for n in names) or "$^"
MESHED_CASES = _alternatives([c for c in config["cases"] if case_spec(config, c).mesh is not None])
MESHLESS_CASES = _alternatives([c for c in config["cases"] if case_spec(config, c).mesh is None])
# The paper's meshes (gmsh, rule mesh) and the far-field boxes of a contracting cell (rule mesh_large_box).
CELL_IN_BOX_MESHES = _alternatives([m for m in config["meshes"] if mesh_spec(config, m).geometry == "cell_in_box"])
LARGE_BOX_MESHES = _alternatives([m for m in config["meshes"] if mesh_spec(config, m).geometry == "large_box"])
# The fiber-scale calibration (netfem.study.calibration): reference runs of CALIBRATION_CASE at the
# reference φ, one per seed, give the φ that every calibrated network run reads from FIBER_SCALE.
CALIBRATION_CASE = calibration_case(config)
FIBER_SCALE = result(layout.fiber_scale())
CALIBRATION_FILES = [FIBER_SCALE] if CALIBRATION_CASE else []  # what a calibrated study reads
CALIBRATION_RUNS = ([result(layout.calibration_run(CALIBRATION_CASE, seed)) for seed in config["seeds"]]
                    if CALIBRATION_CASE else [])
# The figures the requested cases support (netfem.analysis.figures.registry: the figures' own knowledge).
FIGURES = figures_for(config, CASES)


def figure_outputs(names):
    """The files of the figures ``names``: ``png`` (in the report, with its caption) and ``pdf``."""
    return {"png": [report(result(layout.figure(n, "png")), caption=caption(layout.figure(n)), category="Figures")
                    for n in names],
            "pdf": [result(layout.figure(n, "pdf")) for n in names]}


def all_targets():
    return (
        RUNS
        + [STUDY, result(layout.statistics("tests")), result(layout.claims())]
        + [result(layout.figure(name)) for name in FIGURES]
        + [result(layout.pool_stats("png"))]
        + CALIBRATION_FILES
        + [result(layout.mesh(mesh)) for mesh in sorted(config["meshes"])]
        + POOLS
    )


def mesh_elements(name):
    return resources.mesh_elements(config, name)


def mesh_number(key):
    """A number of the mesh's spec as a param: plain numbers, so that Snakemake records them and reruns on a change."""
    return lambda w: getattr(mesh_spec(config, w.mesh), key)


# Resource requests derived from the case (netfem.study.resources: formulas and their calibration).
def run_mem_mb(w):
    return resources.run_mem_mb(config, w.case)


def run_runtime_min(w):
    return resources.run_runtime_min(config, w.case)


def run_priority(w):
    return resources.run_priority(config, w.case)


def run_threads(w):
    return resources.run_threads(config, w.case)


# Every run waits for the kernels to be compiled once (rule numba_cache); ancient(): a later warm-up never
# makes a finished run look out of date.
NUMBA_CACHE = ancient(result(layout.numba_cache()))


def reference_mesh(w):
    """The mesh of the calibration case's reference runs."""
    return result(layout.mesh(reference_spec(config).mesh))


def run_inputs(w):
    # the mesh, pool and calibration a run is made from (what `netfem aggregate` checks it against)
    return {"numba_cache": NUMBA_CACHE, **run_input_paths(config, w.case, w.seed, RESULTS)}


def run_options(w, input):
    opts = [f"--mesh-file {input.mesh}"] if "mesh" in input.keys() else []
    if "pool" in input.keys():
        opts.append(f"--pool {input.pool}")
    if "fiber_scale" in input.keys():
        opts.append(f"--fiber-scale {input.fiber_scale}")
    return " ".join(opts)
