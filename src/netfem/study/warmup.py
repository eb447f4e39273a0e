"""Compile (or load from Numba's on-disk cache) every kernel a run uses, once per environment.

Every ``@njit`` kernel of netfem is compiled with ``cache=True``: the machine code is kept beside
the sources (``__pycache__``, or ``NUMBA_CACHE_DIR``) and loaded by the next process. On a fresh
environment the first runs would each spend minutes compiling the same kernels — silently, in
parallel, and inside their benchmark files. The workflow's ``numba_cache`` rule runs this module
once before any run (``netfem warmup``): a tiny FE² run with a pressurised network cell, one with
the Eq. (5) correction, a tiny continuum run and a small network pool touch every kernel, and the
dispatchers' cache statistics say what was compiled and what was loaded.
"""

from __future__ import annotations

import logging
import sys
import time

log = logging.getLogger("netfem.warmup")


def _dispatchers() -> list:
    """Every Numba dispatcher of the imported netfem modules."""
    from numba.core.registry import CPUDispatcher

    seen, out = set(), []
    for name, module in list(sys.modules.items()):
        if not name.startswith("netfem") or module is None:
            continue
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher) and id(obj) not in seen:
                seen.add(id(obj))
                out.append(obj)
    return out


def _cache_counts() -> tuple[int, int]:
    """(signatures loaded from the on-disk cache, signatures compiled) over netfem's dispatchers."""
    hits = misses = 0
    for d in _dispatchers():
        hits += sum(d.stats.cache_hits.values())
        misses += sum(d.stats.cache_misses.values())
    return hits, misses


def warm_up() -> dict:
    """Touch every kernel a study uses; return what it cost: {seconds, loaded, compiled, kernels}."""
    import numpy as np

    from netfem.mesh.sphere_in_box import build_cell_mesh
    from netfem.network.pool import generate_pool
    from netfem.study.cases import CaseSpec
    from netfem.study.multiscale import run_network
    from netfem.study.run import run_case

    t0 = time.perf_counter()
    pool = generate_pool(0, 3, seed_density=7.0)         # Voronoi generator, graph kernels
    mesh = build_cell_mesh("warmup", 0.10, 2, 1, 3)      # gmsh, mesh quality kernels
    base = dict(mesh="warmup", final_stretch=1.01, n_steps=1, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
                fiber_radius_nm=100.0, fiber_volume_fraction=0.04)
    run_network(CaseSpec(name="warmup_cell", matrix="network", cell="network", cell_pressure="incompressible",
                         **base), 0, mesh, pool)           # RVE kernels, FE assembly, pressure, Ω
    run_network(CaseSpec(name="warmup_eq5", matrix="network", cell="rigid", eq5_correction=True,
                         eq5_macro_length_um=5.0, **base), 0, mesh, pool)  # the Eq. (5) kernel
    for matrix in ("linear", "neohookean"):
        run_case(CaseSpec(name=f"warmup_{matrix}", matrix=matrix, cell="rigid", mesh="warmup", final_stretch=1.01,
                          n_steps=1, G_m_kPa=4.2, nu_m=0.3), 0, mesh=mesh)  # continuum materials
    loaded, compiled = _cache_counts()
    out = {"seconds": float(time.perf_counter() - t0), "loaded": int(loaded), "compiled": int(compiled),
           "kernels": len(_dispatchers()), "numpy": np.__version__}
    import numba

    out["numba"] = numba.__version__
    log.info("numba kernels: %d signatures loaded from the on-disk cache, %d compiled, in %.1f s (%d kernels)",
             loaded, compiled, out["seconds"], out["kernels"])
    return out
