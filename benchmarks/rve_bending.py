"""Cost of crosslink bending (RVEParams.bending_scale) on single RVEs along a loading path, side by side.

    .venv/bin/python benchmarks/rve_bending.py [--pool-size 6] [--scales 0 0.02 0.2 1] [--steps 20] [--reps 20]

Networks: the creeping RVE of tests/data/creeping_rve_pool1_network83.npz (network 83 of the paper's
pool 1) and the first ``--pool-size`` networks of pool 1 (``generate_pool(1, n)``). Path: ``--steps``
increments of 0.5 % axial stretch with the lateral faces moved in by 0.86 × the axial strain (the
prescribed path on which the creeping RVE was measured), every step warm-started from the last, with
tangents and the FE² material's rescue (``netfem.rve.rescue.RescueOptions()``), on one thread. Each
bending scale (0: the paper's truss, 1: the derived EI/ℓ) runs the whole path on its own.

Printed per scale, for the creeping RVE and for the pool networks together:

* factorizations per solve (one RVE, one step; tangent included), the largest single step, and Newton
  iterations per solve;
* CPU per solve (ms) and CPU per factorization inside the solves (solve CPU / factorizations: assembly,
  line search and solves included);
* CPU per bare LDLᵀ factorization (µs; ``ldl_factor`` of the converged stiffness, the fastest of
  ``--reps``), the blocks of L (the denser pattern) and the spring count;
* max over the path of |σ11 - σ11(truss)| / σ11(truss) at the last step (how much the model moved);
* median spring stiffness k_p / (A L).

CPU is ``time.process_time`` of this process (the machine may be shared; the figures are rates and
ratios, the core count and load average are printed with them). Not a test: no figure is asserted.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CREEPING = REPO / "tests" / "data" / "creeping_rve_pool1_network83.npz"


def _networks(pool_size: int):
    from netfem.network.model import Network
    from netfem.network.pool import generate_pool

    d = np.load(CREEPING)
    return [Network(d["node_xyz"], d["fiber_nodes"], d["boundary_face"])] + list(generate_pool(1, pool_size))


def _path_F(steps: int) -> list[np.ndarray]:
    e = 0.005 * np.arange(1, steps + 1)
    return [np.diag([1 + s, 1 - 0.86 * s, 1 - 0.86 * s]) for s in e]


def _bare_factor_us(prep, k, x, F, params, reps: int) -> float:
    """Fastest of ``reps`` block LDLᵀ factorizations of network k's K_ii at (x, F), µs."""
    from netfem.rve.assembly import assemble
    from netfem.rve.bending import assemble_bending
    from netfem.rve.ldl import ldl_factor

    si = slice(prep.int_off[k], prep.int_off[k + 1])
    sb = slice(prep.bnd_off[k], prep.bnd_off[k + 1])
    sf = slice(prep.fib_off[k], prep.fib_off[k + 1])
    sp = slice(prep.pair_off[k], prep.pair_off[k + 1])
    n = si.stop - si.start
    xb = prep.X_bnd[sb] @ F.T
    g, rb, Kx = np.zeros((n, 3)), np.zeros_like(xb), np.zeros((prep.n_blocks[k], 3, 3))
    assemble(prep.fib_end[sf], prep.fib_L0[sf], prep.fib_blk[sf], x, xb, params.B, g, rb, Kx, True)
    if params.bending_factor > 0:
        assemble_bending(prep.pair_end[sp], prep.pair_c0[sp], prep.pair_kref[sp], prep.pair_blk[sp],
                         params.bending_factor, x, xb, g, rb, Kx, True)
    col = prep.colptr[prep.ptr_off[k]:prep.ptr_off[k + 1]]
    pat = (col, prep.rowidx[prep.blk_off[k]:prep.blk_off[k + 1]], prep.rowptr[prep.ptr_off[k]:prep.ptr_off[k + 1]],
           prep.rowk[prep.row_off[k]:prep.row_off[k + 1]], prep.rowq[prep.row_off[k]:prep.row_off[k + 1]])
    for j in range(n):  # the solver's shift keeps exactly-zero modes factorable
        Kx[col[j]] += 1e-8 * np.abs(Kx[col[j]]).max() * np.eye(3)
    D, pos = np.zeros((n, 3)), np.zeros(n, np.int64)
    best = np.inf
    L = Kx.copy()
    for _ in range(reps):
        L[...] = Kx
        c0 = time.process_time()
        for _ in range(20):
            L[...] = Kx
            ldl_factor(n, *pat, L, D, pos, False)
        best = min(best, (time.process_time() - c0) / 20)
    return best * 1e6


