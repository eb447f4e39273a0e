"""FE² runs: patch test against single RVEs, rigid and network cells, resume, convergence.

Small networks (seed density 7: ~110-130 fibers instead of ~350), tiny meshes (a 3×3×3 box, the
gmsh cell mesh with n, m, k = 2, 1, 3: 20 cell + 36 matrix elements) and few load steps keep
the whole file fast; the physics asserted does not depend on those sizes.
"""

import json
import logging

import numpy as np
import pytest
import xarray as xr

from netfem.cli import main as cli_main
from netfem.fem.assembly import MechanicalProblem
from netfem.fem.boundary import affine_bcs, paper_bcs
from netfem.fem.constraints import CellPressure
from netfem.fem.materials import Section
from netfem.fem.materials.network import NetworkMaterial
from netfem.mesh.box import box_mesh
from netfem.mesh.model import CELL
from netfem.network import generate_pool, write_pool
from netfem.network.orientation import orientation_tensors
from netfem.fem.solver import NewtonOptions, PathState, solve_path
from netfem.rve import RVEParams, prepare_networks, solve_deformation_path, solve_uniaxial
from netfem.study import checkpoint as ckpt
from netfem.study.cases import CaseSpec
from netfem.study.multiscale import (PREVIOUS_SOLVER_DEFAULTS, NetworkRecorder, assign_networks, build_network_model,
                                    rve_params, run_network)
from netfem.study.run import run_to_files

BASE = dict(final_stretch=1.05, n_steps=4, G_m_kPa=4.2, nu_m=0.3, A_matrix_nN=340.0, A_cell_nN=340.0, B=2.5,
            fiber_radius_nm=100.0, fiber_volume_fraction=0.04, threads=1)
TIMING = {"step_time_s", "run_time_s", "rve_time_s"}


@pytest.fixture(scope="module")
def pool():
    return generate_pool(21, 4, seed_density=7.0)


@pytest.fixture(scope="module")
def prepared(pool):
    return prepare_networks(pool)


@pytest.fixture(scope="module")
def cell_mesh():
    from netfem.mesh.sphere_in_box import build_cell_mesh

    return build_cell_mesh("t", 0.10, 2, 1, 3)


def spec(name, cell, mesh="t", **kw):
    return CaseSpec(name=name, matrix="network", cell=cell, mesh=mesh, **{**BASE, **kw})


@pytest.fixture(scope="module")
def runs(cell_mesh, pool, prepared):
    """The tiny-mesh runs several tests look at (each run once)."""
    out = {}
    for name, cell, kw in (("none", "none", {}), ("rigid", "rigid", {}),
                           ("comp", "network", {"cell_pressure": "none"}),
                           ("incomp", "network", {"cell_pressure": "incompressible"})):
        out[name] = run_network(spec(name, cell, **kw), 3, cell_mesh, pool, prepared=prepared)
    return out


def same_dataset(a: xr.Dataset, b: xr.Dataset, skip=TIMING):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        if name not in skip:
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


# ----------------------------------------------------------------------------- assignment
def test_network_assignment_is_seeded_case_independent_and_with_replacement():
    a = assign_networks(592, 100, 1)
    np.testing.assert_array_equal(a, assign_networks(592, 100, 1))  # same seed, same draw (any case)
    assert not np.array_equal(a, assign_networks(592, 100, 2))      # another seed, another draw
    assert a.min() >= 0 and a.max() < 100
    assert np.unique(a).size < a.size                                # with replacement
    # prefix-stable: a mesh with fewer elements gets the first draws
    np.testing.assert_array_equal(assign_networks(100, 100, 1), a[:100])
    with pytest.raises(ValueError, match="pool_size"):
        assign_networks(10, 0, 1)


# ----------------------------------------------------------------------------- patch test
#: the patch test's deformations: a general F (shear included), and the deformation of each loading mode of the
#: box (netfem.theory.loading_modes: equibiaxial, plane strain, confined compression; the free stretches a
#: plausible lateral contraction)
PATCH_F = {"general": np.array([[1.06, 0.03, 0.00], [0.01, 0.97, 0.02], [0.00, -0.01, 0.98]]),
           "equibiaxial": np.diag([1.05, 1.05, 0.95]), "plane_strain": np.diag([1.06, 1.0, 0.97]),
           "confined_compression": np.diag([1.0, 1.0, 0.94])}


