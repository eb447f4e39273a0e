"""Load-step size: the same FE² run with fewer (or more) equal increments, against the config's.

    .venv/bin/python benchmarks/step_size.py [--case cell_equal_compressible] [--steps 10]
        [--seed 1] [--config config/config.yaml] [--results results]

Runs ``--case`` with ``--steps`` increments to the same final stretch (in this process, on the
mesh and pool in ``--results``) and compares it with the run the workflow made with the config's
``n_steps`` (``results/runs/{case}/seed-{seed}.nc``; run here first when missing). The step counts
must divide one another so that both paths share strains. Prints σ11 at the shared strains with
the relative difference, ν* at the final strain, and the cost ratio in RVE factorizations (a
count: unlike CPU seconds it does not depend on what else the machine runs) and in CPU time.

Equilibria of the networks depend on the loading path (docs/facts.md, "FE² coupling and the loading
path"), so this measures the
discretization error of the path, to set beside the seed-to-seed spread.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np


def run(cfg, case: str, seed: int, n_steps: int, results: Path):
    from netfem.network.pool import read_pool
    from netfem.study.cases import runnable_spec
    from netfem.study.multiscale import run_network
    from netfem.study.run import load_mesh

    spec = dataclasses.replace(runnable_spec(cfg, case), n_steps=n_steps)
    if spec.matrix != "network":
        raise SystemExit(f"case '{case}' is not a network case")
    mesh = load_mesh(results / "meshes" / f"{spec.mesh}.msh")
    pool = read_pool(results / "networks" / f"pool-{seed}.nc")
    c0 = time.process_time()
    ds = run_network(spec, seed, mesh, pool)
    return ds, time.process_time() - c0


def main() -> None:
    import xarray as xr

    from netfem.study.cases import CaseSpec, case_spec, runnable_spec
    from netfem.study.config import load_config

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/config.yaml")
    p.add_argument("--results", default="results")
    p.add_argument("--case", default="cell_equal_compressible")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=10, help="increments of the compared path")
    args = p.parse_args()
    cfg = load_config(args.config)
    results = Path(args.results)
    n_ref = case_spec(cfg, args.case).n_steps
    if args.steps < 1 or (n_ref % args.steps and args.steps % n_ref):
        raise SystemExit(f"--steps {args.steps} and the config's n_steps {n_ref} must divide one another")
    ref_file = results / "runs" / args.case / f"seed-{args.seed}.nc"
    print(f"cores: {os.cpu_count()}, case {args.case}, seed {args.seed}: {args.steps} vs {n_ref} steps")
    if ref_file.exists():
        ref = xr.load_dataset(ref_file)
        want = dataclasses.replace(runnable_spec(cfg, args.case, args.results), threads=1)
        have = CaseSpec.from_json(ref.attrs.get("case_spec", "{}")) if "case_spec" in ref.attrs else None
        if have is None or have.canonical() != want.canonical():
            raise SystemExit(f"{ref_file} was run with another spec than the config's case '{args.case}' "
                             f"(rerun it, or point --results elsewhere)")
        ref_time = float(ref["run_time_s"]) if "run_time_s" in ref else float("nan")
        print(f"reference: {ref_file} (run_time_s is its wall time)")
    else:
        ref, ref_time = run(cfg, args.case, args.seed, n_ref, results)
    new, new_cpu = run(cfg, args.case, args.seed, args.steps, results)

    e_ref = ref["engineering_strain"].values
    e_new = new["engineering_strain"].values
    shared = np.intersect1d(np.round(e_ref, 12), np.round(e_new, 12))
    shared = shared[shared > 0]
    s_ref = {round(float(e), 12): float(s) for e, s in zip(e_ref, ref["composite_stress_11"].values)}
    s_new = {round(float(e), 12): float(s) for e, s in zip(e_new, new["composite_stress_11"].values)}
    print(f"\n{'strain %':>9} {'sigma11 ' + str(n_ref):>16} {'sigma11 ' + str(args.steps):>16} {'rel. diff':>10}")
    worst = 0.0
    for e in shared:
        a, b = s_ref[round(float(e), 12)], s_new[round(float(e), 12)]
        d = (b - a) / a
        worst = max(worst, abs(d))
        print(f"{100 * e:9.2f} {a:16.6g} {b:16.6g} {d:10.2e}")
    nu_a = float(ref["composite_poisson_ratio"][-1])
    nu_b = float(new["composite_poisson_ratio"][-1])
    fa = float(ref["rve_factorizations"].sum())
    fb = float(new["rve_factorizations"].sum())
    print(f"\nmax |rel. diff sigma11|: {worst:.2e}; nu* at the final strain: {nu_a:.6f} vs {nu_b:.6f} "
          f"(diff {nu_b - nu_a:+.2e})")
    print(f"RVE factorizations: {fa:.0f} vs {fb:.0f} (ratio {fb / fa:.3f}: the cost ratio); time: reference "
          f"{ref_time:.0f} s ({'its recorded wall time' if ref_file.exists() else 'CPU here'}), "
          f"{args.steps} steps {new_cpu:.0f} s CPU here")


if __name__ == "__main__":
    main()
