"""Resource requests of the workflow (netfem.study.resources) against what a run actually holds."""

from pathlib import Path

import dataclasses

import pytest

from netfem.mesh.sphere_in_box import build_cell_mesh
from netfem.network.pool import generate_pool
from netfem.rve import prepare_networks
from netfem.study import resources
from netfem.study.cases import case_spec
from netfem.study.config import load_config
from netfem.study.multiscale import build_network_model

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def ci():
    cfg = load_config(REPO / "config" / "ci.yaml")
    m = cfg["resolutions"]["coarse"]
    mesh = build_cell_mesh("cell10", 0.10, m["n"], m["m"], m["k"])
    pool = generate_pool(1, 2, seed_density=7.0)
    return cfg, mesh, pool, prepare_networks(pool)


@pytest.mark.parametrize("case", ["rigid_network_10", "cell_equal_compressible", "cell_equal_incompressible"])
def test_rve_count_is_the_models(ci, case):
    """run_cost's Gauss points = the RVEs the built FE² model holds (rigid cell: matrix elements only)."""
    cfg, mesh, pool, prepared = ci
    # (the RVE count does not depend on the scale: any φ for a calibrated case)
    spec = case_spec(cfg, case).with_fiber_scale({"fiber_volume_fraction": 0.04, "fiber_radius_nm": 100.0})
    model = build_network_model(spec, mesh, prepared, seed=1, pool=pool)
    n_rve = sum(m.n_points for m in model.materials)
    n_gp, fibers, steps = resources.run_cost(cfg, case)
    assert n_gp == n_rve
    assert resources.mesh_elements(cfg, "cell10") == mesh.n_elements
    assert steps == cfg["loading"]["n_steps"]
    # fibers scale with the seed density (Voronoi: fibers ∝ seeds; 350 at density 21)
    assert fibers == pytest.approx(350.0 * cfg["network"]["seed_density"] / 21.0)


def test_requests_grow_with_the_case():
    """Requests are linear in RVEs × steps / threads; time grows as fibers^1.49, memory linearly."""
    cfg = load_config(REPO / "config" / "config.yaml")
    coarse, fine = "cell_equal_compressible", "cell_equal_compressible_fine"
    g_c, _, _ = resources.run_cost(cfg, coarse)
    g_f, _, _ = resources.run_cost(cfg, fine)
    assert g_f > g_c
    ratio = (resources.run_expected_s(cfg, fine) / resources.run_expected_s(cfg, coarse))
    assert ratio == pytest.approx(g_f / g_c, rel=1e-12)
    def outputs_mb(config, case):  # the per-step outputs: elements x (steps + 1) snapshots
        spec = case_spec(config, case)
        return (resources.mesh_elements(config, spec.mesh) * (spec.n_steps + 1)
                * resources.OUTPUT_BYTES_PER_ELEMENT_STEP / 2 ** 20)

    mem_extra = [resources.run_mem_mb(cfg, c) - resources.BASE_MEM_MB - outputs_mb(cfg, c) for c in (coarse, fine)]
    assert mem_extra[1] / mem_extra[0] == pytest.approx(g_f / g_c, rel=1e-2)  # int rounding of MB
    # time ∝ fibers^1.49 (measured, benchmarks/scaling.py), memory ∝ fibers (the RVE states)
    dense = dict(cfg, network=dict(cfg["network"], seed_density=2 * cfg["network"]["seed_density"]))
    assert (resources.run_expected_s(dense, coarse) / resources.run_expected_s(cfg, coarse)
            == pytest.approx(2.0 ** resources.FIBER_TIME_EXPONENT, rel=1e-12))
    assert ((resources.run_mem_mb(dense, coarse) - resources.BASE_MEM_MB - outputs_mb(dense, coarse)) / mem_extra[0]
            == pytest.approx(2.0, rel=1e-2))
    # the outputs grow with the steps: 1000 steps of the fine mesh's 1836 elements are ~86 MB more than 20
    many = dict(cfg, loading=dict(cfg["loading"], n_steps=1000))
    grown = resources.run_mem_mb(many, fine) - resources.run_mem_mb(cfg, fine)
    assert grown == pytest.approx(1836 * 980 * 84 * 8 / 2 ** 20, abs=1.0)

    cfg2 = dict(cfg, run=dict(cfg["run"], threads=2))
    assert resources.run_expected_s(cfg2, coarse) == pytest.approx(resources.run_expected_s(cfg, coarse) / 2)
    # continuum runs: no fibers, a few minutes at most
    assert resources.run_cost(cfg, "rigid_linear_10")[1] == 0.0
    assert resources.run_runtime_min(cfg, "rigid_linear_10") <= 10
    assert resources.run_threads(cfg2, "rigid_linear_10") == 1


