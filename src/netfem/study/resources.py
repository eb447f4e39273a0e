"""What a run costs: the resource requests (``threads``, ``mem_mb``, ``runtime``) of the workflow's rules,
and the ``priority`` that starts the longest runs first.

A multiscale run's cost grows with the RVEs it equilibrates (8 Gauss points ×
network elements), the fibers per RVE and the load steps, so the requests are derived
from the case, not constants. The formulas live here, not in the Snakefile,
so that ``benchmarks/rule_resources.py`` can set them beside what the rules'
``benchmark:`` files measured, and tests can check them.

Calibration (the coefficients below; ``benchmarks/multiscale_run.py`` and
``benchmarks/rule_resources.py`` measure them):

* memory: ~400 MB of interpreter, Numba and solver, plus per RVE two states
  (accepted, trial) of interior positions and ∂x/∂F and workspaces, ~140 kB at
  350 fibers (the largest run measured; most need ~80-85 kB);
  continuum runs ~20 kB per Gauss point;
* time: CPU per RVE and load step at 350 fibers (``CPU_PER_RVE_STEP_S``),
  linear in fibers, divided by the run's threads, times ``RUNTIME_HEADROOM``
  for a scheduler's limit (a slow network, a busy node).

Measured basis (2-core machine, Snakemake benchmark files; benchmarks/rule_resources.py reads them):
paper-size coarse runs (592 elements, pools of ~340 fibers, 20 steps)
``cell_equal_incompressible`` seed 1: 383 s CPU = 4.0 ms per RVE-step, 791 MB
peak (request 862 MB); ``rigid_network_10`` seed 1: 422 s = 5.5 ms, 685 MB
(request 775 MB); ``benchmarks/multiscale_run.py`` on a shared machine
(cell_equal_compressible): 6.7 ms, 733 MiB. Reduced study (56 elements, ~190
fibers, 4 steps, process start-up included): 6.2 ms per RVE-step at 350
fibers (4.4–10.1), 340–355 MB peak (requests 416–425 MB). Time grows with fibers per
network as fibers^1.49 (``FIBER_TIME_EXPONENT``; ``benchmarks/scaling.py``: 132 → 340 fibers,
the LDLᵀ factor of a 3-D network fills as fibers^1.48), memory linearly (the states). With 100 kB per RVE
``cell_stiffer_cell_incompressible`` seed 1 (4736 RVEs, deep-saddle escapes) peaked at 1014 MB
against a request of 862 MB (``/usr/bin/time -v``): 130 kB per RVE, hence 140.
"""

from __future__ import annotations

from netfem.mesh.sphere_in_box import expected_element_counts
from netfem.study.cases import case_spec, mesh_spec

#: Fibers per network at the default seed density of 21 per unit volume (netfem.network).
FIBERS_AT_DENSITY_21 = 350.0
#: Fixed memory of a run process (interpreter, Numba, gmsh/meshio, solver), MB.
BASE_MEM_MB = 400.0
#: Memory per RVE at 350 fibers (two states of positions and ∂x/∂F, workspaces), kB.
RVE_MEM_KB = 140.0
#: Exponent of the CPU time in fibers per network (the LDLᵀ fill of a 3-D network), measured by
#: benchmarks/scaling.py: CPU per step of rigid_network_10 on mesh (3, 1, 4) at 132-340 fibers, BLAS pinned.
FIBER_TIME_EXPONENT = 1.49
#: Memory per continuum Gauss point, kB.
CONTINUUM_GP_MEM_KB = 20.0
#: CPU time per RVE and load step at 350 fibers, s (macroscopic Newton iterations included).
CPU_PER_RVE_STEP_S = 6e-3
#: Factor between the expected time and the requested ``runtime``.
RUNTIME_HEADROOM = 3.0


def mesh_elements(config: dict, name: str) -> int:
    """Element count of mesh ``name`` from its block divisions (netfem.mesh.sphere_in_box: cell n³+3n²m, matrix 3n²k)."""
    m = mesh_spec(config, name)
    return sum(expected_element_counts(m.n, m.m, m.k))


#: Cost of a step with the staggered Eq. (5) body force over one without (measured: reduced cell10
#: mesh, rigid_network_10, l = 5 um: 6.1 s vs 2.0 s CPU, 5-9 passes per step; rounded up).
EQ5_STEP_FACTOR = 4


