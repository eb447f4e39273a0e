"""The network cases of the paper (§2.2): FE² runs of a mesh whose elements hold fiber-network RVEs.

``run_network(spec, seed, mesh, pool)`` builds the model of a network case
and follows the loading path of Fig. 1b (20 steps of 0.5 % on the x1 face):

``cell: none`` (rigid_network_00)
    every element is ECM (on the 5 % mesh, as in the paper §2.2.1);
``cell: rigid`` (rigid_network_05/10/15)
    all nodes of the cell elements fixed, cell elements without material;
``cell: network`` (cell_*)
    cell elements hold networks too, with their own fiber constant A_cell
    (§2.2.2 a-c); ``cell_pressure`` "incompressible" adds the cytoplasmic
    pressure p of Eq. (10) as a Lagrange multiplier keeping the *total* cell
    volume, "bulk" a finite cell bulk modulus (p = -K_c (V/V0 - 1)), both via
    ``netfem.fem.constraints.CellPressure`` in one saddle-point Newton system.

Network assignment (paper §2.2.1): element e uses network ``assign_networks(
n_elements, pool_size, seed)[e]`` of the run's pool at all 8 Gauss points,
drawn with replacement by ``numpy.random.default_rng(SeedSequence([seed,
ASSIGNMENT_KEY]))``. The key is a constant, *independent of the case*: with
the same seed (the same pool, ``results/networks/pool-{seed}.nc``, which
every case of that seed already shares) and the same mesh, every case puts
the same network in the same element. A seed is then one microstructure
sample tested under every model (common random numbers): differences between
cases on one mesh (compressible vs incompressible cell, the three stiffness
ratios, rigid_network_00 vs _05 on the 5 % mesh) come from the physics, not
from a reshuffle of the networks. Different seeds remain independent samples
(different pools, different assignments).

Solver (docs/science.md, "FE² coupling" and "Newton and the loading path"): every RVE warm-starts from its state
at the previous macroscopic iterate (``NetworkMaterial``); full Newton steps
on the macroscopic problem with the RVEs' consistent tangents; each step
starts from a secant prediction (``netfem.fem.solver.solve_path``); load
cut-back on any failure, including a converged state with an RVE at a saddle
point. The undeformed state (step 0) is not solved: at F = I every RVE is
stress free (its reference state is its equilibrium), the materials are only
evaluated there once to store their tangents (the RVE predictor's ∂x/∂F).

Option ``eq5_correction``: the right-hand side of Eq. (5) as a lagged dead body
force (``netfem.fem.eq5``; off in the paper's cases).

Resume: after every converged step a checkpoint (``netfem.study.checkpoint``)
is written; a run given a ``checkpoint`` path restarts from a matching one. One
that cannot be used (unreadable, another run's, arrays that do not fit) is set
aside or removed with a warning naming it, and the run starts over.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numba
import numpy as np

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.composite import CompositeProbe, cell_axis_nodes, cell_dimension_ratios, moduli
from netfem.fem.eq5 import Eq5BodyForce
from netfem.fem.materials import Section
from netfem.fem.materials.network import COUNTERS, NetworkMaterial
from netfem.fem.solver import NewtonOptions, PathState, solve_path
from netfem.mesh.model import CELL, MATRIX, HexMesh
from netfem.network.pool import NetworkPool
from netfem.rve import RVEParams, prepare_networks, rve_edge_nm
from netfem.rve.deformed import DeformedNetworks, fiber_stretches
from netfem.rve.prepare import PreparedNetworks
from netfem.provenance import source_revision
from netfem.study import checkpoint as ckpt
from netfem.study.cases import CaseSpec
from netfem.study.run import case_loading

log = logging.getLogger("netfem.run")

#: Second entropy word of the element → network assignment (case independent; module docstring).
ASSIGNMENT_KEY = 0x6E6574  # "net"
#: Strains at which the representative cell RVE is stored (paper Fig. 6a).
SNAPSHOT_STRAINS = (0.01, 0.05, 0.10)
#: the representative RVE of a contracting cell at these fractions of its final load (contraction or T_a)
SNAPSHOT_LOAD_FRACTIONS = (0.1, 0.5, 1.0)


def assign_networks(n_elements: int, pool_size: int, seed: int) -> np.ndarray:
    """(n_elements,) int64: the pool network of each element, with replacement (module docstring)."""
    if not (isinstance(n_elements, (int, np.integer)) and n_elements >= 0):
        raise ValueError(f"n_elements must be a non-negative integer, got {n_elements!r}")
    if not (isinstance(pool_size, (int, np.integer)) and pool_size >= 1):
        raise ValueError(f"pool_size must be a positive integer, got {pool_size!r}")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), ASSIGNMENT_KEY]))
    return rng.integers(0, int(pool_size), size=int(n_elements)).astype(np.int64)


# The RVE parameters a case sets (its physics); every other RVEParams field is a solver setting.
_RVE_PHYSICS = ("A_nN", "B", "fiber_radius_nm", "fiber_volume_fraction", "bending_scale")

#: The solver settings the study used before the present defaults of ``NewtonOptions`` and ``RVEParams``
#: (fields → values), so that a benchmark or a test can run both on the same case
#: (``benchmarks/multiscale_run.py --variants default,previous``).
PREVIOUS_SOLVER_DEFAULTS = {"newton": {"displacement_test": "applied"},
                            "rve": {"max_factorizations": 1000}}


def rve_params(spec: CaseSpec, A_nN: float, rve_solver: dict | None = None) -> RVEParams:
    """RVE parameters of a section with fiber constant ``A_nN`` (the rest from the spec).

    ``rve_solver``: RVEParams solver fields to set instead of their defaults (e.g. ``{"rtol": 1e-10}``);
    the physics (A, B, fiber radius and volume fraction, bending scale) comes from the case only.
    """
    if spec.fiber_volume_fraction is None:
        raise ValueError(f"case '{spec.name}': the fiber volume fraction is the study's calibrated one; resolve it "
                         "first (CaseSpec.with_fiber_scale, or netfem run --fiber-scale)")
    rve_solver = dict(rve_solver or {})
    fields = {f.name for f in dataclasses.fields(RVEParams)} - set(_RVE_PHYSICS)
    for key in rve_solver:
        if key not in fields:
            raise ValueError(f"rve_solver: unknown RVE solver setting {key!r} (one of: {', '.join(sorted(fields))}; "
                             f"{', '.join(_RVE_PHYSICS)} come from the case)")
    return RVEParams(A_nN=float(A_nN), B=spec.B, fiber_radius_nm=spec.fiber_radius_nm,
                     fiber_volume_fraction=spec.fiber_volume_fraction, bending_scale=spec.bending_scale, **rve_solver)


@dataclass
class NetworkModel:
    """A network case set up on a mesh: the problem and what the outputs need."""

    spec: CaseSpec
    mesh: HexMesh
    problem: MechanicalProblem
    materials: list            # NetworkMaterial of each section, in section order
    element_networks: np.ndarray
    pressure: object = None    # CellPressure of a network cell (also for mode "none": outputs), else None
    first_guess_unit: np.ndarray = field(default=None)  # (n_unknowns,) uniaxial-strain guess per unit load

    @property
    def network_cell(self) -> bool:
        return self.spec.cell == "network"


def build_network_model(spec: CaseSpec, mesh: HexMesh, prepared: PreparedNetworks, seed: int,
                        threads: int | None = None, element_networks=None, pool: NetworkPool | None = None,
                        rve_solver: dict | None = None) -> NetworkModel:
    """Sections, boundary conditions and cell pressure of a network case (module docstring).

    ``rve_solver``: RVE solver settings instead of the defaults (:func:`rve_params`).

    ``element_networks`` (n_elements,) overrides the seeded assignment (tests: one network everywhere).
    ``pool`` (the networks of ``prepared``) is needed for ``spec.eq5_correction``
    (:mod:`netfem.fem.eq5`: a dead body force from the RVEs' boundary crossings).
    """
    if spec.matrix != "network":
        raise ValueError(f"case '{spec.name}': build_network_model needs a network matrix, got '{spec.matrix}'")
    threads = spec.threads if threads is None else int(threads)
    threads = max(1, min(threads, numba.config.NUMBA_NUM_THREADS))
    region = np.asarray(mesh.element_region)
    if element_networks is None:
        nets = assign_networks(mesh.n_elements, prepared.n_networks, seed)
    else:
        nets = np.asarray(element_networks, dtype=np.int64)
        if nets.shape != (mesh.n_elements,):
            raise ValueError(f"element_networks must have shape ({mesh.n_elements},), got {nets.shape}")
    constraints = []
    pressure = None
    if spec.cell == "none":
        groups = [("matrix", np.arange(mesh.n_elements), spec.A_matrix_nN)]
    elif spec.cell == "rigid":
        if not np.any(region == CELL):
            raise ValueError(f"case '{spec.name}': mesh '{mesh.name}' has no cell elements for a rigid cell")
        groups = [("matrix", np.nonzero(region == MATRIX)[0], spec.A_matrix_nN)]
    elif spec.cell == "network":
        if not np.any(region == CELL):
            raise ValueError(f"case '{spec.name}': mesh '{mesh.name}' has no cell elements")
        groups = [("matrix", np.nonzero(region == MATRIX)[0], spec.A_matrix_nN),
                  ("cell", np.nonzero(region == CELL)[0], spec.A_cell_nN)]
        from netfem.fem.constraints import CellPressure

        mode = spec.cell_pressure
        pressure = CellPressure(mesh, mode=mode, K_cell_kPa=spec.K_cell_kPa if mode == "bulk" else None)
        if mode != "none":
            constraints.append(pressure)
    else:
        raise ValueError(f"case '{spec.name}': unknown cell model '{spec.cell}'")
    materials, sections = [], []
    for name, elements, A in groups:
        mat = NetworkMaterial(prepared, nets[elements], rve_params(spec, A, rve_solver), threads=threads,
                              elements=elements, name=f"{name} network (A = {A:g} nN)")
        materials.append(mat)
        sections.append(Section(mat, elements, region=name))
    if spec.eq5_correction:
        if pool is None:
            raise ValueError(f"case '{spec.name}': eq5_correction needs the pool (face labels)")
        constraints.append(Eq5BodyForce(materials, pool, macro_length_um=spec.eq5_macro_length_um))
    loading = case_loading(spec)  # a rigid cell (no section on its elements): all its nodes fixed
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, sections, loading.prescribed(mesh),
                                constraints=constraints + loading.constraints(mesh, small_strain=False),
                                label=spec.name)
    unit = np.zeros(problem.n_unknowns)
    unit[:problem.n_free] = first_guess_field(spec, mesh).ravel()[problem.free_dofs]
    return NetworkModel(spec, mesh, problem, materials, nets, pressure, unit)


def first_guess_field(spec: CaseSpec, mesh: HexMesh) -> np.ndarray:
    """(n_nodes, 3) displacement per unit load that starts the first step's Newton iterations (before the secant
    predictor has two states), so that the RVEs start near their deformation instead of at F = I.

    Uniaxial: u = (X1 − X1_min) e1, uniaxial strain. A rigid contracting cell: the linear-elastic field of a
    sphere contracting in an infinite solid, u = −X inside the cell and u = −(a/r)³ X outside (u_r = −a³/r²,
    whatever the moduli). An active cell: zero (its contraction is what the run finds)."""
    u = np.zeros((mesh.n_nodes, 3))
    if spec.loading == "uniaxial":
        u[:, 0] = mesh.nodes[:, 0] - mesh.nodes[:, 0].min()
    elif spec.loading == "cell_contraction":
        surface = np.unique(np.asarray(mesh.cell_surface_quads))
        a = float(np.linalg.norm(mesh.nodes[surface], axis=1).mean())
        r = np.linalg.norm(mesh.nodes, axis=1)
        scale = np.where(r <= a, 1.0, (a / np.maximum(r, a)) ** 3)
        u = -mesh.nodes * scale[:, None]
    return u


# ----------------------------------------------------------------------------- recording
class NetworkRecorder:
    """Per-step output arrays of a network run (every array has the step as its first axis).

    ``arrays`` is exactly what a checkpoint stores and the dataset is built from.
    """

    def __init__(self, model: NetworkModel, pool: NetworkPool, n_steps: int):
        self.model = model
        mesh, problem = model.mesh, model.problem
        n = n_steps + 1
        self.n = n
        self.probe = CompositeProbe(mesh, small_strain=False)
        self.deformed = [DeformedNetworks(m, pool) for m in model.materials]
        self.axis_nodes = cell_axis_nodes(mesh)
        nq = np.asarray(mesh.cell_surface_quads).shape[0] if model.network_cell else 0
        a = {
            "displacement": np.full((n, mesh.n_nodes, 3), np.nan),
            "gauss_stress": np.full((n, mesh.n_elements, 8, 3, 3), np.nan),
            "element_omega": np.full((n, mesh.n_elements, 3, 3), np.nan),
            "newton_iterations": np.zeros(n, np.int64), "newton_iterations_total": np.zeros(n, np.int64),
            "cutbacks": np.zeros(n, np.int64), "n_substeps": np.zeros(n, np.int64),
            "step_time_s": np.zeros(n),
            "newton_residuals": np.full((n, 64), np.nan),
            "cell_pressure": np.full(n, np.nan), "cell_volume_ratio": np.full(n, np.nan),
            "cell_dimension_ratio_1": np.full(n, np.nan), "cell_dimension_ratio_3": np.full(n, np.nan),
            "cell_traction_network": np.full((n, nq), np.nan), "cell_traction_pressure": np.full((n, nq), np.nan),
        }
        for c in COUNTERS:
            a[f"rve_{c}" if not c.startswith("rve_") else c] = np.zeros(n)
        self.uniaxial = model.spec.loading == "uniaxial"
        if self.uniaxial:
            for key in ("reaction_force_1", "x1_face_area", "composite_stress_11", "engineering_strain",
                        "lateral_strain_22", "lateral_strain_33", "poisson_ratio_12", "poisson_ratio_13",
                        "composite_poisson_ratio"):
                a[key] = np.full(n, np.nan)
        else:   # a contracting cell (netfem.study.run.cell_measures)
            for key in ("cell_radial_contraction",) + (("cell_traction_kPa",) if model.spec.cell == "rigid" else ()):
                a[key] = np.full(n, np.nan)
        # representative RVE (paper Fig. 6a): Gauss point 0 of the network element nearest the cell centre
        # (the origin), among the cell elements of a network cell, else among all network elements
        s_i = len(model.materials) - 1 if model.network_cell else 0
        mat = model.materials[s_i]
        centroid = mesh.nodes[mesh.hexes[mat.elements]].mean(axis=1)
        k = int(np.argmin(np.linalg.norm(centroid, axis=1)))
        self.rep = (s_i, 8 * k)
        net = pool[int(mat.point_networks[8 * k])]
        self.rep_element = int(mat.elements[k])
        self.rep_network = int(mat.point_networks[8 * k])
        self.rep_fibers = net.fiber_nodes
        self.rep_length0 = net.fiber_length0
        if self.uniaxial:
            strains = (model.spec.stretches() - 1.0)
            snap = sorted({int(1 + np.argmin(np.abs(strains[1:] - s))) for s in SNAPSHOT_STRAINS}) if n > 1 else []
        else:   # a contracting cell: at a tenth, half and all of its load
            loads = case_loading(model.spec).loads()
            snap = sorted({int(1 + np.argmin(np.abs(loads[1:] - f * loads[-1]))) for f in SNAPSHOT_LOAD_FRACTIONS}
                          ) if n > 1 else []
        self.snapshot_steps = np.array(snap, dtype=np.int64)
        a["rve_node_position"] = np.full((len(snap), net.n_nodes, 3), np.nan)
        a["rve_fiber_stretch"] = np.full((len(snap), net.n_fibers), np.nan)
        self.arrays = a

    def record(self, k: int, x: np.ndarray, load: float, rec=None, counters: dict | None = None) -> None:
        """Store step k; the problem holds the converged state at unknowns ``x``."""
        a, problem, mesh, model = self.arrays, self.model.problem, self.model.mesh, self.model
        u = problem.displacement(x, load)
        a["displacement"][k] = u
        a["gauss_stress"][k] = problem.gauss_cauchy()
        if self.uniaxial:
            m = self.probe.measure(u, problem.last_f_int, 1.0 + load)  # FaceStretch: load = λ1 - 1
            for key, val in m.items():
                a[key][k] = val
        else:
            from netfem.study.run import cell_measures

            for key, val in cell_measures(mesh, u, problem.last_f_int, model.spec.cell == "rigid").items():
                a[key][k] = val
        for mat, dn in zip(model.materials, self.deformed):
            a["element_omega"][k, mat.elements] = dn.element_omega(mat.accepted)
        if rec is not None:
            a["newton_iterations"][k] = rec.iterations
            a["newton_iterations_total"][k] = rec.iterations_total
            a["cutbacks"][k] = rec.cutbacks
            a["n_substeps"][k] = len(rec.substep_loads)
            a["step_time_s"][k] = rec.time_s
            res = rec.residuals[-1][:a["newton_residuals"].shape[1]]
            a["newton_residuals"][k, :len(res)] = res
        else:
            a["n_substeps"][k] = 1
        for name, val in (counters or {}).items():
            a[f"rve_{name}" if not name.startswith("rve_") else name][k] = val
        if model.network_cell:
            pc = model.pressure
            p = pc.pressure(pc.unknowns(problem, x)) if pc.n_unknowns else 0.0
            if model.spec.loading == "active_cell":
                p = -load        # Eq. (10) with its pressure prescribed: p = -T_a
            a["cell_pressure"][k] = p
            a["cell_volume_ratio"][k] = pc.volume_ratio(u)
            # n·σ·n with σ the cell element's mean network Cauchy stress and n its current outward normal
            normals = pc.surface_normals(u)
            owner = np.asarray(mesh.cell_surface_element)
            sig = a["gauss_stress"][k, owner].mean(axis=1)
            a["cell_traction_network"][k] = np.einsum("qi,qij,qj->q", normals, sig, normals)
            a["cell_traction_pressure"][k] = -p
        if self.uniaxial and self.axis_nodes != (-1, -1) and model.spec.cell != "none":
            r1, r3 = cell_dimension_ratios(mesh, u, self.axis_nodes, m["engineering_strain"],
                                           m["lateral_strain_33"])
            a["cell_dimension_ratio_1"][k], a["cell_dimension_ratio_3"][k] = r1, r3
        hit = np.flatnonzero(self.snapshot_steps == k)
        if hit.size:
            s_i, p = self.rep
            xyz = model.materials[s_i].node_positions(p)
            a["rve_node_position"][hit[0]] = xyz
            a["rve_fiber_stretch"][hit[0]] = fiber_stretches(xyz, self.rep_fibers, self.rep_length0)


# ----------------------------------------------------------------------------- the run
def _meta(spec: CaseSpec, seed: int, mesh: HexMesh, pool: NetworkPool, options: NewtonOptions,
          model: NetworkModel) -> dict:
    # threads do not change a single number (each RVE is solved by one thread, start to end), so a
    # run may resume with another thread count
    return {
        "spec": dataclasses.replace(spec, threads=1).to_json(), "seed": int(seed),
        "mesh": ckpt.fingerprint(mesh.nodes, mesh.hexes, mesh.element_region),
        "pool": ckpt.fingerprint(pool.node_xyz, pool.fiber_nodes, pool.boundary_face, pool.node_offset,
                                 pool.fiber_offset),
        "newton_options": json.dumps(options.__dict__, sort_keys=True),
        "rve_params": json.dumps([m.params.record() for m in model.materials], sort_keys=True),
        # other code may take other RVE equilibrium branches: never continue another revision's path
        "source_revision": source_revision(),
    }


def _state_arrays(model: NetworkModel) -> dict:
    out = {}
    for i, mat in enumerate(model.materials):
        st = mat.accepted
        out.update({f"state{i}_x": st.x, f"state{i}_F": st.F, f"state{i}_sens": st.sens,
                    f"state{i}_has_sens": st.has_sens})
    return out


def _restore(model: NetworkModel, recorder: NetworkRecorder, arrays: dict) -> PathState:
    """Copy a checkpoint's ``arrays`` into the materials and the recorder → the path state to continue from.

    Every array is checked (present, shape, dtype; the step and its load on the run's path)
    before any is copied, so a ValueError leaves the model untouched: the run can start over.
    """
    def get(name):
        if name not in arrays:
            raise ValueError(f"checkpoint: no array {name}")
        return arrays[name]

    copies = []
    for i, mat in enumerate(model.materials):
        st = mat.accepted
        for name in ("x", "F", "sens", "has_sens"):
            src, dst = get(f"state{i}_{name}"), getattr(st, name)
            if src.shape != dst.shape or src.dtype != dst.dtype:
                raise ValueError(f"checkpoint: state{i}_{name} has shape {src.shape} ({src.dtype}), expected "
                                 f"{dst.shape} ({dst.dtype})")
            copies.append((dst, src))
    for name, dst in recorder.arrays.items():
        src = get(f"rec_{name}")
        if src.shape != dst.shape or src.dtype != dst.dtype:
            raise ValueError(f"checkpoint: record {name} has shape {src.shape} ({src.dtype}), expected "
                             f"{dst.shape} ({dst.dtype})")
        copies.append((dst, src))
    n_unknowns = model.problem.n_unknowns
    step, load, x = int(get("path_step")), float(get("path_load")), get("path_x")
    loads = case_loading(model.spec).loads()
    if not 0 <= step < loads.size or load != float(loads[step]):
        raise ValueError(f"checkpoint: step {step} at load {load!r} is not on this run's path")
    has_prev = bool(get("path_has_prev"))
    x_prev = get("path_x_prev")
    load_prev = float(get("path_load_prev"))
    if x.shape != (n_unknowns,) or (has_prev and x_prev.shape != (n_unknowns,)):
        raise ValueError(f"checkpoint: path unknowns of shape {x.shape} / {x_prev.shape}, expected ({n_unknowns},)")
    for dst, src in copies:
        np.copyto(dst, src)
    for mat in model.materials:
        mat.trial.copy_from(mat.accepted)
    return PathState(step=step, load=load, x=x.copy(), x_prev=x_prev.copy() if has_prev else None,
                     load_prev=load_prev if has_prev else None)


def run_network(spec: CaseSpec, seed: int, mesh: HexMesh, pool: NetworkPool,
                options: NewtonOptions | None = None, checkpoint: str | Path | None = None,
                after_step: Callable[[int], None] | None = None, predictor: bool = True,
                prepared: PreparedNetworks | None = None, rve_solver: dict | None = None):
    """Run network case ``spec`` with pool ``pool`` (seed ``seed``) on ``mesh`` → ``xarray.Dataset``.

    ``checkpoint``: path of the checkpoint (``netfem.study.checkpoint``); restart
    from it if it matches this run, rewrite it after every converged step
    (removing it is the caller's job, after the output is written).
    ``after_step(k)``: called after step k is recorded and checkpointed (tests).
    ``predictor``: the secant predictor of :func:`netfem.fem.solver.solve_path`.
    ``rve_solver``: RVE solver settings instead of the defaults (:func:`rve_params`; the run file's
    ``rve_params`` attribute records what was used).
    """

    t0 = time.perf_counter()
    options = options or NewtonOptions()
    if not isinstance(pool, NetworkPool):
        raise ValueError(f"pool must be a NetworkPool, got {type(pool).__name__}")
    prepared = prepared if prepared is not None else prepare_networks(pool, bending=spec.bending_scale > 0)
    if prepared.n_networks != len(pool):
        raise ValueError("prepared networks and pool differ in size")
    if spec.bending_scale > 0 and not prepared.bending:
        raise ValueError(f"case '{spec.name}': bending_scale = {spec.bending_scale:g} needs networks prepared "
                         "with bending (prepare_networks(pool, bending=True))")
    model = build_network_model(spec, mesh, prepared, seed, pool=pool, rve_solver=rve_solver)
    threads_before = numba.get_num_threads()
    numba.set_num_threads(model.materials[0].threads)  # also the Ω kernel's threads
    try:
        return _run(spec, seed, mesh, pool, model, options, checkpoint, after_step, predictor, t0)
    finally:
        numba.set_num_threads(threads_before)


def _run(spec, seed, mesh, pool, model, options, checkpoint, after_step, predictor, t0):
    problem = model.problem
    loads = case_loading(spec).loads()  # FaceStretch: u1 = load · L1 on the x1 face, load = λ1 - 1
    recorder = NetworkRecorder(model, pool, spec.n_steps)
    meta = _meta(spec, seed, mesh, pool, options, model)
    state, restored, elapsed_before = _start(spec, seed, mesh, model, recorder, meta, checkpoint, after_step, t0)

    first_step = state.step  # the step this process started from (a resumed run: the checkpoint's)

    def on_step(k, x, rec):  # solve_path advances ``state`` in place
        counters = _take_counters(model)
        recorder.record(k, x, state.load, rec, counters)
        a = recorder.arrays
        if spec.loading == "uniaxial":
            what = (f"stretch {1.0 + loads[k]:.4f}  sigma11 {a['composite_stress_11'][k]:.6g} kPa  "
                    f"nu* {a['composite_poisson_ratio'][k]:.4f}")
        else:
            what = (f"{'contraction' if spec.loading == 'cell_contraction' else 'T_a'} {loads[k]:.4g}  "
                    f"cell radial contraction {a['cell_radial_contraction'][k]:.4g}"
                    + (f"  traction {a['cell_traction_kPa'][k]:.4g} kPa" if "cell_traction_kPa" in a else ""))
        log.info("%s step %2d/%d: %s  Newton %d%s  RVE fact/solve %.2f  "
                 "%.1f s%s", spec.name, k, spec.n_steps, what, rec.iterations,
                 f" (cut-backs {rec.cutbacks})" if rec.cutbacks else "",
                 counters["factorizations"] / max(counters["rve_solves"], 1), rec.time_s,
                 _progress(k, spec.n_steps, time.perf_counter() - t0, k - first_step))
        if checkpoint is not None:
            _write_checkpoint(checkpoint, meta, model, recorder, state, elapsed_before + time.perf_counter() - t0)
        if after_step is not None:
            after_step(k)

    first_guess = (lambda s: s * model.first_guess_unit) if predictor else None
    solve_path(problem, loads, options=options, label=spec.name, on_step=on_step, state=state,
               predictor=predictor, first_guess=first_guess)
    return _dataset(spec, seed, mesh, pool, model, recorder, options, predictor, restored is not None,
                    elapsed_before, t0)


def _start(spec, seed, mesh, model, recorder, meta, checkpoint, after_step, t0):
    """The path's first state: a matching checkpoint restored (its step, the Eq. (5) force of that state),
    else step 0 (the undeformed, stress-free state; module docstring) recorded and checkpointed.
    Returns (PathState, the checkpoint read or None, the restored run's elapsed seconds)."""
    problem = model.problem
    restored = ckpt.read_checkpoint(checkpoint, meta) if checkpoint is not None else None
    elapsed_before = 0.0
    if restored is not None:
        try:  # a checkpoint whose arrays do not fit is set aside, not retried at every attempt
            state = _restore(model, recorder, restored[1])
        except (ValueError, TypeError) as err:
            ckpt.set_aside(checkpoint, str(err))
            restored = None
    if restored is not None:
        meta_r = restored[0]
        for c in problem.constraints:  # the Eq. (5) body force of the restored state
            if hasattr(c, "refresh"):
                c.refresh(problem, state.x, state.load)
        elapsed_before = float(meta_r.get("elapsed_s", 0.0))
        log.info("%s seed %d: resuming from checkpoint %s at step %d", spec.name, seed, checkpoint, state.step)
    else:
        # Step 0: the undeformed, stress-free state (module docstring); evaluate once for the tangents.
        x0 = np.zeros(problem.n_unknowns)
        problem.linearize(x0, 0.0, tangent=True)
        reason = problem.converged_state_error()
        if reason:
            raise ValueError(f"case '{spec.name}': the undeformed state is refused ({reason})")
        problem.accept()
        counters = _take_counters(model)
        recorder.record(0, x0, 0.0, None, counters)
        state = PathState(step=0, load=0.0, x=x0)
        log.info("%s seed %d: %d elements, %d RVEs (%s), %d unknowns, %d thread(s)", spec.name, seed,
                 mesh.n_elements, sum(m.n_points for m in model.materials),
                 " + ".join(f"{m.n_points} {s.region}" for m, s in zip(model.materials, problem.sections)),
                 problem.n_unknowns, model.materials[0].threads)
        if checkpoint is not None:
            _write_checkpoint(checkpoint, meta, model, recorder, state, time.perf_counter() - t0)
        if after_step is not None:
            after_step(0)

    return state, restored, elapsed_before


def _dataset(spec, seed, mesh, pool, model, recorder, options, predictor, resumed, elapsed_before, t0):
    """The run file's dataset from the recorded path (variables, fields, attributes, scalars)."""
    from netfem.study.output import run_dataset

    problem = model.problem
    a = recorder.arrays
    uniaxial = spec.loading == "uniaxial"
    counts = ("newton_iterations", "cutbacks", "n_substeps", "step_time_s")
    if uniaxial:
        stretches = spec.stretches()
        E_t, E_s = moduli(a["engineering_strain"], a["composite_stress_11"])
        per_step = {k: a[k] for k in ("engineering_strain", "composite_stress_11", "reaction_force_1", "x1_face_area",
                                      "lateral_strain_22", "lateral_strain_33", "poisson_ratio_12", "poisson_ratio_13",
                                      "composite_poisson_ratio") + counts}
        per_step["applied_stretch"] = stretches
    else:   # a contracting cell: its load and what the cell does (netfem.study.run.cell_measures)
        loads = case_loading(spec).loads()
        per_step = {k: a[k] for k in ("cell_volume_ratio", "cell_radial_contraction", "cell_traction_kPa") + counts
                    if k in a}
        per_step["applied_contraction" if spec.loading == "cell_contraction" else "applied_active_stress_kPa"] = loads
    vol = problem.wdet.sum(axis=1)
    region = np.asarray(mesh.element_region)
    cell_frac = float(vol[region == CELL].sum() / vol.sum()) if spec.cell != "none" else 0.0
    fields = {"displacement": a["displacement"], "gauss_stress": a["gauss_stress"],
              "reference_coordinates": mesh.nodes, "connectivity": mesh.hexes, "element_region": region}
    extra = {name: a[name] for name in (
        "element_omega", "newton_iterations_total", "newton_residuals", "rve_evaluations", "rve_solves",
        "rve_factorizations", "rve_iterations", "rve_substeps", "rve_loose", "rve_saddle_escapes",
        "rve_shallow_saddles", "rve_rescues", "rve_time_s")}
    extra["element_network"] = model.element_networks
    if spec.cell != "none" and uniaxial:
        extra.update(cell_dimension_ratio_1=a["cell_dimension_ratio_1"],
                     cell_dimension_ratio_3=a["cell_dimension_ratio_3"])
    if model.network_cell:
        if uniaxial:
            extra["cell_volume_ratio"] = a["cell_volume_ratio"]
        extra.update(cell_pressure=a["cell_pressure"],
                     cell_traction_network=a["cell_traction_network"],
                     cell_traction_pressure=a["cell_traction_pressure"],
                     cell_surface_quads=np.asarray(mesh.cell_surface_quads),
                     cell_surface_element=np.asarray(mesh.cell_surface_element))
    extra.update(rve_node_position=a["rve_node_position"], rve_fiber_stretch=a["rve_fiber_stretch"],
                 rve_fiber_nodes=recorder.rep_fibers, rve_snapshot_step=recorder.snapshot_steps)
    if uniaxial:
        extra["rve_snapshot_strain"] = (stretches - 1.0)[recorder.snapshot_steps]
    A_by = {s.region: m.params.A_nN for s, m in zip(problem.sections, model.materials)}
    attrs = {
        "mesh_name": mesh.name,
        "model": (f"FE2: hex8 total-Lagrangian FE, 2x2x2 Gauss, a fiber-network RVE (Eq. 1) at every Gauss point "
                  f"of the network elements (A: {A_by} nN, B = {spec.B}); cell {spec.cell}"
                  + (" (all cell nodes fixed, cell elements without material)" if spec.cell == "rigid" else "")
                  + (f", cell pressure {spec.cell_pressure}" if model.network_cell and uniaxial else "")
                  + ("" if uniaxial else f"; loading {spec.loading}, outer faces {spec.outer}")),
        "newton_options": options.__dict__,
        "n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements, "n_free_dofs": problem.n_free,
        "n_rves": int(sum(m.n_points for m in model.materials)),
        "pool_size": len(pool), "pool_seed_attr": str(pool.attrs.get("seed", "")),
        "network_assignment": f"numpy.random.default_rng(SeedSequence([seed, {ASSIGNMENT_KEY:#x}])).integers("
                              f"0, pool_size, n_elements); element e uses pool network element_network[e] "
                              "at its 8 Gauss points",
        "predictor": "secant (from the last two accepted states)" if predictor else "none",
        "rve_params": {s.region: m.params.record() for s, m in zip(problem.sections, model.materials)},
        "threads": model.materials[0].threads,
        "representative_rve": json.dumps({"element": recorder.rep_element, "gauss_point": 0,
                                          "network": recorder.rep_network,
                                          "region": problem.sections[recorder.rep[0]].region}),
        "gauss_stress_note": ("network (Eq. 1) Cauchy stress at every Gauss point; in the cell elements of a "
                              "pressurised cell the total stress is gauss_stress - cell_pressure I (Eq. 10)"),
        "cell_dimension_definition": "r1 = (X1_a + u1_a)/X1_a / (1 + strain_11), r3 = (X3_c + u3_c)/X3_c / "
                                     "(1 + lateral_strain_33); a, c the cell-surface nodes on the x1, x3 axes",
        "resumed": resumed,
        "eq5_correction": (f"staggered body force from the RVE boundary crossings, macroscopic "
                           f"unit length {spec.eq5_macro_length_um:g} um" if spec.eq5_correction else "off"),
    }
    # the physical RVE edge L = sqrt(l_tot pi r_f^2 / phi) of the seed's networks (mean over the pool)
    edge_um = rve_edge_nm(model.materials[0].prepared.total_length, spec.fiber_radius_nm,
                          spec.fiber_volume_fraction) / 1e3
    scalars = {"cell_volume_fraction": cell_frac, "rve_edge_mean_um": float(np.mean(edge_um)),
               "run_time_s": elapsed_before + time.perf_counter() - t0}
    if uniaxial:
        scalars = {"E_tangent_kPa": E_t, "E_secant_kPa": E_s, **scalars}
        attrs["composite_stress_definition"] = "x1-face reaction force / current x1-face area (Cauchy)"
    return run_dataset(spec, seed, per_step, scalars, fields, attrs, extra=extra,
                       function="netfem.study.multiscale.run_network")




def _progress(step: int, n_steps: int, elapsed_s: float, steps_done: int) -> str:
    """"  [elapsed 3.2 min, ~12 min left]": the time left at the mean step time of this process so far
    (network steps grow costlier with strain, so it is a lower estimate early on)."""
    if steps_done < 1 or step >= n_steps:
        return f"  [elapsed {elapsed_s / 60:.1f} min]"
    left = (n_steps - step) * elapsed_s / steps_done
    return f"  [elapsed {elapsed_s / 60:.1f} min, ~{left / 60:.0f} min left]"


def _take_counters(model: NetworkModel) -> dict:
    total: dict = {}
    for mat in model.materials:
        for k, v in mat.take_counters().items():
            total[k] = total.get(k, 0) + v
    return total


def _write_checkpoint(path, meta, model, recorder, state: PathState, elapsed: float) -> None:
    arrays = {f"rec_{k}": v for k, v in recorder.arrays.items()}
    arrays.update(_state_arrays(model))
    has_prev = state.x_prev is not None
    arrays.update(path_step=np.int64(state.step), path_load=np.float64(state.load), path_x=state.x,
                  path_has_prev=np.bool_(has_prev),
                  path_x_prev=state.x_prev if has_prev else np.zeros(0),
                  path_load_prev=np.float64(state.load_prev if has_prev else np.nan))
    ckpt.write_checkpoint(path, {**meta, "step": int(state.step), "elapsed_s": float(elapsed)}, arrays)
