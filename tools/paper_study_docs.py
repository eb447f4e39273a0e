"""Copy a finished paper study into docs/paper-study and write the before/after table of the calibration.

    .venv/bin/python tools/paper_study_docs.py RESULTS [--docs docs/paper-study]

Copies RESULTS/claims.md, RESULTS/statistics/statistics.md, RESULTS/calibration/fiber_scale.json and every
RESULTS/figures/*.png into the docs folder, and writes ``calibration.md``: the derived φ and L, the
calibrated acellular composite's tangent modulus at the target strain (mean ± sd over the seeds), and σ11
and ν* at the final step of every case beside the values of the uncalibrated study (``uncalibrated.md``),
with the ratio of the stresses (the scaling identity predicts φ / φ_ref for every all-network case).
The narrative of docs/paper-study/README.md stays hand-written.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

import numpy as np
import xarray as xr


def _uncalibrated(path: Path) -> dict[str, tuple[float, float]]:
    """{case: (σ11 mean, ν* mean)} from the table of uncalibrated.md."""
    out = {}
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) >= 3 and re.match(r"^[a-z0-9_]+$", cells[0]) and cells[0] != "case":
            out[cells[0]] = (float(cells[1].split()[0]), float(cells[2].split()[0]))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results", type=Path)
    p.add_argument("--docs", type=Path, default=Path("docs/paper-study"))
    args = p.parse_args()
    res, docs = args.results, args.docs
    for src, dst in ((res / "claims.md", docs / "claims.md"), (res / "statistics" / "statistics.md", docs / "statistics.md"),
                     (res / "calibration" / "fiber_scale.json", docs / "fiber_scale.json")):
        shutil.copy(src, dst)
    for png in sorted((res / "figures").glob("*.png")):
        shutil.copy(png, docs / png.name)
    record = json.loads((res / "calibration" / "fiber_scale.json").read_text())
    before = _uncalibrated(docs / "uncalibrated.md")
    ratio_expected = record["fiber_volume_fraction"] / record["reference_volume_fraction"]
    with xr.open_dataset(res / "study.nc") as ds:
        ref = record["reference_case"]
        lines = [
            "# The calibration of the network's stress scale, and what it changed", "",
            f"φ = {record['fiber_volume_fraction']:.5g} (reference {record['reference_volume_fraction']:g}; "
            f"r_f = {record['fiber_radius_nm']:g} nm), RVE edge L = {record.get('rve_edge_um', float('nan')):.3g} µm "
            f"(was {record.get('rve_edge_reference_um', float('nan')):.3g} µm): `{ref}` at φ_ref had a tangent modulus "
            f"at {record['at_strain']:g} strain of {record['reference_tangent_modulus_mean_kPa']:.4g} ± "
            f"{record['reference_tangent_modulus_sd_kPa']:.3g} kPa (mean ± sd over seeds "
            f"{', '.join(record['reference_tangent_modulus_kPa'])}); target {record['target_tangent_modulus_kPa']:g} kPa.",
            "", f"Expected stress ratio for an all-network case: φ / φ_ref = {ratio_expected:.5g}.", "",
            "| case | σ11 before (kPa) | σ11 after (kPa) | after / before | ν* before | ν* after |",
            "|---|---|---|---|---|---|",
        ]
        for case in ds["case"].values:
            s = ds["composite_stress_11"].sel(case=case).isel(step=-1).values
            n = ds["composite_poisson_ratio"].sel(case=case).isel(step=-1).values
            s_after, n_after = float(np.nanmean(s)), float(np.nanmean(n))
            b = before.get(str(case))
            row = (f"| {case} | {b[0]:.4g} | {s_after:.4g} | {s_after / b[0]:.4g} | {b[1]:.4g} | {n_after:.4g} |" if b
                   else f"| {case} | – | {s_after:.4g} | – | – | {n_after:.4g} |")
            lines.append(row)
    (docs / "calibration.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {docs / 'calibration.md'} and copied the study's claims, statistics and figures into {docs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
