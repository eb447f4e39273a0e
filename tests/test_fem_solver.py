"""Newton's method: quadratic convergence, one solve for the linear law, cut-back, clear failures."""

import numpy as np
import pytest

from netfem.fem.assembly import MechanicalProblem
from netfem.fem.boundary import paper_bcs
from netfem.fem.materials import Hooke, MaterialError, NeoHookean, Section
from netfem.fem.materials.base import StatelessMaterial
from netfem.fem.solver import ConvergenceError, NewtonOptions, PathState, solve_path
from netfem.mesh.box import box_mesh

G, NU = 4.2, 0.3


def rigid_cell_problem(material, divisions=(4, 4, 4)):
    m = box_mesh(divisions, distortion=0.15, seed=11, cell_radius=0.45)
    matrix = np.nonzero(m.element_region == 0)[0]
    return m, MechanicalProblem(m.nodes, m.hexes, [Section(material, matrix)], paper_bcs(m, rigid_cell=True),
                                label="test_case")


def test_newton_converges_quadratically_on_an_inhomogeneous_problem():
    # Rigid voxel cell: strongly inhomogeneous finite-strain field. With the consistent
    # tangent, Newton's error obeys r_{k+1} <= C r_k^2; we check the convergence order
    # p_k = log(r_{k+1}/r_k) / log(r_k/r_{k-1}) on the iterations above round-off.
    _, prob = rigid_cell_problem(NeoHookean(G, NU))
    rec = solve_path(prob, [0.0, 0.1], options=NewtonOptions(rtol=1e-14, utol=1e-14, floor=1e-15))[1]
    r = np.array(rec.residuals[-1])
    r = r[r > 1e-13]  # above round-off
    assert len(r) >= 4
    p = np.log(r[2:] / r[1:-1]) / np.log(r[1:-1] / r[:-2])
    assert p[-1] > 1.8, f"convergence order {p} of residuals {r}"


def test_wrong_tangent_is_detected_by_the_order_check():
    # The order check above can fail: a 20 %-scaled tangent converges only linearly.
    class ScaledTangent(NeoHookean):
        def evaluate(self, F, tangent=True):
            r = super().evaluate(F, tangent)
            return type(r)(P=r.P, dPdF=None if r.dPdF is None else 1.2 * r.dPdF, sigma=r.sigma)

    _, prob = rigid_cell_problem(ScaledTangent(G, NU))
    rec = solve_path(prob, [0.0, 0.1], options=NewtonOptions(rtol=1e-12, utol=1e-12, max_iter=100))[1]
    r = np.array(rec.residuals[-1])
    r = r[r > 1e-11]
    p = np.log(r[2:] / r[1:-1]) / np.log(r[1:-1] / r[:-2])
    assert len(p) >= 5 and np.all(p[-3:] < 1.2)  # asymptotically linear (order 1)


def test_linear_material_needs_one_solve_per_step():
    # Eq. (8) makes the problem linear: one Newton iteration is the linear solve,
    # its residual sits at round-off (floor criterion).
    _, prob = rigid_cell_problem(Hooke(G, NU))
    recs = solve_path(prob, np.linspace(0.0, 0.1, 6))
    assert [r.iterations for r in recs] == [0, 1, 1, 1, 1, 1]
    assert max(r.residuals[-1][-1] for r in recs[1:]) < 1e-12


class Flaky(StatelessMaterial):
    """Wraps a material; fails (MaterialError) whenever F moved more than ``limit`` from the
    last accepted state — a stand-in for an RVE that cannot take a large increment."""

    small_strain = False

    def __init__(self, inner, limit):
        self.inner, self.limit, self.name = inner, limit, "flaky"
        self.base = None
        self.trial = None
        self.calls = []

    def evaluate(self, F, tangent=True):
        base = np.broadcast_to(np.eye(3), F.shape) if self.base is None else self.base
        if np.abs(F - base).max() > self.limit:
            self.calls.append("fail")
            raise MaterialError("increment too large", np.array([0]))
        self.trial = F.copy()
        self.calls.append("eval")
        return self.inner.evaluate(F, tangent)

    def accept(self):
        self.base = self.trial
        self.calls.append("accept")

    def reject(self):
        self.trial = self.base
        self.calls.append("reject")


