"""The per-stiffness-ratio pressure-model comparison shared by the deformable-cell claims (and the
cell-fraction trend shared by the rigid-cell ones), on a hand-built study dataset.

Every expected value below is read off the arrays in ``_study`` by hand."""

import numpy as np
import pytest
import xarray as xr

from netfem.analysis.claims import (NOT_REPRODUCED, NOT_RUN, REPRODUCED, Verdict, _fraction_trend, _mean_final,
                                    _pressure_groups, _pressure_widens_cell, _ratio_parts, _verdict)

NAN = np.nan
# case: (cell_model, pressure_model, stiffness_ratio, mesh, cell_fraction,
#        has_run per seed, final cell_dimension_ratio_3 per seed, final composite_stress_11 per seed)
CASES = {
    "stiff_comp": ("network", "none", 10.0, "m", 0.1, [True, True], [1.00, 1.02], [2.0, 2.0]),
    # a rigid cell at ratio 10 after stiff_comp: would overwrite it if rigid cells were grouped
    "rigid_10": ("rigid", "none", 10.0, "m", 0.1, [True, True], [9.0, 9.0], [3.0, 5.0]),
    "stiff_inc": ("network", "incompressible", 10.0, "m", 0.1, [True, True], [1.04, 1.06], [2.0, 2.0]),
    # seed 2 not run (its value must not enter the mean)
    "soft_comp": ("network", "none", 0.1, "m", 0.1, [True, False], [1.10, 7.0], [2.0, 2.0]),
    "soft_inc": ("network", "incompressible", 0.1, "m", 0.1, [True, True], [1.00, 1.00], [2.0, 2.0]),
    "soft_bulk": ("network", "bulk", 0.1, "m", 0.1, [True, True], [1.05, 1.05], [2.0, 2.0]),
    # another mesh than the first run network-cell case's: would overwrite stiff_inc if grouped
    "fine_inc": ("network", "incompressible", 10.0, "fine", 0.1, [True, True], [2.0, 2.0], [2.0, 2.0]),
    # never run: ratio 1 has no group at all
    "unrun_inc": ("network", "incompressible", 1.0, "m", 0.1, [False, False], [NAN, NAN], [NAN, NAN]),
    "unrun_comp": ("network", "none", 1.0, "m", 0.1, [False, False], [NAN, NAN], [NAN, NAN]),
    "no_cell": ("none", "none", NAN, "m", 0.0, [True, True], [NAN, NAN], [1.0, 1.5]),
}


def _study(cases=CASES):
    names = list(cases)
    col = lambda i: [cases[c][i] for c in names]

    def steps(finals):  # (case, seed, step): step 0 is 0, step 1 holds the final value
        f = np.array(finals, dtype=float)
        return np.stack([np.zeros_like(f), f], axis=-1)

    return xr.Dataset(
        {"cell_dimension_ratio_3": (("case", "seed", "step"), steps(col(6))),
         "composite_stress_11": (("case", "seed", "step"), steps(col(7))),
         "has_run": (("case", "seed"), np.array(col(5)))},
        coords={"case": names, "seed": [1, 2], "step": [0, 1],
                "matrix": ("case", np.array(["network"] * len(names), dtype=object)),
                "cell_model": ("case", np.array(col(0), dtype=object)),
                "pressure_model": ("case", np.array(col(1), dtype=object)),
                "stiffness_ratio": ("case", col(2)),
                "mesh": ("case", np.array(col(3), dtype=object)),
                "cell_fraction": ("case", col(4))})


def test_groups_are_run_network_cells_on_one_mesh_by_increasing_ratio():
    ds = _study()
    # rigid_10, fine_inc and the unrun ratio-1 cases are left out; 0.1 sorts before 10
    assert _pressure_groups(ds, ("none", "incompressible")) == [(0.1, ["soft_comp", "soft_inc"]),
                                                                (10.0, ["stiff_comp", "stiff_inc"])]
    # only ratio 0.1 has all three pressure models
    assert _pressure_groups(ds, ("none", "bulk", "incompressible")) == [(0.1, ["soft_comp", "soft_bulk", "soft_inc"])]
    assert _pressure_groups(ds, ("none",)) == [(0.1, ["soft_comp"]), (10.0, ["stiff_comp"])]


