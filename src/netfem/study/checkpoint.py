"""Per-run checkpoints: restart a killed multiscale run from its last converged step, bit for bit.

A checkpoint ``{out}.checkpoint.npz`` sits beside the run's output and is
rewritten atomically and durably (``netfem.io.atomic_path``: temporary file,
fsync, rename, fsync of the directory) after every converged load step. It holds

* ``meta`` — JSON: format version, the case spec JSON, the seed, fingerprints
  (SHA-256) of the mesh and of the pool arrays, the step index;
* the path state (unknowns at the step and at the accepted sub-step before it,
  their loads: the predictor's history) — see ``netfem.fem.solver.PathState``;
* every network material's *accepted* RVE states (interior positions, F,
  sensitivities ∂x/∂F and their flags: everything the next warm start reads);
* the per-step records written so far (the run's output arrays).

A run restarts from a checkpoint only if its ``meta`` matches the run exactly
(same spec JSON apart from the thread count, which changes no number; seed, mesh,
pool, Newton options, the RVE parameters of every section and the code's git revision,
``netfem.provenance``).
Otherwise the run logs a warning naming the file and starts over; the file is
never left to fail the next attempt again:

* a checkpoint that cannot be read (empty, truncated, not an npz, no ``meta``,
  or arrays that do not fit the run) is *set aside*: renamed to
  ``{name}.unreadable-{YYYYmmddTHHMMSS.ffffff}`` beside it (kept to diagnose the
  storage; removed if it cannot be renamed);
* a readable checkpoint of another run (another spec, seed, mesh, pool, options,
  RVE parameters, code revision or format version) is removed: no run of this code can resume it.

The checkpoint (and any leftover temporary of a killed checkpoint write) is
removed when the run's output has been written (``remove_checkpoint``).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import logging
import os
from pathlib import Path

import numpy as np

from netfem.io import atomic_path, fsync_dir, remove_stale_temporaries
from netfem.study import layout

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
#: Marker in the name of a set-aside checkpoint: ``{name}.unreadable-{timestamp}``.
UNREADABLE = "unreadable"


def checkpoint_path(out: str | Path) -> Path:
    """``{out}.checkpoint.npz`` beside the output ``out`` (netfem.study.layout.checkpoint)."""
    return layout.checkpoint(out)


def fingerprint(*arrays) -> str:
    """SHA-256 of the bytes, dtypes and shapes of ``arrays`` (identifies a mesh or pool)."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_checkpoint(path: str | Path, meta: dict, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``meta`` (JSON-serialisable) and ``arrays`` to ``path`` (.npz, uncompressed) atomically.

    Durable on return: the file and its directory are fsynced (``netfem.io.atomic_path``).
    """
    path = Path(path)
    if "meta" in arrays:
        raise ValueError("'meta' is reserved in a checkpoint")
    payload = {k: np.asarray(v) for k, v in arrays.items()}
    payload["meta"] = np.array(json.dumps({**meta, "format_version": FORMAT_VERSION}, sort_keys=True))
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **payload)
    return path


def set_aside(path: str | Path, reason: str) -> Path | None:
    """Rename the unusable checkpoint ``path`` to ``{name}.unreadable-{timestamp}`` → the new path.

    Removes it instead if it cannot be renamed (then returns None). Logs a
    warning naming the file, the reason and where it went.
    """
    path = Path(path)
    stamp = datetime.datetime.now().strftime("%Y%m%dT%H%M%S.%f")
    aside = path.with_name(f"{path.name}.{UNREADABLE}-{stamp}")
    try:
        os.replace(path, aside)
    except FileNotFoundError:
        return None
    except OSError as err:
        log.warning("checkpoint %s is unusable (%s) and cannot be set aside (%s): removing it; starting the "
                    "run over", path, reason, err)
        path.unlink(missing_ok=True)
        return None
    fsync_dir(path.parent)
    log.warning("checkpoint %s is unusable (%s): set aside as %s; starting the run over", path, reason, aside.name)
    return aside


def _discard_foreign(path: Path, reason: str) -> None:
    log.warning("checkpoint %s %s: removing it and starting the run over", path, reason)
    path.unlink(missing_ok=True)


def read_checkpoint(path: str | Path, expect: dict) -> tuple[dict, dict[str, np.ndarray]] | None:
    """``(meta, arrays)`` of the checkpoint at ``path`` if it exists and matches ``expect``; else None.

    ``expect``: the meta keys that must be equal (spec, seed, fingerprints). A
    missing file returns None silently. An unreadable file is set aside
    (``set_aside``), a readable one of another run removed; both return None
    with a warning naming the file and the reason (module docstring), so the
    run starts over instead of failing on the same file at every attempt.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
        if "meta" not in arrays:
            raise ValueError("no 'meta' entry")
        meta = json.loads(str(arrays.pop("meta")))
        if not isinstance(meta, dict):
            raise ValueError(f"'meta' is a JSON {type(meta).__name__}, not an object")
    except Exception as err:  # noqa: BLE001 — any failure to read the file makes it unreadable
        # np.load of an empty file raises EOFError, of a truncated one BadZipFile/ValueError/OSError/...
        set_aside(path, f"unreadable: {type(err).__name__}: {err}" if str(err) else
                  f"unreadable: {type(err).__name__}")
        return None
    if meta.get("format_version") != FORMAT_VERSION:
        _discard_foreign(path, f"has format version {meta.get('format_version')} (expected {FORMAT_VERSION})")
        return None
    for key, value in expect.items():
        if meta.get(key) != value:
            _discard_foreign(path, f"belongs to another run ({key} differs)")
            return None
    return meta, arrays


def remove_checkpoint(path: str | Path) -> None:
    """Remove the checkpoint ``path`` and any temporary a killed write of it left (``netfem.io``)."""
    path = Path(path)
    path.unlink(missing_ok=True)
    remove_stale_temporaries(path, ".npz")
