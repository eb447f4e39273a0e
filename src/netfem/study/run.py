"""One case of the study → a dataset (and files): the continuum cases here, the network cases via multiscale.

``run_case(spec, seed, mesh)`` picks the model from the ``CaseSpec``:

- continuum matrix, ``cell: none``, no mesh → the constitutive law under
  uniaxial stress (:mod:`netfem.theory.uniaxial`, paper §2.2.1);
- continuum matrix with a mesh → hex8 finite elements with the boundary
  conditions of Fig. 1b (``cell: rigid``: cell elements carry no material and
  all their nodes are fixed; ``cell: none``: every element is matrix);
- network matrix (``cell`` none, rigid or network) → the FE² run of
  :mod:`netfem.study.multiscale` with the run's network pool.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.loading import ActiveCellStress, CellContraction, FaceStretch, Loading
from netfem.fem.composite import CompositeProbe, moduli
from netfem.fem.materials import Hooke, NeoHookean, Section
from netfem.fem.solver import NewtonOptions, solve_path
from netfem.mesh.model import CELL, MATRIX, HexMesh
from netfem.study import layout
from netfem.study.cases import CaseSpec
from netfem.study.output import run_dataset, write_run
from netfem.theory import uniaxial

log = logging.getLogger("netfem.run")


def check_runnable(spec: CaseSpec) -> None:
    """Raise ValueError naming the case if its model is not implemented in this version, or if a number
    its model reads is missing."""
    from netfem.limits import MAX_FINAL_STRETCH, MAX_LOAD_STEPS

    if not (isinstance(spec.n_steps, int) and 1 <= spec.n_steps <= MAX_LOAD_STEPS):
        raise ValueError(f"case '{spec.name}': n_steps must be an integer in [1, {MAX_LOAD_STEPS}], got {spec.n_steps!r}")
    if spec.loading == "uniaxial" and not (isinstance(spec.final_stretch, (int, float))
                                           and 1.0 < spec.final_stretch <= MAX_FINAL_STRETCH):
        raise ValueError(f"case '{spec.name}': final_stretch must be in (1, {MAX_FINAL_STRETCH}] (uniaxial tension), "
                         f"got {spec.final_stretch!r}")
    if spec.loading != "uniaxial":
        _check_cell_loading(spec)
    missing = [k for k in spec.reads() if k not in ("mesh", "fiber_volume_fraction") and getattr(spec, k) is None]
    if missing:
        raise ValueError(f"case '{spec.name}': the spec lacks {', '.join(missing)} (read by its "
                         f"{spec.matrix} matrix{' and network cell' if spec.cell == 'network' else ''})")
    if spec.matrix == "network":
        if spec.cell not in ("none", "rigid", "network"):
            raise ValueError(f"case '{spec.name}': unknown cell model '{spec.cell}'")
        if spec.mesh is None:
            raise ValueError(f"case '{spec.name}': a network case needs a mesh")
        if spec.cell == "network" and spec.cell_pressure not in ("none", "incompressible", "bulk"):
            raise ValueError(f"case '{spec.name}': unknown cell_pressure '{spec.cell_pressure}'")
        return
    if spec.cell == "network":
        raise ValueError(f"case '{spec.name}': a network cell needs a network matrix (got '{spec.matrix}')")
    if spec.eq5_correction:
        raise ValueError(f"case '{spec.name}': eq5_correction applies to network matrices only")
    if spec.matrix not in ("linear", "neohookean"):
        raise ValueError(f"case '{spec.name}': unknown matrix model '{spec.matrix}'")
    if spec.cell not in ("none", "rigid", "hookean"):
        raise ValueError(f"case '{spec.name}': unknown cell model '{spec.cell}'")
    if spec.cell in ("rigid", "hookean") and spec.mesh is None:
        raise ValueError(f"case '{spec.name}': a {spec.cell} cell needs a mesh")


def _check_cell_loading(spec: CaseSpec) -> None:
    """A contracting cell: a loading this version solves, with its magnitude, on a mesh."""
    from netfem.study.cases import LOADINGS

    if spec.loading not in LOADINGS:
        raise ValueError(f"case '{spec.name}': unknown loading '{spec.loading}' (known: {', '.join(LOADINGS)})")
    if not spec.runnable:
        raise ValueError(f"case '{spec.name}': loading {spec.loading} with a {spec.matrix} matrix and cell {spec.cell} "
                         "is not implemented in this version (a rigid cell contracting in any matrix; an active "
                         "stress in a Hookean cell of a continuum matrix or in a network cell)")
    magnitude = spec.contraction if spec.loading == "cell_contraction" else spec.active_stress_kPa
    if magnitude is None:
        raise ValueError(f"case '{spec.name}': loading {spec.loading} needs its "
                         f"{'contraction' if spec.loading == 'cell_contraction' else 'active_stress_kPa'}")
    if spec.mesh is None:
        raise ValueError(f"case '{spec.name}': loading {spec.loading} needs a mesh with a cell")


def needs_mesh(spec: CaseSpec) -> bool:
    return spec.mesh is not None


def matrix_material(spec: CaseSpec):
    if spec.matrix == "linear":
        return Hooke(spec.G_m_kPa, spec.nu_m)  # Eq. (8)
    if spec.matrix == "neohookean":
        return NeoHookean(spec.G_m_kPa, spec.nu_m)  # Eq. (9)
    raise ValueError(f"case '{spec.name}': no continuum material for matrix '{spec.matrix}'")


def cell_material(spec: CaseSpec):
    """The material of a Hookean cell: Hooke's law (Eq. 8) with G_cell and ν_cell in a linear matrix, its
    Neo-Hookean extension (Eq. 9, the same small-strain moduli) in a Neo-Hookean one, so that the problem has
    one strain measure."""
    if spec.matrix == "linear":
        return Hooke(spec.G_cell_kPa, spec.nu_cell)
    if spec.matrix == "neohookean":
        return NeoHookean(spec.G_cell_kPa, spec.nu_cell)
    raise ValueError(f"case '{spec.name}': a Hookean cell needs a continuum matrix, not '{spec.matrix}'")


def case_loading(spec: CaseSpec) -> Loading:
    """The loading of a meshed case (netfem.fem.loading), ramped over ``spec.n_steps`` equal steps: the x1-face
    stretch of Fig. 1b to ``spec.final_stretch`` with every node of a rigid cell fixed (uniaxial), a rigid cell
    contracting by ε_c (cell_contraction), or an active stress T_a in a deformable cell (active_cell)."""
    if spec.loading == "cell_contraction":
        return CellContraction(contraction=spec.contraction, n_steps=spec.n_steps, outer=spec.outer)
    if spec.loading == "active_cell":
        return ActiveCellStress(T_a_kPa=spec.active_stress_kPa, n_steps=spec.n_steps, outer=spec.outer)
    return FaceStretch(final_stretch=spec.final_stretch, n_steps=spec.n_steps, rigid_cell=spec.cell == "rigid")


def build_problem(spec: CaseSpec, mesh: HexMesh, loading: Loading | None = None) -> MechanicalProblem:
    """Sections (the matrix; a Hookean cell), boundary conditions and constraints of a meshed continuum case
    under ``loading`` (default :func:`case_loading`; the rigid cell of a stretch or a contraction carries no
    material: its nodes are prescribed)."""
    loading = case_loading(spec) if loading is None else loading
    region = np.asarray(mesh.element_region)
    rigid = spec.cell == "rigid"
    if rigid or spec.cell == "hookean":
        matrix_elements = np.nonzero(region == MATRIX)[0]
        if not np.any(region == CELL):
            raise ValueError(f"case '{spec.name}': mesh '{mesh.name}' has no cell elements for a {spec.cell} cell")
    else:
        matrix_elements = np.arange(mesh.n_elements)  # every element is matrix (0 % cell on a mesh)
    material = matrix_material(spec)
    sections = [Section(material, matrix_elements, region="matrix")]
    if spec.cell == "hookean":
        sections.append(Section(cell_material(spec), np.nonzero(region == CELL)[0], region="cell"))
    return MechanicalProblem(mesh.nodes, mesh.hexes, sections, loading.prescribed(mesh),
                             constraints=loading.constraints(mesh, material.small_strain), label=spec.name)


def _log_step(spec, k, stretch, sigma, its, cut, dt):
    log.info("%s step %2d/%d: stretch %.4f  sigma11 %.6g kPa  Newton %d%s  %.3f s",
             spec.name, k, spec.n_steps, stretch, sigma, its, f" (cut-backs {cut})" if cut else "", dt)


def run_constitutive(spec: CaseSpec, seed: int):
    """The 0 % case from the constitutive law (no mesh)."""
    t0 = time.perf_counter()
    stretches = spec.stretches()
    times = np.empty(stretches.size)
    per = {"stress_11": np.empty(stretches.size), "lateral_strain": np.empty(stretches.size),
           "iterations": np.zeros(stretches.size, dtype=np.int64)}
    for k, lam in enumerate(stretches):
        ts = time.perf_counter()
        r = uniaxial.uniaxial(spec.matrix, [lam], spec.G_m_kPa, spec.nu_m)
        for key in per:
            per[key][k] = r[key][0]
        times[k] = time.perf_counter() - ts
        _log_step(spec, k, lam, per["stress_11"][k], int(per["iterations"][k]), 0, times[k])
    strain = stretches - 1.0
    lateral = per["lateral_strain"]
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = np.where(strain != 0, -lateral / np.where(strain != 0, strain, 1.0), np.nan)
    E_t, E_s = moduli(strain, per["stress_11"])
    per_step = {
        "applied_stretch": stretches, "engineering_strain": strain,
        "composite_stress_11": per["stress_11"],
        "lateral_strain_22": lateral, "lateral_strain_33": lateral.copy(),
        "poisson_ratio_12": nu, "poisson_ratio_13": nu.copy(), "composite_poisson_ratio": nu.copy(),
        "newton_iterations": per["iterations"], "cutbacks": np.zeros(stretches.size, dtype=np.int64),
        "n_substeps": np.ones(stretches.size, dtype=np.int64), "step_time_s": times,
    }
    model = ("Hooke's law (Eq. 8) under uniaxial stress" if spec.matrix == "linear"
             else "Neo-Hookean (Eq. 9) under uniaxial stress, scalar Newton on the lateral stretch")
    attrs = {
        "mesh_name": "none",
        "model": f"constitutive law, no mesh (paper §2.2.1): {model}",
        "composite_stress_definition": "sigma_11 of the homogeneous uniaxial-stress state"
        + (" (small strain)" if spec.matrix == "linear" else " (Cauchy)"),
    }
    scalars = {"E_tangent_kPa": E_t, "E_secant_kPa": E_s, "cell_volume_fraction": 0.0,
               "run_time_s": time.perf_counter() - t0}
    return run_dataset(spec, seed, per_step, scalars, None, attrs)


def run_meshed(spec: CaseSpec, seed: int, mesh: HexMesh, options: NewtonOptions | None = None):
    """Finite-element run of a continuum case on ``mesh``."""
    t0 = time.perf_counter()
    options = options or NewtonOptions()
    loading = case_loading(spec)
    problem = build_problem(spec, mesh, loading)
    probe = CompositeProbe(mesh, small_strain=problem.small_strain)
    stretches = loading.stretches()
    n = stretches.size
    disp = np.empty((n, mesh.n_nodes, 3))
    gstress = np.empty((n, mesh.n_elements, 8, 3, 3))
    comp: dict[str, np.ndarray] = {}

    def on_step(k, x, rec):
        # the problem still holds the converged state: its last linearization is at x
        u = problem.displacement(x, rec.load)
        disp[k] = u
        gstress[k] = problem.gauss_cauchy()
        m = probe.measure(u, problem.last_f_int, stretches[k])
        for key, val in m.items():
            comp.setdefault(key, np.empty(n))[k] = val
        _log_step(spec, k, stretches[k], m["composite_stress_11"], rec.iterations, rec.cutbacks, rec.time_s)

    records = solve_path(problem, loading.loads(), options=options, label=spec.name, on_step=on_step)
    E_t, E_s = moduli(comp["engineering_strain"], comp["composite_stress_11"])
    per_step = dict(comp)
    per_step.update(applied_stretch=stretches, **_solver_counters(records))
    vol = problem.wdet.sum(axis=1)
    cell_frac = float(vol[np.asarray(mesh.element_region) == CELL].sum() / vol.sum()) if spec.cell == "rigid" else 0.0
    fields = {
        "displacement": disp, "gauss_stress": gstress, "reference_coordinates": mesh.nodes,
        "connectivity": mesh.hexes, "element_region": mesh.element_region,
    }
    material = problem.sections[0].material
    attrs = {
        "mesh_name": mesh.name,
        "model": f"hex8 total-Lagrangian FE, 2x2x2 Gauss, {material.name}, cell {spec.cell}"
        + (" (all cell nodes fixed, cell elements without material)" if spec.cell == "rigid" else ""),
        "composite_stress_definition": (
            "x1-face reaction force / undeformed x1-face area (small strain)" if problem.small_strain
            else "x1-face reaction force / current x1-face area (Cauchy)"),
        "newton_options": asdict(options),
        "n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements, "n_free_dofs": problem.n_free,
    }
    scalars = {"E_tangent_kPa": E_t, "E_secant_kPa": E_s, "cell_volume_fraction": cell_frac,
               "run_time_s": time.perf_counter() - t0}
    return run_dataset(spec, seed, per_step, scalars, fields, attrs)


def _solver_counters(records) -> dict[str, np.ndarray]:
    """Newton iterations, cut-backs, sub-steps and wall time of each load step of ``solve_path``'s records."""
    return {"newton_iterations": np.array([r.iterations for r in records], dtype=np.int64),
            "cutbacks": np.array([r.cutbacks for r in records], dtype=np.int64),
            "n_substeps": np.array([len(r.substep_loads) for r in records], dtype=np.int64),
            "step_time_s": np.array([r.time_s for r in records])}


