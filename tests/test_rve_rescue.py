"""The batch-level rescue policy (netfem.rve.rescue): options, the no-rescue identity, sub-step rescue."""

import numpy as np
import pytest

from netfem.fem.materials.network import NetworkMaterial
from netfem.network import generate_pool
from netfem.rve import (FAILED, OK, RescueOptions, RVEBatchState, RVEParams, prepare_networks, solve_rve_batch,
                        solve_rve_batch_rescued)

# The kernel alone cannot take an 8 % jump with 20 factorizations and no sub-steps of its own
# (networks 0 and 2 fail), 4 external sub-steps can.
TIGHT = RVEParams(max_factorizations=20, rescue_factorizations=20, substeps=(1, 1), saddle_escapes=0)
F8 = np.diag([1.08, 0.97, 0.97])


@pytest.fixture(scope="module")
def prepared():
    return prepare_networks(generate_pool(11, 3, seed_density=7.0))


@pytest.mark.parametrize("kw", [{"substeps": (0,)}, {"escape_budgets": (60, -1)}, {"saddle_tol": -1e-3},
                                {"escape_amplitude": 0.0}])
def test_bad_options_are_value_errors(kw):
    with pytest.raises(ValueError, match="RescueOptions"):
        RescueOptions(**kw)


def test_no_rescue_is_the_batch_solve(prepared):
    ids = np.array([0, 1, 2])
    F = np.repeat(F8[None], 3, 0)
    a, b = RVEBatchState.create(prepared, ids), RVEBatchState.create(prepared, ids)
    ref = solve_rve_batch(prepared, ids, F, a, TIGHT)
    res, stats = solve_rve_batch_rescued(prepared, ids, F, b, TIGHT, rescue=None)
    np.testing.assert_array_equal(res.status, ref.status)
    np.testing.assert_array_equal(b.x, a.x)
    assert stats.rescued == 0 and stats.factorizations == int(ref.factorizations.sum())


def test_failed_rves_are_rescued_along_external_substeps(prepared):
    ids = np.array([0, 1, 2])
    F = np.repeat(F8[None], 3, 0)
    plain = solve_rve_batch(prepared, ids, F, RVEBatchState.create(prepared, ids), TIGHT)
    assert (plain.status == FAILED).sum() >= 1  # precondition
    state = RVEBatchState.create(prepared, ids)
    res, stats = solve_rve_batch_rescued(prepared, ids, F, state, TIGHT, rescue=RescueOptions())
    assert np.all(res.status == OK) and stats.rescued == int((plain.status == FAILED).sum())
    np.testing.assert_array_equal(state.F, F)
    # the rescued state is that of 4 warm-started increments (the first sub-step count tried)
    ref = RVEBatchState.create(prepared, ids[plain.status == FAILED])
    for j in range(1, 5):
        r = solve_rve_batch(prepared, ids[plain.status == FAILED], np.repeat((np.eye(3) + j / 4 * (F8 - np.eye(3)))[None],
                            ref.n, 0), ref, TIGHT)
    np.testing.assert_array_equal(res.sigma[plain.status == FAILED], r.sigma)


def test_the_material_applies_the_same_policy(prepared):
    F = np.repeat(F8[None], 8, 0)
    mat = NetworkMaterial(prepared, [0], TIGHT)
    assert mat.rescue == RescueOptions()
    resp = mat.evaluate(F)
    state = RVEBatchState.create(prepared, np.zeros(8, dtype=np.int64))
    res, _ = solve_rve_batch_rescued(prepared, np.zeros(8, dtype=np.int64), F, state, TIGHT, rescue=RescueOptions())
    np.testing.assert_array_equal(resp.sigma, res.sigma_kPa)
    assert NetworkMaterial(prepared, [0], rescue_substeps=()).rescue is None
    custom = RescueOptions(substeps=(2,), saddle_tol=1e-3)
    mat = NetworkMaterial(prepared, [0], rescue=custom)
    assert mat.rescue is custom and mat.rescue_substeps == (2,) and mat.saddle_tol == 1e-3
