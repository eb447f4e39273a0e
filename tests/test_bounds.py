"""Upper bounds as well as lower ones: every physical value of a configuration, of a case spec given to
``netfem run --spec`` and of the commands' arguments that take the same quantities is refused above
the bound ``netfem.limits`` gives it (each constant's comment there says why), with exit status 2 and a
message naming the key or argument and the bound, before anything runs or is written.

Each case names the constant of ``netfem.limits`` its bound comes from.
"""

import copy
import json
import logging
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from netfem import limits
from netfem.cli import main as cli_main
from netfem.commands._util import NON_FINITE_KEY, finite_json, print_json
from netfem.study.cases import CaseSpec, case_spec, check_spec
from netfem.study.config import ConfigError, load_config, load_schema
from netfem.study.resources import check_pool_runtime, pool_runtime_min, pool_seconds_estimate

REPO = Path(__file__).resolve().parents[1]
PAPER = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


def run_cli(args, caplog) -> tuple[int, str]:
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="netfem"):
        rc = cli_main([str(a) for a in args])
    return rc, " ".join(r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR)


def _set(cfg: dict, path: str, value) -> dict:
    *parents, last = path.split(".")
    node = cfg
    for key in parents:
        node = node.setdefault(key, {})
    node[last] = value
    return cfg


# ----------------------------------------------------------------------------- the configuration schema

#: (configuration key, the bound's constant in netfem.limits, schema keyword) of every bounded physical value
SCHEMA_BOUNDS = [
    ("loading.final_stretch", "MAX_FINAL_STRETCH", "maximum"),
    ("continuum.G_m_kPa", "MAX_MATRIX_SHEAR_MODULUS_KPA", "maximum"),
    ("continuum.nu_m", "NU_M_BELOW", "exclusiveMaximum"),
    ("fiber.A_nN", "MAX_FIBER_A_NN", "maximum"),
    ("fiber.B", "MAX_FIBER_B", "maximum"),
    ("fiber.radius_nm", "MAX_FIBER_RADIUS_NM", "maximum"),
    ("fiber.volume_fraction", "MAX_FIBER_VOLUME_FRACTION", "maximum"),
    ("fiber.calibration.target_tangent_modulus_kPa", "MAX_CALIBRATION_TARGET_KPA", "maximum"),
    ("network.seed_density", "MAX_SEED_DENSITY", "maximum"),
    ("cases.*.A_matrix_nN", "MAX_FIBER_A_NN", "maximum"),
    ("cases.*.A_cell_nN", "MAX_FIBER_A_NN", "maximum"),
    ("cases.*.B", "MAX_FIBER_B", "maximum"),
    ("cases.*.fiber_volume_fraction", "MAX_FIBER_VOLUME_FRACTION", "maximum"),
    ("cases.*.K_cell_kPa", "MAX_CELL_BULK_MODULUS_KPA", "maximum"),
    ("cases.*.eq5_macro_length_um", "MAX_EQ5_MACRO_LENGTH_UM", "maximum"),
    ("cases.*.bending_scale", "MAX_BENDING_SCALE", "maximum"),
]


def _node(schema: dict, key: str) -> dict:
    for part in key.split("."):
        schema = schema["additionalProperties"] if part == "*" else schema["properties"][part]
    return schema


@pytest.mark.parametrize("key, bound, keyword", SCHEMA_BOUNDS, ids=[k for k, _, _ in SCHEMA_BOUNDS])
def test_every_physical_value_of_the_schema_has_the_upper_bound_of_netfem_limits(key, bound, keyword):
    assert _node(load_schema(), key)[keyword] == getattr(limits, bound)


def test_swept_values_have_the_bounds_of_the_case_keys_they_vary():
    # sweeps.*.vary lists take a case's values: the same constants (netfem.limits) bound each item
    schema = load_schema()
    vary = _node(schema, "sweeps.*.vary")["properties"]
    for key, items in vary.items():
        case_key = "meshes.*.cell_fraction" if key == "cell_fraction" else f"cases.*.{key}"
        assert items["items"]["maximum"] == _node(schema, case_key)["maximum"], key


