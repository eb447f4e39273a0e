"""Cell-pressure constraint (Eq. 10) on the paper's coarse 10 % mesh: cost and the bulk formulation.

    .venv/bin/python benchmarks/bench_constraints.py

Continuum stand-in (Neo-Hookean matrix G = 4.2 kPa, cell 0.42 kPa, ν = 0.3), paper BCs.
Prints medians of repeated wall-clock timings (one process; core count printed):
- the constraint's own linearize (volume, ∂V/∂u, ∂²V/∂u²) vs the material assembly;
- one MechanicalProblem.linearize with and without the constraint;
- the linear solve of the bordered (u, p) system (SuperLU symmetric mode or its fallback),
  vs the same system with p eliminated (bulk: the dense rank-one block (K_c/V0) dV dVᵀ);
- a 20-step incompressible run: Newton iterations per step and the volume drift.
"""

from __future__ import annotations

import os
import time
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from netfem.fem.assembly import Kinematics, MechanicalProblem
from netfem.fem.boundary import paper_bcs
from netfem.fem.constraints import CellPressure
from netfem.fem.materials import NeoHookean, Section
from netfem.fem.solver import linear_solve, solve_path
from netfem.mesh import build_cell_mesh


def median_time(fun, repeat=7):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fun()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def symmetric_mode_ok(K, b) -> bool:
    """Whether linear_solve's first attempt (symmetric mode) is accepted (no fallback)."""
    K = K.tocsc()
    with warnings.catch_warnings():
        warnings.simplefilter("error", spla.MatrixRankWarning)
        try:
            lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
            x = lu.solve(b)
        except (RuntimeError, spla.MatrixRankWarning):
            return False
    scale = np.abs(K).max() * np.abs(x).max() + np.abs(b).max()
    return bool(np.all(np.isfinite(x)) and np.abs(K @ x - b).max() <= 1e-12 * scale)


def main():
    print(f"cores: {os.cpu_count()}")
    m = build_cell_mesh("cell10", 0.1, 4, 1, 10)
    cell = np.nonzero(m.element_region == 1)[0]
    matrix = np.nonzero(m.element_region == 0)[0]
    print(f"mesh: {m.n_elements} elements, {cell.size} in the cell, {m.n_nodes} nodes")
    secs = [Section(NeoHookean(4.2, 0.3), matrix, "matrix"), Section(NeoHookean(0.42, 0.3), cell, "cell")]
    bcs = paper_bcs(m, rigid_cell=False)
    plain = MechanicalProblem(m.nodes, m.hexes, secs, bcs)
    cp = CellPressure(m, cell, mode="incompressible")
    prob = MechanicalProblem(m.nodes, m.hexes, secs, bcs, constraints=[cp])
    print(f"cell dofs: {cp.cell_dofs.size}, nnz(∂²V/∂u²) = {cp._nnz}")

    # a deformed state with a pressure: the converged 5 % state
    xs = []
    solve_path(prob, np.linspace(0.0, 0.05, 6), on_step=lambda k, x, rec: xs.append(x.copy()))
    x, load = xs[-1], 0.05
    u = prob.displacement(x, load)
    kin = Kinematics(u=u, F=None, dndx=prob.dndx, wdet=prob.wdet, hexes=prob.hexes)
    q = x[prob.n_free:]
    cp.linearize(kin, q, True)  # compile
    t_c = median_time(lambda: cp.linearize(kin, q, True))
    t_c0 = median_time(lambda: cp.linearize(kin, q, False))
    t_plain = median_time(lambda: plain.linearize(x[: plain.n_free], load))
    t_prob = median_time(lambda: prob.linearize(x, load))
    print(f"CellPressure.linearize: {1e3 * t_c:.2f} ms with tangent, {1e3 * t_c0:.2f} ms residual only")
    print(f"MechanicalProblem.linearize: {1e3 * t_plain:.2f} ms without, {1e3 * t_prob:.2f} ms with the constraint "
          f"(+{100 * (t_prob / t_plain - 1):.0f} % with continuum materials; docs/facts.md: RVE materials cost 1.2-2 ms per Gauss point, seconds per linearize)")

    lin = prob.linearize(x, load)
    b = -lin.residual
    K = lin.matrix
    t_solve = median_time(lambda: linear_solve(K, b), repeat=5)
    print(f"bordered system: n = {K.shape[0]}, nnz = {K.nnz}, symmetric mode accepted: {symmetric_mode_ok(K, b)}, "
          f"linear_solve {1e3 * t_solve:.1f} ms")
    Kp = plain.linearize(x[: plain.n_free], load).matrix
    t_plain_solve = median_time(lambda: linear_solve(Kp, b[: plain.n_free]), repeat=5)
    print(f"no constraint: n = {Kp.shape[0]}, nnz = {Kp.nnz}, linear_solve {1e3 * t_plain_solve:.1f} ms")
    # bulk with p eliminated: K_uu + (K_c/V0) dV dVᵀ (dense over the cell dofs)
    Kc = 100.0
    dV = -K[: prob.n_free, prob.n_free].toarray().ravel()
    nzv = np.nonzero(dV)[0]
    R = sp.coo_matrix(((Kc / cp.V0) * np.outer(dV[nzv], dV[nzv]).ravel(),
                       (np.repeat(nzv, nzv.size), np.tile(nzv, nzv.size))), shape=Kp.shape).tocsr()
    Ke = (K[: prob.n_free, : prob.n_free] + R).tocsr()
    t_elim = median_time(lambda: linear_solve(Ke, b[: prob.n_free]), repeat=5)
    lu_b = spla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    lu_e = spla.splu(Ke.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    print(f"bulk eliminated (rank-one block): nnz = {Ke.nnz} (+{Ke.nnz - Kp.nnz}), linear_solve {1e3 * t_elim:.1f} ms; "
          f"nnz(L+U) bordered {lu_b.L.nnz + lu_b.U.nnz}, eliminated {lu_e.L.nnz + lu_e.U.nnz}")

    # a full 20-step run
    cp2 = CellPressure(m, cell, mode="incompressible")
    prob2 = MechanicalProblem(m.nodes, m.hexes, secs, bcs, constraints=[cp2])
    drift = []
    t = time.perf_counter()
    recs = solve_path(prob2, np.linspace(0.0, 0.1, 21),
                      on_step=lambda k, x, rec: drift.append(cp2.volume_ratio(prob2.displacement(x, rec.load)) - 1))
    t = time.perf_counter() - t
    its = [r.iterations for r in recs[1:]]
    last = np.array(recs[-1].residuals[-1])
    print(f"20-step incompressible run: {t:.2f} s, Newton iterations per step {its}, "
          f"max |V/V0 - 1| = {np.abs(drift).max():.2e}, p at 10 % = {cp2.pressure():.4f} kPa")
    print(f"last step residuals: {', '.join(f'{r:.1e}' for r in last)}")


if __name__ == "__main__":
    main()
