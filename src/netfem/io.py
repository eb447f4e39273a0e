"""Atomic, durable file output shared by every writer of the package.

An interrupted job must never leave a file that looks complete.
Every writer produces a temporary file beside the target, named
``.{target name}.{random}{suffix}`` (``tempfile.mkstemp`` with the prefix
``.{target name}.``), and then

1. flushes the temporary to the disk (``os.fsync`` of the file),
2. renames it onto the target (``os.replace``: atomic on POSIX file systems),
3. flushes the directory (``os.fsync`` of the directory: this makes the rename
   itself durable, so it comes after the rename).

After a crash, a kill or a power loss the target is therefore either the old
file or the complete new one, never a part of either.

Temporaries of a killed write
-----------------------------
A write killed between its temporary and its rename (``SIGKILL``, a job's time
limit, a power loss) leaves its temporary behind. The next writer of the *same
target* removes such leftovers before it makes its own temporary: only regular
files named like this target's temporaries (``.{name}.{random}{suffix}``, the
random part letters, digits and ``_`` only, so another target's temporaries never
match) whose modification time is older than this process's import of
``netfem.io``, and never one this process made — a killed write of an earlier
process, not a live write of this one.

What a command may not overwrite
--------------------------------
Inside :func:`command_inputs` (``netfem.cli`` runs every sub-command in it) each reader names the
files it reads (:func:`note_input`); a writer then refuses a target that resolves (symlinks, ``..`` and
relative paths included) to one of them, naming both, before it creates anything. A writer also refuses
to replace a netfem file of another kind — a network pool, a run, a study, a mesh, a fiber-scale
calibration (:func:`file_kind`: the ``format`` attribute of a netCDF file, or what a file written before
that attribute holds; the header of a gmsh file; the ``format`` key of a calibration) — and may replace
a file of its own kind (``kind``). A writer of anything else
(tables, figures, JSON) may replace none of them.

Fault injection (tests)
-----------------------
``NETFEM_FAULT=<moment>:<target-suffix>[:<n>]`` stops the process with
``os._exit(FAULT_EXIT_CODE)`` — like a kill: no exception handler, no ``finally``
block, no cleanup runs — at ``<moment>`` of the ``<n>``-th write (default 1, counted
in this process) of a target whose file name ends with ``<target-suffix>``:

``after-temp-write``
    the temporary is complete and fsynced; the rename has not happened
    (a kill *during* the write: the temporary is left, the target untouched);
``after-rename``
    the target has just been renamed into place and its directory fsynced
    (a kill right *after* the write).

Examples: ``after-rename:.checkpoint.npz:3`` (killed after the third checkpoint
write of a run: step 2's), ``after-temp-write:.nc`` (killed during the output's
write). Only the writers read the variable (``fault_point``), each time they reach
one of these moments; a malformed value is a ``ValueError`` naming the variable.
Writers that rename several files in an order of their own (``netfem.study.output.
write_run``) call ``fault_point`` at each of their moments.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import re
import tempfile
import time
from pathlib import Path
from typing import Iterator

log = logging.getLogger(__name__)

#: Environment variable of the fault injection (module docstring).
FAULT_ENV = "NETFEM_FAULT"
#: Exit status of a process stopped by an injected fault.
FAULT_EXIT_CODE = 86
#: Moments at which a writer calls ``fault_point``.
FAULT_MOMENTS = ("after-temp-write", "after-rename")

#: Wall-clock time (s since the epoch) of this process's import of netfem.io: temporaries older than
#: this were made by an earlier process.
_PROCESS_START = time.time()
#: Temporaries this process made (never removed as leftovers, whatever their age).
_OWN_TEMPORARIES: set[str] = set()
#: (moment, target suffix) → matching fault points reached so far in this process.
_FAULT_COUNTS: dict[tuple[str, str], int] = {}


# ----------------------------------------------------------------------------- fault injection
def _parse_fault(value: str) -> tuple[str, str, int]:
    parts = value.split(":")
    if len(parts) not in (2, 3) or parts[0] not in FAULT_MOMENTS or not parts[1]:
        raise ValueError(f"{FAULT_ENV}={value!r}: expected <moment>:<target-suffix>[:<n>] with <moment> one of "
                         f"{', '.join(FAULT_MOMENTS)}")
    n = 1
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"{FAULT_ENV}={value!r}: <n> must be a positive integer, got {parts[2]!r}")
    return parts[0], parts[1], n


def fault_point(moment: str, target: str | os.PathLike) -> None:
    """Stop the process here (``os._exit(FAULT_EXIT_CODE)``) if ``NETFEM_FAULT`` asks for it (module docstring).

    ``moment``: one of ``FAULT_MOMENTS``; ``target``: the file being written.
    Without the variable this does nothing.
    """
    if moment not in FAULT_MOMENTS:
        raise ValueError(f"unknown fault moment {moment!r}; expected one of {', '.join(FAULT_MOMENTS)}")
    value = os.environ.get(FAULT_ENV)
    if not value:
        return
    want, suffix, n = _parse_fault(value)
    if want != moment or not Path(target).name.endswith(suffix):
        return
    key = (moment, suffix)
    _FAULT_COUNTS[key] = _FAULT_COUNTS.get(key, 0) + 1
    if _FAULT_COUNTS[key] == n:
        log.warning("%s=%s: stopping the process at %s of %s", FAULT_ENV, value, moment, target)
        for handler in logging.getLogger().handlers:  # os._exit flushes nothing
            with contextlib.suppress(Exception):
                handler.flush()
        os._exit(FAULT_EXIT_CODE)


# ----------------------------------------------------------------------------- durability
def fsync_file(path: str | os.PathLike) -> None:
    """Flush the file at ``path`` (its data and metadata) to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(path: str | os.PathLike) -> None:
    """Flush the directory ``path`` (its entries: creations, renames, removals) to the disk.

    A no-op where directories cannot be opened (Windows) or the file system does
    not support fsync of a directory.
    """
    if os.name == "nt":
        return
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    except OSError as err:
        if err.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
            raise
    finally:
        os.close(fd)


