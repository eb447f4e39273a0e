"""The reduced study runs end to end through Snakemake (config/ci.yaml).

Runs the same DAG as the paper's study in a temporary copy of the workflow and
checks that every target of ``all`` exists and is a readable, complete file.
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from workflow_copy import SNAKEMAKE, copy_workflow

from netfem.study.cases import case_seeds, requested_cases
from netfem.study.config import load_config

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def ci_workdir(tmp_path_factory):
    work = copy_workflow(tmp_path_factory.mktemp("ci-study"))
    proc = subprocess.run(
        [str(SNAKEMAKE), "-j2", "--configfile", "config/ci.yaml", "--show-failed-logs"],
        cwd=work, capture_output=True, text=True, timeout=1500,
    )
    if proc.returncode != 0:
        pytest.fail(f"reduced workflow failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    return work


@pytest.mark.workflow
def test_reduced_workflow_produces_every_output(ci_workdir):
    cfg = load_config(REPO / "config" / "ci.yaml")
    results = ci_workdir / cfg["results_dir"]
    for mesh in cfg["meshes"]:
        assert (results / "meshes" / f"{mesh}.msh").stat().st_size > 0
        assert (results / "meshes" / f"{mesh}.vtu").stat().st_size > 0
    for seed in cfg["seeds"]:
        with xr.open_dataset(results / "networks" / f"pool-{seed}.nc") as pool:
            assert pool.sizes  # opens and has dimensions
    cases = requested_cases(cfg)
    assert cases, "the reduced study requests no runnable case"
    for case in cases:
        for seed in case_seeds(cfg, case):
            # a meshed run's ParaView series is a declared output beside it; the constitutive law has none
            xdmf = results / "runs" / case / f"seed-{seed}.xdmf"
            assert xdmf.is_file() == (cfg["cases"][case].get("mesh") is not None), xdmf
            with xr.open_dataset(results / "runs" / case / f"seed-{seed}.nc") as run:
                n = cfg["loading"]["n_steps"]
                assert run.sizes["step"] == n + 1
                assert float(run["applied_stretch"][-1]) == pytest.approx(cfg["loading"]["final_stretch"])
    # the study dataset: one entry per case and seed, units on the curves
    with xr.open_dataset(results / "study.nc") as study:
        assert sorted(study["case"].values) == sorted(cases)
        assert list(study["seed"].values) == cfg["seeds"]
        assert study.sizes["step"] == cfg["loading"]["n_steps"] + 1
        assert study["composite_stress_11"].attrs["units"] == "kPa"
        for coord in ("matrix", "cell_model", "cell_fraction", "stiffness_ratio", "pressure_model",
                      "eq5_correction"):
            assert coord in study.coords
        eq5_cases = sorted(str(c) for c in study["case"].values[study["eq5_correction"].values])
        # element centroids: the mean of each element's 8 reference nodes in its run file
        case = next(c for c in cases if cfg["cases"][c]["matrix"] == "network")
        with xr.open_dataset(results / "runs" / case / f"seed-{case_seeds(cfg, case)[0]}.nc") as run:
            X, conn = run["reference_coordinates"].values, run["connectivity"].values
        np.testing.assert_allclose(study["element_centroid"].sel(case=case).values[:conn.shape[0]],
                                   X[conn].mean(axis=1), rtol=0, atol=1e-15)
    assert eq5_cases == sorted(c for c in cases if cfg["cases"][c].get("eq5_correction"))
    # every figure the study supports, as PNG and PDF, not empty
    figures = sorted((results / "figures").glob("*.png"))
    assert figures
    for png in figures:
        assert png.stat().st_size > 10_000
        if png.stem != "network_pools":
            assert png.with_suffix(".pdf").stat().st_size > 1_000
    # the claims file lists every claim of netfem.analysis.claims with a verdict
    from netfem.analysis.claims import CLAIMS

    text = (results / "claims.md").read_text()
    verdicts = ("**reproduced**", "**not reproduced**", "**not run**")
    rows = [line for line in text.splitlines() if line.startswith("| ") and line.rstrip(" |").endswith(verdicts)]
    assert len(rows) == len(CLAIMS)
    for claim in CLAIMS:
        assert sum(claim.statement.replace("|", "\\|") in row for row in rows) == 1, claim.key
    # a case on two meshes (padded element dimension): the refinement figure and a verdict on the claim
    if any(cfg["cases"][c].get("mesh", "").endswith("_fine") for c in cases):
        assert (results / "figures" / "fig_mesh_refinement.png").stat().st_size > 10_000
        row = [r for r in rows if "Refining the deformable-cell mesh" in r]
        assert len(row) == 1 and not row[0].rstrip(" |").endswith("**not run**"), row
    # the Eq. (5) correction's effect (beyond the paper): one table row per corrected case, against its twin
    if eq5_cases:
        section = text.split("## Beyond the paper: the Eq. (5) volume-averaging correction", 1)[1]
        for case in eq5_cases:
            assert sum(line.startswith(f"| {case} | ") for line in section.splitlines()) == 1
    # the fiber-scale calibration reached every calibrated network run and the study dataset
    calibration = cfg["fiber"].get("calibration")
    if calibration is not None:
        import json

        from netfem.study.calibration import read_fiber_scale, tangent_modulus_at
        from netfem.study.cases import case_spec

        record = read_fiber_scale(results / "calibration" / "fiber_scale.json")
        phi = record["fiber_volume_fraction"]
        with xr.open_dataset(results / "study.nc") as study:
            for case in cases:
                if not case_spec(cfg, case).calibrated:
                    continue
                assert float(study["fiber_volume_fraction"].sel(case=case)) == phi, case
                for seed in case_seeds(cfg, case):
                    with xr.open_dataset(results / "runs" / case / f"seed-{seed}.nc") as run:
                        assert json.loads(run.attrs["case_spec"])["fiber_volume_fraction"] == phi, (case, seed)
                        assert np.isfinite(float(run["rve_edge_mean_um"]))
            # by construction the calibrated acellular case's mean tangent modulus is the target (stress ∝ φ for
            # an all-network case; the reference runs are the same equilibria at the reference φ)
            ref = calibration["case"]
            moduli = [tangent_modulus_at(study["engineering_strain"].sel(case=ref, seed=s).values,
                                         study["composite_stress_11"].sel(case=ref, seed=s).values,
                                         calibration["at_strain"]) for s in cfg["seeds"]]
            assert np.mean(moduli) == pytest.approx(calibration["target_tangent_modulus_kPa"], rel=1e-6)
    # nothing half-written: no temporary files left behind by the atomic writers
    assert not [p for p in results.rglob(".*") if p.is_file()]


@pytest.mark.workflow
def test_rerun_is_a_no_op(ci_workdir):
    """Every output is up to date after the run: Snakemake has nothing left to do."""
    proc = subprocess.run(
        [str(SNAKEMAKE), "-n", "-j1", "--configfile", "config/ci.yaml"],
        cwd=ci_workdir, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0
    assert "Nothing to be done" in proc.stdout + proc.stderr


def _dry_run_jobs(work: Path, config: dict) -> list[str]:
    """Outputs of the run_case jobs a dry run with ``config`` would run (Snakemake's params trigger included)."""
    import yaml

    (work / "changed.yaml").write_text(yaml.safe_dump(config))
    proc = subprocess.run([str(SNAKEMAKE), "-n", "-j1", "--configfile", "changed.yaml"],
                          cwd=work, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = (proc.stdout + proc.stderr).splitlines()
    outputs = []
    for i, line in enumerate(lines):
        if line.strip() in ("rule run_case:", "rule run_constitutive:"):
            outputs += [x.split("output: ", 1)[1].split(", ")[0] for x in lines[i + 1:i + 3]
                        if x.strip().startswith("output: ")]
    return outputs


@pytest.mark.workflow
def test_a_run_reruns_only_when_a_number_it_reads_changes(ci_workdir):
    """Changing the continuum modulus reruns the continuum cases only, changing the thread count reruns
    nothing, changing the fiber nonlinearity B reruns the network cases only (a dry run after the study)."""
    import copy

    import yaml

    base = yaml.safe_load((ci_workdir / "config" / "ci.yaml").read_text())
    cfg = load_config(REPO / "config" / "ci.yaml")
    network = {c for c in requested_cases(cfg) if cfg["cases"][c]["matrix"] == "network"}
    continuum = set(requested_cases(cfg)) - network

    def cases_of(outputs):
        return {Path(p).parent.name for p in outputs}

    threads = copy.deepcopy(base)
    threads["run"] = {"threads": 2}
    assert _dry_run_jobs(ci_workdir, threads) == []
    modulus = copy.deepcopy(base)
    modulus.setdefault("continuum", {})["G_m_kPa"] = 5.0
    assert cases_of(_dry_run_jobs(ci_workdir, modulus)) == continuum
    nonlinearity = copy.deepcopy(base)
    nonlinearity.setdefault("fiber", {})["B"] = 3.0
    assert cases_of(_dry_run_jobs(ci_workdir, nonlinearity)) == network


@pytest.mark.workflow
def test_report_collects_figures_and_tables(ci_workdir):
    """`snakemake --report` builds one self-contained HTML file from the captions in workflow/report."""
    proc = subprocess.run(
        [str(SNAKEMAKE), "--configfile", "config/ci.yaml", "--report", "report.html"],
        cwd=ci_workdir, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    html = (ci_workdir / "report.html").read_text(errors="replace")
    for name in ("fig3_stress_strain.png", "tests.csv", "claims.md", "network_pools.png"):
        assert name in html


def _checksum_tool():
    """tools/result_checksums.py as a module (it is a script, not part of the package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("result_checksums", REPO / "tools" / "result_checksums.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_checksum_record_is_compared_on_every_platform(tmp_path, capsys):
    """tools/result_checksums.py --check: identical passes on any platform; a difference fails (exit 1) on
    the recorded platform, and on another one is reported with the files and the fingerprint fields that
    differ (exit 3)."""
    tool = _checksum_tool()
    results = tmp_path / "results"
    (results / "runs").mkdir(parents=True)
    run = results / "runs" / "seed-1.nc"
    xr.Dataset({"composite_stress_11": ("step", np.array([0.0, 1.5]))}).to_netcdf(run)
    here = tool.platform_fingerprint()

    def check(platform) -> tuple[int, str]:
        record = tmp_path / "record.json"
        record.write_text(json.dumps({"platform": platform, "files": files}))
        code = tool.main([str(results), "--check", str(record)])
        return code, capsys.readouterr().out

    files = tool.checksums(results)
    other = {**here, "numpy": "0.0.1", "cpu_features": here["cpu_features"][:-1]}
    assert tool.platform_differences(here, here) == []
    assert tool.platform_differences(other, here) == [
        f"cpu_features: only recorded [], only here {here['cpu_features'][-1:]}", f"numpy: '0.0.1' -> {here['numpy']!r}"]
    assert check(here)[0] == 0
    assert check(other)[0] == 0                                          # another platform: still compared
    files = {"runs/seed-1.nc": {**files["runs/seed-1.nc"], "variables": {"composite_stress_11": "0" * 64}}}
    code, out = check(here)
    assert code == 1 and "DIFFERS runs/seed-1.nc: composite_stress_11" in out and "PLATFORM" not in out
    code, out = check(other)
    assert code == 3 and "DIFFERS runs/seed-1.nc: composite_stress_11" in out
    assert f"PLATFORM numpy: '0.0.1' -> {here['numpy']!r}" in out
    diff, platform = tool.compare_with_record({"platform": other, "files": files}, results)
    assert diff == ["runs/seed-1.nc: composite_stress_11"] and len(platform) == 2


@pytest.mark.workflow
def test_reduced_study_is_bit_identical_to_its_record(ci_workdir):
    # A refactor must not move a number: every variable of every netCDF file of the reduced study
    # (runs, calibration runs, pools, study.nc) and every statistics table has the SHA-256 recorded in
    # tests/data/ci_checksums.json (wall-clock variables and provenance attributes left out, as
    # tools/compare_results.py does). A change that moves numbers on purpose rewrites the record
    # (python tools/result_checksums.py RESULTS --write tests/data/ci_checksums.json) and says so.
    # Floating-point bits are a property of the platform too (SIMD dispatch, library versions), so the
    # record names its platform. The outputs are compared on every platform: all identical passes
    # anywhere; a difference fails on the recorded platform, and on another one it is an expected
    # failure that lists the files and the fingerprint fields that differ.
    tool = _checksum_tool()
    record = json.loads((REPO / "tests" / "data" / "ci_checksums.json").read_text(encoding="utf-8"))
    cfg = load_config(REPO / "config" / "ci.yaml")
    diff, other_platform = tool.compare_with_record(record, ci_workdir / cfg["results_dir"])
    if diff and other_platform:
        pytest.xfail(f"{len(diff)} files differ from tests/data/ci_checksums.json, recorded on another platform "
                     f"({'; '.join(other_platform)}):\n" + "\n".join(diff))
    assert not diff, "the reduced study's outputs differ from tests/data/ci_checksums.json:\n" + "\n".join(diff)


@pytest.mark.workflow
def test_claims_and_statistics_from_the_reduced_data_equal_the_studys(ci_workdir, tmp_path):
    # docs/paper-study keeps only the reduced study data (netfem.analysis.reduced): the claims and statistics
    # made from it must equal, character for character, those the workflow made from the whole study, and the
    # figures must still be made from it and its reduced run files
    import argparse

    from netfem.analysis.figures.registry import FIGURES
    from netfem.analysis.reduced import write_reduced
    from netfem.commands import claims as claims_cmd
    from netfem.commands import figures as figures_cmd
    from netfem.commands import stats as stats_cmd

    cfg = load_config(REPO / "config" / "ci.yaml")
    results = ci_workdir / cfg["results_dir"]
    data = tmp_path / "data"
    written = write_reduced(results / "study.nc", results, data)
    assert data / "study.nc" in written and len(written) > 1
    assert claims_cmd.run(argparse.Namespace(study=str(data / "study.nc"), out=str(tmp_path / "claims.md"))) == 0
    assert (tmp_path / "claims.md").read_text() == (results / "claims.md").read_text()
    assert stats_cmd.run(argparse.Namespace(study=str(data / "study.nc"), out_dir=str(tmp_path / "stats"))) == 0
    assert (tmp_path / "stats" / "statistics.md").read_text() == (results / "statistics" / "statistics.md").read_text()
    made = sorted(p.stem for p in (results / "figures").glob("*.png") if p.stem in FIGURES)
    assert figures_cmd.run(argparse.Namespace(study=str(data / "study.nc"), results=str(data),
                                              out_dir=str(tmp_path / "figures"), only=made)) == 0
    assert sorted(p.stem for p in (tmp_path / "figures").glob("*.png")) == made
