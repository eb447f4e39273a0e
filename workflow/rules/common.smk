# Shared helpers of the rules: study plan, resource estimates.

import json
import os
import shlex
import sys
from pathlib import Path

from netfem.study.cases import case_seeds, case_spec, mesh_spec, meshes_needed, requested_cases

# Rules call the `netfem` of the interpreter that runs Snakemake (the venv's).
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")

RESULTS = config["results_dir"]
CASES = requested_cases(config)
# The validated configuration as one shell word, for rules that need all of it.
CONFIG_JSON = shlex.quote(json.dumps(config, sort_keys=True))
RUNS = [
    f"{RESULTS}/runs/{case}/seed-{seed}.nc" for case in CASES for seed in case_seeds(config, case)
]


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
        + expand(f"{RESULTS}/meshes/{{mesh}}.msh", mesh=sorted(config["meshes"]))
        + expand(f"{RESULTS}/networks/pool-{{seed}}.nc", seed=config["seeds"])
    )


def mesh_elements(name):
    """Element count of a mesh from its block divisions (FACTS: cell n³+3n²m, matrix 3n²k)."""
    m = mesh_spec(config, name)
    return m.n**3 + 3 * m.n**2 * m.m + 3 * m.n**2 * m.k


def run_cost(case):
    """(Gauss points that hold an RVE, fibers per RVE, load steps) of a case: what its cost scales with."""
    spec = case_spec(config, case)
    if spec.mesh is None:
        return 0, 0, spec.n_steps
    n_elem = mesh_elements(spec.mesh)
    if not spec.is_network:
        return 8 * n_elem, 0, spec.n_steps
    cell = mesh_spec(config, spec.mesh)
    n_cell = cell.n**3 + 3 * cell.n**2 * cell.m
    n_rve = 8 * (n_elem - (n_cell if spec.cell == "rigid" else 0))
    # ~350 fibers at the default seed density of 21 per unit volume (netfem.network)
    fibers = 350.0 * config["network"]["seed_density"] / 21.0
    return n_rve, fibers, spec.n_steps


def run_mem_mb(w):
    """Peak memory: ~400 MB of interpreter, numba and solver; per RVE two states (accepted,
    trial) of interior positions and dx/dF, ~100 kB at 350 fibers; continuum ~20 kB per Gauss point."""
    n_gp, fibers, _ = run_cost(w.case)
    per_gp_kb = 100.0 * fibers / 350.0 if fibers else 20.0
    return int(400 + n_gp * per_gp_kb / 1024)


def run_runtime_min(w):
    """Wall-time limit (minutes): ~1 ms per RVE solve + tangent at 350 fibers, ~6 macroscopic
    iterations per step, a factor 3 of headroom; continuum runs take seconds."""
    n_gp, fibers, steps = run_cost(w.case)
    if not fibers:
        return 5 + n_gp // 5000
    threads = case_spec(config, w.case).threads
    seconds = n_gp * steps * 6 * 1e-3 * (fibers / 350.0) / threads
    return int(10 + 3 * seconds / 60)


def run_inputs(w):
    spec = case_spec(config, w.case)
    inputs = {}
    if spec.mesh is not None:
        inputs["mesh"] = f"{RESULTS}/meshes/{spec.mesh}.msh"
    if spec.is_network:
        inputs["pool"] = f"{RESULTS}/networks/pool-{w.seed}.nc"
    return inputs


def run_options(w, input):
    opts = [f"--mesh-file {input.mesh}"] if "mesh" in input.keys() else []
    if "pool" in input.keys():
        opts.append(f"--pool {input.pool}")
    return " ".join(opts)
