"""A/B timing of the RVE kernel (netfem.rve.solve_rve_batch) between two checkouts, alternating.

    .venv/bin/python benchmarks/rve_kernel_ab.py OLD_PYTHON NEW_PYTHON [--reps 5] [--pool-size 10] [--copies 20]

OLD_PYTHON / NEW_PYTHON are the interpreters of two virtual environments with netfem installed
editable from the two checkouts (e.g. ../netfem-base/.venv/bin/python .venv/bin/python, with
../netfem-base a worktree of the revision to compare against). Each repetition runs this file as a
child process under A, then under B (order swapped every other repetition, so a drift of the
machine's load hits both alike); a child times, on one thread and in CPU time (time.process_time;
the machine may be shared):

* path: 20 warm-started increments with tangents from F = I to diag(1.1, 0.95, 0.95) (ms per RVE);
* inc, inc+tan: batched warm-started 0.5 % increments without / with tangent from states at
  25/50/75 % of that path (ms per RVE; the fastest of ``--inner`` identical solves);
* tan: the tangent at a converged state (unchanged F; ms per RVE).

Prints every child's figures, then per measure the median of the B/A ratios of the repetitions and
the ratio of the minima (the least disturbed run of each side; < 1: B faster), and
checks that A and B return the same stresses (bit for bit). The first child of each side also
warms numba's cache, and its figures are not used.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

STEPS = 20
BASE_STEPS = (5, 10, 15)


def child(pool_size: int, copies: int, inner: int) -> dict:
    from netfem.network.pool import generate_pool
    from netfem.rve import RVEBatchState, prepare_networks, solve_rve_batch

    F_end = np.diag([1.1, 0.95, 0.95])

    def F_at(s):
        return np.eye(3) + s / STEPS * (F_end - np.eye(3))

    prep = prepare_networks(generate_pool(1, pool_size))
    ids = np.arange(pool_size)
    solve_rve_batch(prep, ids[:1], F_at(1)[None], RVEBatchState.create(prep, ids[:1]), threads=1)  # compile
    state = RVEBatchState.create(prep, ids)
    bases = {}
    c_path = 0.0
    for s in range(1, STEPS + 1):
        c0 = time.process_time()
        res = solve_rve_batch(prep, ids, np.repeat(F_at(s)[None], ids.size, 0), state, threads=1,
                              raise_on_failure=True)
        c_path += time.process_time() - c0
        if s in BASE_STEPS:
            bases[s] = state.copy()
    digest = [float(np.sum(res.sigma)), float(np.sum(res.dsigma_dF))]
    rep = np.repeat(ids, copies)

    def batch_state(s):
        # RVE k of the base state is network k (one RVE per network, all at the same F, with
        # sensitivities from the base step's tangent): copies of them for the replicated ids
        return bases[s].subset(rep)

    out = {"path": c_path / ids.size * 1e3}
    for label, ds, tangent in (("inc", 1, False), ("inc+tan", 1, True), ("tan", 0, True)):
        c_tot = 0.0
        for s in BASE_STEPS:
            Fn = np.repeat(F_at(s + ds)[None], rep.size, 0)
            best = np.inf
            for _ in range(inner):  # the same solve from the same state: keep the least disturbed
                st = batch_state(s)
                c0 = time.process_time()
                r = solve_rve_batch(prep, rep, Fn, st, tangent=tangent, threads=1, raise_on_failure=True)
                best = min(best, time.process_time() - c0)
            c_tot += best
            digest += [float(np.sum(r.sigma)), float(np.sum(r.dsigma_dF))]
        out[label] = c_tot / (rep.size * len(BASE_STEPS)) * 1e3
    out["digest"] = digest
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("old_python")
    ap.add_argument("new_python")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--pool-size", type=int, default=10)
    ap.add_argument("--copies", type=int, default=20)
    ap.add_argument("--inner", type=int, default=3, help="repetitions of each batch solve inside a child (min)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.pool_size, args.copies, args.inner)))
        return 0
    print(f"cores: os.cpu_count() = {os.cpu_count()}, load average = {os.getloadavg()}")
    sides = {"A": args.old_python, "B": args.new_python}
    runs = {"A": [], "B": []}
    for rep in range(args.reps + 1):  # repetition 0 warms the caches
        for side in ("AB" if rep % 2 == 0 else "BA"):
            cmd = [sides[side], os.path.abspath(__file__), "x", "x", "--child", "--pool-size", str(args.pool_size),
                   "--copies", str(args.copies), "--inner", str(args.inner)]
            env = dict(os.environ, NUMBA_NUM_THREADS="1")
            res = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout)
            print(f"rep {rep} {side}: " + ", ".join(f"{k} {v:.3f} ms" for k, v in res.items() if k != "digest")
                  + (" (warm-up)" if rep == 0 else ""), flush=True)
            if rep > 0:
                runs[side].append(res)
    same = all(a["digest"] == b["digest"] for a in runs["A"] for b in runs["B"])
    print(f"A and B results identical: {same}")
    for key in ("path", "inc", "inc+tan", "tan"):
        a = np.array([r[key] for r in runs["A"]])
        b = np.array([r[key] for r in runs["B"]])
        ratio = b / a  # repetition by repetition
        print(f"{key:8s} A median {np.median(a):.3f} ms (min {a.min():.3f}), B median {np.median(b):.3f} ms "
              f"(min {b.min():.3f}); B/A median {np.median(ratio):.3f} (range {ratio.min():.3f}-{ratio.max():.3f}), "
              f"min/min {b.min() / a.min():.3f}")
    print(f"load average at the end = {os.getloadavg()}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