def run_cost(config: dict, case: str) -> tuple[int, float, int]:
    """(Gauss points, fibers per RVE, load steps) of ``case``: what its cost scales with.

    Gauss points are those that hold an RVE for a network case (8 × elements that are not a
    rigid cell), all of them for a continuum case; fibers is 0 for a continuum case. With the
    staggered Eq. (5) correction the steps count ``EQ5_STEP_FACTOR`` times (its passes).
    """
    spec = case_spec(config, case)
    if spec.mesh is None:
        return 0, 0.0, spec.n_steps
    n_elem = mesh_elements(config, spec.mesh)
    if not spec.is_network:
        return 8 * n_elem, 0.0, spec.n_steps
    m = mesh_spec(config, spec.mesh)
    n_cell, _ = expected_element_counts(m.n, m.m, m.k)
    n_rve = 8 * (n_elem - (n_cell if spec.cell == "rigid" else 0))
    fibers = FIBERS_AT_DENSITY_21 * float(config["network"]["seed_density"]) / 21.0
    return n_rve, fibers, spec.n_steps * (EQ5_STEP_FACTOR if spec.eq5_correction else 1)


def run_threads(config: dict, case: str) -> int:
    """Threads of a run: the case's ``threads`` (numba.prange over RVEs) for network cases, else 1."""
    spec = case_spec(config, case)
    return int(spec.threads) if spec.is_network else 1


#: Memory of the per-step outputs a run keeps until it writes them, per element and load step, bytes:
#: the Gauss-point Cauchy stresses (8 x 9 float64), the element Ω (9) and ~3 nodal displacements per element.
OUTPUT_BYTES_PER_ELEMENT_STEP = 8 * (72 + 9 + 3)


#: How far the estimate at a run's actual pool may exceed the job's request before the run is refused.
MEM_REQUEST_SLACK = 1.25


def mem_mb_estimate(n_gauss_points: int, fibers: float, n_elements: int, n_steps: int) -> float:
    """Peak memory of a run, MB: the process, the RVE states (or continuum Gauss points) and the per-step
    outputs (``n_steps + 1`` snapshots of ``n_elements``); ``fibers`` 0 for a continuum case."""
    per_gp_kb = RVE_MEM_KB * fibers / FIBERS_AT_DENSITY_21 if fibers else CONTINUUM_GP_MEM_KB
    outputs = n_elements * (n_steps + 1) * OUTPUT_BYTES_PER_ELEMENT_STEP / 2 ** 20
    return BASE_MEM_MB + n_gauss_points * per_gp_kb / 1024.0 + outputs


def run_mem_mb(config: dict, case: str) -> int:
    """Peak memory request of ``run_case`` for ``case``, MB."""
    n_gp, fibers, steps = run_cost(config, case)
    spec = case_spec(config, case)
    n_elem = mesh_elements(config, spec.mesh) if spec.mesh is not None else 0
    return int(mem_mb_estimate(n_gp, fibers, n_elem, spec.n_steps))


def machine_mem_mb() -> float:
    """Physical memory of this machine, MB (inf where the platform does not say)."""
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2 ** 20
    except (ValueError, OSError, AttributeError):
        return float("inf")


def check_memory(spec, n_gauss_points: int, fibers: float, n_elements: int, mem_mb: float | None = None) -> float:
    """The run's estimated peak memory (MB), or ValueError naming it when it exceeds the job's ``mem_mb``
    (the rule's request) or the machine's memory: such a run would die minutes in, or take the machine down."""
    need = mem_mb_estimate(n_gauss_points, fibers, n_elements, spec.n_steps)
    machine = machine_mem_mb()
    limits = [(machine, f"the machine's memory ({machine:.0f} MB)")]
    if mem_mb is not None:
        # the request is this estimate at the config's nominal fibers per network; a pool's mean differs by a
        # few per cent, so only a shortfall beyond MEM_REQUEST_SLACK is refused (a request set by hand too low)
        limits.append((float(mem_mb) * MEM_REQUEST_SLACK,
                       f"the job's mem_mb ({float(mem_mb):.0f} MB, +{100 * (MEM_REQUEST_SLACK - 1):.0f} %)"))
    for limit, what in limits:
        if need > limit:
            raise ValueError(f"case '{spec.name}': estimated peak memory {need:.0f} MB ({n_gauss_points} Gauss points, "
                             f"{spec.n_steps} steps x {n_elements} elements of outputs) exceeds {what}; "
                             "fewer steps or a coarser mesh, or a larger mem_mb")
    return need


