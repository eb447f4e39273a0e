"""What each result was made from: the content hashes of its inputs, recorded by the writer and checked by
every reader.

A file's *content hash* (:func:`file_sha256`) covers what it holds, not its bytes or its history: for a
netCDF file (pool, run, study) :func:`netfem.provenance.content_sha256` (every data variable, and the global
attributes that are not provenance); for a mesh the arrays of its :class:`~netfem.mesh.model.HexMesh`; for
a calibration file its JSON without the provenance keys. A rebuilt pool has a new ``history`` and keeps its
hash; a pool of another seed has another.

A file made from inputs records their hashes in its global attribute ``inputs`` (JSON ``{role: sha256}``,
roles such as ``pool``, ``mesh``, ``fiber_scale``, ``run:CASE/seed-N``). A reader that knows which files the
workflow says the file was made from compares (:func:`check_inputs`): a mismatch is an error naming the
file, the role and both hashes, with the command that rebuilds it. A file written before files carried the
attribute is accepted with a warning naming it, until ``netfem provenance --record`` has checked it and
recorded its hashes.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

from netfem.provenance import canonical_json, content_sha256, without_provenance

log = logging.getLogger("netfem.lineage")

#: the global attribute holding the content hashes of a file's inputs (JSON {role: sha256})
INPUTS_ATTR = "inputs"


def mesh_sha256(mesh) -> str:
    """SHA-256 of a mesh's content: coordinates, connectivity, regions, face node sets, cell surface and
    requested cell fraction (not its name or file)."""
    import numpy as np

    from netfem.provenance import update_with_values

    h = hashlib.sha256()
    arrays = {"nodes": mesh.nodes, "hexes": mesh.hexes, "element_region": mesh.element_region,
              "cell_surface_quads": mesh.cell_surface_quads, "cell_surface_element": mesh.cell_surface_element,
              "cell_fraction": np.float64(mesh.cell_fraction)}
    arrays.update({f"face_nodes.{k}": v for k, v in mesh.face_nodes.items()})
    for name in sorted(arrays):
        values = np.asarray(arrays[name])
        h.update(f"{name}\0{values.dtype.str}\0{values.shape}\0".encode())
        update_with_values(h, values)
    return h.hexdigest()


def _netcdf_sha256(path: Path) -> str:
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return content_sha256(ds.load())


def file_sha256(path: str | os.PathLike) -> str:
    """The content hash of the netfem file at ``path`` (module docstring).

    Raises FileNotFoundError for a missing file and ValueError naming a file that is no netfem file."""
    from netfem.io import file_kind

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {path}")
    kind = file_kind(path)
    if kind == "mesh":
        from netfem.mesh.io import read_mesh

        return mesh_sha256(read_mesh(path))
    if kind == "calibration":
        record = json.loads(path.read_text(encoding="utf-8"))
        # not canonical_json: a one-seed calibration has a NaN standard deviation, which JSON files here hold
        text = json.dumps(without_provenance(record), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
        return hashlib.sha256(text.encode()).hexdigest()
    if kind in ("network pool", "run", "study"):
        return _netcdf_sha256(path)
    raise ValueError(f"{path}: not a netfem pool, run, study, mesh or calibration file: no content hash")


class HashCache:
    """Content hashes of files by resolved path, each computed once (a reader checks many runs against the
    same few pools and meshes)."""

    def __init__(self) -> None:
        self._hashes: dict[Path, str] = {}

    def __call__(self, path: str | os.PathLike) -> str:
        key = Path(path).resolve()
        if key not in self._hashes:
            self._hashes[key] = file_sha256(path)
        return self._hashes[key]


def inputs_record(paths: dict[str, str | os.PathLike | None], hashes=file_sha256) -> str:
    """The ``inputs`` attribute for a file made from ``paths`` ({role: path}; None entries skipped)."""
    return canonical_json({role: hashes(p) for role, p in sorted(paths.items()) if p is not None})


def recorded_inputs(attrs, path: str | os.PathLike) -> dict[str, str] | None:
    """The ``inputs`` record of a file's global attributes ``attrs``; None for a file written before files
    carried one. ValueError naming ``path`` for a record that is not a JSON object of hashes."""
    text = attrs.get(INPUTS_ATTR)
    if text is None:
        return None
    try:
        record = json.loads(str(text))
    except ValueError as err:
        raise ValueError(f"{path}: global attribute {INPUTS_ATTR} is not JSON ({err})") from None
    if not isinstance(record, dict) or not all(isinstance(v, str) for v in record.values()):
        raise ValueError(f"{path}: global attribute {INPUTS_ATTR} is not a JSON object of content hashes")
    return record


def check_inputs(path: str | os.PathLike, attrs, expected: dict[str, str | os.PathLike], rebuild: str,
                 hashes=file_sha256) -> bool:
    """Check that the file ``path`` (global attributes ``attrs``) was made from the files ``expected``
    ({role: path}, what the workflow says it comes from).

    Returns True when checked, False (with a warning naming the file) for a file written before files
    recorded their inputs, or one of whose inputs is gone. Raises ValueError naming the file, the role and both hashes when an input differs,
    or when the file records no hash for an expected role; ``rebuild`` (the command that remakes the file)
    ends the message."""
    record = recorded_inputs(attrs, path)
    if record is None:
        log.warning("%s: written before files recorded the content hashes of their inputs, so its %s cannot be "
                    "checked; `netfem provenance --record %s` checks what it can and records them",
                    path, ", ".join(sorted(expected)), path)
        return False
    checked = True
    for role, input_path in sorted(expected.items()):
        if not Path(input_path).is_file():   # cleaned up after the study: nothing to compare with
            log.warning("%s: its %s %s is gone, so that input cannot be checked", path, role, input_path)
            checked = False
            continue
        if role not in record:
            raise ValueError(f"{path}: records no content hash for its {role} ({input_path}); it was made "
                             f"from other inputs than the workflow says; rebuild it: {rebuild}")
        actual = hashes(input_path)
        if record[role] != actual:
            raise ValueError(f"{path}: {INPUTS_ATTR}.{role} = {record[role][:16]}… recorded, but {input_path} has "
                             f"content sha256 {actual[:16]}…: it was made from another {role} than the workflow "
                             f"says it comes from; rebuild it: {rebuild}")
    return checked


def run_input_paths(config: dict, case: str, seed: int | str, results: str) -> dict[str, str]:
    """{role: path} of the files a run of ``case`` and ``seed`` is made from, inside ``results``: its mesh
    (a case with one), its seed's network pool (a network case), the calibration file (a calibrated case).
    The workflow's run rule takes exactly these as inputs, and ``netfem aggregate`` checks each run against
    them."""
    from netfem.study import layout
    from netfem.study.cases import case_spec

    spec = case_spec(config, case)
    paths = {}
    if spec.mesh is not None:
        paths["mesh"] = layout.under(results, layout.mesh(spec.mesh))
    if spec.is_network:
        paths["pool"] = layout.under(results, layout.pool(seed))
    if spec.calibrated:
        paths["fiber_scale"] = layout.under(results, layout.fiber_scale())
    return paths


def run_role(case: str, seed: int | str) -> str:
    """The role of a run among a file's inputs (a study's runs, a calibration's reference runs)."""
    from netfem.study import layout

    return f"run:{layout.run_name(case, seed)}"


def parse_run_role(role: str) -> tuple[str, int] | None:
    """``(case, seed)`` of a :func:`run_role`, else None."""
    from netfem.study import layout

    if not role.startswith("run:"):
        return None
    return layout.parse_run(role.removeprefix("run:") + ".nc")


def pool_role(pool_file: str | os.PathLike) -> str:
    """The role of a network pool among a calibration's inputs (by the pool file's name)."""
    return f"pool:{Path(pool_file).name}"
