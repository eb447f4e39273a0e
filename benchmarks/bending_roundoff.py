"""Round-off stalls of the RVE Newton solve with crosslink bending (docs/dev-notes/bending-cost.md, "Open").

    .venv/bin/python benchmarks/bending_roundoff.py cases
        The captured solves of tests/data/bending_roundoff_stalls_pool1.npz (bending_scale 1): status and
        factorizations of the solve; τ = rtol max|F| + atol; max|g| at the returned state; max|g| (kernel
        arithmetic) at the float64 rounding of the exact equilibrium (Newton on the gradient in long double
        from the returned state); the floor ½ max_i Σ_j |K_ij| ulp(x_j); the returned state's distance to the
        exact equilibrium in units of ε max|x|; the extreme eigenvalues of K_ii (dense).
    .venv/bin/python benchmarks/bending_roundoff.py fe2 --results R [--steps 1] [--bending 1]
        benchmarks/multiscale_run.py's run of rigid_network_10 (seed 1, config/config.yaml, one thread) with
        every RVE batch of the material counted: solves, factorizations (sum, max), LOOSE solves, CPU; then
        the per-step records. R holds the cell10 coarse mesh and pool 1 (``netfem mesh`` / ``netfem pool``
        as workflow/rules/mesh.smk and networks.smk run them). To compare kernels, run it from two checkouts
        at the same time (PYTHONPATH=<checkout>/src).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data" / "bending_roundoff_stalls_pool1.npz"
LD = np.longdouble


def _gradient_ld(prep, kb, B, x, xb):
    """Interior gradient (fibers and springs) of network 0 of ``prep`` in long double at positions x, xb."""
    x = np.asarray(x).astype(LD)
    xb = np.asarray(xb).astype(LD)
    n = x.shape[0]

    def pos(e):
        out = np.empty((e.size, 3), dtype=LD)
        m = e >= 0
        out[m] = x[e[m]]
        out[~m] = xb[-1 - e[~m]]
        return out

    fe = prep.fib_end
    d = pos(fe[:, 1]) - pos(fe[:, 0])
    l = np.sqrt((d * d).sum(1))
    lam = l / prep.fib_L0.astype(LD)
    fv = (np.expm1(LD(B) * (lam * lam - 1) / 2) / LD(B) / l)[:, None] * d
    g = np.zeros((n, 3), dtype=LD)
    for s, e in ((1, fe[:, 1]), (-1, fe[:, 0])):
        m = e >= 0
        np.add.at(g, e[m], s * fv[m])
    pe = prep.pair_end
    c0 = prep.pair_c0.astype(LD)
    k = (kb * prep.pair_kref).astype(LD)
    da = pos(pe[:, 0]) - x[pe[:, 1]]
    db = pos(pe[:, 2]) - x[pe[:, 1]]
    la = np.sqrt((da * da).sum(1))[:, None]
    lb = np.sqrt((db * db).sum(1))[:, None]
    ta, tb = da / la, db / lb
    c = (ta * tb).sum(1)
    e_, s_ = c - c0, c + c0
    m_ = 4 - s_ * s_
    w = (k * (4 * e_ / m_ + 4 * e_ * e_ * s_ / m_ ** 2))[:, None]
    Ga = w * (tb - c[:, None] * ta) / la
    Gb = w * (ta - c[:, None] * tb) / lb
    for G, e in ((Ga, pe[:, 0]), (Gb, pe[:, 2])):
        m = e >= 0
        np.add.at(g, e[m], G[m])
    np.add.at(g, pe[:, 1], -Ga - Gb)
    return g


def cases() -> None:
    from netfem.network.model import Network
    from netfem.rve import RVEBatchState, RVEParams, prepare_networks, solve_rve_batch
    from netfem.rve.assembly import assemble
    from netfem.rve.bending import assemble_bending
    from netfem.rve.newton import _set_boundary

    P = RVEParams(bending_scale=1.0)
    eps = np.finfo(np.float64).eps
    d = np.load(DATA)
    print("case  status  fact   tau       max|g|/tau  at rounded exact eq./tau  floor/tau  dist [eps max|x|]  "
          "eig min   eig max")
    for j in range(int(d["n"])):
        net = Network(d[f"c{j}_node_xyz"], d[f"c{j}_fiber_nodes"], d[f"c{j}_boundary_face"])
        prep = prepare_networks([net], bending=True)
        st = RVEBatchState.create(prep, [0])
        rows = np.searchsorted(d[f"c{j}_interior_node"], prep.int_node)
        st.x[...] = d[f"c{j}_x"][rows]
        st.sens[...] = d[f"c{j}_sens"][rows]
        st.F[0] = d[f"c{j}_F_state"]
        st.has_sens[0] = bool(d[f"c{j}_has_sens"])
        F = d[f"c{j}_F"]
        res = solve_rve_batch(prep, [0], F[None], st, P, threads=1)
        x = st.x.copy()
        xb = np.empty_like(prep.X_bnd)
        _set_boundary(prep.X_bnd, F, xb)  # the kernels' boundary positions, bit for bit

        def kernel_g(xx, want_K=False):
            g = np.zeros_like(xx)
            rb = np.zeros_like(xb)
            Kx = np.zeros((int(prep.n_blocks[0]), 3, 3))
            fmax = assemble(prep.fib_end, prep.fib_L0, prep.fib_blk, xx, xb, P.B, g, rb, Kx, want_K)
            assemble_bending(prep.pair_end, prep.pair_c0, prep.pair_kref, prep.pair_blk, P.bending_factor, xx, xb,
                             g, rb, Kx, want_K)
            return g, fmax, Kx

        g, fmax, Kx = kernel_g(x, True)
        tau = P.rtol * fmax + P.atol
        n = x.shape[0]
        K = np.zeros((3 * n, 3 * n))
        for c in range(n):
            for q in range(prep.colptr[c], prep.colptr[c + 1]):
                r = prep.rowidx[q]
                K[3 * r:3 * r + 3, 3 * c:3 * c + 3] = Kx[q]
                if r != c:
                    K[3 * c:3 * c + 3, 3 * r:3 * r + 3] = Kx[q].T
        xl = x.astype(LD)
        for _ in range(4):
            gl = _gradient_ld(prep, P.bending_factor, P.B, xl, xb)
            xl = xl - np.linalg.solve(K, gl.astype(np.float64).ravel()).reshape(n, 3).astype(LD)
        g_round = np.abs(kernel_g(xl.astype(np.float64))[0]).max()
        floor = (np.abs(K) @ (0.5 * np.spacing(np.abs(x)).ravel())).max()
        dist = float(np.abs(xl - x.astype(LD)).max()) / (eps * np.abs(x).max())
        ev = np.linalg.eigvalsh(K)
        print(f"{j:4d}  {int(res.status[0]):6d}  {int(res.factorizations[0]):4d}   {tau:.2e}  {np.abs(g).max() / tau:10.2f}  "
              f"{g_round / tau:24.2f}  {floor / tau:9.2f}  {dist:17.2f}  {ev[0]:.2e}  {ev[-1]:.2e}")


def fe2(args) -> None:
    sys.path.insert(0, str(REPO / "benchmarks"))
    import multiscale_run as mr

    import netfem
    import netfem.fem.materials.network as nm
    from netfem.rve.newton import LOOSE

    orig = nm.solve_rve_batch_rescued
    rows = []

    def counted(prepared, ids, F, state, params, **kw):
        t = time.process_time()
        res, stats = orig(prepared, ids, F, state, params, **kw)
        rows.append((res.status.size, int(res.factorizations.sum()), int(res.factorizations.max()),
                     int(np.count_nonzero(res.status == LOOSE)), time.process_time() - t))
        return res, stats

    nm.solve_rve_batch_rescued = counted
    ns = argparse.Namespace(config=str(REPO / "config" / "config.yaml"), results=args.results, seed=1,
                            steps=args.steps, threads=1, one="rigid_network_10", variant=f"bending={args.bending:g}",
                            stress_file=None)
    r = mr.one_run(ns)
    print(f"netfem from {Path(netfem.__file__).parent}; rigid_network_10 bending={args.bending:g}, seed 1, "
          f"{args.steps} step(s); CPU {r['cpu_s']:.1f} s")
    print(" batch  solves  factorizations  max/solve  LOOSE  CPU [s]  (batch 0: step 0)")
    for b, (n, f, fm, lo, cpu) in enumerate(rows):
        print(f" {b:5d}  {n:6d}  {f:14d}  {fm:9d}  {lo:5d}  {cpu:7.1f}")
    for k in sorted(r["records"], key=int):
        q = r["records"][k]
        print(f" step {k}: Newton {int(q['newton_iterations'])}, RVE solves {int(q['rve_solves'])}, factorizations "
              f"{int(q['rve_factorizations'])}, CPU {q['cpu_s']:.1f} s, sigma11 {q['composite_stress_11']:.14g} kPa")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="mode", required=True)
    sub.add_parser("cases")
    q = sub.add_parser("fe2")
    q.add_argument("--results", required=True)
    q.add_argument("--steps", type=int, default=1)
    q.add_argument("--bending", type=float, default=1.0)
    args = p.parse_args()
    cases() if args.mode == "cases" else fe2(args)


if __name__ == "__main__":
    main()
