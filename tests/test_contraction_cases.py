"""A contracting cell as a case of a configuration: the keys, their checks, the spec, the far-field mesh, and
runs of the continuum cases through `run_case` against Lamé's closed forms (netfem.theory.lame):

* a rigid cell contracting by ε_c (u = −ε_c X on its nodes): V/V0 = (1 − ε_c)³ exactly (every cell node moves
  by the same similarity), and the matrix's radial traction on the cell σ_rr(a) = 3K A − 4μ B/a³ of the shell
  a ≤ r ≤ b. The traction is measured from the reaction forces, an integral of the stress that converges like
  the energy, at order 2 in h (measured: 4.4 %, 1.1 %, 0.28 % at n, k = 2, 4; 4, 8; 8, 16), not at the order 1 of
  pointwise stresses of trilinear elements;
* a Hookean cell with an active stress T_a: the cell's uniform strain α of the closed form, so its radial
  contraction 1 − (V/V0)^(1/3) = −α + O(α²) (α ≈ −0.022 here: the O(α²) term is 0.02 α, below the mesh's error,
  measured 5.5 %, 1.4 %, 0.36 % at n, m, k = 2, 1, 4; 4, 2, 8; 8, 4, 16, order 2: the faceted sphere's volume).
"""

import copy
import json
import math
from dataclasses import replace

import numpy as np
import pytest
import yaml

from netfem.mesh.radial import large_box_mesh, shell_mesh
from netfem.study.cases import CaseSpec, case_spec, mesh_spec
from netfem.study.config import ConfigError, validate_config
from netfem.study.run import run_case
from netfem.theory.lame import active_cell, moduli, rigid_contraction

G_M, NU_M = 4.2, 0.3
K_M, MU_M = moduli(G_M, NU_M)


def _config(**cases) -> dict:
    base = {
        "seeds": [1], "loading": {"n_steps": 2, "final_stretch": 1.1},
        "resolutions": {"r": {"n": 2, "m": 1, "k": 6}},
        "meshes": {"far": {"geometry": "large_box", "box_ratio": 15.0, "resolution": "r"},
                   "cell10": {"cell_fraction": 0.1, "resolution": "r"}},
        "cases": {"rigid_in": {"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction",
                               "contraction": 0.02},
                  "active": {"matrix": "linear", "cell": "hookean", "mesh": "far", "loading": "active_cell",
                             "active_stress_kPa": 0.5, "G_cell_kPa": 1.0, "nu_cell": 0.3, "outer": "free"}},
    }
    base["cases"].update(cases)
    return base


def test_a_contraction_configuration_validates_and_resolves():
    config = validate_config(_config())
    spec = case_spec(config, "rigid_in")
    assert (spec.loading, spec.contraction, spec.outer) == ("cell_contraction", 0.02, "fixed")
    active = case_spec(config, "active")
    assert (active.active_stress_kPa, active.G_cell_kPa, active.nu_cell, active.outer) == (0.5, 1.0, 0.3, "free")
    m = mesh_spec(config, "far")
    assert m.geometry == "large_box" and m.cell_fraction == pytest.approx(math.pi / 6 / 15.0**3)


def test_a_uniaxial_spec_keeps_the_identity_it_had_before_loadings_were_named():
    """The spec JSON is the runs' identity (Snakemake reruns on a change): the paper's cases must not move."""
    config = _config()
    config["cases"] = {"stretch": {"matrix": "linear", "cell": "rigid", "mesh": "cell10"}}   # a paper study
    config = validate_config(config)
    assert set(json.loads(case_spec(config, "stretch").to_json())) == {
        "name", "matrix", "cell", "mesh", "final_stretch", "n_steps", "sweep", "G_m_kPa", "nu_m"}


