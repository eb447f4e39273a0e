"""SHA-256 digests of the RVE kernels' outputs on fixed problems, to tell bit for bit whether a change of
the kernels moved a number of the paper's truss model.

    python tests/rve_digests.py                 # print the digests as JSON
    python tests/rve_digests.py --write FILE    # record them (with this machine's platform)

The problems: networks 0, 1, 2 of ``generate_pool(21, 3)`` loaded to a general F in 10 warm-started
increments, and the creeping RVE of tests/data/creeping_rve_pool1_network83.npz (network 83 of the
paper's pool 1) along 20 increments of 0.5 % axial stretch with the lateral faces moved in by 0.86 × the
axial strain; every step with the FE² material's rescue. Digests of the stresses, tangents, final
positions, energies and work counters of every step. Only the public API is used, so the same script
runs on any revision of the kernels (tests/data/rve_truss_digests.json was written by it on the revision
before the bending option, and tests/test_rve_bending.py checks the current kernels against it).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "creeping_rve_pool1_network83.npz"
F_GENERAL = np.array([[1.08, 0.03, -0.01], [0.02, 0.96, 0.04], [0.0, -0.02, 0.97]])


def _digest(a) -> str:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def _path_digests(path) -> dict:
    steps = path.steps
    return {
        "sigma": _digest(np.array([r.sigma for r in steps])),
        "dsigma_dF": _digest(np.array([r.dsigma_dF for r in steps])),
        "energy": _digest(np.array([r.energy for r in steps])),
        "iterations": _digest(np.array([r.iterations for r in steps])),
        "factorizations": _digest(np.array([r.factorizations for r in steps])),
        "x": _digest(path.state.x),
    }


def problems():
    """(name, prepared networks, ids, list of F per step) of the recorded problems."""
    from netfem.network.model import Network
    from netfem.network.pool import generate_pool
    from netfem.rve import prepare_networks

    out = []
    prep = prepare_networks(generate_pool(21, 3))
    out.append(("pool21_general", prep, np.array([0, 1, 2]),
                [np.eye(3) + (s / 10) * (F_GENERAL - np.eye(3)) for s in range(1, 11)]))
    d = np.load(DATA)
    net = Network(d["node_xyz"], d["fiber_nodes"], d["boundary_face"])
    e = 0.005 * np.arange(1, 21)
    out.append(("creeping_uniaxial_path", prepare_networks([net]), np.array([0]),
                [np.diag([1 + s, 1 - 0.86 * s, 1 - 0.86 * s]) for s in e]))
    return out


def digests() -> dict:
    from netfem.rve import RescueOptions, RVEBatchState, RVEParams, solve_rve_batch_rescued

    params = RVEParams()
    rec = {}
    for name, prep, ids, Fs in problems():
        state = RVEBatchState.create(prep, ids)
        steps = []
        for F in Fs:
            r, _ = solve_rve_batch_rescued(prep, ids, np.repeat(F[None], ids.size, axis=0), state, params,
                                           rescue=RescueOptions(), threads=1)
            steps.append(r)

        class _P:  # the two attributes _path_digests reads
            pass
        p = _P()
        p.steps, p.state = steps, state
        rec[name] = _path_digests(p)
    return rec


if __name__ == "__main__":
    rec = digests()
    if len(sys.argv) == 3 and sys.argv[1] == "--write":
        import numba
        import scipy
        plat = {"numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__}
        Path(sys.argv[2]).write_text(json.dumps({"platform": plat, "digests": rec}, indent=1) + "\n")
    else:
        print(json.dumps(rec, indent=1))
