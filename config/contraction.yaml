# Beyond the paper: a contracting cell and how far a fibrous matrix carries its pull
# (docs/contraction-study: the question, the findings and their criteria, stated before the runs).
#   snakemake -j2 --configfile config/contraction.yaml
# Not runnable end to end yet: its analysis (profiles, decay exponents, findings) is still to come; the runs
# and the meshes are (netfem run --config config/contraction.yaml --case NAME --seed S).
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
  # a rigid cell contracting by 2 % (linear for the continua) and by 20 % (enough to align fibers), the outer
  # faces fixed (a gel anchored to its frame)
  contract_linear_02: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_linear_20: {matrix: linear, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_neohookean_02: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02}
  contract_neohookean_20: {matrix: neohookean, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20}
  contract_network_02: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.02, fiber_volume_fraction: 0.015953453962953293}
  contract_network_20: {matrix: network, cell: rigid, mesh: far, loading: cell_contraction, contraction: 0.20, fiber_volume_fraction: 0.015953453962953293}
