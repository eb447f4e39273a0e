"""How far each verdict of :mod:`netfem.analysis.claims` rests on a choice: the calibration target and the seed.

The calibration target
----------------------
The network's stress scale is calibrated to a tangent modulus of the acellular composite at the final step
(``fiber.calibration.target_tangent_modulus_kPa``, 10 kPa: our reading of the paper's Discussion, "on the order
of 10 kPa" for 2 mg/mL gels; the paper gives no value for its model). Every stress of an all-network case
scales exactly with the fiber volume fraction φ — the RVE stress is σ̂ A / L² with L² ∝ 1/φ, and the
macroscopic equilibrium is homogeneous in the stress, so the displacements, ν* and Ω do not move — and φ is
proportional to the target. So the study at another target T is the study at the reference target with every
stress (every variable in kPa) of every network-matrix case multiplied by T / T_ref, and the continuum cases
(moduli in kPa from the configuration) unchanged. The calibration identity is tested on the study's own runs
(docs/paper-study/calibration.md); RVEs of path-dependent networks may take other branches, which moves σ11 by
≤ 1e-3 relative.

The cells with a finite bulk modulus K_c (in kPa) do not scale exactly: at another target the network is
stiffer or softer relative to K_c. They lie between the compressible and the incompressible cell, which do
scale exactly, so a verdict on them is bounded by those two limits; here they are scaled like the other
network cases, and the rows that use them say so.

``target_sensitivity`` re-evaluates every claim over targets 5-20 kPa (every 1 kPa, then bisection of each
change of verdict to ``tol``): the rows whose verdict moves, and the intervals of the target over which each
verdict holds.

The seed
--------
A verdict on the mean of three runs may hold on some seeds and not others. ``seed_verdicts`` re-evaluates each
claim on each seed alone (the deterministic continuum cases keep their one run): a claim that rests on a test
is not testable on one seed and is left out; any other whose verdict differs between the seeds is listed with
the verdict of each.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import xarray as xr

REFERENCE_TARGET_KPA = 10.0      # the target the calibrated study ran at (config/config.yaml)
TARGET_RANGE_KPA = (5.0, 20.0)


def scalable_cases(ds: xr.Dataset) -> np.ndarray:
    """Mask over ``case`` of the cases whose stresses scale with φ: every network-matrix case."""
    return np.asarray(ds["matrix"].values == "network", dtype=bool)


def scaled_study(ds: xr.Dataset, factor: float) -> xr.Dataset:
    """The study with every variable in kPa of every network-matrix case multiplied by ``factor`` (> 0): the
    study at the calibration target factor × the reference (module docstring)."""
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"scale factor must be finite and > 0, got {factor!r}")
    mask = scalable_cases(ds)
    out = ds.copy()
    for name, var in ds.data_vars.items():
        if var.attrs.get("units") != "kPa" or "case" not in var.dims:
            continue
        values = np.array(var.values, dtype=np.float64, copy=True)
        axis = var.dims.index("case")
        index = [slice(None)] * values.ndim
        index[axis] = mask
        values[tuple(index)] *= factor
        out[name] = var.copy(data=values)
    return out


def _segments(grid: list[float], verdicts: list[str]) -> list[tuple[float, float, str]]:
    """[(from, to, verdict)] of the maximal runs of equal verdicts along the (refined) grid; boundaries at the
    points where the verdict changes."""
    out = []
    start = grid[0]
    for k in range(1, len(grid)):
        if verdicts[k] != verdicts[k - 1]:
            out.append((start, grid[k], verdicts[k - 1]))
            start = grid[k]
    out.append((start, grid[-1], verdicts[-1]))
    return out


def target_sensitivity(ds: xr.Dataset, evaluate: Callable[[xr.Dataset, list[str] | None], list[dict]],
                       reference: float = REFERENCE_TARGET_KPA, targets: tuple[float, float] = TARGET_RANGE_KPA,
                       step: float = 1.0, tol: float = 1e-3) -> list[dict]:
    """The claims whose verdict moves with the calibration target over ``targets`` (kPa).

    ``evaluate(ds, keys)`` returns the claims rows (``key``, ``claim``, ``verdict``) of the claims ``keys``
    (None: all). Returns one row per claim whose verdict is not the same at every target: ``key``, ``claim``,
    ``verdict`` (at ``reference``), ``segments`` [(from, to, verdict)] covering ``targets`` (each boundary
    located by bisection to ``tol`` kPa: the verdict changes between ``to`` − tol and ``to``)."""
    lo, hi = targets
    if not (0 < lo < reference < hi):
        raise ValueError(f"targets must bracket the reference {reference} kPa, got {targets}")
    grid = sorted(set(np.round(np.arange(lo, hi + step / 2, step), 12)) | {reference})

    def at(target, keys=None) -> dict[str, dict]:
        return {r["key"]: r for r in evaluate(scaled_study(ds, target / reference), keys)}

    rows_at = {t: at(t) for t in grid}
    out = []
    for key in rows_at[reference]:
        verdicts = [rows_at[t][key]["verdict"] for t in grid]
        if len(set(verdicts)) == 1:
            continue
        points, values = [grid[0]], [verdicts[0]]
        for a, b, va, vb in zip(grid, grid[1:], verdicts, verdicts[1:]):
            if va != vb:           # bisect the change: the verdict at a is va, at b vb
                x0, x1 = a, b
                while x1 - x0 > tol:
                    mid = 0.5 * (x0 + x1)
                    if at(mid, [key])[key]["verdict"] == va:
                        x0 = mid
                    else:
                        x1 = mid
                points.append(x1)
                values.append(vb)
            points.append(b)
            values.append(vb)
        ref = rows_at[reference][key]
        out.append({"key": key, "claim": ref["claim"], "verdict": ref["verdict"],
                    "segments": _segments(points, values)})
    return out


def sensitivity_markdown(rows: list[dict], reference: float = REFERENCE_TARGET_KPA,
                         targets: tuple[float, float] = TARGET_RANGE_KPA) -> str:
    """The section of claims.md on the calibration target ('' is never returned: a study whose verdicts do not
    move says so)."""
    lines = ["", "## Sensitivity to the calibration target", "",
             f"The study ran at a calibration target of {reference:g} kPa (the acellular network composite's "
             "tangent modulus at the final step; our reading of the paper's Discussion, which gives no value for "
             "its model). Every stress of a network-matrix case scales exactly with that target, the continuum "
             "matrices' do not, so a verdict comparing the two moves with it. Each row below was re-evaluated "
             f"over targets {targets[0]:g}-{targets[1]:g} kPa (netfem.analysis.robustness; the boundaries to "
             "0.001 kPa). Cells with a finite bulk modulus do not scale exactly; they lie between the "
             "compressible and incompressible cells, which do, and bound them.", ""]
    if not rows:
        lines.append(f"No verdict changes between {targets[0]:g} and {targets[1]:g} kPa.")
        return "\n".join(lines) + "\n"
    lines += ["| § | finding | verdict at the study's target | verdict by target (kPa) |", "|---|---|---|---|"]
    for r in rows:
        spans = "; ".join(f"{v} for {a:.3f}-{b:.3f}" for a, b, v in r["segments"])
        if r.get("bulk"):
            spans += " (reads finite-bulk-modulus cells: bounded by the compressible and incompressible limits)"
        cells = [r.get("section", ""), r["claim"], f"**{r['verdict']}**", spans]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def seed_only(ds: xr.Dataset, seed_index: int) -> xr.Dataset:
    """The study with every seeded case's runs but one (``seed_index`` along ``seed``) marked as not run; a case
    with a single run (a deterministic continuum case) keeps it."""
    has_run = ds["has_run"].values.copy()
    seeded = has_run.sum(axis=1) > 1
    keep = np.zeros(has_run.shape[1], dtype=bool)
    keep[seed_index] = True
    has_run[seeded] &= keep
    out = ds.copy()
    out["has_run"] = ds["has_run"].copy(data=has_run)
    return out


def seed_verdicts(ds: xr.Dataset, evaluate: Callable[[xr.Dataset, list[str] | None], list[dict]],
                  undecided: str = "not run") -> dict[str, dict[int, str]]:
    """{claim key: {seed: verdict}} of the claims whose verdict differs between the seeds evaluated alone
    (the verdict ``undecided`` — a test not defined on one run — left out of the comparison)."""
    per_seed: dict[str, dict[int, str]] = {}
    for k, seed in enumerate(ds["seed"].values):
        if not ds["has_run"].isel(seed=k).any():
            continue
        for r in evaluate(seed_only(ds, k), None):
            if r["verdict"] != undecided:
                per_seed.setdefault(r["key"], {})[int(seed)] = r["verdict"]
    return {key: v for key, v in per_seed.items() if len(set(v.values())) > 1}
