"""Defaults of the Voronoi network generator (a leaf module: the CLI reads them without scipy)."""

#: Voronoi seeds per unit volume of the seeding box: ~350 fibers per network in the unit RVE.
DEFAULT_SEED_DENSITY = 21.0
#: Half edge of the seeding box (the RVE is the cube of half edge 0.5 inside it).
DEFAULT_BOX_HALF = 1.0
#: Fibers shorter than this (RVE edge = 1) are collapsed into one crosslink.
DEFAULT_SHORT_FIBER_TOL = 1e-3
