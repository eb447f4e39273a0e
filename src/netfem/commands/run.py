"""``netfem run``: one case and seed → results/runs/{case}/seed-{seed}.nc (+ .xdmf for ParaView).

Two ways to name the case:

    netfem run --spec JSON --seed S [--mesh-file results/meshes/X.msh] --out results/runs/CASE/seed-S.nc
        (what the Snakemake rule calls: the resolved CaseSpec as JSON)
    netfem run --config config/config.yaml --case NAME --seed S [--out ...] [--mesh-file ...]
        (for users: resolves the spec from the config; mesh default results/meshes/{mesh}.msh,
         output default results/runs/{case}/seed-{seed}.nc)
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

from netfem.study import layout

log = logging.getLogger("netfem.run")


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="run one case of the study for one seed",
                              description=__doc__.split("\n\n")[0])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--spec", help="resolved case specification as JSON (CaseSpec.to_json)")
    src.add_argument("--config", help="study configuration YAML (with --case)")
    p.add_argument("--case", help="case name in --config")
    p.add_argument("--seed", type=int, required=True, help="pool seed (continuum cases ignore it)")
    p.add_argument("--mesh-file", help="gmsh mesh (.msh) of the case's mesh; default with --config: "
                                       f"RESULTS/{layout.mesh()}")
    p.add_argument("--pool", help="network pool (.nc) of the seed, for network cases (default with --config: "
                                  f"RESULTS/{layout.pool()}; the continuum cases ignore it)")
    p.add_argument("--fiber-scale", help="fiber-scale calibration (.json of `netfem calibrate`) for network cases "
                                         f"of a calibrated study (default with --config: RESULTS/{layout.fiber_scale()})")
    p.add_argument("--out", help=f"output .nc (default RESULTS/{layout.run()})")
    p.add_argument("--results", default=None, help="results directory RESULTS for the defaults (default: the config's "
                                                   f"results_dir, or {layout.DEFAULT_RESULTS})")
    p.add_argument("--no-paraview", action="store_true", help="do not write the .xdmf time series")
    p.add_argument("--mem-mb", type=float, default=None,
                   help="the job's memory, MB: a run estimated to need more (or more than the machine has) is "
                        "refused before it starts")
    p.add_argument("--threads", type=int, default=None,
                   help="numba threads of a network run (default: the config's run.threads, or 1); changes no number")
    p.add_argument("--restart", action="store_true",
                   help=f"network cases: ignore a checkpoint {layout.checkpoint('{out}')} and start over (by default "
                        "a killed run resumes from its last converged step when the checkpoint matches)")
    p.set_defaults(func=main)


def history_command(args, spec) -> str:
    """The command line for the run file's ``history``: ``netfem run`` with the arguments given, the
    ``--spec`` JSON replaced by the case name and the hash of the spec the file holds (its ``case_spec``
    attribute, the φ of a calibrated case resolved: netfem.study.output.spec_reference)."""
    import shlex

    from netfem.study.output import spec_reference

    words = ["netfem", "run"]
    words += (["--spec", spec_reference(spec)] if args.spec is not None
              else ["--config", str(args.config), "--case", str(args.case)])
    words += ["--seed", str(args.seed)]
    for option in ("mesh_file", "pool", "fiber_scale", "out", "results", "mem_mb", "threads"):
        value = getattr(args, option)
        if value is not None:
            words += [f"--{option.replace('_', '-')}", str(value)]
    words += [f"--{flag.replace('_', '-')}" for flag in ("no_paraview", "restart") if getattr(args, flag)]
    return shlex.join(words)


def main(args) -> int:
    from netfem.fem.solver import ConvergenceError
    from netfem.io import check_target, note_input
    from netfem.study.cases import CaseSpec, case_spec, check_spec
    from netfem.study.config import load_config
    from netfem.study.output import made_by
    from netfem.study.run import check_runnable, run_to_files

    if args.spec is not None:
        if args.case is not None:
            raise ValueError("--case goes with --config, not with --spec")
        spec = check_spec(CaseSpec.from_json(args.spec))  # the bounds a configuration's values meet
    else:
        if not args.case:
            raise ValueError("--config needs --case NAME")
        config = load_config(args.config)
        spec = case_spec(config, args.case)
    if args.mem_mb is not None and not (math.isfinite(args.mem_mb) and args.mem_mb > 0):
        raise ValueError(f"--mem-mb must be a finite number of MB > 0, got {args.mem_mb}")
    if args.threads is not None:
        if args.threads < 1:
            raise ValueError(f"--threads must be >= 1, got {args.threads}")
        spec = dataclasses.replace(spec, threads=args.threads)
    check_runnable(spec)
    # defaults beside the study's other outputs: the config's results_dir (results/ci for the reduced study)
    results = Path(args.results or (config["results_dir"] if args.spec is None else layout.DEFAULT_RESULTS))
    mesh_file = args.mesh_file
    if mesh_file is None and spec.mesh is not None and args.config is not None:
        mesh_file = results / layout.mesh(spec.mesh)
    if spec.mesh is not None and mesh_file is None:
        raise ValueError(f"case '{spec.name}' needs mesh '{spec.mesh}': give --mesh-file")
    out = Path(args.out) if args.out else results / layout.run(spec.name, args.seed)
    log.info("case %s seed %d: matrix %s, cell %s, mesh %s → %s", spec.name, args.seed, spec.matrix,
             spec.cell, mesh_file or "none (constitutive law)", out)
    try:
        pool_file = args.pool
        if pool_file is None and spec.is_network and args.config is not None:
            pool_file = results / layout.pool(args.seed)
        fiber_scale = args.fiber_scale
        if fiber_scale is None and spec.calibrated and args.config is not None:
            fiber_scale = results / layout.fiber_scale()
        if fiber_scale is not None and spec.calibrated and args.config is not None:
            from netfem.study.calibration import check_calibration_current, read_fiber_scale

            check_calibration_current(read_fiber_scale(fiber_scale), config, fiber_scale)
        # refused before the run starts, not after its hours: an output that is one of the inputs or
        # another kind of netfem file
        for path, what in ((mesh_file, "mesh"), (pool_file, "network pool"), (fiber_scale, "fiber-scale calibration")):
            if path is not None:
                note_input(path, what)
        if pool_file is not None:
            _check_pool_seed(pool_file, args.seed)
        check_target(out, "run")
        check_target(layout.paraview_series(out))
        # the run file's history names this command line (the spec that run_to_files resolves: hashed there)
        with made_by(history_command(args, _resolved(spec, fiber_scale))):
            written = run_to_files(spec, args.seed, out, mesh_file=mesh_file, paraview=not args.no_paraview,
                                   pool_file=pool_file, resume=not args.restart, fiber_scale=fiber_scale,
                                   mem_mb=args.mem_mb)
    except ConvergenceError as err:
        log.error("%s", err)
        return 1
    for path in written:
        log.info("wrote %s", path)
    return 0


def _check_pool_seed(pool_file, seed: int) -> None:
    """A run of the study takes its networks from its own seed's pool: ValueError naming the file when the pool
    is another seed's (its file would carry one seed's label and another seed's networks)."""
    import netCDF4

    try:
        with netCDF4.Dataset(pool_file) as nc:
            held = nc.getncattr("seed") if "seed" in nc.ncattrs() else None
    except OSError:
        return  # not readable: the pool reader names the damage
    if held is not None and int(held) != int(seed):
        raise ValueError(f"{pool_file} is the network pool of seed {held}, not of seed {seed}: a run of seed {seed} "
                         f"takes its networks from pool {seed} ({layout.pool(seed)} of the results)")


def _resolved(spec, fiber_scale):
    """``spec`` as ``run_to_files`` will run it: a calibrated spec with the φ of ``fiber_scale``."""
    if not spec.calibrated or fiber_scale is None:
        return spec
    from netfem.study.calibration import read_fiber_scale

    return spec.with_fiber_scale(read_fiber_scale(fiber_scale))
