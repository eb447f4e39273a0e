# Beyond the paper: a contracting cell and how far a fibrous matrix carries its pull
# (docs/contraction-study: the question, the findings and their criteria, stated before the runs).
#   snakemake -j2 --configfile config/contraction.yaml
# One DAG to claims.md (the findings C1-C7), statistics/ and the contraction figures; one run by hand:
# netfem run --config config/contraction.yaml --case NAME --seed S. The reduced study: config/ci-contraction.yaml.
results_dir: results/contraction
seeds: [1, 2, 3]
loading:
  n_steps: 20          # each loading ramped over 20 equal steps, as the paper's stretch
# the network matrix at the paper study's calibrated fiber volume fraction (docs/paper-study/fiber_scale.json:
# 10 kPa acellular tangent modulus at 10 % strain); no calibration runs here
fiber:
  A_nN: 340.0
  B: 2.5
  radius_nm: 100.0
resolutions:
  # 592 hexes as the paper's coarse mesh: the cell n³ + 3n²m = 112, the matrix 3n²k = 480, growing by
  # (15)^(1/10) = 1.31 per layer on the axes
  far: {n: 4, m: 1, k: 10}
meshes:
  far: {geometry: large_box, box_ratio: 15.0, resolution: far}
cases:
  # The network runs take their own newton_rtol (the solver's default is 1e-10): the far field's large elements
  # carry the RVE solves' absolute noise, which a contraction's small cell-surface forces do not dwarf, so the
  # macroscopic residual stalls at a floor that grows as the step's contraction shrinks: 2-3e-10 at 1 % (the 20 %
  # case's first step), 3e-9 at 0.1 % (the 2 % case's). Each case's tolerance is a few times its measured floor;
  # the displacement test (utol 1e-8) is unchanged (docs/contraction-study, Cost: the 1 % step accepted at 1e-9
  # is within 3e-11 of the stalled iterate, its Newton error estimate 1.4e-11).
  contract_linear_02: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_linear_20: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_neohookean_02: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_neohookean_20: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_network_02: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-8}
  contract_network_20: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-9}
  # the active network cell, T_a for a ~10 % volume contraction, chosen on seed 1 before the study's runs: a trial
  # run to 0.5 kPa in steps of 0.025 kPa contracted the cell radially by 2.94 %, 4.04 % and 4.97 % at 0.05, 0.075
  # and 0.1 kPa; the quadratic through them reaches 1 - 0.9^(1/3) = 3.45 % (V/V0 = 0.9) at 0.0612 kPa, rounded
  active_network: {matrix: network, cell: network, mesh: far, loading: active_cell, active_stress_kPa: 0.06, fiber_volume_fraction: 0.015953453962953293, newton_rtol: 1.0e-9}
