"""Mesh convergence of the rigid-cell linear composite modulus E* against Hashin (Eqs. 6-7).

Builds the 5, 10, 15 % meshes at three resolutions, runs the linear rigid-cell
case on each and prints E* and its deviation from Hashin's rigid-inclusion
value. Used to choose the resolution of the rigid-cell meshes (README,
"Reproduction notes").

    .venv/bin/python benchmarks/continuum_mesh_convergence.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from netfem.mesh import build_cell_mesh
from netfem.study.cases import case_spec
from netfem.study.config import load_config
from netfem.study.run import run_case
from netfem.theory.hashin import hashin_rigid

RESOLUTIONS = {"coarse": (4, 1, 10), "fine": (6, 1, 14), "finer": (8, 2, 20)}
REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    cfg = load_config(REPO / "config" / "config.yaml")
    print(f"cores: {os.cpu_count()}")
    print(f"{'c':>4} {'mesh':>7} {'elements':>8} {'E* (kPa)':>9} {'Hashin':>8} {'dev %':>6} {'nu*':>7} {'s':>6}")
    for frac in (0.05, 0.10, 0.15):
        spec = case_spec(cfg, f"rigid_linear_{round(100 * frac):02d}")
        h = hashin_rigid(frac, spec.G_m_kPa, spec.nu_m)
        for res, (n, m, k) in RESOLUTIONS.items():
            mesh = build_cell_mesh(spec.mesh, frac, n, m, k)
            t0 = time.perf_counter()
            ds = run_case(spec, seed=1, mesh=mesh)
            dt = time.perf_counter() - t0
            E, nu = float(ds["E_secant_kPa"]), float(ds["composite_poisson_ratio"][-1])
            print(f"{100 * frac:4.0f} {res:>7} {mesh.n_elements:8d} {E:9.4f} {float(h.E):8.4f} "
                  f"{100 * (E / float(h.E) - 1):6.2f} {nu:7.4f} {dt:6.2f}")


if __name__ == "__main__":
    main()
