"""Fiber-network RVEs: equilibrium, volume-averaged stress (Eq. 1), consistent tangent, batched.

Typical use (FE² coupling)::

    prepared = prepare_networks(pool)                  # once per pool
    accepted = RVEBatchState.create(prepared, ids)     # ids: network of each Gauss point
    trial = accepted.copy()
    res = solve_rve_batch(prepared, ids, F, trial)     # every macroscopic iterate (warm start: trial)
    sigma_kPa, C_kPa = res.sigma_kPa, res.dsigma_dF_kPa
    res, stats = solve_rve_batch_rescued(prepared, ids, F, trial, rescue=RescueOptions())  # + the FE² rescue
    accepted.copy_from(trial)                          # step converged
    trial.copy_from(accepted)                          # step rejected: roll back

One RVE under uniaxial stress (σ22 = σ33 = 0; ``examples/one_rve.py``)::

    prepared = prepare_networks(generate_pool(1, 4))   # netfem.network
    u = solve_uniaxial(prepared, [0], stretch=1.10, steps=20)
    u.sigma_kPa[-1, 0, 0, 0], u.poisson[-1, 0]         # σ11 in kPa, (ν12, ν13) at the final step
"""

from netfem.rve.batch import STATUS_NAMES, RVEBatchResult, RVESolveError, solve_rve_batch
from netfem.geometry.tensor3 import first_piola
from netfem.rve.newton import FAILED, LOOSE, OK
from netfem.rve.params import RVEParams, rve_edge_nm, stress_scale_kPa
from netfem.rve.path import PathResult, solve_deformation_path
from netfem.rve.prepare import PreparedNetworks, prepare_networks
from netfem.rve.rescue import RescueOptions, RescueStats, solve_rve_batch_rescued
from netfem.rve.state import RVEBatchState
from netfem.rve.uniaxial import UniaxialResult, solve_uniaxial

__all__ = [
    "FAILED", "LOOSE", "OK", "STATUS_NAMES",
    "PathResult", "PreparedNetworks", "RVEBatchResult", "RVEBatchState", "RVEParams", "RVESolveError",
    "RescueOptions", "RescueStats", "UniaxialResult", "first_piola", "prepare_networks", "rve_edge_nm",
    "solve_deformation_path", "solve_rve_batch", "solve_rve_batch_rescued", "solve_uniaxial", "stress_scale_kPa",
]
