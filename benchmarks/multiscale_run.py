"""Full FE² runs: wall time, peak memory, Newton iterations and RVE work per step; study projection.

    .venv/bin/python benchmarks/multiscale_run.py [--steps N] [--threads T] [--cases A,B]
        [--variants default,previous] [--config config/config.yaml] [--results results] [--seed 1]

Runs each case (default: cell_equal_compressible on the coarse 10 % mesh and the
rigid-cell rigid_network_10) in its own process (so that the peak memory is the
run's own: ``ru_maxrss``) on the meshes and pool in ``--results`` (built by
``snakemake`` rules mesh / network_pool), for the first ``--steps`` steps of the
config's 20-step path (default all). Prints, per step: Newton iterations (and
cut-backs), RVE solves, factorizations per Gauss point per macroscopic iteration and
per load step (all iterations and cut-back attempts of the step: RVE factorizations /
RVEs), RVE time and step time; per run: wall time, peak memory and the line
``factorizations per Gauss point per load step: <mean over the steps run>``.

``--variants``: the solver settings to run each case with, side by side — ``default`` (the present
defaults of NewtonOptions and RVEParams), ``previous`` (the settings before them,
``netfem.study.multiscale.PREVIOUS_SOLVER_DEFAULTS``) and ``bending=S`` (the default solver on the case with
crosslink bending ``bending_scale`` S, a model variant: ``--variants default,bending=0.2,bending=1``). With two variants the comparison of each case
(the second against the first) follows its tables: σ11 and ν* of both at every step and their relative difference, and how many
Gauss points' Cauchy stresses differ (max |Δσ_ij| over the point's components, relative to the step's
largest |σ_ij| over all points) by more than 1e-6, 1e-4 and 1e-2 — an RVE on another branch of its
path differs by far more than the solver tolerance.

Projection of the whole study (every network case × seed of the config): the
cost of a run is taken proportional to its number of RVEs (8 × network
elements) × steps, with the per-RVE-step CPU time (process time, all threads;
on a shared machine the wall time is not a measure) measured here
(deformable-cell cases from the first measured case with a network cell,
rigid/no-cell cases from the first measured one without), and the ``snakemake -jJ`` wall time as (Σ CPU time) / J — ideal
packing of single-thread jobs, so a lower bound for the real DAG.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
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

    from netfem.fem.solver import NewtonOptions

    newton_kw, rve_solver = variant_settings(args.variant)
    cfg = load_config(args.config)
    spec = dataclasses.replace(runnable_spec(cfg, args.one, args.results), threads=args.threads)
    if bending_of(args.variant) is not None:
        spec = dataclasses.replace(spec, bending_scale=bending_of(args.variant))
    mesh = load_mesh(Path(args.results) / "meshes" / f"{spec.mesh}.msh")
    pool = read_pool(Path(args.results) / "networks" / f"pool-{args.seed}.nc")
    steps = args.steps or spec.n_steps
    records = {}

    class Stop(Exception):
        pass

    import netfem.study.multiscale as ms

    orig = ms.NetworkRecorder.record

    cpu = [time.process_time()]
    stress = [None]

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
        stress[0] = a["gauss_stress"]

    ms.NetworkRecorder.record = record

    def after(k):
        if k >= steps:
            raise Stop

    t0 = time.perf_counter()
    c0 = time.process_time()
    try:
        run_network(spec, args.seed, mesh, pool, options=NewtonOptions(**newton_kw), after_step=after,
                    rve_solver=rve_solver)
    except Stop:
        pass
    wall = time.perf_counter() - t0
    if args.stress_file:  # the Gauss points' Cauchy stress of every step run, for the comparison of variants
        np.save(args.stress_file, stress[0][:steps + 1])
    return {"case": args.one, "variant": args.variant, "mesh": mesh.name, "n_elements": mesh.n_elements, "steps": steps,
            "threads": args.threads, "wall_s": wall, "cpu_s": time.process_time() - c0,
            "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "records": records}


VARIANTS = ("default", "previous")


def bending_of(name: str) -> float | None:
    """The bending scale S of a variant named ``bending=S``, else None."""
    if not name.startswith("bending="):
        return None
    try:
        return float(name.split("=", 1)[1])
    except ValueError:
        raise SystemExit(f"--variants: {name!r} is not bending=<number>") from None


def variant_settings(name: str) -> tuple[dict, dict]:
    """(NewtonOptions fields, RVE solver settings) of solver variant ``name`` (module docstring)."""
    from netfem.study.multiscale import PREVIOUS_SOLVER_DEFAULTS

    if bending_of(name) is not None:
        return {}, {}
    if name not in VARIANTS:
        raise SystemExit(f"--variants: unknown solver variant {name!r} ({', '.join(VARIANTS)})")
    if name == "default":
        return {}, {}
    return dict(PREVIOUS_SOLVER_DEFAULTS["newton"]), dict(PREVIOUS_SOLVER_DEFAULTS["rve"])


def network_elements(cfg, name) -> int:
    """Elements holding networks in case ``name`` (block counts, netfem.mesh.sphere_in_box: cell n³+3n²m, matrix 3n²k)."""
    from netfem.study.cases import case_spec, mesh_spec

    s = case_spec(cfg, name)
    m = mesh_spec(cfg, s.mesh)
    cell, matrix = m.n ** 3 + 3 * m.n ** 2 * m.m, 3 * m.n ** 2 * m.k
    return matrix if s.cell == "rigid" else cell + matrix


def print_run(r: dict) -> None:
    """The tables of one run (one case, one variant); sets r["cpu_per_rve_step"]."""
    print(f"\n{r['case']} [{r['variant']}] on {r['mesh']} ({r['n_elements']} elements, "
          f"{r['records']['0']['n_rves']} RVEs), {r['steps']} steps, {r['threads']} thread(s): wall "
          f"{r['wall_s']:.1f} s, CPU {r['cpu_s']:.1f} s, peak memory {r['peak_rss_MiB']:.0f} MiB")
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
    r["fact_per_gp_step"] = float(np.mean(per_step))


def print_comparison(a: dict, b: dict, stress_a: np.ndarray, stress_b: np.ndarray) -> None:
    """σ11, ν* and the Gauss points' stresses of two variants of one case, step by step."""
    print(f"\n{a['case']}: [{b['variant']}] against [{a['variant']}] — relative differences; Gauss points "
          "whose stress differs by > 1e-6 / 1e-4 / 1e-2 of the step's largest |sigma_ij|")
    print(" step  sigma11 a [kPa]  sigma11 b [kPa]  rel. diff   nu* a     nu* b     rel. diff   GPs > 1e-6  "
          "> 1e-4  > 1e-2")
    worst = [0.0, 0.0]
    n = min(len(a["records"]), len(b["records"]), stress_a.shape[0], stress_b.shape[0])
    for k in range(1, n):
        qa, qb = a["records"][str(k)], b["records"][str(k)]
        s_a, s_b = qa["composite_stress_11"], qb["composite_stress_11"]
        n_a, n_b = qa["composite_poisson_ratio"], qb["composite_poisson_ratio"]
        ds = abs(s_b - s_a) / max(abs(s_a), 1e-300)
        dn = abs(n_b - n_a) / max(abs(n_a), 1e-300)
        worst = [np.fmax(worst[0], ds) if np.isfinite(ds) else np.inf,  # a NaN is a difference, never "within"
                 np.fmax(worst[1], dn) if np.isfinite(dn) else np.inf]
        # Gauss points without a material (a rigid cell's elements) are NaN in both; a point that is
        # NaN in one variant only differs
        sa, sb = stress_a[k].reshape(-1, 9), stress_b[k].reshape(-1, 9)
        fin_a, fin_b = np.isfinite(sa).all(axis=1), np.isfinite(sb).all(axis=1)
        both = fin_a & fin_b
        diff = np.abs(sb[both] - sa[both]).max(axis=1)
        scale = np.abs(sa[both]).max() if both.any() else 0.0
        counts = [int(np.count_nonzero(diff > t * scale)) + int(np.count_nonzero(fin_a != fin_b))
                  for t in (1e-6, 1e-4, 1e-2)]
        print(f" {k:4d}  {s_a:15.6f}  {s_b:15.6f}  {ds:9.2e}  {n_a:8.5f}  {n_b:8.5f}  {dn:9.2e}  "
              f"{counts[0]:10d}  {counts[1]:6d}  {counts[2]:6d}")
    if len(a["records"]) != len(b["records"]):  # a run that stopped early is not the same answer
        print(f" [{a['variant']}] recorded {len(a['records']) - 1} steps, [{b['variant']}] "
              f"{len(b['records']) - 1}: compared over the common ones only")
        worst = [np.inf, np.inf]
    cpu_ratio = b["cpu_s"] / a["cpu_s"]
    print(f" max relative difference over the steps: sigma11 {worst[0]:.2e}, nu* {worst[1]:.2e} "
          f"({'within' if max(worst) <= 1e-6 else 'NOT within'} 1e-6); factorizations per Gauss point per "
          f"load step {a['fact_per_gp_step']:.2f} -> {b['fact_per_gp_step']:.2f} "
          f"({b['fact_per_gp_step'] / a['fact_per_gp_step']:.3f}x); CPU {a['cpu_s']:.1f} -> {b['cpu_s']:.1f} s "
          f"({cpu_ratio:.3f}x)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/config.yaml")
    p.add_argument("--results", default="results")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=0, help="steps of the path to run (0: all)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2, help="snakemake -j for the projection")
    p.add_argument("--cases", default="cell_equal_compressible,rigid_network_10")
    p.add_argument("--variants", default="default",
                   help="solver variants, comma-separated: default, previous (module docstring)")
    p.add_argument("--one", help=argparse.SUPPRESS)
    p.add_argument("--variant", default="default", help=argparse.SUPPRESS)
    p.add_argument("--stress-file", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(one_run(args)))
        return
    variants = args.variants.split(",")
    for v in variants:  # checked here, before any run (without importing netfem into this process)
        if v not in VARIANTS and bending_of(v) is None:
            raise SystemExit(f"--variants: unknown solver variant {v!r} ({', '.join(VARIANTS)})")
    if len(set(variants)) != len(variants):
        raise SystemExit(f"--variants: a variant named twice ({args.variants})")

    print(f"cores: {os.cpu_count()}, load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"threads per run: {args.threads}, solver variants: {', '.join(variants)}")
    results = {v: [] for v in variants}
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases.split(","):
            runs = []
            for v in variants:
                stress_file = Path(tmp) / f"{case}-{v}.npy"
                cmd = [sys.executable, __file__, "--one", case, "--variant", v, "--stress-file", str(stress_file),
                       "--config", args.config, "--results", args.results, "--seed", str(args.seed),
                       "--steps", str(args.steps), "--threads", str(args.threads)]
                out = subprocess.run(cmd, capture_output=True, text=True)
                if out.returncode != 0:
                    print(f"{case} [{v}]: failed\n{out.stderr[-3000:]}")
                    continue
                r = json.loads(out.stdout.strip().splitlines()[-1])
                print_run(r)
                results[v].append(r)
                runs.append((r, np.load(stress_file)))
            for other in runs[1:]:  # every further variant against the first
                print_comparison(runs[0][0], other[0], runs[0][1], other[1])
    for v in variants:
        project(args, v, results[v])


def project(args, variant: str, results: list) -> None:
    """The whole study's CPU and ``snakemake -jJ`` wall time from the per-RVE-step CPU of ``results``."""
    from netfem.study.cases import case_seeds, case_spec
    from netfem.study.config import load_config

    cfg = load_config(args.config)
    rate = {}
    for r in results:  # the first measured case of each kind
        rate.setdefault(case_spec(cfg, r["case"]).cell == "network", r["cpu_per_rve_step"])
    if not rate:
        return
    deform = rate.get(True, rate.get(False))
    rigid = rate.get(False, rate.get(True))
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
    print(f"\nprojection [{variant}] for {args.config} (cost ∝ RVEs × steps; {deform * 1e3:.3f} ms CPU per RVE-step "
          f"for network cells, {rigid * 1e3:.3f} ms for rigid/no cell):")
    for name, n_rve, per, seeds in rows:
        print(f"  {name:38s} {n_rve:6d} RVEs  {per / 60:7.1f} min CPU per run  x {seeds}")
    peak = max(r["peak_rss_MiB"] for r in results)
    print(f"  total {total_cpu / 3600:.2f} h CPU -> snakemake -j{args.jobs}: >= {total_cpu / args.jobs / 3600:.2f} h "
          f"wall (targets 1.5 h and 1 h); peak memory per job {peak:.0f} MiB "
          f"(fine mesh ~{peak * 1836 / 592:.0f} MiB, scaled by elements)")


if __name__ == "__main__":
    main()
