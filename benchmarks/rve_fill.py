"""How the RVE factorization grows with the network: fill and work of the LDLᵀ factor vs fibers.

    .venv/bin/python benchmarks/rve_fill.py

For pools of 8 networks at seed densities 7-60 (117-930 fibers), prints the mean fibers, interior
crosslinks, 3×3 blocks of L (the minimum-degree ordering of netfem.rve.ordering, the one the
solver uses) and the factorization work Σ_j c_j² (c_j: blocks in block column j; flops ∝ 27 Σ c_j²),
with fitted exponents. Counts, not timings: they do not depend on the machine or its load.

Why it matters (the growth target of benchmarks/scaling.py): a sparse direct factorization of a 3-D network cannot be linear in its
size — for graphs with 3-D separators the best orderings fill as n^(4/3) and cost n² (nested
dissection bounds) — so the RVE cost per factorization grows faster than fibers^1.1.
"""
import numpy as np
from netfem.network import generate_pool
from netfem.rve import prepare_networks
rows = []
for dens in (7, 12, 21, 30, 45, 60):
    pool = generate_pool(1, 8, seed_density=float(dens))
    prep = prepare_networks(pool)
    fib = np.diff(prep.fib_off); nint = np.diff(prep.int_off); blocks = prep.n_blocks
    # flops of a column-by-column block factorization: sum_j c_j^2 (c_j = blocks in column j of L)
    flops = []
    for k in range(8):
        a, b = prep.ptr_off[k], prep.ptr_off[k + 1]
        cp = prep.colptr[a:b]
        c = np.diff(cp)
        flops.append(float(np.sum(c.astype(float) ** 2)))
    rows.append((dens, fib.mean(), nint.mean(), blocks.mean(), np.mean(flops)))
    print(f"density {dens:3d}: fibers {fib.mean():7.1f}  interior nodes {nint.mean():6.1f}  L blocks {blocks.mean():8.1f}  sum c_j^2 {np.mean(flops):10.0f}", flush=True)
r = np.array(rows)
for lo, hi in ((0, 3), (2, 6), (0, 6)):
    x = np.log(r[lo:hi, 1])
    print(f"fibers {r[lo,1]:.0f}-{r[hi-1,1]:.0f}: L blocks ~ fibers^{np.polyfit(x, np.log(r[lo:hi,3]), 1)[0]:.2f}, "
          f"factorization work ~ fibers^{np.polyfit(x, np.log(r[lo:hi,4]), 1)[0]:.2f}")
