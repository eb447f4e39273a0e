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
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-1.tsv", cpu=80.0, rss=700.0)  # 800 factorizations: 0.1 s each
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-2.tsv", cpu=10.0, rss=900.0)  # resumed: not a whole attempt
    _bench(r / "benchmarks" / "calibration_run" / "c" / "seed-1.tsv", cpu=20.0, rss=300.0)  # 200: 0.1 s each
    _bench(r / "benchmarks" / "run_case" / "c" / "seed-9.tsv", cpu=3000.0)  # the continuum run: another job
    _bench(r / "benchmarks" / "mesh" / "cell10.tsv", cpu=1500.0)
    _bench(r / "benchmarks" / "calibrate.tsv", cpu=500.0)
    return r


def test_work_counts_and_cpu_are_the_constructed_ones(results):
    runs = {(r["rule"], r["seed"]): r for r in study_cost.network_runs(results)}
    assert set(runs) == {("run_case", "seed-1"), ("run_case", "seed-2"), ("calibration_run", "seed-1")}
    assert runs[("run_case", "seed-1")]["factorizations"] == 800 and runs[("run_case", "seed-1")]["newton"] == 10
    assert runs[("run_case", "seed-2")]["resumed"] and not runs[("run_case", "seed-1")]["resumed"]
    other, n = study_cost.other_jobs_cpu(results, list(runs.values()))
    assert n == 3 and other == pytest.approx(5000.0)


def test_summary_projects_from_the_whole_runs(results):
    text = study_cost.summary(results, jobs=2)
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in text.splitlines() if line.startswith("| c")}
    # case c: 40 and 60 per GP-step → mean 50; Newton 5 and 6 per step → 5.5; the CPU of the whole run only
    assert rows["c"][:4] == ["2", "10", "50.0 (40.0–60.0)", "5.50"]
    assert rows["c"][5:] == ["80 (1 resumed: left out)", "900"]  # the resumed run's memory counts
    assert rows["c (calibration, φ_ref)"][2] == "10.0 (10.0–10.0)" and rows["c (calibration, φ_ref)"][6] == "300"
    # 2200 factorizations of the three runs, 0.1 s each (the rate of the two whole runs) → 220 s; + 5000 s of the
    # 3 other jobs
    assert "0.0022 M RVE factorizations" in text and "100000 µs" in text and "3 other jobs 1.39 h" in text
    total_h = (2200 * 0.1 + 5000.0) / 3600
    assert f"= {total_h:.2f} h" in text and f"≥ {total_h / 2:.2f} h wall" in text


def test_no_network_run_is_an_error(tmp_path):
    (tmp_path / "runs").mkdir()
    with pytest.raises(SystemExit, match="no network run files"):
        study_cost.summary(tmp_path)


def test_occupancy_of_constructed_intervals():
    # two slots: A and B together for 50 s, A alone 10 s, A and C 40 s; a gap of 100 s with nothing running
    # (another session); D alone for 60 s at the end
    intervals = [("A", 0.0, 100.0), ("B", 0.0, 50.0), ("C", 60.0, 100.0), ("D", 200.0, 260.0)]
    occ = study_cost.occupancy(intervals, jobs=2)
    assert occ["active_s"] == pytest.approx(160.0)  # [0, 100] ∪ [200, 260]; the gap left out
    assert occ["short_s"] == pytest.approx(70.0)  # [50, 60] and [200, 260]
    assert occ["idle_s"] == pytest.approx(70.0)  # one empty slot each time
    # last full at t = 100 (A and C); after it A..D leave 60 s of running time (the gap is not part of it)
    assert occ["tail_s"] == pytest.approx(60.0) and occ["last"] == "D"


def test_job_intervals_end_at_the_logs_last_timestamp(results):
    log = results / "logs" / "run_case" / "c" / "seed-1.log"
    log.parent.mkdir(parents=True)
    log.write_text("2026-12-17 20:00:00,000 INFO netfem.run: start\n"
                   "2026-12-17 20:01:30,500 INFO netfem.run: wrote results/runs/c/seed-1.nc\n")
    (job, start, end), = [iv for iv in study_cost.job_intervals(results) if iv[0] == "run_case/c/seed-1"]
    # the benchmark's wall time is cpu + 5 = 85 s (_bench), so the job started 85 s before its last line
    assert end - start == pytest.approx(85.0)
    assert end == pytest.approx(study_cost.datetime.datetime(2026, 12, 17, 20, 1, 30, 500000).timestamp())
    # jobs without a log are not on the timeline
    assert [iv[0] for iv in study_cost.job_intervals(results)] == ["run_case/c/seed-1"]


def test_a_run_without_a_benchmark_is_named_so_and_a_missing_memory_is_skipped(results):
    (results / "benchmarks" / "run_case" / "c" / "seed-2.tsv").unlink()
    _run(results / "runs" / "c" / "seed-2.nc", 10, [10, 400, 800], [0, 5, 7], resumed=False)
    _run(results / "runs" / "c" / "seed-3.nc", 10, [10, 400, 800], [0, 5, 7])
    bench = results / "benchmarks" / "run_case" / "c" / "seed-3.tsv"
    _bench(bench, cpu=120.0, rss=950.0)
    bench.write_text(bench.read_text().replace("\t950.0\t", "\tNA\t"))  # max_rss not measured (else 950 wins)
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in study_cost.summary(results).splitlines() if line.startswith("| c ")}
    # seed 1 (80 s) and seed 3 (120 s) are whole attempts; seed 2 has no benchmark file; memory only from seed 1
    assert rows["c"][5:] == ["100 (80–120) (1 without a benchmark: left out)", "700"]
