"""tools/paper_study_docs.py on a hand-built study whose before/after table is known by construction."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("paper_study_docs", REPO / "tools" / "paper_study_docs.py")
paper_study_docs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(paper_study_docs)

from netfem.analysis.findings_summary import BEGIN, END  # noqa: E402

CLAIMS = """# The paper's findings, checked

| § | finding | paper | measured here | criterion | verdict |
|---|---|---|---|---|---|
| 3.1 | Stress rises. | Fig. 2 | 1, 2 | rising | **reproduced** |
| 3.2 | Pressure lowers ν*. | Fig. 7 | 0.86 → 0.81 | lower | **not reproduced** |
"""

PHI, PHI_REF = 0.016, 0.04  # the scaling identity predicts stresses × 0.4 for the all-network cases

RECORD = {"fiber_volume_fraction": PHI, "reference_volume_fraction": PHI_REF, "fiber_radius_nm": 100.0,
          "rve_edge_um": 9.35, "rve_edge_reference_um": 5.91, "reference_case": "rigid_network_00",
          "at_strain": 0.1, "reference_tangent_modulus_mean_kPa": 25.0, "reference_tangent_modulus_sd_kPa": 1.0,
          "reference_tangent_modulus_kPa": {"1": 24.0, "2": 26.0}, "target_tangent_modulus_kPa": 10.0}

BEFORE = """| case | σ11 at 10 % (kPa), mean ± 95 % CI | ν* at 10 %, mean ± 95 % CI | E tangent at 10 % (kPa) | n |
|---|---|---|---|---|
| rigid_network_00 | 1.0 ± 0.1 | 0.86 ± 0.01 | 25.0 | 2 |
| cell_equal_bulk | 2.0 ± 0.1 | 0.85 ± 0.01 | 25.0 | 2 |
| rigid_linear_00 | 1.092 | 0.3 | 10.92 | 1 |
"""


def _study() -> xr.Dataset:
    """Five cases × two seeds × steps 0-2: an all-network case scaled by exactly φ / φ_ref; a bulk-modulus cell
    (K_c in kPa: not predicted) whose seed 2 stopped after step 1 (NaN-padded: left out, the final step is the
    other seed's); a continuum case (one seed); an Eq. (5) case (its body force ∝ φ^1.5: not predicted) and a
    network case with a φ of its own (not calibrated: not predicted)."""
    nan = np.nan
    sigma = np.array([[[0.0, 0.2, 0.38], [0.0, 0.2, 0.42]],  # rigid_network_00: mean 0.4 = 0.4 × 1.0
                      [[0.0, 0.3, 0.90], [0.0, 0.5, nan]],   # cell_equal_bulk: seed 1 alone at step 2
                      [[0.0, 0.5, 1.092], [nan, nan, nan]],  # rigid_linear_00, seed 1 only
                      [[0.0, 0.2, 0.40], [0.0, 0.2, 0.40]],  # rigid_network_00_eq5
                      [[0.0, 0.2, 0.40], [0.0, 0.2, 0.40]]])  # rigid_network_00_phi
    nu = np.array([[[0.0, 0.8, 0.85], [0.0, 0.8, 0.87]],
                   [[0.0, 0.8, 0.84], [0.0, 0.8, nan]],
                   [[0.0, 0.3, 0.30], [nan, nan, nan]],
                   [[0.0, 0.8, 0.86], [0.0, 0.8, 0.86]],
                   [[0.0, 0.8, 0.86], [0.0, 0.8, 0.86]]])
    cases = ["rigid_network_00", "cell_equal_bulk", "rigid_linear_00", "rigid_network_00_eq5", "rigid_network_00_phi"]
    return xr.Dataset({"composite_stress_11": (("case", "seed", "step"), sigma),
                       "composite_poisson_ratio": (("case", "seed", "step"), nu),
                       "has_run": (("case", "seed"), np.isfinite(sigma[:, :, 1]))},
                      coords={"case": cases, "seed": [1, 2], "step": [0, 1, 2],
                              "matrix": ("case", ["network", "network", "linear", "network", "network"]),
                              "cell_model": ("case", ["rigid", "network", "rigid", "rigid", "rigid"]),
                              "pressure_model": ("case", ["none", "bulk", "none", "none", "none"]),
                              "eq5_correction": ("case", [False, False, False, True, False]),
                              "fiber_volume_fraction": ("case", [PHI, PHI, np.nan, PHI, 0.03])})


def _rows(text: str) -> dict[str, list[str]]:
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 8 and cells[0] not in ("case", "---"):
            rows[cells[0]] = cells[1:]
    return rows


def test_the_table_has_the_constructed_ratios(tmp_path):
    (tmp_path / "uncalibrated.md").write_text(BEFORE)
    before = paper_study_docs._uncalibrated(tmp_path / "uncalibrated.md")
    assert before["rigid_network_00"] == (1.0, 0.86)
    rows = _rows(paper_study_docs.calibration_table(RECORD, _study(), before))
    # rigid network: n = 2, mean 0.4 ± sd of (0.38, 0.42) = 0.028; ratio 0.4 = the predicted φ / φ_ref
    n, s_before, s_after, ratio, predicted, nu_before, nu_after = rows["rigid_network_00"]
    assert (n, s_before, predicted) == ("2", "1", "0.4")
    assert s_after == f"0.4 ± {np.std([0.38, 0.42], ddof=1):.2g}"
    assert float(ratio) == pytest.approx(PHI / PHI_REF, rel=1e-12)
    assert nu_after.startswith("0.86 ±")
    # bulk cell: its seed 2 stopped at step 1, so the final step (2) has seed 1 alone; no prediction
    n, _, s_after, ratio, predicted, _, nu_after = rows["cell_equal_bulk"]
    assert (n, s_after, predicted, nu_after) == ("1", "0.9", "–", "0.84")
    assert float(ratio) == pytest.approx(0.9 / 2.0, rel=1e-3)
    # no prediction for the Eq. (5) case nor for the case with a volume fraction of its own
    assert rows["rigid_network_00_eq5"][4] == "–" and rows["rigid_network_00_phi"][4] == "–"
    # continuum: one seed, no sd, no prediction; the ratio 1 (it does not depend on φ)
    n, _, s_after, ratio, predicted, _, _ = rows["rigid_linear_00"]
    assert (n, s_after, ratio, predicted) == ("1", "1.092", "1", "–")


def test_a_case_new_since_the_uncalibrated_study_has_no_before(tmp_path):
    rows = _rows(paper_study_docs.calibration_table(RECORD, _study(), {}))
    assert rows["rigid_network_00"][1] == "–" and rows["rigid_network_00"][3] == "–"
    assert rows["rigid_network_00"][4] == "0.4"  # the prediction needs no before value


def _finished_study(tmp_path):
    res, docs = tmp_path / "results", tmp_path / "docs"
    for d in (res / "statistics", res / "calibration", res / "figures", docs):
        d.mkdir(parents=True)
    (res / "claims.md").write_text(CLAIMS)
    (res / "statistics" / "statistics.md").write_text("statistics\n")
    (res / "calibration" / "fiber_scale.json").write_text(json.dumps(RECORD))
    (res / "figures" / "fig3_stress_strain.png").write_bytes(b"png")
    (res / "figures" / "fig4_moduli.png").write_bytes(b"png")
    _study().to_netcdf(res / "study.nc")
    run = res / "runs" / "rigid_network_00" / "seed-1.nc"  # one network run for the cost table
    run.parent.mkdir(parents=True)
    xr.Dataset({"rve_factorizations": ("step", [8.0, 80.0]), "newton_iterations_total": ("step", [0, 4])},
               attrs={"n_rves": 8, "resumed": "false"}).to_netcdf(run)
    (docs / "uncalibrated.md").write_text(BEFORE)
    (docs / "README.md").write_text(f"# the study\n\n{BEGIN}\n{END}\n")
    (tmp_path / "README.md").write_text(f"# netfem\n\n{BEGIN}\n{END}\n")
    # the first run file of every other case, for the reduced data (the figures' geometry)
    for case in _study()["case"].values:
        if case != "rigid_network_00":
            path = res / "runs" / str(case) / "seed-1.nc"
            path.parent.mkdir(parents=True)
            xr.Dataset({"engineering_strain": ("step", [0.0, 0.05, 0.1])}).to_netcdf(path)
    return res, docs


def test_the_tool_copies_the_study_and_writes_the_table(tmp_path, monkeypatch):
    res, docs = _finished_study(tmp_path)
    monkeypatch.setattr("sys.argv", ["paper_study_docs.py", str(res), "--docs", str(docs),
                                     "--readme", str(tmp_path / "README.md")])
    assert paper_study_docs.main() == 0
    assert (docs / "claims.md").read_text() == CLAIMS and (docs / "fig3_stress_strain.png").exists()
    # the findings blocks of both READMEs made from the claims table
    assert "**1 of 2 reproduced**" in (docs / "README.md").read_text()
    assert "**1 of 2 reproduced**" in (tmp_path / "README.md").read_text()
    # the reduced data: the study and one run file per case, enough to remake the claims without a rerun
    with xr.open_dataset(docs / "data" / "study.nc") as reduced:
        assert "reduced" in reduced.attrs and reduced.sizes["case"] == _study().sizes["case"]
    assert (docs / "data" / "runs" / "rigid_linear_00" / "seed-1.nc").is_file()
    assert "rigid_network_00" in _rows((docs / "calibration.md").read_text())
    assert "| rigid_network_00 | 1 | 8 | 10.0 (10.0–10.0) | 4.00 |" in (docs / "cost.md").read_text()  # 80 / (8 × 1)
    assert not list(docs.glob(".*"))  # no temporary left beside the table
    # the gallery carries the report's own caption (workflow/report/fig3_stress_strain.rst)
    caption = " ".join((REPO / "workflow" / "report" / "fig3_stress_strain.rst").read_text().split())
    gallery = (docs / "figures.md").read_text()
    assert f"![fig3_stress_strain](fig3_stress_strain.png)\n\n{caption}" in gallery
    # Fig. 4's caption says ν* more than once: escaped, or Markdown would set the text between in italics
    assert "ratio ν\\*, (c) ν\\* normalised" in gallery and "ratio ν*," not in gallery


def test_an_unfinished_study_replaces_nothing(tmp_path, monkeypatch):
    res, docs = _finished_study(tmp_path)
    (res / "claims.md").unlink()
    (docs / "statistics.md").write_text("the previous study\n")
    monkeypatch.setattr("sys.argv", ["paper_study_docs.py", str(res), "--docs", str(docs),
                                     "--readme", str(tmp_path / "README.md")])
    with pytest.raises(SystemExit, match="claims.md"):
        paper_study_docs.main()
    assert (docs / "statistics.md").read_text() == "the previous study\n"
    assert sorted(p.name for p in docs.iterdir()) == ["README.md", "statistics.md", "uncalibrated.md"]  # nothing new


def _run(path: Path, sigma, nu, gauss, newton, revision="abc"):
    path.parent.mkdir(parents=True, exist_ok=True)
    xr.Dataset({"composite_stress_11": ("step", np.asarray(sigma, float)),
                "composite_poisson_ratio": ("step", np.asarray(nu, float)),
                "gauss_stress": (("step", "element", "gauss_point", "i", "j"), gauss),
                "newton_iterations_total": ("step", np.asarray(newton))},
               attrs={"netfem_source_revision": revision}).to_netcdf(path)


def test_the_identity_check_finds_the_step_where_a_branch_was_taken(tmp_path):
    """The study run of seed 1 is the reference × φ/φ_ref exactly up to step 2 (the scaling identity); at
    step 3 one Gauss point of 2 × 2 takes another branch (its stress off by 5 % of the largest) and σ11 moves
    by 1e-5 relative, ν* by 2e-5. Seed 2 has no study run yet: not listed. Seed 3's study run is of another
    revision: said under the table."""
    res, r = tmp_path, PHI / PHI_REF
    rng = np.random.default_rng(0)
    gauss = rng.normal(size=(4, 2, 2, 3, 3))
    gauss[0] = 0.0
    sigma, nu = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 0.8, 0.82, 0.84])
    calib = res / "calibration" / "runs" / "rigid_network_00"
    for seed in (1, 2, 3):
        _run(calib / f"seed-{seed}.nc", sigma, nu, gauss, [0, 5, 6, 7])
    g_study = r * gauss
    g_study[3, 1, 0, 0, 0] += 0.05 * np.abs(r * gauss[3]).max()
    s_study = r * sigma * np.array([1.0, 1.0, 1.0, 1.0 + 1e-5])
    nu_study = nu + np.array([0.0, 0.0, 0.0, 2e-5])
    _run(res / "runs" / "rigid_network_00" / "seed-1.nc", s_study, nu_study, g_study, [0, 5, 6, 9])
    _run(res / "runs" / "rigid_network_00" / "seed-3.nc", r * sigma, nu, r * gauss, [0, 5, 6, 7], revision="def")
    text = paper_study_docs.identity_check(res, RECORD)
    rows = {c[0]: c[1:] for c in ([x.strip() for x in line.strip().strip("|").split("|")]
                                  for line in text.splitlines() if line.startswith("| ")) if c[0].isdigit()}
    assert sorted(rows) == ["1", "3"]
    first, worst, dnu, final, gps, newton = rows["1"]
    assert first == "3" and worst == "1e-05 (3)" and newton == "18 → 20"
    assert float(dnu) == pytest.approx(2e-5, rel=1e-6)
    assert gps == "1 (1) / 1 (1) of 4"  # the one point on another branch is beyond both thresholds
    # seed 3 follows its reference to round-off at every step
    assert rows["3"][0] == "none" and rows["3"][4] == "0 (0) / 0 (0) of 4"
    assert "seed-3: the study run is of another revision" in text


def test_the_identity_check_without_pairs_says_so(tmp_path):
    assert "No seed of `rigid_network_00` has both runs." in paper_study_docs.identity_check(tmp_path, RECORD)