def cell_measures(mesh: HexMesh, u: np.ndarray, f_int: np.ndarray, rigid: bool) -> dict:
    """What a contracting cell does at one state: V/V0 of the cell elements, the radial contraction
    1 − (V/V0)^(1/3), and for a rigid cell the mean radial traction the matrix exerts on it [kPa]: the radial
    reaction at the cell's nodes, Σ f·X/|X| (outward positive, ``f_int`` the nodal forces (3 n_nodes,)), over
    the reference area of the cell surface. A cell contracting against the matrix feels a positive (outward)
    traction, the force it must generate per unit area."""
    from netfem.fem.faces import vector_areas
    from netfem.mesh.quality import hex_volumes

    cell = np.asarray(mesh.element_region) == CELL
    v0 = hex_volumes(mesh.nodes, mesh.hexes[cell]).sum()
    v = hex_volumes(mesh.nodes + u, mesh.hexes[cell]).sum()
    out = {"cell_volume_ratio": v / v0, "cell_radial_contraction": 1.0 - (v / v0) ** (1.0 / 3.0)}
    if rigid:
        nodes = np.unique(mesh.hexes[cell])
        X = mesh.nodes[nodes]
        r = np.linalg.norm(X, axis=1)
        on = r > 0          # the centre node has no direction (and carries no net force by symmetry)
        f = f_int.reshape(-1, 3)[nodes]
        radial = float(np.einsum("ij,ij->i", f[on], X[on] / r[on, None]).sum())
        area = float(np.linalg.norm(vector_areas(mesh.nodes, mesh.cell_surface_quads), axis=1).sum())
        out["cell_traction_kPa"] = -radial / area
    return out


