"""benchmarks/study_cost.py on a hand-built results directory whose costs are known by construction."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("study_cost", REPO / "benchmarks" / "study_cost.py")
study_cost = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(study_cost)

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def _bench(path: Path, cpu: float, rss: float = 500.0) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + f"{cpu + 5}\t0:00:00\t{rss}\t0\t0\t0\t0\t0\t99\t{cpu}\n")


def _run(path: Path, n_rves: int, factorizations, newton, resumed: bool = False) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    xr.Dataset({"rve_factorizations": ("step", np.asarray(factorizations, float)),
                "newton_iterations_total": ("step", np.asarray(newton, np.int64)),
                "cutbacks": ("step", np.zeros(len(newton), np.int64))},
               attrs={"n_rves": n_rves, "resumed": str(resumed).lower()}).to_netcdf(path)


@pytest.fixture
def results(tmp_path):
    r = tmp_path / "results"
    # two steps after the undeformed step 0 (whose 10 factorizations are the initial evaluation, left out)
    _run(r / "runs" / "c" / "seed-1.nc", 10, [10, 300, 500], [0, 4, 6])       # 800 / (10 × 2) = 40 per GP-step
    _run(r / "runs" / "c" / "seed-2.nc", 10, [10, 400, 800], [0, 5, 7], resumed=True)  # 60; its CPU partial
    _run(r / "calibration" / "runs" / "c" / "seed-1.nc", 10, [10, 100, 100], [0, 3, 3])  # 10
    xr.Dataset({"composite_stress_11": ("step", np.zeros(3))}).to_netcdf(r / "runs" / "c" / "seed-9.nc")  # continuum
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-1.tsv", cpu=80.0)  # 800 factorizations: 0.1 s each
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-2.tsv", cpu=10.0)  # resumed: not a whole attempt
    _bench(r / "benchmarks" / "calibration_run" / "c" / "seed-1.tsv", cpu=20.0)  # 200: 0.1 s each
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-9.tsv", cpu=3.0)  # the continuum run: another job
    _bench(r / "benchmarks" / "mesh" / "cell10.tsv", cpu=1.5)
    _bench(r / "benchmarks" / "calibrate.tsv", cpu=0.5)
    return r


def test_work_counts_and_cpu_are_the_constructed_ones(results):
    runs = {(r["rule"], r["seed"]): r for r in study_cost.network_runs(results)}
    assert set(runs) == {("run_case", "seed-1"), ("run_case", "seed-2"), ("calibration_run", "seed-1")}
    assert runs[("run_case", "seed-1")]["factorizations"] == 800 and runs[("run_case", "seed-1")]["newton"] == 10
    assert runs[("run_case", "seed-2")]["resumed"] and not runs[("run_case", "seed-1")]["resumed"]
    other, n = study_cost.other_jobs_cpu(results, list(runs.values()))
    assert n == 3 and other == pytest.approx(5.0)


def test_summary_projects_from_the_whole_runs(results):
    text = study_cost.summary(results, jobs=2)
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in text.splitlines() if line.startswith("| c")}
    # case c: 40 and 60 per GP-step → mean 50; Newton 5 and 6 per step → 5.5; the CPU of the whole run only
    assert rows["c"][:4] == ["2", "10", "50.0 (40.0–60.0)", "5.50"]
    assert rows["c"][5] == "80; 1 resumed, left out"
    assert rows["c (calibration, φ_ref)"][2] == "10.0 (10.0–10.0)"
    # 2200 factorizations of the three runs, 0.1 s each (the rate of the two whole runs) → 220 s; + 5 s other jobs
    assert "0.0022 M RVE factorizations" in text and "100000 µs" in text
    total_h = (2200 * 0.1 + 5.0) / 3600
    assert f"= {total_h:.2f} h" in text and f"≥ {total_h / 2:.2f} h wall" in text


def test_no_network_run_is_an_error(tmp_path):
    (tmp_path / "runs").mkdir()
    with pytest.raises(SystemExit, match="no network run files"):
        study_cost.summary(tmp_path)
