"""RVE solver throughput: compiled netfem.rve vs a plain scipy.sparse implementation.

    .venv/bin/python benchmarks/rve_throughput.py [--seed 1] [--pool-size 20] [--copies 10]

Prints, for a pool of ~350-fiber Voronoi networks:
 (a) warm-started Newton increments per second per core, 0.5% strain increment
     from a converged state (states at 2.5, 5 and 7.5% of the path to
     F = diag(1.1, 0.95, 0.95), each advanced by one 0.5% step);
 (b) full solves per second from the undeformed state to F = diag(1.1, 0.95, 0.95)
     (the paper's path: 20 warm-started increments of 0.5%, tangents included);
 (c) tangent evaluations per second (converged state, unchanged F: residual check,
     factorization, 9-column condensation);
 (d) the speed-up from 1 to 2 threads of the batched increment + tangent;
 (e) the same figures for the scipy.sparse implementation (benchmarks/rve_scipy.py,
     same algorithm) on the same networks and states, and the ratios.
Single-thread figures are CPU time per RVE (time.process_time; the machine is
shared, wall time is also printed); the threading figure is wall time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rve_scipy import ScipyRVE  # noqa: E402

from netfem.network.pool import generate_pool  # noqa: E402
from netfem.rve import RVEBatchState, prepare_networks, solve_rve_batch  # noqa: E402

F_END = np.diag([1.1, 0.95, 0.95])
STEPS = 20
BASE_STEPS = (5, 10, 15)


def F_at(s):
    return np.eye(3) + s / STEPS * (F_END - np.eye(3))


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--pool-size", type=int, default=20)
    ap.add_argument("--copies", type=int, default=100,
                    help="RVEs per network in the batched runs (the threading figure needs a batch of ~thousands, as in FE²)")
    ap.add_argument("--scipy-networks", type=int, default=10)
    args = ap.parse_args(argv)

    print(f"cores: os.cpu_count() = {os.cpu_count()}, numba threads available = {numba.config.NUMBA_NUM_THREADS}, "
          f"threading layer = {numba.config.THREADING_LAYER}, load average = {os.getloadavg()}")
    pool = generate_pool(args.seed, args.pool_size)
    prep = prepare_networks(pool)
    nf = pool.n_fibers
    print(f"pool seed {args.seed}: {len(pool)} networks, {nf.mean():.0f} ± {nf.std():.0f} fibers, "
          f"{prep.n_interior.mean():.0f} interior crosslinks ({3 * prep.n_interior.mean():.0f} DOFs), "
          f"{prep.n_blocks.mean():.0f} 3x3 blocks in L")
    ids = np.arange(len(pool))
    # Compile (cached after the first run) outside the timings.
    solve_rve_batch(prep, ids[:1], F_at(1)[None], RVEBatchState.create(prep, ids[:1]), threads=1)

    # (b) full path, compiled, one thread; keep the states at the base steps.
    state = RVEBatchState.create(prep, ids)
    bases = {}
    facts_path = np.zeros(len(ids))
    iters_path = np.zeros(len(ids))
    w_path = c_path = 0.0
    for s in range(1, STEPS + 1):
        res, w, c = timed(lambda: solve_rve_batch(prep, ids, np.repeat(F_at(s)[None], len(ids), 0), state,
                                                  threads=1, raise_on_failure=True))
        w_path += w
        c_path += c
        facts_path += res.factorizations
        iters_path += res.iterations
        if s in BASE_STEPS:
            bases[s] = state.copy()
    print("\n== compiled (netfem.rve), 1 thread ==")
    print(f"(b) full solve (20 increments + tangents) to diag(1.1, 0.95, 0.95): {c_path / len(ids) * 1e3:.2f} ms CPU "
          f"per RVE ({len(ids) / c_path:.1f} full solves/s per core; wall {w_path / len(ids) * 1e3:.2f} ms); "
          f"factorizations per path {facts_path.mean():.1f} (median {np.median(facts_path):.0f}), "
          f"Newton iterations per increment {iters_path.mean() / STEPS:.2f}")

    # Batched warm-started increments: copies of every network, from each base state.
    rep = np.repeat(ids, args.copies)
    n = rep.size

    def batch_state(s):
        # RVE k of the base state is network k (one RVE per network, all at the same F, with
        # sensitivities from the base step's tangent): copies of them for the replicated ids
        return bases[s].subset(rep)

    stats = {}
    for label, tangent, threads in (("inc", False, 1), ("inc+tan", True, 1), ("tan", True, 1),
                                    ("inc+tan 2T", True, 2)):
        w_tot = c_tot = 0.0
        it = fa = 0.0
        for s in BASE_STEPS:
            st = batch_state(s)
            Fn = np.repeat(F_at(s + (0 if label == "tan" else 1))[None], n, 0)
            res, w, c = timed(lambda: solve_rve_batch(prep, rep, Fn, st, tangent=tangent, threads=threads,
                                                      raise_on_failure=True))
            w_tot += w
            c_tot += c
            it += res.iterations.mean() / len(BASE_STEPS)
            fa += res.factorizations.mean() / len(BASE_STEPS)
        m = n * len(BASE_STEPS)
        stats[label] = (w_tot / m, c_tot / m, it, fa)
    w, c, it, fa = stats["inc"]
    print(f"(a) warm-started 0.5% increment: {c * 1e3:.3f} ms CPU per RVE -> {1 / c:.0f} increments/s per core "
          f"(wall {w * 1e3:.3f} ms); {it:.2f} Newton iterations, {fa:.2f} factorizations per increment")
    w, c, it, fa = stats["inc+tan"]
    print(f"    increment + tangent: {c * 1e3:.3f} ms CPU per RVE (wall {w * 1e3:.3f} ms; target <= 0.5 ms); "
          f"{fa:.2f} factorizations incl. the tangent's")
    w, c, it, fa = stats["tan"]
    print(f"(c) tangent evaluation at a converged state: {c * 1e3:.3f} ms CPU -> {1 / c:.0f} tangents/s per core "
          f"(wall {w * 1e3:.3f} ms)")
    w2 = stats["inc+tan 2T"][0]
    w1 = stats["inc+tan"][0]
    print(f"(d) increment + tangent, batch of {n} RVEs: wall {w1 * 1e3:.3f} ms/RVE with 1 thread, "
          f"{w2 * 1e3:.3f} ms/RVE with 2 threads -> speed-up {w1 / w2:.2f}x "
          f"(machine shared: load average {os.getloadavg()[0]:.1f})")

    # (e) scipy.sparse implementation, same networks and states.
    ks = ids[: args.scipy_networks]
    print(f"\n== scipy.sparse implementation (benchmarks/rve_scipy.py), {ks.size} networks, 1 thread ==")
    sc = {"inc": [0.0, 0.0], "inc+tan": [0.0, 0.0], "tan": [0.0, 0.0]}
    sc_it = []
    count = 0
    for k in ks:
        sr = ScipyRVE(pool[k])
        order = {nd: i for i, nd in enumerate(sr.interior)}
        perm = np.array([order[nd] for nd in prep.int_node[prep.int_off[k]:prep.int_off[k + 1]]])
        for s in BASE_STEPS:
            x = np.empty((sr.n, 3))
            x[perm] = bases[s].positions(k)
            F0, F1 = F_at(s), F_at(s + 1)
            _, _, sens = sr.tangent(x, F0)  # its own predictor data (untimed, as the compiled state holds it)
            (xn, ok, it, nfa), w, c = timed(lambda: sr.increment(x.copy(), F0, F1, sens))
            assert ok
            sc["inc"][0] += w
            sc["inc"][1] += c
            _, w2_, c2_ = timed(lambda: sr.tangent(xn, F1))
            sc["inc+tan"][0] += w + w2_
            sc["inc+tan"][1] += c + c2_
            _, w3, c3 = timed(lambda: (sr.newton(xn.copy(), F1), sr.tangent(xn, F1)))
            sc["tan"][0] += w3
            sc["tan"][1] += c3
            sc_it.append(it)
            count += 1
    # (b) scipy full path on a few networks.
    cpath = 0.0
    npath = min(3, ks.size)
    for k in ks[:npath]:
        sr = ScipyRVE(pool[k])

        def path():
            x = pool[k].node_xyz[sr.interior].copy()
            F0, sens = np.eye(3), None
            for s in range(1, STEPS + 1):
                x, ok, _, _ = sr.increment(x, F0, F_at(s), sens)
                assert ok
                _, _, sens = sr.tangent(x, F_at(s))
                F0 = F_at(s)

        _, _, c = timed(path)
        cpath += c
    cpath /= npath
    ci = sc["inc"][1] / count
    cit = sc["inc+tan"][1] / count
    ct = sc["tan"][1] / count
    print(f"(a) increment: {ci * 1e3:.3f} ms CPU -> {1 / ci:.0f} increments/s ({np.mean(sc_it):.2f} Newton iterations)")
    print(f"    increment + tangent: {cit * 1e3:.3f} ms CPU (wall {sc['inc+tan'][0] / count * 1e3:.3f} ms)")
    print(f"(b) full solve: {cpath * 1e3:.1f} ms CPU per RVE ({1 / cpath:.2f} full solves/s)")
    print(f"(c) tangent evaluation: {ct * 1e3:.3f} ms CPU -> {1 / ct:.0f} tangents/s")
    print("\n== ratios (scipy / compiled, CPU time, 1 thread) ==")
    print(f"    increment {ci / stats['inc'][1]:.1f}x, increment + tangent {cit / stats['inc+tan'][1]:.1f}x "
          f"(target >= 10x), tangent {ct / stats['tan'][1]:.1f}x, full solve "
          f"{cpath / (c_path / len(ids)):.1f}x")


if __name__ == "__main__":
    main()