def test_cutback_halves_the_increment_and_reaches_the_same_state():
    # Neo-Hookean is path independent, so the cut-back path must end where the direct one does.
    _, ref = rigid_cell_problem(NeoHookean(G, NU))
    direct = solve_path(ref, [0.0, 0.1])
    F_ref = ref.last_F.copy()
    flaky = Flaky(NeoHookean(G, NU), limit=0.06)
    _, prob = rigid_cell_problem(flaky)
    recs = solve_path(prob, [0.0, 0.1])
    assert recs[1].cutbacks >= 1 and len(recs[1].substep_loads) >= 2
    assert recs[1].substep_loads[-1] == 0.1 and direct[1].cutbacks == 0
    # increments halve: the first accepted sub-step load is 0.1 / 2^k
    k = np.log2(0.1 / recs[1].substep_loads[0])
    assert abs(k - round(k)) < 1e-12
    np.testing.assert_allclose(prob.last_F, F_ref, atol=1e-10)
    # every failure is followed by a reject before the next attempt
    for i, c in enumerate(flaky.calls):
        if c == "fail":
            assert "reject" in flaky.calls[i + 1:i + 2]


def test_failure_at_the_minimum_increment_names_case_step_and_residual():
    flaky = Flaky(NeoHookean(G, NU), limit=1e-9)
    _, prob = rigid_cell_problem(flaky, divisions=(2, 2, 2))
    with pytest.raises(ConvergenceError, match=r"case test_case: step 1: .*minimum increment.*residual"):
        solve_path(prob, [0.0, 0.05], options=NewtonOptions(max_cutbacks=3), label="test_case")
    assert flaky.calls.count("fail") == 4  # the full step and three halvings


def test_options_are_validated():
    with pytest.raises(ValueError, match="rtol"):
        NewtonOptions(rtol=0)


class RefusesFirst(StatelessMaterial):
    """Neo-Hookean whose first converged state is refused (stands in for an RVE at a saddle point)."""

    small_strain = False

    def __init__(self):
        self.inner, self.name, self.refusals = NeoHookean(G, NU), "refuses-first", 0

    def evaluate(self, F, tangent=True):
        self._last_max = float(np.abs(F - np.eye(3)).max())
        return self.inner.evaluate(F, tangent)

    def converged_state_error(self):
        if self.refusals == 0 and self._last_max > 0:
            self.refusals += 1
            return "saddle point (test)"
        return None


def test_a_refused_converged_state_is_cut_back_not_accepted():
    mat = RefusesFirst()
    _, prob = rigid_cell_problem(mat, divisions=(2, 2, 2))
    recs = solve_path(prob, [0.0, 0.04])
    assert mat.refusals == 1 and recs[1].cutbacks == 1 and recs[1].substep_loads == [0.02, 0.04]


def test_resume_from_a_step_repeats_the_uninterrupted_path_bit_for_bit():
    _, a = rigid_cell_problem(NeoHookean(G, NU), divisions=(3, 3, 3))
    loads = np.linspace(0.0, 0.1, 5)
    xs = {}
    solve_path(a, loads, on_step=lambda k, x, rec: xs.__setitem__(k, x.copy()))
    _, b = rigid_cell_problem(NeoHookean(G, NU), divisions=(3, 3, 3))
    recs = solve_path(b, loads, state=PathState(2, float(loads[2]), xs[2]), on_step=lambda k, x, rec: xs.__setitem__(("b", k), x.copy()))
    assert [r.step for r in recs] == [3, 4]
    np.testing.assert_array_equal(xs["b", 4], xs[4])