def run_contraction(spec: CaseSpec, seed: int, mesh: HexMesh, options: NewtonOptions | None = None):
    """Finite-element run of a contracting cell in a continuum matrix (loading cell_contraction or active_cell,
    :func:`case_loading`): per step the applied load, the cell's volume ratio and radial contraction and, for a
    rigid cell, the traction it must generate (:func:`cell_measures`); the displacement and stress fields from
    which the radial profiles are measured (netfem.analysis.contraction)."""
    t0 = time.perf_counter()
    options = options or NewtonOptions()
    loading = case_loading(spec)
    problem = build_problem(spec, mesh, loading)
    loads = loading.loads()
    n = loads.size
    disp = np.empty((n, mesh.n_nodes, 3))
    gstress = np.empty((n, mesh.n_elements, 8, 3, 3))
    measured: dict[str, np.ndarray] = {}
    rigid = spec.cell == "rigid"
    name = "applied_contraction" if spec.loading == "cell_contraction" else "applied_active_stress_kPa"

    def on_step(k, x, rec):
        u = problem.displacement(x, rec.load)
        disp[k] = u
        gstress[k] = problem.gauss_cauchy()
        for key, val in cell_measures(mesh, u, problem.last_f_int, rigid).items():
            measured.setdefault(key, np.empty(n))[k] = val
        log.info("%s step %2d/%d: %s %.4g  cell V/V0 %.6f%s  Newton %d%s  %.3f s", spec.name, k, spec.n_steps, name,
                 loads[k], measured["cell_volume_ratio"][k],
                 f"  traction {measured['cell_traction_kPa'][k]:.4g} kPa" if rigid else "", rec.iterations,
                 f" (cut-backs {rec.cutbacks})" if rec.cutbacks else "", rec.time_s)

    records = solve_path(problem, loads, options=options, label=spec.name, on_step=on_step)
    per_step = {name: loads, **measured, **_solver_counters(records)}
    vol = problem.wdet.sum(axis=1)
    fields = {"displacement": disp, "gauss_stress": gstress, "reference_coordinates": mesh.nodes,
              "connectivity": mesh.hexes, "element_region": mesh.element_region}
    materials = ", ".join(f"{sec.region} {sec.material.name}" for sec in problem.sections)
    attrs = {
        "mesh_name": mesh.name,
        "model": f"hex8 total-Lagrangian FE, 2x2x2 Gauss, {materials}, loading {spec.loading} (outer faces "
                 f"{spec.outer})" + (": cell nodes u = -contraction X, cell elements without material" if rigid
                                     else ": sigma = sigma_passive + T_a I in the cell"),
        "newton_options": asdict(options),
        "n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements, "n_free_dofs": problem.n_free,
    }
    scalars = {"cell_volume_fraction": float(vol[np.asarray(mesh.element_region) == CELL].sum() / vol.sum()),
               "run_time_s": time.perf_counter() - t0}
    return run_dataset(spec, seed, per_step, scalars, fields, attrs)