def test_the_at_strain_of_a_calibration_is_bounded_by_the_largest_final_stretch():
    # a calibration strain is a load step's (netfem.limits.MAX_FINAL_STRETCH - 1)
    assert _node(load_schema(), "fiber.calibration.at_strain")["maximum"] == limits.MAX_FINAL_STRETCH - 1.0


@pytest.mark.parametrize("name", ["config.yaml", "ci.yaml"])
def test_the_paper_and_reduced_studies_are_within_every_bound(name):
    config = load_config(REPO / "config" / name)
    for case in config["cases"]:
        check_spec(case_spec(config, case))  # what `netfem run --spec` is given by the workflow


def test_the_configuration_reference_lists_the_upper_bounds():
    # config/README.md is generated from the schema (python -m netfem.study.config_doc > config/README.md)
    text = (REPO / "config" / "README.md").read_text()
    for key, bound, keyword in SCHEMA_BOUNDS:
        row = next(line for line in text.splitlines() if line.startswith(f"| `{key}` |"))
        assert f"{'<' if keyword == 'exclusiveMaximum' else '≤'} {getattr(limits, bound)}" in row, row
    for name in (n for n in vars(limits) if n.isupper()):  # and every bound with its reason
        assert f"| `{name}` | {getattr(limits, name)!r} | " in text, name


#: (what, configuration key changed, value above its bound, the bound's constant)
CONFIG_CASES = [
    ("shear modulus written in Pa", "continuum.G_m_kPa", 4200.0, "MAX_MATRIX_SHEAR_MODULUS_KPA"),
    ("incompressible continuum", "continuum.nu_m", 0.5, "NU_M_BELOW"),
    ("fiber A beyond a 32 GPa fiber", "fiber.A_nN", 2.0e6, "MAX_FIBER_A_NN"),
    ("fiber B the RVE solve cannot follow", "fiber.B", 100.0, "MAX_FIBER_B"),
    ("fiber radius making the RVE larger than the cell", "fiber.radius_nm", 5000.0, "MAX_FIBER_RADIUS_NM"),
    ("volume fraction 0.4 typed for 0.04", "fiber.volume_fraction", 0.4, "MAX_FIBER_VOLUME_FRACTION"),
    ("calibration target written in Pa", "fiber.calibration.target_tangent_modulus_kPa", 1.0e4,
     "MAX_CALIBRATION_TARGET_KPA"),
    ("seed density 2100 typed for 21", "network.seed_density", 2100.0, "MAX_SEED_DENSITY"),
    ("cell bulk modulus beyond water's", "cases.cell_equal_bulk.K_cell_kPa", 1.0e7, "MAX_CELL_BULK_MODULUS_KPA"),
    ("swept bulk modulus beyond water's", "sweeps.cell_bulk_modulus.vary.K_cell_kPa", [1.0, 1.0e7],
     "MAX_CELL_BULK_MODULUS_KPA"),
    ("matrix A of a case beyond a 32 GPa fiber", "cases.rigid_network_10.A_matrix_nN", 2.0e6, "MAX_FIBER_A_NN"),
]


@pytest.mark.parametrize("what, key, value, bound", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_a_config_value_above_its_bound_is_refused_naming_the_key_and_the_bound(what, key, value, bound, tmp_path,
                                                                             caplog):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(_set(copy.deepcopy(PAPER), key, value)))
    rc, message = run_cli(["run", "--config", path, "--case", "rigid_linear_00", "--seed", 1,
                           "--out", tmp_path / "run.nc"], caplog)
    shown = key if not isinstance(value, list) else f"{key}.1"
    assert rc == 2 and shown in message and str(getattr(limits, bound)) in message, message
    assert not (tmp_path / "run.nc").exists()


