"""``netfem warmup``: compile (or load from Numba's cache) every kernel once, before the runs.

    netfem warmup --out results/logs/numba_cache.json

The workflow runs it once (rule ``numba_cache``) so that no run spends its first minutes compiling
and no run's benchmark file holds compilation time (netfem.study.warmup).
"""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser("warmup", help="compile or load every numba kernel once (before the runs)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=None, help="write what it cost as JSON (seconds, kernels loaded/compiled)")
    p.set_defaults(func=main)


def main(args) -> int:
    import json
    from pathlib import Path

    from netfem.io import atomic_path
    from netfem.study.warmup import warm_up

    record = warm_up()
    if args.out:
        with atomic_path(args.out, suffix=".json") as tmp:
            Path(tmp).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return 0