def run_case(spec: CaseSpec, seed: int, mesh: HexMesh | None = None, options: NewtonOptions | None = None,
             pool=None, checkpoint: str | Path | None = None):
    """Run ``spec`` (with ``mesh`` if the case is meshed) → ``xarray.Dataset`` (see :mod:`netfem.study.output`).

    Network cases need ``pool`` (a ``NetworkPool``, the seed's pool) and may give a
    ``checkpoint`` path (resume, :mod:`netfem.study.checkpoint`).
    """
    check_runnable(spec)
    if spec.newton_rtol is not None:  # the case's own tolerance is part of what it computes: it wins
        options = replace(options or NewtonOptions(), rtol=spec.newton_rtol)
    if spec.calibrated:
        raise ValueError(f"case '{spec.name}' takes the study's calibrated fiber volume fraction "
                         "(fiber_volume_fraction=None): give the spec its φ, spec.with_fiber_scale(read_fiber_scale("
                         "path)) (netfem.study.calibration) or fiber_volume_fraction=..., or call run_to_files with "
                         f"fiber_scale=path (netfem run: --fiber-scale RESULTS/{layout.fiber_scale()})")
    if spec.is_network:
        if mesh is None:
            raise ValueError(f"case '{spec.name}' needs mesh '{spec.mesh}': pass mesh= (a HexMesh: "
                             "netfem.study.run.load_mesh(path) or netfem.mesh.sphere_in_box.build_cell_mesh; "
                             "netfem run: --mesh-file)")
        if pool is None:
            raise ValueError(f"case '{spec.name}' is a network case: it needs the seed's pool: pass pool= (a "
                             "NetworkPool: netfem.network.read_pool(path) or generate_pool; netfem run: --pool)")
        if mesh.name != spec.mesh:
            log.warning("case %s: running on mesh '%s' instead of '%s'", spec.name, mesh.name, spec.mesh)
        from netfem.study.multiscale import run_network

        return run_network(spec, seed, mesh, pool, options=options, checkpoint=checkpoint)
    if mesh is None:
        if needs_mesh(spec):
            raise ValueError(f"case '{spec.name}' needs mesh '{spec.mesh}': pass mesh= (a HexMesh: "
                             "netfem.study.run.load_mesh(path) or netfem.mesh.sphere_in_box.build_cell_mesh; "
                             "netfem run: --mesh-file)")
        return run_constitutive(spec, seed)
    if spec.mesh is not None and mesh.name != spec.mesh:
        log.warning("case %s: running on mesh '%s' instead of '%s'", spec.name, mesh.name, spec.mesh)
    if spec.loading != "uniaxial":
        return run_contraction(spec, seed, mesh, options)
    return run_meshed(spec, seed, mesh, options)