def test_an_eq5_macro_length_in_nm_is_refused(tmp_path, caplog):
    # netfem.limits.MAX_EQ5_MACRO_LENGTH_UM: 5000 for 5 um would put a 2.9 mm cell in the unit cube
    cfg = copy.deepcopy(PAPER)
    cfg["cases"]["eq5"] = {"matrix": "network", "cell": "rigid", "mesh": "cell10", "eq5_correction": True,
                           "eq5_macro_length_um": 5000.0}
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    rc, message = run_cli(["run", "--config", path, "--case", "rigid_linear_00", "--seed", 1], caplog)
    assert rc == 2 and "cases.eq5.eq5_macro_length_um" in message and "1000.0" in message, message


# ----------------------------------------------------------------------------- netfem run --spec

def _spec(name: str) -> CaseSpec:
    config = load_config(REPO / "config" / "config.yaml")
    return replace(case_spec(config, name), fiber_volume_fraction=0.04)


#: (spec field, value above its bound, a case of the paper that reads the field, the bound's constant)
SPEC_CASES = [
    ("G_m_kPa", 4200.0, "rigid_linear_00", "MAX_MATRIX_SHEAR_MODULUS_KPA"),
    ("nu_m", 0.5, "rigid_neohookean_00", "NU_M_BELOW"),
    ("final_stretch", 3.0, "rigid_linear_00", "MAX_FINAL_STRETCH"),
    ("A_matrix_nN", 2.0e6, "rigid_network_00", "MAX_FIBER_A_NN"),
    ("A_cell_nN", 2.0e6, "cell_equal_compressible", "MAX_FIBER_A_NN"),
    ("B", 100.0, "rigid_network_00", "MAX_FIBER_B"),
    ("fiber_radius_nm", 5000.0, "rigid_network_00", "MAX_FIBER_RADIUS_NM"),
    ("fiber_volume_fraction", 0.4, "rigid_network_00", "MAX_FIBER_VOLUME_FRACTION"),
    ("K_cell_kPa", 1.0e7, "cell_equal_bulk", "MAX_CELL_BULK_MODULUS_KPA"),
    ("bending_scale", 1.0e3, "rigid_network_00", "MAX_BENDING_SCALE"),
]


@pytest.mark.parametrize("field, value, case, bound", SPEC_CASES, ids=[c[0] for c in SPEC_CASES])
def test_a_spec_value_above_its_bound_is_refused_by_run_spec(field, value, case, bound, tmp_path, caplog):
    data = json.loads(_spec(case).to_json())
    data[field] = value
    rc, message = run_cli(["run", "--spec", json.dumps(data), "--seed", 1, "--out", tmp_path / "run.nc"], caplog)
    assert rc == 2 and f"'{field}'" in message and str(getattr(limits, bound)) in message, message
    assert not (tmp_path / "run.nc").exists()


def test_an_eq5_spec_with_its_length_in_nm_is_refused(tmp_path, caplog):
    # netfem.limits.MAX_EQ5_MACRO_LENGTH_UM, read only with eq5_correction
    data = json.loads(replace(_spec("rigid_network_10"), eq5_correction=True, eq5_macro_length_um=5000.0).to_json())
    rc, message = run_cli(["run", "--spec", json.dumps(data), "--seed", 1, "--out", tmp_path / "run.nc"], caplog)
    assert rc == 2 and "'eq5_macro_length_um'" in message and "1000.0" in message, message


def test_a_non_finite_spec_value_is_refused_by_run_spec(tmp_path, caplog):
    # JSON as Python writes it may hold NaN, which every bound comparison lets through
    data = json.loads(_spec("rigid_linear_00").to_json())
    data["G_m_kPa"] = float("nan")
    rc, message = run_cli(["run", "--spec", json.dumps(data), "--seed", 1, "--out", tmp_path / "run.nc"], caplog)
    assert rc == 2 and "'G_m_kPa'" in message and "finite" in message, message


