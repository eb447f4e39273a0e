"""How far a solver change moved a study's numbers, run by run (two results directories of one config).

    python tools/moved_numbers.py RESULTS_A RESULTS_B [--tolerance 1e-6]

For every network run present in both (``runs/<case>/seed-<n>.nc`` and
``calibration/runs/<case>/seed-<n>.nc``, netfem.study.layout; A the previous revision, B the new one):
the largest relative difference over the steps of the composite σ11 and ν*, the RVE factorizations
and macroscopic iterations of both, and the CPU time of both from the Snakemake benchmark files
(``benchmarks/run_case/<case>/seed-<n>.tsv``, ``benchmarks/calibration_run/...``; ``cpu_time``) where
they exist and the run was not resumed from a checkpoint (``resumed`` in its file: its benchmark file holds
the last attempt only, so its CPU is left out, NaN). A study run that moved by more than ``--tolerance`` (a
NaN counts as moved) is set against the seed-to-seed standard deviation of its case's final σ11 and ν* in
B (over the seeds B has, at least two): its move at the final step, |B − A|, over a fifth of that spread —
the study accepts a move below 1. A calibration run (at the reference φ, not the study's) gets no such verdict. Runs
whose applied stretches differ are compared over no step and counted as moved; runs in one directory
only are counted. Continuum runs have no RVE work and are left out. Prints one line per run and a
summary; exits 0 (a report, not a check: ``compare_results.py`` is the bit-for-bit check).
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import xarray as xr


def run_numbers(path: Path) -> dict | None:
    """σ11, ν* per step and the work of one run file; None for a run without RVEs."""
    with xr.open_dataset(path) as ds:
        if "rve_factorizations" not in ds:
            return None
        return {"case": str(ds.attrs.get("case", path.parent.name)),
                "stretch": ds["applied_stretch"].values.astype(float) if "applied_stretch" in ds else None,
                "sigma11": ds["composite_stress_11"].values.astype(float),
                "nu": ds["composite_poisson_ratio"].values.astype(float),
                "factorizations": int(ds["rve_factorizations"].values.sum()),
                "newton": int(ds["newton_iterations_total"].values.sum()),
                "resumed": str(ds.attrs.get("resumed", "false")).lower() == "true"}


RUN_GLOBS = ("runs/*/seed-*.nc", "calibration/runs/*/seed-*.nc")  # netfem.study.layout.run / calibration_run


def cpu_time(results: Path, rel: Path) -> float:
    """CPU seconds of the run's Snakemake benchmark file, NaN if there is none."""
    rule = "calibration_run" if rel.parts[0] == "calibration" else "run_case"
    bench = results / "benchmarks" / rule / rel.parent.name / (rel.stem + ".tsv")
    if not bench.is_file():
        return float("nan")
    with bench.open() as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    return float(rows[-1]["cpu_time"]) if rows and rows[-1].get("cpu_time") not in (None, "", "NA") else float("nan")


def max_relative(a: np.ndarray, b: np.ndarray) -> float:
    """max over steps ≥ 1 of |b - a| / |a| (step 0 is the undeformed state: σ11 = 0); NaN if a step
    is NaN in either or the two have different step counts (nothing to compare step by step)."""
    if a.shape != b.shape or a.size < 2:
        return float("nan")
    d = np.abs(b[1:] - a[1:]) / np.maximum(np.abs(a[1:]), 1e-300)
    return float(np.max(d)) if np.all(np.isfinite(d)) else float("nan")


def is_moved(row: dict, tolerance: float) -> bool:
    """Moved by more than ``tolerance`` in σ11 or ν* — a NaN (no comparison possible) counts as moved."""
    return any(not np.isfinite(row[k]) or row[k] > tolerance for k in ("d_sigma11", "d_nu"))


def _run_files(results: Path) -> dict[Path, Path]:
    return {p.relative_to(results): p for g in RUN_GLOBS for p in sorted(results.glob(g))}