def run_scale(nets, scale: float, steps: int, reps: int) -> dict:
    from netfem.rve import RescueOptions, RVEBatchState, RVEParams, prepare_networks, solve_rve_batch_rescued

    params = RVEParams(bending_scale=scale)
    prep = prepare_networks(nets, bending=scale > 0)
    # compile / warm the caches on a throwaway copy
    w = RVEBatchState.create(prep, [0])
    solve_rve_batch_rescued(prep, [0], np.diag([1.001, 1, 1])[None], w, params, rescue=RescueOptions(), threads=1)
    ids = np.arange(len(nets))
    state = RVEBatchState.create(prep, ids)
    fact = np.zeros((steps, ids.size), np.int64)
    iters = np.zeros((steps, ids.size), np.int64)
    cpu = np.zeros((steps, ids.size))
    sig11 = np.zeros((steps, ids.size))
    for s, F in enumerate(_path_F(steps)):
        for r in ids:  # one RVE at a time, to time each
            sub = state.subset([r])
            c0 = time.process_time()
            res, _ = solve_rve_batch_rescued(prep, [r], F[None], sub, params, rescue=RescueOptions(), threads=1)
            cpu[s, r] = time.process_time() - c0
            res.check()
            a, b = state.offset[r], state.offset[r + 1]
            state.x[a:b] = sub.x
            state.sens[a:b] = sub.sens
            state.F[r] = sub.F[0]
            state.has_sens[r] = sub.has_sens[0]
            fact[s, r] = res.factorizations[0]
            iters[s, r] = res.iterations[0]
            sig11[s, r] = res.sigma[0, 0, 0]
    Fend = _path_F(steps)[-1]
    bare = np.array([_bare_factor_us(prep, k, state.positions(k), Fend, params, reps) for k in ids])
    kp = prep.pair_kref * params.bending_factor
    net_of_pair = np.repeat(ids, prep.n_pairs)
    return dict(fact=fact, iters=iters, cpu=cpu, sig11=sig11, bare=bare, blocks=prep.n_blocks.copy(),
                pairs=prep.n_pairs.copy(), kp=kp, net_of_pair=net_of_pair)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pool-size", type=int, default=6)
    ap.add_argument("--scales", type=float, nargs="+", default=[0.0, 0.02, 0.2, 1.0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--reps", type=int, default=20, help="repetitions of the bare factorization timing (min)")
    args = ap.parse_args(argv)
    import numba

    numba.set_num_threads(1)
    print(f"cores: os.cpu_count() = {os.cpu_count()}, one numba thread; load average {os.getloadavg()}", flush=True)
    nets = _networks(args.pool_size)
    out = {}
    for s in args.scales:
        c0 = time.time()
        out[s] = run_scale(nets, s, args.steps, args.reps)
        print(f"scale {s:g} done in {time.time() - c0:.0f} s wall", flush=True)
    truss = out.get(0.0)
    groups = (("creeping RVE (pool 1, network 83)", slice(0, 1)),
              (f"pool 1 networks 0-{args.pool_size - 1}", slice(1, len(nets))))
    cols = [f"s={s:g}" for s in args.scales]
    for title, g in groups:
        print(f"\n{title}, {args.steps} steps of 0.5 % (lateral -0.86x), per RVE solve:")
        print(f"{'':38s}" + "".join(f"{c:>12s}" for c in cols))

        def row(label, vals, fmt):
            print(f"{label:38s}" + "".join(f"{v:>12{fmt}}" for v in vals))

        def kp_median(o):
            sel = (o["net_of_pair"] >= g.start) & (o["net_of_pair"] < g.stop)
            return float(np.median(o["kp"][sel])) if sel.any() else 0.0

        row("median k_p / (A L)", [kp_median(out[s]) for s in args.scales], ".2e")
        row("springs", [int(out[s]["pairs"][g].sum()) for s in args.scales], "d")
        row("blocks of L", [int(out[s]["blocks"][g].sum()) for s in args.scales], "d")
        row("factorizations / solve", [out[s]["fact"][:, g].mean() for s in args.scales], ".2f")
        row("largest step (factorizations)", [int(out[s]["fact"][:, g].max()) for s in args.scales], "d")
        row("Newton iterations / solve", [out[s]["iters"][:, g].mean() for s in args.scales], ".2f")
        row("factorizations, whole path", [int(out[s]["fact"][:, g].sum()) for s in args.scales], "d")
        row("CPU / solve (ms)", [1e3 * out[s]["cpu"][:, g].mean() for s in args.scales], ".3f")
        row("CPU / factorization in solves (us)",
            [1e6 * out[s]["cpu"][:, g].sum() / out[s]["fact"][:, g].sum() for s in args.scales], ".1f")
        row("CPU / bare LDL factorization (us)", [out[s]["bare"][g].mean() for s in args.scales], ".1f")
        row("CPU whole path (s)", [out[s]["cpu"][:, g].sum() for s in args.scales], ".3f")
        if truss is not None:
            row("CPU whole path / truss", [out[s]["cpu"][:, g].sum() / truss["cpu"][:, g].sum()
                                           for s in args.scales], ".3f")
            ref = truss["sig11"][-1, g]
            row("max|dsigma11| / sigma11(truss, end)",
                [float(np.max(np.abs(out[s]["sig11"][:, g] - truss["sig11"][:, g]).max(axis=0) / np.abs(ref)))
                 for s in args.scales], ".3f")
    print(f"\nload average at the end {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
