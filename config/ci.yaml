# The reduced study: the same DAG as config/config.yaml, small enough for CI.
# Outputs apart from the full study's, which a CI run must never overwrite.
results_dir: results/ci
# Seeds 1 and 3 (two samples are what the t-tests need). Pool 2 used to make every
# run ~10x slower (rigid_network_00 287 s); since the RVE budget went from 60 to 1000 (2000 now) and the
# 60-factorization saddle escapes it takes 12.7 s (pool 1: 5-6 s; measured at budget 1000), so any seeds do.
seeds: [1, 3]
loading:
  final_stretch: 1.10
  n_steps: 4
fiber:                 # the same calibration as the paper's study, on the reduced runs
  calibration: {target_tangent_modulus_kPa: 10.0, at_strain: 0.10}
network:
  pool_size: 6
  seed_density: 12.0   # ~200 fibers per network instead of ~350: RVE solves ~2x cheaper
resolutions:
  coarse: {n: 2, m: 1, k: 3}
  fine: {n: 3, m: 1, k: 4}
meshes:
  cell05: {cell_fraction: 0.05, resolution: coarse}
  cell10: {cell_fraction: 0.10, resolution: coarse}
  cell10_fine: {cell_fraction: 0.10, resolution: fine}
cases:
  rigid_linear_00: {matrix: linear, cell: none}
  rigid_linear_10: {matrix: linear, cell: rigid, mesh: cell10}
  rigid_neohookean_00: {matrix: neohookean, cell: none}
  rigid_neohookean_10: {matrix: neohookean, cell: rigid, mesh: cell10}
  rigid_network_00: {matrix: network, cell: none, mesh: cell05}
  rigid_network_10: {matrix: network, cell: rigid, mesh: cell10}
  cell_equal_compressible: {matrix: network, cell: network, mesh: cell10, cell_pressure: none}
  cell_equal_incompressible: {matrix: network, cell: network, mesh: cell10, cell_pressure: incompressible}
  cell_equal_bulk: {matrix: network, cell: network, mesh: cell10, cell_pressure: bulk, K_cell_kPa: 1.0}
  # the Eq. (5) correction, staggered (claims.md "Beyond the paper"; l = 5 um: at 20 um it did not settle at
  # phi = 0.04; with the calibrated phi the RVE edge is larger, so l/L is smaller)
  rigid_network_10_eq5: {matrix: network, cell: rigid, mesh: cell10, eq5_correction: true, eq5_macro_length_um: 5.0}
  # the mesh-refinement check (padded element dimension, refinement figure and claim)
  cell_equal_compressible_fine: {matrix: network, cell: network, mesh: cell10_fine, cell_pressure: none}
# A sweep beyond the paper (same machinery as for A, B, φ): the rigid linear
# case over more cell fractions.
sweeps:
  fraction:
    base: rigid_linear_10
    vary: {cell_fraction: [0.05, 0.20]}
