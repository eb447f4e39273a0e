"""A run → dataset on disk: documented variables, units, ParaView series, CLI, reproducibility."""


import meshio
import numpy as np
import pytest
import xarray as xr

from netfem.cli import main as cli_main
from netfem.mesh.box import box_mesh
from netfem.study.cases import CaseSpec
from netfem.study.output import PER_STEP, VARIABLES
from netfem.study.run import run_case, run_to_files

BASE = dict(final_stretch=1.10, n_steps=4, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, fiber_volume_fraction=0.04)
MESHED = ["displacement", "gauss_stress", "reference_coordinates", "connectivity", "element_region"]
SCALARS = ["E_tangent_kPa", "E_secant_kPa", "cell_volume_fraction", "run_time_s"]


def tiny_mesh():
    return box_mesh((3, 3, 3), distortion=0.1, seed=31, cell_radius=0.45, name="tiny")


def test_meshed_run_writes_the_documented_dataset_and_paraview_series(tmp_path):
    spec = CaseSpec(name="rigid_neohookean_tiny", matrix="neohookean", cell="rigid", mesh="tiny", **BASE)
    mesh = tiny_mesh()
    out = tmp_path / "runs" / spec.name / "seed-1.nc"
    written = run_to_files(spec, 1, out, mesh=mesh)
    assert written == [out, out.with_suffix(".xdmf")]
    ds = xr.open_dataset(out)
    for name in PER_STEP + SCALARS + MESHED:
        assert name in ds, name
        assert ds[name].attrs["units"] == VARIABLES[name][0] and ds[name].attrs["long_name"]
    assert ds.composite_stress_11.attrs["units"] == "kPa" and ds.gauss_stress.attrs["units"] == "kPa"
    assert dict(ds.sizes) == {"step": 5, "node": mesh.n_nodes, "element": mesh.n_elements, "gauss_point": 8,
                              "i": 3, "j": 3, "element_node": 8}
    assert ds.gauss_stress.dims == ("step", "element", "gauss_point", "i", "j")
    assert ds.displacement.dims == ("step", "node", "i")
    np.testing.assert_allclose(ds.applied_stretch.values, [1.0, 1.025, 1.05, 1.075, 1.1])
    assert np.isnan(ds.composite_poisson_ratio.values[0])  # documented: undefined at zero strain
    assert CaseSpec.from_json(ds.attrs["case_spec"]) == spec.canonical()
    assert ds.attrs["seed"] == 1 and ds.attrs["mesh_name"] == "tiny" and ds.attrs["netfem_version"]
    # Cauchy σ11 = x1-face force / current face area (documented definition)
    np.testing.assert_allclose(ds.composite_stress_11, ds.reaction_force_1 / ds.x1_face_area, rtol=1e-14)
    # ParaView series: one time per step, displacement point data and cell data
    with meshio.xdmf.TimeSeriesReader(str(out.with_suffix(".xdmf"))) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == 5
        t, point_data, cell_data = reader.read_data(4)
    np.testing.assert_allclose(point_data["displacement"], ds.displacement.values[4], rtol=1e-6, atol=1e-12)
    assert {"cauchy_stress", "cauchy_stress_11", "region"} <= set(cell_data)
    ds.close()


def test_same_inputs_give_identical_arrays():
    spec = CaseSpec(name="rigid_linear_tiny", matrix="linear", cell="rigid", mesh="tiny", **BASE)
    a = run_case(spec, 1, mesh=tiny_mesh())
    b = run_case(spec, 1, mesh=tiny_mesh())
    for name in a.data_vars:
        if name not in ("step_time_s", "run_time_s"):
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_cli_runs_a_spec_and_refuses_bad_cases(tmp_path, capsys):
    spec = CaseSpec(name="rigid_neohookean_00", matrix="neohookean", cell="none", mesh=None,
                    **{**BASE, "n_steps": 2})
    out = tmp_path / "seed-1.nc"
    assert cli_main(["run", "--spec", spec.to_json(), "--seed", "1", "--out", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert ds.sizes["step"] == 3 and "element" not in ds.dims
    ds.close()
    net = CaseSpec(name="rigid_network_05", matrix="network", cell="rigid", mesh="cell05", **BASE)
    assert cli_main(["run", "--spec", net.to_json(), "--seed", "1", "--out", str(tmp_path / "n.nc")]) == 2
    meshed = CaseSpec(name="rigid_linear_05", matrix="linear", cell="rigid", mesh="cell05", **BASE)
    assert cli_main(["run", "--spec", meshed.to_json(), "--seed", "1", "--out", str(tmp_path / "m.nc")]) == 2
    assert cli_main(["run", "--spec", meshed.to_json(), "--seed", "1", "--mesh-file", str(tmp_path / "none.msh"),
                     "--out", str(tmp_path / "m.nc")]) == 2
    assert not (tmp_path / "n.nc").exists() and not (tmp_path / "m.nc").exists()


def test_cli_with_config_resolves_case_and_mesh(tmp_path):
    # `netfem run --config ... --case ...` with a tiny gmsh mesh written where the config points
    from netfem.mesh.io import write_mesh
    from netfem.mesh.sphere_in_box import build_cell_mesh

    write_mesh(build_cell_mesh("cell10", 0.10, 2, 1, 2), tmp_path / "meshes" / "cell10.msh")
    cfg = (tmp_path / "config.yaml")
    cfg.write_text(
        "seeds: [7]\nloading: {final_stretch: 1.02, n_steps: 2}\n"
        "meshes: {cell10: {cell_fraction: 0.10, resolution: coarse}}\n"
        "resolutions: {coarse: {n: 2, m: 1, k: 2}}\n"
        "cases: {rigid_linear_10: {matrix: linear, cell: rigid, mesh: cell10}}\n"
    )
    rc = cli_main(["run", "--config", str(cfg), "--case", "rigid_linear_10", "--seed", "7",
                   "--results", str(tmp_path)])
    assert rc == 0
    ds = xr.open_dataset(tmp_path / "runs" / "rigid_linear_10" / "seed-7.nc")
    assert ds.attrs["mesh_name"] == "cell10" and ds.sizes["step"] == 3
    assert 0.09 < float(ds.cell_volume_fraction) < 0.11
    ds.close()
    assert cli_main(["run", "--config", str(cfg), "--case", "nope", "--seed", "7", "--results", str(tmp_path)]) == 2