def test_a_calibrated_volume_fraction_beyond_its_bound_is_refused():
    # netfem.limits.MAX_FIBER_VOLUME_FRACTION holds for the φ a calibration derives, too
    spec = replace(_spec("rigid_network_10"), fiber_volume_fraction=None)
    with pytest.raises(ConfigError, match=r"fiber_volume_fraction.*0\.3"):
        spec.with_fiber_scale({"fiber_radius_nm": 100.0, "fiber_volume_fraction": 0.6})
    assert spec.with_fiber_scale({"fiber_radius_nm": 100.0, "fiber_volume_fraction": 0.016}).fiber_volume_fraction == 0.016


def test_run_still_refuses_a_nan_memory_request(caplog):
    rc, message = run_cli(["run", "--config", REPO / "config" / "config.yaml", "--case", "rigid_linear_00",
                           "--seed", 1, "--mem-mb", "nan"], caplog)
    assert rc == 2 and "--mem-mb must be a finite number of MB > 0, got nan" in message


# ----------------------------------------------------------------------------- the commands' arguments

#: (what, arguments, the argument the message names, the bound's constant); each is refused before any file
#: is read
ARGUMENT_CASES = [
    ("pool at the seed density that ran for hours", ["pool", "--seed", 1, "--seed-density", 1e7], "--seed-density",
     "MAX_SEED_DENSITY"),
    ("pool at a NaN seed density", ["pool", "--seed", 1, "--seed-density", "nan"], "--seed-density", "MAX_SEED_DENSITY"),
    ("mesh with half the cube as cell", ["mesh", "--name", "m", "--cell-fraction", 0.5, "--n", 2, "--m", 1, "--k", 3],
     "--cell-fraction", "MAX_CELL_FRACTION"),
    ("mesh of 100 radial divisions", ["mesh", "--name", "m", "--cell-fraction", 0.1, "--n", 2, "--m", 1, "--k", 100],
     "--k", "MAX_MESH_DIVISIONS"),
    ("rve with A beyond a 32 GPa fiber", ["rve", "--pool", "missing.nc", "--F", 1.1, "--uniaxial", "--A", 2e6], "--A",
     "MAX_FIBER_A_NN"),
    ("rve with a B its solve cannot follow", ["rve", "--pool", "missing.nc", "--F", 1.1, "--uniaxial", "--B", 100],
     "--B", "MAX_FIBER_B"),
    ("rve with 5 um fibers", ["rve", "--pool", "missing.nc", "--F", 1.1, "--uniaxial", "--fiber-radius-nm", 5000],
     "--fiber-radius-nm", "MAX_FIBER_RADIUS_NM"),
    ("rve with phi 0.4 typed for 0.04",
     ["rve", "--pool", "missing.nc", "--F", 1.1, "--uniaxial", "--fiber-volume-fraction", 0.4],
     "--fiber-volume-fraction", "MAX_FIBER_VOLUME_FRACTION"),
    ("rve stretched 11 for 1.1", ["rve", "--pool", "missing.nc", "--F", 11, "--uniaxial"], "--F", "MAX_FINAL_STRETCH"),
    ("rve with F11 = 3", ["rve", "--pool", "missing.nc", "--F", 3, 1, 1], "--F", "MAX_FINAL_STRETCH"),
    ("rve in 5000 steps", ["rve", "--pool", "missing.nc", "--F", 1.1, "--uniaxial", "--steps", 5000], "--steps",
     "MAX_LOAD_STEPS"),
    ("calibrate to a target in Pa",
     ["calibrate", "--runs", "missing.nc", "--target-kPa", 1e4, "--at-strain", 0.1, "--out", "c.json"],
     "--target-kPa", "MAX_CALIBRATION_TARGET_KPA"),
    ("calibrate at 150 % strain",
     ["calibrate", "--runs", "missing.nc", "--target-kPa", 10, "--at-strain", 1.5, "--out", "c.json"],
     "--at-strain", "MAX_FINAL_STRETCH"),
]


