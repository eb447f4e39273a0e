"""Numba's on-disk cache, one directory per revision of the kernels' sources.

Every ``@njit`` kernel of netfem is compiled with ``cache=True``. Numba keys a cached kernel on the
content of *its own* source file only, and it freezes the module-level constants a kernel reads
(slot indices such as ``netfem.rve.params.P_B``) into the machine code. So after an edit of a kernel
that another kernel calls (``rve/newton.py`` called by the batch kernel of ``rve/batch.py``), or of a
constant, the caller keeps loading its old machine code — old numbers, without a word.

Measured: an edit of ``_newton`` in ``rve/newton.py`` left the batch kernel running the previous
``_newton`` until ``rve/__pycache__/*.nbi`` was deleted (identical factorization counts for a variant
that, recompiled, changed them by +15 %).

The cure here: before any kernel module is imported, point Numba's cache at a directory named after
a digest of every source file a kernel can reach — all of netfem but the layers above the
kernels (``analysis``, ``study``, ``commands``, the command line), which no kernel imports (the layer
contract, docs/architecture.md). Any edit of those sources makes a new, empty cache directory (the
next process compiles everything once, ~1–2 min for a study's kernels), a checkout of an earlier
revision finds its own directory again, and editing a figure script recompiles nothing.

Where: ``$NUMBA_CACHE_DIR/netfem-<digest>`` if the user set ``NUMBA_CACHE_DIR``, else
``<netfem package>/__pycache__/netfem-<digest>`` (beside the sources, where Numba would put them).
Old directories are left alone (a few MB each; ``rm -rf src/netfem/__pycache__/netfem-*`` removes
them all).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

#: Subpackages no kernel imports (above ``fem`` in the layer contract) and entry modules.
NOT_KERNEL_SOURCES = ("analysis", "study", "commands", "cli.py", "__main__.py")
_PREFIX = "netfem-"


def kernel_source_digest(package_dir: str | os.PathLike, exclude=NOT_KERNEL_SOURCES) -> str:
    """SHA-256 (first 16 hex digits) over the relative path and bytes of every ``*.py`` under
    ``package_dir`` except the top-level entries named in ``exclude``."""
    root = Path(package_dir)
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in exclude or "__pycache__" in rel.parts:
            continue
        h.update(rel.as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def cache_dir_for(package_dir: str | os.PathLike, user_dir: str | None, exclude=NOT_KERNEL_SOURCES) -> str:
    """The cache directory of the current sources: ``user_dir/netfem-<digest>``, else
    ``package_dir/__pycache__/netfem-<digest>``. A ``user_dir`` that is itself a ``netfem-*``
    directory (inherited from a parent netfem process) stands for its parent."""
    name = _PREFIX + kernel_source_digest(package_dir, exclude)
    if user_dir:
        base = Path(user_dir)
        if base.name.startswith(_PREFIX):  # set by a netfem process (maybe of other sources): its base
            base = base.parent
        return str(base / name)
    return str(Path(package_dir) / "__pycache__" / name)


def use_revision_cache(package_dir: str | os.PathLike, exclude=NOT_KERNEL_SOURCES) -> str:
    """Point Numba's cache at :func:`cache_dir_for` the sources in ``package_dir``; return it.

    Must run before the kernel modules are imported (their decorators create the cache locators).
    Sets ``NUMBA_CACHE_DIR`` (inherited by child processes, which recognise it) and, when Numba is
    already imported, ``numba.config.CACHE_DIR``.
    """
    path = cache_dir_for(package_dir, os.environ.get("NUMBA_CACHE_DIR"), exclude)
    os.environ["NUMBA_CACHE_DIR"] = path
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = path
    return path
