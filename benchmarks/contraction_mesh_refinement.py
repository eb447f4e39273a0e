"""The Hookean decay exponent of the contraction study's C1 on refinements of its far-field mesh.

    .venv/bin/python benchmarks/contraction_mesh_refinement.py [--config config/contraction.yaml]
        [--case contract_linear_02] [--factors 1 2 3 4]

Runs the case (a rigid cell contracting in the linear matrix; one load step: the matrix is linear) on the
large-box mesh of the study with its divisions (n, m, k) multiplied by each factor, and prints the decay
exponent n of the direction-averaged u_r over 1.5 a ≤ r ≤ 5 a with its regression standard error, as the
study's findings measure it (``netfem.analysis.contraction_study.run_measures``), beside the closed forms of
the shells b = L and b = √3 L (``contraction_findings.lame_exponent``). Continuum runs only: seconds to a
minute each on one core.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

from netfem.analysis.contraction_findings import lame_exponent
from netfem.analysis.contraction_study import run_measures
from netfem.mesh.radial import large_box_mesh
from netfem.study.cases import case_spec, mesh_spec
from netfem.study.config import load_config
from netfem.study.run import run_case


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="config/contraction.yaml")
    p.add_argument("--case", default="contract_linear_02")
    p.add_argument("--factors", type=int, nargs="+", default=[1, 2, 3, 4])
    args = p.parse_args()
    config = load_config(args.config)
    spec = replace(case_spec(config, args.case), n_steps=1)
    mesh = mesh_spec(config, spec.mesh)
    if spec.matrix != "linear" or mesh.geometry != "large_box":
        raise SystemExit(f"case {args.case}: needs a linear matrix on a large-box mesh")
    a = 1.0 / mesh.box_ratio
    print(f"{args.case}: cell radius a = 1/{mesh.box_ratio:g} box edges; study mesh (n, m, k) = "
          f"({mesh.n}, {mesh.m}, {mesh.k})")
    for f in args.factors:
        m = large_box_mesh(spec.mesh, a, 1.0, mesh.n * f, mesh.m * f, mesh.k * f)
        r = run_measures(run_case(spec, 1, mesh=m))
        print(f"  ({mesh.n * f}, {mesh.m * f}, {mesh.k * f}): {m.hexes.shape[0]:6d} hexes  n = {r.n:.4f}  "
              f"standard error {r.n_se:.4f}  ({r.n_points} bins)", flush=True)
    bounds = [lame_exponent(r.cell_radius, b, spec.G_m_kPa, spec.nu_m, spec.outer) for b in (1.0, math.sqrt(3))]
    print(f"  closed forms, outer {spec.outer}: n = {bounds[0]:.4f} (b = L), {bounds[1]:.4f} (b = √3 L)")


if __name__ == "__main__":
    main()
