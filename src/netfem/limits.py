"""The bounds of what netfem accepts, in one place: the commands check them and the configuration
schema is given them (``netfem.study.config.load_schema``), so a value the schema passes is one the
commands run, and the schema documents the same numbers (config/README.md).

A leaf module (no imports), so every layer may read it.
"""

#: Largest cell volume fraction a mesh can have: the eighth ball's radius stays below the cube's edge
#: and the matrix blocks around it keep a usable thickness (netfem.mesh.sphere_in_box).
MAX_CELL_FRACTION = 0.4
#: Largest block division of a mesh (n, m, k): 64 already gives millions of hexahedra.
MAX_MESH_DIVISIONS = 64
#: Largest number of load steps: the paper uses 20; 1000 keeps a run's per-step outputs of the fine
#: mesh below ~1.3 GB (netfem.study.resources).
MAX_LOAD_STEPS = 1000
#: Largest pool: the paper uses 100 networks per seed.
MAX_POOL_SIZE = 10_000
#: Largest seed: what the netCDF attributes (int64) can hold.
MAX_SEED = 2 ** 63 - 1
#: Largest final stretch of the uniaxial path (the paper's is 1.10, where the solver is verified): a bound
#: that catches a typo such as 11 for 1.1 before hours of runs, not a limit of the model.
MAX_FINAL_STRETCH = 2.0
#: Largest scale of the derived crosslink bending stiffness EI/ℓ (netfem.rve.bending; 0 is the paper's truss).
#: EI grows with r_f² at a fixed axial stiffness A, so a scale s is the bending of fibers sqrt(s) times
#: thicker: at 100, r_f / ℓ ≈ 0.8 for the default fibers (100 nm, segments ≈ 1.2 µm), past where a fiber
#: segment is a slender beam and the model's EI/ℓ means anything. Also catches 1e4 typed for 1e-4.
MAX_BENDING_SCALE = 100.0
#: Largest Voronoi seed density (seeds per unit volume of the seeding box; the paper's pools use 21, ~350
#: fibers per network). Fibers grow linearly with it, an RVE's memory linearly and its CPU time as
#: fibers^1.49 (netfem.study.resources): at 500 (~8 300 fibers) the paper's rigid_network_10 (3 840 RVEs)
#: would need ~13 GB and ~14 h instead of ~1 GB and ~8 min, past what a study can run. Also catches 2100
#: typed for 21.
MAX_SEED_DENSITY = 500.0
#: Largest fiber stiffness A of Eq. (3), nN (the paper's 340, its stiff networks 3400). A = E π r_f² is the
#: axial stiffness of a fiber: at the paper's r_f = 100 nm, 1e6 nN is E ≈ 32 GPa, above dry collagen
#: (~1-10 GPa) and ~3000x the paper's fibers (E ≈ 11 MPa). A only scales the stresses, so this catches
#: typos (a value in pN, an exponent too many), not a failure of the model.
MAX_FIBER_A_NN = 1.0e6
#: Largest fiber nonlinearity B of Eq. (3) (the paper's 2.5): the fiber's tangent dF/dλ = λ exp(B E_f)
#: grows exponentially with B, and so does the stiffness contrast between a network's slack and stretched
#: fibers the RVE's Newton solve must resolve. Measured (network 0 of pool 1 at density 21, uniaxial to
#: λ1 = 1.10 in 20 steps: ``netfem pool --seed 1 --size 2 --out p.nc; netfem rve --pool p.nc --F 1.1
#: --uniaxial --B 50``): B = 50 converges, B = 100 fails at step 19 and B = 200 at step 10.
MAX_FIBER_B = 50.0
#: Largest fiber radius r_f, nm (the paper's scale: 100). The RVE edge L = sqrt(ℓ_tot π r_f² / φ) grows
#: with r_f (netfem.rve.params): at 1000 nm it is ~94 µm at the calibrated φ, larger than the cell
#: (radius ~10 µm) the RVEs surround, so the FE² separation of scales means nothing. Reconstituted
#: collagen fibers are ~50-500 nm thick.
MAX_FIBER_RADIUS_NM = 1000.0
#: Largest fiber volume fraction φ (the paper's reference 0.04, its calibrated ~0.016). The fibers' radius
#: over their segment length grows as sqrt(φ) whatever the density (0.084 at φ = 0.016 for the default
#: networks): at 0.3 it is ~0.36, segments under 1.5 diameters long, not the slender pin-jointed fibers of
#: Eqs. (3)-(4). Also catches 0.4 typed for 0.04.
MAX_FIBER_VOLUME_FRACTION = 0.3
#: Largest bulk modulus K_c of a cell's cytoplasm (``cell_pressure: bulk``), kPa (the study's sweep goes to
#: 1000). 1e6 kPa is 1 GPa, half the bulk modulus of water (2.2 GPa): a stiffer cytoplasm is the
#: incompressible cell, which ``cell_pressure: incompressible`` models exactly (Eq. 10).
MAX_CELL_BULK_MODULUS_KPA = 1.0e6
#: Largest shear modulus G_m of a continuum matrix, kPa (the paper's 4.2). 1000 kPa (1 MPa) is ~250x the
#: paper's gel and the stiffness of cartilage, beyond any soft matrix the model stands for; catches a
#: value written in Pa (4200 for 4.2 kPa).
MAX_MATRIX_SHEAR_MODULUS_KPA = 1.0e3
#: Poisson's ratio ν_m of a continuum matrix lies below this (exclusive; the paper's 0.3): at 0.5 the
#: Lamé constant λ = 2 G ν / (1 - 2ν) of Eqs. (8)-(9) is infinite (an incompressible matrix needs a
#: mixed formulation this code does not have).
NU_M_BELOW = 0.5
#: Largest physical edge ℓ of the macroscopic unit cube for the Eq. (5) correction, µm (the study uses 5-20).
#: The cell of a cell_fraction c has radius ℓ (6 c / π)^(1/3), 0.58 ℓ at 10 %: at 1000 µm a 580 µm cell,
#: larger than any animal cell but an oocyte. Catches a value in nm (5000 for 5 µm).
MAX_EQ5_MACRO_LENGTH_UM = 1000.0
#: Largest calibration target, the acellular network composite's tangent modulus, kPa (the paper's ~10 kPa
#: for 2 mg/mL gels). The calibrated φ is proportional to it: at 1000 kPa the paper's reference (25 kPa at
#: φ = 0.04) would need φ = 1.6, more fiber than volume. Catches a value in Pa (1e4 for 10 kPa).
MAX_CALIBRATION_TARGET_KPA = 1.0e3
#: Largest contraction ε_c of a rigid contracting cell (u = -ε_c X on its nodes): at 0.5 the cell's radius
#: halves and its volume falls to an eighth; the first matrix layer, of radial size ~ (R/a)^(1/k) - 1 cell
#: radii, inverts before ε_c = 1, which is no cell at all. Cells contract by a few to ~20 %.
MAX_CONTRACTION = 0.5
#: Largest prescribed active stress T_a of a contracting cell, kPa: fibroblasts exert tractions of ~0.1-10 kPa
#: on their substrates; 100 kPa is ten times the largest, and catches a value in Pa (500 for 0.5 kPa).
MAX_ACTIVE_STRESS_KPA = 100.0
#: Smallest far-field box edge over cell radius (netfem.mesh.radial.large_box_mesh): at 15 the cell's pull has
#: decayed to ~1/200 of its cell-surface value at the box, for u_r ~ r^-2.
MIN_BOX_RATIO = 15.0
#: Largest far-field box edge over cell radius: past 100 the outer layers hold displacements below 1e-4 of the
#: cell's, nothing measurable, only elements.
MAX_BOX_RATIO = 100.0
#: Shear modulus of a Hookean cell, kPa: the same bound as the matrix's (cells are 0.1-10 kPa).
MAX_CELL_SHEAR_MODULUS_KPA = MAX_MATRIX_SHEAR_MODULUS_KPA
#: Smallest relative residual tolerance of a case's macroscopic Newton solve (``newton_rtol``): below 1e-12 it is
#: the solver's round-off floor (``NewtonOptions.floor``), which stops a solve anyway.
MIN_NEWTON_RTOL = 1.0e-12
#: Largest ``newton_rtol``: above 1e-6 a step is accepted with residual forces as large as the staggered Eq. (5)
#: pass's own tolerance, no longer a converged state.
MAX_NEWTON_RTOL = 1.0e-6
