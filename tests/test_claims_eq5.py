"""The Eq. (5) effect table (beyond the paper) and the paper-case filter, on a hand-built study dataset."""

import numpy as np
import pytest
import xarray as xr

from netfem.analysis.claims import eq5_effect_rows, eq5_markdown
from netfem.analysis.dataset import paper_cases


def _study():
    """Cases a (no correction), a_eq5 (its corrected twin), b (different pressure model, corrected-free).
    a_eq5 ran only seed 1, so only seed 1 enters the comparison."""
    cases = ["a", "a_eq5", "b"]
    s11 = np.array([[[0.0, 1.0], [0.0, 2.0]],      # a: final 1.0 (seed 1), 2.0 (seed 2)
                    [[0.0, 1.1], [np.nan, np.nan]],  # a_eq5: final 1.1 (seed 1), not run (seed 2)
                    [[0.0, 3.0], [0.0, 3.0]]])
    nu = np.array([[[0.5, 0.6], [0.5, 0.7]],
                   [[0.5, 0.54], [np.nan, np.nan]],
                   [[0.5, 0.4], [0.5, 0.4]]])
    return xr.Dataset(
        {"composite_stress_11": (("case", "seed", "step"), s11),
         "composite_poisson_ratio": (("case", "seed", "step"), nu),
         "has_run": (("case", "seed"), np.array([[True, True], [True, False], [True, True]]))},
        coords={"case": cases, "seed": [1, 2], "step": [0, 1],
                "matrix": ("case", np.array(["network"] * 3, dtype=object)),
                "cell_model": ("case", np.array(["network"] * 3, dtype=object)),
                "pressure_model": ("case", np.array(["none", "none", "incompressible"], dtype=object)),
                "stiffness_ratio": ("case", [1.0, 1.0, 1.0]),
                "cell_fraction": ("case", [0.1, 0.1, 0.1]),
                "K_cell_kPa": ("case", [np.nan, np.nan, np.nan]),
                "eq5_correction": ("case", [False, True, False]),
                "eq5_macro_length_um": ("case", [np.nan, 5.0, np.nan]),
                "sweep": ("case", np.array(["", "", ""], dtype=object))})


def test_eq5_rows_pair_each_corrected_case_with_its_twin_on_common_seeds():
    rows = eq5_effect_rows(_study())
    assert len(rows) == 1
    r = rows[0]
    assert (r["case"], r["reference"], r["seeds"]) == ("a_eq5", "a", 1)
    # seed 1 only: (1.1 - 1.0) / 1.0 and (0.54 - 0.6) / 0.6
    assert r["sigma11_rel_change"] == pytest.approx(0.1, rel=1e-12)
    assert r["nu_rel_change"] == pytest.approx(-0.1, rel=1e-12)
    text = eq5_markdown(rows)
    assert "| a_eq5 | 5 | a | 1 |" in text and "+10.00 %" in text and "-10.00 %" in text


def test_no_twin_or_no_corrected_case_gives_no_rows():
    ds = _study()
    assert eq5_markdown(eq5_effect_rows(ds.sel(case=["a", "b"]))) == ""
    # the twin differs in a coordinate: no pair
    ds2 = ds.assign_coords(cell_fraction=("case", [0.1, 0.15, 0.1]))
    assert eq5_effect_rows(ds2) == []


def test_paper_cases_drop_corrected_and_sweep_cases():
    ds = _study().assign_coords(sweep=("case", np.array(["", "", "fraction"], dtype=object)))
    assert list(paper_cases(ds)["case"].values) == ["a"]
