"""Eq. (5)'s right-hand side per RVE from the fibers that cross the RVE's faces (RVE units).

For a batch of deformed RVEs (affine boundary motion F, interior crosslinks at their equilibrium)
this gives, per RVE,

    Q_j = (1/V) Σ_b (n·H n) F_b t_j sign(t · n),     H = I - F⁻¹,  V = det F,

b the boundary crossings (a fiber with one end on a face) with |t·n| > ``TN_IN_FACE``, F_b the fiber
force (Eqs. (3)-(4), in units of A), t its current unit direction and n the current unit normal of
the crossing's face (∝ F⁻ᵀN). Why the normal part of H only, and why a fiber lying in a face
crosses nothing: :mod:`netfem.fem.eq5`, which turns Q into the macroscopic body force.
"""

from __future__ import annotations

import numba
import numpy as np

from netfem.geometry.tensor3 import inv3


#: |t · n| below which a fiber lies in the face plane (crosses nothing); float noise is ~1e-16.
TN_IN_FACE = 1e-9


@numba.njit(cache=True)
def _q_kernel(ids, st_off, st_x, st_F, int_off, bnd_off, fib_off, X_bnd, fib_end, fib_L0, bnd_face, B, out):
    """Q (n, 3) of Eq. (5)'s right-hand side per RVE, RVE units (module docstring)."""
    Finv = np.empty((3, 3))
    H = np.empty((3, 3))
    xa = np.empty(3)
    xb = np.empty(3)
    N = np.zeros(3)
    nrm = np.empty(3)
    for r in range(ids.shape[0]):
        k = ids[r]
        F = st_F[r]
        det = inv3(F, Finv)
        for i in range(3):
            for j in range(3):
                H[i, j] = (1.0 if i == j else 0.0) - Finv[i, j]
        q0 = q1 = q2 = 0.0
        x = st_x[st_off[r]:st_off[r + 1]]
        for f in range(fib_off[k], fib_off[k + 1]):
            for end in range(2):
                eb = fib_end[f, end]
                if eb >= 0:
                    continue  # not a boundary crossing
                ea = fib_end[f, 1 - end]
                b = bnd_off[k] + (-1 - eb)
                for i in range(3):
                    xb[i] = F[i, 0] * X_bnd[b, 0] + F[i, 1] * X_bnd[b, 1] + F[i, 2] * X_bnd[b, 2]
                face = bnd_face[b]
                if ea >= 0:
                    for i in range(3):
                        xa[i] = x[ea, i]
                else:
                    a = bnd_off[k] + (-1 - ea)
                    if bnd_face[a] == face:
                        # the fiber lies in the face (t · n = 0 exactly, but ~1e-17 in floating point:
                        # 1/|t · n| made Q ~ 1e15); it crosses no face, its patch is not a/|t · n|
                        continue
                    for i in range(3):
                        xa[i] = F[i, 0] * X_bnd[a, 0] + F[i, 1] * X_bnd[a, 1] + F[i, 2] * X_bnd[a, 2]
                d0 = xb[0] - xa[0]
                d1 = xb[1] - xa[1]
                d2 = xb[2] - xa[2]
                length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                if length == 0.0:
                    continue
                t0, t1, t2 = d0 / length, d1 / length, d2 / length
                lam = length / fib_L0[f]
                force = np.expm1(B * 0.5 * (lam * lam - 1.0)) / B  # Eqs. (3)-(4), units of A
                N[0] = N[1] = N[2] = 0.0
                N[face // 2] = 1.0 if face % 2 == 1 else -1.0
                # current normal ∝ F⁻ᵀ N
                for i in range(3):
                    nrm[i] = Finv[0, i] * N[0] + Finv[1, i] * N[1] + Finv[2, i] * N[2]
                nn = np.sqrt(nrm[0] ** 2 + nrm[1] ** 2 + nrm[2] ** 2)
                for i in range(3):
                    nrm[i] /= nn
                tn = t0 * nrm[0] + t1 * nrm[1] + t2 * nrm[2]
                if abs(tn) <= TN_IN_FACE:
                    # the fiber lies in the face plane (a crosslink pulled onto the face by fibers to
                    # that face's crosslinks): it crosses nothing, and the forces of such a crosslink's
                    # fibers sum to zero anyway (its equilibrium)
                    continue
                # normal part of u_k,i n_k only: n_k H_ki n_i (module docstring, "in-plane part")
                nHn = 0.0
                for i in range(3):
                    for kk in range(3):
                        nHn += nrm[kk] * H[kk, i] * nrm[i]
                # Eq. (2): the fiber's micro stress over its crossing patch integrates to F_b t (module docstring)
                c = force * nHn * (1.0 if tn > 0.0 else -1.0)  # F_b t sign(t · n): the force through the face
                q0 += c * t0
                q1 += c * t1
                q2 += c * t2
        out[r, 0] = q0 / det
        out[r, 1] = q1 / det
        out[r, 2] = q2 / det


def boundary_face_labels(prepared, pool) -> np.ndarray:
    """(n boundary crosslinks,) face label 0..5 (-x, +x, -y, +y, -z, +z) of every boundary crosslink of
    ``prepared`` (a ``PreparedNetworks`` of ``pool``), in its ``bnd_node`` order."""
    faces = np.empty(prepared.X_bnd.shape[0], dtype=np.int64)
    for k in range(prepared.n_networks):
        a, b = prepared.bnd_off[k], prepared.bnd_off[k + 1]
        faces[a:b] = pool.boundary_face[pool.node_offset[k] + prepared.bnd_node[a:b]]
    if np.any(faces < 0):
        raise ValueError("a boundary crosslink of the pool has no face label")
    return faces


def crossing_q(prepared, point_networks: np.ndarray, state, faces: np.ndarray, B: float) -> np.ndarray:
    """(n_points, 3) Q of the module docstring for the RVEs of ``state`` (an ``RVEBatchState``: x, F,
    offset per point), point p holding network ``point_networks[p]`` of ``prepared``; ``faces`` from
    :func:`boundary_face_labels`; ``B`` the fiber law's exponent (Eq. 4). Force unit A, RVE edge 1."""
    Q = np.empty((point_networks.shape[0], 3))
    _q_kernel(point_networks, state.offset, state.x, state.F, prepared.int_off, prepared.bnd_off,
              prepared.fib_off, prepared.X_bnd, prepared.fib_end, prepared.fib_L0, faces, float(B), Q)
    return Q
