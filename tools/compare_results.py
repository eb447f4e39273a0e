"""Compare two results directories of the same study bit for bit (a refactor must not move a number).

    python tools/compare_results.py RESULTS_A RESULTS_B

Every netCDF file under RESULTS_A (runs, calibration runs, pools, study.nc) is compared with its
namesake under RESULTS_B: every variable bit for bit except those the writers tag as wall-clock
measurements, every global attribute except provenance (revision, history, file paths). Prints one
line per file and exits 1 if any differs or is missing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.provenance import PROVENANCE_ATTRS as PROVENANCE
from netfem.provenance import content_attribute as _attr

WALL_CLOCK_NOTE = "wall clock: differs between runs of the same case and seed"


def compare(a: Path, b: Path) -> list[str]:
    problems = []
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for key in sorted((set(da.attrs) | set(db.attrs)) - PROVENANCE):
            if _attr(da.attrs.get(key)) != _attr(db.attrs.get(key)):
                problems.append(f"attribute {key}")
        for name in sorted(set(da.variables) | set(db.variables)):
            if name not in da.variables or name not in db.variables:
                problems.append(f"variable {name} only in one")
                continue
            if da[name].attrs.get("measurement") == WALL_CLOCK_NOTE or name == "netfem_source_revision":
                continue
            x, y = da[name].values, db[name].values
            same = x.shape == y.shape and (np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f"
                                           else np.array_equal(x, y))
            if not same:
                problems.append(f"variable {name}")
    return problems


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__)
        return 2
    ra, rb = Path(argv[0]), Path(argv[1])
    bad = 0
    files = sorted(p.relative_to(ra) for p in ra.rglob("*.nc") if not p.name.startswith("."))
    for rel in files:
        if not (rb / rel).is_file():
            print(f"MISSING {rel}")
            bad += 1
            continue
        problems = compare(ra / rel, rb / rel)
        print(f"{'same   ' if not problems else 'DIFFERS'} {rel}" + (f": {', '.join(problems)}" if problems else ""))
        bad += bool(problems)
    print(f"{len(files) - bad} of {len(files)} files identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
