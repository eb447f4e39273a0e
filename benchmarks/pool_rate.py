"""Time to generate one Voronoi network per Voronoi seed of its box: the rate behind
``netfem.study.resources.POOL_SECONDS_PER_SEED`` (the work estimate of ``netfem pool``).

    nice .venv/bin/python benchmarks/pool_rate.py [--densities 12 21 50 100 200 500 1000] [--networks 3]

For each seed density, generates ``--networks`` networks of one pool (box half edge 1: seed_density × 8
seeds per network) and prints the seconds per network and per seed. Nothing is written.
"""

from __future__ import annotations

import argparse
import time

from netfem.network import generate_voronoi_network
from netfem.network.defaults import DEFAULT_BOX_HALF


def seconds_per_network(density: float, networks: int) -> float:
    """Mean wall time of one network at ``density`` (seeds per unit volume), s."""
    t0 = time.perf_counter()
    for k in range(networks):
        generate_voronoi_network((1, k), seed_density=density)
    return (time.perf_counter() - t0) / networks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--densities", type=float, nargs="+", default=[12.0, 21.0, 50.0, 100.0, 200.0, 500.0, 1000.0])
    ap.add_argument("--networks", type=int, default=3)
    args = ap.parse_args()
    generate_voronoi_network(0)  # imports and compiled kernels outside the timing
    for density in args.densities:
        seeds = density * (2 * DEFAULT_BOX_HALF) ** 3
        t = seconds_per_network(density, args.networks)
        print(f"seed density {density:g}: {seeds:.0f} seeds, {t * 1e3:.1f} ms per network, "
              f"{t / seeds * 1e6:.1f} us per seed")


if __name__ == "__main__":
    main()
