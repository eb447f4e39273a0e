"""Newton's method with load-step cut-back, predictor and staggered passes: the one nonlinear loop.

The loop works on any *system* with the small interface of
:class:`NonlinearSystem` (``MechanicalProblem`` implements it; a problem with
an extra global unknown such as the cell pressure only changes what
``linearize`` returns, not this loop).

Convergence of a Newton solve at load ``s``: at iterate x_k (k = 0 the start; iteration k
solved K δx_k = -r, set x_k = x_{k-1} + δx_k and re-evaluated r_k and K_k) the solve has
converged, and x_k is the result, when

    ‖r_k‖ ≤ floor                  (residual at round-off: no further progress possible;
                                    a linear problem stops here after one solve), or
    ‖r_k‖ ≤ rtol  and  ‖δ‖ ≤ utol  (relative norms of the system),

where δ is, by ``NewtonOptions.displacement_test``,

* ``"applied"``: δx_k, the increment that produced x_k (k ≥ 1). It estimates the
  error of x_{k-1}, so a solve whose residual is already ≤ rtol makes one more evaluation only to
  see a small increment;
* ``"predicted"`` (the default): δx_{k+1} = -K_k⁻¹ r_k, the increment x_k's *own* linearization predicts —
  Newton's estimate of the error of x_k (x_{k+1} - x* = O(‖x_k - x*‖²), so ‖x_k - x*‖ = ‖δx_{k+1}‖
  up to a second-order term). Its solve is the one the next iteration needs anyway, so the test
  costs no evaluation, and a start that passes it takes no iteration. The result is x_k, whose
  estimated error is up to utol (relative), rather than x_{k+1}: results move by about utol
  against the "applied" test's, except where an RVE's saddle escape then reaches another minimum
  (measured on the FE² runs: docs/dev-notes/fe2-performance.md).

``‖r‖`` is ``system.residual_norm`` (max |r| over the free dofs / max |f_int|
over all dofs, reactions included; constraint rows by their own scale) and ``‖δx‖`` is
``system.increment_norm`` (max |δu| / max |u| over the displacement dofs; extra unknowns such as
the cell pressure are judged by their residual rows only). ``NewtonResult.iterations`` counts
the increments applied (evaluations after the first); the accepted iterate's predicted increment
is ``NewtonResult.predicted_increment``. A solve fails on a :class:`MaterialError`, a singular or
non-finite linear solve, a residual that grows by ``divergence`` × its first
value, or ``max_iter`` iterations, or when the system refuses the converged state
(optional ``system.converged_state_error()`` returning a reason, e.g. an RVE
at a saddle point). A failed (sub-)step is rejected (the
materials roll back) and the increment is halved, down to a minimum of
``nominal increment / 2**max_cutbacks``; then :class:`ConvergenceError` names
the case, step, load and residual. After a successful sub-step the increment
doubles again (never past the step's target). The sub-step loads are part of
the loading path and recorded.

Predictor (``solve_path(..., predictor=True)``, the FE² runs): each (sub-)step starts from the
secant prediction

    x⁰(s) = x_a + (s - s_a) / (s_a - s_b) · (x_a - x_b)

of the last two accepted (sub-)step solutions (x_a at load s_a, x_b at s_b; :class:`PathState`), not
from the last solution. For the multiscale runs the start shapes the result as well as the cost:
every macroscopic iterate is a point of each RVE's loading path (the RVEs warm-start from the
previous iterate, the "sticky" branch of docs/science.md, "FE² coupling"), and a first iterate from
the old unknowns jumps the elements next to the loaded face by Δu/h (several % of strain) while
leaving the interior unchanged; from the prediction every RVE sees a small, nearly monotone increment
(the paper's 20 steps of 0.5 % are the path: docs/facts.md, "FE² coupling and the loading path").
Before two accepted states exist, ``first_guess(s)`` (e.g. the affine field of the boundary
conditions) or the last solution is used. The prediction is made for the load actually tried.

Staggered forces (``system.update_lagged`` returning a change, e.g. the Eq. (5) body force of
:mod:`netfem.fem.eq5`, frozen during a solve): :func:`solve_staggered` re-solves a converged
(sub-)step with the force of its converged state until the force changes by ≤ ``lagged_rtol``; more
than ``max_lagged_passes`` passes, or a change that keeps growing, fail the (sub-)step like a Newton
failure. A system without staggered forces (``update_lagged`` absent or returning None) is solved by
one Newton solve. With the "predicted" displacement test, a pass whose start already passes the
convergence test above (the force barely changed) takes no iteration; the force of that unchanged state is then the one just applied, so the
next change is zero and the passes end there, at a state in equilibrium with the force of itself.

Resume: the whole state between two output steps is :class:`PathState`; a checkpoint that stores it
(and the materials' accepted states) restarts the path bit for bit
(``solve_path(system, loads, state=restored)``).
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
    # The displacement test judged on the increment the iterate's own linearization predicts
    # ("predicted": its own error estimate; module docstring) or on the increment that produced it
    # ("applied": it estimates the previous iterate's error, so a solve whose residual is already
    # <= rtol needs one more evaluation). "predicted" saves one evaluation in most load steps; it
    # accepts another iterate, which moves the results within utol, or more where a saddle escape of
    # an RVE then takes another minimum (the measurements: docs/dev-notes/fe2-performance.md).
    displacement_test: str = "predicted"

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
        if self.displacement_test not in ("applied", "predicted"):
            raise ValueError(f"NewtonOptions.displacement_test must be 'applied' or 'predicted', "
                             f"got {self.displacement_test!r}")


@dataclass
class NewtonResult:
    converged: bool
    x: np.ndarray
    iterations: int
    residuals: list[float]          # relative residual before iteration 1, after 1, after 2, ...
    increments: list[float]         # relative increment of iteration 1, 2, ...
    reason: str = ""
    lin: object = None
    # relative increment δx_{k+1} that the accepted iterate's own linearization predicts (its error
    # estimate; NaN when the state was accepted by the residual floor, or not at all)
    predicted_increment: float = float("nan")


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


@dataclass
class PathState:
    """Where the path stands after output step ``step`` converged.

    x : (n_unknowns,) unknowns at load ``load``.
    x_prev, load_prev : the accepted (sub-)step before it (None at the start).
    """

    step: int
    load: float
    x: np.ndarray
    x_prev: np.ndarray | None = None
    load_prev: float | None = None

    def predict(self, load: float, first_guess: Callable[[float], np.ndarray] | None) -> np.ndarray:
        """First Newton iterate for ``load`` (see the module docstring)."""
        if self.x_prev is not None and self.load_prev is not None and self.load != self.load_prev:
            return self.x + ((load - self.load) / (self.load - self.load_prev)) * (self.x - self.x_prev)
        if first_guess is not None:
            return np.asarray(first_guess(load), dtype=np.float64)
        return self.x.copy()

    def advance(self, x: np.ndarray, load: float) -> None:
        self.x_prev, self.load_prev = self.x, self.load
        self.x, self.load = x, float(load)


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
    """Solve ``system`` at ``load`` from ``x0`` (not modified). Never raises on non-convergence.

    Iterate k (k = 0 the start): linearize at x_k, then the convergence test (the floor, or — with
    the "applied" displacement test — ‖r_k‖ ≤ rtol and ‖δx_k‖ ≤ utol), the divergence test, the
    Newton solve K_k δx_{k+1} = -r_k, and — with the "predicted" test, when ‖r_k‖ ≤ rtol — the
    displacement test on that predicted increment (module docstring); only then
    x_{k+1} = x_k + δx_{k+1}. Either way the accepted state is x_k, the last state the system
    evaluated (its materials hold it).
    """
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
    it = 0
    predicted_test = options.displacement_test == "predicted"
    while True:
        if rr <= options.floor or (not predicted_test and it > 0 and rr <= options.rtol
                                   and increments[-1] <= options.utol):
            return _validated(system, NewtonResult(True, x, it, residuals, increments, lin=lin))
        if it > 0 and rr > options.divergence * max(residuals[0], options.floor):
            return NewtonResult(False, x, it, residuals, increments, "diverging residual")
        try:
            dx = linear_solve(lin.matrix, -lin.residual)
        except (spla.MatrixRankWarning, RuntimeError) as err:
            return NewtonResult(False, x, it + 1, residuals, increments, f"singular tangent: {err}")
        if not np.all(np.isfinite(dx)):
            return NewtonResult(False, x, it + 1, residuals, increments, "non-finite Newton increment")
        if predicted_test and rr <= options.rtol:
            # Newton's error estimate of x_k: x_{k+1} - x* = O(‖x_k - x*‖²), so
            # ‖x_k - x*‖ = ‖δx_{k+1}‖ + O(‖x_k - x*‖²): the predicted increment, not the last one applied
            # (which estimates the error of x_{k-1}), says whether x_k is within utol.
            predicted = system.increment_norm(dx, x + dx, load)
            if predicted <= options.utol:
                return _validated(system, NewtonResult(True, x, it, residuals, increments, lin=lin,
                                                       predicted_increment=predicted))
        if it >= options.max_iter:
            return NewtonResult(False, x, it, residuals, increments,
                                f"no convergence in {options.max_iter} iterations")
        it += 1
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


def _validated(system, res: NewtonResult) -> NewtonResult:
    """A converged state the system refuses (``converged_state_error()`` returns a reason) is a failure."""
    check = getattr(system, "converged_state_error", None)
    reason = check() if check is not None else None
    if reason:
        res.converged = False
        res.reason = f"converged state refused: {reason}"
    return res


#: A staggered pass whose relative force change is above _CONTRACTION × the previous one has stalled;
#: _STALLED_PASSES in a row fail the solve. (Measured contraction per pass of the Eq. (5) force: ~0.4 at
#: l = 5 um, ~0.6 at the slowest steps of l = 10 um; 1 and above where it diverges.)
_CONTRACTION = 0.95
_STALLED_PASSES = 4


def solve_staggered(system, x0: np.ndarray, load: float, options: NewtonOptions) -> NewtonResult:
    """Newton at ``load``, then, for a system with staggered forces (``update_lagged`` returning a
    change, e.g. the Eq. (5) body force), re-solve from the converged state with the force of that
    state until it changes by ≤ ``options.lagged_rtol`` (a fixed-point iteration on the force; each
    pass is a Newton solve with a dead load). Iterations add up over the passes; more than
    ``options.max_lagged_passes`` passes, or ``_STALLED_PASSES`` passes in a row whose relative change
    does not shrink below ``_CONTRACTION`` × the previous one (a fixed point that does not contract:
    the force's feedback outruns the equilibrium; diverging geometrically the relative change stays
    constant), fail the solve."""
    res = newton(system, x0, load, options)
    update = getattr(system, "update_lagged", None)
    if update is None:
        return res
    iterations, passes, stalled, last = res.iterations, 0, 0, float("inf")
    while res.converged:
        change = update()
        if change is None or change <= options.lagged_rtol:
            if passes:
                log.debug("load %.6g: staggered force settled after %d pass(es) (change %.2e)", load, passes, change)
            res.iterations = iterations
            return res
        stalled = stalled + 1 if change > _CONTRACTION * last else 0
        last = change
        if passes >= options.max_lagged_passes or stalled >= _STALLED_PASSES:
            why = "does not contract" if stalled >= _STALLED_PASSES else "did not settle"
            return NewtonResult(False, res.x, iterations, res.residuals, res.increments,
                                f"staggered force {why} after {passes} passes (relative change "
                                f"{change:.2e} > {options.lagged_rtol:g})")
        res = newton(system, res.x, load, options)
        iterations += res.iterations
        passes += 1
    res.iterations = iterations
    return res


def solve_path(system: NonlinearSystem, loads, options: NewtonOptions | None = None,
               x0: np.ndarray | None = None, label: str = "",
               on_step: Callable[[int, np.ndarray, StepRecord], None] | None = None,
               state: PathState | None = None, predictor: bool = False,
               first_guess: Callable[[float], np.ndarray] | None = None) -> list[StepRecord]:
    """Follow the loading path ``loads`` (step 0 first); return one record per step solved here.

    Without ``state``, step 0 is solved at ``loads[0]`` from ``x0`` (zeros by default) without
    cut-back. With ``state`` (a :class:`PathState`, modified in place: the converged step
    ``state.step`` at ``loads[state.step]``, whose accepted state the system's materials hold — a
    step 0 set up by the caller, or a restored checkpoint), the path goes on from there exactly as
    the uninterrupted run would (same start, same increments). Every later step goes from the
    previous load to its own by :func:`solve_step` (cut-back, ``predictor``, staggered passes).
    ``on_step(step, x, record)`` is called after every accepted step (output, checkpoints), while
    the system still holds the converged state.

    Raises
    ------
    ConvergenceError
        naming ``label`` (the case), the step, the load and the last residual.
    """
    options = options or NewtonOptions()
    loads = np.asarray(loads, dtype=np.float64)
    if loads.ndim != 1 or loads.size < 1:
        raise ValueError("loads must be a non-empty 1-D sequence")
    if state is not None and x0 is not None:
        raise ValueError("give x0 (a path from step 0) or state (a path going on from state.step), not both")
    records: list[StepRecord] = []
    if state is None:
        t_start = time.perf_counter()
        x = np.zeros(system.n_unknowns) if x0 is None else np.asarray(x0, dtype=np.float64).copy()
        target = float(loads[0])
        rec = StepRecord(step=0, load=target)
        res = newton(system, x, target, options)
        rec.iterations_total += res.iterations
        if not res.converged:
            system.reject()
            raise ConvergenceError(_message(label, 0, target, target, res))
        system.accept()
        rec.iterations += res.iterations
        rec.substep_loads.append(target)
        rec.residuals.append(res.residuals)
        state = PathState(step=0, load=target, x=res.x)
        rec.time_s = time.perf_counter() - t_start
        records.append(rec)
        if on_step is not None:
            on_step(0, state.x, rec)
    else:
        if not (0 <= state.step < loads.size):
            raise ValueError(f"state.step must lie in [0, {loads.size - 1}], got {state.step}")
        if float(loads[state.step]) != state.load:
            raise ValueError(f"state.load {state.load} differs from loads[{state.step}] = {loads[state.step]}")
    for k in range(state.step + 1, loads.size):
        t_start = time.perf_counter()
        rec = solve_step(system, k, float(loads[k - 1]), float(loads[k]), state, options, label,
                         predictor, first_guess)
        state.step = k
        rec.time_s = time.perf_counter() - t_start
        records.append(rec)
        if on_step is not None:
            on_step(k, state.x, rec)
    return records


def solve_step(system: NonlinearSystem, k: int, start: float, target: float, state: PathState,
               options: NewtonOptions, label: str = "", predictor: bool = False,
               first_guess: Callable[[float], np.ndarray] | None = None) -> StepRecord:
    """Output step ``k`` from load ``start`` (converged, accepted, held by ``state``) to ``target``:
    the load-increment loop with cut-back (module docstring). Each (sub-)step is solved by
    :func:`solve_staggered` from the secant prediction (``predictor``) or the last solution;
    ``state`` advances with every accepted (sub-)step. Raises :class:`ConvergenceError` below the
    minimum increment ``2**-max_cutbacks``.
    """
    rec = StepRecord(step=k, load=float(target))
    span = target - start
    t, dt = 0.0, 1.0
    min_dt = 0.5 ** options.max_cutbacks
    while t < 1.0:
        dt = min(dt, 1.0 - t)
        trial = target if t + dt >= 1.0 else start + (t + dt) * span
        x_start = state.predict(trial, first_guess) if predictor else state.x.copy()
        res = solve_staggered(system, x_start, trial, options)
        rec.iterations_total += res.iterations
        if res.converged:
            system.accept()
            state.advance(res.x, trial)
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
