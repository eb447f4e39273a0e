"""Newton's method with load-step cut-back: the one nonlinear loop of the finite-element code.

The loop works on any *system* with the small interface of
:class:`NonlinearSystem` (``MechanicalProblem`` implements it; a problem with
an extra global unknown such as the cell pressure only changes what
``linearize`` returns, not this loop).

Convergence of a Newton solve at load ``s``: after iteration k (solve
K δx = -r, x ← x + δx, re-evaluate r) the solve has converged when

    ‖r‖ ≤ rtol  and  ‖δx‖ ≤ utol        (relative norms of the system), or
    ‖r‖ ≤ floor                          (residual at round-off: no further progress possible;
                                          a linear problem stops here after one solve).

``‖r‖`` is ``system.residual_norm`` (max |r| over the free dofs / max |f_int|
over all dofs, reactions included) and ``‖δx‖`` is ``system.increment_norm``
(max |δu| / max |u|). A solve fails on a :class:`MaterialError`, a singular or
non-finite linear solve, a residual that grows by ``divergence`` × its first
value, or ``max_iter`` iterations, or when the system refuses the converged state
(optional ``system.converged_state_error()`` returning a reason, e.g. an RVE
at a saddle point). A failed (sub-)step is rejected (the
materials roll back) and the increment is halved, down to a minimum of
``nominal increment / 2**max_cutbacks``; then :class:`ConvergenceError` names
the case, step, load and residual. After a successful sub-step the increment
doubles again (never past the step's target). The sub-step loads are part of
the loading path and recorded.

Staggered forces (``system.update_lagged``, e.g. the Eq. (5) body force of
``netfem.study.eq5``, frozen during a solve): ``netfem.study.continuation``
re-solves a converged (sub-)step with the force of its converged state until
the force changes by ≤ ``lagged_rtol``; more than ``max_lagged_passes`` passes,
or a change that keeps growing, fail the (sub-)step like a Newton failure.
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np
import scipy.sparse.linalg as spla

from netfem.fem.materials.base import MaterialError

log = logging.getLogger(__name__)


class ConvergenceError(RuntimeError):
    """Newton's method failed even at the minimum load increment."""


class NonlinearSystem(Protocol):
    """What the Newton loop needs from a problem."""

    n_unknowns: int

    def linearize(self, x: np.ndarray, load: float, tangent: bool = True): ...  # → .residual, .matrix

    def residual_norm(self, lin) -> float: ...

    def increment_norm(self, dx: np.ndarray, x: np.ndarray, load: float) -> float: ...

    def accept(self) -> None: ...

    def reject(self) -> None: ...


@dataclass(frozen=True)
class NewtonOptions:
    """Tolerances and limits (see the module docstring)."""

    rtol: float = 1e-10
    utol: float = 1e-8
    floor: float = 1e-12
    # 50, not 25: step 4 (2 %) of cell_stiffer_cell_incompressible, pool 3, needs 28 iterations (floppy
    # networks beside the stiff incompressible cell); at 25 every cut-back failed too and the run died
    max_iter: int = 50
    max_cutbacks: int = 8
    divergence: float = 1e8
    lagged_rtol: float = 1e-6
    max_lagged_passes: int = 50

    def __post_init__(self):
        if not (isinstance(self.max_lagged_passes, (int, np.integer)) and self.max_lagged_passes >= 1):
            raise ValueError("NewtonOptions.max_lagged_passes must be an integer >= 1")
        for key in ("rtol", "utol", "floor", "lagged_rtol"):
            if not getattr(self, key) > 0:
                raise ValueError(f"NewtonOptions.{key} must be > 0")
        if self.max_iter < 1:
            raise ValueError("NewtonOptions.max_iter must be >= 1")
        if self.max_cutbacks < 0:
            raise ValueError("NewtonOptions.max_cutbacks must be >= 0")


@dataclass
class NewtonResult:
    converged: bool
    x: np.ndarray
    iterations: int
    residuals: list[float]          # relative residual before iteration 1, after 1, after 2, ...
    increments: list[float]         # relative increment of iteration 1, 2, ...
    reason: str = ""
    lin: object = None