class _LaggedSpring:
    """One unknown: k x = load + c f, with f frozen during a solve and updated to x between passes
    (the shape of the Eq. (5) body force: a dead load that depends on the state it produces). The
    staggered fixed point is x* = load / (k - c); each pass shrinks the error by c / k."""

    def __init__(self, k, c):
        self.k, self.c, self.f, self.f_accepted, self.x_last = k, c, 0.0, 0.0, 0.0

    def linearize(self, x, load, tangent=True):
        import scipy.sparse as sp
        from types import SimpleNamespace

        self.x_last = float(x[0])
        return SimpleNamespace(residual=np.array([self.k * x[0] - load - self.c * self.f]),
                               matrix=sp.csr_matrix([[self.k]]))

    def residual_norm(self, lin):
        return abs(float(lin.residual[0])) / self.k

    def increment_norm(self, dx, x, load):
        return abs(float(dx[0])) / max(abs(float(x[0])), 1e-300)

    def update_lagged(self):
        new, old = self.x_last, self.f
        self.f = new
        return abs(new - old) / abs(new) if new else 0.0

    def accept(self):
        self.f_accepted = self.f

    def reject(self):
        self.f = self.f_accepted


def test_staggered_solve_reaches_the_fixed_point_at_the_contraction_rate():
    from netfem.fem.solver import solve_staggered

    k, c, load = 1.0, 0.5, 2.0
    spring = _LaggedSpring(k, c)
    opts = NewtonOptions(lagged_rtol=1e-6)
    res = solve_staggered(spring, np.zeros(1), load, opts)
    assert res.converged
    x_star = load / (k - c)  # analytic fixed point
    assert abs(res.x[0] - x_star) <= 2e-6 * x_star
    # the error halves per pass (c / k): 1e-6 needs ~log(1e-6)/log(0.5) ≈ 20 passes; a linear
    # spring takes one Newton iteration per solve, so the iterations count the solves
    assert 18 <= res.iterations <= 23, res.iterations


def test_staggered_solve_fails_on_a_diverging_or_slow_fixed_point_and_reject_restores():
    from netfem.fem.solver import solve_staggered

    spring = _LaggedSpring(1.0, 1.5)  # c > k: no stable fixed point, x grows by 1.5 per pass
    res = solve_staggered(spring, np.zeros(1), 1.0, NewtonOptions())
    assert not res.converged and "does not contract" in res.reason
    # the relative change tends to 1 - k/c = 1/3 instead of shrinking: stalled after ~8 passes, not 50
    assert res.iterations <= 12
    spring.reject()
    assert spring.f == spring.f_accepted == 0.0

    slow = _LaggedSpring(1.0, 0.9)
    res = solve_staggered(slow, np.zeros(1), 1.0, NewtonOptions(max_lagged_passes=3))
    assert not res.converged and "did not settle after 3 passes" in res.reason
    with pytest.raises(ValueError, match="max_lagged_passes"):
        NewtonOptions(max_lagged_passes=2.5)


class _Sqrt2:
    """One unknown: r(x) = x² - 2 (root √2), K = 2x; relative norms |r| / 2 and |δx| / |x|. Records
    every x it is linearized at (the state its "materials" hold)."""

    n_unknowns = 1

    def __init__(self):
        self.seen = []

    def linearize(self, x, load, tangent=True):
        import scipy.sparse as sp
        from types import SimpleNamespace

        self.seen.append(float(x[0]))
        return SimpleNamespace(residual=np.array([x[0] * x[0] - 2.0]), matrix=sp.csr_matrix([[2.0 * x[0]]]))

    def residual_norm(self, lin):
        return abs(float(lin.residual[0])) / 2.0

    def increment_norm(self, dx, x, load):
        return abs(float(dx[0])) / abs(float(x[0]))


