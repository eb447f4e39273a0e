"""Network orientation tensor Ω (paper Eq. 11), for any (deformed) node positions.

    Ω = (1/l_total) Σ_i l_i  t_i ⊗ t_i ,   t_i = (cos α_i, cos β_i, cos γ_i) = d_i / l_i,

with d_i the current end-to-end vector of fiber i, l_i = |d_i| its current
length and l_total = Σ_i l_i. Since l_i t_i ⊗ t_i = d_i ⊗ d_i / l_i, the kernel
needs no directions: Ω = Σ_i (d_i ⊗ d_i / l_i) / Σ_i l_i. Ω is symmetric,
positive semi-definite, trace 1; an isotropic network has Ω = I/3.
"""

from __future__ import annotations

import numba
import numpy as np


def orientation_tensor(node_xyz: np.ndarray, fiber_nodes: np.ndarray) -> np.ndarray:
    """Ω of one network (Eq. 11), length-weighted, in the state given by ``node_xyz``.

    Parameters
    ----------
    node_xyz : (n_nodes, 3) float
        Current crosslink positions (reference or deformed), any length unit.
    fiber_nodes : (n_fibers, 2) int
        End nodes of each fiber.

    Returns
    -------
    (3, 3) float64, symmetric, trace 1 (dimensionless).
    """
    xyz, fib = _check_one(node_xyz, fiber_nodes)
    off_n = np.array([0, xyz.shape[0]], dtype=np.int64)
    off_f = np.array([0, fib.shape[0]], dtype=np.int64)
    return _finish(_orientation_tensors(xyz, fib, off_n, off_f))[0]


def orientation_tensors(node_xyz: np.ndarray, fiber_nodes: np.ndarray,
                        node_offset: np.ndarray, fiber_offset: np.ndarray) -> np.ndarray:
    """Ω of many networks or states at once (Eq. 11), in parallel over networks.

    The layout is that of ``NetworkPool``: network k owns nodes
    ``node_offset[k]:node_offset[k+1]`` of ``node_xyz`` and fibers
    ``fiber_offset[k]:fiber_offset[k+1]`` of ``fiber_nodes``, whose indices are
    local to network k. The same network may appear many times (e.g. one entry per
    element and load step, each with its own deformed ``node_xyz``).

    Parameters
    ----------
    node_xyz : (N, 3) float
    fiber_nodes : (M, 2) int, local indices
    node_offset, fiber_offset : (n + 1,) int

    Returns
    -------
    (n, 3, 3) float64
    """
    xyz = np.ascontiguousarray(node_xyz, dtype=np.float64)
    fib = np.ascontiguousarray(fiber_nodes, dtype=np.int64)
    off_n = np.ascontiguousarray(node_offset, dtype=np.int64)
    off_f = np.ascontiguousarray(fiber_offset, dtype=np.int64)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"node_xyz must have shape (N, 3), got {xyz.shape}")
    if fib.ndim != 2 or fib.shape[1] != 2:
        raise ValueError(f"fiber_nodes must have shape (M, 2), got {fib.shape}")
    for name, off, total in (("node_offset", off_n, xyz.shape[0]), ("fiber_offset", off_f, fib.shape[0])):
        if off.ndim != 1 or off.size < 1:
            raise ValueError(f"{name} must be 1-D of length n + 1, got shape {off.shape}")
        if off[0] != 0 or off[-1] != total or np.any(np.diff(off) < 0):
            raise ValueError(f"{name} must rise from 0 to {total} (rows of the data), got "
                             f"{off[0]}..{off[-1]}")
    if off_n.size != off_f.size:
        raise ValueError(f"node_offset ({off_n.size}) and fiber_offset ({off_f.size}) lengths differ")
    if not np.all(np.isfinite(xyz)):
        raise ValueError("node_xyz contains non-finite values")
    bad, k = _first_bad_index(fib, off_n, off_f)
    if bad >= 0:
        raise ValueError(f"fiber {bad} (network {k}) has a node index outside "
                         f"[0, {off_n[k + 1] - off_n[k]})")
    return _finish(_orientation_tensors(xyz, fib, off_n, off_f))


@numba.njit(cache=True)
def _first_bad_index(fib, off_n, off_f):
    # (fiber, network) of the first local index outside its network, or (-1, -1)
    for k in range(off_n.size - 1):
        n = off_n[k + 1] - off_n[k]
        for i in range(off_f[k], off_f[k + 1]):
            if fib[i, 0] < 0 or fib[i, 0] >= n or fib[i, 1] < 0 or fib[i, 1] >= n:
                return i, k
    return -1, -1


def _check_one(node_xyz, fiber_nodes):
    xyz = np.ascontiguousarray(node_xyz, dtype=np.float64)
    fib = np.ascontiguousarray(fiber_nodes, dtype=np.int64)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"node_xyz must have shape (n_nodes, 3), got {xyz.shape}")
    if fib.ndim != 2 or fib.shape[1] != 2:
        raise ValueError(f"fiber_nodes must have shape (n_fibers, 2), got {fib.shape}")
    if fib.size and (fib.min() < 0 or fib.max() >= xyz.shape[0]):
        raise ValueError(f"fiber_nodes index out of range [0, {xyz.shape[0]})")
    if not np.all(np.isfinite(xyz)):
        raise ValueError("node_xyz contains non-finite values")
    return xyz, fib


def _finish(out: np.ndarray) -> np.ndarray:
    # The kernel marks a network with no length (no fibers, or all of zero current length) by NaN.
    bad = np.flatnonzero(np.isnan(out[:, 0, 0]))
    if bad.size:
        raise ValueError(f"network {int(bad[0])} has zero total fiber length: Ω (Eq. 11) is undefined")
    return out


@numba.njit(cache=True, parallel=True)
def _orientation_tensors(xyz, fib, off_n, off_f):
    n = off_n.size - 1
    out = np.empty((n, 3, 3))
    for k in numba.prange(n):
        base = off_n[k]
        # six independent components of the symmetric sum, kept in registers
        s00 = s11 = s22 = s01 = s02 = s12 = 0.0
        total = 0.0
        for i in range(off_f[k], off_f[k + 1]):
            a = base + fib[i, 0]
            b = base + fib[i, 1]
            d0 = xyz[b, 0] - xyz[a, 0]
            d1 = xyz[b, 1] - xyz[a, 1]
            d2 = xyz[b, 2] - xyz[a, 2]
            length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if length == 0.0:
                continue  # zero length contributes zero weight (l_i = 0 in Eq. 11)
            total += length
            w = 1.0 / length  # Eq. (11): l_i cos_p cos_q = d_p d_q / l_i
            s00 += d0 * d0 * w
            s11 += d1 * d1 * w
            s22 += d2 * d2 * w
            s01 += d0 * d1 * w
            s02 += d0 * d2 * w
            s12 += d1 * d2 * w
        if total == 0.0:
            out[k, :, :] = np.nan
        else:
            inv = 1.0 / total
            out[k, 0, 0] = s00 * inv
            out[k, 1, 1] = s11 * inv
            out[k, 2, 2] = s22 * inv
            out[k, 0, 1] = out[k, 1, 0] = s01 * inv
            out[k, 0, 2] = out[k, 2, 0] = s02 * inv
            out[k, 1, 2] = out[k, 2, 1] = s12 * inv
    return out
