"""Stable equilibria over a pool, and the uniaxial Poisson's ratio of single RVEs (paper §3.1).

Round-off bound for the stability test: the converged interior stiffness K is
assembled and its spectrum computed in double precision by the independent
dense reference (numpy.linalg.eigvalsh, backward stable: the computed
eigenvalues are exact for K + E with ‖E‖₂ ≤ c·n·ε_mach·‖K‖₂, and by Weyl's
inequality each moves by at most ‖E‖₂). A minimum has λ_min(K) ≥ 0 in exact
arithmetic, so the test asserts λ_min ≥ -n·ε_mach·‖K‖₂ with n = 3·n_interior
(c = 1; eigvalsh's constant is below that in practice and the assembly adds a
few ε per entry). The many exactly-zero eigenvalues of force-free mechanisms
sit inside this bound; a saddle point (docs/facts.md, "Recorded, not re-measured
here": 1-2 negative eigenvalues of relative size ~1e-6..1e-3) does not.
"""

from __future__ import annotations

import numpy as np
import pytest
from rve_reference import ReferenceRVE

from netfem.network.pool import generate_pool
from netfem.rve import RVEBatchState, prepare_networks, solve_rve_batch, solve_uniaxial

EPS = np.finfo(float).eps


@pytest.mark.slow
def test_converged_states_are_minima_along_the_paper_path():
    # A small pool (CI) and the 20 steps of 0.5% to F = diag(1.1, 0.95, 0.95).
    pool = generate_pool(41, 4)
    prep = prepare_networks(pool)
    ids = np.arange(len(pool))
    state = RVEBatchState.create(prep, ids)
    refs = [ReferenceRVE(net) for net in pool]
    maps = []
    for k, ref in enumerate(refs):
        order = {nd: i for i, nd in enumerate(ref.interior)}
        maps.append(np.array([order[nd] for nd in prep.int_node[prep.int_off[k]:prep.int_off[k + 1]]]))
    Ff = np.diag([1.1, 0.95, 0.95])
    for s in range(1, 21):
        F = np.eye(3) + s / 20 * (Ff - np.eye(3))
        res = solve_rve_batch(prep, ids, np.repeat(F[None], len(ids), 0), state)
        assert (res.status >= 0).all()
        assert (res.n_negative_pivots == 0).all()  # the solver's own inertia check
        for k, ref in enumerate(refs):
            xr = np.empty((ref.interior.size, 3))
            xr[maps[k]] = state.positions(k)
            w = np.linalg.eigvalsh(ref.hessian(xr, F))
            norm = np.abs(w).max()
            bound = w.size * EPS * norm
            assert w[0] >= -bound, f"network {k}, step {s}: λ_min = {w[0]:.3e} < -{bound:.3e}"


def test_uniaxial_poisson_ratio_exceeds_one_half():
    # Paper §3.1: Voronoi networks have Poisson's ratios above the elastic limit 0.5 (the network
    # collapses laterally). Apparent ν = -ln F_lat / ln λ at λ = 1.1, mean of directions 2 and 3
    # per network; assert on the pool mean minus two standard errors.
    pool = generate_pool(43, 8)
    prep = prepare_networks(pool)
    u = solve_uniaxial(prep, np.arange(len(pool)), 1.1, steps=20)
    s = u.sigma[-1]
    assert np.all(np.abs(s[:, 1, 1]) <= 1e-8 * np.abs(s[:, 0, 0]) + 1e-13)
    assert np.all(np.abs(s[:, 2, 2]) <= 1e-8 * np.abs(s[:, 0, 0]) + 1e-13)
    assert np.all(s[:, 0, 0] > 0)
    nu = u.poisson[-1].mean(axis=1)
    se = nu.std(ddof=1) / np.sqrt(nu.size)
    assert nu.mean() - 2 * se > 0.5, f"ν = {nu.mean():.3f} ± {se:.3f} (SE)"
    assert (u.n_negative_pivots == 0).all()
