"""The network's stress scale, calibrated to the acellular gel the paper models.

The RVE kernels work in units of the fiber constant A and the RVE edge; a stress becomes kPa
through σ = σ̂ · A / L² with the physical edge L = sqrt(ℓ_tot π r_f² / φ)
(:mod:`netfem.rve.params`). At a fixed fiber radius r_f the network's stresses are therefore
proportional to the fiber volume fraction φ, and for a case whose every element is a network the
equilibrium itself does not depend on φ (every force and every tolerance scales with it), so its
stresses scale with φ exactly.

The paper gives no φ. It takes A and B from pure 2 mg/mL collagen gels (§2.2.1) and says in its
Discussion that the tangent modulus of those acellular gels is on the order of 10 kPa. The
calibration makes that a target: the acellular network composite (``rigid_network_00``: the
network mesh without a cell, the paper's 0 % case) is run at a reference φ_ref for every seed of
the study, its tangent modulus E_ref at the target strain is averaged over the seeds, and

    φ = φ_ref · E_target / mean_seeds(E_ref)

is the one volume fraction of the whole study (one value, not one per seed: the seed-to-seed
spread of the acellular stiffness is part of the result). Every network run of a case that does
not set its own ``fiber_volume_fraction`` then uses it; the calibrated ``rigid_network_00`` has
the mean tangent modulus E_target by construction (to the solver tolerances).

The tangent modulus at strain ε_k is the backward difference of the composite stress over the
step that ends there, (σ_k − σ_{k−1}) / (ε_k − ε_{k−1}) — the definition of the run files'
``E_tangent_kPa`` at the final step.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np

from netfem.rve.params import rve_edge_nm

log = logging.getLogger("netfem.calibration")

#: Format of the calibration file (``results/calibration/fiber_scale.json``).
FORMAT = "netfem-fiber-scale-1"

#: How close a target strain must lie to a load step's strain (steps are equal increments).
STRAIN_MATCH_TOL = 1e-9


def load_step_of_strain(strains, at_strain: float) -> int:
    """Index k ≥ 1 of the load step whose engineering strain is ``at_strain``.

    Raises ValueError naming the strain when no step of the loading path ends there (the tangent
    needs the step that ends at the target).
    """
    strains = np.asarray(strains, dtype=np.float64)
    if not (isinstance(at_strain, (int, float)) and math.isfinite(at_strain) and at_strain > 0):
        raise ValueError(f"calibration strain must be a positive finite number, got {at_strain!r}")
    hits = np.flatnonzero(np.abs(strains - at_strain) <= STRAIN_MATCH_TOL * max(1.0, abs(at_strain)))
    hits = hits[hits >= 1]
    if hits.size == 0:
        raise ValueError(f"calibration strain {at_strain:g} is not the strain of a load step "
                         f"(steps end at {', '.join(f'{s:g}' for s in strains[1:])})")
    return int(hits[0])


def tangent_modulus_at(strains, stresses, at_strain: float) -> float:
    """Tangent modulus (stress units per unit strain) at ``at_strain``: the backward difference over
    the load step that ends there. ``strains``, ``stresses``: (n_steps + 1,), step 0 undeformed."""
    strains = np.asarray(strains, dtype=np.float64)
    stresses = np.asarray(stresses, dtype=np.float64)
    if strains.shape != stresses.shape or strains.ndim != 1:
        raise ValueError(f"strains {strains.shape} and stresses {stresses.shape} must be equal 1-D arrays")
    k = load_step_of_strain(strains, at_strain)
    value = (stresses[k] - stresses[k - 1]) / (strains[k] - strains[k - 1])
    if not math.isfinite(value):
        raise ValueError(f"tangent modulus at strain {at_strain:g} is not finite ({value!r})")
    return float(value)


def calibrated_volume_fraction(reference_fraction: float, reference_moduli_kPa, target_kPa: float) -> float:
    """φ = φ_ref · E_target / mean(E_ref): the volume fraction at which the mean reference modulus
    becomes the target (stress ∝ φ at fixed geometry). Raises ValueError for a non-positive mean
    modulus or a φ outside (0, 1)."""
    moduli = np.asarray(reference_moduli_kPa, dtype=np.float64)
    if moduli.size == 0 or not np.all(np.isfinite(moduli)):
        raise ValueError(f"reference tangent moduli must be finite numbers, got {moduli.tolist()}")
    mean = float(moduli.mean())
    if mean <= 0:
        raise ValueError(f"mean reference tangent modulus {mean:g} kPa is not positive: no volume fraction "
                         "reaches a positive target")
    phi = float(reference_fraction) * float(target_kPa) / mean
    if not (0 < phi < 1):
        raise ValueError(f"calibrated fiber volume fraction {phi:g} is outside (0, 1): target "
                         f"{target_kPa:g} kPa against {mean:g} kPa at φ_ref = {reference_fraction:g}")
    return phi


def calibrate(reference_runs, target_kPa: float, at_strain: float, total_lengths=None) -> dict:
    """The calibration record from the reference runs (``xarray.Dataset`` of ``netfem run``, one per
    seed, all of the same case at the same φ_ref and r_f).

    ``total_lengths``: optional {seed: (n_networks,) dimensionless total fiber lengths ℓ_tot} of the
    seeds' pools, to report the physical RVE edge L at φ_ref and at φ (mean over the pool).
    Returns a JSON-ready dict (see :func:`write_fiber_scale`).
    """
    from netfem.study.cases import CaseSpec

    if not (isinstance(target_kPa, (int, float)) and math.isfinite(target_kPa) and target_kPa > 0):
        raise ValueError(f"calibration target must be a positive finite modulus in kPa, got {target_kPa!r}")
    runs = list(reference_runs)
    if not runs:
        raise ValueError("calibration needs at least one reference run")
    specs = [CaseSpec.from_json(ds.attrs["case_spec"]) for ds in runs]
    seeds = [int(ds.attrs["seed"]) for ds in runs]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"reference runs repeat a seed: {seeds}")
    first = specs[0]
    for spec, seed in zip(specs, seeds):
        if spec.name != first.name:
            raise ValueError(f"reference runs mix cases: '{first.name}' and '{spec.name}' (seed {seed})")
        if spec.cell != "none" or not spec.is_network:
            raise ValueError(f"reference case '{spec.name}' must be an acellular network case "
                             f"(matrix network, cell none), got matrix {spec.matrix}, cell {spec.cell}")
        if (spec.fiber_volume_fraction, spec.fiber_radius_nm) != (first.fiber_volume_fraction, first.fiber_radius_nm):
            raise ValueError(f"reference runs differ in φ or r_f (seed {seed}: {spec.fiber_volume_fraction}, "
                             f"{spec.fiber_radius_nm} nm against {first.fiber_volume_fraction}, "
                             f"{first.fiber_radius_nm} nm)")
    moduli = {seed: tangent_modulus_at(ds["engineering_strain"].values, ds["composite_stress_11"].values, at_strain)
              for ds, seed in zip(runs, seeds)}
    phi_ref = float(first.fiber_volume_fraction)
    phi = calibrated_volume_fraction(phi_ref, list(moduli.values()), target_kPa)
    values = np.array(list(moduli.values()))
    record = {
        "format": FORMAT,
        "fiber_volume_fraction": phi,
        "fiber_radius_nm": float(first.fiber_radius_nm),
        "target_tangent_modulus_kPa": float(target_kPa),
        "at_strain": float(at_strain),
        "reference_case": first.name,
        "reference_volume_fraction": phi_ref,
        "reference_tangent_modulus_kPa": {str(s): float(v) for s, v in sorted(moduli.items())},
        "reference_tangent_modulus_mean_kPa": float(values.mean()),
        "reference_tangent_modulus_sd_kPa": float(values.std(ddof=1)) if values.size > 1 else float("nan"),
        "reference_case_spec": json.loads(first.to_json()),
        "reference_source_revisions": sorted({str(ds.attrs.get("netfem_source_revision", "")) for ds in runs}),
        "method": ("phi = reference_volume_fraction * target / mean over seeds of the reference case's tangent "
                   "modulus at at_strain (backward difference over the step ending there); stress is "
                   "proportional to phi at fixed fiber radius (netfem.study.calibration)"),
        "source": ("target: the tangent modulus of 2 mg/mL acellular collagen gels, on the order of 10 kPa "
                   "(Lai et al. 2013, Discussion; A and B from the same gels, section 2.2.1)"),
    }
    if total_lengths:
        ell = np.concatenate([np.asarray(v, dtype=np.float64) for _, v in sorted(total_lengths.items())])
        record["rve_edge_reference_um"] = float(rve_edge_nm(ell, first.fiber_radius_nm, phi_ref).mean() / 1e3)
        record["rve_edge_um"] = float(rve_edge_nm(ell, first.fiber_radius_nm, phi).mean() / 1e3)
    return record


def write_fiber_scale(record: dict, out: str | Path) -> Path:
    """Write the calibration record as JSON, atomically."""
    from netfem.io import atomic_path

    out = Path(out)
    with atomic_path(out, suffix=".json", kind="calibration") as tmp:
        Path(tmp).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return out


def read_fiber_scale(path: str | Path) -> dict:
    """Read and check a calibration file; ValueError naming the file and the problem otherwise."""
    from netfem.io import note_input

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"fiber-scale calibration file not found: {path}")
    note_input(path, "fiber-scale calibration")
    try:
        record = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not a fiber-scale calibration file (not valid JSON: {err}); delete it and "
                         "rerun the calibrate rule") from err
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise ValueError(f"{path}: not a fiber-scale calibration file (format {FORMAT!r} expected)")
    phi = record.get("fiber_volume_fraction")
    if not (isinstance(phi, (int, float)) and math.isfinite(phi) and 0 < phi < 1):
        raise ValueError(f"{path}: fiber_volume_fraction must be a number in (0, 1), got {phi!r}")
    return record


#: the calibration file's fields that the configuration decides: (record key, where the config holds it)
CALIBRATION_INPUTS = (
    ("target_tangent_modulus_kPa", "fiber.calibration.target_tangent_modulus_kPa"),
    ("at_strain", "fiber.calibration.at_strain"),
    ("reference_case", "fiber.calibration.case"),
    ("reference_volume_fraction", "fiber.volume_fraction"),
    ("fiber_radius_nm", "fiber.radius_nm"),
)


def check_calibration_current(record: dict, config: dict, path: str | Path) -> None:
    """ValueError naming ``path`` when the calibration file ``record`` was made for another calibration than the
    validated ``config`` describes (another target, strain, reference case, φ_ref, r_f, or reference spec: A,
    B, mesh, steps): a stale calibration is never used silently. A file written before calibrations recorded
    their reference spec is checked on the other fields, with a warning."""
    from netfem.study.cases import reference_spec

    def value(dotted: str):
        node = config
        for key in dotted.split("."):
            node = node[key]
        return node

    rebuild = "rerun the calibration (snakemake -R calibrate, or netfem calibrate)"
    for field, key in CALIBRATION_INPUTS:
        if record.get(field) != value(key):
            raise ValueError(f"{path} is a stale calibration: it was made for {field} = {record.get(field)!r}, the "
                             f"configuration has {key} = {value(key)!r}; {rebuild}")
    made_with = record.get("reference_case_spec")
    if made_with is None:
        log.warning("%s: written before calibrations recorded their reference case's spec; its A, B, mesh and "
                    "steps cannot be checked against the configuration", path)
        return
    expected = json.loads(reference_spec(config).to_json())
    differ = sorted(k for k in set(made_with) | set(expected) if made_with.get(k) != expected.get(k))
    if differ:
        raise ValueError(f"{path} is a stale calibration: its reference runs had "
                         + "; ".join(f"{k} = {made_with.get(k)!r} (the configuration: {expected.get(k)!r})"
                                     for k in differ) + f"; {rebuild}")
