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
