"""Which code produced a file, from what, and when: the attributes every netfem output carries.

``source_revision()`` is the git commit of the code; ``config_sha256(config)`` the hash of a study
configuration; ``history_line(command)`` one CF ``history`` entry; ``cf_global_attributes`` the global
attributes of the CF conventions (CF §2.6.2: ``title``, ``history``, ``source``, ``references``)
plus ``netfem_version`` and ``netfem_source_revision``.
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import os
import subprocess
from pathlib import Path

#: The conventions netfem's netCDF files follow (global attribute ``Conventions``).
CONVENTIONS = "CF-1.10"

#: The study netfem reproduces (global attribute ``references``).
REFERENCES = ("V. K. Lai, M. F. Hadi, R. T. Tranquillo, V. H. Barocas, A multiscale approach to modeling the "
              "passive mechanical contribution of cells in tissues, J. Biomech. Eng. 135 (2013) 071007")

#: What produces the data (global attribute ``source``), completed by the version and revision.
SOURCE = "netfem: multiscale finite elements with a Voronoi fiber-network RVE at every Gauss point"


@functools.lru_cache(maxsize=1)
def source_revision() -> str:
    """``'<40-hex commit>'`` of the checkout holding this package, ``'<commit>+modified'`` when its
    tracked source files differ from the commit, ``'unknown'`` outside a git checkout (an installed wheel)."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", str(here)],
                               cwd=here, capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if len(sha) != 40:
        return "unknown"
    return sha + ("+modified" if dirty else "")


def canonical_json(obj) -> str:
    """The canonical JSON text of ``obj``: keys sorted, no whitespace, ASCII only (non-ASCII as \\u escapes),
    no NaN or infinity (not JSON). Equal objects give equal text whatever their key order.

    Raises ValueError for an object JSON cannot represent (NaN, a set, ...)."""
    try:
        return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise ValueError(f"not representable as canonical JSON: {err}") from None


def config_sha256(config: dict) -> str:
    """SHA-256 (64 hex digits) of the canonical JSON (:func:`canonical_json`) of a validated study
    configuration: the same configuration, in any key order, gives the same hash; any changed value
    another one."""
    try:
        text = canonical_json(config)
    except ValueError as err:
        raise ValueError(f"the study configuration is {err}") from None
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def timestamp() -> str:
    """The current UTC time as ISO 8601 to the second, ``'2024-05-01T12:00:00Z'``; with the environment
    variable ``SOURCE_DATE_EPOCH`` (seconds since 1970, the reproducible-builds convention) that time
    instead, so that two runs of the same job can write byte-identical files.

    Raises ValueError naming ``SOURCE_DATE_EPOCH`` when it is set but not a non-negative integer."""
    fixed = os.environ.get("SOURCE_DATE_EPOCH")
    if fixed is None or fixed == "":
        when = datetime.datetime.now(datetime.timezone.utc)
    else:
        if not fixed.strip().isdigit():
            raise ValueError(f"environment variable SOURCE_DATE_EPOCH={fixed!r}: expected whole seconds since "
                             "1970-01-01 (a non-negative integer)")
        when = datetime.datetime.fromtimestamp(int(fixed), datetime.timezone.utc)
    return when.strftime("%Y-%m-%dT%H:%M:%SZ")


def history_line(command: str) -> str:
    """One entry of a CF ``history`` attribute: ``'<ISO time>: <command> (netfem <version>, source revision
    <revision>)'``; ``command`` is what made the file (a command line or a function call)."""
    import netfem

    return f"{timestamp()}: {command} (netfem {netfem.__version__}, source revision {source_revision()})"


