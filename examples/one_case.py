from netfem.mesh.sphere_in_box import build_cell_mesh
from netfem.network import generate_pool
from netfem.study.cases import CaseSpec
from netfem.study.run import run_case

# A tiny mesh of the eighth-cell geometry: cell fraction 0.10, divisions n, m, k = 2, 1, 3 (56 hexes;
# the study's cell10 mesh: 4, 1, 10, 592 hexes). Or netfem.study.run.load_mesh("results/meshes/cell10.msh").
mesh = build_cell_mesh("cell10", 0.10, 2, 1, 3)
loading = dict(mesh="cell10", final_stretch=1.10, n_steps=4)  # 4 steps of 2.5 % (the study: 20 of 0.5 %)

# Rigid cell in a linear (Hookean, Eq. 8) matrix: G_m = 4.2 kPa, ν_m = 0.3.
linear = CaseSpec(name="rigid_linear_10", matrix="linear", cell="rigid", G_m_kPa=4.2, nu_m=0.3, **loading)
ds_linear = run_case(linear, seed=1, mesh=mesh)

# Rigid cell in a fiber-network matrix (FE²: a network RVE at each of the 288 matrix Gauss points),
# drawn from a pool of 4 small networks (~200 fibers). φ given here; the study calibrates it.
network = CaseSpec(name="rigid_network_10", matrix="network", cell="rigid", A_matrix_nN=340.0, B=2.5,
                   fiber_radius_nm=100.0, fiber_volume_fraction=0.04, **loading)
pool = generate_pool(1, 4, seed_density=12.0)
ds_network = run_case(network, seed=1, mesh=mesh, pool=pool)

for ds in (ds_linear, ds_network):
    final = ds.isel(step=-1)
    print(f"{ds.attrs['case']}: strain {float(final.engineering_strain):.3f}, "
          f"sigma11* = {float(final.composite_stress_11):.4g} kPa, nu* = {float(final.composite_poisson_ratio):.3f}")
