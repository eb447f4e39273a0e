"""A creeping RVE solve from the paper study, checked against the slow reference (tests/rve_reference.py).

The data (tests/data/creeping_rve_pool1_network83.npz): network 83 of the paper's pool 1 in the matrix of
``cell_equal_compressible`` (coarse cell10 mesh, seed 1), Gauss point 2937 of the first macroscopic
iterate of load step 6 — its warm-start state (interior positions in elimination order at F_state, with
∂x/∂F) and the step's trial F. One of the slowest 0.2 % of that batch: ~400 damped Newton iterations
with the default solver (most RVEs need ~8), wandering at a residual of 1e-3 of its largest fiber
force in a nearly flat energy landscape (docs/dev-notes/fe2-performance.md, session 8). A second-order
trust-region method on the same problem (scipy's trust-exact, a Moré–Sorensen step, from the same
start) needed ~700 iterations for the same minimum, so this is a hard problem, not a weak solver.

What must hold, by the reference's independent formulas: the solve ends at an equilibrium (its
gradient), at a minimum (no negative curvature beyond round-off; the network has exact mechanisms, so
zero eigenvalues remain), with the energy below the start's (the damped Newton only descends) and the
stress of Eq. (1) equal to its fiber-sum form (an identity at equilibrium only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rve_reference import ReferenceRVE, force

from netfem.network.model import Network
from netfem.rve import OK, RVEBatchState, RVEParams, prepare_networks, solve_rve_batch

DATA = Path(__file__).parent / "data" / "creeping_rve_pool1_network83.npz"


def _problem():
    d = np.load(DATA)
    net = Network(d["node_xyz"], d["fiber_nodes"], d["boundary_face"])
    prepared = prepare_networks([net])
    state = RVEBatchState.create(prepared, [0])
    state.x[...] = d["x"]
    state.F[0] = d["F_state"]
    state.sens[...] = d["sens"]
    state.has_sens[0] = bool(d["has_sens"])
    return d, net, prepared, state


def _in_network_order(prepared, ref, x_elim):
    """Interior positions from the kernel's elimination order to the network's node order."""
    out = np.empty((ref.interior.size, 3))
    out[np.searchsorted(ref.interior, prepared.int_node)] = x_elim
    return out


def test_a_creeping_solve_ends_at_the_minimum_the_reference_confirms():
    d, net, prepared, state = _problem()
    ref = ReferenceRVE(net, B=RVEParams().B)
    F = d["F"]
    x_start = _in_network_order(prepared, ref, d["x"] @ (F @ np.linalg.inv(d["F_state"])).T)  # affine guess

    res = solve_rve_batch(prepared, [0], F[None], state, RVEParams(), threads=1)
    assert res.status[0] == OK and res.substeps[0] == 0
    x = _in_network_order(prepared, ref, state.x)

    _, _, dvec, l = ref._fibers(ref.positions(x, F))
    f_max = np.abs(force(l / ref.L0, ref.B)).max()
    # equilibrium: the solver's own test, max|g| <= rtol max|F|, holds in the reference's arithmetic too
    assert np.abs(ref.gradient(x, F)).max() <= RVEParams().rtol * f_max
    eig = np.linalg.eigvalsh(ref.hessian(x, F))
    assert eig[0] >= -1e-9 * eig[-1]  # a minimum (mechanisms give zero eigenvalues, none negative)
    assert ref.energy(x, F) < ref.energy(x_start, F)
    np.testing.assert_allclose(ref.stress(x, F), ref.fiber_stress(x, F), rtol=0, atol=1e-9 * np.abs(ref.stress(x, F)).max())
    np.testing.assert_allclose(res.sigma[0], ref.stress(x, F), rtol=0, atol=1e-9 * np.abs(res.sigma[0]).max())