def cf_global_attributes(title: str, command: str, previous_history: str | None = None) -> dict[str, str]:
    """The global attributes of a netfem netCDF file (CF §2.6): ``Conventions``, ``title``, ``history``
    (this file's :func:`history_line`, then ``previous_history`` when the data come from an earlier file,
    newest first), ``source``, ``references``, ``netfem_version`` and ``netfem_source_revision``.
    ``institution`` is not set: nothing in a run says where it was made."""
    import netfem

    history = history_line(command)
    if previous_history:
        history += "\n" + str(previous_history)
    return {
        "Conventions": CONVENTIONS,
        "title": title,
        "history": history,
        "source": f"{SOURCE} (netfem {netfem.__version__}, source revision {source_revision()})",
        "references": REFERENCES,
        "netfem_version": netfem.__version__,
        "netfem_source_revision": source_revision(),
    }


#: the variable attribute that tags a wall-clock measurement (netfem.study.output): outside content hashes
MEASUREMENT_ATTR = "measurement"
#: variables that say which code made the data, not what the data are: outside content hashes
PROVENANCE_VARIABLES = frozenset({"netfem_source_revision"})
#: global attributes (and keys of JSON-valued attributes) that say where, when and by which code a file was
#: made, not what it holds: outside content hashes and bit-identity comparisons. File paths are among them (a
#: study moved to another results_dir holds the same numbers); the hashes of the inputs are not.
PROVENANCE_ATTRS = frozenset({
    "history", "source", "netfem_version", "netfem_source_revision", "reference_source_revisions", "resumed",
    "mesh_file", "pool_file", "fiber_scale_file", "reference_runs", "reference_pools", "content_sha256",
})


def without_provenance(obj):
    """``obj`` (JSON data) without the :data:`PROVENANCE_ATTRS` keys of its mappings, at any depth."""
    if isinstance(obj, dict):
        return {k: without_provenance(v) for k, v in obj.items() if k not in PROVENANCE_ATTRS}
    if isinstance(obj, list):
        return [without_provenance(v) for v in obj]
    return obj


def content_attribute(value) -> str:
    """A global attribute as content: a JSON object without its provenance entries, else the value as text."""
    if isinstance(value, str) and value.startswith("{"):
        try:
            return canonical_json(without_provenance(json.loads(value)))
        except ValueError:
            pass
    return str(value)


def content_attributes(attrs) -> dict[str, str]:
    """The global attributes that are content (not :data:`PROVENANCE_ATTRS`), each as :func:`content_attribute`."""
    return {str(k): content_attribute(v) for k, v in attrs.items() if k not in PROVENANCE_ATTRS}


def update_with_values(h, values) -> None:
    """Feed an array's values into the hash ``h``: the bytes of a numeric array, the repr of an object array's
    list (strings). The one way netfem hashes array values (content hashes, the result checksums)."""
    import numpy as np

    values = np.asarray(values)
    if values.dtype.kind == "O":
        h.update(repr(values.tolist()).encode())
    else:
        h.update(np.ascontiguousarray(values).tobytes())


def content_sha256(ds) -> str:
    """SHA-256 of a dataset's content: every data variable and coordinate (name, dtype, shape, values), in name
    order, except wall-clock measurements (variables with a ``measurement`` attribute) and provenance
    (:data:`PROVENANCE_VARIABLES`), then the global attributes that are content (:func:`content_attributes`).
    Two files with the same content have the same hash whatever their history, paths or the revision that made
    them (a rebuilt pool keeps its hash); a changed value or parameter changes it. Hash a dataset as read back
    from its file: attribute types change on writing (an int attribute reads back as text in some files)."""
    import numpy as np

    h = hashlib.sha256()
    for name in sorted(map(str, ds.variables)):
        var = ds.variables[name]
        if MEASUREMENT_ATTR in var.attrs or name in PROVENANCE_VARIABLES:
            continue
        values = np.asarray(var.values)
        h.update(f"{name}\0{values.dtype.str}\0{values.shape}\0".encode())
        update_with_values(h, values)
    h.update(b"\0attributes\0" + canonical_json(content_attributes(ds.attrs)).encode())
    return h.hexdigest()