def moved(results_a: Path, results_b: Path) -> list[dict]:
    """One row per network run present in both directories (module docstring)."""
    rows = []
    files_b = _run_files(results_b)
    for rel, pa in _run_files(results_a).items():
        if rel not in files_b:
            continue
        a, b = run_numbers(pa), run_numbers(files_b[rel])
        if a is None or b is None:
            continue
        same_path = (a["stretch"] is None or b["stretch"] is None
                     or (a["stretch"].shape == b["stretch"].shape and np.array_equal(a["stretch"], b["stretch"])))
        if not same_path:  # another loading path: step k of one is not step k of the other
            a = dict(a, sigma11=a["sigma11"][:0], nu=a["nu"][:0])
        rows.append({"run": str(rel), "case": a["case"], "calibration": rel.parts[0] == "calibration",
                     "d_sigma11": max_relative(a["sigma11"], b["sigma11"]), "d_nu": max_relative(a["nu"], b["nu"]),
                     "move_sigma11": abs(b["sigma11"][-1] - a["sigma11"][-1]) if a["sigma11"].size else np.nan,
                     "move_nu": abs(b["nu"][-1] - a["nu"][-1]) if a["nu"].size else np.nan,
                     "fact_a": a["factorizations"], "fact_b": b["factorizations"],
                     "newton_a": a["newton"], "newton_b": b["newton"],
                     "cpu_a": float("nan") if a["resumed"] else cpu_time(results_a, rel),
                     "cpu_b": float("nan") if b["resumed"] else cpu_time(results_b, rel)})
    return rows


def seed_spread(results_b: Path) -> dict[str, tuple[float, float]]:
    """{case: (sd of final σ11, sd of final ν*)} over the seeds of B's study runs (≥ 2 seeds)."""
    finals = defaultdict(list)
    for p in sorted(results_b.glob(RUN_GLOBS[0])):
        r = run_numbers(p)
        if r is not None:
            finals[r["case"]].append((r["sigma11"][-1], r["nu"][-1]))
    return {c: tuple(np.std(np.array(v), axis=0, ddof=1)) for c, v in finals.items() if len(v) >= 2}


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results_a", type=Path)
    p.add_argument("results_b", type=Path)
    p.add_argument("--tolerance", type=float, default=1e-6)
    args = p.parse_args(argv)
    rows = moved(args.results_a, args.results_b)
    if not rows:
        print("no network run in both directories")
        return 0
    spread = seed_spread(args.results_b)
    print(f"{'run':52s} {'max rel. d sigma11':>18s} {'max rel. d nu*':>15s} {'factorizations A -> B':>24s} "
          f"{'B/A':>6s} {'Newton A -> B':>14s} {'CPU B/A':>8s}  final-step move / (seed sd / 5)")
    fa = fb = 0
    for r in rows:
        fa, fb = fa + r["fact_a"], fb + r["fact_b"]
        cpu = r["cpu_b"] / r["cpu_a"] if np.isfinite(r["cpu_a"]) and np.isfinite(r["cpu_b"]) else float("nan")
        verdict = ""
        if is_moved(r, args.tolerance):
            sd = spread.get(r["case"])
            if r["calibration"]:
                verdict = "calibration run (reference phi): no seed-spread verdict"
            elif not (np.isfinite(r["move_sigma11"]) and np.isfinite(r["move_nu"])):
                verdict = "not comparable (NaN or another loading path)"
            elif sd is None:
                verdict = "no seed spread in B"
            else:  # the move at the final step against a fifth of the spread of the final values
                ms, mn = r["move_sigma11"] / (sd[0] / 5), r["move_nu"] / (sd[1] / 5)
                verdict = f"sigma11 {ms:.3f}, nu* {mn:.3f}" + (" (above)" if max(ms, mn) >= 1 else "")
        print(f"{r['run']:52s} {r['d_sigma11']:18.2e} {r['d_nu']:15.2e} {r['fact_a']:11d} -> {r['fact_b']:<10d} "
              f"{r['fact_b'] / r['fact_a']:6.3f} {r['newton_a']:6d} -> {r['newton_b']:<5d} {cpu:8.3f}  {verdict}")
    n_moved = sum(is_moved(r, args.tolerance) for r in rows)
    only_a = len(set(_run_files(args.results_a)) - set(_run_files(args.results_b)))
    only_b = len(set(_run_files(args.results_b)) - set(_run_files(args.results_a)))
    print(f"{len(rows)} network runs in both; {len(rows) - n_moved} within {args.tolerance:g} relative in sigma11 "
          f"and nu* at every step, {n_moved} beyond; RVE factorizations {fa} -> {fb} ({fb / fa:.3f}x); run files "
          f"only in A: {only_a}, only in B: {only_b}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