def load_mesh(path: str | Path) -> HexMesh:
    """Read a gmsh mesh with the mesher's reader (``netfem.mesh.io.read_mesh``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file not found: {path}")
    try:
        from netfem.mesh.io import read_mesh
    except ImportError as err:
        raise ValueError(f"cannot read {path}: netfem.mesh.io.read_mesh is not available ({err})") from err
    return read_mesh(path)


def _check_memory(spec: CaseSpec, mesh: HexMesh | None, pool, mem_mb: float | None) -> float:
    """The run's estimated peak memory, MB (ValueError when it does not fit; resources.check_memory)."""
    from netfem.study.resources import check_memory

    if mesh is None:
        return check_memory(spec, 0, 0.0, 0, mem_mb)
    region = np.asarray(mesh.element_region)
    if not spec.is_network:
        return check_memory(spec, 8 * mesh.n_elements, 0.0, mesh.n_elements, mem_mb)
    n_network = mesh.n_elements - (int(np.sum(region == CELL)) if spec.cell == "rigid" else 0)
    fibers = float(np.mean([net.n_fibers for net in pool])) if pool is not None and len(pool) else 0.0
    return check_memory(spec, 8 * n_network, fibers, mesh.n_elements, mem_mb)


def run_to_files(spec: CaseSpec, seed: int, out: str | Path, mesh: HexMesh | None = None,
                 mesh_file: str | Path | None = None, paraview: bool = True,
                 options: NewtonOptions | None = None, pool=None, pool_file: str | Path | None = None,
                 resume: bool = True, fiber_scale: str | Path | None = None,
                 mem_mb: float | None = None) -> list[Path]:
    """Run a case and write ``out`` (.nc) plus, for meshed runs, ``out`` with suffix .xdmf.

    Network cases read their pool from ``pool_file`` (or take ``pool``) and keep a
    checkpoint ``{out}.checkpoint.npz`` while they run: a killed run given the same
    arguments resumes from its last converged step (``resume=False``: start over).
    The checkpoint is removed once the output is written.

    ``mem_mb``: the job's memory (Snakemake's request); a run whose estimated peak memory exceeds it, or
    the machine's, is refused before it starts (``netfem.study.resources.check_memory``).

    ``fiber_scale``: the calibration file (``netfem calibrate``) that gives φ to a calibrated spec
    (``spec.fiber_volume_fraction`` None); the run file records φ in its spec and the file's record.
    """
    check_runnable(spec)
    calibration = None
    if spec.calibrated:
        if fiber_scale is None:
            raise ValueError(f"case '{spec.name}' takes the study's calibrated fiber volume fraction: pass "
                             "fiber_scale= (the calibration file of netfem calibrate, the calibrate rule's "
                             f"RESULTS/{layout.fiber_scale()}; netfem run: --fiber-scale)")
        from netfem.study.calibration import read_fiber_scale

        calibration = read_fiber_scale(fiber_scale)
        spec = spec.with_fiber_scale(calibration)
        log.info("case %s: calibrated fiber volume fraction %.6g (%s)", spec.name, spec.fiber_volume_fraction,
                 fiber_scale)
    if mesh is None and needs_mesh(spec):
        if mesh_file is None:
            raise ValueError(f"case '{spec.name}' needs mesh '{spec.mesh}': pass mesh= (a HexMesh) or "
                             "mesh_file= (a gmsh .msh; netfem run: --mesh-file)")
        mesh = load_mesh(mesh_file)
    checkpoint = None
    if spec.is_network:
        if pool is None:
            if pool_file is None:
                raise ValueError(f"case '{spec.name}' is a network case: it needs the seed's network pool: pass "
                                 "pool= (a NetworkPool) or pool_file= (a pool .nc of netfem pool; netfem run: --pool)")
            from netfem.network.pool import read_pool

            pool = read_pool(pool_file)
        from netfem.study.checkpoint import checkpoint_path, remove_checkpoint

        checkpoint = checkpoint_path(out)
        if not resume:
            remove_checkpoint(checkpoint)
    _check_memory(spec, mesh, pool, mem_mb)
    ds = run_case(spec, seed, mesh=mesh, options=options, pool=pool, checkpoint=checkpoint)
    if mesh_file is not None:
        ds.attrs["mesh_file"] = str(mesh_file)
    if pool_file is not None:
        ds.attrs["pool_file"] = str(pool_file)
    if calibration is not None:
        ds.attrs["fiber_scale_file"] = str(fiber_scale)
        ds.attrs["fiber_scale_calibration"] = json.dumps(calibration, sort_keys=True)
    from netfem.provenance import canonical_json
    from netfem.study.lineage import INPUTS_ATTR, file_sha256, mesh_sha256

    # the mesh as used (read from its file, or given), the pool and calibration files as read
    record = {role: file_sha256(path) for role, path in
              (("pool", pool_file), ("fiber_scale", fiber_scale if calibration is not None else None)) if path}
    if mesh is not None:
        record["mesh"] = mesh_sha256(mesh)
    ds.attrs[INPUTS_ATTR] = canonical_json(record)
    written = write_run(ds, out, paraview=paraview)
    if checkpoint is not None:
        remove_checkpoint(checkpoint)
    return written