def test_group_values_are_final_step_means_over_run_seeds():
    ds = _study()
    rows = _pressure_groups(ds, ("none", "incompressible"), lambda c: _mean_final(ds, c, "cell_dimension_ratio_3"))
    # soft_comp: seed 1 only -> 1.10; soft_inc: (1.00 + 1.00)/2; stiff_comp: (1.00 + 1.02)/2; stiff_inc: (1.04 + 1.06)/2
    assert [r for r, _ in rows] == [0.1, 10.0]
    assert rows[0][1] == pytest.approx([1.10, 1.00], rel=1e-12)
    assert rows[1][1] == pytest.approx([1.01, 1.05], rel=1e-12)


def test_ratio_parts_and_verdict():
    rows = [(0.1, [1.10, 1.00]), (10.0, [1.01, 1.05])]
    parts, flags = _ratio_parts(rows, lambda a, b: f": {a:.4f} → {b:.4f}", lambda a, b: b > a)
    assert parts == ["A_cell/A_matrix = 0.1: 1.1000 → 1.0000", "A_cell/A_matrix = 10: 1.0100 → 1.0500"]
    assert flags == [False, True]
    assert _verdict(parts, flags, "x", "t", prefix="p: ") == Verdict(NOT_REPRODUCED, "p: " + "; ".join(parts), "t")
    assert _verdict(parts[1:], flags[1:], "x", "t").verdict == REPRODUCED
    assert _verdict([], [], "pair of things", "t") == Verdict(NOT_RUN, "the study holds no pair of things", "")


def test_pressure_widens_cell_on_the_hand_built_study():
    v = _pressure_widens_cell(_study())
    # ratio 0.1: 1.10 -> 1.00 (narrower with pressure), ratio 10: 1.01 -> 1.05 (wider)
    assert v == Verdict(NOT_REPRODUCED, "cell/composite dimension in direction 3 at the final step: "
                        "A_cell/A_matrix = 0.1: 1.1000 → 1.0000; A_cell/A_matrix = 10: 1.0100 → 1.0500",
                        "larger with pressure for every stiffness ratio")
    # without any incompressible case there is no pair to compare
    only_comp = {c: row for c, row in CASES.items() if row[1] != "incompressible"}
    assert _pressure_widens_cell(_study(only_comp)).verdict == NOT_RUN


def test_fraction_trend_over_rigid_and_cell_free_cases():
    ds = _study()
    # network matrix: no_cell (0 %) final mean (1.0 + 1.5)/2 = 1.25, rigid_10 (10 %) (3.0 + 5.0)/2 = 4.0;
    # the network-cell cases are neither rigid nor cell-free; the linear matrix has no case and is skipped
    parts, flags = _fraction_trend(ds, ("linear", "network"), "composite_stress_11", True, " kPa")
    assert parts == ["network: 0 %: 1.25 kPa, 10 %: 4 kPa"] and flags == [True]
    assert _fraction_trend(ds, ("network",), "composite_stress_11", increasing=False)[1] == [False]


def test_cell_mean_over_cell_elements_of_run_seeds_or_of_every_seed():
    from netfem.analysis.claims import _cell_mean

    # one case, 2 seeds (seed 2 not run but holding numbers), 2 steps, 3 elements of which 1 and 2 are cell
    final = np.array([[9.0, 1.0, 3.0],       # seed 1: cell elements 1.0, 3.0
                      [9.0, 5.0, NAN]])      # seed 2: cell elements 5.0, NaN (skipped)
    ds = xr.Dataset({"element_stress_11": (("case", "seed", "step", "element"),
                                           np.stack([np.zeros_like(final), final], axis=-2)[None]),
                     "element_region": (("case", "element"), np.array([[0, 1, 1]], dtype=np.int8)),
                     "has_run": (("case", "seed"), np.array([[True, False]]))},
                    coords={"case": ["c"], "seed": [1, 2], "step": [0, 1], "element": [0, 1, 2]})
    assert _cell_mean(ds, "c", "element_stress_11") == pytest.approx(2.0, rel=1e-12)                   # (1 + 3)/2
    assert _cell_mean(ds, "c", "element_stress_11", runs_only=False) == pytest.approx(3.0, rel=1e-12)  # (1 + 3 + 5)/3
