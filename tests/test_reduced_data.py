"""The reduced study data (netfem.analysis.reduced) keeps exactly what the analysis reads, bit for bit."""

import numpy as np
import xarray as xr

from netfem.analysis.reduced import reduce_run, reduce_study


def _study():
    # 2 cases × 2 seeds × 3 steps × 4 elements; case 0 has a cell in elements 2, 3, case 1 none
    rng = np.random.default_rng(0)
    field = rng.random((2, 2, 3, 4))
    region = np.array([[0, 0, 1, 1], [0, 0, 0, 0]], dtype=np.int8)
    return xr.Dataset({"element_stress_11": (("case", "seed", "step", "element"), field, {"units": "kPa"}),
                       "composite_stress_11": (("case", "seed", "step"), rng.random((2, 2, 3))),
                       "element_region": (("case", "element"), region)},
                      coords={"case": ["a", "b"], "seed": [1, 2], "step": [0, 1, 2]}, attrs={"title": "t"})


def test_element_fields_keep_the_final_step_and_the_cells_every_step():
    ds = _study()
    out = reduce_study(ds)
    full, kept = ds["element_stress_11"].values, out["element_stress_11"].values
    np.testing.assert_array_equal(kept[:, :, -1], full[:, :, -1])            # every element at the final step
    np.testing.assert_array_equal(kept[0, :, :, 2:], full[0, :, :, 2:])      # the cell's elements at every step
    assert np.isnan(kept[0, :, :-1, :2]).all() and np.isnan(kept[1, :, :-1]).all()   # the rest dropped
    np.testing.assert_array_equal(out["composite_stress_11"].values, ds["composite_stress_11"].values)
    assert out.attrs["title"] == "t" and "reduced" in out.attrs and "reduced" not in ds.attrs
    assert out["element_stress_11"].attrs == ds["element_stress_11"].attrs
    assert np.isfinite(ds["element_stress_11"].values).all()                 # the input is not changed


def test_a_run_keeps_geometry_snapshots_and_the_final_displacement():
    u = np.arange(2 * 3 * 3, dtype=float).reshape(3, 2, 3)                  # (step, node, i)
    run = xr.Dataset({"displacement": (("step", "node", "i"), u), "reference_coordinates": (("node", "i"), u[0]),
                      "gauss_stress": (("step", "element", "gauss_point"), np.ones((3, 1, 8)))},
                     attrs={"case": "a"})
    out = reduce_run(run)
    # the reduced file names the run it stands for (the figures check it against the study's record)
    from netfem.analysis.dataset import REDUCED_FROM_ATTR
    from netfem.provenance import content_sha256

    assert "gauss_stress" not in out and out.attrs == {"case": "a", REDUCED_FROM_ATTR: content_sha256(run)}
    np.testing.assert_array_equal(out["displacement"].values[-1], u[-1])
    assert np.isnan(out["displacement"].values[:-1]).all()
    np.testing.assert_array_equal(out["reference_coordinates"].values, u[0])
