# The paper's whole study (Lai et al. 2013), run by `snakemake -j2`.
# Validated against workflow/schemas/config.schema.yaml (defaults filled there).

# Pool seeds: one pool of networks per seed; each network case runs once per
# seed (n = 3 in the paper). Continuum cases are deterministic: first seed only.
seeds: [1, 2, 3]

loading:               # paper §2.1: 0.5 % stretch per step, 20 steps to 10 %
  final_stretch: 1.10
  n_steps: 20

continuum:             # Eqs. (8)-(9)
  G_m_kPa: 4.2
  nu_m: 0.3

fiber:                 # Eqs. (3)-(4) and the RVE's physical scale (README, Reproduction notes)
  A_nN: 340.0
  B: 2.5
  radius_nm: 100.0
  volume_fraction: 0.04  # the reference φ of the calibration runs; the study's φ is derived from the target
  calibration:           # Discussion: 2 mg/mL acellular gels have a tangent modulus on the order of 10 kPa
    target_tangent_modulus_kPa: 10.0
    at_strain: 0.10
    case: rigid_network_00

network:
  pool_size: 100
  seed_density: 21.0   # Voronoi seeds per unit volume, ~350 fibers per network
  short_fiber_tol: 0.001  # fibers shorter than this (RVE edge 1) are collapsed (docs/facts.md, Networks); README, Cost

# Mesh resolutions: n divisions along block edges, m radially inside the cell,
# k radially in the matrix (docs/facts.md, Meshes; coarse ≈ paper's 608 elements).
resolutions:
  coarse: {n: 4, m: 1, k: 10}
  fine: {n: 6, m: 1, k: 14}

meshes:
  cell05: {cell_fraction: 0.05, resolution: coarse}
  cell10: {cell_fraction: 0.10, resolution: coarse}
  cell15: {cell_fraction: 0.15, resolution: coarse}
  cell10_fine: {cell_fraction: 0.10, resolution: fine}

# Every case of the paper. `cell: none` = no cell: for continuum matrices the
# constitutive law itself (paper §2.2.1), for the network the given mesh with
# every element ECM.
cases:
  rigid_linear_00: {matrix: linear, cell: none}
  rigid_linear_05: {matrix: linear, cell: rigid, mesh: cell05}
  rigid_linear_10: {matrix: linear, cell: rigid, mesh: cell10}
  rigid_linear_15: {matrix: linear, cell: rigid, mesh: cell15}
  rigid_neohookean_00: {matrix: neohookean, cell: none}
  rigid_neohookean_05: {matrix: neohookean, cell: rigid, mesh: cell05}
  rigid_neohookean_10: {matrix: neohookean, cell: rigid, mesh: cell10}
  rigid_neohookean_15: {matrix: neohookean, cell: rigid, mesh: cell15}
  rigid_network_00: {matrix: network, cell: none, mesh: cell05}
  rigid_network_05: {matrix: network, cell: rigid, mesh: cell05}
  rigid_network_10: {matrix: network, cell: rigid, mesh: cell10}
  rigid_network_15: {matrix: network, cell: rigid, mesh: cell15}
  # §2.2.2 (a)-(c): A_cell / A_matrix
  cell_stiffer_matrix_compressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 3400.0, A_cell_nN: 340.0, cell_pressure: none}
  cell_stiffer_matrix_incompressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 3400.0, A_cell_nN: 340.0, cell_pressure: incompressible}
  cell_stiffer_cell_compressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 3400.0, cell_pressure: none}
  cell_stiffer_cell_incompressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 3400.0, cell_pressure: incompressible}
  cell_equal_compressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 340.0, cell_pressure: none}
  cell_equal_incompressible: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 340.0, cell_pressure: incompressible}
  # Mesh refinement check (§2.2.2): case (c) compressible on the fine mesh
  cell_equal_compressible_fine: {matrix: network, cell: network, mesh: cell10_fine, A_matrix_nN: 340.0, A_cell_nN: 340.0, cell_pressure: none}
  # Beyond the paper: a moderately compressible cell, p = -K_c (V/V0 - 1)
  cell_stiffer_matrix_bulk: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 3400.0, A_cell_nN: 340.0, cell_pressure: bulk, K_cell_kPa: 1.0}
  cell_stiffer_cell_bulk: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 3400.0, cell_pressure: bulk, K_cell_kPa: 1.0}
  cell_equal_bulk: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 340.0, cell_pressure: bulk, K_cell_kPa: 1.0}
  # Beyond the paper, not in the default study: the Eq. (5) correction (docs/science.md), solved staggered.
  # Its size scales with the macroscopic length l in RVE edges. At the calibrated L ~ 9.4 um, seed 1, 20 steps
  # (docs/paper-study/eq5.md): on the reduced mesh it settles at l = 2, 10-19 um and stops at 5 and 20 um, on the
  # study's mesh it stops at 10 and 20 um (an RVE at a snap-through makes the staggered force flip): no l is safe;
  # its sigma11 change has no fixed sign (mesh and pool dependent), nu* rises by 0.001-0.015. Uncomment to try:
  # cell_equal_compressible_eq5: {matrix: network, cell: network, mesh: cell10, A_matrix_nN: 340.0, A_cell_nN: 340.0, cell_pressure: none, eq5_correction: true, eq5_macro_length_um: 10.0}

# Beyond the paper: the Discussion's hypothesis answered quantitatively. The equal-stiffness cell with
# p = -K_c (V/V0 - 1) over K_c = 0.01 ... 100 times the calibrated acellular network's tangent modulus
# (10 kPa), with cell_equal_bulk (K_c = 1 kPa) in between; cell_equal_compressible (K_c = 0) and
# cell_equal_incompressible (K_c -> infinity) are the limits.
sweeps:
  cell_bulk_modulus:
    base: cell_equal_bulk
    vary: {K_cell_kPa: [0.1, 10.0, 100.0, 1000.0]}
