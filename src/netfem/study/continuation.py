"""Load stepping with a first-order predictor, cut-back and resumable state (the FE² loading path).

``netfem.fem.solver.solve_path`` starts the Newton solve of every (sub-)step
from the last converged unknowns. For the multiscale runs that wastes
iterations *and* shapes the result: every macroscopic iterate is a point of
each RVE's loading path (the RVEs warm-start from the previous iterate, the
"sticky" branch of docs/science.md, "FE² coupling"), and the first iterate of a step from the old
unknowns jumps the elements next to the loaded face by Δu/h (several % of
strain) while leaving the interior unchanged. Here each (sub-)step starts from
the secant prediction

    x⁰(s) = x_a + (s - s_a) / (s_a - s_b) · (x_a - x_b)

of the last two accepted (sub-)step solutions (x_a at load s_a, x_b at s_b),
so the first iterate is already close to the solution and every RVE sees a
small, nearly monotone increment (the paper's 20 steps of 0.5 % are the path: docs/facts.md, "FE²
coupling and the loading path").
Before two accepted states exist, ``first_guess(s)`` (e.g. the affine field of
the boundary conditions) or the last solution is used.

Cut-back is ``netfem.fem.solver.solve_step``, the loop ``solve_path`` uses too: a failed Newton solve (MaterialError,
diverging, too many iterations, a refused converged state such as an RVE at a
saddle point) is rejected (materials roll back) and the increment halved, down
to ``nominal / 2**max_cutbacks``; after a success it doubles again. The
prediction is always made for the load actually tried.

Resume: the whole state between two output steps is :class:`PathState`; a
checkpoint that stores it (and the materials' accepted states) restarts the
path bit for bit (``follow_path(..., state=restored)``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from netfem.fem.solver import NewtonOptions, NewtonResult, StepRecord, newton, solve_step

log = logging.getLogger(__name__)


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


def follow_path(system, loads, state: PathState, options: NewtonOptions | None = None, label: str = "",
                on_step: Callable[[int, np.ndarray, StepRecord, PathState], None] | None = None,
                first_guess: Callable[[float], np.ndarray] | None = None,
                predictor: bool = True) -> list[StepRecord]:
    """Solve output steps ``state.step + 1, ..., len(loads) - 1`` of the load path ``loads``.

    ``state`` (modified in place) holds the converged step ``state.step`` at
    ``loads[state.step]``; the system's materials must hold its accepted state.
    ``on_step(k, x, record, state)`` runs after each converged output step,
    while the system still holds the converged state (outputs, checkpoints).
    ``predictor=False`` starts every Newton solve from the last solution (as
    ``solve_path``). Raises :class:`ConvergenceError` naming ``label``, the step and load.
    """
    options = options or NewtonOptions()
    loads = np.asarray(loads, dtype=np.float64)
    if loads.ndim != 1 or loads.size < 1:
        raise ValueError("loads must be a non-empty 1-D sequence")
    if not (0 <= state.step < loads.size):
        raise ValueError(f"state.step must lie in [0, {loads.size - 1}], got {state.step}")
    if float(loads[state.step]) != state.load:
        raise ValueError(f"state.load {state.load} differs from loads[{state.step}] = {loads[state.step]}")
    records: list[StepRecord] = []
    for k in range(state.step + 1, loads.size):
        t_start = time.perf_counter()

        def guess(trial):
            return state.predict(trial, first_guess) if predictor else state.x.copy()

        rec = solve_step(system, k, float(loads[k - 1]), float(loads[k]), options, label, guess, state.advance,
                         solve=solve_staggered)
        state.step = k
        rec.time_s = time.perf_counter() - t_start
        records.append(rec)
        if on_step is not None:
            on_step(k, state.x, rec, state)
    return records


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

