# Shared helpers of the rules: study plan, resource estimates.

import json
import os
import re
import shlex
import sys
from pathlib import Path

from netfem.study import resources
from netfem.study.cases import (calibration_case, case_seeds, case_spec, mesh_spec, meshes_needed,
                                reference_spec, requested_cases)

# Rules call the `netfem` of the interpreter that runs Snakemake (the venv's).
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")

RESULTS = config["results_dir"]
CASES = requested_cases(config)
# The validated configuration as one shell word, for rules that need all of it — without `run` (how runs
# are computed, e.g. the thread count, changes no number, so it must not rerun the analysis).
CONFIG_JSON = shlex.quote(json.dumps({k: v for k, v in config.items() if k != "run"}, sort_keys=True))
RUNS = [
    f"{RESULTS}/runs/{case}/seed-{seed}.nc" for case in CASES for seed in case_seeds(config, case)
]
# Cases with a mesh write a ParaView series beside the .nc (rule run_case); the constitutive-law cases
# do not (rule run_constitutive). Regexes of the case names ("$^" matches none).
_alternatives = lambda names: "|".join(re.escape(n) for n in names) or "$^"
MESHED_CASES = _alternatives([c for c in config["cases"] if case_spec(config, c).mesh is not None])
MESHLESS_CASES = _alternatives([c for c in config["cases"] if case_spec(config, c).mesh is None])
# The fiber-scale calibration (netfem.study.calibration): reference runs of CALIBRATION_CASE at the
# reference φ, one per seed, give the φ that every calibrated network run reads from FIBER_SCALE.
CALIBRATION_CASE = calibration_case(config)
FIBER_SCALE = f"{RESULTS}/calibration/fiber_scale.json"
CALIBRATION_RUNS = ([f"{RESULTS}/calibration/runs/{CALIBRATION_CASE}/seed-{seed}.nc" for seed in config["seeds"]]
                    if CALIBRATION_CASE else [])


def figures_for(cases):
    """Figures the requested cases support (names of netfem.commands.figures.FIGURES)."""
    specs = [case_spec(config, c) for c in cases]
    paper = [s for s in specs if not s.sweep]
    names = []
    if any(s.cell in ("none", "rigid") for s in paper):
        names += ["fig3_stress_strain", "fig4_moduli"]
    if any(s.cell == "rigid" for s in paper):
        names.append("fig2_stress_maps_rigid")
    cells = [s for s in paper if s.cell == "network"]
    if cells:
        names += ["fig5_stress_maps_cell", "fig6a_rve_fibers", "fig6b_orientation", "fig7_poisson",
                  "fig8_traction", "fig9_cell_shape"]
    if any(s.cell_pressure == "bulk" for s in cells):
        names.append("fig_bulk_cells")
    same = lambda a, b: (a.A_cell_nN, a.A_matrix_nN, a.cell_pressure) == (b.A_cell_nN, b.A_matrix_nN, b.cell_pressure)
    if any(same(a, b) and a.mesh != b.mesh for a in cells for b in cells):
        names.append("fig_mesh_refinement")
    # the K_c sweep of the equal-stiffness cell (beyond the paper): sweep cases count, two moduli at least
    equal_bulk = {s.K_cell_kPa for s in specs if s.cell == "network" and s.cell_pressure == "bulk"
                  and s.A_cell_nN == s.A_matrix_nN and not s.eq5_correction}
    if len(equal_bulk) >= 2 and any(s.A_cell_nN == s.A_matrix_nN for s in cells):
        names.append("fig_bulk_modulus_sweep")
    if any(s.sweep for s in specs):
        names.append("fig_sweeps")
    return names


FIGURES = figures_for(CASES)


def all_targets():
    return (
        RUNS
        + [f"{RESULTS}/study.nc", f"{RESULTS}/statistics/tests.csv", f"{RESULTS}/claims.md"]
        + [f"{RESULTS}/figures/{name}.png" for name in FIGURES]
        + [f"{RESULTS}/figures/network_pools.png"]
        + ([FIBER_SCALE] if CALIBRATION_CASE else [])
        + expand(f"{RESULTS}/meshes/{{mesh}}.msh", mesh=sorted(config["meshes"]))
        + expand(f"{RESULTS}/networks/pool-{{seed}}.nc", seed=config["seeds"])
    )


def mesh_elements(name):
    return resources.mesh_elements(config, name)


# Resource requests derived from the case (netfem.study.resources: formulas and their calibration).
def run_mem_mb(w):
    return resources.run_mem_mb(config, w.case)


def run_runtime_min(w):
    return resources.run_runtime_min(config, w.case)


def run_threads(w):
    return resources.run_threads(config, w.case)


# Every run waits for the kernels to be compiled once (rule numba_cache); ancient(): a later warm-up never
# makes a finished run look out of date.
NUMBA_CACHE = ancient(f"{RESULTS}/logs/numba_cache.json")


def run_inputs(w):
    spec = case_spec(config, w.case)
    inputs = {"numba_cache": NUMBA_CACHE}
    if spec.mesh is not None:
        inputs["mesh"] = f"{RESULTS}/meshes/{spec.mesh}.msh"
    if spec.is_network:
        inputs["pool"] = f"{RESULTS}/networks/pool-{w.seed}.nc"
    if spec.calibrated:
        inputs["fiber_scale"] = FIBER_SCALE
    return inputs


def run_options(w, input):
    opts = [f"--mesh-file {input.mesh}"] if "mesh" in input.keys() else []
    if "pool" in input.keys():
        opts.append(f"--pool {input.pool}")
    if "fiber_scale" in input.keys():
        opts.append(f"--fiber-scale {input.fiber_scale}")
    return " ".join(opts)