@pytest.mark.parametrize("which", sorted(PATCH_F))
def test_patch_test_every_gauss_point_follows_the_single_rve_path(prepared, which):
    # Every element holds network 1, every boundary node follows u = s (F - I) X, on a distorted mesh: the FE
    # solution is homogeneous (hex8 reproduces affine fields), so every Gauss point must carry the stress of
    # one RVE loaded along the same path F_s = I + s (F - I) (netfem.rve.solve_deformation_path, 4 equal
    # increments).
    mesh = box_mesh((3, 3, 3), distortion=0.2, seed=4)
    F = PATCH_F[which]
    mat = NetworkMaterial(prepared, np.full(mesh.n_elements, 1), RVEParams())
    problem = MechanicalProblem(mesh.nodes, mesh.hexes, [Section(mat, np.arange(mesh.n_elements))],
                                affine_bcs(mesh, F))
    affine = (mesh.nodes @ (F - np.eye(3)).T).ravel()[problem.free_dofs]
    x0 = np.zeros(problem.n_unknowns)
    problem.linearize(x0, 0.0)
    problem.accept()
    state = PathState(0, 0.0, x0)
    stresses = []
    solve_path(problem, np.linspace(0.0, 1.0, 5), state=state, predictor=True, first_guess=lambda s: s * affine,
                  on_step=lambda k, x, rec: stresses.append(problem.gauss_cauchy().copy()))
    np.testing.assert_allclose(state.x, affine, rtol=0, atol=1e-10)  # homogeneous solution
    ref = solve_deformation_path(prepared, [1], F, steps=4)
    scale = prepared.stress_scale_kPa()[1]  # A / L² of network 1 (default RVEParams)
    for s, sig in enumerate(stresses, start=1):
        expect = ref.sigma[s, 0] * scale
        assert np.abs(sig - expect).max() <= 1e-8 * np.abs(expect).max(), f"step {s}"


def test_uniform_network_under_paper_bcs_is_close_to_the_single_rve_uniaxial_response(prepared, pool, capsys):
    # The same uniform mesh under Fig. 1b's conditions. A single network is anisotropic: uniaxial stress
    # of one RVE (solve_uniaxial: F = diag(λ, F22, F33), σ22 = σ33 = 0) leaves shear stresses that the
    # frictionless symmetry planes cannot carry, so the FE solution is not homogeneous and need not be
    # equal; report the difference. What is backed: F = diag(λ, F22, F33) of the single-RVE solution
    # is kinematically admissible here, so the FE equilibrium (an energy minimum over a larger set)
    # cannot need more work: ∫ F1 dλ (FE) ≤ ∫ σ11 A dλ of the homogeneous field (up to the solver
    # tolerance and the path dependence of floppy networks, 1 %).
    mesh = box_mesh((2, 2, 2))
    sp = spec("uniform", "none", mesh=mesh.name, final_stretch=1.10, n_steps=10)
    model = build_network_model(sp, mesh, prepared, 0, element_networks=np.full(mesh.n_elements, 2))
    x0 = np.zeros(model.problem.n_unknowns)
    model.problem.linearize(x0, 0.0)
    model.problem.accept()
    rec = NetworkRecorder(model, pool, sp.n_steps)
    rec.record(0, x0, 0.0)
    loads = sp.stretches() - 1
    solve_path(model.problem, loads, state=PathState(0, 0.0, x0), predictor=True,
                  first_guess=lambda s: s * model.first_guess_unit,
                  on_step=lambda k, x, r: rec.record(k, x, float(loads[k]), r))
    fe_s = rec.arrays["composite_stress_11"]
    fe_nu = rec.arrays["composite_poisson_ratio"]
    uni = solve_uniaxial(prepared, [2], 1.10, steps=10)
    s_uni = uni.sigma_kPa[:, 0, 0, 0]
    nu_uni = uni.poisson[-1, 0].mean()
    with capsys.disabled():
        print(f"\nuniform network 2, 10 %: FE sigma11 {fe_s[-1]:.4f} kPa, nu* {fe_nu[-1]:.3f}; single RVE "
              f"uniaxial sigma11 {s_uni[-1]:.4f} kPa, nu {nu_uni:.3f} (rel. diff sigma "
              f"{fe_s[-1] / s_uni[-1] - 1:+.3f})")
    # nominal force per unit reference area: Cauchy σ11 × current lateral area
    lam = sp.stretches()
    area_fe = rec.arrays["x1_face_area"]
    area_uni = uni.F[:, 0, 1, 1] * uni.F[:, 0, 2, 2]
    work_fe = np.trapezoid(fe_s * area_fe, lam)
    work_uni = np.trapezoid(s_uni * area_uni, lam)
    assert work_fe <= 1.01 * work_uni
    assert np.all(np.diff(fe_s) > 0)  # tension stiffens (Eq. 3)


