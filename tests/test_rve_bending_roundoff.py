"""RVE solves with crosslink bending whose residual test cannot be met in float64: the round-off stop.

The data (tests/data/bending_roundoff_stalls_pool1.npz): three RVE solves of the first load step of the FE²
benchmark at bending_scale 1 (``benchmarks/multiscale_run.py --cases rigid_network_10 --variants bending=1
--seed 1``; networks 60, 40 and 42 of pool 1, the three with the most such solves): the warm-start state
(interior positions and ∂x/∂F in the network's node order, at F_state) and the trial F of the solve.
Each of them reached its equilibrium in 2-3 Newton steps and then jittered between neighbouring float64
states at 1-6 × (rtol max|F| + atol) until the 2000-factorization budget was spent (status LOOSE). The
springs at the shortest segments make K_ii stiff (k_p / l² up to ~5e5, the fibers ≤ ~1e3), so the
residual of any float64 state near the equilibrium is ~|K| ulp(x) ~ 1e-12..1e-11, while max|F| at 0.5 %
strain is ~5e-3 and the test asks for ~1.5e-12 (docs/dev-notes/bending-cost.md, "Open").

What must hold, by the reference's independent formulas (tests/rve_reference.py; the exact equilibrium by
Newton on its gradient evaluated in extended precision): the residual test is unattainable for network
60 (the reference's float64 gradient at the rounding of the exact equilibrium is above the tolerance);
every solve ends OK within a normal budget, within 8 ulps (ε max|x|) of the exact equilibrium, at a
minimum (positive definite Hessian), below the start's energy, with the reference's stress.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rve_reference import ReferenceRVE, angle_energy_dc, force

from netfem.network.model import Network
from netfem.rve import OK, RVEBatchState, RVEParams, prepare_networks, solve_rve_batch

DATA = Path(__file__).parent / "data" / "bending_roundoff_stalls_pool1.npz"
PARAMS = RVEParams(bending_scale=1.0)
LD = np.longdouble
EPS = np.finfo(np.float64).eps

pytestmark = pytest.mark.skipif(np.finfo(LD).eps > 1e-18, reason="needs an extended-precision long double")


def _case(j):
    d = np.load(DATA)
    c = {k: d[f"c{j}_{k}"] for k in ("node_xyz", "fiber_nodes", "boundary_face", "interior_node", "x", "sens",
                                    "F_state", "F", "has_sens")}
    net = Network(c["node_xyz"], c["fiber_nodes"], c["boundary_face"])
    prep = prepare_networks([net], bending=True)
    st = RVEBatchState.create(prep, [0])
    # node order -> the kernel's elimination order
    rows = np.searchsorted(c["interior_node"], prep.int_node[prep.int_off[0]:prep.int_off[1]])
    st.x[...] = c["x"][rows]
    st.sens[...] = c["sens"][rows]
    st.F[0] = c["F_state"]
    st.has_sens[0] = bool(c["has_sens"])
    return c, net, prep, st, rows


def _gradient_ld(ref, x_int, F):
    """The reference's interior gradient (fibers and springs, the formulas of ReferenceRVE.nodal_gradient) in
    long double at float64 boundary positions F X (rounded once, as the kernels hold them)."""
    x = ref.positions(np.zeros_like(ref.net.node_xyz[ref.interior]), F).astype(LD)
    x[ref.interior] = x_int
    a, b = ref.net.fiber_nodes[:, 0], ref.net.fiber_nodes[:, 1]
    d = x[b] - x[a]
    l = np.sqrt(np.sum(d * d, axis=1))
    f = force(l / ref.L0.astype(LD), LD(ref.B))[:, None] * d / l[:, None]
    G = np.zeros_like(x)
    np.add.at(G, b, f)
    np.add.at(G, a, -f)
    pa, pc, pb = ref.pairs.T
    da, db = x[pa] - x[pc], x[pb] - x[pc]
    la = np.sqrt(np.sum(da * da, axis=1))[:, None]
    lb = np.sqrt(np.sum(db * db, axis=1))[:, None]
    ta, tb = da / la, db / lb
    cs = np.sum(ta * tb, axis=1)[:, None]
    w = (ref.k_pair.astype(LD) * angle_energy_dc(cs[:, 0], ref.c0.astype(LD)))[:, None]
    Ga, Gb = w * (tb - cs * ta) / la, w * (ta - cs * tb) / lb
    np.add.at(G, pa, Ga)
    np.add.at(G, pb, Gb)
    np.add.at(G, pc, -Ga - Gb)
    return G[ref.interior]


def _exact_equilibrium(ref, x, F, H):
    """Newton on the long-double gradient from ``x`` (the reference Hessian H at x): (x*, max|g(x*)|)."""
    xl = x.astype(LD)
    for _ in range(4):
        g = _gradient_ld(ref, xl, F)
        xl = xl - np.linalg.solve(H, g.astype(np.float64).ravel()).reshape(x.shape).astype(LD)
    return xl, float(np.abs(_gradient_ld(ref, xl, F)).max())


def _tolerance(ref, x, F):
    _, _, _, l = ref._fibers(ref.positions(x, F))
    return PARAMS.rtol * np.abs(force(l / ref.L0, ref.B)).max() + PARAMS.atol


def test_residual_test_is_unattainable_in_float64_near_the_equilibrium():
    # Network 60: the float64 state nearest the exact equilibrium has a residual above rtol max|F| + atol
    # (4x in the kernels' arithmetic): no solver could meet the residual test there.
    c, net, prep, st, rows = _case(0)
    ref = ReferenceRVE(net, B=PARAMS.B, bending_scale=PARAMS.bending_scale,
                       fiber_volume_fraction=PARAMS.fiber_volume_fraction)
    F = c["F"]
    res = solve_rve_batch(prep, [0], F[None], st, PARAMS, threads=1)
    assert res.status[0] == OK
    x = np.empty_like(st.x)
    x[rows] = st.x  # back to node order
    H = ref.hessian(x, F)
    xl, g_exact = _exact_equilibrium(ref, x, F, H)
    tau = _tolerance(ref, x, F)
    assert g_exact <= 1e-2 * tau  # the long-double Newton found the equilibrium (to its own round-off)
    x_round = xl.astype(np.float64)
    assert np.abs(ref.gradient(x_round, F)).max() > 2.0 * tau


@pytest.mark.parametrize("j", [0, 1, 2])
def test_round_off_stalls_end_at_the_equilibrium_within_the_normal_budget(j):
    c, net, prep, st, rows = _case(j)
    ref = ReferenceRVE(net, B=PARAMS.B, bending_scale=PARAMS.bending_scale,
                       fiber_volume_fraction=PARAMS.fiber_volume_fraction)
    F = c["F"]
    x_start = c["x"] @ (F @ np.linalg.inv(c["F_state"])).T  # the affine guess (node order)

    res = solve_rve_batch(prep, [0], F[None], st, PARAMS, threads=1)
    # before the round-off stop: status LOOSE after 2001 factorizations
    assert res.status[0] == OK and res.substeps[0] == 0 and res.escapes[0] == 0
    assert res.factorizations[0] <= 10

    x = np.empty_like(st.x)
    x[rows] = st.x
    H = ref.hessian(x, F)
    xl, g_exact = _exact_equilibrium(ref, x, F, H)
    tau = _tolerance(ref, x, F)
    assert g_exact <= 1e-2 * tau
    # the returned state is the equilibrium to the resolution of float64 positions
    assert float(np.abs(xl - x.astype(LD)).max()) <= 8 * EPS * np.abs(x).max()
    # ... and its residual is the one of its sub-ulp offset from it: g = H (x - x*) to 1/10 of the tolerance
    # (measured 0.3-2.5 %), |g| within τ + |H| |x - x*| (measured |g| = 1.5-3.3 τ)
    dx = (x.astype(LD) - xl).astype(np.float64).ravel()
    g = ref.gradient(x, F).ravel()
    assert np.abs(g - H @ dx).max() <= 0.1 * tau
    assert np.abs(g).max() <= 1.1 * tau + (np.abs(H) @ np.abs(dx)).max()
    assert np.linalg.eigvalsh(H)[0] > 0  # a minimum: positive definite, no mechanism or saddle
    assert ref.energy(x, F) < ref.energy(x_start, F)
    sig = ref.stress(x, F)
    np.testing.assert_allclose(res.sigma[0], sig, rtol=0, atol=1e-9 * np.abs(sig).max())
    np.testing.assert_allclose(sig, ref.fiber_stress(x, F) + ref.bending_stress_sum(x, F) / np.linalg.det(F),
                               rtol=0, atol=1e-9 * np.abs(sig).max())
