"""Atomic file output shared by every writer of the package.

An interrupted job must never leave a file that looks complete (DESIGN §4):
every writer produces a temporary file in the target directory and renames
it onto the target, which is atomic on POSIX file systems.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    On an exception the temporary file is removed and ``target`` is untouched.
    ``suffix`` defaults to the target's suffix so that format-sniffing writers
    (meshio, netCDF4) see the right extension.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=suffix if suffix is not None else target.suffix,
        dir=target.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp creates mode 0600; give the output the permissions of a normal file.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_dataset_atomic(ds, target: str | os.PathLike) -> None:
    """Write an ``xarray.Dataset`` to netCDF-4 at ``target`` atomically."""
    with atomic_path(target, suffix=".nc") as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")
