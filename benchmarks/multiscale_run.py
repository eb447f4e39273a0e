"""Full FE² runs: wall time, peak memory, Newton iterations and RVE work per step; study projection.

    .venv/bin/python benchmarks/multiscale_run.py [--steps N] [--threads T] [--cases A,B]
        [--config config/config.yaml] [--results results] [--seed 1]

Runs each case (default: cell_equal_compressible on the coarse 10 % mesh and the
rigid-cell rigid_network_10) in its own process (so that the peak memory is the
run's own: ``ru_maxrss``) on the meshes and pool in ``--results`` (built by
``snakemake`` rules mesh / network_pool), for the first ``--steps`` steps of the
config's 20-step path (default all). Prints, per step: Newton iterations (and
cut-backs), RVE solves, factorizations per Gauss point per macroscopic iteration and
per load step (all iterations and cut-back attempts of the step: RVE factorizations /
RVEs), RVE time and step time; per run: wall time, peak memory and the line
``factorizations per Gauss point per load step: <mean over the steps run>``.

Projection of the whole study (every network case × seed of the config): the
cost of a run is taken proportional to its number of RVEs (8 × network
elements) × steps, with the per-RVE-step CPU time (process time, all threads;
on a shared machine the wall time is not a measure) measured here
(deformable-cell cases from the first case, rigid/no-cell cases from the
second), and the ``snakemake -jJ`` wall time as (Σ CPU time) / J — ideal
packing of single-thread jobs, so a lower bound for the real DAG.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def one_run(args) -> dict:
    """Child process: run one case for ``args.steps`` steps, return the measurements as JSON."""
    import dataclasses

    from netfem.network.pool import read_pool
    from netfem.study.cases import runnable_spec
    from netfem.study.config import load_config
    from netfem.study.multiscale import run_network
    from netfem.study.run import load_mesh

    cfg = load_config(args.config)
    spec = dataclasses.replace(runnable_spec(cfg, args.one, args.results), threads=args.threads)
    mesh = load_mesh(Path(args.results) / "meshes" / f"{spec.mesh}.msh")
    pool = read_pool(Path(args.results) / "networks" / f"pool-{args.seed}.nc")
    steps = args.steps or spec.n_steps
    records = {}

    class Stop(Exception):
        pass

    import netfem.study.multiscale as ms

    orig = ms.NetworkRecorder.record

    cpu = [time.process_time()]

    def record(self, k, x, load, rec=None, counters=None):
        orig(self, k, x, load, rec, counters)
        a = self.arrays
        now = time.process_time()
        records[k] = {key: float(a[key][k]) for key in (
            "newton_iterations", "newton_iterations_total", "cutbacks", "step_time_s", "rve_time_s",
            "rve_solves", "rve_factorizations", "rve_evaluations", "rve_rescues", "composite_stress_11",
            "composite_poisson_ratio")}
        records[k]["n_rves"] = int(sum(m.n_points for m in self.model.materials))
        records[k]["cpu_s"] = now - cpu[0]  # process CPU time since the previous record (all threads)
        cpu[0] = now

    ms.NetworkRecorder.record = record

    def after(k):
        if k >= steps:
            raise Stop

    t0 = time.perf_counter()
    c0 = time.process_time()
    try:
        run_network(spec, args.seed, mesh, pool, after_step=after)
    except Stop:
        pass
    wall = time.perf_counter() - t0
    return {"case": args.one, "mesh": mesh.name, "n_elements": mesh.n_elements, "steps": steps,
            "threads": args.threads, "wall_s": wall, "cpu_s": time.process_time() - c0,
            "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "records": records}


def network_elements(cfg, name) -> int:
    """Elements holding networks in case ``name`` (block counts, netfem.mesh.sphere_in_box: cell n³+3n²m, matrix 3n²k)."""
    from netfem.study.cases import case_spec, mesh_spec

    s = case_spec(cfg, name)
    m = mesh_spec(cfg, s.mesh)
    cell, matrix = m.n ** 3 + 3 * m.n ** 2 * m.m, 3 * m.n ** 2 * m.k
    return matrix if s.cell == "rigid" else cell + matrix


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/config.yaml")
    p.add_argument("--results", default="results")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=0, help="steps of the path to run (0: all)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2, help="snakemake -j for the projection")
    p.add_argument("--cases", default="cell_equal_compressible,rigid_network_10")
    p.add_argument("--one", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(one_run(args)))
        return

    print(f"cores: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"threads per run: {args.threads}")
    results = []
    for case in args.cases.split(","):
        cmd = [sys.executable, __file__, "--one", case, "--config", args.config, "--results", args.results,
               "--seed", str(args.seed), "--steps", str(args.steps), "--threads", str(args.threads)]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{case}: failed\n{out.stderr[-3000:]}")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        results.append(r)
        print(f"\n{case} on {r['mesh']} ({r['n_elements']} elements, {r['records']['0']['n_rves']} RVEs), "
              f"{r['steps']} steps, {r['threads']} thread(s): wall {r['wall_s']:.1f} s, CPU {r['cpu_s']:.1f} s, "
              f"peak memory {r['peak_rss_MiB']:.0f} MiB")
        print(" step  Newton (total) cut  evals   RVE solves  fact/GP/iter  fact/GP/step  RVE wall [s]  "
              "step wall [s]  step CPU [s]  sigma11 [kPa]  nu*")
        tot_f = tot_s = 0.0
        per_step = []
        for k in sorted(r["records"], key=int)[1:]:
            q = r["records"][k]
            fpi = q["rve_factorizations"] / max(q["rve_solves"], 1)
            fps = q["rve_factorizations"] / q["n_rves"]
            per_step.append(fps)
            tot_f += q["rve_factorizations"]
            tot_s += q["rve_solves"]
            print(f" {int(k):4d}  {int(q['newton_iterations']):6d} ({int(q['newton_iterations_total']):3d}) "
                  f"{int(q['cutbacks']):4d} {int(q['rve_evaluations']):6d} {int(q['rve_solves']):11d} "
                  f"{fpi:13.2f} {fps:13.2f} {q['rve_time_s']:13.1f} {q['step_time_s']:14.1f} {q['cpu_s']:13.1f}  "
                  f"{q['composite_stress_11']:13.5f}  {q['composite_poisson_ratio']:.4f}")
        steps_t = [r["records"][k]["step_time_s"] for k in r["records"] if k != "0"]
        rve_t = [r["records"][k]["rve_time_s"] for k in r["records"] if k != "0"]
        print(f" total: {tot_f / max(tot_s, 1):.2f} factorizations per Gauss point per iteration; RVE batches "
              f"{100 * sum(rve_t) / max(sum(steps_t), 1e-9):.0f} % of the step time")
        print(f" factorizations per Gauss point per load step: {np.mean(per_step):.2f} "
              f"(mean over steps 1-{len(per_step)})")
        # CPU time (all threads) is what the -j2 projection needs, and it is much less sensitive than the
        # wall time to other processes sharing the cores
        cpu_t = [r["records"][k]["cpu_s"] for k in r["records"] if k != "0"]
        r["cpu_per_rve_step"] = sum(cpu_t) / (r["records"]["0"]["n_rves"] * len(cpu_t))

    if len(results) < 1:
        return
    from netfem.study.cases import case_seeds, case_spec
    from netfem.study.config import load_config

    cfg = load_config(args.config)
    deform = results[0]["cpu_per_rve_step"]
    rigid = results[-1]["cpu_per_rve_step"]
    total_cpu = 0.0
    rows = []
    for name in cfg["cases"]:
        s = case_spec(cfg, name)
        if not s.is_network:
            continue
        n_rve = 8 * network_elements(cfg, name)
        per = (deform if s.cell == "network" else rigid) * n_rve * s.n_steps
        seeds = len(case_seeds(cfg, name))
        total_cpu += per * seeds
        rows.append((name, n_rve, per, seeds))
    print(f"\nprojection for {args.config} (cost ∝ RVEs × steps; {deform * 1e3:.3f} ms CPU per RVE-step for "
          f"network cells, {rigid * 1e3:.3f} ms for rigid/no cell):")
    for name, n_rve, per, seeds in rows:
        print(f"  {name:38s} {n_rve:6d} RVEs  {per / 60:7.1f} min CPU per run  x {seeds}")
    print(f"  total {total_cpu / 3600:.2f} h CPU -> snakemake -j{args.jobs}: >= {total_cpu / args.jobs / 3600:.2f} h "
          f"wall (targets 1.5 h and 1 h); peak memory per job {max(r['peak_rss_MiB'] for r in results):.0f} MiB "
          f"(fine mesh ~{max(r['peak_rss_MiB'] for r in results) * 1836 / 592:.0f} MiB, scaled by elements)")


if __name__ == "__main__":
    main()
