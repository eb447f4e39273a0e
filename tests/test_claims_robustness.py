"""How each verdict depends on the calibration target and on the seed (netfem.analysis.robustness), on
hand-built study datasets with known answers."""

import numpy as np
import pytest
import xarray as xr

from netfem.analysis import claims
from netfem.analysis.claims import NOT_REPRODUCED, REPRODUCED
from netfem.analysis.robustness import (scaled_study, seed_only, seed_verdicts, sensitivity_markdown,
                                        target_sensitivity)

# σ11 at the final step (kPa) of the rigid-cell cases at 0, 5, 10, 15 %: the calibrated study's values
NETWORK = [0.36, 0.58, 0.96, 1.56]
LINEAR = [1.09, 1.21, 1.35, 1.52]


def _study(network=NETWORK, linear=LINEAR, network_seeds=None):
    """Network (3 seeds, each the value of ``network`` unless ``network_seeds`` gives them) and linear (one run)
    rigid-cell cases at 0-15 %; σ11 in kPa, ν* unitless."""
    fractions = [0.0, 0.05, 0.10, 0.15]
    names = [f"net_{k}" for k in range(4)] + [f"lin_{k}" for k in range(4)]
    s11 = np.zeros((8, 3, 2))
    for k in range(4):
        s11[k, :, 1] = network_seeds[k] if network_seeds is not None else network[k]
        s11[4 + k, 0, 1] = linear[k]
    has_run = np.zeros((8, 3), bool)
    has_run[:4] = True
    has_run[4:, 0] = True
    return xr.Dataset(
        {"composite_stress_11": (("case", "seed", "step"), s11, {"units": "kPa"}),
         "composite_poisson_ratio": (("case", "seed", "step"), np.full((8, 3, 2), 0.3), {"units": "1"}),
         "has_run": (("case", "seed"), has_run)},
        coords={"case": names, "seed": [1, 2, 3], "step": [0, 1],
                "matrix": ("case", np.array(["network"] * 4 + ["linear"] * 4, dtype=object)),
                "cell_model": ("case", np.array(["none", "rigid", "rigid", "rigid"] * 2, dtype=object)),
                "cell_fraction": ("case", fractions * 2)})


def _only(key):
    return lambda ds, keys=None: claims._evaluate(ds, [key])


def test_scaling_touches_network_stresses_only():
    ds = _study()
    out = scaled_study(ds, 2.0)
    np.testing.assert_array_equal(out["composite_stress_11"].values[:4], 2.0 * ds["composite_stress_11"].values[:4])
    np.testing.assert_array_equal(out["composite_stress_11"].values[4:], ds["composite_stress_11"].values[4:])
    np.testing.assert_array_equal(out["composite_poisson_ratio"].values, ds["composite_poisson_ratio"].values)
    np.testing.assert_array_equal(ds["composite_stress_11"].values[0, :, 1], 0.36)      # the input is not changed
    with pytest.raises(ValueError, match="scale factor"):
        scaled_study(ds, 0.0)


def test_network_below_continuum_holds_between_two_known_targets():
    # network below the linear matrix at 0-10 %, above it at 15 %: with every network stress × s = T/10, it holds
    # while s · 0.96 < 1.35 (also 0.58 s < 1.21, 0.36 s < 1.09: weaker) and s · 1.56 > 1.52, i.e. for
    # T in (10 · 1.52/1.56, 10 · 1.35/0.96) = (9.7436, 14.0625) kPa
    lo, hi = 10 * 1.52 / 1.56, 10 * 1.35 / 0.96
    rows = target_sensitivity(_study(), _only("network_vs_continuum"))
    (row,) = rows
    assert row["key"] == "network_vs_continuum" and row["verdict"] == REPRODUCED
    (a0, b0, v0), (a1, b1, v1), (a2, b2, v2) = row["segments"]
    assert (a0, v0, v1, v2, b2) == (5.0, NOT_REPRODUCED, REPRODUCED, NOT_REPRODUCED, 20.0)
    # each boundary is the first target of the new verdict, within 0.001 kPa above the exact crossing
    assert lo < b0 <= lo + 1e-3 and b0 == a1
    assert hi < b1 <= hi + 1e-3 and b1 == a2
    md = sensitivity_markdown([{**row, "section": "3.1"}])
    assert "| 3.1 | " in md and f"reproduced for {a1:.3f}-{b1:.3f}" in md


def test_a_scale_free_verdict_is_not_listed():
    # the network's σ11 strictly rising with the fraction does not depend on its scale
    assert target_sensitivity(_study(), _only("stress_rises")) == []
    assert "No verdict changes between 5 and 20 kPa." in sensitivity_markdown([])


def test_a_verdict_that_flips_between_seeds_is_named():
    # seed 3's network is stiffer: 15 % σ11 1.56, 1.56, 1.40 (mean 1.507 < 1.52): the mean verdict is "not
    # reproduced"; seeds 1 and 2 alone reproduce it, seed 3 alone does not
    by_seed = [[v] * 3 for v in NETWORK]
    by_seed[3] = [1.58, 1.58, 1.36]
    ds = _study(network_seeds=by_seed)
    flips = seed_verdicts(ds, _only("network_vs_continuum"))
    assert flips == {"network_vs_continuum": {1: REPRODUCED, 2: REPRODUCED, 3: NOT_REPRODUCED}}
    # the continuum cases keep their one run when a seed is taken alone
    alone = seed_only(ds, 2)
    assert alone["has_run"].sel(case="lin_3").values.tolist() == [True, False, False]
    assert alone["has_run"].sel(case="net_3").values.tolist() == [False, False, True]
    # evaluate_claims says so in the row
    row = next(r for r in claims.evaluate_claims(ds) if r["key"] == "network_vs_continuum")
    assert row["verdict"] == NOT_REPRODUCED
    assert row["measured"].endswith("The verdict differs between the seeds, each evaluated alone: 1: reproduced, "
                                    "2: reproduced, 3: not reproduced")
    # and a study whose seeds agree has no such sentence
    row = next(r for r in claims.evaluate_claims(_study()) if r["key"] == "network_vs_continuum")
    assert "differs between the seeds" not in row["measured"]
