$schema: "https://json-schema.org/draft/2020-12/schema"
title: netfem study configuration
description: >
  One parameter study: loading, material constants, network pools, meshes and
  the cases to run. Every key is checked; unknown keys are errors.
type: object
additionalProperties: false
required: [seeds, cases, meshes]
properties:
  results_dir:
    description: Directory of every output (a reduced study keeps its own, so it never overwrites the full one).
    type: string
    minLength: 1
    default: results
  seeds:
    description: Pool seeds; each network case runs once per seed, continuum cases on the first.
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    uniqueItems: true
  loading:
    description: The uniaxial load path (paper §2.1).
    type: object
    additionalProperties: false
    default: {}
    properties:
      final_stretch:
        description: Stretch λ1 of the +1 face at the last step (1.10 = 10 %); uniaxial tension, as in the paper.
        type: number
        exclusiveMinimum: 1
        default: 1.10
      n_steps:
        description: Equal load steps from λ1 = 1 to final_stretch.
        type: integer
        minimum: 1
        default: 20
  continuum:
    description: The continuum matrices, Eqs. (8)-(9).
    type: object
    additionalProperties: false
    default: {}
    properties:
      G_m_kPa: {description: Matrix shear modulus (kPa), type: number, exclusiveMinimum: 0, default: 4.2}
      nu_m: {description: Matrix Poisson's ratio, type: number, exclusiveMinimum: -1, default: 0.3}
  fiber:
    description: The fiber law, Eqs. (3)-(4), and the RVE's physical scale.
    type: object
    additionalProperties: false
    default: {}
    properties:
      A_nN: {description: Fiber stiffness A of Eq. (3) (nN), type: number, exclusiveMinimum: 0, default: 340.0}
      B: {description: Fiber nonlinearity B of Eq. (3), type: number, exclusiveMinimum: 0, default: 2.5}
      radius_nm: {description: Fiber radius r_f (nm) for the RVE's physical scale, type: number, exclusiveMinimum: 0, default: 100.0}
      volume_fraction: {description: "Fiber volume fraction φ for the RVE's physical scale; with `calibration`, the reference φ at which the calibration runs are made", type: number, exclusiveMinimum: 0, default: 0.04}
      calibration:
        description: >
          Derive the study's fiber volume fraction from a target the paper gives: the acellular
          network composite (`case`) is run at the reference `volume_fraction` for every seed, and
          φ = volume_fraction · target / (mean over the seeds of its tangent modulus at `at_strain`)
          is used by every network case that does not set its own fiber_volume_fraction
          (netfem.study.calibration). Absent: φ = volume_fraction as given.
        type: object
        additionalProperties: false
        required: [target_tangent_modulus_kPa, at_strain]
        properties:
          target_tangent_modulus_kPa: {description: "Tangent modulus (kPa) the acellular network composite has at at_strain (paper, Discussion: ~10 kPa for 2 mg/mL gels)", type: number, exclusiveMinimum: 0}
          at_strain: {description: "Engineering strain of the target: the strain of a load step, in (0, final_stretch - 1]", type: number, exclusiveMinimum: 0}
          case: {description: "The acellular network case the calibration runs (matrix network, cell none)", type: string, default: rigid_network_00}
  network:
    description: The pools of Voronoi networks (paper §2.2.1), one per seed.
    type: object
    additionalProperties: false
    default: {}
    properties:
      pool_size: {description: Networks per pool, type: integer, minimum: 1, default: 100}
      seed_density: {description: Voronoi seeds per unit volume of the seeding box, type: number, exclusiveMinimum: 0, default: 21.0}
      short_fiber_tol: {description: 'Fibers shorter than this (RVE edge = 1) are collapsed into one crosslink (README, Cost: 0.01 makes network runs 0.56-0.73x as costly and changes the networks)', type: number, minimum: 0, exclusiveMaximum: 0.1, default: 0.001}
  resolutions:
    description: Named mesh resolutions (block divisions n, radial cell m, radial matrix k).
    type: object
    default:
      coarse: {n: 4, m: 1, k: 10}
      fine: {n: 6, m: 1, k: 14}
    additionalProperties:
      description: One resolution.
      type: object
      additionalProperties: false
      required: [n, m, k]
      properties:
        n: {description: Elements along each edge of the cell's blocks, type: integer, minimum: 1}
        m: {description: Elements radially inside the cell, type: integer, minimum: 1}
        k: {description: Elements radially in the matrix, type: integer, minimum: 1}
  meshes:
    description: Named meshes of the cell-in-box geometry.
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      description: One mesh.
      type: object
      additionalProperties: false
      required: [resolution]
      properties:
        geometry:
          description: "cell_in_box (default): the paper's cell in the unit cube, 7 gmsh blocks, at cell_fraction; large_box: a small cell in a box of edge box_ratio cell radii, graded radially (the far field of a contracting cell)"
          enum: [cell_in_box, large_box]
        cell_fraction: {description: "Cell volume fraction of the unit cube (the meshed eighth sphere's volume); required for cell_in_box", type: number, exclusiveMinimum: 0}
        box_ratio: {description: "large_box: box edge over cell radius (the box edge is 1, the cell radius 1/box_ratio); required for it", type: number}
        resolution: {description: "Name of a resolution in `resolutions` (large_box: n along the cell's blocks, m radially in the cell, k geometric layers from the cell to the box)", type: string}
  cases:
    description: Named simulation cases.
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[a-z0-9_]+$"}
    additionalProperties:
      description: "One case: a matrix model, a cell model and the parameters that differ from the defaults."
      type: object
      additionalProperties: false
      required: [matrix, cell]
      properties:
        matrix: {description: Matrix model, enum: [linear, neohookean, network]}
        cell: {description: "Cell model (none: no cell; hookean: a linear-elastic cell, G_cell_kPa and nu_cell, continuum matrices)", enum: [none, rigid, network, hookean]}
        loading:
          description: "What loads the case: uniaxial (default, the paper's stretch of face x1 to loading.final_stretch); cell_contraction (a rigid cell pulls its surface in: u = -contraction X on its nodes); active_cell (a deformable cell carries the active stress active_stress_kPa, σ = σ_passive + T_a I). Each ramped over loading.n_steps equal steps; the symmetry planes stay"
          enum: [uniaxial, cell_contraction, active_cell]
        contraction: {description: "cell_contraction: the cell's radial contraction ε_c (dimensionless, u = -ε_c X on the cell)", type: number, exclusiveMinimum: 0}
        active_stress_kPa: {description: "active_cell: the cell's isotropic contractile stress T_a ≥ 0, kPa (Eq. (10)'s pressure prescribed, p = -T_a)", type: number, minimum: 0}
        outer: {description: "cell_contraction, active_cell: the outer faces x_i = 1 fixed (a gel anchored to its frame, default) or traction free", enum: [fixed, free]}
        G_cell_kPa: {description: "hookean cell: shear modulus, kPa", type: number, exclusiveMinimum: 0}
        nu_cell: {description: "hookean cell: Poisson's ratio", type: number, minimum: 0}
        mesh: {description: Name of a mesh in `meshes`, type: string}
        A_matrix_nN: {description: "Fiber stiffness A of the matrix networks, nN (default fiber.A_nN)", type: number, exclusiveMinimum: 0}
        A_cell_nN: {description: "Fiber stiffness A of the cell networks, nN (default fiber.A_nN)", type: number, exclusiveMinimum: 0}
        cell_pressure:
          description: "Cytoplasmic pressure of a network cell: none (compressible), incompressible (Eq. 10), bulk (p = -K_c (V/V0 - 1))"
          enum: [none, incompressible, bulk]
        K_cell_kPa: {description: Cell bulk modulus for cell_pressure = bulk (kPa), type: number, exclusiveMinimum: 0}
        eq5_correction: {description: Apply the Eq. (5) volume-averaging correction, type: boolean}
        eq5_macro_length_um: {description: "Physical size of the macroscopic unit length for eq5_correction, μm (required with it; the paper gives none)", type: number, exclusiveMinimum: 0}
        B: {description: "Fiber nonlinearity B of Eq. (3) for this case (default fiber.B)", type: number, exclusiveMinimum: 0}
        fiber_volume_fraction: {description: "Fiber volume fraction φ for this case (default fiber.volume_fraction, or the calibrated one)", type: number, exclusiveMinimum: 0}
        bending_scale: {description: "Crosslink bending, an option beside the paper: angular springs between every pair of fibers at an interior crosslink, energy k_p · 2 (cos θ − cos θ0)² / (4 − (cos θ + cos θ0)²) (≈ ½ k_p (θ − θ0)²), small-angle stiffness k_p = bending_scale · EI/ℓ_p with EI = A r_f²/4 and ℓ_p the mean rest length of the pair's two fibers, i.e. k_p / (A L) = bending_scale · φ / (4π ℓ_tot ℓ_p) in RVE units (docs/science.md, Fiber bending at the crosslinks). Dimensionless; 0 (default) is the paper's pin-jointed truss", type: number, minimum: 0}
        newton_rtol: {description: "Relative residual tolerance of the macroscopic Newton solve (default: the solver's 1e-10): max |residual| over the free dofs / max |internal force| at acceptance, beside the unchanged displacement test. A network matrix's residual cannot fall below the noise of its RVE solves; a contracting cell's largest nodal forces sit on its small surface while the far field's large elements carry that noise, so its residual stalls at 2-3e-10 (docs/contraction-study, Cost). Dimensionless", type: number}
        sweep: {description: "Set by the sweep expansion: the sweep this case belongs to", type: string}
  sweeps:
    description: >
      Parameter sweeps beyond the paper: each expands into cases named
      {sweep}_{index:03d}, copies of the base case with the varied parameters
      (every combination for mode grid, element-wise for mode zip). A swept
      cell_fraction creates meshes {base mesh}_c{1000 c:03d} at the base mesh's resolution.
    type: object
    default: {}
    propertyNames: {pattern: "^[a-z0-9_]+$"}
    additionalProperties:
      description: One sweep.
      type: object
      additionalProperties: false
      required: [base, vary]
      properties:
        base: {description: A case of `cases`, type: string}
        mode: {description: "grid: every combination of the lists; zip: element-wise (lists of equal length)", enum: [grid, zip], default: grid}
        vary:
          description: The parameters varied, each a list of values (names and meanings as in a case).
          type: object
          minProperties: 1
          additionalProperties: false
          properties:
            A_matrix_nN: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
            A_cell_nN: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
            B: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
            fiber_volume_fraction: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
            K_cell_kPa: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
            cell_fraction: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
  request:
    description: Case names that `snakemake all` runs (omit the key for every runnable case; an empty list is an error).
    type: array
    items: {type: string}
    minItems: 1
    uniqueItems: true
  run:
    description: How runs are computed (changes no number).
    type: object
    additionalProperties: false
    default: {}
    properties:
      threads: {description: Threads per multiscale run (numba.prange), type: integer, minimum: 1, default: 1}
