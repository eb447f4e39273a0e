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


def _run(path: Path, case: str, sigma, nu, factorizations=(0, 10, 12), newton=(0, 3, 4)) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = xr.Dataset({"composite_stress_11": ("step", np.asarray(sigma, float)),
                     "composite_poisson_ratio": ("step", np.asarray(nu, float)),
                     "rve_factorizations": ("step", np.asarray(factorizations, np.int64)),
                     "newton_iterations_total": ("step", np.asarray(newton, np.int64))}, attrs={"case": case})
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
    assert "3 runs in both; 2 within 1e-06" in out and "66 -> 58 (0.879x)" in out