def run_expected_s(config: dict, case: str) -> float:
    """Expected wall time of ``run_case`` for ``case`` on an idle node, s (continuum: ~0)."""
    n_gp, fibers, steps = run_cost(config, case)
    if not fibers:
        return 0.0
    return (n_gp * steps * CPU_PER_RVE_STEP_S * (fibers / FIBERS_AT_DENSITY_21) ** FIBER_TIME_EXPONENT
            / run_threads(config, case))


def run_priority(config: dict, case: str) -> int:
    """Snakemake priority of ``run_case`` for ``case``: its expected wall time, s (continuum: 0).

    Among the jobs that are ready, Snakemake's local schedulers start those of higher priority first,
    so the runs start longest first: LPT list scheduling. For independent jobs of known times, all
    ready at once, its makespan is within 4/3 − 1/(3m) of the best on m run slots (cores // threads;
    Graham 1969); here the calibrated network runs are all released together when the fiber scale is
    written, but their times are estimates (RVEs × steps; the measured cost of a case differs from it
    by up to ~2×), so this is a heuristic — any list order is within 2 − 1/m (Graham 1966). What it
    makes unlikely is a long run (a fine-mesh run takes ~3–5× a coarse one) started last and holding
    one core alone at the end of the study. On Slurm it only orders the submissions beyond the
    profile's ``jobs``.
    """
    return int(round(run_expected_s(config, case)))


def run_runtime_min(config: dict, case: str) -> int:
    """Wall-time limit of ``run_case`` for ``case``, minutes (Slurm's ``--time``)."""
    n_gp, fibers, _ = run_cost(config, case)
    if not fibers:
        return 5 + n_gp // 5000
    return int(10 + RUNTIME_HEADROOM * run_expected_s(config, case) / 60.0)


#: Wall time of ``netfem pool`` per Voronoi seed of a network, s: each network's seed box holds
#: seed_density × (2 box_half)³ seeds and its generation (Voronoi diagram, clipping, short fibers) is
#: near linear in them. Measured with ``nice .venv/bin/python benchmarks/pool_rate.py --densities 12 21 50
#: 100 200 500 1000 --networks 3`` (two runs) on a 2-core machine with a study running: 118-151 us per seed
#: at densities 12-500 (20 ms per network at 21), 155-175 us at 1000 (n log n); 200 us is above every
#: density ``netfem.limits.MAX_SEED_DENSITY`` allows.
POOL_SECONDS_PER_SEED = 200e-6


def pool_runtime_min(size: int) -> int:
    """Wall-time limit of the network_pool rule for a pool of ``size`` networks, minutes (Slurm's
    ``--time``): 5 for start-up and writing, one more per 20 networks (generous: the paper's pool of 100
    at density 21 takes ~2 s). Also the limit ``netfem pool`` applies when no ``--runtime-min`` is given,
    so the command refuses, before it starts, a pool the rule's job would be killed for."""
    return 5 + int(size) // 20


def pool_seconds_estimate(size: int, seed_density: float, box_half: float) -> float:
    """Expected wall time of generating a pool of ``size`` networks at ``seed_density`` (seeds per unit
    volume) in a seed box of half edge ``box_half`` (RVE edges), s."""
    return size * seed_density * (2.0 * box_half) ** 3 * POOL_SECONDS_PER_SEED


def check_pool_runtime(size: int, seed_density: float, box_half: float, runtime_min: float | None = None) -> float:
    """The pool's estimated wall time (s), or ValueError naming the estimate and the limit when it exceeds
    ``runtime_min`` (the job's runtime, minutes; default :func:`pool_runtime_min`, the rule's): such a job
    would be killed by its scheduler after the whole limit, with nothing written."""
    limit_min = float(pool_runtime_min(size) if runtime_min is None else runtime_min)
    need = pool_seconds_estimate(size, seed_density, box_half)
    if need > 60.0 * limit_min:
        where = "the network_pool rule's, 5 + size // 20" if runtime_min is None else "--runtime-min"
        raise ValueError(f"pool of {size} networks at seed density {seed_density:g} (box half {box_half:g}): estimated "
                         f"{need / 60.0:.3g} min ({need:.3g} s, {POOL_SECONDS_PER_SEED * 1e6:.0f} us per seed) "
                         f"exceeds the runtime limit of {limit_min:g} min ({where}); a smaller pool or seed density, "
                         "or a larger --runtime-min")
    return need