def test_a_case_newton_tolerance_is_part_of_its_identity_and_reaches_the_solver():
    """``newton_rtol`` is in the spec (Snakemake reruns the case on a change) only where it is set, so every
    case at the solver's default keeps its identity; the run records the tolerance it was solved to."""
    config = validate_config(_config(tol={**_config()["cases"]["rigid_in"], "newton_rtol": 1e-9}))
    assert "newton_rtol" not in json.loads(case_spec(config, "rigid_in").to_json())
    spec = case_spec(config, "tol")
    assert json.loads(spec.to_json())["newton_rtol"] == 1e-9 and CaseSpec.from_json(spec.to_json()) == spec.canonical()
    ds = run_case(replace(spec, n_steps=1), 1, mesh=large_box_mesh("m", 1 / 15, 1.0, 2, 1, 3))
    assert json.loads(ds.attrs["newton_options"])["rtol"] == 1e-9


def test_a_contraction_spec_reads_its_loading_not_the_stretch_and_round_trips():
    config = validate_config(_config())
    for name in ("rigid_in", "active"):
        spec = case_spec(config, name)
        data = json.loads(spec.to_json())
        assert "final_stretch" not in data and data["loading"] == spec.loading and "outer" in data
        assert CaseSpec.from_json(spec.to_json()) == spec.canonical()


@pytest.mark.parametrize("case, key", [
    ({"matrix": "linear", "cell": "none", "mesh": "far", "loading": "cell_contraction", "contraction": 0.02},
     "cases.x.cell"),                                                      # a contraction without a cell
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction"}, "cases.x.contraction"),
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "contraction": 0.02}, "cases.x.contraction"),
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction", "contraction": 1.0},
     "cases.x.contraction"),                                               # ε_c ≥ 1: no cell left
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction", "contraction": -0.1},
     "cases.x.contraction"),
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 1.0},
     "cases.x.cell"),                                                      # an active stress needs a deformable cell
    ({"matrix": "linear", "cell": "hookean", "mesh": "far", "loading": "active_cell", "active_stress_kPa": -1.0,
      "G_cell_kPa": 1.0, "nu_cell": 0.3}, "cases.x.active_stress_kPa"),
    ({"matrix": "linear", "cell": "hookean", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 500.0,
      "G_cell_kPa": 1.0, "nu_cell": 0.3}, "cases.x.active_stress_kPa"),    # 500 Pa typed as kPa
    ({"matrix": "linear", "cell": "hookean", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 1.0,
      "nu_cell": 0.3}, "cases.x.G_cell_kPa"),
    ({"matrix": "linear", "cell": "hookean", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 1.0,
      "G_cell_kPa": 1.0, "nu_cell": 0.5}, "cases.x.nu_cell"),
    ({"matrix": "network", "cell": "hookean", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 1.0,
      "G_cell_kPa": 1.0, "nu_cell": 0.3}, "cases.x.cell"),
    ({"matrix": "network", "cell": "network", "mesh": "far", "loading": "active_cell", "active_stress_kPa": 1.0,
      "cell_pressure": "incompressible"}, "cases.x.cell_pressure"),
    ({"matrix": "linear", "cell": "rigid", "mesh": "cell10", "outer": "free"}, "cases.x.outer"),
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction", "contraction": 0.02,
      "newton_rtol": 1e-13}, "cases.x.newton_rtol"),                      # below the solver's round-off floor
    ({"matrix": "linear", "cell": "rigid", "mesh": "far", "loading": "cell_contraction", "contraction": 0.02,
      "newton_rtol": 1e-5}, "cases.x.newton_rtol"),                       # no longer a converged state
], ids=["no cell", "no contraction", "contraction on a stretch", "contraction 1", "negative contraction",
        "active rigid cell", "negative T_a", "T_a 500 kPa", "hookean without G", "hookean nu 0.5",
        "hookean cell in a network", "active and incompressible", "outer on a stretch", "newton_rtol 1e-13",
        "newton_rtol 1e-5"])