@dataclass
class StepRecord:
    """One output step of a loading path."""

    step: int
    load: float
    iterations: int = 0             # Newton iterations of the accepted sub-steps
    iterations_total: int = 0       # including failed attempts
    cutbacks: int = 0
    substep_loads: list[float] = field(default_factory=list)
    residuals: list[list[float]] = field(default_factory=list)  # per accepted sub-step
    time_s: float = 0.0


def linear_solve(K, b: np.ndarray) -> np.ndarray:
    """Solve K x = b with SuperLU.

    First in SuperLU's symmetric mode (minimum degree on Kᵀ + K, diagonal pivots):
    finite-element tangents are structurally symmetric and this halves the
    factorization time on the paper's meshes (benchmarks/bench_fem.py). If that
    hits a zero pivot (e.g. a saddle-point block) or its residual is not at
    round-off, fall back to the general partial-pivoting LU (COLAMD).
    """
    K = K.tocsc()
    with warnings.catch_warnings():
        warnings.simplefilter("error", spla.MatrixRankWarning)
        try:
            lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options=dict(SymmetricMode=True))
            x = lu.solve(b)
            scale = np.abs(K).max() * np.abs(x).max() + np.abs(b).max()
            if np.all(np.isfinite(x)) and np.abs(K @ x - b).max() <= 1e-12 * scale:
                return x
        except RuntimeError:
            pass
        return np.atleast_1d(spla.splu(K).solve(b))


def newton(system: NonlinearSystem, x0: np.ndarray, load: float, options: NewtonOptions) -> NewtonResult:
    """Solve ``system`` at ``load`` from ``x0`` (not modified). Never raises on non-convergence."""
    x = np.array(x0, dtype=np.float64, copy=True)
    residuals: list[float] = []
    increments: list[float] = []
    try:
        lin = system.linearize(x, load, tangent=True)
    except MaterialError as err:
        return NewtonResult(False, x, 0, residuals, increments, f"material: {err}")
    rr = system.residual_norm(lin)
    residuals.append(rr)
    if not np.isfinite(rr):
        return NewtonResult(False, x, 0, residuals, increments, "non-finite residual")
    if rr <= options.floor:
        return _validated(system, NewtonResult(True, x, 0, residuals, increments, lin=lin))
    for it in range(1, options.max_iter + 1):
        try:
            dx = linear_solve(lin.matrix, -lin.residual)
        except (spla.MatrixRankWarning, RuntimeError) as err:
            return NewtonResult(False, x, it, residuals, increments, f"singular tangent: {err}")
        if not np.all(np.isfinite(dx)):
            return NewtonResult(False, x, it, residuals, increments, "non-finite Newton increment")
        x = x + dx
        increments.append(system.increment_norm(dx, x, load))
        try:
            lin = system.linearize(x, load, tangent=True)
        except MaterialError as err:
            return NewtonResult(False, x, it, residuals, increments, f"material: {err}")
        rr = system.residual_norm(lin)
        residuals.append(rr)
        if not np.isfinite(rr):
            return NewtonResult(False, x, it, residuals, increments, "non-finite residual")
        if (rr <= options.rtol and increments[-1] <= options.utol) or rr <= options.floor:
            return _validated(system, NewtonResult(True, x, it, residuals, increments, lin=lin))
        if rr > options.divergence * max(residuals[0], options.floor):
            return NewtonResult(False, x, it, residuals, increments, "diverging residual")
    return NewtonResult(False, x, options.max_iter, residuals, increments,
                        f"no convergence in {options.max_iter} iterations")


def _validated(system, res: NewtonResult) -> NewtonResult:
    """A converged state the system refuses (``converged_state_error()`` returns a reason) is a failure."""
    check = getattr(system, "converged_state_error", None)
    reason = check() if check is not None else None
    if reason:
        res.converged = False
        res.reason = f"converged state refused: {reason}"
    return res


