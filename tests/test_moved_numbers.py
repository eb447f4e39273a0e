"""tools/moved_numbers.py on hand-built results directories whose differences are known by construction."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("moved_numbers", REPO / "tools" / "moved_numbers.py")
moved_numbers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(moved_numbers)


def _run(path: Path, case: str, sigma, nu, factorizations=(0, 10, 12), newton=(0, 3, 4), stretch=None,
         resumed: bool = False) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    stretch = np.linspace(1.0, 1.1, len(sigma)) if stretch is None else np.asarray(stretch, float)
    ds = xr.Dataset({"applied_stretch": ("step", stretch),
                     "composite_stress_11": ("step", np.asarray(sigma, float)),
                     "composite_poisson_ratio": ("step", np.asarray(nu, float)),
                     "rve_factorizations": ("step", np.asarray(factorizations, np.int64)),
                     "newton_iterations_total": ("step", np.asarray(newton, np.int64))},
                    attrs={"case": case, "resumed": str(resumed).lower()})  # as netfem.study.multiscale writes it
    ds.to_netcdf(path)


def _study(root: Path, sigma_seed1, nu_seed1, fact_seed1=(0, 10, 12)) -> None:
    _run(root / "runs" / "c" / "seed-1.nc", "c", sigma_seed1, nu_seed1, fact_seed1)
    _run(root / "runs" / "c" / "seed-2.nc", "c", [0.0, 1.0, 3.0], [0.0, 0.80, 0.90])
    _run(root / "runs" / "c" / "seed-3.nc", "c", [0.0, 1.2, 3.4], [0.0, 0.82, 0.94])
    # a continuum run has no RVE work and is left out
    xr.Dataset({"composite_stress_11": ("step", np.zeros(3))}).to_netcdf(root / "runs" / "c" / "seed-9.nc")


def test_the_moves_are_the_constructed_ones(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _study(a, [0.0, 1.1, 3.2], [0.0, 0.81, 0.92])
    # seed 1 in B: sigma11 +1e-3 relative at step 1, the same at step 2; nu* +2e-5 absolute at the last step;
    # 8 of the 22 factorizations fewer
    _study(b, [0.0, 1.1 * (1 + 1e-3), 3.2], [0.0, 0.81, 0.92 + 2e-5], fact_seed1=(0, 6, 8))
    rows = {r["run"]: r for r in moved_numbers.moved(a, b)}
    assert set(rows) == {"runs/c/seed-1.nc", "runs/c/seed-2.nc", "runs/c/seed-3.nc"}
    r = rows["runs/c/seed-1.nc"]
    assert r["d_sigma11"] == pytest.approx(1e-3, rel=1e-9)
    assert r["d_nu"] == pytest.approx(2e-5 / 0.92, rel=1e-6)
    assert (r["fact_a"], r["fact_b"]) == (22, 14)
    assert r["move_sigma11"] == 0.0 and r["move_nu"] == pytest.approx(2e-5, rel=1e-6)
    assert rows["runs/c/seed-2.nc"]["d_sigma11"] == 0.0 and rows["runs/c/seed-2.nc"]["d_nu"] == 0.0
    # the seed spread of B's final values: sample sd (ddof 1) of (3.2, 3.0, 3.4) is 0.2
    sd_sigma, sd_nu = moved_numbers.seed_spread(b)["c"]
    assert sd_sigma == pytest.approx(0.2, rel=1e-12)
    assert sd_nu == pytest.approx(np.std([0.92002, 0.90, 0.94], ddof=1), rel=1e-12)


def test_the_report_names_the_moved_run_and_the_totals(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    _study(a, [0.0, 1.1, 3.2], [0.0, 0.81, 0.92])
    _study(b, [0.0, 1.1 * (1 + 1e-3), 3.2], [0.0, 0.81, 0.92], fact_seed1=(0, 6, 8))
    assert moved_numbers.main([str(a), str(b)]) == 0
    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if l.startswith("runs/c/seed-1.nc"))
    assert "1.00e-03" in line and "sigma11 0.000, nu* 0.000" in line  # moved mid-path, not at the end
    # 22 + 22 + 22 factorizations in A, 14 + 22 + 22 in B
    assert "3 network runs in both; 2 within 1e-06" in out and "66 -> 58 (0.879x)" in out


def test_a_nan_another_path_and_a_calibration_run_are_moved_and_judged_apart(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    _study(a, [0.0, 1.1, 3.2], [0.0, 0.81, 0.92])
    _study(b, [0.0, 1.1, 3.2], [0.0, 0.81, np.nan])  # seed 1 in B: a NaN nu* at the last step
    _run(a / "runs" / "c" / "seed-2.nc", "c", [0.0, 1.0, 3.0], [0.0, 0.80, 0.90])
    _run(b / "runs" / "c" / "seed-2.nc", "c", [0.0, 1.0, 3.0], [0.0, 0.80, 0.90], stretch=[1.0, 1.04, 1.08])
    # seed 3 in B: sigma11 +0.1 at the end (3.4 -> 3.5), above a fifth of the seed sd of B's finals
    # (sd of 3.2, 3.0, 3.5 is 0.252)
    _run(b / "runs" / "c" / "seed-3.nc", "c", [0.0, 1.2, 3.5], [0.0, 0.82, 0.94])
    _run(a / "calibration" / "runs" / "c" / "seed-1.nc", "c", [0.0, 2.0, 6.0], [0.0, 0.8, 0.9])
    _run(b / "calibration" / "runs" / "c" / "seed-1.nc", "c", [0.0, 2.0, 6.6], [0.0, 0.8, 0.9])
    bench = b / "benchmarks" / "calibration_run" / "c"
    bench.mkdir(parents=True)
    (bench / "seed-1.tsv").write_text("s\tcpu_time\n10.0\t8.0\n")
    (a / "benchmarks" / "calibration_run" / "c").mkdir(parents=True)
    (a / "benchmarks" / "calibration_run" / "c" / "seed-1.tsv").write_text("s\tcpu_time\n12.0\t10.0\n")
    (a / "runs" / "c" / "seed-4.nc").write_bytes((a / "runs" / "c" / "seed-3.nc").read_bytes())  # in A only
    rows = {r["run"]: r for r in moved_numbers.moved(a, b)}
    assert moved_numbers.is_moved(rows["runs/c/seed-1.nc"], 1e-6)       # NaN: never "within"
    assert np.isnan(rows["runs/c/seed-2.nc"]["d_sigma11"])               # another path: no step compared
    assert rows["calibration/runs/c/seed-1.nc"]["cpu_b"] == 8.0 and rows["calibration/runs/c/seed-1.nc"]["cpu_a"] == 10.0
    assert moved_numbers.main([str(a), str(b)]) == 0
    out = capsys.readouterr().out
    lines = {l.split()[0]: l for l in out.splitlines() if l.startswith(("runs/", "calibration/"))}
    assert "no seed-spread verdict" in lines["calibration/runs/c/seed-1.nc"]
    assert "0.800" in lines["calibration/runs/c/seed-1.nc"]            # CPU B/A = 8 / 10
    assert "not comparable" in lines["runs/c/seed-2.nc"]
    sd = np.std([3.2, 3.0, 3.5], ddof=1)
    assert f"sigma11 {0.1 / (sd / 5):.3f}" in lines["runs/c/seed-3.nc"] and "(above)" in lines["runs/c/seed-3.nc"]
    assert "0 within 1e-06" in out and "only in A: 1, only in B: 0" in out


def test_a_resumed_run_has_no_cpu_figure(tmp_path):
    """A run resumed from a checkpoint has a benchmark file of its last attempt only (Snakemake rewrites it per
    attempt), so its CPU is not the run's: NaN, not a ratio of a part against a whole."""
    a, b = tmp_path / "a", tmp_path / "b"
    for root, resumed in ((a, False), (b, True)):
        _run(root / "runs" / "c" / "seed-1.nc", "c", [0.0, 1.1, 3.2], [0.0, 0.81, 0.92], resumed=resumed)
        bench = root / "benchmarks" / "run_case" / "c"
        bench.mkdir(parents=True)
        (bench / "seed-1.tsv").write_text("s\tcpu_time\n10.0\t8.0\n")
    row = moved_numbers.moved(a, b)[0]
    assert row["cpu_a"] == 8.0 and np.isnan(row["cpu_b"])
