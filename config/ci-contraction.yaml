# The reduced contraction study: the same DAG as config/contraction.yaml (docs/contraction-study), small enough
# for CI (tests/test_workflow_contraction.py). Outputs apart from the full study's, which a CI run must never
# overwrite.
#   snakemake -j2 --configfile config/ci-contraction.yaml
results_dir: results/ci-contraction
# two seeds: what a t-test over seeds needs
seeds: [1, 2]
loading:
  n_steps: 2
# the full study's network matrix (config/contraction.yaml): the same fiber law and φ on far smaller RVEs
fiber:
  A_nN: 340.0
  B: 2.5
  radius_nm: 100.0
network:
  pool_size: 3
  seed_density: 7.0    # ~120 fibers per network (measured: 361 in pool 1) instead of ~350 at the default 21
resolutions:
  # 92 hexes: the cell n³ + 3n²m = 20, the matrix 3n²k = 72, growing by 15^(1/6) = 1.57 per layer on the axes, so
  # that three node layers fall in the decay exponent's fit range 1.5a-5a (k = 3 leaves one: no fit)
  far: {n: 2, m: 1, k: 6}
meshes:
  far: {geometry: large_box, box_ratio: 15.0, resolution: far}
cases:
  contract_linear_02: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_linear_20: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_neohookean_02: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_neohookean_20: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_network_02: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-9}
  contract_network_20: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-9}
  active_network: {matrix: network, cell: network, mesh: far, loading: active_cell, active_stress_kPa: 0.5, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-9}
