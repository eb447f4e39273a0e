"""How the cost of ONE multiscale (FE²) run grows with elements, fibers per network and threads.

    .venv/bin/python benchmarks/scaling.py [--quick] [--steps S] [--repeat R] [--case rigid_network_10]
        [--config config/config.yaml] [--seed 1] [--pool-size 8] [--timeout 300]

Runs one network case (default ``rigid_network_10``: network matrix, rigid cell)
for the first ``--steps`` steps of the config's loading path (0.5 % per step),
each configuration in its own child process (so ``ru_maxrss`` is that run's own
peak memory), on meshes and pools built here in a temporary directory:

(a) elements: three cell-in-box meshes (``netfem.mesh.sphere_in_box``; block
    counts (n, m, k): n³ + 3n²m cell and 3n²k matrix hexes), at the middle
    seed density;
(b) fibers per network: three Voronoi seed densities (pools of
    ``--pool-size`` networks, ``generate_pool(seed, size, seed_density=...)``)
    on the middle mesh;
(c) threads 1 and 2 (``CaseSpec.threads`` → ``numba.prange`` over the RVEs)
    on the middle mesh and density, run back to back.

Per configuration: mesh and network elements, RVEs (8 × network elements),
mean fibers per RVE, steps, Newton iterations (total, with cut-back retries),
RVE factorizations, CPU time, wall time, CPU per RVE-step, peak RSS.
Setup (imports, JIT cache loading, network preparation, the undeformed step 0)
is excluded from the times: only steps 1..S are measured, step by step, from
``NetworkRecorder.record`` (hooked as in ``benchmarks/multiscale_run.py``).

Exponents (log-log least squares): CPU time *per step* vs network elements
(at fixed density) and vs mean fibers per RVE (at fixed mesh), and of both
together vs RVEs × mean fibers. CPU time (``time.process_time`` in the child:
all threads) is used because on a shared machine it is much less sensitive to
other processes than wall time -- less, not in-sensitive: on this 2-vCPU VM
the CPU time of the densest networks (the largest working set) grew by up to
1.8× between runs as the load average rose from ~1 to ~2.5, so each
configuration is run ``--repeat`` times and the least CPU kept (``spread``
column). The thread speed-up is necessarily wall time (least 1-thread wall /
least 2-thread wall, the 1-/2-thread runs done first, back to back), so it is
only meaningful when the load average printed at start and end is well below
the core count. Two figures help read it on a busy machine: the cores each
run actually obtained (its CPU / its wall time: a 2-thread run that got ~1
core cannot be faster, whatever the code) and, from the per-thread CPU times
in ``/proc/self/task`` (Linux), an idle-core estimate: the busiest thread's CPU in the 1-thread run over that in
the 2-thread run (the critical paths if every thread had a core of its own).

Caveat: the FE² cost is RVEs × (macroscopic Newton iterations per step) ×
(RVE factorizations per RVE per iteration) × (cost of one factorization). The
middle two are physics, not size: floppy networks at small strain (docs/facts.md,
"FE² coupling and the loading path") need more Newton iterations and factorizations in the
first steps, and the counts differ from mesh to mesh and pool to pool. The
last is a sparse LDLᵀ of the network's interior stiffness, whose fill (and so
cost) grows faster than the fiber count. So the table also prints CPU per RVE
per Newton iteration, CPU per factorization and the factor's size, and the
exponents of each, which separate the size effect from the iteration and
factorization counts; the target is judged on CPU per step, which is what a
user planning a cluster job pays. Nothing is asserted: the script prints
whether the project's targets (exponent ≤ 1.1, speed-up ≥ 1.7×) are met.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: (n, m, k) block counts of the three meshes: 44, 162, 400 hexes; network elements of
#: rigid_network_10 (matrix only, 3n²k) 24, 108, 288 (192, 864, 2304 RVEs); the paper's coarse mesh
#: is (4, 1, 10): 480 matrix elements.
MESHES = ((2, 1, 2), (3, 1, 4), (4, 1, 6))
#: Voronoi seeds per unit volume: ~133, ~190, ~340 fibers per network (21 is the paper's density).
DENSITIES = (8.0, 12.0, 21.0)
#: The project's targets: growth exponent of CPU per step, and the 1 → 2 thread speed-up.
EXPONENT_TARGET = 1.1
SPEEDUP_TARGET = 1.7


# ----------------------------------------------------------------------------- child process
def thread_cpu() -> dict[int, float]:
    """CPU seconds (user + system) of every thread of this process, from /proc (Linux; {} elsewhere)."""
    out = {}
    tick = os.sysconf("SC_CLK_TCK")
    try:
        tids = os.listdir("/proc/self/task")
    except OSError:
        return out
    for tid in tids:
        try:
            with open(f"/proc/self/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[int(tid)] = (int(fields[11]) + int(fields[12])) / tick  # utime, stime (fields 14, 15)
    return out


def one_run(job: dict) -> dict:
    """Child process: run ``job`` (case, mesh file, pool file, threads, steps) and measure it."""
    import numba

    import netfem.study.multiscale as ms
    from netfem.network.pool import read_pool
    from netfem.rve import prepare_networks
    from netfem.study.cases import runnable_spec
    from netfem.study.config import load_config
    from netfem.study.run import load_mesh

    cfg = load_config(job["config"])
    mesh = load_mesh(job["mesh_file"])
    pool = read_pool(job["pool_file"])
    spec = dataclasses.replace(runnable_spec(cfg, job["case"]), threads=int(job["threads"]), mesh=mesh.name)
    steps = int(job["steps"])
    per_step: dict[int, dict] = {}
    info: dict = {}
    clock = {"cpu": time.process_time(), "wall": time.perf_counter()}

    orig = ms.NetworkRecorder.record

    def record(self, k, x, load, rec=None, counters=None):
        orig(self, k, x, load, rec, counters)
        cpu, wall = time.process_time(), time.perf_counter()
        if k == 0:
            mats = self.model.materials
            ids = np.concatenate([m.point_networks for m in mats])
            fibers = pool.n_fibers[ids]
            info.update(n_rves=int(fibers.size), mean_fibers=float(fibers.mean()),
                        mean_interior=float(prepared.n_interior[ids].mean()),
                        mean_L_blocks=float(prepared.n_blocks[ids].mean()),
                        threads_used=int(mats[0].threads))
            clock["threads"] = thread_cpu()  # the worker threads exist after step 0's RVE batch
        else:
            a = self.arrays
            per_step[k] = {"cpu_s": cpu - clock["cpu"], "wall_s": wall - clock["wall"],
                           "newton": int(a["newton_iterations_total"][k]), "cutbacks": int(a["cutbacks"][k]),
                           "factorizations": float(a["rve_factorizations"][k]),
                           "rve_solves": float(a["rve_solves"][k]),
                           "sigma11": float(a["composite_stress_11"][k])}
        clock["cpu"], clock["wall"] = cpu, wall

    ms.NetworkRecorder.record = record
    prepared = prepare_networks(pool)  # passed to the run too (its preparation is set-up, not measured)

    class Stop(Exception):
        pass

    def after(k):
        if k >= steps:
            raise Stop

    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    try:
        ms.run_network(spec, int(job["seed"]), mesh, pool, after_step=after, prepared=prepared)
    except Stop:
        pass
    after_threads = thread_cpu()
    before_threads = clock.get("threads", {})
    busy = sorted((after_threads[t] - before_threads.get(t, 0.0) for t in after_threads), reverse=True)
    region = np.asarray(mesh.element_region)
    return {**job, "n_elements": int(mesh.n_elements), "n_cell_elements": int((region == 1).sum()),
            "numba_threads": int(numba.config.NUMBA_NUM_THREADS), "thread_cpu_s": busy[:4], **info,
            "steps_done": len(per_step), "per_step": per_step,
            "cpu_s": sum(s["cpu_s"] for s in per_step.values()),
            "wall_s": sum(s["wall_s"] for s in per_step.values()),
            "newton": sum(s["newton"] for s in per_step.values()),
            "cutbacks": sum(s["cutbacks"] for s in per_step.values()),
            "factorizations": sum(s["factorizations"] for s in per_step.values()),
            "rve_solves": sum(s["rve_solves"] for s in per_step.values()),
            "sigma11_last": per_step[max(per_step)]["sigma11"] if per_step else float("nan"),
            "rss_before_run_MiB": rss_before,
            "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


# ----------------------------------------------------------------------------- parent
def build_inputs(tmp: Path, meshes, densities, seed: int, pool_size: int, cell_fraction: float):
    """Write the meshes and pools into ``tmp``; return {(n,m,k): mesh file}, {density: pool file}."""
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh
    from netfem.network.pool import generate_pool, write_pool

    mesh_files, pool_files = {}, {}
    for n, m, k in meshes:
        name = f"scaling_{n}_{m}_{k}"
        path = tmp / f"{name}.msh"
        write_mesh(build_cell_mesh(name, cell_fraction, n, m, k), path)
        mesh_files[(n, m, k)] = path
    for d in densities:
        path = tmp / f"pool-{seed}-d{d:g}.nc"
        write_pool(generate_pool(seed, pool_size, seed_density=d), path)
        pool_files[d] = path
    return mesh_files, pool_files


def run_child(job: dict, timeout: float) -> dict | None:
    cmd = [sys.executable, __file__, "--one", json.dumps(job)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        print(f"  {job['label']}: timed out after {timeout:.0f} s (left out of the fits)", flush=True)
        return None
    if out.returncode != 0:
        print(f"  {job['label']}: failed\n{out.stderr[-3000:]}", flush=True)
        return None
    r = json.loads(out.stdout.strip().splitlines()[-1])
    if r["steps_done"] < 1:
        print(f"  {job['label']}: no step measured", flush=True)
        return None
    print(f"  {job['label']}: {r['n_rves']} RVEs, {r['mean_fibers']:.0f} fibers, {r['threads_used']} thread(s): "
          f"CPU {r['cpu_s']:.1f} s, wall {r['wall_s']:.1f} s, Newton {r['newton']}", flush=True)
    return r


def loglog_slope(x, y) -> float:
    """Least-squares slope of log y vs log x (nan for fewer than two distinct x)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < 2 or np.ptp(np.log(x)) == 0:
        return float("nan")
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def per_step_cpu(r) -> float:
    return r["cpu_s"] / r["steps_done"]