# ----------------------------------------------------------------------------- cells
def test_rigid_cell_nodes_never_move_and_the_cell_stiffens_the_composite(runs, cell_mesh):
    rigid, none = runs["rigid"], runs["none"]
    u = rigid["displacement"].values[:, cell_mesh.cell_nodes]
    assert np.all(u == 0.0)
    assert np.all(np.isnan(rigid["gauss_stress"].values[:, cell_mesh.element_region == CELL]))
    # Same seed and mesh: the matrix elements hold the same networks in both runs; fixing the cell
    # nodes only adds constraints (minimum potential energy), so the composite carries more stress.
    s_r = rigid["composite_stress_11"].values
    s_n = none["composite_stress_11"].values
    assert np.all(s_r[1:] > s_n[1:]), (s_r, s_n)
    assert np.array_equal(rigid["element_network"].values, none["element_network"].values)


def test_incompressible_cell_keeps_its_volume_and_compressible_does_not(runs):
    inc, comp = runs["incomp"], runs["comp"]
    assert np.abs(inc["cell_volume_ratio"].values - 1.0).max() <= 1e-8   # Eq. (10), every step
    assert abs(float(comp["cell_volume_ratio"][-1]) - 1.0) > 1e-4         # the constraint is active
    assert np.all(comp["cell_pressure"].values == 0.0)
    assert abs(float(inc["cell_pressure"][-1])) > 0.0
    np.testing.assert_array_equal(inc["cell_traction_pressure"].values,
                                  -np.repeat(inc["cell_pressure"].values[:, None], inc.sizes["cell_quad"], 1))


def test_pressure_forced_to_zero_is_the_compressible_cell_bit_for_bit(runs, cell_mesh, prepared):
    # The cell-pressure constraint with p ≡ 0 (mode "none") in the problem changes nothing.
    sp = spec("comp", "network", cell_pressure="none")
    model = build_network_model(sp, cell_mesh, prepared, 3)
    problem = MechanicalProblem(cell_mesh.nodes, cell_mesh.hexes, model.problem.sections,
                                paper_bcs(cell_mesh, rigid_cell=False),
                                constraints=[CellPressure(cell_mesh, mode="none")])
    x0 = np.zeros(problem.n_unknowns)
    problem.linearize(x0, 0.0)
    problem.accept()
    disp = []
    loads = sp.stretches() - 1
    solve_path(problem, loads, state=PathState(0, 0.0, x0), predictor=True,
                  first_guess=lambda s: s * model.first_guess_unit,
                  on_step=lambda k, x, r: disp.append(problem.displacement(x, float(loads[k]))))
    np.testing.assert_array_equal(np.array(disp), runs["comp"]["displacement"].values[1:])


# ----------------------------------------------------------------------------- outputs
def test_outputs_of_a_network_cell_run(runs, cell_mesh, pool):
    ds = runs["incomp"]
    om = ds["element_omega"].values
    np.testing.assert_allclose(np.trace(om, axis1=2, axis2=3), 1.0, atol=1e-12)   # Eq. (11): trace 1
    np.testing.assert_allclose(om, np.swapaxes(om, 2, 3), atol=1e-15)
    # step 0: the undeformed networks' Ω, element by element
    nets = ds["element_network"].values
    ref = orientation_tensors(pool.node_xyz, pool.fiber_nodes, pool.node_offset, pool.fiber_offset)
    np.testing.assert_allclose(om[0], ref[nets], atol=1e-12)
    # the representative RVE is a cell element; its fibers are unstretched only at λ = 1
    rep = json.loads(ds.attrs["representative_rve"])
    assert cell_mesh.element_region[rep["element"]] == CELL and rep["region"] == "cell"
    lam = ds["rve_fiber_stretch"].values
    assert lam.shape == (ds.sizes["snapshot"], pool[rep["network"]].n_fibers) and np.all(lam > 0)
    assert np.all(np.diff(ds["rve_snapshot_strain"].values) > 0)
    # cell measures exist and are finite after step 0; tractions on every cell-surface quad
    assert np.all(np.isfinite(ds["cell_dimension_ratio_1"].values))
    assert ds["cell_traction_network"].shape == (ds.sizes["step"], cell_mesh.cell_surface_quads.shape[0])
    assert float(ds["cell_dimension_ratio_1"][0]) == 1.0
    assert np.all(ds["rve_factorizations"].values[1:] > 0) and np.all(ds["newton_iterations"].values[1:] > 0)


