"""``netfem pool``: generate a pool of Voronoi networks and write it to netCDF."""

from __future__ import annotations

import logging
import math
import time

from netfem.commands._util import check_range, print_json
from netfem.limits import MAX_POOL_SIZE, MAX_SEED_DENSITY
from netfem.network.defaults import DEFAULT_BOX_HALF, DEFAULT_SEED_DENSITY, DEFAULT_SHORT_FIBER_TOL
from netfem.study import layout

log = logging.getLogger("netfem.pool")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "pool", help="generate a pool of Voronoi fiber networks (netCDF)",
        description="Generate SIZE Voronoi networks from one integer seed (network k is seeded by "
                    "numpy SeedSequence([SEED, k])) and write them as ragged arrays to netCDF.",
    )
    p.add_argument("--seed", type=int, required=True, help="pool seed (non-negative integer)")
    p.add_argument("--size", type=int, default=100, help="networks in the pool (default 100)")
    p.add_argument("--seed-density", type=float, default=DEFAULT_SEED_DENSITY,
                   help=f"Voronoi seeds per unit volume (default {DEFAULT_SEED_DENSITY}: ~350 fibers; at most "
                        f"{MAX_SEED_DENSITY:g})")
    p.add_argument("--box-half", type=float, default=DEFAULT_BOX_HALF,
                   help=f"half edge of the seed box (default {DEFAULT_BOX_HALF})")
    p.add_argument("--short-fiber-tol", type=float, default=DEFAULT_SHORT_FIBER_TOL,
                   help=f"fibers shorter than this are collapsed (default {DEFAULT_SHORT_FIBER_TOL})")
    p.add_argument("--runtime-min", type=float, default=None,
                   help="the job's wall-time limit, minutes: a pool estimated to take longer is refused before "
                        "it starts (default: "
                        "the network_pool rule's runtime for --size, netfem.study.resources.pool_runtime_min: "
                        "5 + size // 20)")
    p.add_argument("--out", default=None, help=f"output file (default {layout.under(layout.DEFAULT_RESULTS, layout.pool('SEED'))})")
    p.set_defaults(func=run)


def check_arguments(args) -> float:
    """Refuse, before any network is generated, a seed density or pool size beyond netfem.limits and a
    pool whose estimated time (netfem.study.resources.pool_seconds_estimate) exceeds ``--runtime-min``;
    returns that estimate, s."""
    from netfem.study.resources import check_pool_runtime

    check_range(args.seed_density, "--seed-density", MAX_SEED_DENSITY, "MAX_SEED_DENSITY", unit="seeds per unit volume")
    check_range(args.size, "--size", MAX_POOL_SIZE, "MAX_POOL_SIZE", low=1, low_inclusive=True)
    if args.runtime_min is not None and not (math.isfinite(args.runtime_min) and args.runtime_min > 0):
        raise ValueError(f"--runtime-min must be a finite number of minutes > 0, got {args.runtime_min}")
    # --box-half: a box smaller than the RVE (or NaN) is refused by the generator; a huge one only
    # multiplies the seeds, which the estimate counts
    return check_pool_runtime(args.size, args.seed_density, args.box_half, args.runtime_min)


def run(args) -> int:
    from netfem.network.pool import generate_pool, write_pool
    from netfem.network.stats import interior_connectivity_histogram

    check_arguments(args)
    out = args.out or layout.under(layout.DEFAULT_RESULTS, layout.pool(args.seed))
    t0 = time.perf_counter()
    pool = generate_pool(args.seed, args.size, seed_density=args.seed_density, box_half=args.box_half,
                         short_fiber_tol=args.short_fiber_tol)
    elapsed = time.perf_counter() - t0
    write_pool(pool, out)
    nf = pool.n_fibers
    log.info("pool seed %d: %d networks, %.1f ± %.1f fibers (min %d, max %d) in %.2f s -> %s",
             args.seed, len(pool), nf.mean(), nf.std(ddof=1) if len(pool) > 1 else 0.0, nf.min(), nf.max(),
             elapsed, out)
    print_json({
        "out": str(out), "seed": args.seed, "n_networks": len(pool),
        "fibers_mean": float(nf.mean()), "fibers_min": int(nf.min()), "fibers_max": int(nf.max()),
        "interior_connectivity_histogram": {str(k): v for k, v in
                                            interior_connectivity_histogram(pool.networks).items()},
        "seconds": round(elapsed, 3),
    })
    return 0
