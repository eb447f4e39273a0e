"""Per-run checkpoints: restart a killed multiscale run from its last converged step, bit for bit.

A checkpoint ``{out}.checkpoint.npz`` sits beside the run's output and is
rewritten atomically (``netfem.io.atomic_path``: temporary file + rename) after
every converged load step. It holds

* ``meta`` — JSON: format version, the case spec JSON, the seed, fingerprints
  (SHA-256) of the mesh and of the pool arrays, the step index;
* the path state (unknowns at the step and at the accepted sub-step before it,
  their loads: the predictor's history) — see ``netfem.study.continuation``;
* every network material's *accepted* RVE states (interior positions, F,
  sensitivities ∂x/∂F and their flags: everything the next warm start reads);
* the per-step records written so far (the run's output arrays).

A run restarts from a checkpoint only if its ``meta`` matches the run exactly
(same spec JSON apart from the thread count, which changes no number; seed, mesh,
pool, Newton options and the code's git revision, ``netfem.provenance``); otherwise — or if the file cannot be
read — the run logs a warning and starts over (a stale checkpoint of an
older configuration must not block a rerun; it is overwritten at the next
step). The checkpoint is removed when the run's output has been written.
"""

from __future__ import annotations

import hashlib
import json
import logging
import zipfile
from pathlib import Path

import numpy as np

from netfem.io import atomic_path

log = logging.getLogger(__name__)

FORMAT_VERSION = 1


def checkpoint_path(out: str | Path) -> Path:
    """``{out}.checkpoint.npz`` beside the output ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".checkpoint.npz")


def fingerprint(*arrays) -> str:
    """SHA-256 of the bytes, dtypes and shapes of ``arrays`` (identifies a mesh or pool)."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_checkpoint(path: str | Path, meta: dict, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``meta`` (JSON-serialisable) and ``arrays`` to ``path`` (.npz, uncompressed) atomically."""
    path = Path(path)
    if "meta" in arrays:
        raise ValueError("'meta' is reserved in a checkpoint")
    payload = {k: np.asarray(v) for k, v in arrays.items()}
    payload["meta"] = np.array(json.dumps({**meta, "format_version": FORMAT_VERSION}, sort_keys=True))
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **payload)
    return path


def read_checkpoint(path: str | Path, expect: dict) -> tuple[dict, dict[str, np.ndarray]] | None:
    """``(meta, arrays)`` of the checkpoint at ``path`` if it exists and matches ``expect``; else None.

    ``expect``: the meta keys that must be equal (spec, seed, fingerprints). A
    missing file returns None silently; an unreadable or mismatching one returns
    None with a warning naming the reason.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        meta = json.loads(str(arrays.pop("meta")))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as err:
        log.warning("checkpoint %s is unreadable (%s): starting the run over", path, err)
        return None
    if meta.get("format_version") != FORMAT_VERSION:
        log.warning("checkpoint %s has format version %s (expected %s): starting the run over",
                    path, meta.get("format_version"), FORMAT_VERSION)
        return None
    for key, value in expect.items():
        if meta.get(key) != value:
            log.warning("checkpoint %s belongs to another run (%s differs): starting the run over", path, key)
            return None
    return meta, arrays


def remove_checkpoint(path: str | Path) -> None:
    Path(path).unlink(missing_ok=True)