def test_the_previous_solver_defaults_reach_the_same_state(runs, cell_mesh, pool, prepared):
    # Both settings solve the same discrete equations (the macroscopic residual to NewtonOptions.rtol,
    # every RVE to its own force tolerance), so on a path where every RVE stays on its branch they must
    # agree to the solver tolerances, far below the 1e-6 relative the study accepts for sigma11 and nu*.
    # the settings compared do differ (else this test could not fail): on this tiny mesh no RVE
    # exhausts a budget of 1000, so the displacement test is what differs in practice
    assert PREVIOUS_SOLVER_DEFAULTS["newton"]["displacement_test"] != NewtonOptions().displacement_test
    assert PREVIOUS_SOLVER_DEFAULTS["rve"]["max_factorizations"] != RVEParams().max_factorizations
    prev = run_network(spec("comp", "network", cell_pressure="none"), 3, cell_mesh, pool, prepared=prepared,
                       options=NewtonOptions(**PREVIOUS_SOLVER_DEFAULTS["newton"]),
                       rve_solver=PREVIOUS_SOLVER_DEFAULTS["rve"])
    now = runs["comp"]
    for key in ("composite_stress_11", "composite_poisson_ratio"):
        a, b = now[key].values[1:], prev[key].values[1:]
        assert np.abs(a - b).max() <= 1e-6 * np.abs(a).max(), key
    u_now, u_prev = now["displacement"].values, prev["displacement"].values
    assert np.abs(u_now - u_prev).max() <= 1e-6 * np.abs(u_now).max()
    # the run file records the settings it was run with
    for section in json.loads(prev.attrs["rve_params"]).values():
        assert {k: section[k] for k in PREVIOUS_SOLVER_DEFAULTS["rve"]} == PREVIOUS_SOLVER_DEFAULTS["rve"]
    assert json.loads(prev.attrs["newton_options"])["displacement_test"] == "applied"


def test_rve_solver_settings_are_checked_and_cannot_change_the_physics():
    sp = spec("comp", "network", cell_pressure="none")
    assert rve_params(sp, 340.0, {"rtol": 1e-9}).rtol == 1e-9
    with pytest.raises(ValueError, match="'A_nN'"):
        rve_params(sp, 340.0, {"A_nN": 1.0})
    with pytest.raises(ValueError, match="'rtoll'"):
        rve_params(sp, 340.0, {"rtoll": 1e-9})


def test_macroscopic_newton_converges_quadratically(runs):
    # Consistent RVE tangents: the estimated order log(r_{k+1}/r_k) / log(r_k/r_{k-1}) of the last
    # iterations above round-off (1e-11) is about 2 (1.5: some margin for the estimate itself).
    orders = []
    for ds in runs.values():
        for r in ds["newton_residuals"].values[1:]:
            r = r[np.isfinite(r)]
            r = r[r > 1e-11]
            if r.size >= 3 and r[-1] < 1e-4:
                orders.append(np.log(r[-1] / r[-2]) / np.log(r[-2] / r[-3]))
    assert len(orders) >= 4
    assert np.median(orders) >= 1.5, orders


# ----------------------------------------------------------------------------- resume
class Killed(Exception):
    pass


def test_resume_from_a_checkpoint_is_bit_identical(runs, cell_mesh, pool, prepared, tmp_path, caplog):
    sp = spec("incomp", "network", cell_pressure="incompressible")
    path = tmp_path / "run.nc.checkpoint.npz"

    def kill_after_2(k):
        if k == 2:
            raise Killed

    with pytest.raises(Killed):
        run_network(sp, 3, cell_mesh, pool, checkpoint=path, after_step=kill_after_2, prepared=prepared)
    assert path.is_file()
    with caplog.at_level(logging.INFO, logger="netfem.run"):
        resumed = run_network(sp, 3, cell_mesh, pool, checkpoint=path, prepared=prepared)
    assert "resuming from checkpoint" in caplog.text and resumed.attrs["resumed"] == "true"
    same_dataset(resumed, runs["incomp"])
    # another seed's checkpoint is not used: logged, and the run starts over
    caplog.clear()

    def stop_at_1(k):
        if k == 1:
            raise Killed

    with caplog.at_level(logging.WARNING), pytest.raises(Killed):
        run_network(sp, 4, cell_mesh, pool, checkpoint=path, after_step=stop_at_1, prepared=prepared)
    assert "belongs to another run" in caplog.text and "resuming" not in caplog.text
    assert ckpt.read_checkpoint(path, {"seed": 4})[0]["step"] == 1  # overwritten by the new run


