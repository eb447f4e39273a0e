"""Time the paper's meshes: build (gmsh, 2 passes for the radius correction), write, read.

Run: .venv/bin/python benchmarks/bench_mesh.py   (prints a table; asserts nothing)
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from netfem.mesh.io import read_mesh, write_mesh
from netfem.mesh.sphere_in_box import PAPER_MESHES, build_cell_mesh


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    print(f"cores available: {len(os.sched_getaffinity(0))}; gmsh single-threaded; best of 5")
    build_cell_mesh("warmup", 0.1, 2, 1, 2)  # numba compile / cache load
    print(f"{'mesh':12s} {'hexes':>6s} {'cell':>5s} {'build s':>8s} {'write s':>8s} {'read s':>7s} "
          f"{'minSJ':>7s} {'cellVolErr':>10s} {'faceting':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in PAPER_MESHES.items():
            t_build, mesh = best_of(lambda: build_cell_mesh(name, *spec))
            msh, vtu = Path(tmp) / f"{name}.msh", Path(tmp) / f"{name}.vtu"
            t_write, _ = best_of(lambda: write_mesh(mesh, msh, vtu))
            t_read, _ = best_of(lambda: read_mesh(msh))
            md = mesh.metadata
            print(f"{name:12s} {md['n_elements']:6d} {md['n_cell_elements']:5d} {t_build:8.3f} "
                  f"{t_write:8.3f} {t_read:7.3f} {md['min_scaled_jacobian']:7.4f} "
                  f"{md['cell_volume_error']:10.1e} {md['cell_volume_error_nominal_radius']:9.2e}")


if __name__ == "__main__":
    main()