def test_a_run_too_large_for_its_memory_is_refused_before_it_starts():
    cfg = load_config(REPO / "config" / "config.yaml")
    spec = case_spec(cfg, "cell_equal_compressible")
    need = resources.check_memory(spec, 4736, 350.0, 592, mem_mb=2000)
    assert need == pytest.approx(resources.mem_mb_estimate(4736, 350.0, 592, spec.n_steps))
    with pytest.raises(ValueError, match=r"estimated peak memory \d+ MB .* exceeds the job's mem_mb \(500 MB, \+25 %\)"):
        resources.check_memory(spec, 4736, 350.0, 592, mem_mb=500)
    huge = dataclasses.replace(spec, n_steps=10 ** 9)  # the outputs alone would be ~46 TB
    with pytest.raises(ValueError, match="exceeds the machine's memory"):
        resources.check_memory(huge, 4736, 350.0, 592)


def test_run_priorities_start_the_longest_runs_first():
    """run_case's priority is the expected wall time: the fine mesh before the coarse, a deformable cell
    (RVEs in the cell too) before a rigid one, a continuum run last."""
    cfg = load_config(REPO / "config" / "config.yaml")
    p = {c: resources.run_priority(cfg, c) for c in ("cell_equal_compressible_fine", "cell_equal_compressible",
                                                    "rigid_network_10", "rigid_linear_10")}
    assert p["cell_equal_compressible_fine"] > p["cell_equal_compressible"] > p["rigid_network_10"] > 0
    assert p["rigid_linear_10"] == 0
    assert p["cell_equal_compressible"] == round(resources.run_expected_s(cfg, "cell_equal_compressible"))
    cfg2 = dict(cfg, run=dict(cfg["run"], threads=2))  # the expected wall time: halved by two threads
    assert resources.run_priority(cfg2, "cell_equal_compressible") == round(
        resources.run_expected_s(cfg, "cell_equal_compressible") / 2)


@pytest.mark.slow
def test_every_run_job_of_the_full_study_carries_its_priority(tmp_path):
    """A dry run of the full study in a copy of the workflow (nothing exists there, so every job is
    listed): every meshed case has its run_case jobs, each with the priority run_priority gives it
    (Snakemake leaves out 'priority: 0', so a missing directive fails here)."""
    import re

    from workflow_copy import copy_workflow, dry_run

    from netfem.study.cases import requested_cases

    proc = dry_run(copy_workflow(tmp_path), "config/config.yaml")
    assert proc.returncode == 0, proc.stderr[-3000:]
    cfg = load_config(REPO / "config" / "config.yaml")
    seen = {}
    for block in re.split(r"\n(?=\S*rule )", proc.stdout + proc.stderr):
        if re.match(r"\S*rule run_case:", block.strip()):
            case = re.search(r"^\s+wildcards: .*\bcase=([^,\s]+)", block, re.M).group(1)
            prio = re.search(r"^\s+priority: (\S+)", block, re.M)
            seen[case] = int(prio.group(1)) if prio else 0
    assert set(seen) == {c for c in requested_cases(cfg) if case_spec(cfg, c).mesh is not None}
    for case, prio in seen.items():
        assert prio == resources.run_priority(cfg, case), case