def test_a_checkpoint_made_with_other_rve_settings_is_not_resumed(cell_mesh, pool, prepared, tmp_path, caplog):
    # Other RVE settings may reach other equilibria (saddle escapes): such a checkpoint is another run.
    sp = spec("comp", "network", cell_pressure="none")
    path = tmp_path / "run.nc.checkpoint.npz"

    def stop_at_0(k):
        raise Killed

    with pytest.raises(Killed):
        run_network(sp, 3, cell_mesh, pool, checkpoint=path, after_step=stop_at_0, prepared=prepared)
    with caplog.at_level(logging.WARNING), pytest.raises(Killed):
        run_network(sp, 3, cell_mesh, pool, checkpoint=path, after_step=stop_at_0, prepared=prepared,
                    rve_solver=PREVIOUS_SOLVER_DEFAULTS["rve"])
    assert "rve_params differs" in caplog.text and "resuming" not in caplog.text


def test_cli_runs_a_network_case_and_removes_its_checkpoint(cell_mesh, pool, tmp_path):
    from netfem.mesh.io import write_mesh

    write_mesh(cell_mesh, tmp_path / "t.msh")
    write_pool(pool, tmp_path / "pool-21.nc")       # the fixture's pool is seed 21's: the run is seed 21's
    sp = spec("cell_equal_incompressible", "network", cell_pressure="incompressible", n_steps=2)
    out = tmp_path / "runs" / "seed-21.nc"
    args = ["run", "--spec", sp.to_json(), "--seed", "21", "--mesh-file", str(tmp_path / "t.msh"),
            "--out", str(out)]
    assert cli_main(args) == 2  # a network case without --pool: a clean error
    assert cli_main(args + ["--pool", str(tmp_path / "pool-21.nc")]) == 0
    assert not ckpt.checkpoint_path(out).exists()
    with xr.open_dataset(out) as ds:
        assert ds.sizes["step"] == 3 and "element_omega" in ds and "cell_pressure" in ds
    assert out.with_suffix(".xdmf").is_file()
    assert "omega_11" in out.with_suffix(".xdmf").read_text()


def test_an_unreadable_or_foreign_checkpoint_is_ignored_with_a_warning(tmp_path, caplog):
    path = tmp_path / "x.nc.checkpoint.npz"
    path.write_bytes(b"not a zip file")
    with caplog.at_level(logging.WARNING):
        assert ckpt.read_checkpoint(path, {"seed": 1}) is None
    assert "unreadable" in caplog.text
    ckpt.write_checkpoint(path, {"seed": 1, "spec": "a"}, {"x": np.arange(3.0)})
    meta, arrays = ckpt.read_checkpoint(path, {"seed": 1, "spec": "a"})
    np.testing.assert_array_equal(arrays["x"], np.arange(3.0))
    assert meta["seed"] == 1 and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # atomic
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert ckpt.read_checkpoint(path, {"seed": 1, "spec": "b"}) is None
    assert "spec differs" in caplog.text
    assert ckpt.checkpoint_path(tmp_path / "seed-1.nc").name == "seed-1.nc.checkpoint.npz"


# ----------------------------------------------------------------------------- crosslink bending
def test_a_network_case_with_bending_runs_with_consistent_tangents(runs, cell_mesh, pool, prepared):
    # CaseSpec.bending_scale reaches every Gauss point's RVE (netfem.rve.bending): the run records it, the
    # composite stress differs from the truss run's on the same networks, and the macroscopic Newton still
    # converges quadratically (the condensed tangent with springs is consistent; estimate as in
    # test_macroscopic_newton_converges_quadratically). A truss preparation is refused for it.
    import json

    sp = spec("none", "none", bending_scale=1.0)
    with pytest.raises(ValueError, match="bending"):
        run_network(sp, 3, cell_mesh, pool, prepared=prepared)
    ds = run_network(sp, 3, cell_mesh, pool)
    rec = ds.attrs["rve_params"]
    rec = json.loads(rec) if isinstance(rec, str) else rec
    assert all(p["bending_scale"] == 1.0 for p in (rec.values() if isinstance(rec, dict) else rec))
    truss = runs["none"]
    assert np.array_equal(ds["element_network"].values, truss["element_network"].values)
    s_b, s_t = ds["composite_stress_11"].values, truss["composite_stress_11"].values
    assert np.all(np.abs(s_b[1:] - s_t[1:]) > 1e-3 * np.abs(s_t[1:]))
    orders = []
    for r in ds["newton_residuals"].values[1:]:
        r = r[np.isfinite(r)]
        r = r[r > 1e-11]
        if r.size >= 3 and r[-1] < 1e-4:
            orders.append(np.log(r[-1] / r[-2]) / np.log(r[-2] / r[-3]))
    assert len(orders) >= 1 and np.median(orders) >= 1.5, orders