def test_displacement_test_uses_the_increment_the_iterate_predicts():
    from netfem.fem.solver import newton

    # Newton on x² = 2 from x0 = 1 (by hand, x_{k+1} = (x_k + 2/x_k)/2):
    #   k   x_k                  |x_k - √2|   |r_k|/2     |δx_k|/|x_k| (applied)   |δx_{k+1}|/|x_{k+1}| (predicted)
    #   2   1.41666666666666667  2.45e-3      3.47e-3     5.88e-2                  1.73e-3
    #   3   1.41421568627450980  2.12e-6      3.00e-6     1.73e-3                  1.50e-6
    #   4   1.41421356237468991  1.59e-12     2.26e-12    1.50e-6                  1.13e-12
    # rtol = 1e-4, utol = 1e-5: the old test (applied increment) first holds at k = 4 (1.73e-3 > utol
    # at k = 3); the predicted increment already at k = 3 (3.00e-6 ≤ rtol, 1.50e-6 ≤ utol): one
    # evaluation fewer, and x_3 is within utol of the root.
    sys = _Sqrt2()
    opts = NewtonOptions(rtol=1e-4, utol=1e-5, floor=1e-15)
    assert opts.displacement_test == "predicted"  # the default
    res = newton(sys, np.array([1.0]), 0.0, opts)
    assert res.converged and res.iterations == 3
    root = np.sqrt(2.0)
    err = abs(res.x[0] - root) / root
    assert err <= opts.utol
    # the predicted increment is the error of x_3 up to Newton's quadratic term: |x_4 - √2| / √2 ≈ 1.1e-12
    assert abs(res.predicted_increment - err) <= 1e-11
    # the accepted state is the last one linearized (the one a material would hold), and no
    # evaluation beyond x_3 was made: x_0 .. x_3
    assert len(sys.seen) == 4 and sys.seen[-1] == res.x[0]
    # the applied increments are still recorded, one per iteration
    assert len(res.increments) == 3 and len(res.residuals) == 4


def test_an_iterate_already_converged_at_entry_takes_no_iteration():
    from netfem.fem.solver import newton

    # x_4 of the table above: |r|/2 = 2.3e-12 ≤ rtol = 1e-10, predicted 1.1e-12 ≤ utol = 1e-8,
    # so it is accepted as it is (0 iterations, one evaluation); above the floor 1e-15 the old test
    # would have made one more evaluation.
    sys = _Sqrt2()
    res = newton(sys, np.array([1.41421356237468991]), 0.0, NewtonOptions(floor=1e-15))  # the default test
    assert res.converged and res.iterations == 0 and len(sys.seen) == 1


def test_the_applied_displacement_test_needs_one_more_evaluation():
    from netfem.fem.solver import newton

    # The table above with the test on the increment applied: at k = 3 the applied increment
    # 1.73e-3 > utol, at k = 4 it is 1.50e-6 <= utol and |r|/2 = 2.26e-12 <= rtol: accepted at x_4,
    # five evaluations (x_0 .. x_4), the root to 1.1e-12.
    sys = _Sqrt2()
    opts = NewtonOptions(rtol=1e-4, utol=1e-5, floor=1e-15, displacement_test="applied")
    res = newton(sys, np.array([1.0]), 0.0, opts)
    assert res.converged and res.iterations == 4 and len(sys.seen) == 5
    assert abs(res.x[0] - np.sqrt(2.0)) / np.sqrt(2.0) <= 1e-11
    # and a converged start still makes one iteration (the applied test needs an increment)
    sys = _Sqrt2()
    res = newton(sys, np.array([1.41421356237468991]), 0.0, NewtonOptions(floor=1e-15, displacement_test="applied"))
    assert res.converged and res.iterations == 1 and len(sys.seen) == 2


def test_staggered_passes_end_at_a_pass_that_needs_no_iteration():
    from netfem.fem.solver import solve_staggered

    # _LaggedSpring k = 1, c = 0.5, load 2 (fixed point x* = 4), staggered tolerance 1e-13: the late
    # passes start with |r| = c |Δf| / k ≤ rtol = 1e-10 and are accepted with no iteration; the force
    # of that unchanged state is the one applied (change 0), so the passes stop. There f = x and
    # |k x - load - c f| / k ≤ rtol, i.e. |x - x*| ≤ k rtol / (k - c) = 2e-10.
    k, c, load = 1.0, 0.5, 2.0
    spring = _LaggedSpring(k, c)
    opts = NewtonOptions(lagged_rtol=1e-13, displacement_test="predicted")
    res = solve_staggered(spring, np.zeros(1), load, opts)
    assert res.converged and res.iterations >= 1
    assert abs(res.x[0] - load / (k - c)) <= k * opts.rtol / (k - c)
