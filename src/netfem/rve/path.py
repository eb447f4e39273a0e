"""Loading paths: N equal increments of F from the current state, each warm-started.

Equilibria of floppy networks depend on the loading path (docs/facts.md, "FE² coupling and the
loading path"), so the
path is part of the model: the paper's 20 increments of 0.5% are followed, and
the sub-steps the solver inserts are recorded (``RVEBatchResult.substeps``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from netfem.rve.batch import RVEBatchResult
from netfem.rve.params import RVEParams
from netfem.rve.prepare import PreparedNetworks
from netfem.rve.rescue import RescueOptions, solve_rve_batch_rescued
from netfem.rve.state import RVEBatchState


@dataclass(frozen=True)
class PathResult:
    """Results along a loading path of ``steps`` increments (n RVEs).

    Attributes
    ----------
    F : (steps+1, n, 3, 3)      deformation gradients (F[0] = start)
    sigma : (steps+1, n, 3, 3)  Cauchy stress, dimensionless (Eq. 1)
    steps : list[RVEBatchResult]  per-increment solver results (``steps[s-1]`` reaches ``F[s]``)
    state : RVEBatchState        final state
    """

    F: np.ndarray
    sigma: np.ndarray
    steps: list
    state: RVEBatchState

    @property
    def final(self) -> RVEBatchResult:
        return self.steps[-1]

    @property
    def iterations(self) -> np.ndarray:
        """(steps, n) Newton iterations per increment."""
        return np.array([r.iterations for r in self.steps])

    @property
    def factorizations(self) -> np.ndarray:
        """(steps, n) factorizations per increment (tangent included)."""
        return np.array([r.factorizations for r in self.steps])


def solve_deformation_path(prepared: PreparedNetworks, network_ids, F_final, steps: int = 20,
                           params: RVEParams | None = None, state: RVEBatchState | None = None,
                           threads: int | None = None, tangent: bool = True, raise_on_failure: bool = True,
                           rescue: RescueOptions | None = None) -> PathResult:
    """Load RVEs from ``state`` (default: undeformed) to ``F_final`` in ``steps`` equal increments.

    (The macroscopic load path of the finite-element problem is ``netfem.fem.solver.solve_path``.)

    Parameters
    ----------
    prepared : PreparedNetworks
    network_ids : (n,) int
    F_final : (3, 3) or (n, 3, 3)
        Target deformation gradient(s), dimensionless; increments are linear in F:
        F_s = F_0 + (s / steps) (F_final - F_0).
    steps : int
    params : RVEParams, optional
    state : RVEBatchState, optional
        Start (advanced in place); default: undeformed.
    threads : int, optional
    tangent : bool
        Compute tangents at every step (also feeds the first-order predictor of the next).
    raise_on_failure : bool
        Raise ``RVESolveError`` at the first step where an RVE failed (after the rescue).
    rescue : RescueOptions, optional
        The batch-level rescue of every step (``netfem.rve.rescue``, the FE² material's policy);
        None: the kernel's own attempts only.
    """
    params = params or RVEParams()
    ids = np.asarray(network_ids, dtype=np.int64).ravel()
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    Ff = np.asarray(F_final, dtype=np.float64)
    if Ff.shape == (3, 3):
        Ff = np.repeat(Ff[None], ids.size, axis=0)
    if Ff.shape != (ids.size, 3, 3):
        raise ValueError(f"F_final must have shape (3, 3) or ({ids.size}, 3, 3), got {Ff.shape}")
    if state is None:
        state = RVEBatchState.create(prepared, ids)
    F0 = state.F.copy()
    t = np.arange(1, steps + 1) / steps
    Fs = F0[None] + t[:, None, None, None] * (Ff - F0)[None]
    J = np.linalg.det(Fs)
    if np.any(J <= 0):
        s, r = np.argwhere(J <= 0)[0]
        raise ValueError(f"the path to F_final passes through det F = {J[s, r]:.6g} <= 0 at step {s + 1} "
                         f"(RVE {r}): F = {Fs[s, r].tolist()}")
    Fh = [F0]
    sig = [np.zeros((ids.size, 3, 3)) if np.allclose(F0, np.eye(3)) else np.full((ids.size, 3, 3), np.nan)]
    results = []
    for s in range(1, steps + 1):
        F = F0 + (s / steps) * (Ff - F0)
        r, _ = solve_rve_batch_rescued(prepared, ids, F, state, params, rescue=rescue, tangent=tangent,
                                       threads=threads, label=f"path step {s}")
        if raise_on_failure:
            r.check()
        results.append(r)
        Fh.append(F)
        sig.append(r.sigma)
    return PathResult(np.array(Fh), np.array(sig), results, state)
