"""``netfem mesh``: build an eighth-sphere-in-cube hex mesh, write .msh and .vtu."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from netfem.commands._util import check_range, print_json
from netfem.limits import MAX_BOX_RATIO, MAX_CELL_FRACTION, MAX_MESH_DIVISIONS, MIN_BOX_RATIO
from netfem.study import layout

log = logging.getLogger("netfem.mesh")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "mesh",
        help="all-hex mesh of the cell (eighth sphere) in the unit cube",
        description=(
            "Build the all-hexahedral cell-in-box mesh (7 transfinite blocks) and write "
            f"OUT_DIR/{layout.mesh_file('NAME', 'msh')} (MSH 4.1, physical groups cell, matrix, x0..z1, cell_surface) "
            f"and OUT_DIR/{layout.mesh_file('NAME', 'vtu')} (ParaView). Paper meshes: cell05/cell10/cell15 with "
            "--n 4 --m 1 --k 10 (592 hexes), cell10_fine with --n 6 --m 1 --k 14 (1836)."
        ),
    )
    p.add_argument("--name", required=True, help="mesh name, e.g. cell10 (file stem)")
    p.add_argument("--geometry", choices=("cell_in_box", "large_box"), default="cell_in_box",
                   help="cell_in_box (default): the paper's cell in the unit cube at --cell-fraction; large_box: a "
                        "cell of radius 1/--box-ratio in the unit cube, graded radially (the far field of a "
                        "contracting cell)")
    p.add_argument("--cell-fraction", type=float, default=None,
                   help=f"cell_in_box: cell volume fraction, e.g. 0.10 (at most {MAX_CELL_FRACTION:g})")
    p.add_argument("--box-ratio", type=float, default=None,
                   help=f"large_box: box edge over cell radius, {MIN_BOX_RATIO:g} to {MAX_BOX_RATIO:g}")
    p.add_argument("--n", type=int, required=True, help="divisions along block edges")
    p.add_argument("--m", type=int, required=True, help="radial divisions inside the cell")
    p.add_argument("--k", type=int, required=True, help="radial divisions in the matrix")
    p.add_argument("--out-dir", type=Path, default=Path(layout.DEFAULT_RESULTS, layout.MESHES), help="output directory")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=run)


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse a cell fraction or block division beyond netfem.limits, naming the argument, before gmsh starts."""
    large = args.geometry == "large_box"
    needed, other = ("box_ratio", "cell_fraction") if large else ("cell_fraction", "box_ratio")
    if getattr(args, needed) is None:
        raise ValueError(f"--geometry {args.geometry} needs --{needed.replace('_', '-')}")
    if getattr(args, other) is not None:
        raise ValueError(f"--{other.replace('_', '-')} goes with --geometry "
                         f"{'large_box' if other == 'box_ratio' else 'cell_in_box'}, not {args.geometry}")
    if large:
        check_range(args.box_ratio, "--box-ratio (the box_ratio of a configuration's mesh)", MAX_BOX_RATIO,
                    "MAX_BOX_RATIO", low=MIN_BOX_RATIO, low_inclusive=True)
    else:
        check_range(args.cell_fraction, "--cell-fraction (the cell_fraction of a configuration's mesh)",
                    MAX_CELL_FRACTION, "MAX_CELL_FRACTION")
    for name in ("n", "m", "k"):
        check_range(getattr(args, name), f"--{name}", MAX_MESH_DIVISIONS, "MAX_MESH_DIVISIONS", low=1, low_inclusive=True)


def run(args: argparse.Namespace) -> int:
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    check_arguments(args)
    t0 = time.perf_counter()
    if args.geometry == "large_box":
        from netfem.mesh.radial import large_box_mesh

        # the box edge stays 1, as in every mesh of a study: strains and stresses compare across meshes
        mesh = large_box_mesh(args.name, 1.0 / args.box_ratio, 1.0, args.n, args.m, args.k)
    else:
        mesh = build_cell_mesh(args.name, args.cell_fraction, args.n, args.m, args.k)
    seconds = time.perf_counter() - t0
    msh = args.out_dir / layout.mesh_file(args.name, "msh")
    vtu = args.out_dir / layout.mesh_file(args.name, "vtu")
    write_mesh(mesh, msh, vtu)
    md = mesh.metadata
    if args.geometry == "large_box":
        log.info("%s: %d hexes (%d cell, %d matrix), %d nodes; cell radius %.6g in a box of edge 1 (ratio %g), "
                 "radial growth %.4g per layer", mesh.name, md["n_elements"], md["n_cell_elements"],
                 md["n_matrix_elements"], md["n_nodes"], md["a"], args.box_ratio, md["radial_growth"])
        log.info("%s: cell volume %.12f (exact %.12f, relative error %.2e), total volume %.12f", mesh.name,
                 md["cell_volume"], md["cell_volume_exact"], md["cell_volume_error"], md["total_volume"])
        log.info("%s: min scaled Jacobian %.4f (cell %.4f, matrix %.4f); %.2f s", mesh.name, md["min_scaled_jacobian"],
                 md["min_scaled_jacobian_cell"], md["min_scaled_jacobian_matrix"], seconds)
    else:
        log.info(
            "%s: %d hexes (%d cell, %d matrix), %d nodes; radius %.6f (nominal %.6f)",
            mesh.name, md["n_elements"], md["n_cell_elements"], md["n_matrix_elements"],
            md["n_nodes"], md["radius"], md["radius_nominal"],
        )
        log.info(
            "%s: cell volume %.12f (requested %.4f, relative error %.2e), total volume %.12f",
            mesh.name, md["cell_volume"], mesh.cell_fraction, md["cell_volume_error"], md["total_volume"],
        )
        log.info(
            "%s: min scaled Jacobian (Verdict) %.4f (cell %.4f, matrix %.4f); gmsh minSJ %.4f; %.2f s",
            mesh.name, md["min_scaled_jacobian"], md["min_scaled_jacobian_cell"],
            md["min_scaled_jacobian_matrix"], md["gmsh_min_sj"], seconds,
        )
    log.info("wrote %s and %s", msh, vtu)
    if args.json:
        print_json({"name": mesh.name, "cell_fraction": mesh.cell_fraction, "msh": str(msh),
                    "vtu": str(vtu), "mesh_time_s": seconds, **md})
    return 0
