"""Network generation throughput and the statistics of the study's pools.

    .venv/bin/python benchmarks/network_generation.py [--size 100] [--seeds 1 2 3]

Prints the time to generate a pool (networks/s, one process, with the core count),
the throughput of the batched orientation-tensor kernel, and for each pool seed:
fibers per network (mean ± sd, min, max), nodes, interior and boundary crosslinks,
the interior connectivity histogram and the mean Ω diagonal (Eq. 11).
Nothing is written.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from netfem.network import generate_pool, generate_voronoi_network
from netfem.network.orientation import orientation_tensors
from netfem.network.stats import pool_summary
from netfem.network.voronoi import voronoi_network_with_report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=100)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = ap.parse_args()
    cores = os.cpu_count()
    generate_voronoi_network(0)  # JIT-compile / load the cache outside the timing

    pools = {}
    for seed in args.seeds:
        t0 = time.perf_counter()
        pools[seed] = generate_pool(seed, args.size)
        dt = time.perf_counter() - t0
        print(f"pool seed {seed}: {args.size} networks in {dt:.2f} s = {args.size / dt:.1f} networks/s "
              f"(one process, {cores} cores on the machine)")

    # what the generator's steps did, summed over the first pool
    totals: dict[str, int] = {}
    for k in range(args.size):
        _, rep = voronoi_network_with_report((args.seeds[0], k))
        for key, v in rep.items():
            totals[key] = totals.get(key, 0) + v
    print(f"generator steps, pool seed {args.seeds[0]} (sums over {args.size} networks):", json.dumps(totals))

    # batched Ω (Eq. 11) over many deformed copies, as a multiscale step needs per element
    pool = pools[args.seeds[0]]
    reps = 50
    xyz = np.tile(pool.node_xyz, (reps, 1))
    fib = np.tile(pool.fiber_nodes, (reps, 1))
    off_n = np.concatenate([[0], np.cumsum(np.tile(pool.n_nodes, reps))])
    off_f = np.concatenate([[0], np.cumsum(np.tile(pool.n_fibers, reps))])
    orientation_tensors(pool.node_xyz, pool.fiber_nodes, pool.node_offset, pool.fiber_offset)
    dt = np.inf
    for _ in range(5):  # best of 5: the machine is shared
        t0 = time.perf_counter()
        orientation_tensors(xyz, fib, off_n, off_f)
        dt = min(dt, time.perf_counter() - t0)
    import numba
    print(f"orientation_tensors: {reps * len(pool)} networks ({fib.shape[0]} fibers) in {dt * 1e3:.1f} ms = "
          f"{reps * len(pool) / dt:.3g} networks/s, {dt / fib.shape[0] * 1e9:.1f} ns/fiber "
          f"(incl. input checks; {numba.get_num_threads()} Numba threads)")

    for seed, pool in pools.items():
        s = pool_summary(pool)
        f, nd, ni, nb = s["fibers"], s["nodes"], s["interior_crosslinks"], s["boundary_crosslinks"]
        hist = s["interior_connectivity_histogram"]
        tot = sum(hist.values())
        print(f"\npool seed {seed} ({s['n_networks']} networks)")
        print(f"  fibers per network   {f['mean']:.1f} ± {f['sd']:.1f}  (min {f['min']:.0f}, max {f['max']:.0f})")
        print(f"  nodes                {nd['mean']:.1f} ± {nd['sd']:.1f}")
        print(f"  interior crosslinks  {ni['mean']:.1f} ± {ni['sd']:.1f}")
        print(f"  boundary crosslinks  {nb['mean']:.1f} ± {nb['sd']:.1f}")
        print(f"  fiber length         {s['fiber_length']['mean']:.4f} ± {s['fiber_length']['sd']:.4f}; "
              f"total length {s['total_length']['mean']:.2f} ± {s['total_length']['sd']:.2f}")
        print("  interior connectivity " + ", ".join(f"{k}: {v} ({100 * v / tot:.2f}%)" for k, v in hist.items()))
        d, sd = s["omega_mean_diagonal"], s["omega_sd_diagonal"]
        se = [s["omega_mean_se"][i][i] for i in range(3)]
        print("  mean Ω diagonal      " + ", ".join(f"{x:.4f} (sd {y:.4f}, se {z:.4f})" for x, y, z in zip(d, sd, se)))
        om = np.array(s["omega_mean"])
        print(f"  mean Ω off-diagonal  {om[0, 1]:+.4f} {om[0, 2]:+.4f} {om[1, 2]:+.4f}")


if __name__ == "__main__":
    main()
