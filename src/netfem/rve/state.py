"""Warm-start state of a batch of RVEs, in preallocated packed arrays.

RVE r (one Gauss point) uses network ``network_ids[r]`` and owns rows
``offset[r]:offset[r+1]`` of ``x`` (its interior crosslink positions, RVE
units, in the network's elimination order) and of ``sens`` (∂x/∂F at that
state, 9 columns kl = 3k + l, kept by the last tangent evaluation for the
first-order predictor). ``F[r]`` is the deformation gradient at which ``x`` is
an equilibrium.

The macroscopic Newton keeps two states: *accepted* (last converged load
step) and *trial* (the current iterate). ``solve_rve_batch`` updates the state
it is given in place; accept with ``accepted.copy_from(trial)`` after a
converged step, roll back with ``trial.copy_from(accepted)``; both are plain
array copies into existing memory (no allocation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from netfem.rve.prepare import PreparedNetworks


@dataclass
class RVEBatchState:
    """Interior positions, deformation gradients and sensitivities of n RVEs.

    Attributes
    ----------
    network_ids : (n,) int64
    offset : (n+1,) int64
    x : (Σ n_int, 3) float64
    F : (n, 3, 3) float64
    sens : (Σ n_int, 3, 9) float64, or (0, 3, 9) when sensitivities are not stored
    has_sens : (n,) bool
        True where ``sens`` belongs to the current ``x``.
    """

    network_ids: np.ndarray
    offset: np.ndarray
    x: np.ndarray
    F: np.ndarray
    sens: np.ndarray
    has_sens: np.ndarray

    @classmethod
    def create(cls, prepared: PreparedNetworks, network_ids, store_sensitivities: bool = True) -> "RVEBatchState":
        """Undeformed state (F = I, x = X, the stress-free equilibrium) of RVEs using ``network_ids``.

        ``store_sensitivities`` keeps ∂x/∂F (9 × 3 × n_int floats per RVE, ~30 kB for
        a 350-fiber network) for the first-order predictor.
        """
        ids = _check_ids(prepared, network_ids)
        n_int = prepared.n_interior[ids]
        offset = np.concatenate([[0], np.cumsum(n_int)]).astype(np.int64)
        x = np.empty((offset[-1], 3))
        for r, k in enumerate(ids):
            x[offset[r]:offset[r + 1]] = prepared.X_int[prepared.int_off[k]:prepared.int_off[k + 1]]
        F = np.repeat(np.eye(3)[None], ids.size, axis=0)
        sens = np.zeros((offset[-1] if store_sensitivities else 0, 3, 9))
        return cls(ids, offset, x, F, sens, np.zeros(ids.size, dtype=bool))

    @property
    def n(self) -> int:
        return self.network_ids.size

    def __len__(self) -> int:
        return self.n

    @property
    def stores_sensitivities(self) -> bool:
        return self.sens.shape[0] == self.x.shape[0] and self.x.shape[0] > 0

    def positions(self, r: int) -> np.ndarray:
        """(n_int, 3) view of RVE r's interior positions."""
        return self.x[self.offset[r]:self.offset[r + 1]]

    def copy(self) -> "RVEBatchState":
        return RVEBatchState(self.network_ids.copy(), self.offset.copy(), self.x.copy(), self.F.copy(),
                             self.sens.copy(), self.has_sens.copy())

    def copy_from(self, other: "RVEBatchState", rves=None) -> None:
        """Overwrite this state with ``other`` in place (same RVEs; accept / roll back).

        ``rves`` (indices or boolean mask) restricts the copy to some RVEs.
        """
        if not (np.array_equal(self.network_ids, other.network_ids) and self.sens.shape == other.sens.shape):
            raise ValueError("copy_from: states describe different RVE batches")
        if rves is None:
            np.copyto(self.x, other.x)
            np.copyto(self.F, other.F)
            np.copyto(self.sens, other.sens)
            np.copyto(self.has_sens, other.has_sens)
            return
        rves = np.asarray(rves)
        if rves.dtype == bool:
            rves = np.flatnonzero(rves)
        for r in rves.astype(np.int64):
            a, b = self.offset[r], self.offset[r + 1]
            self.x[a:b] = other.x[a:b]
            if self.stores_sensitivities:
                self.sens[a:b] = other.sens[a:b]
        self.F[rves] = other.F[rves]
        self.has_sens[rves] = other.has_sens[rves]

    def subset(self, rves) -> "RVEBatchState":
        """A new state holding copies of RVEs ``rves`` (e.g. one Gauss point to probe)."""
        rves = np.asarray(rves, dtype=np.int64).ravel()
        n_int = np.diff(self.offset)[rves]
        offset = np.concatenate([[0], np.cumsum(n_int)]).astype(np.int64)
        rows = np.concatenate([np.arange(self.offset[r], self.offset[r + 1]) for r in rves]) if rves.size else \
            np.empty(0, np.int64)
        sens = self.sens[rows] if self.stores_sensitivities else np.zeros((0, 3, 9))
        return RVEBatchState(self.network_ids[rves].copy(), offset, self.x[rows].copy(), self.F[rves].copy(),
                             sens, self.has_sens[rves].copy())


def _check_ids(prepared: PreparedNetworks, network_ids) -> np.ndarray:
    ids = np.asarray(network_ids)
    if ids.ndim != 1:
        raise ValueError(f"network_ids must be a 1-D array, got shape {ids.shape}")
    if ids.size and not np.issubdtype(ids.dtype, np.integer):
        raise ValueError(f"network_ids must be integers, got dtype {ids.dtype}")
    ids = ids.astype(np.int64)
    if ids.size and (ids.min() < 0 or ids.max() >= prepared.n_networks):
        bad = int(ids[(ids < 0) | (ids >= prepared.n_networks)][0])
        raise ValueError(f"network id {bad} out of range [0, {prepared.n_networks})")
    return ids
