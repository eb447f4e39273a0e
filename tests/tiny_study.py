"""A tiny study's run files for the tests of ``netfem aggregate`` (tests/test_dataset_provenance.py,
tests/test_aggregate_checks.py).

Two real continuum runs (``netfem.study.run.run_to_files``): the linear constitutive law (no mesh) and a
linear matrix around a rigid cell on a 56-element mesh of the cell-in-box geometry. A network-cell case
with two seeds written by the run writer itself (``netfem.study.output.run_dataset``) with invented
numbers: an FE² run would take far longer, and its files' layout (element fields, cell-surface tractions
and quads, representative-RVE snapshots) is what the aggregation needs, not its mechanics. Together they
give the study dataset every dimension it can have.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

CASES = ["lin00", "lin10", "net10"]
SEEDS = [1, 2]
N_STEPS = 2


def config(calibrated: bool = False) -> dict:
    """The validated configuration of the tiny study; ``calibrated``: with ``fiber.calibration`` (its
    acellular case ``rigid_network_00`` is described, not run), so the network case's φ is the runs'."""
    from netfem.study.config import validate_config

    cases = {"lin00": {"matrix": "linear", "cell": "none"},
             "lin10": {"matrix": "linear", "cell": "rigid", "mesh": "t"},
             "net10": {"matrix": "network", "cell": "network", "mesh": "t"}}
    fiber = {}
    if calibrated:
        cases["rigid_network_00"] = {"matrix": "network", "cell": "none", "mesh": "t"}
        fiber = {"calibration": {"target_tangent_modulus_kPa": 10.0, "at_strain": 0.10}}
    return validate_config({
        "seeds": list(SEEDS), "loading": {"n_steps": N_STEPS, "final_stretch": 1.10}, "fiber": fiber,
        "resolutions": {"coarse": {"n": 2, "m": 1, "k": 3}},
        "meshes": {"t": {"cell_fraction": 0.10, "resolution": "coarse"}},
        "cases": cases})


def write_network_run(path: Path, spec, seed: int, mesh, inputs: dict | None = None) -> Path:
    """A network-cell run file of ``spec`` and ``seed`` on ``mesh`` with invented numbers (seeded by
    ``seed``), written by the run writer: every variable the aggregation reads from a network run.
    ``inputs``: {role: path} of the mesh and pool files it records as its inputs."""
    from netfem.study.output import run_dataset

    rng = np.random.default_rng(seed)
    n, ne, quads = N_STEPS + 1, mesh.n_elements, mesh.cell_surface_quads
    stretch = spec.stretches()
    per_step = {"applied_stretch": stretch, "engineering_strain": stretch - 1.0,
                "composite_stress_11": np.linspace(0.0, 1.0 + seed, n), "composite_poisson_ratio": np.full(n, 0.9)}
    fields = {"displacement": rng.normal(size=(n, len(mesh.nodes), 3)),
              "gauss_stress": rng.normal(size=(n, ne, 8, 3, 3)),
              "reference_coordinates": mesh.nodes, "connectivity": mesh.hexes, "element_region": mesh.element_region}
    extra = {"element_omega": rng.random((n, ne, 3, 3)),
             "cell_surface_quads": quads, "cell_traction_network": rng.normal(size=(n, len(quads))),
             "cell_traction_pressure": np.zeros((n, len(quads))),
             "rve_fiber_stretch": 1.0 + 0.01 * rng.random((2, 7)), "rve_snapshot_strain": np.array([0.05, 0.10]),
             "rve_snapshot_step": np.array([1, 2]), "rve_node_position": rng.random((2, 6, 3)) - 0.5,
             "rve_fiber_nodes": rng.integers(0, 6, size=(7, 2)),
             "cell_volume_ratio": np.linspace(1.0, 0.95, n), "cell_dimension_ratio_1": np.linspace(1.0, 1.02, n),
             "cell_dimension_ratio_3": np.linspace(1.0, 0.99, n), "cell_pressure": np.zeros(n)}
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = run_dataset(spec, seed, per_step, {"E_secant_kPa": 10.0 + seed, "E_tangent_kPa": 20.0 + seed}, fields, {},
                     extra)
    if inputs is not None:   # what run_to_files records: the files it read, and their content hashes
        from netfem.study.lineage import INPUTS_ATTR, inputs_record

        ds.attrs[INPUTS_ATTR] = inputs_record(inputs)
        ds.attrs.update({f"{role}_file": str(p) for role, p in inputs.items()})
    ds.to_netcdf(path)
    return path


def calibration_record(config: dict, phi: float) -> dict:
    """The calibration file `netfem calibrate` writes for ``config`` (the fields its readers check), with φ."""
    import json

    from netfem.study.cases import reference_spec

    cal = config["fiber"]["calibration"]
    return {"format": "netfem-fiber-scale-1", "fiber_volume_fraction": phi,
            "fiber_radius_nm": config["fiber"]["radius_nm"],
            "target_tangent_modulus_kPa": cal["target_tangent_modulus_kPa"], "at_strain": cal["at_strain"],
            "reference_case": cal["case"], "reference_volume_fraction": config["fiber"]["volume_fraction"],
            "reference_case_spec": json.loads(reference_spec(config).to_json())}


def write_runs(results: Path, calibrated_phi: float | None = None) -> dict:
    """Every run file of :data:`CASES` × seeds under ``results/runs``; returns the configuration.
    ``calibrated_phi``: the study is calibrated (``config(calibrated=True)``) and the network runs hold
    this φ, as ``run_to_files --fiber-scale`` records it."""
    from netfem.analysis.dataset import run_file
    from netfem.mesh.sphere_in_box import build_cell_mesh
    from netfem.study.cases import case_spec
    from netfem.study.run import run_to_files

    cfg = config(calibrated=calibrated_phi is not None)
    from netfem.mesh.io import write_mesh
    from netfem.network.pool import generate_pool, write_pool
    from netfem.study import layout
    from netfem.study.lineage import run_input_paths

    mesh = build_cell_mesh("t", 0.10, 2, 1, 3)
    mesh_file = Path(layout.under(str(results), layout.mesh("t")))
    mesh_file.parent.mkdir(parents=True, exist_ok=True)
    write_mesh(mesh, mesh_file)
    run_to_files(case_spec(cfg, "lin00"), 1, run_file(results, "lin00", 1), paraview=False)
    run_to_files(case_spec(cfg, "lin10"), 1, run_file(results, "lin10", 1), mesh_file=mesh_file, paraview=False)
    spec = case_spec(cfg, "net10")
    if calibrated_phi is not None:
        spec = replace(spec, fiber_volume_fraction=calibrated_phi)
    if calibrated_phi is not None:
        from netfem.study.calibration import write_fiber_scale

        write_fiber_scale(calibration_record(cfg, calibrated_phi), layout.under(str(results), layout.fiber_scale()))
    for seed in SEEDS:
        inputs = run_input_paths(cfg, "net10", seed, str(results))
        Path(inputs["pool"]).parent.mkdir(parents=True, exist_ok=True)
        write_pool(generate_pool(seed, 2), inputs["pool"])
        write_network_run(run_file(results, "net10", seed), spec, seed, mesh, inputs)
    return cfg