@pytest.mark.parametrize("what, args, argument, bound", ARGUMENT_CASES, ids=[c[0] for c in ARGUMENT_CASES])
def test_an_argument_above_its_bound_is_refused_naming_it_and_the_bound(what, args, argument, bound, tmp_path,
                                                                       caplog, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, message = run_cli(args + (["--out", "p.nc"] if args[0] == "pool" else
                                  ["--out-dir", "m"] if args[0] == "mesh" else []), caplog)
    assert rc == 2 and f"{argument} " in message and f"netfem.limits.{bound}" in message, message
    assert "missing.nc" not in message  # refused before the files are read
    assert not any(tmp_path.iterdir())  # nothing written


# ----------------------------------------------------------------------------- the pool's work estimate

def test_a_pool_estimated_to_outlast_its_runtime_is_refused_naming_both(tmp_path, caplog):
    # netfem.study.resources.POOL_SECONDS_PER_SEED (benchmarks/pool_rate.py): 200 x 4000 seeds x 200 us = 160 s
    rc, message = run_cli(["pool", "--seed", 1, "--size", 200, "--seed-density", 500, "--runtime-min", 1,
                           "--out", tmp_path / "p.nc"], caplog)
    assert rc == 2 and "estimated 2.67 min" in message and "runtime limit of 1 min (--runtime-min)" in message, message
    assert not (tmp_path / "p.nc").exists()


def test_without_runtime_min_a_pool_gets_the_pool_rule_s_runtime(tmp_path, caplog):
    # workflow/rules/networks.smk's runtime is resources.pool_runtime_min: 10 min for 100 networks; a seed box of
    # half edge 3 holds 27x the seeds: 100 x 500 x 216 x 200 us = 36 min
    rc, message = run_cli(["pool", "--seed", 1, "--size", 100, "--seed-density", 500, "--box-half", 3,
                           "--out", tmp_path / "p.nc"], caplog)
    assert rc == 2 and "estimated 36 min" in message and "runtime limit of 10 min (the network_pool rule's" in message
    assert pool_runtime_min(100) == 10 and "pool_runtime_min(POOL_SIZE)" in (
        REPO / "workflow" / "rules" / "networks.smk").read_text()


def test_the_paper_s_pools_are_well_within_their_runtime():
    # density 21, 100 networks: ~3 s against the rule's 10 min; the largest pool at the largest density too
    assert check_pool_runtime(100, 21.0, 1.0) == pytest.approx(100 * 168 * 200e-6)
    assert pool_seconds_estimate(limits.MAX_POOL_SIZE, limits.MAX_SEED_DENSITY, 1.0) < 60 * pool_runtime_min(
        limits.MAX_POOL_SIZE)


# ----------------------------------------------------------------------------- JSON without NaN or Infinity

def test_print_json_writes_non_finite_numbers_as_null_and_names_them(capsys):
    print_json({"a": float("inf"), "b": [1.0, float("nan")], "c": {"d": -float("inf")}, "e": 2})
    text = capsys.readouterr().out
    assert "Infinity" not in text and "NaN" not in text
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    assert data == {"a": None, "b": [1.0, None], "c": {"d": None}, "e": 2,
                    NON_FINITE_KEY: ["a", "b.1", "c.d"]}
    assert finite_json([1.0, 2.0]) == ([1.0, 2.0], [])  # finite documents are unchanged, with no key


def test_rve_json_of_an_unstretched_uniaxial_network_is_strict_json(tmp_path, caplog, capsys):
    # F11 = 1: no strain, so the apparent Poisson ratios are 0/0
    pool = tmp_path / "p.nc"
    assert run_cli(["pool", "--seed", 1, "--size", 1, "--seed-density", 7, "--out", pool], caplog)[0] == 0
    capsys.readouterr()
    assert run_cli(["rve", "--pool", pool, "--F", 1.0, "--uniaxial", "--steps", 1, "--json"], caplog)[0] == 0
    data = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    assert data["poisson_ratio"] == [None, None]
    assert data[NON_FINITE_KEY] == ["poisson_ratio.0", "poisson_ratio.1"]
