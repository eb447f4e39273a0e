"""A run → an ``xarray.Dataset`` → ``results/runs/{case}/seed-{seed}.nc`` (+ a ParaView time series).

Dataset layout (every variable has ``units`` and ``long_name``):

dimensions
    ``step`` (0..n_steps; step 0 is the undeformed state), ``node``, ``element``,
    ``gauss_point`` (8, :mod:`netfem.fem.hex8` order), ``element_node`` (8),
    ``i``, ``j`` (3: tensor/vector components 1, 2, 3). ``step``, ``i``, ``j`` and ``gauss_point``
    have coordinate variables (``COORDINATES``: units "1", ``long_name``); the other dimensions are
    plain indices without one.
per step
    ``applied_stretch``, ``engineering_strain``, ``composite_stress_11`` [kPa],
    ``reaction_force_1``, ``x1_face_area`` (these two: meshed runs only),
    ``lateral_strain_22``/``_33``,
    ``poisson_ratio_12``/``_13``, ``composite_poisson_ratio`` (NaN at step 0:
    undefined at zero strain), ``newton_iterations``, ``cutbacks``,
    ``n_substeps``, ``step_time_s``.
scalars
    ``E_tangent_kPa``, ``E_secant_kPa`` (at the final step), ``cell_volume_fraction``
    (measured on the mesh; 0 without a cell), ``run_time_s``.
meshed runs only
    ``displacement(step, node, i)``, ``gauss_stress(step, element, gauss_point, i, j)``
    (Cauchy, kPa; NaN in elements without material, i.e. a rigid cell),
    ``reference_coordinates(node, i)``, ``connectivity(element, element_node)``,
    ``element_region(element)`` (0 matrix, 1 cell).
    The 0 %-cell continuum cases (constitutive law, no mesh) have none of these:
    the dimensions ``node``/``element``/``gauss_point`` are absent from their files.
network runs also
    ``element_omega(step, element, i, j)`` (Ω of Eq. 11, element mean of the 8 Gauss points'
    deformed networks; NaN without network), ``element_network(element)``, the solver counters per
    step (``newton_iterations_total``, ``newton_residuals(step, newton_iteration)``, ``rve_solves``,
    ``rve_factorizations``, ``rve_time_s``, ...), the representative RVE (paper Fig. 6a:
    ``rve_node_position(snapshot, rve_node, i)``, ``rve_fiber_stretch(snapshot, rve_fiber)``,
    ``rve_fiber_nodes``, ``rve_snapshot_step``/``_strain``); with a cell ``cell_dimension_ratio_1``/``_3``
    (Fig. 9); with a network cell ``cell_pressure``, ``cell_volume_ratio``,
    ``cell_traction_network``/``_pressure(step, cell_quad)`` (Fig. 8), ``cell_surface_quads``,
    ``cell_surface_element``. ``VARIABLES`` defines each.
global attributes
    the CF ones of ``netfem.provenance.cf_global_attributes``: ``Conventions``, ``title`` (case and
    seed), ``history`` (when, and the command that made the run: ``netfem run``'s command line with the
    ``--spec`` JSON replaced by the case name and the hash of ``case_spec``, or the function call with
    them; :func:`run_command`),
    ``source``, ``references``, ``netfem_version``, ``netfem_source_revision`` (git commit of the code,
    "+modified" if uncommitted edits); then ``case`` (name), ``case_spec`` (the CaseSpec JSON), ``seed``,
    ``mesh_name`` ("none" for the constitutive-law cases), ``model``,
    ``composite_stress_definition``, ``newton_options``.
contracting-cell runs (loading cell_contraction, active_cell: netfem.study.run.run_contraction)
    per step ``applied_contraction`` or ``applied_active_stress_kPa`` instead of the stretch and the composite
    measures, ``cell_volume_ratio``, ``cell_radial_contraction`` and, for a rigid cell, ``cell_traction_kPa``;
    the meshed fields as above.

ParaView: ``seed-{seed}.xdmf`` beside the ``.nc`` (meshed runs only; XDMF 3
with inline XML data, no HDF5 needed), one time per step of the dataset with
"time" = the engineering strain ``engineering_strain`` (0 at step 0; a contracting cell: its contraction
``applied_contraction`` or active stress ``applied_active_stress_kPa``), point data
``displacement`` and cell data ``cauchy_stress`` (element mean, 9 components
row-major), ``cauchy_stress_11`` and ``region`` (network runs also ``omega``, ``omega_11``,
``omega_33``). Use "Warp By Vector" on ``displacement`` to see the deformed shape.

The ``.nc`` and its ``.xdmf`` appear together or not at all (``write_run``): both
are written to temporaries and fsynced; then an existing ``.nc`` is removed, the
``.xdmf`` renamed into place, and the ``.nc`` renamed last (Snakemake waits for the
``.nc``), the directory fsynced after each. An ``.nc`` therefore always has its own
``.xdmf`` (or none, for runs without a mesh or without ParaView output); a kill
between the renames leaves an ``.xdmf`` without ``.nc``, which the next
``write_run`` of that output removes before it writes, as it does on any failure
of the write.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import json
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.io import (RUN_FORMAT, atomic_path, check_target, commit_temporary, discard_temporary, fault_point,
                       fsync_dir, fsync_file, new_temporary)
from netfem.provenance import cf_global_attributes
from netfem.study import layout

log = logging.getLogger(__name__)

#: name → (units, long_name) of every variable a run file may hold.
VARIABLES = {
    "applied_stretch": ("1", "applied stretch lambda_1 of the x1 face"),
    "engineering_strain": ("1", "engineering strain lambda_1 - 1"),
    "composite_stress_11": ("kPa", "composite Cauchy stress sigma_11 (x1-face force / face area)"),
    "reaction_force_1": ("kPa", "total reaction force in direction 1 on the x1 face (kPa x unit length^2)"),
    "x1_face_area": ("1", "current area of the x1 face (unit length^2)"),
    "lateral_strain_22": ("1", "engineering strain of the y1 face: area-mean u2 / L2"),
    "lateral_strain_33": ("1", "engineering strain of the z1 face: area-mean u3 / L3"),
    "poisson_ratio_12": ("1", "composite Poisson's ratio nu_12 = -lateral_strain_22 / engineering_strain"),
    "poisson_ratio_13": ("1", "composite Poisson's ratio nu_13 = -lateral_strain_33 / engineering_strain"),
    "composite_poisson_ratio": ("1", "composite Poisson's ratio nu* = (nu_12 + nu_13) / 2"),
    "newton_iterations": ("1", "Newton iterations of the accepted (sub-)steps"),
    "cutbacks": ("1", "load-step cut-backs (halvings) in the step"),
    "n_substeps": ("1", "accepted sub-steps that made up the step"),
    "step_time_s": ("s", "wall time of the step"),
    "E_tangent_kPa": ("kPa", "composite tangent modulus at the final step (last two steps)"),
    "E_secant_kPa": ("kPa", "composite secant modulus at the final step: sigma_11 / strain"),
    "cell_volume_fraction": ("1", "cell volume fraction measured on the mesh"),
    "rve_edge_mean_um": ("um", "physical RVE edge L = sqrt(l_tot pi r_f^2 / phi), mean over the seed's pool"),
    "run_time_s": ("s", "wall time of the whole run"),
    "displacement": ("1", "nodal displacement (unit length)"),
    "gauss_stress": ("kPa", "Cauchy stress at the Gauss points (NaN: no material, rigid cell)"),
    "reference_coordinates": ("1", "reference node coordinates (unit length)"),
    "connectivity": ("1", "element node indices, gmsh hexahedron order"),
    "element_region": ("1", "element region: 0 matrix, 1 cell"),
    # network runs
    "element_omega": ("1", "network orientation tensor Omega (Eq. 11) per element: mean of its 8 Gauss "
                           "points' deformed networks (NaN: no network)"),
    "element_network": ("1", "pool index of the network of each element (all 8 Gauss points)"),
    "newton_iterations_total": ("1", "Newton iterations of the step including failed (cut-back) attempts"),
    "newton_residuals": ("1", "relative residual before each Newton iteration of the step's last sub-step "
                              "(its last staggered pass with the Eq. (5) force; NaN padded)"),
    "rve_evaluations": ("1", "material evaluations (macroscopic iterates) in the step, all sections"),
    "rve_solves": ("1", "RVE solves in the step (Gauss points x evaluations)"),
    "rve_factorizations": ("1", "RVE LDL^T factorizations in the step (Newton, PD tests, tangents)"),
    "rve_iterations": ("1", "RVE Newton iterations in the step"),
    "rve_substeps": ("1", "RVE solves in the step that needed sub-steps"),
    "rve_loose": ("1", "RVE solves in the step accepted at the loose residual tolerance"),
    "rve_saddle_escapes": ("1", "RVE saddle-point escapes in the step"),
    "rve_shallow_saddles": ("1", "RVE solves in the step left at a shallow saddle (lambda_min >= -1e-6 lambda_max "
                                 "of K_ii) after the escape, accepted"),
    "rve_rescues": ("1", "RVEs re-solved along external sub-steps after a failed or saddle batch solve"),
    "rve_time_s": ("s", "wall time of the RVE batches in the step"),
    "cell_pressure": ("kPa", "cytoplasmic pressure p (Eq. 10; > 0 pushes outward; 0 for a compressible cell)"),
    "cell_volume_ratio": ("1", "total cell volume / reference cell volume"),
    "applied_contraction": ("1", "prescribed contraction eps_c of the rigid cell (u = -eps_c X on its nodes)"),
    "applied_active_stress_kPa": ("kPa", "prescribed active stress T_a of the cell (sigma = sigma_passive + T_a I)"),
    "cell_radial_contraction": ("1", "radial contraction of the cell, 1 - (V/V0)^(1/3) of its elements"),
    "cell_traction_kPa": ("kPa", "mean radial traction of the matrix on the rigid cell: the radial reaction at its "
                                 "nodes over its reference surface area, outward positive"),
    "cell_dimension_ratio_1": ("1", "cell stretch along the x1 axis over the composite's: "
                                    "(X1_a + u1_a)/X1_a / (1 + engineering_strain), a the cell-surface node on x1"),
    "cell_dimension_ratio_3": ("1", "cell stretch along the x3 axis over the composite's: "
                                    "(X3_c + u3_c)/X3_c / (1 + lateral_strain_33), c the cell-surface node on x3"),
    "cell_traction_network": ("kPa", "n.sigma.n on each cell-surface quad: sigma the owning cell element's mean "
                                     "network Cauchy stress, n the current outward unit normal"),
    "cell_traction_pressure": ("kPa", "pressure part of n.sigma.n on each cell-surface quad: -p"),
    "cell_surface_quads": ("1", "node indices of the cell-surface quads (normal out of the cell)"),
    "cell_surface_element": ("1", "cell element owning each cell-surface quad"),
    "rve_node_position": ("1", "crosslink positions of the representative RVE (RVE units, cube [-0.5, 0.5]^3 "
                               "deformed) at the snapshot steps"),
    "rve_fiber_stretch": ("1", "fiber stretch (current / rest length) of the representative RVE at the snapshots"),
    "rve_fiber_nodes": ("1", "fiber end nodes of the representative RVE's network"),
    "rve_snapshot_step": ("1", "load step of each representative-RVE snapshot"),
    "rve_snapshot_strain": ("1", "engineering strain of each representative-RVE snapshot"),
}

#: Dimensions of the variables ``run_dataset`` takes in ``extra`` (network runs).
EXTRA_DIMS = {
    "element_omega": ("step", "element", "i", "j"),
    "element_network": ("element",),
    "newton_residuals": ("step", "newton_iteration"),
    "cell_traction_network": ("step", "cell_quad"),
    "cell_traction_pressure": ("step", "cell_quad"),
    "cell_surface_quads": ("cell_quad", "quad_node"),
    "cell_surface_element": ("cell_quad",),
    "rve_node_position": ("snapshot", "rve_node", "i"),
    "rve_fiber_stretch": ("snapshot", "rve_fiber"),
    "rve_fiber_nodes": ("rve_fiber", "fiber_end"),
    "rve_snapshot_step": ("snapshot",),
    "rve_snapshot_strain": ("snapshot",),
}

#: name → (units, long_name) of the coordinate variables of a run file's dimensions: indices, so units "1"
#: (dimensionless, as the study file's index coordinates), given so that a CF checker finds none missing.
COORDINATES = {
    "step": ("1", "load step (0 = undeformed)"),
    "i": ("1", "first component index of a vector or tensor (1, 2, 3 = x1, x2, x3)"),
    "j": ("1", "second component index of a tensor (1, 2, 3 = x1, x2, x3)"),
    "gauss_point": ("1", "Gauss point of the element's 2x2x2 rule (netfem.fem.hex8 order)"),
}

#: the load of each loading, one per run (netfem.fem.loading): what a run's steps are the steps of, and ParaView's time
LOAD_VARIABLES = ("applied_stretch", "applied_contraction", "applied_active_stress_kPa")

#: the per-step variables of a contracting-cell run (netfem.study.run.run_contraction) beside the solver's counters
CELL_PER_STEP = ["applied_contraction", "applied_active_stress_kPa", "cell_volume_ratio", "cell_radial_contraction",
                 "cell_traction_kPa"]

PER_STEP = [
    "applied_stretch", "engineering_strain", "composite_stress_11", "reaction_force_1", "x1_face_area",
    "lateral_strain_22", "lateral_strain_33", "poisson_ratio_12", "poisson_ratio_13",
    "composite_poisson_ratio", "newton_iterations", "cutbacks", "n_substeps", "step_time_s",
]


#: Variables that measure the machine, not the mechanics: the only numbers of a run file that differ
#: between two runs of the same spec and seed (every other number is reproducible bit for bit).
WALL_CLOCK = ("step_time_s", "run_time_s", "rve_time_s")
WALL_CLOCK_NOTE = "wall clock: differs between runs of the same case and seed"


#: The command that makes run files in this context (:func:`made_by`), for their ``history``.
_COMMAND: contextvars.ContextVar[str | None] = contextvars.ContextVar("netfem_run_command", default=None)


@contextlib.contextmanager
def made_by(command: str):
    """Within the block, the run datasets say in their ``history`` that ``command`` made them (``netfem run``
    gives its command line: the run is made deep inside ``run_to_files``, which does not know it)."""
    token = _COMMAND.set(command)
    try:
        yield
    finally:
        _COMMAND.reset(token)


def spec_reference(spec) -> str:
    """``<case NAME, case_spec sha256 HEX>``: the spec in a history entry, by the hash (64 hex digits) of
    the ``case_spec`` attribute the run file holds (the spec as run, its calibrated φ resolved)."""
    return f"<case {spec.name}, case_spec sha256 {hashlib.sha256(spec.to_json().encode()).hexdigest()}>"


def run_command(spec, seed: int, function: str = "netfem.study.run.run_case") -> str:
    """What made a run, for its ``history``: the command of :func:`made_by` when one is set, else the call
    ``function(spec=<case ..., case_spec sha256 ...>, seed=S)``."""
    command = _COMMAND.get()
    if command is not None:
        return command
    return f"{function}(spec={spec_reference(spec)}, seed={int(seed)})"


def run_dataset(spec, seed: int, per_step: dict, scalars: dict, fields: dict | None, attrs: dict,
                extra: dict | None = None, function: str = "netfem.study.run.run_case") -> xr.Dataset:
    """Assemble the run dataset.

    ``per_step``: name → (n_steps+1,) arrays (names of ``PER_STEP``; missing ones are skipped);
    ``scalars``: name → float; ``fields``: None (constitutive-law case) or a dict with
    ``displacement`` (n_steps+1, n_nodes, 3), ``gauss_stress`` (n_steps+1, n_el, 8, 3, 3),
    ``reference_coordinates``, ``connectivity``, ``element_region``;
    ``extra`` (network runs): name → array, dimensions from ``EXTRA_DIMS`` (else ``("step",)``),
    units and long names from ``VARIABLES``; ``function``: the function that made the run, named in the
    ``history`` unless a command is set (:func:`run_command`).
    """
    loads = [k for k in LOAD_VARIABLES if k in per_step]
    if len(loads) != 1:
        raise ValueError(f"a run has exactly one load of {LOAD_VARIABLES} per step, got {loads}")
    n = len(per_step[loads[0]])
    data = {}
    for name in PER_STEP + CELL_PER_STEP:
        if name in per_step:
            arr = np.asarray(per_step[name])
            if arr.shape != (n,):
                raise ValueError(f"per-step variable {name} has shape {arr.shape}, expected ({n},)")
            data[name] = ("step", arr)
    for name, value in scalars.items():
        data[name] = ((), float(value))
    if fields is not None:
        data["displacement"] = (("step", "node", "i"), np.asarray(fields["displacement"]))
        data["gauss_stress"] = (("step", "element", "gauss_point", "i", "j"), np.asarray(fields["gauss_stress"]))
        data["reference_coordinates"] = (("node", "i"), np.asarray(fields["reference_coordinates"]))
        data["connectivity"] = (("element", "element_node"), np.asarray(fields["connectivity"], dtype=np.int64))
        data["element_region"] = ("element", np.asarray(fields["element_region"], dtype=np.int8))
    for name, value in (extra or {}).items():
        if name not in VARIABLES:
            raise ValueError(f"extra variable {name} has no entry in VARIABLES")
        data[name] = (EXTRA_DIMS.get(name, ("step",)), np.asarray(value))
    values = {"step": np.arange(n)}
    if fields is not None:
        values.update(i=[1, 2, 3], j=[1, 2, 3], gauss_point=np.arange(8))
    coords = {name: (name, v, dict(zip(("units", "long_name"), COORDINATES[name]))) for name, v in values.items()}
    ds = xr.Dataset(data, coords=coords)
    for name in ds.data_vars:
        units, long_name = VARIABLES[name]
        ds[name].attrs.update(units=units, long_name=long_name)
        if name in WALL_CLOCK:
            ds[name].attrs["measurement"] = WALL_CLOCK_NOTE
    for big in ("displacement", "gauss_stress", "element_omega"):
        if big in ds:
            ds[big].encoding.update(zlib=True, complevel=4)
    # CF global attributes and provenance, as the pool and study files carry them
    ds.attrs.update(cf_global_attributes(f"netfem run: case {spec.name}, seed {int(seed)}",
                                         run_command(spec, seed, function)))
    ds.attrs.update(
        format=RUN_FORMAT,
        case=spec.name,
        case_spec=spec.to_json(),
        seed=int(seed),
        step_convention="step 0 is the undeformed state; applied_stretch[k] = 1 + (final - 1) k / n_steps",
    )
    ds.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list, bool)) or v is None else v)
                     for k, v in attrs.items()})
    return ds


def paraview_times(ds: xr.Dataset, target: str | Path = "the .xdmf") -> np.ndarray:
    """(n_steps+1,) float: the .xdmf time of each step, the engineering strain λ1 − 1 (``engineering_strain``), or
    for a contracting cell its load (``applied_contraction`` ε_c, ``applied_active_stress_kPa`` T_a).

    Raises ValueError naming ``target`` (the series to be written) if a strain is
    not finite or two steps share one (ParaView needs distinct times).
    """
    name = "engineering_strain" if "engineering_strain" in ds else next(k for k in LOAD_VARIABLES if k in ds)
    t = np.asarray(ds[name].values, dtype=float)
    if not np.all(np.isfinite(t)) or np.unique(t).size != t.size:
        raise ValueError(f"{target}: the {name} values {t.tolist()} of case {ds.attrs.get('case', '?')} are "
                         "not finite and distinct: they cannot be the ParaView times")
    return t


def _write_xdmf(ds: xr.Dataset, path: Path, target: Path) -> None:
    import meshio

    points = ds["reference_coordinates"].values
    cells = [("hexahedron", ds["connectivity"].values)]
    region = ds["element_region"].values.astype(np.int32)
    times = paraview_times(ds, target)
    with meshio.xdmf.TimeSeriesWriter(str(path), data_format="XML") as writer:
        writer.write_points_cells(points, cells)
        for i, k in enumerate(ds["step"].values):
            u = ds["displacement"].sel(step=k).values
            s = ds["gauss_stress"].sel(step=k).values.mean(axis=1)  # element mean, (n_el, 3, 3)
            writer.write_data(float(times[i]), point_data={"displacement": u},
                              cell_data=_cell_data(ds, k, s, region))


def write_paraview(ds: xr.Dataset, target: str | Path) -> Path:
    """An XDMF time series (inline XML) of a meshed run dataset at ``target`` (.xdmf), atomically.

    Times: ``paraview_times`` (the engineering strain). ``write_run`` writes the
    ``.xdmf`` of a run together with its ``.nc``; this writes the ``.xdmf`` alone.
    """
    target = Path(target)
    with atomic_path(target, suffix=".xdmf") as tmp:
        _write_xdmf(ds, tmp, target)
    return target


def _cell_data(ds: xr.Dataset, k, s: np.ndarray, region: np.ndarray) -> dict:
    out = {"cauchy_stress": [s.reshape(-1, 9)], "cauchy_stress_11": [s[:, 0, 0]], "region": [region]}
    if "element_omega" in ds:  # network runs: Ω (Eq. 11) per element
        om = ds["element_omega"].sel(step=k).values
        out.update(omega=[om.reshape(-1, 9)], omega_11=[om[:, 0, 0]], omega_33=[om[:, 2, 2]])
    return out


def write_run(ds: xr.Dataset, out: str | Path, paraview: bool = True) -> list[Path]:
    """Write ``ds`` to ``out`` (.nc) and, for meshed runs, the ParaView series beside it → the written paths.

    The two appear together or not at all (module docstring: the order of the
    renames). ``paraview=False`` (or a run without a mesh) removes an ``.xdmf``
    beside ``out``: it would describe the replaced ``.nc``. On any failure the
    temporaries are removed, and so is an ``.xdmf`` left without its ``.nc``.

    Fault points (``netfem.io``), each reached once per call: ``after-temp-write``
    of the ``.xdmf`` (its temporary complete, the ``.nc``'s not yet written),
    ``after-temp-write`` of the ``.nc`` (both temporaries complete, nothing renamed),
    ``after-rename`` of the ``.xdmf`` (between the two renames), ``after-rename`` of
    the ``.nc`` (both in place).
    """
    out = Path(out)
    if out.suffix != ".nc":
        raise ValueError(f"--out must end in .nc, got {out}")
    xdmf = layout.paraview_series(out)
    with_xdmf = paraview and "displacement" in ds
    check_target(out, "run")
    if with_xdmf:
        check_target(xdmf)
    _remove_orphan_xdmf(out, xdmf)
    tmps: dict[str, Path] = {}
    try:
        if with_xdmf:
            tmps["xdmf"] = new_temporary(xdmf, ".xdmf")
            _write_xdmf(ds, tmps["xdmf"], xdmf)
            fsync_file(tmps["xdmf"])
            fault_point("after-temp-write", xdmf)
        tmps["nc"] = new_temporary(out, ".nc", kind="run")
        ds.to_netcdf(tmps["nc"], engine="netcdf4")
        fsync_file(tmps["nc"])
        fault_point("after-temp-write", out)
        # from here an .nc is only ever beside its own .xdmf: the old .nc goes first
        if out.exists():
            out.unlink()
            fsync_dir(out.parent)
        if with_xdmf:
            commit_temporary(tmps.pop("xdmf"), xdmf, temp_fault=False)
        elif xdmf.exists():
            xdmf.unlink()
            fsync_dir(out.parent)
        commit_temporary(tmps.pop("nc"), out, temp_fault=False)  # last: the .nc is what Snakemake waits for
    except BaseException:
        for tmp in tmps.values():
            discard_temporary(tmp)
        _remove_orphan_xdmf(out, xdmf)
        raise
    return [out, xdmf] if with_xdmf else [out]


def _remove_orphan_xdmf(out: Path, xdmf: Path) -> None:
    if xdmf.exists() and not out.exists():
        xdmf.unlink()
        fsync_dir(xdmf.parent)
        log.warning("removed %s: a ParaView series without its %s (an earlier write was interrupted)", xdmf, out.name)
