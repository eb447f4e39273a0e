"""Microstructural outputs of a multiscale run: Ω per element (Eq. 11), fiber stretches, cell measures.

* :class:`DeformedNetworks` — the deformed crosslink positions of every RVE of
  a :class:`~netfem.fem.materials.network.NetworkMaterial` in one packed array
  (the ``NetworkPool`` layout: one entry per Gauss point), so that the batched
  Eq. (11) kernel ``netfem.network.orientation.orientation_tensors`` gives Ω of
  all of them in one call; ``element_omega`` averages the 8 Gauss points.
* :func:`fiber_stretches` — current length / rest length of every fiber of one
  RVE (paper Fig. 6a).
* :func:`cell_axis_nodes`, :func:`cell_dimension_ratios` — the cell's extent
  along the x1 and x3 axes over the composite's (paper Fig. 9), defined as

      r1 = (X1_a + u1_a) / X1_a  /  (1 + ε11),       ε11 = u1 of the x1 face / L1
      r3 = (X3_c + u3_c) / X3_c  /  (1 + ε33),       ε33 = area-mean u3 of the z1 face / L3

  with a the cell-surface node on the x1 axis (X2 = X3 = 0) and c the one on
  the x3 axis (X1 = X2 = 0): the cell's stretch along an axis over the
  composite's stretch along it. r > 1: the cell stretches more (direction 1)
  or contracts less (direction 3) than the composite.
"""

from __future__ import annotations

import numpy as np

from netfem.network.orientation import orientation_tensors
from netfem.network.pool import NetworkPool
from netfem.rve.state import RVEBatchState


class DeformedNetworks:
    """Packed deformed node positions of the RVEs of one network material.

    Parameters
    ----------
    material : NetworkMaterial
    pool : NetworkPool
        The pool the material's networks come from (``fiber_nodes`` in the
        networks' own node numbering, which ``PreparedNetworks.node_positions`` uses).
    """

    def __init__(self, material, pool: NetworkPool):
        prep = material.prepared
        ids = material.point_networks
        n_pts = ids.size
        n_int = prep.n_interior[ids]
        n_bnd = prep.n_boundary[ids]
        n_nodes = n_int + n_bnd
        if np.any(pool.n_nodes[ids] != n_nodes):
            raise ValueError("pool and prepared networks disagree on node counts (not the same pool?)")
        self.node_offset = np.concatenate([[0], np.cumsum(n_nodes)]).astype(np.int64)
        n_fib = pool.n_fibers[ids]
        self.fiber_offset = np.concatenate([[0], np.cumsum(n_fib)]).astype(np.int64)
        self.fiber_nodes = np.concatenate(
            [pool.fiber_nodes[pool.fiber_offset[k]:pool.fiber_offset[k + 1]] for k in ids]
        ) if n_pts else np.zeros((0, 2), np.int64)
        # interior rows of the state (point-major, elimination order) → packed node rows
        self._dst_int = np.concatenate(
            [self.node_offset[p] + prep.int_node[prep.int_off[k]:prep.int_off[k + 1]] for p, k in enumerate(ids)]
        ) if n_pts else np.zeros(0, np.int64)
        self._dst_bnd = np.concatenate(
            [self.node_offset[p] + prep.bnd_node[prep.bnd_off[k]:prep.bnd_off[k + 1]] for p, k in enumerate(ids)]
        ) if n_pts else np.zeros(0, np.int64)
        self._X_bnd = np.concatenate(
            [prep.X_bnd[prep.bnd_off[k]:prep.bnd_off[k + 1]] for k in ids]) if n_pts else np.zeros((0, 3))
        self._bnd_point = np.repeat(np.arange(n_pts), n_bnd)
        self.n_points = n_pts

    def positions(self, state: RVEBatchState) -> np.ndarray:
        """(Σ nodes, 3) current crosslink positions of every RVE (RVE units), packed by point."""
        out = np.empty((self.node_offset[-1], 3))
        out[self._dst_int] = state.x
        out[self._dst_bnd] = np.einsum("rij,rj->ri", state.F[self._bnd_point], self._X_bnd)
        return out

    def point_omega(self, state: RVEBatchState) -> np.ndarray:
        """(n_points, 3, 3) Ω (Eq. 11) of every Gauss point's deformed network."""
        return orientation_tensors(self.positions(state), self.fiber_nodes, self.node_offset, self.fiber_offset)

    def element_omega(self, state: RVEBatchState) -> np.ndarray:
        """(n_points / 8, 3, 3) element mean of Ω over its 8 Gauss points."""
        return self.point_omega(state).reshape(-1, 8, 3, 3).mean(axis=1)


def fiber_stretches(node_xyz: np.ndarray, fiber_nodes: np.ndarray, length0: np.ndarray) -> np.ndarray:
    """(n_fibers,) fiber stretch λ_f = current length / rest length (Eq. 4's λ_f)."""
    d = node_xyz[fiber_nodes[:, 1]] - node_xyz[fiber_nodes[:, 0]]
    return np.sqrt(np.einsum("ij,ij->i", d, d)) / length0


def cell_axis_nodes(mesh, tol: float = 1e-9) -> tuple[int, int]:
    """(a, c): the cell-surface nodes on the x1 axis and on the x3 axis (-1 where there is none)."""
    quads = np.asarray(mesh.cell_surface_quads)
    if quads.size == 0:
        return -1, -1
    nodes = np.unique(quads)
    X = mesh.nodes[nodes]
    scale = tol * max(1.0, float(np.abs(mesh.nodes).max()))
    out = []
    for axis in (0, 2):
        others = [i for i in range(3) if i != axis]
        on = np.all(np.abs(X[:, others]) <= scale, axis=1) & (X[:, axis] > scale)
        out.append(int(nodes[on][np.argmax(X[on, axis])]) if on.any() else -1)
    return out[0], out[1]


def cell_dimension_ratios(mesh, u: np.ndarray, axis_nodes: tuple[int, int], strain_11: float,
                          strain_33: float) -> tuple[float, float]:
    """(r1, r3) of the module docstring for displacements ``u`` (n_nodes, 3)."""
    a, c = axis_nodes
    r1 = ((mesh.nodes[a, 0] + u[a, 0]) / mesh.nodes[a, 0]) / (1.0 + strain_11) if a >= 0 else np.nan
    r3 = ((mesh.nodes[c, 2] + u[c, 2]) / mesh.nodes[c, 2]) / (1.0 + strain_33) if c >= 0 else np.nan
    return float(r1), float(r3)