def solve_path(system: NonlinearSystem, loads, options: NewtonOptions | None = None,
               x0: np.ndarray | None = None, label: str = "",
               on_step: Callable[[int, np.ndarray, StepRecord], None] | None = None,
               resume_from: int | None = None) -> list[StepRecord]:
    """Follow the loading path ``loads`` (step 0 first); return one record per step.

    Step 0 is solved at ``loads[0]`` from ``x0`` (zeros by default) without
    cut-back; each later step goes from the previous load to its own, cutting
    back on failure. ``on_step(step, x, record)`` is called after every
    accepted step (output, checkpoints), while the system still holds the
    converged state.

    Resuming from a checkpoint of step k (netfem.study.checkpoint): restore the system's state
    (material states), then ``solve_path(system, loads, x0=x_k, resume_from=k)``
    solves steps k+1, ... exactly as the uninterrupted run would (same start
    state, same increments) and returns their records only.

    Raises
    ------
    ConvergenceError
        naming ``label`` (the case), the step, the load and the last residual.
    """
    options = options or NewtonOptions()
    loads = np.asarray(loads, dtype=np.float64)
    if loads.ndim != 1 or loads.size < 1:
        raise ValueError("loads must be a non-empty 1-D sequence")
    x = np.zeros(system.n_unknowns) if x0 is None else np.asarray(x0, dtype=np.float64).copy()
    records: list[StepRecord] = []
    if resume_from is not None and not (0 <= resume_from < loads.size):
        raise ValueError(f"resume_from must lie in [0, {loads.size - 1}], got {resume_from}")
    first = 0 if resume_from is None else resume_from + 1
    for k in range(first, loads.size):
        target = loads[k]
        t_start = time.perf_counter()
        rec = StepRecord(step=k, load=float(target))
        if k == 0:
            res = newton(system, x, float(target), options)
            rec.iterations_total += res.iterations
            if not res.converged:
                system.reject()
                raise ConvergenceError(_message(label, k, float(target), float(target), res))
            system.accept()
            x = res.x
            rec.iterations += res.iterations
            rec.substep_loads.append(float(target))
            rec.residuals.append(res.residuals)
        else:
            x_box = [x]

            def accepted(x_new, trial):
                x_box[0] = x_new

            rec = solve_step(system, k, float(loads[k - 1]), float(target), options, label,
                             lambda trial: x_box[0], accepted)
            x = x_box[0]
        rec.time_s = time.perf_counter() - t_start
        records.append(rec)
        if on_step is not None:
            on_step(k, x, rec)
    return records


def solve_step(system: NonlinearSystem, k: int, start: float, target: float, options: NewtonOptions,
               label: str, initial_guess: Callable[[float], np.ndarray],
               accepted: Callable[[np.ndarray, float], None], solve=None) -> StepRecord:
    """Output step ``k`` from load ``start`` (converged, accepted) to ``target`` with cut-back (module
    docstring): the one load-increment loop, shared by :func:`solve_path` and
    ``netfem.study.continuation.follow_path``.

    ``initial_guess(trial)`` gives the first iterate of the solve at load ``trial``;
    ``accepted(x, trial)`` is told of every converged (sub-)step after ``system.accept()``;
    ``solve(system, x0, load, options)`` is the (sub-)step solver (default :func:`newton`).
    Raises :class:`ConvergenceError` below the minimum increment ``2**-max_cutbacks``.
    """
    solve = newton if solve is None else solve
    rec = StepRecord(step=k, load=float(target))
    span = target - start
    t, dt = 0.0, 1.0
    min_dt = 0.5 ** options.max_cutbacks
    while t < 1.0:
        dt = min(dt, 1.0 - t)
        trial = target if t + dt >= 1.0 else start + (t + dt) * span
        res = solve(system, initial_guess(trial), trial, options)
        rec.iterations_total += res.iterations
        if res.converged:
            system.accept()
            accepted(res.x, trial)
            t = 1.0 if trial == target else t + dt
            rec.iterations += res.iterations
            rec.substep_loads.append(trial)
            rec.residuals.append(res.residuals)
            dt = 2.0 * dt
        else:
            system.reject()
            rec.cutbacks += 1
            log.info("%s step %d: Newton failed at load %.6g (%s); cutting the increment back",
                     label or "run", k, trial, res.reason)
            dt = 0.5 * dt
            if dt < min_dt * (1.0 - 1e-12):
                raise ConvergenceError(_message(label, k, start + t * span, trial, res))
    return rec


def _message(label, step, last_ok, trial, res: NewtonResult) -> str:
    last = res.residuals[-1] if res.residuals else float("nan")
    return (f"case {label or '?'}: step {step}: Newton did not converge from load {last_ok:.6g} to "
            f"{trial:.6g} even at the minimum increment ({res.reason}); last relative residual "
            f"{last:.3e} after {res.iterations} iteration(s)")
