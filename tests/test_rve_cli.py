"""``netfem rve``: the RVE probe from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from netfem.cli import main
from netfem.network.pool import generate_pool, write_pool
from netfem.rve import RescueOptions, prepare_networks, solve_deformation_path, solve_uniaxial


@pytest.fixture(scope="module")
def pool_file(tmp_path_factory):
    pool = generate_pool(51, 3)
    path = tmp_path_factory.mktemp("pool") / "pool-51.nc"
    write_pool(pool, path)
    return path, pool


def run_json(capsys, *argv):
    assert main(["rve", *map(str, argv), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_diagonal_F_matches_the_python_api(pool_file, capsys):
    path, pool = pool_file
    out = run_json(capsys, "--pool", path, "--index", 2, "--F", 1.06, 0.98, 0.98, "--steps", 6)
    prep = prepare_networks([pool[2]])
    # the command applies the FE² material's rescue policy (netfem.rve.rescue)
    ref = solve_deformation_path(prep, [0], np.diag([1.06, 0.98, 0.98]), steps=6, rescue=RescueOptions())
    np.testing.assert_array_equal(np.array(out["stress_dimensionless"]), ref.sigma[-1, 0])
    assert out["rescue"] is True
    bare = run_json(capsys, "--pool", path, "--index", 2, "--F", 1.06, 0.98, 0.98, "--steps", 6, "--no-rescue")
    plain = solve_deformation_path(prep, [0], np.diag([1.06, 0.98, 0.98]), steps=6)
    np.testing.assert_array_equal(np.array(bare["stress_dimensionless"]), plain.sigma[-1, 0])
    assert bare["rescue"] is False
    scale = ref.final.stress_scale_kPa[0]
    np.testing.assert_allclose(np.array(out["stress_kPa"]), ref.sigma[-1, 0] * scale, rtol=1e-15)
    assert out["iterations"] == int(ref.iterations.sum())
    assert out["residual"] <= 1e-10 and out["status"] == "ok"
    assert len(out["iterations_per_step"]) == 6


def test_nine_numbers_are_row_major(pool_file, capsys):
    path, _ = pool_file
    F = [1.04, 0.02, 0.0, 0.01, 0.99, 0.0, 0.0, 0.0, 1.0]
    out = run_json(capsys, "--pool", path, "--index", 0, "--F", *F, "--steps", 4)
    np.testing.assert_array_equal(np.array(out["F"]), np.array(F).reshape(3, 3))


def test_uniaxial(pool_file, capsys):
    path, pool = pool_file
    out = run_json(capsys, "--pool", path, "--index", 1, "--F", 1.05, "--uniaxial", "--steps", 10)
    s = np.array(out["stress_dimensionless"])
    assert abs(s[1, 1]) <= 1e-8 * s[0, 0] and abs(s[2, 2]) <= 1e-8 * s[0, 0]
    assert out["F"][0][0] == 1.05
    u = solve_uniaxial(prepare_networks([pool[1]]), [0], 1.05, steps=10, rescue=RescueOptions())
    np.testing.assert_array_equal(s, u.sigma[-1, 0])
    assert out["poisson_ratio"] == u.poisson[-1, 0].tolist()


def test_bad_input_is_a_clean_error(pool_file, capsys):
    path, _ = pool_file
    assert main(["rve", "--pool", str(path), "--index", "5", "--F", "1.1", "1", "1"]) == 2
    assert main(["rve", "--pool", str(path), "--F", "1.1", "1"]) == 2
    assert main(["rve", "--pool", str(path), "--F", "1", "1", "-1"]) == 2
    assert main(["rve", "--pool", str(path) + ".missing", "--F", "1.1", "1", "1"]) == 2


def test_bending_scale_matches_the_python_api(pool_file, capsys):
    # --bending-scale S: the same solve as the Python API with RVEParams(bending_scale=S) on a bending
    # preparation, bit for bit; 0 (the default) is the truss solve of the first test.
    from netfem.rve import RVEParams

    path, pool = pool_file
    out = run_json(capsys, "--pool", path, "--index", 2, "--F", 1.06, 0.98, 0.98, "--steps", 6,
                   "--bending-scale", 0.5)
    prep = prepare_networks([pool[2]], bending=True)
    ref = solve_deformation_path(prep, [0], np.diag([1.06, 0.98, 0.98]), steps=6, rescue=RescueOptions(),
                                 params=RVEParams(bending_scale=0.5))
    np.testing.assert_array_equal(np.array(out["stress_dimensionless"]), ref.sigma[-1, 0])
    assert out["params"]["bending_scale"] == 0.5
    truss = run_json(capsys, "--pool", path, "--index", 2, "--F", 1.06, 0.98, 0.98, "--steps", 6)
    assert truss["params"]["bending_scale"] == 0.0
    assert np.abs(np.array(truss["stress_dimensionless"]) - ref.sigma[-1, 0]).max() > 0