def per_rve_iteration_cpu(r) -> float:
    return r["cpu_s"] / (r["n_rves"] * max(r["newton"], 1))


def print_table(rows) -> None:
    head = (f"{'configuration':24s} {'elem':>5s} {'net':>5s} {'RVEs':>5s} {'fibers':>6s} {'int':>4s} {'L blk':>5s} {'thr':>3s} {'steps':>5s} "
            f"{'Newton':>6s} {'cut':>3s} {'factoriz.':>10s} {'fact/RVE/it':>11s} {'CPU [s]':>8s} {'wall [s]':>8s} "
            f"{'ms/RVE-step':>11s} {'ms/RVE-it':>9s} {'us/fact':>7s} {'spread':>6s} {'peak MiB':>8s} {'run MiB':>7s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        net = r["n_rves"] // 8
        fpi = r["factorizations"] / max(r["n_rves"] * max(r["newton"], 1), 1)
        print(f"{r['label']:24s} {r['n_elements']:5d} {net:5d} {r['n_rves']:5d} {r['mean_fibers']:6.0f} "
              f"{r['mean_interior']:4.0f} {r['mean_L_blocks']:5.0f} "
              f"{r['threads_used']:3d} {r['steps_done']:5d} {r['newton']:6d} {r['cutbacks']:3d} "
              f"{r['factorizations']:10.0f} {fpi:11.2f} {r['cpu_s']:8.1f} {r['wall_s']:8.1f} "
              f"{1e3 * r['cpu_s'] / (r['n_rves'] * r['steps_done']):11.3f} {1e3 * per_rve_iteration_cpu(r):9.3f} "
              f"{1e6 * r['cpu_s'] / max(r['factorizations'], 1):7.1f} {r['cpu_spread']:6.2f} "
              f"{r['peak_rss_MiB']:8.0f} {r['peak_rss_MiB'] - r['rss_before_run_MiB']:7.0f}")


def verdict(value: float, ok: bool) -> str:
    if not np.isfinite(value):
        return "not measured"
    return "met" if ok else "NOT met"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/config.yaml", help="physics and loading path (default: the paper's)")
    p.add_argument("--case", default="rigid_network_10", help="a network case of the config")
    p.add_argument("--seed", type=int, default=1, help="pool and assignment seed")
    p.add_argument("--pool-size", type=int, default=8, help="networks per pool")
    p.add_argument("--steps", type=int, default=3, help="load steps of the path to run (default 3)")
    p.add_argument("--quick", action="store_true", help="two meshes, two densities, 2 steps")
    p.add_argument("--repeat", type=int, default=2, help="runs per configuration (the least CPU is kept; "
                   "--quick: 1)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per configuration before it is dropped")
    p.add_argument("--one", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(one_run(json.loads(args.one))))
        return

    from netfem.study.cases import case_spec, mesh_spec
    from netfem.study.config import load_config

    cfg = load_config(args.config)
    spec = case_spec(cfg, args.case)
    if not spec.is_network:
        raise SystemExit(f"case '{args.case}' is not a network (FE²) case")
    steps = 2 if args.quick and args.steps == 3 else args.steps
    if args.quick and args.repeat == 2:
        args.repeat = 1
    if args.repeat < 1:
        raise SystemExit(f"--repeat must be >= 1, got {args.repeat}")
    if not (1 <= steps <= spec.n_steps):
        raise SystemExit(f"--steps must be in 1..{spec.n_steps}, got {steps}")
    meshes = (MESHES[0], MESHES[2]) if args.quick else MESHES
    densities = (DENSITIES[0], DENSITIES[2]) if args.quick else DENSITIES
    mid_mesh = MESHES[1] if not args.quick else MESHES[0]
    mid_density = DENSITIES[1] if not args.quick else DENSITIES[0]
    cell_fraction = mesh_spec(cfg, spec.mesh).cell_fraction if spec.mesh else 0.10

    loads = os.getloadavg()
    print(f"cores (os.cpu_count): {os.cpu_count()}; load average at start: {' '.join(f'{x:.2f}' for x in loads)}")
    print(f"case {args.case} (cell {spec.cell}) of {args.config}, seed {args.seed}, first {steps} of "
          f"{spec.n_steps} steps, pools of {args.pool_size} networks, cell fraction {cell_fraction:g}, "
          f"{args.repeat} run(s) per configuration")
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="netfem-scaling-") as tmp:
        mesh_files, pool_files = build_inputs(Path(tmp), sorted(set(meshes) | {mid_mesh}),
                                              sorted(set(densities) | {mid_density}), args.seed,
                                              args.pool_size, cell_fraction)

        def job(mesh, density, threads, label):
            return {"label": label, "config": str(args.config), "case": args.case, "seed": args.seed,
                    "mesh_block": list(mesh), "density": density, "threads": threads, "steps": steps,
                    "mesh_file": str(mesh_files[mesh]), "pool_file": str(pool_files[density])}

        def label(mesh, density, threads):
            return f"n,m,k={mesh[0]},{mesh[1]},{mesh[2]} d={density:g} T{threads}"

        results: dict[tuple, dict | None] = {}
        # threads first, back to back (the wall-time ratio needs the same machine load for both)
        plan = [(mid_mesh, mid_density, 1), (mid_mesh, mid_density, 2)]
        plan += [(m, mid_density, 1) for m in meshes if m != mid_mesh]
        plan += [(mid_mesh, d, 1) for d in densities if d != mid_density]
        for key in plan:
            # repetitions back to back; keep the one with the least CPU (timing noise only adds), and the
            # least wall time for the speed-up
            reps = [r for r in (run_child(job(*key, label(*key)), args.timeout) for _ in range(args.repeat))
                    if r is not None]
            if reps:
                best = min(reps, key=lambda r: r["cpu_s"])
                best["cpu_spread"] = max(r["cpu_s"] for r in reps) / best["cpu_s"]
                best["wall_min_s"] = min(r["wall_s"] for r in reps)
                results[key] = best
            else:
                results[key] = None
    elapsed = time.perf_counter() - t_start
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"benchmark wall time {elapsed:.0f} s\n")

    rows = [r for r in results.values() if r is not None]
    if not rows:
        print("no configuration ran")
        return
    print_table(rows)
    print("\nelem: mesh elements; net: network elements (RVE holders); fibers, int, L blk: mean fibers, interior (free) crosslinks and 3x3 blocks of the LDLᵀ factor per RVE; Newton: "
          "macroscopic iterations incl. cut-back retries; fact/RVE/it: RVE factorizations per RVE per Newton "
          "iteration; ms/RVE-it: CPU per RVE per Newton iteration; us/fact: CPU per RVE factorization (all of the "
          "run's CPU over its factorizations: the cost of the unit of RVE work); spread: largest / least CPU of the repetitions; peak MiB: ru_maxrss of the run's process; "
          "run MiB: its growth during the run (over imports, mesh, pool, model set-up)")

    by_mesh = [r for r in (results.get((m, mid_density, 1)) for m in meshes) if r is not None]
    by_dens = [r for r in (results.get((mid_mesh, d, 1)) for d in densities) if r is not None]
    single = list({id(r): r for r in by_mesh + by_dens}.values())
    measures = {  # what is fitted: the target is judged on the first (CPU per step)
        "CPU/step": per_step_cpu,
        "CPU/Newton it": lambda r: r["cpu_s"] / max(r["newton"], 1),
        "CPU/factoriz.": lambda r: r["cpu_s"] / max(r["factorizations"], 1),
        "run memory": lambda r: max(r["peak_rss_MiB"] - r["rss_before_run_MiB"], 1e-3),
    }
    axes = ((f"network elements (RVEs), density {mid_density:g}", by_mesh, lambda r: r["n_rves"]),
            (f"mean fibers per RVE, mesh {mid_mesh}", by_dens, lambda r: r["mean_fibers"]),
            ("RVEs x mean fibers, all single-thread runs", single, lambda r: r["n_rves"] * r["mean_fibers"]))
    print(f"\nfitted exponents (log-log least squares; {len(by_mesh)} meshes, {len(by_dens)} densities); "
          f"target: CPU/step exponent <= {EXPONENT_TARGET}")
    print(f"  {'versus':44s} " + " ".join(f"{m:>13s}" for m in measures) + "  target")
    for name, rs, xf in axes:
        e = {m: loglog_slope([xf(r) for r in rs], [f(r) for r in rs]) for m, f in measures.items()}
        e0 = e["CPU/step"]
        print(f"  {name:44s} " + " ".join(f"{e[m]:13.3f}" for m in measures)
              + f"  {verdict(e0, e0 <= EXPONENT_TARGET)}")
    if len(by_dens) >= 2:
        e_fill = loglog_slope([r["mean_L_blocks"] for r in by_dens],
                              [r["cpu_s"] / max(r["factorizations"], 1) for r in by_dens])
        e_int = loglog_slope([r["mean_fibers"] for r in by_dens], [r["mean_interior"] for r in by_dens])
        e_blk = loglog_slope([r["mean_fibers"] for r in by_dens], [r["mean_L_blocks"] for r in by_dens])
        print(f"  across densities: interior crosslinks ~ fibers^{e_int:.2f}, L blocks ~ fibers^{e_blk:.2f}, "
              f"CPU/factoriz. ~ (L blocks)^{e_fill:.2f}")
    if single:
        k = [r["cpu_s"] / (r["steps_done"] * r["n_rves"] * r["mean_fibers"]) for r in single]
        print(f"planning constant (single thread): {1e6 * np.median(k):.2f} us CPU per RVE-fiber-step "
              f"(range {1e6 * min(k):.2f}-{1e6 * max(k):.2f}; the first {steps} steps, which need the most "
              "Newton iterations)")

    t1, t2 = results.get((mid_mesh, mid_density, 1)), results.get((mid_mesh, mid_density, 2))
    C = os.cpu_count() or 1
    if t1 and t2:
        speedup = t1["wall_min_s"] / t2["wall_min_s"]
        same = t1["sigma11_last"] == t2["sigma11_last"] and t1["newton"] == t2["newton"]
        print(f"threads 1 -> 2 (mesh {mid_mesh}, density {mid_density:g}, {C} cores): wall speed-up "
              f"{speedup:.2f}x (CPU time ratio {t2['cpu_s'] / t1['cpu_s']:.2f}); target >= {SPEEDUP_TARGET}x: "
              f"{verdict(speedup, speedup >= SPEEDUP_TARGET)}; results identical: {'yes' if same else 'NO'}")
        # CPU / wall of a run = the cores it actually got (the load average lags, and counts this
        # benchmark's own earlier runs): with ~1 core obtained, no code can show a speed-up
        print(f"  cores obtained (CPU / wall): 1-thread run {t1['cpu_s'] / t1['wall_s']:.2f}, 2-thread run "
              f"{t2['cpu_s'] / t2['wall_s']:.2f} of 2 -- below ~1.9 the machine, not the code, bounds the speed-up")
        b1, b2 = t1["thread_cpu_s"], t2["thread_cpu_s"]
        if b1 and b2 and b1[0] > 0 and b2[0] > 0:
            print(f"  CPU per thread, busiest first (steps 1..{steps}; /proc/self/task): 1-thread run "
                  f"{', '.join(f'{b:.2f}' for b in b1[:3])} s, 2-thread run {', '.join(f'{b:.2f}' for b in b2[:3])} s "
                  "(threads beyond the numba ones: OpenBLAS workers)")
            print(f"  idle-core estimate of the speed-up: busiest thread 1-thread / 2-thread = {b1[0] / b2[0]:.2f}x "
                  f"(the critical path if every thread had its own core; it ignores the waits for the slower "
                  f"thread at the end of each RVE batch); target >= {SPEEDUP_TARGET}x on this estimate: "
                  f"{verdict(b1[0] / b2[0], b1[0] / b2[0] >= SPEEDUP_TARGET)} (an estimate, not a measurement)")
        if t1["numba_threads"] < 2:
            print(f"  note: numba.config.NUMBA_NUM_THREADS = {t1['numba_threads']}: the 2-thread run was clamped")
    else:
        print("threads 1 -> 2: not measured (a run failed)")


if __name__ == "__main__":
    main()
