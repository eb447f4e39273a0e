"""netfem: multiscale finite elements with Voronoi fiber-network RVEs.

Reproduces Lai, Hadi, Tranquillo & Barocas, J. Biomech. Eng. 135 (2013):
cells as spherical inclusions in a fibrous extracellular matrix.
"""

__version__ = "0.1.0"

import os as _os

# netfem's threads are Numba's (numba.prange over RVEs). BLAS/LAPACK pools are pinned to one
# thread, before numpy loads them, because (1) with OpenBLAS threads = run threads, 1- and 2-thread
# FE² runs differed bitwise (BLAS reductions depend on the thread count, e.g. in the saddle escape's
# dense eigen-solve), and runs must not depend on the thread count (checkpoints resume across thread
# counts); (2) a "1-thread" run otherwise borrows a second core (measured: 1.07 cores). An explicit
# setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # not OMP_*: Numba may use OpenMP
    _os.environ.setdefault(_var, "1")

# Numba's on-disk cache in a directory per revision of the kernels' sources, set before any kernel
# module is imported: Numba keys a cached kernel on its own file only, so a caller of an edited
# kernel would otherwise keep its old machine code (netfem._numba_cache).
from netfem._numba_cache import use_revision_cache as _use_revision_cache

_use_revision_cache(_os.path.dirname(__file__))
