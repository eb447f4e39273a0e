"""A catalogue of bad inputs — configuration, command-line arguments, damaged files — each rejected by
the `netfem` command with exit status 2 and a one-line message that names the offending key, argument
or file, before anything is written.

Every configuration case edits the paper's configuration (config/config.yaml) in one place and runs
``netfem run --config FILE --case rigid_linear_00 --seed 1``: loading the configuration is the first thing
the command does, so a rejected configuration never starts a run.
"""

import copy
import logging
from pathlib import Path

import pytest
import yaml

from netfem.cli import main as cli_main

REPO = Path(__file__).resolve().parents[1]
PAPER = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
NAN, INF = float("nan"), float("inf")


def run_cli(args, caplog) -> tuple[int, str]:
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="netfem"):
        rc = cli_main([str(a) for a in args])
    return rc, " ".join(r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR)


def _set(path: str, value):
    def change(cfg):
        *parents, last = path.split(".")
        node = cfg
        for key in parents:
            node = node.setdefault(key, {})
        node[last] = value
    return change


def _add_case(name, **case):
    def change(cfg):
        cfg["cases"][name] = case
    return change


def _sweep(**sweep):
    def change(cfg):
        cfg["sweeps"] = {"s": sweep}
    return change


CONFIG_CASES = [
    # (what, change of the paper's config, text the message must contain)
    ("unknown top-level key", _set("colour", "red"), "colour"),
    ("seeds not a list", _set("seeds", 1), "seeds"),
    ("negative seed", _set("seeds", [-1]), "seeds.0"),
    ("seed beyond int64", _set("seeds", [2 ** 64]), "seeds.0"),
    ("NaN final stretch", _set("loading.final_stretch", NAN), "loading.final_stretch"),
    ("final stretch 1 (no load)", _set("loading.final_stretch", 1.0), "loading.final_stretch"),
    ("final stretch 11 (a typo for 1.1)", _set("loading.final_stretch", 11.0), "loading.final_stretch"),
    ("zero load steps", _set("loading.n_steps", 0), "loading.n_steps"),
    ("a billion load steps", _set("loading.n_steps", 10 ** 9), "loading.n_steps"),
    ("infinite shear modulus", _set("continuum.G_m_kPa", INF), "continuum.G_m_kPa"),
    ("NaN shear modulus", _set("continuum.G_m_kPa", NAN), "continuum.G_m_kPa"),
    ("incompressible continuum nu = 0.5", _set("continuum.nu_m", 0.5), "continuum.nu_m"),
    ("NaN fiber A", _set("fiber.A_nN", NAN), "fiber.A_nN"),
    ("infinite fiber B", _set("fiber.B", INF), "fiber.B"),
    ("volume fraction 1", _set("fiber.volume_fraction", 1.0), "fiber.volume_fraction"),
    ("NaN seed density", _set("network.seed_density", NAN), "network.seed_density"),
    ("empty pools", _set("network.pool_size", 0), "network.pool_size"),
    ("a million networks per pool", _set("network.pool_size", 10 ** 6), "network.pool_size"),
    ("cell fraction beyond the mesher's 0.4", _set("meshes.cell15.cell_fraction", 0.45), "meshes.cell15.cell_fraction"),
    ("mesh divisions beyond 64", _set("resolutions.coarse.n", 100), "resolutions.coarse.n"),
    ("unknown resolution", _set("meshes.cell15.resolution", "ultra"), "meshes.cell15.resolution"),
    ("unknown matrix model", _add_case("x", matrix="steel", cell="none"), "cases.x.matrix"),
    ("case on an unknown mesh", _add_case("x", matrix="linear", cell="rigid", mesh="cell99"), "cases.x.mesh"),
    ("NaN cell bulk modulus", _add_case("x", matrix="network", cell="network", mesh="cell10", cell_pressure="bulk",
                                        K_cell_kPa=NAN), "cases.x.K_cell_kPa"),
    ("bulk cell without K", _add_case("x", matrix="network", cell="network", mesh="cell10", cell_pressure="bulk"),
     "cases.x.K_cell_kPa"),
    ("Eq. (5) without its length", _add_case("x", matrix="network", cell="rigid", mesh="cell10", eq5_correction=True),
     "cases.x.eq5_macro_length_um"),
    ("infinite Eq. (5) length", _add_case("x", matrix="network", cell="rigid", mesh="cell10", eq5_correction=True,
                                          eq5_macro_length_um=INF), "cases.x.eq5_macro_length_um"),
    ("empty request", _set("request", []), "request"),
    ("request of an unknown case", _set("request", ["nowhere"]), "request[0]"),
    ("sweep of an unknown base case", _sweep(base="nowhere", vary={"B": [2.0]}), "sweeps.s.base"),
    ("sweep over fractions whose base names an unknown mesh",
     lambda cfg: (_add_case("x", matrix="linear", cell="rigid", mesh="cell99")(cfg),
                  _sweep(base="x", vary={"cell_fraction": [0.05]})(cfg)), "cases.x.mesh"),
    ("NaN in a swept cell fraction", _sweep(base="rigid_linear_10", vary={"cell_fraction": [0.05, NAN]}),
     "sweeps.s.vary.cell_fraction.1"),
    ("NaN calibration target", _set("fiber.calibration.target_tangent_modulus_kPa", NAN),
     "fiber.calibration.target_tangent_modulus_kPa"),
    ("calibration strain between two load steps", _set("fiber.calibration.at_strain", 0.0725),
     "fiber.calibration.at_strain"),
    ("calibration on a case with a cell", _set("fiber.calibration.case", "rigid_network_10"), "fiber.calibration.case"),
]


