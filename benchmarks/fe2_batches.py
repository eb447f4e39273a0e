"""Where an FE² run's RVE work goes, per macroscopic iterate, and a replay bench for RVE-kernel changes.

    .venv/bin/python benchmarks/fe2_batches.py capture --case cell_equal_compressible --steps 7 \
        --dump-steps 4,6 --out /tmp/fe2-batches [--config config/config.yaml] [--results results] [--seed 1]
    .venv/bin/python benchmarks/fe2_batches.py replay /tmp/fe2-batches/*.npz [--save-reference] [--material]

``capture`` runs the first ``--steps`` steps of a network case (one thread, the meshes and pool
of ``--results``) and prints, for every evaluation of every network section (macroscopic iterate
``it`` of step ``k``), the RVE factorizations (sum, median, 90th/99th percentile, max) and its CPU
time; then the share of a step's factorizations per iterate. For the steps of ``--dump-steps`` it
saves the inputs of the *first* evaluation of the step — the RVE batch of the load increment
itself: network ids, F, the warm-start state (positions, F, sensitivities) and the accepted state
of the step before — as ``<case>-<section>-step<k>.npz``.

With ``--all-iterates`` every evaluation of those steps is saved (``<case>-<section>-step<k>-it<i>.npz``:
the cheap late iterates too, whose RVEs are converged at entry or nearly so).

``replay`` re-solves each saved batch with the kernel of this checkout (``--material``: through
``NetworkMaterial.evaluate``, the FE² material with its batch-level rescue and the conversion to P and
dP/dF) and prints factorizations, Newton iterations and CPU time; ``--save-reference`` stores the
stresses beside the batch, and later replays report how many RVEs changed stress by more than 1e-6 (relative) and the largest change —
so a kernel change can be checked for bit-identity (max 0) or for a change of equilibrium branch
(session-5 experiments: docs/dev-notes/fe2-performance.md).

Figures are CPU time (time.process_time) of one thread; the machine's core count is printed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np


def _state_arrays(prefix: str, st) -> dict:
    return {f"{prefix}_{k}": getattr(st, k) for k in ("network_ids", "offset", "x", "F", "sens", "has_sens")}


def _state_from(z, prefix: str):
    from netfem.rve import RVEBatchState

    return RVEBatchState(*(z[f"{prefix}_{k}"] for k in ("network_ids", "offset", "x", "F", "sens", "has_sens")))


def capture(args) -> None:
    import netfem.fem.materials.network as nm
    from netfem.network.pool import read_pool
    from netfem.study.cases import runnable_spec
    from netfem.study.config import load_config
    from netfem.study.multiscale import run_network
    from netfem.study.run import load_mesh

    cfg = load_config(args.config)
    spec = dataclasses.replace(runnable_spec(cfg, args.case, args.results), threads=1)
    mesh = load_mesh(Path(args.results) / "meshes" / f"{spec.mesh}.msh")
    pool_path = Path(args.results) / "networks" / f"pool-{args.seed}.nc"
    pool = read_pool(pool_path)
    dump = {int(s) for s in args.dump_steps.split(",") if s}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    step, iterate, before, rows = {}, {}, {}, []
    evaluate, accept = nm.NetworkMaterial.evaluate, nm.NetworkMaterial.accept

    def section(mat) -> str:
        return mat.name.split()[0]

    def wrapped_evaluate(self, F, tangent=True):
        key = id(self)
        k, it = step.get(key, 0), iterate.get(key, 0)
        if (it == 0 or args.all_iterates) and k in dump and key in before:
            name = f"{args.case}-{section(self)}-step{k}" + (f"-it{it}" if args.all_iterates else "")
            path = out / f"{name}.npz"
            np.savez(path, F=np.asarray(F), pool=str(pool_path), params=json.dumps(dataclasses.asdict(self.params)),
                     **_state_arrays("trial", self.trial), **_state_arrays("prev", before[key]))
        f0 = self._counters["factorizations"]
        t0 = time.process_time()
        response = evaluate(self, F, tangent)
        f = self.last.factorizations
        rows.append((k, it, section(self), self._counters["factorizations"] - f0, time.process_time() - t0,
                     *np.percentile(f, [50, 90, 99]), int(f.max())))
        iterate[key] = it + 1
        return response

    def wrapped_accept(self):
        before[id(self)] = self.accepted.copy()
        accept(self)
        step[id(self)] = step.get(id(self), 0) + 1
        iterate[id(self)] = 0

    class Stop(Exception):
        pass

    def after(k):
        if k >= args.steps:
            raise Stop

    nm.NetworkMaterial.evaluate, nm.NetworkMaterial.accept = wrapped_evaluate, wrapped_accept
    try:
        run_network(spec, args.seed, mesh, pool, after_step=after)
    except Stop:
        pass
    finally:
        nm.NetworkMaterial.evaluate, nm.NetworkMaterial.accept = evaluate, accept
    print(f"cores: {os.cpu_count()}; {args.case}, seed {args.seed}, steps 1-{args.steps}, one thread")
    print(" step  it  section    factorizations   p50   p90   p99    max   CPU [s]")
    for k, it, name, fsum, cpu, p50, p90, p99, fmax in rows:
        if k >= 1:
            print(f" {k:4d} {it:3d}  {name:8s} {fsum:16d} {p50:5.0f} {p90:5.0f} {p99:5.0f} {fmax:6d} {cpu:9.2f}")
    print("share of a step's factorizations per macroscopic iterate (all sections):")
    for k in sorted({r[0] for r in rows if r[0] >= 1}):
        per_it = {}
        for r in rows:
            if r[0] == k:
                per_it[r[1]] = per_it.get(r[1], 0) + r[3]
        tot = sum(per_it.values())
        print(f"  step {k}: " + " ".join(f"{100 * per_it[i] / tot:.0f}%" for i in sorted(per_it)) + f"  ({tot} total)")
    print("saved:", " ".join(sorted(p.name for p in out.glob(f"{args.case}-*.npz"))) or "nothing")


def replay(args) -> None:
    from netfem.fem.materials.network import NetworkMaterial
    from netfem.network.pool import read_pool
    from netfem.rve import RVEParams, prepare_networks, solve_rve_batch

    prepared = {}
    print(f"cores: {os.cpu_count()}; one thread")
    print(" batch                                         RVEs  factorizations   p50   p90    max  iterations"
          "  CPU [s]  changed > 1e-6   max change")
    for name in args.batches:
        z = np.load(name)
        params = RVEParams(**{k: tuple(v) if isinstance(v, list) else v for k, v in json.loads(str(z["params"])).items()})
        pool = str(z["pool"])
        if pool not in prepared:
            prepared[pool] = prepare_networks(read_pool(pool))
        prep = prepared[pool]
        state = _state_from(z, "trial")
        if args.material:
            # the FE² material itself: the batch-level rescue, P and dP/dF (element networks: every 8th)
            mat = NetworkMaterial(prep, state.network_ids[::8], params, threads=1)
            warm = NetworkMaterial(prep, state.network_ids[:1], params, threads=1)  # compile
            warm.trial = state.subset(range(8))
            warm.evaluate(z["F"][:8])
            mat.trial = state
            t0 = time.process_time()
            mat.evaluate(z["F"])
            cpu = time.process_time() - t0
            r = mat.last
            f_total = mat.take_counters()["factorizations"]
        else:
            solve_rve_batch(prep, state.network_ids[:1], z["F"][:1], state.subset([0]), params, threads=1)  # compile
            t0 = time.process_time()
            r = solve_rve_batch(prep, state.network_ids, z["F"], state, params, threads=1)
            cpu = time.process_time() - t0
            f_total = int(r.factorizations.sum())
        ref_path = Path(name).with_suffix(".reference.npy")
        if args.save_reference:
            np.save(ref_path, r.sigma)
        changed = "-"
        if ref_path.exists():
            ref = np.load(ref_path)
            rel = np.abs(r.sigma - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))
            changed = f"{int(np.sum(rel > 1e-6)):14d}   {rel.max():.2e}"
        f = r.factorizations
        print(f" {Path(name).name[:44]:44s} {f.size:5d} {f_total:15d} {np.median(f):5.0f} {np.percentile(f, 90):5.0f} "
              f"{f.max():6d} {r.iterations.sum():11d} {cpu:8.2f}  {changed}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="mode", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--case", default="cell_equal_compressible")
    c.add_argument("--steps", type=int, default=7)
    c.add_argument("--dump-steps", default="", help="comma-separated steps whose first batch is saved")
    c.add_argument("--all-iterates", action="store_true",
                   help="save every evaluation of those steps (<case>-<section>-step<k>-it<i>.npz), not only the first")
    c.add_argument("--out", default="/tmp/fe2-batches")
    c.add_argument("--config", default="config/config.yaml")
    c.add_argument("--results", default="results")
    c.add_argument("--seed", type=int, default=1)
    r = sub.add_parser("replay")
    r.add_argument("batches", nargs="+")
    r.add_argument("--save-reference", action="store_true")
    r.add_argument("--material", action="store_true",
                   help="through NetworkMaterial.evaluate (the FE² material: batch-level rescue, P and dP/dF) "
                        "instead of solve_rve_batch; factorizations then include the rescue's")
    args = p.parse_args()
    if args.mode == "capture":
        if args.steps < 1:
            sys.exit("--steps must be >= 1")
        capture(args)
    else:
        replay(args)


if __name__ == "__main__":
    main()
