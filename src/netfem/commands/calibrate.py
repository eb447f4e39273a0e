"""``netfem calibrate``: the study's fiber volume fraction from the acellular reference runs.

    netfem calibrate --runs results/calibration/runs/rigid_network_00/seed-*.nc \\
        --target-kPa 10 --at-strain 0.10 [--pools results/networks/pool-*.nc] \\
        --out results/calibration/fiber_scale.json

φ = φ_ref · target / (mean over the runs' seeds of the tangent modulus at the strain); the JSON
records φ, the reference moduli per seed and where the target comes from (netfem.study.calibration).
"""

from __future__ import annotations

import logging

log = logging.getLogger("netfem.calibrate")


def register(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="derive the fiber volume fraction from acellular reference runs",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", nargs="+", required=True, help="reference run files (.nc), one per seed")
    p.add_argument("--target-kPa", type=float, required=True,
                   help="tangent modulus (kPa) of the acellular composite at --at-strain")
    p.add_argument("--at-strain", type=float, required=True, help="engineering strain of the target (a load step's)")
    p.add_argument("--pools", nargs="*", default=(), help="the seeds' network pools, to report the RVE edge L")
    p.add_argument("--out", required=True, help="output .json")
    p.set_defaults(func=main)


def check_arguments(args) -> None:
    """Refuse a target or strain beyond the bounds of the configuration's ``fiber.calibration`` (netfem.limits)."""
    from netfem.commands._util import check_range
    from netfem.limits import MAX_CALIBRATION_TARGET_KPA, MAX_FINAL_STRETCH

    check_range(args.target_kPa, "--target-kPa", MAX_CALIBRATION_TARGET_KPA, "MAX_CALIBRATION_TARGET_KPA", unit="kPa")
    check_range(args.at_strain, "--at-strain", MAX_FINAL_STRETCH - 1.0, "MAX_FINAL_STRETCH - 1")


def main(args) -> int:
    from pathlib import Path

    import xarray as xr

    from netfem.commands._util import check_range
    from netfem.limits import MAX_FIBER_VOLUME_FRACTION
    from netfem.study import layout
    from netfem.study.calibration import calibrate, write_fiber_scale

    check_arguments(args)

    runs = []
    for path in args.runs:
        if not Path(path).is_file():
            raise FileNotFoundError(f"reference run file not found: {path}")
        try:
            run = xr.load_dataset(path)
        except (OSError, ValueError) as err:
            raise ValueError(f"{path}: cannot read the reference run ({err}); delete it and rerun it") from err
        named = layout.run_seed(path)  # the workflow's name: the file holds that seed
        if named is not None and str(run.attrs.get("seed")) != str(named):
            raise ValueError(f"{path} holds seed {run.attrs.get('seed')}, not {named} (a copied or renamed "
                             "run file); delete it and rerun it")
        runs.append(run)
    lengths = {}
    if args.pools:
        from netfem.network.pool import read_pool

        for path in args.pools:
            lengths[str(path)] = [net.total_length for net in read_pool(path)]
    record = calibrate(runs, args.target_kPa, args.at_strain, total_lengths=lengths or None)
    check_range(record["fiber_volume_fraction"], "the calibrated fiber volume fraction (--target-kPa too high for "
                "these runs' fibers?)", MAX_FIBER_VOLUME_FRACTION, "MAX_FIBER_VOLUME_FRACTION")
    record["reference_runs"] = [str(p) for p in args.runs]
    record["reference_pools"] = [str(p) for p in args.pools]
    from netfem.provenance import content_sha256
    from netfem.study.lineage import INPUTS_ATTR, file_sha256, pool_role, run_role

    record[INPUTS_ATTR] = {run_role(record["reference_case"], run.attrs["seed"]): content_sha256(run) for run in runs}
    record[INPUTS_ATTR].update({pool_role(p): file_sha256(p) for p in args.pools})
    write_fiber_scale(record, args.out)
    log.info("fiber volume fraction %.6g (reference %.6g; %s tangent modulus at %.3g: %.4g ± %.2g kPa over %d "
             "seeds, target %.4g kPa)%s → %s", record["fiber_volume_fraction"], record["reference_volume_fraction"],
             record["reference_case"], record["at_strain"], record["reference_tangent_modulus_mean_kPa"],
             record["reference_tangent_modulus_sd_kPa"], len(runs), record["target_tangent_modulus_kPa"],
             f"; RVE edge {record['rve_edge_reference_um']:.3g} → {record['rve_edge_um']:.3g} µm" if lengths else "",
             args.out)
    return 0