@pytest.mark.parametrize("what, change, key", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_configuration_is_rejected_naming_the_key(what, change, key, tmp_path, caplog):
    cfg = copy.deepcopy(PAPER)
    change(cfg)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    rc, message = run_cli(["run", "--config", path, "--case", "rigid_linear_00", "--seed", 1,
                           "--out", tmp_path / "out.nc"], caplog)
    assert rc == 2, what
    assert key in message, (what, message)
    assert str(path) in message  # the file the key is in
    assert not (tmp_path / "out.nc").exists()


@pytest.mark.parametrize("text, message", [
    ("seeds: [1, 2, 3]\nseeds: [7]\n", "duplicate key 'seeds' (lines 1 and 2"),
    ("cases:\n  a: {matrix: linear, cell: none}\n  a: {matrix: neohookean, cell: none}\n", "duplicate key 'a' (lines 2 and 3"),
    ("seeds: [1\n", "not valid YAML"),
], ids=["duplicate top-level key", "a case defined twice", "not YAML"])
def test_bad_yaml_is_rejected_naming_the_file_and_lines(text, message, tmp_path, caplog):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    rc, got = run_cli(["run", "--config", path, "--case", "a", "--seed", 1], caplog)
    assert rc == 2 and message in got and str(path) in got, got


def _tiny_files(tmp_path):
    """A corrupt netCDF-looking file and a JSON that is not a calibration."""
    bad_nc = tmp_path / "broken.nc"
    bad_nc.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 64)
    bad_json = tmp_path / "fiber_scale.json"
    bad_json.write_text('{"format": "something else"}')
    return bad_nc, bad_json


def test_bad_command_line_arguments_and_files(tmp_path, caplog):
    bad_nc, bad_json = _tiny_files(tmp_path)
    spec_net = ('{"A_matrix_nN": 340.0, "B": 2.5, "cell": "none", "eq5_correction": false, "fiber_radius_nm": 100.0, '
                '"fiber_volume_fraction": 0.04, "final_stretch": 1.1, "matrix": "network", "mesh": "m", '
                '"n_steps": 2, "name": "net", "sweep": ""}')
    cases = [
        # (arguments, text the message must contain)
        (["pool", "--seed", 10 ** 20, "--size", 2, "--out", tmp_path / "p.nc"], "seed"),
        (["pool", "--seed", 1, "--size", 0, "--out", tmp_path / "p.nc"], "size"),
        (["pool", "--seed", 1, "--size", 20000, "--out", tmp_path / "p.nc"], "size"),
        (["mesh", "--name", "m", "--cell-fraction", 0.5, "--n", 2, "--m", 1, "--k", 3, "--out-dir", tmp_path],
         "cell_fraction"),
        (["mesh", "--name", "m", "--cell-fraction", 0.1, "--n", 0, "--m", 1, "--k", 3, "--out-dir", tmp_path], "n must"),
        (["run", "--spec", "not json", "--seed", 1], "not valid JSON"),
        (["run", "--config", REPO / "config" / "config.yaml", "--case", "nowhere", "--seed", 1], "unknown case 'nowhere'"),
        (["run", "--config", REPO / "config" / "config.yaml", "--case", "rigid_linear_00", "--seed", 1, "--threads", 0],
         "--threads"),
        (["run", "--spec", spec_net, "--seed", 1, "--mesh-file", tmp_path / "none.msh"], "none.msh"),
        (["run", "--config", REPO / "config" / "config.yaml", "--case", "rigid_linear_00", "--seed", 1, "--mem-mb",
          "nan"], "--mem-mb must be a finite number of MB > 0, got nan"),
        (["run", "--config", REPO / "config" / "config.yaml", "--case", "rigid_linear_00", "--seed", 1, "--mem-mb",
          -5], "--mem-mb must be a finite number of MB > 0, got -5"),
        (["rve", "--pool", bad_nc, "--F", 1.1, 0.9], "--F takes 3 numbers"),
        (["rve", "--pool", bad_nc, "--F", 1.1, 0.95, 0.95], "broken.nc"),
        (["rve", "--pool", bad_nc, "--F", 1.1, 0.95, 0.95, "--bending-scale", -0.1], "--bending-scale"),
        (["rve", "--pool", bad_nc, "--F", 1.1, 0.95, 0.95, "--bending-scale", "nan"], "--bending-scale"),
        (["rve", "--pool", bad_nc, "--F", 1.1, 0.95, 0.95, "--bending-scale", 1e4], "--bending-scale"),
        (["calibrate", "--runs", bad_nc, "--target-kPa", 10, "--at-strain", 0.1, "--out", tmp_path / "c.json"],
         "broken.nc"),
        (["calibrate", "--runs", tmp_path / "missing.nc", "--target-kPa", 10, "--at-strain", 0.1, "--out",
          tmp_path / "c.json"], "missing.nc"),
        (["stats", "--study", tmp_path / "missing_study.nc", "--out-dir", tmp_path / "stats"], "missing_study.nc"),
        (["claims", "--study", tmp_path / "missing_study.nc", "--out", tmp_path / "claims.md"], "missing_study.nc"),
    ]
    for args, text in cases:
        rc, message = run_cli(args, caplog)
        assert rc == 2 and text in message, (args, rc, message)
    assert not (tmp_path / "p.nc").exists() and not (tmp_path / "c.json").exists()
    assert not (tmp_path / "claims.md").exists() and not (tmp_path / "stats").exists()


def test_a_corrupt_calibration_file_is_named(tmp_path):
    from netfem.study.calibration import read_fiber_scale

    _, bad_json = _tiny_files(tmp_path)
    with pytest.raises(ValueError, match="fiber_scale.json"):
        read_fiber_scale(bad_json)
