"""Numba's on-disk cache per revision of the kernels' sources (netfem._numba_cache).

The hazard (measured on the pinned Numba): a cached kernel is keyed on its own source file only, so a
kernel that calls an edited kernel of another file keeps its old machine code. The tests build a tiny
package of two cached kernels in separate files, edit the callee, and check in fresh processes what
the caller returns: the edited value with the per-revision cache, the stale one without it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from netfem._numba_cache import NOT_KERNEL_SOURCES, cache_dir_for, kernel_source_digest

CALLEE = "import numba\n\n@numba.njit(cache=True)\ndef g():\n    return {value}\n"
CALLER = "import numba\nfrom {pkg}.callee import g\n\n@numba.njit(cache=True)\ndef f():\n    return g()\n"
GUARD = ("import os\nfrom netfem._numba_cache import use_revision_cache\n"
         "use_revision_cache(os.path.dirname(__file__))\n")


def _package(root: Path, name: str, guarded: bool) -> Path:
    pkg = root / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text(GUARD if guarded else "")
    (pkg / "callee.py").write_text(CALLEE.format(value=1))
    (pkg / "caller.py").write_text(CALLER.format(pkg=name))
    return pkg


def _call(root: Path, name: str, cache: Path) -> int:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", f"import {name}.caller as c; print(c.f())"], env=env,
                         capture_output=True, text=True, check=True)
    return int(out.stdout.strip())


def test_an_edited_callee_reaches_its_cached_caller(tmp_path):
    pkg = _package(tmp_path, "guarded_pkg", guarded=True)
    cache = tmp_path / "cache"
    assert _call(tmp_path, "guarded_pkg", cache) == 1
    assert _call(tmp_path, "guarded_pkg", cache) == 1  # loaded from the cache
    (pkg / "callee.py").write_text(CALLEE.format(value=2))
    assert _call(tmp_path, "guarded_pkg", cache) == 2
    # Two revisions, two directories; going back finds the first one again (no third directory).
    dirs = set(cache.glob("netfem-*"))
    (pkg / "callee.py").write_text(CALLEE.format(value=1))
    assert _call(tmp_path, "guarded_pkg", cache) == 1
    assert set(cache.glob("netfem-*")) == dirs


def test_without_the_guard_numba_keeps_the_stale_caller(tmp_path):
    """The control: the hazard exists on this stack (if Numba ever tracks dependencies, this fails
    and the guard can go)."""
    pkg = _package(tmp_path, "plain_pkg", guarded=False)
    cache = tmp_path / "cache"
    assert _call(tmp_path, "plain_pkg", cache) == 1
    (pkg / "callee.py").write_text(CALLEE.format(value=2))
    assert _call(tmp_path, "plain_pkg", cache) == 1


def test_the_digest_covers_kernel_layers_only(tmp_path):
    for rel in ("rve/newton.py", "rve/params.py", "geometry/tensor3.py", "analysis/figures.py",
                "study/config.py", "cli.py"):
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x = 1\n")
    base = kernel_source_digest(tmp_path)
    for rel, changes in (("rve/params.py", True), ("geometry/tensor3.py", True), ("analysis/figures.py", False),
                         ("study/config.py", False), ("cli.py", False)):
        (tmp_path / rel).write_text("x = 2\n")
        assert (kernel_source_digest(tmp_path) != base) is changes, rel
        (tmp_path / rel).write_text("x = 1\n")
    assert kernel_source_digest(tmp_path) == base
    assert set(NOT_KERNEL_SOURCES) >= {"analysis", "study", "commands"}


def test_cache_dir_nests_under_the_users_directory_once(tmp_path):
    (tmp_path / "m.py").write_text("")
    own = cache_dir_for(tmp_path, None)
    assert Path(own).parent == tmp_path / "__pycache__"
    user = cache_dir_for(tmp_path, str(tmp_path / "c"))
    assert Path(user).parent == tmp_path / "c"
    # Inherited from a parent netfem process (even one of other sources): not nested again.
    assert cache_dir_for(tmp_path, user) == user
    assert cache_dir_for(tmp_path, str(tmp_path / "c" / "netfem-0123456789abcdef")) == user


def test_netfem_itself_uses_its_revision_cache():
    import netfem
    import numba

    expected = cache_dir_for(os.path.dirname(netfem.__file__), os.environ.get("NUMBA_CACHE_DIR"))
    assert os.environ["NUMBA_CACHE_DIR"] == expected
    assert numba.config.CACHE_DIR == expected
