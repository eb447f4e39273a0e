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
