"""Continuum finite-element throughput: assembly, linear solve, full rigid-cell runs.

    .venv/bin/python benchmarks/bench_fem.py [--mesh-dir DIR]

Builds the paper's coarse 10 % and fine 10 % meshes (gmsh) unless --mesh-dir
holds cell10.msh / cell10_fine.msh, and prints medians of repeated timings
(wall clock, one process; the machine's core count is printed alongside).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

from netfem.fem.solver import linear_solve
from netfem.study.cases import CaseSpec
from netfem.study.run import build_problem, run_case

BASE = dict(final_stretch=1.10, n_steps=20, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, fiber_volume_fraction=0.04)


def median_time(fun, repeat=5):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fun()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def get_mesh(mesh_dir: Path | None, name: str, frac: float, n: int, m: int, k: int):
    from netfem.mesh.io import read_mesh

    if mesh_dir is not None and (mesh_dir / f"{name}.msh").is_file():
        return read_mesh(mesh_dir / f"{name}.msh")
    from netfem.mesh.sphere_in_box import build_cell_mesh

    return build_cell_mesh(name, frac, n, m, k)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh-dir", type=Path)
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}  (one process, numba threads unused by the continuum code)")
    for name, frac, n, m, k in (("cell10", 0.10, 4, 1, 10), ("cell10_fine", 0.10, 6, 1, 14)):
        mesh = get_mesh(args.mesh_dir, name, frac, n, m, k)
        for matrix in ("neohookean", "linear"):
            spec = CaseSpec(name=f"rigid_{matrix}_10", matrix=matrix, cell="rigid", mesh=name, **BASE)
            prob = build_problem(spec, mesh)
            x = np.zeros(prob.n_unknowns)
            lin = prob.linearize(x, 0.05)
            t_lin = median_time(lambda: prob.linearize(x, 0.05))
            t_res = median_time(lambda: prob.linearize(x, 0.05, tangent=False))
            K, b = lin.matrix, -lin.residual
            t_sym = median_time(lambda: linear_solve(K, b), 3)
            t_gen = median_time(lambda: spla.splu(K.tocsc()).solve(b), 3)
            run_case(spec, 1, mesh=mesh)  # warm-up (numba caches, imports)
            t0 = time.perf_counter()
            ds = run_case(spec, 1, mesh=mesh)
            t_run = time.perf_counter() - t0
            its = int(ds.newton_iterations.sum())
            print(f"{name:12s} {matrix:10s} elements {mesh.n_elements:5d} free dofs {prob.n_free:5d} "
                  f"nnz(K) {K.nnz:7d} | residual+tangent {t_lin * 1e3:6.1f} ms, residual only {t_res * 1e3:5.1f} ms"
                  f" | solve: symmetric-mode LU {t_sym * 1e3:6.1f} ms, general LU {t_gen * 1e3:6.1f} ms "
                  f"({t_gen / t_sym:.2f}x) | run 20 steps {t_run:6.2f} s, {its} Newton iterations, "
                  f"sigma11(10%) {float(ds.composite_stress_11[-1]):.5f} kPa")


if __name__ == "__main__":
    with tempfile.TemporaryDirectory():
        main()
