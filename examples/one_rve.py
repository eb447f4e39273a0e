from netfem.network import generate_pool            # or read_pool("results/networks/pool-1.nc")
from netfem.rve import RVEParams, prepare_networks, solve_uniaxial

pool = generate_pool(1, 4)                          # 4 Voronoi networks of ~350 fibers, seed 1
prepared = prepare_networks(pool)                   # once per pool; RVE ids are pool indices
params = RVEParams()                                # A = 340 nN, B = 2.5, r_f = 100 nm, φ = 0.04
result = solve_uniaxial(prepared, [0], stretch=1.10, steps=20, params=params)  # σ22 = σ33 = 0

sigma11_kPa = result.sigma_kPa[-1, 0, 0, 0]         # [step, RVE, i, j]: 10 % stretch, network 0
nu12, nu13 = result.poisson[-1, 0]                  # -ln F_ii / ln λ, i = 2, 3
nu = (nu12 + nu13) / 2                              # the RVE's Poisson ratio
print(f"network 0: {pool[0].n_fibers} fibers")
print(f"sigma11 at 10 % stretch = {sigma11_kPa:.4g} kPa")
print(f"Poisson ratio nu = {nu:.3f} (nu12 = {nu12:.3f}, nu13 = {nu13:.3f}), J = {result.volume_ratio[-1, 0]:.4f}")
