"""The deformed networks of a batch of RVEs: crosslink positions, Ω per point and per element (Eq. 11),
fiber stretches.

* :class:`DeformedNetworks` — the deformed crosslink positions of every RVE of a network material
  in one packed array (the ``NetworkPool`` layout: one entry per Gauss point), so that the batched
  Eq. (11) kernel :func:`netfem.network.orientation.orientation_tensors` gives Ω of all of them in
  one call; ``element_omega`` averages the 8 Gauss points of each element.
* :func:`fiber_stretches` — current length / rest length of every fiber of one RVE (paper Fig. 6a).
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
    material : NetworkMaterial (anything with ``prepared``, a ``PreparedNetworks``, and
        ``point_networks``, the network of each Gauss point)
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