def test_a_bad_contraction_case_is_refused_naming_the_key(case, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate_config(_config(x=case))


def test_a_study_mixing_stretched_and_contracting_cases_is_refused_naming_them():
    """A study is the paper's (every case stretched) or a contraction study (none): each kind has its own analysis."""
    from netfem.study.config import study_kind

    assert study_kind(validate_config(_config())) == "contraction"
    stretch = {"matrix": "linear", "cell": "rigid", "mesh": "cell10"}
    with pytest.raises(ConfigError, match=r"cases stretch are stretched uniaxially.*cases rigid_in, active load"):
        validate_config(_config(stretch=stretch))


def test_nan_active_stress_is_refused():
    with pytest.raises(ConfigError, match=r"cases\.active\.active_stress_kPa"):
        config = _config()
        config["cases"]["active"]["active_stress_kPa"] = float("nan")
        validate_config(config)


@pytest.mark.parametrize("mesh, key", [
    ({"geometry": "large_box", "resolution": "r"}, "meshes.m.box_ratio"),
    ({"geometry": "large_box", "box_ratio": 15.0, "cell_fraction": 0.1, "resolution": "r"}, "meshes.m.cell_fraction"),
    ({"geometry": "large_box", "box_ratio": 10.0, "resolution": "r"}, "meshes.m.box_ratio"),   # below 15: no far field
    ({"resolution": "r"}, "meshes.m.cell_fraction"),
    ({"cell_fraction": 0.1, "box_ratio": 20.0, "resolution": "r"}, "meshes.m.box_ratio"),
], ids=["large box without its ratio", "large box with a fraction", "box ratio 10", "cell_in_box without a fraction",
        "cell_in_box with a ratio"])
def test_a_bad_mesh_is_refused_naming_the_key(mesh, key):
    config = _config()
    config["meshes"]["m"] = mesh
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate_config(config)


def test_a_fraction_sweep_of_a_case_on_a_large_box_is_refused():
    config = _config()
    config["sweeps"] = {"s": {"base": "rigid_in", "vary": {"cell_fraction": [0.05]}}}
    with pytest.raises(ConfigError, match=r"sweeps\.s\.vary\.cell_fraction.*geometry large_box"):
        validate_config(config)


def test_netfem_mesh_builds_the_far_field_box(tmp_path):
    from netfem.cli import main
    from netfem.mesh.io import read_mesh

    assert main(["mesh", "--name", "far", "--geometry", "large_box", "--box-ratio", "20", "--n", "2", "--m", "1",
                 "--k", "4", "--out-dir", str(tmp_path)]) == 0
    mesh = read_mesh(tmp_path / "far.msh")
    reference = large_box_mesh("far", 1 / 20, 1.0, 2, 1, 4)
    np.testing.assert_array_equal(mesh.nodes, reference.nodes)
    np.testing.assert_array_equal(mesh.hexes, reference.hexes)
    assert main(["mesh", "--name", "far", "--geometry", "large_box", "--box-ratio", "5", "--n", "2", "--m", "1",
                 "--k", "4", "--out-dir", str(tmp_path / "x")]) == 2   # below MIN_BOX_RATIO
    assert main(["mesh", "--name", "far", "--geometry", "large_box", "--cell-fraction", "0.1", "--n", "2", "--m",
                 "1", "--k", "4", "--out-dir", str(tmp_path / "y")]) == 2


# ------------------------------------------------------------------------------ runs against Lamé

def _spec(**kw) -> CaseSpec:
    base = dict(name="c", matrix="linear", cell="rigid", mesh="m", final_stretch=None, n_steps=2, G_m_kPa=G_M,
                nu_m=NU_M, loading="cell_contraction", contraction=0.01, outer="fixed")
    base.update(kw)
    return CaseSpec(**base)


def test_a_rigid_contracting_cell_loses_volume_as_the_cube_of_its_contraction():
    mesh = large_box_mesh("m", 1 / 15, 1.0, 2, 1, 6)
    ds = run_case(_spec(contraction=0.1), 1, mesh=mesh)
    eps = ds["applied_contraction"].values
    np.testing.assert_allclose(eps, [0.0, 0.05, 0.1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["cell_volume_ratio"].values, (1 - eps) ** 3, rtol=1e-12)
    np.testing.assert_allclose(ds["cell_radial_contraction"].values, eps, atol=1e-12)


def test_the_matrix_traction_on_a_rigid_contracting_cell_converges_to_lame():
    """Shell a = 0.2, b = 0.6, outer fixed: σ_rr(a) of the closed form; the error falls with the mesh size."""
    a, b, eps = 0.2, 0.6, 0.01
    exact = float(rigid_contraction(a, b, eps, K_M, MU_M, "fixed").sigma_rr(np.array([a * (1 + 1e-12)]))[0])
    errors = []
    for n, k in ((2, 4), (4, 8)):
        ds = run_case(_spec(contraction=eps, n_steps=1), 1, mesh=shell_mesh("m", a, b, n, 1, k))
        errors.append(abs(float(ds["cell_traction_kPa"].values[-1]) / exact - 1))
    assert exact > 0 and errors[1] < 0.02
    assert errors[1] < errors[0] / 3.0, errors      # order 2 in h: a factor 4 per halving


def test_an_active_hookean_cell_contracts_as_the_closed_form():
    """Shell a = 0.2, b = 0.6, outer free, T_a = 0.5 kPa, a Hookean cell: its uniform strain α (lame.active_cell)."""
    a, b, T_a, G_c, nu_c = 0.2, 0.6, 0.5, 1.0, 0.3
    K_c, _ = moduli(G_c, nu_c)
    alpha = active_cell(a, b, T_a, K_c, K_M, MU_M, "free").alpha
    ds = run_case(_spec(cell="hookean", loading="active_cell", contraction=None, active_stress_kPa=T_a, G_cell_kPa=G_c,
                        nu_cell=nu_c, outer="free", n_steps=1), 1, mesh=shell_mesh("m", a, b, 4, 2, 8))
    got = float(ds["cell_radial_contraction"].values[-1])
    assert alpha < 0 and got == pytest.approx(-alpha, rel=0.02)   # 1.4 % measured at this mesh


def test_contraction_cases_run_from_the_config_and_aggregate(tmp_path):
    """`netfem mesh` and `netfem run --config` as the workflow calls them; the ParaView times are the contraction
    (the load of the case); `aggregate_runs` checks and stacks the runs."""
    from netfem.analysis.dataset import aggregate_runs
    from netfem.cli import main
    from netfem.study.output import paraview_times

    config = _config()
    config["results_dir"] = str(tmp_path / "res")
    config["request"] = ["rigid_in", "active"]
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    assert main(["mesh", "--name", "far", "--geometry", "large_box", "--box-ratio", "15", "--n", "2", "--m", "1",
                 "--k", "6", "--out-dir", str(tmp_path / "res" / "meshes")]) == 0
    for case in ("rigid_in", "active"):
        assert main(["run", "--config", str(tmp_path / "c.yaml"), "--case", case, "--seed", "1"]) == 0
    import xarray as xr

    run = xr.load_dataset(tmp_path / "res" / "runs" / "rigid_in" / "seed-1.nc")
    np.testing.assert_array_equal(paraview_times(run), [0.0, 0.01, 0.02])
    assert (tmp_path / "res" / "runs" / "rigid_in" / "seed-1.xdmf").is_file()
    study = aggregate_runs(validate_config(copy.deepcopy(config)), ["rigid_in", "active"], tmp_path / "res")
    assert np.isfinite(study["cell_traction_kPa"].sel(case="rigid_in").values[0]).all()
    ratio = study["cell_volume_ratio"].sel(case="active").values[0]
    assert ratio[0] == 1.0 and np.all(np.diff(ratio) < 0)    # the active cell shrinks as T_a ramps up