# ----------------------------------------------------------------------------- temporaries
def _temporary_pattern(target: Path, suffix: str) -> re.Pattern:
    # tempfile's random part: letters, digits and "_" (no dot), so the pattern of one target never
    # matches the temporaries of another (e.g. seed-1.nc's of seed-1.nc.checkpoint.npz's)
    return re.compile(rf"\.{re.escape(target.name)}\.[A-Za-z0-9_]+{re.escape(suffix)}\Z")


def remove_stale_temporaries(target: str | os.PathLike, suffix: str | None = None) -> list[Path]:
    """Remove the temporaries that killed writes of ``target`` left (module docstring) → the removed paths.

    ``suffix``: the temporaries' suffix (default: the target's, as ``atomic_path``).
    Each removal is logged as a warning naming the file.
    """
    target = Path(target)
    suffix = suffix if suffix is not None else target.suffix
    pattern = _temporary_pattern(target, suffix)
    removed = []
    try:
        entries = list(os.scandir(target.parent))
    except FileNotFoundError:
        return removed
    for entry in entries:
        if not pattern.match(entry.name) or entry.path in _OWN_TEMPORARIES:
            continue
        try:
            st = entry.stat(follow_symlinks=False)
        except FileNotFoundError:
            continue
        if not entry.is_file(follow_symlinks=False) or st.st_mtime >= _PROCESS_START:
            continue
        with contextlib.suppress(FileNotFoundError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
            log.warning("removed %s: the temporary of a killed write of %s", entry.path, target)
    if removed:
        fsync_dir(target.parent)
    return removed


def _make_dirs(directory: Path) -> None:
    """``mkdir -p directory``, the new directories' entries fsynced in their parents."""
    if directory.is_dir():
        return
    missing = []
    d = directory
    while not d.exists() and d != d.parent:
        missing.append(d)
        d = d.parent
    directory.mkdir(parents=True, exist_ok=True)
    for d in reversed(missing):
        fsync_dir(d.parent)


#: the netCDF ``format`` attribute of each kind of netfem file (the network pool's is netfem.network.pool's)
FORMATS = {"netfem-network-pool": "network pool", "netfem-run": "run", "netfem-study": "study"}
RUN_FORMAT, STUDY_FORMAT = "netfem-run", "netfem-study"

_INPUTS: dict[Path, str] | None = None     # resolved path -> what it was read as, inside command_inputs


@contextlib.contextmanager
def command_inputs() -> Iterator[dict[Path, str]]:
    """The scope of one command: the inputs its readers note (:func:`note_input`) are refused as outputs."""
    global _INPUTS
    outer, _INPUTS = _INPUTS, {}
    try:
        yield _INPUTS
    finally:
        _INPUTS = outer


def note_input(path: str | os.PathLike, what: str) -> None:
    """Record that the running command reads ``path`` as ``what`` (e.g. "network pool"); no-op outside
    :func:`command_inputs`."""
    if _INPUTS is not None:
        _INPUTS.setdefault(Path(path).resolve(), f"{what} {path}")


def file_kind(path: str | os.PathLike) -> str | None:
    """The kind of netfem file at ``path`` ("network pool", "run", "study", "mesh", "calibration"), or None for
    a file that is none of them (or cannot be read as one)."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(16)
    except OSError:
        return None
    if head.startswith(b"$MeshFormat"):
        return "mesh"
    if path.suffix == ".json":
        import json

        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        fmt = record.get("format") if isinstance(record, dict) else None
        return "calibration" if isinstance(fmt, str) and fmt.startswith("netfem-fiber-scale") else None
    if not (head.startswith(b"\x89HDF") or head.startswith(b"CDF")):
        return None
    try:
        import netCDF4

        with netCDF4.Dataset(path) as nc:
            attrs = set(nc.ncattrs())
            fmt = nc.getncattr("format") if "format" in attrs else None
            names = set(nc.variables)
    except Exception:      # not readable as netCDF: no kind to protect
        return None
    if fmt in FORMATS:
        return FORMATS[fmt]
    # files written before the format attribute: a study holds has_run per case and seed, a run its case
    if "has_run" in names:
        return "study"
    if {"case", "seed"} <= attrs and "composite_stress_11" in names:
        return "run"
    return None


def check_target(target: str | os.PathLike, kind: str | None = None) -> None:
    """ValueError, before anything is written, when ``target`` is an input of the running command or a netfem
    file of another kind than ``kind`` (the writer's; None: no netfem kind) — module docstring."""
    target = Path(target)
    if _INPUTS is not None:
        read_as = _INPUTS.get(target.resolve())
        if read_as is not None:
            raise ValueError(f"refusing to write {target}: it is an input of this command (the {read_as})")
    existing = file_kind(target) if target.is_file() else None
    if existing is not None and existing != kind:
        raise ValueError(f"refusing to replace {target}: it is a {existing}"
                         + (f", and this command writes a {kind}" if kind else ", not a file this command writes"))


def new_temporary(target: str | os.PathLike, suffix: str | None = None, kind: str | None = None) -> Path:
    """A new empty temporary file beside ``target`` (module docstring), after removing stale ones.

    ``suffix`` defaults to the target's suffix so that format-sniffing writers
    (meshio, netCDF4) see the right extension. ``kind``: the netfem kind of file the
    writer makes, which it may replace (:func:`check_target`). The caller renames it
    onto the target (``commit_temporary``) or removes it.
    """
    target = Path(target)
    check_target(target, kind)
    suffix = suffix if suffix is not None else target.suffix
    _make_dirs(target.parent)
    remove_stale_temporaries(target, suffix)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    os.close(fd)
    _OWN_TEMPORARIES.add(tmp)
    tmp_path = Path(tmp)
    # mkstemp creates mode 0600; give the output the permissions of a normal file.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    return tmp_path


def discard_temporary(tmp: str | os.PathLike) -> None:
    """Remove the temporary ``tmp`` (if it still exists)."""
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)
    _OWN_TEMPORARIES.discard(str(tmp))


def commit_temporary(tmp: str | os.PathLike, target: str | os.PathLike, temp_fault: bool = True) -> None:
    """fsync ``tmp``, rename it onto ``target``, fsync the directory, with the fault points of the module docstring.

    ``temp_fault=False``: skip the ``after-temp-write`` point (a caller that already
    passed it, at a moment of its own).
    """
    target = Path(target)
    fsync_file(tmp)
    if temp_fault:
        fault_point("after-temp-write", target)
    os.replace(tmp, target)
    _OWN_TEMPORARIES.discard(str(tmp))
    fsync_dir(target.parent)
    fault_point("after-rename", target)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str | None = None, kind: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; fsync it and rename it onto ``target`` on success.

    On an exception the temporary file is removed and ``target`` is untouched; an operating-system error
    (a read-only or full disk, a directory where the file should be) is re-raised as an ``OSError`` whose
    message names the target. ``suffix`` defaults to the target's suffix so that format-sniffing writers
    (meshio, netCDF4) see the right extension. ``kind``: what the writer makes (:func:`check_target`).
    Leftover temporaries of killed writes of ``target`` are removed first (module docstring).
    """
    target = Path(target)
    try:
        tmp_path = new_temporary(target, suffix, kind)
    except OSError as err:
        raise type(err)(err.errno, f"cannot write {target}: {err.strerror or err}") from err
    try:
        yield tmp_path
        commit_temporary(tmp_path, target)
    except OSError as err:
        discard_temporary(tmp_path)
        raise type(err)(err.errno, f"cannot write {target}: {err.strerror or err}") from err
    except BaseException:
        discard_temporary(tmp_path)
        raise


def write_dataset_atomic(ds, target: str | os.PathLike, kind: str | None = None) -> None:
    """Write an ``xarray.Dataset`` to netCDF-4 at ``target`` atomically and durably (``kind``: atomic_path)."""
    with atomic_path(target, suffix=".nc", kind=kind) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")
